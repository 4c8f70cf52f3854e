//! A C program (tests/c/filters.c), compiled with the system's `cc` and linked against the
//! static library, runs every filter on the input written here; its outputs must equal the Rust
//! filters' bit for bit, in f64 and in f32: the C functions call the same code, so any
//! difference is a bug of the binding (argument order, conversion, start state).

use std::path::Path;
use std::process::Command;

use gyroaid_core::RateFilter;
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman};
use gyroaid_core::butterworth;
use gyroaid_core::kalman::{RateKalman, RateKalmanConfig, SteadyStateRate};
use gyroaid_core::notch;
use gyroaid_core::pt1::Pt1;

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
        runs.len() * n + 2 + n,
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
