//! The views flight-controller engineers look at first, as data (plotting is elsewhere): the
//! spectrogram, the frequency-vs-throttle map, and the window where the signal moves.
//!
//! # Spectrogram
//!
//! [`spectrogram`] follows `scipy.signal.spectrogram` (mode `psd`): the record is cut into
//! segments of `nperseg` samples starting every `nperseg − noverlap` (a partial tail is dropped,
//! no padding); each segment is detrended, windowed, zero-padded to `nfft` and its one-sided
//! periodogram taken exactly as in [`welch`](crate::psd::welch) — density `u²/Hz` or spectrum
//! `u²` — but not averaged. Segment `k` is placed at its centre,
//! `t_k = (k·(nperseg − noverlap) + nperseg/2) / fs` seconds from the first sample. SciPy's
//! defaults: a Tukey window with `α = 0.25`, `nperseg = 256` (clipped to the record),
//! `noverlap = nperseg/8`, `nfft = nperseg`, constant detrend, density scaling. SciPy returns
//! `Sxx[frequency, time]`; here `power` is time-major (`power[k·n_freq + j]`, one row per
//! segment), which is what a heat map draws row by row. A segment holding a missing (NaN)
//! sample is a row of NaN (a gap in the picture), counted in `missing_segments`.
//! [`Spectrogram::power_db`] gives `10·log10` of the power for a log colour scale, in
//! dB re 1 `u²/Hz` (dB re 1 `u²` for spectrum scaling).
//!
//! # Frequency against throttle
//!
//! [`throttle_map`] takes the spectrogram's segments and sorts them by the mean throttle over
//! each segment into `bins` equal bins of `[throttle_min, throttle_max]`; each bin's PSD is the
//! mean of its segments' (the Welch estimate of the segments at that throttle). Segments with a
//! missing sample or a throttle outside the range are left out and counted. Throttle is in the
//! caller's unit (percent, or the raw `rcCommand[3]` of a blackbox log).
//!
//! # Where the signal moves
//!
//! [`busiest_window`] finds the window of a given length with the largest RMS rate over the
//! axes given, `√(mean over the window of Σ_axes ω²)`: the part of a flight a report should show,
//! rather than the seconds after power-up. Windows holding a missing sample are not eligible.
//! Sums slide in `O(n)` and are recomputed exactly every window length, so rounding does not
//! build up along a long record.

use serde::Serialize;

use crate::progress::Progress;
use crate::psd::{Detrend, PsdError, Scaling, SegmentPsd, Window, bin_frequencies, segment_layout};

/// Settings of [`spectrogram`]; the defaults are `scipy.signal.spectrogram`'s.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpectrogramConfig {
    /// Window of each segment (default Tukey, `α = 0.25`).
    pub window: Window,
    /// Segment length, samples (default 256, clipped to the record).
    pub nperseg: Option<usize>,
    /// Overlap between segments, samples (default `nperseg / 8`).
    pub noverlap: Option<usize>,
    /// FFT length (default `nperseg`).
    pub nfft: Option<usize>,
    /// Detrending of each segment (default constant).
    pub detrend: Detrend,
    /// Density (`u²/Hz`, default) or spectrum (`u²`).
    pub scaling: Scaling,
}

impl Default for SpectrogramConfig {
    fn default() -> Self {
        Self {
            window: Window::Tukey(0.25),
            nperseg: None,
            noverlap: None,
            nfft: None,
            detrend: Detrend::Constant,
            scaling: Scaling::Density,
        }
    }
}

/// A spectrogram (module docs): one one-sided periodogram per segment.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spectrogram {
    /// Bin frequencies, Hz (`n_freq` of them).
    pub frequency_hz: Vec<f64>,
    /// Segment centres, s from the first sample (`n_time` of them).
    pub time_s: Vec<f64>,
    /// Power, time-major: `power[k * n_freq + j]` for segment `k`, frequency `j`; `u²/Hz` or `u²`.
    pub power: Vec<f64>,
    /// Scaling of `power`.
    pub scaling: Scaling,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Segment length used, samples.
    pub nperseg: usize,
    /// Overlap used, samples.
    pub noverlap: usize,
    /// FFT length used.
    pub nfft: usize,
    /// Segments holding a missing sample (rows of NaN).
    pub missing_segments: usize,
}

impl Spectrogram {
    /// Number of frequency bins.
    pub fn n_freq(&self) -> usize {
        self.frequency_hz.len()
    }

    /// Number of segments.
    pub fn n_time(&self) -> usize {
        self.time_s.len()
    }

    /// The periodogram of segment `k`.
    pub fn row(&self, k: usize) -> &[f64] {
        let n = self.n_freq();
        &self.power[k * n..(k + 1) * n]
    }

    /// `10·log10(power)`, dB re 1 `u²/Hz` (or `u²`); zero power gives −∞, NaN stays NaN.
    pub fn power_db(&self) -> Vec<f64> {
        self.power.iter().map(|p| 10.0 * p.log10()).collect()
    }
}

/// Errors of the views.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ViewError {
    /// The spectral estimate refused its input.
    #[error(transparent)]
    Psd(#[from] PsdError),
    /// Two columns that must be sample-aligned have different lengths.
    #[error("{what} has {got} samples, the rate has {expected}")]
    Length {
        /// Which column.
        what: &'static str,
        /// Samples of the rate.
        expected: usize,
        /// Samples of the column.
        got: usize,
    },
    /// A setting out of its range.
    #[error("{parameter} = {value}: {why}")]
    Setting {
        /// Which setting.
        parameter: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// No window without missing samples.
    #[error("every {duration_s} s window holds a missing sample")]
    NoCompleteWindow {
        /// The window length asked for, s.
        duration_s: f64,
    },
}

/// The spectrogram of `x` sampled at `sample_rate_hz` (module docs).
pub fn spectrogram(
    x: &[f64],
    sample_rate_hz: f64,
    cfg: &SpectrogramConfig,
    progress: &dyn Progress,
) -> Result<Spectrogram, PsdError> {
    if x.is_empty() {
        return Err(PsdError::EmptyRecord);
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(PsdError::BadSampleRate { sample_rate_hz });
    }
    let (nperseg, noverlap, nfft, segments) =
        segment_layout(x.len(), cfg.nperseg, cfg.noverlap, 8, cfg.nfft)?;
    let window = cfg.window.values(nperseg)?;
    let seg = SegmentPsd::new(
        x,
        sample_rate_hz,
        &window,
        nperseg,
        noverlap,
        nfft,
        cfg.detrend,
        cfg.scaling,
    )?;
    let step = nperseg - noverlap;
    let nbins = seg.nbins;
    progress.start(segments as u64, "spectrogram");
    let power = seg.all_rows(segments, progress);
    progress.finish();
    let missing_segments = (0..segments).filter(|&k| power[k * nbins].is_nan()).count();
    Ok(Spectrogram {
        frequency_hz: bin_frequencies(nfft, sample_rate_hz),
        time_s: (0..segments)
            .map(|k| (k as f64 * step as f64 + nperseg as f64 / 2.0) / sample_rate_hz)
            .collect(),
        power,
        scaling: cfg.scaling,
        sample_rate_hz,
        nperseg,
        noverlap,
        nfft,
        missing_segments,
    })
}

/// Settings of [`throttle_map`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ThrottleMapConfig {
    /// The segments (default: the spectrogram's defaults).
    pub spectrogram: SpectrogramConfig,
    /// Number of throttle bins (default 20).
    pub bins: usize,
    /// Lower edge of the first bin, in the throttle's unit (default 0).
    pub throttle_min: f64,
    /// Upper edge of the last bin (default 100, percent).
    pub throttle_max: f64,
}

impl Default for ThrottleMapConfig {
    fn default() -> Self {
        Self {
            spectrogram: SpectrogramConfig::default(),
            bins: 20,
            throttle_min: 0.0,
            throttle_max: 100.0,
        }
    }
}

/// The frequency-vs-throttle map (module docs).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ThrottleMap {
    /// Bin frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Throttle bin edges (`bins + 1`), the throttle's unit.
    pub throttle_edges: Vec<f64>,
    /// Mean PSD per throttle bin, bin-major (`power[b * n_freq + j]`); NaN for an empty bin.
    pub power: Vec<f64>,
    /// Segments averaged in each bin.
    pub segments: Vec<usize>,
    /// Segments left out: a missing sample or throttle, or a throttle outside the range.
    pub left_out: usize,
    /// Scaling of `power`.
    pub scaling: Scaling,
}

/// The mean PSD of `x` per bin of `throttle` (sample-aligned with `x`), module docs.
pub fn throttle_map(
    x: &[f64],
    throttle: &[f64],
    sample_rate_hz: f64,
    cfg: &ThrottleMapConfig,
    progress: &dyn Progress,
) -> Result<ThrottleMap, ViewError> {
    if throttle.len() != x.len() {
        return Err(ViewError::Length {
            what: "the throttle",
            expected: x.len(),
            got: throttle.len(),
        });
    }
    if cfg.bins == 0 {
        return Err(ViewError::Setting {
            parameter: "bins",
            value: 0.0,
            why: "must be at least 1",
        });
    }
    let (lo, hi) = (cfg.throttle_min, cfg.throttle_max);
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(ViewError::Setting {
            parameter: "throttle_max",
            value: hi,
            why: "must be finite and above throttle_min",
        });
    }
    let s = spectrogram(x, sample_rate_hz, &cfg.spectrogram, progress)?;
    let n_freq = s.n_freq();
    let step = s.nperseg - s.noverlap;
    let mut power = vec![0.0; cfg.bins * n_freq];
    let mut segments = vec![0usize; cfg.bins];
    let mut left_out = 0;
    for k in 0..s.n_time() {
        let t = &throttle[k * step..k * step + s.nperseg];
        let mean = t.iter().sum::<f64>() / t.len() as f64;
        let row = s.row(k);
        if !mean.is_finite() || row[0].is_nan() || mean < lo || mean > hi {
            left_out += 1;
            continue;
        }
        let b = (((mean - lo) / (hi - lo) * cfg.bins as f64) as usize).min(cfg.bins - 1);
        for (p, v) in power[b * n_freq..(b + 1) * n_freq].iter_mut().zip(row) {
            *p += v;
        }
        segments[b] += 1;
    }
    for (b, &n) in segments.iter().enumerate() {
        let inv = if n == 0 { f64::NAN } else { 1.0 / n as f64 };
        power[b * n_freq..(b + 1) * n_freq]
            .iter_mut()
            .for_each(|p| *p *= inv);
    }
    Ok(ThrottleMap {
        frequency_hz: s.frequency_hz,
        throttle_edges: (0..=cfg.bins)
            .map(|b| lo + (hi - lo) * b as f64 / cfg.bins as f64)
            .collect(),
        power,
        segments,
        left_out,
        scaling: s.scaling,
    })
}

/// The window [`busiest_window`] picked.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BusyWindow {
    /// First sample of the window.
    pub start: usize,
    /// One past its last sample.
    pub end: usize,
    /// Its start, s from the first sample.
    pub start_s: f64,
    /// Its end, s from the first sample.
    pub end_s: f64,
    /// The RMS rate over it, `√(mean Σ_axes ω²)`, in the rates' unit (rad/s).
    pub rms_rad_s: f64,
}

/// The `duration_s` window of the sample-aligned `axes` (rad/s, at `sample_rate_hz`) with the
/// largest RMS rate (module docs); the earliest of equals. The window is
/// `round(duration_s · fs)` samples, at least one, at most the record.
pub fn busiest_window(
    axes: &[&[f64]],
    sample_rate_hz: f64,
    duration_s: f64,
) -> Result<BusyWindow, ViewError> {
    let n = axes.first().map_or(0, |a| a.len());
    if n == 0 {
        return Err(PsdError::EmptyRecord.into());
    }
    if let Some(a) = axes.iter().find(|a| a.len() != n) {
        return Err(ViewError::Length {
            what: "an axis",
            expected: n,
            got: a.len(),
        });
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(PsdError::BadSampleRate { sample_rate_hz }.into());
    }
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(ViewError::Setting {
            parameter: "duration_s",
            value: duration_s,
            why: "must be a positive number of seconds",
        });
    }
    let len = ((duration_s * sample_rate_hz).round() as usize).clamp(1, n);
    let energy: Vec<f64> = (0..n)
        .map(|i| axes.iter().map(|a| a[i] * a[i]).sum::<f64>())
        .collect();
    let exact = |start: usize| -> (f64, usize) {
        let w = &energy[start..start + len];
        (
            w.iter().filter(|v| v.is_finite()).sum(),
            w.iter().filter(|v| !v.is_finite()).count(),
        )
    };
    let mut best: Option<(usize, f64)> = None;
    let (mut sum, mut missing) = exact(0);
    for start in 0..=n - len {
        if start > 0 {
            if start % len == 0 {
                (sum, missing) = exact(start);
            } else {
                let (out, inn) = (energy[start - 1], energy[start + len - 1]);
                if out.is_finite() {
                    sum -= out;
                } else {
                    missing -= 1;
                }
                if inn.is_finite() {
                    sum += inn;
                } else {
                    missing += 1;
                }
            }
        }
        if missing == 0 && best.is_none_or(|(_, s)| sum > s) {
            best = Some((start, sum));
        }
    }
    let (start, _) = best.ok_or(ViewError::NoCompleteWindow { duration_s })?;
    let (sum, _) = exact(start);
    Ok(BusyWindow {
        start,
        end: start + len,
        start_s: start as f64 / sample_rate_hz,
        end_s: (start + len) as f64 / sample_rate_hz,
        rms_rad_s: (sum / len as f64).sqrt(),
    })
}
