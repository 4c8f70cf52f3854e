//! The sensor-aware model filter on the default platform, analytically: the continuous model
//! and its discretization against an independent build in Python (scipy), the metrics against
//! independent frequency-domain integrals (numpy), the causal optimum by two methods, the
//! smoother against state augmentation, and the targets of issue 13.
//!
//! Goldens: `reference/optimal/*.json` (`reference/optimal/make_optimal_goldens.py`).
//! Print the whole table: `cargo test -p gyroaid-analysis --release --test analysis --
//! --nocapture print_the_table`.

use std::sync::Arc;

use gyroaid_analysis::optimal::discrete::DiscreteModel;
use gyroaid_analysis::optimal::filter::{ModelFilter, Objective};
use gyroaid_analysis::optimal::mat::Mat;
use gyroaid_analysis::optimal::metrics::{Estimator, Metrics, Scenario};
use gyroaid_analysis::optimal::model::{AxisSensors, ContinuousModel, MotionPrior};
use gyroaid_analysis::optimal::optimum::{fir_wiener_rate_error, los_bound, rate_optimum};
use gyroaid_analysis::optimal::robust::bandwidth_robustness;
use gyroaid_analysis::optimal::smoother::FixedLagSmoother;
use gyroaid_analysis::platform::Platform;
use gyroaid_core::Axis;
use gyroaid_core::units::DEG_PER_RAD;
use serde_json::Value;

fn golden(name: &str) -> Value {
    gyroaid_testkit::golden::json(&format!("optimal/{name}"))
}

fn mat(v: &Value) -> Mat {
    let rows = v.as_array().unwrap();
    let data: Vec<f64> = rows
        .iter()
        .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .collect();
    Mat::from_vec(rows.len(), data.len() / rows.len(), data)
}

fn scenario() -> Scenario {
    Scenario::new(&Platform::paper_default(), Axis::X).unwrap()
}

fn assert_mat_close(got: &Mat, want: &Mat, tol: f64, what: &str) {
    let scale = want.max_abs();
    for i in 0..want.rows() {
        for j in 0..want.cols() {
            let (g, w) = (got[(i, j)], want[(i, j)]);
            assert!(
                (g - w).abs() <= tol * scale,
                "{what}[{i}][{j}]: {g:e} vs {w:e} (tolerance {tol:e} of {scale:e})"
            );
        }
    }
}

#[test]
fn continuous_model_and_discretization_match_the_python_build() {
    let g = golden("model.json");
    let sensors = AxisSensors::from_platform(&Platform::paper_default(), Axis::X, true).unwrap();
    let c = ContinuousModel::new(
        &sensors,
        &MotionPrior::RandomWalk {
            jerk_density_rad_s3_rt_hz: g["jerk_density_rad_s3_rt_hz"].as_f64().unwrap(),
        },
    )
    .unwrap();
    assert_eq!(c.labels, ["rate", "accel", "gyro0", "accel0.0"]);
    assert_mat_close(&c.a, &mat(&g["a"]), 1e-12, "A");
    assert_mat_close(&c.w, &mat(&g["w"]), 1e-12, "W");
    assert_mat_close(&c.h, &mat(&g["h"]), 0.0, "H");
    assert_mat_close(&c.r, &mat(&g["r"]), 1e-9, "R");
    let d = c.discretize();
    assert_mat_close(&d.phi, &mat(&g["phi"]), 1e-13, "Φ");
    // Q spans 7 decades (T³ in the rate, T in the acceleration): entrywise 1e-9.
    let q = mat(&g["q"]);
    for i in 0..4 {
        for j in 0..4 {
            let (a, b) = (d.q[(i, j)], q[(i, j)]);
            assert!(
                (a - b).abs() <= 1e-9 * b.abs(),
                "Q[{i}][{j}]: {a:e} vs {b:e}"
            );
        }
    }
}

fn metrics_of(sc: &Scenario) -> Vec<Metrics> {
    let p = Platform::paper_default();
    let fs = p.sample_rate_hz;
    let model = ModelFilter::for_objective(sc, Objective::Rate, None).unwrap();
    [
        Estimator::raw(fs).unwrap(),
        Estimator::butterworth(2, 50.0, fs).unwrap(),
        Estimator::paper(&p, Axis::X).unwrap(),
        model.estimator(),
    ]
    .iter()
    .map(|e| sc.evaluate(e).unwrap())
    .collect()
}

#[test]
fn metrics_match_independent_integrals() {
    let g = golden("metrics.json");
    let cases = g["cases"].as_array().unwrap();
    let sc = scenario();
    let got = metrics_of(&sc);
    // Trapezoid on 200001 points against Simpson on 2¹⁴ intervals: 2e-5.
    let close = |a: f64, b: f64, tol: f64, what: &str| {
        assert!((a - b).abs() <= tol * b.abs(), "{what}: {a:e} vs {b:e}");
    };
    for (m, want) in got.iter().zip(cases) {
        let label = want["label"].as_str().unwrap();
        close(
            m.static_level_rad_s_rt_hz,
            want["static_level_rad_s_rt_hz"].as_f64().unwrap(),
            2e-5,
            &format!("{label}: static level"),
        );
        close(
            m.rate_error_rms_rad_s,
            want["rate_error_rms_rad_s"].as_f64().unwrap(),
            2e-5,
            &format!("{label}: rate error"),
        );
        for (s, w) in m.sines.iter().zip(want["sines"].as_array().unwrap()) {
            let f = s.freq_hz;
            // Exact at one frequency; the model filter's gains agree with scipy's to 1e-9.
            let near = |a: f64, b: f64, abs: f64, what: &str| {
                assert!(
                    (a - b).abs() <= abs + 1e-6 * b.abs(),
                    "{label} {f} Hz {what}: {a:e} vs {b:e}"
                );
            };
            near(
                s.vector_error,
                w["vector_error"].as_f64().unwrap(),
                1e-10,
                "|D − 1|",
            );
            near(s.delay_s, w["delay_s"].as_f64().unwrap(), 1e-12, "delay");
            near(
                s.amplitude_error,
                w["amplitude_error"].as_f64().unwrap(),
                1e-10,
                "amplitude",
            );
        }
    }
    let opt = rate_optimum(&sc).unwrap();
    let want = &cases[4];
    close(
        opt.rate_error_rms_rad_s,
        want["riccati_rate_error_rms_rad_s"].as_f64().unwrap(),
        1e-8,
        "optimum (Riccati)",
    );
    let m = sc.evaluate(&opt.filter.estimator()).unwrap();
    close(
        m.rate_error_rms_rad_s,
        want["rate_error_rms_rad_s"].as_f64().unwrap(),
        2e-5,
        "optimum (integral)",
    );
    // The LOS and crossover numbers of the stabilization loop's own analysis
    // (docs/stabilization.md: 15.4, 16.7, 24.3 µrad; 18.5, 9.9, 32.0 Hz).
    for (m, (los, fc)) in got
        .iter()
        .zip([(15.43, 18.47), (16.65, 9.87), (24.27, 32.0)])
    {
        assert!(
            (m.los_noise_jitter_urad.unwrap() - los).abs() < 0.01,
            "{}",
            m.label
        );
        assert!((m.crossover_hz.unwrap() - fc).abs() < 0.01, "{}", m.label);
    }
}

#[test]
fn optimum_by_riccati_and_by_wiener_hopf_agree() {
    let sc = scenario();
    let opt = rate_optimum(&sc).unwrap();
    // The Riccati solution and the frequency-domain integral of the same filter.
    let m = sc.evaluate(&opt.filter.estimator()).unwrap();
    assert!((m.rate_error_rms_rad_s / opt.rate_error_rms_rad_s - 1.0).abs() < 1e-5);
    // The best FIR estimator with 512 taps per channel, from the spectra alone: it falls to
    // the optimum from above (0.02300 against 0.02299 °/s in numpy at 512 taps).
    let fir = fir_wiener_rate_error(&sc, 512).unwrap();
    let ratio = fir / opt.rate_error_rms_rad_s;
    assert!(
        (1.0 - 1e-6..1.001).contains(&ratio),
        "FIR {fir:e} / Riccati {:e} = {ratio}",
        opt.rate_error_rms_rad_s
    );
    let short = fir_wiener_rate_error(&sc, 64).unwrap();
    // The open-loop LOS bound against numpy's Riccati recursion on the same augmented model.
    let los = los_bound(&sc, 1.0).unwrap();
    let want = golden("metrics.json")["los_bound_rad"].as_f64().unwrap();
    assert!(
        (los / want - 1.0).abs() < 1e-8,
        "LOS bound {los:e} vs numpy {want:e}"
    );
    assert!(short > fir, "more taps do no worse: {short} vs {fir}");
}

/// The model of `d` augmented with the rate at the last `lag` samples: its filter estimates
/// `ω_{k−lag}` from everything up to `k`; the rate row picks the oldest copy.
fn augmented(d: &DiscreteModel, lag: usize) -> DiscreteModel {
    let n = d.states();
    let na = n + lag;
    let mut phi = Mat::zeros(na, na);
    phi.set_block(0, 0, &d.phi);
    for j in 0..lag {
        if j == 0 {
            phi[(n, 0)] = 1.0;
        } else {
            phi[(n + j, n + j - 1)] = 1.0;
        }
    }
    let mut q = Mat::zeros(na, na);
    q.set_block(0, 0, &d.q);
    let mut h = Mat::zeros(d.measurements(), na);
    h.set_block(0, 0, &d.h);
    let mut rate_row = vec![0.0; na];
    rate_row[if lag == 0 { 0 } else { na - 1 }] = 1.0;
    DiscreteModel {
        phi,
        q,
        h,
        r: d.r.clone(),
        rate_row,
        labels: vec![String::new(); na],
        sample_period_s: d.sample_period_s,
    }
}

#[test]
fn smoother_matches_state_augmentation() {
    let sc = scenario();
    let f = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
    for lag in [0usize, 1, 8, 24] {
        let s = FixedLagSmoother::new(&f, lag).unwrap();
        let aug = augmented(&f.discrete, lag);
        let rate_row = aug.rate_row.clone();
        let st = aug.steady().unwrap();
        let want = st.p_posterior.quad(&rate_row).sqrt();
        let got = s.model_rate_std_rad_s();
        assert!(
            (got / want - 1.0).abs() < 1e-8,
            "lag {lag}: {got:e} vs augmented {want:e}"
        );
    }
    // Lag 0 is the filter, in the frequency domain too.
    let s0 = Estimator::smoother(
        "lag 0",
        Arc::new(FixedLagSmoother::new(&f, 0).unwrap()),
        800.0,
    );
    let e = f.estimator();
    for freq in [0.1, 3.0, 40.0, 300.0] {
        let (a, b) = (s0.paths(freq), e.paths(freq));
        assert!(
            (a.0 - b.0).norm() < 1e-12 && (a.1 - b.1).norm() < 1e-12,
            "{freq} Hz"
        );
    }
}

/// The smoother as a streaming `RateFilter` against the steady filter of the augmented model
/// run sample by sample (an independent construction: one Riccati solution of the larger
/// model instead of the smoother's gains). Both start from a zero state, so as linear
/// time-invariant maps they agree from the first sample: 1e-9 of the signal's scale. The
/// streaming output at step `k` is `run`'s output for sample `k − L` (1e-12).
#[test]
fn streaming_smoother_matches_the_augmented_filter_and_the_batch() {
    use gyroaid_core::RateFilter;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let sc = scenario();
    let f = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
    let n_samples = 3000;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
    let noise = Normal::new(0.0, 1.0).unwrap();
    let w = core::f64::consts::TAU * 7.0;
    let mut gyro: Vec<f64> = (0..n_samples)
        .map(|k| 0.2 * (w * k as f64 / 800.0).sin() + 0.002 * noise.sample(&mut rng))
        .collect();
    let mut accel: Vec<f64> = (0..n_samples)
        .map(|k| 0.2 * w * (w * k as f64 / 800.0).cos() + 0.5 * noise.sample(&mut rng))
        .collect();
    gyro[0] = 0.0;
    accel[0] = 0.0;
    for lag in [0usize, 1, 8, 24] {
        let s = FixedLagSmoother::new(&f, lag).unwrap();
        assert_eq!(RateFilter::<f64>::lag_samples(&s), lag);
        assert!(RateFilter::<f64>::uses_acceleration(&s));
        let mut state = RateFilter::<f64>::start(&s, 0.0);
        let mut stream = vec![0.0; n_samples];
        s.step_slice(&mut state, &gyro, &accel, &mut stream);
        // The augmented model's steady filter, x = A x + K z, from zero.
        let aug = augmented(&f.discrete, lag);
        let st = aug.steady().unwrap();
        let mut x = vec![0.0; aug.states()];
        let scale = 0.2;
        for k in 0..n_samples {
            let ax = st.closed_loop.mul_vec(&x);
            x = (0..x.len())
                .map(|i| ax[i] + st.gain[(i, 0)] * gyro[k] + st.gain[(i, 1)] * accel[k])
                .collect();
            let want: f64 = aug.rate_row.iter().zip(&x).map(|(c, v)| c * v).sum();
            assert!(
                (stream[k] - want).abs() <= 1e-9 * scale,
                "lag {lag}, step {k}: {} vs augmented {want}",
                stream[k]
            );
        }
        let batch = s.run(&gyro, Some(&accel)).unwrap();
        for k in lag..n_samples {
            assert!(
                (stream[k] - batch[k - lag]).abs() <= 1e-12 * scale,
                "lag {lag}, step {k}: {} vs batch {}",
                stream[k],
                batch[k - lag]
            );
        }
        // The analytic response is the smoother's paths, lag included: the phase is the
        // principal one up to 2π, and the group delay the slope of the phase unwrapped on a
        // 0.01 Hz step (1e-4 s: the slope's curvature over the step).
        for freq in [2.0, 15.0] {
            let r = RateFilter::<f64>::gyro_response(&s, freq);
            let (fg, _) = s.paths(freq);
            assert!((r.h - fg).norm() < 1e-15, "lag {lag}");
            let turns = (r.phase_rad - fg.arg()) / core::f64::consts::TAU;
            assert!((turns - turns.round()).abs() < 1e-9, "lag {lag}: {turns}");
            let df = 0.01;
            let (lo, hi) = (s.paths(freq - df).0, s.paths(freq + df).0);
            let slope = (hi / lo).arg() / (core::f64::consts::TAU * 2.0 * df);
            assert!(
                (r.group_delay_s + slope).abs() < 1e-4 * (1.0 + r.group_delay_s.abs()),
                "lag {lag} at {freq} Hz: group delay {} s vs {} s",
                r.group_delay_s,
                -slope
            );
        }
    }
}

#[test]
fn issue_targets_hold_analytically() {
    let sc = scenario();
    let p = Platform::paper_default();
    let opt = rate_optimum(&sc).unwrap().rate_error_rms_rad_s;
    let paper = sc
        .evaluate(&Estimator::paper(&p, Axis::X).unwrap())
        .unwrap();
    let raw = sc.evaluate(&Estimator::raw(800.0).unwrap()).unwrap();
    let rate = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
    let m = sc.evaluate(&rate.estimator()).unwrap();
    assert_eq!(rate.states(), 4);
    assert_eq!(rate.multiply_adds_per_sample(), 24);
    assert!(
        m.rate_error_rms_rad_s <= 1.05 * opt,
        "{} vs optimum {opt}",
        m.rate_error_rms_rad_s
    );
    assert!(m.static_level_rad_s_rt_hz <= 1.02 * paper.static_level_rad_s_rt_hz);
    for s in &m.sines {
        assert!(s.amplitude_error.abs() <= 0.005, "{s:?}");
        assert!(s.delay_s.abs() <= 1e-4, "{s:?}");
    }
    assert!(m.crossover_hz.unwrap() >= 45.0, "{:?}", m.crossover_hz);
    let los = ModelFilter::for_objective(&sc, Objective::Los, None).unwrap();
    let ml = sc.evaluate(&los.estimator()).unwrap();
    assert!(
        ml.los_noise_jitter_urad.unwrap() <= raw.los_noise_jitter_urad.unwrap(),
        "{ml:?}"
    );
    assert!(ml.static_level_rad_s_rt_hz <= 1.0001 * raw.static_level_rad_s_rt_hz);
    // The noise objective: the lowest level that keeps the 15 Hz sine within 0.5 % and 0.1 ms.
    let noise = ModelFilter::for_objective(&sc, Objective::Noise, None).unwrap();
    let mn = sc.evaluate(&noise.estimator()).unwrap();
    assert!(mn.static_level_rad_s_rt_hz <= m.static_level_rad_s_rt_hz);
    assert!(mn.sines[1].amplitude_error.abs() <= 0.005 && mn.sines[1].delay_s.abs() <= 1e-4);
    // Smoother at 40 ms (32 samples).
    let sm = Estimator::smoother(
        "smoother",
        Arc::new(FixedLagSmoother::new(&rate, 32).unwrap()),
        800.0,
    );
    let ms = sc.evaluate(&sm).unwrap();
    assert!(ms.rate_error_rms_rad_s * DEG_PER_RAD <= 0.018, "{ms:?}");
}

#[test]
fn benefit_survives_misstated_bandwidths() {
    let cases = bandwidth_robustness(
        &Platform::paper_default(),
        Axis::X,
        Objective::Rate,
        &[0.8, 1.0, 1.2],
    )
    .unwrap();
    assert_eq!(cases.len(), 9);
    let model_max = cases
        .iter()
        .map(|c| c.model_rate_error_rms_rad_s)
        .fold(0.0, f64::max);
    for c in &cases {
        assert!(
            c.model_rate_error_rms_rad_s < c.paper_rate_error_rms_rad_s,
            "{c:?}"
        );
    }
    // Mis-stated by 20 % the model filter stays well ahead of the paper's at its best.
    let paper_min = cases
        .iter()
        .map(|c| c.paper_rate_error_rms_rad_s)
        .fold(f64::INFINITY, f64::min);
    assert!(model_max < 0.75 * paper_min, "{model_max} vs {paper_min}");
}

#[test]
fn print_the_table() {
    let sc = scenario();
    let mut rows = metrics_of(&sc);
    for o in [Objective::Noise, Objective::Los] {
        rows.push(
            sc.evaluate(
                &ModelFilter::for_objective(&sc, o, None)
                    .unwrap()
                    .estimator(),
            )
            .unwrap(),
        );
    }
    let rate = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
    for lag in [16, 32] {
        let s = Estimator::smoother(
            format!("smoother, {} ms", lag as f64 * 1.25),
            Arc::new(FixedLagSmoother::new(&rate, lag).unwrap()),
            800.0,
        );
        rows.push(sc.evaluate(&s).unwrap());
    }
    let opt = rate_optimum(&sc).unwrap();
    rows.push(sc.evaluate(&opt.filter.estimator()).unwrap());
    println!(
        "| estimator | level °/s/√Hz | rate err M1 °/s | 2 Hz amp / delay | 15 Hz amp / delay | 15 Hz |H−1| | LOS µrad | fc@45° Hz |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for m in rows {
        let s = &m.sines;
        println!(
            "| {} | {:.6} | {:.5} | {:+.3} % / {:.4} ms | {:+.3} % / {:.4} ms | {:.2} % | {} | {} |",
            m.label,
            m.static_level_rad_s_rt_hz * DEG_PER_RAD,
            m.rate_error_rms_rad_s * DEG_PER_RAD,
            s[0].amplitude_error * 100.0,
            s[0].delay_s * 1e3,
            s[1].amplitude_error * 100.0,
            s[1].delay_s * 1e3,
            s[1].vector_error * 100.0,
            m.los_noise_jitter_urad
                .map_or("—".into(), |v| format!("{v:.2}")),
            m.crossover_hz.map_or("—".into(), |v| format!("{v:.1}")),
        );
    }
    println!(
        "open-loop LOS bound {:.2} µrad",
        los_bound(&sc, 1.0).unwrap() * 1e6
    );
    println!(
        "optimum (Riccati) {:.5} °/s; FIR Wiener 512 taps {:.5} °/s",
        opt.rate_error_rms_rad_s * DEG_PER_RAD,
        fir_wiener_rate_error(&sc, 512).unwrap() * DEG_PER_RAD
    );
    for c in bandwidth_robustness(
        &Platform::paper_default(),
        Axis::X,
        Objective::Rate,
        &[0.8, 1.0, 1.2],
    )
    .unwrap()
    {
        println!(
            "bandwidths ×{} gyro ×{} accel: model {:.4} °/s, paper {:.4} °/s",
            c.gyro_bandwidth_ratio,
            c.accel_bandwidth_ratio,
            c.model_rate_error_rms_rad_s * DEG_PER_RAD,
            c.paper_rate_error_rms_rad_s * DEG_PER_RAD
        );
    }
}
