//! Issue 13's command-line tools around the model filter: `identify` (the sensors' bandwidths
//! from a log with a known excitation) on `gyroaid simulate` logs whose platform states the
//! bandwidths, so the reference is the platform file the log was simulated from.

use std::path::Path;

use gyroaid_testkit::cmd::{gyroaid, json};
use serde_json::Value;

fn run_in(dir: &Path, args: &[&str]) -> Value {
    let mut with_json = vec!["--json"];
    with_json.extend_from_slice(args);
    let out = gyroaid()
        .current_dir(dir)
        .args(&with_json)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    json(&out.stdout)
}

/// The default platform with the gyros second order, 80 Hz, ζ = 0.5 (the accelerometers stay
/// first order, 100 Hz), written to `dir/platform.toml`.
fn second_order_platform(dir: &Path) {
    let out = gyroaid().current_dir(dir).arg("platform").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let old = "bandwidth_hz = 50.0                          # Hz, −3 dB point; absent = ideal sampler\nresponse = \"first-order\"";
    assert_eq!(
        text.matches(old).count(),
        2,
        "the gyro tables of `gyroaid platform`"
    );
    let text = text.replace(
        old,
        "bandwidth_hz = 80.0\nresponse = \"second-order\"\ndamping = 0.5",
    );
    std::fs::write(dir.join("platform.toml"), text).unwrap();
}

/// Broadband motion about x (flat 1 (°/s)²/Hz from 1 to 300 Hz), 60 s: the rate-table test.
fn broadband_log(dir: &Path, platform: Option<&str>) {
    std::fs::write(
        dir.join("motion.toml"),
        "[rate.x]\nkind = \"random\"\npsd_deg2_s2_per_hz = [[1.0, 1.0], [300.0, 1.0]]\n",
    )
    .unwrap();
    let mut args = vec![
        "simulate",
        "--motion",
        "motion.toml",
        "--duration",
        "60",
        "--out",
        "sim.csv",
        "-q",
    ];
    if let Some(p) = platform {
        args.extend(["--platform", p]);
    }
    let out = gyroaid().current_dir(dir).args(&args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Tolerances: with 60 s of broadband motion the H1 estimate's bins scatter by well under 1 %,
/// so the fitted bandwidths land within 2 % (gyro) and 3 % (the accelerometer channel, whose
/// noise through the array is larger) of the platform's; the damping within 5 %.
#[test]
fn identify_recovers_the_simulated_bandwidths() {
    let dir = tempfile::tempdir().unwrap();
    broadband_log(dir.path(), None);
    let r = run_in(
        dir.path(),
        &[
            "identify",
            "sim.csv",
            "--true-rate",
            "rate_true_x",
            "--out",
            "lines.toml",
        ],
    );
    let fits = r["fits"].as_array().unwrap();
    assert_eq!(fits.len(), 2, "{r}");
    let f = |i: usize, k: &str| fits[i][k].as_f64().unwrap();
    assert!((f(0, "bandwidth_hz") / 50.0 - 1.0).abs() < 0.02, "{r}");
    assert!((f(0, "gain") - 1.0).abs() < 0.01, "{r}");
    assert!(
        f(0, "coherent_bins") > 100.0 && f(0, "residual_rms") < 0.02,
        "{r}"
    );
    assert!((f(1, "bandwidth_hz") / 100.0 - 1.0).abs() < 0.03, "{r}");
    assert_eq!(f(0, "platform_bandwidth_hz"), 50.0);
    // The lines paste into a platform file: the table parses and states the fit.
    let lines = std::fs::read_to_string(dir.path().join("lines.toml")).unwrap();
    assert_eq!(lines, r["platform_lines"].as_str().unwrap());
    let gyro_part = lines.split("# every").next().unwrap();
    let t: toml::Table = gyro_part.parse().unwrap();
    assert!((t["bandwidth_hz"].as_float().unwrap() - f(0, "bandwidth_hz")).abs() < 1e-3);
    assert_eq!(t["response"].as_str(), Some("first-order"));

    let dir = tempfile::tempdir().unwrap();
    second_order_platform(dir.path());
    broadband_log(dir.path(), Some("platform.toml"));
    let r = run_in(
        dir.path(),
        &[
            "identify",
            "sim.csv",
            "--true-rate",
            "rate_true_x",
            "--platform",
            "platform.toml",
            "--gyro-order",
            "second",
        ],
    );
    let g = &r["fits"][0];
    assert!(
        (g["bandwidth_hz"].as_f64().unwrap() / 80.0 - 1.0).abs() < 0.02,
        "{r}"
    );
    assert!(
        (g["damping"].as_f64().unwrap() / 0.5 - 1.0).abs() < 0.05,
        "{r}"
    );
    assert_eq!(g["response"], "second-order");
    assert!(
        r["platform_lines"]
            .as_str()
            .unwrap()
            .contains("damping = 0.5"),
        "{r}"
    );
}

/// Without a known excitation it says why it cannot (exit 2, nothing written); a static log has
/// no coherent bins and says so, naming the file.
#[test]
fn identify_without_an_excitation_says_why() {
    let dir = tempfile::tempdir().unwrap();
    broadband_log(dir.path(), None);
    let out = gyroaid()
        .current_dir(dir.path())
        .args(["identify", "sim.csv", "--out", "x.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--true-rate")
            && err.contains("known excitation")
            && err.contains("data sheet"),
        "{err}"
    );
    assert!(!dir.path().join("x.toml").exists());

    let out = gyroaid()
        .current_dir(dir.path())
        .args([
            "simulate",
            "--static",
            "--duration",
            "20",
            "--out",
            "static.csv",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let out = gyroaid()
        .current_dir(dir.path())
        .args(["identify", "static.csv", "--true-rate", "rate_true_x"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("static.csv") && err.contains("coherent"),
        "{err}"
    );
}

/// `tune` for the model filter on simulated static logs: the default platform's gyros are
/// white, 0.005 °/s/√Hz; its accelerometers 300 µg RMS through a first-order 100 Hz bandwidth,
/// i.e. a density of 300/√(π·100/2) = 23.94 µg/√Hz through the bandwidth (closed form); a
/// second platform makes the accelerometers white at 50 µg/√Hz. Tolerance 5 % on the
/// densities (60 s of Welch averages over the low band: about 1 % scatter).
#[test]
fn tune_measures_the_model_filters_noise() {
    let check = |dir: &Path, platform: Option<&str>, accel_density: f64, accel_filtered: bool| {
        let mut sim = vec![
            "simulate",
            "--static",
            "--duration",
            "60",
            "--out",
            "static.csv",
            "-q",
        ];
        let mut tune = vec!["tune", "static.csv"];
        if let Some(p) = platform {
            sim.extend(["--platform", p]);
            tune.extend(["--platform", p]);
        }
        let out = gyroaid().current_dir(dir).args(&sim).output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let r = run_in(dir, &tune);
        let sensors = r["model_filter"].as_array().unwrap();
        assert_eq!(sensors.len(), 5, "{r}");
        for s in sensors {
            let d = s["density"].as_f64().unwrap();
            if s["key"] == "noise_density_deg_s_rt_hz" {
                assert!((d / 0.005 - 1.0).abs() < 0.05, "{s}");
                assert_eq!(s["noise_filtered"], false, "{s}");
            } else {
                assert!((d / accel_density - 1.0).abs() < 0.05, "{s}");
                assert_eq!(s["noise_filtered"], accel_filtered, "{s}");
            }
        }
        // The terminal text carries the lines to paste.
        let out = gyroaid().current_dir(dir).args(&tune).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            text.contains("noise_density_ug_rt_hz = ") && text.contains("# [[gyro]] axis = \"x\""),
            "{text}"
        );
    };
    let dir = tempfile::tempdir().unwrap();
    check(
        dir.path(),
        None,
        300.0 / (std::f64::consts::PI * 100.0 / 2.0).sqrt(),
        true,
    );

    let dir = tempfile::tempdir().unwrap();
    let out = gyroaid()
        .current_dir(dir.path())
        .arg("platform")
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.matches("noise_rms_ug = 300.0").count(), 3);
    let text = text
        .replace("noise_rms_ug = 300.0", "noise_density_ug_rt_hz = 50.0")
        .replace("noise_filtered = true ", "noise_filtered = false");
    std::fs::write(dir.path().join("white.toml"), text).unwrap();
    check(dir.path(), Some("white.toml"), 50.0, false);
}
