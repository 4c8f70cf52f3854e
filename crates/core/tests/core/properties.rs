//! Property tests across the core (proptest): invariants that hold for every valid parameter
//! set, each checked against its closed form or definition.
//!
//! - Linearity and time invariance of the steady-state rate filter and the Butterworth cascade.
//! - Covariance of the time-varying and bias-aware filters stays symmetric and positive.
//! - Unit DC gain of every low-pass (Butterworth, PT1, the Kalman gyro path).
//! - Bounded output for bounded input (BIBO) of the Butterworth cascade.
//! - The array solver is invariant under a rotation of the whole layout (α rotates with it).
//! - Constructors never panic on arbitrary parameters; they return an error or a working filter
//!   (the flight-controller filters also step arbitrary samples without panicking).

use gyroaid_core::FrequencyResponse;
use gyroaid_core::accel::{AccelArray, AccelMount};
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman, Sym2};
use gyroaid_core::biquad::SosState;
use gyroaid_core::butterworth::{self, PassBand};
use gyroaid_core::kalman::{RateKalman, RateKalmanConfig, SteadyRateState, SteadyStateRate};
use gyroaid_core::pt1::Pt1;
use gyroaid_core::{Axis, Error};
use proptest::prelude::*;

fn steady(k: f64) -> SteadyStateRate<f64> {
    SteadyStateRate::with_gain(1.0 / 800.0, k).unwrap()
}

fn run_steady(f: &SteadyStateRate<f64>, z: &[f64], a: &[f64]) -> Vec<f64> {
    let mut s = SteadyRateState::default();
    z.iter()
        .zip(a)
        .map(|(&z, &a)| f.step(&mut s, z, a))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn steady_filter_is_linear(
        k in 1e-4f64..1.0,
        z1 in prop::collection::vec(-1.0f64..1.0, 64),
        z2 in prop::collection::vec(-1.0f64..1.0, 64),
        a1 in prop::collection::vec(-10.0f64..10.0, 64),
        c in -3.0f64..3.0,
    ) {
        let f = steady(k);
        let y1 = run_steady(&f, &z1, &a1);
        let y2 = run_steady(&f, &z2, &vec![0.0; 64]);
        let zs: Vec<f64> = z1.iter().zip(&z2).map(|(a, b)| a + c * b).collect();
        let y = run_steady(&f, &zs, &a1);
        for i in 0..64 {
            prop_assert!((y[i] - (y1[i] + c * y2[i])).abs() <= 1e-12 * (1.0 + y[i].abs()));
        }
    }

    #[test]
    fn butterworth_is_time_invariant_and_bounded(
        order in 1usize..=8,
        cutoff in 0.01f64..0.45,
        x in prop::collection::vec(-1.0f64..1.0, 200),
        shift in 1usize..20,
    ) {
        let f = butterworth::lowpass::<f64>(order, cutoff * 1000.0, 1000.0).unwrap();
        let mut y = vec![0.0; x.len()];
        f.process_slice(&mut SosState::new(), &x, &mut y);
        let mut xs = vec![0.0; shift];
        xs.extend_from_slice(&x);
        let mut ys = vec![0.0; xs.len()];
        f.process_slice(&mut SosState::new(), &xs, &mut ys);
        for i in 0..x.len() {
            prop_assert!((ys[i + shift] - y[i]).abs() <= 1e-12 * (1.0 + y[i].abs()));
        }
        // BIBO: |y| ≤ Σ|h| · max|x|, with Σ|h| bounded by the l1 norm of the impulse response.
        let mut h = vec![0.0; 20000];
        let mut imp = vec![0.0; 20000];
        imp[0] = 1.0;
        f.process_slice(&mut SosState::new(), &imp, &mut h);
        let l1: f64 = h.iter().map(|v| v.abs()).sum();
        prop_assert!(y.iter().all(|v| v.abs() <= l1 * 1.0 + 1e-9));
    }

    #[test]
    fn low_passes_have_unit_dc_gain(
        order in 1usize..=8,
        cutoff in 0.001f64..0.45,
        k in 1e-4f64..1.0,
    ) {
        let fs = 800.0;
        let bw = butterworth::lowpass::<f64>(order, cutoff * fs, fs).unwrap();
        prop_assert!((bw.dc_gain() - 1.0).abs() < 1e-9);
        prop_assert!((bw.response(1e-9 * fs).gain - 1.0).abs() < 1e-9);
        let hp = butterworth::design::<f64>(PassBand::HighPass, order, cutoff * fs, fs).unwrap();
        prop_assert!(hp.dc_gain().abs() < 1e-9);
        let pt1 = Pt1::<f64>::new(cutoff * fs, fs).unwrap();
        prop_assert!((pt1.response(0.0).gain - 1.0).abs() < 1e-12);
        prop_assert!((steady(k).gyro_path_response(0.0).gain - 1.0).abs() < 1e-12);
    }

    #[test]
    fn covariances_stay_symmetric_positive(
        r in 1e-8f64..1.0,
        q in 0.0f64..1e3,
        qb in 1e-12f64..1e-2,
        z in prop::collection::vec(prop::option::weighted(0.9, -1.0f64..1.0), 300),
        a in prop::collection::vec(prop::option::weighted(0.9, -10.0f64..10.0), 300),
    ) {
        let cfg = RateKalmanConfig::physical(1.0 / 800.0, r, q);
        let kf = RateKalman::<f64>::new(cfg).unwrap();
        let mut s = kf.state(0.0, 1.0);
        let bf = BiasAwareKalman::<f64>::new(BiasAwareConfig { rate: cfg, bias_q_per_step: qb }).unwrap();
        let mut b = bf.state(0.0, 0.0, Sym2 { p00: 1.0, p01: 0.0, p11: 1.0 });
        for i in 0..z.len() {
            let zi = z[i].unwrap_or(f64::NAN);
            let ai = a[i].unwrap_or(f64::NAN);
            let x = kf.step(&mut s, zi, ai);
            prop_assert!(x.is_finite() && s.p > 0.0 && s.p.is_finite());
            let y = bf.step(&mut b, zi, ai);
            prop_assert!(y.is_finite());
            let p = b.p;
            prop_assert!(p.p00 > 0.0 && p.p11 > 0.0);
            // Positive definite: determinant ≥ 0 to rounding.
            prop_assert!(p.p00 * p.p11 - p.p01 * p.p01 >= -1e-12 * p.p00 * p.p11);
        }
    }

    #[test]
    fn array_solution_rotates_with_the_layout(
        seed_positions in prop::collection::vec(-0.1f64..0.1, 24),
        seed_axes in prop::collection::vec(-1.0f64..1.0, 24),
        angles in prop::collection::vec(-3.0f64..3.0, 3),
        readings in prop::collection::vec(-20.0f64..20.0, 8),
        omega in prop::collection::vec(-5.0f64..5.0, 3),
    ) {
        let rot = rotation(angles[0], angles[1], angles[2]);
        let mounts: Vec<AccelMount<f64>> = (0..8)
            .map(|i| AccelMount {
                position_m: [seed_positions[3 * i], seed_positions[3 * i + 1], seed_positions[3 * i + 2]],
                axis: [seed_axes[3 * i], seed_axes[3 * i + 1], seed_axes[3 * i + 2]],
            })
            .collect();
        let rotated: Vec<AccelMount<f64>> = mounts
            .iter()
            .map(|m| AccelMount { position_m: apply(&rot, m.position_m), axis: apply(&rot, m.axis) })
            .collect();
        let all = [Axis::X, Axis::Y, Axis::Z];
        let (Ok(a), Ok(b)) = (AccelArray::<f64, 8>::new(&mounts, &all), AccelArray::<f64, 8>::new(&rotated, &all)) else {
            // Degenerate random layouts are refused in both frames alike.
            prop_assert_eq!(
                AccelArray::<f64, 8>::new(&mounts, &all).is_ok(),
                AccelArray::<f64, 8>::new(&rotated, &all).is_ok()
            );
            return Ok(());
        };
        let w = [omega[0], omega[1], omega[2]];
        let sa = a.solve(&readings, w).unwrap();
        let sb = b.solve(&readings, apply(&rot, w)).unwrap();
        let expect = apply(&rot, sa.angular_accel_rad_s2);
        // Random layouts can be ill-conditioned (near-degenerate but accepted): 1e-6 relative
        // allows condition numbers up to about 1e9 in f64.
        for k in 0..3 {
            prop_assert!((sb.angular_accel_rad_s2[k] - expect[k]).abs() <= 1e-6 * (1.0 + expect[k].abs()));
        }
    }

    #[test]
    fn constructors_never_panic(
        fs in prop::num::f64::ANY,
        fc in prop::num::f64::ANY,
        order in 0usize..12,
        r in prop::num::f64::ANY,
        q in prop::num::f64::ANY,
    ) {
        let _ = butterworth::lowpass::<f32>(order, fc, fs);
        let _ = Pt1::<f32>::new(fc, fs);
        let cfg = RateKalmanConfig::physical(1.0 / fs, r, q);
        if let Ok(kf) = RateKalman::<f32>::new(cfg) {
            let mut s = kf.state(0.0, 1.0);
            let x = kf.step(&mut s, 0.1, 0.2);
            prop_assert!(x.is_finite());
        }
        let e: Result<AccelArray<f64, 4>, Error> = AccelArray::new(&[], &[Axis::X]);
        prop_assert!(e.is_err());
    }

    #[test]
    fn fc_filters_never_panic(
        fs in prop::num::f64::ANY,
        a in prop::num::f64::ANY,
        b in prop::num::f64::ANY,
        q in prop::num::f64::ANY,
        x in prop::num::f32::ANY,
    ) {
        use gyroaid_core::RateFilter;
        let _ = gyroaid_core::notch::design::<f32>(a, b, fs).map(|f| f.step(&mut f.start(0.0), x, 0.0));
        let _ = gyroaid_core::pt_n::Pt3::<f32>::new(a, fs).map(|f| f.step(&mut f.start(0.0), x, 0.0));
        let dynamic = gyroaid_core::dyn_notch::DynamicNotchConfig { sample_rate_hz: fs, min_hz: a, max_hz: b, q };
        if let Ok(f) = gyroaid_core::dyn_notch::DynamicNotch::<f32, 16, 2>::new(dynamic) {
            let mut s = f.start(0.0);
            for k in 0..64 {
                f.step(&mut s, if k % 3 == 0 { x } else { -x }, 0.0);
            }
        }
        let rpm = gyroaid_core::rpm::RpmNotchConfig {
            sample_rate_hz: fs, q, min_hz: a, fade_range_hz: b, motor_lpf_hz: Some(a),
        };
        if let Ok(f) = gyroaid_core::rpm::RpmNotch::<f32, 2, 3>::new(rpm) {
            let mut s = f.start(0.0);
            f.step_rpm(&mut s, x, &[x, a as f32]);
        }
    }
}

fn rotation(a: f64, b: f64, c: f64) -> [[f64; 3]; 3] {
    let (sa, ca) = a.sin_cos();
    let (sb, cb) = b.sin_cos();
    let (sc, cc) = c.sin_cos();
    let rz = [[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]];
    let ry = [[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]];
    let rx = [[1.0, 0.0, 0.0], [0.0, cc, -sc], [0.0, sc, cc]];
    mul(&mul(&rz, &ry), &rx)
}

fn mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

fn apply(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    ]
}

/// Regression (fuzz target `filter_step`, crash-ccc337a5): a sample period of 1.4e277 s passed
/// validation and made the bias-aware filter's `T²·P` overflow to NaN. Such periods are now
/// refused with an error naming the parameter.
#[test]
fn bias_aware_refuses_an_overflowing_sample_period() {
    let cfg = RateKalmanConfig {
        sample_period_s: 1.3952723466480317e277,
        r: 2261634.5098039475,
        q: 1.4111782168453345e277,
        process_noise: gyroaid_core::kalman::ProcessNoise::PaperLiteral,
        innovation_gate: Some(1.0655986759130982e-255),
        missing_accel_q: Some(6.5947378298252455e-96),
    };
    let e = BiasAwareKalman::<f64>::new(BiasAwareConfig {
        rate: cfg,
        bias_q_per_step: 1e-6,
    })
    .unwrap_err();
    assert!(
        matches!(
            e,
            Error::OutOfRange {
                parameter: "sample_period_s",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(RateKalman::<f64>::new(cfg).is_err());
}

/// Regression (fuzz target `filter_step`, crash-f2906e7b): with `R` and `q_b` near the bottom
/// of the f64 range the (1, 1) covariance element of the bias-aware filter cancelled to a
/// negative value and the next gain became NaN. The covariance is now kept positive
/// semi-definite.
#[test]
fn bias_aware_covariance_stays_positive_with_tiny_noise() {
    let cfg = RateKalmanConfig {
        sample_period_s: 34.509803921568626,
        r: 8.155231063068086e-274,
        q: 1.0842021724855044e-19,
        process_noise: gyroaid_core::kalman::ProcessNoise::Physical,
        innovation_gate: None,
        missing_accel_q: None,
    };
    let bf = BiasAwareKalman::<f64>::new(BiasAwareConfig {
        rate: cfg,
        bias_q_per_step: 1.570640733530638e-307,
    })
    .unwrap();
    let mut s = bf.state(
        0.0,
        0.0,
        Sym2 {
            p00: 1.0,
            p01: 0.0,
            p11: 1.0,
        },
    );
    let inputs = [
        (0.0, 0.0),
        (1.5306383628346907e-18, 1.5306383611560062e-18),
        (1.48539705664e-313, 0.0),
        (1.9556313209536e-310, f64::NAN),
        (f64::NAN, f64::NAN),
        (f64::NAN, 131072.0),
        (2.121971665e-314, 0.0),
        (0.0, 1.5307589348947066e-18),
    ];
    for (z, a) in inputs {
        let x = bf.step(&mut s, z, a);
        assert!(x.is_finite(), "{x} with P = {:?}", s.p);
        assert!(
            s.p.p00 >= 0.0
                && s.p.p11 >= 0.0
                && s.p.p00 * s.p.p11 >= s.p.p01 * s.p.p01 * (1.0 - 1e-12)
        );
    }
}
