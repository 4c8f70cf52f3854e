//! The terminal text of every command: the tables and summaries printed on standard output
//! (or, when the data go there, on standard error), from the result models only.

use super::results::{FilterResult, TuneResult};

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
    if let Some(a) = &r.acceleration_source {
        s.push_str(&format!("angular acceleration: {a}\n"));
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

/// `gyroaid tune`: `R` and `Q` per axis beside the specs, the whiteness check, the notes and
/// the `[filter]` table to paste.
pub fn tune(r: &TuneResult) -> String {
    let mut s = format!(
        "R and Q from {} ({} samples, {:.1} s at {} Hz; Q from the {}), platform `{}`\n\n",
        r.input, r.samples, r.duration_s, r.sample_rate_hz, r.q_source, r.platform
    );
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
            "  {:<5} {:>12.5e} {:>12} {:>7} {:>12.5e} {:>12} {:>7} {:>9.5} {:>9} {:>10.2} {:>12.5}\n",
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
            a.predicted_level_deg_s_rt_hz,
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
