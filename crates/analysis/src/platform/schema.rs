//! The platform file as typed: the tables and keys a user writes, in file units (degrees, g,
//! µg), parsed by serde with unknown keys rejected. [`super::keys`] gives each key's unit,
//! range and comment; [`super::validate`] turns a file into the SI model.

use std::path::Path;

use gyroaid_core::Axis;
use serde::{Deserialize, Serialize};

use super::FilterKind;
use super::error::{PlatformError, line_column};

/// A platform file as written (file units). See the module docs and `docs/platform-file.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatformFile {
    /// A short name for reports.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A free-text description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Sample rate of the gyro and accelerometer channels, Hz.
    pub sample_rate_hz: f64,
    /// The rotation axes the platform senses and filters, e.g. `["x", "y"]`.
    pub axes: Vec<AxisName>,
    /// The rate gyros (at least one per axis).
    #[serde(default)]
    pub gyro: Vec<GyroFile>,
    /// The linear accelerometers.
    #[serde(default)]
    pub accelerometer: Vec<AccelerometerFile>,
    /// Filter settings.
    #[serde(default)]
    pub filter: FilterFile,
    /// How a real log names its columns.
    #[serde(default)]
    pub log: LogFile,
}

/// An axis name in a file: `"x"`, `"y"` or `"z"`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AxisName {
    /// x.
    #[default]
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl From<AxisName> for Axis {
    fn from(a: AxisName) -> Axis {
        match a {
            AxisName::X => Axis::X,
            AxisName::Y => Axis::Y,
            AxisName::Z => Axis::Z,
        }
    }
}

impl From<Axis> for AxisName {
    fn from(a: Axis) -> AxisName {
        match a {
            Axis::X => AxisName::X,
            Axis::Y => AxisName::Y,
            Axis::Z => AxisName::Z,
        }
    }
}

/// Order of a sensor's bandwidth model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ResponseKind {
    /// First-order low-pass.
    #[default]
    FirstOrder,
    /// Second-order low-pass (with `damping`).
    SecondOrder,
}

/// One `[[gyro]]` table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GyroFile {
    /// Name (default: the axis).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Sensitive axis, `"x"`, `"y"` or `"z"` (one of the platform's `axes`).
    pub axis: AxisName,
    /// Column in a log (default `gyro_<axis>`, or `gyro_<name>` when an axis has several).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<String>,
    /// Unit of that column when its header does not say: `"deg/s"` (default) or `"rad/s"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column_unit: Option<String>,
    /// White rate noise (angle random walk) density, °/s/√Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_density_deg_s_rt_hz: Option<f64>,
    /// White rate noise as the RMS of one sample, °/s (instead of the density).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_rms_deg_s: Option<f64>,
    /// Whether the white noise passes through the bandwidth model (default false).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_filtered: Option<bool>,
    /// Constant bias, °/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_deg_s: Option<f64>,
    /// Bias instability `B` (IEEE 952 flicker, Allan floor 0.664 B), °/h.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_instability_deg_h: Option<f64>,
    /// Band of the flicker's 1/f spectrum, `[low, high]` Hz (default `[1e-4, 10]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_instability_band_hz: Option<[f64; 2]>,
    /// Rate random walk `K`, °/h/√h.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate_random_walk_deg_h_rt_h: Option<f64>,
    /// Scale-factor error, ppm (output = (1 + e) · rate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_factor_error_ppm: Option<f64>,
    /// −3 dB bandwidth, Hz (absent: an ideal sampler).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bandwidth_hz: Option<f64>,
    /// Order of the bandwidth model (default first order).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub response: Option<ResponseKind>,
    /// Damping ratio of the second-order model (default 0.7071, Butterworth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    /// Output resolution (LSB), °/s (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantization_deg_s: Option<f64>,
    /// Full-scale range ±, °/s (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_deg_s: Option<f64>,
    /// Sensitivity to specific force at the origin, `[x, y, z]`, (°/s)/g.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_sensitivity_deg_s_per_g: Option<[f64; 3]>,
}

/// One `[[accelerometer]]` table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccelerometerFile {
    /// Name (default `A<n>`, n the 1-based table index).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Column in a log (default `acc_<n>`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<String>,
    /// Unit of that column when its header does not say: `"m/s^2"` (default), `"g"`, `"mg"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column_unit: Option<String>,
    /// Position in the platform frame, `[x, y, z]`, m.
    pub position_m: [f64; 3],
    /// Sensitive axis, `[x, y, z]` (normalized; must not be zero).
    pub axis: [f64; 3],
    /// Noise as the RMS of one output sample, µg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_rms_ug: Option<f64>,
    /// Noise as a one-sided density, µg/√Hz (instead of the RMS).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_density_ug_rt_hz: Option<f64>,
    /// Whether the white noise passes through the bandwidth model (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_filtered: Option<bool>,
    /// −3 dB bandwidth, Hz (absent: an ideal sampler).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bandwidth_hz: Option<f64>,
    /// Order of the bandwidth model (default first order).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub response: Option<ResponseKind>,
    /// Damping ratio of the second-order model (default 0.7071).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    /// Constant bias, mg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_mg: Option<f64>,
    /// Bias drift (first-order Gauss–Markov) RMS, µg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_drift_ug: Option<f64>,
    /// Correlation time of the bias drift, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_drift_tau_s: Option<f64>,
    /// Scale-factor error, ppm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scale_factor_error_ppm: Option<f64>,
    /// Misalignment of the sensitive axis as a small rotation vector `[x, y, z]`, mrad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub misalignment_mrad: Option<[f64; 3]>,
    /// Output resolution (LSB), µg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantization_ug: Option<f64>,
    /// Full-scale range ±, g.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range_g: Option<f64>,
}

/// Where the Kalman filter's `R` and `Q` come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NoiseSourceKind {
    /// From the sensor specifications in this file (`R = σ_gyro²`, `Q` from the array).
    #[default]
    Specs,
    /// From `r_deg2_s2` and `q_deg2_s4`.
    Explicit,
    /// The paper's printed numbers, `R = 35`, `Q = 0.3` per step, `Γ = 1`.
    PaperLiteral,
}

/// The `[filter]` table.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterFile {
    /// Filter run by `gyroaid filter` (default `"kalman"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<FilterKind>,
    /// Source of `R` and `Q` (default `"specs"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_source: Option<NoiseSourceKind>,
    /// `R`, the variance of one gyro sample's noise, (°/s)² (with `noise_source = "explicit"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_deg2_s2: Option<f64>,
    /// `Q`, the variance of one sample of the measured angular acceleration, (°/s²)².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_deg2_s4: Option<f64>,
    /// Butterworth order (default 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub butterworth_order: Option<u32>,
    /// Butterworth cutoff, Hz (default 50).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub butterworth_cutoff_hz: Option<f64>,
    /// PT1 cutoff, Hz (default 50).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pt1_cutoff_hz: Option<f64>,
    /// Random walk of the angular-acceleration bias state of the bias-aware filter, (°/s²)/√s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_random_walk_deg_s2_rt_s: Option<f64>,
    /// Innovation gate in standard deviations (absent: no gate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub innovation_gate_sigma: Option<f64>,
}

/// The `[log]` table: how a real log is laid out.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogFile {
    /// Name of the time column, in seconds (default `"t"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_column: Option<String>,
    /// Name of a column flagging rows to exclude (nonzero = excluded), e.g. saturation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exclude_column: Option<String>,
}

impl PlatformFile {
    /// Parses TOML text (syntax, unknown keys, types); `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: Option<&Path>) -> Result<PlatformFile, PlatformError> {
        toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((1, 1), |s| line_column(text, s.start));
            PlatformError::Syntax {
                file: file.map(Path::to_path_buf),
                line,
                column,
                message: e.message().trim().to_string(),
            }
        })
    }
}
