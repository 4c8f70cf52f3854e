//! `simulate` → `filter` → `tune` through the real binary on the built-in default platform
//! (docs/design.md §2), each result checked against a closed form or the paper's numbers:
//!
//! - `R = N²·fs/2 = 0.005²·400 = 0.01 (°/s)²` for the flat 0.005 °/s/√Hz gyro (docs/design.md §1);
//! - `Q = (σ1² + σ2²)/L²` with σ = 300 µg per sample (the CF-1's RMS over its own bandwidth
//!   is the per-sample σ when its noise passes that bandwidth) and L = 0.1 m;
//! - the steady-state gain of the scalar Riccati equation in closed form;
//! - the noise levels beside the paper's (issue 5: raw and Butterworth within 10 %, Kalman
//!   within 20 %), the Butterworth ratio beside the noise bandwidth of docs/design.md §1.
//!
//! Tolerances are stated where they are used, with their reason.

use std::path::{Path, PathBuf};

use gyroaid_testkit::cmd::gyroaid;
use gyroaid_testkit::oracle::{line_residuals, variance};
use serde_json::Value;

/// Runs with `--json` and returns the parsed output.
fn json(args: &[&str]) -> Value {
    let output = gyroaid().arg("--json").args(args).output().unwrap();
    assert!(
        output.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

/// A CSV written by gyroaid: header cells and columns.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols = vec![Vec::new(); header.len()];
    for l in lines {
        for (c, v) in cols.iter_mut().zip(l.split(',')) {
            c.push(v.parse::<f64>().unwrap());
        }
    }
    (header, cols)
}

fn col<'a>(h: &[String], c: &'a [Vec<f64>], name: &str) -> &'a [f64] {
    let i = h
        .iter()
        .position(|x| x == name)
        .unwrap_or_else(|| panic!("{name} not in {h:?}"));
    &c[i]
}

fn rms_diff(a: &[f64], b: &[f64], skip: usize) -> f64 {
    let n = a.len() - skip;
    (a[skip..]
        .iter()
        .zip(&b[skip..])
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        / n as f64)
        .sqrt()
}

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).to_str().unwrap().to_string()
}

const G: f64 = 9.80665;

/// The default platform's spec values in file units.
fn spec_r_deg2_s2() -> f64 {
    0.005f64.powi(2) * 800.0 / 2.0
}
fn spec_q_deg2_s4() -> f64 {
    let sigma = 300e-6 * G;
    let q_rad = 2.0 * sigma * sigma / (0.1 * 0.1);
    q_rad * (180.0 / std::f64::consts::PI).powi(2)
}

/// The steady-state gain in closed form (docs/design.md §1): `P⁻ = (q + √(q² + 4qR))/2`,
/// `q = T²Q`, `K = P⁻/(P⁻ + R)`.
fn closed_form_gain(r: f64, q: f64, fs: f64) -> f64 {
    let qs = q / (fs * fs);
    let pm = (qs + (qs * qs + 4.0 * qs * r).sqrt()) / 2.0;
    pm / (pm + r)
}

struct StaticLog {
    _dir: tempfile::TempDir,
    dir: PathBuf,
    log: String,
}

fn static_log() -> StaticLog {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    let log = p(&path, "static.csv");
    let v = json(&["simulate", "--duration", "40", "--seed", "7", "--out", &log]);
    assert_eq!(v["samples"], 32000);
    assert_eq!(v["sample_rate_hz"], 800.0);
    assert_eq!(v["platform"], "paper-default");
    assert_eq!(
        v["columns"],
        serde_json::json!([
            "t[s]",
            "gyro_x[deg/s]",
            "gyro_y[deg/s]",
            "acc_1[m/s^2]",
            "acc_2[m/s^2]",
            "acc_3[m/s^2]",
            "rate_true_x[deg/s]",
            "rate_true_y[deg/s]",
            "alpha_true_x[deg/s^2]",
            "alpha_true_y[deg/s^2]"
        ])
    );
    StaticLog {
        _dir: dir,
        dir: path,
        log,
    }
}

#[test]
fn tune_recovers_r_and_q_of_the_specs_from_a_simulated_static_log() {
    let s = static_log();
    let toml_path = p(&s.dir, "filter.toml");
    let v = json(&["tune", &s.log, "--out", &toml_path]);
    assert_eq!(v["q_source"], "accelerometers");
    let (r0, q0) = (spec_r_deg2_s2(), spec_q_deg2_s4());
    let axes = v["axes"].as_array().unwrap();
    assert_eq!(axes.len(), 2);
    let (h, c) = read_csv(Path::new(&s.log));
    for (a, axis) in axes.iter().zip(["x", "y"]) {
        let r = a["r_deg2_s2"].as_f64().unwrap();
        let q = a["q_deg2_s4"].as_f64().unwrap();
        // R is the variance of the gyro about its least-squares line: the testkit's oracle (the
        // normal equations, uncentred) on the column read back agrees to rounding.
        assert_eq!(a["axis"], axis);
        let gyro = col(&h, &c, &format!("gyro_{axis}[deg/s]"));
        let r_oracle = variance(&line_residuals(gyro));
        assert!((r / r_oracle - 1.0).abs() < 1e-9, "R = {r} vs {r_oracle}");
        // The spec values the command compares with are the closed forms.
        assert!((a["spec_r_deg2_s2"].as_f64().unwrap() / r0 - 1.0).abs() < 1e-9);
        assert!((a["spec_q_deg2_s4"].as_f64().unwrap() / q0 - 1.0).abs() < 1e-9);
        // R: 32 000 white samples, relative standard error √(2/n) = 0.8 %; 3 % is ~4σ.
        assert!((r / r0 - 1.0).abs() < 0.03, "R = {r} vs {r0}");
        // Q: the accelerometer noise is band-limited (100 Hz first order at 800 Hz), so fewer
        // independent samples; 10 % is the brief's tolerance and well over 4σ.
        assert!((q / q0 - 1.0).abs() < 0.10, "Q = {q} vs {q0}");
        // The density estimate agrees for white gyro noise (Welch over 1 Hz … 200 Hz: a few
        // hundred averaged bins per segment, 5 %).
        let rw = a["r_welch_deg2_s2"].as_f64().unwrap();
        assert!((rw / r - 1.0).abs() < 0.05, "Welch R = {rw} vs {r}");
        let k = a["steady_gain"].as_f64().unwrap();
        assert!((k / closed_form_gain(r, q, 800.0) - 1.0).abs() < 1e-9);
        let k0 = a["spec_steady_gain"].as_f64().unwrap();
        assert!((k0 / closed_form_gain(r0, q0, 800.0) - 1.0).abs() < 1e-9);
        // K ∝ (Q/R)^¼ for q ≪ R: 3 % in R and 10 % in Q move K by under 4 %.
        assert!((k / k0 - 1.0).abs() < 0.04, "K = {k} vs {k0}");
        let fc = a["crossover_hz"].as_f64().unwrap();
        assert!(
            (fc - (-(1.0 - k).ln() * 800.0 / std::f64::consts::TAU)).abs() < 1e-9,
            "{fc}"
        );
    }
    // The snippet written and printed is a valid [filter] table with the axes' mean.
    let text = std::fs::read_to_string(&toml_path).unwrap();
    assert_eq!(text, v["filter_toml"].as_str().unwrap());
    let t: toml::Value = toml::from_str(&text).unwrap();
    let f = &t["filter"];
    assert_eq!(f["noise_source"].as_str(), Some("explicit"));
    let mean = |key: &str| axes.iter().map(|a| a[key].as_f64().unwrap()).sum::<f64>() / 2.0;
    assert!((f["r_deg2_s2"].as_float().unwrap() / mean("r_deg2_s2") - 1.0).abs() < 1e-6);
    assert!((f["q_deg2_s4"].as_float().unwrap() / mean("q_deg2_s4") - 1.0).abs() < 1e-6);

    // The platform file with the snippet pasted in drives `filter` with those values.
    let platform_text =
        String::from_utf8(gyroaid().args(["platform"]).output().unwrap().stdout).unwrap();
    let start = platform_text.find("[filter]").unwrap();
    let end = start + platform_text[start..].find("\n[log]").unwrap();
    let pasted = format!(
        "{}{}{}",
        &platform_text[..start],
        text.replace("[filter]\n", "[filter]\nbutterworth_cutoff_hz = 50.0\n"),
        &platform_text[end..]
    );
    let platform = p(&s.dir, "tuned.toml");
    std::fs::write(&platform, pasted).unwrap();
    let out = p(&s.dir, "tuned.csv");
    let f = json(&["filter", &s.log, "--platform", &platform, "--out", &out]);
    for a in f["axes"].as_array().unwrap() {
        assert!((a["r_deg2_s2"].as_f64().unwrap() / mean("r_deg2_s2") - 1.0).abs() < 1e-6);
        assert!((a["q_deg2_s4"].as_f64().unwrap() / mean("q_deg2_s4") - 1.0).abs() < 1e-6);
    }
}

#[test]
fn filter_noise_levels_of_a_static_log_match_the_paper() {
    let s = static_log();
    let out = p(&s.dir, "kalman.csv");
    let report = p(&s.dir, "kalman.html");
    let k = json(&["filter", &s.log, "--out", &out, "--report", &report]);
    assert_eq!(k["kind"], "kalman");
    assert_eq!(k["static_ish"], true);
    let bw_out = p(&s.dir, "bw.csv");
    let b = json(&[
        "filter",
        &s.log,
        "--filter",
        "butterworth",
        "--out",
        &bw_out,
    ]);
    let lit_out = p(&s.dir, "literal.csv");
    let l = json(&["filter", &s.log, "--paper-literal", "--out", &lit_out]);
    let (r0, q0) = (spec_r_deg2_s2(), spec_q_deg2_s4());
    for i in 0..2 {
        let ka = &k["axes"][i];
        let raw = ka["input_level_deg_s_rt_hz"].as_f64().unwrap();
        let kal = ka["output_level_deg_s_rt_hz"].as_f64().unwrap();
        let bw = b["axes"][i]["output_level_deg_s_rt_hz"].as_f64().unwrap();
        let lit = l["axes"][i]["output_level_deg_s_rt_hz"].as_f64().unwrap();
        // Issue 5's acceptance: raw and Butterworth within 10 %, Kalman within 20 %.
        assert!((raw / 0.005 - 1.0).abs() < 0.10, "raw {raw}");
        assert!((bw / 0.0019 - 1.0).abs() < 0.10, "Butterworth {bw}");
        assert!((kal / 0.00125 - 1.0).abs() < 0.20, "Kalman {kal}");
        // The Butterworth output of white noise: √(B_n/(fs/2)) with B_n ≈ 55.5 Hz
        // (docs/design.md §1); the ratio's sampling error is well under 1 %, 3 % allows for the
        // rounding of B_n.
        let ratio = bw / raw;
        assert!(
            (ratio / (55.5f64 / 400.0).sqrt() - 1.0).abs() < 0.03,
            "{ratio}"
        );
        // The gain the filter used is the closed form of the spec R and Q.
        assert!((ka["r_deg2_s2"].as_f64().unwrap() / r0 - 1.0).abs() < 1e-9);
        let gain = ka["steady_gain"].as_f64().unwrap();
        assert!((gain / closed_form_gain(r0, q0, 800.0) - 1.0).abs() < 1e-9);
        assert_eq!(ka["missing_gyro"], 0);
        assert_eq!(ka["rejected"], 0);
        // Paper-literal R = 35, Q = 0.3 per step: K ≈ 0.088 and about 0.22 of the white gyro
        // noise passes (docs/design.md §1); the measured ratio also holds the accelerometers'
        // share, ±15 %.
        let lk = l["axes"][i]["steady_gain"].as_f64().unwrap();
        assert!((lk - 0.088).abs() < 0.001, "{lk}");
        assert!((lit / raw / 0.22 - 1.0).abs() < 0.15, "{}", lit / raw);
    }
    // Beside `gyroaid reproduce` (its own 60 s record, another seed): the Kalman output is
    // low-passed near 4 Hz, so a 40 s level has ~4 % sampling error; two independent records
    // agree within 15 % (~3σ). Raw and Butterworth levels, wide-band, within 5 %.
    let rep_dir = p(&s.dir, "reproduce");
    let rep = json(&["reproduce", "--out", &rep_dir]);
    let row = |name: &str| {
        rep["zero_position"]["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["filter"] == name)
            .unwrap()["level_deg_s_rt_hz"]
            .as_f64()
            .unwrap()
    };
    for i in 0..2 {
        let ka = &k["axes"][i];
        let pairs = [
            (
                ka["input_level_deg_s_rt_hz"].as_f64().unwrap(),
                row("raw gyro"),
                0.05,
            ),
            (
                b["axes"][i]["output_level_deg_s_rt_hz"].as_f64().unwrap(),
                row("Butterworth 50 Hz"),
                0.05,
            ),
            (
                ka["output_level_deg_s_rt_hz"].as_f64().unwrap(),
                row("Kalman"),
                0.15,
            ),
            (
                l["axes"][i]["output_level_deg_s_rt_hz"].as_f64().unwrap(),
                row("Kalman (paper-literal)"),
                0.15,
            ),
        ];
        for (ours, theirs, tol) in pairs {
            assert!(
                (ours / theirs - 1.0).abs() < tol,
                "{ours} vs reproduce {theirs}"
            );
        }
    }
    // The filtered CSV: the inputs, α from the array, the outputs.
    let (h, c) = read_csv(Path::new(&out));
    assert_eq!(
        h,
        [
            "t[s]",
            "gyro_x[deg/s]",
            "gyro_y[deg/s]",
            "acc_1[m/s^2]",
            "acc_2[m/s^2]",
            "acc_3[m/s^2]",
            "alpha_array_x[deg/s^2]",
            "alpha_array_y[deg/s^2]",
            "rate_kalman_x[deg/s]",
            "rate_kalman_y[deg/s]"
        ]
    );
    assert_eq!(c[0].len(), 32000);
    // α from the array of a static platform: its RMS is √Q of the specs (10 %, as for tune).
    let a = col(&h, &c, "alpha_array_x[deg/s^2]");
    let zero = vec![0.0; a.len()];
    let rms = rms_diff(a, &zero, 0);
    assert!((rms / q0.sqrt() - 1.0).abs() < 0.10, "{rms}");
    // The report: one self-contained page with its nine figures.
    let html = std::fs::read_to_string(&report).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert_eq!(
        html.matches("<svg").count(),
        9,
        "2 time series, 2 spectra, 1 Bode, 2 axes × spectrograms before and after"
    );
    assert!(!html.contains("http://") || html.contains("http://www.w3.org/2000/svg"));
}

#[test]
fn tune_from_a_static_log_sets_the_filter_of_another_log() {
    let s = static_log();
    let moving = p(&s.dir, "moving.csv");
    json(&[
        "simulate",
        "--duration",
        "5",
        "--seed",
        "3",
        "--sine",
        "x:2:2",
        "--out",
        &moving,
    ]);
    let t = json(&["tune", &s.log]);
    let out = p(&s.dir, "out.csv");
    let f = json(&["filter", &moving, "--tune-from", &s.log, "--out", &out]);
    assert!(
        f["noise_source"]
            .as_str()
            .unwrap()
            .starts_with("measured on the static log")
    );
    for i in 0..2 {
        for key in ["r_deg2_s2", "q_deg2_s4", "steady_gain"] {
            let a = f["axes"][i][key].as_f64().unwrap();
            let b = t["axes"][i][key].as_f64().unwrap();
            assert!((a / b - 1.0).abs() < 1e-9, "{key}: {a} vs {b}");
        }
    }
    // Explicit flags give the same filter as those values.
    let r = format!("{}", t["axes"][0]["r_deg2_s2"].as_f64().unwrap());
    let q = format!("{}", t["axes"][0]["q_deg2_s4"].as_f64().unwrap());
    let out2 = p(&s.dir, "out2.csv");
    let e = json(&[
        "filter",
        &moving,
        "--r-deg2-s2",
        &r,
        "--q-deg2-s4",
        &q,
        "--out",
        &out2,
    ]);
    let a = e["axes"][0]["steady_gain"].as_f64().unwrap();
    let b = f["axes"][0]["steady_gain"].as_f64().unwrap();
    assert!((a / b - 1.0).abs() < 1e-12);
    assert_eq!(e["static_ish"], false, "a 2 °/s sine is not static");
}

#[test]
fn the_kalman_output_follows_the_true_rate_closer_than_butterworth() {
    // Sines of 2 °/s at 15 Hz about x and 2 Hz about y. The Butterworth output lags (about
    // 5 ms at 15 Hz plus the gyro's own 50 Hz bandwidth); the Kalman output takes the high
    // frequencies from the accelerometers and lags less (paper Figs. 8–9).
    let dir = tempfile::tempdir().unwrap();
    let log = p(dir.path(), "sine.csv");
    json(&[
        "simulate",
        "--duration",
        "6",
        "--seed",
        "11",
        "--sine",
        "x:2:15",
        "--sine",
        "y:2:2",
        "--out",
        &log,
    ]);
    let kal = p(dir.path(), "k.csv");
    let bw = p(dir.path(), "b.csv");
    let alpha = p(dir.path(), "a.csv");
    json(&["filter", &log, "--out", &kal]);
    json(&["filter", &log, "--filter", "butterworth", "--out", &bw]);
    json(&[
        "filter",
        &log,
        "--alpha-column",
        "alpha_true_x[deg/s^2]",
        "--alpha-column",
        "y=alpha_true_y",
        "--out",
        &alpha,
    ]);
    let (lh, lc) = read_csv(Path::new(&log));
    let (kh, kc) = read_csv(Path::new(&kal));
    let (bh, bc) = read_csv(Path::new(&bw));
    let (ah, ac) = read_csv(Path::new(&alpha));
    let skip = 800;
    for axis in ["x", "y"] {
        let truth = col(&lh, &lc, &format!("rate_true_{axis}[deg/s]"));
        let k = rms_diff(
            col(&kh, &kc, &format!("rate_kalman_{axis}[deg/s]")),
            truth,
            skip,
        );
        let b = rms_diff(
            col(&bh, &bc, &format!("rate_butterworth_{axis}[deg/s]")),
            truth,
            skip,
        );
        let a = rms_diff(
            col(&ah, &ac, &format!("rate_kalman_{axis}[deg/s]")),
            truth,
            skip,
        );
        assert!(k < b, "axis {axis}: Kalman {k} vs Butterworth {b}");
        assert!(
            a < b,
            "axis {axis}: Kalman on true α {a} vs Butterworth {b}"
        );
        // Under 0.2 °/s of a 2 °/s sine (measured 0.15 at 15 Hz: the gyro's 50 Hz lag still
        // passes the gyro path, 0.14 with the true α); an α of the wrong sign or scale would
        // be off by the sine's own size.
        assert!(k < 0.2, "axis {axis}: {k}");
    }
    // α from the array beside the true α on the 2 Hz axis: the difference is the
    // accelerometer noise, √Q of the specs (the 100 Hz accelerometer bandwidth adds 0.5 °/s²
    // of lag error to 2.4 °/s² of noise), within 10 %.
    let d = rms_diff(
        col(&kh, &kc, "alpha_array_y[deg/s^2]"),
        col(&lh, &lc, "alpha_true_y[deg/s^2]"),
        0,
    );
    assert!((d / spec_q_deg2_s4().sqrt() - 1.0).abs() < 0.10, "{d}");
}

#[test]
fn an_accelerometer_bias_offsets_the_kalman_filter_and_not_the_bias_aware_one() {
    // docs/design.md §1: a bias b in α makes the steady filter x = (1 − K)(x + T b) + K z sit at
    // (1 − K) T b / K; 0.5 mg on A1 over the 0.1 m baseline is b = 0.5e-3 g / 0.1 m about x
    // (2.81 °/s²), about 0.116 °/s. The bias-aware filter estimates b and removes it.
    let dir = tempfile::tempdir().unwrap();
    let text = String::from_utf8(gyroaid().arg("platform").output().unwrap().stdout).unwrap();
    let at = text.find("column = \"acc_1\"").unwrap();
    let eol = at + text[at..].find('\n').unwrap() + 1;
    let biased = format!("{}bias_mg = 0.5\n{}", &text[..eol], &text[eol..]);
    let platform = p(dir.path(), "biased.toml");
    std::fs::write(&platform, biased).unwrap();
    let log = p(dir.path(), "b.csv");
    json(&[
        "simulate",
        "--platform",
        &platform,
        "--duration",
        "40",
        "--seed",
        "3",
        "--out",
        &log,
    ]);
    let (kal, ba) = (p(dir.path(), "k.csv"), p(dir.path(), "ba.csv"));
    let k = json(&["filter", &log, "--platform", &platform, "--out", &kal]);
    let b = json(&[
        "filter",
        &log,
        "--platform",
        &platform,
        "--filter",
        "bias-aware",
        "--out",
        &ba,
    ]);
    let bias_deg_s2 = 0.5e-3 * G / 0.1 * 180.0 / std::f64::consts::PI;
    let gain = k["axes"][0]["steady_gain"].as_f64().unwrap();
    let offset = (1.0 - gain) * bias_deg_s2 / 800.0 / gain;
    let second_half_mean = |path: &str, name: &str| {
        let (h, c) = read_csv(Path::new(path));
        let v = col(&h, &c, name);
        let half = &v[v.len() / 2..];
        half.iter().sum::<f64>() / half.len() as f64
    };
    // The output's σ is 0.0011 °/s, correlated over ~1/(2π·3.8 Hz): the mean of 20 s has a
    // standard error near 0.0014 °/s, about 1 % of the offset; 5 %.
    let mk = second_half_mean(&kal, "rate_kalman_x[deg/s]");
    assert!((mk / offset - 1.0).abs() < 0.05, "{mk} vs {offset}");
    let mb = second_half_mean(&ba, "rate_bias_aware_x[deg/s]");
    assert!(mb.abs() < 0.01, "bias-aware offset {mb}");
    let est = b["axes"][0]["final_bias_deg_s2"].as_f64().unwrap();
    assert!(
        (est / bias_deg_s2 - 1.0).abs() < 0.05,
        "{est} vs {bias_deg_s2}"
    );
    // The y axis (A3 − A2) has no bias.
    let est_y = b["axes"][1]["final_bias_deg_s2"].as_f64().unwrap();
    assert!(est_y.abs() < 0.05 * bias_deg_s2, "{est_y}");
}

#[test]
fn stdout_stdin_and_gzip_give_the_same_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let plain = p(dir.path(), "log.csv");
    let gz = p(dir.path(), "log.csv.gz");
    let args = [
        "simulate",
        "--duration",
        "2",
        "--seed",
        "5",
        "--accel-truth",
    ];
    let to_stdout = gyroaid().args(args).args(["--out", "-"]).output().unwrap();
    assert!(to_stdout.status.success());
    gyroaid()
        .args(args)
        .args(["--out", &plain])
        .assert()
        .success();
    gyroaid().args(args).args(["--out", &gz]).assert().success();
    let plain_bytes = std::fs::read(&plain).unwrap();
    assert_eq!(to_stdout.stdout, plain_bytes, "stdout = file");
    assert!(
        String::from_utf8_lossy(&plain_bytes)
            .lines()
            .next()
            .unwrap()
            .ends_with("acc_true_1[m/s^2],acc_true_2[m/s^2],acc_true_3[m/s^2]")
    );
    let gz_bytes = std::fs::read(&gz).unwrap();
    assert_eq!(&gz_bytes[..2], &[0x1f, 0x8b], "gzip magic");

    // filter: from the file, from the gzip file, and from stdin to stdout.
    let a = p(dir.path(), "a.csv");
    let b = p(dir.path(), "b.csv.gz");
    gyroaid()
        .args(["-q", "filter", &plain, "--out", &a])
        .assert()
        .success();
    gyroaid()
        .args(["-q", "filter", &gz, "--out", &b])
        .assert()
        .success();
    let piped = gyroaid()
        .args(["-q", "filter", "-", "--out", "-"])
        .write_stdin(plain_bytes)
        .output()
        .unwrap();
    assert!(
        piped.status.success(),
        "{}",
        String::from_utf8_lossy(&piped.stderr)
    );
    let a_bytes = std::fs::read(&a).unwrap();
    assert_eq!(piped.stdout, a_bytes, "stdin → stdout = file → file");
    let mut unzipped = Vec::new();
    std::io::Read::read_to_end(
        &mut flate2::read::GzDecoder::new(std::fs::File::open(&b).unwrap()),
        &mut unzipped,
    )
    .unwrap();
    assert_eq!(unzipped, a_bytes, ".gz in and out");
    // Nothing else in the folder: no temporary files.
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["a.csv", "b.csv.gz", "log.csv", "log.csv.gz"]);
}

#[test]
fn a_motion_file_drives_the_simulation() {
    let dir = tempfile::tempdir().unwrap();
    let motion = p(dir.path(), "motion.toml");
    std::fs::write(
        &motion,
        "[rate.x]\nkind = \"sine\"\namplitude_deg_s = 3.0\nfrequency_hz = 4.0\n",
    )
    .unwrap();
    let log = p(dir.path(), "m.csv");
    let v = json(&[
        "simulate",
        "--motion",
        &motion,
        "--duration",
        "1",
        "--out",
        &log,
    ]);
    assert_eq!(v["samples"], 800);
    let (h, c) = read_csv(Path::new(&log));
    let truth = col(&h, &c, "rate_true_x[deg/s]");
    for (k, w) in truth.iter().enumerate() {
        let t = k as f64 / 800.0;
        let want = 3.0 * (std::f64::consts::TAU * 4.0 * t).sin();
        assert!((w - want).abs() < 1e-9, "{k}: {w} vs {want}");
    }
    // A motion file error names the file, line and column.
    std::fs::write(&motion, "[rate.x]\nkind = \"sine\"\nfrequency = 4.0\n").unwrap();
    let output = gyroaid()
        .args([
            "simulate",
            "--motion",
            &motion,
            "--duration",
            "1",
            "--out",
            &log,
        ])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let e = String::from_utf8_lossy(&output.stderr);
    assert!(
        e.starts_with(&format!("gyroaid: error: {motion}: motion file, line ")),
        "{e}"
    );
}

/// `-q` means the same for every command (issue 12): standard error stays empty, and standard
/// output holds only what was asked for — nothing where a table or a summary would be, the
/// JSON with `--json`, the data with `--out -`, the platform file of `gyroaid platform`.
#[test]
fn quiet_leaves_only_the_requested_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let log = p(d, "log.csv");
    let quiet = |args: &[&str]| -> (String, String) {
        let o = gyroaid().arg("-q").args(args).output().unwrap();
        let (out, err) = (
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        );
        assert!(o.status.success(), "{args:?}: {err}");
        assert_eq!(err, "", "{args:?}: standard error");
        (out, err)
    };
    let log_args = [
        "simulate",
        "--duration",
        "4",
        "--sine",
        "x:2:3",
        "--out",
        &log,
    ];
    let (f_csv, f_html, nz, nz_html) = (p(d, "f.csv"), p(d, "f.html"), p(d, "nz"), p(d, "nz.html"));
    let (resp, stab, tuned, platform) =
        (p(d, "resp"), p(d, "stab"), p(d, "t.toml"), p(d, "p.toml"));
    let silent: Vec<Vec<&str>> = vec![
        log_args.to_vec(),
        vec!["filter", &log, "--out", &f_csv, "--report", &f_html],
        vec!["tune", &log, "--out", &tuned],
        vec![
            "noise",
            &log,
            "--columns",
            "gyro_x",
            "--out",
            &nz,
            "--report",
            &nz_html,
        ],
        vec![
            "response", "--filter", "kalman", "--freqs", "2", "--out", &resp,
        ],
        vec![
            "delay",
            &log,
            "--reference",
            "rate_true_x",
            "--signal",
            "gyro_x",
        ],
        vec!["platform", "--out", &platform],
        vec!["stabilize", "--duration", "5", "--out", &stab],
    ];
    for args in &silent {
        let (out, _) = quiet(args);
        assert_eq!(out, "", "{args:?}: standard output");
    }
    for args in &silent[1..] {
        // `platform` has no JSON; `stabilize` prints it as the others do, through the same
        // path (running its loop twice would only cost time).
        if matches!(args[0], "platform" | "stabilize") {
            continue;
        }
        let mut with_json = vec!["--json"];
        with_json.extend(args.iter().copied());
        let (out, _) = quiet(&with_json);
        let v: Value = serde_json::from_str(&out)
            .unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {out}"));
        assert!(v.is_object(), "{args:?}");
    }
    let (out, _) = quiet(&["filter", &log, "--out", "-"]);
    assert!(out.starts_with("t[s],gyro_x[deg/s]"), "{}", &out[..80]);
    let (out, _) = quiet(&["platform"]);
    assert!(out.contains("[filter]"), "{out}");
    let Some(data) = gyroaid_testkit::data::data("mimu4444-array") else {
        return;
    };
    let exp1 = data.join("exp1_full.csv");
    let exp2 = data.join("exp2_dynamic.csv");
    let cal = p(d, "cal.toml");
    let (out, _) = quiet(&[
        "calibrate",
        exp1.to_str().unwrap(),
        "--platform",
        "../../examples/platforms/mimu4444.toml",
        "--out",
        &cal,
    ]);
    assert_eq!(out, "");
    let (out, _) = quiet(&[
        "array-eval",
        exp2.to_str().unwrap(),
        "--platform",
        &cal,
        "--imu",
        "1",
    ]);
    assert_eq!(out, "");
}

/// A static log on standard input without accelerometer columns: `tune` reads it once (it
/// looks at the header for them), where it used to read standard input a second time and find
/// it empty.
#[test]
fn tune_reads_a_log_without_accelerometers_from_standard_input_once() {
    let s = static_log();
    let text = std::fs::read_to_string(&s.log).unwrap();
    let gyros_only: String = text
        .lines()
        .map(|l| l.split(',').take(3).collect::<Vec<_>>().join(",") + "\n")
        .collect();
    let output = gyroaid()
        .args(["--json", "tune", "-"])
        .write_stdin(gyros_only)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let v: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(v["q_source"], "specs");
    assert_eq!(v["input"], "<stdin>");
    assert_eq!(v["samples"], 32000);
    // R from the gyro alone: the specs' 0.01 (°/s)² within the 5 % a 32000-sample variance
    // estimate allows (its relative standard error is √(2/n) ≈ 0.8 %).
    let r = v["axes"][0]["r_deg2_s2"].as_f64().unwrap();
    assert!((r / spec_r_deg2_s2() - 1.0).abs() < 0.05, "{r}");
}
