//! OADEV at every τ through the FFT path (`allan::all_tau`) against the direct sums, on the
//! noise types whose cancellation differs (white, flicker and random-walk FM, a drift, white
//! PM phase data): 1e-9 relative (the bound), and a progress that moves.

use std::sync::atomic::{AtomicU64, Ordering};

use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, DataKind, TauSpec};
use gyroaid_analysis::progress::{NoProgress, Progress};
use gyroaid_analysis::sim::noise::{Flicker, NoiseRng, RandomWalk};

#[derive(Default)]
struct Counter {
    total: AtomicU64,
    done: AtomicU64,
    calls: AtomicU64,
}

impl Progress for Counter {
    fn start(&self, total: u64, _what: &str) {
        self.total.store(total, Ordering::SeqCst);
    }
    fn advance(&self, done: u64) {
        self.done.fetch_add(done, Ordering::SeqCst);
        self.calls.fetch_add(1, Ordering::SeqCst);
    }
}

fn records(n: usize) -> Vec<(&'static str, Vec<f64>, DataKind)> {
    let mut rng = NoiseRng::new(14, 0);
    let white: Vec<f64> = (0..n).map(|_| 0.3 + rng.normal()).collect();
    let mut fl = Flicker::new(1.0, [1.0 / n as f64, 0.5], 1.0, &mut rng);
    let flicker: Vec<f64> = (0..n)
        .map(|_| fl.step(&mut rng) + 0.1 * rng.normal())
        .collect();
    let mut rw = RandomWalk::new(1.0, 1.0);
    let walk: Vec<f64> = (0..n).map(|_| rw.step(&mut rng) + rng.normal()).collect();
    let drift: Vec<f64> = (0..n).map(|k| 1e-3 * k as f64 + rng.normal()).collect();
    let mut x = 0.0;
    let phase: Vec<f64> = (0..n)
        .map(|_| {
            x += 1e-3 * rng.normal();
            x + rng.normal()
        })
        .collect();
    vec![
        ("white FM", white, DataKind::Rate),
        ("flicker FM", flicker, DataKind::Rate),
        ("random-walk FM", walk, DataKind::Rate),
        ("white FM + drift", drift, DataKind::Rate),
        ("white PM phase", phase, DataKind::Phase),
    ]
}

#[test]
fn every_tau_agrees_with_the_direct_sums() {
    let n = 40_000;
    for (name, data, dk) in records(n) {
        let all = AllanOptions {
            kind: AllanKind::Overlapping,
            taus: TauSpec::All,
            confidence: None,
        };
        let progress = Counter::default();
        let fast = allan::compute(&data, dk, 1.0, &all, &progress).unwrap();
        assert_eq!(fast.len(), (dk.phase_points(n) - 1) / 4);
        let (total, done) = (
            progress.total.load(Ordering::SeqCst),
            progress.done.load(Ordering::SeqCst),
        );
        assert_eq!(done, total, "{name}: progress reaches its total");
        assert!(
            progress.calls.load(Ordering::SeqCst) >= 5,
            "{name}: progress moves"
        );
        // The direct sums, in batches too small for the FFT path, at every 7th factor and the
        // last ones.
        let ms: Vec<usize> = (1..=fast.len())
            .filter(|m| m % 7 == 0 || *m + 3 > fast.len())
            .collect();
        let mut worst = 0.0f64;
        for batch in ms.chunks(100) {
            let opts = AllanOptions {
                taus: TauSpec::Factors(batch.to_vec()),
                ..all.clone()
            };
            for p in allan::compute(&data, dk, 1.0, &opts, &NoProgress).unwrap() {
                let f = &fast[p.m - 1];
                assert_eq!(f.m, p.m);
                worst = worst.max((f.deviation / p.deviation - 1.0).abs());
            }
        }
        println!(
            "{name}: {} factors, worst relative difference to the direct sums {worst:.1e}",
            fast.len()
        );
        assert!(worst < 1e-9, "{name}: {worst:e}");
    }
}
