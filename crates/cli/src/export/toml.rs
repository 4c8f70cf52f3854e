//! TOML for the platform file: the `[filter]` table `gyroaid tune` measures, and the calibrated
//! platform file `gyroaid calibrate` writes.

use gyroaid_analysis::calibrate::Calibration;
use gyroaid_analysis::platform::{PlatformFile, render_commented};
use gyroaid_analysis::tune::Tuning;

/// The `[filter]` table of a tuning: the mean `R` and `Q` over the axes (the platform file
/// has one pair) with its gain and crossover, and the per-axis values as comments. `source`
/// names the static log.
pub fn filter_table(tuning: &Tuning, source: &str) -> String {
    let fs = tuning.sample_rate_hz;
    let m = &tuning.mean;
    let mut s = format!("# From `gyroaid tune {source}` at {fs} Hz");
    for a in &tuning.axes {
        s.push_str(&format!(
            "\n# axis {}: R = {:.6e} (deg/s)^2, Q = {:.6e} (deg/s^2)^2",
            a.axis, a.r_deg2_s2, a.q_deg2_s4
        ));
    }
    s.push_str(&format!(
        "\n# steady-state gain K = {:.5}, crossover {:.2} Hz\n[filter]\nkind = \"kalman\"\nnoise_source = \"explicit\"\nr_deg2_s2 = {}\nq_deg2_s4 = {}\n",
        m.steady_gain,
        m.crossover_hz,
        toml_float(m.r_deg2_s2),
        toml_float(m.q_deg2_s4)
    ));
    s
}

/// A float as TOML writes it (always with a fraction or an exponent), 7 significant digits.
fn toml_float(v: f64) -> String {
    let s = format!("{v:.6e}");
    let parsed: f64 = s.parse().unwrap_or(v);
    let d = format!("{parsed:?}");
    if d.contains(['.', 'e', 'E']) {
        d
    } else {
        format!("{d}.0")
    }
}

/// The calibrated platform file: `file` with the calibration applied, commented, under a
/// header naming the log and the source file.
pub fn calibrated_platform(
    file: &PlatformFile,
    cal: &Calibration,
    log: &str,
    source: &str,
) -> String {
    let mut text = format!(
        "# Calibrated by `gyroaid calibrate` from {} ({} still segments; bias_mg, scale_factor_error_ppm,\n\
         # bias_deg_s and measured noise filled in). Source platform file: {}.\n",
        log,
        cal.segments.len(),
        source
    );
    text.push_str(&render_commented(file));
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use gyroaid_analysis::tune::{AxisTune, MeanTune, QSource};
    use gyroaid_core::Axis;

    #[test]
    fn snippet_is_a_valid_filter_table() {
        let a = AxisTune {
            axis: Axis::X,
            gyro_column: "gyro_x".into(),
            gyro_mean_deg_s: 0.0,
            r_deg2_s2: 0.01,
            r_welch_deg2_s2: 0.01,
            gyro_density_deg_s_rt_hz: 0.005,
            q_deg2_s4: 57.0,
            spec_r_deg2_s2: None,
            spec_q_deg2_s4: None,
            r_ratio_to_spec: None,
            q_ratio_to_spec: None,
            steady_gain: 0.0,
            crossover_hz: 0.0,
            predicted_level_deg_s_rt_hz: 0.0,
            spec_steady_gain: None,
            spec_crossover_hz: None,
        };
        let tuning = Tuning {
            sample_rate_hz: 800.0,
            q_source: QSource::Accelerometers,
            axes: vec![a],
            mean: MeanTune {
                r_deg2_s2: 0.01,
                q_deg2_s4: 57.0,
                steady_gain: 0.0,
                crossover_hz: 0.0,
            },
            notes: Vec::new(),
        };
        let s = filter_table(&tuning, "log.csv");
        let v: ::toml::Value = ::toml::from_str(&s).unwrap();
        let f = &v["filter"];
        assert_eq!(f["noise_source"].as_str(), Some("explicit"));
        assert_eq!(f["r_deg2_s2"].as_float(), Some(0.01));
        assert_eq!(f["q_deg2_s4"].as_float(), Some(57.0));
    }
}
