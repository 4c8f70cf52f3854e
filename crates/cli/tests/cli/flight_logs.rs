//! Issue 15: PX4 ULog and blackbox logs as inputs of the commands, checked against the CSV
//! exports shipped beside them (pyulog's `ulog2csv`, orangebox): the same samples give the
//! same printed digits. Damaged copies are made in temporary folders. Each test that needs
//! the datasets prints a notice and passes when they are absent.

use std::path::{Path, PathBuf};

use gyroaid_testkit::cmd::{gyroaid, json};
use gyroaid_testkit::data::{data, skip};

fn ulog() -> Option<(PathBuf, PathBuf)> {
    Some((
        data("px4-ulog-sample/sample.ulg")?,
        data("px4-ulog-sample/sample_sensor_combined_0.csv")?,
    ))
}

fn bbl() -> Option<(PathBuf, PathBuf)> {
    Some((
        data("betaflight-cs110/example_smooth_tune.BBL")?,
        data("betaflight-cs110/example_smooth_tune_main.csv")?,
    ))
}

/// The command's terminal output without its first line (which names the input).
/// Runs in a temporary folder: `noise` without `--out` writes its default
/// `gyroaid-out/` into the working folder, which must not be the source tree.
fn run_text(args: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let out = gyroaid()
        .current_dir(dir.path())
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout.lines().skip(1).collect::<Vec<_>>().join("\n")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn noise_of_a_ulog_equals_noise_of_its_csv_export() {
    let Some((ulg, csv)) = ulog() else {
        return skip("px4-ulog-sample");
    };
    let lenient = ["--gaps", "keep", "--irregular", "accept"];
    let mut a = vec!["noise", s(&ulg), "--topic", "sensor_combined"];
    a.extend(["--columns", "gyro_rad[0..2]"]);
    a.extend(lenient);
    let mut b = vec!["noise", s(&csv), "--time", "timestamp[us]"];
    b.extend([
        "--columns",
        "gyro_rad[0][rad/s],gyro_rad[1][rad/s],gyro_rad[2][rad/s]",
    ]);
    b.extend(lenient);
    let from_ulog = run_text(&a);
    assert!(from_ulog.contains("gyro_rad[2]"), "{from_ulog}");
    // The ULog's summary says what its logger reported lost; the CSV export cannot.
    let (damage, rest) = from_ulog.split_once('\n').unwrap();
    assert_eq!(damage, "log: 4 logger dropout(s), 119 ms in all");
    assert_eq!(rest, run_text(&b));
    // The JSON says where the time came from and that nothing was skipped.
    let dir = tempfile::tempdir().unwrap();
    let out = gyroaid()
        .current_dir(dir.path())
        .arg("--json")
        .args(&a)
        .output()
        .unwrap();
    let v = json(&out.stdout);
    let t = &v["time_report"];
    assert_eq!(t["rows_read"], 17070, "{t}");
    assert_eq!(t["corrupt_records"], 0);
    assert!(t["source"].as_str().unwrap().contains("PX4 ULog"), "{t}");
}

#[test]
fn noise_of_a_blackbox_log_equals_noise_of_its_csv_export() {
    let Some((log, csv)) = bbl() else {
        return skip("betaflight-cs110");
    };
    // The export lost the first frames (README: orangebox drops iterations 80608–80636), so
    // both runs start at the export's first time stamp.
    let opened = gyroaid_logs::open(&log).unwrap();
    let t = opened
        .read(&gyroaid_logs::Request::fields(["gyroADC[0]"]))
        .unwrap()
        .time_s;
    let first_csv_s = 33_911_193e-6; // the export's first `time`, µs
    let offset_s = first_csv_s - t[0] - 1e-5;
    assert!(offset_s > 0.0 && offset_s < 0.01, "{offset_s}");
    let from = format!("{offset_s}");
    let lenient = ["--gaps", "keep", "--irregular", "accept"];
    let mut a = vec![
        "noise",
        s(&log),
        "--columns",
        "gyroADC[0..2]",
        "--from",
        &from,
    ];
    a.extend(lenient);
    let mut b = vec![
        "noise",
        s(&csv),
        "--time",
        "time[us]",
        "--columns",
        "gyroADC[0..2]",
    ];
    b.extend(lenient);
    assert_eq!(run_text(&a), run_text(&b));
}

#[test]
fn a_unitless_microsecond_clock_is_an_error_naming_the_unit() {
    let Some((_, csv)) = ulog() else {
        return skip("px4-ulog-sample");
    };
    gyroaid()
        .args([
            "noise",
            s(&csv),
            "--time",
            "timestamp",
            "--columns",
            "gyro_rad[0]",
        ])
        .assert()
        .code(2)
        .stderr(predicates::str::contains(
            "it looks like a clock in us: state the unit (--time 'timestamp[us]')",
        ));
}

#[test]
fn a_cut_ulog_is_read_to_the_cut_and_says_so() {
    let Some((ulg, _)) = ulog() else {
        return skip("px4-ulog-sample");
    };
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(&ulg).unwrap();
    let cut = dir.path().join("cut.ulg");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3 + 7]).unwrap();
    let out = gyroaid()
        .current_dir(dir.path())
        .args(["--json", "noise", s(&cut), "--columns", "gyro_rad[0]"])
        .args(["--gaps", "keep", "--irregular", "accept"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out.stdout);
    let damage = v["time_report"]["damage"].as_str().unwrap_or_default();
    assert!(damage.contains("cut inside a record"), "{v}");
    let rows = v["time_report"]["rows_read"].as_u64().unwrap();
    assert!(rows > 5_000 && rows < 17_070, "{rows}");
}

#[test]
fn a_damaged_blackbox_log_counts_its_skipped_frames() {
    let Some((log, _)) = bbl() else {
        return skip("betaflight-cs110");
    };
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = std::fs::read(&log).unwrap();
    // Scribble over a few spans of frames in the middle.
    for k in 0..5 {
        let at = bytes.len() / 2 + k * 40_000;
        for b in &mut bytes[at..at + 64] {
            *b = 0xA5;
        }
    }
    let bad = dir.path().join("bad.bbl");
    std::fs::write(&bad, &bytes).unwrap();
    let out_dir = dir.path().join("out");
    let out = gyroaid()
        .args(["--json", "noise", s(&bad), "--columns", "gyroADC[1]"])
        .args([
            "--gaps",
            "keep",
            "--irregular",
            "accept",
            "--out",
            s(&out_dir),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out.stdout);
    let t = &v["time_report"];
    assert!(t["corrupt_records"].as_u64().unwrap() > 0, "{t}");
    assert!(
        t["damage"].as_str().unwrap().contains("corrupt record"),
        "{t}"
    );
    assert!(out_dir.join("results.json").exists());
}

#[test]
fn a_ulog_cut_in_its_definitions_is_an_error_naming_the_offset_and_leaves_nothing() {
    let Some((ulg, _)) = ulog() else {
        return skip("px4-ulog-sample");
    };
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(&ulg).unwrap();
    let cut = dir.path().join("head.ulg");
    std::fs::write(&cut, &bytes[..200]).unwrap();
    let out_dir = dir.path().join("out");
    let out = gyroaid()
        .args([
            "noise",
            s(&cut),
            "--columns",
            "gyro_rad[0]",
            "--out",
            s(&out_dir),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("head.ulg") && err.contains("byte"), "{err}");
    assert!(!err.contains("ULog\u{1}"), "binary echoed: {err}");
    assert!(!out_dir.exists());
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(left.len(), 1, "only the input remains");
}

#[test]
fn flight_log_flags_on_a_csv_and_missing_units_are_usage_errors() {
    let Some((ulg, csv)) = ulog() else {
        return skip("px4-ulog-sample");
    };
    gyroaid()
        .args(["noise", s(&csv), "--time", "timestamp[us]", "--topic", "x"])
        .args(["--columns", "gyro_rad[0]"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("this input is CSV"));
    // A field the reader has no unit for must have its unit stated.
    gyroaid()
        .args(["noise", s(&ulg), "--topic", "sensor_combined"])
        .args(["--columns", "accelerometer_m_s2[0]"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("expected an angular rate"));
}

#[test]
fn tune_and_filter_take_a_time_window() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("s.csv");
    gyroaid()
        .args(["-q", "simulate", "--duration", "4", "--out", s(&log)])
        .assert()
        .success();
    let samples = |args: &[&str]| {
        let out = gyroaid().arg("--json").args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        json(&out.stdout)["samples"].as_u64().unwrap()
    };
    let whole = samples(&["tune", s(&log)]);
    let part = samples(&["tune", s(&log), "--from", "1", "--to", "3"]);
    assert!(
        part * 2 <= whole + 2 && part * 2 + 4 >= whole,
        "{part} of {whole}"
    );
    let f = dir.path().join("f.csv");
    gyroaid()
        .args([
            "-q",
            "filter",
            s(&log),
            "--out",
            s(&f),
            "--from",
            "1",
            "--to",
            "2",
        ])
        .assert()
        .success();
    let rows = std::fs::read_to_string(&f).unwrap().lines().count() - 1;
    assert!(
        rows as u64 * 4 <= whole + 4 && rows as u64 * 4 + 8 >= whole,
        "{rows}"
    );
}

#[test]
fn delay_reads_nan_gaps_and_measures_the_longest_stretch() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("gap.csv");
    let fs = 1000.0;
    let mut text = String::from("t[s],x[deg/s],y[deg/s]\n");
    for i in 0..8000 {
        let t = i as f64 / fs;
        let x = (2.0 * std::f64::consts::PI * 10.0 * t).sin();
        let y = (2.0 * std::f64::consts::PI * 10.0 * (t - 0.005)).sin();
        if (3000..3100).contains(&i) {
            text.push_str(&format!("{t},NaN,NaN\n"));
        } else {
            text.push_str(&format!("{t},{x},{y}\n"));
        }
    }
    std::fs::write(&log, text).unwrap();
    let out = gyroaid()
        .args([
            "--json",
            "delay",
            s(&log),
            "--reference",
            "x",
            "--signal",
            "y",
        ])
        .args(["--freqs", "10"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("longest stretch"), "{err}");
    let v = json(&out.stdout);
    assert_eq!(v["samples"], 4900, "{v}");
    // The sine fit's delay: 5 ms for noise-free sines, to rounding.
    let delay_ms = v["signals"][0]["at"][0]["delay_ms"].as_f64().unwrap();
    assert!((delay_ms - 5.0).abs() < 1e-9, "{delay_ms}");
}
