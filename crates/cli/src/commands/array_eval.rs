//! `gyroaid array-eval`: leave-one-out evaluation of the rate filters on a gyro array.
//!
//! For each evaluated gyro unit, the reference is the mean of the other units' gyros; the
//! filters (raw, Kalman, bias-aware, and the automatic choice that falls back to the raw gyro
//! when fusion does not help on held-out still data) run on the unit's gyro with the array's
//! angular acceleration. The work is [`gyroaid_analysis::array_eval::evaluate`]; this command
//! reads the log through the platform file's column map and renders the one result model as
//! text, JSON, CSV and HTML.

use std::path::PathBuf;

use gyroaid_analysis::array_eval::{ArrayEvaluation, EvalConfig, evaluate};
use gyroaid_analysis::calibrate::StillConfig;
use gyroaid_core::units::RAD_PER_DEG;
use serde::Serialize;

use super::Context;
use crate::export::{csv, html, text};
use crate::io::TimeReport;
use crate::io::exit::UsageError;
use crate::io::log::read_array_log;
use crate::io::output::Outputs;
use crate::io::platform::load_platform_file;

/// Flags of `gyroaid array-eval`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log (CSV, `.gz` or `-` for standard input).
    pub log: String,
    /// The platform file (normally the calibrated one from `gyroaid calibrate`).
    #[arg(long)]
    pub platform: PathBuf,
    /// Evaluate only this gyro unit (1-based: the k-th gyro of every axis).
    #[arg(long, conflicts_with = "all")]
    pub imu: Option<usize>,
    /// Evaluate every unit (the default).
    #[arg(long)]
    pub all: bool,
    /// Output folder: results.json, metrics.csv, report.html (and timeseries.csv with --imu).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the HTML report here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Still detection: largest standard deviation of any gyro over the window, deg/s.
    #[arg(long, default_value_t = 1.0)]
    pub still_gyro_std: f64,
    /// Still detection: largest standard deviation of any accelerometer, m/s^2.
    #[arg(long, default_value_t = 0.25)]
    pub still_accel_std: f64,
    /// Shortest still segment used, s.
    #[arg(long, default_value_t = 5.0)]
    pub min_still: f64,
}

/// What `--json` prints and `results.json` holds.
#[derive(Debug, Serialize)]
pub struct ArrayEvalResult<'a> {
    /// The log.
    pub log: &'a str,
    /// The platform file.
    pub platform_file: String,
    /// What the time check found.
    pub time: &'a TimeReport,
    /// The evaluation.
    pub evaluation: &'a ArrayEvaluation,
}

/// Runs `gyroaid array-eval`: validate → read → [`evaluate`] → export.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let loaded = load_platform_file(&args.platform)?;
    for (name, v) in [
        ("--still-gyro-std", args.still_gyro_std),
        ("--still-accel-std", args.still_accel_std),
        ("--min-still", args.min_still),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(UsageError(format!("{name} must be positive, got {v}")).into());
        }
    }
    let units: Vec<usize> = match args.imu {
        Some(0) => return Err(UsageError("--imu counts from 1".into()).into()),
        Some(n) => vec![n - 1],
        None => Vec::new(),
    };
    let (record, time) = read_array_log(&args.log, &loaded.platform)?;
    let mut config = EvalConfig {
        still: StillConfig {
            gyro_std_rad_s: args.still_gyro_std * RAD_PER_DEG,
            accel_std_m_s2: args.still_accel_std,
            min_duration_s: args.min_still,
            ..StillConfig::default()
        },
        ..EvalConfig::default()
    };
    // The platform's bias random walk, when given, sets the bias-aware filter's drift.
    let rw = loaded.platform.filter.bias_random_walk_rad_s2_rt_s;
    if rw > 0.0 {
        config.bias_drift_rad_s2 = rw * config.bias_drift_time_s.sqrt();
    }
    let eval = evaluate(&loaded.platform, &record, &units, &config)
        .map_err(|e| UsageError(format!("{}: {e}", args.log)))?;
    let result = ArrayEvalResult {
        log: &args.log,
        platform_file: args.platform.display().to_string(),
        time: &time,
        evaluation: &eval,
    };
    let html = html::array_eval(&eval, &args.log, &ctx.command_line).render();
    let mut files = Outputs::new();
    if let Some(dir) = &args.out {
        let out = files.folder(dir)?;
        out.write_json("results.json", &result)?;
        csv::array_metrics(out, &eval)?;
        if eval.units.len() == 1 {
            csv::array_timeseries(out, &eval)?;
        }
        out.write_bytes("report.html", html.as_bytes())?;
    }
    if let Some(path) = &args.report {
        files.write_bytes(path, html.as_bytes())?;
    }
    ctx.finish(files, &result, || text::array_eval(&eval, &args.log))?;
    Ok(())
}
