//! What the model filter needs from a static log: each sensor's white-noise density and its
//! colour.
//!
//! The model filter (`--filter optimal`) carries each sensor's noise as white noise of density
//! `D` either added after the sensor's bandwidth (flat to Nyquist, `noise_filtered = false`)
//! or passed through it (`noise_filtered = true`: the continuous `D² |H(f)|²` sampled, i.e.
//! aliased, `D² Σₖ |H(f + k fs)|²`, as the filter's exact discretization and `gyroaid simulate`
//! take it), and the gains depend on which.
//! On a static record the sensor reads its noise alone, so both are measurable: the Welch PSD
//! (periodic Hann, half overlap, segments of about 4 s, the record detrended by its
//! least-squares line) is compared with each shape over `[max(1 Hz, 2 bins), 0.4 fs]`. `D²` is
//! the mean of `P(f) / shape(f)` over the low band `[1 Hz, min(fs/4, f_c/2)]` (where the two
//! shapes differ by under 25 %); the colour is the shape whose log-ratio `ln(P / (D² shape))`
//! has the smaller RMS over the whole band. A sensor without a bandwidth (an ideal sampler) is
//! white. The bandwidth is the platform's (measure it with `gyroaid identify` first when in
//! doubt): the static log cannot tell it apart from the colour.

use core::f64::consts::TAU;

use num_complex::Complex64 as C64;
use serde::Serialize;

use super::OptimalError;
use crate::levels::detrended;
use crate::platform::Response;
use crate::progress::NoProgress;
use crate::psd::{self, WelchConfig};
use crate::stabilize::model::sensor_response;

/// Aliases summed each side of the band: the first-order tail left out is `fc/(ALIASES · fs)`
/// of the power at most (0.06 % for 100 Hz at 800 Hz).
const ALIASES: usize = 200;

/// A sensor's measured noise (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NoiseColour {
    /// White density `D`, the record's unit per √Hz (one-sided).
    pub density_per_rt_hz: f64,
    /// Whether the noise passes through the sensor's bandwidth (`noise_filtered`).
    pub filtered: bool,
    /// RMS of `ln(P / (D² · 1))` over the band: the white shape's misfit.
    pub log_misfit_white: f64,
    /// The same for the shape through the bandwidth (`None`: no bandwidth to pass through).
    pub log_misfit_filtered: Option<f64>,
    /// The band compared, Hz.
    pub band_hz: [f64; 2],
}

/// The density and colour of the static record `x` (any unit) of a sensor with bandwidth
/// `response`, sampled at `sample_rate_hz`.
pub fn noise_colour(
    x: &[f64],
    sample_rate_hz: f64,
    response: &Response,
) -> Result<NoiseColour, OptimalError> {
    let fs = sample_rate_hz;
    let too_short = || OptimalError::OutOfRange {
        parameter: "samples",
        value: x.len() as f64,
        allowed: "a static record of at least 256 finite samples".into(),
    };
    if x.len() < 256 || !(fs.is_finite() && fs > 0.0) {
        return Err(too_short());
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(OptimalError::OutOfRange {
            parameter: "samples",
            value: f64::NAN,
            allowed: "finite samples (cut out the gaps first)".into(),
        });
    }
    let resid = detrended(x);
    let nperseg = ((fs * 4.0) as usize)
        .next_power_of_two()
        .min((resid.len() / 4).next_power_of_two())
        .max(64)
        .min(resid.len());
    let cfg = WelchConfig {
        nperseg: Some(nperseg),
        ..WelchConfig::default()
    };
    let spec = psd::welch(&resid, fs, &cfg, &NoProgress).map_err(|_| too_short())?;
    let lo = 1.0f64.max(2.0 * spec.resolution_hz());
    let hi = 0.4 * fs;
    let bandwidth = response.bandwidth_hz();
    let low_hi = (0.25 * fs).min(bandwidth.map_or(f64::INFINITY, |b| 0.5 * b));
    // The model filter's sensor is the continuous low-pass sampled exactly (as `gyroaid
    // simulate` makes it), so its noise's PSD is the continuous one aliased into the band.
    let shape = |f: f64| -> f64 {
        let at = |f: f64| sensor_response(response, C64::new(0.0, TAU * f)).norm_sqr();
        at(f)
            + (1..=ALIASES)
                .map(|k| at(f + k as f64 * fs) + at(f - k as f64 * fs))
                .sum::<f64>()
    };
    let bins: Vec<(f64, f64)> = spec
        .frequency_hz
        .iter()
        .zip(&spec.power)
        .filter(|(f, p)| **f >= lo && **f <= hi && **p > 0.0)
        .map(|(f, p)| (*f, *p))
        .collect();
    if bins.iter().filter(|(f, _)| *f <= low_hi).count() < 4 {
        return Err(too_short());
    }
    let fit = |shape: &dyn Fn(f64) -> f64| -> (f64, f64) {
        let low: Vec<f64> = bins
            .iter()
            .filter(|(f, _)| *f <= low_hi)
            .map(|(f, p)| p / shape(*f))
            .collect();
        let d2 = low.iter().sum::<f64>() / low.len() as f64;
        let misfit = (bins
            .iter()
            .map(|(f, p)| (p / (d2 * shape(*f))).ln().powi(2))
            .sum::<f64>()
            / bins.len() as f64)
            .sqrt();
        (d2, misfit)
    };
    let (white_d2, white_misfit) = fit(&|_| 1.0);
    let filtered = bandwidth.map(|_| fit(&shape));
    let (d2, is_filtered) = match filtered {
        Some((d2, m)) if m < white_misfit => (d2, true),
        _ => (white_d2, false),
    };
    Ok(NoiseColour {
        density_per_rt_hz: d2.sqrt(),
        filtered: is_filtered,
        log_misfit_white: white_misfit,
        log_misfit_filtered: filtered.map(|f| f.1),
        band_hz: [lo, hi],
    })
}
