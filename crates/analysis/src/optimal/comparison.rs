//! Every filter against the optimum: the metrics of [`super::metrics`] for the raw gyro, the
//! Butterworth, the paper's filter, the model filter for each objective, its smoothers and the
//! causal optimum, each beside the optimum's value as a ratio ("×1.04 of the optimum"), and the
//! robustness of the model filter and the paper's to bandwidths mis-stated by ±20 %. What
//! `gyroaid reproduce` prints and writes (`optimal.json`).

use std::sync::Arc;

use gyroaid_core::Axis;
use serde::Serialize;

use super::OptimalError;
use super::filter::{ModelFilter, Objective};
use super::metrics::{Estimator, Metrics, Scenario};
use super::optimum::rate_optimum;
use super::robust::{RobustnessCase, bandwidth_robustness};
use super::smoother::FixedLagSmoother;
use crate::platform::Platform;

/// One estimator of the comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComparisonRow {
    /// Its metrics (SI).
    pub metrics: Metrics,
    /// Whether it is causal (a smoother is not: it is no candidate for the loop).
    pub causal: bool,
    /// Rate error under M1 over the causal optimum's.
    pub rate_error_vs_optimum: f64,
    /// Static level over the causal optimum's.
    pub static_level_vs_optimum: f64,
    /// LOS noise jitter over the causal optimum's (causal estimators).
    pub los_jitter_vs_optimum: Option<f64>,
    /// 45° crossover over the causal optimum's.
    pub crossover_vs_optimum: Option<f64>,
}

/// The comparison on one axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// The axis.
    pub axis: Axis,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// The rows, the causal optimum last.
    pub rows: Vec<ComparisonRow>,
    /// The model filter (`rate`) and the paper's with the gyro's and the accelerometers'
    /// bandwidths ×0.8, ×1, ×1.2 of the stated ones (nine cases).
    pub robustness: Vec<RobustnessCase>,
}

/// Smoother lags of the comparison, ms.
pub const COMPARISON_LAGS_MS: [f64; 2] = [20.0, 40.0];

/// The comparison on `axis` of `platform` (its default scenario: M1, sines at 2 and 15 Hz, the
/// default loop with this platform, 45° phase margin).
pub fn compare_to_optimum(platform: &Platform, axis: Axis) -> Result<Comparison, OptimalError> {
    let sc = Scenario::new(platform, axis)?;
    let fs = platform.sample_rate_hz;
    let mut estimators: Vec<(Estimator, bool)> = vec![
        (Estimator::raw(fs)?, true),
        (
            Estimator::butterworth(2, 50.0_f64.min(0.25 * fs), fs)?,
            true,
        ),
        (Estimator::paper(platform, axis)?, true),
    ];
    let rate = ModelFilter::for_objective(&sc, Objective::Rate, None)?;
    estimators.push((rate.estimator(), true));
    for o in [Objective::Noise, Objective::Los] {
        estimators.push((ModelFilter::for_objective(&sc, o, None)?.estimator(), true));
    }
    for lag_ms in COMPARISON_LAGS_MS {
        let lag = (lag_ms * 1e-3 * fs).round() as usize;
        estimators.push((
            Estimator::smoother(
                format!("smoother of `rate`, {lag_ms} ms"),
                Arc::new(FixedLagSmoother::new(&rate, lag)?),
                fs,
            ),
            false,
        ));
    }
    let optimum = rate_optimum(&sc)?;
    let mut opt_est = optimum.filter.estimator();
    opt_est.label = format!("causal optimum for M1 ({} states)", optimum.filter.states());
    estimators.push((opt_est, true));
    let metrics: Vec<(Metrics, bool)> = estimators
        .iter()
        .map(|(e, causal)| Ok((sc.evaluate(e)?, *causal)))
        .collect::<Result<_, OptimalError>>()?;
    let best = metrics
        .last()
        .map(|(m, _)| m.clone())
        .ok_or(OptimalError::OutOfRange {
            parameter: "estimators",
            value: 0.0,
            allowed: "at least the optimum".into(),
        })?;
    let ratio = |a: Option<f64>, b: Option<f64>| a.zip(b).map(|(a, b)| a / b);
    let rows = metrics
        .into_iter()
        .map(|(m, causal)| ComparisonRow {
            rate_error_vs_optimum: m.rate_error_rms_rad_s / best.rate_error_rms_rad_s,
            static_level_vs_optimum: m.static_level_rad_s_rt_hz / best.static_level_rad_s_rt_hz,
            los_jitter_vs_optimum: ratio(m.los_noise_jitter_urad, best.los_noise_jitter_urad),
            crossover_vs_optimum: ratio(m.crossover_hz, best.crossover_hz),
            causal,
            metrics: m,
        })
        .collect();
    Ok(Comparison {
        axis,
        sample_rate_hz: fs,
        rows,
        robustness: bandwidth_robustness(platform, axis, Objective::Rate, &[0.8, 1.0, 1.2])?,
    })
}
