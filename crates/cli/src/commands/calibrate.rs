//! `gyroaid calibrate`: accelerometer biases and scale factors (and gyro biases) of a sensor
//! array from still segments in several orientations, written as a calibrated platform file.
//!
//! The log is read through the platform file's column map (`column`, `column_unit`, `[log]`);
//! the work is [`gyroaid_analysis::calibrate::calibrate`]. The calibrated file is the input
//! platform file with `bias_mg`, `scale_factor_error_ppm`, `bias_deg_s` (and measured noise
//! where the file had none) filled in, written atomically.

use std::path::PathBuf;

use anyhow::Context as _;
use gyroaid_analysis::calibrate::{Calibration, CalibrationConfig, StillConfig, calibrate};
use gyroaid_analysis::platform::Platform;
use gyroaid_core::units::{RAD_PER_DEG, STANDARD_GRAVITY_M_S2};
use serde::Serialize;

use super::Context;
use crate::export::{html, text, toml};
use crate::io::TimeReport;
use crate::io::exit::UsageError;
use crate::io::log::read_array_log;
use crate::io::output::Outputs;
use crate::io::platform::load_platform_file;

/// Flags of `gyroaid calibrate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log (CSV, `.gz` or `-` for standard input) with still segments in several
    /// orientations.
    pub log: String,
    /// The platform file that names the log's columns and the sensors' geometry.
    #[arg(long)]
    pub platform: PathBuf,
    /// Where to write the calibrated platform file (atomically).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write an HTML report here.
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
    /// Gravity magnitude the triads are fitted to, m/s^2.
    #[arg(long, default_value_t = STANDARD_GRAVITY_M_S2)]
    pub gravity: f64,
}

/// What `gyroaid calibrate --json` prints.
#[derive(Debug, Serialize)]
pub struct CalibrateResult<'a> {
    /// The log.
    pub log: &'a str,
    /// The platform file read.
    pub platform_file: String,
    /// The calibrated platform file written.
    pub calibrated_platform_file: String,
    /// What the time check found.
    pub time: &'a TimeReport,
    /// The calibration.
    pub calibration: &'a Calibration,
}

/// Runs `gyroaid calibrate`: validate → read → [`calibrate`] → export.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let loaded = load_platform_file(&args.platform)?;
    for (name, v) in [
        ("--still-gyro-std", args.still_gyro_std),
        ("--still-accel-std", args.still_accel_std),
        ("--min-still", args.min_still),
        ("--gravity", args.gravity),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(UsageError(format!("{name} must be positive, got {v}")).into());
        }
    }
    let (record, time) = read_array_log(&args.log, &loaded.platform)?;
    let config = CalibrationConfig {
        still: StillConfig {
            gyro_std_rad_s: args.still_gyro_std * RAD_PER_DEG,
            accel_std_m_s2: args.still_accel_std,
            min_duration_s: args.min_still,
            ..StillConfig::default()
        },
        gravity_m_s2: args.gravity,
        ..CalibrationConfig::default()
    };
    let cal = calibrate(&loaded.platform, &record, &config)
        .map_err(|e| UsageError(format!("{}: {e}", args.log)))?;
    let mut file = loaded.file.clone();
    cal.apply(&mut file);
    Platform::from_file(&file).context("the calibrated platform file does not validate")?;
    let toml_text =
        toml::calibrated_platform(&file, &cal, &args.log, &args.platform.display().to_string());
    let mut files = Outputs::new();
    files.write_bytes(&args.out, toml_text.as_bytes())?;
    if let Some(path) = &args.report {
        let html = html::calibrate(&cal, &args.log, &ctx.command_line).render();
        files.write_bytes(path, html.as_bytes())?;
    }
    let result = CalibrateResult {
        log: &args.log,
        platform_file: args.platform.display().to_string(),
        calibrated_platform_file: args.out.display().to_string(),
        time: &time,
        calibration: &cal,
    };
    ctx.finish(files, &result, || {
        text::calibrate(&cal, &args.log, &args.out, args.report.as_deref())
    })?;
    Ok(())
}
