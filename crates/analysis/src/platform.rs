//! The platform file: one TOML file that describes a platform's sensors, their geometry and the
//! filter settings, for simulation and for processing real logs.
//!
//! Two layers, as a command-line tool separates what was typed from what drives the work:
//!
//! * [`PlatformFile`] and its tables are what the user writes: keys carry their unit in their
//!   name (`noise_density_deg_s_rt_hz`, `bias_mg`, `position_m`), degrees, g and µg allowed,
//!   unknown keys rejected (`deny_unknown_fields`);
//! * [`Platform`] is the validated model in SI units (rad/s, m/s², m, s, Hz), built by
//!   [`Platform::from_file`]; every out-of-range value is an error naming the key (with a
//!   1-based table index, `accelerometer[2].bandwidth_hz`) and the allowed range.
//!
//! [`Platform::paper_default`] is the built-in default platform of docs/design.md §2, and
//! [`default_platform_toml`] renders it as a commented file to start from. The reference of
//! every key is `docs/platform-file.md`.
//!
//! # Noise conventions
//!
//! Densities are one-sided. A sensor's white noise either passes through the sensor's bandwidth
//! model (`noise_filtered = true`: it originates in the sensing element) or is added at the
//! output, flat up to the Nyquist frequency (`false`: electronics and conversion noise, the flat
//! raw spectrum of the paper's gyro). A noise given as an RMS (`noise_rms_*`) is the standard
//! deviation of one output sample; the density follows as
//! `N = RMS / √B_n`, with `B_n` the noise-equivalent bandwidth of the bandwidth model when the
//! noise is filtered (`π f_c/2` first order, `ω_n/(8ζ)` second order) and `fs/2` otherwise. So
//! the paper's CF-1 accelerometer, "300 µg RMS over a 100 Hz bandwidth", is
//! `noise_rms_ug = 300`, `bandwidth_hz = 100` (first order, filtered): `N = 23.9 µg/√Hz`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use gyroaid_core::Axis;
use gyroaid_core::units::{
    DEG_PER_RAD, MICRO, MILLI, RAD_PER_DEG, S_PER_H, SQRT_S_PER_H, STANDARD_GRAVITY_M_S2,
};
use serde::{Deserialize, Serialize};

use crate::sim::dynamics::Response;

/// What is wrong with a platform file.
#[derive(Debug, thiserror::Error)]
pub enum PlatformError {
    /// The file could not be read.
    #[error("cannot read platform file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML does not parse, has an unknown key, a missing key or a value of the wrong type.
    #[error("{}line {line}, column {column}: {message}", file.as_ref().map(|f| format!("{}: ", f.display())).unwrap_or_default())]
    Syntax {
        /// The file, if read from one.
        file: Option<PathBuf>,
        /// 1-based line.
        line: usize,
        /// 1-based column (characters).
        column: usize,
        /// The parser's message (it names the key).
        message: String,
    },
    /// A value lies outside its allowed range.
    #[error("`{key}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The key, e.g. `accelerometer[2].bandwidth_hz`.
        key: String,
        /// The value as written.
        value: String,
        /// The allowed range, with its unit.
        allowed: String,
    },
    /// A key is required in this context.
    #[error("`{key}` is required: {why}")]
    Missing {
        /// The missing key.
        key: String,
        /// Why it is needed.
        why: String,
    },
    /// Two keys exclude each other.
    #[error("`{key}` and `{other}` cannot both be given")]
    Conflict {
        /// The first key.
        key: String,
        /// The key it conflicts with.
        other: String,
    },
    /// Any other inconsistency, naming the key.
    #[error("`{key}`: {message}")]
    Invalid {
        /// The key.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

// =============================================================================================
// The file as typed.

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

/// Which filter the platform runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterKind {
    /// The paper's one-state Kalman filter (eqs. 1–10).
    #[default]
    Kalman,
    /// The two-state filter `[ω, b_α]` that removes an accelerometer bias.
    BiasAware,
    /// A Butterworth low-pass on the gyro alone.
    Butterworth,
    /// A first-order (PT1) low-pass on the gyro alone.
    Pt1,
    /// The raw gyro.
    None,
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

// =============================================================================================
// The validated model (SI).

/// A channel unit of a log column, with its factor to SI.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnUnit {
    /// Degrees per second.
    DegPerS,
    /// Radians per second.
    RadPerS,
    /// Metres per second squared.
    MPerS2,
    /// Standard gravity.
    G,
    /// Milli-g.
    MilliG,
}

impl ColumnUnit {
    /// The unit as written in a header bracket (`deg/s`, `m/s^2`, …).
    pub fn symbol(self) -> &'static str {
        match self {
            ColumnUnit::DegPerS => "deg/s",
            ColumnUnit::RadPerS => "rad/s",
            ColumnUnit::MPerS2 => "m/s^2",
            ColumnUnit::G => "g",
            ColumnUnit::MilliG => "mg",
        }
    }

    /// Factor from this unit to SI (`value_si = value · factor`).
    pub fn to_si(self) -> f64 {
        match self {
            ColumnUnit::DegPerS => RAD_PER_DEG,
            ColumnUnit::RadPerS | ColumnUnit::MPerS2 => 1.0,
            ColumnUnit::G => STANDARD_GRAVITY_M_S2,
            ColumnUnit::MilliG => STANDARD_GRAVITY_M_S2 * MILLI,
        }
    }
}

/// A validated rate gyro (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct Gyro {
    /// Name.
    pub name: String,
    /// Sensitive axis.
    pub axis: Axis,
    /// Column name in logs and simulated output.
    pub column: String,
    /// Unit of the column when the header does not say.
    pub column_unit: ColumnUnit,
    /// White rate noise density, rad/s/√Hz (one-sided).
    pub noise_density_rad_s_rt_hz: f64,
    /// Whether the white noise passes through the bandwidth model.
    pub noise_filtered: bool,
    /// Constant bias, rad/s.
    pub bias_rad_s: f64,
    /// Bias instability `B`, rad/s.
    pub bias_instability_rad_s: f64,
    /// Band of the flicker's 1/f spectrum, Hz.
    pub bias_instability_band_hz: [f64; 2],
    /// Rate random walk `K`, rad/s/√s.
    pub rate_random_walk_rad_s_rt_s: f64,
    /// Scale-factor error (fraction).
    pub scale_factor_error: f64,
    /// Bandwidth model.
    pub response: Response,
    /// LSB, rad/s (0: none).
    pub quantization_rad_s: f64,
    /// Full scale ±, rad/s (infinite: none).
    pub range_rad_s: f64,
    /// Sensitivity to specific force at the origin, (rad/s)/(m/s²).
    pub g_sensitivity_rad_s_per_m_s2: [f64; 3],
}

impl Gyro {
    /// Variance of one sample of the white noise, (rad/s)²: `N² · B_n`, `B_n` the model's
    /// noise bandwidth when the noise is filtered, `fs/2` otherwise. This is the Kalman `R`.
    pub fn white_noise_variance_rad2_s2(&self, sample_rate_hz: f64) -> f64 {
        let n = self.noise_density_rad_s_rt_hz;
        n * n * noise_band_hz(&self.response, self.noise_filtered, sample_rate_hz)
    }
}

/// A validated linear accelerometer (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct Accelerometer {
    /// Name.
    pub name: String,
    /// Column name in logs and simulated output.
    pub column: String,
    /// Unit of the column when the header does not say.
    pub column_unit: ColumnUnit,
    /// Position in the platform frame, m.
    pub position_m: [f64; 3],
    /// Nominal sensitive axis (unit vector): what the processing assumes.
    pub axis: [f64; 3],
    /// White noise density, m/s²/√Hz (one-sided).
    pub noise_density_m_s2_rt_hz: f64,
    /// Whether the white noise passes through the bandwidth model.
    pub noise_filtered: bool,
    /// Bandwidth model.
    pub response: Response,
    /// Constant bias, m/s².
    pub bias_m_s2: f64,
    /// Bias drift (Gauss–Markov) RMS, m/s².
    pub bias_drift_m_s2: f64,
    /// Bias drift correlation time, s.
    pub bias_drift_tau_s: f64,
    /// Scale-factor error (fraction).
    pub scale_factor_error: f64,
    /// Misalignment rotation vector, rad.
    pub misalignment_rad: [f64; 3],
    /// LSB, m/s² (0: none).
    pub quantization_m_s2: f64,
    /// Full scale ±, m/s² (infinite: none).
    pub range_m_s2: f64,
}

impl Accelerometer {
    /// The actual sensitive axis: the nominal axis turned by the misalignment rotation vector
    /// `θ` (exact rotation, Rodrigues), a unit vector.
    pub fn sensing_axis(&self) -> [f64; 3] {
        let t = self.misalignment_rad;
        let th = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        let u = self.axis;
        if th == 0.0 {
            return u;
        }
        let k = [t[0] / th, t[1] / th, t[2] / th];
        let (s, c) = (libm::sin(th), libm::cos(th));
        let kxu = crate::sim::motion::cross(&k, &u);
        let kdu = crate::sim::motion::dot(&k, &u);
        [
            u[0] * c + kxu[0] * s + k[0] * kdu * (1.0 - c),
            u[1] * c + kxu[1] * s + k[1] * kdu * (1.0 - c),
            u[2] * c + kxu[2] * s + k[2] * kdu * (1.0 - c),
        ]
    }

    /// Variance of one sample of the white noise, (m/s²)² (see [`Gyro::white_noise_variance_rad2_s2`]).
    pub fn noise_variance_m2_s4(&self, sample_rate_hz: f64) -> f64 {
        let n = self.noise_density_m_s2_rt_hz;
        n * n * noise_band_hz(&self.response, self.noise_filtered, sample_rate_hz)
    }
}

/// The band over which white noise of a sensor is integrated into one sample's variance, Hz.
fn noise_band_hz(response: &Response, filtered: bool, sample_rate_hz: f64) -> f64 {
    match (filtered, response.noise_bandwidth_hz()) {
        (true, Some(b)) => b,
        _ => 0.5 * sample_rate_hz,
    }
}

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

// =============================================================================================
// Validation.

struct Check<'a> {
    prefix: &'a str,
}

impl Check<'_> {
    fn key(&self, name: &str) -> String {
        if self.prefix.is_empty() {
            name.to_string()
        } else {
            format!("{}.{name}", self.prefix)
        }
    }

    /// `lo < v ≤ hi` (or `lo ≤ v` when `lo_inclusive`), finite.
    fn range(
        &self,
        name: &str,
        v: f64,
        lo: f64,
        lo_inclusive: bool,
        hi: f64,
        unit: &str,
    ) -> Result<f64, PlatformError> {
        let ok_lo = if lo_inclusive { v >= lo } else { v > lo };
        if v.is_finite() && ok_lo && v <= hi {
            Ok(v)
        } else {
            Err(PlatformError::OutOfRange {
                key: self.key(name),
                value: format!("{v}"),
                allowed: format!(
                    "{lo} {} value ≤ {hi}{}",
                    if lo_inclusive { "≤" } else { "<" },
                    if unit.is_empty() {
                        String::new()
                    } else {
                        format!(" {unit}")
                    }
                ),
            })
        }
    }

    fn nonneg(
        &self,
        name: &str,
        v: Option<f64>,
        hi: f64,
        unit: &str,
    ) -> Result<f64, PlatformError> {
        v.map_or(Ok(0.0), |v| self.range(name, v, 0.0, true, hi, unit))
    }

    fn signed(
        &self,
        name: &str,
        v: Option<f64>,
        bound: f64,
        unit: &str,
    ) -> Result<f64, PlatformError> {
        v.map_or(Ok(0.0), |v| self.range(name, v, -bound, true, bound, unit))
    }

    fn response(
        &self,
        bandwidth_hz: Option<f64>,
        kind: Option<ResponseKind>,
        damping: Option<f64>,
    ) -> Result<Response, PlatformError> {
        let Some(bw) = bandwidth_hz else {
            if kind.is_some() {
                return Err(PlatformError::Missing {
                    key: self.key("bandwidth_hz"),
                    why: "`response` describes the bandwidth model, so it needs a bandwidth".into(),
                });
            }
            if damping.is_some() {
                return Err(PlatformError::Missing {
                    key: self.key("bandwidth_hz"),
                    why: "`damping` belongs to a second-order bandwidth model".into(),
                });
            }
            return Ok(Response::Ideal);
        };
        let bw = self.range("bandwidth_hz", bw, 0.0, false, 1e6, "Hz")?;
        match kind.unwrap_or_default() {
            ResponseKind::FirstOrder => {
                if damping.is_some() {
                    return Err(PlatformError::Invalid {
                        key: self.key("damping"),
                        message: "only a second-order response has a damping ratio; set `response = \"second-order\"`".into(),
                    });
                }
                Ok(Response::FirstOrder { bandwidth_hz: bw })
            }
            ResponseKind::SecondOrder => {
                let z = self.range(
                    "damping",
                    damping.unwrap_or(core::f64::consts::FRAC_1_SQRT_2),
                    0.0,
                    false,
                    10.0,
                    "",
                )?;
                Ok(Response::SecondOrder {
                    bandwidth_hz: bw,
                    damping: z,
                })
            }
        }
    }

    fn vector(
        &self,
        name: &str,
        v: [f64; 3],
        bound: f64,
        unit: &str,
    ) -> Result<[f64; 3], PlatformError> {
        for c in v {
            if !(c.is_finite() && c.abs() <= bound) {
                return Err(PlatformError::OutOfRange {
                    key: self.key(name),
                    value: format!("{v:?}"),
                    allowed: format!("components in −{bound} … {bound} {unit}"),
                });
            }
        }
        Ok(v)
    }
}

fn rate_unit(key: String, u: Option<&str>) -> Result<ColumnUnit, PlatformError> {
    match u.unwrap_or("deg/s") {
        "deg/s" => Ok(ColumnUnit::DegPerS),
        "rad/s" => Ok(ColumnUnit::RadPerS),
        other => Err(PlatformError::OutOfRange {
            key,
            value: format!("{other:?}"),
            allowed: "\"deg/s\" or \"rad/s\"".into(),
        }),
    }
}

fn accel_unit(key: String, u: Option<&str>) -> Result<ColumnUnit, PlatformError> {
    match u.unwrap_or("m/s^2") {
        "m/s^2" => Ok(ColumnUnit::MPerS2),
        "g" => Ok(ColumnUnit::G),
        "mg" => Ok(ColumnUnit::MilliG),
        other => Err(PlatformError::OutOfRange {
            key,
            value: format!("{other:?}"),
            allowed: "\"m/s^2\", \"g\" or \"mg\"".into(),
        }),
    }
}

/// Largest sample rate accepted, Hz.
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e6;

impl Platform {
    /// Parses and validates a platform file's text.
    pub fn from_toml_str(text: &str) -> Result<Platform, PlatformError> {
        let file = PlatformFile::from_toml_str(text, None)?;
        Platform::from_file(&file)
    }

    /// Reads, parses and validates a platform file.
    pub fn read(path: &Path) -> Result<Platform, PlatformError> {
        let text = std::fs::read_to_string(path).map_err(|source| PlatformError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let file = PlatformFile::from_toml_str(&text, Some(path))?;
        Platform::from_file(&file)
    }

    /// Validates a parsed file and converts it to SI.
    pub fn from_file(f: &PlatformFile) -> Result<Platform, PlatformError> {
        let top = Check { prefix: "" };
        let fs = top.range(
            "sample_rate_hz",
            f.sample_rate_hz,
            0.0,
            false,
            MAX_SAMPLE_RATE_HZ,
            "Hz",
        )?;
        let nyquist = 0.5 * fs;
        if f.axes.is_empty() {
            return Err(PlatformError::Missing {
                key: "axes".into(),
                why: "list at least one of \"x\", \"y\", \"z\"".into(),
            });
        }
        let mut axes: Vec<Axis> = Vec::new();
        for a in &f.axes {
            let a = Axis::from(*a);
            if axes.contains(&a) {
                return Err(PlatformError::Invalid {
                    key: "axes".into(),
                    message: format!("axis \"{a}\" is listed twice"),
                });
            }
            axes.push(a);
        }

        let mut gyros = Vec::with_capacity(f.gyro.len());
        for (i, g) in f.gyro.iter().enumerate() {
            let prefix = format!("gyro[{}]", i + 1);
            let c = Check { prefix: &prefix };
            let axis = Axis::from(g.axis);
            if !axes.contains(&axis) {
                return Err(PlatformError::Invalid {
                    key: c.key("axis"),
                    message: format!("\"{axis}\" is not one of the platform's `axes`"),
                });
            }
            let response = c.response(g.bandwidth_hz, g.response, g.damping)?;
            let noise_filtered = g.noise_filtered.unwrap_or(false);
            let band = noise_band_hz(&response, noise_filtered, fs);
            let density = match (g.noise_density_deg_s_rt_hz, g.noise_rms_deg_s) {
                (Some(_), Some(_)) => {
                    return Err(PlatformError::Conflict {
                        key: c.key("noise_density_deg_s_rt_hz"),
                        other: c.key("noise_rms_deg_s"),
                    });
                }
                (Some(d), None) => {
                    c.nonneg("noise_density_deg_s_rt_hz", Some(d), 1e3, "°/s/√Hz")?
                }
                (None, Some(r)) => c.nonneg("noise_rms_deg_s", Some(r), 1e5, "°/s")? / band.sqrt(),
                (None, None) => 0.0,
            } * RAD_PER_DEG;
            let band_hz = match g.bias_instability_band_hz {
                None => [1e-4, 10.0],
                Some([lo, hi]) => {
                    if !(lo > 0.0 && hi > lo && hi <= 1e6 && lo.is_finite()) {
                        return Err(PlatformError::OutOfRange {
                            key: c.key("bias_instability_band_hz"),
                            value: format!("[{lo}, {hi}]"),
                            allowed: "[low, high] with 0 < low < high ≤ 1e6 Hz".into(),
                        });
                    }
                    [lo, hi]
                }
            };
            let name = g.name.clone().unwrap_or_else(|| axis.name().to_string());
            gyros.push(Gyro {
                column: g.column.clone().unwrap_or_default(),
                column_unit: rate_unit(c.key("column_unit"), g.column_unit.as_deref())?,
                noise_density_rad_s_rt_hz: density,
                noise_filtered,
                bias_rad_s: c.signed("bias_deg_s", g.bias_deg_s, 1e5, "°/s")? * RAD_PER_DEG,
                bias_instability_rad_s: c.nonneg(
                    "bias_instability_deg_h",
                    g.bias_instability_deg_h,
                    1e6,
                    "°/h",
                )? * RAD_PER_DEG
                    / S_PER_H,
                bias_instability_band_hz: band_hz,
                rate_random_walk_rad_s_rt_s: c.nonneg(
                    "rate_random_walk_deg_h_rt_h",
                    g.rate_random_walk_deg_h_rt_h,
                    1e6,
                    "°/h/√h",
                )? * RAD_PER_DEG
                    / (S_PER_H * SQRT_S_PER_H),
                scale_factor_error: c.range(
                    "scale_factor_error_ppm",
                    g.scale_factor_error_ppm.unwrap_or(0.0),
                    -1e6,
                    false,
                    1e6,
                    "ppm",
                )? * MICRO,
                response,
                quantization_rad_s: c.nonneg(
                    "quantization_deg_s",
                    g.quantization_deg_s,
                    1e3,
                    "°/s",
                )? * RAD_PER_DEG,
                range_rad_s: match g.range_deg_s {
                    None => f64::INFINITY,
                    Some(r) => c.range("range_deg_s", r, 0.0, false, 1e7, "°/s")? * RAD_PER_DEG,
                },
                g_sensitivity_rad_s_per_m_s2: {
                    let v = c.vector(
                        "g_sensitivity_deg_s_per_g",
                        g.g_sensitivity_deg_s_per_g.unwrap_or([0.0; 3]),
                        1e3,
                        "(°/s)/g",
                    )?;
                    v.map(|x| x * RAD_PER_DEG / STANDARD_GRAVITY_M_S2)
                },
                name,
                axis,
            });
        }
        for a in &axes {
            if !gyros.iter().any(|g| g.axis == *a) {
                return Err(PlatformError::Missing {
                    key: "gyro".into(),
                    why: format!(
                        "axis \"{a}\" is in `axes` but has no [[gyro]] with axis = \"{a}\""
                    ),
                });
            }
        }
        // Default columns: gyro_<axis> when the axis has one gyro, else gyro_<name>.
        for i in 0..gyros.len() {
            if gyros[i].column.is_empty() {
                let axis = gyros[i].axis;
                let shared = gyros.iter().filter(|g| g.axis == axis).count() > 1;
                gyros[i].column = if shared {
                    format!("gyro_{}", gyros[i].name)
                } else {
                    format!("gyro_{axis}")
                };
            }
        }

        let mut accelerometers = Vec::with_capacity(f.accelerometer.len());
        for (i, a) in f.accelerometer.iter().enumerate() {
            let prefix = format!("accelerometer[{}]", i + 1);
            let c = Check { prefix: &prefix };
            let position_m = c.vector("position_m", a.position_m, 100.0, "m")?;
            let axis = c.vector("axis", a.axis, 1e6, "")?;
            let norm = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
            if norm == 0.0 {
                return Err(PlatformError::Invalid {
                    key: c.key("axis"),
                    message: "the sensitive axis must not be the zero vector".into(),
                });
            }
            let response = c.response(a.bandwidth_hz, a.response, a.damping)?;
            let noise_filtered = a.noise_filtered.unwrap_or(true);
            let band = noise_band_hz(&response, noise_filtered, fs);
            let density_ug = match (a.noise_density_ug_rt_hz, a.noise_rms_ug) {
                (Some(_), Some(_)) => {
                    return Err(PlatformError::Conflict {
                        key: c.key("noise_density_ug_rt_hz"),
                        other: c.key("noise_rms_ug"),
                    });
                }
                (Some(d), None) => c.nonneg("noise_density_ug_rt_hz", Some(d), 1e7, "µg/√Hz")?,
                (None, Some(r)) => c.nonneg("noise_rms_ug", Some(r), 1e8, "µg")? / band.sqrt(),
                (None, None) => 0.0,
            };
            let drift = c.nonneg("bias_drift_ug", a.bias_drift_ug, 1e8, "µg")?;
            let tau = match a.bias_drift_tau_s {
                None if drift > 0.0 => {
                    return Err(PlatformError::Missing {
                        key: c.key("bias_drift_tau_s"),
                        why: "a bias drift needs its correlation time".into(),
                    });
                }
                None => 1.0,
                Some(t) => c.range("bias_drift_tau_s", t, 0.0, false, 1e9, "s")?,
            };
            let ug = MICRO * STANDARD_GRAVITY_M_S2;
            accelerometers.push(Accelerometer {
                name: a.name.clone().unwrap_or_else(|| format!("A{}", i + 1)),
                column: a.column.clone().unwrap_or_else(|| format!("acc_{}", i + 1)),
                column_unit: accel_unit(c.key("column_unit"), a.column_unit.as_deref())?,
                position_m,
                axis: axis.map(|x| x / norm),
                noise_density_m_s2_rt_hz: density_ug * ug,
                noise_filtered,
                response,
                bias_m_s2: c.signed("bias_mg", a.bias_mg, 1e5, "mg")?
                    * MILLI
                    * STANDARD_GRAVITY_M_S2,
                bias_drift_m_s2: drift * ug,
                bias_drift_tau_s: tau,
                scale_factor_error: c.range(
                    "scale_factor_error_ppm",
                    a.scale_factor_error_ppm.unwrap_or(0.0),
                    -1e6,
                    false,
                    1e6,
                    "ppm",
                )? * MICRO,
                misalignment_rad: c
                    .vector(
                        "misalignment_mrad",
                        a.misalignment_mrad.unwrap_or([0.0; 3]),
                        500.0,
                        "mrad",
                    )?
                    .map(|x| x * MILLI),
                quantization_m_s2: c.nonneg("quantization_ug", a.quantization_ug, 1e8, "µg")? * ug,
                range_m_s2: match a.range_g {
                    None => f64::INFINITY,
                    Some(r) => c.range("range_g", r, 0.0, false, 1e6, "g")? * STANDARD_GRAVITY_M_S2,
                },
            });
        }

        // Names and columns must be unique (they become CSV columns and report labels).
        let mut seen: Vec<(&str, String)> = Vec::new();
        for (i, g) in gyros.iter().enumerate() {
            seen.push((g.column.as_str(), format!("gyro[{}].column", i + 1)));
        }
        for (i, a) in accelerometers.iter().enumerate() {
            seen.push((
                a.column.as_str(),
                format!("accelerometer[{}].column", i + 1),
            ));
        }
        for i in 0..seen.len() {
            for j in 0..i {
                if seen[i].0 == seen[j].0 {
                    return Err(PlatformError::Invalid {
                        key: seen[i].1.clone(),
                        message: format!(
                            "column \"{}\" is also used by `{}`",
                            seen[i].0, seen[j].1
                        ),
                    });
                }
            }
        }
        for (list, what) in [
            (
                gyros.iter().map(|g| g.name.as_str()).collect::<Vec<_>>(),
                "gyro",
            ),
            (
                accelerometers.iter().map(|a| a.name.as_str()).collect(),
                "accelerometer",
            ),
        ] {
            for i in 0..list.len() {
                if list[..i].contains(&list[i]) {
                    return Err(PlatformError::Invalid {
                        key: format!("{what}[{}].name", i + 1),
                        message: format!("name \"{}\" is used twice", list[i]),
                    });
                }
            }
        }

        let ff = &f.filter;
        let c = Check { prefix: "filter" };
        let noise = match ff.noise_source.unwrap_or_default() {
            NoiseSourceKind::Specs | NoiseSourceKind::PaperLiteral
                if ff.r_deg2_s2.is_some() || ff.q_deg2_s4.is_some() =>
            {
                return Err(PlatformError::Invalid {
                    key: c.key(if ff.r_deg2_s2.is_some() {
                        "r_deg2_s2"
                    } else {
                        "q_deg2_s4"
                    }),
                    message: "explicit R and Q need `noise_source = \"explicit\"`".into(),
                });
            }
            NoiseSourceKind::Specs => NoiseSource::Specs,
            NoiseSourceKind::PaperLiteral => NoiseSource::PaperLiteral,
            NoiseSourceKind::Explicit => {
                let r = ff.r_deg2_s2.ok_or_else(|| PlatformError::Missing {
                    key: c.key("r_deg2_s2"),
                    why: "`noise_source = \"explicit\"` takes R from here".into(),
                })?;
                let q = ff.q_deg2_s4.ok_or_else(|| PlatformError::Missing {
                    key: c.key("q_deg2_s4"),
                    why: "`noise_source = \"explicit\"` takes Q from here".into(),
                })?;
                NoiseSource::Explicit {
                    r_rad2_s2: c.range("r_deg2_s2", r, 0.0, false, 1e12, "(°/s)²")?
                        * RAD_PER_DEG
                        * RAD_PER_DEG,
                    q_rad2_s4: c.range("q_deg2_s4", q, 0.0, false, 1e16, "(°/s²)²")?
                        * RAD_PER_DEG
                        * RAD_PER_DEG,
                }
            }
        };
        let below_nyquist = format!("Hz (below Nyquist {nyquist} Hz)");
        let order = ff.butterworth_order.unwrap_or(2);
        if !(1..=8).contains(&order) {
            return Err(PlatformError::OutOfRange {
                key: c.key("butterworth_order"),
                value: order.to_string(),
                allowed: "1 ≤ order ≤ 8".into(),
            });
        }
        let cutoff = |name: &str, v: Option<f64>| -> Result<f64, PlatformError> {
            let v = v.unwrap_or(50.0_f64.min(0.25 * fs));
            let v = c.range(name, v, 0.0, false, nyquist, &below_nyquist)?;
            if v >= nyquist {
                return Err(PlatformError::OutOfRange {
                    key: c.key(name),
                    value: v.to_string(),
                    allowed: format!("0 < value < {nyquist} Hz (Nyquist)"),
                });
            }
            Ok(v)
        };
        let filter = FilterSettings {
            kind: ff.kind.unwrap_or_default(),
            noise,
            butterworth_order: order,
            butterworth_cutoff_hz: cutoff("butterworth_cutoff_hz", ff.butterworth_cutoff_hz)?,
            pt1_cutoff_hz: cutoff("pt1_cutoff_hz", ff.pt1_cutoff_hz)?,
            bias_random_walk_rad_s2_rt_s: c.nonneg(
                "bias_random_walk_deg_s2_rt_s",
                ff.bias_random_walk_deg_s2_rt_s,
                1e6,
                "(°/s²)/√s",
            )? * RAD_PER_DEG,
            innovation_gate_sigma: match ff.innovation_gate_sigma {
                None => None,
                Some(s) => Some(c.range("innovation_gate_sigma", s, 0.0, false, 1e3, "σ")?),
            },
        };
        if matches!(filter.kind, FilterKind::Kalman | FilterKind::BiasAware)
            && accelerometers.is_empty()
        {
            return Err(PlatformError::Missing {
                key: "accelerometer".into(),
                why: format!(
                    "filter.kind = \"{}\" needs accelerometers for the angular acceleration",
                    if filter.kind == FilterKind::Kalman {
                        "kalman"
                    } else {
                        "bias-aware"
                    }
                ),
            });
        }
        Ok(Platform {
            name: f.name.clone().unwrap_or_else(|| "platform".into()),
            description: f.description.clone().unwrap_or_default(),
            sample_rate_hz: fs,
            axes,
            gyros,
            accelerometers,
            filter,
            log: LogSettings {
                time_column: f.log.time_column.clone().unwrap_or_else(|| "t".into()),
                exclude_column: f.log.exclude_column.clone(),
            },
        })
    }

    /// The built-in default platform of docs/design.md §2 (the paper's reproduction scenario).
    pub fn paper_default() -> Platform {
        Platform::from_file(&PlatformFile::paper_default())
            .expect("the built-in default platform is valid")
    }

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

    /// Converts back to the file form (file units), e.g. to write a calibrated platform.
    pub fn to_file(&self) -> PlatformFile {
        let r = |v: f64| tidy(v);
        let resp = |x: &Response| match *x {
            Response::Ideal => (None, None, None),
            Response::FirstOrder { bandwidth_hz } => (Some(r(bandwidth_hz)), None, None),
            Response::SecondOrder {
                bandwidth_hz,
                damping,
            } => (
                Some(r(bandwidth_hz)),
                Some(ResponseKind::SecondOrder),
                Some(r(damping)),
            ),
        };
        let some = |v: f64| (v != 0.0).then(|| r(v));
        let ug = MICRO * STANDARD_GRAVITY_M_S2;
        PlatformFile {
            name: Some(self.name.clone()),
            description: (!self.description.is_empty()).then(|| self.description.clone()),
            sample_rate_hz: r(self.sample_rate_hz),
            axes: self.axes.iter().map(|a| AxisName::from(*a)).collect(),
            gyro: self
                .gyros
                .iter()
                .map(|g| {
                    let (bandwidth_hz, response, damping) = resp(&g.response);
                    GyroFile {
                        name: Some(g.name.clone()),
                        axis: g.axis.into(),
                        column: Some(g.column.clone()),
                        column_unit: Some(g.column_unit.symbol().into()),
                        noise_density_deg_s_rt_hz: Some(r(
                            g.noise_density_rad_s_rt_hz * DEG_PER_RAD
                        )),
                        noise_rms_deg_s: None,
                        noise_filtered: Some(g.noise_filtered),
                        bias_deg_s: some(g.bias_rad_s * DEG_PER_RAD),
                        bias_instability_deg_h: some(
                            g.bias_instability_rad_s * DEG_PER_RAD * S_PER_H,
                        ),
                        bias_instability_band_hz: Some(g.bias_instability_band_hz.map(r)),
                        rate_random_walk_deg_h_rt_h: some(
                            g.rate_random_walk_rad_s_rt_s * DEG_PER_RAD * S_PER_H * SQRT_S_PER_H,
                        ),
                        scale_factor_error_ppm: some(g.scale_factor_error / MICRO),
                        bandwidth_hz,
                        response,
                        damping,
                        quantization_deg_s: some(g.quantization_rad_s * DEG_PER_RAD),
                        range_deg_s: g
                            .range_rad_s
                            .is_finite()
                            .then(|| r(g.range_rad_s * DEG_PER_RAD)),
                        g_sensitivity_deg_s_per_g: g
                            .g_sensitivity_rad_s_per_m_s2
                            .iter()
                            .any(|v| *v != 0.0)
                            .then(|| {
                                g.g_sensitivity_rad_s_per_m_s2
                                    .map(|v| r(v * DEG_PER_RAD * STANDARD_GRAVITY_M_S2))
                            }),
                    }
                })
                .collect(),
            accelerometer: self
                .accelerometers
                .iter()
                .map(|a| {
                    let (bandwidth_hz, response, damping) = resp(&a.response);
                    AccelerometerFile {
                        name: Some(a.name.clone()),
                        column: Some(a.column.clone()),
                        column_unit: Some(a.column_unit.symbol().into()),
                        position_m: a.position_m.map(r),
                        axis: a.axis.map(r),
                        noise_rms_ug: None,
                        noise_density_ug_rt_hz: Some(r(a.noise_density_m_s2_rt_hz / ug)),
                        noise_filtered: Some(a.noise_filtered),
                        bandwidth_hz,
                        response,
                        damping,
                        bias_mg: some(a.bias_m_s2 / (MILLI * STANDARD_GRAVITY_M_S2)),
                        bias_drift_ug: some(a.bias_drift_m_s2 / ug),
                        bias_drift_tau_s: (a.bias_drift_m_s2 != 0.0).then(|| r(a.bias_drift_tau_s)),
                        scale_factor_error_ppm: some(a.scale_factor_error / MICRO),
                        misalignment_mrad: a
                            .misalignment_rad
                            .iter()
                            .any(|v| *v != 0.0)
                            .then(|| a.misalignment_rad.map(|v| r(v / MILLI))),
                        quantization_ug: some(a.quantization_m_s2 / ug),
                        range_g: a
                            .range_m_s2
                            .is_finite()
                            .then(|| r(a.range_m_s2 / STANDARD_GRAVITY_M_S2)),
                    }
                })
                .collect(),
            filter: FilterFile {
                kind: Some(self.filter.kind),
                noise_source: Some(match self.filter.noise {
                    NoiseSource::Specs => NoiseSourceKind::Specs,
                    NoiseSource::Explicit { .. } => NoiseSourceKind::Explicit,
                    NoiseSource::PaperLiteral => NoiseSourceKind::PaperLiteral,
                }),
                r_deg2_s2: match self.filter.noise {
                    NoiseSource::Explicit { r_rad2_s2, .. } => {
                        Some(r(r_rad2_s2 * DEG_PER_RAD * DEG_PER_RAD))
                    }
                    _ => None,
                },
                q_deg2_s4: match self.filter.noise {
                    NoiseSource::Explicit { q_rad2_s4, .. } => {
                        Some(r(q_rad2_s4 * DEG_PER_RAD * DEG_PER_RAD))
                    }
                    _ => None,
                },
                butterworth_order: Some(self.filter.butterworth_order),
                butterworth_cutoff_hz: Some(r(self.filter.butterworth_cutoff_hz)),
                pt1_cutoff_hz: Some(r(self.filter.pt1_cutoff_hz)),
                bias_random_walk_deg_s2_rt_s: Some(r(
                    self.filter.bias_random_walk_rad_s2_rt_s * DEG_PER_RAD
                )),
                innovation_gate_sigma: self.filter.innovation_gate_sigma.map(r),
            },
            log: LogFile {
                time_column: Some(self.log.time_column.clone()),
                exclude_column: self.log.exclude_column.clone(),
            },
        }
    }

    /// Renders this platform as a commented TOML platform file.
    pub fn to_commented_toml(&self) -> String {
        render_commented(&self.to_file())
    }
}

/// Rounds to 12 significant digits so unit conversions print as the value that was typed.
fn tidy(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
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

    /// The default platform of docs/design.md §2 as a file.
    ///
    /// * 800 Hz; axes x and y; one gyro per axis: 0.005 °/s/√Hz white noise added at the
    ///   output (flat to Nyquist, as the paper's raw spectrum), 3 °/h bias instability, a
    ///   first-order 50 Hz bandwidth on the rate.
    /// * Three CF-1-class accelerometers, 300 µg RMS over a first-order 100 Hz bandwidth, all
    ///   sensitive along +z, in the paper's triangle with `Lx = Ly = 0.10 m`: A1 at
    ///   `(0, 0.1, 0)`, A2 (the common corner) at the origin, A3 at `(−0.1, 0, 0)`. With the
    ///   array model `a_i = u_i · (f0 + α × r_i + ω × (ω × r_i))` and `u = +z`, the tangential
    ///   term gives `a_i − a_2 = α_x y_i − α_y x_i`, so `αx = (a1 − a2)/Lx` and
    ///   `αy = (a3 − a2)/Ly` (eqs. 13–14) hold with these signs; the centripetal term along z,
    ///   `ω_z (ω·r) − z |ω|²`, vanishes for `z = 0` and `ω_z = 0`.
    /// * Filter: Kalman with R and Q from the specs; baseline Butterworth 2nd order 50 Hz.
    pub fn paper_default() -> PlatformFile {
        let gyro = |axis: AxisName| GyroFile {
            name: None,
            axis,
            noise_density_deg_s_rt_hz: Some(0.005),
            noise_filtered: Some(false),
            bias_instability_deg_h: Some(3.0),
            bandwidth_hz: Some(50.0),
            response: Some(ResponseKind::FirstOrder),
            ..GyroFile::default()
        };
        let accel = |name: &str, column: &str, position_m: [f64; 3]| AccelerometerFile {
            name: Some(name.into()),
            column: Some(column.into()),
            position_m,
            axis: [0.0, 0.0, 1.0],
            noise_rms_ug: Some(300.0),
            noise_filtered: Some(true),
            bandwidth_hz: Some(100.0),
            response: Some(ResponseKind::FirstOrder),
            ..AccelerometerFile::default()
        };
        PlatformFile {
            name: Some("paper-default".into()),
            description: Some(
                "Default platform of docs/design.md §2 (Lin et al. 2011 reproduction)".into(),
            ),
            sample_rate_hz: 800.0,
            axes: vec![AxisName::X, AxisName::Y],
            gyro: vec![gyro(AxisName::X), gyro(AxisName::Y)],
            accelerometer: vec![
                accel("A1", "acc_1", [0.0, 0.1, 0.0]),
                accel("A2", "acc_2", [0.0, 0.0, 0.0]),
                accel("A3", "acc_3", [-0.1, 0.0, 0.0]),
            ],
            filter: FilterFile {
                kind: Some(FilterKind::Kalman),
                noise_source: Some(NoiseSourceKind::Specs),
                butterworth_order: Some(2),
                butterworth_cutoff_hz: Some(50.0),
                pt1_cutoff_hz: Some(50.0),
                bias_random_walk_deg_s2_rt_s: Some(0.01),
                ..FilterFile::default()
            },
            log: LogFile::default(),
        }
    }
}

/// The built-in default platform as a commented TOML file to start from.
pub fn default_platform_toml() -> String {
    render_commented(&PlatformFile::paper_default())
}

fn num(v: f64) -> String {
    let s = format!("{v:?}");
    // TOML floats need a fraction or exponent; Debug gives "800.0", "1e-5", "0.005".
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn vec3(v: [f64; 3]) -> String {
    format!("[{}, {}, {}]", num(v[0]), num(v[1]), num(v[2]))
}

fn quoted(s: &str) -> String {
    // TOML basic strings share JSON's escapes for the characters that matter here.
    let mut out = String::from("\"");
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn kebab<T: Serialize>(v: &T) -> String {
    // The serde name of a unit enum variant, as TOML would write it.
    toml::Value::try_from(v)
        .ok()
        .and_then(|v| v.as_str().map(quoted))
        .unwrap_or_default()
}

/// Renders a platform file with a comment on every key (units and allowed values).
pub fn render_commented(f: &PlatformFile) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# gyroaid platform file (TOML). Units are in the key names; see docs/platform-file.md.\n\
         # Unknown keys are errors. Densities are one-sided. Degrees, g and µg appear only here:\n\
         # the program converts to SI once. Commented-out keys show what else can be set.\n"
    );
    let mut out = s;
    let kv = |out: &mut String, key: &str, value: String, comment: &str| {
        let entry = format!("{key} = {value}");
        if comment.is_empty() {
            let _ = writeln!(out, "{entry}");
        } else {
            let _ = writeln!(out, "{entry:<44} # {comment}");
        }
    };
    let opt = |out: &mut String, key: &str, value: Option<String>, comment: &str| match value {
        Some(v) => kv(out, key, v, comment),
        None => {
            let _ = writeln!(out, "{:<44} # {comment}", format!("# {key} ="));
        }
    };
    if let Some(n) = &f.name {
        opt(&mut out, "name", Some(quoted(n)), "short name for reports");
    }
    if let Some(d) = &f.description {
        opt(&mut out, "description", Some(quoted(d)), "free text");
    }
    opt(
        &mut out,
        "sample_rate_hz",
        Some(num(f.sample_rate_hz)),
        "Hz, 0 < fs ≤ 1e6; rate of every gyro and accelerometer channel",
    );
    let axes: Vec<String> = f.axes.iter().map(kebab).collect();
    opt(
        &mut out,
        "axes",
        Some(format!("[{}]", axes.join(", "))),
        "sensed and filtered rotation axes, from \"x\", \"y\", \"z\"",
    );
    for g in &f.gyro {
        let _ = writeln!(
            out,
            "\n# A rate gyro; one [[gyro]] per axis (or several).\n[[gyro]]"
        );
        opt(
            &mut out,
            "name",
            g.name.as_ref().map(|v| quoted(v)),
            "default: the axis",
        );
        opt(
            &mut out,
            "axis",
            Some(kebab(&g.axis)),
            "\"x\", \"y\" or \"z\", one of `axes`",
        );
        opt(
            &mut out,
            "column",
            g.column.as_ref().map(|v| quoted(v)),
            "log column; default gyro_<axis>",
        );
        opt(
            &mut out,
            "column_unit",
            g.column_unit.as_ref().map(|v| quoted(v)),
            "\"deg/s\" (default) or \"rad/s\", when the header has no [unit]",
        );
        opt(
            &mut out,
            "noise_density_deg_s_rt_hz",
            g.noise_density_deg_s_rt_hz.map(num),
            "°/s/√Hz ≥ 0, white rate noise (or noise_rms_deg_s)",
        );
        opt(
            &mut out,
            "noise_rms_deg_s",
            g.noise_rms_deg_s.map(num),
            "°/s ≥ 0, RMS of one sample (instead of the density)",
        );
        opt(
            &mut out,
            "noise_filtered",
            g.noise_filtered.map(|b| b.to_string()),
            "false: white to Nyquist (default); true: through the bandwidth",
        );
        opt(
            &mut out,
            "bias_deg_s",
            g.bias_deg_s.map(num),
            "°/s, constant bias",
        );
        opt(
            &mut out,
            "bias_instability_deg_h",
            g.bias_instability_deg_h.map(num),
            "°/h ≥ 0, IEEE 952 B (Allan floor 0.664 B)",
        );
        opt(
            &mut out,
            "bias_instability_band_hz",
            g.bias_instability_band_hz
                .map(|b| format!("[{}, {}]", num(b[0]), num(b[1]))),
            "[low, high] Hz of the 1/f band, default [1e-4, 10]",
        );
        opt(
            &mut out,
            "rate_random_walk_deg_h_rt_h",
            g.rate_random_walk_deg_h_rt_h.map(num),
            "°/h/√h ≥ 0, IEEE 952 K",
        );
        opt(
            &mut out,
            "scale_factor_error_ppm",
            g.scale_factor_error_ppm.map(num),
            "ppm, −1e6 < e ≤ 1e6",
        );
        opt(
            &mut out,
            "bandwidth_hz",
            g.bandwidth_hz.map(num),
            "Hz, −3 dB point; absent = ideal sampler",
        );
        opt(
            &mut out,
            "response",
            g.response.as_ref().map(kebab),
            "\"first-order\" (default) or \"second-order\"",
        );
        opt(
            &mut out,
            "damping",
            g.damping.map(num),
            "0 < ζ ≤ 10, second order only (default 0.7071)",
        );
        opt(
            &mut out,
            "quantization_deg_s",
            g.quantization_deg_s.map(num),
            "°/s, LSB; absent = none",
        );
        opt(
            &mut out,
            "range_deg_s",
            g.range_deg_s.map(num),
            "°/s, ± full scale; absent = none",
        );
        opt(
            &mut out,
            "g_sensitivity_deg_s_per_g",
            g.g_sensitivity_deg_s_per_g.map(vec3),
            "(°/s)/g per axis of the specific force",
        );
    }
    for a in &f.accelerometer {
        let _ = writeln!(
            out,
            "\n# A single-axis linear accelerometer.\n[[accelerometer]]"
        );
        opt(
            &mut out,
            "name",
            a.name.as_ref().map(|v| quoted(v)),
            "default A<n>",
        );
        opt(
            &mut out,
            "column",
            a.column.as_ref().map(|v| quoted(v)),
            "log column; default acc_<n>",
        );
        opt(
            &mut out,
            "column_unit",
            a.column_unit.as_ref().map(|v| quoted(v)),
            "\"m/s^2\" (default), \"g\" or \"mg\"",
        );
        opt(
            &mut out,
            "position_m",
            Some(vec3(a.position_m)),
            "m, platform frame, |component| ≤ 100",
        );
        opt(
            &mut out,
            "axis",
            Some(vec3(a.axis)),
            "sensitive axis, normalized, not zero",
        );
        opt(
            &mut out,
            "noise_rms_ug",
            a.noise_rms_ug.map(num),
            "µg ≥ 0, RMS of one sample (or noise_density_ug_rt_hz)",
        );
        opt(
            &mut out,
            "noise_density_ug_rt_hz",
            a.noise_density_ug_rt_hz.map(num),
            "µg/√Hz ≥ 0 (instead of the RMS)",
        );
        opt(
            &mut out,
            "noise_filtered",
            a.noise_filtered.map(|b| b.to_string()),
            "true: through the bandwidth (default); false: white to Nyquist",
        );
        opt(
            &mut out,
            "bandwidth_hz",
            a.bandwidth_hz.map(num),
            "Hz, −3 dB point; absent = ideal sampler",
        );
        opt(
            &mut out,
            "response",
            a.response.as_ref().map(kebab),
            "\"first-order\" (default) or \"second-order\"",
        );
        opt(
            &mut out,
            "damping",
            a.damping.map(num),
            "0 < ζ ≤ 10, second order only",
        );
        opt(&mut out, "bias_mg", a.bias_mg.map(num), "mg, constant bias");
        opt(
            &mut out,
            "bias_drift_ug",
            a.bias_drift_ug.map(num),
            "µg ≥ 0, Gauss–Markov drift RMS",
        );
        opt(
            &mut out,
            "bias_drift_tau_s",
            a.bias_drift_tau_s.map(num),
            "s > 0, drift correlation time",
        );
        opt(
            &mut out,
            "scale_factor_error_ppm",
            a.scale_factor_error_ppm.map(num),
            "ppm",
        );
        opt(
            &mut out,
            "misalignment_mrad",
            a.misalignment_mrad.map(vec3),
            "mrad, small rotation of the axis",
        );
        opt(
            &mut out,
            "quantization_ug",
            a.quantization_ug.map(num),
            "µg, LSB; absent = none",
        );
        opt(
            &mut out,
            "range_g",
            a.range_g.map(num),
            "g, ± full scale; absent = none",
        );
    }
    let ff = &f.filter;
    let _ = writeln!(
        out,
        "\n# What `gyroaid filter` runs, and the baseline filters it is compared with.\n[filter]"
    );
    opt(
        &mut out,
        "kind",
        ff.kind.as_ref().map(kebab),
        "\"kalman\", \"bias-aware\", \"butterworth\", \"pt1\" or \"none\"",
    );
    opt(
        &mut out,
        "noise_source",
        ff.noise_source.as_ref().map(kebab),
        "R, Q from \"specs\", \"explicit\" or \"paper-literal\" (R=35, Q=0.3, Γ=1)",
    );
    opt(
        &mut out,
        "r_deg2_s2",
        ff.r_deg2_s2.map(num),
        "(°/s)², variance of one gyro sample (explicit)",
    );
    opt(
        &mut out,
        "q_deg2_s4",
        ff.q_deg2_s4.map(num),
        "(°/s²)², variance of one α sample (explicit)",
    );
    opt(
        &mut out,
        "butterworth_order",
        ff.butterworth_order.map(|o| o.to_string()),
        "1 … 8",
    );
    opt(
        &mut out,
        "butterworth_cutoff_hz",
        ff.butterworth_cutoff_hz.map(num),
        "Hz, below Nyquist",
    );
    opt(
        &mut out,
        "pt1_cutoff_hz",
        ff.pt1_cutoff_hz.map(num),
        "Hz, below Nyquist",
    );
    opt(
        &mut out,
        "bias_random_walk_deg_s2_rt_s",
        ff.bias_random_walk_deg_s2_rt_s.map(num),
        "(°/s²)/√s ≥ 0, bias state of \"bias-aware\"",
    );
    opt(
        &mut out,
        "innovation_gate_sigma",
        ff.innovation_gate_sigma.map(num),
        "σ > 0; absent = no gate",
    );
    let _ = writeln!(out, "\n# How a real log names its columns.\n[log]");
    opt(
        &mut out,
        "time_column",
        f.log.time_column.as_ref().map(|v| quoted(v)),
        "seconds; default \"t\"",
    );
    opt(
        &mut out,
        "exclude_column",
        f.log.exclude_column.as_ref().map(|v| quoted(v)),
        "rows with a nonzero value are excluded",
    );
    out
}
