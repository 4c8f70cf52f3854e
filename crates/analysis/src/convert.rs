//! Conversions between datasheet numbers, Allan / IEEE-952 terms and the Kalman filter's
//! per-sample noise variances `R` and `Q` (docs/design.md §1).
//!
//! # The one convention that matters
//!
//! A white rate noise has a **one-sided** PSD `S(f) = N²` for `0 ≤ f ≤ fs/2`; `N` (rad/s/√Hz)
//! is what a spectrum analyser, [`crate::psd::welch`] and most datasheets call the "noise
//! density". Then, for a sampled record at `fs`:
//!
//! * per-sample variance `σ² = N²·fs/2` (the variance spread over `0..fs/2`) — the filter's
//!   `R = N²·fs/2`;
//! * Allan variance `AVAR(τ) = N²/(2τ)`, so **`ADEV(1 s) = N/√2`**;
//! * IEEE Std 952 writes `AVAR(τ) = N_ieee²/τ`, hence its angle-random-walk coefficient is
//!   `N_ieee = N/√2` (the density of the **two-sided** PSD, rad/√s). [`crate::ieee952`] reports
//!   `N_ieee`; the functions here convert.
//!
//! Angle random walk in °/√h is `N_ieee` in rad/√s times `(180/π)·60`. The widespread rule
//! "ARW[°/√h] = 60 · density[°/s/√Hz]" silently equates the two-sided `N_ieee` with the density;
//! with a one-sided density it is off by `√2`.

use gyroaid_core::units::{DEG_PER_RAD, S_PER_H, SQRT_S_PER_H};
use serde::Serialize;

/// `N_ieee = N/√2`: the IEEE-952 angle-random-walk coefficient (rad/√s, `AVAR = N_ieee²/τ`) of a
/// white rate noise of one-sided density `density_rad_s_rt_hz`.
pub fn arw_from_density(density_rad_s_rt_hz: f64) -> f64 {
    density_rad_s_rt_hz / std::f64::consts::SQRT_2
}

/// Inverse of [`arw_from_density`]: one-sided density `N = √2·N_ieee`.
pub fn density_from_arw(arw_rad_rt_s: f64) -> f64 {
    arw_rad_rt_s * std::f64::consts::SQRT_2
}

/// Allan deviation of white rate noise of one-sided density `N` at `tau_s`: `N/√(2τ)`.
pub fn white_adev(density_rad_s_rt_hz: f64, tau_s: f64) -> f64 {
    density_rad_s_rt_hz / (2.0 * tau_s).sqrt()
}

/// Per-sample variance `R = N²·fs/2` of white noise of one-sided density `N` sampled at `fs`
/// (unit²: (rad/s)² for a gyro).
pub fn per_sample_variance(density_per_rt_hz: f64, sample_rate_hz: f64) -> f64 {
    density_per_rt_hz * density_per_rt_hz * sample_rate_hz / 2.0
}

/// One-sided density `N = σ/√(fs/2)` of white samples of standard deviation `sigma` at `fs`.
pub fn density_from_per_sample(sigma: f64, sample_rate_hz: f64) -> f64 {
    sigma / (sample_rate_hz / 2.0).sqrt()
}

/// Flat one-sided density from an RMS quoted over a bandwidth: `N = RMS/√B`
/// (e.g. 300 µg RMS over 100 Hz → 30 µg/√Hz).
pub fn density_from_band_rms(rms: f64, bandwidth_hz: f64) -> f64 {
    rms / bandwidth_hz.sqrt()
}

/// RMS over a bandwidth from a flat one-sided density: `RMS = N·√B`.
pub fn band_rms_from_density(density_per_rt_hz: f64, bandwidth_hz: f64) -> f64 {
    density_per_rt_hz * bandwidth_hz.sqrt()
}

/// Variance of one sample of the angular acceleration `α = (a1 − a2)/L` measured by a pair of
/// accelerometers with independent per-sample noise `sigma_a1_m_s2`, `sigma_a2_m_s2` over a
/// baseline `baseline_m`: `Q = (σ_a1² + σ_a2²)/L²` in (rad/s²)².
pub fn pair_angular_acceleration_variance(
    sigma_a1_m_s2: f64,
    sigma_a2_m_s2: f64,
    baseline_m: f64,
) -> f64 {
    (sigma_a1_m_s2 * sigma_a1_m_s2 + sigma_a2_m_s2 * sigma_a2_m_s2) / (baseline_m * baseline_m)
}

/// rad/√s → °/√h (angle random walk).
pub fn rad_rt_s_to_deg_rt_h(v: f64) -> f64 {
    v * DEG_PER_RAD * SQRT_S_PER_H
}

/// °/√h → rad/√s.
pub fn deg_rt_h_to_rad_rt_s(v: f64) -> f64 {
    v / (DEG_PER_RAD * SQRT_S_PER_H)
}

/// rad/s/√Hz → °/s/√Hz (a density; same number of √Hz).
pub fn rad_s_rt_hz_to_deg_s_rt_hz(v: f64) -> f64 {
    v * DEG_PER_RAD
}

/// rad/s → °/h (bias instability, bias).
pub fn rad_s_to_deg_h(v: f64) -> f64 {
    v * DEG_PER_RAD * S_PER_H
}

/// rad/s/√s → °/h/√h (rate random walk `K`).
pub fn rad_s_rt_s_to_deg_h_rt_h(v: f64) -> f64 {
    v * DEG_PER_RAD * S_PER_H * SQRT_S_PER_H
}

/// rad/s² → °/h² (rate ramp `R`).
pub fn rad_s2_to_deg_h2(v: f64) -> f64 {
    v * DEG_PER_RAD * S_PER_H * S_PER_H
}

/// The filter's noise inputs derived from sensor specifications (docs/design.md §1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FilterNoise {
    /// Gyro per-sample variance `R = N_g²·fs/2`, (rad/s)².
    pub r_rad2_s2: f64,
    /// Angular-acceleration per-sample variance `Q = (σ_a1² + σ_a2²)/L²`, (rad/s²)².
    pub q_rad2_s4: f64,
    /// Process noise added per step, `T²·Q`, (rad/s)².
    pub process_rad2_s2: f64,
    /// Sample rate the variances refer to.
    pub sample_rate_hz: f64,
}

/// `R`, `Q` and `T²Q` from a gyro's one-sided white density and a pair of accelerometers with
/// one-sided white densities over baseline `baseline_m`, all sampled at `sample_rate_hz`
/// (each accelerometer's per-sample σ is `N_a·√(fs/2)`).
pub fn filter_noise(
    gyro_density_rad_s_rt_hz: f64,
    acc1_density_m_s2_rt_hz: f64,
    acc2_density_m_s2_rt_hz: f64,
    baseline_m: f64,
    sample_rate_hz: f64,
) -> FilterNoise {
    let r = per_sample_variance(gyro_density_rad_s_rt_hz, sample_rate_hz);
    let s1 = per_sample_variance(acc1_density_m_s2_rt_hz, sample_rate_hz).sqrt();
    let s2 = per_sample_variance(acc2_density_m_s2_rt_hz, sample_rate_hz).sqrt();
    let q = pair_angular_acceleration_variance(s1, s2, baseline_m);
    let t = 1.0 / sample_rate_hz;
    FilterNoise {
        r_rad2_s2: r,
        q_rad2_s4: q,
        process_rad2_s2: t * t * q,
        sample_rate_hz,
    }
}

/// Gyro `R` from an Allan-plot reading `N_ieee` (rad/√s): `R = N_ieee²·fs`.
pub fn r_from_arw(arw_rad_rt_s: f64, sample_rate_hz: f64) -> f64 {
    per_sample_variance(density_from_arw(arw_rad_rt_s), sample_rate_hz)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gyroaid_core::units::{RAD_PER_DEG, STANDARD_GRAVITY_M_S2};

    #[test]
    fn paper_gyro_per_sample_sigma() {
        // docs/design.md §1: 0.005 °/s/√Hz at 800 Hz has σ = 0.1 °/s per sample.
        let r = per_sample_variance(0.005, 800.0);
        assert!((r.sqrt() - 0.1).abs() < 1e-12);
        assert!((density_from_per_sample(0.1, 800.0) - 0.005).abs() < 1e-15);
    }

    #[test]
    fn arw_unit_chain_round_trips() {
        // 1 °/√h = (π/180)/60 rad/√s.
        let v = deg_rt_h_to_rad_rt_s(1.0);
        assert!((v - RAD_PER_DEG / 60.0).abs() < 1e-18);
        assert!((rad_rt_s_to_deg_rt_h(v) - 1.0).abs() < 1e-12);
        assert!(
            (r_from_arw(arw_from_density(0.01), 800.0) - per_sample_variance(0.01, 800.0)).abs()
                < 1e-15
        );
    }

    #[test]
    fn cf1_pair_over_10_cm() {
        // 300 µg RMS over 100 Hz → 30 µg/√Hz; at 800 Hz σ = 30e-6 g·√400 = 600 µg per sample.
        let n = density_from_band_rms(300e-6 * STANDARD_GRAVITY_M_S2, 100.0);
        let f = filter_noise(0.0, n, n, 0.1, 800.0);
        let sigma = 600e-6 * STANDARD_GRAVITY_M_S2;
        let want = 2.0 * sigma * sigma / 0.01;
        assert!((f.q_rad2_s4 - want).abs() < 1e-12 * want);
        assert!((f.process_rad2_s2 - want / 640_000.0).abs() < 1e-12 * want);
    }
}
