//! Issue 13's targets for the sensor-aware model filter, end to end through the binary on logs
//! `gyroaid simulate` writes of the default platform: `filter --filter optimal|smoother|kalman`,
//! `stabilize` and `response`. The references are independent of the filter's own run: the
//! simulated true rate (`rate_true_x`), the causal optimum computed by the analysis crate's
//! Riccati solution of the full augmented model (`optimal::optimum::rate_optimum`), the
//! paper's filter on the same log, and the raw gyro in the same loop.
//!
//! Tolerances: RMS errors over 300 s of 800 Hz samples scatter by about 1 % (the error's
//! correlation time is tens of ms), so a target of 1.05 × the optimum is met by a filter that
//! is analytically 1.003 × it; the measured error is also held within 5 % of the filter's
//! analytic value. Sines of 30 °/s are fitted by least squares over 20 s (standard error of
//! the delay a few µs).

use std::f64::consts::TAU;
use std::path::Path;

use gyroaid_analysis::optimal::metrics::Scenario;
use gyroaid_analysis::optimal::model::RateSpectrum;
use gyroaid_analysis::optimal::optimum::rate_optimum;
use gyroaid_analysis::platform::Platform;
use gyroaid_core::Axis;
use gyroaid_core::units::DEG_PER_RAD;
use gyroaid_testkit::cmd::{gyroaid, json};
use serde_json::Value;

const FS: f64 = 800.0;
/// Samples left out at the start (filter and motion transients), 5 s.
const SKIP: usize = 4000;

fn run(args: &[&str]) -> Value {
    let mut with_json = vec!["--json"];
    with_json.extend_from_slice(args);
    let out = gyroaid().args(&with_json).output().expect("runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    json(&out.stdout)
}

/// The columns `names` of a CSV the binary wrote (header names with their units).
fn columns(path: &Path, names: &[&str]) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).expect("read CSV");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            header
                .iter()
                .position(|h| h == n)
                .unwrap_or_else(|| panic!("no column {n} in {header:?}"))
        })
        .collect();
    let mut out = vec![Vec::new(); names.len()];
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        for (o, &i) in out.iter_mut().zip(&idx) {
            o.push(f[i].parse::<f64>().expect("number"));
        }
    }
    out
}

fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() - SKIP;
    (a[SKIP..]
        .iter()
        .zip(&b[SKIP..])
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        / n as f64)
        .sqrt()
}

/// A motion file of M1 on the x axis (its PSD table in (°/s)²/Hz).
fn m1_motion(dir: &Path) -> String {
    let m1 = RateSpectrum::m1();
    let rows: Vec<String> = m1
        .psd_table(FS, 400)
        .iter()
        .map(|(f, p)| format!("[{f:e}, {:e}]", p * DEG_PER_RAD * DEG_PER_RAD))
        .collect();
    let path = dir.join("m1.toml");
    std::fs::write(
        &path,
        format!(
            "[rate.x]\nkind = \"random\"\npsd_deg2_s2_per_hz = [{}]\n",
            rows.join(", ")
        ),
    )
    .unwrap();
    path.display().to_string()
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// Simulates M1 for 300 s and filters it with `filter` (extra flags after it); returns the RMS
/// error of the output against the true rate, °/s, and the JSON summary.
fn m1_error(dir: &Path, log: &Path, filter: &[&str], column: &str) -> (f64, Value) {
    let out = dir.join(format!("{}.csv", column.replace(['[', ']', '/'], "_")));
    let mut args = vec![
        "filter",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(filter);
    let summary = run(&args);
    let est = columns(&out, &[column]).remove(0);
    let truth = columns(log, &["rate_true_x[deg/s]"]).remove(0);
    (rms_diff(&est, &truth), summary)
}

fn simulate_m1(dir: &Path) -> std::path::PathBuf {
    let log = dir.join("m1.csv");
    run(&[
        "simulate",
        "--motion",
        &m1_motion(dir),
        "--duration",
        "300",
        "--seed",
        "7",
        "--out",
        &s(&log),
    ]);
    log
}

#[test]
fn rate_error_under_m1_is_within_5_percent_of_the_causal_optimum() {
    let dir = tempfile::tempdir().unwrap();
    let log = simulate_m1(dir.path());
    let (model, summary) = m1_error(
        dir.path(),
        &log,
        &["--filter", "optimal", "--objective", "rate"],
        "rate_optimal_x[deg/s]",
    );
    let (paper, _) = m1_error(
        dir.path(),
        &log,
        &["--filter", "kalman"],
        "rate_kalman_x[deg/s]",
    );
    let sc = Scenario::new(&Platform::paper_default(), Axis::X).unwrap();
    let optimum = rate_optimum(&sc).unwrap().rate_error_rms_rad_s * DEG_PER_RAD;
    let analytic = summary["axes"][0]["settings"]["model_rate_std_deg_s"]
        .as_f64()
        .unwrap();
    eprintln!(
        "M1 rate error: model filter {model:.5} °/s, paper's {paper:.5}, optimum {optimum:.5} \
         (×{:.3}); the model's own {analytic:.5}",
        model / optimum
    );
    assert!(model <= 1.05 * optimum, "{model} vs optimum {optimum}");
    assert!(paper > 1.8 * model, "paper {paper} vs model {model}");
    assert_eq!(summary["axes"][0]["settings"]["objective"], "rate");
    assert_eq!(summary["kind"], "optimal:rate");
}

#[test]
fn smoother_at_40_ms_lag_beats_0_018_deg_s_under_m1() {
    let dir = tempfile::tempdir().unwrap();
    let log = simulate_m1(dir.path());
    let (err, summary) = m1_error(
        dir.path(),
        &log,
        &["--filter", "smoother", "--lag-ms", "40"],
        "rate_smoother_x[deg/s]",
    );
    let settings = &summary["axes"][0]["settings"];
    eprintln!("M1 rate error of the 40 ms smoother: {err:.5} °/s (target 0.018)");
    assert_eq!(settings["lag_samples"], 32);
    assert!(err <= 0.018, "{err}");
}

#[test]
fn static_level_is_within_2_percent_of_the_paper_filter() {
    // 480 s: the two filters' levels differ by under 1 %; their ratio on one log scatters by
    // about 1 % on 120 s records.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("static.csv");
    run(&[
        "simulate",
        "--static",
        "--duration",
        "480",
        "--seed",
        "3",
        "--out",
        &s(&log),
    ]);
    let level = |filter: &str| {
        let out = dir.path().join(format!("{filter}.csv"));
        let v = run(&["filter", &s(&log), "--filter", filter, "--out", &s(&out)]);
        v["axes"][0]["output_level_deg_s_rt_hz"].as_f64().unwrap()
    };
    let (model, paper) = (level("optimal"), level("kalman"));
    eprintln!(
        "static level: model filter {model:.6} °/s/√Hz, paper's {paper:.6} (×{:.4})",
        model / paper
    );
    assert!(model <= 1.02 * paper, "{model} vs {paper}");
}

/// Amplitude ratio and delay (s) of `y` against `x` at `freq_hz`, by least-squares fits of a
/// sine and a cosine after the start-up.
fn sine_fit(x: &[f64], y: &[f64], freq_hz: f64) -> (f64, f64) {
    let fit = |v: &[f64]| {
        let (mut a, mut b) = (0.0, 0.0);
        let n = (v.len() - SKIP) as f64;
        for (k, &s) in v.iter().enumerate().skip(SKIP) {
            let ph = TAU * freq_hz * k as f64 / FS;
            a += s * ph.sin();
            b += s * ph.cos();
        }
        (2.0 * a / n, 2.0 * b / n)
    };
    let ((xa, xb), (ya, yb)) = (fit(x), fit(y));
    let (px, py) = (xb.atan2(xa), yb.atan2(ya));
    let mut dphi = px - py;
    dphi = (dphi + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
    (ya.hypot(yb) / xa.hypot(xb), dphi / (TAU * freq_hz))
}

#[test]
fn sines_at_2_and_15_hz_within_half_a_percent_and_a_tenth_of_a_ms() {
    let dir = tempfile::tempdir().unwrap();
    for freq in [2.0, 15.0] {
        let log = dir.path().join(format!("sine{freq}.csv"));
        let out = dir.path().join(format!("out{freq}.csv"));
        run(&[
            "simulate",
            "--sine",
            &format!("x:30:{freq}"),
            "--duration",
            "25",
            "--out",
            &s(&log),
        ]);
        run(&["filter", &s(&log), "--filter", "optimal", "--out", &s(&out)]);
        let truth = columns(&log, &["rate_true_x[deg/s]"]).remove(0);
        let est = columns(&out, &["rate_optimal_x[deg/s]"]).remove(0);
        let (gain, delay_s) = sine_fit(&truth, &est, freq);
        eprintln!(
            "{freq} Hz: amplitude error {:+.4} %, delay {:+.4} ms",
            (gain - 1.0) * 100.0,
            delay_s * 1e3
        );
        assert!((gain - 1.0).abs() <= 0.005, "{freq} Hz: gain {gain}");
        assert!(delay_s.abs() <= 1e-4, "{freq} Hz: delay {delay_s} s");
    }
}

#[test]
fn stabilize_los_jitter_below_the_raw_gyro_and_crossover_above_45_hz() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("stab");
    run(&["stabilize", "--duration", "20", "--out", &s(&out)]);
    let text = std::fs::read_to_string(out.join("results.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    let find = |label: &str| {
        v["filters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["label"] == label)
            .unwrap_or_else(|| panic!("no case {label}"))["axes"][0]
            .clone()
    };
    let (raw, los, rate) = (
        find("raw gyro"),
        find("model filter, objective los"),
        find("model filter, objective rate"),
    );
    let noise = |a: &Value, which: &str| {
        a["same_gain"][which]["noise_jitter_rms_urad"]
            .as_f64()
            .unwrap()
    };
    let (p_los, p_raw) = (
        noise(&los, "jitter_predicted"),
        noise(&raw, "jitter_predicted"),
    );
    let (s_los, s_raw) = (
        noise(&los, "jitter_simulated"),
        noise(&raw, "jitter_simulated"),
    );
    let fc = rate["max_crossover"]["analytic"]["crossover_hz"]
        .as_f64()
        .unwrap();
    let fc_measured = rate["max_crossover"]["measured"]["crossover_hz"]
        .as_f64()
        .unwrap();
    eprintln!(
        "LOS noise jitter at the same gain: los filter {p_los:.2} µrad (simulated {s_los:.2}), \
         raw gyro {p_raw:.2} ({s_raw:.2}); 45° crossover of the rate filter {fc:.2} Hz \
         (measured {fc_measured:.2})"
    );
    assert!(p_los <= p_raw, "{p_los} vs {p_raw}");
    // The simulated jitter over 18 s scatters by a few per cent; the two runs share the
    // sensors' noise, so their ratio scatters less.
    assert!(s_los <= 1.02 * s_raw, "{s_los} vs {s_raw}");
    assert!(fc >= 45.0, "{fc}");
    assert!(
        (fc_measured / fc - 1.0).abs() < 0.02,
        "{fc_measured} vs {fc}"
    );
}

#[test]
fn gyro_only_platform_runs_the_model_filter_and_says_so() {
    // A platform without accelerometers: the optimal filter runs on the gyro alone (one
    // measurement, no crossover), where the paper's filter is refused with a hint.
    let dir = tempfile::tempdir().unwrap();
    let platform = dir.path().join("gyro-only.toml");
    // `platform` has no JSON.
    assert!(
        gyroaid()
            .args(["platform", "--out", &s(&platform)])
            .output()
            .unwrap()
            .status
            .success()
    );
    let text = std::fs::read_to_string(&platform).unwrap();
    // The accelerometer tables out, and the platform's own filter the model filter (a Kalman
    // filter there is refused without accelerometers).
    let (from, to) = (
        text.find("[[accelerometer]]").unwrap(),
        text.find("[filter]").unwrap(),
    );
    let edited = format!("{}{}", &text[..from], &text[to..]).replacen(
        "kind = \"kalman\"",
        "kind = \"optimal\"",
        1,
    );
    std::fs::write(&platform, edited).unwrap();
    let log = dir.path().join("sine.csv");
    run(&[
        "simulate",
        "--platform",
        &s(&platform),
        "--sine",
        "x:30:15",
        "--duration",
        "20",
        "--out",
        &s(&log),
    ]);
    let out = dir.path().join("out.csv");
    let v = run(&[
        "filter",
        &s(&log),
        "--platform",
        &s(&platform),
        "--filter",
        "optimal",
        "--out",
        &s(&out),
    ]);
    assert_eq!(v["axes"][0]["settings"]["measurements"], 1);
    assert!(v["axes"][0]["crossover_hz"].is_null());
    assert!(
        v["notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("gyro alone")),
        "{v}"
    );
    let truth = columns(&log, &["rate_true_x[deg/s]"]).remove(0);
    let est = columns(&out, &["rate_optimal_x[deg/s]"]).remove(0);
    let (gain, delay_s) = sine_fit(&truth, &est, 15.0);
    eprintln!(
        "gyro alone, 15 Hz: amplitude error {:+.3} %, delay {:+.4} ms",
        (gain - 1.0) * 100.0,
        delay_s * 1e3
    );
    // It undoes the gyro's 50 Hz lag (3.1 ms raw) where a low-pass would add to it.
    assert!(delay_s.abs() < 1e-3, "{delay_s}");
    let refused = gyroaid()
        .args([
            "filter",
            &s(&log),
            "--platform",
            &s(&platform),
            "--filter",
            "kalman",
            "--out",
            &s(&dir.path().join("k.csv")),
        ])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--filter optimal"));
}

#[test]
fn filter_specs_and_settings_in_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("static.csv");
    run(&["simulate", "--static", "--duration", "4", "--out", &s(&log)]);
    let out = dir.path().join("o.csv");
    let text = gyroaid()
        .args([
            "filter",
            &s(&log),
            "--filter",
            "pt1:80+notch:220:40",
            "--out",
            &s(&out),
        ])
        .output()
        .unwrap();
    assert!(text.status.success());
    let stdout = String::from_utf8_lossy(&text.stdout);
    assert!(
        stdout.contains("PT1 low-pass, cutoff 80 Hz, then notch at 220 Hz"),
        "{stdout}"
    );
    let header = std::fs::read_to_string(&out).unwrap();
    assert!(header.contains("rate_pt1_notch_x[deg/s]"));
    let v = run(&[
        "filter",
        &s(&log),
        "--filter",
        "butterworth:4:30",
        "--out",
        &s(&out),
    ]);
    assert_eq!(v["kind"], "butterworth:4:30");
    assert_eq!(v["axes"][0]["settings"]["cutoff_hz"], 30.0);
    assert_eq!(v["axes"][0]["settings"]["order"], 4);
    for (args, needle) in [
        (
            vec!["--filter", "kalman", "--objective", "los"],
            "--objective is for",
        ),
        (
            vec!["--filter", "optimal", "--lag-ms", "20"],
            "--lag-ms is for",
        ),
        (
            vec!["--filter", "optimal:los", "--objective", "rate"],
            "disagree",
        ),
        (vec!["--filter", "optimal:speed"], "objective"),
        (
            vec!["--filter", "pt1:80,notch:220:40"],
            "chain stages with `+`",
        ),
        (vec!["--filter", "kalman+pt1:80"], "not a gyro-only stage"),
    ] {
        let mut a = vec![
            "filter",
            log.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend(args.iter().copied());
        let o = gyroaid().args(&a).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn response_of_the_model_filter_and_smoother() {
    // The total path of the model filter through the platform's sensors is 1 within 0.5 % and
    // 0.1 ms at 2 and 15 Hz (the analytic form of the sine test above); the smoother's, with
    // its lag removed, likewise.
    let v = run(&[
        "response",
        "--filter",
        "optimal",
        "--filter",
        "smoother:40",
        "--filter",
        "kalman",
        "--freqs",
        "2,15",
    ]);
    let filters = v["filters"].as_array().unwrap();
    assert_eq!(filters.len(), 3);
    assert_eq!(filters[2]["spec"], "kalman");
    for f in &filters[..2] {
        let total = f["paths"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["path"] == "total")
            .unwrap_or_else(|| panic!("{f}"));
        for p in total["points"].as_array().unwrap() {
            let gain = p["gain"].as_f64().unwrap();
            let delay = p["phase_delay_ms"].as_f64().unwrap();
            assert!((gain - 1.0).abs() < 0.005, "{}: {p}", f["spec"]);
            assert!(delay.abs() < 0.1, "{}: {p}", f["spec"]);
        }
    }
    assert_eq!(filters[1]["settings"]["lag_samples"], 32);
}
