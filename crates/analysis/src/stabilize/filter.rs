//! The rate feedback filters compared in the loop (paper Fig. 10 and beyond).
//!
//! Each case names a filter and the accelerometers it runs with. The Kalman filters take `R`
//! and `Q` from the (possibly improved) sensor specifications through
//! [`crate::rate_filter::spec_noise`], and run at their steady-state gain (the time-varying
//! filter converges within a second and is the same filter after that); every filter is the
//! core's, run through its [`RateFilter`] interface, which also gives its analytic response from
//! each input.

use gyroaid_core::Axis;
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman, SteadyBiasState, SteadyStateBiasAware};
use gyroaid_core::biquad::{Sos, SosState};
use gyroaid_core::butterworth;
use gyroaid_core::filter::{PassThrough, RateFilter};
use gyroaid_core::kalman::{RateKalmanConfig, SteadyRateState, SteadyStateRate};
use gyroaid_core::pt1::{Pt1, Pt1State};
use num_complex::Complex64 as C64;
use serde::Serialize;

use super::StabilizeError;
use crate::filter_kind::FilterKind;
use crate::optimal::{Objective, filter::ModelFilter, metrics::Scenario};
use crate::platform::Platform;
use crate::rate_filter::spec_noise;

/// The design of a low-pass case: its order (the Butterworth's; a PT1 is first order) and
/// cutoff.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LowPass {
    /// Order, 1–8 (Butterworth only).
    pub order: usize,
    /// Cutoff, Hz.
    pub cutoff_hz: f64,
}

/// One line of the comparison: a filter and the accelerometers it uses.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterCase {
    /// Label for tables and legends.
    pub label: String,
    /// The filter.
    pub kind: FilterKind,
    /// The low-pass of a Butterworth or PT1 case; `None` takes the platform's `[filter]`
    /// settings. Ignored by the other kinds.
    pub low_pass: Option<LowPass>,
    /// The objective of an [`FilterKind::Optimal`] case (`None`: [`Objective::Los`], the one
    /// the loop is about). Ignored by the other kinds.
    pub objective: Option<Objective>,
    /// Factor on every accelerometer's white-noise density (1: the platform's sensors; 0.1: a
    /// ten times better accelerometer). It changes both the simulated sensors and `Q`.
    pub accel_noise_scale: f64,
}

impl FilterCase {
    /// The paper's Fig. 10 comparison and its extensions: raw gyro, Butterworth 50 Hz 2nd
    /// order, Kalman with the platform's (CF-1 class) accelerometers, Kalman with accelerometers
    /// ten times less noisy, the bias-aware Kalman filter with the platform's, and the model
    /// filter of [`crate::optimal`] with the platform's, designed for the least rate error (the
    /// fastest loop) and for the least LOS jitter.
    pub fn fig10() -> Vec<FilterCase> {
        vec![
            FilterCase {
                label: "raw gyro".into(),
                kind: FilterKind::None,
                low_pass: None,
                objective: None,
                accel_noise_scale: 1.0,
            },
            FilterCase {
                label: "Butterworth 50 Hz, 2nd order".into(),
                kind: FilterKind::Butterworth,
                low_pass: Some(LowPass {
                    order: 2,
                    cutoff_hz: 50.0,
                }),
                objective: None,
                accel_noise_scale: 1.0,
            },
            FilterCase {
                label: "Kalman, CF-1 class accelerometers".into(),
                kind: FilterKind::Kalman,
                low_pass: None,
                objective: None,
                accel_noise_scale: 1.0,
            },
            FilterCase {
                label: "Kalman, accelerometers 10x less noisy".into(),
                kind: FilterKind::Kalman,
                low_pass: None,
                objective: None,
                accel_noise_scale: 0.1,
            },
            FilterCase {
                label: "bias-aware Kalman, CF-1 class accelerometers".into(),
                kind: FilterKind::BiasAware,
                low_pass: None,
                objective: None,
                accel_noise_scale: 1.0,
            },
            FilterCase {
                label: "model filter, objective rate".into(),
                kind: FilterKind::Optimal,
                low_pass: None,
                objective: Some(Objective::Rate),
                accel_noise_scale: 1.0,
            },
            FilterCase {
                label: "model filter, objective los".into(),
                kind: FilterKind::Optimal,
                low_pass: None,
                objective: Some(Objective::Los),
                accel_noise_scale: 1.0,
            },
        ]
    }

    /// Whether the filter uses the accelerometers.
    pub fn uses_accelerometers(&self) -> bool {
        self.kind.uses_acceleration() || self.kind.is_model()
    }

    /// The low-pass this case runs on `platform`: its own, or the platform's `[filter]`
    /// settings; `None` for the kinds that are not low-passes.
    pub fn low_pass_on(&self, platform: &Platform) -> Option<LowPass> {
        let settings = &platform.filter;
        match self.kind {
            FilterKind::Butterworth => Some(self.low_pass.unwrap_or(LowPass {
                order: settings.butterworth_order as usize,
                cutoff_hz: settings.butterworth_cutoff_hz,
            })),
            FilterKind::Pt1 => Some(self.low_pass.unwrap_or(LowPass {
                order: 1,
                cutoff_hz: settings.pt1_cutoff_hz,
            })),
            FilterKind::Kalman
            | FilterKind::BiasAware
            | FilterKind::Optimal
            | FilterKind::Smoother
            | FilterKind::None => None,
        }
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
    Raw(PassThrough<f64>),
    Sos(Sos<f64>),
    Pt1(Pt1<f64>),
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
    Pt1(Pt1State<f64>),
    Kalman(SteadyRateState<f64>),
    BiasAware(SteadyBiasState<f64>),
    Lti([f64; crate::optimal::lti::MAX_LOOP_STATES]),
}

/// Evaluates `$body` with `$f` bound to the [`RateFilter`] inside a [`Feedback`], or `$lti_body`
/// with `$lti` bound to a state-space estimator (not a core filter: any size, from the analysis).
macro_rules! each_feedback {
    ($feedback:expr, $f:ident => $body:expr, $lti:ident => $lti_body:expr) => {
        match $feedback {
            Feedback::Raw($f) => $body,
            Feedback::Sos($f) => $body,
            Feedback::Pt1($f) => $body,
            Feedback::Kalman($f) => $body,
            Feedback::BiasAware($f) => $body,
            Feedback::Lti($lti) => $lti_body,
        }
    };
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
        Ok(match (case.kind, case.low_pass_on(platform)) {
            (FilterKind::Butterworth, Some(lp)) => Feedback::Sos(
                butterworth::lowpass(lp.order, lp.cutoff_hz, fs)
                    .map_err(core("Butterworth filter"))?,
            ),
            (FilterKind::Pt1, Some(lp)) => {
                Feedback::Pt1(Pt1::new(lp.cutoff_hz, fs).map_err(core("PT1 filter"))?)
            }
            (FilterKind::Kalman, _) => {
                let (r, q) = noise()?;
                Feedback::Kalman(
                    SteadyStateRate::new(RateKalmanConfig::physical(t, r, q))
                        .map_err(core("Kalman filter"))?,
                )
            }
            (FilterKind::BiasAware, _) => {
                let (r, q) = noise()?;
                let rw = platform.filter.bias_random_walk_rad_s2_rt_s;
                let kf = BiasAwareKalman::<f64>::new(BiasAwareConfig {
                    rate: RateKalmanConfig::physical(t, r, q),
                    bias_q_per_step: rw * rw * t,
                })
                .map_err(core("bias-aware filter"))?;
                Feedback::BiasAware(kf.steady())
            }
            (FilterKind::Optimal, _) => {
                let objective = case.objective.unwrap_or(Objective::Los);
                let design = Scenario::new(platform, axis)
                    .and_then(|scenario| ModelFilter::for_objective(&scenario, objective, None));
                Feedback::Lti(
                    design
                        .map_err(|e| StabilizeError::Optimal(e.to_string()))?
                        .lti(),
                )
            }
            (FilterKind::Smoother, _) => {
                return Err(StabilizeError::OutOfRange {
                    parameter: "kind",
                    value: f64::NAN,
                    allowed: "a causal filter: the smoother needs samples after the one it \
                              estimates and cannot close a loop"
                        .into(),
                });
            }
            // `low_pass_on` designs every low-pass kind, so `(_, None)` is only `None`.
            (FilterKind::None, _) | (_, None) => {
                Feedback::Raw(PassThrough::new(fs).map_err(core("pass-through"))?)
            }
        })
    }

    /// A state at rest (zero rate).
    pub(crate) fn state(&self) -> FeedbackState {
        match self {
            Feedback::Raw(_) => FeedbackState::Raw,
            Feedback::Sos(f) => FeedbackState::Sos(f.start(0.0)),
            Feedback::Pt1(f) => FeedbackState::Pt1(f.start(0.0)),
            Feedback::Kalman(f) => FeedbackState::Kalman(f.start(0.0)),
            Feedback::BiasAware(f) => FeedbackState::BiasAware(f.start(0.0)),
            Feedback::Lti(_) => FeedbackState::Lti([0.0; crate::optimal::lti::MAX_LOOP_STATES]),
        }
    }

    /// One sample: gyro rate (rad/s) and measured angular acceleration (rad/s²).
    #[inline]
    pub(crate) fn step(&self, s: &mut FeedbackState, gyro_rad_s: f64, accel_rad_s2: f64) -> f64 {
        match (self, s) {
            (Feedback::Raw(_), _) => gyro_rad_s,
            (Feedback::Sos(f), FeedbackState::Sos(st)) => f.process(st, gyro_rad_s),
            (Feedback::Pt1(f), FeedbackState::Pt1(st)) => f.process(st, gyro_rad_s),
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
        each_feedback!(self, f => f.gyro_response(freq_hz).h, lti => lti.paths(freq_hz).0)
    }

    /// Response from the angular-acceleration input to the output, s.
    pub(crate) fn accel_path(&self, freq_hz: f64) -> C64 {
        each_feedback!(
            self,
            f => f.accel_response(freq_hz).map_or(C64::new(0.0, 0.0), |r| r.h),
            lti => lti.paths(freq_hz).1
        )
    }

    /// The steady-state rate gain `K` of a Kalman filter.
    pub(crate) fn kalman_gain(&self) -> Option<f64> {
        each_feedback!(self, f => f.steady_gain(), _lti => None)
    }

    /// Whether the filter reads the accelerometers.
    pub(crate) fn uses_accel(&self) -> bool {
        each_feedback!(self, f => f.uses_acceleration(), lti => lti.inputs() > 1)
    }
}
