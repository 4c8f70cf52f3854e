//! The estimators beyond the classic five (TDEV, TOTDEV, MTOTDEV, TTOTDEV, HTOTDEV, Theo1,
//! TheoBR, TheoH, TIE rms, MTIE) against allantools 2024.06 (reference/noise/
//! allan_more_golden.json, 1e-10 relative), Stable32 1.60's TDEV and TOTDEV runs of PHASE.DAT
//! and the OCXO (to the printed 5 digits, term counts exact) and the NBS14 published values
//! (1e-6, the published 7 digits). Every test prints the worst relative difference it saw.

use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, DataKind, TauSpec};
use gyroaid_analysis::progress::NoProgress;
use serde_json::Value;

use crate::noise_files::{
    golden, nbs14_1000, ocxo_y, read_column, read_s32, s32_tolerance, stable32_text,
};

fn run(data: &[f64], dk: DataKind, fs: f64, kind: AllanKind, ms: Vec<usize>) -> allan::AllanRun {
    let opts = AllanOptions {
        kind,
        taus: TauSpec::Factors(ms),
        confidence: Some(allan::ci::ONE_SIGMA),
    };
    allan::compute_run(data, dk, fs, &opts, &NoProgress).unwrap()
}

/// The record of the golden file: counts, or a file of stable32/.
fn record(rec: &Value) -> (Vec<f64>, DataKind, f64) {
    let dk = if rec["data_type"] == "phase" {
        DataKind::Phase
    } else {
        DataKind::Frequency
    };
    let fs = rec["sample_rate_hz"].as_f64().unwrap();
    let data = match rec["file"].as_str() {
        Some("PHASE.DAT") => read_column("PHASE.DAT"),
        Some("ocxo_frequency.txt") => {
            let y = ocxo_y();
            if rec["transform"].as_str().unwrap().contains("first 2000") {
                y[..2000].to_vec()
            } else {
                y
            }
        }
        Some(other) => panic!("file {other}"),
        None => {
            let (offset, lsb) = (
                rec["offset"].as_f64().unwrap(),
                rec["lsb"].as_f64().unwrap(),
            );
            rec["counts"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| offset + c.as_i64().unwrap() as f64 * lsb)
                .collect()
        }
    };
    (data, dk, fs)
}

#[test]
fn matches_allantools_to_1e_10() {
    let g = golden("allan_more_golden.json");
    let mut worst: std::collections::BTreeMap<String, f64> = Default::default();
    let mut count = 0;
    for r in g["results"].as_array().unwrap() {
        let name = r["record"].as_str().unwrap();
        let est = r["estimator"].as_str().unwrap();
        let (data, dk, fs) = record(&g["records"][name]);
        let kind = AllanKind::from_name(est).unwrap();
        let ms: Vec<usize> = r["m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap() as usize)
            .collect();
        let got = run(&data, dk, fs, kind, ms.clone());
        assert!(got.dropped.is_empty(), "{name} {est}: {:?}", got.dropped);
        assert_eq!(got.points.len(), ms.len());
        let n_phase = dk.phase_points(data.len());
        for (k, p) in got.points.iter().enumerate() {
            assert_eq!(p.m, ms[k]);
            let want = r["deviation"][k].as_f64().unwrap();
            let rel = (p.deviation / want - 1.0).abs();
            let w = worst.entry(format!("{name} {est}")).or_default();
            *w = w.max(rel);
            // TIE and MTIE also have a 50-digit mpmath value: at the largest factors of the
            // OCXO (two terms, differences of the integrated phase across the whole record)
            // allantools' plain cumsum is 1.9e-10 off it; there the mpmath value decides.
            let exact = r.get("mp_deviation").and_then(|v| v[k].as_f64());
            if let Some(mp) = exact {
                let rel_mp = (p.deviation / mp - 1.0).abs();
                let w = worst.entry(format!("{name} {est} (mpmath)")).or_default();
                *w = w.max(rel_mp);
                assert!(
                    rel_mp < 1e-11,
                    "{name} {est} m={}: {:e} vs mpmath {mp:e}",
                    p.m,
                    p.deviation
                );
            }
            let allantools_off = exact.is_some_and(|mp| (want / mp - 1.0).abs() > 1e-11);
            assert!(
                rel < 1e-10 || allantools_off,
                "{name} {est} m={}: {:e} vs allantools {want:e} ({rel:.1e})",
                p.m,
                p.deviation
            );
            if let Some(n) = r["n"].get(k).and_then(Value::as_u64) {
                // allantools counts Theo1's inner terms, (N − m)·m/2; we count the outer ones.
                let ours = if kind == AllanKind::Theo1 {
                    p.n * p.m / 2
                } else {
                    p.n
                };
                assert_eq!(ours as u64, n, "{name} {est} m={}: term count", p.m);
            }
            let per = kind.tau_per_factor(n_phase, p.m);
            assert!((p.tau_s - per * p.m as f64 / fs).abs() < 1e-12 * p.tau_s);
            count += 1;
        }
    }
    for (k, w) in &worst {
        println!("{k:26} worst relative difference {w:.2e}");
    }
    assert!(count > 300, "{count}");
}

#[test]
fn matches_stable32_tdev_and_totdev_all_tau_files() {
    let phase = read_column("PHASE.DAT");
    let y = ocxo_y();
    let mut rows = 0;
    for (file, data, dk, kind) in [
        (
            "phase_dat_tdev.txt",
            &phase,
            DataKind::Phase,
            AllanKind::Time,
        ),
        (
            "phase_dat_totdev.txt",
            &phase,
            DataKind::Phase,
            AllanKind::Total,
        ),
        (
            "stable32_tdev_alltau.txt",
            &y,
            DataKind::Frequency,
            AllanKind::Time,
        ),
        (
            "stable32_totdev_alltau.txt",
            &y,
            DataKind::Frequency,
            AllanKind::Total,
        ),
    ] {
        let s32 = read_s32(file);
        let got = run(data, dk, 1.0, kind, s32.iter().map(|r| r.m).collect());
        assert!(got.dropped.is_empty());
        let mut worst = 0.0f64;
        for (r, p) in s32.iter().zip(&got.points) {
            assert_eq!(p.m, r.m);
            assert_eq!(p.n, r.n, "{file} m={}: term count", r.m);
            worst = worst.max((p.deviation / r.sigma - 1.0).abs());
            assert!(
                (p.deviation - r.sigma).abs() <= s32_tolerance(r.sigma),
                "{file} m={}: {:.6e} vs Stable32 {:.4e}",
                r.m,
                p.deviation,
                r.sigma
            );
        }
        println!(
            "{file}: {} rows, worst relative difference vs Stable32 {worst:.2e}",
            s32.len()
        );
        rows += s32.len();
    }
    assert_eq!(rows, 907);
}

#[test]
fn matches_nbs14_totdev_and_tdev() {
    let y = nbs14_1000();
    let phase10 = read_column("nbs14_10_phase.txt");
    let reference = stable32_text("nbs14_reference.csv");
    let mut checked = 0;
    let mut worst = 0.0f64;
    for line in reference.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let kind = match c[1] {
            "TOTDEV" => AllanKind::Total,
            "TDEV" => AllanKind::Time,
            _ => continue,
        };
        let m: usize = c[2].parse().unwrap();
        let want: f64 = c[3].parse().unwrap();
        let got = if c[0] == "nbs14_1000_freq" {
            run(&y, DataKind::Frequency, 1.0, kind, vec![m])
        } else {
            run(&phase10, DataKind::Phase, 1.0, kind, vec![m])
        };
        let rel = (got.points[0].deviation / want - 1.0).abs();
        worst = worst.max(rel);
        assert!(
            rel < 1e-6,
            "{} {} m={m}: {} vs {want}",
            c[0],
            c[1],
            got.points[0].deviation
        );
        checked += 1;
    }
    assert_eq!(checked, 10);
    println!("NBS14 TOTDEV/TDEV: 10 published values, worst relative difference {worst:.2e}");
}

/// TDEV's and TOTDEV's intervals follow from the published EDFs: TDEV's bounds are MDEV's
/// scaled by τ/√3 (the same EDF), TOTDEV's EDF for white FM is 1.5·(N − 1)/m.
#[test]
fn intervals_follow_the_published_edfs() {
    let y = ocxo_y();
    let ms = vec![1, 4, 16, 64, 256, 1024];
    let tdev = run(&y, DataKind::Frequency, 1.0, AllanKind::Time, ms.clone());
    let mdev = run(
        &y,
        DataKind::Frequency,
        1.0,
        AllanKind::Modified,
        ms.clone(),
    );
    for (t, m) in tdev.points.iter().zip(&mdev.points) {
        let scale = t.tau_s / 3f64.sqrt();
        assert_eq!(t.alpha, m.alpha, "m={}", t.m);
        assert_eq!(t.edf, m.edf);
        assert!((t.deviation / (m.deviation * scale) - 1.0).abs() < 1e-14);
        assert!((t.ci_low.unwrap() / (m.ci_low.unwrap() * scale) - 1.0).abs() < 1e-12);
    }
    let tot = run(&y, DataKind::Frequency, 1.0, AllanKind::Total, ms);
    for p in &tot.points {
        let edf = p.edf.unwrap();
        match p.alpha.unwrap() {
            0 => assert!((edf - 1.5 * 19982.0 / p.m as f64).abs() < 1e-9),
            -1 => assert!((edf - (1.17 * 19982.0 / p.m as f64 - 0.22)).abs() < 1e-9),
            -2 => assert!((edf - (0.93 * 19982.0 / p.m as f64 - 0.36)).abs() < 1e-9),
            _ => {}
        }
        assert!(p.ci_low.unwrap() < p.deviation && p.deviation < p.ci_high.unwrap());
    }
}
