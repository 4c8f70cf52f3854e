#![allow(missing_docs)] // criterion_group! generates an undocumented function.

//! Criterion benchmarks of the noise analysis on 10⁷ samples: OADEV at octave taus (without and
//! with confidence intervals) and Welch with 4096-point segments; and OADEV at every τ of 10⁶
//! samples (the FFT path; the target is 10 s on 2 cores). The ratios against allantools
//! and scipy on the same data come from `bench/peers/noise_vs_peers.py` and
//! `bench/peers/allan_vs_allantools.py` (every estimator).

use criterion::{Criterion, criterion_group, criterion_main};
use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, DataKind, TauSpec};
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::psd::{self, WelchConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn record(n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut walk = 0.0;
    (0..n)
        .map(|_| {
            let (w, s): (f64, f64) = (
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
            );
            walk += 1e-4 * s;
            0.4 + 0.35 * w + walk
        })
        .collect()
}

fn noise(c: &mut Criterion) {
    let x = record(10_000_000);
    let fs = 100.0;
    let mut g = c.benchmark_group("noise_1e7");
    g.sample_size(10);
    let plain = AllanOptions {
        kind: AllanKind::Overlapping,
        taus: TauSpec::Octave,
        confidence: None,
    };
    g.bench_function("oadev_octave", |b| {
        b.iter(|| allan::compute(&x, DataKind::Rate, fs, &plain, &NoProgress).unwrap())
    });
    let ci = AllanOptions {
        confidence: Some(allan::ci::ONE_SIGMA),
        ..plain.clone()
    };
    g.bench_function("oadev_octave_with_ci", |b| {
        b.iter(|| allan::compute(&x, DataKind::Rate, fs, &ci, &NoProgress).unwrap())
    });
    // The intervals store the phase: a reused buffer saves its allocation and page faults.
    let mut scratch = Vec::new();
    g.bench_function("oadev_octave_with_ci_reused_buffer", |b| {
        b.iter(|| {
            allan::compute_with_scratch(&x, DataKind::Rate, fs, &ci, &NoProgress, &mut scratch)
                .unwrap()
        })
    });
    let cfg = WelchConfig {
        nperseg: Some(4096),
        ..Default::default()
    };
    g.bench_function("welch_4096", |b| {
        b.iter(|| psd::welch(&x, fs, &cfg, &NoProgress).unwrap())
    });
    g.finish();
}

fn all_tau(c: &mut Criterion) {
    let x = record(1_000_000);
    let mut g = c.benchmark_group("noise_1e6");
    // About 3 s an iteration on 2 cores: ten samples need about 40 s.
    g.sample_size(10)
        .measurement_time(std::time::Duration::from_secs(40));
    let every = AllanOptions {
        kind: AllanKind::Overlapping,
        taus: TauSpec::All,
        confidence: None,
    };
    g.bench_function("oadev_every_tau", |b| {
        b.iter(|| allan::compute(&x, DataKind::Rate, 100.0, &every, &NoProgress).unwrap())
    });
    g.finish();
}

criterion_group!(benches, noise, all_tau);
criterion_main!(benches);
