//! The report of `gyroaid reproduce`: the paper's experiments beside its numbers.

use gyroaid_analysis::optimal::comparison::Comparison;
use gyroaid_analysis::reproduce::{self, Reproduction};
use gyroaid_analysis::stabilize::StabilizeReport;

use crate::report::{Axis, Cell, Dash, Density, Figure, Marker, Report, Series, Table, format_sig};

/// `gyroaid reproduce`'s report, from the result models only: the paper's experiments and
/// the stabilization loop of Fig. 10.
pub fn reproduce(
    r: &Reproduction,
    stab: &StabilizeReport,
    optimum: &Comparison,
    command_line: &[String],
) -> Report {
    let mut report = Report::new("Reproduction of Lin et al. (2011)");
    report.subtitle(format!(
        "Accelerometer-aided Kalman filtering of a rate gyro, on the simulated platform `{}` at {} Hz",
        r.platform, r.sample_rate_hz
    ));
    for a in &r.assumptions {
        report.condition_with_source(&a.part, &a.value, &a.source);
    }
    report.condition(
        "R, Q (physical)",
        format!(
            "R = {} (rad/s)², Q = {} (rad/s²)², from the specifications",
            format_sig(r.noise.r_rad2_s2, 3),
            format_sig(r.noise.q_rad2_s4, 3)
        ),
    );
    report.condition("Seed", r.config.seed.to_string());
    report.command_line(command_line.iter().cloned());

    summary(&mut report, r);
    zero_position(&mut report, r);
    open_loop(&mut report, r);
    sweeps(&mut report, r);
    faults(&mut report, r);
    differences(&mut report, r);
    super::stabilize::stabilize_section(&mut report, stab);
    optimum_section(&mut report, optimum, stab);
    report
}

/// Every filter against the causal optimum, the ±20 % bandwidth robustness, and the Fig. 10
/// question answered with the model filters.
fn optimum_section(report: &mut Report, c: &Comparison, stab: &StabilizeReport) {
    use crate::export::text::{OPTIMUM_HEADER, fig10_answer, optimum_rows, robustness_rows};
    let s = report.section("Every filter against the optimum");
    s.paragraph(format!(
        "Analytic metrics on axis {} (exact frequency-domain integrals of each estimator; docs/optimal-filter.md). Beside each value its ratio to the causal optimum's. The paper's filter is the reproduction above, unchanged; the model filters carry the sensors' bandwidths and noise colour in their state.",
        c.axis
    ));
    let mut t = Table::new("Filters against the causal optimum");
    for h in OPTIMUM_HEADER {
        t.column(h, "");
    }
    for row in optimum_rows(c) {
        t.row(row.map(Cell::text));
    }
    s.table(t);
    let mut t = Table::new("Rate error under M1 with the bandwidths mis-stated, °/s");
    t.column("Gyro bandwidth", "real/stated")
        .column("Accelerometer bandwidth", "real/stated")
        .column("Model filter (rate)", "°/s")
        .column("Paper's filter", "°/s");
    for row in robustness_rows(c) {
        t.row(row.map(Cell::text));
    }
    s.table(t);
    for line in fig10_answer(stab) {
        s.note(format!("Fig. 10: {line}."));
    }
}

/// The summary: the noise levels and the Kalman lead beside the paper's.
fn summary(report: &mut Report, r: &Reproduction) {
    // Summary table beside the paper.
    let z = &r.zero_position;
    let mut t = Table::new("Noise levels of the zero-position test, beside the paper");
    t.column("Signal", "")
        .column("Noise level", "°/s/√Hz")
        .column("Paper", "°/s/√Hz")
        .column("vs raw", "%")
        .column("Density 1–10 Hz", "°/s/√Hz")
        .column("Steady gain K", "")
        .column("Reading of R and Q", "");
    for row in &z.rows {
        let within = row
            .paper_deg_s_rt_hz
            .map(|p| (row.level_deg_s_rt_hz / p - 1.0).abs() <= 0.2)
            .unwrap_or(true);
        t.row([
            Cell::text(&row.filter),
            Cell::num(row.level_deg_s_rt_hz, 3).pass(within),
            row.paper_deg_s_rt_hz
                .map(|p| Cell::num(p, 3))
                .unwrap_or_else(Cell::empty),
            Cell::fixed(100.0 * row.ratio_to_raw, 0),
            Cell::num(row.density_1_10_hz_deg_s_rt_hz, 3),
            row.steady_gain
                .map(|k| Cell::num(k, 3))
                .unwrap_or_else(Cell::empty),
            Cell::text(&row.reading).dim(),
        ]);
    }
    t.footnote(
        "Noise level as the paper measures it: the flat one-sided density with the record's variance, RMS/√(fs/2). \
         Green: within 20 % of the paper's value.",
    );

    let mut lead =
        Table::new("Lead of the Kalman output over the Butterworth output (open-loop sine tests)");
    lead.column("Frequency", "Hz")
        .column("Measured lead", "ms")
        .column("± std. error", "ms")
        .column("Analytic", "ms")
        .column("Paper", "ms")
        .column("Raw gyro delay", "ms")
        .column("Butterworth delay", "ms")
        .column("Kalman delay", "ms");
    for o in &r.open_loop {
        let d = |name: &str| {
            o.delays
                .iter()
                .find(|d| d.filter.starts_with(name))
                .map(|d| Cell::fixed(d.delay_ms, 2))
                .unwrap_or_else(Cell::empty)
        };
        lead.row([
            Cell::num(o.freq_hz, 3),
            Cell::fixed(o.kalman_lead_ms, 2).pass(o.kalman_lead_ms > 0.0),
            Cell::fixed(o.kalman_lead_std_error_ms, 2),
            Cell::fixed(o.analytic_lead_ms, 2),
            o.paper_lead_ms
                .map(|p| Cell::fixed(p, 1))
                .unwrap_or_else(Cell::empty),
            d("raw"),
            d("Butterworth"),
            d("Kalman"),
        ]);
    }
    lead.footnote(
        "Delays behind the true rate, measured by least-squares sine fits over whole cycles; the standard error is the \
         spread over 8 whole-cycle segments. Analytic: the filters' responses times the sensors' bandwidth models.",
    );

    let s = report.section("Summary");
    s.paragraph(
        "gyroaid simulates the paper's platform (its raw data are not public), runs the 50 Hz Butterworth filter and \
         the accelerometer-aided Kalman filter on the same signals, and measures the noise levels and the phase lead \
         from the signals. The tables put each number beside the paper's.",
    );
    s.table(t);
    s.table(lead);
}

/// The zero-position test (paper Figs. 1–3 and 7): the static record and its spectra.
fn zero_position(report: &mut Report, r: &Reproduction) {
    let z = &r.zero_position;
    let s = report.section("Zero-position test (paper Figs. 1–3 and 7)");
    let mut fig = Figure::time_series("Gyro output at rest", Axis::linear("Rate", "°/s"));
    for (name, v) in &z.excerpt.series {
        fig.plot().line(name, &z.excerpt.time_s, v);
    }
    fig.caption("One second of the static record: raw gyro, Butterworth 50 Hz and Kalman outputs.");
    s.figure(fig);
    let mut psd = Figure::psd(
        "Amplitude spectral density at rest",
        "°/s",
        Density::Amplitude,
    );
    for sp in &z.spectra {
        psd.plot()
            .line(&sp.label, &sp.frequency_hz, &sp.asd_deg_s_rt_hz);
    }
    psd.plot()
        .hline(reproduce::PAPER_LEVELS_DEG_S_RT_HZ[0], "paper raw 0.005");
    psd.caption(
        "Welch, periodic Hann, 50 % overlap. The raw gyro is flat at its white density; the Butterworth output falls \
         above 50 Hz; the Kalman output follows the gyro below the crossover and the integrated accelerometer noise \
         above it.",
    );
    s.figure(psd);
}

/// The open-loop sine tests (paper Figs. 8–9): the signals and the delays.
fn open_loop(report: &mut Report, r: &Reproduction) {
    let s = report.section("Open-loop sine tests (paper Figs. 8–9)");
    for o in &r.open_loop {
        let mut fig = Figure::time_series(
            format!("{} Hz, {} °/s sine", o.freq_hz, o.amplitude_deg_s),
            Axis::linear("Rate", "°/s"),
        );
        for (name, v) in &o.excerpt.series {
            if name == "raw gyro" {
                fig.plot()
                    .add(Series::line(name, &o.excerpt.time_s, v).opacity(0.35));
            } else {
                fig.plot().line(name, &o.excerpt.time_s, v);
            }
        }
        fig.caption(format!(
            "Two periods. The Kalman output leads the Butterworth output by {:.2} ± {:.2} ms.",
            o.kalman_lead_ms, o.kalman_lead_std_error_ms
        ));
        s.figure(fig);
    }
    let a = &r.analytic;
    let mut fig = Figure::xy(
        "Delay behind the true rate",
        Axis::frequency_hz_log(),
        Axis::linear("Delay", "ms"),
    );
    for c in &a.curves {
        fig.plot()
            .line(format!("{} (analytic)", c.filter), &a.freq_hz, &c.delay_ms);
    }
    for (i, name) in ["raw gyro", "Butterworth 50 Hz", "Kalman"]
        .iter()
        .enumerate()
    {
        let f: Vec<f64> = r.open_loop.iter().map(|o| o.freq_hz).collect();
        let d: Vec<f64> = r.open_loop.iter().map(|o| o.delays[i].delay_ms).collect();
        let e: Vec<f64> = r
            .open_loop
            .iter()
            .map(|o| o.delays[i].delay_std_error_ms)
            .collect();
        fig.plot().add(
            Series::points(format!("{name} (measured)"), &f, &d)
                .errors_sym(&e)
                .marker(Marker::Circle),
        );
    }
    fig.caption("Lines: analytic responses (sensor dynamics × filter). Points: measured from the simulated signals.");
    s.figure(fig);
}

/// How the Kalman noise level moves with each swept parameter.
fn sweeps(report: &mut Report, r: &Reproduction) {
    let s = report.section("How the Kalman noise level moves");
    s.paragraph(
        "Each point is a simulated static record of the default platform with one parameter changed; R and Q follow \
         from the specifications, so the gain is re-tuned at every point.",
    );
    for sw in &r.sweeps {
        let x: Vec<f64> = sw.points.iter().map(|p| p.value).collect();
        let get =
            |f: fn(&reproduce::SweepPoint) -> f64| sw.points.iter().map(f).collect::<Vec<f64>>();
        let mut fig = Figure::xy(
            format!("Noise level against {}", sw.parameter),
            Axis::log(capitalize(&sw.parameter), &sw.unit),
            Axis::log("Noise level", "°/s/√Hz"),
        );
        fig.plot()
            .add(Series::line_points(
                "Kalman (measured)",
                &x,
                &get(|p| p.kalman_level_deg_s_rt_hz),
            ))
            .add(
                Series::line(
                    "Kalman (white-noise closed form)",
                    &x,
                    &get(|p| p.kalman_closed_form_deg_s_rt_hz),
                )
                .dash(Dash::Dashed),
            )
            .add(Series::line_points(
                "Butterworth 50 Hz",
                &x,
                &get(|p| p.butterworth_level_deg_s_rt_hz),
            ))
            .add(Series::line_points(
                "raw gyro",
                &x,
                &get(|p| p.raw_level_deg_s_rt_hz),
            ));
        fig.caption(format!(
            "Swept: {} [{}]. The closed form assumes white acceleration noise; the simulated accelerometers are \
             band-limited, which puts more of their noise at low frequency.",
            sw.parameter, sw.unit
        ));
        s.figure(fig);
    }
}

/// Sensor faults: detection, fallback and recovery.
fn faults(report: &mut Report, r: &Reproduction) {
    let s = report.section("Sensor faults: detection, fallback and recovery");
    s.paragraph(
        "The guarded filter (gyroaid_core::guard) watches the Kalman innovations and the consistency of the \
         acceleration with the gyro's own increments; on a fault it outputs the gyro (no step larger than the gyro's \
         noise), keeps the Kalman filter converging in the shadow, and takes the accelerometers back once they have \
         been healthy for 0.5 s. Each fault lasts from 20 s to 30 s of a 45 s record on a 2 Hz sine.",
    );
    let mut t =
        Table::new("Fault injection (generated by crates/analysis/tests/analysis/faults.rs)");
    t.column("Fault", "")
        .column("Detection", "s")
        .column("Largest error", "σ gyro")
        .column("Recovery", "s")
        .column("Faults counted", "")
        .column("Gyro events", "");
    let opt = |v: Option<f64>| {
        v.map(|v| Cell::fixed(v, 3))
            .unwrap_or_else(|| Cell::text("—"))
    };
    for f in &r.faults {
        t.row([
            Cell::text(&f.description),
            opt(f.detection_s),
            Cell::fixed(f.max_error_sigma, 2).pass(f.max_error_sigma < 6.0),
            opt(f.recovery_s),
            Cell::num(f64::from(f.faults), 3),
            Cell::num(f64::from(f.gyro_events), 6),
        ]);
    }
    if let Some(f) = r.faults.first() {
        t.footnote(format!(
            "σ gyro = {} °/s, the per-sample noise of the gyro: while the accelerometers are out the output is the \
             gyro, whose largest sample over a 10 s fault is about 4σ.",
            format_sig(f.sigma_gyro_deg_s, 3)
        ));
    }
    s.table(t);
}

/// Where the numbers differ from the paper's, and why.
fn differences(report: &mut Report, r: &Reproduction) {
    let s = report.section("Where the numbers differ from the paper's, and why");
    for n in &r.notes {
        s.paragraph(n);
    }
}

fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}
