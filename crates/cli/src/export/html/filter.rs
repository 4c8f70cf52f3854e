//! The report of `gyroaid filter`: the summary table, the busiest two seconds of input and
//! output per axis, their spectra, spectrograms and frequency-vs-throttle maps, the measured
//! and analytic delay, and the response of the filter used.

use gyroaid_analysis::log_filter::{self, FilterFigures};
use gyroaid_analysis::views::Spectrogram;

use crate::export::results::FilterResult;
use crate::report::{
    Axis as PlotAxis, Cell, Density, Figure, HeatMap, Report, Series, Table as RTable, format_sig,
    power_unit,
};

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
            fig.caption(excerpt_caption(p));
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
    views(&mut report, r, p);
    if !p.bode_freq_hz.is_empty() || !p.delays.is_empty() {
        let s = report.section("The filter");
        if !p.delays.is_empty() {
            s.table(delay_table(p));
        }
    }
    if !p.bode_freq_hz.is_empty() {
        let s = report
            .sections
            .last_mut()
            .expect("the filter's section was just added");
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

/// What the excerpt shows.
fn excerpt_caption(p: &FilterFigures) -> String {
    match p.window {
        Some(w) => format!(
            "The busiest {} s of the log, {}–{} s: the window with the largest RMS rate over the axes about their means ({} °/s).",
            log_filter::EXCERPT_S,
            format_sig(w.start_s, 4),
            format_sig(w.end_s, 4),
            format_sig(w.rms_rad_s.to_degrees(), 3)
        ),
        None => "Two seconds after the start-up second (every window of the log holds a missing sample)."
            .to_string(),
    }
}

/// The input's and the output's spectrogram per axis, on one colour scale, and the
/// frequency-vs-throttle maps when a throttle column was given.
fn views(report: &mut Report, r: &FilterResult, p: &FilterFigures) {
    if p.spectrograms.is_empty() && p.throttle_maps.is_empty() {
        return;
    }
    let output = format!("output ({})", r.kind);
    let s = report.section("Spectrograms");
    s.paragraph(
        "Power spectral density over time, before and after filtering, on one log colour scale per axis (60 dB deep from the loudest cell). Motor and propeller lines rise and fall with throttle; what the filter removes is the difference between the two maps.",
    );
    for a in &p.spectrograms {
        let input = spectrogram_figure(format!("Input gyro, axis {}", a.axis), &a.input);
        let range = input.color_range();
        for (title, sg) in [
            (format!("Input gyro, axis {}", a.axis), &a.input),
            (format!("{output}, axis {}", a.axis), &a.output),
        ] {
            let mut fig =
                Figure::spectrogram(title, &sg.time_s, &sg.frequency_hz, &sg.power, "°/s");
            if let Some(h) = fig.panel_mut(0).and_then(|panel| panel.heat.as_mut()) {
                h.color = h.color.clone().range(range.0, range.1);
            }
            fig.caption(format!(
                "scipy.signal.spectrogram's conventions: Tukey (α = 0.25) window, {} -sample segments every {} samples ({} Hz bins, {} s steps), constant detrend, one-sided density; {} segments with a missing sample are blank.",
                sg.nperseg,
                sg.nperseg - sg.noverlap,
                format_sig(sg.sample_rate_hz / sg.nfft as f64, 3),
                format_sig((sg.nperseg - sg.noverlap) as f64 / sg.sample_rate_hz, 3),
                sg.missing_segments
            ));
            s.figure(fig);
        }
    }
    if let (Some((name, lo, hi)), false) = (&p.throttle, p.throttle_maps.is_empty()) {
        let s = report.section("Frequency against throttle");
        s.paragraph(format!(
            "The segments of the spectrograms sorted by their mean throttle `{name}` into {} equal bins from {} to {} (the column's range in the log, in its own unit); each bin shows the mean PSD of its segments.",
            p.throttle_maps[0].input.segments.len(),
            format_sig(*lo, 4),
            format_sig(*hi, 4)
        ));
        for a in &p.throttle_maps {
            let maps = [
                (format!("Input gyro, axis {}", a.axis), &a.input),
                (format!("{output}, axis {}", a.axis), &a.output),
            ];
            let mut range = None;
            for (title, m) in maps {
                let heat = HeatMap::new(
                    &m.throttle_edges,
                    &edges(&m.frequency_hz),
                    &m.power,
                    PlotAxis::log("Power spectral density", power_unit("°/s")),
                );
                let (lo, hi) = *range.get_or_insert_with(|| heat.color_range());
                let heat = HeatMap {
                    color: heat.color.clone().range(lo, hi),
                    ..heat
                };
                let mut fig = Figure::heat_map(
                    title,
                    PlotAxis::linear(format!("Throttle {name}"), "as logged"),
                    PlotAxis::linear("Frequency", "Hz"),
                    heat,
                );
                fig.caption(format!(
                    "Segments per bin: {}; {} left out (a missing sample).",
                    m.segments
                        .iter()
                        .map(|n| n.to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    m.left_out
                ));
                s.figure(fig);
            }
        }
    }
}

/// The heat map of a spectrogram, for its automatic colour range.
fn spectrogram_figure(title: String, sg: &Spectrogram) -> HeatMap {
    let fig = Figure::spectrogram(title, &sg.time_s, &sg.frequency_hz, &sg.power, "°/s");
    fig.panels[0]
        .heat
        .clone()
        .expect("a spectrogram figure has a heat map")
}

/// Cell edges around bin frequencies (half a bin either side).
fn edges(f: &[f64]) -> Vec<f64> {
    let step = if f.len() > 1 { f[1] - f[0] } else { 1.0 };
    let mut e: Vec<f64> = f.iter().map(|v| v - step / 2.0).collect();
    e.push(f.last().map_or(0.0, |v| v + step / 2.0));
    e
}

/// The delay of the output behind the input per axis: measured and analytic.
fn delay_table(p: &FilterFigures) -> RTable {
    let mut t = RTable::new("Delay of the output behind the input");
    t.column("Axis", "")
        .column("Measured (cross-correlation)", "ms")
        .column("Analytic, gyro path", "ms")
        .column("Analytic, with ideal α", "ms")
        .column("At", "Hz");
    let num = |v: Option<f64>| v.map(|v| Cell::num(v, 3)).unwrap_or_else(Cell::empty);
    for d in &p.delays {
        t.row([
            Cell::text(d.axis.to_string()),
            num(d.measured_ms),
            Cell::num(d.gyro_path_ms, 3),
            num(d.with_acceleration_ms),
            Cell::num(d.at_hz, 3),
        ]);
    }
    t.footnote(format!(
        "Measured: the lag of the cross-correlation peak of output against input over the excerpt's window (± {} ms searched, sub-sample by a parabola); it equals the low-frequency group delay when slow motion dominates the window, and reads near zero on a static log, where the filter's impulse response sets the peak. Analytic: the group delay −dφ/dω of the filter's response at the low frequency given; for the Kalman filters also of the whole rate response with ideal accelerometers (gyro path plus jω times the acceleration path).",
        log_filter::MAX_LAG_S * 1e3
    ));
    t
}
