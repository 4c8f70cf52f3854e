//! Simulation throughput: the default platform (800 Hz, two gyros, three accelerometers, all
//! noise terms of docs/design.md §2), static and with a random motion. Criterion prints samples/s
//! (one sample = one time step of the whole platform); the one-hour run is timed once and
//! printed beside it, since the target is "one hour in a few seconds".
#![allow(missing_docs)] // criterion_group! generates an undocumented function.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gyroaid_analysis::platform::Platform;
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::sim::motion::{Motion, Waveform};
use gyroaid_analysis::sim::{SimOptions, simulate};
use gyroaid_core::units::RAD_PER_DEG;
use std::hint::black_box;
use std::time::Instant;

fn motions() -> Vec<(&'static str, Motion)> {
    let mut sines = Motion::stationary();
    sines.rate_rad_s[0] = Waveform::sine(1.0 * RAD_PER_DEG, 2.0, 0.0);
    sines.rate_rad_s[1] = Waveform::sine(1.0 * RAD_PER_DEG, 15.0, 0.0);
    let mut random = Motion::stationary();
    random.rate_rad_s[0] = Waveform::Random {
        psd: vec![(0.5, 1e-4), (20.0, 1e-4), (100.0, 1e-6)],
    };
    random.rate_rad_s[1] = random.rate_rad_s[0].clone();
    vec![
        ("static", Motion::stationary()),
        ("sines", sines),
        ("random", random),
    ]
}

fn bench(c: &mut Criterion) {
    let p = Platform::paper_default();
    let duration_s = 60.0;
    let samples = (duration_s * p.sample_rate_hz) as u64;
    let mut g = c.benchmark_group("simulate_default_platform_60s");
    g.throughput(Throughput::Elements(samples));
    g.sample_size(10);
    for (name, m) in motions() {
        let opts = SimOptions {
            duration_s,
            seed: 1,
            accel_truth: false,
        };
        g.bench_function(name, |b| {
            b.iter(|| black_box(simulate(&p, &m, &opts, &NoProgress).unwrap()))
        });
    }
    g.finish();

    for (name, m) in motions() {
        let opts = SimOptions {
            duration_s: 3600.0,
            seed: 1,
            accel_truth: false,
        };
        let start = Instant::now();
        let out = simulate(&p, &m, &opts, &NoProgress).unwrap();
        let s = start.elapsed().as_secs_f64();
        println!(
            "one hour, default platform, {name}: {:.2} s for {} samples ({:.2e} samples/s)",
            s,
            out.len(),
            out.len() as f64 / s
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
