//! Times OADEV at every τ (`TauSpec::All`, with the noise identification and intervals) on a
//! simulated gyro record and checks a sample of factors against the direct sums.
//!
//! ```text
//! cargo run --release -p gyroaid-analysis --example noise_alltau -- [SAMPLES]
//! ```
//!
//! Prints the wall time, how often the progress moved, and the worst relative difference of
//! 200 factors to the direct sums.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, DataKind, TauSpec};
use gyroaid_analysis::progress::{NoProgress, Progress};
use gyroaid_analysis::sim::noise::{NoiseRng, RandomWalk};

#[derive(Default)]
struct Counter(AtomicU64, AtomicU64);

impl Progress for Counter {
    fn start(&self, total: u64, _what: &str) {
        self.0.store(total, Ordering::SeqCst);
    }
    fn advance(&self, done: u64) {
        self.1.fetch_add(done, Ordering::SeqCst);
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(1_000_000);
    let fs = 100.0;
    let mut rng = NoiseRng::new(1, 0);
    let mut walk = RandomWalk::new(1e-4, 1.0 / fs);
    let y: Vec<f64> = (0..n)
        .map(|_| 0.4 + 3e-3 * rng.normal() + walk.step(&mut rng))
        .collect();
    for confidence in [None, Some(allan::ci::ONE_SIGMA)] {
        let opts = AllanOptions {
            kind: AllanKind::Overlapping,
            taus: TauSpec::All,
            confidence,
        };
        let progress = Counter::default();
        let t = Instant::now();
        let pts = allan::compute(&y, DataKind::Rate, fs, &opts, &progress)?;
        let secs = t.elapsed().as_secs_f64();
        let step = (pts.len() / 200).max(1);
        let sample: Vec<usize> = (1..=pts.len()).step_by(step).collect();
        let mut worst = 0.0f64;
        for batch in sample.chunks(100) {
            let direct = AllanOptions {
                taus: TauSpec::Factors(batch.to_vec()),
                confidence: None,
                ..opts.clone()
            };
            for p in allan::compute(&y, DataKind::Rate, fs, &direct, &NoProgress)? {
                worst = worst.max((pts[p.m - 1].deviation / p.deviation - 1.0).abs());
            }
        }
        println!(
            "{{\"samples\": {n}, \"factors\": {}, \"intervals\": {}, \"seconds\": {secs:.3}, \"progress_done\": {}, \"progress_total\": {}, \"worst_vs_direct\": {worst:.2e}}}",
            pts.len(),
            confidence.is_some(),
            progress.1.load(Ordering::SeqCst),
            progress.0.load(Ordering::SeqCst)
        );
    }
    Ok(())
}
