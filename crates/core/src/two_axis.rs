//! Several axes from one accelerometer layout: the paper's two-axis platform.
//!
//! The paper mounts three accelerometers in a triangle on the inner frame and runs one rate
//! filter per axis (eqs. 13–14). [`TwoAxis`] holds one configuration for both axes (the
//! triangle and one filter design) and [`TwoAxisState`] one estimate per axis; any filter that
//! implements [`RateFilter`] can be used.

use crate::accel::Triangle;
use crate::filter::RateFilter;
use crate::real::Real;

/// The paper's two-axis platform: a triangle of accelerometers and one filter design for x and y.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoAxis<T, F> {
    /// The accelerometer triangle (eqs. 13–14).
    pub triangle: Triangle<T>,
    /// The filter design used on both axes.
    pub filter: F,
}

/// One estimate per axis of a [`TwoAxis`].
#[derive(Clone, Debug, PartialEq)]
pub struct TwoAxisState<S> {
    /// The x-axis filter state.
    pub x: S,
    /// The y-axis filter state.
    pub y: S,
}

impl<T: Real, F: RateFilter<T>> TwoAxis<T, F> {
    /// A platform from its triangle and filter.
    pub fn new(triangle: Triangle<T>, filter: F) -> Self {
        Self { triangle, filter }
    }

    /// Both axes start from the same state.
    pub fn state(&self, initial: F::State) -> TwoAxisState<F::State> {
        TwoAxisState {
            x: initial.clone(),
            y: initial,
        }
    }

    /// Both axes started at their rates `[x, y]`, rad/s ([`RateFilter::start`]).
    pub fn start(&self, rate_rad_s: [T; 2]) -> TwoAxisState<F::State> {
        TwoAxisState {
            x: self.filter.start(rate_rad_s[0]),
            y: self.filter.start(rate_rad_s[1]),
        }
    }

    /// One sample: gyro rates `[x, y]` (rad/s) and the readings of A1, A2, A3 (m/s²); returns
    /// the filtered rates `[x, y]`, rad/s.
    #[inline]
    pub fn step(
        &self,
        state: &mut TwoAxisState<F::State>,
        gyro_rad_s: [T; 2],
        accel_m_s2: [T; 3],
    ) -> [T; 2] {
        let [ax, ay] =
            self.triangle
                .angular_accel_rad_s2(accel_m_s2[0], accel_m_s2[1], accel_m_s2[2]);
        [
            self.filter.step(&mut state.x, gyro_rad_s[0], ax),
            self.filter.step(&mut state.y, gyro_rad_s[1], ay),
        ]
    }
}
