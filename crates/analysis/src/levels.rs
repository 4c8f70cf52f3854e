//! Noise levels of a record, in the input's unit `u` (for a gyro in rad/s: rad/s/√Hz).
//!
//! * [`paper_level`]: the level the paper (Lin et al. 2011) quotes as its "random walk noise
//!   level", the flat one-sided density with the same variance as the record over the whole band
//!   `0..fs/2`: `sqrt(mean one-sided PSD over 0..fs/2) = RMS / sqrt(fs/2)` (docs/design.md §1). The
//!   RMS is taken about the mean (the bias is not noise). White noise of one-sided density `N`
//!   gives `N`; the same noise through a filter of noise bandwidth `B` gives `N·sqrt(B/(fs/2))`.
//! * [`band_density`]: the mean of a one-sided Welch PSD over a band, square-rooted — the usual
//!   "noise density" of a datasheet, read from a flat part of the spectrum.
//! * [`summary`]: mean, RMS about the mean, both densities.
//! * [`detrended`]: the residuals about a least-squares line (a bias and a slow drift are not
//!   noise), and [`mean_square`] of such residuals.

use serde::Serialize;

use crate::psd::{self, PsdError, Spectrum};

/// Errors of the level estimators.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum LevelError {
    /// The record has fewer than two samples.
    #[error("need at least 2 samples, got {len}")]
    TooShort {
        /// Number of samples given.
        len: usize,
    },
    /// The sample rate is not positive and finite.
    #[error("sample_rate_hz must be positive and finite, got {sample_rate_hz}")]
    BadSampleRate {
        /// The rejected rate.
        sample_rate_hz: f64,
    },
    /// The band is empty, reversed or contains no bin of the spectrum.
    #[error("band {low_hz}..{high_hz} Hz holds no spectral bin")]
    EmptyBand {
        /// Lower edge.
        low_hz: f64,
        /// Upper edge.
        high_hz: f64,
    },
    /// The spectrum is not a density.
    #[error("the spectrum must use density scaling")]
    NotADensity,
    /// The PSD estimator failed.
    #[error(transparent)]
    Psd(#[from] PsdError),
    /// A sample is NaN or infinite.
    #[error("sample {index} is not finite")]
    NonFinite {
        /// Index of the first offending sample.
        index: usize,
    },
}

/// Summary of a record's noise.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NoiseSummary {
    /// Number of samples.
    pub samples: usize,
    /// Sample rate.
    pub sample_rate_hz: f64,
    /// Mean (bias), `u`.
    pub mean: f64,
    /// RMS about the mean (population, `1/n`), `u`.
    pub rms: f64,
    /// The paper's level `rms / sqrt(fs/2)`, `u/√Hz`.
    pub paper_level_per_rt_hz: f64,
}

fn check(x: &[f64], sample_rate_hz: f64) -> Result<(), LevelError> {
    if x.len() < 2 {
        return Err(LevelError::TooShort { len: x.len() });
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(LevelError::BadSampleRate { sample_rate_hz });
    }
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(LevelError::NonFinite { index });
    }
    Ok(())
}

/// Mean and RMS about the mean (`1/n` normalisation), two-pass for accuracy.
pub fn mean_rms(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// The paper's noise level `RMS / sqrt(fs/2)` in `u/√Hz` (module docs).
pub fn paper_level(x: &[f64], sample_rate_hz: f64) -> Result<f64, LevelError> {
    check(x, sample_rate_hz)?;
    Ok(mean_rms(x).1 / (sample_rate_hz / 2.0).sqrt())
}

/// Mean, RMS and the paper's level of `x`.
pub fn summary(x: &[f64], sample_rate_hz: f64) -> Result<NoiseSummary, LevelError> {
    check(x, sample_rate_hz)?;
    let (mean, rms) = mean_rms(x);
    Ok(NoiseSummary {
        samples: x.len(),
        sample_rate_hz,
        mean,
        rms,
        paper_level_per_rt_hz: rms / (sample_rate_hz / 2.0).sqrt(),
    })
}

/// `sqrt` of the mean one-sided density over the bins with `low_hz ≤ f ≤ high_hz`, `u/√Hz`.
pub fn band_density(spectrum: &Spectrum, low_hz: f64, high_hz: f64) -> Result<f64, LevelError> {
    if spectrum.scaling != psd::Scaling::Density {
        return Err(LevelError::NotADensity);
    }
    let (mut sum, mut count) = (0.0, 0usize);
    for (f, p) in spectrum.frequency_hz.iter().zip(&spectrum.power) {
        if *f >= low_hz && *f <= high_hz {
            sum += p;
            count += 1;
        }
    }
    if count == 0 || high_hz.partial_cmp(&low_hz) != Some(std::cmp::Ordering::Greater) {
        return Err(LevelError::EmptyBand { low_hz, high_hz });
    }
    Ok((sum / count as f64).sqrt())
}

/// Band-limited RMS `sqrt(Σ P_k Δf)` over the bins with `low_hz ≤ f ≤ high_hz`, `u`
/// (density spectra only).
pub fn band_rms(spectrum: &Spectrum, low_hz: f64, high_hz: f64) -> Result<f64, LevelError> {
    let d = band_density(spectrum, low_hz, high_hz)?;
    let count = spectrum
        .frequency_hz
        .iter()
        .filter(|f| **f >= low_hz && **f <= high_hz)
        .count();
    Ok(d * (count as f64 * spectrum.resolution_hz()).sqrt())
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

/// Mean square of residuals (their mean already removed, as by [`detrended`]): the
/// population variance, `1/n`; 0 for no residuals.
pub fn mean_square(residuals: &[f64]) -> f64 {
    residuals.iter().map(|v| v * v).sum::<f64>() / residuals.len().max(1) as f64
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
        assert!((mean_square(&r) - 1.0).abs() < 1e-3, "{}", mean_square(&r));
    }
}
