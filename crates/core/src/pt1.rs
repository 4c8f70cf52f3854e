//! The first-order low-pass of flight-controller practice (PT1).
//!
//! `y[n] = y[n−1] + k (x[n] − y[n−1])`, i.e. `H(z) = k / (1 − (1 − k) z⁻¹)`, with Betaflight's
//! gain `k = ω / (ω + 1)`, `ω = 2π f_c T` (`pt1FilterGain` in Betaflight's `filter.c`). This is
//! the backward-Euler discretization of the RC filter `1 / (1 + s/(2π f_c))`; its −3 dB point is
//! slightly below `f_c` at high `f_c T`. For comparison with flight-controller tunes, not for
//! the best noise-for-delay trade (a 2nd-order Butterworth does better).

use crate::error::{Error, positive};
use crate::filter::RateFilter;
use crate::real::Real;
use crate::response::{Evaluator, FrequencyResponse, Response};

/// A PT1 low-pass: the gain `k` and the sample rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pt1<T> {
    k: T,
    sample_rate_hz: T,
}

/// The state of a [`Pt1`]: its last output.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Pt1State<T> {
    /// Last output.
    pub y: T,
}

impl<T: Real> Pt1<T> {
    /// A PT1 with cutoff `cutoff_hz` at `sample_rate_hz` (Betaflight's gain formula).
    pub fn new(cutoff_hz: f64, sample_rate_hz: f64) -> Result<Self, Error> {
        let fc = positive("cutoff_hz", cutoff_hz)?;
        let fs = positive("sample_rate_hz", sample_rate_hz)?;
        if fc >= fs / 2.0 {
            return Err(Error::CutoffAboveNyquist {
                cutoff_hz: fc,
                nyquist_hz: fs / 2.0,
            });
        }
        let omega = core::f64::consts::TAU * fc / fs;
        Ok(Self {
            k: T::from_f64(omega / (omega + 1.0)),
            sample_rate_hz: T::from_f64(fs),
        })
    }

    /// The gain `k`.
    pub fn gain(&self) -> T {
        self.k
    }

    /// The sample rate, Hz.
    pub fn sample_rate_hz(&self) -> T {
        self.sample_rate_hz
    }

    /// Filters one sample.
    #[inline(always)]
    pub fn process(&self, state: &mut Pt1State<T>, x: T) -> T {
        state.y = state.y + self.k * (x - state.y);
        state.y
    }

    /// Filters a block, over the shorter of the two lengths.
    pub fn process_slice(&self, state: &mut Pt1State<T>, input: &[T], output: &mut [T]) {
        for (o, &x) in output.iter_mut().zip(input) {
            *o = self.process(state, x);
        }
    }
}

/// The PT1 as a gyro-only rate filter. A gyro sample that is not finite is missing: the output
/// is NaN and the state stays as it was.
impl<T: Real> RateFilter<T> for Pt1<T> {
    type State = Pt1State<T>;

    #[inline(always)]
    fn step(&self, state: &mut Pt1State<T>, gyro_rad_s: T, _accel_rad_s2: T) -> T {
        if gyro_rad_s.is_finite() {
            self.process(state, gyro_rad_s)
        } else {
            T::nan()
        }
    }

    fn start(&self, rate_rad_s: T) -> Pt1State<T> {
        Pt1State { y: rate_rad_s }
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

impl<T: Real> FrequencyResponse<T> for Pt1<T> {
    fn response(&self, freq_hz: T) -> Response<T> {
        let mut e = Evaluator::new(freq_hz, self.sample_rate_hz);
        e.factor(
            [self.k, T::zero(), T::zero()],
            [T::one(), self.k - T::one(), T::zero()],
        );
        e.finish(freq_hz, self.sample_rate_hz)
    }
}
