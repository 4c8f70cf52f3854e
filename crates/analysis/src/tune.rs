//! The Kalman filter's `R` and `Q` for a platform, measured on a static record.
//!
//! For each platform axis:
//!
//! - **R**, the variance of one gyro sample, is the variance of the gyro record after removing
//!   its least-squares straight line (the bias and a slow drift are not noise,
//!   [`levels::detrended`]). A second estimate comes from the Welch density `N` (periodic
//!   Hann, 50 % overlap, mean over 1 Hz … fs/4), `R = N² · fs/2`, which equals the first for
//!   white noise; a large difference says the noise is not white (a band-limited gyro, or
//!   motion in the record).
//! - **Q**, the variance of one sample of the measured angular acceleration, is the variance
//!   (after the same detrend) of the angular acceleration the array solver makes from the
//!   accelerometer records (centripetal term from the gyros,
//!   [`rate_filter::angular_acceleration`]). Without accelerometer records, `Q` comes from the
//!   specifications ([`QSource`]).
//! - From `R`, `Q` and `T = 1/fs`: the steady-state gain `K` of the scalar Riccati equation
//!   (`P⁻ = (q + √(q² + 4qR))/2`, `q = T²Q`, `K = P⁻/(P⁻ + R)`), the crossover
//!   `−ln(1 − K)/(2πT)` and the output's white-noise level
//!   `σ² = R K/(2 − K) + (1 − K)² T² Q / (1 − (1 − K)²)` as `σ/√(fs/2)` ([`steady`]).
//!
//! Every value is set beside the one the platform's specifications give. The result model
//! ([`Tuning`]) carries its units in its field names, in degrees as a user reads them.

use gyroaid_core::Axis;
use gyroaid_core::filter::crossover_hz;
use gyroaid_core::kalman::steady_state;
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG};
use serde::Serialize;

use crate::levels::{self, detrended, mean_square};
use crate::platform::Platform;
use crate::psd::{self, WelchConfig};
use crate::rate_filter::{self, RateFilterError};
use crate::reproduce::closed_form_sigma;

/// One gyro record: the platform axis it measures, the column it was read from, its rates.
#[derive(Clone, Copy, Debug)]
pub struct GyroRecord<'a> {
    /// The platform axis.
    pub axis: Axis,
    /// The column as named (for the result and messages).
    pub column: &'a str,
    /// The rates, rad/s (NaN: a missing sample).
    pub rate_rad_s: &'a [f64],
}

/// Where `Q` came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum QSource {
    /// Measured from the accelerometer records.
    Accelerometers,
    /// The platform's specifications (no accelerometer records).
    Specs,
}

impl std::fmt::Display for QSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            QSource::Accelerometers => "accelerometers",
            QSource::Specs => "specs",
        })
    }
}

/// What went wrong measuring `R` and `Q`.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The accelerometer array of the platform cannot be solved.
    #[error("platform `{platform}`: {source}")]
    Array {
        /// The platform's name.
        platform: String,
        /// What the solver said.
        source: RateFilterError,
    },
    /// A record too short for the Welch density.
    #[error(
        "{record}: too short for a noise density estimate at {sample_rate_hz} Hz ({samples} samples): {source}"
    )]
    TooShort {
        /// The record as named.
        record: String,
        /// Its sample rate, Hz.
        sample_rate_hz: f64,
        /// Finite samples.
        samples: usize,
        /// What the estimator said.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// `R` and `Q` of one axis, measured and from the specs, with what they give.
#[derive(Debug, Clone, Serialize)]
pub struct AxisTune {
    /// The axis.
    pub axis: Axis,
    /// The gyro column read.
    pub gyro_column: String,
    /// Mean of the gyro record (its bias), °/s.
    pub gyro_mean_deg_s: f64,
    /// `R` from the detrended variance, (°/s)².
    pub r_deg2_s2: f64,
    /// `R` from the Welch density, `N²·fs/2`, (°/s)².
    pub r_welch_deg2_s2: f64,
    /// The gyro's white density `N` over 1 Hz … fs/4, °/s/√Hz.
    pub gyro_density_deg_s_rt_hz: f64,
    /// `Q` (from the accelerometers, or the specs: see [`Tuning::q_source`]), (°/s²)².
    pub q_deg2_s4: f64,
    /// `R` from the platform's specifications at the record's rate, (°/s)².
    pub spec_r_deg2_s2: Option<f64>,
    /// `Q` from the specifications, (°/s²)².
    pub spec_q_deg2_s4: Option<f64>,
    /// Measured `R` over the spec `R`.
    pub r_ratio_to_spec: Option<f64>,
    /// Measured `Q` over the spec `Q`.
    pub q_ratio_to_spec: Option<f64>,
    /// Steady-state gain with the measured `R`, `Q`.
    pub steady_gain: f64,
    /// Crossover, Hz.
    pub crossover_hz: f64,
    /// The Kalman output's white-noise level `σ/√(fs/2)`, °/s/√Hz.
    pub predicted_level_deg_s_rt_hz: f64,
    /// Steady-state gain with the spec `R`, `Q`.
    pub spec_steady_gain: Option<f64>,
    /// Crossover with the spec values, Hz.
    pub spec_crossover_hz: Option<f64>,
}

/// One `R`, `Q` pair for the whole platform (the platform file has one): the mean over the
/// axes, with the gain and crossover it gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanTune {
    /// Mean `R`, (°/s)².
    pub r_deg2_s2: f64,
    /// Mean `Q`, (°/s²)².
    pub q_deg2_s4: f64,
    /// Steady-state gain with them.
    pub steady_gain: f64,
    /// Crossover, Hz.
    pub crossover_hz: f64,
}

/// The result of a tuning.
#[derive(Debug, Clone)]
pub struct Tuning {
    /// The record's sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Where `Q` came from.
    pub q_source: QSource,
    /// Per axis.
    pub axes: Vec<AxisTune>,
    /// The pair for the platform file.
    pub mean: MeanTune,
    /// Warnings (an axis that varies far more than its specified noise).
    pub notes: Vec<String>,
}

impl Tuning {
    /// The measured `R`, `Q` of every axis, SI, as the filters take them.
    pub fn noise(&self) -> Vec<rate_filter::AxisNoise> {
        let r2 = RAD_PER_DEG * RAD_PER_DEG;
        self.axes
            .iter()
            .map(|a| rate_filter::AxisNoise {
                axis: a.axis,
                r_rad2_s2: a.r_deg2_s2 * r2,
                q_rad2_s4: a.q_deg2_s4 * r2,
            })
            .collect()
    }
}

/// Steady gain, crossover (Hz) and output σ (rad/s) for physical `R` ((rad/s)²), `Q`
/// ((rad/s²)²) at `fs` Hz.
pub fn steady(r: f64, q: f64, fs: f64) -> (f64, f64, f64) {
    let t = 1.0 / fs;
    let (_, k) = steady_state(t * t * q, r);
    let fc = crossover_hz(k, fs);
    (k, fc, closed_form_sigma(r, q, k, t))
}

/// Welch density of `x` (rad/s) over 1 Hz … fs/4, rad/s/√Hz.
fn white_density(x: &[f64], fs: f64) -> Result<f64, Box<dyn std::error::Error + Send + Sync>> {
    let nperseg = ((fs * 4.0) as usize)
        .next_power_of_two()
        .min((x.len() / 4).next_power_of_two())
        .max(16)
        .min(x.len());
    let cfg = WelchConfig {
        nperseg: Some(nperseg),
        ..WelchConfig::default()
    };
    let spec = psd::welch(x, fs, &cfg, &crate::progress::NoProgress)?;
    let lo = (1.0f64).max(2.0 * spec.resolution_hz());
    Ok(levels::band_density(&spec, lo, fs / 4.0)?)
}

/// Measures `R` and `Q` of every axis of `platform` (at the record's sample rate) from the
/// static record `record` (its name for messages): the gyros, and the accelerometers (m/s²,
/// platform order) when there are records of all of them.
pub fn tune(
    record: &str,
    platform: &Platform,
    gyros: &[GyroRecord<'_>],
    accel_m_s2: Option<&[&[f64]]>,
) -> Result<Tuning, TuneError> {
    let fs = platform.sample_rate_hz;
    let spec = rate_filter::spec_noise(platform).ok();
    let gyro_cols: Vec<(Axis, &[f64])> = gyros.iter().map(|g| (g.axis, g.rate_rad_s)).collect();
    let alpha = accel_m_s2
        .map(|acc| rate_filter::angular_acceleration(platform, acc, &gyro_cols))
        .transpose()
        .map_err(|source| TuneError::Array {
            platform: platform.name.clone(),
            source,
        })?;

    let d2 = DEG_PER_RAD * DEG_PER_RAD;
    let mut notes = Vec::new();
    let mut axes = Vec::new();
    for g in gyros {
        let axis = g.axis;
        let resid = detrended(g.rate_rad_s);
        let r = mean_square(&resid);
        let finite: Vec<f64> = g
            .rate_rad_s
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        let mean = finite.iter().sum::<f64>() / finite.len().max(1) as f64;
        let density = white_density(&resid, fs).map_err(|source| TuneError::TooShort {
            record: record.to_string(),
            sample_rate_hz: fs,
            samples: resid.len(),
            source,
        })?;
        let spec_axis = spec
            .as_ref()
            .and_then(|s| s.iter().find(|n| n.axis == axis));
        let q = match &alpha {
            Some(alpha) => {
                let a = alpha
                    .iter()
                    .find(|(a, _)| *a == axis)
                    .map(|(_, v)| v.as_slice())
                    .unwrap_or(&[]);
                mean_square(&detrended(a))
            }
            None => spec_axis.map(|s| s.q_rad2_s4).unwrap_or(0.0),
        };
        let (k, fc, sigma) = steady(r, q, fs);
        let spec_kfc = spec_axis.map(|s| steady(s.r_rad2_s2, s.q_rad2_s4, fs));
        if let Some(s) = spec_axis
            && r > 10.0 * s.r_rad2_s2
        {
            notes.push(format!(
                "axis {axis}: the gyro varies {:.0} times more than its specified noise; is the log static?",
                r / s.r_rad2_s2
            ));
        }
        axes.push(AxisTune {
            axis,
            gyro_column: g.column.to_string(),
            gyro_mean_deg_s: mean * DEG_PER_RAD,
            r_deg2_s2: r * d2,
            r_welch_deg2_s2: density * density * fs / 2.0 * d2,
            gyro_density_deg_s_rt_hz: density * DEG_PER_RAD,
            q_deg2_s4: q * d2,
            spec_r_deg2_s2: spec_axis.map(|s| s.r_rad2_s2 * d2),
            spec_q_deg2_s4: spec_axis.map(|s| s.q_rad2_s4 * d2),
            r_ratio_to_spec: spec_axis.map(|s| r / s.r_rad2_s2),
            q_ratio_to_spec: spec_axis
                .filter(|s| s.q_rad2_s4 > 0.0)
                .map(|s| q / s.q_rad2_s4),
            steady_gain: k,
            crossover_hz: fc,
            predicted_level_deg_s_rt_hz: sigma / (fs / 2.0).sqrt() * DEG_PER_RAD,
            spec_steady_gain: spec_kfc.map(|v| v.0),
            spec_crossover_hz: spec_kfc.map(|v| v.1),
        });
    }
    let mean = mean_tune(&axes, fs);
    Ok(Tuning {
        sample_rate_hz: fs,
        q_source: if alpha.is_some() {
            QSource::Accelerometers
        } else {
            QSource::Specs
        },
        axes,
        mean,
        notes,
    })
}

/// The mean `R` and `Q` over the axes and the gain they give.
fn mean_tune(axes: &[AxisTune], fs: f64) -> MeanTune {
    let n = axes.len().max(1) as f64;
    let r = axes.iter().map(|a| a.r_deg2_s2).sum::<f64>() / n;
    let q = axes.iter().map(|a| a.q_deg2_s4).sum::<f64>() / n;
    let (k, fc, _) = steady(
        r * RAD_PER_DEG * RAD_PER_DEG,
        q * RAD_PER_DEG * RAD_PER_DEG,
        fs,
    );
    MeanTune {
        r_deg2_s2: r,
        q_deg2_s4: q,
        steady_gain: k,
        crossover_hz: fc,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_state_matches_the_design_note() {
        // The paper-literal numbers per step give K ≈ 0.088 (docs/filter-model.md). With
        // physical inputs chosen so that T²Q = 0.3 and R = 35, the same gain follows.
        let fs = 800.0;
        let (k, fc, _) = steady(35.0, 0.3 * fs * fs, fs);
        assert!((k - 0.0884).abs() < 5e-4, "{k}");
        assert!((fc - 11.8).abs() < 0.5, "{fc}");
    }
}
