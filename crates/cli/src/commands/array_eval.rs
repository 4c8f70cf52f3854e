//! `gyroaid array-eval`: leave-one-out evaluation of the rate filters on a gyro array.
//!
//! For each evaluated gyro unit, the reference is the mean of the other units' gyros; the
//! filters (raw, Kalman, bias-aware, and the automatic choice that falls back to the raw gyro
//! when fusion does not help on held-out still data) run on the unit's gyro with the array's
//! angular acceleration. The work is [`gyroaid_analysis::array_eval::evaluate`]; this command
//! reads the log through the platform file's column map and renders the one result model as
//! text, JSON, CSV and HTML.

use std::io::Write;
use std::path::PathBuf;

use gyroaid_analysis::array_eval::{ArrayEvaluation, AxisEval, EvalConfig, evaluate};
use gyroaid_analysis::calibrate::StillConfig;
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG};
use serde::Serialize;

use super::Context;
use crate::io::TimeReport;
use crate::io::atomic::OutputDir;
use crate::io::exit::UsageError;
use crate::io::log::read_array_log;
use crate::io::output::Outputs;
use crate::io::platform::load_platform_file;
use crate::report::{Axis, Cell, Figure, Report, Table, format_sig};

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

/// Runs `gyroaid array-eval`.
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
    let html = build_report(&eval, &args.log, &ctx.command_line).render();
    let mut files = Outputs::new();
    if let Some(dir) = &args.out {
        let out = files.folder(dir)?;
        out.write_json("results.json", &result)?;
        write_metrics_csv(out, &eval)?;
        if eval.units.len() == 1 {
            write_timeseries(out, &eval)?;
        }
        out.write_bytes("report.html", html.as_bytes())?;
    }
    if let Some(path) = &args.report {
        files.write_bytes(path, html.as_bytes())?;
    }
    files.commit()?;
    if ctx.json {
        crate::io::json::print_json(&result)?;
    } else {
        print_summary(&eval, args)?;
    }
    Ok(())
}

fn deg(v: f64) -> f64 {
    v * DEG_PER_RAD
}

fn print_summary(e: &ArrayEvaluation, args: &Args) -> anyhow::Result<()> {
    let mut s = String::new();
    s.push_str(&format!(
        "Leave-one-out evaluation of {} ({} samples at {} Hz): {} still segments ({} tuning / {} held-out samples), \
         {} moving samples, {} rows excluded (log flag or near full scale, ±{} samples)\n",
        args.log,
        e.samples,
        e.sample_rate_hz,
        e.still_segments.len(),
        e.tuning_samples,
        e.held_out_samples,
        e.moving_samples,
        e.excluded,
        e.config.guard_samples
    ));
    s.push_str("Error RMS against the mean of the other gyros, deg/s (held-out still | moving)\n");
    s.push_str(&format!(
        "  {:<5} {:<4} {:>7} {:>8} {:>19} {:>19} {:>19} {:>19}  {}\n",
        "unit", "axis", "K", "fc[Hz]", "raw", "Kalman", "bias-aware", "automatic", "choice"
    ));
    for u in &e.units {
        for a in &u.axes {
            let cell = |i: usize| {
                let f = &a.filters[i];
                format!(
                    "{:>8.4} | {:>8.3}",
                    deg(f.still_held_out.error_rms_rad_s),
                    deg(f.moving.error_rms_rad_s)
                )
            };
            s.push_str(&format!(
                "  {:<5} {:<4} {:>7.4} {:>8.1} {:>19} {:>19} {:>19} {:>19}  {}{}\n",
                u.unit,
                a.axis.name(),
                a.tuning.steady_gain,
                a.tuning.crossover_hz,
                cell(0),
                cell(1),
                cell(2),
                cell(3),
                a.chosen,
                if a.fallback { " (fallback)" } else { "" }
            ));
        }
    }
    if let Some(a) = e.units.first().and_then(|u| u.axes.first()) {
        s.push('\n');
        s.push_str(&physics_sentence(e, a));
        s.push('\n');
    }
    std::io::stdout().write_all(s.as_bytes())?;
    Ok(())
}

/// The physics of one axis's tuning in one paragraph, with its numbers.
fn physics_sentence(e: &ArrayEvaluation, a: &AxisEval) -> String {
    let t = &a.tuning;
    let fs = e.sample_rate_hz;
    format!(
        "Physics (unit's {} gyro {}): accelerometer noise σ_a = {} m/s² (median), array Q = Σ M²σ² = {} (rad/s²)² \
         (one pair with the same noise: L = {} mm, Q = 2σ_a²/L²); measured Q = {} (rad/s²)², R = {} (rad/s)². \
         One step of integrated acceleration noise, T·√Q = {} °/s, against the gyro's √R = {} °/s: q = T²Q = {} {} R = {}, \
         so K = {} and the crossover −ln(1−K)·fs/2π = {} Hz lies {} the Nyquist frequency {} Hz; the predicted error \
         ratio √((1−K)P⁻/R) = {}. The still-data acceleration bias {} rad/s² would offset the Kalman output by \
         T·b/K = {} °/s. A gain of K = 0.1 at {} Hz with these accelerometers needs a pair baseline of about {} m.",
        a.axis.name(),
        a.gyro,
        format_sig(e.accel_noise_median_m_s2, 3),
        format_sig(t.q_formula_rad2_s4, 3),
        format_sig(t.equivalent_pair_baseline_m * 1e3, 3),
        format_sig(t.q_rad2_s4, 3),
        format_sig(t.r_rad2_s2, 3),
        format_sig(deg(t.alpha_step_rad_s), 3),
        format_sig(deg(t.r_rad2_s2.sqrt()), 3),
        format_sig(t.q_per_step_rad2_s2, 3),
        if t.q_per_step_rad2_s2 > 10.0 * t.r_rad2_s2 {
            "≫"
        } else if t.q_per_step_rad2_s2 > t.r_rad2_s2 {
            ">"
        } else {
            "<"
        },
        format_sig(t.r_rad2_s2, 3),
        format_sig(t.steady_gain, 4),
        format_sig(t.crossover_hz, 3),
        if t.crossover_hz > 0.5 * fs {
            "above"
        } else {
            "below"
        },
        0.5 * fs,
        format_sig(t.predicted_noise_ratio, 3),
        format_sig(t.alpha_bias_rad_s2, 3),
        format_sig(deg(t.predicted_bias_offset_rad_s), 3),
        fs,
        format_sig(t.baseline_for_gain_0_1_m, 3),
    )
}

fn write_metrics_csv(out: &mut OutputDir, e: &ArrayEvaluation) -> anyhow::Result<()> {
    out.write("metrics.csv", |w| {
        writeln!(
            w,
            "unit,axis,gyro,filter,steady_gain,still_held_out_error_rms[deg/s],still_error_rms[deg/s],still_error_mean[deg/s],\
             still_output_noise_level[deg/s/rtHz],moving_error_rms[deg/s],moving_error_level[deg/s/rtHz],chosen,fallback"
        )?;
        for u in &e.units {
            for a in &u.axes {
                for f in &a.filters {
                    writeln!(
                        w,
                        "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                        u.unit,
                        a.axis.name(),
                        a.gyro,
                        f.filter,
                        f.steady_gain.unwrap_or(1.0),
                        deg(f.still_held_out.error_rms_rad_s),
                        deg(f.still.error_rms_rad_s),
                        deg(f.still.error_mean_rad_s),
                        deg(f.still.output_noise_level_rad_s_rt_hz),
                        deg(f.moving.error_rms_rad_s),
                        deg(f.moving.error_level_rad_s_rt_hz),
                        a.chosen,
                        a.fallback
                    )?;
                }
            }
        }
        Ok(())
    })?;
    Ok(())
}

fn write_timeseries(out: &mut OutputDir, e: &ArrayEvaluation) -> anyhow::Result<()> {
    let n = e.samples;
    let t: Vec<f64> = (0..n).map(|k| k as f64 / e.sample_rate_hz).collect();
    let excluded: Vec<f64> = e
        .excluded_rows
        .iter()
        .map(|&x| f64::from(u8::from(x)))
        .collect();
    let mut headers = vec!["t[s]".to_string(), "excluded".to_string()];
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for (i, a) in ["x", "y", "z"].iter().enumerate() {
        headers.push(format!("alpha_{a}[rad/s^2]"));
        cols.push(e.alpha_rad_s2[i].clone());
    }
    for u in &e.units {
        for a in &u.axes {
            for (name, v) in &a.series {
                headers.push(format!(
                    "{}_{}[deg/s]",
                    name.replace([' ', '-'], "_"),
                    a.axis.name()
                ));
                cols.push(v.iter().map(|&x| deg(x)).collect());
            }
        }
    }
    let mut refs: Vec<&[f64]> = vec![&t, &excluded];
    refs.extend(cols.iter().map(Vec::as_slice));
    out.write_columns("timeseries.csv", &headers, &refs)?;
    Ok(())
}

/// The report, from the result model only.
pub fn build_report(e: &ArrayEvaluation, log: &str, command_line: &[String]) -> Report {
    let mut report =
        Report::new("Gyro-array evaluation: Kalman filtering against a leave-one-out reference");
    report.subtitle(format!(
        "{log}: {} gyro units at {} Hz; reference = mean of the other units' gyros",
        e.unit_count, e.sample_rate_hz
    ));
    report.condition("Samples", e.samples.to_string());
    report.condition(
        "Still segments",
        format!(
            "{} ({} tuning samples on even segments, {} held out on odd ones)",
            e.still_segments.len(),
            e.tuning_samples,
            e.held_out_samples
        ),
    );
    report.condition("Moving samples", e.moving_samples.to_string());
    report.condition(
        "Excluded rows",
        format!(
            "{} ({} flagged by the log; plus sensors ≥ {} of full scale; ± {} samples)",
            e.excluded, e.flagged_by_log, e.config.saturation_margin, e.config.guard_samples
        ),
    );
    report.command_line(command_line.iter().cloned());

    let mut t = Table::new("Error RMS against the leave-one-out reference");
    t.column("Unit", "")
        .column("Axis", "")
        .column("K", "")
        .column("Filter", "")
        .column("Held-out still", "°/s")
        .column("All still", "°/s")
        .column("Still output noise level", "°/s/√Hz")
        .column("Moving", "°/s")
        .column("Moving error level", "°/s/√Hz");
    for u in &e.units {
        for a in &u.axes {
            let raw_held = a.filters[0].still_held_out.error_rms_rad_s;
            for f in &a.filters {
                let is_auto = f.filter == "automatic";
                let mut name = Cell::text(if is_auto {
                    format!("automatic → {}", a.chosen)
                } else {
                    f.filter.clone()
                });
                if !is_auto {
                    name = name.dim();
                }
                t.row([
                    Cell::text(&u.unit),
                    Cell::text(a.axis.name()),
                    f.steady_gain
                        .map(|k| Cell::num(k, 4))
                        .unwrap_or_else(|| Cell::text("1")),
                    name,
                    Cell::num(deg(f.still_held_out.error_rms_rad_s), 3)
                        .pass(f.still_held_out.error_rms_rad_s <= raw_held),
                    Cell::num(deg(f.still.error_rms_rad_s), 3),
                    Cell::num(deg(f.still.output_noise_level_rad_s_rt_hz), 3),
                    Cell::num(deg(f.moving.error_rms_rad_s), 3),
                    Cell::num(deg(f.moving.error_level_rad_s_rt_hz), 3),
                ]);
            }
        }
    }
    t.footnote(
        "Noise level as the paper measures it: RMS/√(fs/2). The reference carries the other gyros' averaged noise \
         (σ/√(n−1)), the same for every filter. Green: held-out still error not above the raw gyro's.",
    );

    let mut phys = Table::new("Tuning from the still data, and what it implies");
    phys.column("Unit", "")
        .column("Axis", "")
        .column("√R", "°/s")
        .column("√Q measured", "rad/s²")
        .column("√Q formula", "rad/s²")
        .column("T·√Q", "°/s")
        .column("K", "")
        .column("Crossover", "Hz")
        .column("Predicted ratio", "")
        .column("α bias", "rad/s²")
        .column("T·b/K", "°/s")
        .column("L for K = 0.1", "m")
        .column("Decision", "");
    for u in &e.units {
        for a in &u.axes {
            let tu = &a.tuning;
            phys.row([
                Cell::text(&u.unit),
                Cell::text(a.axis.name()),
                Cell::num(deg(tu.r_rad2_s2.sqrt()), 3),
                Cell::num(tu.q_rad2_s4.sqrt(), 3),
                Cell::num(tu.q_formula_rad2_s4.sqrt(), 3),
                Cell::num(deg(tu.alpha_step_rad_s), 3),
                Cell::num(tu.steady_gain, 4),
                Cell::num(tu.crossover_hz, 3),
                Cell::num(tu.predicted_noise_ratio, 3),
                Cell::num(tu.alpha_bias_rad_s2, 3),
                Cell::num(deg(tu.predicted_bias_offset_rad_s), 3),
                Cell::num(tu.baseline_for_gain_0_1_m, 3),
                if a.fallback {
                    Cell::text("fallback to raw (K = 1)").bad()
                } else {
                    Cell::text(format!("{} kept", a.chosen)).good()
                },
            ]);
        }
    }
    phys.footnote(
        "R: per-sample gyro variance on the tuning segments; Q: per-sample variance of the array's angular \
         acceleration there (the formula column propagates the measured accelerometer noise through the least-squares \
         solution, 2σ_a²/L² for one pair). Process noise T²Q per step (physical reading). Steady gain from the scalar \
         Riccati equation; crossover −ln(1−K)/(2πT); predicted ratio √((1−K)P⁻/R) of the fused error to the raw gyro's.",
    );
    {
        let s = report.section("Summary");
        if let Some(a) = e.units.first().and_then(|u| u.axes.first()) {
            s.paragraph(physics_sentence(e, a));
            s.paragraph(format!("Decision for that axis: {}.", a.decision));
        }
        let fallbacks: usize = e
            .units
            .iter()
            .flat_map(|u| &u.axes)
            .filter(|a| a.fallback)
            .count();
        let total: usize = e.units.iter().map(|u| u.axes.len()).sum();
        s.paragraph(format!(
            "The automatic tuning fell back to the raw gyro on {fallbacks} of {total} unit axes: there, fusing the \
             accelerometers did not lower the error on held-out still data, or lowered it but raised the error in motion, \
             so the gyro is passed through (K = 1) and the output is never worse than raw on data the tuning did not see."
        ));
        s.table(t);
        s.table(phys);
    }
    if let Some(u) = e.units.first() {
        let s = report.section(format!("Signals of unit {}", u.unit));
        for a in &u.axes {
            // Two seconds around the largest reference rate that is not excluded.
            let reference = &a.series[0].1;
            let peak = reference
                .iter()
                .enumerate()
                .filter(|(_, v)| v.is_finite())
                .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
                .map_or(0, |(k, _)| k);
            let half = (e.sample_rate_hz as usize).max(1);
            let lo = peak.saturating_sub(half);
            let hi = (peak + half).min(e.samples);
            let time: Vec<f64> = (lo..hi).map(|k| k as f64 / e.sample_rate_hz).collect();
            let mut fig = Figure::time_series(
                format!(
                    "Axis {}: two seconds around the largest rate",
                    a.axis.name()
                ),
                Axis::linear("Rate", "°/s"),
            );
            for (name, v) in a.series.iter().take(4) {
                let y: Vec<f64> = v[lo..hi].iter().map(|&x| deg(x)).collect();
                fig.plot().line(name, &time, &y);
            }
            fig.caption(
                "Reference (mean of the other gyros), the unit's raw gyro and the two fused outputs. Gaps: excluded rows.",
            );
            s.figure(fig);
        }
    }
    report
}
