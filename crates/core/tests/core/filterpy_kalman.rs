//! The paper's rate filter and the bias-aware filter against filterpy 2.0.0's `KalmanFilter`
//! (Joseph form, control input B·u with B = T) and scipy's `solve_discrete_are`
//! (`reference/core/kalman.json`, `reference/core/bias_kalman.json`).
//!
//! Tolerances: traces 1e-10 relative (2000–3000 steps of a contracting recursion; the forms of
//! the Joseph update differ in rounding order only); steady state 1e-12 relative.

use crate::common::{assert_close, float, floats, golden};
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman, Sym2};
use gyroaid_core::kalman::{ProcessNoise, RateKalman, RateKalmanConfig, steady_state};

fn config(case: &serde_json::Value) -> RateKalmanConfig {
    let literal = case["name"].as_str().unwrap() == "paper-literal";
    RateKalmanConfig {
        sample_period_s: float(&case["T_s"]),
        r: float(&case["R"]),
        q: float(&case["Q"]),
        process_noise: if literal {
            ProcessNoise::PaperLiteral
        } else {
            ProcessNoise::Physical
        },
        innovation_gate: None,
        missing_accel_q: None,
    }
}

#[test]
fn rate_filter_traces_match_filterpy() {
    let g = golden("kalman.json");
    let cases = g["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let cfg = config(case);
        assert_close(
            cfg.q_per_step(),
            float(&case["q_step"]),
            1e-15,
            0.0,
            "q_step",
        );
        let kf = RateKalman::<f64>::new(cfg).unwrap();
        let z = floats(&case["z"]);
        let alpha = floats(&case["alpha"]);
        let (x_ref, p_ref, k_ref) = (floats(&case["x"]), floats(&case["P"]), floats(&case["K"]));
        let mut s = kf.state(float(&case["x0"]), float(&case["P0"]));
        let x_scale = x_ref.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..z.len() {
            let x = kf.step(&mut s, z[i], alpha[i]);
            let at = format!("{name} step {i}");
            // x crosses zero: relative to the trace's scale.
            assert!(
                (x - x_ref[i]).abs() <= 1e-10 * x_scale,
                "{at}: x {x:e} vs {:e}",
                x_ref[i]
            );
            assert_close(s.p, p_ref[i], 1e-10, 0.0, &format!("{at}: P"));
            assert_close(s.k, k_ref[i], 1e-10, 1e-300, &format!("{at}: K"));
        }
        let missing = z.iter().filter(|v| v.is_nan()).count() as u32;
        assert_eq!(s.missing_gyro, missing, "{name}: missing gyro count");
    }
}

#[test]
fn steady_state_matches_dare_and_closed_form() {
    let g = golden("kalman.json");
    for case in g["cases"].as_array().unwrap() {
        let ss = &case["steady_state"];
        let kf = RateKalman::<f64>::new(config(case)).unwrap();
        assert_close(
            kf.steady_state_prior_variance(),
            float(&ss["P_prior"]),
            1e-12,
            0.0,
            "P⁻ vs DARE",
        );
        assert_close(
            kf.steady_state_gain(),
            float(&ss["K"]),
            1e-12,
            0.0,
            "K vs DARE",
        );
        let (p, k) = steady_state(float(&case["q_step"]), float(&case["R"]));
        assert_close(
            p,
            float(&ss["P_prior_closed_form"]),
            1e-13,
            0.0,
            "closed form P⁻",
        );
        assert_close(k, float(&ss["K_closed_form"]), 1e-13, 0.0, "closed form K");
    }
}

#[test]
fn time_varying_filter_converges_to_steady_gain() {
    // After the start-up transient the gain equals the closed form to rounding, and the
    // switch to the converged gain changes the output by less than 1e-12 relative.
    let g = golden("kalman.json");
    let case = &g["cases"][0];
    let kf = RateKalman::<f64>::new(config(case)).unwrap();
    let z = floats(&case["z"]);
    let alpha = floats(&case["alpha"]);
    let x_ref = floats(&case["x"]);
    let scale = x_ref.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut s = kf.state(float(&case["x0"]), float(&case["P0"]));
    for _ in 0..3 {
        for i in 0..z.len() {
            kf.step(&mut s, z[i], alpha[i]);
        }
    }
    assert_close(s.k, kf.steady_state_gain(), 1e-12, 0.0, "converged K");
    // Reference: the textbook recursion, never switching (P tracked every step).
    let mut fast = kf.state(0.0, float(&case["P0"]));
    let mut slow = (0.0f64, float(&case["P0"]));
    let (t, r, q) = (
        float(&case["T_s"]),
        float(&case["R"]),
        float(&case["q_step"]),
    );
    for _ in 0..5 {
        for i in 0..z.len() {
            let x = kf.step(&mut fast, z[i], alpha[i]);
            let (xp, pp) = (slow.0 + t * alpha[i], slow.1 + q);
            let k = pp / (pp + r);
            slow = (xp + k * (z[i] - xp), (1.0 - k) * (1.0 - k) * pp + k * k * r);
            assert!((x - slow.0).abs() <= 1e-12 * scale, "{x} vs {}", slow.0);
        }
    }
}

#[test]
fn bias_filter_traces_match_filterpy() {
    let g = golden("bias_kalman.json");
    let case = &g["cases"][0];
    let t = float(&case["T_s"]);
    let cfg = BiasAwareConfig {
        rate: RateKalmanConfig::physical(t, float(&case["R"]), float(&case["Q_alpha"])),
        bias_q_per_step: float(&case["q_bias"]),
    };
    let kf = BiasAwareKalman::<f64>::new(cfg).unwrap();
    let x0 = floats(&case["x0"]);
    let p0: Vec<Vec<f64>> = case["P0"].as_array().unwrap().iter().map(floats).collect();
    let mut s = kf.state(
        x0[0],
        x0[1],
        Sym2 {
            p00: p0[0][0],
            p01: p0[0][1],
            p11: p0[1][1],
        },
    );
    let z = floats(&case["z"]);
    let alpha = floats(&case["alpha"]);
    let xs = case["x"].as_array().unwrap();
    let ps = case["P"].as_array().unwrap();
    let ks = case["K"].as_array().unwrap();
    let rate_scale = xs.iter().map(|x| floats(x)[0].abs()).fold(0.0, f64::max);
    let bias_scale = xs.iter().map(|x| floats(x)[1].abs()).fold(0.0, f64::max);
    for i in 0..z.len() {
        kf.step(&mut s, z[i], alpha[i]);
        let x = floats(&xs[i]);
        let p: Vec<Vec<f64>> = ps[i].as_array().unwrap().iter().map(floats).collect();
        let k = floats(&ks[i]);
        let at = format!("step {i}");
        assert!(
            (s.rate - x[0]).abs() <= 1e-10 * rate_scale,
            "{at}: rate {} vs {}",
            s.rate,
            x[0]
        );
        assert!(
            (s.bias - x[1]).abs() <= 1e-10 * bias_scale,
            "{at}: bias {} vs {}",
            s.bias,
            x[1]
        );
        assert_close(s.p.p00, p[0][0], 1e-10, 0.0, &format!("{at}: P00"));
        assert_close(s.p.p01, p[0][1], 1e-10, 0.0, &format!("{at}: P01"));
        assert_close(s.p.p11, p[1][1], 1e-10, 0.0, &format!("{at}: P11"));
        assert_close(s.k[0], k[0], 1e-10, 0.0, &format!("{at}: K0"));
        assert_close(s.k[1], k[1], 1e-10, 0.0, &format!("{at}: K1"));
    }
    let ss = &case["steady_state"];
    let pp: Vec<Vec<f64>> = ss["P_prior"]
        .as_array()
        .unwrap()
        .iter()
        .map(floats)
        .collect();
    let prior = kf.steady_state_prior();
    assert_close(prior.p00, pp[0][0], 1e-12, 0.0, "steady P00");
    assert_close(prior.p01, pp[0][1], 1e-12, 0.0, "steady P01");
    assert_close(prior.p11, pp[1][1], 1e-12, 0.0, "steady P11");
    let kss = floats(&ss["K"]);
    let gain = kf.steady_state_gain();
    assert_close(gain[0], kss[0], 1e-12, 0.0, "steady K0");
    assert_close(gain[1], kss[1], 1e-12, 0.0, "steady K1");
}
