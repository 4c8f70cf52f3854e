//! A large offset costs no digits: the OCXO's raw readings in Hz (10⁷ + 0.13 ± 10⁻³, the
//! float64 values of the file) through OADEV, MDEV, ADEV, HDEV, OHDEV, TOTDEV and TIE rms
//! (frequency data), against 50-digit mpmath values
//! computed from the same float64 inputs (reference/noise/offset_golden.json, gen_offset.py),
//! 1e-12 relative; and the same record as fractional frequency agrees with it scaled by 10⁷.

use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, DataKind, TauSpec};
use gyroaid_analysis::progress::NoProgress;

use crate::noise_files::{golden, read_column};

#[test]
fn raw_hz_readings_match_a_50_digit_reference() {
    let g = golden("offset_golden.json");
    let hz = read_column("ocxo_frequency.txt");
    let ms: Vec<usize> = g["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["m"].as_u64().unwrap() as usize)
        .collect();
    let mut worst = 0.0f64;
    let kinds = [
        (AllanKind::Overlapping, "oadev"),
        (AllanKind::Modified, "mdev"),
        (AllanKind::Allan, "adev"),
        (AllanKind::Hadamard, "hdev"),
        (AllanKind::OverlappingHadamard, "ohdev"),
        (AllanKind::Total, "totdev"),
        (AllanKind::TieRms, "tierms"),
    ];
    for (kind, key) in kinds {
        let opts = AllanOptions {
            kind,
            taus: TauSpec::Factors(ms.clone()),
            confidence: None,
        };
        let raw = allan::compute(&hz, DataKind::Frequency, 1.0, &opts, &NoProgress).unwrap();
        let y: Vec<f64> = hz.iter().map(|f| f / 1e7 - 1.0).collect();
        let frac = allan::compute(&y, DataKind::Frequency, 1.0, &opts, &NoProgress).unwrap();
        assert_eq!(raw.len(), ms.len(), "{key}");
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

/// Phase data with a large offset: PHASE.DAT + 10⁶ s (the float64 sums) through OADEV, MDEV,
/// TOTDEV and TIE rms against 50-digit mpmath values of the same inputs, 1e-12 relative.
#[test]
fn offset_phase_matches_a_50_digit_reference() {
    let g = golden("offset_golden.json");
    let g = &g["phase_offset"];
    let offset = g["offset"].as_f64().unwrap();
    let x: Vec<f64> = read_column("PHASE.DAT")
        .iter()
        .map(|v| offset + v)
        .collect();
    assert_eq!(x.len(), 1001);
    let rows = g["results"].as_array().unwrap();
    let ms: Vec<usize> = rows
        .iter()
        .map(|r| r["m"].as_u64().unwrap() as usize)
        .collect();
    let mut worst = 0.0f64;
    for (kind, key) in [
        (AllanKind::Overlapping, "oadev"),
        (AllanKind::Modified, "mdev"),
        (AllanKind::Total, "totdev"),
        (AllanKind::TieRms, "tierms"),
    ] {
        let opts = AllanOptions {
            kind,
            taus: TauSpec::Factors(ms.clone()),
            confidence: None,
        };
        let pts = allan::compute(&x, DataKind::Phase, 1.0, &opts, &NoProgress).unwrap();
        assert_eq!(pts.len(), ms.len(), "{key}");
        for (p, r) in pts.iter().zip(rows) {
            let want = r[key].as_f64().unwrap();
            let rel = (p.deviation / want - 1.0).abs();
            worst = worst.max(rel);
            assert!(
                rel < 1e-12,
                "{key} m={}: {} vs mpmath {want} ({rel:.1e})",
                p.m,
                p.deviation
            );
        }
    }
    println!("PHASE.DAT + 1e6 s vs 50-digit mpmath: worst relative difference {worst:.1e}");
}
