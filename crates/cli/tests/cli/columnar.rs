//! Parquet, Feather and `.npy` through the commands: `filter --out` in each format reads back
//! equal (exactly) to its CSV output, `simulate --out` within the one rounding of a unit
//! conversion (its CSV multiplies by 180/π, the block writer divides by π/180: ≤ 1 ulp apart,
//! checked at 2 ulp), a columnar input gives `noise` the same results as the CSV it came
//! from, and cut copies are refused with exit code 2 and nothing left behind.

use std::path::{Path, PathBuf};

use gyroaid::io::{ColumnRequest, Input, Quantity, ReadOptions, Table, read_table};
use gyroaid_analysis::progress::NoProgress;
use gyroaid_logs::columnar::ColumnarReader;
use gyroaid_testkit::cmd::{gyroaid, json};

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).display().to_string()
}

fn run(args: &[&str]) -> serde_json::Value {
    let out = gyroaid().arg("--json").args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    json(&out.stdout)
}

/// Every column of `path` (its header cells, as the CSV would name them) as plain numbers.
fn read_any(path: &Path, headers: &[String]) -> Table {
    let requests: Vec<ColumnRequest> = headers
        .iter()
        .filter(|h| *h != "t[s]")
        .map(|h| {
            ColumnRequest::parse(h, Quantity::Any)
                .unwrap()
                .allow_non_finite()
        })
        .collect();
    let options = ReadOptions::default();
    if path.extension().is_some_and(|e| e == "csv") {
        read_table(&Input::Path(path.to_path_buf()), &requests, &options).unwrap()
    } else {
        ColumnarReader::open(path, &options)
            .and_then(|r| r.read(&requests, &NoProgress))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }
}

fn csv_headers(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect()
}

fn assert_tables(a: &Table, b: &Table, ulps: u64, what: &str) {
    assert_eq!(a.columns.len(), b.columns.len(), "{what}");
    let close = |x: f64, y: f64| {
        x.to_bits() == y.to_bits()
            || (x.is_nan() && y.is_nan())
            || (x - y).abs() <= ulps as f64 * f64::EPSILON * x.abs().max(y.abs())
    };
    let (ta, tb) = (a.times_s(), b.times_s());
    assert!(
        ta.iter().zip(&tb).all(|(&x, &y)| close(x, y)) && ta.len() == tb.len(),
        "{what}: time"
    );
    for (ca, cb) in a.columns.iter().zip(&b.columns) {
        assert_eq!(ca.header, cb.header, "{what}");
        assert_eq!(ca.values.len(), cb.values.len(), "{what}: {}", ca.header);
        for (i, (&x, &y)) in ca.values.iter().zip(&cb.values).enumerate() {
            assert!(close(x, y), "{what}: {} row {i}: {x} vs {y}", ca.header);
        }
    }
}

struct Logs {
    _dir: tempfile::TempDir,
    dir: PathBuf,
}

fn simulated() -> Logs {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().to_path_buf();
    for ext in ["csv", "parquet", "feather", "npy"] {
        let out = p(&path, &format!("sim.{ext}"));
        run(&["simulate", "--duration", "3", "--seed", "18", "--out", &out]);
    }
    Logs {
        _dir: dir,
        dir: path,
    }
}

#[test]
fn simulate_and_filter_outputs_read_back_as_their_csv() {
    let logs = simulated();
    let dir = &logs.dir;
    let sim_headers = csv_headers(&dir.join("sim.csv"));
    let sim_csv = read_any(&dir.join("sim.csv"), &sim_headers);
    for ext in ["parquet", "feather", "npy"] {
        let t = read_any(&dir.join(format!("sim.{ext}")), &sim_headers);
        assert_tables(&t, &sim_csv, 2, &format!("simulate --out sim.{ext}"));
    }
    // filter, from the CSV and from the Parquet log: each output format equal to the CSV
    // output of the same input, bit for bit.
    for input in ["sim.csv", "sim.parquet"] {
        let log = p(dir, input);
        let csv_out = p(dir, "f.csv");
        run(&["filter", &log, "--out", &csv_out]);
        let headers = csv_headers(Path::new(&csv_out));
        let reference = read_any(Path::new(&csv_out), &headers);
        for ext in ["parquet", "arrow", "npy"] {
            let out = p(dir, &format!("f.{ext}"));
            let v = run(&["filter", &log, "--out", &out]);
            assert_eq!(v["out"], out.as_str(), "{v}");
            let t = read_any(Path::new(&out), &headers);
            assert_tables(&t, &reference, 0, &format!("filter {input} --out f.{ext}"));
        }
    }
}

#[test]
fn noise_of_a_columnar_log_equals_noise_of_its_csv() {
    let logs = simulated();
    let dir = &logs.dir;
    let outputs: Vec<serde_json::Value> = ["sim.csv", "sim.parquet", "sim.feather", "sim.npy"]
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let out = p(dir, &format!("noise-{k}"));
            let mut v = run(&[
                "noise",
                &p(dir, f),
                "--columns",
                "gyro_x,gyro_y",
                "--out",
                &out,
            ]);
            // Everything but the file names must agree.
            v.as_object_mut().unwrap().remove("log");
            strip_names(&mut v);
            v
        })
        .collect();
    // The .npy and Parquet values came through a division by π/180 and back, the CSV's
    // through its digits: the noise estimates agree to 1e-12 relative.
    for (k, v) in outputs.iter().enumerate().skip(1) {
        assert_json_close(&outputs[0], v, &format!("input {k}"));
    }
}

fn strip_names(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|k, _| !matches!(k.as_str(), "log" | "source" | "input" | "out" | "files"));
            m.values_mut().for_each(strip_names);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_names),
        _ => {}
    }
}

fn assert_json_close(a: &serde_json::Value, b: &serde_json::Value, what: &str) {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
                "{what}: {x} vs {y}"
            );
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(
                x.keys().collect::<Vec<_>>(),
                y.keys().collect::<Vec<_>>(),
                "{what}"
            );
            for (k, xv) in x {
                assert_json_close(xv, &y[k], &format!("{what}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{what}");
            for (i, (xv, yv)) in x.iter().zip(y).enumerate() {
                assert_json_close(xv, yv, &format!("{what}[{i}]"));
            }
        }
        (x, y) => assert_eq!(x, y, "{what}"),
    }
}

#[test]
fn cut_columnar_inputs_exit_2_and_leave_nothing() {
    let logs = simulated();
    let dir = &logs.dir;
    for f in ["sim.parquet", "sim.feather", "sim.npy"] {
        let bytes = std::fs::read(dir.join(f)).unwrap();
        let cut_dir = tempfile::tempdir().unwrap();
        let cut = cut_dir.path().join(format!("cut-{f}"));
        std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
        let out = cut_dir.path().join("out.parquet");
        let result = gyroaid()
            .args([
                "filter",
                cut.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        assert_eq!(result.status.code(), Some(2), "{f}");
        let err = String::from_utf8_lossy(&result.stderr);
        assert!(err.contains(&format!("cut-{f}")), "{f}: {err}");
        let left: Vec<_> = std::fs::read_dir(cut_dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(left.len(), 1, "{f}: {left:?}");
    }
    // .npy needs a file it can seek in: standard output is CSV, and a FIFO is refused.
    #[cfg(unix)]
    {
        let fifo = dir.join("pipe.npy");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let result = gyroaid()
                .args([
                    "filter",
                    &p(dir, "sim.csv"),
                    "--out",
                    fifo.to_str().unwrap(),
                ])
                .output()
                .unwrap();
            assert_eq!(result.status.code(), Some(2));
            assert!(String::from_utf8_lossy(&result.stderr).contains("needs a regular file"));
        }
    }
}
