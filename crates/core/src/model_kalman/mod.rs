//! The sensor-aware model filter: a steady-state Kalman filter whose state carries the rate,
//! the angular acceleration and the sensors' own dynamics.
//!
//! The paper's filter ([`crate::kalman`]) treats the gyro as an ideal rate sensor and the
//! measured angular acceleration as an exact derivative. Real sensors have bandwidths (a piezo
//! gyro of 50 Hz, an accelerometer of 100 Hz) and the accelerometer's noise is coloured by its
//! own bandwidth; a filter that ignores them lags the rate it is meant to deliver without lag.
//! This filter is built from a model that carries them: for the default platform the state is
//! `x = [ω, α, x_g, x_a]` (rate, angular acceleration as a random walk driven by jerk noise,
//! the gyro's first-order bandwidth state, the accelerometer channel's bandwidth state, noise
//! inside). `gyroaid-analysis` (`optimal`) builds and discretizes the model from a platform;
//! this module takes the discrete model, solves its Riccati equation once, and runs the
//! steady-state filter.
//!
//! # Model and symbols
//!
//! | symbol | meaning | shape |
//! | --- | --- | --- |
//! | `T` | sample period, s | |
//! | `x` | state; **state 0 is the rate** `ω`, rad/s (the output) | `N` |
//! | `z` | measurements, e.g. `[gyro rad/s, angular acceleration rad/s²]` | `M` (1 or 2) |
//! | `Φ` | state transition over one sample | `N × N` |
//! | `Q` | covariance of the process noise added per sample | `N × N` |
//! | `H` | measurement matrix, `z_k = H x_k + v_k` | `M × N` |
//! | `R` | covariance of the white measurement noise `v_k` (positive definite) | `M × M` |
//! | `P` | steady a-priori covariance, the root of the Riccati equation ([`dare`]) | `N × N` |
//! | `K` | steady gain `P Hᵀ (H P Hᵀ + R)⁻¹` | `N × M` |
//! | `A` | closed-loop matrix `(I − K H) Φ` | `N × N` |
//!
//! # One step
//!
//! With every measurement present the filter is the fixed linear recursion
//!
//! ```text
//! x_k = A x_{k−1} + K z_k          (= x⁻ + K (z_k − H x⁻),  x⁻ = Φ x_{k−1})
//! ```
//!
//! `N² + N M` multiply-adds per sample (24 for the default platform's `N = 4`, `M = 2`; 12 for
//! the gyro-only `N = 3`, `M = 1`), no branches on the data beyond the check for missing
//! samples, and a loop-carried path of one multiply and `⌈log₂ N⌉ + 1` adds.
//!
//! On a block ([`ModelKalman::process`], [`RateFilter::step_slice`]) the same recursion runs
//! [`LOOKAHEAD`] samples at a time ([`ahead`]): 18 multiply-adds per sample for `N = 4`,
//! `M = 2` (9 for `N = 3`, `M = 1`), one finiteness test per block, and the loop-carried path
//! paid once per block. It equals sample-by-sample stepping to the rounding of `T`.
//!
//! # Missing samples
//!
//! A non-finite measurement (NaN, ±∞) is missing. With every measurement missing the filter
//! predicts only, `x_k = Φ x_{k−1}` (as the paper's filter predicts from the acceleration when
//! the gyro is missing). With one of two missing it predicts and updates with the other alone,
//! through that channel's gain from the steady prior, `K_j = P h_jᵀ / (h_j P h_jᵀ + R_jj)`.
//! [`ModelState::missing`] counts them per channel.
//!
//! # Frequency response
//!
//! The steady filter is linear and time-invariant: from input `j` to the rate,
//! `F_j(z) = e₀ᵀ (I − A z⁻¹)⁻¹ K e_j` ([`ModelKalman::path_response`], computed in `f64` with
//! the continuous phase of [`crate::response`], see [`lti`]).

pub mod ahead;
pub mod dare;
pub mod dense;
pub mod lti;

use num_complex::Complex;

use num_traits::Float;

use crate::error::{Error, sample_period};
use crate::filter::{RateFilter, SampleCounts};
use crate::real::Real;
use crate::response::Response;

pub use ahead::{LOOKAHEAD, Lookahead};
use dense::gauss_jordan;
use lti::Factored;

/// The discrete model the filter is built from (row-major arrays, SI units, state 0 the rate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteModel<const N: usize, const M: usize> {
    /// Sample period `T`, s.
    pub sample_period_s: f64,
    /// `Φ`, the state transition over one sample.
    pub phi: [[f64; N]; N],
    /// `Q`, the process-noise covariance per sample (symmetric, positive semi-definite).
    pub q: [[f64; N]; N],
    /// `H`, one row per measurement.
    pub h: [[f64; N]; M],
    /// `R`, the measurement-noise covariance (symmetric positive definite).
    pub r: [[f64; M]; M],
}

/// The steady state of a [`DiscreteModel`]'s Kalman filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SteadyState<const N: usize, const M: usize> {
    /// The a-priori covariance `P` (root of the Riccati equation).
    pub p_prior: [[f64; N]; N],
    /// The a-posteriori covariance `(I − K H) P (I − K H)ᵀ + K R Kᵀ`.
    pub p_posterior: [[f64; N]; N],
    /// The gain `K = P Hᵀ (H P Hᵀ + R)⁻¹`.
    pub gain: [[f64; M]; N],
    /// The closed-loop matrix `A = (I − K H) Φ` (all eigenvalues inside the unit circle).
    pub closed_loop: [[f64; N]; N],
    /// Gain of each measurement used alone (the other missing), `P h_jᵀ / (h_j P h_jᵀ + R_jj)`.
    pub single_channel_gain: [[f64; N]; M],
    /// Doubling iterations the Riccati solve took.
    pub iterations: u32,
}

fn flat<const N: usize, const C: usize>(a: &[[f64; C]; N]) -> &[f64] {
    a.as_flattened()
}

impl<const N: usize, const M: usize> DiscreteModel<N, M> {
    /// Solves the Riccati equation and derives the steady gain, the closed loop and the
    /// single-channel gains. Errors name the field (`phi`, `q`, `h`, `r`, `sample_period_s`);
    /// a model whose steady filter would not be stable is [`Error::NoConvergence`].
    pub fn steady_state(&self) -> Result<SteadyState<N, M>, Error> {
        sample_period(self.sample_period_s)?;
        if N == 0 || M == 0 || M > 2 || M > N {
            return Err(Error::OutOfRange {
                parameter: "measurements",
                value: M as f64,
                min: 1.0,
                max: 2.0f64.min(N as f64),
            });
        }
        let mut p = [[0.0; N]; N];
        let mut work = [[[0.0f64; N]; N]; 11];
        let iterations = dare::solve(
            N,
            M,
            flat(&self.phi),
            flat(&self.q),
            flat(&self.h),
            flat(&self.r),
            p.as_flattened_mut(),
            work.as_flattened_mut().as_flattened_mut(),
        )?;
        let mut gain = [[0.0; M]; N];
        let mut closed_loop = [[0.0; N]; N];
        let mut p_posterior = [[0.0; N]; N];
        let mut single_channel_gain = [[0.0; N]; M];
        dare::gains(
            N,
            M,
            flat(&self.phi),
            flat(&self.h),
            flat(&self.r),
            flat(&p),
            dare::GainsOut {
                gain: gain.as_flattened_mut(),
                closed_loop: closed_loop.as_flattened_mut(),
                p_posterior: p_posterior.as_flattened_mut(),
                single_channel_gain: single_channel_gain.as_flattened_mut(),
            },
            &mut work.as_flattened_mut().as_flattened_mut()[..dare::gains_work_len(N, M)],
        )?;
        Ok(SteadyState {
            p_prior: p,
            p_posterior,
            gain,
            closed_loop,
            single_channel_gain,
            iterations,
        })
    }
}

/// The steady-state model filter (configuration; the estimate is a [`ModelState`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelKalman<T, const N: usize, const M: usize> {
    phi: [[T; N]; N],
    closed_loop: [[T; N]; N],
    gain: [[T; M]; N],
    h: [[T; N]; M],
    single_gain: [[T; N]; M],
    dc: [[T; M]; N],
    model: DiscreteModel<N, M>,
    steady: SteadyState<N, M>,
    den: Factored<N>,
    num: [Factored<N>; M],
}

/// The estimate of a [`ModelKalman`] and its counters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelState<T, const N: usize, const M: usize> {
    /// The state estimate `x` after the last sample (state 0 the rate, rad/s).
    pub x: [T; N],
    /// Missing (non-finite) samples per measurement channel.
    pub missing: [u32; M],
}

fn cast<T: Real, const R: usize, const C: usize>(
    parameter: &'static str,
    a: &[[f64; C]; R],
) -> Result<[[T; C]; R], Error> {
    let mut out = [[T::zero(); C]; R];
    for (o, row) in out.iter_mut().zip(a) {
        for (v, &x) in o.iter_mut().zip(row) {
            *v = crate::error::representable(parameter, x).or_else(|e| {
                // Entries that underflow the scalar are harmless zeros.
                if x.abs() < 1e-30 {
                    Ok(T::zero())
                } else {
                    Err(e)
                }
            })?;
        }
    }
    Ok(out)
}

impl<T: Real, const N: usize, const M: usize> ModelKalman<T, N, M> {
    /// Builds the filter: solves the model's Riccati equation ([`DiscreteModel::steady_state`])
    /// and stores the per-sample coefficients in `T`. Errors name the model field.
    pub fn new(model: &DiscreteModel<N, M>) -> Result<Self, Error> {
        let steady = model.steady_state()?;
        // DC response (I − A)⁻¹ K, for a start without transient.
        // N (N + M) ≤ 2 N² since M ≤ N.
        let mut aug = [[[0.0f64; N]; N]; 2];
        let w = N + M;
        let a = &mut aug.as_flattened_mut().as_flattened_mut()[..N * w];
        for i in 0..N {
            for j in 0..N {
                a[i * w + j] = if i == j { 1.0 } else { 0.0 } - steady.closed_loop[i][j];
            }
            for j in 0..M {
                a[i * w + N + j] = steady.gain[i][j];
            }
        }
        let mut dc = [[0.0f64; M]; N];
        if gauss_jordan(a, N, w) {
            for i in 0..N {
                for j in 0..M {
                    dc[i][j] = a[i * w + N + j];
                }
            }
        }
        let mut den_c = [[0.0f64; N]; 2];
        let mut num_c = [0.0f64; N];
        let mut scratch = [[[0.0f64; N]; N]; 3];
        let mut e0 = [0.0f64; N];
        e0[0] = 1.0;
        let mut den = Factored::new(&[]);
        let mut num = [Factored::new(&[]); M];
        for (j, nj) in num.iter_mut().enumerate() {
            let mut b = [0.0f64; N];
            for i in 0..N {
                b[i] = steady.gain[i][j];
            }
            let d = &mut den_c.as_flattened_mut()[..N + 1];
            lti::polynomials(
                N,
                flat(&steady.closed_loop),
                &b,
                &e0,
                d,
                &mut num_c,
                scratch.as_flattened_mut().as_flattened_mut(),
            );
            if j == 0 {
                den = Factored::new(d);
            }
            *nj = Factored::new(&num_c);
        }
        Ok(Self {
            phi: cast("phi", &model.phi)?,
            closed_loop: cast("phi", &steady.closed_loop)?,
            gain: cast("r", &steady.gain)?,
            h: cast("h", &model.h)?,
            single_gain: cast("r", &steady.single_channel_gain)?,
            dc: cast("phi", &dc)?,
            model: *model,
            steady,
            den,
            num,
        })
    }

    /// The model the filter was built from.
    pub fn model(&self) -> &DiscreteModel<N, M> {
        &self.model
    }

    /// The steady state (covariances, gains, closed loop), `f64`.
    pub fn steady_state(&self) -> &SteadyState<N, M> {
        &self.steady
    }

    /// The sample period, s.
    pub fn sample_period_s(&self) -> f64 {
        self.model.sample_period_s
    }

    /// A state of zeros.
    pub fn state_zero(&self) -> ModelState<T, N, M> {
        self.state([T::zero(); N])
    }

    /// A state starting at `x0`.
    pub fn state(&self, x0: [T; N]) -> ModelState<T, N, M> {
        ModelState {
            x: x0,
            missing: [0; M],
        }
    }

    /// The state the filter settles to when the measurements stay at `z0` (its DC response,
    /// `(I − A)⁻¹ K z0`; missing entries count as 0): a start without transient for a record
    /// that begins at rest or at a constant rate.
    pub fn state_for(&self, z0: [T; M]) -> ModelState<T, N, M> {
        let mut x = [T::zero(); N];
        for (xi, row) in x.iter_mut().zip(&self.dc) {
            for (&d, &z) in row.iter().zip(&z0) {
                if z.is_finite() {
                    *xi = *xi + d * z;
                }
            }
        }
        self.state(x)
    }

    /// One sample: measurements `z` (e.g. `[gyro rad/s, angular acceleration rad/s²]`);
    /// returns the rate estimate, rad/s.
    #[inline]
    pub fn step(&self, s: &mut ModelState<T, N, M>, z: [T; M]) -> T {
        if z.iter().all(|v| v.is_finite()) {
            let x = s.x;
            let mut next = [T::zero(); N];
            for (o, (arow, krow)) in next.iter_mut().zip(self.closed_loop.iter().zip(&self.gain)) {
                // Two partial sums halve the loop-carried chain of adds.
                let mut even = krow[0] * z[0];
                let mut odd = T::zero();
                for j in 1..M {
                    odd = odd + krow[j] * z[j];
                }
                let mut j = 0;
                while j + 1 < N {
                    even = even + arow[j] * x[j];
                    odd = odd + arow[j + 1] * x[j + 1];
                    j += 2;
                }
                if j < N {
                    even = even + arow[j] * x[j];
                }
                *o = even + odd;
            }
            s.x = next;
        } else {
            self.step_missing(s, z);
        }
        s.x[0]
    }

    #[cold]
    fn step_missing(&self, s: &mut ModelState<T, N, M>, z: [T; M]) {
        let mut prior = [T::zero(); N];
        for (p, row) in prior.iter_mut().zip(&self.phi) {
            *p = row
                .iter()
                .zip(&s.x)
                .fold(T::zero(), |acc, (&a, &x)| acc + a * x);
        }
        let mut present = None;
        let mut count = 0;
        for (j, &v) in z.iter().enumerate() {
            if v.is_finite() {
                present = Some(j);
                count += 1;
            } else {
                s.missing[j] = s.missing[j].saturating_add(1);
            }
        }
        if let (Some(j), 1) = (present, count) {
            let predicted = self.h[j]
                .iter()
                .zip(&prior)
                .fold(T::zero(), |acc, (&h, &x)| acc + h * x);
            let nu = z[j] - predicted;
            for (p, &k) in prior.iter_mut().zip(&self.single_gain[j]) {
                *p = *p + k * nu;
            }
        }
        s.x = prior;
    }

    /// Runs a block: `out[i]` from `inputs[j][i]`, over the shortest length.
    ///
    /// On blocks of at least `16 · LOOKAHEAD` samples, runs of [`LOOKAHEAD`] samples with
    /// every measurement finite go through the look-ahead recursion ([`Lookahead`]): the same linear map as [`step`](Self::step) taken
    /// [`LOOKAHEAD`] samples at a time, equal to it to the rounding of `T` (the products are
    /// regrouped). A run with a missing sample, and the last `len % LOOKAHEAD` samples, go
    /// sample by sample.
    pub fn process(&self, s: &mut ModelState<T, N, M>, inputs: [&[T]; M], out: &mut [T]) {
        let n = inputs.iter().fold(out.len(), |n, c| n.min(c.len()));
        // Slicing every channel to `n` first lets the bounds checks go.
        let inputs = inputs.map(|c| &c[..n]);
        let out = &mut out[..n];
        // A local copy nothing else can point to stays in registers across the loop.
        let mut local = *s;
        // The coefficients are formed per call, not stored: the filter's size is part of the C
        // interface (gyroaid-ffi's caller-owned structs), and forming them costs about as much
        // as 30 samples.
        let ahead = if n >= 16 * LOOKAHEAD {
            Lookahead::<T, N, M>::new(&self.steady.closed_loop, &self.steady.gain).ok()
        } else {
            None
        };
        let whole = if ahead.is_some() {
            n - n % LOOKAHEAD
        } else {
            0
        };
        let mut i = 0;
        while i < whole {
            let z: [[T; M]; LOOKAHEAD] =
                core::array::from_fn(|m| core::array::from_fn(|j| inputs[j][i + m]));
            let o: &mut [T; LOOKAHEAD] = (&mut out[i..i + LOOKAHEAD])
                .try_into()
                .expect("a run of LOOKAHEAD samples");
            if !ahead.as_ref().is_some_and(|a| a.run(&mut local.x, &z, o)) {
                for (m, zm) in z.iter().enumerate() {
                    o[m] = self.step(&mut local, *zm);
                }
            }
            i += LOOKAHEAD;
        }
        for i in whole..n {
            out[i] = self.step(&mut local, core::array::from_fn(|j| inputs[j][i]));
        }
        *s = local;
    }

    /// Response from measurement `input` to the rate estimate at `freq_hz` (unitless for the
    /// gyro; s, i.e. rad/s per rad/s², for an angular acceleration), `f64`, with the continuous
    /// phase and the group delay of [`crate::response`].
    pub fn path_response(&self, input: usize, freq_hz: f64) -> Result<Response<f64>, Error> {
        if input >= M {
            return Err(Error::OutOfRange {
                parameter: "input",
                value: input as f64,
                min: 0.0,
                max: (M - 1) as f64,
            });
        }
        let fs = 1.0 / self.model.sample_period_s;
        let omega = core::f64::consts::TAU * freq_hz / fs;
        let w = Complex::from_polar(1.0, -omega);
        let mut b = [0.0f64; N];
        for i in 0..N {
            b[i] = self.steady.gain[i][input];
        }
        let mut c = [0.0f64; N];
        c[0] = 1.0;
        let mut work = [[[Complex::new(0.0, 0.0); N]; N]; 6];
        let (h, wd) = lti::transfer_and_derivative(
            N,
            flat(&self.steady.closed_loop),
            &b,
            &c,
            w,
            work.as_flattened_mut().as_flattened_mut(),
        )
        .ok_or(Error::NoConvergence {
            what: "frequency response (a pole on the unit circle)",
        })?;
        let group_delay_samples = if h.norm() > 0.0 { (wd / h).re } else { 0.0 };
        let estimate = self.num[input].phase(omega, w) - self.den.phase(omega, w);
        let principal = h.arg();
        let tau = core::f64::consts::TAU;
        let phase_rad = if h.norm() > 0.0 {
            principal + tau * Float::round((estimate - principal) / tau)
        } else {
            0.0
        };
        let phase_delay_s = if freq_hz == 0.0 {
            group_delay_samples / fs
        } else {
            -phase_rad / (tau * freq_hz)
        };
        Ok(Response {
            freq_hz,
            h,
            gain: h.norm(),
            phase_rad,
            phase_delay_s,
            group_delay_s: group_delay_samples / fs,
        })
    }
}

/// The gain of the gyro path at the crossover, `1/√2` (−3 dB).
const CROSSOVER_GAIN: f64 = core::f64::consts::FRAC_1_SQRT_2;

impl<T: Real, const N: usize, const M: usize> ModelKalman<T, N, M> {
    /// The gyro/accelerometer crossover, Hz: the lowest frequency at which the gyro path's gain
    /// falls to `1/√2` (−3 dB); below it the gyro carries the rate, above it the accelerometers.
    /// For the paper's one-state filter this is within 0.1 % of
    /// [`crossover_hz`](crate::filter::crossover_hz) for `K ≤ 0.1`. `None` for the gyro-only
    /// filter (`M = 1`: nothing to cross over to) and when the gain stays above `1/√2` up to
    /// Nyquist.
    pub fn gyro_crossover_hz(&self) -> Option<f64> {
        if M < 2 {
            return None;
        }
        let fs = 1.0 / self.model.sample_period_s;
        let excess = |f: f64| -> f64 {
            self.path_response(0, f)
                .map_or(f64::NAN, |r| r.gain - CROSSOVER_GAIN)
        };
        // The first sign change on a log grid from 1 mHz to Nyquist, then bisection in ln f.
        const GRID: usize = 256;
        let (lo_hz, hi_hz) = (1e-3, 0.5 * fs);
        let ratio = Float::powf(hi_hz / lo_hz, 1.0 / GRID as f64);
        let mut prev = lo_hz;
        let at_lo = excess(prev);
        if at_lo.is_nan() || at_lo <= 0.0 {
            return None;
        }
        for i in 1..=GRID {
            let f = if i == GRID { hi_hz } else { prev * ratio };
            if excess(f) <= 0.0 {
                let (mut a, mut b) = (prev, f);
                for _ in 0..60 {
                    let mid = Float::sqrt(a * b);
                    if excess(mid) > 0.0 { a = mid } else { b = mid }
                }
                return Some(Float::sqrt(a * b));
            }
            prev = f;
        }
        None
    }

    fn response_in<U: Real>(&self, input: usize, freq_hz: U) -> Response<U> {
        let nan = U::nan();
        match self.path_response(input, freq_hz.to_f64()) {
            Ok(r) => Response {
                freq_hz,
                h: Complex::new(U::from_f64(r.h.re), U::from_f64(r.h.im)),
                gain: U::from_f64(r.gain),
                phase_rad: U::from_f64(r.phase_rad),
                phase_delay_s: U::from_f64(r.phase_delay_s),
                group_delay_s: U::from_f64(r.group_delay_s),
            },
            Err(_) => Response {
                freq_hz,
                h: Complex::new(nan, nan),
                gain: nan,
                phase_rad: nan,
                phase_delay_s: nan,
                group_delay_s: nan,
            },
        }
    }
}

/// The model filter as a [`RateFilter`]: the gyro is measurement 0, the angular acceleration
/// measurement 1 of a two-measurement model (`M = 2`); a gyro-only model (`M = 1`) ignores
/// `α`. A non-finite input is missing ([`ModelKalman::step`]).
impl<T: Real, const N: usize, const M: usize> RateFilter<T> for ModelKalman<T, N, M> {
    type State = ModelState<T, N, M>;

    #[inline(always)]
    fn step(&self, state: &mut Self::State, gyro_rad_s: T, accel_rad_s2: T) -> T {
        let z = core::array::from_fn(|j| if j == 0 { gyro_rad_s } else { accel_rad_s2 });
        ModelKalman::step(self, state, z)
    }

    /// [`process`](ModelKalman::process): the look-ahead recursion, equal to sample-by-sample
    /// stepping to the rounding of `T`.
    fn step_slice(
        &self,
        state: &mut Self::State,
        gyro_rad_s: &[T],
        accel_rad_s2: &[T],
        out_rad_s: &mut [T],
    ) {
        let n = gyro_rad_s.len().min(out_rad_s.len());
        // Past the end of the acceleration it is missing; a gyro-only model never reads it.
        let m = if M > 1 { n.min(accel_rad_s2.len()) } else { n };
        let inputs = core::array::from_fn(|j| {
            if j == 0 {
                &gyro_rad_s[..m]
            } else {
                &accel_rad_s2[..m]
            }
        });
        self.process(state, inputs, &mut out_rad_s[..m]);
        for k in m..n {
            out_rad_s[k] = RateFilter::step(self, state, gyro_rad_s[k], T::nan());
        }
    }

    /// The DC state of a constant gyro at the rate and zero acceleration
    /// ([`state_for`](ModelKalman::state_for)).
    fn start(&self, rate_rad_s: T) -> Self::State {
        self.state_for(core::array::from_fn(|j| {
            if j == 0 { rate_rad_s } else { T::zero() }
        }))
    }

    fn sample_rate_hz(&self) -> T {
        T::from_f64(1.0 / self.model.sample_period_s)
    }

    fn uses_acceleration(&self) -> bool {
        M > 1
    }

    /// `K[0][0]`, the rate's gain on the gyro innovation.
    fn steady_gain(&self) -> Option<T> {
        Some(T::from_f64(self.steady.gain[0][0]))
    }

    /// [`gyro_crossover_hz`](ModelKalman::gyro_crossover_hz): the rate loop is not first
    /// order, so `K[0][0]` does not give it.
    fn crossover_hz(&self) -> Option<T> {
        self.gyro_crossover_hz().map(T::from_f64)
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.response_in(0, freq_hz)
    }

    fn accel_response(&self, freq_hz: T) -> Option<Response<T>> {
        (M > 1).then(|| self.response_in(1, freq_hz))
    }

    fn counts(&self, state: &Self::State) -> Option<SampleCounts> {
        Some(SampleCounts {
            missing_gyro: state.missing[0],
            missing_accel: if M > 1 { state.missing[M - 1] } else { 0 },
            rejected: 0,
        })
    }
}
