//! `gyroaid tune`: the Kalman filter's `R` and `Q` for a platform from a static log.
//!
//! The measurement is [`gyroaid_analysis::tune`] (R from the detrended gyro and, as a check of
//! whiteness, from its Welch density; Q from the accelerometer array, or the specs when the log
//! has no accelerometer columns; the gain, crossover and output level they give). This command
//! reads the log ([`crate::io::log::read_static_log`]), prints the values beside the specs' and
//! a `[filter]` table with `noise_source = "explicit"` to paste into the platform file
//! (`--out FILE.toml` writes it, [`crate::export::toml::filter_table`]). Units at the edges:
//! (°/s)² and (°/s²)².

use std::path::PathBuf;

use gyroaid_analysis::tune;

use super::Context;
use crate::export::results::TuneResult;
use crate::export::text;
use crate::fleet::{self, FleetArgs, Kind};
use crate::io::Input;
use crate::io::exit::UsageError;
use crate::io::log::{PlatformLogArgs, read_static_log};
use crate::io::output::Outputs;
use crate::io::platform::load_platform;

/// Flags of `gyroaid tune`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// A static log (CSV as in docs/cli.md, ULog, blackbox; `-` for standard input), or a
    /// folder or glob of them.
    #[arg(value_name = "STATIC_LOG")]
    pub log: String,
    /// Several logs at once.
    #[command(flatten)]
    pub fleet: FleetArgs,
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
    if let Some(plan) = fleet::plan(&args.log, &args.fleet, ctx)? {
        let out = fleet::required("--out", args.out.as_deref())?;
        let out = fleet::folder_flag("--out", out, "filter.toml")?;
        return plan.run(ctx, Kind::Tune, out, |log, dir, ctx| {
            let one = Args {
                log: log.into(),
                fleet: FleetArgs::default(),
                out: Some(dir.join("filter.toml")),
                ..args.clone()
            };
            run(&one, ctx)
        });
    }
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
    let mut files = Outputs::new();
    if let Some(out) = &args.out {
        files.write_bytes(out, result.filter_toml.as_bytes())?;
    }
    ctx.finish(files, &result, || text::tune(&result))?;
    if let Some(out) = &args.out {
        ctx.say(&format!("wrote the [filter] table to {}", out.display()));
    }
    Ok(())
}
