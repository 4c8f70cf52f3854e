//! The validated platform, SI units throughout: its sensors (in [`super::sensor`]), the filter
//! settings and the log layout.

use gyroaid_core::Axis;

use super::FilterKind;
use super::sensor::{Accelerometer, Gyro};

/// Source of the Kalman filter's `R` and `Q` (validated, SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoiseSource {
    /// From the sensor specifications.
    Specs,
    /// Given values.
    Explicit {
        /// Variance of one gyro sample, (rad/s)².
        r_rad2_s2: f64,
        /// Variance of one sample of the angular acceleration, (rad/s²)².
        q_rad2_s4: f64,
    },
    /// The paper's printed numbers read as per-step variances (`Γ = 1`).
    PaperLiteral,
}

impl NoiseSource {
    /// The paper's `R` (unit not stated; read per step with `Γ = 1`).
    pub const PAPER_R: f64 = 35.0;
    /// The paper's `Q` (unit not stated; read per step with `Γ = 1`).
    pub const PAPER_Q: f64 = 0.3;
}

/// Validated filter settings (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterSettings {
    /// The filter to run.
    pub kind: FilterKind,
    /// Source of `R` and `Q`.
    pub noise: NoiseSource,
    /// Butterworth order.
    pub butterworth_order: u32,
    /// Butterworth cutoff, Hz.
    pub butterworth_cutoff_hz: f64,
    /// PT1 cutoff, Hz.
    pub pt1_cutoff_hz: f64,
    /// Random walk of the bias state of the bias-aware filter, (rad/s²)/√s.
    pub bias_random_walk_rad_s2_rt_s: f64,
    /// Innovation gate, standard deviations (`None`: no gate).
    pub innovation_gate_sigma: Option<f64>,
}

/// Validated log layout.
#[derive(Clone, Debug, PartialEq)]
pub struct LogSettings {
    /// Time column name (seconds).
    pub time_column: String,
    /// Column flagging rows to exclude, if any.
    pub exclude_column: Option<String>,
}

/// A validated platform, SI units throughout.
#[derive(Clone, Debug, PartialEq)]
pub struct Platform {
    /// Short name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Sensed axes, in file order.
    pub axes: Vec<Axis>,
    /// Gyros, in file order.
    pub gyros: Vec<Gyro>,
    /// Accelerometers, in file order.
    pub accelerometers: Vec<Accelerometer>,
    /// Filter settings.
    pub filter: FilterSettings,
    /// Log layout.
    pub log: LogSettings,
}

impl Platform {
    /// The sample period, s.
    pub fn sample_period_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }

    /// The accelerometer mounts (position and nominal axis) for `gyroaid_core::accel::AccelArray`.
    pub fn accel_mounts(&self) -> Vec<gyroaid_core::accel::AccelMount<f64>> {
        self.accelerometers
            .iter()
            .map(|a| gyroaid_core::accel::AccelMount {
                position_m: a.position_m,
                axis: a.axis,
            })
            .collect()
    }

    /// Per-sample white-noise variance of every accelerometer, (m/s²)², in platform order: the
    /// input of `AccelArray::angular_accel_variance` for the Kalman `Q` from specs.
    pub fn accel_noise_variances_m2_s4(&self) -> Vec<f64> {
        self.accelerometers
            .iter()
            .map(|a| a.noise_variance_m2_s4(self.sample_rate_hz))
            .collect()
    }

    /// The first gyro on `axis`, if any.
    pub fn gyro_on(&self, axis: Axis) -> Option<&Gyro> {
        self.gyros.iter().find(|g| g.axis == axis)
    }
}
