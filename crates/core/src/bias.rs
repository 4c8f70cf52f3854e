//! The bias-aware rate filter: state `[ω, b_α]` (docs/design.md §1, "Beyond the paper").
//!
//! A constant error `b` in the measured angular acceleration makes the paper's filter sit off by
//! `T·b/K`. This filter estimates the bias as a slow random walk; the gyro makes it observable.
//!
//! # Model
//!
//! ```text
//! x = [ω, b]ᵀ            F = [[1, −T], [0, 1]]     B = [T, 0]ᵀ      H = [1, 0]
//! predict:  x⁻ = F x + B α         P⁻ = F P Fᵀ + diag(q, q_b)
//! update:   K = P⁻Hᵀ / (H P⁻ Hᵀ + R)
//!           x = x⁻ + K (z − H x⁻)  P = (I − K H) P⁻ (I − K H)ᵀ + K R Kᵀ     (Joseph form)
//! ```
//!
//! `ω` in rad/s, `b` in rad/s², `q` = `T²·Q` or `Q` as in [`kalman`](crate::kalman), and `q_b`
//! the bias random walk per step, (rad/s²)². Missing samples and the innovation gate behave as in
//! [`RateKalman`](crate::kalman::RateKalman). The steady state is solved at construction by the
//! structure-preserving doubling algorithm (quadratic convergence), which the response functions
//! and [`SteadyStateBiasAware`] use.

use crate::error::{Error, positive, representable, sample_period, variance};
use crate::filter::{RateFilter, SampleCounts};
use crate::kalman::{ProcessNoise, RateKalmanConfig};
use crate::real::Real;
use crate::response::{Evaluator, Response};

/// Parameters of a [`BiasAwareKalman`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasAwareConfig {
    /// The rate part: `T`, `R`, `Q`, reading, gate, missing-acceleration noise.
    pub rate: RateKalmanConfig,
    /// `q_b`: random-walk variance of the acceleration bias per step, (rad/s²)² (> 0).
    pub bias_q_per_step: f64,
}

impl BiasAwareConfig {
    /// The bias random walk per step for a bias that wanders by `sigma_rad_s2` (rad/s²) over
    /// `time_s` seconds at sample period `sample_period_s`: `q_b = σ² T / time`.
    pub fn bias_q_for_drift(sigma_rad_s2: f64, time_s: f64, sample_period_s: f64) -> f64 {
        sigma_rad_s2 * sigma_rad_s2 * sample_period_s / time_s
    }
}

/// 2×2 symmetric matrix `[[p00, p01], [p01, p11]]`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Sym2<T> {
    /// Element (0, 0).
    pub p00: T,
    /// Elements (0, 1) and (1, 0).
    pub p01: T,
    /// Element (1, 1).
    pub p11: T,
}

/// The smallest bias variance a started filter assumes, (rad/s²)²: a bias of the order of
/// 1 rad/s² (0.1 g over a 0.1 m baseline) is not known in advance.
pub const START_BIAS_VARIANCE_RAD2_S4: f64 = 1.0;

/// The bias-aware filter (configuration; the estimate is a [`BiasAwareState`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasAwareKalman<T> {
    t: T,
    r: T,
    q_step: T,
    q_bias: T,
    missing_q_step: T,
    gate: T,
    steady_prior: Sym2<f64>,
    steady_gain: [f64; 2],
}

/// The estimate of a [`BiasAwareKalman`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasAwareState<T> {
    /// Rate estimate, rad/s.
    pub rate: T,
    /// Angular-acceleration bias estimate, rad/s².
    pub bias: T,
    /// Covariance of `[rate, bias]`.
    pub p: Sym2<T>,
    /// Gain of the last update (zeros when skipped).
    pub k: [T; 2],
    /// Gyro samples rejected by the innovation gate.
    pub rejected: u32,
    /// Gyro samples that were NaN.
    pub missing_gyro: u32,
    /// Acceleration samples that were NaN.
    pub missing_accel: u32,
}

impl<T: Real> BiasAwareKalman<T> {
    /// Validates the configuration and solves the steady state.
    pub fn new(config: BiasAwareConfig) -> Result<Self, Error> {
        let c = config.rate;
        let t = sample_period(c.sample_period_s)?;
        let r = variance("r", c.r, false)?;
        let q = variance("q", c.q, true)?;
        let q_bias = variance("bias_q_per_step", config.bias_q_per_step, false)?;
        let q_step = match c.process_noise {
            ProcessNoise::Physical => t * t * q,
            ProcessNoise::PaperLiteral => q,
        };
        let gate = match c.innovation_gate {
            Some(g) => positive("innovation_gate", g)?,
            None => f64::INFINITY,
        };
        let missing = match c.missing_accel_q {
            Some(m) => variance("missing_accel_q", m, true)?,
            None => r,
        };
        // Products the step forms must stay representable in `T` (T²·P, K²·R).
        representable::<T>("sample_period_s", t * t)?;
        representable::<T>("r", r * r)?;
        let steady_prior = solve_dare(t, r, q_step, q_bias)?;
        let s = steady_prior.p00 + r;
        let steady_gain = [steady_prior.p00 / s, steady_prior.p01 / s];
        Ok(Self {
            t: representable("sample_period_s", t)?,
            r: representable("r", r)?,
            q_step: representable("q", q_step)?,
            q_bias: representable("bias_q_per_step", q_bias)?,
            missing_q_step: representable("missing_accel_q", missing)?,
            gate: if gate.is_finite() {
                representable("innovation_gate", gate)?
            } else {
                T::infinity()
            },
            steady_prior,
            steady_gain,
        })
    }

    /// An estimate starting at `rate0` (rad/s) and `bias0` (rad/s²) with covariance `p0`.
    pub fn state(&self, rate0: T, bias0: T, p0: Sym2<T>) -> BiasAwareState<T> {
        BiasAwareState {
            rate: rate0,
            bias: bias0,
            p: p0,
            k: [T::zero(); 2],
            rejected: 0,
            missing_gyro: 0,
            missing_accel: 0,
        }
    }

    /// An estimate starting at `rate0` (rad/s) with the bias unknown: bias 0, covariance the
    /// steady-state prior with the bias variance raised to at least
    /// [`START_BIAS_VARIANCE_RAD2_S4`], so the rate starts without a transient and the bias is
    /// learned at the filter's fastest. [`RateFilter::start`] is this.
    pub fn unknown_bias_start(&self, rate0: T) -> BiasAwareState<T> {
        let p = self.steady_prior;
        self.state(
            rate0,
            T::zero(),
            Sym2 {
                p00: T::from_f64(p.p00),
                p01: T::from_f64(p.p01),
                p11: T::from_f64(p.p11.max(START_BIAS_VARIANCE_RAD2_S4)),
            },
        )
    }

    /// The steady-state a-priori covariance (solution of the filter's Riccati equation).
    pub fn steady_state_prior(&self) -> Sym2<f64> {
        self.steady_prior
    }

    /// The steady-state gain `[k_rate, k_bias]`.
    pub fn steady_state_gain(&self) -> [f64; 2] {
        self.steady_gain
    }

    /// The steady-state filter with this filter's converged gain.
    pub fn steady(&self) -> SteadyStateBiasAware<T> {
        SteadyStateBiasAware {
            t: self.t,
            k: self.steady_gain.map(T::from_f64),
        }
    }

    /// One step: gyro rate (rad/s) and measured angular acceleration (rad/s²); returns the rate.
    #[inline]
    pub fn step(&self, s: &mut BiasAwareState<T>, gyro_rad_s: T, accel_rad_s2: T) -> T {
        let t = self.t;
        let Sym2 { p00, p01, p11 } = s.p;
        // F P Fᵀ
        let mut a00 = p00 - (t + t) * p01 + t * t * p11;
        let a01 = p01 - t * p11;
        let a11 = p11 + self.q_bias;
        let rate_prior = if accel_rad_s2.is_nan() {
            s.missing_accel = s.missing_accel.saturating_add(1);
            a00 = a00 + self.missing_q_step;
            s.rate - t * s.bias
        } else {
            a00 = a00 + self.q_step;
            s.rate + t * (accel_rad_s2 - s.bias)
        };
        let prior = Sym2 {
            p00: a00,
            p01: a01,
            p11: a11,
        };
        if gyro_rad_s.is_nan() {
            s.missing_gyro = s.missing_gyro.saturating_add(1);
            return self.skip(s, rate_prior, prior);
        }
        let nu = gyro_rad_s - rate_prior;
        let sv = a00 + self.r;
        if nu * nu > self.gate * sv {
            s.rejected = s.rejected.saturating_add(1);
            return self.skip(s, rate_prior, prior);
        }
        let k0 = a00 / sv;
        let k1 = a01 / sv;
        let m = T::one() - k0;
        // Joseph form, written out for the 2×2 case.
        let r = self.r;
        let p00 = m * m * a00 + k0 * k0 * r;
        let p01 = m * (a01 - k1 * a00) + k0 * k1 * r;
        // The (1, 1) element cancels when the rate is known much better than the bias; keep
        // the covariance positive semi-definite so rounding cannot turn the gain non-finite
        // (fuzz target `filter_step`, crash-f2906e7b).
        let p11 = (k1 * k1 * a00 - (k1 + k1) * a01 + a11 + k1 * k1 * r).max(T::zero());
        let bound = (p00 * p11).sqrt();
        s.p = Sym2 {
            p00,
            p01: p01.max(-bound).min(bound),
            p11,
        };
        s.rate = rate_prior + k0 * nu;
        s.bias = s.bias + k1 * nu;
        s.k = [k0, k1];
        s.rate
    }

    #[inline]
    fn skip(&self, s: &mut BiasAwareState<T>, rate_prior: T, prior: Sym2<T>) -> T {
        s.rate = rate_prior;
        s.p = prior;
        s.k = [T::zero(); 2];
        s.rate
    }

    /// Response of the converged filter from the gyro to the rate output (unitless).
    pub fn gyro_path_response(&self, freq_hz: T) -> Response<T> {
        self.steady().gyro_path_response(freq_hz)
    }

    /// Response of the converged filter from the angular acceleration to the rate output, s.
    pub fn accel_path_response(&self, freq_hz: T) -> Response<T> {
        self.steady().accel_path_response(freq_hz)
    }
}

/// The bias-aware filter at its converged gain `[k_rate, k_bias]`:
/// `ω⁻ = ω + T(α − b)`, `ν = z − ω⁻`, `ω = ω⁻ + k_rate ν`, `b = b + k_bias ν`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyStateBiasAware<T> {
    t: T,
    k: [T; 2],
}

/// The state of a [`SteadyStateBiasAware`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SteadyBiasState<T> {
    /// Rate estimate, rad/s.
    pub rate: T,
    /// Acceleration bias estimate, rad/s².
    pub bias: T,
}

impl<T: Real> SteadyStateBiasAware<T> {
    /// The gain `[k_rate, k_bias]`.
    pub fn gain(&self) -> [T; 2] {
        self.k
    }

    /// One step. A NaN gyro predicts only; a NaN acceleration is taken as the bias (no input).
    #[inline(always)]
    pub fn step(&self, s: &mut SteadyBiasState<T>, gyro_rad_s: T, accel_rad_s2: T) -> T {
        let a = if accel_rad_s2.is_nan() {
            s.bias
        } else {
            accel_rad_s2
        };
        let prior = s.rate + self.t * (a - s.bias);
        if gyro_rad_s.is_nan() {
            s.rate = prior;
            return prior;
        }
        let nu = gyro_rad_s - prior;
        s.rate = prior + self.k[0] * nu;
        s.bias = s.bias + self.k[1] * nu;
        s.rate
    }

    /// Closed-loop matrices `A = (I − K H) F`: returns `(A, b_gyro, b_accel)`.
    fn closed_loop(&self) -> ([[T; 2]; 2], [T; 2], [T; 2]) {
        let t = self.t;
        let [k0, k1] = self.k;
        let m = T::one() - k0;
        let a = [[m, -t * m], [-k1, T::one() + k1 * t]];
        (a, [k0, k1], [m * t, -k1 * t])
    }

    /// Rate output per input through `x_k = A x_{k−1} + b u_k`:
    /// `(b0 + (a01 b1 − a11 b0) z⁻¹) / (1 − tr(A) z⁻¹ + det(A) z⁻²)`.
    fn path(&self, b: [T; 2], freq_hz: T) -> Response<T> {
        let (a, _, _) = self.closed_loop();
        let fs = T::one() / self.t;
        let mut e = Evaluator::new(freq_hz, fs);
        let num = [b[0], a[0][1] * b[1] - a[1][1] * b[0], T::zero()];
        let tr = a[0][0] + a[1][1];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        e.factor(num, [T::one(), -tr, det]);
        e.finish(freq_hz, fs)
    }

    /// Response from the gyro input to the rate output (unitless).
    pub fn gyro_path_response(&self, freq_hz: T) -> Response<T> {
        let (_, bz, _) = self.closed_loop();
        self.path(bz, freq_hz)
    }

    /// Response from the angular-acceleration input to the rate output, s.
    pub fn accel_path_response(&self, freq_hz: T) -> Response<T> {
        let (_, _, ba) = self.closed_loop();
        self.path(ba, freq_hz)
    }
}

impl<T: Real> RateFilter<T> for BiasAwareKalman<T> {
    type State = BiasAwareState<T>;

    #[inline(always)]
    fn step(&self, state: &mut BiasAwareState<T>, gyro_rad_s: T, accel_rad_s2: T) -> T {
        BiasAwareKalman::step(self, state, gyro_rad_s, accel_rad_s2)
    }

    /// [`unknown_bias_start`](BiasAwareKalman::unknown_bias_start).
    fn start(&self, rate_rad_s: T) -> BiasAwareState<T> {
        self.unknown_bias_start(rate_rad_s)
    }

    fn sample_rate_hz(&self) -> T {
        T::one() / self.t
    }

    fn uses_acceleration(&self) -> bool {
        true
    }

    /// `k_rate`, the rate element of the steady-state gain.
    fn steady_gain(&self) -> Option<T> {
        Some(T::from_f64(self.steady_gain[0]))
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.gyro_path_response(freq_hz)
    }

    fn accel_response(&self, freq_hz: T) -> Option<Response<T>> {
        Some(self.accel_path_response(freq_hz))
    }

    fn counts(&self, state: &BiasAwareState<T>) -> Option<SampleCounts> {
        Some(SampleCounts {
            missing_gyro: state.missing_gyro,
            missing_accel: state.missing_accel,
            rejected: state.rejected,
        })
    }
}

impl<T: Real> RateFilter<T> for SteadyStateBiasAware<T> {
    type State = SteadyBiasState<T>;

    #[inline(always)]
    fn step(&self, state: &mut SteadyBiasState<T>, gyro_rad_s: T, accel_rad_s2: T) -> T {
        SteadyStateBiasAware::step(self, state, gyro_rad_s, accel_rad_s2)
    }

    /// At the rate with zero bias.
    fn start(&self, rate_rad_s: T) -> SteadyBiasState<T> {
        SteadyBiasState {
            rate: rate_rad_s,
            bias: T::zero(),
        }
    }

    fn sample_rate_hz(&self) -> T {
        T::one() / self.t
    }

    fn uses_acceleration(&self) -> bool {
        true
    }

    /// `k_rate`, the rate element of the gain.
    fn steady_gain(&self) -> Option<T> {
        Some(self.k[0])
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.gyro_path_response(freq_hz)
    }

    fn accel_response(&self, freq_hz: T) -> Option<Response<T>> {
        Some(self.accel_path_response(freq_hz))
    }
}

type M2 = [[f64; 2]; 2];

fn mul(a: M2, b: M2) -> M2 {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

fn add(a: M2, b: M2) -> M2 {
    [
        [a[0][0] + b[0][0], a[0][1] + b[0][1]],
        [a[1][0] + b[1][0], a[1][1] + b[1][1]],
    ]
}

fn transpose(a: M2) -> M2 {
    [[a[0][0], a[1][0]], [a[0][1], a[1][1]]]
}

fn inverse(a: M2) -> Option<M2> {
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    Some([
        [a[1][1] / det, -a[0][1] / det],
        [-a[1][0] / det, a[0][0] / det],
    ])
}

/// Solves the filter Riccati equation `P = F P Fᵀ − F P Hᵀ (H P Hᵀ + R)⁻¹ H P Fᵀ + Qd` for the
/// a-priori covariance by structure-preserving doubling (Chu, Fan, Lin 2005): with `A = Fᵀ`,
/// `G = Hᵀ R⁻¹ H`, `H₀ = Qd`, iterate `W = (I + G H)⁻¹`, `A ← A W A`, `G ← G + A W G Aᵀ`,
/// `H ← H + Aᵀ H W A` until `H` stops changing.
fn solve_dare(t: f64, r: f64, q_step: f64, q_bias: f64) -> Result<Sym2<f64>, Error> {
    let identity: M2 = [[1.0, 0.0], [0.0, 1.0]];
    let mut a: M2 = [[1.0, 0.0], [-t, 1.0]]; // Fᵀ
    let mut g: M2 = [[1.0 / r, 0.0], [0.0, 0.0]];
    let mut h: M2 = [[q_step, 0.0], [0.0, q_bias]];
    for _ in 0..200 {
        let w = inverse(add(identity, mul(g, h))).ok_or(Error::NoConvergence {
            what: "bias-aware steady-state Riccati solve",
        })?;
        let aw = mul(a, w);
        let a_next = mul(aw, a);
        let g_next = add(g, mul(mul(aw, g), transpose(a)));
        let h_next = add(h, mul(mul(transpose(a), h), mul(w, a)));
        let change = (h_next[0][0] - h[0][0]).abs()
            + (h_next[0][1] - h[0][1]).abs()
            + (h_next[1][1] - h[1][1]).abs();
        let size = h_next[0][0].abs() + h_next[0][1].abs() + h_next[1][1].abs();
        a = a_next;
        g = g_next;
        h = h_next;
        if change <= 1e-15 * size {
            let p01 = 0.5 * (h[0][1] + h[1][0]);
            return Ok(Sym2 {
                p00: h[0][0],
                p01,
                p11: h[1][1],
            });
        }
    }
    Err(Error::NoConvergence {
        what: "bias-aware steady-state Riccati solve",
    })
}
