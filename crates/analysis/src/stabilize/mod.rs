//! The stabilization loop: what the rate filter buys in line-of-sight accuracy (paper Fig. 10).
//!
//! One axis (or the paper's two axes, simulated together as two independent gimbal axes that
//! share the accelerometer triangle) of an inertially stabilized gimbal: payload inertia, a
//! torque motor behind a current loop, friction and cable stiffness coupling the base's angular
//! motion into the payload ([`plant`]); a discrete PI rate loop (optional lead, optional position
//! loop) with one sample of computation delay ([`controller`]), closed on the filtered gyro
//! ([`filter`]); base vibration from sines or a spectrum ([`vibration`]); the sensors are the
//! platform file's, simulated by the simulator's models. The loop runs in time
//! ([`loop_sim`]) and is predicted analytically (the module `model`, documented in
//! `docs/stabilization.md`).
//!
//! [`compare`] produces the Fig. 10 comparison: for each [`FilterCase`], at the same loop gain
//! and at the highest gain that keeps the target phase margin, the rate loop's crossover, phase
//! and gain margins (analytic, and measured from the simulated loop by injecting sines at the
//! rate error) and the LOS jitter split into its noise-driven part (sensor noise, still base),
//! disturbance-driven part (base motion, noise-free sensors) and total, each predicted and
//! simulated. Units: SI inside, µrad in the jitter fields, degrees and dB in the margin fields.

pub mod controller;
pub mod filter;
pub mod loop_sim;
pub(crate) mod model;
pub mod plant;
pub mod vibration;

use gyroaid_core::Axis;
use gyroaid_core::biquad::SosState;
use gyroaid_core::butterworth;
use gyroaid_core::units::DEG_PER_RAD;
use serde::Serialize;

pub use controller::{GainScaling, Lead, RateController};
pub use filter::{FilterCase, LowPass};
pub use loop_sim::{AxisTrace, InjectionTone, LoopTrace, Sources, simulate};
pub use model::Margins;
pub use plant::GimbalAxis;
pub use vibration::{BaseMotion, BaseTone};

use crate::filter_kind::FilterKind;
use crate::platform::Platform;
use crate::progress::Progress;
use crate::rate_filter::RateFilterError;

/// What went wrong setting up or running the stabilization loop.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum StabilizeError {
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
    /// A stabilized axis has no gyro on the platform.
    #[error("the platform has no gyro on the {axis} axis")]
    NoGyro {
        /// The axis.
        axis: Axis,
    },
    /// A stabilized axis is not one of the platform's axes.
    #[error("the {axis} axis is not one of the platform's axes")]
    AxisNotOnPlatform {
        /// The axis.
        axis: Axis,
    },
    /// The core refused a parameter.
    #[error("{context}: {source}")]
    Core {
        /// What was being built.
        context: String,
        /// The core's error.
        source: gyroaid_core::Error,
    },
    /// Building a filter from the platform failed.
    #[error(transparent)]
    Filter(RateFilterError),
    /// Designing the model filter of a case failed (the design's message).
    #[error("the model filter: {0}")]
    Optimal(String),
    /// The simulated loop went unstable.
    #[error("the loop with filter `{filter}` diverged at t = {time_s} s")]
    Diverged {
        /// The filter case.
        filter: String,
        /// When the LOS angle passed 1 rad.
        time_s: f64,
    },
    /// The open loop never falls through 0 dB.
    #[error("the open loop with filter `{filter}` has no gain crossover")]
    NoCrossover {
        /// The filter case.
        filter: String,
    },
}

/// Everything a stabilization run needs (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct StabilizeConfig {
    /// The sensors and the loop rate (`sample_rate_hz`).
    pub platform: Platform,
    /// The stabilized axes (each with a gyro on the platform).
    pub axes: Vec<Axis>,
    /// The gimbal axis (the same on every stabilized axis).
    pub gimbal: GimbalAxis,
    /// The rate controller at its nominal gain (the "same loop gain" of the comparison).
    pub controller: RateController,
    /// Base angular motion.
    pub base: BaseMotion,
    /// Corner of the 2nd-order Butterworth high-pass that separates jitter from drift, Hz.
    pub jitter_highpass_hz: f64,
    /// Simulated record length, s.
    pub duration_s: f64,
    /// Start of the record left out of the jitter (transients), s.
    pub settle_s: f64,
    /// Seed of every random stream.
    pub seed: u64,
    /// Phase margin at which the highest crossover of each filter is sought, deg.
    pub target_phase_margin_deg: f64,
    /// How that search scales the controller.
    pub gain_scaling: GainScaling,
}

impl StabilizeConfig {
    /// The default scenario: the built-in platform (800 Hz, CF-1 class triangle, 0.005 °/s/√Hz
    /// gyro with a 50 Hz bandwidth) on both axes, [`GimbalAxis::small_eo_pod`],
    /// [`RateController::comparison_default`], [`BaseMotion::vehicle_example`], jitter above
    /// 1 Hz, 60 s records after 2 s of settling, seed 1, 45° target phase margin.
    pub fn paper_default() -> Self {
        let platform = Platform::paper_default();
        let gimbal = GimbalAxis::small_eo_pod();
        Self {
            axes: platform.axes.clone(),
            platform,
            controller: RateController::comparison_default(&gimbal),
            gimbal,
            base: BaseMotion::vehicle_example(),
            jitter_highpass_hz: 1.0,
            duration_s: 62.0,
            settle_s: 2.0,
            seed: 1,
            target_phase_margin_deg: 45.0,
            gain_scaling: GainScaling::Bandwidth,
        }
    }

    /// Checks every part.
    pub fn validate(&self) -> Result<(), StabilizeError> {
        let fs = self.platform.sample_rate_hz;
        self.gimbal.validate(fs)?;
        self.controller.validate(fs)?;
        self.base.validate(fs)?;
        for &axis in &self.axes {
            if !self.platform.axes.contains(&axis) {
                return Err(StabilizeError::AxisNotOnPlatform { axis });
            }
            if self.platform.gyro_on(axis).is_none() {
                return Err(StabilizeError::NoGyro { axis });
            }
        }
        if self.axes.is_empty() {
            return Err(StabilizeError::OutOfRange {
                parameter: "axes",
                value: 0.0,
                allowed: "at least one axis".into(),
            });
        }
        if !(self.jitter_highpass_hz > 0.0 && self.jitter_highpass_hz < 0.25 * fs) {
            return Err(StabilizeError::OutOfRange {
                parameter: "jitter_highpass_hz",
                value: self.jitter_highpass_hz,
                allowed: format!("0 < f < {} Hz", 0.25 * fs),
            });
        }
        if !(self.settle_s >= 0.0 && self.settle_s < self.duration_s) {
            return Err(StabilizeError::OutOfRange {
                parameter: "settle_s",
                value: self.settle_s,
                allowed: "0 ≤ settle < duration_s".into(),
            });
        }
        if !(self.target_phase_margin_deg > 0.0 && self.target_phase_margin_deg < 90.0) {
            return Err(StabilizeError::OutOfRange {
                parameter: "target_phase_margin_deg",
                value: self.target_phase_margin_deg,
                allowed: "0 < PM < 90°".into(),
            });
        }
        Ok(())
    }

    /// Number of samples of a record.
    pub fn samples(&self) -> usize {
        ((self.duration_s * self.platform.sample_rate_hz).round() as usize).max(1)
    }
}

/// The analytic loop of one axis with one filter case.
#[derive(Clone, Debug)]
pub struct LoopAnalysis {
    model: model::AxisModel,
    grid: model::LoopGrid,
}

impl LoopAnalysis {
    /// Builds the model of `axis` for `case`.
    pub fn new(
        cfg: &StabilizeConfig,
        case: &FilterCase,
        axis: Axis,
    ) -> Result<Self, StabilizeError> {
        cfg.validate()?;
        let platform = case.platform(&cfg.platform)?;
        let feedback = filter::Feedback::new(case, &platform, axis)?;
        let model = model::AxisModel::new(cfg, &platform, feedback, axis)?;
        let grid = model::LoopGrid::new(&model);
        Ok(Self { model, grid })
    }

    /// The rate loop's open-loop response at `freq_hz` and gain scale 1: `(gain, phase_rad)`
    /// (principal phase).
    pub fn open_loop(&self, freq_hz: f64) -> (f64, f64) {
        let l = self.model.open_loop(freq_hz);
        (l.norm(), l.arg())
    }

    /// The open loop at gain scale `scale`: `(gain, principal phase rad)`.
    pub fn open_loop_at(&self, scale: f64, freq_hz: f64) -> (f64, f64) {
        match self.model.controller_at(scale) {
            Some(c) => {
                let l = self.model.open_loop_with(&c, freq_hz);
                (l.norm(), l.arg())
            }
            None => (f64::NAN, f64::NAN),
        }
    }

    /// Margins with the controller gain scaled by `scale` (in `cfg.gain_scaling`).
    pub fn margins(&self, scale: f64) -> Option<Margins> {
        self.grid.margins(&self.model, scale)
    }

    /// The largest gain scale (searched in `[0.01, 100]`) with a stable loop and at least
    /// `phase_margin_deg` of phase margin.
    pub fn max_scale_for_phase_margin(&self, phase_margin_deg: f64) -> Option<f64> {
        self.grid
            .max_scale_for_margin(&self.model, phase_margin_deg, 0.01, 100.0)
    }

    /// Predicted noise-driven jitter RMS at gain scale `scale`, µrad.
    pub fn noise_jitter_rms_urad(&self, scale: f64) -> f64 {
        self.model.noise_jitter_var(scale).sqrt() * 1e6
    }

    /// Predicted disturbance-driven jitter RMS for the base sines `tones`, µrad.
    pub fn disturbance_jitter_rms_urad(&self, scale: f64, tones: &[BaseTone]) -> f64 {
        self.model.disturbance_jitter_var(scale, tones).sqrt() * 1e6
    }

    /// The steady-state rate gain `K` of a Kalman filter case.
    pub fn kalman_gain(&self) -> Option<f64> {
        self.model.feedback.kalman_gain()
    }
}

/// The base sines a record of `cfg` realizes on `axis` (what the simulation applies).
pub fn base_tones(cfg: &StabilizeConfig, axis: Axis) -> Vec<BaseTone> {
    let half_points = 2 * cfg.samples() + 1;
    cfg.base
        .realize(
            cfg.platform.sample_rate_hz,
            half_points,
            cfg.seed,
            (1 << 34) + axis.index() as u64,
        )
        .tones
}

/// LOS jitter RMS of a simulated axis, µrad: the LOS angle through the jitter high-pass, RMS
/// over the samples after `cfg.settle_s`.
pub fn jitter_rms_urad(cfg: &StabilizeConfig, trace: &AxisTrace) -> Result<f64, StabilizeError> {
    let fs = cfg.platform.sample_rate_hz;
    let hp = butterworth::highpass::<f64>(2, cfg.jitter_highpass_hz, fs).map_err(|source| {
        StabilizeError::Core {
            context: "jitter high-pass".into(),
            source,
        }
    })?;
    let mut state = SosState::new();
    let skip = (cfg.settle_s * fs).round() as usize;
    let mut sum = 0.0;
    let mut count = 0usize;
    for (k, &v) in trace.los_rad.iter().enumerate() {
        let y = hp.process(&mut state, v);
        if k >= skip {
            sum += y * y;
            count += 1;
        }
    }
    Ok(if count == 0 {
        0.0
    } else {
        (sum / count as f64).sqrt() * 1e6
    })
}

/// LOS jitter RMS, split by source, µrad.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Jitter {
    /// Driven by sensor noise alone (still base).
    pub noise_jitter_rms_urad: f64,
    /// Driven by base motion alone (noise-free sensors).
    pub disturbance_jitter_rms_urad: f64,
    /// Both together (predicted: the root sum of squares; simulated: one run with both).
    pub total_jitter_rms_urad: f64,
}

/// One point of the open loop measured from the simulated signals.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LoopPoint {
    /// Frequency of the injected sine, Hz.
    pub freq_hz: f64,
    /// Measured `|L|`, dB.
    pub measured_gain_db: f64,
    /// Measured `∠L` (branch nearest the analytic phase), deg.
    pub measured_phase_deg: f64,
    /// Analytic `|L|`, dB.
    pub analytic_gain_db: f64,
    /// Analytic `∠L`, deg.
    pub analytic_phase_deg: f64,
}

/// The open loop measured from a simulation with sines injected at the rate error.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MeasuredLoop {
    /// The measured points.
    pub points: Vec<LoopPoint>,
    /// Crossover interpolated between the measured points (log-log), Hz.
    pub crossover_hz: f64,
    /// Phase margin interpolated at the measured crossover, deg.
    pub phase_margin_deg: f64,
    /// Phase crossover interpolated between the measured points, Hz.
    pub phase_crossover_hz: Option<f64>,
    /// Gain margin there, dB.
    pub gain_margin_db: Option<f64>,
}

/// Samples of the measurement window (a whole number of cycles of every injected bin).
const MEASURE_WINDOW: usize = 8192;
/// Settling before the measurement window, s.
const MEASURE_SETTLE_S: f64 = 3.0;

/// Measures the rate loop's open-loop response of every axis from the simulated loop: sines
/// (Schroeder phases, 10⁻³ rad/s each) on DFT bins of an 8192-sample window near the analytic
/// crossover and phase crossover are injected at the rate error `e`; after 3 s of settling
/// `L = DFT(ω̂)/DFT(e)` on each bin (both detrended). Sensor noise and base motion are off and
/// the position loop is opened, so the measurement is of the linear rate loop alone.
pub fn measure_open_loop(
    cfg: &StabilizeConfig,
    case: &FilterCase,
    gain_scale: &[f64],
    analyses: &[LoopAnalysis],
) -> Result<Vec<MeasuredLoop>, StabilizeError> {
    let fs = cfg.platform.sample_rate_hz;
    let df = fs / MEASURE_WINDOW as f64;
    let mut bins: Vec<usize> = Vec::new();
    for (a, &g) in analyses.iter().zip(gain_scale) {
        let m = a.margins(g).ok_or(StabilizeError::NoCrossover {
            filter: case.label.clone(),
        })?;
        for r in [0.8, 0.9, 0.97, 1.03, 1.1, 1.25] {
            bins.push(((m.crossover_hz * r / df).round() as usize).max(1));
        }
        if let Some(fp) = m.phase_crossover_hz.filter(|f| *f < 0.42 * fs) {
            for r in [0.85, 0.95, 1.05, 1.15] {
                bins.push(((fp * r / df).round() as usize).max(1));
            }
        }
    }
    bins.sort_unstable();
    bins.dedup();
    let count = bins.len();
    let tones: Vec<InjectionTone> = bins
        .iter()
        .enumerate()
        .map(|(i, &m)| InjectionTone {
            frequency_hz: m as f64 * df,
            amplitude_rad_s: 1e-3,
            phase_rad: -core::f64::consts::PI * (i * i.saturating_sub(1)) as f64 / count as f64,
        })
        .collect();
    let mut quiet = cfg.clone();
    quiet.controller.position_gain_per_s = None;
    let settle = (MEASURE_SETTLE_S * fs).round() as usize;
    let duration = (settle + MEASURE_WINDOW) as f64 / fs;
    let trace = simulate(
        &quiet,
        case,
        gain_scale,
        Sources {
            sensor_noise: false,
            base_motion: false,
        },
        &tones,
        duration,
    )?;
    let mut out = Vec::new();
    for ((ax, analysis), &scale) in trace.axes.iter().zip(analyses).zip(gain_scale) {
        let e = crate::levels::detrended(&ax.error_rad_s[settle..settle + MEASURE_WINDOW]);
        let y = crate::levels::detrended(&ax.feedback_rad_s[settle..settle + MEASURE_WINDOW]);
        let mut points = Vec::new();
        for &m in &bins {
            let ratio = dft_bin(&y, m) / dft_bin(&e, m);
            let f = m as f64 * df;
            let (ag, ap) = analysis.open_loop_at(scale, f);
            // The analytic continuous phase picks the branch of the measured one.
            let ap_cont = analysis.continuous_phase_deg(f, ap);
            let mp = ratio.arg().to_degrees();
            let mp = mp + 360.0 * ((ap_cont - mp) / 360.0).round();
            points.push(LoopPoint {
                freq_hz: f,
                measured_gain_db: 20.0 * ratio.norm().log10(),
                measured_phase_deg: mp,
                analytic_gain_db: 20.0 * ag.log10(),
                analytic_phase_deg: ap_cont,
            });
        }
        out.push(interpolate_margins(points, analysis, scale));
    }
    Ok(out)
}

impl LoopAnalysis {
    /// The continuous phase at `freq_hz`, deg, given its principal value `principal_rad`.
    fn continuous_phase_deg(&self, freq_hz: f64, principal_rad: f64) -> f64 {
        let reference = self.grid.phase_near(freq_hz);
        let p = principal_rad
            + core::f64::consts::TAU
                * ((reference - principal_rad) / core::f64::consts::TAU).round();
        p.to_degrees()
    }
}

fn interpolate_margins(
    points: Vec<LoopPoint>,
    analysis: &LoopAnalysis,
    scale: f64,
) -> MeasuredLoop {
    let gain = |p: &LoopPoint| p.measured_gain_db;
    let lf = |p: &LoopPoint| p.freq_hz.ln();
    // Interpolates (log f, value) linearly at `level` of `key` between consecutive points.
    let cross =
        |key: &dyn Fn(&LoopPoint) -> f64, level: f64, near: f64| -> Option<(f64, usize, f64)> {
            let mut best: Option<(f64, usize, f64)> = None;
            for i in 0..points.len().saturating_sub(1) {
                let (a, b) = (key(&points[i]) - level, key(&points[i + 1]) - level);
                if a.signum() != b.signum() || a == 0.0 {
                    let w = a / (a - b);
                    let lnf = lf(&points[i]) + w * (lf(&points[i + 1]) - lf(&points[i]));
                    let f = lnf.exp();
                    if best.is_none_or(|(bf, _, _)| (f / near).ln().abs() < (bf / near).ln().abs())
                    {
                        best = Some((f, i, w));
                    }
                }
            }
            best
        };
    let analytic = analysis.margins(scale);
    let fc_near = analytic.map_or(1.0, |m| m.crossover_hz);
    let (crossover_hz, phase_margin_deg) = match cross(&gain, 0.0, fc_near) {
        Some((f, i, w)) => {
            let p = points[i].measured_phase_deg
                + w * (points[i + 1].measured_phase_deg - points[i].measured_phase_deg);
            (f, 180.0 + p)
        }
        None => (f64::NAN, f64::NAN),
    };
    let (phase_crossover_hz, gain_margin_db) = match analytic.and_then(|m| m.phase_crossover_hz) {
        Some(fp) => {
            let level = -180.0;
            let phase = |p: &LoopPoint| p.measured_phase_deg;
            match cross(&phase, level, fp) {
                Some((f, i, w)) => {
                    let g = points[i].measured_gain_db
                        + w * (points[i + 1].measured_gain_db - points[i].measured_gain_db);
                    (Some(f), Some(-g))
                }
                None => (None, None),
            }
        }
        None => (None, None),
    };
    MeasuredLoop {
        points,
        crossover_hz,
        phase_margin_deg,
        phase_crossover_hz,
        gain_margin_db,
    }
}

/// `Σ x_k e^{−j2πmk/N}`.
fn dft_bin(x: &[f64], m: usize) -> num_complex::Complex64 {
    let n = x.len();
    let mut acc = num_complex::Complex64::new(0.0, 0.0);
    for (k, &v) in x.iter().enumerate() {
        let a = -core::f64::consts::TAU * ((m * k) % n) as f64 / n as f64;
        acc += num_complex::Complex64::from_polar(v, a);
    }
    acc
}

/// One operating point of a filter: a loop gain, its margins and jitter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OperatingPoint {
    /// Gain scale on the nominal controller (`K_p × g`; `K_i × g²` in the bandwidth mode).
    pub gain_scale: f64,
    /// `K_p` at this point, A per rad/s.
    pub kp_a_per_rad_s: f64,
    /// `K_i` at this point, A per rad.
    pub ki_a_per_rad: f64,
    /// Margins from the analytic responses.
    pub analytic: Margins,
    /// Margins measured from the simulated loop.
    pub measured: Option<MeasuredLoop>,
    /// Jitter predicted from the transfer functions and spectra.
    pub jitter_predicted: Jitter,
    /// Jitter from the simulated loop (None when the loop is unstable).
    pub jitter_simulated: Option<Jitter>,
}

/// One filter case on one axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterAxisResult {
    /// The axis.
    pub axis: Axis,
    /// Steady-state Kalman gain `K` (Kalman cases).
    pub kalman_gain: Option<f64>,
    /// Its crossover `−ln(1 − K)·fs/(2π)`, Hz (the report's words; not in the JSON).
    #[serde(skip)]
    pub kalman_crossover_hz: Option<f64>,
    /// At the nominal controller gain (the same for every filter).
    pub same_gain: OperatingPoint,
    /// At the highest gain keeping the target phase margin (None: no gain does).
    pub max_crossover: Option<OperatingPoint>,
}

/// One filter case of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterResult {
    /// Label.
    pub label: String,
    /// The filter.
    pub filter: FilterKind,
    /// The low-pass design of a Butterworth or PT1 case.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub low_pass: Option<LowPass>,
    /// Factor on the accelerometer noise.
    pub accel_noise_scale: f64,
    /// Per axis.
    pub axes: Vec<FilterAxisResult>,
}

/// The Fig. 10 comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StabilizeReport {
    /// Loop rate, Hz.
    pub sample_rate_hz: f64,
    /// The gimbal axis.
    pub gimbal: GimbalAxis,
    /// Suspension resonance `√(k/J)/2π`, Hz.
    pub suspension_frequency_hz: f64,
    /// The nominal controller.
    pub controller: RateController,
    /// The base motion.
    pub base: BaseMotion,
    /// RMS base rate of the base motion, °/s.
    pub base_rate_rms_deg_s: f64,
    /// Jitter high-pass corner, Hz.
    pub jitter_highpass_hz: f64,
    /// Record length, s.
    pub duration_s: f64,
    /// Settling time left out, s.
    pub settle_s: f64,
    /// Seed.
    pub seed: u64,
    /// Target phase margin of the highest-crossover search, deg.
    pub target_phase_margin_deg: f64,
    /// The filter cases.
    pub filters: Vec<FilterResult>,
    /// What the numbers assume.
    pub notes: Vec<String>,
}

/// Simulated jitter of every axis at per-axis gain scales: three runs (noise only, base only,
/// both).
pub fn simulate_jitter(
    cfg: &StabilizeConfig,
    case: &FilterCase,
    gain_scale: &[f64],
) -> Result<Vec<Jitter>, StabilizeError> {
    let run = |noise: bool, base: bool| -> Result<Vec<f64>, StabilizeError> {
        let tr = simulate(
            cfg,
            case,
            gain_scale,
            Sources {
                sensor_noise: noise,
                base_motion: base,
            },
            &[],
            cfg.duration_s,
        )?;
        tr.axes.iter().map(|a| jitter_rms_urad(cfg, a)).collect()
    };
    let n = run(true, false)?;
    let d = if matches!(cfg.base, BaseMotion::None) {
        vec![0.0; n.len()]
    } else {
        run(false, true)?
    };
    let t = run(true, true)?;
    Ok((0..n.len())
        .map(|i| Jitter {
            noise_jitter_rms_urad: n[i],
            disturbance_jitter_rms_urad: d[i],
            total_jitter_rms_urad: t[i],
        })
        .collect())
}

fn operating_point(
    cfg: &StabilizeConfig,
    analysis: &LoopAnalysis,
    tones: &[BaseTone],
    scale: f64,
    margins: Margins,
) -> OperatingPoint {
    let c = cfg.controller.scaled_by(scale, cfg.gain_scaling);
    let n = analysis.noise_jitter_rms_urad(scale);
    let d = analysis.disturbance_jitter_rms_urad(scale, tones);
    OperatingPoint {
        gain_scale: scale,
        kp_a_per_rad_s: c.kp_a_per_rad_s,
        ki_a_per_rad: c.ki_a_per_rad,
        analytic: margins,
        measured: None,
        jitter_predicted: Jitter {
            noise_jitter_rms_urad: n,
            disturbance_jitter_rms_urad: d,
            total_jitter_rms_urad: n.hypot(d),
        },
        jitter_simulated: None,
    }
}

/// Runs the comparison of `cases` (see the module docs).
pub fn compare(
    cfg: &StabilizeConfig,
    cases: &[FilterCase],
    progress: &dyn Progress,
) -> Result<StabilizeReport, StabilizeError> {
    cfg.validate()?;
    let tones: Vec<Vec<BaseTone>> = cfg.axes.iter().map(|&a| base_tones(cfg, a)).collect();
    progress.start(cases.len() as u64, "stabilization loop");
    let mut filters = Vec::new();
    for case in cases {
        let analyses: Vec<LoopAnalysis> = cfg
            .axes
            .iter()
            .map(|&a| LoopAnalysis::new(cfg, case, a))
            .collect::<Result<_, _>>()?;
        let mut axes = Vec::new();
        for (i, an) in analyses.iter().enumerate() {
            let m = an.margins(1.0).ok_or(StabilizeError::NoCrossover {
                filter: case.label.clone(),
            })?;
            let same = operating_point(cfg, an, &tones[i], 1.0, m);
            let max = an
                .max_scale_for_phase_margin(cfg.target_phase_margin_deg)
                .and_then(|g| {
                    an.margins(g)
                        .map(|m| operating_point(cfg, an, &tones[i], g, m))
                });
            axes.push(FilterAxisResult {
                axis: cfg.axes[i],
                kalman_gain: an.kalman_gain(),
                kalman_crossover_hz: an
                    .kalman_gain()
                    .map(|k| gyroaid_core::filter::crossover_hz(k, cfg.platform.sample_rate_hz)),
                same_gain: same,
                max_crossover: max,
            });
        }
        // Simulate the stable operating points.
        let ones = vec![1.0; cfg.axes.len()];
        if axes.iter().all(|a| a.same_gain.analytic.stable) {
            let measured = measure_open_loop(cfg, case, &ones, &analyses)?;
            let jit = simulate_jitter(cfg, case, &ones)?;
            for ((a, m), j) in axes.iter_mut().zip(measured).zip(jit) {
                a.same_gain.measured = Some(m);
                a.same_gain.jitter_simulated = Some(j);
            }
        }
        if axes.iter().all(|a| a.max_crossover.is_some()) {
            let scales: Vec<f64> = axes
                .iter()
                .map(|a| a.max_crossover.as_ref().map_or(1.0, |o| o.gain_scale))
                .collect();
            let measured = measure_open_loop(cfg, case, &scales, &analyses)?;
            let jit = simulate_jitter(cfg, case, &scales)?;
            for ((a, m), j) in axes.iter_mut().zip(measured).zip(jit) {
                if let Some(o) = a.max_crossover.as_mut() {
                    o.measured = Some(m);
                    o.jitter_simulated = Some(j);
                }
            }
        }
        filters.push(FilterResult {
            label: case.label.clone(),
            filter: case.kind,
            low_pass: case.low_pass_on(&cfg.platform),
            accel_noise_scale: case.accel_noise_scale,
            axes,
        });
        progress.advance(1);
    }
    progress.finish();
    let fs = cfg.platform.sample_rate_hz;
    Ok(StabilizeReport {
        sample_rate_hz: fs,
        gimbal: cfg.gimbal,
        suspension_frequency_hz: cfg.gimbal.suspension_frequency_hz(),
        controller: cfg.controller,
        base: cfg.base.clone(),
        base_rate_rms_deg_s: cfg.base.rate_rms_rad_s(0.5 * fs) * DEG_PER_RAD,
        jitter_highpass_hz: cfg.jitter_highpass_hz,
        duration_s: cfg.duration_s,
        settle_s: cfg.settle_s,
        seed: cfg.seed,
        target_phase_margin_deg: cfg.target_phase_margin_deg,
        filters,
        notes: notes(cfg),
    })
}

fn notes(cfg: &StabilizeConfig) -> Vec<String> {
    let mut n = vec![
        "Jitter is the LOS angle above the jitter high-pass (2nd-order Butterworth); slower motion is drift for the track loop.".to_string(),
        "Noise-driven: sensor noise with a still base; disturbance-driven: base motion with noise-free sensors; the loop is linear, so they add in quadrature.".to_string(),
        "Predicted noise jitter leaves out gyro bias instability and random walk (simulated, negligible above 1 Hz).".to_string(),
        "Margins are the rate loop's (position loop open); 'stable' is the Bode criterion (no unstable open-loop poles).".to_string(),
        "Axes are independent gimbal axes sharing the accelerometer triangle; the plant is the same on each.".to_string(),
    ];
    if !cfg.gimbal.is_linear() {
        n.push("Coulomb friction is on: the simulation includes it, the prediction does not, and the split is no longer exact.".into());
    }
    n
}
