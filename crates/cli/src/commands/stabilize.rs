//! `gyroaid stabilize`: what the filter buys in line-of-sight accuracy (paper Fig. 10).
//!
//! Runs the stabilization-loop comparison of `gyroaid_analysis::stabilize` — raw gyro,
//! Butterworth 50 Hz, Kalman with CF-1-class accelerometers, Kalman with a better accelerometer,
//! bias-aware Kalman — on the platform's sensors, and writes `results.json`, `jitter.csv`,
//! `margins.csv` and `report.html` into `--out` as one transaction.

use std::path::PathBuf;

use anyhow::Context as _;
use gyroaid_analysis::stabilize::{FilterCase, StabilizeConfig, compare};

use super::Context;
use crate::export::{csv, html, text};
use crate::io::exit::UsageError;
use crate::io::output::Outputs;
use crate::io::platform::load_platform;

/// Flags of `gyroaid stabilize`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "gyroaid-out/stabilize")]
    pub out: PathBuf,
    /// A platform file for the sensors and the loop rate (default: the built-in platform).
    #[arg(long)]
    pub platform: Option<PathBuf>,
    /// Simulated record length per run, s (the first 2 s are left out).
    #[arg(long, default_value_t = 62.0)]
    pub duration: f64,
    /// Corner of the high-pass that separates jitter from drift, Hz.
    #[arg(long, default_value_t = 1.0)]
    pub jitter_highpass_hz: f64,
    /// Target phase margin of the highest-crossover search, deg.
    #[arg(long, default_value_t = 45.0)]
    pub phase_margin: f64,
    /// Seed of the simulations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs the comparison and writes its outputs: validate → [`compare`] → export.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let platform = load_platform(args.platform.as_deref())?.platform;
    if !(args.duration.is_finite() && args.duration > 4.0) {
        return Err(UsageError(format!(
            "--duration must be more than 4 s, got {}",
            args.duration
        ))
        .into());
    }
    let mut cfg = StabilizeConfig::paper_default();
    cfg.axes = platform.axes.clone();
    cfg.platform = platform;
    cfg.duration_s = args.duration;
    cfg.jitter_highpass_hz = args.jitter_highpass_hz;
    cfg.target_phase_margin_deg = args.phase_margin;
    cfg.seed = args.seed;
    cfg.validate().map_err(|e| UsageError(e.to_string()))?;
    let progress = ctx.progress();
    let result = compare(&cfg, &FilterCase::fig10(), progress.as_ref())
        .context("running the stabilization loop")?;
    drop(progress);

    let mut files = Outputs::new();
    let out = files.folder(&args.out)?;
    out.write_json("results.json", &result)?;
    csv::stabilize(out, &result)?;
    let html = html::stabilize(&result, &ctx.command_line).render();
    out.write_bytes("report.html", html.as_bytes())?;
    ctx.finish(files, &result, || text::stabilize(&result))?;
    ctx.say(&format!(
        "wrote results.json, jitter.csv, margins.csv and report.html into {}",
        args.out.display()
    ));
    Ok(())
}
