//! `gyroaid tune`: the Kalman filter's `R` and `Q` for a platform from a static log.
//!
//! For each platform axis:
//!
//! - **R**, the variance of one gyro sample, is the variance of the gyro record after removing
//!   its least-squares straight line (the bias and a slow drift are not noise). A second
//!   estimate comes from the Welch density `N` (periodic Hann, 50 % overlap, mean over
//!   1 Hz … fs/4), `R = N² · fs/2`, which equals the first for white noise; a large difference
//!   says the noise is not white (a band-limited gyro, or motion in the record).
//! - **Q**, the variance of one sample of the measured angular acceleration, is the variance
//!   (after the same detrend) of the angular acceleration the array solver makes from the
//!   log's accelerometer columns (centripetal term from the gyros). When the log has no
//!   accelerometer columns, or the platform no accelerometers, `Q` comes from the specs.
//! - From `R`, `Q` and `T = 1/fs`: the steady-state gain `K` of the scalar Riccati equation
//!   (`P⁻ = (q + √(q² + 4qR))/2`, `q = T²Q`, `K = P⁻/(P⁻ + R)`), the crossover
//!   `−ln(1 − K)/(2πT)` and the output's white-noise level
//!   `σ² = R K/(2 − K) + (1 − K)² T² Q / (1 − (1 − K)²)` as `σ/√(fs/2)`.
//!
//! It prints these beside the values the platform's specifications give, and a `[filter]`
//! table with `noise_source = "explicit"` to paste into the platform file (`--out FILE.toml`
//! writes it). Units at the edges: (°/s)² and (°/s²)².

use std::path::PathBuf;

use gyroaid_analysis::levels;
use gyroaid_analysis::platform::Platform;
use gyroaid_analysis::psd::{self, WelchConfig};
use gyroaid_analysis::rate_filter;
use gyroaid_analysis::reproduce::closed_form_sigma;
use gyroaid_core::Axis;
use gyroaid_core::filter::crossover_hz;
use gyroaid_core::kalman::steady_state;
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG};
use serde::Serialize;

use super::Context;
use super::filter::{LogArgs, accel_requests, gyro_requests, platform_at_rate, read_log};
use super::simulate::{OutputFiles, load_platform};
use crate::io::exit::UsageError;
use crate::io::{Input, InputError, TimeReport};

/// Flags of `gyroaid tune`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A static log (CSV as in docs/cli.md; `-` for standard input).
    #[arg(value_name = "STATIC_LOG")]
    pub log: String,
    /// The platform file naming the log's columns and giving the specs compared with; default:
    /// the built-in platform.
    #[arg(long, value_name = "FILE")]
    pub platform: Option<PathBuf>,
    /// Also write the `[filter]` TOML table to this file (atomically).
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
    /// How the log is read.
    #[command(flatten)]
    pub read: LogArgs,
}

/// `R` and `Q` of one axis, measured and from the specs, with what they give.
#[derive(Debug, Clone, Serialize)]
pub struct AxisTune {
    /// The axis.
    pub axis: Axis,
    /// The gyro column read.
    pub gyro_column: String,
    /// Mean of the gyro record (its bias), °/s.
    pub gyro_mean_deg_s: f64,
    /// `R` from the detrended variance, (°/s)².
    pub r_deg2_s2: f64,
    /// `R` from the Welch density, `N²·fs/2`, (°/s)².
    pub r_welch_deg2_s2: f64,
    /// The gyro's white density `N` over 1 Hz … fs/4, °/s/√Hz.
    pub gyro_density_deg_s_rt_hz: f64,
    /// `Q` (from the accelerometers, or the specs: see `q_source`), (°/s²)².
    pub q_deg2_s4: f64,
    /// `R` from the platform's specifications at the log's rate, (°/s)².
    pub spec_r_deg2_s2: Option<f64>,
    /// `Q` from the specifications, (°/s²)².
    pub spec_q_deg2_s4: Option<f64>,
    /// Measured `R` over the spec `R`.
    pub r_ratio_to_spec: Option<f64>,
    /// Measured `Q` over the spec `Q`.
    pub q_ratio_to_spec: Option<f64>,
    /// Steady-state gain with the measured `R`, `Q`.
    pub steady_gain: f64,
    /// Crossover, Hz.
    pub crossover_hz: f64,
    /// The Kalman output's white-noise level `σ/√(fs/2)`, °/s/√Hz.
    pub predicted_level_deg_s_rt_hz: f64,
    /// Steady-state gain with the spec `R`, `Q`.
    pub spec_steady_gain: Option<f64>,
    /// Crossover with the spec values, Hz.
    pub spec_crossover_hz: Option<f64>,
}

/// The result of `tune` (the `--json` output).
#[derive(Debug, Clone, Serialize)]
pub struct TuneResult {
    /// The log.
    pub input: String,
    /// The platform's name.
    pub platform: String,
    /// The log's sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Samples used.
    pub samples: usize,
    /// Duration of the log, s.
    pub duration_s: f64,
    /// What the time check found.
    pub time_report: TimeReport,
    /// Where `Q` came from: `"accelerometers"` or `"specs"`.
    pub q_source: String,
    /// Per axis.
    pub axes: Vec<AxisTune>,
    /// The `[filter]` table to paste into the platform file (mean over the axes).
    pub filter_toml: String,
    /// Warnings and remarks.
    pub notes: Vec<String>,
}

/// Residuals of `x` about its least-squares straight line over the sample index; non-finite
/// samples are skipped (and left out of the result).
pub fn detrended(x: &[f64]) -> Vec<f64> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(i, v)| (i as f64, *v))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return pts.iter().map(|_| 0.0).collect();
    }
    let (mi, mv) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), (i, v)| (a + i / n, b + v / n));
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, v) in &pts {
        sxy += (i - mi) * (v - mv);
        sxx += (i - mi) * (i - mi);
    }
    let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    pts.iter().map(|(i, v)| v - mv - slope * (i - mi)).collect()
}

/// Population variance of residuals (mean already removed).
fn variance(resid: &[f64]) -> f64 {
    resid.iter().map(|v| v * v).sum::<f64>() / resid.len().max(1) as f64
}

/// Welch density of `x` (rad/s) over 1 Hz … fs/4, rad/s/√Hz.
fn white_density(x: &[f64], fs: f64) -> anyhow::Result<f64> {
    let nperseg = ((fs * 4.0) as usize)
        .next_power_of_two()
        .min((x.len() / 4).next_power_of_two())
        .max(16)
        .min(x.len());
    let cfg = WelchConfig {
        nperseg: Some(nperseg),
        ..WelchConfig::default()
    };
    let spec = psd::welch(x, fs, &cfg, &gyroaid_analysis::progress::NoProgress)?;
    let lo = (1.0f64).max(2.0 * spec.resolution_hz());
    Ok(levels::band_density(&spec, lo, fs / 4.0)?)
}

/// Steady gain, crossover (Hz) and output σ (rad/s) for physical `R`, `Q` at `fs`.
pub fn steady(r: f64, q: f64, fs: f64) -> (f64, f64, f64) {
    let t = 1.0 / fs;
    let (_, k) = steady_state(t * t * q, r);
    let fc = crossover_hz(k, fs);
    (k, fc, closed_form_sigma(r, q, k, t))
}

/// Measures `R` and `Q` of every platform axis from the static log `input`.
pub fn tune_log(
    platform: &Platform,
    input: &Input,
    read: &LogArgs,
    ctx: &Context,
) -> anyhow::Result<TuneResult> {
    let gyros = gyro_requests(platform)?;
    let accels = accel_requests(platform)?;
    let mut notes = Vec::new();
    let mut requests: Vec<_> = gyros.iter().map(|(_, r)| r.clone()).collect();
    requests.extend(accels.iter().cloned());
    let (table, with_accels) = match read_log(input, &requests, platform, read, ctx) {
        Ok(t) => (t, !accels.is_empty()),
        Err(e) => {
            // No accelerometer columns in the log: Q from the specs.
            let missing_accel = e.downcast_ref::<InputError>().is_some_and(|ie| match ie {
                InputError::MissingColumn { requested, .. } => {
                    accels.iter().any(|a| &a.spec == requested)
                }
                _ => false,
            });
            if !missing_accel {
                return Err(e);
            }
            notes.push(
                "the log has no accelerometer columns (or not all of them): Q is taken from the specifications"
                    .into(),
            );
            let only_gyros: Vec<_> = gyros.iter().map(|(_, r)| r.clone()).collect();
            (read_log(input, &only_gyros, platform, read, ctx)?, false)
        }
    };
    if accels.is_empty() {
        notes.push(
            "the platform has no accelerometers: Q is taken from the specifications (none there either: Q = 0)"
                .into(),
        );
    }
    let fs = table.sample_rate_hz;
    let (platform, rate_note) = platform_at_rate(platform, fs);
    notes.extend(rate_note);
    let spec = rate_filter::spec_noise(&platform).ok();

    let gyro_cols: Vec<(Axis, &[f64])> = gyros
        .iter()
        .map(|(axis, r)| (*axis, table.values(&r.name).unwrap_or(&[])))
        .collect();
    let alpha = if with_accels {
        let acc: Vec<&[f64]> = accels
            .iter()
            .map(|r| table.values(&r.name).unwrap_or(&[]))
            .collect();
        Some(
            rate_filter::angular_acceleration(&platform, &acc, &gyro_cols)
                .map_err(|e| UsageError(format!("platform `{}`: {e}", platform.name)))?,
        )
    } else {
        None
    };

    let d2 = DEG_PER_RAD * DEG_PER_RAD;
    let mut axes = Vec::new();
    for (axis, gyro) in &gyro_cols {
        let resid = detrended(gyro);
        let r = variance(&resid);
        let finite: Vec<f64> = gyro.iter().copied().filter(|v| v.is_finite()).collect();
        let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
        let density = white_density(&resid, fs).map_err(|e| {
            UsageError(format!(
                "{}: too short for a noise density estimate at {fs} Hz ({} samples): {e}",
                input.display_name(),
                resid.len()
            ))
        })?;
        let spec_axis = spec
            .as_ref()
            .and_then(|s| s.iter().find(|n| n.axis == *axis));
        let q = match &alpha {
            Some(alpha) => {
                let a = alpha
                    .iter()
                    .find(|(a, _)| a == axis)
                    .map(|(_, v)| v.as_slice())
                    .unwrap_or(&[]);
                variance(&detrended(a))
            }
            None => spec_axis.map(|s| s.q_rad2_s4).unwrap_or(0.0),
        };
        let (k, fc, sigma) = steady(r, q, fs);
        let spec_kfc = spec_axis.map(|s| steady(s.r_rad2_s2, s.q_rad2_s4, fs));
        if let Some(s) = spec_axis {
            if r > 10.0 * s.r_rad2_s2 {
                notes.push(format!(
                    "axis {axis}: the gyro varies {:.0} times more than its specified noise; is the log static?",
                    r / s.r_rad2_s2
                ));
            }
        }
        axes.push(AxisTune {
            axis: *axis,
            gyro_column: gyros
                .iter()
                .find(|(a, _)| a == axis)
                .map(|(_, r)| r.spec.clone())
                .unwrap_or_default(),
            gyro_mean_deg_s: mean * DEG_PER_RAD,
            r_deg2_s2: r * d2,
            r_welch_deg2_s2: density * density * fs / 2.0 * d2,
            gyro_density_deg_s_rt_hz: density * DEG_PER_RAD,
            q_deg2_s4: q * d2,
            spec_r_deg2_s2: spec_axis.map(|s| s.r_rad2_s2 * d2),
            spec_q_deg2_s4: spec_axis.map(|s| s.q_rad2_s4 * d2),
            r_ratio_to_spec: spec_axis.map(|s| r / s.r_rad2_s2),
            q_ratio_to_spec: spec_axis
                .filter(|s| s.q_rad2_s4 > 0.0)
                .map(|s| q / s.q_rad2_s4),
            steady_gain: k,
            crossover_hz: fc,
            predicted_level_deg_s_rt_hz: sigma / (fs / 2.0).sqrt() * DEG_PER_RAD,
            spec_steady_gain: spec_kfc.map(|v| v.0),
            spec_crossover_hz: spec_kfc.map(|v| v.1),
        });
    }
    let filter_toml = filter_snippet(&axes, &input.display_name(), fs);
    Ok(TuneResult {
        input: input.display_name(),
        platform: platform.name.clone(),
        sample_rate_hz: fs,
        samples: table.len(),
        duration_s: table.duration_s(),
        time_report: table.time_report.clone(),
        q_source: if with_accels {
            "accelerometers".into()
        } else {
            "specs".into()
        },
        axes,
        filter_toml,
        notes,
    })
}

/// The `[filter]` table: the mean `R` and `Q` over the axes (the platform file has one pair),
/// with the per-axis values as comments.
fn filter_snippet(axes: &[AxisTune], source: &str, fs: f64) -> String {
    let n = axes.len().max(1) as f64;
    let r = axes.iter().map(|a| a.r_deg2_s2).sum::<f64>() / n;
    let q = axes.iter().map(|a| a.q_deg2_s4).sum::<f64>() / n;
    let (k, fc, _) = steady(
        r * RAD_PER_DEG * RAD_PER_DEG,
        q * RAD_PER_DEG * RAD_PER_DEG,
        fs,
    );
    let mut s = format!("# From `gyroaid tune {source}` at {fs} Hz");
    for a in axes {
        s.push_str(&format!(
            "\n# axis {}: R = {:.6e} (deg/s)^2, Q = {:.6e} (deg/s^2)^2",
            a.axis, a.r_deg2_s2, a.q_deg2_s4
        ));
    }
    s.push_str(&format!(
        "\n# steady-state gain K = {k:.5}, crossover {fc:.2} Hz\n[filter]\nkind = \"kalman\"\nnoise_source = \"explicit\"\nr_deg2_s2 = {}\nq_deg2_s4 = {}\n",
        toml_float(r),
        toml_float(q)
    ));
    s
}

/// A float as TOML writes it (always with a fraction or an exponent), 7 significant digits.
fn toml_float(v: f64) -> String {
    let s = format!("{v:.6e}");
    let parsed: f64 = s.parse().unwrap_or(v);
    let d = format!("{parsed:?}");
    if d.contains(['.', 'e', 'E']) {
        d
    } else {
        format!("{d}.0")
    }
}

/// Runs `tune`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let platform = load_platform(args.platform.as_deref())?;
    let input = Input::from_arg(&args.log);
    let result = tune_log(&platform, &input, &args.read, ctx)?;
    if let Some(out) = &args.out {
        let mut files = OutputFiles::new();
        let text = result.filter_toml.clone();
        files.write(out, |w| w.write_all(text.as_bytes()))?;
        files.commit()?;
    }
    if ctx.json {
        crate::io::json::print_json(&result)?;
    } else {
        print_text(&result);
    }
    if let Some(out) = &args.out {
        ctx.say(&format!("wrote the [filter] table to {}", out.display()));
    }
    Ok(())
}

fn print_text(r: &TuneResult) {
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
    print!("{s}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detrend_removes_a_line_exactly() {
        let x: Vec<f64> = (0..100)
            .map(|i| 3.0 + 0.5 * i as f64 + if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let r = detrended(&x);
        // ±1 alternating about a line: the residual variance is 1 up to the small tilt the
        // alternation itself has over an even count.
        assert!((variance(&r) - 1.0).abs() < 1e-3, "{}", variance(&r));
    }

    #[test]
    fn steady_state_matches_the_design_note() {
        // docs/design.md §1: the paper-literal numbers per step give K ≈ 0.088. With physical
        // inputs chosen so that T²Q = 0.3 and R = 35, the same gain follows.
        let fs = 800.0;
        let (k, fc, _) = steady(35.0, 0.3 * fs * fs, fs);
        assert!((k - 0.0884).abs() < 5e-4, "{k}");
        assert!((fc - 11.8).abs() < 0.5, "{fc}");
    }

    #[test]
    fn snippet_is_a_valid_filter_table() {
        let a = AxisTune {
            axis: Axis::X,
            gyro_column: "gyro_x".into(),
            gyro_mean_deg_s: 0.0,
            r_deg2_s2: 0.01,
            r_welch_deg2_s2: 0.01,
            gyro_density_deg_s_rt_hz: 0.005,
            q_deg2_s4: 57.0,
            spec_r_deg2_s2: None,
            spec_q_deg2_s4: None,
            r_ratio_to_spec: None,
            q_ratio_to_spec: None,
            steady_gain: 0.0,
            crossover_hz: 0.0,
            predicted_level_deg_s_rt_hz: 0.0,
            spec_steady_gain: None,
            spec_crossover_hz: None,
        };
        let s = filter_snippet(&[a], "log.csv", 800.0);
        let v: toml::Value = toml::from_str(&s).unwrap();
        let f = &v["filter"];
        assert_eq!(f["noise_source"].as_str(), Some("explicit"));
        assert_eq!(f["r_deg2_s2"].as_float(), Some(0.01));
        assert_eq!(f["q_deg2_s4"].as_float(), Some(57.0));
    }
}
