//! Is a record static? The check `gyroaid filter` warns with (its input should be a sensor at
//! rest for the noise levels to be the sensor's), in one place for `filter` and `noise`.
//!
//! A record is *static* when its RMS about its least-squares line (a slow drift is allowed: a
//! warming gyro) stays within [`STATIC_FACTOR`] = 3 times a reference per-sample noise σ:
//!
//! * `filter` compares with the platform's specified gyro noise (`N·√(fs/2)`);
//! * without a specification (`noise`), the reference is the record's own white noise,
//!   estimated from its first differences, `RMS(Δx)/√2` (exact for white noise; motion, being
//!   slow next to the sample rate, adds little to the differences and much to the RMS).
//!
//! Motion (a flight, a hand-held segment) puts the RMS orders of magnitude above either; the
//! noise terms of a moving record measure the motion (a Betaflight flight gives
//! `K ≈ 8·10⁶ °/h/√h`), which is why `noise` warns.

use serde::Serialize;

/// A static record's detrended RMS stays within this many reference σ.
pub const STATIC_FACTOR: f64 = 3.0;

pub use crate::levels::detrended;

/// RMS of `x` about its least-squares line.
pub fn detrended_rms(x: &[f64]) -> f64 {
    let r = detrended(x);
    (r.iter().map(|v| v * v).sum::<f64>() / r.len().max(1) as f64).sqrt()
}

/// Whether `x` is static against the per-sample noise σ `reference_sigma` (module docs).
pub fn is_static(x: &[f64], reference_sigma: f64) -> bool {
    reference_sigma > 0.0 && detrended_rms(x) <= STATIC_FACTOR * reference_sigma
}

/// The outcome of [`check`], in the unit of the record.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StaticCheck {
    /// RMS about the least-squares line.
    pub detrended_rms: f64,
    /// The reference per-sample noise σ it is compared with.
    pub reference_sigma: f64,
    /// `detrended_rms / reference_sigma`.
    pub ratio: f64,
    /// `ratio ≤ 3`.
    pub is_static: bool,
}

impl StaticCheck {
    /// The warning to show when the record is not static (`None` when it is).
    pub fn warning(&self) -> Option<String> {
        (!self.is_static).then(|| {
            format!(
                "the record is not static: it varies {:.1} times more than its own white noise (static: at most {STATIC_FACTOR}), so the noise terms measure its motion as well as the sensor",
                self.ratio
            )
        })
    }
}

/// The check with the record's own white noise as the reference (module docs); `None` for
/// fewer than 3 finite samples.
pub fn check(x: &[f64]) -> Option<StaticCheck> {
    let finite: Vec<f64> = x.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.len() < 3 {
        return None;
    }
    let diff_ms = finite
        .windows(2)
        .map(|w| (w[1] - w[0]).powi(2))
        .sum::<f64>()
        / (finite.len() - 1) as f64;
    let reference_sigma = (diff_ms / 2.0).sqrt();
    let rms = detrended_rms(&finite);
    let ratio = if reference_sigma > 0.0 {
        rms / reference_sigma
    } else if rms == 0.0 {
        1.0
    } else {
        f64::INFINITY
    };
    Some(StaticCheck {
        detrended_rms: rms,
        reference_sigma,
        ratio,
        is_static: ratio <= STATIC_FACTOR,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::noise::NoiseRng;

    #[test]
    fn white_noise_with_drift_is_static_motion_is_not() {
        let mut rng = NoiseRng::new(3, 0);
        let fs = 200.0;
        let still: Vec<f64> = (0..20_000)
            .map(|k| 0.01 * rng.normal() + 1e-6 * k as f64 + 0.3)
            .collect();
        let c = check(&still).unwrap();
        // White noise: detrended RMS = σ, σ from differences = σ (ratio 1 within 2 %).
        assert!((c.ratio - 1.0).abs() < 0.02 && c.is_static, "{c:?}");
        assert!(c.warning().is_none());
        // A 2 Hz, 0.1 rad/s swing on the same noise.
        let moving: Vec<f64> = still
            .iter()
            .enumerate()
            .map(|(k, v)| v + 0.1 * (std::f64::consts::TAU * 2.0 * k as f64 / fs).sin())
            .collect();
        let c = check(&moving).unwrap();
        assert!(!c.is_static && c.ratio > 5.0, "{c:?}");
        assert!(c.warning().unwrap().contains("not static"));
        assert!(is_static(&still, 0.01) && !is_static(&moving, 0.01));
        assert!(check(&[1.0, 2.0]).is_none());
    }
}
