//! The sensor-aware optimal filter (issue 13): a model of each axis that carries the rate, the
//! angular acceleration and the sensors' bandwidths and noise colour; its exact
//! discretization; its steady Kalman filter for an objective; a fixed-lag smoother of the same
//! model; the error of the best causal linear estimator; and the metrics of any linear
//! estimator as exact frequency-domain integrals. `docs/optimal-filter.md` explains the model
//! and gives the numbers of the default platform.
//!
//! | module | what |
//! | --- | --- |
//! | [`comparison`] | every filter against the optimum, with the ±20 % robustness |
//! | [`model`] | the continuous model of an axis from the platform, motion priors, M1 |
//! | [`discrete`] | Van Loan discretization, the steady filter (the core's Riccati solver) |
//! | [`filter`] | the model filter for an objective (`rate`, `noise`, `los`), run over records |
//! | [`metrics`] | static level, rate error, sines, LOS jitter, 45° crossover of any estimator |
//! | [`optimum`] | the causal optimum by Riccati and by Wiener–Hopf |
//! | [`robust`] | the benefit with the bandwidths mis-stated |
//! | [`identify`] | a sensor's bandwidth from a log with a known excitation |
//! | [`smoother`] | the fixed-lag smoother of the model |
//! | [`lti`] | a state-space estimator and its two transfer paths |
//! | [`mat`] | a small dense matrix |

pub mod comparison;
pub mod discrete;
pub mod filter;
pub mod identify;
pub mod lti;
pub mod mat;
pub mod metrics;
pub mod model;
pub mod noise_fit;
pub mod optimum;
pub mod robust;
pub mod smoother;

pub use filter::{ModelFilter, Objective};
pub use metrics::{Estimator, Metrics, Scenario};
pub use model::{AxisSensors, MotionPrior, RateSpectrum};

use gyroaid_core::Axis;

use crate::rate_filter::RateFilterError;
use crate::stabilize::StabilizeError;

/// What went wrong designing or evaluating a model filter.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum OptimalError {
    /// The core refused a parameter (its message names it).
    #[error("{context}: {source}")]
    Core {
        /// What was being built.
        context: String,
        /// The core's error.
        source: gyroaid_core::Error,
    },
    /// The platform has no gyro on the axis.
    #[error("the platform has no gyro on the {0} axis")]
    NoGyro(Axis),
    /// Building the accelerometer array or the paper's filter failed.
    #[error(transparent)]
    Filter(RateFilterError),
    /// The stabilization loop refused the estimator.
    #[error(transparent)]
    Stabilize(StabilizeError),
    /// A parameter is out of range.
    #[error("`{parameter}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The parameter.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range.
        allowed: String,
    },
    /// The model has more states than the filter runs with.
    #[error("the model has {states} states; at most {max} are supported")]
    TooManyStates {
        /// States of the model.
        states: usize,
        /// The limit.
        max: usize,
    },
}
