//! The report of `gyroaid noise`: the warnings and notes, the levels and the IEEE-952 terms,
//! the spectra, and per column the deviations with their intervals (rate data: the overlapping
//! Allan deviation with the fitted model and the slope lines).

use gyroaid_analysis::column_noise::{ColumnNoise, DeviationRun, TermOut};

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
    report.condition("Data", r.settings.data.name());
    let rate = r.columns.iter().any(|c| c.rate.is_some());
    if rate {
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
        );
    }
    report.condition(
        "Deviations",
        format!(
            "{}, τ set {}, 1-σ chi-square intervals (Greenhall EDF){}",
            r.settings.kinds.join(", "),
            r.settings.taus,
            if rate {
                "; IEEE-952 terms from the overlapping ADEV"
            } else {
                ""
            }
        ),
    );
    let summary = r.time_report.summary(&TimePolicy::default());
    if !summary.is_empty() {
        report.condition("Time stamps", summary);
    }
    report.command_line(command_line.iter().cloned());

    {
        let s = report.section("Summary");
        for c in &r.columns {
            for w in &c.warnings {
                s.warning(format!("{}: {w}", c.column));
            }
        }
        if rate {
            s.table(levels_table(r));
            s.table(terms_table(r));
        }
        for c in &r.columns {
            if let Some(g) = &c.rate {
                s.note(format!("{}: IEEE-952 {}", c.column, g.verdict));
                for n in &g.terms_notes {
                    s.note(format!("{}: {n}", c.column));
                }
            }
            for run in &c.deviations {
                for n in &run.notes {
                    s.note(format!("{}, {}: {n}", c.column, run.kind));
                }
            }
        }
    }
    if rate {
        spectra(&mut report, r);
        allan(&mut report, r);
    }
    deviations(&mut report, r, rate);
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
        let Some(g) = &c.rate else { continue };
        levels.row([
            Cell::text(&c.column),
            Cell::num(g.mean_deg_s, 4),
            Cell::num(g.rms_deg_s, 4),
            Cell::num(g.paper_level_deg_s_rt_hz, 4),
            Cell::num(g.band_density_deg_s_rt_hz, 4),
            g.filter_r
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
        let Some(g) = &c.rate else { continue };
        for (method, t) in [
            ("slope lines", g.slope_readings.as_ref()),
            ("weighted fit", g.fit.as_ref().map(|f| &f.terms)),
        ] {
            let Some(t) = t else {
                terms.row([
                    Cell::text(&c.column),
                    Cell::text(method),
                    Cell::text("absent (too few Allan points)"),
                    Cell::empty(),
                    Cell::empty(),
                    Cell::empty(),
                    Cell::empty(),
                    Cell::empty(),
                ]);
                continue;
            };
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
        let Some(g) = &c.rate else { continue };
        // Skip the DC bin (log axis).
        fig.plot().line(
            &c.column,
            &g.spectrum.frequency_hz[1..],
            &g.spectrum.asd_deg_s_rt_hz[1..],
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

/// The points of a run with their 1-σ intervals, as a series.
fn run_series(run: &DeviationRun) -> Series {
    let tau: Vec<f64> = run.points.iter().map(|p| p.tau_s).collect();
    let dev: Vec<f64> = run.points.iter().map(|p| p.deviation).collect();
    let nan = f64::NAN;
    let lo: Vec<f64> = run.points.iter().map(|p| p.ci_low.unwrap_or(nan)).collect();
    let hi: Vec<f64> = run
        .points
        .iter()
        .map(|p| p.ci_high.unwrap_or(nan))
        .collect();
    Series::line_points(run.kind.to_ascii_uppercase(), &tau, &dev).errors(&lo, &hi)
}

/// The run of the overlapping Allan deviation of a column, if asked for.
fn oadev_run(c: &ColumnNoise) -> Option<&DeviationRun> {
    c.deviations.iter().find(|d| d.kind == "oadev")
}

/// Per column, the overlapping Allan deviation with its intervals, the fitted model and the
/// slope lines.
fn allan(report: &mut Report, r: &NoiseResult) {
    let s = report.section("Allan deviation and IEEE-952 terms");
    for c in &r.columns {
        let Some(g) = &c.rate else { continue };
        let mut fig = Figure::allan(format!("{}: OADEV and the five-term fit", c.column), "°/s");
        if let Some(run) = oadev_run(c) {
            fig.plot().add(run_series(run));
        }
        if !g.figure.model_deg_s.is_empty() {
            fig.plot().add(
                Series::line("five-term fit", &g.figure.tau_s, &g.figure.model_deg_s)
                    .dash(Dash::Dashed),
            );
        }
        for l in &g.figure.slope_lines {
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

/// Per column and unit, the estimators asked for (beyond the OADEV of the Allan figure).
fn deviations(report: &mut Report, r: &NoiseResult, rate: bool) {
    let shown = |run: &DeviationRun| {
        let in_allan_figure = rate && run.kind == "oadev";
        !(in_allan_figure || run.points.is_empty())
    };
    if !r.columns.iter().any(|c| c.deviations.iter().any(shown)) {
        return;
    }
    let s = report.section("Deviations");
    for c in &r.columns {
        let mut units: Vec<&str> = Vec::new();
        for run in c.deviations.iter().filter(|d| shown(d)) {
            if !units.contains(&run.unit) {
                units.push(run.unit);
            }
        }
        for unit in units {
            let label = match unit {
                "deg/s" => "°/s",
                "deg" => "°",
                "1" => "",
                u => u,
            };
            let mut fig = Figure::allan(format!("{} [{}]", c.column, unit), label);
            for run in c.deviations.iter().filter(|d| shown(d) && d.unit == unit) {
                fig.plot().add(run_series(run));
            }
            fig.caption("Points with 1-σ intervals where the EDF is known.");
            s.figure(fig);
        }
    }
}
