//! Leave-one-out evaluation: the closed form of the steady Kalman filter as the oracle on a
//! synthetic array, and the "never worse than raw" guarantee on a synthetic short baseline and
//! on the real MIMU4444 recording (the dataset `mimu4444-array/exp1_full.csv`; skip notice
//! when absent).

use crate::read_mimu;
use gyroaid_analysis::array_eval::{ArrayEvaluation, EvalConfig, evaluate};
use gyroaid_analysis::calibrate::{ArrayRecord, CalibrationConfig, calibrate};
use gyroaid_analysis::platform::{Platform, PlatformFile};
use gyroaid_testkit::data::data;
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Normal};

const FS: f64 = 100.0;

/// Three x gyros and one accelerometer pair (sensitive along z, at y = ±half_baseline).
fn pair_platform(half_baseline_m: f64) -> Platform {
    Platform::from_toml_str(&format!(
        r#"
sample_rate_hz = {FS}
axes = ["x"]
[[gyro]]
name = "g1"
axis = "x"
column = "g1"
[[gyro]]
name = "g2"
axis = "x"
column = "g2"
[[gyro]]
name = "g3"
axis = "x"
column = "g3"
[[accelerometer]]
position_m = [0.0, {half_baseline_m}, 0.0]
axis = [0.0, 0.0, 1.0]
[[accelerometer]]
position_m = [0.0, -{half_baseline_m}, 0.0]
axis = [0.0, 0.0, 1.0]
"#
    ))
    .unwrap()
}

/// Still 0–20 s, 30–50 s, 60–80 s; smooth bursts of a 1.5 Hz, 1 rad/s sine in between and
/// after 80 s. Returns (ω, α) per sample.
fn motion(n: usize) -> (Vec<f64>, Vec<f64>) {
    let bursts = [(20.0, 10.0), (50.0, 10.0), (80.0, 40.0)];
    let (a, f) = (1.0, 1.5);
    let w = std::f64::consts::TAU * f;
    let mut om = vec![0.0; n];
    let mut al = vec![0.0; n];
    for k in 0..n {
        let t = k as f64 / FS;
        for &(t0, d) in &bursts {
            if t >= t0 && t < t0 + d {
                let p = std::f64::consts::PI * (t - t0) / d;
                let env = p.sin().powi(2);
                let denv = std::f64::consts::PI / d * (2.0 * p).sin();
                om[k] = a * env * (w * t).sin();
                al[k] = a * (denv * (w * t).sin() + env * w * (w * t).cos());
            }
        }
    }
    // The filter integrates x_k = x_(k−1) + T·α_k: the accelerometers deliver the mean
    // acceleration over each sample interval (as an averaging converter would), so α_k is the
    // exact difference quotient of the rate.
    for k in (1..n).rev() {
        al[k] = (om[k] - om[k - 1]) * FS;
    }
    al[0] = 0.0;
    (om, al)
}

fn record(
    half_baseline_m: f64,
    gyro_sigma: f64,
    accel_sigma: f64,
    accel_bias_difference: f64,
    seed: u64,
) -> ArrayRecord {
    let n = (120.0 * FS) as usize;
    let (om, al) = motion(n);
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let ng = Normal::new(0.0, gyro_sigma).unwrap();
    let na = Normal::new(0.0, accel_sigma).unwrap();
    let gyro = (0..3)
        .map(|_| om.iter().map(|w| w + ng.sample(&mut rng)).collect())
        .collect();
    // a_i = u·(f0 + α × r_i) = 9.8 + α y_i (no centripetal part along z for ω along x).
    let accel = [half_baseline_m, -half_baseline_m]
        .iter()
        .enumerate()
        .map(|(i, &y)| {
            al.iter()
                .map(|a| {
                    9.8 + a * y
                        + na.sample(&mut rng)
                        + if i == 0 { accel_bias_difference } else { 0.0 }
                })
                .collect()
        })
        .collect();
    ArrayRecord {
        sample_rate_hz: FS,
        gyro_rad_s: gyro,
        accel_m_s2: accel,
        flagged: Vec::new(),
    }
}

#[test]
fn long_baseline_fusion_is_kept_and_matches_the_closed_form() {
    // 1 m baseline, 1 mg-class accelerometers: T·√Q ≪ σ_gyro, so K ≪ 1 and the fused error
    // is the reference's noise plus the steady posterior variance (1 − K)P⁻. Oracle: that
    // closed form; tolerance 10 % (13k held-out samples, and the tuned R, Q are estimates).
    let p = pair_platform(0.5);
    let rec = record(0.5, 0.01, 1e-3, 0.0, 7);
    // The bursts fade in over seconds; trim 2 s off each still run so that the tuning sees
    // no true motion (at 1 m, 0.01 rad/s² of real α would dwarf the 1.4e-3 rad/s² noise).
    let mut config = EvalConfig::default();
    config.still.trim_s = 2.0;
    let e = evaluate(&p, &rec, &[], &config).unwrap();
    assert_eq!(e.still_segments.len(), 3, "{:?}", e.still_segments);
    for u in &e.units {
        let a = &u.axes[0];
        assert!(!a.fallback, "{}", a.decision);
        let t = &a.tuning;
        assert!(t.steady_gain < 0.01, "{}", t.steady_gain);
        // R measured ≈ σ² (1e-4) within 5 %.
        assert!((t.r_rad2_s2 / 1e-4 - 1.0).abs() < 0.05, "{}", t.r_rad2_s2);
        // The array formula equals the measured α variance (both 2σ_a²/L²) within 10 %.
        assert!(
            (t.q_formula_rad2_s4 / t.q_rad2_s4 - 1.0).abs() < 0.1,
            "{} {}",
            t.q_formula_rad2_s4,
            t.q_rad2_s4
        );
        let raw = &a.filters[0];
        let kal = &a.filters[1];
        let auto = &a.filters[3];
        // Reference noise: mean of the two other gyros, σ²/2.
        let ref_var = 1e-4 / 2.0;
        let p_post = t.predicted_noise_ratio.powi(2) * t.r_rad2_s2;
        let expected_raw = (ref_var + t.r_rad2_s2).sqrt();
        let expected_kal = (ref_var + p_post).sqrt();
        let got_raw = raw.still_held_out.error_rms_rad_s;
        let got_kal = kal.still_held_out.error_rms_rad_s;
        assert!(
            (got_raw / expected_raw - 1.0).abs() < 0.1,
            "{got_raw} vs {expected_raw}"
        );
        assert!(
            (got_kal / expected_kal - 1.0).abs() < 0.1,
            "{got_kal} vs {expected_kal}"
        );
        assert!(auto.still_held_out.error_rms_rad_s < 0.7 * got_raw);
        assert!(auto.moving.error_rms_rad_s < raw.moving.error_rms_rad_s);
    }
}

fn assert_never_worse(e: &ArrayEvaluation) {
    for u in &e.units {
        for a in &u.axes {
            let raw = &a.filters[0];
            let auto = a.filters.iter().find(|f| f.filter == "automatic").unwrap();
            assert!(
                auto.still_held_out.error_rms_rad_s <= raw.still_held_out.error_rms_rad_s,
                "unit {} {}: {}",
                u.unit,
                a.axis,
                a.decision
            );
            assert!(
                auto.moving.samples == 0
                    || auto.moving.error_rms_rad_s <= raw.moving.error_rms_rad_s,
                "unit {} {}: {}",
                u.unit,
                a.axis,
                a.decision
            );
            if a.fallback {
                assert_eq!(a.chosen, "raw gyro");
                assert_eq!(auto.still, raw.still);
            }
        }
    }
}

#[test]
fn short_noisy_baseline_never_makes_the_gyro_worse() {
    // 20 mm baseline, 50 mm/s² accelerometer noise and a 10 mm/s² bias difference (0.5 rad/s²
    // of α bias): T·√Q = 0.035 rad/s > σ_gyro = 0.01 rad/s, so K is near 1.
    let p = pair_platform(0.01);
    for seed in 0..3 {
        let rec = record(0.01, 0.01, 0.05, 0.01, seed);
        let e = evaluate(&p, &rec, &[], &EvalConfig::default()).unwrap();
        assert_never_worse(&e);
        for u in &e.units {
            assert!(
                u.axes[0].tuning.steady_gain > 0.8,
                "{}",
                u.axes[0].tuning.steady_gain
            );
            // α bias measured on the still data: 0.01 / 0.02 = 0.5 rad/s².
            // Tolerance 0.25: four standard errors of a mean of ~3600 samples of 3.5 rad/s² noise.
            let b = u.axes[0].tuning.alpha_bias_rad_s2;
            assert!((b - 0.5).abs() < 0.25, "{b}");
        }
    }
}

#[test]
fn evaluation_needs_two_units_and_a_still_segment() {
    let p = Platform::from_toml_str(
        r#"
sample_rate_hz = 100.0
axes = ["x"]
[[gyro]]
axis = "x"
[[accelerometer]]
position_m = [0.0, 0.5, 0.0]
axis = [0.0, 0.0, 1.0]
[[accelerometer]]
position_m = [0.0, -0.5, 0.0]
axis = [0.0, 0.0, 1.0]
"#,
    )
    .unwrap();
    let mut rec = record(0.5, 0.01, 1e-3, 0.0, 1);
    rec.gyro_rad_s.truncate(1);
    assert!(evaluate(&p, &rec, &[], &EvalConfig::default()).is_err());
    // Constant motion (never still): no segment to tune on.
    let p3 = pair_platform(0.5);
    let mut rec = record(0.5, 0.01, 1e-3, 0.0, 1);
    for c in rec.gyro_rad_s.iter_mut() {
        for (k, v) in c.iter_mut().enumerate() {
            *v += (k as f64 * 0.3).sin();
        }
    }
    assert!(evaluate(&p3, &rec, &[], &EvalConfig::default()).is_err());
}

// ------------------------------------------------------------------------------------------
// Real data.

fn mimu_file() -> PlatformFile {
    let path = crate::example_platform("mimu4444.toml");
    PlatformFile::from_toml_str(&std::fs::read_to_string(&path).unwrap(), Some(&path)).unwrap()
}

#[test]
fn mimu4444_exp1_calibrated_array_tuning_never_worse_than_raw() {
    let Some(path) = data("mimu4444-array/exp1_full.csv") else {
        return;
    };
    let mut file = mimu_file();
    let raw_platform = Platform::from_file(&file).unwrap();
    let rec = read_mimu(&path, &raw_platform);
    let cal = calibrate(&raw_platform, &rec, &CalibrationConfig::default()).unwrap();
    cal.apply(&mut file);
    let platform = Platform::from_file(&file).unwrap();
    let e = evaluate(&platform, &rec, &[], &EvalConfig::default()).unwrap();
    assert_eq!(e.units.len(), 8);
    // README: gyro saturation in 1,027 rows of exp 1; the exclusion covers at least those.
    assert!(e.excluded >= 1027, "{}", e.excluded);
    assert_never_worse(&e);
    for u in &e.units {
        for a in &u.axes {
            let t = &a.tuning;
            // 19 mm baseline at 62.5 Hz: the integrated α noise per step exceeds the gyro's
            // noise, so the optimal gain is near 1 (README: α noise 1.1–1.8 rad/s² uncalibrated).
            assert!(
                t.steady_gain > 0.85,
                "unit {} {}: K = {}",
                u.unit,
                a.axis,
                t.steady_gain
            );
            assert!(t.alpha_step_rad_s > t.r_rad2_s2.sqrt());
            // Independent check of the array formula: propagating the measured accelerometer
            // noise through the least-squares solution predicts the measured α variance within
            // 25 % (the accelerometers' noise is nearly white and independent).
            assert!(
                (t.q_formula_rad2_s4 / t.q_rad2_s4 - 1.0).abs() < 0.25,
                "{} vs {}",
                t.q_formula_rad2_s4,
                t.q_rad2_s4
            );
        }
    }
}
