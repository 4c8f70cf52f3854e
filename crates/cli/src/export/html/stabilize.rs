//! The report of `gyroaid stabilize`, and its Fig. 10 section that `gyroaid reproduce`'s
//! report also holds.

use gyroaid_analysis::stabilize::StabilizeReport;

use crate::report::{Axis, Cell, Figure, Report, Section, Table, format_sig};

/// `gyroaid stabilize`'s report.
pub fn stabilize(r: &StabilizeReport, command_line: &[String]) -> Report {
    let mut report = Report::new("Stabilization accuracy with each gyro filter");
    report.subtitle("One axis of an inertially stabilized gimbal, rate loop closed on the filtered gyro (paper Fig. 10)");
    report.command_line(command_line.iter().cloned());
    stabilize_section(&mut report, r);
    report
}

/// The Fig. 10 section of a report (also in `reproduce`'s), from the result model only.
pub fn stabilize_section(report: &mut Report, r: &StabilizeReport) {
    let s = report.section("Stabilization accuracy (paper Fig. 10)");
    s.paragraph(format!(
        "One gimbal axis (J = {} kg·m², suspension {:.2} Hz) with a PI rate loop at {} Hz and one sample of \
         computation delay, closed on the filtered gyro. Base motion: {:.2} °/s RMS. Line-of-sight jitter is the RMS \
         angle above {} Hz, split into the part driven by sensor noise (still base) and the part driven by base motion \
         (noise-free sensors); both are predicted from the loop's transfer functions and confirmed by simulation.",
        format_sig(r.gimbal.inertia_kg_m2, 3),
        r.suspension_frequency_hz,
        r.sample_rate_hz,
        r.base_rate_rms_deg_s,
        r.jitter_highpass_hz
    ));
    let mut same = Table::new("At the same loop gain");
    same.column("Filter", "")
        .column("Crossover", "Hz")
        .column("Phase margin", "°")
        .column("Gain margin", "dB")
        .column("Noise jitter", "µrad")
        .column("Disturbance jitter", "µrad")
        .column("Total jitter", "µrad");
    let mut best = Table::new("At the highest crossover with the target phase margin");
    best.column("Filter", "")
        .column("Crossover", "Hz")
        .column("Measured crossover", "Hz")
        .column("Phase margin", "°")
        .column("Measured PM", "°")
        .column("Noise jitter", "µrad")
        .column("Disturbance jitter", "µrad")
        .column("Total jitter", "µrad");
    let mut labels = Vec::new();
    let (mut noise_same, mut dist_same, mut noise_best, mut dist_best, mut fc_best) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for f in &r.filters {
        let Some(a) = f.axes.first() else { continue };
        let p = &a.same_gain;
        let j = p.jitter_simulated.as_ref().unwrap_or(&p.jitter_predicted);
        same.row([
            Cell::text(&f.label),
            Cell::fixed(p.analytic.crossover_hz, 2),
            Cell::fixed(p.analytic.phase_margin_deg, 1),
            p.analytic
                .gain_margin_db
                .map(|g| Cell::fixed(g, 1))
                .unwrap_or_else(Cell::empty),
            Cell::fixed(j.noise_jitter_rms_urad, 1),
            Cell::fixed(j.disturbance_jitter_rms_urad, 1),
            Cell::fixed(j.total_jitter_rms_urad, 1),
        ]);
        labels.push(f.label.clone());
        noise_same.push(j.noise_jitter_rms_urad);
        dist_same.push(j.disturbance_jitter_rms_urad);
        match &a.max_crossover {
            Some(m) => {
                let j = m.jitter_simulated.as_ref().unwrap_or(&m.jitter_predicted);
                let meas = m.measured.as_ref();
                best.row([
                    Cell::text(&f.label),
                    Cell::fixed(m.analytic.crossover_hz, 2),
                    meas.map(|x| Cell::fixed(x.crossover_hz, 2))
                        .unwrap_or_else(Cell::empty),
                    Cell::fixed(m.analytic.phase_margin_deg, 1),
                    meas.map(|x| Cell::fixed(x.phase_margin_deg, 1))
                        .unwrap_or_else(Cell::empty),
                    Cell::fixed(j.noise_jitter_rms_urad, 1),
                    Cell::fixed(j.disturbance_jitter_rms_urad, 1),
                    Cell::fixed(j.total_jitter_rms_urad, 1),
                ]);
                noise_best.push(j.noise_jitter_rms_urad);
                dist_best.push(j.disturbance_jitter_rms_urad);
                fc_best.push(m.analytic.crossover_hz);
            }
            None => {
                noise_best.push(f64::NAN);
                dist_best.push(f64::NAN);
                fc_best.push(f64::NAN);
            }
        }
    }
    same.footnote(
        "Jitter from the simulated loop (first axis); margins from the analytic responses.",
    );
    best.footnote(format!(
        "Loop gain raised until the phase margin reaches {}°. Measured: injected sines in the simulated loop.",
        r.target_phase_margin_deg
    ));
    s.table(same);
    s.table(best);
    let mut fig = Figure::bars(
        "Line-of-sight jitter, at the same loop gain and at the highest crossover",
        &labels,
        Axis::linear("Jitter", "µrad"),
    );
    fig.plot()
        .bar_group("noise-driven, same gain", &noise_same)
        .bar_group("disturbance-driven, same gain", &dist_same)
        .bar_group("noise-driven, highest crossover", &noise_best)
        .bar_group("disturbance-driven, highest crossover", &dist_best)
        .bar_values(3);
    fig.caption("Simulated jitter of the first axis, µrad RMS.");
    s.figure(fig);
    let mut fc = Figure::bars(
        "Highest crossover at the target phase margin",
        &labels,
        Axis::linear("Crossover", "Hz"),
    );
    fc.plot().bar_group("crossover", &fc_best).bar_values(3);
    s.figure(fc);
    paper_ordering(s, r);
    for n in &r.notes {
        s.note(n);
    }
}

/// Says in numbers whether the paper's ordering (Fig. 10) holds in this jitter band, and why.
fn paper_ordering(s: &mut Section, r: &StabilizeReport) {
    let noise_of = |prefix: &str| {
        r.filters
            .iter()
            .find(|f| f.label.starts_with(prefix))
            .and_then(|f| {
                f.axes.first().map(|a| {
                    let j = a
                        .same_gain
                        .jitter_simulated
                        .as_ref()
                        .unwrap_or(&a.same_gain.jitter_predicted);
                    (
                        j.noise_jitter_rms_urad,
                        a.kalman_gain.zip(a.kalman_crossover_hz),
                    )
                })
            })
    };
    if let (Some((raw, _)), Some((kalman, Some((k, crossover_hz))))) =
        (noise_of("raw"), noise_of("Kalman, CF-1"))
    {
        if kalman > raw {
            s.warning(format!(
                "In this jitter band (above {} Hz) the Kalman filter with CF-1-class accelerometers raises the \
                 noise-driven jitter ({kalman:.1} µrad against {raw:.1} µrad for the raw gyro). Below its crossover \
                 ({crossover_hz:.1} Hz, K = {k:.4}) the filter passes the gyro's noise plus the integrated accelerometer \
                 noise, and the line-of-sight angle weights low frequencies by 1/f². The paper's ordering (Fig. 10) \
                 holds for jitter counted from well above the crossover, and for the better accelerometer in any band.",
                r.jitter_highpass_hz
            ));
        } else {
            s.paragraph(format!(
                "The Kalman filter with CF-1-class accelerometers lowers the noise-driven jitter from {raw:.1} to \
                 {kalman:.1} µrad (crossover {crossover_hz:.1} Hz, K = {k:.4}), the paper's Fig. 10 ordering."
            ));
        }
    }
}
