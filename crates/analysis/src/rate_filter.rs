//! Running the core's rate filters over whole records, configured from a platform.
//!
//! The bridge between a [`Platform`] (or explicit settings) and `gyroaid-core`: the Kalman
//! filter's `R` and `Q` from the sensor specifications, the angular acceleration of every
//! sample from the accelerometer columns (least squares over the array, centripetal term from
//! the gyros), and one [`RateFilterSpec`] that builds and runs any of the filters the tool
//! compares: raw gyro, Butterworth, PT1, the paper's Kalman filter (time-varying or steady) in
//! either reading of `R` and `Q`, and the bias-aware filter.

use gyroaid_core::Axis;
use gyroaid_core::accel::AccelArray;
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman, Sym2};
use gyroaid_core::biquad::Sos;
use gyroaid_core::butterworth;
use gyroaid_core::kalman::{
    ProcessNoise, RateKalman, RateKalmanConfig, SteadyRateState, SteadyStateRate,
};
use gyroaid_core::pt1::{Pt1, Pt1State};
use gyroaid_core::{FrequencyResponse, Response};
use serde::Serialize;

use crate::platform::{FilterKind, FilterSettings, NoiseSource, Platform};

/// Largest accelerometer array the tool solves (8 triads of the MIMU4444 array are 24).
pub const MAX_ACCELEROMETERS: usize = 32;

/// What went wrong configuring or running a filter.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RateFilterError {
    /// The core refused a parameter (its message names it).
    #[error("{context}: {source}")]
    Core {
        /// Which filter or solver was being set up.
        context: String,
        /// The core's error.
        source: gyroaid_core::Error,
    },
    /// The platform has no gyro on an axis that needs one.
    #[error("the platform has no gyro on the {0} axis")]
    NoGyro(Axis),
    /// The platform has no accelerometers but the filter needs angular acceleration.
    #[error("the {0} filter needs angular acceleration, and the platform has no accelerometers")]
    NoAccelerometers(&'static str),
    /// Too many accelerometers for the array solver.
    #[error("the platform has {0} accelerometers; at most {MAX_ACCELEROMETERS} are supported")]
    TooManyAccelerometers(usize),
    /// Columns of different lengths.
    #[error("column `{name}` has {got} samples, expected {expected}")]
    Length {
        /// The column.
        name: String,
        /// Samples expected.
        expected: usize,
        /// Samples given.
        got: usize,
    },
}

fn core_err(context: &str) -> impl FnOnce(gyroaid_core::Error) -> RateFilterError + '_ {
    move |source| RateFilterError::Core {
        context: context.to_string(),
        source,
    }
}

/// The Kalman filter's noise inputs for one axis, SI.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AxisNoise {
    /// The axis.
    pub axis: Axis,
    /// `R`: variance of one gyro sample, (rad/s)².
    pub r_rad2_s2: f64,
    /// `Q`: variance of one sample of the measured angular acceleration, (rad/s²)².
    pub q_rad2_s4: f64,
}

/// The accelerometer array of a platform, solving for its axes.
pub fn platform_array(
    platform: &Platform,
) -> Result<AccelArray<f64, MAX_ACCELEROMETERS>, RateFilterError> {
    if platform.accelerometers.is_empty() {
        return Err(RateFilterError::NoAccelerometers("Kalman"));
    }
    if platform.accelerometers.len() > MAX_ACCELEROMETERS {
        return Err(RateFilterError::TooManyAccelerometers(
            platform.accelerometers.len(),
        ));
    }
    AccelArray::new(&platform.accel_mounts(), &platform.axes)
        .map_err(core_err("accelerometer array"))
}

/// `R` and `Q` for every axis of `platform` from its sensor specifications: `R` the gyro's
/// per-sample white-noise variance, `Q` the variance of the array's least-squares angular
/// acceleration for the accelerometers' per-sample variances (`(σ1² + σ2²)/L²` for a pair).
pub fn spec_noise(platform: &Platform) -> Result<Vec<AxisNoise>, RateFilterError> {
    let fs = platform.sample_rate_hz;
    let array = platform_array(platform)?;
    let var: Vec<f64> = platform
        .accelerometers
        .iter()
        .map(|a| a.noise_variance_m2_s4(fs))
        .collect();
    let q = array
        .angular_accel_variance(&var)
        .map_err(core_err("accelerometer noise"))?;
    platform
        .axes
        .iter()
        .map(|&axis| {
            let g = platform
                .gyro_on(axis)
                .ok_or(RateFilterError::NoGyro(axis))?;
            Ok(AxisNoise {
                axis,
                r_rad2_s2: g.white_noise_variance_rad2_s2(fs),
                q_rad2_s4: q[axis.index()],
            })
        })
        .collect()
}

/// Angular acceleration of every sample about each of `axes`, rad/s², from the accelerometer
/// columns (m/s², in platform order) and the gyro rates for the centripetal term (rad/s, one
/// column per platform axis; axes without a gyro count as zero rate). A sample with any NaN
/// reading is NaN (the filters treat it as missing).
pub fn angular_acceleration(
    platform: &Platform,
    accel_m_s2: &[&[f64]],
    gyro_rad_s: &[(Axis, &[f64])],
) -> Result<Vec<(Axis, Vec<f64>)>, RateFilterError> {
    let array = platform_array(platform)?;
    let n = accel_m_s2.first().map(|c| c.len()).unwrap_or(0);
    for (i, c) in accel_m_s2.iter().enumerate() {
        if c.len() != n {
            return Err(RateFilterError::Length {
                name: platform
                    .accelerometers
                    .get(i)
                    .map(|a| a.column.clone())
                    .unwrap_or_default(),
                expected: n,
                got: c.len(),
            });
        }
    }
    for (axis, c) in gyro_rad_s {
        if c.len() != n {
            return Err(RateFilterError::Length {
                name: format!("gyro {axis}"),
                expected: n,
                got: c.len(),
            });
        }
    }
    let mut out: Vec<(Axis, Vec<f64>)> = platform.axes.iter().map(|&a| (a, vec![0.0; n])).collect();
    let mut readings = vec![0.0; accel_m_s2.len()];
    for k in 0..n {
        for (r, c) in readings.iter_mut().zip(accel_m_s2) {
            *r = c[k];
        }
        let mut omega = [0.0; 3];
        for (axis, c) in gyro_rad_s {
            let w = c[k];
            omega[axis.index()] = if w.is_finite() { w } else { 0.0 };
        }
        let sol = array
            .solve(&readings, omega)
            .map_err(core_err("accelerometer array"))?;
        for (axis, col) in out.iter_mut() {
            col[k] = sol.angular_accel_rad_s2[axis.index()];
        }
    }
    Ok(out)
}

/// Which reading of the paper's `R` and `Q` a Kalman filter uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Reading {
    /// Physical units, process noise `T²·Q` per step.
    Physical,
    /// The paper's printed `R = 35`, `Q = 0.3` taken per step with `Γ = 1`.
    PaperLiteral,
}

/// A filter to run on one axis, with every parameter it needs (SI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum RateFilterSpec {
    /// The gyro as it is.
    Raw,
    /// A Butterworth low-pass on the gyro.
    Butterworth {
        /// Order, 1–8.
        order: usize,
        /// Cutoff, Hz.
        cutoff_hz: f64,
    },
    /// A PT1 low-pass on the gyro.
    Pt1 {
        /// Cutoff, Hz.
        cutoff_hz: f64,
    },
    /// The paper's Kalman filter, time-varying (starting from the steady-state variance).
    Kalman {
        /// `R`, (rad/s)² (or raw units in the paper-literal reading).
        r: f64,
        /// `Q`, (rad/s²)² (or raw units per step).
        q: f64,
        /// Reading of `R`, `Q`.
        reading: Reading,
        /// Innovation gate, chi-square threshold (None: off).
        gate: Option<f64>,
    },
    /// The paper's Kalman filter at its steady-state gain (one multiply-add per sample).
    SteadyKalman {
        /// `R`.
        r: f64,
        /// `Q`.
        q: f64,
        /// Reading of `R`, `Q`.
        reading: Reading,
    },
    /// The bias-aware two-state filter.
    BiasAware {
        /// `R`, (rad/s)².
        r: f64,
        /// `Q`, (rad/s²)².
        q: f64,
        /// Bias random walk per step, (rad/s²)².
        bias_q_per_step: f64,
        /// Innovation gate, chi-square threshold (None: off).
        gate: Option<f64>,
    },
}

impl RateFilterSpec {
    /// Short label for tables and legends.
    pub fn label(&self) -> String {
        match *self {
            RateFilterSpec::Raw => "raw gyro".into(),
            RateFilterSpec::Butterworth { order, cutoff_hz } => {
                format!("Butterworth {cutoff_hz} Hz, order {order}")
            }
            RateFilterSpec::Pt1 { cutoff_hz } => format!("PT1 {cutoff_hz} Hz"),
            RateFilterSpec::Kalman { reading, .. }
            | RateFilterSpec::SteadyKalman { reading, .. } => match reading {
                Reading::Physical => "Kalman".into(),
                Reading::PaperLiteral => "Kalman (paper-literal R, Q)".into(),
            },
            RateFilterSpec::BiasAware { .. } => "bias-aware Kalman".into(),
        }
    }

    /// Whether the filter takes angular acceleration.
    pub fn needs_acceleration(&self) -> bool {
        matches!(
            self,
            RateFilterSpec::Kalman { .. }
                | RateFilterSpec::SteadyKalman { .. }
                | RateFilterSpec::BiasAware { .. }
        )
    }

    /// The filter named by a platform's `[filter]` table for one axis's noise.
    pub fn from_settings(
        settings: &FilterSettings,
        noise: &AxisNoise,
        sample_rate_hz: f64,
    ) -> Self {
        let (r, q, reading) = match settings.noise {
            NoiseSource::Specs => (noise.r_rad2_s2, noise.q_rad2_s4, Reading::Physical),
            NoiseSource::Explicit {
                r_rad2_s2,
                q_rad2_s4,
            } => (r_rad2_s2, q_rad2_s4, Reading::Physical),
            NoiseSource::PaperLiteral => (
                NoiseSource::PAPER_R,
                NoiseSource::PAPER_Q,
                Reading::PaperLiteral,
            ),
        };
        let gate = settings.innovation_gate_sigma.map(|s| s * s);
        let t = 1.0 / sample_rate_hz;
        match settings.kind {
            FilterKind::None => RateFilterSpec::Raw,
            FilterKind::Butterworth => RateFilterSpec::Butterworth {
                order: settings.butterworth_order as usize,
                cutoff_hz: settings.butterworth_cutoff_hz,
            },
            FilterKind::Pt1 => RateFilterSpec::Pt1 {
                cutoff_hz: settings.pt1_cutoff_hz,
            },
            FilterKind::Kalman => RateFilterSpec::Kalman {
                r,
                q,
                reading,
                gate,
            },
            FilterKind::BiasAware => RateFilterSpec::BiasAware {
                r,
                q,
                // A random walk of σ (rad/s²)/√s adds σ²·T per step.
                bias_q_per_step: settings.bias_random_walk_rad_s2_rt_s.powi(2) * t,
                gate,
            },
        }
    }

    /// Builds the filter for `sample_rate_hz`.
    pub fn build(&self, sample_rate_hz: f64) -> Result<AxisFilter, RateFilterError> {
        let t = 1.0 / sample_rate_hz;
        let kalman_config =
            |r: f64, q: f64, reading: Reading, gate: Option<f64>| RateKalmanConfig {
                sample_period_s: t,
                r,
                q,
                process_noise: match reading {
                    Reading::Physical => ProcessNoise::Physical,
                    Reading::PaperLiteral => ProcessNoise::PaperLiteral,
                },
                innovation_gate: gate,
                missing_accel_q: None,
            };
        Ok(match *self {
            RateFilterSpec::Raw => AxisFilter::Raw { sample_rate_hz },
            RateFilterSpec::Butterworth { order, cutoff_hz } => AxisFilter::Butterworth(
                butterworth::lowpass(order, cutoff_hz, sample_rate_hz)
                    .map_err(core_err("Butterworth filter"))?,
            ),
            RateFilterSpec::Pt1 { cutoff_hz } => AxisFilter::Pt1(
                Pt1::new(cutoff_hz, sample_rate_hz).map_err(core_err("PT1 filter"))?,
            ),
            RateFilterSpec::Kalman {
                r,
                q,
                reading,
                gate,
            } => AxisFilter::Kalman(
                RateKalman::new(kalman_config(r, q, reading, gate))
                    .map_err(core_err("Kalman filter"))?,
            ),
            RateFilterSpec::SteadyKalman { r, q, reading } => AxisFilter::SteadyKalman(
                SteadyStateRate::new(kalman_config(r, q, reading, None))
                    .map_err(core_err("Kalman filter"))?,
            ),
            RateFilterSpec::BiasAware {
                r,
                q,
                bias_q_per_step,
                gate,
            } => AxisFilter::BiasAware(
                BiasAwareKalman::new(BiasAwareConfig {
                    rate: kalman_config(r, q, Reading::Physical, gate),
                    bias_q_per_step,
                })
                .map_err(core_err("bias-aware filter"))?,
            ),
        })
    }
}

/// A built filter for one axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisFilter {
    /// Pass-through.
    Raw {
        /// Sample rate, Hz.
        sample_rate_hz: f64,
    },
    /// Butterworth cascade.
    Butterworth(Sos<f64>),
    /// PT1.
    Pt1(Pt1<f64>),
    /// Time-varying Kalman filter.
    Kalman(RateKalman<f64>),
    /// Steady-state Kalman filter.
    SteadyKalman(SteadyStateRate<f64>),
    /// Bias-aware filter.
    BiasAware(BiasAwareKalman<f64>),
}

/// The output of a filter over a record and what it counted.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterRun {
    /// Filtered rate, rad/s.
    #[serde(skip)]
    pub rate_rad_s: Vec<f64>,
    /// Gyro samples rejected by the innovation gate.
    pub rejected: u32,
    /// Gyro samples that were missing (NaN).
    pub missing_gyro: u32,
    /// Acceleration samples that were missing (NaN).
    pub missing_accel: u32,
    /// Final estimate of the acceleration bias (bias-aware filter), rad/s².
    pub final_bias_rad_s2: Option<f64>,
}

impl AxisFilter {
    /// Runs over a record. `alpha_rad_s2` may be empty for filters that do not use it; missing
    /// gyro samples (NaN) pass through the low-passes as NaN, and the Kalman filters predict.
    pub fn run(&self, gyro_rad_s: &[f64], alpha_rad_s2: &[f64]) -> FilterRun {
        let n = gyro_rad_s.len();
        let mut out = vec![0.0; n];
        let mut run = FilterRun {
            rate_rad_s: Vec::new(),
            rejected: 0,
            missing_gyro: 0,
            missing_accel: 0,
            final_bias_rad_s2: None,
        };
        let alpha = |k: usize| alpha_rad_s2.get(k).copied().unwrap_or(f64::NAN);
        match self {
            AxisFilter::Raw { .. } => out.copy_from_slice(gyro_rad_s),
            AxisFilter::Butterworth(sos) => {
                // Start at the first finite value's steady state: no start-up transient.
                let first = gyro_rad_s
                    .iter()
                    .copied()
                    .find(|v| v.is_finite())
                    .unwrap_or(0.0);
                let mut s = sos.steady_state(first);
                for (o, &z) in out.iter_mut().zip(gyro_rad_s) {
                    *o = if z.is_finite() {
                        sos.process(&mut s, z)
                    } else {
                        f64::NAN
                    };
                }
            }
            AxisFilter::Pt1(f) => {
                let first = gyro_rad_s
                    .iter()
                    .copied()
                    .find(|v| v.is_finite())
                    .unwrap_or(0.0);
                let mut s = Pt1State { y: first };
                for (o, &z) in out.iter_mut().zip(gyro_rad_s) {
                    *o = if z.is_finite() {
                        f.process(&mut s, z)
                    } else {
                        f64::NAN
                    };
                }
            }
            AxisFilter::Kalman(kf) => {
                let first = gyro_rad_s
                    .iter()
                    .copied()
                    .find(|v| v.is_finite())
                    .unwrap_or(0.0);
                let mut s = kf.steady_state_start(first);
                for (k, o) in out.iter_mut().enumerate() {
                    *o = kf.step(&mut s, gyro_rad_s[k], alpha(k));
                }
                run.rejected = s.rejected;
                run.missing_gyro = s.missing_gyro;
                run.missing_accel = s.missing_accel;
            }
            AxisFilter::SteadyKalman(f) => {
                let first = gyro_rad_s
                    .iter()
                    .copied()
                    .find(|v| v.is_finite())
                    .unwrap_or(0.0);
                let mut s = SteadyRateState { x: first };
                if alpha_rad_s2.len() == n {
                    f.process_slice(&mut s, gyro_rad_s, alpha_rad_s2, &mut out);
                } else {
                    for (k, o) in out.iter_mut().enumerate() {
                        *o = f.step(&mut s, gyro_rad_s[k], alpha(k));
                    }
                }
                run.missing_gyro = gyro_rad_s.iter().filter(|v| v.is_nan()).count() as u32;
                run.missing_accel = (0..n).filter(|&k| alpha(k).is_nan()).count() as u32;
            }
            AxisFilter::BiasAware(kf) => {
                let first = gyro_rad_s
                    .iter()
                    .copied()
                    .find(|v| v.is_finite())
                    .unwrap_or(0.0);
                let prior = kf.steady_state_prior();
                let mut s = kf.state(
                    first,
                    0.0,
                    Sym2 {
                        p00: prior.p00,
                        p01: prior.p01,
                        // Unknown bias at the start: a generous prior (1 rad/s²)².
                        p11: prior.p11.max(1.0),
                    },
                );
                for (k, o) in out.iter_mut().enumerate() {
                    *o = kf.step(&mut s, gyro_rad_s[k], alpha(k));
                }
                run.rejected = s.rejected;
                run.missing_gyro = s.missing_gyro;
                run.missing_accel = s.missing_accel;
                run.final_bias_rad_s2 = Some(s.bias);
            }
        }
        run.rate_rad_s = out;
        run
    }

    /// Response from the gyro input to the output at `freq_hz`.
    pub fn gyro_response(&self, freq_hz: f64) -> Response<f64> {
        match self {
            AxisFilter::Raw { .. } => Response {
                freq_hz,
                h: num_complex::Complex::new(1.0, 0.0),
                gain: 1.0,
                phase_rad: 0.0,
                phase_delay_s: 0.0,
                group_delay_s: 0.0,
            },
            AxisFilter::Butterworth(s) => s.response(freq_hz),
            AxisFilter::Pt1(f) => f.response(freq_hz),
            AxisFilter::Kalman(k) => k.gyro_path_response(freq_hz),
            AxisFilter::SteadyKalman(k) => k.gyro_path_response(freq_hz),
            AxisFilter::BiasAware(k) => k.gyro_path_response(freq_hz),
        }
    }

    /// Response from the angular-acceleration input to the output at `freq_hz`, s (None for
    /// filters without that input).
    pub fn accel_response(&self, freq_hz: f64) -> Option<Response<f64>> {
        match self {
            AxisFilter::Kalman(k) => Some(k.accel_path_response(freq_hz)),
            AxisFilter::SteadyKalman(k) => Some(k.accel_path_response(freq_hz)),
            AxisFilter::BiasAware(k) => Some(k.accel_path_response(freq_hz)),
            _ => None,
        }
    }

    /// The steady-state gain of a Kalman filter (`[k_rate, k_bias]` for the bias-aware one).
    pub fn steady_gain(&self) -> Option<[f64; 2]> {
        match self {
            AxisFilter::Kalman(k) => Some([k.steady_state_gain(), 0.0]),
            AxisFilter::SteadyKalman(k) => Some([k.gain(), 0.0]),
            AxisFilter::BiasAware(k) => Some(k.steady_state_gain()),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_platform_noise_matches_design_note() {
        // docs/design.md §1/§2: R = N²·fs/2 with N = 0.005 °/s/√Hz; Q = (σ1² + σ2²)/L² for the pair.
        let p = Platform::paper_default();
        let noise = spec_noise(&p).unwrap();
        assert_eq!(noise.len(), 2);
        let n = 0.005 * gyroaid_core::units::RAD_PER_DEG;
        let fs = p.sample_rate_hz;
        for a in &noise {
            let r_expected = p.gyro_on(a.axis).unwrap().white_noise_variance_rad2_s2(fs);
            assert!((a.r_rad2_s2 / r_expected - 1.0).abs() < 1e-12);
            // The platform's gyro noise is the paper's density over the Nyquist band or its own
            // noise bandwidth; it is within a factor of 2 of N²·fs/2 either way.
            let ratio = a.r_rad2_s2 / (n * n * fs / 2.0);
            assert!(ratio > 0.05 && ratio <= 1.0 + 1e-12, "{ratio}");
            let var: Vec<f64> = p
                .accelerometers
                .iter()
                .map(|acc| acc.noise_variance_m2_s4(fs))
                .collect();
            let pair = (var[0] + var[1]) / 0.01;
            assert!(
                (a.q_rad2_s4 / pair - 1.0).abs() < 1e-9,
                "{} vs {pair}",
                a.q_rad2_s4
            );
        }
    }
}
