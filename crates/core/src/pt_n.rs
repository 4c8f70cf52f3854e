//! PT2 and PT3: two and three PT1 stages in cascade, with Betaflight's cutoff correction.
//!
//! Each stage is the PT1 of [`pt1`](crate::pt1), `y += k (x − y)` with `k = ω/(ω + 1)`,
//! `ω = 2π f_s T`, all stages sharing one gain. A cascade of `n` equal first-order poles at
//! `f_s` falls to −3 dB where `(1 + (f/f_s)²)ⁿ = 2`, that is at `f_s·√(2^{1/n} − 1)`, well below
//! `f_s`. Betaflight (`pt2FilterGain`, `pt3FilterGain` in its `filter.c`) therefore places each
//! stage at the requested cutoff times
//!
//! ```text
//! c_n = 1 / √(2^{1/n} − 1):   c_2 = 1.553774 (PT2),   c_3 = 1.961459 (PT3)
//! ```
//!
//! so that the continuous-time cascade is −3 dB at the requested cutoff. The discrete filter is
//! −3 dB slightly below it (the backward-Euler gain of the PT1, more so at high `f_c T`).
//! Betaflight stores the constants rounded to `f32`; here they are computed in `f64`, which
//! changes `k` by less than one `f32` ulp.

use crate::error::{Error, count_in, positive};
use crate::filter::RateFilter;
use crate::real::Real;
use crate::response::{Evaluator, FrequencyResponse, Response};

/// `N` PT1 stages in cascade at one gain (module docs). `N` is 1 to 8.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PtN<T, const N: usize> {
    k: T,
    sample_rate_hz: T,
}

/// Betaflight's second-order low-pass.
pub type Pt2<T> = PtN<T, 2>;
/// Betaflight's third-order low-pass.
pub type Pt3<T> = PtN<T, 3>;

/// The state of a [`PtN`]: the output of every stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PtNState<T, const N: usize> {
    /// Stage outputs, first stage first; the last is the filter's output.
    pub y: [T; N],
}

/// The factor by which an `order`-stage cascade's stages sit above the requested cutoff,
/// `1/√(2^{1/order} − 1)` (1 for a single stage).
pub fn cutoff_correction(order: usize) -> f64 {
    if order <= 1 {
        return 1.0;
    }
    let two_root = num_traits::Float::powf(2.0f64, 1.0 / order as f64);
    1.0 / num_traits::Float::sqrt(two_root - 1.0)
}

impl<T: Real, const N: usize> PtN<T, N> {
    /// The cascade with its −3 dB point (of the continuous-time model) at `cutoff_hz`, for
    /// `sample_rate_hz`: each stage a PT1 at `cutoff_hz ·` [`cutoff_correction`]`(N)`.
    pub fn new(cutoff_hz: f64, sample_rate_hz: f64) -> Result<Self, Error> {
        count_in("order", N, 1, 8)?;
        let fc = positive("cutoff_hz", cutoff_hz)?;
        let fs = positive("sample_rate_hz", sample_rate_hz)?;
        if fc >= fs / 2.0 {
            return Err(Error::CutoffAboveNyquist {
                cutoff_hz: fc,
                nyquist_hz: fs / 2.0,
            });
        }
        let omega = core::f64::consts::TAU * fc * cutoff_correction(N) / fs;
        Ok(Self {
            k: T::from_f64(omega / (omega + 1.0)),
            sample_rate_hz: T::from_f64(fs),
        })
    }

    /// The gain `k` every stage uses.
    pub fn gain(&self) -> T {
        self.k
    }

    /// Filters one sample.
    #[inline(always)]
    pub fn process(&self, state: &mut PtNState<T, N>, x: T) -> T {
        let mut v = x;
        for y in state.y.iter_mut() {
            *y = *y + self.k * (v - *y);
            v = *y;
        }
        v
    }
}

/// The cascade as a gyro-only rate filter; a gyro sample that is not finite gives NaN and
/// leaves the state as it was.
impl<T: Real, const N: usize> RateFilter<T> for PtN<T, N> {
    type State = PtNState<T, N>;

    #[inline(always)]
    fn step(&self, state: &mut PtNState<T, N>, gyro_rad_s: T, _accel_rad_s2: T) -> T {
        if gyro_rad_s.is_finite() {
            self.process(state, gyro_rad_s)
        } else {
            T::nan()
        }
    }

    fn start(&self, rate_rad_s: T) -> PtNState<T, N> {
        PtNState { y: [rate_rad_s; N] }
    }

    fn sample_rate_hz(&self) -> T {
        self.sample_rate_hz
    }

    fn uses_acceleration(&self) -> bool {
        false
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.response(freq_hz)
    }
}

impl<T: Real, const N: usize> FrequencyResponse<T> for PtN<T, N> {
    fn response(&self, freq_hz: T) -> Response<T> {
        let mut e = Evaluator::new(freq_hz, self.sample_rate_hz);
        for _ in 0..N {
            e.factor(
                [self.k, T::zero(), T::zero()],
                [T::one(), self.k - T::one(), T::zero()],
            );
        }
        e.finish(freq_hz, self.sample_rate_hz)
    }
}
