//! The report of `gyroaid array-eval`.

use gyroaid_analysis::array_eval::ArrayEvaluation;
use gyroaid_core::units::DEG_PER_RAD;

use crate::report::{Axis, Cell, Figure, Report, Table};

/// `gyroaid array-eval`'s report, from the result model only.
pub fn array_eval(e: &ArrayEvaluation, log: &str, command_line: &[String]) -> Report {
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

    {
        let s = report.section("Summary");
        if let Some(a) = e.units.first().and_then(|u| u.axes.first()) {
            s.paragraph(crate::export::text::physics_sentence(e, a));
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
        s.table(errors_table(e));
        s.table(tuning_table(e));
    }
    signals(&mut report, e);
    report
}

/// The error RMS of every filter against the leave-one-out reference.
fn errors_table(e: &ArrayEvaluation) -> Table {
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

    t
}

/// The tuning of every unit axis from the still data, and what it implies.
fn tuning_table(e: &ArrayEvaluation) -> Table {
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
    phys
}

/// Two seconds of each axis of the first unit around its largest rate.
fn signals(report: &mut Report, e: &ArrayEvaluation) {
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
}

/// rad → deg.
fn deg(v: f64) -> f64 {
    v * DEG_PER_RAD
}
