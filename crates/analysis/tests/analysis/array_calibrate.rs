//! Calibration of accelerometer triads from still orientations.
//!
//! Oracles: a synthetic triad with known bias and scale (the truth is the oracle), and the
//! MIMU4444 recording (the dataset `mimu4444-array/exp1_full.csv`), whose README states 20
//! still orientations and gravity norms of 9.77–10.06 m/s² per IMU before calibration. The
//! real-data tests print a skip notice when the dataset is absent.

use crate::read_mimu;
use gyroaid_analysis::calibrate::{CalibrationConfig, Triad, calibrate, corrected, fit_triad};
use gyroaid_analysis::platform::Platform;
use gyroaid_testkit::data::data;
use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;
use rand_distr::{Distribution, Normal};

const G: f64 = 9.80665;

fn triad() -> Triad {
    Triad {
        name: "t".into(),
        accelerometers: [0, 1, 2],
        position_m: [0.0; 3],
    }
}

/// Mean readings of a triad with bias `b` and scale error `e` in `m` orientations spread over
/// the sphere (Fibonacci lattice), plus white noise of `sigma` on each mean.
fn readings(b: [f64; 3], e: [f64; 3], m: usize, sigma: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha12Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, sigma.max(1e-300)).unwrap();
    (0..m)
        .map(|k| {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / m as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = k as f64 * 2.399_963_229_728_653;
            let f = [r * phi.cos() * G, r * phi.sin() * G, z * G];
            std::array::from_fn(|j| {
                (1.0 + e[j]) * f[j]
                    + b[j]
                    + if sigma > 0.0 {
                        noise.sample(&mut rng)
                    } else {
                        0.0
                    }
            })
        })
        .collect()
}

#[test]
fn noise_free_triad_is_recovered_exactly() {
    // Truth as oracle; tolerance 1e-9 (Gauss–Newton converges to machine precision on exact data).
    let b = [0.12, -0.35, 0.05];
    let e = [0.004, -0.012, 0.021];
    let fit = fit_triad(&triad(), &readings(b, e, 20, 0.0, 1), G).unwrap();
    for j in 0..3 {
        assert!(
            (fit.bias_m_s2[j] - b[j]).abs() < 1e-9,
            "{:?}",
            fit.bias_m_s2
        );
        assert!(
            (fit.scale_factor_error[j] - e[j]).abs() < 1e-9,
            "{:?}",
            fit.scale_factor_error
        );
    }
    assert!(fit.residual_rms_after_m_s2 < 1e-9);
    assert!(fit.residual_rms_before_m_s2 > 0.05);
}

#[test]
fn noisy_triad_is_recovered_within_its_standard_errors() {
    // 0.01 m/s² noise on each orientation's mean, 20 seeds × 6 parameters. The normalized
    // errors z = (estimate − truth)/std. error follow Student's t with 14 degrees of freedom
    // (E z² = 14/12 ≈ 1.17): their mean square must lie in 0.6 … 1.8 (120 values: the
    // sampling spread of the mean square is about ±0.25) and none beyond 6.
    let b = [-0.2, 0.3, 0.15];
    let e = [-0.008, 0.015, 0.002];
    let mut z2 = Vec::new();
    for seed in 0..20 {
        let fit = fit_triad(&triad(), &readings(b, e, 20, 0.01, seed), G).unwrap();
        for j in 0..3 {
            let zb = (fit.bias_m_s2[j] - b[j]) / fit.bias_std_error_m_s2[j];
            let ze = (fit.scale_factor_error[j] - e[j]) / fit.scale_factor_std_error[j];
            assert!(
                zb.abs() < 6.0 && ze.abs() < 6.0,
                "seed {seed} axis {j}: {zb} {ze}"
            );
            z2.push(zb * zb);
            z2.push(ze * ze);
        }
        // The residual is the noise, about 0.01·√(14/20).
        assert!(
            fit.residual_rms_after_m_s2 < 0.02,
            "{}",
            fit.residual_rms_after_m_s2
        );
    }
    let ms = z2.iter().sum::<f64>() / z2.len() as f64;
    assert!((0.6..1.8).contains(&ms), "mean z² = {ms}");
}

#[test]
fn too_few_orientations_are_refused() {
    let r = readings([0.0; 3], [0.0; 3], 6, 0.0, 3);
    assert!(fit_triad(&triad(), &r, G).is_err());
}

#[test]
fn one_plane_of_orientations_is_poorly_conditioned() {
    // Every orientation in the x–y plane: z bias and scale cannot be told apart.
    let r: Vec<[f64; 3]> = (0..12)
        .map(|k| {
            let p = k as f64 * std::f64::consts::FRAC_PI_6;
            [G * p.cos(), G * p.sin(), 0.0]
        })
        .collect();
    assert!(fit_triad(&triad(), &r, G).is_err());
}

// ------------------------------------------------------------------------------------------
// Real data.

/// The example platform file of the repository.
fn mimu_platform() -> Platform {
    Platform::read(&crate::example_platform("mimu4444.toml")).unwrap()
}

#[test]
fn mimu4444_exp1_twenty_orientations_calibrate_every_triad() {
    let Some(path) = data("mimu4444-array/exp1_full.csv") else {
        return;
    };
    let platform = mimu_platform();
    let rec = read_mimu(&path, &platform);
    let cal = calibrate(&platform, &rec, &CalibrationConfig::default()).unwrap();
    // README: 20 still orientations of 22–28 s.
    assert_eq!(cal.segments.len(), 20, "{:?}", cal.segments);
    for s in &cal.segments {
        let d = s.len() as f64 / 62.5;
        assert!((15.0..=28.5).contains(&d), "{d} s");
    }
    assert_eq!(cal.triads.len(), 8);
    assert!(cal.uncalibrated_accelerometers.is_empty());
    for t in &cal.triads {
        // README: gravity norm per IMU 9.77–10.06 m/s² before calibration (the average over
        // the orientations; single orientations spread wider).
        let mean_norm: f64 = cal
            .segments
            .iter()
            .map(|s| {
                let m: Vec<f64> = t
                    .triad
                    .accelerometers
                    .iter()
                    .map(|&i| {
                        rec.accel_m_s2[i][s.start..s.end].iter().sum::<f64>() / s.len() as f64
                    })
                    .collect();
                (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt()
            })
            .sum::<f64>()
            / cal.segments.len() as f64;
        assert!(
            (9.76..=10.07).contains(&mean_norm),
            "{}: {mean_norm}",
            t.triad.name
        );
        assert!(
            t.norm_range_before_m_s2[0] <= mean_norm && mean_norm <= t.norm_range_before_m_s2[1]
        );
        // After: the orientations' means agree with g to the noise of a 20 s mean plus the
        // unmodelled misalignment; measured 0.004–0.021 m/s², so 0.03 m/s² (3 mg).
        assert!(
            t.residual_rms_after_m_s2 < 0.03
                && t.residual_rms_after_m_s2 < 0.2 * t.residual_rms_before_m_s2,
            "{}: {} → {}",
            t.triad.name,
            t.residual_rms_before_m_s2,
            t.residual_rms_after_m_s2
        );
        for j in 0..3 {
            // A ±16 g MEMS part: biases well under 100 mg, scale errors under 5 %.
            assert!(t.bias_m_s2[j].abs() < 1.0 && t.scale_factor_error[j].abs() < 0.05);
        }
    }
    // README: gyro biases reach about 2 °/s; noise std 0.13–0.32 °/s per IMU (axis average).
    for g in &cal.gyros {
        assert!(g.bias_rad_s.abs().to_degrees() < 3.0, "{}", g.name);
        let n = g.noise_std_rad_s.to_degrees();
        assert!((0.05..0.6).contains(&n), "{}: {n}", g.name);
    }
    // Applying the calibration makes every orientation's triad norm g within 0.05 m/s².
    let mut file = gyroaid_analysis::platform::PlatformFile::from_toml_str(
        &std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../examples/platforms/mimu4444.toml"),
        )
        .unwrap(),
        None,
    )
    .unwrap();
    cal.apply(&mut file);
    let calibrated = Platform::from_file(&file).unwrap();
    let fixed = corrected(&calibrated, &rec);
    for s in &cal.segments {
        for t in &cal.triads {
            let m: Vec<f64> = t
                .triad
                .accelerometers
                .iter()
                .map(|&i| {
                    let c = &fixed.accel_m_s2[i][s.start..s.end];
                    c.iter().sum::<f64>() / c.len() as f64
                })
                .collect();
            let norm = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
            assert!((norm - G).abs() < 0.05, "{}: {norm}", t.triad.name);
        }
        // Gyros read zero on average after the bias correction (within 0.3 °/s per segment:
        // the spread of segment means the README's bias figures imply).
        for c in &fixed.gyro_rad_s {
            let m = c[s.start..s.end].iter().sum::<f64>() / s.len() as f64;
            assert!(m.abs().to_degrees() < 0.3, "{}", m.to_degrees());
        }
    }
}
