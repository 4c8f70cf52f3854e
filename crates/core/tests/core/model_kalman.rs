//! The model filter against independent references: scipy's `solve_discrete_are` and
//! filterpy 2.0.0's `KalmanFilter` (`reference/optimal/dare.json`, `filterpy.json`, made by
//! `reference/optimal/make_optimal_goldens.py`), closed forms for missing samples, and the
//! frequency response against a direct evaluation and a numerically unwrapped phase.
//!
//! Tolerances: Riccati solutions 1e-9 of the largest entry of `P` (doubling against scipy's
//! generalized Schur method on models whose `P` spans up to 12 decades); traces 1e-9 of the
//! trace's largest value (2000 steps of a contracting recursion); `f32` 1e-4.

use crate::common::floats;
use gyroaid_core::Error;
use gyroaid_core::model_kalman::{DiscreteModel, ModelKalman, dare};
use num_complex::Complex64;
use serde_json::Value;

fn golden(name: &str) -> Value {
    gyroaid_testkit::golden::json(&format!("optimal/{name}"))
}

fn flat(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().flat_map(floats).collect()
}

fn fixed<const R: usize, const C: usize>(v: &Value) -> [[f64; C]; R] {
    let f = flat(v);
    assert_eq!(f.len(), R * C);
    core::array::from_fn(|i| core::array::from_fn(|j| f[i * C + j]))
}

fn model<const N: usize, const M: usize>(case: &Value) -> DiscreteModel<N, M> {
    DiscreteModel {
        sample_period_s: 1.0 / 800.0,
        phi: fixed(&case["phi"]),
        q: fixed(&case["q"]),
        h: fixed(&case["h"]),
        r: fixed(&case["r"]),
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn riccati_solutions_match_scipy() {
    let g = golden("dare.json");
    let cases = g["cases"].as_array().unwrap();
    assert!(cases.len() >= 17);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let n = case["n"].as_u64().unwrap() as usize;
        let m = case["m"].as_u64().unwrap() as usize;
        let (phi, q, h, r) = (
            flat(&case["phi"]),
            flat(&case["q"]),
            flat(&case["h"]),
            flat(&case["r"]),
        );
        let want = flat(&case["p"]);
        let mut p = vec![0.0; n * n];
        let mut work = vec![0.0; dare::work_len(n, m).max(dare::gains_work_len(n, m))];
        let it = dare::solve(n, m, &phi, &q, &h, &r, &mut p, &mut work).unwrap();
        let scale = max_abs(&want);
        for (i, (a, b)) in p.iter().zip(&want).enumerate() {
            assert!(
                (a - b).abs() <= 1e-9 * scale,
                "{name}: P[{i}] = {a:e}, scipy {b:e} ({it} iterations)"
            );
        }
        let (mut k, mut cl, mut post, mut single) = (
            vec![0.0; n * m],
            vec![0.0; n * n],
            vec![0.0; n * n],
            vec![0.0; m * n],
        );
        dare::gains(
            n,
            m,
            &phi,
            &h,
            &r,
            &p,
            dare::GainsOut {
                gain: &mut k,
                closed_loop: &mut cl,
                p_posterior: &mut post,
                single_channel_gain: &mut single,
            },
            &mut work[..dare::gains_work_len(n, m)],
        )
        .unwrap();
        let (kw, pw) = (flat(&case["k"]), flat(&case["p_posterior"]));
        let (ks, ps) = (max_abs(&kw), max_abs(&pw));
        for (a, b) in k.iter().zip(&kw) {
            assert!((a - b).abs() <= 1e-8 * ks, "{name}: K {a:e} vs {b:e}");
        }
        for (a, b) in post.iter().zip(&pw) {
            assert!((a - b).abs() <= 1e-8 * ps, "{name}: P⁺ {a:e} vs {b:e}");
        }
    }
}

#[test]
fn fixed_size_steady_state_matches_scipy() {
    let case = default_case();
    let s = model::<4, 2>(&case).steady_state().unwrap();
    let want: [[f64; 4]; 4] = fixed(&case["p"]);
    let k: [[f64; 2]; 4] = fixed(&case["k"]);
    let scale = max_abs(want.as_flattened());
    for i in 0..4 {
        for j in 0..4 {
            assert!((s.p_prior[i][j] - want[i][j]).abs() <= 1e-9 * scale);
        }
        for j in 0..2 {
            assert!((s.gain[i][j] - k[i][j]).abs() <= 1e-8 * k[i][j].abs().max(1e-3));
        }
    }
    eprintln!("doubling iterations: {}", s.iterations);
    assert!(s.iterations < 40, "{}", s.iterations);
}

fn trace<const N: usize, const M: usize>(case: &Value) {
    let name = case["name"].as_str().unwrap();
    let kf = ModelKalman::<f64, N, M>::new(&model::<N, M>(case)).unwrap();
    let z = case["z"].as_array().unwrap();
    let x_ref = case["x"].as_array().unwrap();
    let mut s = kf.state_zero();
    let mut s32 = ModelKalman::<f32, N, M>::new(&model::<N, M>(case))
        .unwrap()
        .state_zero();
    let kf32 = ModelKalman::<f32, N, M>::new(&model::<N, M>(case)).unwrap();
    let mut scale = [0.0f64; N];
    for x in x_ref {
        for (sc, v) in scale.iter_mut().zip(floats(x)) {
            *sc = sc.max(v.abs());
        }
    }
    for (i, (zi, xi)) in z.iter().zip(x_ref).enumerate() {
        let zi = floats(zi);
        let zz: [f64; M] = core::array::from_fn(|j| zi[j]);
        let rate = kf.step(&mut s, zz);
        let r32 = kf32.step(&mut s32, zz.map(|v| v as f32));
        let xi = floats(xi);
        for j in 0..N {
            assert!(
                (s.x[j] - xi[j]).abs() <= 1e-9 * scale[j],
                "{name} step {i} state {j}: {:e} vs filterpy {:e}",
                s.x[j],
                xi[j]
            );
        }
        assert_eq!(rate, s.x[0]);
        assert!(
            (f64::from(r32) - xi[0]).abs() <= 1e-4 * scale[0],
            "{name} step {i}: f32 {r32:e} vs {:e}",
            xi[0]
        );
    }
}

#[test]
fn traces_match_filterpy() {
    let g = golden("filterpy.json");
    let cases = g["cases"].as_array().unwrap();
    trace::<4, 2>(&cases[0]);
    trace::<3, 1>(&cases[1]);
}

fn default_case() -> Value {
    golden("dare.json")["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "default platform x, 4 states")
        .unwrap()
        .clone()
}

fn default_model() -> DiscreteModel<4, 2> {
    model(&default_case())
}

#[test]
fn missing_samples_predict_or_update_with_one_channel() {
    let m = default_model();
    let kf = ModelKalman::<f64, 4, 2>::new(&m).unwrap();
    let st = *kf.steady_state();
    let x0 = [0.01, 0.5, 0.011, 0.4];
    // Both missing: x = Φ x.
    let mut s = kf.state(x0);
    kf.step(&mut s, [f64::NAN, f64::INFINITY]);
    for i in 0..4 {
        let want: f64 = (0..4).map(|j| m.phi[i][j] * x0[j]).sum();
        assert!((s.x[i] - want).abs() <= 1e-15 * want.abs().max(1e-3));
    }
    assert_eq!(s.missing, [1, 1]);
    // Gyro missing: x = x⁻ + K_a (z_a − h_a x⁻), K_a = P h_aᵀ/(h_a P h_aᵀ + r_aa).
    let mut s = kf.state(x0);
    let za = 0.3;
    kf.step(&mut s, [f64::NAN, za]);
    let prior: Vec<f64> = (0..4)
        .map(|i| (0..4).map(|j| m.phi[i][j] * x0[j]).sum())
        .collect();
    let p = st.p_prior;
    let ph: Vec<f64> = (0..4)
        .map(|i| (0..4).map(|j| p[i][j] * m.h[1][j]).sum())
        .collect();
    let hph: f64 = (0..4).map(|i| m.h[1][i] * ph[i]).sum::<f64>() + m.r[1][1];
    let nu = za - (0..4).map(|i| m.h[1][i] * prior[i]).sum::<f64>();
    for i in 0..4 {
        let want = prior[i] + ph[i] / hph * nu;
        assert!((s.x[i] - want).abs() <= 1e-12 * want.abs().max(1e-3), "{i}");
    }
    assert_eq!(s.missing, [1, 0]);
}

#[test]
fn a_constant_input_keeps_the_dc_state() {
    let kf = ModelKalman::<f64, 4, 2>::new(&default_model()).unwrap();
    let z = [0.2, 0.0];
    let mut s = kf.state_for(z);
    let x0 = s.x;
    for _ in 0..1000 {
        kf.step(&mut s, z);
    }
    for i in 0..4 {
        assert!(
            (s.x[i] - x0[i]).abs() <= 1e-12,
            "{i}: {} vs {}",
            s.x[i],
            x0[i]
        );
    }
    assert!(
        (x0[0] - 0.2).abs() < 1e-9,
        "a constant gyro is the rate: {}",
        x0[0]
    );
}

#[test]
fn bad_models_are_named() {
    let good = default_model();
    let mut m = good;
    m.phi[1][2] = f64::NAN;
    assert_eq!(
        ModelKalman::<f32, 4, 2>::new(&m).unwrap_err(),
        Error::NonFinite { parameter: "phi" }
    );
    let mut m = good;
    m.q[0][0] = -1.0;
    assert_eq!(
        ModelKalman::<f32, 4, 2>::new(&m).unwrap_err(),
        Error::NotPositiveDefinite { parameter: "q" }
    );
    let mut m = good;
    m.r = [[1.0, 2.0], [2.0, 1.0]];
    assert_eq!(
        ModelKalman::<f32, 4, 2>::new(&m).unwrap_err(),
        Error::NotPositiveDefinite { parameter: "r" }
    );
    let mut m = good;
    m.sample_period_s = 0.0;
    assert!(matches!(
        ModelKalman::<f32, 4, 2>::new(&m).unwrap_err(),
        Error::NotPositive {
            parameter: "sample_period_s",
            ..
        }
    ));
    // An unstable mode the measurements cannot see: no stabilizing solution.
    let mut m = good;
    m.phi = [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.1, 0.0, 0.0],
        [0.0, 0.0, 0.5, 0.0],
        [0.0, 0.0, 0.0, 0.5],
    ];
    m.h = [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]];
    assert!(matches!(
        ModelKalman::<f32, 4, 2>::new(&m).unwrap_err(),
        Error::NoConvergence { .. }
    ));
    // Three measurements are not supported.
    let m3 = DiscreteModel::<4, 3> {
        sample_period_s: 1e-3,
        phi: good.phi,
        q: good.q,
        h: [[1.0, 0.0, 0.0, 0.0]; 3],
        r: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };
    assert!(matches!(
        ModelKalman::<f32, 4, 3>::new(&m3).unwrap_err(),
        Error::OutOfRange {
            parameter: "measurements",
            ..
        }
    ));
}

#[test]
fn response_matches_direct_evaluation_and_unwrapped_phase() {
    let kf = ModelKalman::<f64, 4, 2>::new(&default_model()).unwrap();
    let st = *kf.steady_state();
    let fs = 800.0;
    for input in 0..2 {
        // Direct: c (I − A w)⁻¹ K e_j by Cramer-free Gaussian elimination in complex numbers.
        let direct = |f: f64| -> Complex64 {
            let w = Complex64::from_polar(1.0, -core::f64::consts::TAU * f / fs);
            let mut a = [[Complex64::new(0.0, 0.0); 5]; 4];
            for i in 0..4 {
                for j in 0..4 {
                    let id = if i == j { 1.0 } else { 0.0 };
                    a[i][j] = Complex64::new(id, 0.0) - w * st.closed_loop[i][j];
                }
                a[i][4] = Complex64::new(st.gain[i][input], 0.0);
            }
            for c in 0..4 {
                let p = (c..4)
                    .max_by(|&x, &y| a[x][c].norm().total_cmp(&a[y][c].norm()))
                    .unwrap();
                a.swap(c, p);
                for r in 0..4 {
                    if r != c {
                        let f = a[r][c] / a[c][c];
                        for k in c..5 {
                            let v = a[c][k];
                            a[r][k] -= f * v;
                        }
                    }
                }
            }
            a[0][4] / a[0][0]
        };
        // Unwrap along a fine grid from near DC, as numpy.unwrap would.
        let grid: Vec<f64> = (0..=40_000)
            .map(|i| 1e-3 * (399.0f64 / 1e-3).powf(i as f64 / 40_000.0))
            .collect();
        let mut phase = direct(grid[0]).arg();
        let mut prev = phase;
        for (i, &f) in grid.iter().enumerate() {
            let h = direct(f);
            if i > 0 {
                let mut d = h.arg() - prev;
                d -= core::f64::consts::TAU * (d / core::f64::consts::TAU).round();
                phase += d;
            }
            prev = h.arg();
            if i % 4000 == 0 {
                let r = kf.path_response(input, f).unwrap();
                assert!(
                    (r.h - h).norm() <= 1e-10 * h.norm(),
                    "input {input} at {f} Hz"
                );
                assert!(
                    (r.phase_rad - phase).abs() < 1e-6,
                    "input {input} at {f} Hz: {} vs {phase}",
                    r.phase_rad
                );
                // Group delay against the phase's slope.
                let df = 1e-4 * f;
                let slope = (kf.path_response(input, f + df).unwrap().phase_rad
                    - kf.path_response(input, f - df).unwrap().phase_rad)
                    / (2.0 * core::f64::consts::TAU * df);
                assert!(
                    (r.group_delay_s + slope).abs() <= 1e-5 * r.group_delay_s.abs().max(1e-4),
                    "group delay {} vs {}",
                    r.group_delay_s,
                    -slope
                );
            }
        }
    }
    assert!(kf.path_response(2, 1.0).is_err());
}

fn gyro_only_model() -> DiscreteModel<3, 1> {
    let g = golden("dare.json");
    let case = g["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "default platform x, gyro only, 3 states")
        .unwrap()
        .clone();
    model(&case)
}

/// A noisy 3 Hz sine (gyro, rad/s) and its derivative (rad/s²) with missing samples.
fn noisy_inputs(n: usize) -> (Vec<f64>, Vec<f64>) {
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
    let noise = Normal::new(0.0, 1.0).unwrap();
    let w = core::f64::consts::TAU * 3.0;
    let mut gyro = Vec::with_capacity(n);
    let mut accel = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 / 800.0;
        gyro.push(0.1 * (w * t).sin() + 2e-3 * noise.sample(&mut rng));
        accel.push(0.1 * w * (w * t).cos() + 0.5 * noise.sample(&mut rng));
    }
    for k in [10, 400, 401, 999] {
        gyro[k] = f64::NAN;
    }
    gyro[555] = f64::INFINITY;
    for k in [40, 41, 700] {
        accel[k] = f64::NAN;
    }
    (gyro, accel)
}

/// `RateFilter` on the model filters: the trait's step is the filter's own step (checked
/// against filterpy above) bit for bit, and the block (the look-ahead recursion) equals it to
/// 1e-12 of the signal's scale (the same sums grouped differently), missing samples counted;
/// the gyro-only filter ignores `α`; the start state holds a constant rate (1e-9: the DC
/// solve's rounding); the responses are the filter's paths and pass DC (1e-9).
#[test]
fn model_filters_keep_the_rate_filter_interface() {
    use gyroaid_core::RateFilter;
    let n = 2000;
    let (gyro, accel) = noisy_inputs(n);
    let kf = ModelKalman::<f64, 4, 2>::new(&default_model()).unwrap();
    let g = ModelKalman::<f64, 3, 1>::new(&gyro_only_model()).unwrap();
    assert!(kf.uses_acceleration() && !g.uses_acceleration());
    assert_eq!((kf.lag_samples(), g.lag_samples()), (0, 0));
    assert_eq!(RateFilter::<f64>::sample_rate_hz(&kf), 800.0);

    // Two measurements: the trait's (gyro, α) is the model's z = [gyro, α].
    let mut s_trait = kf.start(0.0);
    let mut s_own = kf.state_for([0.0, 0.0]);
    let mut block = vec![0.0; n];
    kf.step_slice(&mut s_trait, &gyro, &accel, &mut block);
    // Not bit for bit: the block call runs 4 samples at a time (the look-ahead recursion of
    // `model_kalman::ahead`), which forms the same sums grouped differently, so the two paths
    // round differently. The filter is stable, so rounding differences stay near 1e-16 relative
    // and do not grow; the bound, 1e-12 of the signal's scale (0.1), leaves room for that. The
    // block against single steps at every offset and block length is
    // `lookahead_blocks_equal_sample_by_sample_steps`.
    for k in 0..n {
        let own = ModelKalman::step(&kf, &mut s_own, [gyro[k], accel[k]]);
        assert!(
            (block[k] - own).abs() <= 1e-12 * 0.1,
            "4 states, sample {k}: {} vs {own}",
            block[k]
        );
    }
    let c = kf.counts(&s_trait).unwrap();
    assert_eq!((c.missing_gyro, c.missing_accel, c.rejected), (5, 3, 0));

    // The gyro alone: α is ignored, whatever it is.
    let mut s_a = g.start(0.0);
    let mut s_b = g.start(0.0);
    let mut with_accel = vec![0.0; n];
    let mut without = vec![0.0; n];
    g.step_slice(&mut s_a, &gyro, &accel, &mut with_accel);
    g.step_slice(&mut s_b, &gyro, &[], &mut without);
    let mut s_own = g.state_for([0.0]);
    for k in 0..n {
        let own = ModelKalman::step(&g, &mut s_own, [gyro[k]]);
        assert_eq!(
            with_accel[k].to_bits(),
            without[k].to_bits(),
            "3 states, sample {k}"
        );
        assert!(
            (without[k] - own).abs() <= 1e-12 * 0.1,
            "3 states, sample {k}: {} vs {own}",
            without[k]
        );
    }
    let c = g.counts(&s_a).unwrap();
    assert_eq!((c.missing_gyro, c.missing_accel), (5, 0));

    // Started at a rate, a constant gyro at that rate (and α = 0) stays there; reset is start.
    for rate in [0.3, -1.2] {
        let mut s = kf.start(rate);
        let mut sg = g.start(rate);
        for k in 0..3000 {
            let y = RateFilter::step(&kf, &mut s, rate, 0.0);
            let yg = RateFilter::step(&g, &mut sg, rate, 0.0);
            assert!(
                (y - rate).abs() <= 1e-9 * rate.abs(),
                "{rate}, sample {k}: {y}"
            );
            assert!(
                (yg - rate).abs() <= 1e-9 * rate.abs(),
                "{rate}, sample {k}: {yg}"
            );
        }
        kf.reset(&mut s, rate);
        assert_eq!(s, kf.start(rate));
    }

    // Responses: the filter's own paths; DC passes; α only where it is read.
    for f_hz in [0.0, 2.0, 15.0, 120.0] {
        let want = kf.path_response(0, f_hz).unwrap();
        let got = kf.gyro_response(f_hz);
        assert_eq!((got.h, got.phase_rad), (want.h, want.phase_rad));
        let want_a = kf.path_response(1, f_hz).unwrap();
        assert_eq!(kf.accel_response(f_hz).unwrap().h, want_a.h);
    }
    assert!(g.accel_response(1.0).is_none());
    assert!((kf.gyro_response(0.0).gain - 1.0).abs() < 1e-9);
    assert!((g.gyro_response(0.0).gain - 1.0).abs() < 1e-9);
    assert_eq!(kf.steady_gain(), Some(kf.steady_state().gain[0][0]));

    // f32 runs the same recursion to its rounding (1e-4 of the signal).
    let kf32 = ModelKalman::<f32, 4, 2>::new(&default_model()).unwrap();
    let (g32, a32): (Vec<f32>, Vec<f32>) = gyro
        .iter()
        .zip(&accel)
        .map(|(&x, &y)| (x as f32, y as f32))
        .unzip();
    let mut out32 = vec![0.0f32; n];
    let mut s32 = kf32.start(0.0);
    kf32.step_slice(&mut s32, &g32, &a32, &mut out32);
    for k in 0..n {
        assert!(
            (f64::from(out32[k]) - block[k]).abs() <= 1e-4 * 0.1,
            "f32 sample {k}: {} vs {}",
            out32[k],
            block[k]
        );
    }
}

/// The model filter's crossover is where its gyro path falls to −3 dB: checked on the path
/// itself (1e-9) and against a scan of 4000 log-spaced frequencies below it (the gain stays
/// above 1/√2 there); the gyro-only filter has none.
#[test]
fn model_filter_crossover_is_the_gyro_paths_half_power_point() {
    use gyroaid_core::RateFilter;
    let kf = ModelKalman::<f64, 4, 2>::new(&default_model()).unwrap();
    let fc = kf.crossover_hz().unwrap();
    eprintln!("model filter crossover: {fc:.4} Hz");
    let gain = |f: f64| kf.path_response(0, f).unwrap().gain;
    assert!((gain(fc) - core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9);
    for i in 0..4000 {
        let f = 1e-3 * (fc / 1e-3).powf(i as f64 / 4000.0);
        assert!(gain(f) > core::f64::consts::FRAC_1_SQRT_2, "{f} Hz");
    }
    let g = ModelKalman::<f64, 3, 1>::new(&gyro_only_model()).unwrap();
    assert!(g.crossover_hz().is_none());
}

/// The look-ahead block against sample-by-sample stepping, in f64 (1e-12 of the signal's scale)
/// and f32 (2e-6 of it, a few roundings of f32 over the filter's memory), for every start
/// offset modulo the block and lengths that leave a tail, with missing samples inside blocks;
/// the states and counters at the end agree too.
#[test]
fn lookahead_blocks_equal_sample_by_sample_steps() {
    let n = 3001;
    let (gyro, accel) = noisy_inputs(n);
    let kf = ModelKalman::<f64, 4, 2>::new(&default_model()).unwrap();
    let kf32 = ModelKalman::<f32, 4, 2>::new(&default_model()).unwrap();
    let g32: Vec<f32> = gyro.iter().map(|&v| v as f32).collect();
    let a32: Vec<f32> = accel.iter().map(|&v| v as f32).collect();
    for start in 0..4 {
        for len in [n - start, n - start - 6] {
            let (g, a) = (&gyro[start..start + len], &accel[start..start + len]);
            let mut s_block = kf.state_for([0.0, 0.0]);
            let mut s_step = s_block;
            let mut out = vec![0.0; len];
            kf.process(&mut s_block, [g, a], &mut out);
            for k in 0..len {
                let want = kf.step(&mut s_step, [g[k], a[k]]);
                assert!(
                    (out[k] - want).abs() <= 1e-13,
                    "f64 {start}+{k}: {} vs {want}",
                    out[k]
                );
            }
            for j in 0..4 {
                let scale = s_step.x[j].abs().max(1e-3);
                assert!((s_block.x[j] - s_step.x[j]).abs() <= 1e-12 * scale);
            }
            assert_eq!(s_block.missing, s_step.missing);

            let (g, a) = (&g32[start..start + len], &a32[start..start + len]);
            let mut s_block = kf32.state_zero();
            let mut s_step = s_block;
            let mut out = vec![0.0f32; len];
            kf32.process(&mut s_block, [g, a], &mut out);
            for k in 0..len {
                let want = kf32.step(&mut s_step, [g[k], a[k]]);
                assert!(
                    (out[k] - want).abs() <= 2e-6 * 0.1,
                    "f32 {start}+{k}: {} vs {want}",
                    out[k]
                );
            }
            assert_eq!(s_block.missing, s_step.missing);
        }
    }
}
