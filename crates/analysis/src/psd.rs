//! Power spectral density: Welch's method and the plain periodogram, with the semantics and
//! defaults of `scipy.signal.welch` / `scipy.signal.periodogram` (SciPy 1.17).
//!
//! # Conventions
//!
//! * The input `x` is a real record sampled at `sample_rate_hz`, in any unit `u` (for a gyro,
//!   rad/s). The result is in `u²/Hz` ([`Scaling::Density`]) or `u²` ([`Scaling::Spectrum`]).
//! * **One-sided.** Bins `0..=nfft/2` are returned; every bin except DC and (for even `nfft`)
//!   Nyquist is doubled, so that `Σ P_k · Δf ≈ var(x)` for [`Scaling::Density`] and a sine of
//!   amplitude `A` shows a peak of `A²/2` with [`Scaling::Spectrum`] (exactly so with a flat-top
//!   window).
//! * Segment `k` starts at `k · (nperseg − noverlap)`; there are
//!   `(n − noverlap) / (nperseg − noverlap)` segments (integer division: a partial tail is
//!   dropped, no padding, no boundary extension — SciPy's `welch` defaults).
//! * Each segment is detrended ([`Detrend`]), multiplied by the window `w`, zero-padded to `nfft`
//!   and transformed: `X_j = Σ_n w_n x_n e^{−2πi jn/nfft}`. The periodogram of a segment is
//!   `|X_j|² / (fs · Σ w_n²)` for density and `|X_j|² / (Σ w_n)²` for spectrum scaling.
//! * [`Average::Mean`] averages the segment periodograms; [`Average::Median`] takes their median
//!   and divides it by SciPy's bias `1 + Σ_{i=1}^{⌊(K−1)/2⌋} (1/(2i+1) − 1/(2i))` for `K`
//!   segments (the ratio of the median to the mean of a χ²₂ variable for finite `K`).
//! * Windows are **periodic** (SciPy `get_window(..., fftbins=True)`), the default is Hann.
//!
//! Defaults of [`WelchConfig::default`]: Hann window, `nperseg = 256` (clipped to the record
//! length, as SciPy does), `noverlap = nperseg / 2`, `nfft = nperseg`, constant detrend, density
//! scaling, mean averaging.

use rayon::prelude::*;
use realfft::RealFftPlanner;
use serde::Serialize;

use crate::progress::Progress;

/// Errors of the spectral estimators.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum PsdError {
    /// The record is empty.
    #[error("the record is empty")]
    EmptyRecord,
    /// The sample rate is not a positive finite number.
    #[error("sample_rate_hz must be positive and finite, got {sample_rate_hz}")]
    BadSampleRate {
        /// The rejected rate.
        sample_rate_hz: f64,
    },
    /// `nperseg` is zero.
    #[error("nperseg must be at least 1")]
    ZeroSegment,
    /// `noverlap` is not smaller than `nperseg`.
    #[error("noverlap ({noverlap}) must be smaller than nperseg ({nperseg})")]
    OverlapTooLarge {
        /// Requested overlap.
        noverlap: usize,
        /// Segment length.
        nperseg: usize,
    },
    /// `nfft` is shorter than the segment.
    #[error("nfft ({nfft}) must be at least nperseg ({nperseg})")]
    NfftTooShort {
        /// Requested FFT length.
        nfft: usize,
        /// Segment length.
        nperseg: usize,
    },
    /// A custom window does not have `nperseg` points.
    #[error("custom window has {len} points, nperseg is {nperseg}")]
    WindowLength {
        /// Length of the given window.
        len: usize,
        /// Segment length.
        nperseg: usize,
    },
    /// The window sums to zero (no scaling possible).
    #[error("the window has zero sum or zero energy")]
    DegenerateWindow,
    /// A sample is NaN or infinite.
    #[error("sample {index} is not finite")]
    NonFinite {
        /// Index of the first offending sample.
        index: usize,
    },
}

/// Window applied to each segment (periodic form, as SciPy's `get_window(name, n)`).
///
/// With `θ_n = 2πn/N` for `n = 0..N`: Hann `0.5 − 0.5 cos θ`, Hamming `0.54 − 0.46 cos θ`,
/// Blackman `0.42 − 0.5 cos θ + 0.08 cos 2θ`, flat-top (SciPy's `flattop`, five terms
/// `0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368` with alternating signs),
/// Bartlett `1 − |2n/N − 1|`, boxcar `1`, Tukey (cosine tapers over `α/2` of each end).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Window {
    /// Hann (SciPy `hann`), the default.
    Hann,
    /// Hamming (SciPy `hamming`).
    Hamming,
    /// Blackman (SciPy `blackman`).
    Blackman,
    /// Flat-top (SciPy `flattop`): amplitude-accurate peaks.
    Flattop,
    /// Bartlett / triangular with zero ends (SciPy `bartlett`).
    Bartlett,
    /// Rectangular (SciPy `boxcar`).
    Boxcar,
    /// Tukey with taper fraction `alpha` (SciPy `('tukey', alpha)`; 0.25 is the default of
    /// `scipy.signal.spectrogram`).
    Tukey(f64),
    /// Explicit window values, one per segment sample.
    Custom(Vec<f64>),
}

impl Window {
    /// The window's `n` values (periodic form).
    pub fn values(&self, n: usize) -> Result<Vec<f64>, PsdError> {
        let cosine = |a: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|k| {
                    // SciPy: fac = linspace(-π, π, n+1)[:n], w = Σ a_j cos(j·fac).
                    let fac =
                        -std::f64::consts::PI + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                    a.iter()
                        .enumerate()
                        .map(|(j, aj)| aj * (j as f64 * fac).cos())
                        .sum()
                })
                .collect()
        };
        if n == 1 {
            // SciPy returns [1.0] for every window of length 1.
            return match self {
                Window::Custom(v) if v.len() != 1 => Err(PsdError::WindowLength {
                    len: v.len(),
                    nperseg: 1,
                }),
                Window::Custom(v) => Ok(v.clone()),
                _ => Ok(vec![1.0]),
            };
        }
        Ok(match self {
            Window::Hann => cosine(&[0.5, 0.5]),
            Window::Hamming => cosine(&[0.54, 0.46]),
            Window::Blackman => cosine(&[0.42, 0.50, 0.08]),
            Window::Flattop => cosine(&[
                0.21557895,
                0.41663158,
                0.277263158,
                0.083578947,
                0.006947368,
            ]),
            Window::Bartlett => (0..n)
                .map(|k| {
                    let k = k as f64;
                    let m = n as f64; // periodic: symmetric window of n+1 points, last dropped
                    if k <= m / 2.0 {
                        2.0 * k / m
                    } else {
                        2.0 - 2.0 * k / m
                    }
                })
                .collect(),
            Window::Boxcar => vec![1.0; n],
            Window::Tukey(alpha) => tukey_periodic(n, *alpha),
            Window::Custom(v) => {
                if v.len() != n {
                    return Err(PsdError::WindowLength {
                        len: v.len(),
                        nperseg: n,
                    });
                }
                v.clone()
            }
        })
    }
}

/// Trend removed from each segment before windowing (SciPy `detrend=`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Detrend {
    /// Nothing removed (`detrend=False`).
    None,
    /// The segment mean (`'constant'`, the default).
    Constant,
    /// The least-squares straight line over the sample index (`'linear'`).
    Linear,
}

/// Scaling of the result (SciPy `scaling=`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scaling {
    /// Power spectral density, `u²/Hz` (`'density'`, the default).
    Density,
    /// Power spectrum, `u²` (`'spectrum'`).
    Spectrum,
}

/// How segment periodograms are combined (SciPy `average=`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Average {
    /// Arithmetic mean (the default).
    Mean,
    /// Median divided by SciPy's median bias (robust to bursts).
    Median,
}

/// Settings of [`welch`]. `None` fields take SciPy's defaults.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WelchConfig {
    /// Window of each segment.
    pub window: Window,
    /// Segment length in samples; `None` = 256. Clipped to the record length.
    pub nperseg: Option<usize>,
    /// Overlap in samples; `None` = `nperseg / 2`.
    pub noverlap: Option<usize>,
    /// FFT length (zero padding); `None` = `nperseg`.
    pub nfft: Option<usize>,
    /// Per-segment detrend.
    pub detrend: Detrend,
    /// Density or spectrum.
    pub scaling: Scaling,
    /// Mean or median of the segments.
    pub average: Average,
}

impl Default for WelchConfig {
    fn default() -> Self {
        Self {
            window: Window::Hann,
            nperseg: None,
            noverlap: None,
            nfft: None,
            detrend: Detrend::Constant,
            scaling: Scaling::Density,
            average: Average::Mean,
        }
    }
}

/// A one-sided spectrum.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spectrum {
    /// Bin frequencies `k · fs / nfft`, `k = 0..=nfft/2`.
    pub frequency_hz: Vec<f64>,
    /// One-sided power per bin: `u²/Hz` with [`Scaling::Density`], `u²` with
    /// [`Scaling::Spectrum`] (`u` = the input's unit).
    pub power: Vec<f64>,
    /// Scaling of `power`.
    pub scaling: Scaling,
    /// Sample rate of the input.
    pub sample_rate_hz: f64,
    /// Segment length used.
    pub nperseg: usize,
    /// Overlap used.
    pub noverlap: usize,
    /// FFT length used.
    pub nfft: usize,
    /// Number of segments averaged.
    pub segments: usize,
    /// Equivalent noise bandwidth of one bin, `fs · Σw² / (Σw)²`.
    pub enbw_hz: f64,
}

impl Spectrum {
    /// Amplitude spectral density (or amplitude spectrum): `sqrt(power)`, in `u/√Hz` (or `u`).
    pub fn amplitude(&self) -> Vec<f64> {
        self.power.iter().map(|p| p.sqrt()).collect()
    }

    /// Bin spacing `fs / nfft`.
    pub fn resolution_hz(&self) -> f64 {
        self.sample_rate_hz / self.nfft as f64
    }
}

/// Welch's averaged-periodogram PSD of `x` (see the module docs for the exact definition).
///
/// Segments are processed in parallel; `progress` receives one unit per segment.
pub fn welch(
    x: &[f64],
    sample_rate_hz: f64,
    cfg: &WelchConfig,
    progress: &dyn Progress,
) -> Result<Spectrum, PsdError> {
    check_input(x, sample_rate_hz)?;
    let (nperseg, noverlap, nfft, segments) =
        segment_layout(x.len(), cfg.nperseg, cfg.noverlap, 2, cfg.nfft)?;
    let window = cfg.window.values(nperseg)?;
    estimate(
        x,
        sample_rate_hz,
        &window,
        nperseg,
        noverlap,
        nfft,
        segments,
        cfg,
        progress,
    )
}

/// Settings of [`periodogram`] (SciPy `periodogram` defaults: boxcar window, constant detrend,
/// density scaling, `nfft` = record length).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PeriodogramConfig {
    /// Window over the whole record.
    pub window: Window,
    /// FFT length; `None` = record length.
    pub nfft: Option<usize>,
    /// Detrend of the record.
    pub detrend: Detrend,
    /// Density or spectrum.
    pub scaling: Scaling,
}

impl Default for PeriodogramConfig {
    fn default() -> Self {
        Self {
            window: Window::Boxcar,
            nfft: None,
            detrend: Detrend::Constant,
            scaling: Scaling::Density,
        }
    }
}

/// Plain (single-segment) periodogram of the whole record, as `scipy.signal.periodogram`.
pub fn periodogram(
    x: &[f64],
    sample_rate_hz: f64,
    cfg: &PeriodogramConfig,
) -> Result<Spectrum, PsdError> {
    check_input(x, sample_rate_hz)?;
    let n = x.len();
    let nfft = cfg.nfft.unwrap_or(n);
    if nfft < n {
        return Err(PsdError::NfftTooShort { nfft, nperseg: n });
    }
    let window = cfg.window.values(n)?;
    let wcfg = WelchConfig {
        window: cfg.window.clone(),
        nperseg: Some(n),
        noverlap: Some(0),
        nfft: Some(nfft),
        detrend: cfg.detrend,
        scaling: cfg.scaling,
        average: Average::Mean,
    };
    estimate(
        x,
        sample_rate_hz,
        &window,
        n,
        0,
        nfft,
        1,
        &wcfg,
        &crate::progress::NoProgress,
    )
}

/// Segment length, overlap, FFT length and segment count for a record of `len` samples, with
/// scipy's defaults: `nperseg` 256 clipped to the record, `noverlap = nperseg / overlap_divisor`,
/// `nfft = nperseg`; a partial tail is dropped.
pub(crate) fn segment_layout(
    len: usize,
    nperseg: Option<usize>,
    noverlap: Option<usize>,
    overlap_divisor: usize,
    nfft: Option<usize>,
) -> Result<(usize, usize, usize, usize), PsdError> {
    let nperseg = nperseg.unwrap_or(256).min(len);
    if nperseg == 0 {
        return Err(PsdError::ZeroSegment);
    }
    let noverlap = noverlap.unwrap_or(nperseg / overlap_divisor);
    if noverlap >= nperseg {
        return Err(PsdError::OverlapTooLarge { noverlap, nperseg });
    }
    let nfft = nfft.unwrap_or(nperseg);
    if nfft < nperseg {
        return Err(PsdError::NfftTooShort { nfft, nperseg });
    }
    let segments = (len - noverlap) / (nperseg - noverlap);
    Ok((nperseg, noverlap, nfft, segments))
}

/// The frequencies of the one-sided bins `0..=nfft/2`, Hz.
pub(crate) fn bin_frequencies(nfft: usize, sample_rate_hz: f64) -> Vec<f64> {
    (0..nfft / 2 + 1)
        .map(|k| k as f64 * sample_rate_hz / nfft as f64)
        .collect()
}

fn check_input(x: &[f64], sample_rate_hz: f64) -> Result<(), PsdError> {
    if x.is_empty() {
        return Err(PsdError::EmptyRecord);
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(PsdError::BadSampleRate { sample_rate_hz });
    }
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(PsdError::NonFinite { index });
    }
    Ok(())
}

/// Median bias of SciPy's `_median_bias(n)`.
fn median_bias(n: usize) -> f64 {
    let mut b = 1.0;
    for i in 1..=((n.saturating_sub(1)) / 2) {
        let ii2 = 2.0 * i as f64;
        b += 1.0 / (ii2 + 1.0) - 1.0 / ii2;
    }
    b
}

/// The periodograms of the segments of one record: detrend, window, zero-pad, FFT, scale and
/// fold to one side, as Welch's method and the spectrogram share them.
pub(crate) struct SegmentPsd<'a> {
    x: &'a [f64],
    window: &'a [f64],
    nperseg: usize,
    step: usize,
    detrend: Detrend,
    scale: f64,
    fold: Vec<f64>,
    fft: std::sync::Arc<dyn realfft::RealToComplex<f64>>,
    pub(crate) nbins: usize,
    pub(crate) sum_w: f64,
    pub(crate) sum_w2: f64,
}

/// The work buffers of one thread of [`SegmentPsd`].
pub(crate) struct SegmentBuffers {
    input: Vec<f64>,
    spectrum: Vec<realfft::num_complex::Complex<f64>>,
    scratch: Vec<realfft::num_complex::Complex<f64>>,
}

impl<'a> SegmentPsd<'a> {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        x: &'a [f64],
        sample_rate_hz: f64,
        window: &'a [f64],
        nperseg: usize,
        noverlap: usize,
        nfft: usize,
        detrend: Detrend,
        scaling: Scaling,
    ) -> Result<Self, PsdError> {
        let sum_w: f64 = window.iter().sum();
        let sum_w2: f64 = window.iter().map(|w| w * w).sum();
        let scale = match scaling {
            Scaling::Density => 1.0 / (sample_rate_hz * sum_w2),
            Scaling::Spectrum => 1.0 / (sum_w * sum_w),
        };
        if !scale.is_finite() || sum_w2 == 0.0 {
            return Err(PsdError::DegenerateWindow);
        }
        let nbins = nfft / 2 + 1;
        // One-sided doubling factors.
        let mut fold = vec![2.0; nbins];
        fold[0] = 1.0;
        if nfft % 2 == 0 {
            fold[nbins - 1] = 1.0;
        }
        Ok(Self {
            x,
            window,
            nperseg,
            step: nperseg - noverlap,
            detrend,
            scale,
            fold,
            fft: RealFftPlanner::<f64>::new().plan_fft_forward(nfft),
            nbins,
            sum_w,
            sum_w2,
        })
    }

    /// The samples of segment `k`.
    pub(crate) fn samples(&self, k: usize) -> &'a [f64] {
        &self.x[k * self.step..k * self.step + self.nperseg]
    }

    pub(crate) fn buffers(&self) -> SegmentBuffers {
        SegmentBuffers {
            input: self.fft.make_input_vec(),
            spectrum: self.fft.make_output_vec(),
            scratch: self.fft.make_scratch_vec(),
        }
    }

    /// The periodograms of segments `0..segments`, segment-major (`nbins` per segment), in
    /// parallel, one progress unit per segment. A segment holding a non-finite sample is a row
    /// of NaN: Welch's input is checked finite beforehand, the spectrogram shows gaps so.
    pub(crate) fn all_rows(&self, segments: usize, progress: &dyn Progress) -> Vec<f64> {
        let mut all = vec![0.0; segments * self.nbins];
        all.par_chunks_mut(self.nbins).enumerate().for_each_init(
            || self.buffers(),
            |buffers, (k, out)| {
                if self.samples(k).iter().all(|v| v.is_finite()) {
                    self.power(k, buffers, out);
                } else {
                    out.fill(f64::NAN);
                }
                progress.advance(1);
            },
        );
        all
    }

    /// The periodogram of segment `k` into `out` (`nbins` long).
    pub(crate) fn power(&self, k: usize, b: &mut SegmentBuffers, out: &mut [f64]) {
        let n = self.nperseg;
        b.input[..n].copy_from_slice(self.samples(k));
        detrend_in_place(&mut b.input[..n], self.detrend);
        for (v, w) in b.input[..n].iter_mut().zip(self.window) {
            *v *= w;
        }
        b.input[n..].fill(0.0);
        self.fft
            .process_with_scratch(&mut b.input, &mut b.spectrum, &mut b.scratch)
            .expect("buffer sizes match the plan");
        for ((o, c), f) in out.iter_mut().zip(&b.spectrum).zip(&self.fold) {
            *o = c.norm_sqr() * self.scale * f;
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn estimate(
    x: &[f64],
    sample_rate_hz: f64,
    window: &[f64],
    nperseg: usize,
    noverlap: usize,
    nfft: usize,
    segments: usize,
    cfg: &WelchConfig,
    progress: &dyn Progress,
) -> Result<Spectrum, PsdError> {
    let seg = SegmentPsd::new(
        x,
        sample_rate_hz,
        window,
        nperseg,
        noverlap,
        nfft,
        cfg.detrend,
        cfg.scaling,
    )?;
    let nbins = seg.nbins;
    progress.start(segments as u64, "welch");

    let power = match cfg.average {
        Average::Mean => {
            // Parallel over contiguous chunks of segments; per-chunk sums, then a fixed-order
            // reduction so the result does not depend on scheduling.
            let chunk = segments.div_ceil(64).max(1);
            let partials: Vec<Vec<f64>> = (0..segments)
                .into_par_iter()
                .step_by(chunk)
                .map(|start| {
                    let mut buffers = seg.buffers();
                    let mut out = vec![0.0; nbins];
                    let mut acc = vec![0.0; nbins];
                    let end = (start + chunk).min(segments);
                    for k in start..end {
                        seg.power(k, &mut buffers, &mut out);
                        for (a, o) in acc.iter_mut().zip(&out) {
                            *a += o;
                        }
                    }
                    progress.advance((end - start) as u64);
                    acc
                })
                .collect();
            let mut total = vec![0.0; nbins];
            for p in &partials {
                for (t, v) in total.iter_mut().zip(p) {
                    *t += v;
                }
            }
            let inv = 1.0 / segments as f64;
            total.iter_mut().for_each(|t| *t *= inv);
            total
        }
        Average::Median => {
            let all = seg.all_rows(segments, progress);
            let bias = median_bias(segments);
            let mut column = vec![0.0; segments];
            (0..nbins)
                .map(|j| {
                    for (k, c) in column.iter_mut().enumerate() {
                        *c = all[k * nbins + j];
                    }
                    median(&mut column) / bias
                })
                .collect()
        }
    };
    progress.finish();
    let frequency_hz = bin_frequencies(nfft, sample_rate_hz);
    Ok(Spectrum {
        frequency_hz,
        power,
        scaling: cfg.scaling,
        sample_rate_hz,
        nperseg,
        noverlap,
        nfft,
        segments,
        enbw_hz: sample_rate_hz * seg.sum_w2 / (seg.sum_w * seg.sum_w),
    })
}

/// SciPy's `tukey(n, alpha, sym=False)`: the symmetric window of `n + 1` points without its
/// last. Cosine tapers over `alpha/2` of the window at each end; `alpha ≤ 0` is the boxcar,
/// `alpha ≥ 1` the Hann window.
fn tukey_periodic(n: usize, alpha: f64) -> Vec<f64> {
    if alpha.is_nan() || alpha <= 0.0 {
        return vec![1.0; n];
    }
    let m = n + 1;
    let last = (m - 1) as f64;
    if alpha >= 1.0 {
        let pi = std::f64::consts::PI;
        return (0..n)
            .map(|k| 0.5 - 0.5 * (2.0 * pi * k as f64 / last).cos())
            .collect();
    }
    let width = (alpha * last / 2.0).floor() as usize;
    let pi = std::f64::consts::PI;
    (0..n)
        .map(|k| {
            let kf = k as f64;
            if k <= width {
                0.5 * (1.0 + (pi * (-1.0 + 2.0 * kf / alpha / last)).cos())
            } else if k < m - width - 1 {
                1.0
            } else {
                0.5 * (1.0 + (pi * (-2.0 / alpha + 1.0 + 2.0 * kf / alpha / last)).cos())
            }
        })
        .collect()
}

/// Median as numpy: mean of the two middle values for an even count.
pub(crate) fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    v.sort_unstable_by(|a, b| a.total_cmp(b));
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Removes the mean or the least-squares line over the index from `seg`.
pub(crate) fn detrend_in_place(seg: &mut [f64], detrend: Detrend) {
    let n = seg.len() as f64;
    match detrend {
        Detrend::None => {}
        Detrend::Constant => {
            let mean = seg.iter().sum::<f64>() / n;
            seg.iter_mut().for_each(|v| *v -= mean);
        }
        Detrend::Linear => {
            if seg.len() < 2 {
                seg.iter_mut().for_each(|v| *v = 0.0);
                return;
            }
            // Centered index keeps the normal equations well conditioned.
            let tc = (n - 1.0) / 2.0;
            let mean = seg.iter().sum::<f64>() / n;
            let (mut sxy, mut sxx) = (0.0, 0.0);
            for (i, v) in seg.iter().enumerate() {
                let t = i as f64 - tc;
                sxy += t * (v - mean);
                sxx += t * t;
            }
            let slope = sxy / sxx;
            for (i, v) in seg.iter_mut().enumerate() {
                *v -= mean + slope * (i as f64 - tc);
            }
        }
    }
}
