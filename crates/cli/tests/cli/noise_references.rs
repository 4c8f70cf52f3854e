//! `gyroaid noise --data phase|frequency` end to end against the committed references of
//! `reference/noise/`: Stable32 1.60's published runs of PHASE.DAT (phase data) and of the
//! OCXO (frequency readings in Hz), and allantools 2024.06's goldens of the estimators beyond
//! the classic five (`allan_more_golden.json`). Each test prints the worst relative difference
//! per file × estimator (the table of docs/noise.md, `-- --nocapture`).
//!
//! Tolerances: Stable32 prints five digits, so a deviation must lie within half a unit of its
//! fifth digit (+2 %, as the library tests) and the term count `#` must be
//! exact; allantools' values within 1e-10 relative (the library's own tolerance), except TIE rms
//! and MTIE, compared with the 50-digit mpmath value where the golden carries one (allantools'
//! plain cumulative sum is 1.9e-10 off it at the OCXO's largest factors), within 1e-11.

use std::fmt::Write as _;
use std::path::Path;

use gyroaid_testkit::cmd::{gyroaid, json};
use gyroaid_testkit::golden;
use gyroaid_testkit::workspace_root;
use serde_json::Value;

/// Runs `noise` on `file` (one headerless column at `rate_hz`) with `data`, `kind` and the τ
/// list `taus_s`; returns the points of the run and its notes.
fn run(file: &Path, rate_hz: f64, data: &str, kind: &str, taus_s: &[f64]) -> (Vec<Value>, Value) {
    let dir = tempfile::tempdir().unwrap();
    let taus: Vec<String> = taus_s.iter().map(|t| format!("{t}")).collect();
    let out = gyroaid()
        .arg("noise")
        .arg(file)
        .args([
            "--no-header",
            "--rate",
            &rate_hz.to_string(),
            "--columns",
            "1",
        ])
        .args(["--data", data, "--kind", kind, "--taus", &taus.join(",")])
        .arg("--json")
        .arg("--out")
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{kind} on {}: {}",
        file.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let r = json(&out.stdout);
    let run = &r["columns"][0]["deviations"][0];
    assert_eq!(run["kind"], kind);
    (
        run["points"].as_array().unwrap().clone(),
        run["notes"].clone(),
    )
}

/// A Stable32 result file: (AF, #, sigma) per row.
fn stable32_rows(path: &Path) -> Vec<(usize, usize, f64)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (
                f[0].parse().unwrap(),
                f[2].parse().unwrap(),
                f[5].parse().unwrap(),
            )
        })
        .collect()
}

/// Half a unit of the fifth significant digit of a printed `v`.
fn half_digit(v: f64) -> f64 {
    0.5 * 10f64.powi(v.abs().log10().floor() as i32 - 4)
}

#[test]
fn stable32_runs_of_phase_dat_and_the_ocxo() {
    let dir = workspace_root().join("reference/noise/stable32");
    // PHASE.DAT: phase data at τ0 = 1 s. The OCXO: readings in Hz of a 10 MHz oscillator as
    // frequency data; its deviations in Hz over 10⁷ are Stable32's fractional ones.
    let cases = [
        ("PHASE.DAT", "phase", 1.0, "phase_dat"),
        ("ocxo_frequency.txt", "frequency", 1e7, "stable32"),
    ];
    let mut table = String::new();
    for (file, data, scale, prefix) in cases {
        for kind in ["adev", "oadev", "mdev", "tdev", "hdev", "ohdev", "totdev"] {
            let reference = dir.join(if prefix == "phase_dat" {
                format!("{prefix}_{kind}.txt")
            } else {
                format!("{prefix}_{kind}_alltau.txt")
            });
            let rows = stable32_rows(&reference);
            let taus: Vec<f64> = rows.iter().map(|r| r.0 as f64).collect();
            let (points, notes) = run(&dir.join(file), 1.0, data, kind, &taus);
            assert_eq!(notes.as_array().unwrap().len(), 0, "{kind} {file}: {notes}");
            assert_eq!(points.len(), rows.len(), "{kind} {file}");
            let mut worst = 0f64;
            for (p, (af, n, sigma)) in points.iter().zip(&rows) {
                assert_eq!(p["m"].as_u64().unwrap() as usize, *af);
                assert_eq!(
                    p["n"].as_u64().unwrap() as usize,
                    *n,
                    "{kind} {file} m={af}"
                );
                let ours = p["deviation"].as_f64().unwrap() / scale;
                let d = (ours - sigma).abs();
                assert!(
                    d <= 1.02 * half_digit(*sigma),
                    "{kind} {file} m={af}: {ours} vs Stable32 {sigma}"
                );
                worst = worst.max(d / sigma);
            }
            writeln!(
                table,
                "| {file} ({data}) | {kind} | Stable32 | {} | {worst:.1e} |",
                rows.len()
            )
            .unwrap();
        }
    }
    eprintln!("{table}");
    // The first case: PHASE.DAT as phase at τ = 1 s.
    let (p, _) = run(&dir.join("PHASE.DAT"), 1.0, "phase", "oadev", &[1.0]);
    assert!((p[0]["deviation"].as_f64().unwrap() - 0.29223).abs() < half_digit(0.29223));
}

#[test]
fn allantools_goldens_of_the_extended_estimators() {
    let g = golden::json("noise/allan_more_golden.json");
    let tmp = tempfile::tempdir().unwrap();
    let stable32 = workspace_root().join("reference/noise/stable32");
    // Each record as a one-column file: the golden's own values, written shortest round-trip
    // so the command reads exactly the float64 values allantools was given.
    let mut files = std::collections::BTreeMap::new();
    for (name, rec) in g["records"].as_object().unwrap() {
        let values: Vec<f64> = if let Some(file) = rec["file"].as_str() {
            let text = std::fs::read_to_string(stable32.join(file)).unwrap();
            let v: Vec<f64> = text
                .lines()
                .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
                .map(|l| l.trim().parse::<f64>().unwrap())
                .collect();
            match rec["transform"].as_str() {
                Some("f/1e7 - 1") => v.iter().map(|f| f / 1e7 - 1.0).collect(),
                Some("f/1e7 - 1, first 2000") => v[..2000].iter().map(|f| f / 1e7 - 1.0).collect(),
                _ => v,
            }
        } else {
            let (offset, lsb) = (golden::float(&rec["offset"]), golden::float(&rec["lsb"]));
            golden::floats(&rec["counts"])
                .iter()
                .map(|c| offset + c * lsb)
                .collect()
        };
        let data = if rec["data_type"] == "phase" {
            "phase"
        } else {
            "frequency"
        };
        let n_phase = if data == "phase" {
            values.len()
        } else {
            values.len() + 1
        };
        let path = tmp.path().join(format!("{name}.txt"));
        let mut text = String::new();
        for v in &values {
            writeln!(text, "{v:?}").unwrap();
        }
        std::fs::write(&path, text).unwrap();
        let rate = golden::float(&rec["sample_rate_hz"]);
        files.insert(name.clone(), (path, data, rate, n_phase));
    }
    let mut table = String::new();
    for res in g["results"].as_array().unwrap() {
        let record = res["record"].as_str().unwrap();
        let kind = res["estimator"].as_str().unwrap();
        let (path, data, rate, n_phase) = &files[record];
        let ms: Vec<usize> = res["m"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m.as_u64().unwrap() as usize)
            .collect();
        let switch = 0.2 * (*n_phase - 1) as f64;
        let taus: Vec<f64> = ms
            .iter()
            .map(|&m| {
                let theo =
                    matches!(kind, "theo1" | "theobr") || (kind == "theoh" && m as f64 >= switch);
                m as f64 * if theo { 0.75 } else { 1.0 } / rate
            })
            .collect();
        let (points, _) = run(path, *rate, data, kind, &taus);
        let want = golden::floats(&res["deviation"]);
        let mp = res.get("mp_deviation").map(golden::floats);
        let mut worst = 0f64;
        for (i, &m) in ms.iter().enumerate() {
            let p = points
                .iter()
                .find(|p| p["m"].as_u64() == Some(m as u64))
                .unwrap_or_else(|| panic!("{kind} {record}: no point at m = {m}"));
            let ours = p["deviation"].as_f64().unwrap();
            let (reference, tol) = match &mp {
                Some(mp) if mp[i].is_finite() => (mp[i], 1e-11),
                _ => (want[i], 1e-10),
            };
            let d = ((ours - reference) / reference).abs();
            assert!(
                d <= tol,
                "{kind} {record} m={m}: {ours} vs {reference} ({d:.1e})"
            );
            worst = worst.max(((ours - want[i]) / want[i]).abs());
            if !kind.starts_with("theo") {
                let n = res["n"][i].as_u64().unwrap();
                assert_eq!(p["n"].as_u64(), Some(n), "{kind} {record} m={m}");
            }
        }
        writeln!(
            table,
            "| {record} ({data}) | {kind} | allantools | {} | {worst:.1e} |",
            ms.len()
        )
        .unwrap();
    }
    eprintln!("{table}");
}
