//! End-to-end: `gyroaid calibrate` and `gyroaid array-eval` on the MIMU4444 recording, and the
//! example platform files reading their datasets through the normal input path. Tests print a
//! skip notice when the datasets are absent.

use std::path::{Path, PathBuf};

use gyroaid::io::log::read_array_log;
use gyroaid::io::platform::load_platform_file as load_platform;
use gyroaid_testkit::cmd::gyroaid;
use gyroaid_testkit::data::data;

fn platform_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/platforms")
        .join(name)
}

#[test]
fn calibrate_then_array_eval_on_mimu4444_exp1() {
    let Some(log) = data("mimu4444-array/exp1_full.csv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let cal = dir.path().join("mimu4444-calibrated.toml");
    let out = gyroaid()
        .args(["--json", "calibrate"])
        .arg(&log)
        .arg("--platform")
        .arg(platform_file("mimu4444.toml"))
        .arg("--out")
        .arg(&cal)
        .arg("--report")
        .arg(dir.path().join("calibration.html"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["calibration"]["segments"].as_array().unwrap().len(), 20);
    // The calibrated file is a valid platform with the biases in it.
    let p = load_platform(&cal).unwrap().platform;
    assert!(p.accelerometers.iter().all(|a| a.bias_m_s2 != 0.0));
    assert!(p.gyros.iter().all(|g| g.bias_rad_s != 0.0));
    assert!(dir.path().join("calibration.html").exists());

    let eval_dir = dir.path().join("eval");
    let out = gyroaid()
        .args(["--json", "array-eval"])
        .arg(&log)
        .arg("--platform")
        .arg(&cal)
        .args(["--imu", "1", "--out"])
        .arg(&eval_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let units = j["evaluation"]["units"].as_array().unwrap();
    assert_eq!(units.len(), 1);
    for axis in units[0]["axes"].as_array().unwrap() {
        let filters = axis["filters"].as_array().unwrap();
        let raw = &filters[0];
        let auto = filters.iter().find(|f| f["filter"] == "automatic").unwrap();
        let e = |f: &serde_json::Value, k: &str| f[k]["error_rms_rad_s"].as_f64().unwrap();
        // Never worse than raw on data the tuning did not see.
        assert!(e(auto, "still_held_out") <= e(raw, "still_held_out"));
        assert!(e(auto, "moving") <= e(raw, "moving"));
        // 19 mm baseline at 62.5 Hz: K near 1.
        assert!(axis["tuning"]["steady_gain"].as_f64().unwrap() > 0.85);
    }
    for f in [
        "results.json",
        "metrics.csv",
        "timeseries.csv",
        "report.html",
    ] {
        assert!(eval_dir.join(f).exists(), "{f}");
    }
    let html = std::fs::read_to_string(eval_dir.join("report.html")).unwrap();
    assert!(html.contains("Nyquist"));
}

#[test]
fn calibrate_refuses_a_single_orientation_with_exit_code_2() {
    let Some(log) = data("px4-ulog-sample/sample_sensor_combined_0.csv") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("px4-cal.toml");
    gyroaid()
        .arg("calibrate")
        .arg(&log)
        .arg("--platform")
        .arg(platform_file("px4-ulog-sample.toml"))
        .arg("--out")
        .arg(&target)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("orientations"));
    // No half-written output.
    assert!(!target.exists());
}

#[test]
fn example_platform_files_read_their_datasets() {
    // (platform file, dataset, rows expected after the time repair: at least)
    let cases = [
        ("mimu4444.toml", "mimu4444-array/exp2_dynamic.csv", 7_346),
        (
            "px4-ulog-sample.toml",
            "px4-ulog-sample/sample_sensor_combined_0.csv",
            17_070,
        ),
        (
            "xio-ngimu-gait.toml",
            "xio-ngimu-gait/short_walk.csv",
            16_539 - 205,
        ),
        (
            "xio-fusion-example.toml",
            "xio-fusion-example/sensor_data.csv",
            13_514,
        ),
    ];
    for (pf, rel, rows) in cases {
        let p = load_platform(&platform_file(pf)).unwrap().platform;
        let Some(log) = data(rel) else {
            continue;
        };
        let (rec, time) = read_array_log(log.to_str().unwrap(), &p).unwrap();
        assert!(rec.len() >= rows, "{pf}: {} rows", rec.len());
        assert_eq!(rec.gyro_rad_s.len(), p.gyros.len());
        if pf.starts_with("xio-ngimu") {
            // README: 205 duplicated rows in short_walk.csv, dropped.
            assert_eq!(time.duplicates, 205, "{pf}");
        }
        if pf.starts_with("px4") {
            // README: 8 gaps longer than 6 ms (1.5 × 4 ms).
            assert_eq!(time.gaps, 8, "{pf}");
        }
    }
    // The ADIS file parses and validates (its data are read by the noise command).
    load_platform(&platform_file("adis16405-static.toml")).unwrap();
}
