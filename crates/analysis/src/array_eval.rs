//! Leave-one-out evaluation of the rate filters on a gyro array with an accelerometer array.
//!
//! A board with several gyros per axis (an IMU array) gives a reference nobody filtered: for
//! gyro unit `i`, the mean of the other units' gyros on the same axis. Its noise is the other
//! gyros' noise averaged (`σ/√(n−1)` for equal gyros), independent of unit `i`'s. The
//! evaluation runs the raw gyro, the paper's Kalman filter and the bias-aware filter on unit
//! `i` with the angular acceleration of the whole accelerometer array (least squares with the
//! centripetal term from the mean of all gyros, [`crate::rate_filter::angular_acceleration`]),
//! and measures the error against the reference, in still and in moving segments separately.
//!
//! # Units, segments and exclusions
//!
//! * A *gyro unit* is the k-th `[[gyro]]` of every axis, in file order (the platform file of an
//!   IMU array lists `gx1, gy1, gz1, gx2, …`, so unit k is IMU k).
//! * Readings are first corrected by the platform's biases and scale-factor errors (a
//!   calibrated platform file from [`crate::calibrate`]).
//! * Rows flagged by the log, or with any sensor within `saturation_margin` of its full scale,
//!   widened by `guard_samples`, are excluded: their gyro and acceleration samples are given to
//!   the filters as missing (NaN; the Kalman filters predict through them), and no metric uses
//!   them.
//! * Still segments come from [`crate::calibrate::detect_still`]; every other non-excluded
//!   sample is *moving*. Still segments alternate between *tuning* (even positions: 0, 2, …)
//!   and *held-out* (odd positions); a single segment is split in halves.
//!
//! # Automatic tuning and the guard against making things worse
//!
//! On the tuning segments, `R` is the pooled per-sample variance of unit `i`'s gyro about
//! each segment's mean and `Q` the pooled per-sample variance of the measured angular
//! acceleration (both the physical reading: process noise `T²Q` per step). The formula value
//! `Q = Σ_j M_j² σ_j²` of the array solver for the measured accelerometer noise (`2σ_a²/L²` for
//! one pair) is reported beside it. If neither fused filter has a smaller error RMS than the
//! raw gyro on the held-out still segments, or if the better one has a larger error than the
//! raw gyro on the moving samples (which tuning never sees either), the automatic choice falls
//! back to the raw gyro (`K = 1`) and says so; otherwise it takes the fused filter with the
//! smaller held-out still error. So the automatic output is never worse than the raw gyro on
//! any data the tuning did not use.
//!
//! # Measures
//!
//! Error RMS against the reference; the paper's noise level of the error, `RMS/√(fs/2)`
//! (one-sided flat density with the same variance); in still segments also the output's own
//! noise (pooled standard deviation about each segment's mean) and its level.

use gyroaid_core::Axis;
use gyroaid_core::bias::BiasAwareConfig;
use gyroaid_core::filter::crossover_hz;
use gyroaid_core::kalman::steady_state;
use serde::Serialize;

use crate::calibrate::{
    ArrayRecord, CalibrationError, Segment, StillConfig, corrected, detect_still, exclusion_flags,
    pooled_std,
};
use crate::platform::Platform;
use crate::rate_filter::{
    RateFilterError, RateFilterSpec, Reading, angular_acceleration, platform_array,
};

/// What went wrong in an evaluation.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ArrayEvalError {
    /// The record does not fit the platform, or a still-detection setting is bad.
    #[error(transparent)]
    Record(#[from] CalibrationError),
    /// Building the array solver or a filter failed.
    #[error(transparent)]
    Filter(#[from] RateFilterError),
    /// Fewer than two gyro units: there is no leave-one-out reference.
    #[error(
        "the platform has {0} gyro unit(s) (k-th gyro of every axis); leave-one-out needs at least 2"
    )]
    TooFewUnits(usize),
    /// A unit index out of range.
    #[error("gyro unit {unit} does not exist: the platform has units 1 … {count}")]
    NoSuchUnit {
        /// The 1-based unit asked for.
        unit: usize,
        /// Units available.
        count: usize,
    },
    /// No still segment: nothing to tune on.
    #[error(
        "no still segment of at least {min_duration_s} s in the record: nothing to tune R and Q on"
    )]
    NoStillSegment {
        /// The minimum duration used, s.
        min_duration_s: f64,
    },
    /// A configuration value is out of range.
    #[error("`{name}` = {value} is out of range: {allowed}")]
    Config {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
}

/// Settings of [`evaluate`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EvalConfig {
    /// Still-segment detection.
    pub still: StillConfig,
    /// Rows with a sensor at this fraction of its full scale are excluded (0.98: ±1960 °/s of
    /// a ±2000 °/s gyro).
    pub saturation_margin: f64,
    /// Samples excluded on each side of an excluded row.
    pub guard_samples: usize,
    /// Bias-aware filter: the acceleration bias may wander by this much, rad/s² …
    pub bias_drift_rad_s2: f64,
    /// … over this time, s (`q_b = σ² T / time`, [`BiasAwareConfig::bias_q_for_drift`]).
    pub bias_drift_time_s: f64,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            still: StillConfig::default(),
            saturation_margin: 0.98,
            guard_samples: 2,
            bias_drift_rad_s2: 1.0,
            bias_drift_time_s: 10.0,
        }
    }
}

/// The gyros of one unit: the k-th gyro of every axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GyroUnit {
    /// Name for reports: `"1"`, `"2"`, … (1-based).
    pub name: String,
    /// Index of the unit's gyro on x, y and z in platform order (None: the axis has fewer
    /// gyros than this unit's number).
    pub gyros: [Option<usize>; 3],
}

/// The gyro units of a platform (see the module docs).
pub fn gyro_units(platform: &Platform) -> Vec<GyroUnit> {
    let per_axis: Vec<Vec<usize>> = Axis::ALL
        .iter()
        .map(|&a| {
            platform
                .gyros
                .iter()
                .enumerate()
                .filter(|(_, g)| g.axis == a)
                .map(|(i, _)| i)
                .collect()
        })
        .collect();
    let count = per_axis.iter().map(Vec::len).max().unwrap_or(0);
    (0..count)
        .map(|k| GyroUnit {
            name: (k + 1).to_string(),
            gyros: std::array::from_fn(|a| per_axis[a].get(k).copied()),
        })
        .collect()
}

/// Error statistics of one filter output on one class of samples.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Samples used.
    pub samples: usize,
    /// RMS of output − reference, rad/s.
    pub error_rms_rad_s: f64,
    /// Mean of output − reference, rad/s.
    pub error_mean_rad_s: f64,
    /// The paper's noise level of the error, `RMS/√(fs/2)`, rad/s/√Hz.
    pub error_level_rad_s_rt_hz: f64,
    /// Still segments only: pooled standard deviation of the output about each segment's
    /// mean, rad/s (NaN for moving samples).
    pub output_noise_std_rad_s: f64,
    /// Its noise level, `std/√(fs/2)`, rad/s/√Hz.
    pub output_noise_level_rad_s_rt_hz: f64,
}

/// One filter's results on one axis of one unit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterResult {
    /// Label (`"raw gyro"`, `"Kalman"`, `"bias-aware Kalman"`, `"automatic"`).
    pub filter: String,
    /// Steady-state gain `K` (None for the raw gyro).
    pub steady_gain: Option<f64>,
    /// On the tuning still segments.
    pub still_tuning: Metrics,
    /// On the held-out still segments (the decision is made here).
    pub still_held_out: Metrics,
    /// On all still segments.
    pub still: Metrics,
    /// On the moving samples.
    pub moving: Metrics,
    /// Final acceleration-bias estimate of the bias-aware filter, rad/s².
    pub final_bias_rad_s2: Option<f64>,
}

/// The tuning of one axis and the physics behind the gain.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tuning {
    /// `R`: per-sample variance of the gyro in the tuning segments, (rad/s)².
    pub r_rad2_s2: f64,
    /// `Q`: per-sample variance of the measured angular acceleration there, (rad/s²)².
    pub q_rad2_s4: f64,
    /// `Q` from the array solver's formula and the measured accelerometer noise, (rad/s²)².
    pub q_formula_rad2_s4: f64,
    /// Mean angular acceleration in the tuning segments (a bias: the board is still), rad/s².
    pub alpha_bias_rad_s2: f64,
    /// Process noise per step, `T²Q`, (rad/s)².
    pub q_per_step_rad2_s2: f64,
    /// Steady-state gain `K` of the paper's filter for these `R`, `Q`.
    pub steady_gain: f64,
    /// Complementary-filter crossover, `−ln(1 − K)/(2πT)`, Hz (∞ for K = 1).
    pub crossover_hz: f64,
    /// Predicted error standard deviation of the steady filter relative to the raw gyro's,
    /// `√((1 − K)P⁻ / R)`.
    pub predicted_noise_ratio: f64,
    /// One step of integrated acceleration noise, `T·√Q`, rad/s (compare with `√R`).
    pub alpha_step_rad_s: f64,
    /// The steady offset the acceleration bias causes in the paper's filter, `T·b/K`, rad/s.
    pub predicted_bias_offset_rad_s: f64,
    /// Baseline of one accelerometer pair with the same noise as the array's solution:
    /// `L = σ_a √(2/Q_formula)`, with σ_a the median accelerometer noise, m.
    pub equivalent_pair_baseline_m: f64,
    /// Pair baseline that would give the paper's gain `K = 0.1` at this rate and accelerometer
    /// noise, m.
    pub baseline_for_gain_0_1_m: f64,
}

/// The evaluation of one axis of one unit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisEval {
    /// The axis.
    pub axis: Axis,
    /// The gyro's name.
    pub gyro: String,
    /// The tuning.
    pub tuning: Tuning,
    /// Raw, Kalman, bias-aware and the automatic choice, in that order.
    pub filters: Vec<FilterResult>,
    /// The automatic choice: `"raw gyro"`, `"Kalman"` or `"bias-aware Kalman"`.
    pub chosen: String,
    /// Whether the automatic choice fell back to the raw gyro.
    pub fallback: bool,
    /// Why, in one sentence with the numbers.
    pub decision: String,
    /// Output series for plots and CSV: reference, raw, Kalman, bias-aware, automatic, rad/s.
    #[serde(skip)]
    pub series: Vec<(String, Vec<f64>)>,
}

/// The evaluation of one unit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UnitEval {
    /// The unit's name (1-based number).
    pub unit: String,
    /// One entry per platform axis the unit has a gyro on.
    pub axes: Vec<AxisEval>,
}

/// The whole evaluation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ArrayEvaluation {
    /// The settings.
    pub config: EvalConfig,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Samples in the record.
    pub samples: usize,
    /// Rows the log flagged.
    pub flagged_by_log: usize,
    /// Rows excluded (flagged, saturated, non-finite, and their guards).
    pub excluded: usize,
    /// Still segments (sample indices).
    pub still_segments: Vec<Segment>,
    /// Still samples used for tuning.
    pub tuning_samples: usize,
    /// Still samples held out.
    pub held_out_samples: usize,
    /// Moving samples (not still, not excluded).
    pub moving_samples: usize,
    /// Number of gyro units in the platform.
    pub unit_count: usize,
    /// Median per-sample accelerometer noise in the tuning segments, m/s².
    pub accel_noise_median_m_s2: f64,
    /// Angular acceleration of every sample about x, y, z, rad/s² (NaN where excluded).
    #[serde(skip)]
    pub alpha_rad_s2: [Vec<f64>; 3],
    /// Which samples are excluded.
    #[serde(skip)]
    pub excluded_rows: Vec<bool>,
    /// The evaluated units.
    pub units: Vec<UnitEval>,
}

fn metrics(out: &[f64], reference: &[f64], segments: &[Segment], fs: f64) -> Metrics {
    let (mut ss, mut s, mut m) = (0.0, 0.0, 0usize);
    for seg in segments {
        for k in seg.start..seg.end {
            let e = out[k] - reference[k];
            if e.is_finite() {
                ss += e * e;
                s += e;
                m += 1;
            }
        }
    }
    let rms = if m == 0 {
        f64::NAN
    } else {
        (ss / m as f64).sqrt()
    };
    let half_band = (0.5 * fs).sqrt();
    Metrics {
        samples: m,
        error_rms_rad_s: rms,
        error_mean_rad_s: if m == 0 { f64::NAN } else { s / m as f64 },
        error_level_rad_s_rt_hz: rms / half_band,
        output_noise_std_rad_s: f64::NAN,
        output_noise_level_rad_s_rt_hz: f64::NAN,
    }
}

fn still_metrics(out: &[f64], reference: &[f64], segments: &[Segment], fs: f64) -> Metrics {
    let mut m = metrics(out, reference, segments, fs);
    m.output_noise_std_rad_s = pooled_std(out, segments);
    m.output_noise_level_rad_s_rt_hz = m.output_noise_std_rad_s / (0.5 * fs).sqrt();
    m
}

/// Runs of `true` in `mask` as segments.
fn runs(mask: &[bool]) -> Vec<Segment> {
    let mut out = Vec::new();
    let mut k = 0;
    while k < mask.len() {
        if mask[k] {
            let start = k;
            while k < mask.len() && mask[k] {
                k += 1;
            }
            out.push(Segment { start, end: k });
        } else {
            k += 1;
        }
    }
    out
}

/// Median of the finite values (NaN when there are none).
fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    crate::psd::median(&mut v)
}

/// Evaluates the units `units` (0-based; empty: all) of a platform on a record (see the module
/// docs). The record holds raw readings; the platform's calibration is applied here.
pub fn evaluate(
    platform: &Platform,
    record: &ArrayRecord,
    units: &[usize],
    config: &EvalConfig,
) -> Result<ArrayEvaluation, ArrayEvalError> {
    record.check(platform)?;
    for (name, v) in [
        ("saturation_margin", config.saturation_margin),
        ("bias_drift_rad_s2", config.bias_drift_rad_s2),
        ("bias_drift_time_s", config.bias_drift_time_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(ArrayEvalError::Config {
                name,
                value: v,
                allowed: "a positive, finite value",
            });
        }
    }
    let all_units = gyro_units(platform);
    if all_units.len() < 2 {
        return Err(ArrayEvalError::TooFewUnits(all_units.len()));
    }
    for &u in units {
        if u >= all_units.len() {
            return Err(ArrayEvalError::NoSuchUnit {
                unit: u + 1,
                count: all_units.len(),
            });
        }
    }
    let selected: Vec<usize> = if units.is_empty() {
        (0..all_units.len()).collect()
    } else {
        units.to_vec()
    };
    let fs = record.sample_rate_hz;
    let t = 1.0 / fs;
    let n = record.len();

    let rec = corrected(platform, record);
    let excluded = exclusion_flags(
        platform,
        &rec,
        config.saturation_margin,
        config.guard_samples,
    );
    let still_segments = detect_still(&rec, &excluded, &config.still)?;
    if still_segments.is_empty() {
        return Err(ArrayEvalError::NoStillSegment {
            min_duration_s: config.still.min_duration_s,
        });
    }
    let (tuning, held_out): (Vec<Segment>, Vec<Segment>) = if still_segments.len() == 1 {
        let s = still_segments[0];
        let mid = s.start + s.len() / 2;
        (
            vec![Segment {
                start: s.start,
                end: mid,
            }],
            vec![Segment {
                start: mid,
                end: s.end,
            }],
        )
    } else {
        let mut a = Vec::new();
        let mut b = Vec::new();
        for (i, s) in still_segments.iter().enumerate() {
            if i % 2 == 0 { a.push(*s) } else { b.push(*s) }
        }
        (a, b)
    };
    let mut still_mask = vec![false; n];
    for s in &still_segments {
        still_mask[s.start..s.end]
            .iter_mut()
            .for_each(|m| *m = true);
    }
    let moving_mask: Vec<bool> = (0..n).map(|k| !still_mask[k] && !excluded[k]).collect();
    let moving = runs(&moving_mask);

    // Excluded rows become missing samples.
    let masked = |c: &[f64]| -> Vec<f64> {
        c.iter()
            .zip(&excluded)
            .map(|(&v, &x)| if x { f64::NAN } else { v })
            .collect()
    };
    let gyro: Vec<Vec<f64>> = rec.gyro_rad_s.iter().map(|c| masked(c)).collect();
    let accel: Vec<Vec<f64>> = rec.accel_m_s2.iter().map(|c| masked(c)).collect();

    // Mean of all gyros per axis, for the centripetal term.
    let axis_gyros: Vec<Vec<usize>> = Axis::ALL
        .iter()
        .map(|&a| {
            all_units
                .iter()
                .filter_map(|u| u.gyros[a.index()])
                .collect()
        })
        .collect();
    let mean_of = |idx: &[usize]| -> Vec<f64> {
        (0..n)
            .map(|k| {
                if idx.is_empty() {
                    return 0.0;
                }
                idx.iter().map(|&i| gyro[i][k]).sum::<f64>() / idx.len() as f64
            })
            .collect()
    };
    let mean_gyro: Vec<(Axis, Vec<f64>)> = Axis::ALL
        .iter()
        .filter(|a| !axis_gyros[a.index()].is_empty())
        .map(|&a| (a, mean_of(&axis_gyros[a.index()])))
        .collect();
    let accel_refs: Vec<&[f64]> = accel.iter().map(Vec::as_slice).collect();
    let gyro_refs: Vec<(Axis, &[f64])> =
        mean_gyro.iter().map(|(a, c)| (*a, c.as_slice())).collect();
    let alpha_axes = angular_acceleration(platform, &accel_refs, &gyro_refs)?;
    let mut alpha: [Vec<f64>; 3] = [vec![f64::NAN; n], vec![f64::NAN; n], vec![f64::NAN; n]];
    for (a, col) in alpha_axes {
        alpha[a.index()] = col;
    }

    // Accelerometer noise and the array formula for Q.
    let accel_std: Vec<f64> = accel.iter().map(|c| pooled_std(c, &tuning)).collect();
    let accel_noise_median = median(accel_std.clone());
    let var: Vec<f64> = accel_std
        .iter()
        .map(|s| if s.is_finite() { s * s } else { 0.0 })
        .collect();
    let q_formula = platform_array(platform)?
        .angular_accel_variance(&var)
        .map_err(|source| RateFilterError::Core {
            context: "accelerometer noise".into(),
            source,
        })?;

    let count = |segs: &[Segment]| segs.iter().map(Segment::len).sum::<usize>();
    let bias_q =
        BiasAwareConfig::bias_q_for_drift(config.bias_drift_rad_s2, config.bias_drift_time_s, t);

    let mut out_units = Vec::new();
    for &ui in &selected {
        let unit = &all_units[ui];
        let mut axes = Vec::new();
        for &axis in &platform.axes {
            let Some(gi) = unit.gyros[axis.index()] else {
                continue;
            };
            let others: Vec<usize> = axis_gyros[axis.index()]
                .iter()
                .copied()
                .filter(|&j| j != gi)
                .collect();
            if others.is_empty() {
                continue;
            }
            let reference = mean_of(&others);
            let z = &gyro[gi];
            let a = &alpha[axis.index()];

            let r = pooled_std(z, &tuning).powi(2);
            let q = pooled_std(a, &tuning).powi(2);
            let alpha_bias = {
                let (mut s, mut m) = (0.0, 0usize);
                for seg in &tuning {
                    for &v in &a[seg.start..seg.end] {
                        if v.is_finite() {
                            s += v;
                            m += 1;
                        }
                    }
                }
                s / m.max(1) as f64
            };
            if !(r > 0.0 && q > 0.0 && r.is_finite() && q.is_finite()) {
                return Err(ArrayEvalError::Config {
                    name: "tuning segment noise",
                    value: if r > 0.0 { q } else { r },
                    allowed: "R and Q measured on the still segments must be positive (a constant signal has no noise to tune on)",
                });
            }
            let q_step = t * t * q;
            let (p_prior, k) = steady_state(q_step, r);
            let crossover = crossover_hz(k, fs);
            let qf = q_formula[axis.index()];
            let equivalent_l = accel_noise_median * (2.0 / qf).sqrt();
            // K = 0.1 needs q = K²R/(1 − K) per step; Q ∝ 1/L².
            let q_target = 0.01 * r / 0.9 / (t * t);
            let tuning_info = Tuning {
                r_rad2_s2: r,
                q_rad2_s4: q,
                q_formula_rad2_s4: qf,
                alpha_bias_rad_s2: alpha_bias,
                q_per_step_rad2_s2: q_step,
                steady_gain: k,
                crossover_hz: crossover,
                predicted_noise_ratio: ((1.0 - k) * p_prior / r).sqrt(),
                alpha_step_rad_s: t * q.sqrt(),
                predicted_bias_offset_rad_s: t * alpha_bias / k,
                equivalent_pair_baseline_m: equivalent_l,
                baseline_for_gain_0_1_m: equivalent_l * (qf / q_target).sqrt(),
            };

            let specs = [
                RateFilterSpec::Raw,
                RateFilterSpec::Kalman {
                    r,
                    q,
                    reading: Reading::Physical,
                    gate: None,
                },
                RateFilterSpec::BiasAware {
                    r,
                    q,
                    bias_q_per_step: bias_q,
                    gate: None,
                },
            ];
            let mut results = Vec::new();
            let mut series = vec![("reference".to_string(), reference.clone())];
            for spec in specs {
                let f = spec.build(fs)?;
                let run = f.run(z, a);
                let gain = f.steady_gain().map(|g| g[0]);
                results.push(FilterResult {
                    filter: spec.label(),
                    steady_gain: gain,
                    still_tuning: still_metrics(&run.rate_rad_s, &reference, &tuning, fs),
                    still_held_out: still_metrics(&run.rate_rad_s, &reference, &held_out, fs),
                    still: still_metrics(&run.rate_rad_s, &reference, &still_segments, fs),
                    moving: metrics(&run.rate_rad_s, &reference, &moving, fs),
                    final_bias_rad_s2: run.final_bias_rad_s2,
                });
                series.push((spec.label(), run.rate_rad_s));
            }
            let raw_err = results[0].still_held_out.error_rms_rad_s;
            let raw_moving = results[0].moving.error_rms_rad_s;
            let deg = gyroaid_core::units::DEG_PER_RAD;
            // Held-out data only: the odd still segments and the moving samples (tuning used
            // the even still segments alone). A fused filter must beat raw on the former and
            // not lose to it on the latter.
            let passes = |f: &FilterResult| {
                f.still_held_out.error_rms_rad_s < raw_err
                    && (f.moving.samples == 0 || f.moving.error_rms_rad_s <= raw_moving)
            };
            let best = (1..results.len())
                .filter(|&i| results[i].still_held_out.error_rms_rad_s.is_finite())
                .min_by(|&i, &j| {
                    results[i]
                        .still_held_out
                        .error_rms_rad_s
                        .total_cmp(&results[j].still_held_out.error_rms_rad_s)
                });
            let describe = |f: &FilterResult| {
                format!(
                    "{}: held-out still {:.4} °/s, moving {:.3} °/s, against raw {:.4} and {:.3} °/s",
                    f.filter,
                    f.still_held_out.error_rms_rad_s * deg,
                    f.moving.error_rms_rad_s * deg,
                    raw_err * deg,
                    raw_moving * deg
                )
            };
            let (choice, fallback, decision) = match best {
                Some(b) if passes(&results[b]) => {
                    (b, false, format!("kept {}", describe(&results[b])))
                }
                Some(b) => {
                    let why = if results[b].still_held_out.error_rms_rad_s >= raw_err {
                        "not better than raw on held-out still data"
                    } else {
                        "better on held-out still data but worse than raw in motion"
                    };
                    (
                        0,
                        true,
                        format!(
                            "fell back to the raw gyro (K = 1), the best fused filter being {why} ({})",
                            describe(&results[b])
                        ),
                    )
                }
                None => (
                    0,
                    true,
                    "fell back to the raw gyro (K = 1): no fused output on the held-out segments"
                        .to_string(),
                ),
            };
            let mut auto = results[choice].clone();
            auto.filter = "automatic".into();
            let chosen = results[choice].filter.clone();
            let auto_series = series[choice + 1].1.clone();
            results.push(auto);
            series.push(("automatic".into(), auto_series));
            axes.push(AxisEval {
                axis,
                gyro: platform.gyros[gi].name.clone(),
                tuning: tuning_info,
                filters: results,
                chosen,
                fallback,
                decision,
                series,
            });
        }
        out_units.push(UnitEval {
            unit: unit.name.clone(),
            axes,
        });
    }
    Ok(ArrayEvaluation {
        config: *config,
        sample_rate_hz: fs,
        samples: n,
        flagged_by_log: record.flagged.iter().filter(|&&f| f).count(),
        excluded: excluded.iter().filter(|&&x| x).count(),
        still_segments,
        tuning_samples: count(&tuning),
        held_out_samples: count(&held_out),
        moving_samples: count(&moving),
        unit_count: all_units.len(),
        accel_noise_median_m_s2: accel_noise_median,
        alpha_rad_s2: alpha,
        excluded_rows: excluded,
        units: out_units,
    })
}
