//! From the validated model back to the file form, in file units: what `gyroaid calibrate`
//! writes, and the inverse of [`super::validate`] up to 12 significant digits.

use gyroaid_core::units::{
    DEG_PER_RAD, MICRO, MILLI, S_PER_H, SQRT_S_PER_H, STANDARD_GRAVITY_M_S2,
};

use super::model::{FilterSettings, NoiseSource, Platform};
use super::schema::{
    AccelerometerFile, AxisName, FilterFile, GyroFile, LogFile, NoiseSourceKind, PlatformFile,
    ResponseKind,
};
use super::sensor::{Accelerometer, Gyro, Response};

impl Platform {
    /// Converts back to the file form (file units), e.g. to write a calibrated platform.
    pub fn to_file(&self) -> PlatformFile {
        PlatformFile {
            name: Some(self.name.clone()),
            description: (!self.description.is_empty()).then(|| self.description.clone()),
            sample_rate_hz: tidy(self.sample_rate_hz),
            axes: self.axes.iter().map(|a| AxisName::from(*a)).collect(),
            gyro: self.gyros.iter().map(gyro_file).collect(),
            accelerometer: self.accelerometers.iter().map(accelerometer_file).collect(),
            filter: filter_file(&self.filter),
            log: LogFile {
                time_column: Some(self.log.time_column.clone()),
                exclude_column: self.log.exclude_column.clone(),
            },
        }
    }
}

/// Rounds to 12 significant digits so unit conversions print as the value that was typed.
fn tidy(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// A nonzero value, tidied; zero (a perfect sensor in that respect) is left out.
fn nonzero(v: f64) -> Option<f64> {
    (v != 0.0).then(|| tidy(v))
}

/// The `bandwidth_hz`, `response` and `damping` keys of a bandwidth model.
fn bandwidth_keys(response: &Response) -> (Option<f64>, Option<ResponseKind>, Option<f64>) {
    match *response {
        Response::Ideal => (None, None, None),
        Response::FirstOrder { bandwidth_hz } => (Some(tidy(bandwidth_hz)), None, None),
        Response::SecondOrder {
            bandwidth_hz,
            damping,
        } => (
            Some(tidy(bandwidth_hz)),
            Some(ResponseKind::SecondOrder),
            Some(tidy(damping)),
        ),
    }
}

fn gyro_file(g: &Gyro) -> GyroFile {
    let (bandwidth_hz, response, damping) = bandwidth_keys(&g.response);
    let g_sens = g.g_sensitivity_rad_s_per_m_s2;
    GyroFile {
        name: Some(g.name.clone()),
        axis: g.axis.into(),
        column: Some(g.column.clone()),
        column_unit: Some(g.column_unit.symbol().into()),
        noise_density_deg_s_rt_hz: Some(tidy(g.noise_density_rad_s_rt_hz * DEG_PER_RAD)),
        noise_rms_deg_s: None,
        noise_filtered: Some(g.noise_filtered),
        bias_deg_s: nonzero(g.bias_rad_s * DEG_PER_RAD),
        bias_instability_deg_h: nonzero(g.bias_instability_rad_s * DEG_PER_RAD * S_PER_H),
        bias_instability_band_hz: Some(g.bias_instability_band_hz.map(tidy)),
        rate_random_walk_deg_h_rt_h: nonzero(
            g.rate_random_walk_rad_s_rt_s * DEG_PER_RAD * S_PER_H * SQRT_S_PER_H,
        ),
        scale_factor_error_ppm: nonzero(g.scale_factor_error / MICRO),
        bandwidth_hz,
        response,
        damping,
        quantization_deg_s: nonzero(g.quantization_rad_s * DEG_PER_RAD),
        range_deg_s: g
            .range_rad_s
            .is_finite()
            .then(|| tidy(g.range_rad_s * DEG_PER_RAD)),
        g_sensitivity_deg_s_per_g: g_sens
            .iter()
            .any(|v| *v != 0.0)
            .then(|| g_sens.map(|v| tidy(v * DEG_PER_RAD * STANDARD_GRAVITY_M_S2))),
    }
}

fn accelerometer_file(a: &Accelerometer) -> AccelerometerFile {
    let (bandwidth_hz, response, damping) = bandwidth_keys(&a.response);
    let ug = MICRO * STANDARD_GRAVITY_M_S2;
    AccelerometerFile {
        name: Some(a.name.clone()),
        column: Some(a.column.clone()),
        column_unit: Some(a.column_unit.symbol().into()),
        position_m: a.position_m.map(tidy),
        axis: a.axis.map(tidy),
        noise_rms_ug: None,
        noise_density_ug_rt_hz: Some(tidy(a.noise_density_m_s2_rt_hz / ug)),
        noise_filtered: Some(a.noise_filtered),
        bandwidth_hz,
        response,
        damping,
        bias_mg: nonzero(a.bias_m_s2 / (MILLI * STANDARD_GRAVITY_M_S2)),
        bias_drift_ug: nonzero(a.bias_drift_m_s2 / ug),
        bias_drift_tau_s: (a.bias_drift_m_s2 != 0.0).then(|| tidy(a.bias_drift_tau_s)),
        scale_factor_error_ppm: nonzero(a.scale_factor_error / MICRO),
        misalignment_mrad: a
            .misalignment_rad
            .iter()
            .any(|v| *v != 0.0)
            .then(|| a.misalignment_rad.map(|v| tidy(v / MILLI))),
        quantization_ug: nonzero(a.quantization_m_s2 / ug),
        range_g: a
            .range_m_s2
            .is_finite()
            .then(|| tidy(a.range_m_s2 / STANDARD_GRAVITY_M_S2)),
    }
}

fn filter_file(f: &FilterSettings) -> FilterFile {
    let (noise_source, r_deg2_s2, q_deg2_s4) = match f.noise {
        NoiseSource::Specs => (NoiseSourceKind::Specs, None, None),
        NoiseSource::PaperLiteral => (NoiseSourceKind::PaperLiteral, None, None),
        NoiseSource::Explicit {
            r_rad2_s2,
            q_rad2_s4,
        } => (
            NoiseSourceKind::Explicit,
            Some(tidy(r_rad2_s2 * DEG_PER_RAD * DEG_PER_RAD)),
            Some(tidy(q_rad2_s4 * DEG_PER_RAD * DEG_PER_RAD)),
        ),
    };
    FilterFile {
        kind: Some(f.kind),
        noise_source: Some(noise_source),
        r_deg2_s2,
        q_deg2_s4,
        butterworth_order: Some(f.butterworth_order),
        butterworth_cutoff_hz: Some(tidy(f.butterworth_cutoff_hz)),
        pt1_cutoff_hz: Some(tidy(f.pt1_cutoff_hz)),
        bias_random_walk_deg_s2_rt_s: Some(tidy(f.bias_random_walk_rad_s2_rt_s * DEG_PER_RAD)),
        innovation_gate_sigma: f.innovation_gate_sigma.map(tidy),
    }
}
