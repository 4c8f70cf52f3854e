//! The vocabulary every per-sample rate filter speaks: [`RateFilter`].
//!
//! A rate filter turns the gyro's angular rate `z_k` (rad/s) — and, for the
//! accelerometer-aided filters, the angular acceleration `α_k` (rad/s²) measured at the same
//! instant — into a rate estimate `x_k` (rad/s), one sample at a time, in constant time and
//! without allocation. Gyro-only filters ignore `α_k`.
//!
//! # Configuration apart from state
//!
//! The type that implements [`RateFilter`] is the *configuration*: validated coefficients,
//! immutable once built. The estimate, covariance, delay line and counters live in
//! [`RateFilter::State`], a separate value. One configuration drives any number of states (one
//! per axis, one per record); a retune builds a new configuration and keeps the state.
//!
//! # The filters
//!
//! | filter | difference equation (module docs for the details) | `α` | steady gain |
//! | --- | --- | --- | --- |
//! | [`RateKalman`](crate::kalman::RateKalman) | `x⁻ = x + Tα`, `P⁻ = P + q`, `K = P⁻/(P⁻ + R)`, `x = x⁻ + K(z − x⁻)` (eqs. 6–10) | yes | `K` of the Riccati root |
//! | [`SteadyStateRate`](crate::kalman::SteadyStateRate) | `x_k = (1 − K)(x_{k−1} + T α_k) + K z_k` | yes | `K` |
//! | [`BiasAwareKalman`](crate::bias::BiasAwareKalman) | state `[ω, b]`, `F = [[1, −T], [0, 1]]`, `B = [T, 0]ᵀ`, `H = [1, 0]` | yes | `k_rate` |
//! | [`SteadyStateBiasAware`](crate::bias::SteadyStateBiasAware) | `ω⁻ = ω + T(α − b)`, `ω = ω⁻ + k_rate ν`, `b = b + k_bias ν` | yes | `k_rate` |
//! | [`GuardedRate`](crate::guard::GuardedRate) | the Kalman filter, or the gyro (optionally through a PT1) while the accelerometers are out | yes | `K` |
//! | [`Sos`](crate::biquad::Sos) | per section `y = b0 x + b1 x₁ + b2 x₂ − a1 y₁ − a2 y₂` | no | — |
//! | [`Pt1`](crate::pt1::Pt1) | `y_k = y_{k−1} + k (z_k − y_{k−1})` | no | — |
//! | [`PtN`](crate::pt_n::PtN) (PT2, PT3) | `N` PT1 stages at Betaflight's corrected cutoff | no | — |
//! | [`DynamicNotch`](crate::dyn_notch::DynamicNotch) | notches retuned to the spectrum's peaks | no | — |
//! | [`RpmNotch`](crate::rpm::RpmNotch) | notches at motor harmonics, `y = w·notch(x) + (1 − w)·x` | no | — |
//! | [`Chain`](crate::chain::Chain) | `B(A(z))` | either stage | — |
//! | [`PassThrough`] | `y_k = z_k` | no | — |
//!
//! Code that takes any of them is generic over the trait:
//!
//! ```
//! use gyroaid_core::RateFilter;
//! use gyroaid_core::butterworth;
//! use gyroaid_core::kalman::{RateKalman, RateKalmanConfig};
//!
//! /// Filters a block with any rate filter, started at its first sample.
//! fn filter_block<F: RateFilter<f32>>(f: &F, gyro: &[f32], accel: &[f32], out: &mut [f32]) {
//!     let mut state = f.start(gyro[0]);
//!     f.step_slice(&mut state, gyro, accel, out);
//! }
//!
//! let kalman = RateKalman::<f32>::new(RateKalmanConfig::physical(1.0 / 800.0, 3e-6, 1.7e-3))?;
//! let butterworth = butterworth::lowpass::<f32>(2, 50.0, 800.0)?;
//! let (gyro, accel) = ([0.1f32; 64], [0.0f32; 64]);
//! let mut out = [0.0f32; 64];
//! filter_block(&kalman, &gyro, &accel, &mut out);
//! assert!((out[63] - 0.1).abs() < 1e-6);
//! filter_block(&butterworth, &gyro, &[], &mut out); // gyro only: no acceleration
//! assert!((out[63] - 0.1).abs() < 1e-6);
//! let fc = kalman.crossover_hz().unwrap(); // −ln(1 − K)·fs/2π
//! assert!(fc > 0.0 && butterworth.crossover_hz().is_none());
//! # Ok::<(), gyroaid_core::Error>(())
//! ```
//!
//! # Missing samples
//!
//! A NaN input is a missing sample; each filter keeps its documented meaning of it. The Kalman
//! filters predict through a missing gyro sample and take a missing acceleration as zero (the
//! time-varying ones widen `P⁻` so the gyro takes over). The low-passes have nothing to predict
//! with: a gyro sample that is not finite gives a NaN output and leaves the state as it was, so
//! the filter resumes where it stopped. [`PassThrough`] passes NaN on.
//!
//! # Adding a filter
//!
//! Implement [`step`](RateFilter::step), [`start`](RateFilter::start),
//! [`sample_rate_hz`](RateFilter::sample_rate_hz),
//! [`uses_acceleration`](RateFilter::uses_acceleration) and
//! [`gyro_response`](RateFilter::gyro_response); the rest have defaults. Override
//! [`step_slice`](RateFilter::step_slice) when a block runs faster than sample by sample
//! ([`SteadyStateRate`](crate::kalman::SteadyStateRate) interleaves four recursions). Filter
//! order and state size belong in the type (`[T; N]`, a const generic); cutoffs, gains and
//! noise levels in the configuration's fields. A filter whose output at step `k` estimates an
//! earlier sample (a fixed-lag smoother) says by how much in
//! [`lag_samples`](RateFilter::lag_samples).

use num_complex::Complex;

use crate::error::{Error, positive};
use crate::real::Real;
use crate::response::Response;

/// A per-sample rate filter (module docs). `Self` is the configuration, [`Self::State`] the
/// estimate it updates.
pub trait RateFilter<T: Real> {
    /// The per-channel state: estimate, covariance, delay line, counters.
    type State: Clone;

    /// One step: gyro rate `z_k` (rad/s) and the angular acceleration `α_k` (rad/s²) of the same
    /// instant (ignored by gyro-only filters; NaN when missing); returns the rate estimate,
    /// rad/s.
    fn step(&self, state: &mut Self::State, gyro_rad_s: T, accel_rad_s2: T) -> T;

    /// Runs a block: `out_rad_s[k]` from `gyro_rad_s[k]` and `accel_rad_s2[k]` for every `k`
    /// below the shorter of `gyro_rad_s` and `out_rad_s`. Acceleration samples past the end of
    /// `accel_rad_s2` are missing (NaN), so a gyro-only filter may be given `&[]`.
    ///
    /// The default calls [`step`](Self::step) sample by sample. An override gives the same
    /// results, to the rounding its documentation states.
    fn step_slice(
        &self,
        state: &mut Self::State,
        gyro_rad_s: &[T],
        accel_rad_s2: &[T],
        out_rad_s: &mut [T],
    ) {
        let n = gyro_rad_s.len().min(out_rad_s.len());
        let m = n.min(accel_rad_s2.len());
        let (with_accel, without) = out_rad_s[..n].split_at_mut(m);
        // A local copy nothing else can point to stays in registers across the loop; through
        // `state` the compiler may have to store and reload it every sample.
        let mut local = state.clone();
        for ((o, &z), &a) in with_accel.iter_mut().zip(gyro_rad_s).zip(accel_rad_s2) {
            *o = self.step(&mut local, z, a);
        }
        for (o, &z) in without.iter_mut().zip(&gyro_rad_s[m..n]) {
            *o = self.step(&mut local, z, T::nan());
        }
        *state = local;
    }

    /// A state as if the rate had been `rate_rad_s` forever with zero angular acceleration: the
    /// output starts at that rate without a start-up transient, and a time-varying filter
    /// starts at its steady-state covariance. Counters are zero.
    fn start(&self, rate_rad_s: T) -> Self::State;

    /// Puts `state` back to [`start`](Self::start) at `rate_rad_s`, counters included.
    fn reset(&self, state: &mut Self::State, rate_rad_s: T) {
        *state = self.start(rate_rad_s);
    }

    /// The sample rate the filter was designed for, Hz.
    fn sample_rate_hz(&self) -> T;

    /// Whether [`step`](Self::step) reads the angular acceleration.
    fn uses_acceleration(&self) -> bool;

    /// The steady-state gain of the rate estimate on the gyro innovation, `K` (1), for the
    /// filters that have one (the Kalman filters); `None` for the low-passes.
    fn steady_gain(&self) -> Option<T> {
        None
    }

    /// The complementary-filter crossover, Hz: by default [`crossover_hz`] of
    /// [`steady_gain`](Self::steady_gain). A filter whose rate loop is not first order
    /// overrides it, or returns `None`.
    fn crossover_hz(&self) -> Option<T> {
        self.steady_gain()
            .map(|k| crossover_hz(k, self.sample_rate_hz()))
    }

    /// The analytic response from the gyro input to the output at `freq_hz` (unitless; of the
    /// converged filter for a time-varying one).
    fn gyro_response(&self, freq_hz: T) -> Response<T>;

    /// The analytic response from the angular-acceleration input to the output at `freq_hz`, s
    /// (rad/s out per rad/s² in); `None` for gyro-only filters.
    fn accel_response(&self, freq_hz: T) -> Option<Response<T>> {
        let _ = freq_hz;
        None
    }

    /// Samples between an input and the estimate [`step`](Self::step) returns for it: 0 for a
    /// filter (its output estimates the current sample), `L` for a fixed-lag smoother that
    /// returns the estimate of sample `k − L` at step `k`. The analytic responses include this
    /// delay.
    fn lag_samples(&self) -> usize {
        0
    }

    /// What the filter counted in `state` since its start; `None` when it does not count
    /// (a caller that needs the numbers counts the NaN inputs itself).
    fn counts(&self, state: &Self::State) -> Option<SampleCounts> {
        let _ = state;
        None
    }
}

/// Samples a filter counted since its start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct SampleCounts {
    /// Gyro samples that were missing (NaN).
    pub missing_gyro: u32,
    /// Angular-acceleration samples that were missing (NaN).
    pub missing_accel: u32,
    /// Gyro samples rejected by an innovation gate.
    pub rejected: u32,
}

/// The crossover of a complementary filter with gain `K` at `sample_rate_hz`, Hz:
///
/// ```text
/// f_c = −ln(1 − K) · fs / (2π)
/// ```
///
/// The steady-state Kalman filter `x_k = (1 − K)(x_{k−1} + T α_k) + K z_k` low-passes the gyro
/// through `K / (1 − (1 − K) z⁻¹)` and passes the rest of the rate through the acceleration;
/// both paths share the pole `z = 1 − K`. Through `z = e^{sT}` that pole is the continuous-time
/// pole `s = ln(1 − K)/T`, whose corner is `f_c`. Equivalently `τ = −T / ln(1 − K)` is the
/// time constant of the filter's step response, exactly at the samples:
/// `1 − (1 − K)^{k+1} = 1 − e^{−(k+1)T/τ}`, and `f_c = 1/(2πτ)`.
///
/// `−ln(1 − K) = K + K²/2 + K³/3 + …`, so `K·fs/2π` is only the first-order term: 4.5 % low
/// at `K = 0.0884` (the paper's numbers). The −3 dB point of the gyro path,
/// `arccos(1 − K²/(2(1 − K)))·fs/2π`, lies within 0.1 % of `f_c` for `K ≤ 0.1` and above it for
/// larger `K`.
///
/// `K` lies in `[0, 1]` (`K = 1`, the gyro alone, gives `+∞`); any other gain, NaN included,
/// gives NaN. Computed as `−ln_1p(−K)`, accurate to rounding at small `K`.
pub fn crossover_hz<T: Real>(gain: T, sample_rate_hz: T) -> T {
    if !(gain >= T::zero() && gain <= T::one()) {
        return T::nan();
    }
    -(-gain).ln_1p() * sample_rate_hz / T::TAU()
}

/// No filter: `y_k = z_k`, the gyro as it is (NaN passes on). The "none" of a comparison.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassThrough<T> {
    sample_rate_hz: T,
}

impl<T: Real> PassThrough<T> {
    /// The pass-through at `sample_rate_hz` (> 0).
    pub fn new(sample_rate_hz: f64) -> Result<Self, Error> {
        Ok(Self {
            sample_rate_hz: T::from_f64(positive("sample_rate_hz", sample_rate_hz)?),
        })
    }
}

impl<T: Real> RateFilter<T> for PassThrough<T> {
    type State = ();

    #[inline(always)]
    fn step(&self, _state: &mut (), gyro_rad_s: T, _accel_rad_s2: T) -> T {
        gyro_rad_s
    }

    fn step_slice(&self, _state: &mut (), gyro_rad_s: &[T], _accel: &[T], out_rad_s: &mut [T]) {
        let n = gyro_rad_s.len().min(out_rad_s.len());
        out_rad_s[..n].copy_from_slice(&gyro_rad_s[..n]);
    }

    fn start(&self, _rate_rad_s: T) {}

    fn sample_rate_hz(&self) -> T {
        self.sample_rate_hz
    }

    fn uses_acceleration(&self) -> bool {
        false
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        Response {
            freq_hz,
            h: Complex::new(T::one(), T::zero()),
            gain: T::one(),
            phase_rad: T::zero(),
            phase_delay_s: T::zero(),
            group_delay_s: T::zero(),
        }
    }
}
