//! The error of the best causal linear estimator of the rate, by two independent methods.
//!
//! 1. **Riccati.** The motion's spectrum is realized as a shaping filter driven by white noise
//!    ([`RateSpectrum`], M1: six states) and joined to the sensor states; the Kalman filter of
//!    that model is the best causal linear estimator of the rate from the samples (for Gaussian
//!    processes the best of all), and its posterior covariance is the error
//!    ([`rate_optimum`]).
//! 2. **Wiener–Hopf.** The best FIR estimator `ω̂_k = Σ_{i<L} h_iᵀ z_{k−i}` solves the normal
//!    equations `Σ_j E[z_{k−i} z_{k−j}ᵀ] h_j = E[ω_k z_{k−i}]`, whose covariances follow
//!    from the spectra alone (inverse FFT of the one-sided cross-spectra on a uniform grid,
//!    trapezoid): no state space, no Riccati equation ([`fir_wiener_rate_error`]). As `L` grows
//!    it falls to the causal optimum from above.

use core::f64::consts::TAU;

use num_complex::Complex64 as C64;
use realfft::RealFftPlanner;

use super::OptimalError;
use super::filter::ModelFilter;
use super::mat::Mat;
use super::metrics::Scenario;
use super::model::{ContinuousModel, MotionPrior};

/// The causal optimum of the rate under the scenario's motion (method 1).
#[derive(Clone, Debug)]
pub struct Optimum {
    /// The optimal filter (the motion's shaping states, then the sensors').
    pub filter: ModelFilter,
    /// Its RMS rate error, rad/s (from the Riccati solution).
    pub rate_error_rms_rad_s: f64,
}

/// The Kalman filter of the scenario's sensors with its motion spectrum as the prior.
pub fn rate_optimum(scenario: &Scenario) -> Result<Optimum, OptimalError> {
    let filter = ModelFilter::design(
        &scenario.sensors,
        MotionPrior::Spectrum(scenario.motion),
        1.0,
    )?;
    Ok(Optimum {
        rate_error_rms_rad_s: filter.model_rate_std_rad_s(),
        filter,
    })
}

/// An open-loop bound for the line-of-sight jitter: the RMS error of the best causal estimate
/// of the LOS angle `∫ω` through a 2nd-order Butterworth high-pass at `corner_hz` (the jitter's
/// definition), from the scenario's sensors under its motion (distortion included), rad. The
/// model of [`rate_optimum`] with two more states driven by the rate,
/// `u = s/(s² + √2 ω_h s + ω_h²) · ω`, and the posterior variance of `u` from its Riccati
/// solution. A loop closed on any rate filter does not reach it: it integrates the filtered
/// rate instead of estimating the angle.
pub fn los_bound(scenario: &Scenario, corner_hz: f64) -> Result<f64, OptimalError> {
    if !(corner_hz.is_finite()
        && corner_hz > 0.0
        && corner_hz < 0.25 * scenario.sensors.sample_rate_hz)
    {
        return Err(OptimalError::OutOfRange {
            parameter: "corner_hz",
            value: corner_hz,
            allowed: "0 < f < fs/4".into(),
        });
    }
    let c = ContinuousModel::new(&scenario.sensors, &MotionPrior::Spectrum(scenario.motion))?;
    let n = c.states();
    let w = TAU * corner_hz;
    let mut a = Mat::zeros(n + 2, n + 2);
    a.set_block(0, 0, &c.a);
    a[(n, n + 1)] = 1.0;
    a[(n + 1, n)] = -w * w;
    a[(n + 1, n + 1)] = -core::f64::consts::SQRT_2 * w;
    for j in 0..n {
        a[(n + 1, j)] = c.rate_row[j];
    }
    let mut wm = Mat::zeros(n + 2, n + 2);
    wm.set_block(0, 0, &c.w);
    let mut h = Mat::zeros(c.measurements(), n + 2);
    h.set_block(0, 0, &c.h);
    let mut target = vec![0.0; n + 2];
    target[n + 1] = 1.0;
    let aug = ContinuousModel {
        a,
        w: wm,
        h,
        r: c.r.clone(),
        rate_row: target.clone(),
        labels: (0..n + 2).map(|i| format!("x{i}")).collect(),
        sample_period_s: c.sample_period_s,
    };
    let steady = aug.discretize().steady()?;
    Ok(steady.p_posterior.quad(&target).max(0.0).sqrt())
}

/// Points of the uniform frequency grid of the covariances (`2¹⁸`: 1.5 mHz at 800 Hz).
const GRID: usize = 1 << 18;

/// The RMS rate error of the best FIR estimator with `taps` taps per channel (method 2),
/// rad/s.
pub fn fir_wiener_rate_error(scenario: &Scenario, taps: usize) -> Result<f64, OptimalError> {
    if !(2..=4096).contains(&taps) {
        return Err(OptimalError::OutOfRange {
            parameter: "taps",
            value: taps as f64,
            allowed: "2 … 4096".into(),
        });
    }
    let s = &scenario.sensors;
    let fs = s.sample_rate_hz;
    let nyquist = 0.5 * fs;
    let channels = if s.has_accel() { 2 } else { 1 };
    let df = nyquist / GRID as f64;
    // One-sided (cross-)spectra on the grid: X = rate → channel response.
    let mut spectra: Vec<Vec<C64>> =
        vec![Vec::with_capacity(GRID + 1); 1 + channels + channels * channels];
    for k in 0..=GRID {
        let f = k as f64 * df;
        let sm = if f > 0.0 { scenario.motion.psd(f) } else { 0.0 };
        let (ng, na) = scenario.noise().psd(f);
        let x = [
            s.gyro_response_at(f),
            C64::new(0.0, TAU * f) * s.accel_response_at(f),
        ];
        let noise = [ng, na];
        // Trapezoid weights.
        let w = if k == 0 || k == GRID { 0.5 * df } else { df };
        spectra[0].push(C64::new(sm * w, 0.0));
        for c in 0..channels {
            // E[ω(k) z_c(k − τ)]: S = 1 · conj(X_c) S_ω.
            spectra[1 + c].push(x[c].conj() * sm * w);
            for d in 0..channels {
                let mut v = x[c] * x[d].conj() * sm;
                if c == d {
                    v += noise[c];
                }
                spectra[1 + channels + c * channels + d].push(v * w);
            }
        }
    }
    // r(τ) = Re Σ_k X_k e^{j2π f_k τ T} for τ = 0 … taps − 1 via a real inverse FFT of length
    // 2·GRID: irfft gives X₀ + X_N(−1)^τ + 2 Re Σ_{0<k<N} X_k e^{jπkτ/N}.
    let mut planner = RealFftPlanner::<f64>::new();
    let inverse = planner.plan_fft_inverse(2 * GRID);
    let cov = |x: &[C64]| -> Vec<f64> {
        let mut spec: Vec<realfft::num_complex::Complex<f64>> = x
            .iter()
            .map(|v| realfft::num_complex::Complex::new(v.re, v.im))
            .collect();
        let (x0, xn) = (spec[0].re, spec[GRID].re);
        spec[0].im = 0.0;
        spec[GRID].im = 0.0;
        let mut out = vec![0.0; 2 * GRID];
        let _ = inverse.process(&mut spec, &mut out);
        (0..taps)
            .map(|t| {
                let sign = if t % 2 == 0 { 1.0 } else { -1.0 };
                0.5 * (out[t] + x0 + xn * sign)
            })
            .collect()
    };
    let r: Vec<Vec<f64>> = spectra.iter().map(|s| cov(s)).collect();
    let r_ww = r[0][0];
    let r_wz = |c: usize, t: usize| r[1 + c][t];
    let r_zz = |c: usize, d: usize, t: usize| r[1 + channels + c * channels + d][t];
    let n = channels * taps;
    let mut m = Mat::zeros(n, n);
    let mut b = vec![0.0; n];
    for c in 0..channels {
        for i in 0..taps {
            b[c * taps + i] = r_wz(c, i);
            for d in 0..channels {
                for j in 0..taps {
                    // E[z_c(k − i) z_d(k − j)] = r_cd(j − i) for j ≥ i, r_dc(i − j) otherwise.
                    m[(c * taps + i, d * taps + j)] = if j >= i {
                        r_zz(c, d, j - i)
                    } else {
                        r_zz(d, c, i - j)
                    };
                }
            }
        }
    }
    let h = m.cholesky_solve(&b).ok_or(OptimalError::OutOfRange {
        parameter: "taps",
        value: taps as f64,
        allowed: "a covariance the grid resolves (not positive definite)".into(),
    })?;
    let explained: f64 = b.iter().zip(&h).map(|(x, y)| x * y).sum();
    Ok((r_ww - explained).max(0.0).sqrt())
}
