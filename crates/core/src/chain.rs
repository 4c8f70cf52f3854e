//! Two rate filters in series, and so any number: `Chain<A, Chain<B, C>>`.
//!
//! The gyro goes through `A`, its output through `B`. The angular acceleration reaches both
//! (gyro-only stages ignore it). Responses multiply, delays add; a chain has no single steady
//! gain, so it reports none.

use crate::error::Error;
use crate::filter::RateFilter;
use crate::real::Real;
use crate::response::Response;

/// `first` then `second`, both designed for the same sample rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chain<A, B> {
    first: A,
    second: B,
}

impl<A, B> Chain<A, B> {
    /// The chain of two filters designed for the same sample rate (within 1e-9 relative).
    pub fn new<T: Real>(first: A, second: B) -> Result<Self, Error>
    where
        A: RateFilter<T>,
        B: RateFilter<T>,
    {
        let (fa, fb) = (
            first.sample_rate_hz().to_f64(),
            second.sample_rate_hz().to_f64(),
        );
        if (fa - fb).abs() > 1e-9 * fa.abs() {
            return Err(Error::OutOfRange {
                parameter: "sample_rate_hz",
                value: fb,
                min: fa,
                max: fa,
            });
        }
        Ok(Self { first, second })
    }

    /// The first stage.
    pub fn first(&self) -> &A {
        &self.first
    }

    /// The second stage.
    pub fn second(&self) -> &B {
        &self.second
    }
}

impl<T: Real, A: RateFilter<T>, B: RateFilter<T>> RateFilter<T> for Chain<A, B> {
    type State = (A::State, B::State);

    #[inline]
    fn step(&self, state: &mut Self::State, gyro_rad_s: T, accel_rad_s2: T) -> T {
        let v = self.first.step(&mut state.0, gyro_rad_s, accel_rad_s2);
        self.second.step(&mut state.1, v, accel_rad_s2)
    }

    fn start(&self, rate_rad_s: T) -> Self::State {
        (self.first.start(rate_rad_s), self.second.start(rate_rad_s))
    }

    fn sample_rate_hz(&self) -> T {
        self.first.sample_rate_hz()
    }

    fn uses_acceleration(&self) -> bool {
        self.first.uses_acceleration() || self.second.uses_acceleration()
    }

    fn crossover_hz(&self) -> Option<T> {
        None
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.first
            .gyro_response(freq_hz)
            .then(self.second.gyro_response(freq_hz))
    }

    /// The acceleration path when exactly one stage reads the acceleration (the first stage's
    /// through the second's gyro path, or the second's); `None` when neither or both do.
    fn accel_response(&self, freq_hz: T) -> Option<Response<T>> {
        match (
            self.first.accel_response(freq_hz),
            self.second.accel_response(freq_hz),
        ) {
            (Some(a), None) => Some(a.then(self.second.gyro_response(freq_hz))),
            (None, Some(b)) => Some(b),
            _ => None,
        }
    }

    fn lag_samples(&self) -> usize {
        self.first.lag_samples() + self.second.lag_samples()
    }
}
