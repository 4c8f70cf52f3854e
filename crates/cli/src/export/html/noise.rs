//! The report of `gyroaid noise`: the levels and the IEEE-952 terms, the spectra, and per
//! column the Allan deviation with its intervals, the fitted model and the slope lines.

use gyroaid_analysis::column_noise::TermOut;

use crate::export::results::NoiseResult;
use crate::io::TimePolicy;
use crate::report::{
    Cell, Dash, Density, Figure, Report, Series, Table as ReportTable, format_sig,
};

/// A number with 4 significant digits.
fn sig4(v: f64) -> String {
    format_sig(v, 4)
}

/// `gyroaid noise`'s report, from the result model only.
pub fn noise(r: &NoiseResult, command_line: &[String]) -> Report {
    let mut report = Report::new(format!("Noise analysis of {}", r.source));
    report.subtitle(format!(
        "{} samples at {} Hz ({} s)",
        r.samples,
        sig4(r.sample_rate_hz),
        sig4(r.duration_s)
    ));
    report
        .condition(
            "Welch PSD",
            format!(
                "{} window, {} samples per segment, {} overlap, {} segments, {} detrend, {:?} average",
                r.settings.window,
                r.settings.nperseg,
                r.settings.noverlap,
                r.settings.segments,
                format!("{:?}", r.settings.detrend).to_ascii_lowercase(),
                r.settings.average
            ),
        )
        .condition(
            "Band of the mean density",
            format!(
                "{}–{} Hz",
                sig4(r.settings.band_hz[0]),
                sig4(r.settings.band_hz[1])
            ),
        )
        .condition(
            "Allan deviation",
            format!(
                "{:?}, τ set {}, 1-σ chi-square intervals (Greenhall EDF); IEEE-952 terms from the overlapping ADEV",
                r.settings.kind, r.settings.taus
            ),
        );
    let summary = r.time_report.summary(&TimePolicy::default());
    if !summary.is_empty() {
        report.condition("Time stamps", summary);
    }
    report.command_line(command_line.iter().cloned());

    {
        let s = report.section("Summary");
        s.table(levels_table(r));
        s.table(terms_table(r));
    }
    spectra(&mut report, r);
    allan(&mut report, r);
    report
}

/// The noise levels of every column, with the Kalman `R`.
fn levels_table(r: &NoiseResult) -> ReportTable {
    let mut levels = ReportTable::new("Noise levels");
    levels
        .column("Column", "")
        .column("Mean", "°/s")
        .column("RMS", "°/s")
        .column("Paper level RMS/√(fs/2)", "°/s/√Hz")
        .column(
            format!(
                "Density {}–{} Hz",
                sig4(r.settings.band_hz[0]),
                sig4(r.settings.band_hz[1])
            ),
            "°/s/√Hz",
        )
        .column("Kalman R", "(°/s)²");
    for c in &r.columns {
        levels.row([
            Cell::text(&c.column),
            Cell::num(c.mean_deg_s, 4),
            Cell::num(c.rms_deg_s, 4),
            Cell::num(c.paper_level_deg_s_rt_hz, 4),
            Cell::num(c.band_density_deg_s_rt_hz, 4),
            c.filter_r
                .as_ref()
                .map(|f| Cell::num(f.r_deg2_s2, 4))
                .unwrap_or_else(Cell::empty),
        ]);
    }
    levels.footnote(
        "Kalman R = (√2·N)²·fs/2, the per-sample variance of white rate noise with the measured angle random walk N.",
    );

    levels
}

/// The IEEE-952 terms of every column, both ways.
fn terms_table(r: &NoiseResult) -> ReportTable {
    let mut terms = ReportTable::new("IEEE Std 952 noise terms");
    terms
        .column("Column", "")
        .column("Method", "")
        .column("N", "°/√h")
        .column("√2·N", "°/s/√Hz")
        .column("B", "°/h")
        .column("K", "°/h/√h")
        .column("Q", "µrad")
        .column("R", "°/h²");
    let cell = |t: &Option<TermOut>| match t {
        Some(t) => Cell::text(format!(
            "{} ± {} (τ {}–{} s)",
            sig4(t.value),
            format_sig(t.uncertainty, 2),
            sig4(t.tau_min_s),
            sig4(t.tau_max_s)
        )),
        None => Cell::empty(),
    };
    for c in &r.columns {
        for (method, t) in [
            ("slope lines", &c.slope_readings),
            ("weighted fit", &c.fit.terms),
        ] {
            terms.row([
                Cell::text(&c.column),
                Cell::text(method),
                cell(&t.angle_random_walk_deg_rt_h),
                cell(&t.white_density_deg_s_rt_hz),
                cell(&t.bias_instability_deg_h),
                cell(&t.rate_random_walk_deg_h_rt_h),
                cell(&t.quantization_urad),
                cell(&t.rate_ramp_deg_h2),
            ]);
        }
    }
    terms.footnote(
        "Slope lines: N read at τ = 1 s on the −½ line, K at τ = 3 s on the +½ line, B = ADEV minimum / 0.664. \
         Fit: weighted non-negative least squares of the five-term AVAR model; τ range where each term dominates.",
    );

    terms
}

/// The amplitude spectral densities.
fn spectra(report: &mut Report, r: &NoiseResult) {
    let s = report.section("Spectra");
    let mut fig = Figure::psd("Amplitude spectral density", "°/s", Density::Amplitude);
    for c in &r.columns {
        // Skip the DC bin (log axis).
        fig.plot().line(
            &c.column,
            &c.spectrum.frequency_hz[1..],
            &c.spectrum.asd_deg_s_rt_hz[1..],
        );
    }
    fig.caption(format!(
        "Welch, {} window, {} samples per segment ({} Hz bins), one-sided.",
        r.settings.window,
        r.settings.nperseg,
        sig4(r.settings.resolution_hz)
    ));
    s.figure(fig);
}

/// Per column, the Allan deviation with its intervals, the fitted model and the slope lines.
fn allan(report: &mut Report, r: &NoiseResult) {
    let s = report.section("Allan deviation and IEEE-952 terms");
    for c in &r.columns {
        let mut fig = Figure::allan(format!("{}: {:?}", c.column, r.settings.kind), "°/s");
        let tau: Vec<f64> = c.deviation.iter().map(|p| p.tau_s).collect();
        let dev: Vec<f64> = c.deviation.iter().map(|p| p.deviation_deg_s).collect();
        let lo: Vec<f64> = c
            .deviation
            .iter()
            .map(|p| p.ci_low_deg_s.unwrap_or(f64::NAN))
            .collect();
        let hi: Vec<f64> = c
            .deviation
            .iter()
            .map(|p| p.ci_high_deg_s.unwrap_or(f64::NAN))
            .collect();
        fig.plot().add(
            Series::line_points(format!("{:?}", r.settings.kind), &tau, &dev).errors(&lo, &hi),
        );
        fig.plot()
            .add(Series::line("five-term fit", &tau, &c.figure.model_deg_s).dash(Dash::Dashed));
        for l in &c.figure.slope_lines {
            fig.plot().slope_line(
                l.tau_s,
                l.deviation_deg_s,
                l.slope,
                format!("{} = {} {}", l.symbol, sig4(l.value), l.unit),
            );
        }
        fig.caption(
            "Points with 1-σ intervals; dashed: the weighted five-term fit; marked lines: the IEEE-952 slope-line readings.",
        );
        s.figure(fig);
    }
}
