//! Issue 18 item 1: `filter` and `simulate` in blocks.
//!
//! `simulate` against the whole-record writer: the goldens of `reference/simulate` (made
//! before it wrote in blocks) and, on a record of several blocks, the in-memory generator
//! [`gyroaid_analysis::sim::simulate`] written by [`gyroaid::export::csv::simulated_log`]:
//! the same bytes.
//!
//! `filter` in blocks against the whole log in memory (`--in-memory`), on
//! logs longer than the reader's 16 MiB block so that the filters, the window, the held rows
//! and the outputs cross block boundaries. The output files must be the same bytes; the
//! summary JSON the same but for the noise levels and RMS, which the streamed run sums block
//! by block (Chan's merge of per-block moments): they agree within 1e-12 relative, the
//! tolerance of `gyroaid_analysis::log_filter::stream`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use gyroaid_testkit::cmd::gyroaid;
use serde_json::Value;

/// Rows of the long log: 300 000 at 800 Hz (375 s, 36 MB of CSV: three reader blocks).
const DURATION_S: &str = "375";

/// The long simulated log with gaps (one missing row every 40 001), written once per run.
fn long_log() -> &'static Path {
    static LOG: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    let (_, path) = LOG.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let sim = dir.path().join("sim.csv");
        let out = gyroaid()
            .current_dir(dir.path())
            .args([
                "simulate",
                "--duration",
                DURATION_S,
                "--seed",
                "11",
                "--out",
            ])
            .arg(&sim)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = std::fs::read_to_string(&sim).unwrap();
        let mut gappy = String::with_capacity(text.len());
        for (i, line) in text.lines().enumerate() {
            if i % 40_001 != 40_000 {
                gappy.push_str(line);
                gappy.push('\n');
            }
        }
        let path = dir.path().join("long.csv");
        std::fs::write(&path, gappy).unwrap();
        (dir, path)
    });
    path
}

/// Runs `filter LOG ARGS --out OUT --json` both ways; returns the two outputs' bytes and
/// summaries, after checking that the streamed run left nothing else in its folder.
fn both(log: &Path, args: &[&str], out_name: &str) -> [(Vec<u8>, Value); 2] {
    [false, true].map(|in_memory| {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join(out_name);
        let mut cmd = gyroaid();
        cmd.current_dir(dir.path())
            .arg("--json")
            .arg("filter")
            .arg(log)
            .args(args)
            .arg("--out")
            .arg(&out);
        if in_memory {
            cmd.arg("--in-memory");
        }
        let run = cmd.output().unwrap();
        assert!(
            run.status.success(),
            "{args:?} in memory {in_memory}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let files: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(files.len(), 1, "{args:?}: only the output is left");
        let mut json: Value = serde_json::from_slice(&run.stdout).unwrap();
        json["out"] = Value::Null; // the folders differ
        (std::fs::read(&out).unwrap(), json)
    })
}

/// The summaries agree: every value equal, the levels and RMS within 1e-12 relative.
fn same_summary(a: &Value, b: &Value, key: &str) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{key}"
            );
            for (k, v) in x {
                same_summary(v, &y[k], k);
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{key}");
            for (v, w) in x.iter().zip(y) {
                same_summary(v, w, key);
            }
        }
        (Value::Number(x), Value::Number(y)) if key.contains("level") || key.contains("rms") => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!((x - y).abs() <= 1e-12 * y.abs(), "{key}: {x} vs {y}");
        }
        _ => assert_eq!(a, b, "{key}"),
    }
}

/// Both runs, the files and summaries compared; the streamed run's summary.
fn check(log: &Path, args: &[&str], out_name: &str) -> Value {
    let [(streamed, mut s), (whole, mut w)] = both(log, args, out_name);
    assert_eq!(s["streamed"], true, "{args:?}");
    assert_eq!(w["streamed"], false, "{args:?}");
    s["streamed"] = Value::Null;
    w["streamed"] = Value::Null;
    assert!(streamed.len() > 1000, "{args:?}");
    assert!(streamed == whole, "{args:?}: the files differ");
    same_summary(&s, &w, "summary");
    s
}

#[test]
fn every_streamed_stage_gives_the_in_memory_file_and_summary() {
    let log = long_log();
    for spec in [
        "butterworth:2:50",
        "pt1:80",
        "raw",
        "kalman",
        "bias-aware",
        "pt1:80+notch:220:40",
        "pt3:120+bw:2:200",
        "notch:60:10",
    ] {
        let s = check(log, &["--filter", spec, "--gaps", "fill"], "f.csv");
        assert_eq!(s["samples"], 300_000, "{spec}: the gaps are filled");
        assert_eq!(s["time_report"]["gaps"], 7, "{spec}");
    }
}

#[test]
fn gzip_a_window_and_columnar_outputs_stream_alike() {
    let log = long_log();
    let dir = tempfile::tempdir().unwrap();
    let gz = dir.path().join("long.csv.gz");
    {
        use std::io::Write;
        let mut enc = flate2::write::GzEncoder::new(
            std::fs::File::create(&gz).unwrap(),
            flate2::Compression::fast(),
        );
        enc.write_all(&std::fs::read(log).unwrap()).unwrap();
        enc.finish().unwrap();
    }
    check(&gz, &["--filter", "kalman", "--gaps", "fill"], "f.csv.gz");
    let s = check(
        log,
        &[
            "--filter", "pt1:80", "--gaps", "fill", "--from", "100", "--to", "300.5",
        ],
        "f.csv",
    );
    let rows = s["samples"].as_u64().unwrap();
    assert!((160_400..=160_402).contains(&rows), "{rows}");
    #[cfg(feature = "columnar")]
    for out in ["f.parquet", "f.npy", "f.arrow"] {
        check(
            log,
            &["--filter", "butterworth:2:50", "--gaps", "fill"],
            out,
        );
    }
}

#[test]
fn a_given_rate_streams_in_one_pass_and_restarts_the_windowed_time_at_zero() {
    let log = long_log();
    check(
        log,
        &[
            "--filter",
            "bias-aware",
            "--ignore-time",
            "--rate",
            "800",
            "--from",
            "10",
        ],
        "f.csv",
    );
}

#[test]
fn rows_before_the_first_gyro_sample_are_held_across_blocks() {
    // The gyro cells of the first 150 000 rows (past the first block) are empty.
    let text = std::fs::read_to_string(long_log()).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let gyro: Vec<usize> = header
        .split(',')
        .enumerate()
        .filter(|(_, h)| h.starts_with("gyro_"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(gyro.len(), 2, "{header}");
    let mut held = format!("{header}\n");
    for (i, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let row: Vec<&str> = cells
            .iter()
            .enumerate()
            .map(|(k, c)| {
                if i < 150_000 && gyro.contains(&k) {
                    ""
                } else {
                    c
                }
            })
            .collect();
        held.push_str(&row.join(","));
        held.push('\n');
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("held.csv");
    std::fs::write(&path, held).unwrap();
    for spec in ["kalman", "butterworth:2:50"] {
        check(
            &path,
            &["--filter", spec, "--gaps", "fill", "--allow-missing"],
            "f.csv",
        );
    }
}

#[test]
fn a_bad_cell_past_the_first_block_fails_as_in_memory_and_leaves_nothing() {
    let text = std::fs::read_to_string(long_log()).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let bad_line = 250_000;
    let cells: Vec<&str> = lines[bad_line].split(',').collect();
    let mut row: Vec<String> = cells.iter().map(|c| c.to_string()).collect();
    row[1] = "1.2.3".into();
    lines[bad_line] = row.join(",");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let messages: Vec<String> = [false, true]
        .map(|in_memory| {
            let work = tempfile::tempdir().unwrap();
            let mut cmd = gyroaid();
            cmd.current_dir(work.path())
                .args([
                    "filter", "--filter", "pt1:80", "--gaps", "fill", "--out", "f.csv",
                ])
                .arg(&path);
            if in_memory {
                cmd.arg("--in-memory");
            }
            let run = cmd.output().unwrap();
            assert!(!run.status.success());
            assert_eq!(std::fs::read_dir(work.path()).unwrap().count(), 0);
            String::from_utf8_lossy(&run.stderr).into_owned()
        })
        .to_vec();
    assert!(messages[0].contains(":250001:"), "{}", messages[0]);
    assert_eq!(messages[0], messages[1]);
}

/// Runs `simulate ARGS --out NAME` in a fresh folder; the bytes written.
fn simulate(args: &[&str], name: &str) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let run = gyroaid()
        .current_dir(dir.path())
        .args(["-q", "simulate"])
        .args(args)
        .args(["--out", name])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    std::fs::read(dir.path().join(name)).unwrap()
}

fn gunzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Read;
    let mut out = Vec::new();
    flate2::read::MultiGzDecoder::new(bytes)
        .read_to_end(&mut out)
        .unwrap();
    out
}

#[test]
fn simulate_writes_the_golden_logs() {
    let golden = gyroaid_testkit::workspace_root().join("reference/simulate");
    let sine = simulate(
        &[
            "--duration",
            "0.25",
            "--seed",
            "5",
            "--sine",
            "x:2:15",
            "--sine",
            "y:0.5:40",
            "--accel-truth",
        ],
        "s.csv",
    );
    assert!(sine == std::fs::read(golden.join("sine_seed5.csv")).unwrap());
    let still = simulate(&["--duration", "0.25", "--seed", "6"], "s.csv.gz");
    let expected = std::fs::read(golden.join("static_seed6.csv.gz")).unwrap();
    assert!(gunzip(&still) == gunzip(&expected));
}

#[test]
fn simulate_in_blocks_gives_the_whole_record_file() {
    use gyroaid_analysis::platform::Platform;
    use gyroaid_analysis::progress::NoProgress;
    use gyroaid_analysis::sim::motion::{Motion, Tone, Waveform};
    use gyroaid_analysis::sim::{SimOptions, simulate as whole_record};

    // 200 001 samples: three blocks of 65 536 and a short one.
    let streamed = simulate(
        &[
            "--duration",
            "250.00125",
            "--seed",
            "3",
            "--sine",
            "x:2:15",
            "--accel-truth",
        ],
        "s.csv",
    );
    let mut motion = Motion::stationary();
    motion.rate_rad_s[0] = Waveform::MultiSine {
        tones: vec![Tone {
            amplitude: 2.0 * gyroaid_core::units::RAD_PER_DEG,
            frequency_hz: 15.0,
            phase_rad: 0.0,
        }],
        offset: 0.0,
    };
    let options = SimOptions {
        duration_s: 250.00125,
        seed: 3,
        accel_truth: true,
    };
    let record = whole_record(&Platform::paper_default(), &motion, &options, &NoProgress).unwrap();
    assert_eq!(record.len(), 200_001);
    let mut whole = Vec::new();
    gyroaid::export::csv::simulated_log(&mut whole, &record).unwrap();
    assert!(
        streamed == whole,
        "the streamed log differs from the whole record's"
    );
}
