//! A large offset costs no digits: the OCXO's raw readings in Hz (10⁷ + 0.13 ± 10⁻³, the
//! float64 values of the file) through OADEV, MDEV, ADEV, HDEV, OHDEV, TOTDEV and TIE rms
//! (frequency data), and PHASE.DAT + 10⁶ s (phase data), against 50-digit mpmath values
//! computed from the same float64 inputs (reference/noise/offset_golden.json, gen_offset.py),
//! 1e-12 relative; and the same record as fractional frequency agrees with it scaled by 10⁷.

use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, AllanPoint, DataKind, TauSpec};
use gyroaid_analysis::progress::NoProgress;
use serde_json::Value;

use crate::noise_files::{golden, read_column};

fn compute(data: &[f64], dk: DataKind, kind: AllanKind, ms: &[usize]) -> Vec<AllanPoint> {
    let opts = AllanOptions {
        kind,
        taus: TauSpec::Factors(ms.to_vec()),
        confidence: None,
    };
    let pts = allan::compute(data, dk, 1.0, &opts, &NoProgress).unwrap();
    assert_eq!(pts.len(), ms.len(), "{}", kind.name());
    pts
}

/// `kind` of `data` at the golden rows' factors against their `key` values, 1e-12 relative;
/// the points, and the worst relative difference folded into `worst`.
fn against_mpmath(
    data: &[f64],
    dk: DataKind,
    kind: AllanKind,
    key: &str,
    rows: &[Value],
    worst: &mut f64,
) -> Vec<AllanPoint> {
    let ms: Vec<usize> = rows
        .iter()
        .map(|r| r["m"].as_u64().unwrap() as usize)
        .collect();
    let pts = compute(data, dk, kind, &ms);
    for (p, r) in pts.iter().zip(rows) {
        let want = r[key].as_f64().unwrap();
        let rel = (p.deviation / want - 1.0).abs();
        *worst = worst.max(rel);
        assert!(
            rel < 1e-12,
            "{key} m={}: {} vs mpmath {want} ({rel:.1e})",
            p.m,
            p.deviation
        );
    }
    pts
}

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
    let y: Vec<f64> = hz.iter().map(|f| f / 1e7 - 1.0).collect();
    let rows = g["results"].as_array().unwrap();
    for (kind, key) in kinds {
        let raw = against_mpmath(&hz, DataKind::Frequency, kind, key, rows, &mut worst);
        let frac = compute(&y, DataKind::Frequency, kind, &ms);
        for (p, q) in raw.iter().zip(&frac) {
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
    let mut worst = 0.0f64;
    for (kind, key) in [
        (AllanKind::Overlapping, "oadev"),
        (AllanKind::Modified, "mdev"),
        (AllanKind::Total, "totdev"),
        (AllanKind::TieRms, "tierms"),
    ] {
        against_mpmath(&x, DataKind::Phase, kind, key, rows, &mut worst);
    }
    println!("PHASE.DAT + 1e6 s vs 50-digit mpmath: worst relative difference {worst:.1e}");
}
