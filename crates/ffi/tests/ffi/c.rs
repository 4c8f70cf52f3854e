//! A C program (tests/c/filters.c), compiled with the system's `cc` and linked against the
//! static library, runs every filter on the input written here; its outputs must equal the Rust
//! filters' bit for bit, in f64 and in f32: the C functions call the same code, so any
//! difference is a bug of the binding (argument order, conversion, start state).

use std::path::Path;
use std::process::Command;

use gyroaid_analysis::optimal::filter::core_model;
use gyroaid_analysis::optimal::model::AxisSensors;
use gyroaid_analysis::optimal::{ModelFilter, MotionPrior, Objective, Scenario};
use gyroaid_analysis::platform::Platform;
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman};
use gyroaid_core::butterworth;
use gyroaid_core::kalman::{RateKalman, RateKalmanConfig, SteadyStateRate};
use gyroaid_core::model_kalman::{DiscreteModel, ModelKalman};
use gyroaid_core::notch;
use gyroaid_core::pt1::Pt1;
use gyroaid_core::{Axis, RateFilter};

use crate::{NATIVE_LIBS, crate_dir, static_lib};

// The parameters filters.c uses.
const T_S: f64 = 1.0 / 800.0;
const R: f64 = 3.05e-6;
const Q: f64 = 1.73e-3;
const BIAS_Q: f64 = 1e-9;
const GAIN: f64 = 0.0884;

/// A gyro and an angular acceleration with noise, a manoeuvre, an acceleration bias and missing
/// samples of each: xorshift noise so the test needs no generator crate.
fn input(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut s = 0x9e37_79b9_7f4a_7c15_u64;
    let mut noise = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let (mut gyro, mut alpha) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for i in 0..n {
        let t = i as f64 * T_S;
        let w = 0.3 * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
        let a =
            0.3 * 2.0 * std::f64::consts::PI * 2.0 * (2.0 * std::f64::consts::PI * 2.0 * t).cos();
        gyro.push(if i % 997 == 500 {
            f64::NAN
        } else {
            w + 0.01 * noise()
        });
        alpha.push(if i % 1499 == 700 {
            f64::NAN
        } else {
            a + 0.05 + 2.0 * noise()
        });
    }
    (gyro, alpha)
}

fn run<F: RateFilter<T>, T: gyroaid_core::Real>(f: &F, gyro: &[f64], alpha: &[f64]) -> Vec<f64> {
    let mut state = f.start(T::from_f64(gyro[0]));
    gyro.iter()
        .zip(alpha)
        .map(|(&z, &a)| f.step(&mut state, T::from_f64(z), T::from_f64(a)).to_f64())
        .collect()
}

/// The optimal filter's models of the default platform's x axis, as a host designs them: the
/// gyro-and-accelerometer filter for the rate objective, and the gyro-only one.
fn models() -> (DiscreteModel<4, 2>, DiscreteModel<3, 1>) {
    let p = Platform::paper_default();
    let sc = Scenario::new(&p, Axis::X).unwrap();
    let both = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
    let gyro = AxisSensors::from_platform(&p, Axis::X, false).unwrap();
    let gyro = ModelFilter::design(&gyro, MotionPrior::default(), 1.0).unwrap();
    (
        core_model::<4, 2>(&both.discrete).unwrap(),
        core_model::<3, 1>(&gyro.discrete).unwrap(),
    )
}

/// `T` and the matrices, row-major, in the order filters.c reads them.
fn model_bytes<const N: usize, const M: usize>(m: &DiscreteModel<N, M>) -> Vec<u8> {
    let values = std::iter::once(m.sample_period_s)
        .chain(m.phi.as_flattened().iter().copied())
        .chain(m.q.as_flattened().iter().copied())
        .chain(m.h.as_flattened().iter().copied())
        .chain(m.r.as_flattened().iter().copied());
    values.flat_map(f64::to_le_bytes).collect()
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn compile(source: &Path, exe: &Path) {
    let status = Command::new("cc")
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-I",
        ])
        .arg(crate_dir().join("include"))
        .arg(source)
        .arg(static_lib())
        .args(NATIVE_LIBS)
        .arg("-o")
        .arg(exe)
        .status()
        .expect("the system's `cc` runs");
    assert!(status.success(), "cc failed on {}", source.display());
}

#[test]
fn c_program_gives_the_rust_results_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("filters");
    compile(&crate_dir().join("tests/c/filters.c"), &exe);

    let n = 4000;
    let (gyro, alpha) = input(n);
    let mut bytes = (n as u64).to_le_bytes().to_vec();
    for v in gyro.iter().chain(&alpha) {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    let (m4, m3) = models();
    bytes.extend(model_bytes(&m4));
    bytes.extend(model_bytes(&m3));
    let (in_path, out_path) = (dir.path().join("in.bin"), dir.path().join("out.bin"));
    std::fs::write(&in_path, bytes).unwrap();
    let out = Command::new(&exe)
        .arg(&in_path)
        .arg(&out_path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "filters.c failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Vec<f64> = std::fs::read(&out_path)
        .unwrap()
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();

    let kalman = RateKalmanConfig::physical(T_S, R, Q);
    let bias = BiasAwareConfig {
        rate: kalman,
        bias_q_per_step: BIAS_Q,
    };
    let b64 = BiasAwareKalman::<f64>::new(bias).unwrap();
    let b32 = BiasAwareKalman::<f32>::new(bias).unwrap();
    let o64 = ModelKalman::<f64, 4, 2>::new(&m4).unwrap();
    let o32 = ModelKalman::<f32, 4, 2>::new(&m4).unwrap();
    let g64 = ModelKalman::<f64, 3, 1>::new(&m3).unwrap();
    let g32 = ModelKalman::<f32, 3, 1>::new(&m3).unwrap();
    let runs: Vec<(&str, Vec<f64>)> = vec![
        (
            "kalman",
            run(&RateKalman::<f64>::new(kalman).unwrap(), &gyro, &alpha),
        ),
        (
            "kalman_f32",
            run(&RateKalman::<f32>::new(kalman).unwrap(), &gyro, &alpha),
        ),
        (
            "steady",
            run(&SteadyStateRate::<f64>::new(kalman).unwrap(), &gyro, &alpha),
        ),
        (
            "steady_gain",
            run(
                &SteadyStateRate::<f64>::with_gain(T_S, GAIN).unwrap(),
                &gyro,
                &alpha,
            ),
        ),
        (
            "steady_f32",
            run(&SteadyStateRate::<f32>::new(kalman).unwrap(), &gyro, &alpha),
        ),
        ("bias", run(&b64, &gyro, &alpha)),
        ("bias_f32", run(&b32, &gyro, &alpha)),
        (
            "butterworth",
            run(
                &butterworth::lowpass::<f64>(2, 50.0, 800.0).unwrap(),
                &gyro,
                &alpha,
            ),
        ),
        (
            "butterworth_f32",
            run(
                &butterworth::lowpass::<f32>(4, 90.0, 800.0).unwrap(),
                &gyro,
                &alpha,
            ),
        ),
        (
            "pt1",
            run(&Pt1::<f64>::new(40.0, 800.0).unwrap(), &gyro, &alpha),
        ),
        (
            "pt1_f32",
            run(&Pt1::<f32>::new(40.0, 800.0).unwrap(), &gyro, &alpha),
        ),
        // At the manoeuvre's 2 Hz, so the notch visibly removes it; and high in the band.
        (
            "notch",
            run(
                &notch::design::<f64>(2.0, 1.5, 800.0).unwrap(),
                &gyro,
                &alpha,
            ),
        ),
        (
            "notch_f32",
            run(
                &notch::design::<f32>(120.0, 30.0, 800.0).unwrap(),
                &gyro,
                &alpha,
            ),
        ),
        ("optimal", run(&o64, &gyro, &alpha)),
        ("optimal_f32", run(&o32, &gyro, &alpha)),
        ("optimal_gyro", run(&g64, &gyro, &alpha)),
        // The block forms: exactly the per-sample steps.
        ("optimal step_slice", run(&o64, &gyro, &alpha)),
        ("optimal_gyro_f32 step_slice", run(&g32, &gyro, &alpha)),
    ];
    // The bias estimates after the run.
    let bias_end = |f: &dyn Fn() -> f64| f();
    let b64_end = bias_end(&|| {
        let mut s = b64.start(gyro[0]);
        for (&z, &a) in gyro.iter().zip(&alpha) {
            b64.step(&mut s, z, a);
        }
        s.bias
    });
    let b32_end = bias_end(&|| {
        let mut s = b32.start(gyro[0] as f32);
        for (&z, &a) in gyro.iter().zip(&alpha) {
            b32.step(&mut s, z as f32, a as f32);
        }
        f64::from(s.bias)
    });
    assert_eq!(
        got.len(),
        runs.len() * n + 2 + n + 5,
        "outputs written by filters.c"
    );
    let mut failures = Vec::new();
    for (r, (name, want)) in runs.iter().enumerate() {
        let got = &got[r * n..(r + 1) * n];
        if let Some(k) = (0..n).find(|&k| !same(got[k], want[k])) {
            failures.push(format!("{name}[{k}]: C {:e}, Rust {:e}", got[k], want[k]));
        }
        // A filter that output NaN everywhere would also agree: make sure it filtered.
        let finite = got.iter().filter(|v| v.is_finite()).count();
        assert!(finite > n - 10, "{name}: only {finite} finite outputs");
    }
    let tail = &got[runs.len() * n..];
    for (name, c, rust) in [("bias", tail[0], b64_end), ("bias_f32", tail[1], b32_end)] {
        if !same(c, rust) {
            failures.push(format!("{name} estimate: C {c:e}, Rust {rust:e}"));
        }
    }
    // After a reset the f64 Kalman filter repeats its first run.
    if let Some(k) = (0..n).find(|&k| !same(tail[2 + k], runs[0].1[k])) {
        failures.push(format!("kalman after reset [{k}]"));
    }
    let getters = [
        ("optimal gain", o64.steady_gain().unwrap()),
        ("optimal crossover", o64.crossover_hz().unwrap()),
        ("optimal_f32 gain", f64::from(o32.steady_gain().unwrap())),
        (
            "optimal_f32 crossover",
            f64::from(o32.crossover_hz().unwrap()),
        ),
        ("optimal_gyro gain", g64.steady_gain().unwrap()),
    ];
    for (i, (name, rust)) in getters.into_iter().enumerate() {
        let c = tail[2 + n + i];
        if !same(c, rust) {
            failures.push(format!("{name}: C {c:e}, Rust {rust:e}"));
        }
    }
    // The gyro/accelerometer crossover of the default platform lies in the audio-free band a
    // stabilization loop cares about (docs/optimal-filter.md): a sanity check of the getter.
    let crossover = tail[2 + n + 1];
    assert!(
        (1.0..400.0).contains(&crossover),
        "optimal crossover {crossover} Hz"
    );
    assert!(
        b64_end.abs() > 0.01,
        "the bias filter found the 0.05 rad/s² bias: {b64_end}"
    );
    assert!(
        failures.is_empty(),
        "C and Rust differ:\n  {}",
        failures.join("\n  ")
    );
}
