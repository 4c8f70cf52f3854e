//! End-to-end tests of `gyroaid noise`, `gyroaid response` and `gyroaid delay`, driving the
//! real binary (assert_cmd). Each expected value comes from an independent source: a closed
//! form (white-noise density and Allan deviation, the bilinear Butterworth response, the
//! scalar Riccati gain of docs/design.md §1, a pure time shift) or the R `avar` package's published
//! Allan variances of the ADIS16405 record. Tolerances are stated where they are used.

use std::f64::consts::{PI, SQRT_2, TAU};
use std::fmt::Write as _;
use std::path::Path;

use assert_cmd::Command;
use gyroaid_testkit::close::rel;
use gyroaid_testkit::cmd::{gyroaid, json};
use serde_json::Value;

/// A small deterministic generator (SplitMix64) and Box–Muller normals, so the data do not
/// depend on any crate's RNG algorithm.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }
}

fn write_file(path: &Path, text: &str) {
    std::fs::write(path, text).expect("write test input");
}

/// Asserts exit code 2, a message containing `needle` on stderr, and nothing on stdout.
fn assert_usage_error(cmd: &mut Command, needle: &str) {
    let out = cmd.output().expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    assert!(stderr.contains(needle), "expected {needle:?} in {stderr:?}");
    assert!(
        out.stdout.is_empty(),
        "stdout: {:?}",
        String::from_utf8_lossy(&out.stdout)
    );
}

mod noise {
    use super::*;

    /// White rate noise of one-sided density `N1` = 0.01 °/s/√Hz at 200 Hz for 1000 s:
    /// per-sample σ = N1·√(fs/2) = 0.1 °/s (docs/design.md §1).
    const FS: f64 = 200.0;
    const N1: f64 = 0.01;

    fn white_log(dir: &Path) -> std::path::PathBuf {
        let n = 200_000;
        let sigma = N1 * (FS / 2.0).sqrt();
        let mut rng = Rng(952);
        let mut text = String::from("t[s],gyro_x[deg/s],gyro_y[rad/s]\n");
        for i in 0..n {
            let x = 0.3 + sigma * rng.normal();
            let y = sigma * rng.normal() * PI / 180.0;
            writeln!(text, "{},{x:.7},{y:.9e}", i as f64 / FS).unwrap();
        }
        let path = dir.join("white.csv");
        write_file(&path, &text);
        path
    }

    #[test]
    fn white_noise_recovers_density_arw_and_r() {
        let dir = tempfile::tempdir().unwrap();
        let log = white_log(dir.path());
        let out = dir.path().join("out");
        let report = dir.path().join("noise.html");
        let run = gyroaid()
            .arg("noise")
            .arg(&log)
            .args(["--columns", "gyro_x,gyro_y", "--json", "--out"])
            .arg(&out)
            .arg("--report")
            .arg(&report)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let r = json(&run.stdout);
        assert_eq!(r["samples"], 200_000);
        assert_eq!(r["sample_rate_hz"].as_f64().unwrap(), FS);
        // Same JSON in the output folder.
        let saved: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap())
                .unwrap();
        assert_eq!(saved, r);
        // IEEE-952 N = N1/√2 (two-sided), in °/√h: ×60.
        let arw_deg_rt_h = N1 / SQRT_2 * 60.0;
        for c in r["columns"].as_array().unwrap() {
            let name = c["column"].as_str().unwrap();
            // σ of 2·10⁵ normal samples is within 0.3 % (3σ of 1/√(2n)); the paper level is
            // RMS/√(fs/2): 1 %.
            let level = c["paper_level_deg_s_rt_hz"].as_f64().unwrap();
            assert!(rel(level, N1) < 0.01, "{name}: paper level {level}");
            // Band density: mean of ~3300 bins × 23 segments of a χ² estimate: 2 %.
            let band = c["band_density_deg_s_rt_hz"].as_f64().unwrap();
            assert!(rel(band, N1) < 0.02, "{name}: band density {band}");
            // The fitted N rests on octave taus up to ~250 s; a 1000-s record gives a few
            // percent: 5 %.
            let fit = &c["fit"]["terms"];
            let n_fit = fit["angle_random_walk_deg_rt_h"]["value"].as_f64().unwrap();
            assert!(
                rel(n_fit, arw_deg_rt_h) < 0.05,
                "{name}: fitted ARW {n_fit}"
            );
            let d_fit = fit["white_density_deg_s_rt_hz"]["value"].as_f64().unwrap();
            assert!(rel(d_fit, N1) < 0.05, "{name}: fitted density {d_fit}");
            let n_slope = c["slope_readings"]["angle_random_walk_deg_rt_h"]["value"]
                .as_f64()
                .unwrap();
            assert!(
                rel(n_slope, arw_deg_rt_h) < 0.05,
                "{name}: slope ARW {n_slope}"
            );
            // R = σ² = N1²·fs/2 = 0.01 (°/s)²: twice the relative error of N.
            let r_deg = c["filter_r"]["r_deg2_s2"].as_f64().unwrap();
            assert!(rel(r_deg, N1 * N1 * FS / 2.0) < 0.1, "{name}: R {r_deg}");
            // OADEV at τ = 1 s of white noise: N1/√2; edf ≈ 700 there: 5 %.
            assert_eq!(c["deviations"][0]["kind"], "oadev");
            assert_eq!(c["deviations"][0]["unit"], "deg/s");
            let p1 = c["deviations"][0]["points"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| (p["tau_s"].as_f64().unwrap() - 1.28).abs() < 1e-9)
                .expect("octave τ 1.28 s");
            let adev = p1["deviation"].as_f64().unwrap();
            assert!(
                rel(adev, N1 / (2.0f64 * 1.28).sqrt()) < 0.05,
                "{name}: ADEV {adev}"
            );
            assert!(p1["ci_low"].as_f64().unwrap() < adev);
            assert!(p1["ci_high"].as_f64().unwrap() > adev);
        }
        // The mean is reported and not counted as noise.
        let mean = r["columns"][0]["mean_deg_s"].as_f64().unwrap();
        assert!((mean - 0.3).abs() < 0.001, "mean {mean}");

        // psd.csv: header with units, ASD flat at N1 in the middle of the band.
        let psd = std::fs::read_to_string(out.join("psd.csv")).unwrap();
        let mut lines = psd.lines();
        assert_eq!(
            lines.next().unwrap(),
            "frequency[Hz],psd_gyro_x[deg^2/s^2/Hz],asd_gyro_x[deg/s/rtHz],psd_gyro_y[deg^2/s^2/Hz],asd_gyro_y[deg/s/rtHz]"
        );
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(rows.len(), 16384 / 2 + 1);
        let mid: Vec<f64> = rows
            .iter()
            .filter(|r| r[0] > 20.0 && r[0] < 80.0)
            .map(|r| r[1])
            .collect();
        let mean_psd = mid.iter().sum::<f64>() / mid.len() as f64;
        assert!(rel(mean_psd, N1 * N1) < 0.03, "mean PSD {mean_psd}");
        // adev.csv: τ, m, n and four columns per signal.
        let adev = std::fs::read_to_string(out.join("adev.csv")).unwrap();
        assert!(adev.starts_with(
            "tau[s],m,n,gyro_x_oadev[deg/s],gyro_x_ci_low[deg/s],gyro_x_ci_high[deg/s],gyro_x_edf,gyro_y_oadev[deg/s]"
        ));
        let html = std::fs::read_to_string(&report).unwrap();
        assert!(html.starts_with("<!DOCTYPE html>") && html.contains("<svg"));
    }

    #[test]
    fn terminal_table_names_units() {
        let dir = tempfile::tempdir().unwrap();
        let log = white_log(dir.path());
        let run = gyroaid()
            .arg("noise")
            .arg(&log)
            .args(["--columns", "gyro_x", "--taus", "10-per-decade", "--out"])
            .arg(dir.path().join("o"))
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let text = String::from_utf8(run.stdout).unwrap();
        for needle in [
            "paper level RMS/√(fs/2)",
            "°/s/√Hz",
            "angle random walk N",
            "°/√h",
            "IEEE-952 weighted fit",
            "Kalman R",
            "(°/s)²",
        ] {
            assert!(text.contains(needle), "{needle:?} missing from\n{text}");
        }
    }

    /// The R `avar` package's overlapping Allan deviations of the 2.8-hour ADIS16405 record
    /// (published with the data), through the whole command: CSV read, deg/s → rad/s → deg/s,
    /// OADEV, CSV write. avar and allantools agree to 5.9e-6; we ask 1e-5 as the library test.
    #[test]
    fn adis16405_matches_avar_reference() {
        use gyroaid_testkit::data::data;
        let (Some(log), Some(reference)) = (
            data("adis16405-static/adis16405_imu1_gyro_dps.csv"),
            data("adis16405-static/avar_adis_av_reference.csv"),
        ) else {
            return;
        };
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("adis");
        let run = gyroaid()
            .arg("noise")
            .arg(&log)
            .args([
                "--rate",
                "100",
                "--columns",
                "gyro_x_dps,gyro_y_dps,gyro_z_dps",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let text = String::from_utf8(run.stdout).unwrap();
        assert!(text.contains("angle random walk N") && text.contains("bias instability B"));

        let adev = std::fs::read_to_string(out.join("adev.csv")).unwrap();
        let mut lines = adev.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        let refs = std::fs::read_to_string(&reference).unwrap();
        let mut checked = 0;
        for line in refs.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let (channel, m, want) = (
                f[0],
                f[1].parse::<f64>().unwrap(),
                f[4].parse::<f64>().unwrap(),
            );
            if !channel.starts_with("gyro") || ![2.0, 16.0, 256.0, 4096.0, 65536.0].contains(&m) {
                continue;
            }
            let col = header
                .iter()
                .position(|h| *h == format!("{channel}_oadev[deg/s]"))
                .expect("column in adev.csv");
            let row = rows
                .iter()
                .find(|r| r[1] == m)
                .expect("octave m in adev.csv");
            assert!(
                rel(row[col], want) < 1e-5,
                "{channel} m={m}: {} vs avar {want}",
                row[col]
            );
            checked += 1;
        }
        assert_eq!(checked, 15);
    }

    /// What a record cannot give is a note, not an exit 2: a 9-sample record with two τ (no
    /// slope readings), a τ beyond the record (dropped), an estimator it is too short for
    /// (TheoBR needs 90 points); NaN gaps (the longest gap-free stretch is analysed, said so);
    /// a moving record (the static warning of `filter`'s rule, in the table and the JSON).
    #[test]
    fn short_records_gaps_and_motion_give_notes_not_errors() {
        let dir = tempfile::tempdir().unwrap();
        let mut rng = Rng(9);
        let mut short = String::from("t[s],gyro_x[deg/s]\n");
        for i in 0..9 {
            writeln!(short, "{i},{}", rng.normal()).unwrap();
        }
        let log = dir.path().join("short.csv");
        write_file(&log, &short);
        let run = |log: &Path, extra: &[&str]| {
            let out = gyroaid()
                .arg("noise")
                .arg(log)
                .args(["--columns", "gyro_x", "--json", "--out"])
                .arg(dir.path().join("o"))
                .args(extra)
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            json(&out.stdout)
        };
        let r = run(&log, &["--taus", "1,2,5", "--kind", "oadev,theobr"]);
        let c = &r["columns"][0];
        let oadev = &c["deviations"][0];
        assert_eq!(oadev["points"].as_array().unwrap().len(), 2);
        assert!(
            oadev["notes"][0]
                .as_str()
                .unwrap()
                .contains("tau = 5 s dropped")
        );
        assert!(c["deviations"][1]["points"].as_array().unwrap().is_empty());
        assert!(
            c["deviations"][1]["notes"][0]
                .as_str()
                .unwrap()
                .contains("no theobr")
        );
        assert!(c["slope_readings"].is_null());
        assert!(
            c["terms_notes"][0]
                .as_str()
                .unwrap()
                .contains("no slope-line readings")
        );
        // Two points still give the fit, with its verdict.
        assert!(c["fit"]["points"].as_u64() == Some(2), "{}", c["fit"]);
        assert!(c["verdict"].as_str().unwrap().starts_with("fit only"));

        // NaN gaps and a 1 Hz swing 20 times the noise.
        let mut text = String::from("t[s],gyro_x[deg/s]\n");
        for i in 0..4000 {
            let t = i as f64 / 100.0;
            let v = 0.1 * rng.normal() + 2.0 * (TAU * t).sin();
            if (1000..1010).contains(&i) {
                writeln!(text, "{t},NaN").unwrap();
            } else {
                writeln!(text, "{t},{v}").unwrap();
            }
        }
        let log = dir.path().join("moving.csv");
        write_file(&log, &text);
        let r = run(&log, &[]);
        let c = &r["columns"][0];
        assert_eq!(r["analysed"]["start"], 1010);
        assert_eq!(r["analysed"]["end"], 4000);
        let warnings: Vec<&str> = c["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap())
            .collect();
        assert!(
            warnings.iter().any(|w| w.contains("not static")),
            "{warnings:?}"
        );
        assert!(
            warnings.iter().any(|w| w.contains("gaps are not bridged")),
            "{warnings:?}"
        );
        assert_eq!(c["static_check"]["is_static"], false);
        let out = gyroaid()
            .arg("noise")
            .arg(&log)
            .args(["--columns", "gyro_x", "--out"])
            .arg(dir.path().join("o2"))
            .output()
            .unwrap();
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(
            text.contains("WARNING: gyro_x: the record is not static"),
            "{text}"
        );
    }

    #[test]
    fn bad_flags_and_inputs_exit_2_and_leave_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let log = dir.path().join("small.csv");
        let mut text = String::from("t[s],gyro_x[deg/s]\n");
        let mut rng = Rng(1);
        for i in 0..4000 {
            writeln!(text, "{},{}", i as f64 / 100.0, rng.normal()).unwrap();
        }
        write_file(&log, &text);
        let out = dir.path().join("never");
        let base = |extra: &[&str]| {
            let mut c = gyroaid();
            c.arg("noise").arg(&log).arg("--out").arg(&out).args(extra);
            c
        };
        assert_usage_error(
            &mut base(&["--columns", "gyro_x", "--taus", "weekly"]),
            "--taus must be",
        );
        assert_usage_error(
            &mut base(&["--columns", "gyro_z"]),
            "small.csv:1: no column named \"gyro_z\"",
        );
        assert_usage_error(
            &mut base(&["--columns", "gyro_x", "--band", "40:20"]),
            "--band must be LO:HI",
        );
        assert_usage_error(
            &mut base(&["--columns", "gyro_x", "--band", "10:80"]),
            "above the Nyquist",
        );
        assert_usage_error(
            &mut base(&["--columns", "gyro_x", "--nperseg", "1"]),
            "--nperseg must be",
        );
        assert_usage_error(
            &mut base(&["--columns", "gyro_x", "--window", "kaiser"]),
            "invalid value 'kaiser'",
        );
        assert_usage_error(&mut base(&[]), "--columns");
        assert!(!out.exists(), "a failed run left {}", out.display());

        // A bad cell: file, line and column named.
        let bad = dir.path().join("bad.csv");
        write_file(&bad, "t[s],gyro_x[deg/s]\n0,1\n0.01,2\n0.02,x3\n0.03,4\n");
        let mut c = gyroaid();
        c.arg("noise")
            .arg(&bad)
            .args(["--columns", "gyro_x", "--out"])
            .arg(&out);
        assert_usage_error(
            &mut c,
            "bad.csv:4:2 (gyro_x[deg/s]): expected a number, found \"x3\"",
        );
        // No time column and no rate.
        let norate = dir.path().join("norate.csv");
        write_file(&norate, "gyro_x\n1\n2\n3\n");
        let mut c = gyroaid();
        c.arg("noise")
            .arg(&norate)
            .args(["--columns", "gyro_x", "--out"])
            .arg(&out);
        assert_usage_error(&mut c, "no time column");
        assert!(!out.exists(), "a failed run left {}", out.display());
    }
}

mod response {
    use super::*;

    fn run_json(args: &[&str]) -> Value {
        let out = gyroaid()
            .arg("response")
            .args(args)
            .arg("--json")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        json(&out.stdout)
    }

    /// scipy's `butter(2, fc, fs=fs)` is the bilinear transform with prewarping, so its
    /// response at `f` is the analog prototype at `Ω = tan(πf/fs)/tan(πfc/fs)`:
    /// `H = 1/(1 − Ω² + j√2·Ω)`; phase `−atan2(√2Ω, 1 − Ω²)`.
    fn butterworth2(f: f64, fc: f64, fs: f64) -> (f64, f64) {
        let w = (PI * f / fs).tan() / (PI * fc / fs).tan();
        let (re, im) = (1.0 - w * w, SQRT_2 * w);
        (1.0 / (re * re + im * im).sqrt(), -im.atan2(re))
    }

    #[test]
    fn butterworth_matches_the_bilinear_closed_form() {
        let (fs, fc) = (800.0, 50.0);
        let r = run_json(&[
            "--filter",
            "butterworth:2:50",
            "--rate",
            "800",
            "--freqs",
            "2,15,50,120",
        ]);
        assert_eq!(r["sample_rate_hz"].as_f64().unwrap(), fs);
        let pts = r["filters"][0]["paths"][0]["points"].as_array().unwrap();
        assert_eq!(r["filters"][0]["paths"].as_array().unwrap().len(), 1);
        for p in pts {
            let f = p["freq_hz"].as_f64().unwrap();
            let (gain, phase) = butterworth2(f, fc, fs);
            // Double-precision evaluation of the same function: 1e-9.
            assert!(rel(p["gain"].as_f64().unwrap(), gain) < 1e-9, "gain at {f}");
            let phase_deg = phase.to_degrees();
            assert!(
                (p["phase_deg"].as_f64().unwrap() - phase_deg).abs() < 1e-7,
                "phase at {f}"
            );
            let pd_ms = -phase / (TAU * f) * 1e3;
            assert!(
                (p["phase_delay_ms"].as_f64().unwrap() - pd_ms).abs() < 1e-9,
                "phase delay at {f}"
            );
            // Group delay against a central difference of the closed-form phase (error
            // O(h²) ≈ 1e-10 ms).
            let h = f * 1e-5;
            let gd_ms = -(butterworth2(f + h, fc, fs).1 - butterworth2(f - h, fc, fs).1)
                / (TAU * 2.0 * h)
                * 1e3;
            assert!(
                (p["group_delay_ms"].as_f64().unwrap() - gd_ms).abs() < 1e-6,
                "group delay at {f}"
            );
            if f == 50.0 {
                assert!(
                    (p["gain_db"].as_f64().unwrap() + 3.0103).abs() < 1e-3,
                    "−3.01 dB at fc"
                );
            }
        }
        // The number the paper's comparison rests on: 4.45 ms at 2 Hz.
        let pd2 = pts[0]["phase_delay_ms"].as_f64().unwrap();
        assert!((pd2 - 4.446).abs() < 0.001, "phase delay at 2 Hz {pd2}");
    }

    /// The steady Kalman filter with R, Q given: K from the scalar Riccati closed form
    /// (docs/design.md §1), then `H_g = K/(1 − (1−K)z⁻¹)` and `jω·H_α = jω·T(1−K)/(1 − (1−K)z⁻¹)`.
    #[test]
    fn kalman_paths_match_the_riccati_closed_form() {
        let fs = 800.0;
        let t = 1.0 / fs;
        let (r_deg, q_deg) = (0.01, 2500.0);
        let r = run_json(&[
            "--filter",
            "kalman",
            "--rate",
            "800",
            "--r-deg2-s2",
            "0.01",
            "--q-deg2-s4",
            "2500",
            "--sweep",
            "1:300:7",
            "--total",
        ]);
        let (rr, qq) = (
            r_deg * (PI / 180.0f64).powi(2),
            q_deg * (PI / 180.0f64).powi(2),
        );
        let qs = t * t * qq;
        let p_prior = (qs + (qs * qs + 4.0 * qs * rr).sqrt()) / 2.0;
        let k = p_prior / (p_prior + rr);
        let f0 = &r["filters"][0];
        assert!(rel(f0["steady_gain"][0].as_f64().unwrap(), k) < 1e-9);
        // The exact crossover, as `gyroaid filter` prints it (no longer the first-order
        // K·fs/2π, which is 4.5 % low at K ≈ 0.09).
        assert!(
            rel(
                f0["crossover_hz"].as_f64().unwrap(),
                -(1.0 - k).ln() * fs / TAU
            ) < 1e-9
        );
        let paths = f0["paths"].as_array().unwrap();
        assert_eq!(
            paths
                .iter()
                .map(|p| p["path"].as_str().unwrap())
                .collect::<Vec<_>>(),
            ["gyro", "acceleration", "total"]
        );
        for (i, p) in paths[0]["points"].as_array().unwrap().iter().enumerate() {
            let f = p["freq_hz"].as_f64().unwrap();
            let w = TAU * f * t;
            let (zr, zi) = (w.cos(), -w.sin()); // z⁻¹
            let (dr, di) = (1.0 - (1.0 - k) * zr, -(1.0 - k) * zi);
            let den = (dr * dr + di * di).sqrt();
            let den_arg = di.atan2(dr);
            let g_gain = k / den;
            assert!(
                rel(p["gain"].as_f64().unwrap(), g_gain) < 1e-9,
                "gyro gain at {f}"
            );
            assert!((p["phase_deg"].as_f64().unwrap() + den_arg.to_degrees()).abs() < 1e-7);
            let a = &paths[1]["points"][i];
            let a_gain = TAU * f * t * (1.0 - k) / den;
            assert!(
                rel(a["gain"].as_f64().unwrap(), a_gain) < 1e-9,
                "acc gain at {f}"
            );
            assert!(rel(a["accel_gain_s"].as_f64().unwrap(), t * (1.0 - k) / den) < 1e-9);
            assert!(
                (a["phase_deg"].as_f64().unwrap() - (90.0 - den_arg.to_degrees())).abs() < 1e-7
            );
        }
        // The total at 1 Hz, far below both sensor bandwidths, is close to 1 with a small lag.
        let t0 = &paths[2]["points"][0];
        assert!((t0["gain"].as_f64().unwrap() - 1.0).abs() < 0.02);
        assert!(t0["phase_delay_ms"].as_f64().unwrap().abs() < 5.0);
    }

    #[test]
    fn writes_csv_and_report() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("resp");
        let report = dir.path().join("bode.html");
        let run = gyroaid()
            .args([
                "response",
                "--filter",
                "butterworth:2:50",
                "--filter",
                "pt1:30",
                "--rate",
                "800",
            ])
            .args(["--sweep", "0.5:350:50", "--out"])
            .arg(&out)
            .arg("--report")
            .arg(&report)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let csv = std::fs::read_to_string(out.join("response.csv")).unwrap();
        assert!(csv.starts_with(
            "filter,path,frequency[Hz],gain,gain[dB],phase[deg],phase_delay[ms],group_delay[ms],accel_gain[s]\n"
        ));
        assert_eq!(csv.lines().count(), 1 + 2 * 50);
        // A low-pass passes 0.5 Hz with unit gain (PT1 at 30 Hz: |H| = 1 − 1.4e-4).
        let first_pt1 = csv.lines().find(|l| l.starts_with("\"pt1:30\"")).unwrap();
        let gain: f64 = first_pt1.split(',').nth(3).unwrap().parse().unwrap();
        assert!((gain - 1.0).abs() < 1e-3, "{first_pt1}");
        assert!(out.join("results.json").exists() && out.join("bode.csv").exists());
        let html = std::fs::read_to_string(&report).unwrap();
        assert!(html.contains("Bode plot") && html.contains("<svg"));
    }

    #[test]
    fn bad_flags_exit_2() {
        let out = tempfile::tempdir().unwrap();
        let never = out.path().join("never");
        let mut c = gyroaid();
        c.args([
            "response",
            "--filter",
            "butterworth:2",
            "--rate",
            "800",
            "--freqs",
            "2",
        ]);
        assert_usage_error(&mut c, "expected butterworth:ORDER:CUTOFF_HZ");
        let mut c = gyroaid();
        c.args([
            "response",
            "--filter",
            "butterworth:2:500",
            "--rate",
            "800",
            "--freqs",
            "2",
            "--out",
        ])
        .arg(&never);
        assert_usage_error(&mut c, "--filter \"butterworth:2:500\" at 800 Hz");
        let mut c = gyroaid();
        c.args([
            "response",
            "--filter",
            "chebyshev:2:50",
            "--rate",
            "800",
            "--freqs",
            "2",
        ]);
        assert_usage_error(&mut c, "unknown filter");
        let mut c = gyroaid();
        c.args(["response", "--filter", "pt1:50", "--rate", "800"]);
        assert_usage_error(&mut c, "--freqs");
        let mut c = gyroaid();
        c.args([
            "response", "--filter", "pt1:50", "--rate", "800", "--freqs", "400",
        ]);
        assert_usage_error(&mut c, "Nyquist frequency 400 Hz");
        let mut c = gyroaid();
        c.args([
            "response", "--filter", "pt1:50", "--rate", "800", "--sweep", "10:1:5",
        ]);
        assert_usage_error(&mut c, "--sweep must be LO:HI:N");
        let mut c = gyroaid();
        c.args([
            "response",
            "--filter",
            "kalman",
            "--rate",
            "800",
            "--r-deg2-s2",
            "0.01",
            "--freqs",
            "2",
        ]);
        assert_usage_error(&mut c, "--q-deg2-s4");
        assert!(!never.exists());
    }
}

mod delay {
    use super::*;

    /// A two-tone reference (2 Hz and 16 Hz) and the same signal delayed by exactly `D` and
    /// scaled by `G`, with small independent noise, at 500 Hz for 20 s. A pure delay shifts
    /// every frequency by the same time, so both fits must return `D`. The 2.5-s segments hold
    /// whole cycles of both tones, so neither leaks into the other's segment fits (with
    /// 15 Hz the standard error at 2 Hz would measure that leakage, about 0.1 ms).
    const FS: f64 = 500.0;
    const D_S: f64 = 0.0073;
    const G: f64 = 0.8;

    fn tone(t: f64) -> f64 {
        10.0 * (TAU * 2.0 * t).sin() + 4.0 * (TAU * 16.0 * t + 0.3).cos()
    }

    fn pair_log(dir: &Path) -> std::path::PathBuf {
        let mut rng = Rng(7);
        let mut text = String::from("t[s],rate_true[deg/s],gyro_filtered[deg/s]\n");
        for i in 0..(20.0 * FS) as usize {
            let t = i as f64 / FS;
            let x = tone(t) + 0.01 * rng.normal();
            let y = G * tone(t - D_S) + 0.01 * rng.normal();
            writeln!(text, "{t},{x:.9},{y:.9}").unwrap();
        }
        let path = dir.join("pair.csv");
        write_file(&path, &text);
        path
    }

    #[test]
    fn recovers_a_known_delay_and_gain() {
        let dir = tempfile::tempdir().unwrap();
        let log = pair_log(dir.path());
        let out = dir.path().join("d");
        let run = gyroaid()
            .arg("delay")
            .arg(&log)
            .args([
                "--reference",
                "rate_true",
                "--signal",
                "gyro_filtered",
                "--freqs",
                "2,16",
                "--json",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let r = json(&run.stdout);
        let s = &r["signals"][0];
        for p in s["at"].as_array().unwrap() {
            let f = p["freq_hz"].as_f64().unwrap();
            let d = p["delay_ms"].as_f64().unwrap();
            let se = p["delay_std_error_ms"].as_f64().unwrap();
            // Noise 0.01 against amplitudes 4–10 over 40–320 cycles gives ~1 µs of random
            // error; the fitted drift term couples a little of the other tone in (a few µs).
            // Ask 10 µs (0.14 % of the delay, 0.005 samples) and a standard error below that.
            assert!(
                (d - D_S * 1e3).abs() < 0.01,
                "delay at {f} Hz: {d} ± {se} ms"
            );
            assert!(se < 0.01 && se > 0.0, "std error at {f} Hz: {d} ± {se} ms");
            assert!(rel(p["gain"].as_f64().unwrap(), G) < 1e-3, "gain at {f} Hz");
            let phase = p["phase_deg"].as_f64().unwrap();
            assert!(
                (phase + 360.0 * f * D_S).abs() < 1e-3,
                "phase at {f} Hz: {phase}"
            );
        }
        // The cross-correlation peak, refined by a parabola through 3 samples of a 2-ms grid:
        // a tenth of a sample is 0.2 ms.
        let xc = s["cross_correlation_delay_ms"].as_f64().unwrap();
        assert!(
            (xc - D_S * 1e3).abs() < 0.2,
            "cross-correlation delay {xc} ms"
        );
        let csv = std::fs::read_to_string(out.join("delay.csv")).unwrap();
        assert!(
            csv.starts_with("signal,frequency[Hz],delay[ms],delay_std_error[ms],phase[deg],gain")
        );
        assert_eq!(csv.lines().count(), 3);
    }

    #[test]
    fn auto_finds_the_dominant_frequency() {
        let dir = tempfile::tempdir().unwrap();
        let mut text = String::from("ref,out\n");
        let (f0, d) = (3.7, 0.012);
        for i in 0..(60.0 * 200.0) as usize {
            let t = i as f64 / 200.0;
            let x = (TAU * f0 * t).sin() + 0.1 * (TAU * 31.0 * t).sin();
            let y = 0.5 * (TAU * f0 * (t - d)).sin();
            writeln!(text, "{x:.10},{y:.10}").unwrap();
        }
        let log = dir.path().join("auto.csv");
        write_file(&log, &text);
        let run = gyroaid()
            .arg("delay")
            .arg(&log)
            .args([
                "--rate",
                "200",
                "--reference",
                "ref",
                "--signal",
                "out",
                "--json",
            ])
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let r = json(&run.stdout);
        let f = r["auto_frequency"]["freq_hz"].as_f64().unwrap();
        // 60 s of a clean sine: the amplitude maximum is sharp to ~1e-4 Hz.
        assert!((f - f0).abs() < 1e-3, "found {f} Hz");
        let p = &r["signals"][0]["at"][0];
        assert!((p["delay_ms"].as_f64().unwrap() - d * 1e3).abs() < 0.05);
        assert!(rel(p["gain"].as_f64().unwrap(), 0.5) < 1e-3);
    }

    #[test]
    fn bad_flags_exit_2() {
        let dir = tempfile::tempdir().unwrap();
        let log = pair_log(dir.path());
        let cmd = |extra: &[&str]| {
            let mut c = gyroaid();
            c.arg("delay").arg(&log).args(extra);
            c
        };
        assert_usage_error(
            &mut cmd(&[
                "--reference",
                "rate_true",
                "--signal",
                "nope",
                "--freqs",
                "2",
            ]),
            "no column named \"nope\"",
        );
        assert_usage_error(
            &mut cmd(&[
                "--reference",
                "rate_true",
                "--signal",
                "gyro_filtered",
                "--freqs",
                "300",
            ]),
            "Nyquist",
        );
        assert_usage_error(
            &mut cmd(&[
                "--reference",
                "rate_true",
                "--signal",
                "gyro_filtered",
                "--segments",
                "1",
            ]),
            "--segments must be at least 2",
        );
        assert_usage_error(
            &mut cmd(&[
                "--reference",
                "rate_true",
                "--signal",
                "gyro_filtered",
                "--freqs",
                "0.01",
            ]),
            "whole periods",
        );
        assert_usage_error(
            &mut cmd(&[
                "--reference",
                "rate_true",
                "--signal",
                "gyro_filtered",
                "--freqs",
                "2",
                "--auto",
            ]),
            "cannot be used with",
        );
    }
}
