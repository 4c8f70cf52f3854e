//! The paper's rate Kalman filter (Lin et al. 2011, eqs. 6–10) and its steady state.
//!
//! # Model and symbols
//!
//! | symbol | meaning | unit (physical reading) |
//! | --- | --- | --- |
//! | `T` | sample period | s |
//! | `x` | state: angular rate `ω` | rad/s |
//! | `α` | control input: measured angular acceleration (`U = T`, eq. 6) | rad/s² |
//! | `z` | measurement: gyro rate (`H = 1`) | rad/s |
//! | `R` | variance of one gyro sample's noise | (rad/s)² |
//! | `Q` | variance of one sample of the measured angular acceleration's noise | (rad/s²)² |
//! | `q` | process noise added to `P` per step: `T²·Q` ([`ProcessNoise::Physical`]) or `Q` ([`ProcessNoise::PaperLiteral`]) | (rad/s)² |
//! | `P` | variance of the rate estimate | (rad/s)² |
//! | `K` | Kalman gain | 1 |
//!
//! One step, with `Φ = 1`:
//!
//! ```text
//! predict:  x⁻ = x + T·α                 P⁻ = P + q                         (eqs. 6, 9)
//! gain:     K  = P⁻ / (P⁻ + R)                                               (eq. 8)
//! update:   x  = x⁻ + K·(z − x⁻)         P  = (1 − K)²·P⁻ + K²·R            (eqs. 7, 10, Joseph)
//! ```
//!
//! With constant `R` and `q` the gain converges to the root of the scalar Riccati equation,
//! `P⁻ = (q + √(q² + 4qR)) / 2`, `K = P⁻ / (P⁻ + R)`. The steady-state filter
//! `x_k = (1 − K)(x_{k−1} + T α_k) + K z_k` is a complementary filter: a first-order low-pass on
//! the gyro, `K / (1 − (1 − K) z⁻¹)`, and the matching path from the acceleration,
//! `T (1 − K) / (1 − (1 − K) z⁻¹)`.
//!
//! # The two readings of R and Q
//!
//! The paper's `R = 35`, `Q = 0.3` are in unstated raw units (see docs/design.md §1). In the physical
//! reading (`q = T²Q`, SI units) `R = N_g²·fs/2` for a gyro white-noise density `N_g` and
//! `Q = (σ_a1² + σ_a2²)/L²` for an accelerometer pair. The paper-literal reading adds `Q` per
//! step (`Γ = 1`); use it to see what the published numbers do.
//!
//! # Missing and bad samples
//!
//! * A NaN gyro sample skips the update (the estimate is the prediction).
//! * A NaN acceleration predicts with zero acceleration and adds the configured
//!   [`RateKalmanConfig::missing_accel_q`] to `P⁻` instead of `q`, so the gyro takes over.
//! * With [`RateKalmanConfig::innovation_gate`] set, a gyro sample whose normalized innovation
//!   `(z − x⁻)² / (P⁻ + R)` exceeds the threshold (chi-square, one degree of freedom) is rejected
//!   (the update is skipped) and counted.
//!
//! # Speed
//!
//! Once `P` stops changing (to within one part in `2⁻⁵⁰` of itself for a few steps), the
//! time-varying filter switches to its converged gain and runs the complementary-filter form,
//! one multiply-add on the loop-carried path; any missing or rejected sample switches it back.
//!
//! Both filters implement [`crate::filter::RateFilter`]; its block method
//! [`step_slice`](crate::filter::RateFilter::step_slice) runs the steady-state filter on four
//! interleaved recursions.

use num_traits::Float;

use crate::error::{Error, positive, representable, sample_period, variance};
use crate::filter::{RateFilter, SampleCounts};
use crate::real::Real;
use crate::response::{Evaluator, Response};

/// How the acceleration noise `Q` enters the covariance prediction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ProcessNoise {
    /// `P⁻ = P + T²·Q`: `Q` is the variance of the angular acceleration, (rad/s²)².
    #[default]
    Physical,
    /// `P⁻ = P + Q` (`Γ = 1`): the paper's numbers taken literally, per step, raw units.
    PaperLiteral,
}

/// Parameters of a [`RateKalman`], validated by [`RateKalman::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateKalmanConfig {
    /// Sample period `T`, s.
    pub sample_period_s: f64,
    /// `R`: variance of one gyro sample's noise, (rad/s)² (> 0).
    pub r: f64,
    /// `Q`: variance of one sample of the angular acceleration's noise (≥ 0); (rad/s²)² in the
    /// physical reading.
    pub q: f64,
    /// Which reading of `Q` (see the module docs).
    pub process_noise: ProcessNoise,
    /// Chi-square threshold (one degree of freedom) above which a gyro sample is rejected;
    /// `None` turns the gate off. 10.83 rejects 0.1 % of good samples.
    pub innovation_gate: Option<f64>,
    /// Process noise added to `P⁻` in place of `q` when the acceleration is missing (NaN),
    /// (rad/s)² per step; `None` takes `R` (the rate may change by about one gyro σ per step).
    pub missing_accel_q: Option<f64>,
}

impl RateKalmanConfig {
    /// A physical-reading configuration without gate, `missing_accel_q = R`.
    pub fn physical(sample_period_s: f64, r: f64, q: f64) -> Self {
        Self {
            sample_period_s,
            r,
            q,
            process_noise: ProcessNoise::Physical,
            innovation_gate: None,
            missing_accel_q: None,
        }
    }

    /// The paper's numbers read literally: `T = 1.25 ms`, `R = 35`, `Q = 0.3` per step.
    pub fn paper_literal() -> Self {
        Self {
            sample_period_s: 0.00125,
            r: 35.0,
            q: 0.3,
            process_noise: ProcessNoise::PaperLiteral,
            innovation_gate: None,
            missing_accel_q: None,
        }
    }

    /// The process noise per step, `q`.
    pub fn q_per_step(&self) -> f64 {
        match self.process_noise {
            ProcessNoise::Physical => self.sample_period_s * self.sample_period_s * self.q,
            ProcessNoise::PaperLiteral => self.q,
        }
    }
}

/// The steady state of the scalar Riccati equation for process noise `q` and measurement
/// noise `r` per step: `(P⁻, K)`, with `P⁻ = (q + √(q² + 4qr))/2` and `K = P⁻/(P⁻ + r)`.
pub fn steady_state(q: f64, r: f64) -> (f64, f64) {
    // (q + √(q² + 4qr))/2 written without cancellation: for q ≪ r it is ≈ √(qr).
    let p_prior = if q == 0.0 {
        0.0
    } else {
        2.0 * q * r / (-q + Float::sqrt(q * q + 4.0 * q * r))
    };
    let p_prior = if p_prior.is_finite() {
        p_prior
    } else {
        (q + Float::sqrt(q * q + 4.0 * q * r)) / 2.0
    };
    (p_prior, p_prior / (p_prior + r))
}

/// The paper's time-varying rate Kalman filter (configuration; the estimate is a
/// [`RateState`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateKalman<T> {
    t: T,
    r: T,
    q_step: T,
    missing_q_step: T,
    gate: T,
    steady_p_prior: f64,
    steady_k: f64,
}

/// The estimate of a [`RateKalman`] and its counters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateState<T> {
    /// Rate estimate `x`, rad/s (after the last update).
    pub x: T,
    /// Its variance `P`, (rad/s)².
    pub p: T,
    /// Gain of the last update (0 when it was skipped).
    pub k: T,
    /// Gyro samples rejected by the innovation gate.
    pub rejected: u32,
    /// Gyro samples that were NaN.
    pub missing_gyro: u32,
    /// Acceleration samples that were NaN.
    pub missing_accel: u32,
    /// Steps in a row in which `P` did not change (for the switch to the converged gain).
    settled: u8,
    /// Converged-gain coefficients `[1 − K, (1 − K)·T, K]`, valid when `settled` is full.
    coeffs: [T; 3],
}

/// Number of unchanged steps of `P` after which the converged gain takes over.
const SETTLE_STEPS: u8 = 4;

impl<T: Real> RateKalman<T> {
    /// Validates the configuration (every error names its field).
    pub fn new(config: RateKalmanConfig) -> Result<Self, Error> {
        let t = sample_period(config.sample_period_s)?;
        let r = variance("r", config.r, false)?;
        let q = variance("q", config.q, true)?;
        let cfg = RateKalmanConfig {
            sample_period_s: t,
            r,
            q,
            ..config
        };
        let q_step = cfg.q_per_step();
        let gate = match config.innovation_gate {
            Some(g) => positive("innovation_gate", g)?,
            None => f64::INFINITY,
        };
        let missing = match config.missing_accel_q {
            Some(m) => variance("missing_accel_q", m, true)?,
            None => r,
        };
        let (steady_p_prior, steady_k) = steady_state(q_step, r);
        // Products of the parameters must stay representable too (T·α, P⁻ + R, K²R).
        representable::<T>("q", q_step)?;
        representable::<T>("r", r * r)?;
        representable::<T>("sample_period_s", t * t)?;
        Ok(Self {
            t: representable("sample_period_s", t)?,
            r: representable("r", r)?,
            q_step: representable("q", q_step)?,
            missing_q_step: representable("missing_accel_q", missing)?,
            gate: if gate.is_finite() {
                representable("innovation_gate", gate)?
            } else {
                T::infinity()
            },
            steady_p_prior,
            steady_k,
        })
    }

    /// An estimate starting at rate `x0` (rad/s) with variance `p0` ((rad/s)², ≥ 0).
    pub fn state(&self, x0: T, p0: T) -> RateState<T> {
        let p0 = if p0 >= T::zero() { p0 } else { T::zero() };
        RateState {
            x: x0,
            p: p0,
            k: T::zero(),
            rejected: 0,
            missing_gyro: 0,
            missing_accel: 0,
            settled: 0,
            coeffs: [T::zero(); 3],
        }
    }

    /// An estimate starting at the steady-state posterior variance (no start-up transient in the
    /// gain), rate `x0`.
    pub fn steady_state_start(&self, x0: T) -> RateState<T> {
        self.state(x0, T::from_f64((1.0 - self.steady_k) * self.steady_p_prior))
    }

    /// The closed-form steady-state gain `K`.
    pub fn steady_state_gain(&self) -> f64 {
        self.steady_k
    }

    /// The closed-form steady-state a-priori variance `P⁻`, (rad/s)².
    pub fn steady_state_prior_variance(&self) -> f64 {
        self.steady_p_prior
    }

    /// The process noise per step `q`, (rad/s)².
    pub fn q_per_step(&self) -> T {
        self.q_step
    }

    /// `R`, (rad/s)².
    pub fn r(&self) -> T {
        self.r
    }

    /// The sample period `T`, s.
    pub fn sample_period_s(&self) -> T {
        self.t
    }

    /// The steady-state filter with this filter's converged gain.
    pub fn steady(&self) -> SteadyStateRate<T> {
        SteadyStateRate::from_gain(self.t, T::from_f64(self.steady_k))
    }

    /// One step: gyro rate `z` (rad/s) and angular acceleration `α` (rad/s²) of the same sample
    /// instant; returns the updated rate estimate.
    #[inline]
    pub fn step(&self, s: &mut RateState<T>, gyro_rad_s: T, accel_rad_s2: T) -> T {
        if s.settled >= SETTLE_STEPS && !gyro_rad_s.is_nan() && !accel_rad_s2.is_nan() {
            let [c1, c2, k] = s.coeffs;
            if self.gate.is_infinite() {
                s.x = c1 * s.x + (c2 * accel_rad_s2 + k * gyro_rad_s);
                return s.x;
            }
            let x_prior = s.x + self.t * accel_rad_s2;
            let nu = gyro_rad_s - x_prior;
            if nu * nu <= self.gate * (s.p + self.q_step + self.r) {
                s.x = c1 * s.x + (c2 * accel_rad_s2 + k * gyro_rad_s);
                return s.x;
            }
        }
        self.step_full(s, gyro_rad_s, accel_rad_s2)
    }

    /// The textbook step (eqs. 6–10), tracking `P`.
    #[inline]
    fn step_full(&self, s: &mut RateState<T>, gyro_rad_s: T, accel_rad_s2: T) -> T {
        let (x_prior, p_prior) = if accel_rad_s2.is_nan() {
            s.missing_accel = s.missing_accel.saturating_add(1);
            (s.x, s.p + self.missing_q_step)
        } else {
            (s.x + self.t * accel_rad_s2, s.p + self.q_step)
        };
        if gyro_rad_s.is_nan() {
            s.missing_gyro = s.missing_gyro.saturating_add(1);
            return self.skip_update(s, x_prior, p_prior);
        }
        let nu = gyro_rad_s - x_prior;
        let innovation_var = p_prior + self.r;
        if nu * nu > self.gate * innovation_var {
            s.rejected = s.rejected.saturating_add(1);
            return self.skip_update(s, x_prior, p_prior);
        }
        let k = p_prior / innovation_var;
        let one_minus_k = T::one() - k;
        let p = one_minus_k * one_minus_k * p_prior + k * k * self.r;
        s.x = x_prior + k * nu;
        // Converged when P no longer moves: then K is its fixed point to rounding.
        if !accel_rad_s2.is_nan() && (p - s.p).abs() <= p * T::from_f64(Float::powi(2f64, -50)) {
            if s.settled < SETTLE_STEPS {
                s.settled += 1;
            }
            s.coeffs = [one_minus_k, one_minus_k * self.t, k];
        } else {
            s.settled = 0;
        }
        s.p = p;
        s.k = k;
        s.x
    }

    #[inline]
    fn skip_update(&self, s: &mut RateState<T>, x_prior: T, p_prior: T) -> T {
        s.x = x_prior;
        s.p = p_prior;
        s.k = T::zero();
        s.settled = 0;
        s.x
    }

    /// Response of the converged filter from the gyro input to the output (unitless).
    pub fn gyro_path_response(&self, freq_hz: T) -> Response<T> {
        self.steady().gyro_path_response(freq_hz)
    }

    /// Response of the converged filter from the angular-acceleration input to the output, s.
    pub fn accel_path_response(&self, freq_hz: T) -> Response<T> {
        self.steady().accel_path_response(freq_hz)
    }
}

/// The steady-state rate filter: `x_k = (1 − K)(x_{k−1} + T α_k) + K z_k`.
///
/// One multiply-add on the loop-carried path per sample. A NaN gyro sample predicts only
/// (`x = x + T α`); a NaN acceleration is taken as zero. Use [`RateKalman`] for gating and for
/// covariance-aware handling of missing samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyStateRate<T> {
    t: T,
    k: T,
    c1: T,
    c2: T,
}

/// The state of a [`SteadyStateRate`]: the rate estimate, rad/s.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SteadyRateState<T> {
    /// Rate estimate, rad/s.
    pub x: T,
}

impl<T: Real> SteadyStateRate<T> {
    /// The steady-state filter for a configuration (gain from the closed form).
    pub fn new(config: RateKalmanConfig) -> Result<Self, Error> {
        Ok(RateKalman::<T>::new(config)?.steady())
    }

    /// A filter with gain `k` (0 < k ≤ 1) and sample period `sample_period_s`.
    pub fn with_gain(sample_period_s: f64, k: f64) -> Result<Self, Error> {
        let t = positive("sample_period_s", sample_period_s)?;
        let k = positive("k", k)?;
        if k > 1.0 {
            return Err(Error::OutOfRange {
                parameter: "k",
                value: k,
                min: 0.0,
                max: 1.0,
            });
        }
        Ok(Self::from_gain(T::from_f64(t), T::from_f64(k)))
    }

    fn from_gain(t: T, k: T) -> Self {
        let c1 = T::one() - k;
        Self {
            t,
            k,
            c1,
            c2: c1 * t,
        }
    }

    /// The gain `K`.
    pub fn gain(&self) -> T {
        self.k
    }

    /// The sample period, s.
    pub fn sample_period_s(&self) -> T {
        self.t
    }

    /// One step; returns the rate estimate.
    #[inline(always)]
    pub fn step(&self, s: &mut SteadyRateState<T>, gyro_rad_s: T, accel_rad_s2: T) -> T {
        let a = if accel_rad_s2.is_nan() {
            T::zero()
        } else {
            accel_rad_s2
        };
        s.x = if gyro_rad_s.is_nan() {
            s.x + self.t * a
        } else {
            self.c1 * s.x + (self.c2 * a + self.k * gyro_rad_s)
        };
        s.x
    }

    /// Samples per block of the fast path of [`step_slice`](RateFilter::step_slice).
    pub const BLOCK: usize = 256;

    /// Response from the gyro input to the output: `K / (1 − (1 − K) z⁻¹)`, unitless.
    pub fn gyro_path_response(&self, freq_hz: T) -> Response<T> {
        let fs = T::one() / self.t;
        let mut e = Evaluator::new(freq_hz, fs);
        e.factor(
            [self.k, T::zero(), T::zero()],
            [T::one(), -self.c1, T::zero()],
        );
        e.finish(freq_hz, fs)
    }

    /// Response from the angular-acceleration input to the output:
    /// `T (1 − K) / (1 − (1 − K) z⁻¹)`, s (rad/s out per rad/s² in).
    pub fn accel_path_response(&self, freq_hz: T) -> Response<T> {
        let fs = T::one() / self.t;
        let mut e = Evaluator::new(freq_hz, fs);
        e.factor(
            [self.c2, T::zero(), T::zero()],
            [T::one(), -self.c1, T::zero()],
        );
        e.finish(freq_hz, fs)
    }
}

impl<T: Real> RateFilter<T> for RateKalman<T> {
    type State = RateState<T>;

    #[inline(always)]
    fn step(&self, state: &mut RateState<T>, gyro_rad_s: T, accel_rad_s2: T) -> T {
        RateKalman::step(self, state, gyro_rad_s, accel_rad_s2)
    }

    /// At the rate, with the steady-state posterior variance `(1 − K) P⁻`
    /// ([`steady_state_start`](RateKalman::steady_state_start)).
    fn start(&self, rate_rad_s: T) -> RateState<T> {
        self.steady_state_start(rate_rad_s)
    }

    fn sample_rate_hz(&self) -> T {
        T::one() / self.t
    }

    fn uses_acceleration(&self) -> bool {
        true
    }

    fn steady_gain(&self) -> Option<T> {
        Some(T::from_f64(self.steady_k))
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.gyro_path_response(freq_hz)
    }

    fn accel_response(&self, freq_hz: T) -> Option<Response<T>> {
        Some(self.accel_path_response(freq_hz))
    }

    fn counts(&self, state: &RateState<T>) -> Option<SampleCounts> {
        Some(SampleCounts {
            missing_gyro: state.missing_gyro,
            missing_accel: state.missing_accel,
            rejected: state.rejected,
        })
    }
}

impl<T: Real> RateFilter<T> for SteadyStateRate<T> {
    type State = SteadyRateState<T>;

    #[inline(always)]
    fn step(&self, state: &mut SteadyRateState<T>, gyro_rad_s: T, accel_rad_s2: T) -> T {
        SteadyStateRate::step(self, state, gyro_rad_s, accel_rad_s2)
    }

    /// Blocks of [`BLOCK`](SteadyStateRate::BLOCK) samples without NaN take a fast path: the
    /// drive terms `u_j = (1 − K) T α_j + K z_j` are computed off the chain, the recursion
    /// `x_j = (1 − K) x_{j−1} + u_j` runs on four interleaved sub-blocks at once (four
    /// independent chains), and sub-blocks 2–4 are then corrected by `(1 − K)^{j+1} x_start`.
    /// The same recursion, reassociated: results agree with [`step`](RateFilter::step) to a
    /// few ulp.
    fn step_slice(
        &self,
        s: &mut SteadyRateState<T>,
        gyro_rad_s: &[T],
        accel_rad_s2: &[T],
        out_rad_s: &mut [T],
    ) {
        const LANES: usize = 4;
        const LANE: usize = SteadyStateRate::<f64>::BLOCK / LANES;
        const BLOCK: usize = SteadyStateRate::<f64>::BLOCK;
        let n = gyro_rad_s.len().min(out_rad_s.len());
        let m = n.min(accel_rad_s2.len());
        let (gyro, accel, out) = (&gyro_rad_s[..m], &accel_rad_s2[..m], &mut out_rad_s[..m]);
        let c1 = self.c1;
        let mut powers = [T::zero(); LANE];
        let mut p = c1;
        for v in powers.iter_mut() {
            *v = p;
            p = p * c1;
        }
        let mut blocks_in = gyro.chunks_exact(BLOCK).zip(accel.chunks_exact(BLOCK));
        let mut blocks_out = out.chunks_exact_mut(BLOCK);
        for ((g, a), o) in (&mut blocks_in).zip(&mut blocks_out) {
            if g.iter().zip(a).any(|(z, a)| z.is_nan() || a.is_nan()) {
                for ((o, &z), &a) in o.iter_mut().zip(g).zip(a) {
                    *o = self.step(s, z, a);
                }
                continue;
            }
            for ((o, &z), &a) in o.iter_mut().zip(g).zip(a) {
                *o = self.c2 * a + self.k * z;
            }
            let mut acc = [s.x, T::zero(), T::zero(), T::zero()];
            for j in 0..LANE {
                for (l, v) in acc.iter_mut().enumerate() {
                    *v = c1 * *v + o[l * LANE + j];
                    o[l * LANE + j] = *v;
                }
            }
            let mut x_end = o[LANE - 1];
            for lane in o.chunks_exact_mut(LANE).skip(1) {
                for (v, &pw) in lane.iter_mut().zip(&powers) {
                    *v = *v + pw * x_end;
                }
                x_end = lane[LANE - 1];
            }
            s.x = x_end;
        }
        for k in m - m % BLOCK..n {
            let a = if k < m { accel_rad_s2[k] } else { T::nan() };
            out_rad_s[k] = self.step(s, gyro_rad_s[k], a);
        }
    }

    fn start(&self, rate_rad_s: T) -> SteadyRateState<T> {
        SteadyRateState { x: rate_rad_s }
    }

    fn sample_rate_hz(&self) -> T {
        T::one() / self.t
    }

    fn uses_acceleration(&self) -> bool {
        true
    }

    fn steady_gain(&self) -> Option<T> {
        Some(self.k)
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.gyro_path_response(freq_hz)
    }

    fn accel_response(&self, freq_hz: T) -> Option<Response<T>> {
        Some(self.accel_path_response(freq_hz))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_literal_gain_matches_design_note() {
        // docs/design.md §1: R = 35, Q = 0.3 per step give K ≈ 0.088.
        let kf = RateKalman::<f64>::new(RateKalmanConfig::paper_literal()).unwrap();
        let (p, k) = (kf.steady_state_prior_variance(), kf.steady_state_gain());
        assert!((p - 3.394).abs() < 1e-3, "{p}");
        assert!((k - 0.0884).abs() < 1e-4, "{k}");
        // The closed form solves P⁻ = (P⁻ R / (P⁻ + R)) + q to rounding.
        assert!((p - (p * 35.0 / (p + 35.0) + 0.3)).abs() < 1e-12);
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut c = RateKalmanConfig::physical(0.00125, 1e-6, 1.0);
        c.r = -1.0;
        assert_eq!(
            RateKalman::<f32>::new(c),
            Err(Error::NotPositive {
                parameter: "r",
                value: -1.0
            })
        );
        c.r = 1e-6;
        c.innovation_gate = Some(f64::NAN);
        assert_eq!(
            RateKalman::<f32>::new(c),
            Err(Error::NonFinite {
                parameter: "innovation_gate"
            })
        );
    }
}
