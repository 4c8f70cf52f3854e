//! Throughput of the model filter, one axis on one core: the default platform's 4-state filter
//! (gyro and angular acceleration; 24 multiply-adds per sample stepped one by one, 18 through
//! the look-ahead block of `process`) and the gyro-only 3-state filter (12; 9), in f32 and
//! f64, the 4-state filter sample by sample, and as the machine's yardsticks the paper's
//! one-state steady filter sample by sample and a plain f32 biquad (2nd-order Butterworth,
//! one section). Target (issue 13): ≥ 5e7 samples/s in f32. On a shared machine compare the
//! ratios to the yardsticks of the same run.
//!
//! Run: `cargo bench -p gyroaid-core --bench model_kalman`.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{BenchmarkId, Criterion, Throughput, black_box, criterion_group, criterion_main};
use gyroaid_core::biquad::SosState;
use gyroaid_core::butterworth;
use gyroaid_core::kalman::{RateKalmanConfig, SteadyRateState, SteadyStateRate};
use gyroaid_core::model_kalman::{DiscreteModel, ModelKalman};
use serde_json::Value;

const N: usize = 1 << 16;

fn golden_model<const S: usize, const M: usize>(name: &str) -> DiscreteModel<S, M> {
    let path = format!(
        "{}/../../reference/optimal/dare.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let g: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let case = g["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap()
        .clone();
    let flat = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .flat_map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
            .collect()
    };
    let fixed = |v: &Value, c: usize| {
        let f = flat(v);
        move |i: usize, j: usize| f[i * c + j]
    };
    let (phi, q, h, r) = (
        fixed(&case["phi"], S),
        fixed(&case["q"], S),
        fixed(&case["h"], S),
        fixed(&case["r"], M),
    );
    DiscreteModel {
        sample_period_s: 1.0 / 800.0,
        phi: core::array::from_fn(|i| core::array::from_fn(|j| phi(i, j))),
        q: core::array::from_fn(|i| core::array::from_fn(|j| q(i, j))),
        h: core::array::from_fn(|i| core::array::from_fn(|j| h(i, j))),
        r: core::array::from_fn(|i| core::array::from_fn(|j| r(i, j))),
    }
}

fn signals() -> (Vec<f64>, Vec<f64>) {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let gyro = (0..N).map(|_| 1e-3 * next()).collect();
    let accel = (0..N).map(|_| 0.1 * next()).collect();
    (gyro, accel)
}

fn bench(c: &mut Criterion) {
    let (gyro, accel) = signals();
    let gyro32: Vec<f32> = gyro.iter().map(|&v| v as f32).collect();
    let accel32: Vec<f32> = accel.iter().map(|&v| v as f32).collect();
    let mut out = vec![0.0f64; N];
    let mut out32 = vec![0.0f32; N];
    let mut g = c.benchmark_group("model_kalman");
    g.throughput(Throughput::Elements(N as u64));

    let four = golden_model::<4, 2>("default platform x, 4 states");
    let kf32 = ModelKalman::<f32, 4, 2>::new(&four).unwrap();
    g.bench_function(BenchmarkId::new("4_states_gyro_accel", "f32"), |b| {
        let mut s = kf32.state_zero();
        b.iter(|| {
            kf32.process(
                &mut s,
                [black_box(&gyro32), black_box(&accel32)],
                &mut out32,
            )
        })
    });
    let kf64 = ModelKalman::<f64, 4, 2>::new(&four).unwrap();
    g.bench_function(BenchmarkId::new("4_states_gyro_accel", "f64"), |b| {
        let mut s = kf64.state_zero();
        b.iter(|| kf64.process(&mut s, [black_box(&gyro), black_box(&accel)], &mut out))
    });
    g.bench_function(BenchmarkId::new("4_states_sample_by_sample", "f32"), |b| {
        let mut s = kf32.state_zero();
        b.iter(|| {
            for ((o, &z), &a) in out32
                .iter_mut()
                .zip(black_box(&gyro32))
                .zip(black_box(&accel32))
            {
                *o = kf32.step(&mut s, [z, a]);
            }
        })
    });
    let three = golden_model::<3, 1>("default platform x, gyro only, 3 states");
    let g32 = ModelKalman::<f32, 3, 1>::new(&three).unwrap();
    g.bench_function(BenchmarkId::new("3_states_gyro_only", "f32"), |b| {
        let mut s = g32.state_zero();
        b.iter(|| g32.process(&mut s, [black_box(&gyro32)], &mut out32))
    });
    // The paper's steady filter sample by sample (one multiply-add on the loop-carried path),
    // as the reference of the machine's speed: on a shared machine compare ratios.
    let paper =
        SteadyStateRate::<f32>::new(RateKalmanConfig::physical(1.0 / 800.0, 3.05e-6, 1.73e-3))
            .unwrap();
    g.bench_function(BenchmarkId::new("paper_steady_per_sample", "f32"), |b| {
        let mut s = SteadyRateState::default();
        b.iter(|| {
            for ((o, &z), &a) in out32
                .iter_mut()
                .zip(black_box(&gyro32))
                .zip(black_box(&accel32))
            {
                *o = paper.step(&mut s, z, a);
            }
        })
    });
    let bw32 = butterworth::lowpass::<f32>(2, 50.0, 800.0).unwrap();
    g.bench_function(BenchmarkId::new("biquad_butterworth2", "f32"), |b| {
        let mut s = SosState::new();
        b.iter(|| bw32.process_slice(&mut s, black_box(&gyro32), &mut out32))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
