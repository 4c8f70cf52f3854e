//! The terminal text of every command: the tables and summaries printed on standard output
//! (or, when the data go there, on standard error), from the result models only.

use std::path::Path;

use gyroaid_analysis::array_eval::{ArrayEvaluation, AxisEval};
use gyroaid_analysis::calibrate::Calibration;
use gyroaid_analysis::column_noise::{ColumnNoise, RateNoise, TermOut, Terms};
use gyroaid_analysis::filter_response::Responses;
use gyroaid_analysis::reproduce::Reproduction;
use gyroaid_analysis::stabilize::StabilizeReport;
use gyroaid_core::units::{DEG_PER_RAD, STANDARD_GRAVITY_M_S2};

use super::results::{DelayResult, FilterResult, NoiseResult, TuneResult};
use crate::io::TimeReport;
use crate::report::format_sig;

/// What a flight-log reader skipped, as one line (`"log: skipped 7 corrupt frames; …"`), none
/// for an undamaged log or a CSV. The counts are the reader's (the JSON has them as
/// `time_report.corrupt_records` and `rejected_frames`); the words after them its summary.
pub(crate) fn reader_skips(t: &TimeReport) -> Option<String> {
    let damage = t.damage.as_deref()?;
    // The flight-log reader names its format at the start of the time source.
    let noun = if t.source.starts_with("blackbox") {
        "frame"
    } else if t.source.starts_with("PX4 ULog") {
        "message"
    } else {
        "record"
    };
    let plural = |n: usize| if n == 1 { "" } else { "s" };
    let mut counts = Vec::new();
    if t.corrupt_records > 0 {
        counts.push(format!(
            "skipped {} corrupt {noun}{}",
            t.corrupt_records,
            plural(t.corrupt_records)
        ));
    }
    if t.rejected_frames > 0 {
        counts.push(format!(
            "dropped {} unusable frame{}",
            t.rejected_frames,
            plural(t.rejected_frames)
        ));
    }
    Some(if counts.is_empty() {
        format!("log: {damage}")
    } else {
        format!("log: {} ({damage})", counts.join(", "))
    })
}

/// A number with `digits` decimals, `—` when absent.
fn opt(v: Option<f64>, digits: usize) -> String {
    v.map(|v| format!("{v:.digits$}"))
        .unwrap_or_else(|| "—".into())
}

/// `gyroaid filter`: what was read, the filter, and per axis its gain, the missing and
/// gated samples and the noise levels; the notes; what was written.
pub fn filter(r: &FilterResult) -> String {
    let mut s = format!(
        "Filtered {} ({} samples, {:.2} s at {} Hz) with {}{}\n",
        r.input,
        r.samples,
        r.duration_s,
        r.sample_rate_hz,
        r.kind,
        r.noise_source
            .as_ref()
            .map(|n| format!("; R, Q from {n}"))
            .unwrap_or_default()
    );
    // The command's notes may carry the reader's summary already (with the time checks).
    let damage = r.time_report.damage.as_deref().unwrap_or_default();
    if let Some(line) = reader_skips(&r.time_report)
        && !r.notes.iter().any(|n| n.contains(damage))
    {
        s.push_str(&format!("{line}\n"));
    }
    if let Some(a) = &r.acceleration_source {
        s.push_str(&format!("angular acceleration: {a}\n"));
    }
    s.push_str(&format!("filter: {} (--filter {})\n", r.settings, r.kind));
    for a in &r.axes {
        let line = filter_settings_line(&a.settings, a.crossover_hz);
        if !line.is_empty() {
            s.push_str(&format!("  axis {}: {line}\n", a.axis));
        }
    }
    s.push_str(&format!(
        "  {:<5} {:<22} {:>9} {:>8} {:>8} {:>8} {:>8} {:>12} {:>12} {:>7}\n",
        "axis",
        "output",
        "K",
        "fc [Hz]",
        "miss.g",
        "miss.a",
        "gated",
        "in °/s/√Hz",
        "out °/s/√Hz",
        "ratio"
    ));
    for a in &r.axes {
        s.push_str(&format!(
            "  {:<5} {:<22} {:>9} {:>8} {:>8} {:>8} {:>8} {:>12} {:>12} {:>7}\n",
            a.axis.to_string(),
            a.output_column,
            opt(a.steady_gain, 5),
            opt(a.crossover_hz, 2),
            a.missing_gyro,
            a.missing_accel,
            a.rejected,
            opt(a.input_level_deg_s_rt_hz, 6),
            opt(a.output_level_deg_s_rt_hz, 6),
            opt(a.level_ratio, 3),
        ));
    }
    for a in &r.axes {
        if let Some(c) = &a.dyn_notch_end_hz {
            let c: Vec<String> = c.iter().map(|f| format!("{f:.1}")).collect();
            s.push_str(&format!(
                "  axis {}: the dynamic notches ended at {} Hz (analysis bins of {} Hz)\n",
                a.axis,
                c.join(", "),
                opt(a.dyn_notch_resolution_hz, 2)
            ));
        }
    }
    for a in &r.axes {
        if let Some(b) = a.final_bias_deg_s2 {
            s.push_str(&format!(
                "  axis {}: estimated angular-acceleration bias {b:.4} °/s²\n",
                a.axis
            ));
        }
    }
    for n in &r.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    s.push_str(&format!("wrote {}", r.out));
    if let Some(rep) = &r.report {
        s.push_str(&format!(" and {rep}"));
    }
    s.push('\n');
    s
}

/// The values a filter ran with, in words and units (empty for the paper's filters, whose `K`
/// and crossover are in the table).
pub(crate) fn filter_settings_line(
    u: &gyroaid_analysis::log_filter::FilterSettingsUsed,
    crossover_hz: Option<f64>,
) -> String {
    let mut parts = Vec::new();
    if let Some(o) = u.order {
        parts.push(format!("order {o}"));
    }
    if let Some(fc) = u.cutoff_hz {
        parts.push(format!(
            "cutoff {fc} Hz (from {})",
            u.cutoff_source.as_deref().unwrap_or("--filter")
        ));
    }
    if let Some(o) = &u.objective {
        parts.push(format!("objective {o}"));
    }
    if let (Some(n), Some(m)) = (u.states, u.measurements) {
        parts.push(format!(
            "{n} states, {}",
            if m > 1 {
                "gyro + angular acceleration"
            } else {
                "gyro alone"
            }
        ));
    }
    if let Some(j) = u.jerk_density_deg_s3_rt_hz {
        parts.push(format!("jerk prior {j:.4} °/s³/√Hz"));
    }
    if let Some(s) = u.accel_noise_scale.filter(|s| *s != 1.0) {
        parts.push(format!("accelerometer noise assumed ×{s:.3}"));
    }
    if let Some(g) = &u.rate_gains {
        let g: Vec<String> = g.iter().map(|v| format!("{v:.5}")).collect();
        parts.push(format!("rate gains [{}]", g.join(", ")));
    }
    if u.states.is_some() {
        match crossover_hz {
            Some(fc) => parts.push(format!("crossover (gyro path −3 dB) {fc:.2} Hz")),
            None => parts.push("no crossover (gyro alone)".into()),
        }
    }
    if let Some(l) = u.lag_ms {
        parts.push(format!(
            "lag {l} ms ({} samples)",
            u.lag_samples.unwrap_or_default()
        ));
    }
    if let Some(m) = u.multiply_adds_per_sample {
        parts.push(format!("{m} multiply-adds/sample"));
    }
    if let Some(e) = u.model_rate_std_deg_s {
        parts.push(format!("model's own rate error {e:.5} °/s"));
    }
    if let Some(m) = &u.motor_columns {
        parts.push(format!("motor frequencies from {}", m.join(", ")));
    }
    parts.join(", ")
}

/// `gyroaid tune`: `R` and `Q` per axis beside the specs, the whiteness check, the notes and
/// the `[filter]` table to paste.
pub fn tune(r: &TuneResult) -> String {
    let mut s = format!(
        "R and Q from {} ({} samples, {:.1} s at {} Hz; Q from the {}), platform `{}`\n\n",
        r.input, r.samples, r.duration_s, r.sample_rate_hz, r.q_source, r.platform
    );
    if let Some(line) = reader_skips(&r.time_report) {
        s.push_str(&format!("{line}\n\n"));
    }
    let opt = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map(f).unwrap_or_else(|| "—".into());
    s.push_str(&format!(
        "  {:<5} {:>12} {:>12} {:>7} {:>12} {:>12} {:>7} {:>9} {:>9} {:>10} {:>12}\n",
        "axis",
        "R [(°/s)²]",
        "spec R",
        "ratio",
        "Q [(°/s²)²]",
        "spec Q",
        "ratio",
        "K",
        "spec K",
        "fc [Hz]",
        "level °/s/√Hz"
    ));
    for a in &r.axes {
        s.push_str(&format!(
            "  {:<5} {:>12.5e} {:>12} {:>7} {:>12.5e} {:>12} {:>7} {:>9.5} {:>9} {:>10.2} {:>12}\n",
            a.axis.to_string(),
            a.r_deg2_s2,
            opt(a.spec_r_deg2_s2, &|v| format!("{v:.5e}")),
            opt(a.r_ratio_to_spec, &|v| format!("{v:.3}")),
            a.q_deg2_s4,
            opt(a.spec_q_deg2_s4, &|v| format!("{v:.5e}")),
            opt(a.q_ratio_to_spec, &|v| format!("{v:.3}")),
            a.steady_gain,
            opt(a.spec_steady_gain, &|v| format!("{v:.5}")),
            a.crossover_hz,
            // No level without a filter to predict it (Q = 0 and no specs: K = 0).
            opt(
                Some(a.predicted_level_deg_s_rt_hz).filter(|v| v.is_finite()),
                &|v| format!("{v:.5}")
            ),
        ));
    }
    s.push_str("\n  R from the Welch density N²·fs/2 (a check of whiteness):\n");
    for a in &r.axes {
        s.push_str(&format!(
            "  {:<5} N = {:.5} °/s/√Hz, R = {:.5e} (°/s)² ({:+.1} % vs the variance)\n",
            a.axis.to_string(),
            a.gyro_density_deg_s_rt_hz,
            a.r_welch_deg2_s2,
            100.0 * (a.r_welch_deg2_s2 / a.r_deg2_s2 - 1.0)
        ));
    }
    for n in &r.notes {
        s.push_str(&format!("\n  note: {n}"));
    }
    s.push_str("\n\nPaste into the platform file:\n\n");
    s.push_str(&r.filter_toml);
    s
}

/// A number with 4 significant digits for the terminal (`—` when absent).
fn sig4(v: f64) -> String {
    format_sig(v, 4)
}

fn term_cell(t: &Option<TermOut>) -> String {
    match t {
        Some(t) => format!("{} ± {}", sig4(t.value), format_sig(t.uncertainty, 2)),
        None => "—".to_string(),
    }
}

fn tau_cell(t: &Option<TermOut>) -> String {
    match t {
        Some(t) if !(t.tau_min_s.is_finite() && t.tau_max_s.is_finite()) => {
            "dominates at no τ".into()
        }
        Some(t) if t.tau_min_s == t.tau_max_s => format!("τ = {} s", sig4(t.tau_min_s)),
        Some(t) => format!("τ {}–{} s", sig4(t.tau_min_s), sig4(t.tau_max_s)),
        None => String::new(),
    }
}

/// `gyroaid noise`: one row per quantity, one column per analysed column; then the
/// deviations (rate data: the first estimator; frequency and phase data: every estimator) and
/// the notes and warnings.
pub fn noise(r: &NoiseResult) -> String {
    let rows = noise_rows(r);
    let mut s = format!(
        "Noise of {}: {} samples at {} Hz ({} s), {} data; {} over {} τ\n",
        r.source,
        r.samples,
        sig4(r.sample_rate_hz),
        sig4(r.duration_s),
        r.settings.data.name(),
        r.settings
            .kinds
            .iter()
            .map(|k| k.to_ascii_uppercase())
            .collect::<Vec<_>>()
            .join(", "),
        r.settings.taus
    );
    if let Some(line) = reader_skips(&r.time_report) {
        s.push_str(&format!("{line}\n"));
    }
    if r.settings.segments > 0 {
        s.push_str(&format!(
            "Welch {} × {} samples ({} Hz bins)\n",
            r.settings.segments,
            r.settings.nperseg,
            sig4(r.settings.resolution_hz)
        ));
    }
    for c in &r.columns {
        for w in &c.warnings {
            s.push_str(&format!("WARNING: {}: {w}\n", c.column));
        }
    }
    let heads: Vec<String> = r.columns.iter().map(|c| c.column.clone()).collect();
    let rate = r.columns.iter().any(|c| c.rate.is_some());
    if rate {
        s.push('\n');
        s.push_str(&grid(&heads, &rows));
        s.push_str(
            "\nN is IEEE-952's coefficient (AVAR = N²/τ, ADEV(1 s) = N); the one-sided white density is √2·N. \
             Terms come from the overlapping Allan deviation; uncertainties are 1 σ.\n",
        );
    }
    // The deviations: every estimator of frequency and phase data (they are the result), the
    // estimators beyond the default OADEV of rate data.
    for (k, kind) in r.settings.kinds.iter().enumerate() {
        if rate && k == 0 && *kind == "oadev" {
            continue;
        }
        let run0 = &r.columns[0].deviations[k];
        let mut rows: Vec<(String, String, Vec<String>)> = Vec::new();
        for (i, p) in run0.points.iter().enumerate() {
            rows.push((
                format!("τ = {} s", sig4(p.tau_s)),
                format!("n = {}", p.n),
                r.columns
                    .iter()
                    .map(|c| {
                        c.deviations[k]
                            .points
                            .get(i)
                            .map(|p| format_sig(p.deviation, 5))
                            .unwrap_or_else(|| "—".into())
                    })
                    .collect(),
            ));
        }
        s.push_str(&format!(
            "\n{} [{}]\n",
            kind.to_ascii_uppercase(),
            unit_text(run0.unit)
        ));
        if rows.is_empty() {
            s.push_str("  (no points)\n");
        } else {
            s.push_str(&grid(&heads, &rows));
        }
    }
    let mut notes: Vec<String> = Vec::new();
    for c in &r.columns {
        for run in &c.deviations {
            for n in &run.notes {
                notes.push(format!("{}: {}: {n}", c.column, run.kind));
            }
        }
        if let Some(g) = &c.rate {
            notes.push(format!("{}: IEEE-952: {}", c.column, g.verdict));
            for n in &g.terms_notes {
                notes.push(format!("{}: IEEE-952: {n}", c.column));
            }
        }
    }
    notes.dedup();
    if !notes.is_empty() {
        s.push_str("\nNotes\n");
        for n in notes {
            s.push_str(&format!("  {n}\n"));
        }
    }
    s.push('\n');
    s
}

/// A unit as the table shows it (`1` is a fractional frequency).
fn unit_text(unit: &str) -> &str {
    match unit {
        "deg/s" => "°/s",
        "deg" => "°",
        "1" => "fractional frequency",
        other => other,
    }
}

/// Rows `(label, unit, cells)` under the column names `heads`, aligned.
fn grid(heads: &[String], rows: &[(String, String, Vec<String>)]) -> String {
    let width = |s: &str| s.chars().count();
    let lw = rows.iter().map(|r| width(&r.0)).max().unwrap_or(0);
    let uw = rows.iter().map(|r| width(&r.1)).max().unwrap_or(0);
    let cw: Vec<usize> = (0..heads.len())
        .map(|i| {
            rows.iter()
                .filter_map(|row| row.2.get(i).map(|s| width(s)))
                .chain([width(&heads[i])])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let pad = |s: &str, w: usize| format!("{s}{}", " ".repeat(w.saturating_sub(width(s))));
    let mut s = String::new();
    let mut head = format!("{}  {}", pad("", lw), pad("", uw));
    for (i, h) in heads.iter().enumerate() {
        head.push_str(&format!("  {}", pad(h, cw[i])));
    }
    s.push_str(head.trim_end());
    s.push('\n');
    for (label, unit, cells) in rows {
        let mut line = format!("{}  {}", pad(label, lw), pad(unit, uw));
        for (i, cell) in cells.iter().enumerate() {
            line.push_str(&format!("  {}", pad(cell, cw[i])));
        }
        s.push_str(line.trim_end());
        s.push('\n');
    }
    s
}

/// The rows of the noise table of rate data: (label, unit, one cell per column).
fn noise_rows(r: &NoiseResult) -> Vec<(String, String, Vec<String>)> {
    let mut rows: Vec<(String, String, Vec<String>)> = Vec::new();
    let dash = || "—".to_string();
    let mut row = |label: &str, unit: &str, f: &dyn Fn(&RateNoise) -> String| {
        rows.push((
            label.to_string(),
            unit.to_string(),
            r.columns
                .iter()
                .map(|c| c.rate.as_ref().map(f).unwrap_or_else(dash))
                .collect(),
        ));
    };
    row("mean (bias)", "°/s", &|c| sig4(c.mean_deg_s));
    row("RMS about the mean", "°/s", &|c| sig4(c.rms_deg_s));
    row("paper level RMS/√(fs/2)", "°/s/√Hz", &|c| {
        sig4(c.paper_level_deg_s_rt_hz)
    });
    let band = format!(
        "density {}–{} Hz",
        sig4(r.settings.band_hz[0]),
        sig4(r.settings.band_hz[1])
    );
    row(&band, "°/s/√Hz", &|c| sig4(c.band_density_deg_s_rt_hz));
    rows.push((
        "static (detrended RMS / own white σ)".into(),
        String::new(),
        r.columns
            .iter()
            .map(|c| {
                c.static_check
                    .map(|s| {
                        format!(
                            "{} ({})",
                            if s.is_static { "yes" } else { "NO" },
                            format_sig(s.ratio, 3)
                        )
                    })
                    .unwrap_or_else(dash)
            })
            .collect(),
    ));
    type Get = fn(&Terms) -> &Option<TermOut>;
    let terms: [(&str, &str, Get); 6] = [
        ("angle random walk N", "°/√h", |t| {
            &t.angle_random_walk_deg_rt_h
        }),
        ("  as density √2·N", "°/s/√Hz", |t| {
            &t.white_density_deg_s_rt_hz
        }),
        ("bias instability B", "°/h", |t| &t.bias_instability_deg_h),
        ("rate random walk K", "°/h/√h", |t| {
            &t.rate_random_walk_deg_h_rt_h
        }),
        ("quantization Q", "µrad", |t| &t.quantization_urad),
        ("rate ramp R", "°/h²", |t| &t.rate_ramp_deg_h2),
    ];
    for (title, pick) in [
        ("IEEE-952 slope-line readings", 0usize),
        ("IEEE-952 weighted fit", 1usize),
    ] {
        let set = |c: &ColumnNoise| -> Option<Terms> {
            let g = c.rate.as_ref()?;
            if pick == 0 {
                g.slope_readings.clone()
            } else {
                g.fit.as_ref().map(|f| f.terms.clone())
            }
        };
        let sets: Vec<Option<Terms>> = r.columns.iter().map(set).collect();
        rows.push((
            title.to_string(),
            String::new(),
            sets.iter()
                .map(|t| {
                    if t.is_none() {
                        "absent".into()
                    } else {
                        String::new()
                    }
                })
                .collect(),
        ));
        for (label, unit, get) in terms {
            let term = |t: &Option<Terms>| -> Option<TermOut> { t.as_ref().and_then(|t| *get(t)) };
            if sets.iter().all(|t| term(t).is_none()) {
                continue;
            }
            rows.push((
                format!("  {label}"),
                unit.to_string(),
                sets.iter().map(|t| term_cell(&term(t))).collect(),
            ));
            if !label.starts_with(' ') {
                rows.push((
                    String::new(),
                    String::new(),
                    sets.iter().map(|t| tau_cell(&term(t))).collect(),
                ));
            }
        }
        if pick == 1 {
            rows.push((
                "  reduced χ²".into(),
                String::new(),
                r.columns
                    .iter()
                    .map(|c| {
                        c.rate
                            .as_ref()
                            .and_then(|g| g.fit.as_ref())
                            .map(|f| format_sig(f.reduced_chi2, 3))
                            .unwrap_or_else(dash)
                    })
                    .collect(),
            ));
            rows.push((
                "  model fits the curve".into(),
                String::new(),
                r.columns
                    .iter()
                    .map(|c| {
                        c.rate
                            .as_ref()
                            .and_then(|g| g.fit.as_ref())
                            .map(|f| if f.fits { "yes".into() } else { "NO".into() })
                            .unwrap_or_else(dash)
                    })
                    .collect(),
            ));
        }
    }
    rows.push((
        "slope vs fit".into(),
        String::new(),
        r.columns
            .iter()
            .map(|c| {
                let Some(g) = &c.rate else { return dash() };
                let bad: Vec<&str> = g
                    .comparison
                    .iter()
                    .filter(|t| t.agree == Some(false))
                    .map(|t| t.term)
                    .collect();
                let compared = g.comparison.iter().filter(|t| t.agree.is_some()).count();
                if compared == 0 {
                    "nothing to compare".into()
                } else if bad.is_empty() {
                    "agree".into()
                } else {
                    format!("{} disagree", bad.join(", "))
                }
            })
            .collect(),
    ));
    let filter_r = |c: &ColumnNoise| c.rate.as_ref().and_then(|g| g.filter_r.clone());
    rows.push((
        "Kalman R = (√2·N)²·fs/2".into(),
        "(°/s)²".into(),
        r.columns
            .iter()
            .map(|c| {
                filter_r(c)
                    .map(|f| format!("{} ({})", sig4(f.r_deg2_s2), f.from))
                    .unwrap_or_else(dash)
            })
            .collect(),
    ));
    rows.push((
        String::new(),
        "(rad/s)²".into(),
        r.columns
            .iter()
            .map(|c| filter_r(c).map(|f| sig4(f.r_rad2_s2)).unwrap_or_default())
            .collect(),
    ));

    rows
}

/// `gyroaid delay`: per signal and frequency the delay, phase and gain with their standard
/// errors, and the cross-correlation delays.
pub fn delay(r: &DelayResult) -> String {
    let mut s = format!(
        "Delay behind {} in {}: {} samples at {} Hz\n",
        r.reference,
        r.source,
        r.samples,
        format_sig(r.sample_rate_hz, 6)
    );
    if let Some(line) = reader_skips(&r.time_report) {
        s.push_str(&format!("{line}\n"));
    }
    if let Some(a) = &r.auto_frequency {
        s.push_str(&format!(
            "Dominant frequency of {}: {:.6} Hz (spectral peak {:.4} Hz, bins of {:.4} Hz)\n",
            r.reference, a.freq_hz, a.spectral_peak_hz, a.resolution_hz
        ));
    }
    let w = r
        .signals
        .iter()
        .map(|x| x.signal.chars().count())
        .chain([6])
        .max()
        .unwrap_or(6);
    s.push_str(&format!(
        "\n  {:<w$}  {:>10}  {:>18}  {:>10}  {:>18}\n",
        "signal", "f [Hz]", "delay [ms]", "phase [°]", "gain"
    ));
    for sig in &r.signals {
        for p in &sig.at {
            s.push_str(&format!(
                "  {:<w$}  {:>10}  {:>9.4} ± {:<6.4}  {:>10.3}  {:>8.5} ± {:<7.5}\n",
                sig.signal,
                format_sig(p.freq_hz, 6),
                p.delay_ms,
                p.delay_std_error_ms,
                p.phase_deg,
                p.gain,
                p.gain_std_error
            ));
        }
    }
    s.push('\n');
    for sig in &r.signals {
        s.push_str(&format!(
            "  {:<w$}  cross-correlation delay {:.4} ms (lags searched ± {:.1} ms)\n",
            sig.signal, sig.cross_correlation_delay_ms, sig.max_lag_ms
        ));
    }
    s.push_str(
        "\nPositive delay: the signal comes out later than the reference. ± are standard errors over whole-cycle segments.\n",
    );
    s
}

/// `gyroaid response`: per filter and path, the response at each frequency.
pub fn response(r: &Responses) -> String {
    let mut s = format!("Frequency response at {} Hz\n", r.sample_rate_hz);
    for f in &r.filters {
        s.push_str(&format!("\n{} (--filter {})", f.label, f.spec));
        if let Some(k) = f.steady_gain {
            s.push_str(&format!(
                "; steady-state gain K = {:.5}{}",
                k[0],
                f.crossover_hz
                    .map(|c| format!(", crossover −ln(1 − K)·fs/2π = {c:.2} Hz"))
                    .unwrap_or_default()
            ));
        }
        s.push('\n');
        if let Some(src) = &f.noise_source {
            s.push_str(&format!("  R, Q from {src}\n"));
        }
        for p in &f.paths {
            s.push_str(&format!("  {}: {}\n", p.path, p.description));
            s.push_str(&format!(
                "  {:>10} {:>10} {:>9} {:>10} {:>12} {:>12}\n",
                "f [Hz]", "gain", "gain [dB]", "phase [°]", "phase [ms]", "group [ms]"
            ));
            for pt in &p.points {
                s.push_str(&format!(
                    "  {:>10} {:>10.5} {:>9.3} {:>10.3} {:>12.4} {:>12.4}\n",
                    format_sig(pt.freq_hz, 4),
                    pt.gain,
                    pt.gain_db,
                    pt.phase_deg,
                    pt.phase_delay_ms,
                    pt.group_delay_ms
                ));
            }
        }
    }
    s.push_str("\nphase = phase delay −φ/(2πf); group = group delay −dφ/dω; positive numbers are delays.\n");
    s
}

/// `gyroaid stabilize`: per filter the loop's crossover and margin and the jitter, at the same
/// gain and at the highest crossover (first axis).
pub fn stabilize(r: &StabilizeReport) -> String {
    let mut s = format!(
        "Stabilization loop at {} Hz, jitter above {} Hz (µrad RMS, simulated), first axis\n\n",
        r.sample_rate_hz, r.jitter_highpass_hz
    );
    s.push_str(&format!(
        "  {:<46} {:>9} {:>7} {:>7} {:>8} {:>8} | {:>10} {:>7} {:>8}\n",
        "filter", "fc [Hz]", "PM [°]", "noise", "disturb", "total", "max fc", "noise", "disturb"
    ));
    for f in &r.filters {
        let Some(a) = f.axes.first() else { continue };
        let sim = a
            .same_gain
            .jitter_simulated
            .as_ref()
            .unwrap_or(&a.same_gain.jitter_predicted);
        let (mfc, mn, md) = match &a.max_crossover {
            Some(m) => {
                let j = m.jitter_simulated.as_ref().unwrap_or(&m.jitter_predicted);
                (
                    m.analytic.crossover_hz,
                    j.noise_jitter_rms_urad,
                    j.disturbance_jitter_rms_urad,
                )
            }
            None => (f64::NAN, f64::NAN, f64::NAN),
        };
        s.push_str(&format!(
            "  {:<46} {:>9.2} {:>7.1} {:>7.1} {:>8.1} {:>8.1} | {:>10.2} {:>7.1} {:>8.1}\n",
            f.label,
            a.same_gain.analytic.crossover_hz,
            a.same_gain.analytic.phase_margin_deg,
            sim.noise_jitter_rms_urad,
            sim.disturbance_jitter_rms_urad,
            sim.total_jitter_rms_urad,
            mfc,
            mn,
            md
        ));
    }
    s
}

/// `gyroaid reproduce`: the noise levels and leads beside the paper's; `out` is the folder
/// holding the report.
pub fn reproduce(r: &Reproduction, out: &Path) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "Reproduction of Lin et al. (2011) on platform `{}` ({} Hz)\n\n",
        r.platform, r.sample_rate_hz
    ));
    s.push_str("Zero-position test: noise level RMS/sqrt(fs/2), deg/s/sqrt(Hz)\n");
    s.push_str(&format!(
        "  {:<24} {:>10} {:>8} {:>9}  {}\n",
        "filter", "gyroaid", "paper", "vs raw", "reading of R, Q"
    ));
    for row in &r.zero_position.rows {
        s.push_str(&format!(
            "  {:<24} {:>10.5} {:>8} {:>8.0}%  {}\n",
            row.filter,
            row.level_deg_s_rt_hz,
            row.paper_deg_s_rt_hz
                .map(|p| format!("{p}"))
                .unwrap_or_default(),
            100.0 * row.ratio_to_raw,
            row.reading
        ));
    }
    s.push_str(
        "\nOpen-loop sine tests: lead of the Kalman output over the Butterworth output, ms\n",
    );
    s.push_str(&format!(
        "  {:>6}  {:>16} {:>9} {:>6}\n",
        "f [Hz]", "gyroaid", "analytic", "paper"
    ));
    for o in &r.open_loop {
        s.push_str(&format!(
            "  {:>6}  {:>8.2} ± {:<5.2} {:>9.2} {:>6}\n",
            o.freq_hz,
            o.kalman_lead_ms,
            o.kalman_lead_std_error_ms,
            o.analytic_lead_ms,
            o.paper_lead_ms.map(|p| format!("{p}")).unwrap_or_default()
        ));
    }
    s.push_str(&format!(
        "\nSteady-state gain K: {:.4} (physical), {:.4} (paper-literal)\n",
        r.kalman_gain_physical, r.kalman_gain_paper_literal
    ));
    s.push_str(&format!("Report: {}\n", out.join("report.html").display()));
    s
}

/// `gyroaid calibrate`: per triad the biases and scale errors, the gyro biases, and what was
/// written (`log` read, `out` and `report` written).
pub fn calibrate(cal: &Calibration, log: &str, out: &Path, report: Option<&Path>) -> String {
    let mut s = String::new();
    let fs = cal.sample_rate_hz;
    s.push_str(&format!(
        "Calibration from {}: {} still segments ({:.0} s still in all)\n\n",
        log,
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
    s.push_str(&format!("\nCalibrated platform file: {}\n", out.display()));
    if let Some(r) = report {
        s.push_str(&format!("Report: {}\n", r.display()));
    }
    s
}

/// `gyroaid array-eval`: per unit and axis the errors against the leave-one-out reference,
/// and the physics of the first axis's tuning.
pub fn array_eval(e: &ArrayEvaluation, log: &str) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "Leave-one-out evaluation of {} ({} samples at {} Hz): {} still segments ({} tuning / {} held-out samples), \
         {} moving samples, {} rows excluded (log flag or near full scale, ±{} samples)\n",
        log,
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
    s
}

/// The physics of one axis's tuning in one paragraph, with its numbers.
pub fn physics_sentence(e: &ArrayEvaluation, a: &AxisEval) -> String {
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

/// rad → deg.
fn deg(v: f64) -> f64 {
    v * DEG_PER_RAD
}

/// The header of [`optimum_rows`].
pub(crate) const OPTIMUM_HEADER: [&str; 8] = [
    "estimator",
    "level °/s/√Hz",
    "rate error M1 °/s",
    "2 Hz amplitude / delay",
    "15 Hz amplitude / delay",
    "15 Hz |D − 1|",
    "LOS jitter µrad",
    "fc at 45° Hz",
];

/// The comparison against the optimum as rows of cells, each metric beside its ratio to the
/// causal optimum's (`×1.04`); shared by the terminal and the report.
pub(crate) fn optimum_rows(
    c: &gyroaid_analysis::optimal::comparison::Comparison,
) -> Vec<[String; 8]> {
    use gyroaid_core::units::DEG_PER_RAD;
    c.rows
        .iter()
        .map(|r| {
            let m = &r.metrics;
            let sine = |i: usize| {
                m.sines
                    .get(i)
                    .map(|s| {
                        format!(
                            "{:+.3} % / {:.4} ms",
                            s.amplitude_error * 100.0,
                            s.delay_s * 1e3
                        )
                    })
                    .unwrap_or_else(|| "—".into())
            };
            let with = |v: Option<f64>, ratio: Option<f64>, d: usize| match (v, ratio) {
                (Some(v), Some(x)) => format!("{v:.d$} (×{x:.2})"),
                (Some(v), None) => format!("{v:.d$}"),
                _ => "—".into(),
            };
            [
                m.label.clone(),
                with(
                    Some(m.static_level_rad_s_rt_hz * DEG_PER_RAD),
                    Some(r.static_level_vs_optimum),
                    6,
                ),
                with(
                    Some(m.rate_error_rms_rad_s * DEG_PER_RAD),
                    Some(r.rate_error_vs_optimum),
                    5,
                ),
                sine(0),
                sine(1),
                m.sines
                    .get(1)
                    .map(|s| format!("{:.2} %", s.vector_error * 100.0))
                    .unwrap_or_else(|| "—".into()),
                with(m.los_noise_jitter_urad, r.los_jitter_vs_optimum, 2),
                with(m.crossover_hz, r.crossover_vs_optimum, 1),
            ]
        })
        .collect()
}

/// The robustness lines: rate error under M1 with the bandwidths mis-stated.
pub(crate) fn robustness_rows(
    c: &gyroaid_analysis::optimal::comparison::Comparison,
) -> Vec<[String; 4]> {
    use gyroaid_core::units::DEG_PER_RAD;
    c.robustness
        .iter()
        .map(|r| {
            [
                format!("×{}", r.gyro_bandwidth_ratio),
                format!("×{}", r.accel_bandwidth_ratio),
                format!("{:.4}", r.model_rate_error_rms_rad_s * DEG_PER_RAD),
                format!("{:.4}", r.paper_rate_error_rms_rad_s * DEG_PER_RAD),
            ]
        })
        .collect()
}

/// The paper's Fig. 10 question — does the accelerometer-aided filter make the line of sight
/// steadier than the raw gyro? — answered from the loop comparison for the paper's filter and
/// the model filters (first axis, same loop gain and at the highest 45° crossover).
pub(crate) fn fig10_answer(stab: &gyroaid_analysis::stabilize::StabilizeReport) -> Vec<String> {
    let find = |pred: &dyn Fn(&str) -> bool| {
        stab.filters
            .iter()
            .find(|f| pred(&f.label))
            .and_then(|f| f.axes.first())
    };
    let Some(raw) = find(&|l| l == "raw gyro") else {
        return Vec::new();
    };
    let total = |a: &gyroaid_analysis::stabilize::FilterAxisResult| {
        let j = |p: &gyroaid_analysis::stabilize::OperatingPoint| {
            p.jitter_simulated.unwrap_or(p.jitter_predicted)
        };
        (
            j(&a.same_gain),
            a.max_crossover
                .as_ref()
                .map(|p| (p.analytic.crossover_hz, j(p))),
        )
    };
    let (raw_same, raw_max) = total(raw);
    let mut lines = Vec::new();
    for (label, name) in [
        ("Kalman, CF-1 class accelerometers", "the paper's filter"),
        (
            "model filter, objective los",
            "the model filter (objective los)",
        ),
        (
            "model filter, objective rate",
            "the model filter (objective rate)",
        ),
    ] {
        let Some(a) = find(&|l| l == label) else {
            continue;
        };
        let (same, max) = total(a);
        let mut line = format!(
            "{name}: noise jitter at the same loop gain {:.1} µrad vs the raw gyro's {:.1} ({})",
            same.noise_jitter_rms_urad,
            raw_same.noise_jitter_rms_urad,
            if same.noise_jitter_rms_urad <= raw_same.noise_jitter_rms_urad {
                "steadier"
            } else {
                "worse"
            }
        );
        if let (Some((fc, j)), Some((raw_fc, raw_j))) = (&max, &raw_max) {
            line.push_str(&format!(
                "; at its highest 45° crossover {fc:.1} Hz (raw gyro {raw_fc:.1} Hz) total jitter {:.1} µrad vs {:.1}",
                j.total_jitter_rms_urad, raw_j.total_jitter_rms_urad
            ));
        }
        lines.push(line);
    }
    lines
}

/// `gyroaid reproduce`'s comparison against the optimum and the Fig. 10 answer.
pub fn optimum(
    c: &gyroaid_analysis::optimal::comparison::Comparison,
    stab: &gyroaid_analysis::stabilize::StabilizeReport,
) -> String {
    let rows = optimum_rows(c);
    let mut widths: Vec<usize> = OPTIMUM_HEADER.iter().map(|h| h.chars().count()).collect();
    for r in &rows {
        for (w, cell) in widths.iter_mut().zip(r) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let line = |cells: Vec<&str>| {
        let mut s = String::from(" ");
        for (c, w) in cells.iter().zip(&widths) {
            let pad = w - c.chars().count();
            s.push_str(&format!(" {c}{}", " ".repeat(pad)));
        }
        s.trim_end().to_string() + "\n"
    };
    let mut s = format!(
        "\nEvery filter against the causal optimum, axis {} (analytic; ×: the ratio to the optimum's value)\n",
        c.axis
    );
    s.push_str(&line(OPTIMUM_HEADER.to_vec()));
    for r in &rows {
        s.push_str(&line(r.iter().map(String::as_str).collect()));
    }
    s.push_str("\nBandwidths mis-stated (real / stated), rate error under M1, °/s:\n");
    s.push_str("  gyro   accel  model filter  paper's filter\n");
    for r in robustness_rows(c) {
        s.push_str(&format!(
            "  {:<6} {:<6} {:<13} {}\n",
            r[0], r[1], r[2], r[3]
        ));
    }
    let answer = fig10_answer(stab);
    if !answer.is_empty() {
        s.push_str("\nFig. 10 (LOS jitter, simulated loop):\n");
        for a in answer {
            s.push_str(&format!("  {a}\n"));
        }
    }
    s
}
