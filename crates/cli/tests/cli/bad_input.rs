//! The bad-input corpus through the real binary: every input defect of issue 5 fed to
//! `gyroaid filter`, checking the exact message (file:line:column), the exit code, and that
//! no output file, temporary file or created folder is left behind. Also the usage errors and
//! output failures of `simulate`, `filter` and `tune`.
//!
//! The corpus is `tests/data/bad/` (100 Hz, columns `t[s],gyro_x[deg/s],acc_1[m/s^2]`, see its
//! README), read through the one-axis platform `tests/data/filter/one_axis.toml`; the
//! accelerometer cases that need both accelerometers of that platform are in
//! `tests/data/filter/`. The expected messages are written by hand from the files.

use std::path::{Path, PathBuf};

// The binary runs in the package folder, so that input paths (and messages) are relative.
use gyroaid_testkit::cmd::gyroaid;

const PLATFORM: &str = "tests/data/filter/one_axis.toml";

/// Names in a folder (hidden temporary files included).
pub(super) fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Runs `filter` on `log` with `extra` flags, writing into a fresh folder `out/new/` (which
/// does not exist before); expects failure with exit `code` and exactly `message`, and nothing
/// left behind.
fn refused(log: &str, extra: &[&str], code: i32, message: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let out: PathBuf = tmp.path().join("new/out.csv");
    let report: PathBuf = tmp.path().join("report.html");
    let output = gyroaid()
        .args(["filter", log, "--platform", PLATFORM, "--out"])
        .arg(&out)
        .arg("--report")
        .arg(&report)
        .args(extra)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(code), "{log}: {stderr}");
    assert_eq!(stderr, format!("gyroaid: error: {message}\n"), "{log}");
    assert!(output.stdout.is_empty(), "{log}: nothing on stdout");
    assert!(
        names(tmp.path()).is_empty(),
        "{log}: left behind {:?}",
        names(tmp.path())
    );
}

const B: &str = "tests/data/bad/";

fn bad(name: &str) -> String {
    format!("{B}{name}")
}

/// The gyro-only cases run the Butterworth filter (reads `t` and `gyro_x`).
fn refused_bw(name: &str, message: &str) {
    refused(&bad(name), &["--filter", "butterworth"], 2, message);
}

#[test]
fn missing_accelerometer_column_lists_the_columns() {
    // The Kalman filter needs acc_1 and acc_2; the file has acc_1 only.
    refused(
        &bad("missing_column.csv"),
        &[],
        2,
        &format!(
            "{B}missing_column.csv:1: no column named \"acc_2\"; the columns are \"t[s]\", \"gyro_x[deg/s]\", \"acc_1[m/s^2]\""
        ),
    );
}

#[test]
fn missing_gyro_column_of_the_default_platform() {
    // The built-in platform has two axes; the corpus only gyro_x.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.csv");
    let output = gyroaid()
        .args(["filter", &bad("missing_column.csv"), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&output.stderr),
        format!(
            "gyroaid: error: {B}missing_column.csv:1: no column named \"gyro_y\"; the columns are \"t[s]\", \"gyro_x[deg/s]\", \"acc_1[m/s^2]\"\n"
        )
    );
    assert!(names(tmp.path()).is_empty());
}

#[test]
fn non_numeric_cells() {
    refused_bw(
        "non_numeric.csv",
        &format!("{B}non_numeric.csv:4:2 (gyro_x[deg/s]): expected a number, found \"abc\""),
    );
    refused_bw(
        "comments_crlf_bad.csv",
        &format!("{B}comments_crlf_bad.csv:8:2 (gyro_x[deg/s]): expected a number, found \"x1\""),
    );
}

#[test]
fn nan_inf_and_empty_cells_where_not_allowed() {
    let tail = "(missing or non-finite values are not allowed in this column)";
    refused_bw(
        "nan_cell.csv",
        &format!(
            "{B}nan_cell.csv:3:2 (gyro_x[deg/s]): expected a finite number, found \"NaN\" {tail}"
        ),
    );
    refused_bw(
        "empty_cell.csv",
        &format!(
            "{B}empty_cell.csv:3:2 (gyro_x[deg/s]): expected a finite number, found \"\" {tail}"
        ),
    );
    refused(
        "tests/data/filter/inf_accel.csv",
        &[],
        2,
        &format!(
            "tests/data/filter/inf_accel.csv:5:4 (acc_2[m/s^2]): expected a finite number, found \"inf\" {tail}"
        ),
    );
}

#[test]
fn nan_cells_are_missing_samples_where_allowed() {
    // --allow-missing: the NaN gyro sample of nan_cell.csv is a missing sample, counted.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.csv");
    let output = gyroaid()
        .args([
            "--json",
            "filter",
            &bad("nan_cell.csv"),
            "--platform",
            PLATFORM,
            "--filter",
            "pt1",
            "--allow-missing",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(v["axes"][0]["missing_gyro"], 1);
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t[s],gyro_x[deg/s],rate_pt1_x[deg/s]");
    assert_eq!(lines[2], "0.01,NaN,NaN", "a missing sample stays missing");
    assert_eq!(lines.len(), 4);
}

#[test]
fn duplicated_and_decreasing_time_stamps() {
    refused_bw(
        "duplicate_time.csv",
        &format!(
            "{B}duplicate_time.csv:4:1 (t[s]): duplicated time stamp 0.01 s with values that differ from the previous row"
        ),
    );
    refused_bw(
        "decreasing_time.csv",
        &format!(
            "{B}decreasing_time.csv:5:1 (t[s]): time goes backwards: expected a time after 0.02 s, found 0.015 s"
        ),
    );
}

#[test]
fn gaps_are_refused_by_default() {
    refused_bw(
        "gap.csv",
        &format!(
            "{B}gap.csv:12:1 (t[s]): gap in the time stamps: expected a step of 0.01 s, found 0.04 s after 0.09 s (about 3 missing samples); 1 gaps in all; fill them with missing (NaN) samples or keep them (--gaps fill|keep)"
        ),
    );
}

#[test]
fn gaps_filled_are_predicted_through_by_the_kalman_filter() {
    // gap_accel.csv: 100 Hz, gyro 1 °/s, α = 0, samples 10–12 missing. The Kalman filter
    // predicts through the gap with α missing (x⁻ = x), so the output stays at 1 °/s; the
    // counts name the 3 filled samples.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.csv");
    let output = gyroaid()
        .args([
            "--json",
            "filter",
            "tests/data/filter/gap_accel.csv",
            "--platform",
            PLATFORM,
            "--gaps",
            "fill",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(v["time_report"]["gaps"], 1);
    assert_eq!(v["time_report"]["filled_samples"], 3);
    assert_eq!(v["time_report"]["first_gaps"][0]["line"], 12);
    assert_eq!(v["samples"], 20);
    assert_eq!(v["axes"][0]["missing_gyro"], 3);
    assert_eq!(v["axes"][0]["missing_accel"], 3);
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t[s],gyro_x[deg/s],acc_1[m/s^2],acc_2[m/s^2],alpha_array_x[deg/s^2],rate_kalman_x[deg/s]"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 20);
    for (k, r) in rows.iter().enumerate() {
        let filled = (10..13).contains(&k);
        assert_eq!(r[1].is_nan(), filled, "row {k}");
        assert!(
            (r[0] - k as f64 * 0.01).abs() < 1e-12,
            "evenly spaced stamps"
        );
        // Exact: constant input, α = 0, the filter starts at its steady state on 1 °/s.
        assert!((r[5] - 1.0).abs() < 1e-12, "row {k}: {}", r[5]);
    }
}

#[test]
fn irregular_rate() {
    refused_bw(
        "irregular.csv",
        &format!(
            "{B}irregular.csv:8:1 (t[s]): irregular sample rate: expected a step of 0.01 s ± 10%, found 0.007 s; 1 irregular steps in all; accept them or widen the tolerance (--irregular accept, --rate-tolerance PERCENT)"
        ),
    );
}

#[test]
fn truncated_last_line_and_wrong_field_counts() {
    refused_bw(
        "truncated_last_line.csv",
        &format!(
            "{B}truncated_last_line.csv:6: the last line is truncated: expected 3 fields, found 2 and no line end"
        ),
    );
    refused_bw(
        "extra_field.csv",
        &format!("{B}extra_field.csv:3: expected 3 fields as in the header, found 4"),
    );
    refused_bw(
        "missing_field.csv",
        &format!("{B}missing_field.csv:3: expected 3 fields as in the header, found 2"),
    );
}

#[test]
fn wrong_delimiter() {
    let m = "expected fields separated by ',', but the line is one field containing ';'; the file looks semicolon-separated (choose the delimiter ';')";
    refused_bw("semicolons.csv", &format!("{B}semicolons.csv:1: {m}"));
    refused_bw(
        "semicolon_rows.csv",
        &format!("{B}semicolon_rows.csv:3: {m}"),
    );
}

#[test]
fn non_utf8_bytes() {
    refused_bw(
        "not_utf8_cell.csv",
        &format!(
            "{B}not_utf8_cell.csv:3:2 (gyro_x[deg/s]): expected UTF-8 text, found the bytes 0.\\xE95"
        ),
    );
    refused_bw(
        "not_utf8_header.csv",
        &format!(
            "{B}not_utf8_header.csv:1:3 (acc_\\xFF[m/s^2]): expected UTF-8 text, found the bytes acc_\\xFF[m/s^2]"
        ),
    );
}

#[test]
fn empty_and_header_only_files() {
    refused_bw(
        "empty.csv",
        &format!("{B}empty.csv: the file is empty (expected a header row, then data rows)"),
    );
    refused_bw(
        "header_only.csv",
        &format!("{B}header_only.csv:1: the file has a header but no data rows"),
    );
}

#[test]
fn units_and_time_base() {
    refused_bw(
        "wrong_unit.csv",
        &format!(
            "{B}wrong_unit.csv:1:2 (gyro_x[g]): expected an angular rate (e.g. [rad/s]), found the unit [g]"
        ),
    );
    refused_bw(
        "no_time.csv",
        &format!(
            "{B}no_time.csv:1: no time column (looked for t, time) and no sample rate given; name the time column or give the rate (--time COLUMN or --rate HZ)"
        ),
    );
}

#[test]
fn a_missing_log_is_bad_input() {
    let output = gyroaid()
        .args(["filter", "tests/data/bad/no_such_file.csv", "--out", "-"])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let e = String::from_utf8_lossy(&output.stderr);
    assert!(
        e.starts_with("gyroaid: error: tests/data/bad/no_such_file.csv: cannot read: "),
        "{e}"
    );
}

#[test]
fn usage_errors_exit_2_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out.csv");
    let out_s = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "filter",
                "tests/data/good/basic.csv",
                "--r-deg2-s2",
                "0.01",
                "--out",
                out_s,
            ],
            "the following required arguments were not provided",
        ),
        (
            &[
                "filter",
                "tests/data/good/basic.csv",
                "--paper-literal",
                "--tune-from",
                "x.csv",
                "--out",
                out_s,
            ],
            "cannot be used with",
        ),
        (
            &[
                "filter",
                "tests/data/good/basic.csv",
                "--r-deg2-s2",
                "0",
                "--q-deg2-s4",
                "0.3",
                "--out",
                out_s,
            ],
            "gyroaid: error: --r-deg2-s2 must be a number > 0, got 0\n",
        ),
        (
            &[
                "filter",
                "tests/data/good/basic.csv",
                "--r-deg2-s2",
                "35",
                "--q-deg2-s4",
                "-1",
                "--out",
                out_s,
            ],
            "gyroaid: error: --q-deg2-s4 must be a number ≥ 0, got -1\n",
        ),
        (
            &["simulate", "--duration", "-1", "--out", out_s],
            "gyroaid: error: --duration must be a positive number of seconds, got -1\n",
        ),
        (
            &[
                "simulate",
                "--duration",
                "1",
                "--sine",
                "q:1:2",
                "--out",
                out_s,
            ],
            "gyroaid: error: --sine \"q:1:2\": the axis must be x, y or z; expected AXIS:AMPLITUDE_DEG_S:FREQUENCY_HZ, e.g. x:2:15\n",
        ),
        (
            &[
                "simulate",
                "--duration",
                "1",
                "--sine",
                "x:1:500",
                "--out",
                out_s,
            ],
            "gyroaid: error: simulating the platform: motion `rate.x` reaches 500 Hz, at or above the Nyquist frequency 400 Hz\n",
        ),
        (
            &[
                "simulate",
                "--duration",
                "1",
                "--static",
                "--sine",
                "x:1:2",
                "--out",
                out_s,
            ],
            "cannot be used with",
        ),
        (
            &[
                "simulate",
                "--duration",
                "1",
                "--platform",
                "tests/data/filter/no_such.toml",
                "--out",
                out_s,
            ],
            "gyroaid: error: cannot read the platform file tests/data/filter/no_such.toml: ",
        ),
        (
            &[
                "filter",
                "tests/data/bad/gap.csv",
                "--platform",
                PLATFORM,
                "--gaps",
                "keep",
                "--out",
                out_s,
            ],
            "gyroaid: error: --gaps keep leaves the samples unevenly spaced, and the filters and noise estimates need uniform samples; use --gaps refuse or --gaps fill\n",
        ),
        (
            &["--json", "simulate", "--duration", "1", "--out", "-"],
            "gyroaid: error: --json prints the summary on standard output, so --out - cannot write the log there too; name a file\n",
        ),
        (
            &[
                "filter",
                "tests/data/good/basic.csv",
                "--platform",
                PLATFORM,
                "--filter",
                "butterworth",
                "--alpha-column",
                "a",
                "--out",
                out_s,
            ],
            "gyroaid: error: --alpha-column is for the filters that fuse the angular acceleration (kalman, bias-aware, optimal, smoother); the filter is butterworth:2:20\n",
        ),
    ];
    for (args, expected) in cases {
        let output = gyroaid().args(*args).output().unwrap();
        let e = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {e}");
        if expected.ends_with('\n') {
            assert_eq!(e, *expected, "{args:?}");
        } else {
            assert!(e.contains(expected), "{args:?}: {e}");
        }
        assert!(names(tmp.path()).is_empty(), "{args:?}");
    }
}

#[test]
fn a_bad_platform_file_names_line_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let platform = tmp.path().join("p.toml");
    std::fs::write(
        &platform,
        "sample_rate_hz = 800.0\naxes = [\"x\"]\nbogus = 1\n",
    )
    .unwrap();
    let out = tmp.path().join("out.csv");
    let output = gyroaid()
        .args(["simulate", "--duration", "1", "--platform"])
        .arg(&platform)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let e = String::from_utf8_lossy(&output.stderr);
    assert!(
        e.starts_with(&format!(
            "gyroaid: error: {}: line 3, column 1: unknown field `bogus`",
            platform.display()
        )),
        "{e}"
    );
    assert_eq!(names(tmp.path()), vec!["p.toml"]);
}

#[test]
fn an_output_that_cannot_be_written_exits_3_and_leaves_nothing() {
    // The report's folder is a file: the CSV, staged first, must not appear either.
    let tmp = tempfile::tempdir().unwrap();
    let blocker = tmp.path().join("blocker");
    std::fs::write(&blocker, "not a folder").unwrap();
    let out = tmp.path().join("out.csv");
    let output = gyroaid()
        .args([
            "filter",
            "tests/data/good/basic.csv",
            "--platform",
            PLATFORM,
            "--filter",
            "pt1",
            "--out",
        ])
        .arg(&out)
        .arg("--report")
        .arg(blocker.join("report.html"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(3), "{e}");
    assert!(e.starts_with("gyroaid: error: "), "{e}");
    assert!(e.contains("blocker"), "{e}");
    assert_eq!(
        names(tmp.path()),
        vec!["blocker"],
        "no CSV, no temporary file"
    );

    // simulate into a folder under a file.
    let output = gyroaid()
        .args(["simulate", "--duration", "0.1", "--out"])
        .arg(blocker.join("log.csv"))
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(3));
    assert_eq!(names(tmp.path()), vec!["blocker"]);
}

#[test]
fn tune_refuses_the_same_defects() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("filter.toml");
    let output = gyroaid()
        .args(["tune", &bad("gap.csv"), "--platform", PLATFORM, "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let e = String::from_utf8_lossy(&output.stderr);
    assert!(
        e.starts_with(&format!(
            "gyroaid: error: {B}gap.csv:12:1 (t[s]): gap in the time stamps"
        )),
        "{e}"
    );
    assert!(names(tmp.path()).is_empty());
}

#[test]
fn tune_refuses_a_log_too_short_for_a_density() {
    // basic.csv: 4 rows at 100 Hz and no acc_2 column (Q then comes from the specs).
    let output = gyroaid()
        .args(["tune", "tests/data/good/basic.csv", "--platform", PLATFORM])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let e = String::from_utf8_lossy(&output.stderr);
    assert!(
        e.starts_with(
            "gyroaid: error: tests/data/good/basic.csv: too short for a noise density estimate at 100 Hz (4 samples): "
        ),
        "{e}"
    );
}
