//! `gyroaid tune`: the Kalman filter's `R` and `Q` for a platform from a static log.
//!
//! The measurement is [`gyroaid_analysis::tune`] (R from the detrended gyro and, as a check of
//! whiteness, from its Welch density; Q from the accelerometer array, or the specs when the log
//! has no accelerometer columns; the gain, crossover and output level they give). This command
//! reads the log ([`crate::io::log::read_static_log`]), prints the values beside the specs' and
//! a `[filter]` table with `noise_source = "explicit"` to paste into the platform file
//! (`--out FILE.toml` writes it, [`crate::export::toml::filter_table`]). Units at the edges:
//! (°/s)² and (°/s²)².
//!
//! The model filter (`--filter optimal`) has no `R` and `Q` to tune: it is built from the
//! sensors' noise densities and colours. Those a static log gives too
//! ([`gyroaid_analysis::optimal::noise_fit::noise_colour`]: each gyro's and each
//! accelerometer's white density and whether it passes through the sensor's bandwidth), so
//! `tune` prints them as the `[[gyro]]` and `[[accelerometer]]` lines to paste (°/s/√Hz,
//! µg/√Hz), beside the platform's values, and `--json` carries them as `model_filter`. The
//! bandwidths themselves need a known excitation (`gyroaid identify`).

use std::path::PathBuf;

use gyroaid_analysis::optimal::noise_fit::noise_colour;
use gyroaid_analysis::tune;
use gyroaid_core::units::{DEG_PER_RAD, MICRO, STANDARD_GRAVITY_M_S2};
use serde::Serialize;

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
    let model_filter = model_noise(&log)?;
    let mut files = Outputs::new();
    if let Some(out) = &args.out {
        files.write_bytes(out, result.filter_toml.as_bytes())?;
    }
    let output = TuneOutput {
        tune: &result,
        model_filter: &model_filter,
    };
    ctx.finish(files, &output, || {
        format!("{}{}", text::tune(&result), model_text(&model_filter))
    })?;
    if let Some(out) = &args.out {
        ctx.say(&format!("wrote the [filter] table to {}", out.display()));
    }
    Ok(())
}

/// `tune`'s JSON: the paper's filter's `R` and `Q`, and the model filter's noise.
#[derive(Serialize)]
struct TuneOutput<'a> {
    #[serde(flatten)]
    tune: &'a TuneResult,
    model_filter: &'a [SensorNoise],
}

/// One sensor's noise as the model filter takes it (a platform-file table's keys).
#[derive(Debug, Serialize)]
struct SensorNoise {
    /// The table the lines go in, e.g. `[[gyro]] axis = "x"`.
    table: String,
    /// The log column.
    column: String,
    /// The density's key, with its unit (`noise_density_deg_s_rt_hz`, `noise_density_ug_rt_hz`).
    key: &'static str,
    /// The measured white density, in the key's unit.
    density: f64,
    /// The platform's density, in the key's unit.
    platform_density: f64,
    /// Measured `noise_filtered`.
    noise_filtered: bool,
    /// The platform's `noise_filtered`.
    platform_noise_filtered: bool,
    /// The bandwidth the colour was judged against, Hz (the platform's).
    bandwidth_hz: Option<f64>,
    /// RMS log misfit of the white shape, and of the shape through the bandwidth.
    log_misfit_white: f64,
    log_misfit_filtered: Option<f64>,
}

/// The gyros' and (when read) the accelerometers' densities and colours.
fn model_noise(log: &crate::io::log::StaticLog) -> anyhow::Result<Vec<SensorNoise>> {
    let fs = log.table.sample_rate_hz;
    let fail = |column: &str, e: gyroaid_analysis::optimal::OptimalError| {
        UsageError(format!("{}: column {column}: {e}", log.table.source))
    };
    let mut out = Vec::new();
    for g in log.gyro_records() {
        let Some(spec) = log.platform.gyro_on(g.axis) else {
            continue;
        };
        let c = noise_colour(g.rate_rad_s, fs, &spec.response).map_err(|e| fail(g.column, e))?;
        out.push(SensorNoise {
            table: format!("[[gyro]] axis = \"{}\"", g.axis),
            column: g.column.to_string(),
            key: "noise_density_deg_s_rt_hz",
            density: c.density_per_rt_hz * DEG_PER_RAD,
            platform_density: spec.noise_density_rad_s_rt_hz * DEG_PER_RAD,
            noise_filtered: c.filtered,
            platform_noise_filtered: spec.noise_filtered,
            bandwidth_hz: spec.response.bandwidth_hz(),
            log_misfit_white: c.log_misfit_white,
            log_misfit_filtered: c.log_misfit_filtered,
        });
    }
    let ug = STANDARD_GRAVITY_M_S2 * MICRO;
    if let Some(accels) = log.accel_records() {
        for (a, values) in log.platform.accelerometers.iter().zip(accels) {
            let c = noise_colour(values, fs, &a.response).map_err(|e| fail(&a.column, e))?;
            out.push(SensorNoise {
                table: format!("[[accelerometer]] name = \"{}\"", a.name),
                column: a.column.clone(),
                key: "noise_density_ug_rt_hz",
                density: c.density_per_rt_hz / ug,
                platform_density: a.noise_density_m_s2_rt_hz / ug,
                noise_filtered: c.filtered,
                platform_noise_filtered: a.noise_filtered,
                bandwidth_hz: a.response.bandwidth_hz(),
                log_misfit_white: c.log_misfit_white,
                log_misfit_filtered: c.log_misfit_filtered,
            });
        }
    }
    Ok(out)
}

fn model_text(sensors: &[SensorNoise]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "\nThe model filter (--filter optimal): noise densities and colours measured here \
         [platform values];\npaste each pair into the table named:\n\n",
    );
    for n in sensors {
        let colour = |filtered: bool| {
            if filtered {
                "through the bandwidth"
            } else {
                "white to Nyquist"
            }
        };
        let _ = writeln!(
            s,
            "# {} ({}): {} [{} {}]; log misfit white {:.2}, through {} {}",
            n.table,
            n.column,
            colour(n.noise_filtered),
            significant(n.platform_density),
            colour(n.platform_noise_filtered),
            n.log_misfit_white,
            n.bandwidth_hz
                .map_or("no bandwidth".into(), |b| format!("{b} Hz")),
            n.log_misfit_filtered
                .map_or("—".into(), |m| format!("{m:.2}")),
        );
        let _ = writeln!(
            s,
            "{} = {}\nnoise_filtered = {}",
            n.key,
            significant(n.density),
            n.noise_filtered
        );
    }
    s
}

/// `v` with 4 significant digits, as a TOML float.
fn significant(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return format!("{v:?}");
    }
    let decimals = (3 - v.log10().floor() as i32).max(1) as usize;
    format!("{v:.decimals$}")
}
