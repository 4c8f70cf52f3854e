//! The report of `gyroaid calibrate`.

use gyroaid_analysis::calibrate::Calibration;
use gyroaid_core::units::{DEG_PER_RAD, STANDARD_GRAVITY_M_S2};

use crate::report::{Cell, Report, Table, format_sig};

/// `gyroaid calibrate`'s report, from the result only.
pub fn calibrate(cal: &Calibration, log: &str, command_line: &[String]) -> Report {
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
