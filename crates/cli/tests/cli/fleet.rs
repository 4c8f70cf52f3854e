//! Issue 18 item 4: many logs at once. Several logs, a folder and a quoted glob run the
//! single-log code on each log into `<out>/<stem>/`; the summary is checked against the
//! independent single runs of the same logs (separate processes, their `--json` and
//! `results.json`): every value must be equal to the last bit, since both are the same
//! numbers written in shortest round-trip form (the same decimal text). Failures: one broken log is a row and exit
//! code 4; a run that fails whole leaves nothing behind.

use std::path::Path;

use gyroaid_testkit::cmd::{gyroaid, json};
use serde_json::Value;

/// `gyroaid ARGS` in `dir`: (exit code, stdout, stderr).
fn run(dir: &Path, args: &[&str]) -> (i32, Vec<u8>, String) {
    let out = gyroaid().current_dir(dir).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        out.stdout,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn ok(dir: &Path, args: &[&str]) -> Vec<u8> {
    let (code, stdout, stderr) = run(dir, args);
    assert_eq!(code, 0, "{args:?}: {stderr}");
    stdout
}

/// Static logs made by `gyroaid simulate` (10 s at 800 Hz), one seed each.
fn simulate(dir: &Path, path: &str, seed: u64, extra: &[&str]) {
    let seed = seed.to_string();
    let mut args = vec![
        "-q",
        "simulate",
        "--duration",
        "10",
        "--seed",
        &seed,
        "--out",
        path,
    ];
    args.extend(extra);
    ok(dir, &args);
}

/// The summary CSV: header, then rows of cells.
fn read_summary(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn cell<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    &row[i]
}

/// A summary cell equals a JSON value: the same number (parsed, exact), text, or both absent.
fn assert_same(cell: &str, value: Option<&Value>, what: &str) {
    match value {
        None | Some(Value::Null) => assert_eq!(cell, "", "{what}"),
        Some(Value::Number(n)) => {
            // Through the JSON parser the other side came through: serde_json without its
            // `float_roundtrip` feature misreads some 17-digit decimals by an ulp, the same
            // way for the same text.
            let c: Value =
                serde_json::from_str(cell).unwrap_or_else(|_| panic!("{what}: {cell:?}"));
            assert_eq!(c.as_f64(), n.as_f64(), "{what}: {cell}");
        }
        Some(Value::Bool(b)) => assert_eq!(cell, b.to_string(), "{what}"),
        Some(Value::String(s)) => assert_eq!(cell, s, "{what}"),
        Some(v) => panic!("{what}: unexpected {v}"),
    }
}

/// Columns of the noise summary and where the single run's JSON has them (per column).
const NOISE: [(&str, &str); 10] = [
    ("mean[deg/s]", "/mean_deg_s"),
    ("paper_level[deg/s/rtHz]", "/paper_level_deg_s_rt_hz"),
    ("band_density[deg/s/rtHz]", "/band_density_deg_s_rt_hz"),
    (
        "arw_n_fit[deg/sqrt(h)]",
        "/fit/terms/angle_random_walk_deg_rt_h/value",
    ),
    (
        "arw_n_slope[deg/sqrt(h)]",
        "/slope_readings/angle_random_walk_deg_rt_h/value",
    ),
    (
        "bias_instability_b_fit[deg/h]",
        "/fit/terms/bias_instability_deg_h/value",
    ),
    (
        "rate_random_walk_k_fit[deg/h/sqrt(h)]",
        "/fit/terms/rate_random_walk_deg_h_rt_h/value",
    ),
    (
        "quantization_q_fit[urad]",
        "/fit/terms/quantization_urad/value",
    ),
    ("filter_r[deg^2/s^2]", "/filter_r/r_deg2_s2"),
    ("verdict", "/verdict"),
];

#[test]
fn noise_over_a_folder_and_a_file_equals_the_single_runs_and_a_broken_log_is_a_row() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::create_dir_all(d.join("logs")).unwrap();
    std::fs::create_dir_all(d.join("other")).unwrap();
    simulate(d, "logs/a.csv", 1, &[]);
    simulate(d, "logs/b.csv.gz", 2, &[]);
    // The same stem as logs/a.csv: its folder becomes a-2.
    simulate(d, "other/a.csv", 3, &[]);
    std::fs::write(
        d.join("logs/broken.csv"),
        "t[s],gyro_x[deg/s]\n0,1\n0.1,x\n",
    )
    .unwrap();
    std::fs::write(d.join("logs/README.md"), "not a log, skipped\n").unwrap();

    let (code, stdout, stderr) = run(
        d,
        &[
            "--json",
            "noise",
            "logs",
            "other/a.csv",
            "--columns",
            "gyro_x,gyro_y",
            "--out",
            "out",
            "--jobs",
            "2",
        ],
    );
    assert_eq!(code, 4, "one log of four fails: exit code 4\n{stderr}");
    assert!(
        stderr.contains("1 of 4 logs failed") && stderr.contains("logs/broken.csv"),
        "{stderr}"
    );
    let printed = json(&stdout);
    assert_eq!(printed["logs"], 4);
    assert_eq!(printed["failed"], 1);

    let mut entries: Vec<String> = std::fs::read_dir(d.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    entries.sort();
    let mut expected = vec![
        "a",
        "a-2",
        "b",
        "summary.csv",
        "summary.html",
        "summary.json",
    ];
    if cfg!(feature = "columnar") {
        expected.push("summary.parquet");
    }
    assert_eq!(
        entries, expected,
        "one folder per log that succeeded (none for the broken one), the summary beside"
    );

    let (header, rows) = read_summary(&d.join("out/summary.csv"));
    assert_eq!(
        rows.len(),
        3 * 2 + 1,
        "a row per log and column, one for the failure"
    );
    // The logs in order: the folder's sorted, then the file.
    let logs: Vec<&str> = rows.iter().map(|r| cell(&header, r, "log")).collect();
    assert_eq!(
        logs,
        [
            "logs/a.csv",
            "logs/a.csv",
            "logs/b.csv.gz",
            "logs/b.csv.gz",
            "logs/broken.csv",
            "other/a.csv",
            "other/a.csv"
        ]
    );
    let broken = &rows[4];
    assert_eq!(cell(&header, broken, "status"), "failed");
    assert!(
        cell(&header, broken, "error").contains("broken.csv"),
        "the error names the file: {}",
        cell(&header, broken, "error")
    );
    assert_eq!(cell(&header, &rows[2], "format"), "csv.gz");
    assert_eq!(cell(&header, &rows[0], "format"), "csv");

    for (log, folder, first_row) in [
        ("logs/a.csv", "a", 0),
        ("logs/b.csv.gz", "b", 2),
        ("other/a.csv", "a-2", 5),
    ] {
        let single = json(&ok(
            d,
            &[
                "--json",
                "noise",
                log,
                "--columns",
                "gyro_x,gyro_y",
                "--out",
                "single",
            ],
        ));
        // The log's folder holds what the single run writes, value for value.
        let in_folder: Value = serde_json::from_str(
            &std::fs::read_to_string(d.join("out").join(folder).join("results.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(
            in_folder, single,
            "{log}: results.json of the multi-log run"
        );
        assert_eq!(
            std::fs::read(d.join("out").join(folder).join("adev.csv")).unwrap(),
            std::fs::read(d.join("single/adev.csv")).unwrap(),
            "{log}: adev.csv"
        );
        for (k, column) in ["gyro_x", "gyro_y"].iter().enumerate() {
            let row = &rows[first_row + k];
            let c = &single["columns"][k];
            assert_eq!(cell(&header, row, "column"), *column);
            assert_eq!(cell(&header, row, "status"), "ok");
            assert_same(
                cell(&header, row, "samples"),
                single.get("samples"),
                "samples",
            );
            assert_same(
                cell(&header, row, "sample_rate[Hz]"),
                single.get("sample_rate_hz"),
                "rate",
            );
            assert_same(
                cell(&header, row, "duration[s]"),
                single.get("duration_s"),
                "duration",
            );
            for (name, pointer) in NOISE {
                assert_same(
                    cell(&header, row, name),
                    c.pointer(pointer),
                    &format!("{log} {column} {name}"),
                );
            }
        }
    }
    // summary.json holds the same rows as summary.csv.
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary, printed, "--json prints summary.json");
    for (row, json_row) in rows.iter().zip(summary["rows"].as_array().unwrap()) {
        for (h, c) in header.iter().zip(row) {
            assert_same(c, json_row.get(h), h);
        }
    }
    let html = std::fs::read_to_string(d.join("out/summary.html")).unwrap();
    assert!(
        html.contains("<svg") && html.contains("arw_n_fit"),
        "a figure of the ARW"
    );
}

#[test]
fn filter_over_a_quoted_glob_writes_one_folder_per_log_and_the_filter_metrics() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::create_dir_all(d.join("flights")).unwrap();
    simulate(d, "flights/f1.csv", 5, &[]);
    simulate(d, "flights/f2.csv", 6, &[]);
    simulate(d, "flights/skip.csv.gz", 7, &[]);
    // The pattern reaches gyroaid unexpanded (no shell here), as a quoted glob does.
    let stdout = ok(
        d,
        &[
            "--json",
            "filter",
            "flights/f*.csv",
            "--filter",
            "butterworth:2:50",
            "--out",
            "out",
        ],
    );
    let printed = json(&stdout);
    assert_eq!(printed["logs"], 2);
    assert!(
        !d.join("out/skip").exists(),
        "the glob picks f1 and f2 only"
    );
    let (header, rows) = read_summary(&d.join("out/summary.csv"));
    assert_eq!(rows.len(), 4, "two logs, two axes each");
    for (i, stem) in ["f1", "f2"].iter().enumerate() {
        let log = format!("flights/{stem}.csv");
        let single = json(&ok(
            d,
            &[
                "--json",
                "filter",
                &log,
                "--filter",
                "butterworth:2:50",
                "--out",
                "single.csv",
            ],
        ));
        assert_eq!(
            std::fs::read(d.join("out").join(stem).join("filtered.csv")).unwrap(),
            std::fs::read(d.join("single.csv")).unwrap(),
            "{log}: the filtered CSV of the multi-log run is the single run's"
        );
        let in_folder: Value = serde_json::from_str(
            &std::fs::read_to_string(d.join("out").join(stem).join("results.json")).unwrap(),
        )
        .unwrap();
        // The one difference: where the CSV went.
        let mut expected = single.clone();
        expected["out"] = Value::String(
            Path::new("out")
                .join(stem)
                .join("filtered.csv")
                .display()
                .to_string(),
        );
        assert_eq!(in_folder, expected, "{log}: results.json");
        for k in 0..2 {
            let row = &rows[2 * i + k];
            let axis = &single["axes"][k];
            assert_same(cell(&header, row, "axis"), axis.get("axis"), "axis");
            assert_same(cell(&header, row, "filter"), single.get("kind"), "filter");
            for (name, key) in [
                ("input_level[deg/s/rtHz]", "input_level_deg_s_rt_hz"),
                ("output_level[deg/s/rtHz]", "output_level_deg_s_rt_hz"),
                ("level_ratio", "level_ratio"),
                ("missing_gyro", "missing_gyro"),
                ("rejected", "rejected"),
                ("output_rms[deg/s]", "output_rms_deg_s"),
            ] {
                assert_same(cell(&header, row, name), axis.get(key), name);
            }
            assert_same(
                cell(&header, row, "cutoff[Hz]"),
                axis.pointer("/settings/cutoff_hz"),
                "cutoff",
            );
        }
    }
    // With several logs --out is a folder: a file name is refused, and nothing is made.
    let (code, _, stderr) = run(d, &["filter", "flights/f*.csv", "--out", "x.csv"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("names a folder"), "{stderr}");
    assert!(!d.join("x.csv").exists());
}

#[test]
fn delay_and_tune_summaries_equal_their_single_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    simulate(d, "s1.csv", 8, &["--sine", "x:2:15"]);
    simulate(d, "s2.csv", 9, &["--sine", "x:3:15"]);
    let delay = [
        "--reference",
        "rate_true_x",
        "--signal",
        "gyro_x",
        "--freqs",
        "15",
    ];
    let mut args = vec!["-q", "delay", "s1.csv", "s2.csv", "--out", "d"];
    args.extend(delay);
    ok(d, &args);
    let (header, rows) = read_summary(&d.join("d/summary.csv"));
    assert_eq!(rows.len(), 2);
    for (row, log) in rows.iter().zip(["s1.csv", "s2.csv"]) {
        let mut args = vec!["--json", "delay", log];
        args.extend(delay);
        let single = json(&ok(d, &args));
        let at = &single["signals"][0]["at"][0];
        assert_same(cell(&header, row, "delay[ms]"), at.get("delay_ms"), "delay");
        assert_same(cell(&header, row, "gain"), at.get("gain"), "gain");
        assert_same(cell(&header, row, "freq[Hz]"), at.get("freq_hz"), "freq");
        assert_same(
            cell(&header, row, "xcorr_delay[ms]"),
            single["signals"][0].get("cross_correlation_delay_ms"),
            "xcorr",
        );
    }
    // delay has no default --out: several logs need one.
    let (code, _, stderr) = run(
        d,
        &[
            "delay",
            "s1.csv",
            "s2.csv",
            "--reference",
            "rate_true_x",
            "--signal",
            "gyro_x",
        ],
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--out"), "{stderr}");

    simulate(d, "t1.csv", 10, &[]);
    simulate(d, "t2.csv", 11, &[]);
    ok(d, &["-q", "tune", "t1.csv", "t2.csv", "--out", "t"]);
    let (header, rows) = read_summary(&d.join("t/summary.csv"));
    assert_eq!(rows.len(), 4);
    for (i, log) in ["t1.csv", "t2.csv"].iter().enumerate() {
        let single = json(&ok(d, &["--json", "tune", log, "--out", "single.toml"]));
        assert_eq!(
            std::fs::read(d.join(format!("t/{}/filter.toml", &log[..2]))).unwrap(),
            std::fs::read(d.join("single.toml")).unwrap(),
            "{log}: the [filter] table"
        );
        for k in 0..2 {
            let axis = &single["axes"][k];
            for (name, key) in [
                ("r[deg^2/s^2]", "r_deg2_s2"),
                ("q[deg^2/s^4]", "q_deg2_s4"),
                ("steady_gain", "steady_gain"),
                ("crossover[Hz]", "crossover_hz"),
            ] {
                assert_same(cell(&header, &rows[2 * i + k], name), axis.get(key), name);
            }
        }
    }
}

#[test]
fn a_run_that_fails_whole_leaves_nothing_behind() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("bad1.csv"), "t[s],gyro_x[deg/s]\n0,1\n").unwrap();
    std::fs::write(d.join("bad2.csv"), "").unwrap();
    // Every log fails: nothing is written, the code is the failures' (bad input).
    let (code, _, stderr) = run(
        d,
        &[
            "noise",
            "bad1.csv",
            "bad2.csv",
            "--columns",
            "gyro_x",
            "--out",
            "out/deep",
        ],
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("all 2 logs failed"), "{stderr}");
    assert!(!d.join("out").exists(), "no folder left behind");
    // Bad flags and empty expansions are refused before anything is made.
    for args in [
        &[
            "noise",
            "bad1.csv",
            "bad2.csv",
            "--columns",
            "gyro_x",
            "--out",
            "out",
            "--jobs",
            "0",
        ][..],
        &[
            "noise",
            "nothing/*.csv",
            "--columns",
            "gyro_x",
            "--out",
            "out",
        ][..],
        &[
            "noise",
            "bad1.csv",
            "-",
            "--columns",
            "gyro_x",
            "--out",
            "out",
        ][..],
        &["tune", "bad1.csv", "bad2.csv", "--out", "t.toml"][..],
    ] {
        let (code, _, stderr) = run(d, args);
        assert_eq!(code, 2, "{args:?}: {stderr}");
        assert!(
            !d.join("out").exists() && !d.join("t.toml").exists(),
            "{args:?}"
        );
    }
    let mut left: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["bad1.csv", "bad2.csv"]);
}
