//! Throughput of the core filters, one channel on one core: ns/sample and samples/s
//! (criterion prints the throughput in elements/s). Targets (issue 2): ≥ 4e8 samples/s for the
//! steady-state filter, ≥ 2e8 for the time-varying one, ≥ 3e8 for a 2nd-order Butterworth.
//! The flight-controller filters (notch, PT3, dynamic notch, RPM notches) run in f32 at 8 kHz.
//!
//! Run: `cargo bench -p gyroaid-core --bench filters`.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use criterion::{BenchmarkId, Criterion, Throughput, black_box, criterion_group, criterion_main};
use gyroaid_core::RateFilter;
use gyroaid_core::accel::Triangle;
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman, Sym2};
use gyroaid_core::biquad::SosState;
use gyroaid_core::butterworth;
use gyroaid_core::kalman::{RateKalman, RateKalmanConfig, SteadyRateState, SteadyStateRate};

const N: usize = 1 << 16;

fn signals() -> (Vec<f64>, Vec<f64>) {
    // Deterministic pseudo-noise (a linear congruential generator keeps the bench dependency-free).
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

fn config() -> RateKalmanConfig {
    RateKalmanConfig::physical(1.0 / 800.0, 3.05e-6, 1.73e-3)
}

fn bench(c: &mut Criterion) {
    let (gyro, accel) = signals();
    let gyro32: Vec<f32> = gyro.iter().map(|&v| v as f32).collect();
    let accel32: Vec<f32> = accel.iter().map(|&v| v as f32).collect();
    let mut out = vec![0.0f64; N];
    let mut out32 = vec![0.0f32; N];
    let mut g = c.benchmark_group("filters");
    g.throughput(Throughput::Elements(N as u64));

    let steady = SteadyStateRate::<f64>::new(config()).unwrap();
    g.bench_function(BenchmarkId::new("steady_state", "f64"), |b| {
        let mut s = SteadyRateState::default();
        b.iter(|| steady.step_slice(&mut s, black_box(&gyro), black_box(&accel), &mut out))
    });
    let steady32 = SteadyStateRate::<f32>::new(config()).unwrap();
    g.bench_function(BenchmarkId::new("steady_state", "f32"), |b| {
        let mut s = SteadyRateState::default();
        b.iter(|| steady32.step_slice(&mut s, black_box(&gyro32), black_box(&accel32), &mut out32))
    });
    g.bench_function(BenchmarkId::new("steady_state_per_sample", "f64"), |b| {
        let mut s = SteadyRateState::default();
        b.iter(|| {
            for i in 0..N {
                out[i] = steady.step(&mut s, black_box(gyro[i]), black_box(accel[i]));
            }
        })
    });

    let kf = RateKalman::<f64>::new(config()).unwrap();
    g.bench_function(BenchmarkId::new("time_varying", "f64"), |b| {
        let mut s = kf.state(0.0, 1e-2);
        b.iter(|| kf.step_slice(&mut s, black_box(&gyro), black_box(&accel), &mut out))
    });
    let kf32 = RateKalman::<f32>::new(config()).unwrap();
    g.bench_function(BenchmarkId::new("time_varying", "f32"), |b| {
        let mut s = kf32.state(0.0, 1e-2);
        b.iter(|| kf32.step_slice(&mut s, black_box(&gyro32), black_box(&accel32), &mut out32))
    });
    let mut gated = config();
    gated.innovation_gate = Some(16.0);
    let kfg = RateKalman::<f64>::new(gated).unwrap();
    g.bench_function(BenchmarkId::new("time_varying_gated", "f64"), |b| {
        let mut s = kfg.state(0.0, 1e-2);
        b.iter(|| kfg.step_slice(&mut s, black_box(&gyro), black_box(&accel), &mut out))
    });

    let aware = BiasAwareKalman::<f64>::new(BiasAwareConfig {
        rate: config(),
        bias_q_per_step: 1e-9,
    })
    .unwrap();
    g.bench_function(BenchmarkId::new("bias_aware", "f64"), |b| {
        let mut s = aware.state(
            0.0,
            0.0,
            Sym2 {
                p00: 1e-2,
                p01: 0.0,
                p11: 1.0,
            },
        );
        b.iter(|| aware.step_slice(&mut s, black_box(&gyro), black_box(&accel), &mut out))
    });
    let aware32 = BiasAwareKalman::<f32>::new(BiasAwareConfig {
        rate: config(),
        bias_q_per_step: 1e-9,
    })
    .unwrap();
    g.bench_function(BenchmarkId::new("bias_aware", "f32"), |b| {
        let mut s = aware32.state(
            0.0,
            0.0,
            Sym2 {
                p00: 1e-2,
                p01: 0.0,
                p11: 1.0,
            },
        );
        b.iter(|| aware32.step_slice(&mut s, black_box(&gyro32), black_box(&accel32), &mut out32))
    });

    let bw = butterworth::lowpass::<f64>(2, 50.0, 800.0).unwrap();
    g.bench_function(BenchmarkId::new("butterworth2", "f64"), |b| {
        let mut s = SosState::new();
        b.iter(|| bw.process_slice(&mut s, black_box(&gyro), &mut out))
    });
    // The same cascade as a rate filter (missing-sample checks, blocks of 256).
    g.bench_function(BenchmarkId::new("butterworth2_rate_filter", "f64"), |b| {
        let mut s = SosState::new();
        b.iter(|| bw.step_slice(&mut s, black_box(&gyro), &[], &mut out))
    });
    let bw32 = butterworth::lowpass::<f32>(2, 50.0, 800.0).unwrap();
    g.bench_function(BenchmarkId::new("butterworth2", "f32"), |b| {
        let mut s = SosState::new();
        b.iter(|| bw32.process_slice(&mut s, black_box(&gyro32), &mut out32))
    });

    // The flight-controller filters at 8 kHz, f32 as in firmware, sample by sample.
    let fs = 8000.0;
    let notch32 = gyroaid_core::notch::design::<f32>(220.0, 40.0, fs).unwrap();
    g.bench_function(BenchmarkId::new("notch", "f32"), |b| {
        let mut s = notch32.start(0.0);
        b.iter(|| notch32.step_slice(&mut s, black_box(&gyro32), &[], &mut out32))
    });
    let pt3 = gyroaid_core::pt_n::Pt3::<f32>::new(100.0, fs).unwrap();
    g.bench_function(BenchmarkId::new("pt3", "f32"), |b| {
        let mut s = pt3.start(0.0);
        b.iter(|| pt3.step_slice(&mut s, black_box(&gyro32), &[], &mut out32))
    });
    let dynamic = gyroaid_core::dyn_notch::DynamicNotch::<f32, 72, 3>::new(
        gyroaid_core::dyn_notch::DynamicNotchConfig::betaflight(fs),
    )
    .unwrap();
    g.bench_function(BenchmarkId::new("dynamic_notch_72x3", "f32"), |b| {
        let mut s = dynamic.start(0.0);
        b.iter(|| dynamic.step_slice(&mut s, black_box(&gyro32), &[], &mut out32))
    });
    let rpm = gyroaid_core::rpm::RpmNotch::<f32, 4, 3>::new(
        gyroaid_core::rpm::RpmNotchConfig::betaflight(fs),
    )
    .unwrap();
    g.bench_function(BenchmarkId::new("rpm_notch_4x3", "f32"), |b| {
        let mut s = rpm.start(0.0);
        b.iter(|| {
            for i in 0..N {
                let m = 200.0 + 1e4 * accel32[i].abs();
                out32[i] = rpm.step_rpm(
                    &mut s,
                    black_box(gyro32[i]),
                    &[m, m + 3.0, m + 7.0, m + 11.0],
                );
            }
        })
    });

    let tri = Triangle::<f64>::new(0.1, 0.1).unwrap();
    let a1 = &accel;
    let a2 = &gyro;
    g.bench_function(BenchmarkId::new("triangle", "f64"), |b| {
        b.iter(|| {
            for i in 0..N {
                let [x, y] = tri.angular_accel_rad_s2(a1[i], a2[i], a1[N - 1 - i]);
                out[i] = x + y;
            }
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(2)).warm_up_time(std::time::Duration::from_millis(500));
    targets = bench
}
criterion_main!(benches);
