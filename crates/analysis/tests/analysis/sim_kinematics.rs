//! Noise-free simulations checked against independent oracles: the core's accelerometer-array
//! solver (and the paper's eqs. 13–14), a fine RK4 integration of the attitude, the closed-form
//! steady-state response of the bandwidth models, and determinism of the random streams.

use gyroaid_analysis::platform::{Platform, PlatformFile};
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::sim::dynamics::Response;
use gyroaid_analysis::sim::motion::{Gravity, Motion, Tone, Waveform};
use gyroaid_analysis::sim::{SimOptions, SimOutput, simulate};
use gyroaid_core::Axis;
use gyroaid_core::accel::AccelArray;
use gyroaid_core::units::RAD_PER_DEG;
use std::f64::consts::PI;

/// A platform whose sensors are ideal: no noise, no bandwidth, no errors.
fn ideal(mut f: PlatformFile) -> Platform {
    for g in &mut f.gyro {
        g.noise_density_deg_s_rt_hz = None;
        g.bias_instability_deg_h = None;
        g.bandwidth_hz = None;
        g.response = None;
    }
    for a in &mut f.accelerometer {
        a.noise_rms_ug = None;
        a.bandwidth_hz = None;
        a.response = None;
    }
    Platform::from_file(&f).unwrap()
}

fn run(p: &Platform, m: &Motion, duration_s: f64, seed: u64) -> SimOutput {
    let opts = SimOptions {
        duration_s,
        seed,
        accel_truth: true,
    };
    simulate(p, m, &opts, &NoProgress).unwrap()
}

fn multisine(parts: &[(f64, f64, f64)], unit: f64) -> Waveform {
    Waveform::MultiSine {
        tones: parts
            .iter()
            .map(|&(a, f, ph)| Tone {
                amplitude: a * unit,
                frequency_hz: f,
                phase_rad: ph,
            })
            .collect(),
        offset: 0.0,
    }
}

/// Rotation about x and y with translation on all axes and a tilted gravity vector: the
/// triangle's readings give back the true angular acceleration through the core's array solver
/// and through eqs. 13–14 directly.
#[test]
fn triangle_readings_solve_back_to_the_true_angular_acceleration() {
    let p = ideal(PlatformFile::paper_default());
    let mut m = Motion::default();
    m.rate_rad_s[0] = multisine(&[(5.0, 2.0, 0.3), (2.0, 15.0, 1.0)], RAD_PER_DEG);
    m.rate_rad_s[1] = Waveform::Chirp {
        amplitude: 20.0 * RAD_PER_DEG,
        start_hz: 0.5,
        end_hz: 40.0,
        duration_s: 4.0,
        logarithmic: true,
    };
    m.translation_m_s2 = [
        multisine(&[(0.8, 7.0, 0.0)], 1.0),
        multisine(&[(0.5, 31.0, 0.2)], 1.0),
        multisine(&[(2.0, 12.5, 0.0), (0.3, 90.0, 1.0)], 1.0),
    ];
    m.gravity = Some(Gravity {
        roll_rad: 10.0 * RAD_PER_DEG,
        pitch_rad: -5.0 * RAD_PER_DEG,
        ..Gravity::default()
    });
    let out = run(&p, &m, 5.0, 3);
    let arr = AccelArray::<f64, 3>::new(&p.accel_mounts(), &p.axes).unwrap();
    let (mut worst_ls, mut worst_eq) = (0.0f64, 0.0f64);
    let mut peak = 0.0f64;
    for k in 0..out.len() {
        let a: Vec<f64> = out.accelerometers.iter().map(|c| c.values[k]).collect();
        let w = [
            out.rate_true_rad_s[0].values[k],
            out.rate_true_rad_s[1].values[k],
            0.0,
        ];
        let s = arr.solve(&a, w).unwrap();
        let truth = [
            out.accel_true_rad_s2[0].values[k],
            out.accel_true_rad_s2[1].values[k],
        ];
        peak = peak.max(truth[0].abs()).max(truth[1].abs());
        for i in 0..2 {
            worst_ls = worst_ls.max((s.angular_accel_rad_s2[i] - truth[i]).abs());
        }
        // Paper eqs. 13–14 with L = 0.1 m (the centripetal term along z vanishes for ω_z = 0).
        let ax = (a[0] - a[1]) / 0.1;
        let ay = (a[2] - a[1]) / 0.1;
        worst_eq = worst_eq
            .max((ax - truth[0]).abs())
            .max((ay - truth[1]).abs());
    }
    println!("peak |α| {peak:.3} rad/s², worst LS error {worst_ls:.2e}, eqs. 13–14 {worst_eq:.2e}");
    assert!(peak > 10.0, "the motion must exercise the solver");
    // Tolerance: 1e-9 rad/s² (the bar); rounding alone is ~1e-13 here.
    assert!(worst_ls < 1e-9, "array solver error {worst_ls}");
    assert!(worst_eq < 1e-9, "eqs. 13–14 error {worst_eq}");
}

/// Eight triads at the corners of a box (an IMU array like the MIMU4444, larger), fast rotation
/// about all three axes so the centripetal terms are large: the least-squares solution with the
/// gyro rate recovers α, and the residual of the 24 equations in 6 unknowns is at rounding
/// level, which checks the simulated specific force (gravity, translation, centripetal) too.
#[test]
fn imu_array_readings_solve_back_with_centripetal_terms() {
    let mut f = PlatformFile::paper_default();
    f.axes = vec![
        gyroaid_analysis::platform::AxisName::X,
        gyroaid_analysis::platform::AxisName::Y,
        gyroaid_analysis::platform::AxisName::Z,
    ];
    let mut z_gyro = f.gyro[0].clone();
    z_gyro.axis = gyroaid_analysis::platform::AxisName::Z;
    f.gyro.push(z_gyro);
    let template = f.accelerometer[0].clone();
    f.accelerometer.clear();
    for (i, c) in [
        [-1.0, 1.0, 0.3],
        [-1.0, 1.0, -0.3],
        [-1.0, -1.0, 0.3],
        [-1.0, -1.0, -0.3],
        [1.0, 1.0, 0.3],
        [1.0, 1.0, -0.3],
        [1.0, -1.0, 0.3],
        [1.0, -1.0, -0.3],
    ]
    .iter()
    .enumerate()
    {
        for j in 0..3 {
            let mut a = template.clone();
            a.name = Some(format!("imu{}_{j}", i + 1));
            a.column = Some(format!("acc_{}_{j}", i + 1));
            a.position_m = [0.04 * c[0], 0.04 * c[1], 0.04 * c[2]];
            a.axis = [0.0; 3];
            a.axis[j] = 1.0;
            f.accelerometer.push(a);
        }
    }
    let p = ideal(f);
    let mut m = Motion::stationary();
    m.rate_rad_s[0] = multisine(&[(300.0, 1.3, 0.0), (40.0, 11.0, 0.5)], RAD_PER_DEG);
    m.rate_rad_s[1] = multisine(&[(200.0, 0.7, 1.0)], RAD_PER_DEG);
    m.rate_rad_s[2] = Waveform::Step {
        offset: -50.0 * RAD_PER_DEG,
        amplitude: 400.0 * RAD_PER_DEG,
        time_s: 0.5,
        rise_time_s: 0.2,
    };
    m.translation_m_s2[2] = multisine(&[(3.0, 5.0, 0.0)], 1.0);
    let out = run(&p, &m, 3.0, 5);
    let arr = AccelArray::<f64, 24>::new(&p.accel_mounts(), &p.axes).unwrap();
    let (mut worst, mut worst_res, mut peak_cent) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..out.len() {
        let a: Vec<f64> = out.accelerometers.iter().map(|c| c.values[k]).collect();
        let w = [0, 1, 2].map(|i| out.rate_true_rad_s[i].values[k]);
        let s = arr.solve(&a, w).unwrap();
        for i in 0..3 {
            worst =
                worst.max((s.angular_accel_rad_s2[i] - out.accel_true_rad_s2[i].values[k]).abs());
        }
        worst_res = worst_res.max(s.residual_rms_m_s2);
        peak_cent = peak_cent.max((w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) * 0.04);
    }
    println!(
        "worst α error {worst:.2e} rad/s², worst residual {worst_res:.2e} m/s², peak ω²r {peak_cent:.2} m/s²"
    );
    assert!(peak_cent > 1.0, "centripetal terms must matter");
    assert!(worst < 1e-9, "α error {worst}");
    assert!(worst_res < 1e-9, "residual {worst_res}");
}

/// The attitude (gravity in the body frame) against a reference RK4 integration of
/// `g' = g × ω` with 32 sub-steps per sample, for fast rotation about three axes at once.
#[test]
fn gravity_follows_the_attitude() {
    let mut f = PlatformFile::paper_default();
    let template = f.accelerometer[0].clone();
    f.accelerometer = (0..3)
        .map(|j| {
            let mut a = template.clone();
            a.name = Some(format!("a{j}"));
            a.column = Some(format!("acc_{j}"));
            a.position_m = [0.0; 3];
            a.axis = [0.0; 3];
            a.axis[j] = 1.0;
            a
        })
        .collect();
    let p = ideal(f);
    let mut m = Motion::stationary();
    m.rate_rad_s[0] = multisine(&[(200.0, 3.0, 0.0)], RAD_PER_DEG);
    m.rate_rad_s[1] = multisine(&[(150.0, 1.7, 0.4)], RAD_PER_DEG);
    m.rate_rad_s[2] = Waveform::Constant(30.0 * RAD_PER_DEG);
    m.gravity = Some(Gravity {
        roll_rad: 0.2,
        pitch_rad: 0.1,
        ..Gravity::default()
    });
    let out = run(&p, &m, 5.0, 1);
    let omega = |t: f64| [0, 1, 2].map(|i| m.rate_rad_s[i].eval(t).0);
    let deriv = |g: [f64; 3], t: f64| gyroaid_testkit::oracle::cross(g, omega(t));
    let mut g = m.gravity.unwrap().initial_body_m_s2();
    let sub = 32;
    let h = 1.0 / (800.0 * sub as f64);
    let (mut worst, mut worst_norm) = (0.0f64, 0.0f64);
    for k in 0..out.len() {
        if k > 0 {
            for s in 0..sub {
                let t = ((k - 1) * sub + s) as f64 * h;
                let add = |a: [f64; 3], b: [f64; 3], c: f64| {
                    [a[0] + c * b[0], a[1] + c * b[1], a[2] + c * b[2]]
                };
                let k1 = deriv(g, t);
                let k2 = deriv(add(g, k1, h / 2.0), t + h / 2.0);
                let k3 = deriv(add(g, k2, h / 2.0), t + h / 2.0);
                let k4 = deriv(add(g, k3, h), t + h);
                for i in 0..3 {
                    g[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
        }
        // An accelerometer at the origin at rest in translation reads −g_b.
        let a: Vec<f64> = out.accelerometers.iter().map(|c| c.values[k]).collect();
        for i in 0..3 {
            worst = worst.max((a[i] + g[i]).abs());
        }
        let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        worst_norm = worst_norm.max((norm - 9.80665).abs());
    }
    println!("worst gravity error vs RK4/32: {worst:.2e} m/s², |g| drift {worst_norm:.2e}");
    // 1e-7 m/s² = 0.01 µg, far below any accelerometer noise (CF-1: 300 µg).
    assert!(worst < 1e-7, "gravity error {worst}");
    assert!(worst_norm < 1e-11, "|g| drift {worst_norm}");
}

/// Steady-state sine response of the exactly discretized bandwidth models against the
/// closed-form `H(jω)` (first order, and second order with ζ = 0.5).
#[test]
fn bandwidth_models_have_the_analytic_sine_response() {
    use gyroaid_analysis::platform::ResponseKind;
    for (bw, order, damping, freq) in [
        (50.0, ResponseKind::FirstOrder, None, 20.0),
        (50.0, ResponseKind::FirstOrder, None, 50.0),
        (100.0, ResponseKind::SecondOrder, Some(0.5), 40.0),
    ] {
        let mut f = PlatformFile::paper_default();
        f.filter.kind = Some(gyroaid_analysis::platform::FilterKind::None);
        f.accelerometer.clear();
        let mut p = ideal(f);
        p.gyros[0].response = match order {
            ResponseKind::FirstOrder => Response::FirstOrder { bandwidth_hz: bw },
            ResponseKind::SecondOrder => Response::SecondOrder {
                bandwidth_hz: bw,
                damping: damping.unwrap(),
            },
        };
        let amp = 10.0 * RAD_PER_DEG;
        let m = Motion::sine_rate(&[Axis::X], amp, freq);
        let out = run(&p, &m, 2.0, 1);
        let w = 2.0 * PI * freq;
        let (re, im) = match order {
            ResponseKind::FirstOrder => {
                let r = freq / bw;
                (1.0 / (1.0 + r * r), -r / (1.0 + r * r))
            }
            ResponseKind::SecondOrder => {
                let z = damping.unwrap();
                let a = 1.0 - 2.0 * z * z;
                let wn = 2.0 * PI * bw / (a + (a * a + 1.0f64).sqrt()).sqrt();
                let (dr, di) = (wn * wn - w * w, 2.0 * z * wn * w);
                let d2 = dr * dr + di * di;
                (wn * wn * dr / d2, -wn * wn * di / d2)
            }
        };
        let mut worst = 0.0f64;
        for k in 800..out.len() {
            let t = k as f64 / 800.0;
            let want = amp * (re * (w * t).sin() + im * (w * t).cos());
            worst = worst.max((out.gyros[0].values[k] - want).abs() / amp);
        }
        // Interpolation error of the input (sim::dynamics docs): about (ω_c T)(ωT)³/720, with
        // ω_c the model's corner (twice the bandwidth here, to cover the second-order model's
        // natural frequency and peaking); 2e-6 at 20 Hz through 50 Hz.
        let bound = (2.0 * 2.0 * PI * bw / 800.0) * (w / 800.0).powi(3) / 720.0;
        println!(
            "{order:?} {bw} Hz at {freq} Hz: worst relative error {worst:.2e} (bound {bound:.1e})"
        );
        assert!(worst < bound.max(1e-9), "{order:?} at {freq} Hz: {worst}");
    }
}

fn fnv1a(out: &SimOutput) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for c in out.columns() {
        for k in 0..c.len() {
            for b in c.value(k).to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
    h
}

/// Same seed, same bits; another seed, other bits; and the bits of a reference run (every noise
/// term and a random motion) are pinned, so a machine that computes anything differently fails.
#[test]
fn same_seed_same_bytes() {
    let mut f = PlatformFile::paper_default();
    f.gyro[0].rate_random_walk_deg_h_rt_h = Some(5.0);
    f.gyro[0].quantization_deg_s = Some(0.001);
    f.gyro[1].noise_filtered = Some(true);
    f.gyro[1].response = Some(gyroaid_analysis::platform::ResponseKind::SecondOrder);
    f.accelerometer[0].bias_drift_ug = Some(50.0);
    f.accelerometer[0].bias_drift_tau_s = Some(10.0);
    f.accelerometer[1].noise_filtered = Some(false);
    let p = Platform::from_file(&f).unwrap();
    let mut m = Motion::stationary();
    m.rate_rad_s[0] = Waveform::Random {
        psd: vec![(0.5, 1e-3), (20.0, 1e-3), (100.0, 1e-6)],
    };
    m.rate_rad_s[1] = Waveform::sine(0.1, 2.0, 0.0);
    m.translation_m_s2[2] = Waveform::Random {
        psd: vec![(1.0, 1e-2), (200.0, 1e-2)],
    };
    let a = run(&p, &m, 2.0, 42);
    let b = run(&p, &m, 2.0, 42);
    let c = run(&p, &m, 2.0, 43);
    assert_eq!(a, b);
    assert_ne!(a.gyros[0].values, c.gyros[0].values);
    let h = fnv1a(&a);
    println!("reference hash {h:#018x}");
    // Pinned on x86-64 Linux (rustc 1.9x); see the module docs of `sim` for why it must hold
    // everywhere. Update deliberately, with a note, when the simulator's algorithm changes.
    assert_eq!(h, REFERENCE_HASH, "simulated bits changed: {h:#018x}");
}

const REFERENCE_HASH: u64 = 0x229a_aa2c_7b3a_0062;
