//! Issue 15 items 4–5 through the binary: `filter --filter rpm…` with `--motor-column`, the
//! dynamic notch, the errors that name the flag to add, `response` refusing the tracking
//! notches; and item 1's skip counts in the terminal summaries of `noise`, `delay` and `tune`
//! on damaged copies of the shared flight logs (made in temporary folders).

use std::path::{Path, PathBuf};

use gyroaid_testkit::cmd::{gyroaid, json};
use gyroaid_testkit::data::{data, skip};

const FS: f64 = 2000.0;
const MOTOR_A_HZ: f64 = 150.0;
const MOTOR_B_RPM: f64 = 11_400.0; // 190 Hz

/// The amplitude of the `freq_hz` sine in `y`, sample `k` at `(t0 + k)/FS`.
fn amplitude(y: &[f64], freq_hz: f64, t0: usize) -> f64 {
    gyroaid_testkit::close::sine_amplitude(y, freq_hz, FS, t0)
}

/// A two-gyro log at 2 kHz whose gyros carry the first three harmonics of two motors (one
/// logged in Hz, one in rpm without a unit) and a slow motion; the platform file beside it.
fn write_log(dir: &Path) -> (PathBuf, PathBuf) {
    let f_b = MOTOR_B_RPM / 60.0;
    let mut text = String::from("t[s],gyro_x[deg/s],gyro_y[deg/s],m_a[Hz],m_b\n");
    for i in 0..8000 {
        let t = i as f64 / FS;
        let tone = |f: f64| {
            (1..=3)
                .map(|h| (std::f64::consts::TAU * h as f64 * f * t).sin() / h as f64)
                .sum::<f64>()
        };
        let slow = 20.0 * (std::f64::consts::TAU * 2.0 * t).sin();
        let g = slow + 3.0 * tone(MOTOR_A_HZ) + 2.0 * tone(f_b);
        text.push_str(&format!(
            "{t},{g},{},{MOTOR_A_HZ},{MOTOR_B_RPM}\n",
            -0.5 * g
        ));
    }
    let log = dir.join("motors.csv");
    std::fs::write(&log, text).unwrap();
    let platform = dir.join("quad.toml");
    std::fs::write(
        &platform,
        "name = \"quad\"\nsample_rate_hz = 2000.0\naxes = [\"x\", \"y\"]\n\n[[gyro]]\naxis = \"x\"\ncolumn = \"gyro_x\"\n\n[[gyro]]\naxis = \"y\"\ncolumn = \"gyro_y\"\n\n[filter]\nkind = \"pt1\"\n",
    )
    .unwrap();
    (log, platform)
}

/// A column of a CSV the binary wrote.
fn column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no {name} in {header:?}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

/// `gyroaid --json filter LOG --platform P --out OUT ARGS…` in `dir`, which must succeed; its
/// JSON. `files` is `[log, platform, out]`.
fn filter_json(dir: &Path, files: &[&PathBuf; 3], args: &[&str]) -> serde_json::Value {
    let [log, platform, out] = files;
    let run = gyroaid()
        .current_dir(dir)
        .arg("--json")
        .arg("filter")
        .arg(log)
        .arg("--platform")
        .arg(platform)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    json(&run.stdout)
}

#[test]
fn rpm_notches_follow_the_motor_columns_and_remove_their_harmonics() {
    let dir = tempfile::tempdir().unwrap();
    let (log, platform) = write_log(dir.path());
    let out = dir.path().join("f.csv");
    let v = filter_json(
        dir.path(),
        &[&log, &platform, &out],
        &[
            "--filter",
            "rpm:3+dyn-notch:1:100:600+pt1:300",
            "--motor-column",
            "m_a,m_b[rpm]",
        ],
    );
    let settings = &v["axes"][0]["settings"];
    assert_eq!(
        settings["spec"], "rpm:3:100:5+dyn-notch:1:100:600:3+pt1:300",
        "{v}"
    );
    assert_eq!(settings["motor_columns"][0], "m_a (Hz)");
    assert_eq!(settings["motor_columns"][1], "m_b (rpm)");
    assert!(v["axes"][0]["dyn_notch_end_hz"].is_array(), "{v}");
    let name = v["axes"][0]["output_column"].as_str().unwrap().to_string();
    assert_eq!(name, "rate_rpm_dyn_notch_pt1_x[deg/s]");
    let y = column(&out, &name);
    let x = column(&out, "gyro_x[deg/s]");
    let from = 4000;
    for (f, amp) in [(MOTOR_A_HZ, 3.0), (MOTOR_B_RPM / 60.0, 2.0)] {
        for h in 1..=3 {
            let fh = f * h as f64;
            let before = amplitude(&x[from..], fh, from);
            let after = amplitude(&y[from..], fh, from);
            assert!((before - amp / h as f64).abs() < 1e-3 * amp, "{fh} Hz in");
            // Q 5 notches exactly on the harmonics: nothing left but rounding.
            assert!(after < 1e-4 * before, "{fh} Hz: {after} of {before} left");
        }
    }
    // The slow motion passes (PT1 at 300 Hz: 2 Hz untouched to 2e-5).
    let slow = amplitude(&y[from..], 2.0, from);
    assert!((slow - 20.0).abs() < 0.01, "{slow}");
}

#[test]
fn rpm_without_motor_columns_and_motor_flags_without_rpm_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (log, platform) = write_log(dir.path());
    let out = dir.path().join("f.csv");
    let fail = |extra: &[&str]| {
        let r = gyroaid()
            .current_dir(dir.path())
            .arg("filter")
            .arg(&log)
            .arg("--platform")
            .arg(&platform)
            .arg("--out")
            .arg(&out)
            .args(extra)
            .output()
            .unwrap();
        assert_eq!(r.status.code(), Some(2), "{extra:?}");
        assert!(!out.exists(), "{extra:?} left its output");
        String::from_utf8_lossy(&r.stderr).into_owned()
    };
    let e = fail(&["--filter", "pt1:100+rpm"]);
    assert!(e.contains("--motor-column") && e.contains("eRPM[0]"), "{e}");
    let e = fail(&["--filter", "pt1:100", "--motor-column", "m_a"]);
    assert!(e.contains("--motor-column is for the rpm notches"), "{e}");
    let e = fail(&["--filter", "rpm", "--motor-column", "m_b"]);
    assert!(e.contains("no unit") && e.contains("--motor-unit"), "{e}");
    let e = fail(&[
        "--filter",
        "rpm",
        "--motor-column",
        "m_b",
        "--motor-unit",
        "erpm",
    ]);
    assert!(e.contains("--motor-poles"), "{e}");
    let e = fail(&[
        "--filter",
        "rpm",
        "--motor-column",
        "m_a",
        "--motor-poles",
        "7",
    ]);
    assert!(e.contains("even"), "{e}");
    let e = fail(&["--filter", "rpm", "--motor-column", "gyro_x"]);
    assert!(e.contains("not a rotation frequency"), "{e}");
    let e = fail(&["--filter", "dyn-notch:3:100:600:300"]);
    assert!(e.contains("q \"300\""), "{e}");
    // 2 kHz: the dynamic notch's default 600 Hz ceiling is fine, 1000 Hz is Nyquist.
    let e = fail(&["--filter", "dyn-notch:3:100:1000"]);
    assert!(e.contains("max_hz"), "{e}");
}

#[test]
fn motor_units_convert_erpm_with_the_pole_count() {
    // eRPM/100 of a 14-pole motor at 150 Hz: 150 · 60 · 7 / 100 = 630.
    let dir = tempfile::tempdir().unwrap();
    let (log, platform) = write_log(dir.path());
    let text = std::fs::read_to_string(&log)
        .unwrap()
        .replace("m_a[Hz],m_b", "eRPM[0],m_b")
        .replace(&format!(",{MOTOR_A_HZ},"), ",630,");
    std::fs::write(&log, text).unwrap();
    let out = dir.path().join("f.csv");
    let v = filter_json(
        dir.path(),
        &[&log, &platform, &out],
        &[
            "--filter",
            "rpm:3",
            "--motor-column",
            "eRPM[0]",
            "--motor-poles",
            "14",
        ],
    );
    assert_eq!(
        v["axes"][0]["settings"]["motor_columns"][0],
        "eRPM[0] (eRPM/100, 14 poles)"
    );
    let y = column(&out, "rate_rpm_x[deg/s]");
    for h in 1..=3 {
        let a = amplitude(&y[4000..], MOTOR_A_HZ * h as f64, 4000);
        assert!(a < 1e-3, "harmonic {h}: {a}");
    }
}

#[test]
fn response_refuses_the_tracking_notches_and_says_why() {
    for spec in ["rpm", "dyn-notch:2"] {
        let r = gyroaid()
            .args([
                "response", "--filter", spec, "--rate", "2000", "--freqs", "100",
            ])
            .output()
            .unwrap();
        assert_eq!(r.status.code(), Some(2), "{spec}");
        let e = String::from_utf8_lossy(&r.stderr);
        assert!(
            e.contains("no frequency response of their own") && e.contains("notch:CENTRE_HZ"),
            "{e}"
        );
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `bytes` with spans of junk written over the middle of the file.
fn scribble(bytes: &[u8], spans: usize, step: usize) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for k in 0..spans {
        let at = b.len() / 2 + k * step;
        for x in &mut b[at..at + 64] {
            *x = 0xA5;
        }
    }
    b
}

/// Runs `args` twice in `dir`, as text and as `--json`: (stdout text, JSON time report).
fn text_and_report(dir: &Path, args: &[&str]) -> (String, serde_json::Value) {
    let text = gyroaid().current_dir(dir).args(args).output().unwrap();
    assert!(
        text.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&text.stderr)
    );
    let j = gyroaid()
        .current_dir(dir)
        .arg("--json")
        .args(args)
        .output()
        .unwrap();
    assert!(j.status.success());
    (
        String::from_utf8_lossy(&text.stdout).into_owned(),
        json(&j.stdout)["time_report"].clone(),
    )
}

#[test]
fn summaries_print_the_frames_a_damaged_blackbox_log_lost() {
    let Some(log) = data("betaflight-cs110/example_smooth_tune.BBL") else {
        return skip("betaflight-cs110");
    };
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.bbl");
    std::fs::write(&bad, scribble(&std::fs::read(&log).unwrap(), 5, 40_000)).unwrap();
    let lenient = ["--gaps", "keep", "--irregular", "accept"];
    let runs: [Vec<&str>; 2] = [
        [&["noise", s(&bad), "--columns", "gyroADC[1]"][..], &lenient].concat(),
        [
            &["delay", s(&bad), "--reference", "gyroADC[0]", "--signal"][..],
            &["gyroADC[1]", "--freqs", "20"],
            &lenient,
        ]
        .concat(),
    ];
    for args in runs {
        let (text, t) = text_and_report(dir.path(), &args);
        let n = t["corrupt_records"].as_u64().unwrap();
        assert!(n > 0, "{t}");
        let line = format!("log: skipped {n} corrupt frames");
        assert!(text.contains(&line), "{}: no {line:?} in\n{text}", args[0]);
        let dropped = t["rejected_frames"].as_u64().unwrap();
        if dropped > 0 {
            assert!(
                text.contains(&format!("dropped {dropped} unusable frame")),
                "{text}"
            );
        }
    }
}

#[test]
fn summaries_print_the_messages_a_damaged_ulog_lost() {
    let Some(log) = data("px4-ulog-sample/sample.ulg") else {
        return skip("px4-ulog-sample");
    };
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.ulg");
    std::fs::write(&bad, scribble(&std::fs::read(&log).unwrap(), 3, 9_000)).unwrap();
    let platform = dir.path().join("px4.toml");
    std::fs::write(
        &platform,
        "name = \"px4\"\nsample_rate_hz = 250.0\naxes = [\"x\", \"y\", \"z\"]\n\n[[gyro]]\naxis = \"x\"\ncolumn = \"gyro_rad[0][rad/s]\"\n\n[[gyro]]\naxis = \"y\"\ncolumn = \"gyro_rad[1][rad/s]\"\n\n[[gyro]]\naxis = \"z\"\ncolumn = \"gyro_rad[2][rad/s]\"\n\n[filter]\nkind = \"pt1\"\n",
    )
    .unwrap();
    let lenient = ["--gaps", "fill", "--irregular", "accept"];
    let runs: [Vec<&str>; 2] = [
        [
            &["noise", s(&bad), "--columns", "gyro_rad[0]"][..],
            &lenient,
        ]
        .concat(),
        // `tune` takes no gaps: a window before the damage (the counts are the file's).
        [
            &["tune", s(&bad), "--platform", s(&platform)][..],
            &["--from", "2", "--to", "20"],
            &lenient,
        ]
        .concat(),
    ];
    for args in runs {
        let (text, t) = text_and_report(dir.path(), &args);
        let n = t["corrupt_records"].as_u64().unwrap();
        assert!(n > 0, "{t}");
        let noun = if n == 1 { "message" } else { "messages" };
        let line = format!("log: skipped {n} corrupt {noun}");
        assert!(text.contains(&line), "{}: no {line:?} in\n{text}", args[0]);
    }
}
