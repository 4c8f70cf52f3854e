//! The analytic frequency response of rate filters — gain, phase, phase delay and group
//! delay at chosen frequencies — from the core's closed forms, as one result model.
//!
//! For the Kalman filters both inputs are reported: the gyro path (gyro → output) and the
//! acceleration path (angular acceleration → output), the latter as its contribution to the
//! response to a rate sine, `jω·H_α(f)` with ideal accelerometers (so the two paths add up to
//! the total). With sensor models, the response of the output to the true rate through them:
//! `G_g(f)·H_g(f) + G_a(f)·jω·H_α(f)` (`G` the first- or second-order sensor models of the
//! platform file).

use std::f64::consts::{PI, TAU};

use gyroaid_core::units::DEG_PER_RAD;
use num_complex::Complex64;
use serde::Serialize;

use crate::log_filter::FilterSettingsUsed;
use crate::optimal::metrics::Estimator;
use crate::optimal::model::AxisSensors;
use crate::platform::Response as SensorResponse;
use crate::rate_filter::{AxisFilter, RateFilterError, RateFilterSpec};

/// A filter to evaluate.
#[derive(Debug, Clone)]
pub struct ResponseFilter {
    /// The spec as the caller names it (`butterworth:2:50`).
    pub spec: String,
    /// Its parameters, SI.
    pub parameters: RateFilterSpec,
    /// Where its `R` and `Q` came from, in the caller's words (the Kalman filters).
    pub noise_source: Option<String>,
}

/// The sensors between the true rate and the filter.
#[derive(Debug, Clone, Copy)]
pub struct SensorModels {
    /// The gyro's bandwidth model.
    pub gyro: SensorResponse,
    /// The accelerometers' bandwidth model.
    pub accelerometer: SensorResponse,
}

/// A filter that does not build.
#[derive(Debug, thiserror::Error)]
pub enum ResponseError {
    /// The core refused a parameter.
    #[error("{spec:?} at {sample_rate_hz} Hz: {source}")]
    Build {
        /// The spec.
        spec: String,
        /// The sample rate, Hz.
        sample_rate_hz: f64,
        /// Why.
        source: RateFilterError,
    },
}

/// The responses of every filter.
#[derive(Debug, Clone, Serialize)]
pub struct Responses {
    /// Sample rate of the filters, Hz.
    pub sample_rate_hz: f64,
    /// The platform used for R, Q and the sensors (name), if any filter needed one.
    pub platform: Option<String>,
    /// One entry per filter.
    pub filters: Vec<FilterResponse>,
}

/// The responses of one filter.
#[derive(Debug, Clone, Serialize)]
pub struct FilterResponse {
    /// The spec as typed.
    pub spec: String,
    /// A label for tables and legends.
    pub label: String,
    /// The filter's parameters (SI; absent for the model filters, whose design is in
    /// `settings`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parameters: Option<RateFilterSpec>,
    /// A model filter's settings (objective, states, gains, lag).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settings: Option<FilterSettingsUsed>,
    /// Steady-state gain K of a Kalman filter (`[k_rate, k_bias]` for the bias-aware one).
    pub steady_gain: Option<[f64; 2]>,
    /// The Kalman filter's crossover `−ln(1 − K)·fs/(2π)`, Hz; a model filter's: where its
    /// gyro path falls to −3 dB.
    pub crossover_hz: Option<f64>,
    /// Where R and Q came from.
    pub noise_source: Option<String>,
    /// gyro, acceleration (Kalman filters), total (with --total).
    pub paths: Vec<PathResponse>,
}

/// The response along one path.
#[derive(Debug, Clone, Serialize)]
pub struct PathResponse {
    /// `gyro`, `acceleration` or `total`.
    pub path: &'static str,
    /// What the path is, in words.
    pub description: String,
    /// One point per frequency.
    pub points: Vec<ResponsePoint>,
}

/// The response at one frequency.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ResponsePoint {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// |H| (unitless: output rate per input rate).
    pub gain: f64,
    /// 20·log10 |H|, dB.
    pub gain_db: f64,
    /// Continuous phase, deg (negative: the output lags).
    pub phase_deg: f64,
    /// Phase delay −φ/(2πf), ms.
    pub phase_delay_ms: f64,
    /// Group delay −dφ/dω, ms.
    pub group_delay_ms: f64,
    /// Acceleration path only: |H_α| of the literal acceleration → rate response, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_gain_s: Option<f64>,
}

impl ResponsePoint {
    fn new(freq_hz: f64, h: Complex64, phase_rad: f64, group_delay_s: f64) -> Self {
        let gain = h.norm();
        ResponsePoint {
            freq_hz,
            gain,
            gain_db: 20.0 * gain.log10(),
            phase_deg: phase_rad * DEG_PER_RAD,
            phase_delay_ms: -phase_rad / (TAU * freq_hz) * 1e3,
            group_delay_ms: group_delay_s * 1e3,
            accel_gain_s: None,
        }
    }
}

/// The responses of every filter at every frequency (Hz, below the Nyquist frequency of
/// `sample_rate_hz`): the gyro path, the acceleration path of the Kalman filters, and with
/// `sensors` the total from the true rate. `platform` names the platform the parameters or the
/// sensors came from, if any.
pub fn responses(
    filters: &[ResponseFilter],
    sample_rate_hz: f64,
    freqs_hz: &[f64],
    sensors: Option<&SensorModels>,
    platform: Option<String>,
) -> Result<Responses, ResponseError> {
    let fs = sample_rate_hz;
    let mut out = Vec::new();
    for f in filters {
        let parameters = f.parameters;
        let filter = parameters
            .build(fs)
            .map_err(|source| ResponseError::Build {
                spec: f.spec.clone(),
                sample_rate_hz: fs,
                source,
            })?;
        let steady_gain = filter.steady_gain();
        let kalman = parameters.needs_acceleration();
        let mut paths = vec![PathResponse {
            path: "gyro",
            description: "gyro rate → output".into(),
            points: freqs_hz
                .iter()
                .map(|&f| {
                    let r = filter.gyro_response(f);
                    ResponsePoint::new(f, r.h, r.phase_rad, r.group_delay_s)
                })
                .collect(),
        }];
        if kalman {
            paths.push(PathResponse {
                path: "acceleration",
                description: "angular acceleration → output, as its part of the response to a rate sine (× jω, ideal accelerometers)".into(),
                points: freqs_hz
                    .iter()
                    .map(|&f| {
                        let r = filter
                            .accel_response(f)
                            .expect("a Kalman filter has an acceleration path");
                        let jw = Complex64::new(0.0, TAU * f);
                        let mut pt =
                            ResponsePoint::new(f, r.h * jw, r.phase_rad + PI / 2.0, r.group_delay_s);
                        pt.accel_gain_s = Some(r.gain);
                        pt
                    })
                    .collect(),
            });
        }
        if let Some(sensors) = sensors {
            let (gyro, acc) = (sensors.gyro, sensors.accelerometer);
            paths.push(PathResponse {
                path: "total",
                description: format!(
                    "true rate → output through the platform's sensors (gyro {}, accelerometers {})",
                    describe(&gyro),
                    describe(&acc)
                ),
                points: freqs_hz
                    .iter()
                    .map(|&f| {
                        let (h, phase) = total(&filter, kalman, &gyro, &acc, f);
                        let df = f * 1e-5;
                        let (_, lo) = total(&filter, kalman, &gyro, &acc, f - df);
                        let (_, hi) = total(&filter, kalman, &gyro, &acc, f + df);
                        let group_delay_s = -(hi - lo) / (TAU * 2.0 * df);
                        ResponsePoint::new(f, h, phase, group_delay_s)
                    })
                    .collect(),
            });
        }
        out.push(FilterResponse {
            spec: f.spec.clone(),
            label: parameters.label(),
            parameters: Some(parameters),
            settings: None,
            steady_gain,
            crossover_hz: filter.crossover_hz(),
            noise_source: f.noise_source.clone().filter(|_| kalman),
            paths,
        });
    }
    Ok(Responses {
        sample_rate_hz: fs,
        platform,
        filters: out,
    })
}

fn describe(r: &SensorResponse) -> String {
    match *r {
        SensorResponse::Ideal => "ideal".into(),
        SensorResponse::FirstOrder { bandwidth_hz } => format!("first-order {bandwidth_hz} Hz"),
        SensorResponse::SecondOrder {
            bandwidth_hz,
            damping,
        } => format!("second-order {bandwidth_hz} Hz, ζ = {damping}"),
    }
}

/// A sensor's continuous-time bandwidth model at `f` and its continuous phase (rad): the
/// simulator's own model (`platform::Response::complex_response`).
fn sensor(r: &SensorResponse, f: f64) -> (Complex64, f64) {
    r.complex_response(f)
}

/// The output's response to the true rate and its continuous phase: the gyro path's
/// continuous phase plus the principal argument of `1 + acceleration part / gyro part` (the
/// two parts are complementary, so that ratio never winds around zero).
fn total(
    filter: &AxisFilter,
    kalman: bool,
    gyro: &SensorResponse,
    acc: &SensorResponse,
    f: f64,
) -> (Complex64, f64) {
    let g = filter.gyro_response(f);
    let (gs, gs_phase) = sensor(gyro, f);
    let hg = g.h * gs;
    let phase_g = g.phase_rad + gs_phase;
    if !kalman {
        return (hg, phase_g);
    }
    let a = filter
        .accel_response(f)
        .expect("a Kalman filter has an acceleration path");
    let (as_, _) = sensor(acc, f);
    let ha = a.h * Complex64::new(0.0, TAU * f) * as_;
    let h = hg + ha;
    (h, phase_g + (h / hg).arg())
}

/// A model filter (or its smoother) to evaluate: the estimator, the sensors it was designed
/// for, and its settings.
#[derive(Debug, Clone)]
pub struct ModelResponseFilter {
    /// The spec as the caller names it (`optimal:rate`, `smoother:40`).
    pub spec: String,
    /// Label for tables and legends.
    pub label: String,
    /// The estimator (its lag, for a smoother, is removed from every path).
    pub estimator: Estimator,
    /// The sensors of its design: the total path runs through them.
    pub sensors: AxisSensors,
    /// Its settings.
    pub settings: FilterSettingsUsed,
    /// Its gyro-path −3 dB crossover, Hz (none on the gyro alone).
    pub crossover_hz: Option<f64>,
}

/// The responses of a model filter at every frequency: the gyro path, the acceleration path
/// (`× jω`, ideal accelerometers, as for the Kalman filters) when it fuses one, and always the
/// total from the true rate through the sensors of its design, `G_g H_g + G_a jω H_α`. A
/// smoother's lag is removed (its output is aligned with its input), so its delays are what is
/// left after the alignment. Phases are principal values per point, continuous for the model
/// filters at these frequencies (their gyro path never lags by half a turn); the group delay
/// is the central difference of the phase over ±10⁻⁵ f.
pub fn model_response(f: &ModelResponseFilter, freqs_hz: &[f64]) -> FilterResponse {
    let fs = f.sensors.sample_rate_hz;
    let lag_s = f.estimator.lag_samples() as f64 / fs;
    let aligned = |freq: f64| {
        let (g, a) = f.estimator.paths(freq);
        let w = Complex64::from_polar(1.0, TAU * freq * lag_s);
        (g * w, a * w)
    };
    let point = |freq: f64, h: &dyn Fn(f64) -> Complex64| {
        let v = h(freq);
        let df = freq * 1e-5;
        let (lo, hi) = (h(freq - df), h(freq + df));
        let group_delay_s = -((hi / lo).arg()) / (TAU * 2.0 * df);
        ResponsePoint::new(freq, v, v.arg(), group_delay_s)
    };
    let gyro = |freq: f64| aligned(freq).0;
    let accel = |freq: f64| aligned(freq).1 * Complex64::new(0.0, TAU * freq);
    let total = |freq: f64| {
        let (g, a) = aligned(freq);
        g * f.sensors.gyro_response_at(freq)
            + a * Complex64::new(0.0, TAU * freq) * f.sensors.accel_response_at(freq)
    };
    let mut paths = vec![PathResponse {
        path: "gyro",
        description: "gyro rate → output".into(),
        points: freqs_hz.iter().map(|&q| point(q, &gyro)).collect(),
    }];
    if f.sensors.has_accel() {
        paths.push(PathResponse {
            path: "acceleration",
            description: "angular acceleration → output, as its part of the response to a rate sine (× jω, ideal accelerometers)".into(),
            points: freqs_hz
                .iter()
                .map(|&q| {
                    let mut pt = point(q, &accel);
                    pt.accel_gain_s = Some(aligned(q).1.norm());
                    pt
                })
                .collect(),
        });
    }
    paths.push(PathResponse {
        path: "total",
        description: "true rate → output through the sensor models of the filter's design (the platform's bandwidths)".into(),
        points: freqs_hz.iter().map(|&q| point(q, &total)).collect(),
    });
    FilterResponse {
        spec: f.spec.clone(),
        label: f.label.clone(),
        parameters: None,
        settings: Some(f.settings.clone()),
        steady_gain: f
            .settings
            .rate_gains
            .as_ref()
            .map(|g| [g[0], g.get(1).copied().unwrap_or(0.0)]),
        crossover_hz: f.crossover_hz,
        noise_source: Some("the platform's sensor models (noise densities, bandwidths)".into()),
        paths,
    }
}
