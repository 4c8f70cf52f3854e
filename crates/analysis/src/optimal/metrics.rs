//! The metrics of any linear time-invariant rate estimator, as exact frequency-domain
//! integrals over the sensors' noise spectra and the motion's spectrum.
//!
//! An estimator is a pair of discrete responses `F_g(f)` (from the gyro samples) and `F_a(f)`
//! (from the angular-acceleration channel, s); with the sensors' continuous responses `G_g`
//! (rate → gyro) and `G_a` (angular acceleration → channel), the estimate of a motion of rate
//! spectrum `S_ω` is
//!
//! ```text
//! ω̂ = D ω + F_g n_g + F_a n_a,      D(f) = F_g G_g + F_a (j2πf) G_a     (× e^{j2πf L T} for an
//!                                                                        estimate L samples late)
//! ```
//!
//! * **static level**: the output noise, `σ² = ∫₀^{fs/2} |F_g|² S_g + |F_a|² S_a df` (one-sided
//!   PSDs of the sampled noise, [`super::model::NoiseModel`]), reported as the paper does,
//!   `σ / √(fs/2)`;
//! * **rate error** under a motion spectrum: `σ² + ∫₀^{fs/2} |D − 1|² S_ω df` (the motion is
//!   band-limited far below Nyquist, so its aliases are left out);
//! * **sines**: at `f`, the amplitude error `|D| − 1`, the delay behind the true rate
//!   `−arg D / (2πf)` and the vector error `|D − 1|`;
//! * **LOS noise jitter** at the loop's nominal gain and the **crossover at 45° phase margin**:
//!   the stabilization loop's analytic model (`crate::stabilize`, `docs/stabilization.md`)
//!   closed on this estimator.
//!
//! The integrals use Simpson's rule in `ln f` on `[10⁻⁵ Hz, fs/2]` with 2¹⁴ intervals (and the
//! rectangle below `10⁻⁵ Hz`): a relative error below 10⁻⁸ on the default platform, checked
//! against 4× finer grids in the tests.

use core::f64::consts::TAU;
use std::sync::{Arc, OnceLock};

use gyroaid_core::Axis;
use gyroaid_core::FrequencyResponse;
use gyroaid_core::butterworth;
use gyroaid_core::filter::PassThrough;
use gyroaid_core::kalman::{RateKalmanConfig, SteadyStateRate};
use num_complex::Complex64 as C64;
use serde::Serialize;

use super::OptimalError;
use super::lti::Lti;
use super::model::{AxisSensors, NoiseModel, RateSpectrum};
use super::smoother::FixedLagSmoother;
use crate::platform::Platform;
use crate::rate_filter::spec_noise;
use crate::stabilize::StabilizeConfig;
use crate::stabilize::filter::Feedback;
use crate::stabilize::model::{AxisModel, LoopGrid, PlantPoint, delay};

/// Lowest frequency of the integration grid, Hz.
const F_LOW_HZ: f64 = 1e-5;
/// Simpson intervals of the integration grid.
const INTERVALS: usize = 1 << 14;

/// `∫_lo^hi g(f) df` by Simpson's rule in `ln f` with `intervals` intervals (rounded up to
/// even).
pub fn integrate_log(lo: f64, hi: f64, intervals: usize, g: impl Fn(f64) -> f64) -> f64 {
    let n = intervals.max(2).next_multiple_of(2);
    let (a, b) = (lo.ln(), hi.ln());
    let h = (b - a) / n as f64;
    let mut sum = 0.0;
    for i in 0..=n {
        let u = a + h * i as f64;
        let f = u.exp();
        let w = if i == 0 || i == n {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        };
        sum += w * g(f) * f;
    }
    sum * h / 3.0
}

/// A rate estimator to evaluate: any of the core's filters or a state-space estimator.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimator {
    /// A label for tables.
    pub label: String,
    kind: Kind,
    lag_samples: usize,
    sample_rate_hz: f64,
}

/// A causal filter (that can close the loop) or a smoother.
#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Filter(Feedback),
    Smoother(Arc<FixedLagSmoother>),
}

impl Estimator {
    /// The raw gyro (`sample_rate_hz` > 0).
    pub fn raw(sample_rate_hz: f64) -> Result<Self, OptimalError> {
        let pass = PassThrough::new(sample_rate_hz).map_err(|source| OptimalError::Core {
            context: "raw gyro".into(),
            source,
        })?;
        Ok(Self {
            label: "raw gyro".into(),
            kind: Kind::Filter(Feedback::Raw(pass)),
            lag_samples: 0,
            sample_rate_hz,
        })
    }

    /// A Butterworth low-pass on the gyro.
    pub fn butterworth(
        order: usize,
        cutoff_hz: f64,
        sample_rate_hz: f64,
    ) -> Result<Self, OptimalError> {
        let sos = butterworth::lowpass(order, cutoff_hz, sample_rate_hz).map_err(|source| {
            OptimalError::Core {
                context: "Butterworth filter".into(),
                source,
            }
        })?;
        Ok(Self {
            label: format!("Butterworth {cutoff_hz} Hz, order {order}"),
            kind: Kind::Filter(Feedback::Sos(sos)),
            lag_samples: 0,
            sample_rate_hz,
        })
    }

    /// The paper's filter at its steady gain, `R` and `Q` from the platform's specifications.
    pub fn paper(platform: &Platform, axis: Axis) -> Result<Self, OptimalError> {
        let noise = spec_noise(platform).map_err(OptimalError::Filter)?;
        let n = noise
            .iter()
            .find(|n| n.axis == axis)
            .ok_or(OptimalError::NoGyro(axis))?;
        let f = SteadyStateRate::new(RateKalmanConfig::physical(
            platform.sample_period_s(),
            n.r_rad2_s2,
            n.q_rad2_s4,
        ))
        .map_err(|source| OptimalError::Core {
            context: "paper's Kalman filter".into(),
            source,
        })?;
        Ok(Self {
            label: format!("paper's filter, K = {:.4}", f.gain()),
            kind: Kind::Filter(Feedback::Kalman(f)),
            lag_samples: 0,
            sample_rate_hz: platform.sample_rate_hz,
        })
    }

    /// A state-space filter.
    pub fn lti(label: impl Into<String>, lti: Arc<Lti>) -> Self {
        Self {
            label: label.into(),
            sample_rate_hz: lti.sample_rate_hz(),
            kind: Kind::Filter(Feedback::Lti(lti)),
            lag_samples: 0,
        }
    }

    /// A fixed-lag smoother (its output is the rate `lag_samples` back).
    pub fn smoother(
        label: impl Into<String>,
        smoother: Arc<FixedLagSmoother>,
        sample_rate_hz: f64,
    ) -> Self {
        Self {
            label: label.into(),
            lag_samples: smoother.lag_samples(),
            kind: Kind::Smoother(smoother),
            sample_rate_hz,
        }
    }

    /// The loop feedback of a causal estimator.
    pub(crate) fn feedback(&self) -> Option<&Feedback> {
        match &self.kind {
            Kind::Filter(f) => Some(f),
            Kind::Smoother(_) => None,
        }
    }

    /// `(F_g, F_a)` at `freq_hz`.
    pub fn paths(&self, freq_hz: f64) -> (C64, C64) {
        match &self.kind {
            Kind::Filter(Feedback::Lti(l)) => l.paths(freq_hz),
            Kind::Filter(fb) => (fb.gyro_path(freq_hz), fb.accel_path(freq_hz)),
            Kind::Smoother(s) => s.paths(freq_hz),
        }
    }

    /// Samples between the estimated instant and the latest input.
    pub fn lag_samples(&self) -> usize {
        self.lag_samples
    }

    /// The estimator's response to the true rate at `freq_hz` for `sensors`, with its lag
    /// removed: `D(f) e^{j2πf L T}`.
    pub fn rate_response(&self, sensors: &AxisSensors, freq_hz: f64) -> C64 {
        let (fg, fa) = self.paths(freq_hz);
        let s = C64::new(0.0, TAU * freq_hz);
        let d =
            fg * sensors.gyro_response_at(freq_hz) + fa * s * sensors.accel_response_at(freq_hz);
        d * C64::from_polar(
            1.0,
            TAU * freq_hz * self.lag_samples as f64 / self.sample_rate_hz,
        )
    }
}

/// What an estimator is measured against: the true sensors of one axis, a motion spectrum,
/// the test sines and (optionally) the stabilization loop.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The true sensors.
    pub sensors: AxisSensors,
    noise: NoiseModel,
    /// The random motion of the rate-error metric.
    pub motion: RateSpectrum,
    /// Frequencies of the sine metrics, Hz.
    pub sine_hz: Vec<f64>,
    /// The loop of the LOS and phase-margin metrics (its platform is the true one).
    pub stabilize: Option<StabilizeConfig>,
    /// Phase margin of the crossover metric, deg.
    pub phase_margin_deg: f64,
    loop_cache: OnceLock<Option<LoopCache>>,
    grids: OnceLock<[Vec<GridPoint>; 2]>,
}

/// One point of the integration grid with the estimator-independent spectra.
#[derive(Clone, Copy, Debug)]
struct GridPoint {
    freq_hz: f64,
    /// Quadrature weight (Simpson in ln f, times f; the rectangle below the grid folded in).
    weight: f64,
    gyro_psd: f64,
    accel_psd: f64,
    motion_psd: f64,
    gyro_response: C64,
    /// `j2πf G_a`: rate to the angular-acceleration channel.
    accel_response: C64,
}

/// The filter-independent parts of the stabilization loop on the grid of its noise-jitter
/// integral (`crate::stabilize`'s: 6001 log-spaced points from `f_j/300` to Nyquist,
/// trapezoid), so that a search over filters costs one evaluation of the filter's paths per
/// point. [`Scenario::los_noise_jitter_urad`] equals the loop model's own prediction to
/// rounding (tested).
#[derive(Clone, Debug)]
struct LoopCache {
    points: Vec<LoopPoint>,
}

#[derive(Clone, Copy, Debug)]
struct LoopPoint {
    freq_hz: f64,
    plant: PlantPoint,
    gyro_psd: f64,
    accel_psd: f64,
    /// Controller × position loop × computation delay.
    command: C64,
    highpass: C64,
}

impl LoopCache {
    fn new(model: &AxisModel) -> Option<Self> {
        let ctrl = model.controller_at(1.0)?;
        let fs = model.sample_rate_hz();
        let f_lo = model.highpass_hz() / 300.0;
        let f_hi = 0.5 * fs;
        let n = 6000;
        let r = (f_hi / f_lo).ln();
        let points = (0..=n)
            .map(|i| {
                let f = f_lo * (r * i as f64 / n as f64).exp();
                let d = delay(f, fs);
                let pi = match model.position_gain_per_s {
                    Some(k) => C64::new(1.0, 0.0) + k / fs / (C64::new(1.0, 0.0) - d),
                    None => C64::new(1.0, 0.0),
                };
                LoopPoint {
                    freq_hz: f,
                    plant: model.plant(f),
                    gyro_psd: model.gyro_noise_psd(f),
                    accel_psd: model.accel_noise_psd(f),
                    command: ctrl.response(f).h * pi * d,
                    highpass: model.highpass.response(f).h,
                }
            })
            .collect();
        Some(Self { points })
    }

    /// The noise-driven jitter variance with `feedback` closing the loop, rad².
    fn noise_jitter_var(&self, est: &Estimator) -> f64 {
        let mut prev: Option<(f64, f64)> = None;
        let mut sum = 0.0;
        for p in &self.points {
            let (fg, fa) = est.paths(p.freq_hz);
            let loop_gain = p.command * (fg * p.plant.gyro + fa * p.plant.accel);
            let back = p.plant.angle * p.command / (C64::new(1.0, 0.0) + loop_gain) * p.highpass;
            let v = (back * fg).norm_sqr() * p.gyro_psd + (back * fa).norm_sqr() * p.accel_psd;
            if let Some((f0, v0)) = prev {
                sum += 0.5 * (v0 + v) * (p.freq_hz - f0);
            }
            prev = Some((p.freq_hz, v));
        }
        sum
    }
}

impl Scenario {
    /// The default scenario of `axis` on `platform`: M1, sines at 2 and 15 Hz (the paper's), the
    /// default stabilization loop with this platform, 45° phase margin.
    pub fn new(platform: &Platform, axis: Axis) -> Result<Self, OptimalError> {
        let sensors = AxisSensors::from_platform(platform, axis, true)?;
        let mut cfg = StabilizeConfig::paper_default();
        cfg.platform = platform.clone();
        cfg.axes = vec![axis];
        Ok(Self::with_sensors(sensors, Some(cfg)))
    }

    /// A scenario on given sensors (M1, 2 and 15 Hz, 45°).
    pub fn with_sensors(sensors: AxisSensors, stabilize: Option<StabilizeConfig>) -> Self {
        Self {
            noise: sensors.noise_model(),
            sensors,
            motion: RateSpectrum::m1(),
            sine_hz: vec![2.0, 15.0],
            stabilize,
            phase_margin_deg: 45.0,
            loop_cache: OnceLock::new(),
            grids: OnceLock::new(),
        }
    }

    /// The sampled noise of the sensors.
    pub fn noise(&self) -> &NoiseModel {
        &self.noise
    }

    fn nyquist_hz(&self) -> f64 {
        0.5 * self.sensors.sample_rate_hz
    }

    /// The fine and the coarse integration grids (module docs).
    fn grid(&self, coarse: bool) -> &[GridPoint] {
        let grids = self.grids.get_or_init(|| {
            let make = |intervals: usize| {
                let n = intervals;
                let (a, b) = (F_LOW_HZ.ln(), self.nyquist_hz().ln());
                let h = (b - a) / n as f64;
                (0..=n)
                    .map(|i| {
                        let f = (a + h * i as f64).exp();
                        let simpson = if i == 0 || i == n {
                            1.0
                        } else if i % 2 == 1 {
                            4.0
                        } else {
                            2.0
                        };
                        let mut weight = simpson * h / 3.0 * f;
                        if i == 0 {
                            weight += F_LOW_HZ;
                        }
                        let (gyro_psd, accel_psd) = self.noise.psd(f);
                        GridPoint {
                            freq_hz: f,
                            weight,
                            gyro_psd,
                            accel_psd,
                            motion_psd: self.motion.psd(f),
                            gyro_response: self.sensors.gyro_response_at(f),
                            accel_response: C64::new(0.0, TAU * f)
                                * self.sensors.accel_response_at(f),
                        }
                    })
                    .collect()
            };
            [make(INTERVALS), make(INTERVALS / 4)]
        });
        &grids[usize::from(coarse)]
    }

    /// `(noise, distortion)` variances of `est`, (rad/s)².
    fn variances(&self, est: &Estimator, coarse: bool) -> (f64, f64) {
        let lag_s = est.lag_samples as f64 / self.sensors.sample_rate_hz;
        let (mut noise, mut distortion) = (0.0, 0.0);
        for p in self.grid(coarse) {
            let (fg, fa) = est.paths(p.freq_hz);
            noise += p.weight * (fg.norm_sqr() * p.gyro_psd + fa.norm_sqr() * p.accel_psd);
            let d = (fg * p.gyro_response + fa * p.accel_response)
                * C64::from_polar(1.0, TAU * p.freq_hz * lag_s);
            distortion += p.weight * (d - 1.0).norm_sqr() * p.motion_psd;
        }
        (noise, distortion)
    }

    /// Output noise variance of `est`, (rad/s)².
    pub fn noise_variance(&self, est: &Estimator) -> f64 {
        self.variances(est, false).0
    }

    /// [`noise_variance`](Self::noise_variance) on a 4× coarser grid (for searches; 10⁻⁶
    /// relative on the default platform).
    pub(crate) fn noise_variance_coarse(&self, est: &Estimator) -> f64 {
        self.variances(est, true).0
    }

    /// Distortion variance of `est` under the motion spectrum, (rad/s)².
    pub fn distortion_variance(&self, est: &Estimator) -> f64 {
        self.variances(est, false).1
    }

    /// The loop of `est` on the scenario's axis.
    fn loop_model(&self, est: &Estimator) -> Result<Option<AxisModel>, OptimalError> {
        let Some(cfg) = &self.stabilize else {
            return Ok(None);
        };
        let Some(feedback) = est.feedback() else {
            return Ok(None);
        };
        let model = AxisModel::new(cfg, &cfg.platform, feedback.clone(), self.sensors.axis)
            .map_err(OptimalError::Stabilize)?;
        Ok(Some(model))
    }

    /// Noise-driven LOS jitter at the loop's nominal gain, µrad (`None` without a loop or for a
    /// smoother).
    pub fn los_noise_jitter_urad(&self, est: &Estimator) -> Result<Option<f64>, OptimalError> {
        if self.stabilize.is_none() || est.feedback().is_none() {
            return Ok(None);
        }
        let cache = match self.loop_cache.get() {
            Some(c) => c,
            None => {
                // The loop's plant from the accelerometers needs a filter that reads them.
                let Some(cfg) = &self.stabilize else {
                    return Ok(None);
                };
                let probe = if cfg.platform.accelerometers.is_empty() {
                    Estimator::raw(cfg.platform.sample_rate_hz)?
                } else {
                    Estimator::paper(&cfg.platform, self.sensors.axis)?
                };
                let model = self.loop_model(&probe)?;
                let c = model.and_then(|m| LoopCache::new(&m));
                self.loop_cache.get_or_init(|| c)
            }
        };
        Ok(cache.as_ref().map(|c| c.noise_jitter_var(est).sqrt() * 1e6))
    }

    /// The highest rate-loop crossover with at least the scenario's phase margin, Hz.
    pub fn crossover_at_margin_hz(&self, est: &Estimator) -> Result<Option<f64>, OptimalError> {
        let Some(model) = self.loop_model(est)? else {
            return Ok(None);
        };
        let grid = LoopGrid::new(&model);
        Ok(grid
            .max_scale_for_margin(&model, self.phase_margin_deg, 0.01, 100.0)
            .and_then(|g| grid.margins(&model, g))
            .map(|m| m.crossover_hz))
    }

    /// Every metric of `est`.
    pub fn evaluate(&self, est: &Estimator) -> Result<Metrics, OptimalError> {
        let (noise, distortion) = self.variances(est, false);
        let sines = self
            .sine_hz
            .iter()
            .map(|&f| {
                let d = est.rate_response(&self.sensors, f);
                SineError {
                    freq_hz: f,
                    amplitude_error: d.norm() - 1.0,
                    delay_s: -d.arg() / (TAU * f),
                    vector_error: (d - 1.0).norm(),
                }
            })
            .collect();
        Ok(Metrics {
            label: est.label.clone(),
            static_level_rad_s_rt_hz: (noise / self.nyquist_hz()).sqrt(),
            noise_rms_rad_s: noise.sqrt(),
            rate_error_rms_rad_s: (noise + distortion).sqrt(),
            distortion_rms_rad_s: distortion.sqrt(),
            sines,
            los_noise_jitter_urad: self.los_noise_jitter_urad(est)?,
            crossover_hz: self.crossover_at_margin_hz(est)?,
        })
    }
}

/// The error of an estimator on one sine.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SineError {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// `|D| − 1` (fraction; negative: the amplitude is short).
    pub amplitude_error: f64,
    /// Delay behind the true rate, `−arg D/(2πf)`, s (negative: ahead).
    pub delay_s: f64,
    /// `|D − 1|`, gain and phase error together (fraction).
    pub vector_error: f64,
}

/// The metrics of one estimator in one scenario (SI units).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// The estimator's label.
    pub label: String,
    /// Static noise as the paper reports it, RMS/√(fs/2), rad/s/√Hz.
    pub static_level_rad_s_rt_hz: f64,
    /// Static noise RMS, rad/s.
    pub noise_rms_rad_s: f64,
    /// RMS rate error under the motion spectrum (noise and distortion), rad/s.
    pub rate_error_rms_rad_s: f64,
    /// Its distortion part, rad/s.
    pub distortion_rms_rad_s: f64,
    /// Errors on the test sines.
    pub sines: Vec<SineError>,
    /// Noise-driven LOS jitter at the loop's nominal gain, µrad.
    pub los_noise_jitter_urad: Option<f64>,
    /// Highest crossover with the scenario's phase margin, Hz.
    pub crossover_hz: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimal::filter::{ModelFilter, Objective};

    #[test]
    fn loop_cache_equals_the_loop_models_prediction() {
        let p = Platform::paper_default();
        let sc = Scenario::new(&p, Axis::X).unwrap();
        let model = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
        for est in [
            Estimator::raw(p.sample_rate_hz).unwrap(),
            Estimator::paper(&p, Axis::X).unwrap(),
            model.estimator(),
        ] {
            let cached = sc.los_noise_jitter_urad(&est).unwrap().unwrap();
            let m = sc.loop_model(&est).unwrap().unwrap();
            let direct = m.noise_jitter_var(1.0).sqrt() * 1e6;
            assert!(
                (cached / direct - 1.0).abs() < 1e-12,
                "{}: {cached} vs {direct}",
                est.label
            );
        }
    }

    #[test]
    fn integrals_are_converged() {
        // The default grid against one 4× finer: the noise of the model filter.
        let p = Platform::paper_default();
        let sc = Scenario::new(&p, Axis::X).unwrap();
        let e = ModelFilter::for_objective(&sc, Objective::Rate, None)
            .unwrap()
            .estimator();
        let coarse = sc.noise_variance_coarse(&e);
        let fine = sc.noise_variance(&e);
        let finer = {
            let g = |f: f64| {
                let (fg, fa) = e.paths(f);
                let (sg, sa) = sc.noise().psd(f);
                fg.norm_sqr() * sg + fa.norm_sqr() * sa
            };
            g(F_LOW_HZ) * F_LOW_HZ + integrate_log(F_LOW_HZ, 400.0, 4 * INTERVALS, g)
        };
        assert!((fine / finer - 1.0).abs() < 1e-8, "{fine} vs {finer}");
        assert!((coarse / finer - 1.0).abs() < 1e-6, "{coarse} vs {finer}");
    }
}
