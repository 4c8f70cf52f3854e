//! Running the core's rate filters over whole records, configured from a platform.
//!
//! The bridge between a [`Platform`] (or explicit settings) and `gyroaid-core`: the Kalman
//! filter's `R` and `Q` from the sensor specifications, the angular acceleration of every
//! sample from the accelerometer columns (least squares over the array, centripetal term from
//! the gyros), and one [`RateFilterSpec`] that builds and runs any of the filters the tool
//! compares: raw gyro, Butterworth, PT1, the paper's Kalman filter (time-varying or steady) in
//! either reading of `R` and `Q`, and the bias-aware filter.

use gyroaid_core::accel::AccelArray;
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman};
use gyroaid_core::biquad::Sos;
use gyroaid_core::butterworth;
use gyroaid_core::filter::{PassThrough, RateFilter, SampleCounts};
use gyroaid_core::kalman::{ProcessNoise, RateKalman, RateKalmanConfig, SteadyStateRate};
use gyroaid_core::pt1::Pt1;
use gyroaid_core::{Axis, Response};
use serde::Serialize;

use crate::filter_kind::FilterKind;
use crate::platform::{FilterSettings, NoiseSource, Platform};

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

    /// The filter named by a platform's `[filter]` table for one axis's noise; `None` for the
    /// model filters ([`FilterKind::is_model`]), which are designed from the sensor models by
    /// [`crate::optimal`], not from `R` and `Q`.
    pub fn from_settings(
        settings: &FilterSettings,
        noise: &AxisNoise,
        sample_rate_hz: f64,
    ) -> Option<Self> {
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
        Some(match settings.kind {
            FilterKind::Optimal | FilterKind::Smoother => return None,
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
        })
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
            RateFilterSpec::Raw => {
                AxisFilter::Raw(PassThrough::new(sample_rate_hz).map_err(core_err("pass-through"))?)
            }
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

/// A built filter for one axis: one of the core's [`RateFilter`]s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisFilter {
    /// Pass-through.
    Raw(PassThrough<f64>),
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

/// Evaluates `$body` with `$f` bound to the [`RateFilter`] inside an [`AxisFilter`].
macro_rules! each_filter {
    ($filter:expr, $f:ident => $body:expr) => {
        match $filter {
            AxisFilter::Raw($f) => $body,
            AxisFilter::Butterworth($f) => $body,
            AxisFilter::Pt1($f) => $body,
            AxisFilter::Kalman($f) => $body,
            AxisFilter::SteadyKalman($f) => $body,
            AxisFilter::BiasAware($f) => $body,
        }
    };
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
    /// Acceleration samples that were missing (NaN; zero for filters that do not read it).
    pub missing_accel: u32,
    /// Final estimate of the acceleration bias (bias-aware filter), rad/s².
    pub final_bias_rad_s2: Option<f64>,
}

/// Runs `filter` over a record, started at the first finite gyro sample (no start-up
/// transient); returns the run and the final state.
fn run_through<F: RateFilter<f64>>(
    filter: &F,
    gyro_rad_s: &[f64],
    alpha_rad_s2: &[f64],
) -> (FilterRun, F::State) {
    let n = gyro_rad_s.len();
    let first = gyro_rad_s
        .iter()
        .copied()
        .find(|v| v.is_finite())
        .unwrap_or(0.0);
    let mut state = filter.start(first);
    let mut out = vec![0.0; n];
    filter.step_slice(&mut state, gyro_rad_s, alpha_rad_s2, &mut out);
    let nan_count = |x: &[f64]| x.iter().filter(|v| v.is_nan()).count() as u32;
    let counts = filter.counts(&state).unwrap_or_else(|| SampleCounts {
        missing_gyro: nan_count(gyro_rad_s),
        // Samples past the end of `alpha_rad_s2` were missing too.
        missing_accel: if filter.uses_acceleration() {
            let m = n.min(alpha_rad_s2.len());
            nan_count(&alpha_rad_s2[..m]) + (n - m) as u32
        } else {
            0
        },
        rejected: 0,
    });
    let run = FilterRun {
        rate_rad_s: out,
        rejected: counts.rejected,
        missing_gyro: counts.missing_gyro,
        missing_accel: counts.missing_accel,
        final_bias_rad_s2: None,
    };
    (run, state)
}

impl AxisFilter {
    /// Runs over a record, from the first finite gyro sample's steady state. `alpha_rad_s2`
    /// may be shorter (empty for filters that do not use it): the samples past its end are
    /// missing. Missing gyro samples (NaN) give NaN from the low-passes, and the Kalman filters
    /// predict through them.
    pub fn run(&self, gyro_rad_s: &[f64], alpha_rad_s2: &[f64]) -> FilterRun {
        if let AxisFilter::BiasAware(f) = self {
            let (mut run, state) = run_through(f, gyro_rad_s, alpha_rad_s2);
            run.final_bias_rad_s2 = Some(state.bias);
            return run;
        }
        each_filter!(self, f => run_through(f, gyro_rad_s, alpha_rad_s2).0)
    }

    /// Whether the filter reads the angular acceleration.
    pub fn uses_acceleration(&self) -> bool {
        each_filter!(self, f => f.uses_acceleration())
    }

    /// Response from the gyro input to the output at `freq_hz`.
    pub fn gyro_response(&self, freq_hz: f64) -> Response<f64> {
        each_filter!(self, f => f.gyro_response(freq_hz))
    }

    /// Response from the angular-acceleration input to the output at `freq_hz`, s (None for
    /// filters without that input).
    pub fn accel_response(&self, freq_hz: f64) -> Option<Response<f64>> {
        each_filter!(self, f => f.accel_response(freq_hz))
    }

    /// The steady-state gain of a Kalman filter (`[k_rate, k_bias]` for the bias-aware one,
    /// `[K, 0]` for the others).
    pub fn steady_gain(&self) -> Option<[f64; 2]> {
        let k_rate = each_filter!(self, f => f.steady_gain())?;
        let k_bias = match self {
            AxisFilter::BiasAware(f) => f.steady_state_gain()[1],
            _ => 0.0,
        };
        Some([k_rate, k_bias])
    }

    /// The crossover of a Kalman filter's rate gain,
    /// [`gyroaid_core::filter::crossover_hz`], Hz.
    pub fn crossover_hz(&self) -> Option<f64> {
        each_filter!(self, f => f.crossover_hz())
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

    fn specs() -> Vec<RateFilterSpec> {
        let (r, q) = (3.05e-6, 1.73e-3);
        vec![
            RateFilterSpec::Raw,
            RateFilterSpec::Butterworth {
                order: 2,
                cutoff_hz: 50.0,
            },
            RateFilterSpec::Pt1 { cutoff_hz: 50.0 },
            RateFilterSpec::Kalman {
                r,
                q,
                reading: Reading::Physical,
                gate: Some(9.0),
            },
            RateFilterSpec::SteadyKalman {
                r,
                q,
                reading: Reading::Physical,
            },
            RateFilterSpec::BiasAware {
                r,
                q,
                bias_q_per_step: 1e-9,
                gate: None,
            },
        ]
    }

    #[test]
    fn every_filter_starts_at_the_first_finite_sample() {
        // A record that opens with missing samples: every filter starts at the first finite
        // one's steady state, so a constant rate comes out unchanged, and the missing samples
        // are counted whichever filter ran (and whether or not it counts itself).
        let fs = 800.0;
        let rate = 0.25;
        let mut gyro = vec![rate; 2000];
        for k in [0, 1, 2, 900] {
            gyro[k] = f64::NAN;
        }
        let mut alpha = vec![0.0; 2000];
        alpha[5] = f64::NAN;
        for spec in specs() {
            let f = spec.build(fs).unwrap();
            let alpha = if spec.needs_acceleration() {
                &alpha[..1500] // the last 500 samples without acceleration
            } else {
                &[][..]
            };
            let run = f.run(&gyro, alpha);
            let label = spec.label();
            assert_eq!(run.rate_rad_s.len(), gyro.len(), "{label}");
            for (k, &y) in run.rate_rad_s.iter().enumerate() {
                let expect_nan = gyro[k].is_nan() && !spec.needs_acceleration();
                if k < 3 && spec.needs_acceleration() {
                    // The Kalman filters predict from the start value through the gap.
                    assert!((y - rate).abs() < 1e-12, "{label}, sample {k}: {y}");
                } else if expect_nan {
                    assert!(y.is_nan(), "{label}, sample {k}: {y}");
                } else {
                    assert!((y - rate).abs() < 1e-12, "{label}, sample {k}: {y}");
                }
            }
            assert_eq!(run.missing_gyro, 4, "{label}");
            let missing_accel = if spec.needs_acceleration() { 501 } else { 0 };
            assert_eq!(run.missing_accel, missing_accel, "{label}");
            assert_eq!(run.rejected, 0, "{label}");
            assert_eq!(
                run.final_bias_rad_s2.is_some(),
                matches!(spec, RateFilterSpec::BiasAware { .. }),
                "{label}"
            );
        }
    }

    #[test]
    fn crossover_is_the_core_one_for_every_kalman_filter() {
        let fs = 800.0;
        for spec in specs() {
            let f = spec.build(fs).unwrap();
            assert_eq!(f.uses_acceleration(), spec.needs_acceleration());
            match f.steady_gain() {
                Some([k, _]) => assert_eq!(
                    f.crossover_hz(),
                    Some(gyroaid_core::filter::crossover_hz(k, fs))
                ),
                None => assert_eq!(f.crossover_hz(), None),
            }
        }
        // The paper's numbers read literally: K = 0.0884, crossover 11.78 Hz (K·fs/2π would
        // say 11.26 Hz).
        let paper = RateFilterSpec::Kalman {
            r: NoiseSource::PAPER_R,
            q: NoiseSource::PAPER_Q,
            reading: Reading::PaperLiteral,
            gate: None,
        }
        .build(fs)
        .unwrap();
        let fc = paper.crossover_hz().unwrap();
        assert!((fc - 11.78).abs() < 0.005, "{fc}");
    }
}
