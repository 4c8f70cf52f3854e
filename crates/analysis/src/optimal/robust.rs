//! Robustness: the model filter designed on the stated bandwidths, measured on sensors whose
//! real bandwidths differ.

use gyroaid_core::Axis;
use serde::Serialize;

use super::OptimalError;
use super::filter::{ModelFilter, Objective};
use super::metrics::{Estimator, Scenario};
use super::model::AxisSensors;
use crate::platform::Platform;

/// One case of [`bandwidth_robustness`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RobustnessCase {
    /// Real gyro bandwidth / stated.
    pub gyro_bandwidth_ratio: f64,
    /// Real accelerometer bandwidth / stated.
    pub accel_bandwidth_ratio: f64,
    /// RMS rate error under M1 of the model filter designed on the stated bandwidths, rad/s.
    pub model_rate_error_rms_rad_s: f64,
    /// The same for the paper's filter (which assumes no bandwidths), rad/s.
    pub paper_rate_error_rms_rad_s: f64,
    /// The model filter's static level, rad/s/√Hz.
    pub model_static_level_rad_s_rt_hz: f64,
}

/// The model filter for `objective` designed on `platform`'s stated sensors of `axis`, and the
/// paper's filter, measured (rate error under M1, static level) on sensors whose real
/// bandwidths are the stated ones times each pair of `ratios` (gyro, accelerometers).
pub fn bandwidth_robustness(
    platform: &Platform,
    axis: Axis,
    objective: Objective,
    ratios: &[f64],
) -> Result<Vec<RobustnessCase>, OptimalError> {
    for &r in ratios {
        if !(r.is_finite() && r > 0.0) {
            return Err(OptimalError::OutOfRange {
                parameter: "ratios",
                value: r,
                allowed: "> 0".into(),
            });
        }
    }
    let nominal = Scenario::new(platform, axis)?;
    let filter = ModelFilter::for_objective(&nominal, objective, None)?.estimator();
    let paper = Estimator::paper(platform, axis)?;
    let stated = AxisSensors::from_platform(platform, axis, true)?;
    let mut out = Vec::new();
    for &g in ratios {
        for &a in ratios {
            let real = Scenario::with_sensors(stated.with_bandwidth_scale(g, a), None);
            let (mn, md) = (
                real.noise_variance(&filter),
                real.distortion_variance(&filter),
            );
            let (pn, pd) = (
                real.noise_variance(&paper),
                real.distortion_variance(&paper),
            );
            out.push(RobustnessCase {
                gyro_bandwidth_ratio: g,
                accel_bandwidth_ratio: a,
                model_rate_error_rms_rad_s: (mn + md).sqrt(),
                paper_rate_error_rms_rad_s: (pn + pd).sqrt(),
                model_static_level_rad_s_rt_hz: (mn / (0.5 * platform.sample_rate_hz)).sqrt(),
            });
        }
    }
    Ok(out)
}
