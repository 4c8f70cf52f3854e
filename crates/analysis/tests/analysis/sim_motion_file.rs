//! The motion file: parsing, conversion to SI, errors, and a full simulate run from files.

use gyroaid_analysis::platform::Platform;
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::sim::motion::{MotionFile, Waveform};
use gyroaid_analysis::sim::{SimError, SimOptions, simulate, truth_column};
use gyroaid_core::accel::AccelArray;
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG};

const MOTION: &str = r#"
[rate.x]
kind = "sine"
amplitude_deg_s = 1.0
frequency_hz = 2.0

[rate.y]
kind = "multi-sine"
amplitude_deg_s = [0.5, 0.2]
frequency_hz = [15.0, 40.0]
phase_deg = [0.0, 90.0]

[translation.z]
kind = "random"
psd_m2_s4_per_hz = [[1.0, 1e-4], [100.0, 1e-4]]

[gravity]
roll_deg = 2.0
"#;

#[test]
fn motion_file_converts_to_si() {
    let m = MotionFile::from_toml_str(MOTION)
        .unwrap()
        .to_motion()
        .unwrap();
    let (v, d) = m.rate_rad_s[0].eval(0.125);
    // 1 °/s sine at 2 Hz: at t = 1/8 s the phase is π/2.
    assert!((v - RAD_PER_DEG).abs() < 1e-15 && d.abs() < 1e-12);
    match &m.rate_rad_s[1] {
        Waveform::MultiSine { tones, .. } => {
            assert_eq!(tones.len(), 2);
            assert!((tones[1].phase_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        }
        w => panic!("{w:?}"),
    }
    assert!(matches!(m.rate_rad_s[2], Waveform::Constant(c) if c == 0.0));
    assert!((m.gravity.unwrap().roll_rad - 2.0 * RAD_PER_DEG).abs() < 1e-15);
}

#[test]
fn motion_file_errors_name_the_key() {
    let e = MotionFile::from_toml_str(
        "[rate.x]\nkind = \"sine\"\namplitude_deg_s = 1.0\nfrequency_hz = 2.0\nfreq = 3.0\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("freq"), "{e}");
    let e = MotionFile::from_toml_str("[rate.x]\nkind = \"sinus\"\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("sinus") && e.contains("multi-sine"), "{e}");
    let e = MotionFile::from_toml_str("[rate.w]\nkind = \"static\"\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains('w'), "{e}");
    let m = MotionFile::from_toml_str(
        "[rate.x]\nkind = \"sine\"\namplitude_deg_s = 1.0\nfrequency_hz = -2.0\n",
    )
    .unwrap();
    let e = m.to_motion().unwrap_err();
    assert!(e.to_string().contains("rate.x.frequency_hz"), "{e}");
    let m = MotionFile::from_toml_str(
        "[rate.y]\nkind = \"multi-sine\"\namplitude_deg_s = [1.0]\nfrequency_hz = [1.0, 2.0]\n",
    )
    .unwrap();
    assert!(m.to_motion().is_err());
    // A sine at Nyquist is refused at simulation time, naming the channel.
    let m = MotionFile::from_toml_str(
        "[rate.x]\nkind = \"sine\"\namplitude_deg_s = 1.0\nfrequency_hz = 400.0\n",
    )
    .unwrap()
    .to_motion()
    .unwrap();
    let e = simulate(
        &Platform::paper_default(),
        &m,
        &SimOptions::default(),
        &NoProgress,
    )
    .unwrap_err();
    assert!(
        matches!(e, SimError::MotionAboveNyquist { ref key, .. } if key == "rate.x"),
        "{e}"
    );
    let e = simulate(
        &Platform::paper_default(),
        &MotionFile::default().to_motion().unwrap(),
        &SimOptions {
            duration_s: 0.0,
            ..SimOptions::default()
        },
        &NoProgress,
    )
    .unwrap_err();
    assert!(e.to_string().contains("duration_s"), "{e}");
}

/// From files to columns: the header names and units of docs/design.md §4, converted values, and the
/// true rate in deg/s beside the gyro.
#[test]
fn simulated_columns_carry_units() {
    let p = Platform::from_toml_str(&gyroaid_analysis::platform::default_platform_toml()).unwrap();
    let m = MotionFile::from_toml_str(MOTION)
        .unwrap()
        .to_motion()
        .unwrap();
    let opts = SimOptions {
        duration_s: 1.0,
        seed: 9,
        accel_truth: true,
    };
    let out = simulate(&p, &m, &opts, &NoProgress).unwrap();
    assert_eq!(out.len(), 800);
    let cols = out.columns();
    let headers: Vec<String> = cols.iter().map(|c| c.header()).collect();
    assert_eq!(
        headers,
        [
            "t[s]",
            "gyro_x[deg/s]",
            "gyro_y[deg/s]",
            "acc_1[m/s^2]",
            "acc_2[m/s^2]",
            "acc_3[m/s^2]",
            "rate_true_x[deg/s]",
            "rate_true_y[deg/s]",
            "alpha_true_x[deg/s^2]",
            "alpha_true_y[deg/s^2]",
            "acc_true_1[m/s^2]",
            "acc_true_2[m/s^2]",
            "acc_true_3[m/s^2]",
        ]
    );
    assert_eq!(truth_column("ax1"), "ax1_true");
    assert!(cols.iter().all(|c| c.len() == 800));
    assert_eq!(cols[0].value(400), 0.5);
    assert_eq!(
        cols[6].value(100),
        out.rate_true_rad_s[0].values[100] * DEG_PER_RAD
    );
    // t = 1/8 s: the 2 Hz, 1 °/s sine peaks.
    assert!((cols[6].value(100) - 1.0).abs() < 1e-12);
    // The specs R and Q inputs for the filters.
    let arr = AccelArray::<f64, 3>::new(&p.accel_mounts(), &p.axes).unwrap();
    let q = arr
        .angular_accel_variance(&p.accel_noise_variances_m2_s4())
        .unwrap();
    // Pair A1–A2: (σ1² + σ2²)/L², σ = 300 µg.
    let sigma = 300e-6 * 9.80665;
    assert!(
        (q[0] / (2.0 * sigma * sigma / 0.01) - 1.0).abs() < 1e-9,
        "{q:?}"
    );
}

/// Progress adds up to the number of samples, whatever the record length.
#[test]
fn progress_adds_up() {
    use std::sync::atomic::{AtomicU64, Ordering};
    struct Count(AtomicU64, AtomicU64);
    impl gyroaid_analysis::progress::Progress for Count {
        fn start(&self, total: u64, _what: &str) {
            self.0.store(total, Ordering::SeqCst);
        }
        fn advance(&self, done: u64) {
            self.1.fetch_add(done, Ordering::SeqCst);
        }
    }
    let p = Platform::paper_default();
    let m = MotionFile::default().to_motion().unwrap();
    for samples in [1usize, 799, 16384, 32768, 40000] {
        let c = Count(AtomicU64::new(0), AtomicU64::new(0));
        let opts = SimOptions {
            duration_s: samples as f64 / 800.0,
            ..SimOptions::default()
        };
        let out = simulate(&p, &m, &opts, &c).unwrap();
        assert_eq!(out.len(), samples);
        assert_eq!(c.0.load(Ordering::SeqCst), samples as u64);
        assert_eq!(
            c.1.load(Ordering::SeqCst),
            samples as u64,
            "{samples} samples"
        );
    }
}
