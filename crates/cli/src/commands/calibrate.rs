//! `gyroaid calibrate`: accelerometer biases and scale factors (and gyro biases) of a sensor
//! array from still segments in several orientations, written as a calibrated platform file.
//!
//! The log is read through the platform file's column map (`column`, `column_unit`, `[log]`);
//! the work is [`gyroaid_analysis::calibrate::calibrate`]. The calibrated file is the input
//! platform file with `bias_mg`, `scale_factor_error_ppm`, `bias_deg_s` (and measured noise
//! where the file had none) filled in, written atomically.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context as _;
use gyroaid_analysis::calibrate::{Calibration, CalibrationConfig, StillConfig, calibrate};
use gyroaid_analysis::platform::{Platform, render_commented};
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG, STANDARD_GRAVITY_M_S2};
use serde::Serialize;

use super::Context;
use crate::io::TimeReport;
use crate::io::exit::UsageError;
use crate::io::log::read_array_log;
use crate::io::output::Outputs;
use crate::io::platform::load_platform_file;
use crate::report::{Cell, Report, Table, format_sig};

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

/// Runs `gyroaid calibrate`.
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
    let mut text = format!(
        "# Calibrated by `gyroaid calibrate` from {} ({} still segments; bias_mg, scale_factor_error_ppm,\n\
         # bias_deg_s and measured noise filled in). Source platform file: {}.\n",
        args.log,
        cal.segments.len(),
        args.platform.display()
    );
    text.push_str(&render_commented(&file));
    let mut files = Outputs::new();
    files.write_bytes(&args.out, text.as_bytes())?;
    if let Some(path) = &args.report {
        let html = build_report(&cal, &args.log, &ctx.command_line).render();
        files.write_bytes(path, html.as_bytes())?;
    }
    files.commit()?;
    if ctx.json {
        crate::io::json::print_json(&CalibrateResult {
            log: &args.log,
            platform_file: args.platform.display().to_string(),
            calibrated_platform_file: args.out.display().to_string(),
            time: &time,
            calibration: &cal,
        })?;
    } else {
        print_summary(&cal, args)?;
    }
    Ok(())
}

fn print_summary(cal: &Calibration, args: &Args) -> anyhow::Result<()> {
    let mut s = String::new();
    let fs = cal.sample_rate_hz;
    s.push_str(&format!(
        "Calibration from {}: {} still segments ({:.0} s still in all)\n\n",
        args.log,
        cal.segments.len(),
        cal.segments.iter().map(|g| g.len()).sum::<usize>() as f64 / fs
    ));
    s.push_str(&format!(
        "  {:<12} {:>26} {:>28} {:>22}\n",
        "triad", "bias x, y, z [mg]", "scale error x, y, z [ppm]", "| |r|-g | before→after [m/s^2]"
    ));
    for t in &cal.triads {
        let mg = t.bias_m_s2.map(|b| b / (1e-3 * STANDARD_GRAVITY_M_S2));
        let ppm = t.scale_factor_error.map(|e| e * 1e6);
        s.push_str(&format!(
            "  {:<12} {:>8.1} {:>8.1} {:>8.1} {:>9.0} {:>9.0} {:>9.0}   {:>8.4} → {:.4}\n",
            t.triad.name,
            mg[0],
            mg[1],
            mg[2],
            ppm[0],
            ppm[1],
            ppm[2],
            t.residual_rms_before_m_s2,
            t.residual_rms_after_m_s2
        ));
    }
    s.push_str("\n  gyro bias [deg/s] (noise std [deg/s]):\n  ");
    for (i, g) in cal.gyros.iter().enumerate() {
        s.push_str(&format!(
            "{}={:+.3} ({:.3}){}",
            g.name,
            g.bias_rad_s * DEG_PER_RAD,
            g.noise_std_rad_s * DEG_PER_RAD,
            if i % 6 == 5 { "\n  " } else { "  " }
        ));
    }
    if !cal.uncalibrated_accelerometers.is_empty() {
        s.push_str(&format!(
            "\nNot in any triad (not calibrated): {}\n",
            cal.uncalibrated_accelerometers.join(", ")
        ));
    }
    s.push_str(&format!(
        "\nCalibrated platform file: {}\n",
        args.out.display()
    ));
    if let Some(r) = &args.report {
        s.push_str(&format!("Report: {}\n", r.display()));
    }
    std::io::stdout().write_all(s.as_bytes())?;
    Ok(())
}

/// The calibration report, from the result only.
pub fn build_report(cal: &Calibration, log: &str, command_line: &[String]) -> Report {
    let mut report = Report::new("Array calibration from still orientations");
    report.subtitle(format!(
        "{} still segments of {}, fitted |S·(r − b)| = g per accelerometer triad",
        cal.segments.len(),
        log
    ));
    report.condition("Gravity", format!("{} m/s²", cal.config.gravity_m_s2));
    report.condition(
        "Still detection",
        format!(
            "{} s windows, gyro std < {} °/s, accelerometer std < {} m/s², segments ≥ {} s",
            cal.config.still.window_s,
            format_sig(cal.config.still.gyro_std_rad_s * DEG_PER_RAD, 3),
            cal.config.still.accel_std_m_s2,
            cal.config.still.min_duration_s
        ),
    );
    report.command_line(command_line.iter().cloned());
    let mut t = Table::new("Accelerometer triads");
    t.column("Triad", "")
        .column("Bias x, y, z", "mg")
        .column("± std. error", "mg")
        .column("Scale error x, y, z", "ppm")
        .column("Norm range before", "m/s²")
        .column("RMS(|r| − g) before", "m/s²")
        .column("after", "m/s²");
    let mg = |v: f64| v / (1e-3 * STANDARD_GRAVITY_M_S2);
    for f in &cal.triads {
        t.row([
            Cell::text(&f.triad.name),
            Cell::text(format!(
                "{:.1}, {:.1}, {:.1}",
                mg(f.bias_m_s2[0]),
                mg(f.bias_m_s2[1]),
                mg(f.bias_m_s2[2])
            )),
            Cell::text(format!(
                "{:.2}, {:.2}, {:.2}",
                mg(f.bias_std_error_m_s2[0]),
                mg(f.bias_std_error_m_s2[1]),
                mg(f.bias_std_error_m_s2[2])
            )),
            Cell::text(format!(
                "{:.0}, {:.0}, {:.0}",
                f.scale_factor_error[0] * 1e6,
                f.scale_factor_error[1] * 1e6,
                f.scale_factor_error[2] * 1e6
            )),
            Cell::text(format!(
                "{:.3} … {:.3}",
                f.norm_range_before_m_s2[0], f.norm_range_before_m_s2[1]
            )),
            Cell::num(f.residual_rms_before_m_s2, 3),
            Cell::num(f.residual_rms_after_m_s2, 3)
                .pass(f.residual_rms_after_m_s2 < f.residual_rms_before_m_s2),
        ]);
    }
    t.footnote(
        "Model: reading = (1 + e)·u·f + b per accelerometer; the fit minimizes Σ(|S(r_k − b)| − g)² over the \
         orientations' mean readings, S = diag(1/(1 + e)), from the linear ellipsoid fit refined by Gauss–Newton. \
         Standard errors from σ̂²(JᵀJ)⁻¹. Misalignment is not estimated.",
    );
    let mut g = Table::new("Gyros");
    g.column("Gyro", "")
        .column("Bias", "°/s")
        .column("Spread of segment means", "°/s")
        .column("Noise std", "°/s");
    for x in &cal.gyros {
        g.row([
            Cell::text(&x.name),
            Cell::fixed(x.bias_rad_s * DEG_PER_RAD, 3),
            Cell::fixed(x.segment_mean_std_rad_s * DEG_PER_RAD, 3),
            Cell::fixed(x.noise_std_rad_s * DEG_PER_RAD, 3),
        ]);
    }
    g.footnote("Bias: mean over all still samples (includes the Earth rate, ≤ 0.004 °/s).");
    let s = report.section("Results");
    s.paragraph(format!(
        "{} still segments were found automatically ({:.0} s in all). Each gives one mean reading per sensor.",
        cal.segments.len(),
        cal.segments.iter().map(|g| g.len()).sum::<usize>() as f64 / cal.sample_rate_hz
    ));
    s.table(t);
    s.table(g);
    report
}
