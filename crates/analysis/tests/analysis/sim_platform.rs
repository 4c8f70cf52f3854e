//! The platform file: the built-in default, the commented render, round trips, the conventions
//! it shares with the core's array model, and the errors it gives on bad input.

use gyroaid_analysis::platform::{
    FilterKind, NoiseSource, Platform, PlatformError, PlatformFile, default_platform_toml,
};
use gyroaid_analysis::sim::dynamics::Response;
use gyroaid_core::Axis;
use gyroaid_core::accel::Triangle;
use gyroaid_core::units::{RAD_PER_DEG, STANDARD_GRAVITY_M_S2};

#[test]
fn default_platform_matches_design_section_2() {
    let p = Platform::paper_default();
    assert_eq!(p.sample_rate_hz, 800.0);
    assert_eq!(p.axes, vec![Axis::X, Axis::Y]);
    assert_eq!(p.gyros.len(), 2);
    for g in &p.gyros {
        assert!((g.noise_density_rad_s_rt_hz - 0.005 * RAD_PER_DEG).abs() < 1e-18);
        assert_eq!(g.response, Response::FirstOrder { bandwidth_hz: 50.0 });
        assert!(!g.noise_filtered);
        // docs/design.md §1: 0.005 °/s/√Hz at 800 Hz is σ = 0.1 °/s per sample, R = 0.01 (°/s)².
        let r_deg2 = g.white_noise_variance_rad2_s2(800.0) / (RAD_PER_DEG * RAD_PER_DEG);
        assert!((r_deg2 - 0.01).abs() < 1e-15, "R = {r_deg2}");
    }
    assert_eq!(p.gyros[0].column, "gyro_x");
    assert_eq!(p.gyros[1].column, "gyro_y");
    assert_eq!(p.accelerometers.len(), 3);
    for a in &p.accelerometers {
        // 300 µg RMS through a first-order 100 Hz bandwidth: N = 300 µg / √(π/2 · 100 Hz).
        let n_ug = a.noise_density_m_s2_rt_hz / (1e-6 * STANDARD_GRAVITY_M_S2);
        let want = 300.0 / (std::f64::consts::FRAC_PI_2 * 100.0).sqrt();
        assert!((n_ug / want - 1.0).abs() < 1e-12, "{n_ug} vs {want}");
        let rms_ug = a.noise_variance_m2_s4(800.0).sqrt() / (1e-6 * STANDARD_GRAVITY_M_S2);
        assert!((rms_ug - 300.0).abs() < 1e-9);
    }
    assert_eq!(p.filter.kind, FilterKind::Kalman);
    assert_eq!(p.filter.noise, NoiseSource::Specs);
    assert_eq!(p.filter.butterworth_order, 2);
    assert_eq!(p.filter.butterworth_cutoff_hz, 50.0);
}

/// The default triangle is the geometry for which the paper's eqs. 13–14 hold in the core's
/// array model; the core states that geometry independently in `Triangle::mounts`.
#[test]
fn default_triangle_is_the_cores_triangle() {
    let p = Platform::paper_default();
    let t = Triangle::<f64>::new(0.1, 0.1).unwrap();
    for (a, m) in p.accelerometers.iter().zip(t.mounts()) {
        assert_eq!(a.position_m, m.position_m, "{}", a.name);
        assert_eq!(a.axis, m.axis, "{}", a.name);
    }
    assert_eq!(
        p.accelerometers
            .iter()
            .map(|a| a.column.as_str())
            .collect::<Vec<_>>(),
        ["acc_1", "acc_2", "acc_3"]
    );
}

#[test]
fn commented_default_parses_back_to_the_default() {
    let text = default_platform_toml();
    assert!(text.contains("sample_rate_hz = 800.0"));
    assert!(
        text.contains("# noise_rms_deg_s ="),
        "unset keys appear commented out"
    );
    let file = PlatformFile::from_toml_str(&text, None).unwrap();
    assert_eq!(file, PlatformFile::paper_default());
    assert_eq!(
        Platform::from_toml_str(&text).unwrap(),
        Platform::paper_default()
    );
}

#[test]
fn validated_model_round_trips_through_the_file_form() {
    let mut p = Platform::paper_default();
    p.gyros[0].bias_rad_s = 0.2 * RAD_PER_DEG;
    p.gyros[1].g_sensitivity_rad_s_per_m_s2 =
        [0.0, 0.0, 0.01 * RAD_PER_DEG / STANDARD_GRAVITY_M_S2];
    p.accelerometers[0].misalignment_rad = [1e-3, -2e-3, 0.0];
    p.accelerometers[2].bias_m_s2 = 0.5e-3 * STANDARD_GRAVITY_M_S2;
    p.filter.noise = NoiseSource::Explicit {
        r_rad2_s2: 0.01 * RAD_PER_DEG * RAD_PER_DEG,
        q_rad2_s4: 5.7 * RAD_PER_DEG * RAD_PER_DEG,
    };
    let text = p.to_commented_toml();
    let back = Platform::from_toml_str(&text).unwrap();
    // Values pass through degrees and back, rounded to 12 significant digits on the way.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-11 * a.abs().max(b.abs());
    assert!(close(back.gyros[0].bias_rad_s, p.gyros[0].bias_rad_s));
    assert!(close(
        back.gyros[1].g_sensitivity_rad_s_per_m_s2[2],
        p.gyros[1].g_sensitivity_rad_s_per_m_s2[2]
    ));
    assert!(close(back.accelerometers[0].misalignment_rad[1], -2e-3));
    assert!(close(
        back.accelerometers[2].bias_m_s2,
        p.accelerometers[2].bias_m_s2
    ));
    assert!(close(
        back.accelerometers[1].noise_density_m_s2_rt_hz,
        p.accelerometers[1].noise_density_m_s2_rt_hz
    ));
    match back.filter.noise {
        NoiseSource::Explicit { q_rad2_s4, .. } => {
            assert!(close(q_rad2_s4, 5.7 * RAD_PER_DEG * RAD_PER_DEG))
        }
        other => panic!("noise source {other:?}"),
    }
    // And the render is a fixed point.
    assert_eq!(back.to_commented_toml(), text);
}

#[test]
fn misalignment_turns_the_sensitive_axis() {
    let mut p = Platform::paper_default();
    p.accelerometers[0].misalignment_rad = [2e-3, 0.0, 0.0];
    let u = p.accelerometers[0].sensing_axis();
    // +z turned by 2 mrad about x: (0, −sin θ, cos θ).
    assert!((u[1] + 2e-3f64.sin()).abs() < 1e-15 && (u[2] - 2e-3f64.cos()).abs() < 1e-15);
}

/// An 8-IMU array like the MIMU4444 (issue 7): 24 gyros and 24 accelerometers, rates in rad/s.
#[test]
fn an_imu_array_platform_validates() {
    let pos = [
        [-0.00945, 0.00945, 0.001],
        [-0.00945, 0.00945, -0.001],
        [-0.00945, -0.00945, 0.001],
        [-0.00945, -0.00945, -0.001],
        [0.00945, 0.00945, 0.001],
        [0.00945, 0.00945, -0.001],
        [0.00945, -0.00945, 0.001],
        [0.00945, -0.00945, -0.001],
    ];
    let mut t = String::from(
        "name = \"mimu4444\"\nsample_rate_hz = 62.5\naxes = [\"x\", \"y\", \"z\"]\n\
         [log]\ntime_column = \"t_s\"\nexclude_column = \"sat\"\n",
    );
    for (i, p) in pos.iter().enumerate() {
        for (j, ax) in ["x", "y", "z"].iter().enumerate() {
            let mut u = [0.0; 3];
            u[j] = 1.0;
            t += &format!(
                "[[gyro]]\nname = \"g{ax}{n}\"\naxis = \"{ax}\"\ncolumn = \"g{ax}{n}\"\ncolumn_unit = \"rad/s\"\n\
                 range_deg_s = 1998.0\n\
                 [[accelerometer]]\nname = \"a{ax}{n}\"\ncolumn = \"a{ax}{n}\"\nposition_m = [{}, {}, {}]\n\
                 axis = [{:.1}, {:.1}, {:.1}]\nrange_g = 16.0\n",
                p[0],
                p[1],
                p[2],
                u[0],
                u[1],
                u[2],
                n = i + 1
            );
        }
    }
    t += "[filter]\nkind = \"bias-aware\"\n";
    let p = Platform::from_toml_str(&t).unwrap();
    assert_eq!(p.gyros.len(), 24);
    assert_eq!(p.accelerometers.len(), 24);
    assert_eq!(p.log.time_column, "t_s");
    assert_eq!(p.gyros[4].column, "gy2");
    assert!((p.gyros[0].range_rad_s - 1998.0 * RAD_PER_DEG).abs() < 1e-12);
    // The core accepts the geometry and resolves all three axes.
    let arr = gyroaid_core::accel::AccelArray::<f64, 24>::new(&p.accel_mounts(), &p.axes).unwrap();
    assert_eq!(arr.resolves(), [true, true, true]);
}

fn err(text: &str) -> String {
    match Platform::from_toml_str(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const MINIMAL: &str = "sample_rate_hz = 800.0\naxes = [\"x\"]\n[[gyro]]\naxis = \"x\"\n\
                       [filter]\nkind = \"none\"\n";

#[test]
fn errors_name_the_key_and_the_allowed_range() {
    assert!(Platform::from_toml_str(MINIMAL).is_ok());

    // Unknown key: the parser names it and its position.
    let e = err(&MINIMAL.replace("axis = \"x\"", "axis = \"x\"\nbandwith_hz = 50.0"));
    assert!(e.contains("bandwith_hz") && e.contains("line 5"), "{e}");

    // Out of range, with the key (1-based table index) and the range.
    let e = err(&MINIMAL.replace("axis = \"x\"", "axis = \"x\"\nbandwidth_hz = -5.0"));
    assert!(
        e.contains("gyro[1].bandwidth_hz") && e.contains("0 < value ≤ 1000000 Hz"),
        "{e}"
    );

    let e = err(&MINIMAL.replace("800.0", "0.0"));
    assert!(e.contains("sample_rate_hz") && e.contains("Hz"), "{e}");

    // A wrong enum value lists the allowed ones.
    let e = err(&MINIMAL.replace("\"none\"", "\"kalmann\""));
    assert!(e.contains("kalmann") && e.contains("bias-aware"), "{e}");

    // A Butterworth cutoff at Nyquist.
    let e = err(&format!("{MINIMAL}butterworth_cutoff_hz = 400.0\n"));
    assert!(
        e.contains("filter.butterworth_cutoff_hz") && e.contains("Nyquist"),
        "{e}"
    );

    // Zero sensitive axis.
    let acc = "[[accelerometer]]\nposition_m = [0.0, 0.0, 0.0]\naxis = [0.0, 0.0, 0.0]\n";
    let e = err(&format!("{MINIMAL}{acc}"));
    assert!(
        e.contains("accelerometer[1].axis") && e.contains("zero"),
        "{e}"
    );

    // Density and RMS together.
    let acc = "[[accelerometer]]\nposition_m = [0.0, 0.0, 0.0]\naxis = [0.0, 0.0, 1.0]\n\
               noise_rms_ug = 300.0\nnoise_density_ug_rt_hz = 30.0\n";
    let e = err(&format!("{MINIMAL}{acc}"));
    assert!(
        e.contains("noise_density_ug_rt_hz") && e.contains("noise_rms_ug"),
        "{e}"
    );

    // An axis without a gyro.
    let e = err(&MINIMAL.replace("axes = [\"x\"]", "axes = [\"x\", \"y\"]"));
    assert!(e.contains("\"y\"") && e.contains("gyro"), "{e}");

    // A gyro on an axis the platform does not have.
    let e = err(&MINIMAL.replace("axis = \"x\"", "axis = \"x\"\n[[gyro]]\naxis = \"z\""));
    assert!(e.contains("gyro[2].axis"), "{e}");

    // Duplicate columns.
    let e = err(&MINIMAL.replace(
        "axis = \"x\"",
        "axis = \"x\"\ncolumn = \"c\"\n[[gyro]]\naxis = \"x\"\ncolumn = \"c\"",
    ));
    assert!(e.contains("gyro[2].column") && e.contains("\"c\""), "{e}");

    // Kalman without accelerometers.
    let e = err(&MINIMAL.replace("\"none\"", "\"kalman\""));
    assert!(e.contains("accelerometer"), "{e}");

    // Explicit R without the explicit source, and the explicit source without Q.
    let e = err(&format!("{MINIMAL}r_deg2_s2 = 0.01\n"));
    assert!(
        e.contains("filter.r_deg2_s2") && e.contains("explicit"),
        "{e}"
    );
    let e = err(&format!(
        "{MINIMAL}noise_source = \"explicit\"\nr_deg2_s2 = 0.01\n"
    ));
    assert!(e.contains("filter.q_deg2_s4"), "{e}");

    // Damping on a first-order model; a bias drift without its time constant.
    let e = err(&MINIMAL.replace(
        "axis = \"x\"",
        "axis = \"x\"\nbandwidth_hz = 50.0\ndamping = 0.5",
    ));
    assert!(
        e.contains("gyro[1].damping") && e.contains("second-order"),
        "{e}"
    );
    let acc = "[[accelerometer]]\nposition_m = [0.0, 0.0, 0.0]\naxis = [0.0, 0.0, 1.0]\nbias_drift_ug = 50.0\n";
    let e = err(&format!("{MINIMAL}{acc}"));
    assert!(e.contains("accelerometer[1].bias_drift_tau_s"), "{e}");

    // A non-finite value.
    let e = err(&MINIMAL.replace("axis = \"x\"", "axis = \"x\"\nbias_deg_s = nan"));
    assert!(e.contains("gyro[1].bias_deg_s"), "{e}");
}

#[test]
fn io_errors_name_the_file() {
    let e = Platform::read(std::path::Path::new("/nonexistent/platform.toml")).unwrap_err();
    assert!(matches!(e, PlatformError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/platform.toml"));
}
