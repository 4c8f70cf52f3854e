//! The rate feedback filters compared in the loop (paper Fig. 10 and beyond).
//!
//! Each case names a filter and the accelerometers it runs with. The Kalman filters take `R`
//! and `Q` from the (possibly improved) sensor specifications through
//! [`crate::rate_filter::spec_noise`], and run at their steady-state gain (the time-varying
//! filter converges within a second and is the same filter after that); every filter is the
//! core's, which also gives its analytic response from each input.

use gyroaid_core::Axis;
use gyroaid_core::FrequencyResponse;
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman, SteadyBiasState, SteadyStateBiasAware};
use gyroaid_core::biquad::{Sos, SosState};
use gyroaid_core::butterworth;
use gyroaid_core::kalman::{RateKalmanConfig, SteadyRateState, SteadyStateRate};
use num_complex::Complex64 as C64;
use serde::Serialize;

use super::StabilizeError;
use crate::platform::Platform;
use crate::rate_filter::spec_noise;

/// Which filter closes the rate loop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum FilterKind {
    /// The gyro as it is.
    RawGyro,
    /// A Butterworth low-pass on the gyro.
    Butterworth {
        /// Order (1–8).
        order: usize,
        /// Cutoff, Hz.
        cutoff_hz: f64,
    },
    /// The paper's Kalman filter at its steady-state gain.
    Kalman,
    /// The bias-aware two-state filter at its steady-state gain.
    BiasAware,
}

/// One line of the comparison: a filter and the accelerometers it uses.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterCase {
    /// Label for tables and legends.
    pub label: String,
    /// The filter.
    pub kind: FilterKind,
    /// Factor on every accelerometer's white-noise density (1: the platform's sensors; 0.1: a
    /// ten times better accelerometer). It changes both the simulated sensors and `Q`.
    pub accel_noise_scale: f64,
}

impl FilterCase {
    /// The paper's Fig. 10 comparison and its extensions: raw gyro, Butterworth 50 Hz 2nd
    /// order, Kalman with the platform's (CF-1 class) accelerometers, Kalman with accelerometers
    /// ten times less noisy, and the bias-aware Kalman filter with the platform's.
    pub fn fig10() -> Vec<FilterCase> {
        vec![
            FilterCase {
                label: "raw gyro".into(),
                kind: FilterKind::RawGyro,
                accel_noise_scale: 1.0,
            },
            FilterCase {
                label: "Butterworth 50 Hz, 2nd order".into(),
                kind: FilterKind::Butterworth {
                    order: 2,
                    cutoff_hz: 50.0,
                },
                accel_noise_scale: 1.0,
            },
            FilterCase {
                label: "Kalman, CF-1 class accelerometers".into(),
                kind: FilterKind::Kalman,
                accel_noise_scale: 1.0,
            },
            FilterCase {
                label: "Kalman, accelerometers 10x less noisy".into(),
                kind: FilterKind::Kalman,
                accel_noise_scale: 0.1,
            },
            FilterCase {
                label: "bias-aware Kalman, CF-1 class accelerometers".into(),
                kind: FilterKind::BiasAware,
                accel_noise_scale: 1.0,
            },
        ]
    }

    /// Whether the filter uses the accelerometers.
    pub fn uses_accelerometers(&self) -> bool {
        matches!(self.kind, FilterKind::Kalman | FilterKind::BiasAware)
    }

    /// The platform with this case's accelerometers.
    pub fn platform(&self, platform: &Platform) -> Result<Platform, StabilizeError> {
        let s = self.accel_noise_scale;
        if !(s.is_finite() && s >= 0.0) {
            return Err(StabilizeError::OutOfRange {
                parameter: "accel_noise_scale",
                value: s,
                allowed: ">= 0".into(),
            });
        }
        let mut p = platform.clone();
        for a in &mut p.accelerometers {
            a.noise_density_m_s2_rt_hz *= s;
        }
        Ok(p)
    }
}

/// A built filter for one axis.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Feedback {
    Raw,
    Sos(Sos<f64>),
    Kalman(SteadyStateRate<f64>),
    BiasAware(SteadyStateBiasAware<f64>),
    /// A state-space estimator (the model filters of `crate::optimal`).
    Lti(std::sync::Arc<crate::optimal::lti::Lti>),
}

/// The state of a [`Feedback`] filter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum FeedbackState {
    Raw,
    Sos(SosState<f64>),
    Kalman(SteadyRateState<f64>),
    BiasAware(SteadyBiasState<f64>),
    Lti([f64; crate::optimal::lti::MAX_LOOP_STATES]),
}

impl Feedback {
    /// Builds the case's filter for `axis` of `platform` (already the case's platform).
    pub(crate) fn new(
        case: &FilterCase,
        platform: &Platform,
        axis: Axis,
    ) -> Result<Self, StabilizeError> {
        let fs = platform.sample_rate_hz;
        let t = 1.0 / fs;
        let core = |what: &str| {
            let what = what.to_string();
            move |e: gyroaid_core::Error| StabilizeError::Core {
                context: what,
                source: e,
            }
        };
        let noise = || -> Result<(f64, f64), StabilizeError> {
            let all = spec_noise(platform).map_err(StabilizeError::Filter)?;
            let n = all
                .iter()
                .find(|n| n.axis == axis)
                .ok_or(StabilizeError::NoGyro { axis })?;
            Ok((n.r_rad2_s2, n.q_rad2_s4))
        };
        Ok(match case.kind {
            FilterKind::RawGyro => Feedback::Raw,
            FilterKind::Butterworth { order, cutoff_hz } => Feedback::Sos(
                butterworth::lowpass(order, cutoff_hz, fs).map_err(core("Butterworth filter"))?,
            ),
            FilterKind::Kalman => {
                let (r, q) = noise()?;
                Feedback::Kalman(
                    SteadyStateRate::new(RateKalmanConfig::physical(t, r, q))
                        .map_err(core("Kalman filter"))?,
                )
            }
            FilterKind::BiasAware => {
                let (r, q) = noise()?;
                let rw = platform.filter.bias_random_walk_rad_s2_rt_s;
                let kf = BiasAwareKalman::<f64>::new(BiasAwareConfig {
                    rate: RateKalmanConfig::physical(t, r, q),
                    bias_q_per_step: rw * rw * t,
                })
                .map_err(core("bias-aware filter"))?;
                Feedback::BiasAware(kf.steady())
            }
        })
    }

    /// A zero state.
    pub(crate) fn state(&self) -> FeedbackState {
        match self {
            Feedback::Raw => FeedbackState::Raw,
            Feedback::Sos(_) => FeedbackState::Sos(SosState::new()),
            Feedback::Kalman(_) => FeedbackState::Kalman(SteadyRateState::default()),
            Feedback::BiasAware(_) => FeedbackState::BiasAware(SteadyBiasState::default()),
            Feedback::Lti(_) => FeedbackState::Lti([0.0; crate::optimal::lti::MAX_LOOP_STATES]),
        }
    }

    /// One sample: gyro rate (rad/s) and measured angular acceleration (rad/s²).
    #[inline]
    pub(crate) fn step(&self, s: &mut FeedbackState, gyro_rad_s: f64, accel_rad_s2: f64) -> f64 {
        match (self, s) {
            (Feedback::Raw, _) => gyro_rad_s,
            (Feedback::Sos(f), FeedbackState::Sos(st)) => f.process(st, gyro_rad_s),
            (Feedback::Kalman(f), FeedbackState::Kalman(st)) => {
                f.step(st, gyro_rad_s, accel_rad_s2)
            }
            (Feedback::BiasAware(f), FeedbackState::BiasAware(st)) => {
                f.step(st, gyro_rad_s, accel_rad_s2)
            }
            (Feedback::Lti(f), FeedbackState::Lti(st)) => f.step(st, gyro_rad_s, accel_rad_s2),
            // A state from another filter: pass the gyro through (never built that way).
            _ => gyro_rad_s,
        }
    }

    /// Response from the gyro input to the output (unitless).
    pub(crate) fn gyro_path(&self, freq_hz: f64) -> C64 {
        match self {
            Feedback::Raw => C64::new(1.0, 0.0),
            Feedback::Sos(f) => f.response(freq_hz).h,
            Feedback::Kalman(f) => f.gyro_path_response(freq_hz).h,
            Feedback::BiasAware(f) => f.gyro_path_response(freq_hz).h,
            Feedback::Lti(f) => f.paths(freq_hz).0,
        }
    }

    /// Response from the angular-acceleration input to the output, s.
    pub(crate) fn accel_path(&self, freq_hz: f64) -> C64 {
        match self {
            Feedback::Raw | Feedback::Sos(_) => C64::new(0.0, 0.0),
            Feedback::Kalman(f) => f.accel_path_response(freq_hz).h,
            Feedback::BiasAware(f) => f.accel_path_response(freq_hz).h,
            Feedback::Lti(f) => f.paths(freq_hz).1,
        }
    }

    /// The steady-state rate gain `K` of a Kalman filter.
    pub(crate) fn kalman_gain(&self) -> Option<f64> {
        match self {
            Feedback::Kalman(f) => Some(f.gain()),
            Feedback::BiasAware(f) => Some(f.gain()[0]),
            _ => None,
        }
    }

    /// Whether the filter reads the accelerometers.
    pub(crate) fn uses_accel(&self) -> bool {
        match self {
            Feedback::Kalman(_) | Feedback::BiasAware(_) => true,
            Feedback::Lti(f) => f.inputs() > 1,
            Feedback::Raw | Feedback::Sos(_) => false,
        }
    }
}
