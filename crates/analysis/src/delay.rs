//! Delay and gain between two signals, measured from the data.
//!
//! Flight-controller and servo users ask for "one number for the total filter delay". At a
//! known frequency `f` it is measured here by a least-squares sine fit of both signals,
//!
//! ```text
//! x(t) ≈ a cos(2πft) + b sin(2πft) + c + d·t          (amplitude √(a² + b²), phase atan2(−b, a))
//! ```
//!
//! so that `x(t) = A cos(2πft + φ) + …`. The delay of `y` behind `x` is `(φ_x − φ_y) / (2πf)`,
//! wrapped to half a period either side of zero (positive: `y` lags `x`), and the gain is
//! `A_y / A_x`. The uncertainty is the standard error over whole-cycle segments: the record is
//! cut into `segments` pieces of whole periods, each fitted on its own, and the spread of the
//! per-segment delays divided by `√segments` is reported (robust to coloured noise, unlike the
//! formal least-squares covariance).
//!
//! For broadband signals [`cross_correlation_delay`] gives the lag of the cross-correlation
//! peak, refined by a parabola through the three samples around it.
//!
//! [`measure`] does both for several signals behind one reference, at given frequencies or at
//! the reference's dominant frequency ([`dominant_frequency`]: the Welch peak, interpolated,
//! refined by maximizing the fitted sine's amplitude), as one result model
//! ([`DelayMeasurement`], delays in ms).

use serde::Serialize;

/// What went wrong measuring a delay.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DelayError {
    /// The two signals differ in length.
    #[error("the two signals have different lengths ({0} and {1} samples)")]
    LengthMismatch(usize, usize),
    /// A parameter is out of range.
    #[error("`{parameter}` = {value} is out of range: {allowed}")]
    OutOfRange {
        /// The parameter.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
    /// The record holds too few periods of the frequency for the requested segments.
    #[error(
        "{freq_hz} Hz needs at least {needed} whole periods for {segments} segments; the record holds {have:.1}"
    )]
    TooShort {
        /// The frequency, Hz.
        freq_hz: f64,
        /// Periods needed.
        needed: usize,
        /// Periods in the record.
        have: f64,
        /// Segments asked for.
        segments: usize,
    },
    /// The reference signal has no component at the frequency (zero amplitude or NaN data).
    #[error("the signal has no measurable component at {freq_hz} Hz")]
    NoSignal {
        /// The frequency, Hz.
        freq_hz: f64,
    },
}

/// A sine fitted at a known frequency.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SineFit {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Amplitude, in the signal's unit.
    pub amplitude: f64,
    /// Phase φ of `A cos(2πft + φ)`, rad, t = 0 at the first sample.
    pub phase_rad: f64,
    /// Mean (offset) of the signal, in its unit.
    pub offset: f64,
    /// RMS of what the fit leaves, in the signal's unit.
    pub residual_rms: f64,
}

/// Delay and gain of `y` relative to `x` at one frequency.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DelayAtFrequency {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Delay of `y` behind `x`, s (negative: `y` leads).
    pub delay_s: f64,
    /// Standard error of the delay over the segments, s.
    pub delay_std_error_s: f64,
    /// Phase of `y` relative to `x`, deg (negative: `y` lags).
    pub phase_deg: f64,
    /// Amplitude ratio `A_y / A_x`.
    pub gain: f64,
    /// Standard error of the gain over the segments.
    pub gain_std_error: f64,
    /// Number of whole-cycle segments used for the uncertainty.
    pub segments: usize,
}

/// Fits `a cos + b sin + c + d t` at `freq_hz` to `x` sampled at `sample_rate_hz`, starting at
/// sample `start` (the time origin stays at sample 0).
fn fit(x: &[f64], start: usize, sample_rate_hz: f64, freq_hz: f64) -> Option<SineFit> {
    let n = x.len();
    if n < 5 {
        return None;
    }
    let w = std::f64::consts::TAU * freq_hz / sample_rate_hz;
    // Normal equations of the 4-parameter model, with t centred for conditioning.
    let mid = (n as f64 - 1.0) / 2.0;
    let mut ata = [[0.0f64; 4]; 4];
    let mut atb = [0.0f64; 4];
    for (i, &v) in x.iter().enumerate() {
        if !v.is_finite() {
            continue;
        }
        let k = (start + i) as f64;
        let row = [
            (w * k).cos(),
            (w * k).sin(),
            1.0,
            (i as f64 - mid) / n as f64,
        ];
        for r in 0..4 {
            atb[r] += row[r] * v;
            for c in r..4 {
                ata[r][c] += row[r] * row[c];
            }
        }
    }
    for r in 0..4 {
        for c in 0..r {
            ata[r][c] = ata[c][r];
        }
    }
    let p = solve4(ata, atb)?;
    let mut ss = 0.0;
    let mut count = 0usize;
    for (i, &v) in x.iter().enumerate() {
        if !v.is_finite() {
            continue;
        }
        let k = (start + i) as f64;
        let model =
            p[0] * (w * k).cos() + p[1] * (w * k).sin() + p[2] + p[3] * (i as f64 - mid) / n as f64;
        ss += (v - model) * (v - model);
        count += 1;
    }
    Some(SineFit {
        freq_hz,
        amplitude: p[0].hypot(p[1]),
        phase_rad: (-p[1]).atan2(p[0]),
        offset: p[2],
        residual_rms: (ss / count.max(1) as f64).sqrt(),
    })
}

/// Gaussian elimination with partial pivoting on a 4×4 system.
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    for col in 0..4 {
        let pivot = (col..4).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..4 {
            let f = a[row][col] / a[col][col];
            for k in col..4 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for row in (0..4).rev() {
        let mut s = b[row];
        for k in row + 1..4 {
            s -= a[row][k] * x[k];
        }
        x[row] = s / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Fits a sine of known frequency to a whole signal (module docs).
pub fn sine_fit(x: &[f64], sample_rate_hz: f64, freq_hz: f64) -> Result<SineFit, DelayError> {
    check_rates(sample_rate_hz, freq_hz)?;
    fit(x, 0, sample_rate_hz, freq_hz).ok_or(DelayError::NoSignal { freq_hz })
}

fn check_rates(sample_rate_hz: f64, freq_hz: f64) -> Result<(), DelayError> {
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(DelayError::OutOfRange {
            parameter: "sample_rate_hz",
            value: sample_rate_hz,
            allowed: "finite and > 0",
        });
    }
    if !(freq_hz.is_finite() && freq_hz > 0.0 && freq_hz < sample_rate_hz / 2.0) {
        return Err(DelayError::OutOfRange {
            parameter: "freq_hz",
            value: freq_hz,
            allowed: "0 < f < sample_rate_hz / 2",
        });
    }
    Ok(())
}

fn wrap_phase(p: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut v = p % tau;
    if v > std::f64::consts::PI {
        v -= tau;
    } else if v <= -std::f64::consts::PI {
        v += tau;
    }
    v
}

/// Delay and gain of `y` relative to `x` at `freq_hz`, with the standard error over `segments`
/// whole-cycle segments (at least 2; 8 is a good default).
pub fn delay_at(
    x: &[f64],
    y: &[f64],
    sample_rate_hz: f64,
    freq_hz: f64,
    segments: usize,
) -> Result<DelayAtFrequency, DelayError> {
    if x.len() != y.len() {
        return Err(DelayError::LengthMismatch(x.len(), y.len()));
    }
    check_rates(sample_rate_hz, freq_hz)?;
    if segments < 2 {
        return Err(DelayError::OutOfRange {
            parameter: "segments",
            value: segments as f64,
            allowed: "at least 2",
        });
    }
    let period_samples = sample_rate_hz / freq_hz;
    let periods = x.len() as f64 / period_samples;
    let per_segment = (periods / segments as f64).floor() as usize;
    if per_segment < 1 {
        return Err(DelayError::TooShort {
            freq_hz,
            needed: segments,
            have: periods,
            segments,
        });
    }
    let measure = |start: usize, end: usize| -> Result<(f64, f64), DelayError> {
        let fx = fit(&x[start..end], start, sample_rate_hz, freq_hz)
            .ok_or(DelayError::NoSignal { freq_hz })?;
        let fy = fit(&y[start..end], start, sample_rate_hz, freq_hz)
            .ok_or(DelayError::NoSignal { freq_hz })?;
        if fx.amplitude <= 0.0 || !fx.amplitude.is_finite() {
            return Err(DelayError::NoSignal { freq_hz });
        }
        let dphi = wrap_phase(fx.phase_rad - fy.phase_rad);
        Ok((
            dphi / (std::f64::consts::TAU * freq_hz),
            fy.amplitude / fx.amplitude,
        ))
    };
    let (delay_s, gain) = measure(0, x.len())?;
    let seg_len = (per_segment as f64 * period_samples).round() as usize;
    let mut delays = Vec::with_capacity(segments);
    let mut gains = Vec::with_capacity(segments);
    for s in 0..segments {
        let start = s * seg_len;
        let end = (start + seg_len).min(x.len());
        let (d, g) = measure(start, end)?;
        // Keep each segment on the same branch as the whole-record delay.
        let period = 1.0 / freq_hz;
        let d = d - ((d - delay_s) / period).round() * period;
        delays.push(d);
        gains.push(g);
    }
    let std_error = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (v.len() as f64 - 1.0);
        (var / v.len() as f64).sqrt()
    };
    Ok(DelayAtFrequency {
        freq_hz,
        delay_s,
        delay_std_error_s: std_error(&delays),
        phase_deg: -delay_s * freq_hz * 360.0,
        gain,
        gain_std_error: std_error(&gains),
        segments,
    })
}

/// The lag of `y` behind `x` that maximizes their cross-correlation, s, searched over
/// `±max_lag_s`, refined by parabolic interpolation (sub-sample). Means are removed first.
pub fn cross_correlation_delay(
    x: &[f64],
    y: &[f64],
    sample_rate_hz: f64,
    max_lag_s: f64,
) -> Result<f64, DelayError> {
    check_lag_inputs(x, y, max_lag_s)?;
    let n = x.len();
    let max_lag = ((max_lag_s * sample_rate_hz).ceil() as usize).min(n.saturating_sub(2));
    if max_lag == 0 {
        return Err(DelayError::OutOfRange {
            parameter: "max_lag_s",
            value: max_lag_s,
            allowed: "at least one sample and shorter than the record",
        });
    }
    let mx = x.iter().sum::<f64>() / n as f64;
    let my = y.iter().sum::<f64>() / n as f64;
    let corr = |lag: isize| -> f64 {
        let mut s = 0.0;
        for i in 0..n {
            let j = i as isize + lag;
            if j >= 0 && (j as usize) < n {
                s += (x[i] - mx) * (y[j as usize] - my);
            }
        }
        // The biased estimator (divided by n, not n − |lag|): the unbiased one tilts the broad
        // peak of a slow signal on a short record toward longer lags.
        s / n as f64
    };
    let values: Vec<f64> = (-(max_lag as isize)..=max_lag as isize).map(corr).collect();
    Ok((parabolic_peak(&values)? - max_lag as f64) / sample_rate_hz)
}

/// The lag of `y` behind `x` over the samples `start..end` of both, s: the cross-correlation
/// of `x[start..end]` with `y` shifted by every lag within `± max_lag_s`, in "valid" mode —
/// every lag sums over the same samples (the window shrunk at a record edge so that the
/// shifted `y` stays inside the record), so, unlike a biased or unbiased estimate over one
/// window, no lag is favoured by how many products it has. Means over the window are
/// removed; the peak is refined by a parabola. For a slow signal through a low-pass this is the
/// filter's low-frequency group delay. Every sample used must be finite.
pub fn window_cross_correlation_delay(
    x: &[f64],
    y: &[f64],
    start: usize,
    end: usize,
    sample_rate_hz: f64,
    max_lag_s: f64,
) -> Result<f64, DelayError> {
    check_lag_inputs(x, y, max_lag_s)?;
    let n = x.len();
    let lag = (max_lag_s * sample_rate_hz).ceil() as usize;
    let (a, b) = (start.max(lag), end.min(n.saturating_sub(lag)));
    if lag == 0 || b < a + 3 {
        return Err(DelayError::OutOfRange {
            parameter: "max_lag_s",
            value: max_lag_s,
            allowed: "at least one sample, and the window longer than the lags beyond it",
        });
    }
    let (wx, wy) = (&x[a..b], &y[a - lag..b + lag]);
    if !(wx.iter().all(|v| v.is_finite()) && wy.iter().all(|v| v.is_finite())) {
        return Err(DelayError::NoSignal { freq_hz: 0.0 });
    }
    let mx = wx.iter().sum::<f64>() / wx.len() as f64;
    let my = y[a..b].iter().sum::<f64>() / wx.len() as f64;
    let values: Vec<f64> = (0..=2 * lag)
        .map(|k| {
            wx.iter()
                .zip(&wy[k..])
                .map(|(p, q)| (p - mx) * (q - my))
                .sum::<f64>()
        })
        .collect();
    Ok((parabolic_peak(&values)? - lag as f64) / sample_rate_hz)
}

fn check_lag_inputs(x: &[f64], y: &[f64], max_lag_s: f64) -> Result<(), DelayError> {
    if x.len() != y.len() {
        return Err(DelayError::LengthMismatch(x.len(), y.len()));
    }
    if !(max_lag_s.is_finite() && max_lag_s > 0.0) {
        return Err(DelayError::OutOfRange {
            parameter: "max_lag_s",
            value: max_lag_s,
            allowed: "finite and > 0",
        });
    }
    Ok(())
}

/// The index of the largest of `values`, refined by the parabola through it and its two
/// neighbours (sub-sample).
fn parabolic_peak(values: &[f64]) -> Result<f64, DelayError> {
    let best = (0..values.len())
        .max_by(|&a, &b| values[a].total_cmp(&values[b]))
        .ok_or(DelayError::NoSignal { freq_hz: 0.0 })?;
    let mut at = best as f64;
    if best > 0 && best + 1 < values.len() {
        let (a, b, c) = (values[best - 1], values[best], values[best + 1]);
        let denom = a - 2.0 * b + c;
        if denom != 0.0 {
            at += 0.5 * (a - c) / denom;
        }
    }
    Ok(at)
}

/// The delays of several signals behind one reference: what `gyroaid delay` measures.
#[derive(Debug, Clone, Serialize)]
pub struct DelayMeasurement {
    /// The dominant frequency found, when no frequencies were given.
    pub auto_frequency: Option<AutoFrequency>,
    /// One entry per signal.
    pub signals: Vec<SignalDelay>,
}

/// The frequencies to measure at.
#[derive(Debug, Clone, PartialEq)]
pub enum Frequencies {
    /// These, Hz (each below the Nyquist frequency).
    Given(Vec<f64>),
    /// The reference's dominant frequency ([`dominant_frequency`]).
    Dominant,
}

/// A signal by name.
#[derive(Debug, Clone, Copy)]
pub struct NamedSignal<'a> {
    /// Its name (a column).
    pub name: &'a str,
    /// Its samples.
    pub values: &'a [f64],
}

/// What went wrong measuring the delays.
#[derive(Debug, thiserror::Error)]
pub enum MeasureError {
    /// No dominant frequency in the reference.
    #[error("column {reference:?}: cannot find a dominant frequency: {why}")]
    NoDominantFrequency {
        /// The reference.
        reference: String,
        /// Why not.
        why: String,
    },
    /// A sine-fit delay failed.
    #[error("{signal:?} behind {reference:?} at {freq_hz} Hz: {source}")]
    Delay {
        /// The signal.
        signal: String,
        /// The reference.
        reference: String,
        /// The frequency, Hz.
        freq_hz: f64,
        /// What the fit said.
        source: DelayError,
    },
    /// The cross-correlation failed.
    #[error("cross-correlation of {signal:?} with {reference:?}: {source}")]
    CrossCorrelation {
        /// The signal.
        signal: String,
        /// The reference.
        reference: String,
        /// What it said.
        source: DelayError,
    },
}

/// Measures the delay and gain of every signal behind `reference` at the frequencies (sine
/// fits over `segments` whole-cycle segments, [`delay_at`]) and the cross-correlation delay
/// over ± `max_lag_s` (default: just under half a period of the lowest frequency, at most
/// 0.5 s: a sine's correlation repeats every period).
pub fn measure(
    reference: NamedSignal<'_>,
    signals: &[NamedSignal<'_>],
    sample_rate_hz: f64,
    frequencies: &Frequencies,
    segments: usize,
    max_lag_s: Option<f64>,
) -> Result<DelayMeasurement, MeasureError> {
    let fs = sample_rate_hz;
    let (freqs, auto_frequency) = match frequencies {
        Frequencies::Given(f) => (f.clone(), None),
        Frequencies::Dominant => {
            let a = dominant_frequency(reference.values, fs).map_err(|why| {
                MeasureError::NoDominantFrequency {
                    reference: reference.name.to_string(),
                    why,
                }
            })?;
            (vec![a.freq_hz], Some(a))
        }
    };
    let f_min = freqs.iter().copied().fold(f64::INFINITY, f64::min);
    let max_lag_s = max_lag_s.unwrap_or((0.49 / f_min).min(0.5));
    let mut out = Vec::new();
    for c in signals {
        let mut at = Vec::new();
        for &f in &freqs {
            let d = delay_at(reference.values, c.values, fs, f, segments).map_err(|source| {
                MeasureError::Delay {
                    signal: c.name.to_string(),
                    reference: reference.name.to_string(),
                    freq_hz: f,
                    source,
                }
            })?;
            at.push(DelayPoint {
                freq_hz: f,
                delay_ms: d.delay_s * 1e3,
                delay_std_error_ms: d.delay_std_error_s * 1e3,
                phase_deg: d.phase_deg,
                gain: d.gain,
                gain_std_error: d.gain_std_error,
                gain_db: 20.0 * d.gain.log10(),
                segments: d.segments,
            });
        }
        let xc = cross_correlation_delay(reference.values, c.values, fs, max_lag_s).map_err(
            |source| MeasureError::CrossCorrelation {
                signal: c.name.to_string(),
                reference: reference.name.to_string(),
                source,
            },
        )?;
        out.push(SignalDelay {
            signal: c.name.to_string(),
            at,
            cross_correlation_delay_ms: xc * 1e3,
            max_lag_ms: max_lag_s * 1e3,
        });
    }
    Ok(DelayMeasurement {
        auto_frequency,
        signals: out,
    })
}

/// How `--auto` found its frequency.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct AutoFrequency {
    /// The frequency used, Hz (refined by the sine fit).
    pub freq_hz: f64,
    /// The peak of the reference's Welch spectrum, Hz (parabolic interpolation).
    pub spectral_peak_hz: f64,
    /// Bin width of that spectrum, Hz.
    pub resolution_hz: f64,
    /// Amplitude of the reference's sine at `freq_hz`, in the column's SI unit (rad/s).
    pub reference_amplitude_si: f64,
}

/// The delays of one signal.
#[derive(Debug, Clone, Serialize)]
pub struct SignalDelay {
    /// The signal column.
    pub signal: String,
    /// One entry per frequency.
    pub at: Vec<DelayPoint>,
    /// Lag of the cross-correlation peak, ms (positive: the signal lags).
    pub cross_correlation_delay_ms: f64,
    /// The lag range searched, ± ms.
    pub max_lag_ms: f64,
}

/// Delay and gain at one frequency.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DelayPoint {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Delay of the signal behind the reference, ms (negative: it leads).
    pub delay_ms: f64,
    /// Standard error of the delay over the segments, ms.
    pub delay_std_error_ms: f64,
    /// Phase of the signal relative to the reference, deg (negative: lag).
    pub phase_deg: f64,
    /// Amplitude ratio signal / reference.
    pub gain: f64,
    /// Standard error of the gain.
    pub gain_std_error: f64,
    /// 20·log10 gain, dB.
    pub gain_db: f64,
    /// Segments behind the standard errors.
    pub segments: usize,
}

/// The reference's dominant frequency: the peak of a Welch spectrum (Hann, the longest
/// power-of-two segment giving 4 segments, at most 2¹⁸ samples), interpolated by a parabola
/// through the log power of the three bins around it, then refined by a golden-section search
/// over ± one bin for the largest fitted sine amplitude.
pub fn dominant_frequency(x: &[f64], fs: f64) -> Result<AutoFrequency, String> {
    let n = x.len();
    if n < 64 {
        return Err(format!("{n} samples are too few"));
    }
    let mut nperseg = 64usize;
    while nperseg * 2 * 4 <= n && nperseg * 2 <= 1 << 18 {
        nperseg *= 2;
    }
    let cfg = crate::psd::WelchConfig {
        nperseg: Some(nperseg),
        ..crate::psd::WelchConfig::default()
    };
    let s =
        crate::psd::welch(x, fs, &cfg, &crate::progress::NoProgress).map_err(|e| e.to_string())?;
    let p = &s.power;
    let k = (1..p.len().saturating_sub(1))
        .max_by(|&a, &b| p[a].total_cmp(&p[b]))
        .ok_or("the spectrum has too few bins")?;
    if p[k] <= 0.0 {
        return Err("the signal is constant".into());
    }
    let df = s.resolution_hz();
    let (a, b, c) = (p[k - 1].ln(), p[k].ln(), p[k + 1].ln());
    let denom = a - 2.0 * b + c;
    let offset = if denom.abs() > 0.0 && denom.is_finite() {
        (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let peak = (k as f64 + offset) * df;
    let amplitude = |f: f64| sine_fit(x, fs, f).map(|s| s.amplitude).unwrap_or(0.0);
    // Golden-section search for the largest amplitude within one bin of the peak.
    let (mut lo, mut hi) = (
        (peak - df).max(df * 0.25),
        (peak + df).min(fs / 2.0 * 0.999),
    );
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut x1 = hi - g * (hi - lo);
    let mut x2 = lo + g * (hi - lo);
    let (mut f1, mut f2) = (amplitude(x1), amplitude(x2));
    for _ in 0..40 {
        if f1 > f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = amplitude(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = amplitude(x2);
        }
        if hi - lo < 1e-9 * peak.max(1e-9) {
            break;
        }
    }
    let freq_hz = 0.5 * (lo + hi);
    Ok(AutoFrequency {
        freq_hz,
        spectral_peak_hz: peak,
        resolution_hz: df,
        reference_amplitude_si: amplitude(freq_hz),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pure_delay_of_a_sine_is_recovered() {
        let fs = 800.0;
        let f = 15.0;
        let delay = 4.57e-3;
        let n = 8000;
        let x: Vec<f64> = (0..n)
            .map(|k| (std::f64::consts::TAU * f * k as f64 / fs).sin())
            .collect();
        let y: Vec<f64> = (0..n)
            .map(|k| 0.5 * (std::f64::consts::TAU * f * (k as f64 / fs - delay)).sin() + 0.1)
            .collect();
        let d = delay_at(&x, &y, fs, f, 8).unwrap();
        assert!((d.delay_s - delay).abs() < 1e-12, "{}", d.delay_s);
        assert!((d.gain - 0.5).abs() < 1e-12);
        assert!(d.delay_std_error_s < 1e-12);
        assert!((d.phase_deg + delay * f * 360.0).abs() < 1e-9);
    }

    #[test]
    fn cross_correlation_finds_sub_sample_lag() {
        let fs = 1000.0;
        let n = 4000;
        // A smooth broadband signal: sum of incommensurate sines.
        let s = |t: f64| {
            (70.0 * t).sin() + 0.7 * (230.0 * t + 1.0).sin() + 0.4 * (610.0 * t + 2.0).sin()
        };
        let lag = 3.3e-3;
        let x: Vec<f64> = (0..n).map(|k| s(k as f64 / fs)).collect();
        let y: Vec<f64> = (0..n).map(|k| s(k as f64 / fs - lag)).collect();
        let d = cross_correlation_delay(&x, &y, fs, 0.02).unwrap();
        assert!((d - lag).abs() < 1e-4, "{d}");
    }

    #[test]
    fn errors_name_the_problem() {
        let x = vec![0.0; 100];
        assert_eq!(
            delay_at(&x, &x[..50], 800.0, 2.0, 8).unwrap_err(),
            DelayError::LengthMismatch(100, 50)
        );
        assert!(matches!(
            delay_at(&x, &x, 800.0, 2.0, 8),
            Err(DelayError::TooShort { .. })
        ));
        assert!(matches!(
            delay_at(&x, &x, 800.0, 500.0, 8),
            Err(DelayError::OutOfRange {
                parameter: "freq_hz",
                ..
            })
        ));
    }
}
