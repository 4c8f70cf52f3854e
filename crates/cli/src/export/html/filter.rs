//! The report of `gyroaid filter`: the summary table, two seconds of input and output per
//! axis, their spectra, and the response of the filter used.

use gyroaid_analysis::log_filter::FilterFigures;

use crate::export::results::FilterResult;
use crate::report::{Axis as PlotAxis, Cell, Density, Figure, Report, Series, Table as RTable};

/// `gyroaid filter`'s report, from the result and the figures' data.
pub fn filter(r: &FilterResult, p: &FilterFigures, command_line: &[String]) -> Report {
    let mut report = Report::new(format!("Filtered log {}", r.input));
    report.subtitle(format!(
        "{} filter on platform `{}`, {} samples at {} Hz",
        r.kind, r.platform, r.samples, r.sample_rate_hz
    ));
    report.condition("Filter", format!("{} (--filter {})", r.settings, r.kind));
    if let Some(n) = &r.noise_source {
        report.condition("R, Q from", n.clone());
    }
    if let Some(a) = &r.acceleration_source {
        report.condition("Angular acceleration", a.clone());
    }
    report.condition(
        "Time stamps",
        format!(
            "{} rows read, {} written; {} gaps, {} filled samples, {} duplicates dropped, {} irregular steps",
            r.time_report.rows_read,
            r.time_report.rows_out,
            r.time_report.gaps,
            r.time_report.filled_samples,
            r.time_report.duplicates,
            r.time_report.irregular_steps
        ),
    );
    report.command_line(command_line.iter().cloned());

    let mut t = RTable::new("Per axis");
    t.column("Axis", "")
        .column("Output", "")
        .column("R", "(°/s)²")
        .column("Q", "(°/s²)²")
        .column("Gain K", "")
        .column("Crossover", "Hz")
        .column("Missing gyro", "")
        .column("Missing α", "")
        .column("Gated", "")
        .column("Input level", "°/s/√Hz")
        .column("Output level", "°/s/√Hz")
        .column("Ratio", "")
        .column("Settings", "");
    let num = |v: Option<f64>, d: usize| v.map(|v| Cell::num(v, d)).unwrap_or_else(Cell::empty);
    for a in &r.axes {
        t.row([
            Cell::text(a.axis.to_string()),
            Cell::text(&a.output_column),
            num(a.r_deg2_s2, 4),
            num(a.q_deg2_s4, 4),
            num(a.steady_gain, 4),
            num(a.crossover_hz, 3),
            Cell::text(a.missing_gyro.to_string()),
            Cell::text(a.missing_accel.to_string()),
            Cell::text(a.rejected.to_string()),
            num(a.input_level_deg_s_rt_hz, 3),
            num(a.output_level_deg_s_rt_hz, 3),
            num(a.level_ratio, 3),
            Cell::text(crate::export::text::filter_settings_line(
                &a.settings,
                a.crossover_hz,
            )),
        ]);
    }
    t.footnote(
        "Noise level as the paper measures it, RMS/√(fs/2), after the first second. It is the sensor's noise only when the log is static.",
    );
    {
        let s = report.section("Summary");
        s.table(t);
        if !r.static_ish {
            s.warning("The input is not static: the levels include the motion.");
        }
        for n in &r.notes {
            s.note(n.clone());
        }
    }
    {
        let s = report.section("Signals");
        for (axis, input, output) in &p.excerpt {
            let mut fig =
                Figure::time_series(format!("Axis {axis}"), PlotAxis::linear("Rate", "°/s"));
            fig.plot()
                .add(Series::line("input gyro", &p.excerpt_time_s, input).opacity(0.45))
                .line(format!("output ({})", r.kind), &p.excerpt_time_s, output);
            fig.caption("Two seconds after the start-up second.");
            s.figure(fig);
        }
        for sp in &p.spectra {
            let (f, i, o) = (
                &sp.frequency_hz,
                &sp.input_asd_deg_s_rt_hz,
                &sp.output_asd_deg_s_rt_hz,
            );
            let mut fig = Figure::psd(
                format!("Amplitude spectral density, axis {}", sp.axis),
                "°/s",
                Density::Amplitude,
            );
            fig.plot()
                .line("input gyro", f, i)
                .line(format!("output ({})", r.kind), f, o);
            fig.caption("Welch, periodic Hann, 50 % overlap, after the start-up second.");
            s.figure(fig);
        }
    }
    if !p.bode_freq_hz.is_empty() {
        let s = report.section("The filter");
        let mut fig = Figure::bode("Response from the gyro to the output");
        fig.bode_line(
            &p.bode_label,
            &p.bode_freq_hz,
            &p.bode_gain_db,
            &p.bode_phase_deg,
        );
        fig.caption(
            "Analytic response of the filter used. For the Kalman filters this is the gyro path only: the acceleration path fills in above the crossover, so the rate itself passes with gain 1.",
        );
        s.figure(fig);
    }
    report
}
