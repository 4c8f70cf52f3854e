//! `gyroaid tune`: the Kalman filter's `R` and `Q` for a platform from a static log.
//!
//! For each platform axis:
//!
//! - **R**, the variance of one gyro sample, is the variance of the gyro record after removing
//!   its least-squares straight line (the bias and a slow drift are not noise). A second
//!   estimate comes from the Welch density `N` (periodic Hann, 50 % overlap, mean over
//!   1 Hz … fs/4), `R = N² · fs/2`, which equals the first for white noise; a large difference
//!   says the noise is not white (a band-limited gyro, or motion in the record).
//! - **Q**, the variance of one sample of the measured angular acceleration, is the variance
//!   (after the same detrend) of the angular acceleration the array solver makes from the
//!   log's accelerometer columns (centripetal term from the gyros). When the log has no
//!   accelerometer columns, or the platform no accelerometers, `Q` comes from the specs.
//! - From `R`, `Q` and `T = 1/fs`: the steady-state gain `K` of the scalar Riccati equation
//!   (`P⁻ = (q + √(q² + 4qR))/2`, `q = T²Q`, `K = P⁻/(P⁻ + R)`), the crossover
//!   `−ln(1 − K)/(2πT)` and the output's white-noise level
//!   `σ² = R K/(2 − K) + (1 − K)² T² Q / (1 − (1 − K)²)` as `σ/√(fs/2)`.
//!
//! It prints these beside the values the platform's specifications give, and a `[filter]`
//! table with `noise_source = "explicit"` to paste into the platform file (`--out FILE.toml`
//! writes it). Units at the edges: (°/s)² and (°/s²)². The measurement is
//! [`gyroaid_analysis::tune`]; the table is [`crate::export::toml::filter_table`].

use std::path::PathBuf;

use gyroaid_analysis::tune;

use super::Context;
use crate::export::results::TuneResult;
use crate::export::text;
use crate::io::Input;
use crate::io::exit::UsageError;
use crate::io::log::{PlatformLogArgs, read_static_log};
use crate::io::output::Outputs;
use crate::io::platform::load_platform;

/// Flags of `gyroaid tune`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A static log (CSV as in docs/cli.md; `-` for standard input).
    #[arg(value_name = "STATIC_LOG")]
    pub log: String,
    /// The platform file naming the log's columns and giving the specs compared with; default:
    /// the built-in platform.
    #[arg(long, value_name = "FILE")]
    pub platform: Option<PathBuf>,
    /// Also write the `[filter]` TOML table to this file (atomically).
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
    /// How the log is read.
    #[command(flatten)]
    pub read: PlatformLogArgs,
}

/// Runs `tune`: read the static log → measure ([`tune::tune`]) → export.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let platform = load_platform(args.platform.as_deref())?.platform;
    let input = Input::from_arg(&args.log);
    let progress = ctx.progress();
    let log = read_static_log(&input, &platform, &args.read, progress.as_ref())?;
    drop(progress);
    let tuning = tune::tune(
        &log.table.source,
        &log.platform,
        &log.gyro_records(),
        log.accel_records().as_deref(),
    )
    .map_err(|e| UsageError(e.to_string()))?;
    let result = TuneResult::new(&tuning, &log.table, &log.platform.name, log.notes.clone());
    if let Some(out) = &args.out {
        let mut files = Outputs::new();
        files.write_bytes(out, result.filter_toml.as_bytes())?;
        files.commit()?;
    }
    ctx.print_result(&result, || text::tune(&result))?;
    if let Some(out) = &args.out {
        ctx.say(&format!("wrote the [filter] table to {}", out.display()));
    }
    Ok(())
}
