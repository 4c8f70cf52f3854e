//! The `RateFilter` interface on every core filter: the block method against the filter's own
//! step, the start state against a constant input, missing samples, responses, gains; and the
//! crossover function against two independent numeric methods (bisection on the step response
//! and on the analytic gain).

use gyroaid_core::FrequencyResponse;
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman};
use gyroaid_core::biquad::Sos;
use gyroaid_core::butterworth;
use gyroaid_core::chain::Chain;
use gyroaid_core::dyn_notch::{DynamicNotch, DynamicNotchConfig};
use gyroaid_core::filter::{PassThrough, RateFilter, crossover_hz};
use gyroaid_core::guard::{GuardConfig, GuardedRate};
use gyroaid_core::kalman::{RateKalman, RateKalmanConfig, SteadyStateRate};
use gyroaid_core::notch;
use gyroaid_core::pt_n::{Pt2, Pt3};
use gyroaid_core::pt1::Pt1;
use gyroaid_core::rpm::{RpmNotch, RpmNotchConfig};
use gyroaid_core::units::{RAD_PER_DEG, STANDARD_GRAVITY_M_S2};
use gyroaid_testkit::close::{assert_close, rel};
use num_complex::Complex;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const FS_HZ: f64 = 800.0;
const T_S: f64 = 1.0 / FS_HZ;

/// The default platform's noise: R from 0.005 °/s/√Hz, Q from two 300 µg accelerometers over
/// a 0.1 m baseline.
fn default_r_q() -> (f64, f64) {
    let n = 0.005 * RAD_PER_DEG;
    let sigma_a = 300e-6 * STANDARD_GRAVITY_M_S2;
    (n * n * FS_HZ / 2.0, 2.0 * sigma_a * sigma_a / (0.1 * 0.1))
}

fn kalman_config() -> RateKalmanConfig {
    let (r, q) = default_r_q();
    let mut c = RateKalmanConfig::physical(T_S, r, q);
    c.innovation_gate = Some(25.0);
    c
}

/// A noisy 2 Hz sine (gyro) and its derivative (acceleration), with missing gyro samples (one
/// of them a whole run, one infinite) and missing accelerations, and one gyro spike.
fn inputs(n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let (r, q) = default_r_q();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let gn = Normal::new(0.0, r.sqrt()).unwrap();
    let an = Normal::new(0.0, q.sqrt()).unwrap();
    let w = std::f64::consts::TAU * 2.0;
    let mut gyro = Vec::with_capacity(n);
    let mut accel = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * T_S;
        gyro.push(RAD_PER_DEG * (w * t).sin() + gn.sample(&mut rng));
        accel.push(RAD_PER_DEG * w * (w * t).cos() + an.sample(&mut rng));
    }
    for k in [17, 300, 301, 302, 700] {
        gyro[k] = f64::NAN;
    }
    gyro[555] = f64::INFINITY;
    gyro[900] += 1.0; // a spike for the gates
    for k in [40, 41, 800] {
        accel[k] = f64::NAN;
    }
    (gyro, accel)
}

/// Sample by sample through `step`, acceleration NaN past the end of `accel`.
fn by_steps<F: RateFilter<f64>>(f: &F, s: &mut F::State, gyro: &[f64], accel: &[f64]) -> Vec<f64> {
    (0..gyro.len())
        .map(|k| f.step(s, gyro[k], accel.get(k).copied().unwrap_or(f64::NAN)))
        .collect()
}

/// Same finite values (to `tol` relative, 1 mrad/s floor), and the same non-finite ones in the
/// same places (an infinite gyro sample is not missing for the Kalman filters: it poisons
/// the estimate unless a gate rejects it).
#[track_caller]
fn assert_same(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (k, (&x, &y)) in a.iter().zip(b).enumerate() {
        if !x.is_finite() || !y.is_finite() {
            assert!(
                x == y || (x.is_nan() && y.is_nan()),
                "{what}, sample {k}: {x} vs {y}"
            );
        } else {
            assert_close(x, y, tol, 1e-3, &format!("{what}, sample {k}"));
        }
    }
}

/// The checks every rate filter passes; `tol` is what its block method promises against its
/// step (0: bit for bit).
fn check_filter<F: RateFilter<f64>>(name: &str, f: &F, tol: f64) {
    let n = 2048 + 77; // full blocks of 256 and a tail
    let (gyro, accel) = inputs(n, 7);
    let x0 = 0.01;

    // The block method against the step, with the whole acceleration, a short one and none.
    for m in [n, 1000, 0] {
        let mut s_block = f.start(x0);
        let mut out = vec![0.0; n];
        f.step_slice(&mut s_block, &gyro, &accel[..m], &mut out);
        let mut s_step = f.start(x0);
        let steps = by_steps(f, &mut s_step, &gyro, &accel[..m]);
        assert_same(&out, &steps, tol, &format!("{name}, acceleration of {m}"));
        assert_eq!(
            f.counts(&s_block),
            f.counts(&s_step),
            "{name}: counts, acceleration of {m}"
        );
    }
    // A shorter output slice bounds the block; the state goes on from there.
    let mut s = f.start(x0);
    let mut head = vec![0.0; 500];
    f.step_slice(&mut s, &gyro, &accel, &mut head);
    let mut s_ref = f.start(x0);
    let steps = by_steps(f, &mut s_ref, &gyro[..500], &accel);
    assert_same(&head, &steps, tol, &format!("{name}, short output"));
    assert_close(
        f.step(&mut s, 0.02, 0.0),
        f.step(&mut s_ref, 0.02, 0.0),
        tol,
        1e-3,
        &format!("{name}, after a short block"),
    );

    // Started at a rate, a constant input at that rate stays there: no start-up transient.
    let rate = 0.3;
    let mut s = f.start(rate);
    let mut out = vec![0.0; 3000];
    f.step_slice(&mut s, &vec![rate; 3000], &vec![0.0; 3000], &mut out);
    for (k, &y) in out.iter().enumerate() {
        assert_close(
            y,
            rate,
            1e-12,
            0.0,
            &format!("{name}: started at the rate, sample {k}"),
        );
    }
    // Reset is the start state.
    let mut s = f.start(x0);
    by_steps(f, &mut s, &gyro[..600], &accel);
    f.reset(&mut s, rate);
    let mut fresh = f.start(rate);
    let after_reset = by_steps(f, &mut s, &gyro, &accel);
    let from_start = by_steps(f, &mut fresh, &gyro, &accel);
    assert_same(&after_reset, &from_start, 0.0, &format!("{name}: reset"));

    // Responses: every rate filter passes DC (the bias-aware filter's two poles near z = 1
    // cost a few digits); only the aided ones have an acceleration path.
    assert_close(f.gyro_response(0.0).gain, 1.0, 1e-10, 0.0, name);
    assert_eq!(
        f.accel_response(10.0).is_some(),
        f.uses_acceleration(),
        "{name}"
    );
    if let (Some(k), Some(a)) = (f.steady_gain(), f.accel_response(1.0)) {
        assert!(k > 0.0 && k <= 1.0, "{name}: K = {k}");
        assert!(a.gain.is_finite(), "{name}");
        assert_close(
            f.crossover_hz().unwrap(),
            crossover_hz(k, f.sample_rate_hz()),
            0.0,
            0.0,
            &format!("{name}: crossover"),
        );
    } else {
        assert!(
            f.steady_gain().is_none() && f.crossover_hz().is_none(),
            "{name}"
        );
    }
    assert_eq!(f.lag_samples(), 0, "{name}");
    assert_close(f.sample_rate_hz(), FS_HZ, 1e-15, 0.0, name);
}

#[test]
fn every_core_filter_keeps_the_interface() {
    let kf = RateKalman::<f64>::new(kalman_config()).unwrap();
    check_filter("time-varying Kalman", &kf, 0.0);
    // The steady filter's block reassociates its recursion (four interleaved chains).
    check_filter("steady-state Kalman", &kf.steady(), 1e-12);
    let aware = BiasAwareKalman::<f64>::new(BiasAwareConfig {
        rate: kalman_config(),
        bias_q_per_step: 1e-9,
    })
    .unwrap();
    check_filter("bias-aware Kalman", &aware, 0.0);
    check_filter("steady bias-aware", &aware.steady(), 0.0);
    let guard = GuardedRate::<f64>::new(GuardConfig::new(kalman_config())).unwrap();
    check_filter("guarded Kalman", &guard, 0.0);
    let bw: Sos<f64> = butterworth::lowpass(2, 50.0, FS_HZ).unwrap();
    check_filter("Butterworth", &bw, 0.0);
    check_filter(
        "Butterworth 5th order",
        &butterworth::lowpass::<f64>(5, 80.0, FS_HZ).unwrap(),
        0.0,
    );
    check_filter("PT1", &Pt1::<f64>::new(50.0, FS_HZ).unwrap(), 0.0);
    check_filter(
        "pass-through",
        &PassThrough::<f64>::new(FS_HZ).unwrap(),
        0.0,
    );
    // The flight-controller filters.
    check_filter("PT2", &Pt2::<f64>::new(60.0, FS_HZ).unwrap(), 0.0);
    check_filter("PT3", &Pt3::<f64>::new(60.0, FS_HZ).unwrap(), 0.0);
    let notch = notch::design::<f64>(120.0, 30.0, FS_HZ).unwrap();
    check_filter("notch", &notch, 0.0);
    let dynamic = DynamicNotchConfig {
        min_hz: 40.0,
        max_hz: 300.0,
        ..DynamicNotchConfig::betaflight(FS_HZ)
    };
    check_filter(
        "dynamic notch",
        &DynamicNotch::<f64, 32, 3>::new(dynamic).unwrap(),
        0.0,
    );
    check_filter(
        "RPM notches",
        &RpmNotch::<f64, 4, 3>::new(RpmNotchConfig::betaflight(FS_HZ)).unwrap(),
        0.0,
    );
    let chain = Chain::new(Pt1::<f64>::new(90.0, FS_HZ).unwrap(), notch).unwrap();
    check_filter("PT1 + notch", &chain, 0.0);
}

#[test]
fn time_varying_filters_start_at_their_steady_gain() {
    // No transient in the gain either: the first update uses the converged K.
    let kf = RateKalman::<f64>::new(kalman_config()).unwrap();
    let mut s = kf.start(0.0);
    kf.step(&mut s, 1e-3, 0.0);
    assert_close(s.k, kf.steady_state_gain(), 1e-12, 0.0, "first gain");
    // The bias-aware filter starts at its steady rate variance, the bias unknown.
    let aware = BiasAwareKalman::<f64>::new(BiasAwareConfig {
        rate: kalman_config(),
        bias_q_per_step: 1e-9,
    })
    .unwrap();
    let s = aware.start(0.2);
    let prior = aware.steady_state_prior();
    assert_eq!(
        (s.rate, s.bias, s.p.p00, s.p.p01),
        (0.2, 0.0, prior.p00, prior.p01)
    );
    assert!(s.p.p11 >= gyroaid_core::bias::START_BIAS_VARIANCE_RAD2_S4);
}

#[test]
fn low_passes_hold_their_state_through_missing_samples() {
    let bw: Sos<f64> = butterworth::lowpass(4, 40.0, FS_HZ).unwrap();
    let pt1 = Pt1::<f64>::new(40.0, FS_HZ).unwrap();
    let mut s = bw.start(0.1);
    let mut p = pt1.start(0.1);
    for z in [0.2, 0.15, 0.3] {
        bw.step(&mut s, z, 0.0);
        pt1.step(&mut p, z, 0.0);
    }
    for missing in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let (before, before_p) = (s, p);
        assert!(bw.step(&mut s, missing, 0.0).is_nan());
        assert!(pt1.step(&mut p, missing, 0.0).is_nan());
        assert_eq!((s, p), (before, before_p), "{missing}");
    }
    // The Kalman filter predicts through a missing gyro sample instead: x = x + T α.
    let kf = RateKalman::<f64>::new(kalman_config()).unwrap();
    let mut s = kf.start(0.1);
    assert_close(
        kf.step(&mut s, f64::NAN, 2.0),
        0.1 + T_S * 2.0,
        1e-15,
        0.0,
        "predict",
    );
    assert_eq!(kf.counts(&s).unwrap().missing_gyro, 1);
}

#[test]
fn aided_filters_are_complementary_through_the_interface() {
    // With α the backward difference of the rate the two paths sum to one, H_g + H_a (1 − z⁻¹)/T.
    let kf = RateKalman::<f64>::new(kalman_config()).unwrap();
    let aware = BiasAwareKalman::<f64>::new(BiasAwareConfig {
        rate: kalman_config(),
        bias_q_per_step: 1e-9,
    })
    .unwrap();
    let guard = GuardedRate::<f64>::new(GuardConfig::new(kalman_config())).unwrap();
    fn total<F: RateFilter<f64>>(f: &F, freq_hz: f64) -> Complex<f64> {
        let w = std::f64::consts::TAU * freq_hz / FS_HZ;
        let diff = (Complex::new(1.0, 0.0) - Complex::new(w.cos(), -w.sin())) / T_S;
        f.gyro_response(freq_hz).h + f.accel_response(freq_hz).unwrap().h * diff
    }
    for freq_hz in [0.05, 3.0, 40.0, 390.0] {
        for (name, t) in [
            ("Kalman", total(&kf, freq_hz)),
            ("steady", total(&kf.steady(), freq_hz)),
            ("bias-aware", total(&aware, freq_hz)),
            ("steady bias-aware", total(&aware.steady(), freq_hz)),
            ("guard", total(&guard, freq_hz)),
        ] {
            assert!((t - 1.0).norm() < 1e-10, "{name} at {freq_hz} Hz: {t}");
        }
    }
}

/// Bisection for the root of an increasing `g` on `[lo, hi]`, to the last bit.
fn bisect(mut lo: f64, mut hi: f64, g: impl Fn(f64) -> f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) < 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

#[test]
fn crossover_is_the_step_response_time_constant() {
    // The steady filter's step response is 1 − (1 − K)^{k+1}; the crossover is 1/(2πτ) for the
    // τ with which the exponential 1 − e^{−t/τ} passes through the simulated response at
    // t = (k + 1)T. τ is found by bisection on the simulated output, not from the formula.
    for k in [1e-4, 1e-3, 0.0294, 0.0884, 0.3, 0.7, 0.95] {
        let f = SteadyStateRate::<f64>::with_gain(T_S, k).unwrap();
        let mut s = f.start(0.0);
        let samples = ((1.0 / k) as usize).clamp(1, 20_000);
        let mut y = 0.0;
        for _ in 0..samples {
            y = f.step(&mut s, 1.0, 0.0);
        }
        let t = samples as f64 * T_S;
        let tau = bisect(1e-9, 1e6, |tau| (-t / tau).exp() - (1.0 - y));
        assert_close(
            crossover_hz(k, FS_HZ),
            1.0 / (std::f64::consts::TAU * tau),
            1e-9,
            0.0,
            &format!("crossover at K = {k}"),
        );
    }
}

#[test]
fn crossover_against_the_minus_3_db_point_of_the_gyro_path() {
    // Bisection on the analytic gain of the gyro path K/(1 − (1 − K)z⁻¹) for its −3 dB point:
    // the closed form arccos(1 − K²/(2(1 − K)))·fs/2π, within 0.1 % of the crossover for
    // K ≤ 0.1 and above it beyond.
    for k in [1e-3, 0.01, 0.0294, 0.0884, 0.1, 0.3, 0.6] {
        let f = SteadyStateRate::<f64>::with_gain(T_S, k).unwrap();
        let f3 = bisect(0.0, FS_HZ / 2.0, |hz| {
            std::f64::consts::FRAC_1_SQRT_2 - f.gyro_path_response(hz).gain
        });
        let closed = (1.0 - k * k / (2.0 * (1.0 - k))).acos() * FS_HZ / std::f64::consts::TAU;
        assert_close(f3, closed, 1e-9, 0.0, &format!("−3 dB at K = {k}"));
        let fc = crossover_hz(k, FS_HZ);
        assert!(
            f3 >= fc,
            "K = {k}: −3 dB at {f3} Hz below the crossover {fc} Hz"
        );
        if k <= 0.1 {
            assert!(rel(f3, fc) < 1e-3, "K = {k}: {f3} vs {fc}");
        }
    }
    // At the paper's numbers the first-order K·fs/2π is 4.5 % low.
    let kf = RateKalman::<f64>::new(RateKalmanConfig::paper_literal()).unwrap();
    let k = kf.steady_state_gain();
    let fc = crossover_hz(k, FS_HZ);
    assert_close(fc, 11.78, 1e-3, 0.0, "paper-literal crossover, Hz");
    let first_order = k * FS_HZ / std::f64::consts::TAU;
    assert!(
        (first_order / fc - 1.0 + 0.0449).abs() < 5e-4,
        "{first_order} vs {fc}"
    );
}

#[test]
fn crossover_outside_its_domain() {
    assert_eq!(crossover_hz(0.0, FS_HZ), 0.0);
    assert_eq!(crossover_hz(1.0, FS_HZ), f64::INFINITY);
    for k in [-0.1, 1.0 + 1e-12, f64::NAN, f64::INFINITY] {
        assert!(crossover_hz(k, FS_HZ).is_nan(), "{k}");
    }
    // Small gains keep their relative accuracy (ln_1p), and f32 agrees with f64.
    assert_close(
        crossover_hz(1e-12, 1.0),
        1e-12 / std::f64::consts::TAU,
        1e-12,
        0.0,
        "tiny K",
    );
    for k in [1e-6, 0.0884, 0.9] {
        let c32 = f64::from(crossover_hz(k as f32, FS_HZ as f32));
        assert_close(c32, crossover_hz(k, FS_HZ), 1e-6, 0.0, "f32");
    }
}

#[test]
fn butterworth_block_is_bit_identical_to_the_sample_path() {
    // The section-by-section block path does the same arithmetic as the sample path.
    let bw: Sos<f64> = butterworth::lowpass(6, 30.0, FS_HZ).unwrap();
    let (gyro, _) = inputs(3000, 11);
    let mut s = bw.start(0.0);
    let mut out = vec![0.0; gyro.len()];
    bw.step_slice(&mut s, &gyro, &[], &mut out);
    let mut s2 = bw.start(0.0);
    for (k, &z) in gyro.iter().enumerate() {
        let y = RateFilter::step(&bw, &mut s2, z, f64::NAN);
        assert!(
            y.to_bits() == out[k].to_bits() || (y.is_nan() && out[k].is_nan()),
            "{k}"
        );
    }
    assert_eq!(s, s2);
    // And the gyro path is the cascade's response.
    assert_eq!(bw.gyro_response(33.0), bw.response(33.0));
}
