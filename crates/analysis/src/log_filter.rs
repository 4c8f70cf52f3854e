//! Filtering a log: the rate filters of [`rate_filter`] run over every platform axis of a
//! recorded log, with the counts, gains and noise levels a user checks the result by.
//!
//! 1. The angular acceleration of every sample ([`Acceleration`]): read from the log, or
//!    solved from the accelerometer array by least squares with the gyros' rates for the
//!    centripetal term ([`rate_filter::angular_acceleration`]).
//! 2. `R` and `Q` of the Kalman filters ([`NoiseOrigin`]): given by the caller, the paper's
//!    printed numbers, measured on a static log ([`crate::tune`]), or the platform file's
//!    `[filter] noise_source`.
//! 3. The filter on each axis; per axis the steady gain and crossover `−ln(1 − K)/(2πT)` of a
//!    Kalman filter, the counts of missing and gated samples, and the noise levels of input and
//!    output in the paper's sense (`RMS/√(fs/2)` after the first second, meaningful for a
//!    static log, which [`AxisFiltered::static_ish`] judges against the gyro's specified noise).
//! 4. On request, the data of the report's figures ([`FilterFigures`]): the busiest two
//!    seconds of input and output ([`views::busiest_window`]), their spectra, spectrograms and
//!    (with a throttle column) frequency-vs-throttle maps, the delay of the output measured by
//!    cross-correlation beside the filter's analytic group delay, and the response of the
//!    filter used.
//!
//! The result model ([`FilteredLog`]) carries its units in its field names, in degrees as a
//! user reads them; the filtered records stay in SI.

use gyroaid_core::Axis;
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG};
use serde::Serialize;

use num_complex::Complex64;

use crate::delay;
use crate::filter_spec::{DEFAULT_SMOOTHER_LAG_MS, FilterSpec, FilterSpecError, GyroChain, Stage};
use crate::levels;
use crate::optimal::filter::ModelFilter;
use crate::optimal::metrics::Estimator;
use crate::optimal::smoother::FixedLagSmoother;
use crate::optimal::{Objective, OptimalError};
use crate::platform::{FilterKind, NoiseSource, Platform};
use crate::progress::NoProgress;
use crate::psd::{self, WelchConfig};
use crate::rate_filter::{self, AxisFilter, AxisNoise, RateFilterError, RateFilterSpec};
use crate::tune::{GyroRecord, QSource};
pub mod stream;

use crate::views::{
    self, BusyWindow, Spectrogram, SpectrogramConfig, ThrottleMap, ThrottleMapConfig,
};

/// Where the Kalman filters' `R` and `Q` come from.
#[derive(Clone, Debug, PartialEq)]
pub enum NoiseOrigin {
    /// Given by the caller for every axis (physical reading).
    Given {
        /// `R`, (rad/s)².
        r_rad2_s2: f64,
        /// `Q`, (rad/s²)².
        q_rad2_s4: f64,
    },
    /// The paper's printed `R = 35`, `Q = 0.3` taken per step with `Γ = 1`.
    PaperLiteral,
    /// Measured per axis on a static log ([`crate::tune::tune`]).
    Measured {
        /// The static log as named.
        log: String,
        /// Where its `Q` came from.
        q_source: QSource,
        /// The values per axis.
        noise: Vec<AxisNoise>,
    },
    /// The platform file's `[filter] noise_source`.
    Platform(NoiseSource),
}

impl NoiseOrigin {
    /// [`NoiseOrigin::Given`] from `R` in (°/s)² and `Q` in (°/s²)².
    pub fn given(r_deg2_s2: f64, q_deg2_s4: f64) -> Self {
        NoiseOrigin::Given {
            r_rad2_s2: r_deg2_s2 * RAD_PER_DEG * RAD_PER_DEG,
            q_rad2_s4: q_deg2_s4 * RAD_PER_DEG * RAD_PER_DEG,
        }
    }

    /// Whether the filters read `R` and `Q` per step as the paper prints them.
    pub fn is_paper_literal(&self) -> bool {
        matches!(
            self,
            NoiseOrigin::PaperLiteral | NoiseOrigin::Platform(NoiseSource::PaperLiteral)
        )
    }

    /// `R` and `Q` per axis in the physical reading (none for the paper-literal one).
    fn axis_noise(&self, platform: &Platform) -> Result<Vec<AxisNoise>, LogFilterError> {
        let every_axis = |r_rad2_s2: f64, q_rad2_s4: f64| {
            platform
                .axes
                .iter()
                .map(|&axis| AxisNoise {
                    axis,
                    r_rad2_s2,
                    q_rad2_s4,
                })
                .collect()
        };
        Ok(match self {
            NoiseOrigin::Given {
                r_rad2_s2,
                q_rad2_s4,
            } => every_axis(*r_rad2_s2, *q_rad2_s4),
            NoiseOrigin::Measured { noise, .. } => noise.clone(),
            NoiseOrigin::PaperLiteral | NoiseOrigin::Platform(NoiseSource::PaperLiteral) => {
                Vec::new()
            }
            NoiseOrigin::Platform(NoiseSource::Explicit {
                r_rad2_s2,
                q_rad2_s4,
            }) => every_axis(*r_rad2_s2, *q_rad2_s4),
            NoiseOrigin::Platform(NoiseSource::Specs) => rate_filter::spec_noise(platform)
                .map_err(|source| LogFilterError::SpecNoise {
                    platform: platform.name.clone(),
                    source,
                })?,
        })
    }
}

/// One angular-acceleration record read from a log.
#[derive(Clone, Copy, Debug)]
pub struct AlphaRecord<'a> {
    /// The platform axis.
    pub axis: Axis,
    /// The column as named.
    pub column: &'a str,
    /// The angular acceleration, rad/s².
    pub alpha_rad_s2: &'a [f64],
}

/// One motor's rotation frequency, read from a log, sample-aligned with the gyros (the RPM
/// notches follow it).
#[derive(Clone, Copy, Debug)]
pub struct MotorRecord<'a> {
    /// The column as named, with how its numbers were turned into Hz (for the summary:
    /// `"eRPM[0] (eRPM/100, 14 poles)"`).
    pub column: &'a str,
    /// The motor's mechanical rotation frequency, Hz (NaN where unknown).
    pub frequency_hz: &'a [f64],
}

/// The angular acceleration the Kalman filters fuse.
#[derive(Clone, Debug)]
pub enum Acceleration<'a> {
    /// None (the low-passes and the raw gyro need none).
    None,
    /// Read from the log, one record per platform axis.
    Records(Vec<AlphaRecord<'a>>),
    /// Solved from the accelerometer records (m/s², platform order, with their column names).
    Array {
        /// The accelerometer columns as named.
        columns: Vec<&'a str>,
        /// Their readings, m/s².
        accel_m_s2: Vec<&'a [f64]>,
    },
}

/// Where the angular acceleration came from (the Kalman filters).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum AccelerationOrigin {
    /// Columns of the log: (axis, column).
    Records(Vec<(Axis, String)>),
    /// The accelerometer array, least squares (the accelerometer columns).
    Array(Vec<String>),
}

/// What went wrong filtering a log.
#[derive(Debug, thiserror::Error)]
pub enum LogFilterError {
    /// The accelerometer array cannot be solved.
    #[error("platform `{platform}`: {source}")]
    Array {
        /// The platform's name.
        platform: String,
        /// What the solver said.
        source: RateFilterError,
    },
    /// `R` and `Q` cannot be had from the specifications.
    #[error("R and Q from the specifications of platform `{platform}`: {source}")]
    SpecNoise {
        /// The platform's name.
        platform: String,
        /// Why not.
        source: RateFilterError,
    },
    /// The filter of an axis does not build.
    #[error("axis {axis}: {source}")]
    Build {
        /// The axis.
        axis: Axis,
        /// What the filter said.
        source: RateFilterError,
    },
    /// A gyro-only chain does not build (a stage at or above Nyquist, a Kalman stage in a
    /// chain).
    #[error(transparent)]
    Spec(FilterSpecError),
    /// The model filter of an axis cannot be designed or run.
    #[error("axis {axis}: the {what}: {source}")]
    Model {
        /// The axis.
        axis: Axis,
        /// `model filter` or `smoother`.
        what: &'static str,
        /// What the design said.
        source: OptimalError,
    },
}

/// What to filter and how.
#[derive(Clone, Debug)]
pub struct LogFilterInput<'a> {
    /// The platform, at the log's sample rate (its specs give `R`, `Q` and the static test).
    pub platform: &'a Platform,
    /// The filter: one stage of a kind (a low-pass stage's order and cutoff replace the
    /// platform's `[filter]` settings, which give the rest), or a chain of gyro-only stages.
    /// [`platform_spec`] spells the platform's own filter.
    pub filter: FilterSpec,
    /// The motion prior of the model filters' `rate` objective and the start of their searches:
    /// the jerk density, rad/s³/√Hz (`None`: the default of [`crate::optimal::model`]).
    pub jerk_density_rad_s3_rt_hz: Option<f64>,
    /// Whether a low-pass stage's order and cutoff are the platform's `[filter]` table's (the
    /// summary says where they came from).
    pub low_pass_from_platform: bool,
    /// The gyro of every platform axis.
    pub gyros: &'a [GyroRecord<'a>],
    /// The angular acceleration (the Kalman filters).
    pub acceleration: Acceleration<'a>,
    /// Where `R` and `Q` come from (the Kalman filters).
    pub noise: NoiseOrigin,
    /// Whether to make the data of the report's figures.
    pub figures: bool,
    /// A throttle column for the frequency-vs-throttle maps of the figures, sample-aligned
    /// with the gyros: (its name, its values in its own unit).
    pub throttle: Option<(&'a str, &'a [f64])>,
    /// The motor frequencies the RPM notches follow, one record per motor (empty when the
    /// filter has no `rpm` stage).
    pub motors: &'a [MotorRecord<'a>],
}

/// Results of one axis.
#[derive(Debug, Clone, Serialize)]
pub struct AxisFiltered {
    /// The axis.
    pub axis: Axis,
    /// The gyro column read.
    pub gyro_column: String,
    /// The output column written, with its unit (see [`output_name`]).
    pub output_column: String,
    /// The filter on this axis, in words.
    pub filter: String,
    /// Its settings, each with its unit, as run (the cutoff actually used, the objective, …).
    pub settings: FilterSettingsUsed,
    /// `R`, (°/s)² (physical reading only).
    pub r_deg2_s2: Option<f64>,
    /// `Q`, (°/s²)² (physical reading only).
    pub q_deg2_s4: Option<f64>,
    /// Steady-state gain of a Kalman filter.
    pub steady_gain: Option<f64>,
    /// Its crossover `−ln(1 − K)/(2πT)`, Hz.
    pub crossover_hz: Option<f64>,
    /// Gyro samples that were missing (NaN, or filled gaps).
    pub missing_gyro: u32,
    /// Angular-acceleration samples that were missing.
    pub missing_accel: u32,
    /// Gyro samples rejected by the innovation gate (faults).
    pub rejected: u32,
    /// The bias-aware filter's final estimate of the angular-acceleration bias, °/s².
    pub final_bias_deg_s2: Option<f64>,
    /// Whether this axis's input looks static: its detrended RMS within 3 × the gyro's
    /// specified per-sample σ (the noise levels are then the sensor's noise).
    pub static_ish: bool,
    /// The input's noise level `RMS/√(fs/2)` after the first second, °/s/√Hz.
    pub input_level_deg_s_rt_hz: Option<f64>,
    /// The output's noise level, °/s/√Hz.
    pub output_level_deg_s_rt_hz: Option<f64>,
    /// Output level over input level.
    pub level_ratio: Option<f64>,
    /// Where the dynamic notches ended, Hz (per `dyn-notch` stage its centres in ascending
    /// order of the peaks they follow, the stages one after the other).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dyn_notch_end_hz: Option<Vec<f64>>,
    /// The width of the dynamic notch's analysis bins, Hz (the tracking resolution).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dyn_notch_resolution_hz: Option<f64>,
    /// The input's RMS about its mean, °/s.
    pub input_rms_deg_s: Option<f64>,
    /// The output's RMS about its mean, °/s.
    pub output_rms_deg_s: Option<f64>,
}

/// The figures' data, made with the result (the report draws, it does not compute).
#[derive(Debug, Clone, Default)]
pub struct FilterFigures {
    /// Time of the excerpt, s.
    pub excerpt_time_s: Vec<f64>,
    /// Per axis: (axis, input °/s, output °/s) over the excerpt.
    pub excerpt: Vec<(Axis, Vec<f64>, Vec<f64>)>,
    /// Per axis: the spectra of input and output.
    pub spectra: Vec<AxisSpectrum>,
    /// Frequencies of the Bode plot, Hz.
    pub bode_freq_hz: Vec<f64>,
    /// Gain of the gyro path of the first axis's filter, dB.
    pub bode_gain_db: Vec<f64>,
    /// Its phase, °.
    pub bode_phase_deg: Vec<f64>,
    /// Filter label of the Bode curve.
    pub bode_label: String,
    /// The window of the excerpt: the busiest [`EXCERPT_S`] of the record
    /// ([`views::busiest_window`] over the mean-removed gyros); `None` when every window holds
    /// a missing sample (the excerpt is then the two seconds after the start-up second).
    pub window: Option<BusyWindow>,
    /// Per axis: the spectrograms of input and output over the whole record, (°/s)²/Hz.
    pub spectrograms: Vec<AxisSpectrograms>,
    /// Per axis: the frequency-vs-throttle maps of input and output, (°/s)²/Hz, when a
    /// throttle column was given and varies.
    pub throttle_maps: Vec<AxisThrottleMaps>,
    /// The throttle column's name, and its range over the record in its own unit.
    pub throttle: Option<(String, f64, f64)>,
    /// Per axis: the delay of the output behind the input, measured and analytic.
    pub delays: Vec<AxisDelay>,
}

/// Length of the excerpt the report shows, s.
pub const EXCERPT_S: f64 = 2.0;

/// The spectrograms of one axis ([`views::spectrogram`], scipy's defaults), (°/s)²/Hz.
#[derive(Debug, Clone)]
pub struct AxisSpectrograms {
    /// The axis.
    pub axis: Axis,
    /// The input gyro's.
    pub input: Spectrogram,
    /// The output's.
    pub output: Spectrogram,
}

/// The frequency-vs-throttle maps of one axis ([`views::throttle_map`]), (°/s)²/Hz.
#[derive(Debug, Clone)]
pub struct AxisThrottleMaps {
    /// The axis.
    pub axis: Axis,
    /// The input gyro's.
    pub input: ThrottleMap,
    /// The output's.
    pub output: ThrottleMap,
}

/// The delay of one axis's output behind its input.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct AxisDelay {
    /// The axis.
    pub axis: Axis,
    /// The lag of the cross-correlation peak over the excerpt's window
    /// ([`delay::window_cross_correlation_delay`], ± [`MAX_LAG_S`]), ms; `None` without a
    /// complete window or with missing samples within the lags around it.
    pub measured_ms: Option<f64>,
    /// The gyro path's group delay `−dφ/dω` at [`low_frequency_hz`], ms (the filter's own
    /// closed form).
    pub gyro_path_ms: f64,
    /// For the Kalman filters, the group delay of the whole rate response with ideal sensors,
    /// `H_g + jω·H_α`, at the same frequency, ms (numerical derivative of the phase).
    pub with_acceleration_ms: Option<f64>,
    /// The frequency the analytic delays are taken at, Hz.
    pub at_hz: f64,
}

/// The largest lag the measured delay searches, s.
pub const MAX_LAG_S: f64 = 0.2;

/// The "low frequency" of the analytic delay: `fs / 10⁴`, where every filter here is within
/// 10⁻⁶ of its DC group delay.
pub fn low_frequency_hz(sample_rate_hz: f64) -> f64 {
    sample_rate_hz * 1e-4
}

/// Amplitude spectral densities of one axis's input and output.
#[derive(Debug, Clone)]
pub struct AxisSpectrum {
    /// The axis.
    pub axis: Axis,
    /// Frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// The input gyro's ASD, °/s/√Hz.
    pub input_asd_deg_s_rt_hz: Vec<f64>,
    /// The output's ASD, °/s/√Hz.
    pub output_asd_deg_s_rt_hz: Vec<f64>,
}

/// Records per axis: (axis, values).
pub type AxisRecords = Vec<(Axis, Vec<f64>)>;

/// The settings a filter ran with on one axis (fields that do not apply are absent).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FilterSettingsUsed {
    /// The filter as `--filter` spells it, with every value (`butterworth:2:25`,
    /// `optimal:rate`, `smoother:40`).
    pub spec: String,
    /// Order of a Butterworth low-pass.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub order: Option<usize>,
    /// Cutoff of a low-pass, Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cutoff_hz: Option<f64>,
    /// Where a low-pass's order and cutoff came from (`--filter`, the platform file, the
    /// default).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cutoff_source: Option<String>,
    /// The model filter's objective (`rate`, `noise`, `los`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub objective: Option<String>,
    /// States of the model filter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub states: Option<usize>,
    /// Its measurements: 2 (gyro and angular acceleration) or 1 (the gyro alone).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub measurements: Option<usize>,
    /// Jerk density of its motion prior, °/s³/√Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub jerk_density_deg_s3_rt_hz: Option<f64>,
    /// Factor on the accelerometer noise its design assumed (the `los` objective raises it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_noise_scale: Option<f64>,
    /// The rate row of its steady gain: per measurement, gyro first.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_gains: Option<Vec<f64>>,
    /// Multiply-adds per sample of its step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multiply_adds_per_sample: Option<usize>,
    /// The rate error its own model expects, °/s (posterior standard deviation).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_rate_std_deg_s: Option<f64>,
    /// The smoother's lag, ms (and samples).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lag_ms: Option<f64>,
    /// The smoother's lag, samples.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lag_samples: Option<usize>,
    /// The motor-frequency columns the RPM notches followed, with their conversion to Hz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_columns: Option<Vec<String>>,
}

/// A filtered log.
#[derive(Debug, Clone)]
pub struct FilteredLog {
    /// The filter as run (canonical spelling, every value filled in).
    pub spec: String,
    /// The stem of the output columns (`kalman`, `optimal`, `pt1_notch`): `rate_<stem>_<axis>`.
    pub stem: String,
    /// The family of a one-stage filter (`None` for a chain of gyro-only stages).
    pub kind: Option<FilterKind>,
    /// Where `R` and `Q` came from (the Kalman filters).
    pub noise: Option<NoiseOrigin>,
    /// Where the angular acceleration came from (the Kalman filters).
    pub acceleration: Option<AccelerationOrigin>,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Whether the input of every axis looks static ([`AxisFiltered::static_ish`]).
    pub static_ish: bool,
    /// Per axis, in the order of the gyros given.
    pub axes: Vec<AxisFiltered>,
    /// Remarks (an input that is not static).
    pub notes: Vec<String>,
    /// The angular acceleration solved from the array, rad/s², per axis (empty otherwise).
    pub alpha_from_array_rad_s2: AxisRecords,
    /// The filtered rate of every axis, rad/s.
    pub outputs_rad_s: Vec<Vec<f64>>,
    /// The report's figures, when asked for.
    pub figures: Option<FilterFigures>,
}

/// The filter kind's name in columns and results (`kalman`, `bias-aware`, `butterworth`,
/// `pt1`, `none`).
pub fn kind_name(kind: FilterKind) -> &'static str {
    kind.name()
}

/// Whether the filter fuses angular acceleration.
pub fn needs_acceleration(kind: FilterKind) -> bool {
    matches!(kind, FilterKind::Kalman | FilterKind::BiasAware)
}

/// The name of the output record of `kind` on `axis`: `rate_kalman_x`, `rate_bias_aware_x`,
/// `rate_optimal_x`, `rate_smoother_x`, `rate_butterworth_x`, `rate_pt1_x`, `rate_raw_x`.
pub fn output_name(kind: FilterKind, axis: Axis) -> String {
    format!("rate_{}_{axis}", kind_stem(kind))
}

fn kind_stem(kind: FilterKind) -> &'static str {
    match kind {
        FilterKind::None => "raw",
        FilterKind::BiasAware => "bias_aware",
        k => kind_name(k),
    }
}

/// The stem of the output columns of `spec`: the kind's for one stage, the stages' names joined
/// by `_` for a chain (`pt1_notch`).
pub fn spec_stem(spec: &FilterSpec) -> String {
    let names: Vec<&str> = spec
        .stages()
        .iter()
        .map(|s| match s {
            Stage::Butterworth { .. } => "butterworth",
            Stage::Pt1 { .. } => "pt1",
            Stage::Pt2 { .. } => "pt2",
            Stage::Pt3 { .. } => "pt3",
            Stage::Notch { .. } => "notch",
            Stage::DynNotch { .. } => "dyn_notch",
            Stage::Rpm { .. } => "rpm",
            Stage::Kalman => "kalman",
            Stage::BiasAware => "bias_aware",
            Stage::Optimal { .. } => "optimal",
            Stage::Smoother { .. } => "smoother",
            Stage::Raw => "raw",
        })
        .collect();
    names.join("_")
}

/// The platform's `[filter]` filter as a spec: the kind, with the table's order and cutoff for
/// a low-pass.
pub fn platform_spec(platform: &Platform) -> FilterSpec {
    let f = &platform.filter;
    let stage = match f.kind {
        FilterKind::Kalman => Stage::Kalman,
        FilterKind::BiasAware => Stage::BiasAware,
        FilterKind::Optimal => Stage::Optimal { objective: None },
        FilterKind::Smoother => Stage::Smoother { lag_ms: None },
        FilterKind::Butterworth => Stage::Butterworth {
            order: f.butterworth_order as usize,
            cutoff_hz: f.butterworth_cutoff_hz,
        },
        FilterKind::Pt1 => Stage::Pt1 {
            cutoff_hz: f.pt1_cutoff_hz,
        },
        FilterKind::None => Stage::Raw,
    };
    FilterSpec::single(stage)
}

/// The finite samples after the start-up (the first second, at most a quarter of the record).
fn settled(x: &[f64], fs: f64) -> Vec<f64> {
    let skip = (fs as usize).min(x.len() / 4);
    x[skip..]
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect()
}

/// How the filter of a [`LogFilterInput`] runs.
enum Plan {
    /// One of [`rate_filter`]'s filters, from the platform's settings (`kind` replaced, a
    /// low-pass's order and cutoff from the spec).
    Settings(FilterKind, Option<Stage>),
    /// A chain of gyro-only stages.
    Chain(GyroChain),
    /// The model filter for an objective.
    Model(Objective),
    /// The smoother of the model filter, lag in ms.
    Smoother(f64),
}

/// A built filter of one axis: what the figures and the settings need of it.
enum Built {
    Axis(AxisFilter),
    Chain(GyroChain),
    Model(Box<ModelFilter>),
    Smoother(Box<ModelFilter>, Box<FixedLagSmoother>),
}

impl Built {
    /// The responses at `freq_hz` from the gyro (unitless) and, where the filter has that
    /// input, from the angular acceleration (s); a smoother's lag removed.
    fn paths(&self, freq_hz: f64) -> (Complex64, Option<Complex64>) {
        match self {
            Built::Axis(f) => (
                f.gyro_response(freq_hz).h,
                f.accel_response(freq_hz).map(|r| r.h),
            ),
            Built::Chain(c) => (c.response(freq_hz).h, None),
            Built::Model(m) => {
                let (g, a) = m.lti().paths(freq_hz);
                (g, (a != Complex64::new(0.0, 0.0)).then_some(a))
            }
            Built::Smoother(m, s) => {
                let (g, a) = s.paths(freq_hz);
                let unlag = Complex64::from_polar(
                    1.0,
                    core::f64::consts::TAU * freq_hz * s.lag_samples() as f64
                        / m.sensors.sample_rate_hz,
                );
                (
                    g * unlag,
                    (a != Complex64::new(0.0, 0.0)).then_some(a * unlag),
                )
            }
        }
    }

    /// The gyro path's response at `freq_hz` (a smoother's lag removed): `(gain, phase rad)`.
    fn gyro_response(&self, freq_hz: f64) -> (f64, f64) {
        let h = self.paths(freq_hz).0;
        (h.norm(), h.arg())
    }
}

fn plan(input: &LogFilterInput<'_>) -> Result<Plan, LogFilterError> {
    let fs = input.platform.sample_rate_hz;
    let stages = input.filter.stages();
    if let [stage] = stages {
        return Ok(match *stage {
            Stage::Kalman => Plan::Settings(FilterKind::Kalman, None),
            Stage::BiasAware => Plan::Settings(FilterKind::BiasAware, None),
            Stage::Raw => Plan::Settings(FilterKind::None, None),
            Stage::Butterworth { .. } => Plan::Settings(FilterKind::Butterworth, Some(*stage)),
            Stage::Pt1 { .. } => Plan::Settings(FilterKind::Pt1, Some(*stage)),
            Stage::Optimal { objective } => Plan::Model(objective.unwrap_or_default()),
            Stage::Smoother { lag_ms } => Plan::Smoother(lag_ms.unwrap_or(DEFAULT_SMOOTHER_LAG_MS)),
            Stage::Pt2 { .. }
            | Stage::Pt3 { .. }
            | Stage::Notch { .. }
            | Stage::DynNotch { .. }
            | Stage::Rpm { .. } => {
                Plan::Chain(input.filter.build_gyro(fs).map_err(LogFilterError::Spec)?)
            }
        });
    }
    Ok(Plan::Chain(
        input.filter.build_gyro(fs).map_err(LogFilterError::Spec)?,
    ))
}

/// Whether `spec` fuses the angular acceleration on `platform`: the Kalman filters always, the
/// model filters when the platform has accelerometers (or the caller gives the angular
/// acceleration), the gyro-only stages never.
pub fn spec_reads_acceleration(spec: &FilterSpec, platform: &Platform, alpha_given: bool) -> bool {
    match spec.stages() {
        [stage] if stage.is_model() => alpha_given || !platform.accelerometers.is_empty(),
        stages => stages.iter().any(Stage::uses_acceleration),
    }
}

/// Filters a log (see the module docs).
pub fn filter_log(input: &LogFilterInput<'_>) -> Result<FilteredLog, LogFilterError> {
    filter_log_built(input).map(|(log, _)| log)
}

/// [`filter_log`], and the filter built for every axis (the streamed run of [`stream`] carries
/// these filters on past the first block).
fn filter_log_built(
    input: &LogFilterInput<'_>,
) -> Result<(FilteredLog, Vec<Built>), LogFilterError> {
    let platform = input.platform;
    let fs = platform.sample_rate_hz;
    let plan = plan(input)?;
    let alpha_given = matches!(input.acceleration, Acceleration::Records(_));
    let kalman = match &plan {
        Plan::Settings(kind, _) => needs_acceleration(*kind),
        Plan::Chain(_) => false,
        Plan::Model(_) | Plan::Smoother(_) => {
            alpha_given || !matches!(input.acceleration, Acceleration::None)
        }
    };
    let gyro_cols: Vec<(Axis, &[f64])> =
        input.gyros.iter().map(|g| (g.axis, g.rate_rad_s)).collect();

    // The angular acceleration per axis, and where it came from.
    let (acceleration, alpha_from_array) = acceleration(input, kalman, &gyro_cols)?;
    let alpha_of = |axis: Axis| -> &[f64] {
        match &input.acceleration {
            _ if !kalman => &[],
            Acceleration::Records(records) => records
                .iter()
                .find(|r| r.axis == axis)
                .map_or(&[], |r| r.alpha_rad_s2),
            _ => alpha_from_array
                .iter()
                .find(|(a, _)| *a == axis)
                .map_or(&[], |(_, v)| v.as_slice()),
        }
    };

    // R and Q per axis (the Kalman filters of the platform's settings).
    let rq = matches!(plan, Plan::Settings(..)) && kalman;
    let noise = if rq {
        input.noise.axis_noise(platform)?
    } else {
        Vec::new()
    };
    let paper_literal = rq && input.noise.is_paper_literal();

    let mut settings = platform.filter;
    let mut canonical = input.filter.clone();
    if let Plan::Settings(kind, low_pass) = &plan {
        settings.kind = *kind;
        match low_pass {
            Some(Stage::Butterworth { order, cutoff_hz }) => {
                settings.butterworth_order = *order as u32;
                settings.butterworth_cutoff_hz = *cutoff_hz;
            }
            Some(Stage::Pt1 { cutoff_hz }) => settings.pt1_cutoff_hz = *cutoff_hz,
            _ => {}
        }
    }
    let mut axes = Vec::new();
    let mut outputs = Vec::new();
    let mut built = Vec::new();
    for g in input.gyros {
        let axis = g.axis;
        let alpha = alpha_of(axis);
        let nan_count = |x: &[f64]| x.iter().filter(|v| !v.is_finite()).count() as u32;
        let mut used = FilterSettingsUsed::default();
        let mut result = AxisFiltered {
            axis,
            gyro_column: g.column.to_string(),
            output_column: String::new(),
            filter: String::new(),
            settings: FilterSettingsUsed::default(),
            r_deg2_s2: None,
            q_deg2_s4: None,
            steady_gain: None,
            crossover_hz: None,
            missing_gyro: nan_count(g.rate_rad_s),
            missing_accel: if kalman { nan_count(alpha) } else { 0 },
            rejected: 0,
            final_bias_deg_s2: None,
            static_ish: false,
            input_level_deg_s_rt_hz: None,
            output_level_deg_s_rt_hz: None,
            level_ratio: None,
            dyn_notch_end_hz: None,
            dyn_notch_resolution_hz: None,
            input_rms_deg_s: None,
            output_rms_deg_s: None,
        };
        let (rate, filter) = match &plan {
            Plan::Settings(kind, low_pass) => {
                let axis_noise = noise.iter().find(|n| n.axis == axis).copied();
                settings.noise = match (paper_literal, axis_noise) {
                    (true, _) => NoiseSource::PaperLiteral,
                    (false, Some(n)) => NoiseSource::Explicit {
                        r_rad2_s2: n.r_rad2_s2,
                        q_rad2_s4: n.q_rad2_s4,
                    },
                    (false, None) => NoiseSource::Specs,
                };
                let unset = AxisNoise {
                    axis,
                    r_rad2_s2: 0.0,
                    q_rad2_s4: 0.0,
                };
                let spec =
                    RateFilterSpec::from_settings(&settings, &axis_noise.unwrap_or(unset), fs)
                        .ok_or(LogFilterError::Spec(FilterSpecError::CannotBuild {
                            stage: kind_name(*kind).into(),
                            why: "is not one of the platform's R, Q or low-pass filters".into(),
                        }))?;
                let filter = spec
                    .build(fs)
                    .map_err(|source| LogFilterError::Build { axis, source })?;
                let run = filter.run(g.rate_rad_s, alpha);
                let physical = kalman && !paper_literal;
                result.filter = spec.label();
                result.r_deg2_s2 = axis_noise
                    .filter(|_| physical)
                    .map(|n| n.r_rad2_s2 * DEG_PER_RAD * DEG_PER_RAD);
                result.q_deg2_s4 = axis_noise
                    .filter(|_| physical)
                    .map(|n| n.q_rad2_s4 * DEG_PER_RAD * DEG_PER_RAD);
                result.steady_gain = filter.steady_gain().map(|k| k[0]);
                result.crossover_hz = filter.crossover_hz();
                if kalman {
                    result.missing_gyro = run.missing_gyro;
                }
                result.missing_accel = run.missing_accel;
                result.rejected = run.rejected;
                result.final_bias_deg_s2 = run.final_bias_rad_s2.map(|b| b * DEG_PER_RAD);
                let stage = match spec {
                    RateFilterSpec::Butterworth { order, cutoff_hz } => {
                        used.order = Some(order);
                        used.cutoff_hz = Some(cutoff_hz);
                        Stage::Butterworth { order, cutoff_hz }
                    }
                    RateFilterSpec::Pt1 { cutoff_hz } => {
                        used.cutoff_hz = Some(cutoff_hz);
                        Stage::Pt1 { cutoff_hz }
                    }
                    RateFilterSpec::BiasAware { .. } => Stage::BiasAware,
                    RateFilterSpec::Raw => Stage::Raw,
                    _ => Stage::Kalman,
                };
                if used.cutoff_hz.is_some() {
                    used.cutoff_source =
                        Some(if low_pass.is_some() && !input.low_pass_from_platform {
                            "--filter".into()
                        } else {
                            "the platform's [filter] table (default: 50 Hz, or fs/4 when lower)"
                                .into()
                        });
                }
                canonical = FilterSpec::single(stage);
                (run.rate_rad_s, Built::Axis(filter))
            }
            Plan::Chain(chain) => {
                result.filter = input.filter.summary();
                let motors: Vec<&[f64]> = if chain.needs_motors() {
                    used.motor_columns =
                        Some(input.motors.iter().map(|m| m.column.to_string()).collect());
                    input.motors.iter().map(|m| m.frequency_hz).collect()
                } else {
                    Vec::new()
                };
                let run = chain
                    .run_with_motors(g.rate_rad_s, &motors)
                    .map_err(LogFilterError::Spec)?;
                if !run.dyn_notch_end_hz.is_empty() {
                    result.dyn_notch_end_hz = Some(run.dyn_notch_end_hz.concat());
                    result.dyn_notch_resolution_hz = run.dyn_notch_resolution_hz.first().copied();
                }
                (run.rate_rad_s, Built::Chain(chain.clone()))
            }
            Plan::Model(objective) => {
                let f = design(input, axis, *objective, !alpha.is_empty())?;
                let rate = f
                    .run(g.rate_rad_s, (!alpha.is_empty()).then_some(alpha))
                    .map_err(|source| LogFilterError::Model {
                        axis,
                        what: "model filter",
                        source,
                    })?;
                fill_model(&f, &mut used, &mut result);
                canonical = FilterSpec::single(Stage::Optimal {
                    objective: Some(*objective),
                });
                (rate, Built::Model(Box::new(f)))
            }
            Plan::Smoother(lag_ms) => {
                let f = design(input, axis, Objective::Rate, !alpha.is_empty())?;
                let lag_samples = (lag_ms * 1e-3 * fs).round() as usize;
                let s = FixedLagSmoother::new(&f, lag_samples).map_err(|source| {
                    LogFilterError::Model {
                        axis,
                        what: "smoother",
                        source,
                    }
                })?;
                let rate = s
                    .run(g.rate_rad_s, (!alpha.is_empty()).then_some(alpha))
                    .map_err(|source| LogFilterError::Model {
                        axis,
                        what: "smoother",
                        source,
                    })?;
                fill_model(&f, &mut used, &mut result);
                used.lag_ms = Some(lag_samples as f64 / fs * 1e3);
                used.lag_samples = Some(lag_samples);
                used.model_rate_std_deg_s = Some(s.model_rate_std_rad_s() * DEG_PER_RAD);
                result.filter = format!(
                    "fixed-lag smoother of the {}-state model, lag {} ms ({lag_samples} samples)",
                    f.states(),
                    seven(lag_samples as f64 / fs * 1e3)
                );
                canonical = FilterSpec::single(Stage::Smoother {
                    lag_ms: Some(seven(lag_samples as f64 / fs * 1e3)),
                });
                (rate, Built::Smoother(Box::new(f), Box::new(s)))
            }
        };
        used.spec = canonical.to_string();
        result.settings = used;
        result.output_column = format!("rate_{}_{axis}[deg/s]", spec_stem(&canonical));
        set_levels(&mut result, platform, g.rate_rad_s, &rate);
        axes.push(result);
        outputs.push(rate);
        built.push(filter);
    }

    let static_ish = axes.iter().all(|a| a.static_ish);
    let model_alone = matches!(plan, Plan::Model(_) | Plan::Smoother(_)) && !kalman;
    let notes = summary_notes(&axes, fs, model_alone);
    let kind = match &plan {
        Plan::Settings(k, _) => Some(*k),
        Plan::Chain(_) => None,
        Plan::Model(_) => Some(FilterKind::Optimal),
        Plan::Smoother(_) => Some(FilterKind::Smoother),
    };
    let spec = axes
        .first()
        .map_or_else(|| input.filter.to_string(), |a| a.settings.spec.clone());
    let stem = spec
        .parse()
        .map_or_else(|_| "filtered".into(), |s| spec_stem(&s));
    let figures = input
        .figures
        .then(|| figures(&axes, &gyro_cols, &outputs, &built, input.throttle, fs));
    let log = FilteredLog {
        spec,
        stem,
        kind,
        noise: rq.then(|| input.noise.clone()),
        acceleration,
        sample_rate_hz: fs,
        static_ish,
        axes,
        notes,
        alpha_from_array_rad_s2: alpha_from_array,
        outputs_rad_s: outputs,
        figures,
    };
    Ok((log, built))
}

/// The remarks of the summary: an input that is not static, a low cutoff from the platform
/// file, a model filter on the gyro alone (`model_alone`).
fn summary_notes(axes: &[AxisFiltered], fs: f64, model_alone: bool) -> Vec<String> {
    let static_ish = axes.iter().all(|a| a.static_ish);
    let mut notes = Vec::new();
    if !static_ish {
        let moving: Vec<String> = axes
            .iter()
            .filter(|a| !a.static_ish)
            .map(|a| a.axis.to_string())
            .collect();
        notes.push(format!(
            "the input of axis {} is not static (it varies more than 3 × the gyro's specified noise): its levels measure motion as well as noise",
            moving.join(", ")
        ));
    }
    if let Some(fc) = axes.first().and_then(|a| a.settings.cutoff_hz) {
        if axes[0].settings.cutoff_source.as_deref() != Some("--filter") && fc < 50.0 {
            notes.push(format!(
                "the low-pass ran at {fc} Hz from the platform's [filter] table (its default is 50 Hz, or fs/4 = {} Hz when that is lower); give --filter {} to choose",
                0.25 * fs,
                axes[0].settings.spec
            ));
        }
    }
    if model_alone {
        notes.push(
            "no angular acceleration (no accelerometers, no --alpha-column): the model filter runs on the gyro alone, the angular acceleration a random walk of its model"
                .into(),
        );
    }
    notes
}

/// `x` to seven significant digits (a lag in ms without float noise).
fn seven(x: f64) -> f64 {
    format!("{x:.6e}").parse().unwrap_or(x)
}

/// The model filter of `axis` for `objective`, on the gyro alone without angular acceleration.
fn design(
    input: &LogFilterInput<'_>,
    axis: Axis,
    objective: Objective,
    with_accel: bool,
) -> Result<ModelFilter, LogFilterError> {
    ModelFilter::for_platform(
        input.platform,
        axis,
        objective,
        input.jerk_density_rad_s3_rt_hz,
        with_accel,
    )
    .map_err(|source| LogFilterError::Model {
        axis,
        what: "model filter",
        source,
    })
}

/// The settings of a model filter and its crossover (gyro path −3 dB; none on the gyro alone).
pub fn model_settings(f: &ModelFilter) -> (FilterSettingsUsed, Option<f64>) {
    let mut used = FilterSettingsUsed {
        spec: format!("optimal:{}", f.objective.name()),
        ..FilterSettingsUsed::default()
    };
    let crossover = (f.measurements() > 1)
        .then(|| gyro_crossover_hz(&f.estimator(), f.sensors.sample_rate_hz))
        .flatten();
    fill_model_settings(f, &mut used);
    (used, crossover)
}

fn fill_model_settings(f: &ModelFilter, used: &mut FilterSettingsUsed) {
    used.objective = Some(f.objective.name().into());
    used.states = Some(f.states());
    used.measurements = Some(f.measurements());
    if let crate::optimal::MotionPrior::RandomWalk {
        jerk_density_rad_s3_rt_hz,
    } = f.prior
    {
        used.jerk_density_deg_s3_rt_hz = Some(jerk_density_rad_s3_rt_hz * DEG_PER_RAD);
    }
    used.accel_noise_scale = Some(f.accel_noise_scale);
    let gains: Vec<f64> = (0..f.measurements())
        .map(|j| f.steady.gain[(0, j)])
        .collect();
    used.rate_gains = Some(gains);
    used.multiply_adds_per_sample = Some(f.multiply_adds_per_sample());
    used.model_rate_std_deg_s = Some(f.model_rate_std_rad_s() * DEG_PER_RAD);
}

fn fill_model(f: &ModelFilter, used: &mut FilterSettingsUsed, result: &mut AxisFiltered) {
    let (u, crossover) = model_settings(f);
    *used = u;
    result.steady_gain = used.rate_gains.as_ref().and_then(|g| g.first().copied());
    result.crossover_hz = crossover;
    result.filter = model_label(f);
}

/// The model filter in words.
pub fn model_label(f: &ModelFilter) -> String {
    format!(
        "sensor-aware model filter, objective {}, {} states, {}",
        f.objective.name(),
        f.states(),
        if f.measurements() > 1 {
            "gyro and angular acceleration"
        } else {
            "gyro alone"
        }
    )
}

/// The lowest frequency where the gyro path's gain falls to `1/√2` (−3 dB), Hz: the
/// gyro/accelerometer crossover of a fusing filter (a scan on a log grid, then bisection).
pub fn gyro_crossover_hz(est: &Estimator, sample_rate_hz: f64) -> Option<f64> {
    let target = core::f64::consts::FRAC_1_SQRT_2;
    let gain = |f: f64| est.paths(f).0.norm();
    let (lo, hi) = (1e-3_f64, 0.499 * sample_rate_hz);
    let n = 400;
    let mut prev = lo;
    if gain(lo) <= target {
        return Some(lo);
    }
    for i in 1..=n {
        let f = lo * (hi / lo).powf(i as f64 / n as f64);
        if gain(f) <= target {
            let (mut a, mut b) = (prev, f);
            for _ in 0..60 {
                let m = (a * b).sqrt();
                if gain(m) <= target {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some((a * b).sqrt());
        }
        prev = f;
    }
    None
}

/// Where the angular acceleration comes from, and the array's solution when it is solved
/// (rad/s², per axis; empty otherwise).
fn acceleration(
    input: &LogFilterInput<'_>,
    kalman: bool,
    gyro_cols: &[(Axis, &[f64])],
) -> Result<(Option<AccelerationOrigin>, AxisRecords), LogFilterError> {
    let platform = input.platform;
    let mut alpha_from_array = Vec::new();
    let origin = match (&input.acceleration, kalman) {
        (_, false) | (Acceleration::None, true) => None,
        (Acceleration::Records(records), true) => Some(AccelerationOrigin::Records(
            records
                .iter()
                .map(|r| (r.axis, r.column.to_string()))
                .collect(),
        )),
        (
            Acceleration::Array {
                columns,
                accel_m_s2,
            },
            true,
        ) => {
            alpha_from_array = rate_filter::angular_acceleration(platform, accel_m_s2, gyro_cols)
                .map_err(|source| LogFilterError::Array {
                platform: platform.name.clone(),
                source,
            })?;
            Some(AccelerationOrigin::Array(
                columns.iter().map(|c| c.to_string()).collect(),
            ))
        }
    };
    Ok((origin, alpha_from_array))
}

/// The noise levels of an axis's input and output after the start-up, and whether the input
/// is static against the gyro's specified noise.
fn set_levels(a: &mut AxisFiltered, platform: &Platform, gyro: &[f64], output: &[f64]) {
    let fs = platform.sample_rate_hz;
    let input_settled = settled(gyro, fs);
    let level = |x: &[f64]| levels::summary(x, fs).ok();
    let (li, lo) = (level(&input_settled), level(&settled(output, fs)));
    let sigma = platform
        .gyro_on(a.axis)
        .map(|g| g.white_noise_variance_rad2_s2(fs).sqrt())
        .unwrap_or(0.0);
    a.static_ish = crate::stationarity::is_static(&input_settled, sigma);
    a.input_level_deg_s_rt_hz = li.as_ref().map(|s| s.paper_level_per_rt_hz * DEG_PER_RAD);
    a.output_level_deg_s_rt_hz = lo.as_ref().map(|s| s.paper_level_per_rt_hz * DEG_PER_RAD);
    a.level_ratio = li
        .as_ref()
        .zip(lo.as_ref())
        .map(|(i, o)| o.paper_level_per_rt_hz / i.paper_level_per_rt_hz);
    a.input_rms_deg_s = li.as_ref().map(|s| s.rms * DEG_PER_RAD);
    a.output_rms_deg_s = lo.as_ref().map(|s| s.rms * DEG_PER_RAD);
}

/// The data of the report's figures: the busiest two seconds of the record (the two after the
/// start-up second when no window is complete), the spectra of input and output (Welch,
/// periodic Hann, 50 % overlap, after the start-up), their spectrograms and throttle maps, the
/// delays, and the gyro path's response of the first axis's filter from 0.1 Hz to 0.49·fs.
fn figures(
    axes: &[AxisFiltered],
    gyros: &[(Axis, &[f64])],
    outputs: &[Vec<f64>],
    filters: &[Built],
    throttle: Option<(&str, &[f64])>,
    fs: f64,
) -> FilterFigures {
    let n = gyros.first().map(|g| g.1.len()).unwrap_or(0);
    let window = busiest(gyros, fs);
    let (skip, m) = match window {
        Some(w) => (w.start, w.end - w.start),
        None => {
            let skip = (fs as usize).min(n / 4);
            (skip, ((EXCERPT_S * fs) as usize).min(n - skip))
        }
    };
    let mut p = FilterFigures {
        excerpt_time_s: (0..m).map(|k| (skip + k) as f64 / fs).collect(),
        window,
        ..FilterFigures::default()
    };
    let deg = |v: &[f64]| v.iter().map(|x| x * DEG_PER_RAD).collect::<Vec<f64>>();
    let deg2 = DEG_PER_RAD * DEG_PER_RAD;
    let throttle_range = throttle.and_then(|(name, t)| {
        let (lo, hi) = t
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        (hi > lo).then(|| (name.to_string(), lo, hi))
    });
    for (((axis, g), out), filter) in gyros.iter().zip(outputs).zip(filters) {
        p.excerpt
            .push((*axis, deg(&g[skip..skip + m]), deg(&out[skip..skip + m])));
        let spectrogram = |x: &[f64]| {
            views::spectrogram(x, fs, &SpectrogramConfig::default(), &NoProgress)
                .ok()
                .map(|mut s| {
                    s.power.iter_mut().for_each(|v| *v *= deg2);
                    s
                })
        };
        if let (Some(input), Some(output)) = (spectrogram(g), spectrogram(out)) {
            p.spectrograms.push(AxisSpectrograms {
                axis: *axis,
                input,
                output,
            });
        }
        if let (Some((_, lo, hi)), Some((_, t))) = (&throttle_range, throttle) {
            let cfg = ThrottleMapConfig {
                throttle_min: *lo,
                throttle_max: *hi,
                ..ThrottleMapConfig::default()
            };
            let map = |x: &[f64]| {
                views::throttle_map(x, t, fs, &cfg, &NoProgress)
                    .ok()
                    .map(|mut m| {
                        m.power.iter_mut().for_each(|v| *v *= deg2);
                        m
                    })
            };
            if let (Some(input), Some(output)) = (map(g), map(out)) {
                p.throttle_maps.push(AxisThrottleMaps {
                    axis: *axis,
                    input,
                    output,
                });
            }
        }
        p.delays.push(axis_delay(*axis, filter, g, out, window, fs));
        let (gi, go) = (settled(g, fs), settled(out, fs));
        if gi.len() >= 64 && go.len() >= 64 {
            let nperseg = ((fs * 4.0) as usize)
                .next_power_of_two()
                .min((gi.len() / 4).next_power_of_two())
                .max(64)
                .min(gi.len().min(go.len()));
            let cfg = WelchConfig {
                nperseg: Some(nperseg),
                ..WelchConfig::default()
            };
            if let (Ok(si), Ok(so)) = (
                psd::welch(&gi, fs, &cfg, &NoProgress),
                psd::welch(&go, fs, &cfg, &NoProgress),
            ) {
                let asd = |s: &psd::Spectrum| {
                    s.power
                        .iter()
                        .skip(1)
                        .map(|v| v.sqrt() * DEG_PER_RAD)
                        .collect::<Vec<f64>>()
                };
                p.spectra.push(AxisSpectrum {
                    axis: *axis,
                    frequency_hz: si.frequency_hz.iter().skip(1).copied().collect(),
                    input_asd_deg_s_rt_hz: asd(&si),
                    output_asd_deg_s_rt_hz: asd(&so),
                });
            }
        }
    }
    if let (Some(f), Some(a)) = (filters.first(), axes.first()) {
        let lo: f64 = 0.1;
        let hi = 0.49 * fs;
        let k = 240;
        p.bode_freq_hz = (0..k)
            .map(|i| lo * (hi / lo).powf(i as f64 / (k - 1) as f64))
            .collect();
        for &freq in &p.bode_freq_hz {
            let (gain, phase_rad) = f.gyro_response(freq);
            p.bode_gain_db.push(20.0 * gain.log10());
            p.bode_phase_deg.push(phase_rad * DEG_PER_RAD);
        }
        p.bode_label = format!("{} (axis {})", a.filter, a.axis);
    }
    p.throttle = throttle_range.filter(|_| !p.throttle_maps.is_empty());
    p
}

/// The busiest [`EXCERPT_S`] of the gyros, their means removed (a gyro's bias is not motion).
fn busiest(gyros: &[(Axis, &[f64])], fs: f64) -> Option<BusyWindow> {
    let centred: Vec<Vec<f64>> = gyros
        .iter()
        .map(|(_, g)| {
            let finite = g.iter().filter(|v| v.is_finite());
            let count = finite.clone().count().max(1);
            let mean = finite.sum::<f64>() / count as f64;
            g.iter().map(|v| v - mean).collect()
        })
        .collect();
    let refs: Vec<&[f64]> = centred.iter().map(Vec::as_slice).collect();
    views::busiest_window(&refs, fs, EXCERPT_S).ok()
}

/// The measured and analytic delay of one axis ([`AxisDelay`]).
fn axis_delay(
    axis: Axis,
    filter: &Built,
    gyro: &[f64],
    output: &[f64],
    window: Option<BusyWindow>,
    fs: f64,
) -> AxisDelay {
    let at_hz = low_frequency_hz(fs);
    let measured_ms = window.and_then(|w| {
        let max_lag_s = MAX_LAG_S.min(0.25 * (w.end - w.start) as f64 / fs);
        delay::window_cross_correlation_delay(gyro, output, w.start, w.end, fs, max_lag_s)
            .ok()
            .filter(|d| d.is_finite())
            .map(|d| d * 1e3)
    });
    let df = at_hz * 1e-3;
    // The group delay −dφ/dω of a path's phase, by a central difference around `at_hz`.
    let group_delay_ms = |phase: &dyn Fn(f64) -> f64| {
        -(phase(at_hz + df) - phase(at_hz - df)) / (std::f64::consts::TAU * 2.0 * df) * 1e3
    };
    let with_acceleration_ms = filter.paths(at_hz).1.map(|_| {
        // The rate reaches the output through the gyro and, as jω·rate, through α.
        group_delay_ms(&|f: f64| {
            let (g, a) = filter.paths(f);
            (g + a.unwrap_or_default() * Complex64::new(0.0, std::f64::consts::TAU * f)).arg()
        })
    });
    AxisDelay {
        axis,
        measured_ms,
        gyro_path_ms: group_delay_ms(&|f: f64| filter.paths(f).0.arg()),
        with_acceleration_ms,
        at_hz,
    }
}
