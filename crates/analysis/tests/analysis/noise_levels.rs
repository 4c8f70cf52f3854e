//! The paper's noise level (docs/design.md §1) against closed forms, and progress reporting.

use std::sync::atomic::{AtomicU64, Ordering};

use gyroaid_analysis::allan::{self, AllanKind, TauSpec};
use gyroaid_analysis::levels;
use gyroaid_analysis::progress::Progress;
use gyroaid_analysis::psd::{self, WelchConfig};
use gyroaid_core::biquad::SosState;
use gyroaid_core::butterworth;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn white(n: usize, sigma: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let g: f64 = StandardNormal.sample(&mut rng);
            sigma * g
        })
        .collect()
}

/// docs/design.md §1: white noise of 0.005 °/s/√Hz at 800 Hz through a 2nd-order 50 Hz Butterworth
/// has the paper's level `N·sqrt(B_n/(fs/2))` with the filter's noise bandwidth B_n. B_n is
/// computed here from the filter's own impulse response (`Σh²·fs/2`, exact for the discrete
/// filter); docs/design.md's reading (≈ 55.5 Hz analog → ≈ 0.0019) is checked on the way.
#[test]
fn paper_level_of_white_and_butterworth_filtered_noise() {
    let fs = 800.0;
    let n_density = 0.005; // °/s/√Hz, one-sided
    let sigma = n_density * (fs / 2.0f64).sqrt();
    let x = white(2_000_000, sigma, 3);
    let raw = levels::paper_level(&x, fs).unwrap();
    assert!((raw / n_density - 1.0).abs() < 0.002, "raw level {raw}");

    let sos = butterworth::lowpass::<f64>(2, 50.0, fs).unwrap();
    let mut state = SosState::new();
    let mut y = vec![0.0; x.len()];
    sos.process_slice(&mut state, &x, &mut y);
    // Noise bandwidth of the discrete filter: Σ h² · fs / 2 (one-sided) — from its impulse response.
    let mut st = SosState::new();
    let h2: f64 = (0..20_000)
        .map(|k| sos.process(&mut st, if k == 0 { 1.0 } else { 0.0 }).powi(2))
        .sum();
    let noise_bw_hz = h2 * fs / 2.0;
    // Analog 2nd-order Butterworth: B_n = π·fc/(2√2) = 55.5 Hz; the bilinear design at 800 Hz
    // sits 1.7 % lower (54.6 Hz).
    let analog = std::f64::consts::PI * 50.0 / (2.0 * 2f64.sqrt());
    assert!(
        (noise_bw_hz / analog - 1.0).abs() < 0.025,
        "noise bandwidth {noise_bw_hz} vs analog {analog}"
    );
    let want = n_density * (noise_bw_hz / (fs / 2.0)).sqrt();
    let got = levels::paper_level(&y[1000..], fs).unwrap();
    assert!(
        (got / want - 1.0).abs() < 0.005,
        "filtered level {got} vs {want}"
    );
    assert!(
        (got - 0.0019).abs() < 0.0001,
        "docs/design.md's ≈0.0019, got {got}"
    );
    let s = levels::summary(&y, fs).unwrap();
    assert!((s.rms / (fs / 2.0f64).sqrt() - s.paper_level_per_rt_hz).abs() < 1e-15);

    // The same level from the Welch PSD: sqrt(mean one-sided PSD over 0..fs/2).
    let spec = psd::welch(
        &y,
        fs,
        &WelchConfig {
            nperseg: Some(8192),
            ..Default::default()
        },
        &gyroaid_analysis::progress::NoProgress,
    )
    .unwrap();
    let mean_psd = levels::band_density(&spec, 0.0, fs / 2.0).unwrap();
    assert!(
        (mean_psd / got - 1.0).abs() < 0.01,
        "PSD-mean level {mean_psd} vs {got}"
    );
}

#[derive(Default)]
struct Counter {
    total: AtomicU64,
    done: AtomicU64,
    finished: AtomicU64,
}

impl Progress for Counter {
    fn start(&self, total: u64, _what: &str) {
        self.total.store(total, Ordering::SeqCst);
    }
    fn advance(&self, done: u64) {
        self.done.fetch_add(done, Ordering::SeqCst);
    }
    fn finish(&self) {
        self.finished.fetch_add(1, Ordering::SeqCst);
    }
}

/// Progress adds up to the announced total for every estimator and for Welch.
#[test]
fn progress_reaches_its_total() {
    let x = white(300_000, 1.0, 9);
    for kind in [
        AllanKind::Allan,
        AllanKind::Overlapping,
        AllanKind::Modified,
        AllanKind::Hadamard,
        AllanKind::OverlappingHadamard,
    ] {
        let p = Counter::default();
        allan::deviation(&x, 100.0, kind, &TauSpec::Octave, &p).unwrap();
        let total = p.total.load(Ordering::SeqCst);
        assert!(total > 0);
        assert_eq!(p.done.load(Ordering::SeqCst), total, "{kind:?}");
        assert_eq!(p.finished.load(Ordering::SeqCst), 1);
    }
    let p = Counter::default();
    let s = psd::welch(&x, 100.0, &WelchConfig::default(), &p).unwrap();
    assert_eq!(p.total.load(Ordering::SeqCst), s.segments as u64);
    assert_eq!(p.done.load(Ordering::SeqCst), s.segments as u64);
}
