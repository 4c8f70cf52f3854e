//! Behaviour of the rate filters on simulated signals, each against a closed form:
//! the bias offset `T·b/K`, complementary responses summing to one, missing samples, the gate,
//! f32 against f64, and a long f32 run.

use gyroaid_core::FrequencyResponse;
use gyroaid_core::accel::Triangle;
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman, Sym2};
use gyroaid_core::butterworth;
use gyroaid_core::filter::RateFilter;
use gyroaid_core::kalman::{RateKalman, RateKalmanConfig, SteadyRateState, SteadyStateRate};
use gyroaid_core::two_axis::TwoAxis;
use gyroaid_core::units::{RAD_PER_DEG, STANDARD_GRAVITY_M_S2};
use num_complex::Complex;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const FS_HZ: f64 = 800.0;
const T_S: f64 = 1.0 / FS_HZ;

/// The default platform's noise (docs/design.md §2): R from 0.005 °/s/√Hz, Q from two
/// 300 µg accelerometers over a 0.1 m baseline.
fn default_r_q() -> (f64, f64) {
    let n = 0.005 * RAD_PER_DEG;
    let r = n * n * FS_HZ / 2.0;
    let sigma_a = 300e-6 * STANDARD_GRAVITY_M_S2;
    (r, 2.0 * sigma_a * sigma_a / (0.1 * 0.1))
}

struct Signals {
    truth: Vec<f64>,
    gyro: Vec<f64>,
    accel: Vec<f64>,
}

/// A 2 Hz, 1 °/s sine with white gyro noise of variance R and white acceleration noise of
/// variance Q, plus a constant acceleration bias.
fn sine(seconds: f64, bias_rad_s2: f64, seed: u64) -> Signals {
    let (r, q) = default_r_q();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let gyro_noise = Normal::new(0.0, r.sqrt()).unwrap();
    let accel_noise = Normal::new(0.0, q.sqrt()).unwrap();
    let n = (seconds * FS_HZ) as usize;
    let (amp, w) = (RAD_PER_DEG, std::f64::consts::TAU * 2.0);
    let mut s = Signals {
        truth: vec![],
        gyro: vec![],
        accel: vec![],
    };
    for k in 0..n {
        let t = k as f64 * T_S;
        let rate = amp * (w * t).sin();
        s.truth.push(rate);
        s.gyro.push(rate + gyro_noise.sample(&mut rng));
        s.accel
            .push(amp * w * (w * t).cos() + bias_rad_s2 + accel_noise.sample(&mut rng));
    }
    s
}

fn mean_and_rms(e: &[f64]) -> (f64, f64) {
    let m = e.iter().sum::<f64>() / e.len() as f64;
    let v = e.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / e.len() as f64;
    (m, v.sqrt())
}

#[test]
fn bias_aware_filter_removes_acceleration_bias() {
    let (r, q) = default_r_q();
    let bias = 2.8 * RAD_PER_DEG; // 0.5 mg over 0.1 m
    let s = sine(400.0, bias, 1);
    let rate = RateKalman::<f64>::new(RateKalmanConfig::physical(T_S, r, q)).unwrap();
    let cfg = BiasAwareConfig {
        rate: RateKalmanConfig::physical(T_S, r, q),
        // The bias may wander by 0.01 rad/s² over 100 s.
        bias_q_per_step: BiasAwareConfig::bias_q_for_drift(0.01, 100.0, T_S),
    };
    let aware = BiasAwareKalman::<f64>::new(cfg).unwrap();
    let mut rs = rate.steady_state_start(0.0);
    let mut bs = aware.state(
        0.0,
        0.0,
        Sym2 {
            p00: r,
            p01: 0.0,
            p11: 1.0,
        },
    );
    let skip = (100.0 * FS_HZ) as usize; // convergence
    let (mut e_rate, mut e_aware) = (vec![], vec![]);
    for k in 0..s.truth.len() {
        let a = rate.step(&mut rs, s.gyro[k], s.accel[k]);
        let b = aware.step(&mut bs, s.gyro[k], s.accel[k]);
        if k >= skip {
            e_rate.push(a - s.truth[k]);
            e_aware.push(b - s.truth[k]);
        }
    }
    let (m_rate, _) = mean_and_rms(&e_rate);
    let (m_aware, rms_aware) = mean_and_rms(&e_aware);
    // Closed form of the paper filter's offset: T·b/K ≈ 0.12 °/s (docs/design.md §1).
    let predicted = T_S * bias / rate.steady_state_gain();
    assert!(
        (m_rate / predicted - 1.0).abs() < 0.05,
        "paper filter offset {m_rate} vs {predicted}"
    );
    assert!(
        (m_rate / RAD_PER_DEG - 0.12).abs() < 0.01,
        "{} °/s",
        m_rate / RAD_PER_DEG
    );
    assert!(
        m_aware.abs() < 0.05 * rms_aware,
        "bias-aware mean {m_aware:e} vs noise RMS {rms_aware:e}"
    );
    assert!(
        (bs.bias / bias - 1.0).abs() < 0.05,
        "bias estimate {} vs {bias}",
        bs.bias
    );
}

#[test]
fn kalman_noise_reduction_follows_closed_form() {
    // White gyro noise through the steady-state filter: variance ratio K/(2−K) from the gyro,
    // plus (1−K)²T²Q/(1−(1−K)²) from the acceleration (sum of two first-order responses).
    let (r, q) = default_r_q();
    let s = sine(60.0, 0.0, 2);
    let f = SteadyStateRate::<f64>::new(RateKalmanConfig::physical(T_S, r, q)).unwrap();
    let mut out = vec![0.0; s.gyro.len()];
    f.step_slice(&mut SteadyRateState::default(), &s.gyro, &s.accel, &mut out);
    let e: Vec<f64> = out
        .iter()
        .zip(&s.truth)
        .skip(800)
        .map(|(o, t)| o - t)
        .collect();
    let (_, rms) = mean_and_rms(&e);
    let k = f.gain();
    let c = 1.0 - k;
    let predicted = (r * k / (2.0 - k) + c * c * T_S * T_S * q / (1.0 - c * c)).sqrt();
    assert!(
        (rms / predicted - 1.0).abs() < 0.03,
        "{rms:e} vs {predicted:e}"
    );
}

#[test]
fn complementary_paths_sum_to_one() {
    // With α the backward difference of the rate, the output is the rate: H_g + H_a (1 − z⁻¹)/T = 1.
    let (r, q) = default_r_q();
    let rate = RateKalman::<f64>::new(RateKalmanConfig::physical(T_S, r, q)).unwrap();
    let cfg = BiasAwareConfig {
        rate: RateKalmanConfig::physical(T_S, r, q),
        bias_q_per_step: 1e-9,
    };
    let aware = BiasAwareKalman::<f64>::new(cfg).unwrap();
    for f in [0.01, 1.0, 2.0, 15.0, 50.0, 200.0, 390.0] {
        let w = std::f64::consts::TAU * f / FS_HZ;
        let diff = (Complex::new(1.0, 0.0) - Complex::new(w.cos(), -w.sin())) / T_S;
        let total = rate.gyro_path_response(f).h + rate.accel_path_response(f).h * diff;
        assert!(
            (total - 1.0).norm() < 1e-12,
            "rate filter at {f} Hz: {total}"
        );
        let total = aware.gyro_path_response(f).h + aware.accel_path_response(f).h * diff;
        assert!(
            (total - 1.0).norm() < 1e-10,
            "bias-aware at {f} Hz: {total}"
        );
    }
    // The gyro path is a first-order low-pass with pole 1 − K: −3 dB near the crossover.
    let st = rate.steady();
    let fc = st.crossover_hz().unwrap();
    let g = st.gyro_path_response(fc).gain;
    assert!(
        (g - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01,
        "gain at crossover {g}"
    );
}

#[test]
fn missing_and_rejected_samples() {
    let (r, q) = default_r_q();
    let mut cfg = RateKalmanConfig::physical(T_S, r, q);
    cfg.innovation_gate = Some(25.0);
    let kf = RateKalman::<f64>::new(cfg).unwrap();
    let mut s = kf.steady_state_start(0.0);
    for _ in 0..100 {
        kf.step(&mut s, 0.0, 0.0);
    }
    // NaN gyro: the estimate is the prediction, P grows by q.
    let p = s.p;
    let x = kf.step(&mut s, f64::NAN, 2.0);
    assert_eq!(x, 2.0 * T_S);
    assert_eq!(s.p, p + kf.q_per_step());
    assert_eq!(s.missing_gyro, 1);
    // NaN acceleration: zero acceleration, P⁻ inflated by R, so the gain rises.
    let k_before = kf.steady_state_gain();
    kf.step(&mut s, 0.0, f64::NAN);
    assert!(
        s.k > 5.0 * k_before,
        "gain with missing acceleration {}",
        s.k
    );
    assert_eq!(s.missing_accel, 1);
    // A spike of 100 σ is rejected by the gate and counted; the estimate does not move.
    for _ in 0..100 {
        kf.step(&mut s, 0.0, 0.0);
    }
    let before = s.x;
    let x = kf.step(&mut s, 100.0 * r.sqrt(), 0.0);
    assert_eq!(x, before);
    assert_eq!(s.rejected, 1);
    // Nothing is ever NaN after a NaN input.
    for z in [f64::NAN, 0.0, f64::NAN] {
        assert!(kf.step(&mut s, z, f64::NAN).is_finite());
    }
}

#[test]
fn f32_tracks_f64_and_stays_finite_for_1e8_steps() {
    let (r, q) = default_r_q();
    let cfg = RateKalmanConfig::physical(T_S, r, q);
    let k64 = RateKalman::<f64>::new(cfg).unwrap();
    let k32 = RateKalman::<f32>::new(cfg).unwrap();
    let s = sine(10.0, 0.0, 3);
    let mut a = k64.state(0.0, 1e-2);
    let mut b = k32.state(0.0, 1e-2);
    let mut worst = 0.0f64;
    for k in 0..s.gyro.len() {
        let x = k64.step(&mut a, s.gyro[k], s.accel[k]);
        let y = k32.step(&mut b, s.gyro[k] as f32, s.accel[k] as f32);
        worst = worst.max((x - f64::from(y)).abs());
    }
    // Relative to the 1 °/s signal: a few f32 ulps of accumulated rounding.
    assert!(worst < 1e-5 * RAD_PER_DEG, "f32 vs f64: {worst:e} rad/s");

    // 1e8 steps in f32 on repeating noise: finite output, P positive.
    let mut s32 = k32.state(0.0, 1e-2);
    let gyro: Vec<f32> = s.gyro.iter().map(|&v| v as f32).collect();
    let accel: Vec<f32> = s.accel.iter().map(|&v| v as f32).collect();
    let mut out = vec![0.0f32; gyro.len()];
    let mut steps = 0u64;
    while steps < 100_000_000 {
        k32.step_slice(&mut s32, &gyro, &accel, &mut out);
        assert!(out.iter().all(|v| v.is_finite()));
        steps += gyro.len() as u64;
    }
    assert!(s32.p > 0.0 && s32.p.is_finite(), "P = {}", s32.p);
    assert!((f64::from(s32.k) / k64.steady_state_gain() - 1.0).abs() < 1e-4);
}

#[test]
fn steady_block_path_matches_sample_path() {
    let (r, q) = default_r_q();
    let f = SteadyStateRate::<f64>::new(RateKalmanConfig::physical(T_S, r, q)).unwrap();
    let mut s = sine(2.0, 0.0, 4);
    s.gyro[333] = f64::NAN; // one block takes the sample path
    let mut block = vec![0.0; s.gyro.len()];
    f.step_slice(
        &mut SteadyRateState::default(),
        &s.gyro,
        &s.accel,
        &mut block,
    );
    let mut st = SteadyRateState::default();
    for k in 0..s.gyro.len() {
        let x = f.step(&mut st, s.gyro[k], s.accel[k]);
        assert!(
            (x - block[k]).abs() <= 1e-15 * RAD_PER_DEG,
            "sample {k}: {x} vs {}",
            block[k]
        );
    }
}

#[test]
fn two_axis_platform_runs_one_filter_per_axis() {
    let (r, q) = default_r_q();
    let tri = Triangle::<f64>::new(0.1, 0.1).unwrap();
    let kf = RateKalman::<f64>::new(RateKalmanConfig::physical(T_S, r, q)).unwrap();
    let p = TwoAxis::new(tri, kf);
    let mut st = p.state(kf.steady_state_start(0.0));
    // Constant αx = 1, αy = −2 rad/s², gyros consistent: both estimates follow.
    let mut out = [0.0; 2];
    for k in 1..=800 {
        let t = k as f64 * T_S;
        let g = 9.80665;
        // A1 at (0, L), A2 at 0, A3 at (−L, 0): a1 − a2 = αx L, a3 − a2 = αy L.
        let acc = [g + 1.0 * 0.1, g, g - 2.0 * 0.1];
        out = p.step(&mut st, [1.0 * t, -2.0 * t], acc);
    }
    assert!(
        (out[0] - 1.0).abs() < 1e-9 && (out[1] + 2.0).abs() < 1e-9,
        "{out:?}"
    );
}

#[test]
fn butterworth_dc_gain_and_delay_of_the_paper_baseline() {
    // 2nd-order 50 Hz at 800 Hz: unit DC gain; phase delay 4.45 ms at 2 Hz and 4.57 ms at 15 Hz
    // (scipy 1.17.1: butter(2, 50, fs=800, output="sos"), sosfreqz, −unwrap(angle)/ω:
    // 4.4460 and 4.5718 ms).
    let f = butterworth::lowpass::<f64>(2, 50.0, 800.0).unwrap();
    assert!((f.dc_gain() - 1.0).abs() < 1e-14);
    assert!((f.response(2.0).phase_delay_s * 1e3 - 4.45).abs() < 0.005);
    assert!((f.response(15.0).phase_delay_s * 1e3 - 4.57).abs() < 0.005);
}
