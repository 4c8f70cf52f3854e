//! A large offset costs no digits: the OCXO's raw readings in Hz (10⁷ + 0.13 ± 10⁻³, the
//! float64 values of the file) through OADEV and MDEV, against 50-digit mpmath values
//! computed from the same float64 inputs (reference/noise/offset_golden.json, gen_offset.py),
//! 1e-12 relative; and the same record as fractional frequency agrees with it scaled by 10⁷.

use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, DataKind, TauSpec};
use gyroaid_analysis::progress::NoProgress;
use serde_json::Value;

const REF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../reference/noise");

#[test]
fn raw_hz_readings_match_a_50_digit_reference() {
    let g: Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{REF}/offset_golden.json")).unwrap(),
    )
    .unwrap();
    let hz: Vec<f64> = std::fs::read_to_string(format!("{REF}/stable32/ocxo_frequency.txt"))
        .unwrap()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.parse().unwrap())
        .collect();
    let ms: Vec<usize> = g["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["m"].as_u64().unwrap() as usize)
        .collect();
    let mut worst = 0.0f64;
    for (kind, key) in [
        (AllanKind::Overlapping, "oadev"),
        (AllanKind::Modified, "mdev"),
    ] {
        let opts = AllanOptions {
            kind,
            taus: TauSpec::Factors(ms.clone()),
            confidence: None,
        };
        let raw = allan::compute(&hz, DataKind::Frequency, 1.0, &opts, &NoProgress).unwrap();
        let y: Vec<f64> = hz.iter().map(|f| f / 1e7 - 1.0).collect();
        let frac = allan::compute(&y, DataKind::Frequency, 1.0, &opts, &NoProgress).unwrap();
        for ((p, q), r) in raw.iter().zip(&frac).zip(g["results"].as_array().unwrap()) {
            let want = r[key].as_f64().unwrap();
            let rel = (p.deviation / want - 1.0).abs();
            worst = worst.max(rel);
            assert!(
                rel < 1e-12,
                "{key} m={}: {} vs mpmath {want} ({rel:.1e})",
                p.m,
                p.deviation
            );
            // y = f/1e7 − 1 rounds each reading to ~1e-16·1: the scaled deviations agree to
            // the precision of y itself (~1e-16 / 1e-11 relative at m = 1).
            assert!(
                (q.deviation * 1e7 / p.deviation - 1.0).abs() < 1e-4,
                "{key} m={}",
                p.m
            );
        }
    }
    println!("raw Hz readings vs 50-digit mpmath: worst relative difference {worst:.1e}");
}
