//! Written CSV reads back to the same SI values, and failed output transactions leave nothing.

use std::f64::consts::PI;

use gyroaid::io::atomic::OutputDir;
use gyroaid::io::csv_out::{CsvColumn, write_csv_file};
use gyroaid::io::{ColumnRequest, Input, Quantity, ReadOptions, TimeAxis, Unit, read_table};
use rand::{Rng, SeedableRng, rngs::StdRng};

#[test]
fn csv_written_in_display_units_reads_back_in_si() {
    let mut rng = StdRng::seed_from_u64(3);
    let n = 10_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / 250.0).collect();
    let rate: Vec<f64> = (0..n).map(|_| rng.random_range(-10.0..10.0)).collect();
    let acc: Vec<f64> = (0..n).map(|_| rng.random_range(-50.0..50.0)).collect();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("log.csv");
    write_csv_file(
        &path,
        &[
            CsvColumn::new("t", Unit::Second, &t),
            CsvColumn::new("gyro_x", Unit::DegPerSecond, &rate),
            CsvColumn::new("acc_1", Unit::StandardGravity, &acc),
        ],
    )
    .unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("t[s],gyro_x[deg/s],acc_1[g]\n"));
    let cols = [
        ColumnRequest::parse("gyro_x", Quantity::AngularRate).unwrap(),
        ColumnRequest::parse("acc_1", Quantity::Acceleration).unwrap(),
    ];
    let table = read_table(&Input::Path(path), &cols, &ReadOptions::default()).unwrap();
    assert_eq!(table.time, TimeAxis::Stamps(t));
    // ryu prints the shortest decimal of the converted value, so the only error is the two
    // roundings of the unit conversion there and back: within 2 ulp.
    for (col, want) in table.columns.iter().zip([&rate, &acc]) {
        for (a, b) in col.values.iter().zip(want.iter()) {
            assert!((a - b).abs() <= 2.0 * f64::EPSILON * b.abs(), "{a} vs {b}");
        }
    }
    assert!((table.sample_rate_hz - 250.0).abs() < 1e-6);
    let _ = PI;
}

#[test]
fn a_run_that_fails_after_some_outputs_leaves_no_file() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("gyroaid-out");
    let run = || -> anyhow::Result<()> {
        let mut tx = OutputDir::begin(&out)?;
        tx.write_csv("psd.csv", &[CsvColumn::new("f", Unit::Hertz, &[1.0, 2.0])])?;
        tx.write_json("results.json", &serde_json::json!({"delay_s": 0.003}))?;
        // The input turns out bad half-way through: the error propagates, tx is dropped.
        let cols = [ColumnRequest::parse("gyro_x", Quantity::AngularRate)?];
        let bad = Input::from_arg("tests/data/bad/non_numeric.csv");
        read_table(&bad, &cols, &ReadOptions::default())?;
        tx.commit()?;
        Ok(())
    };
    let err = run().unwrap_err();
    assert_eq!(gyroaid::io::exit::exit_code(&err), 2);
    assert!(!out.exists(), "the output folder the run created is gone");
    assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 0);
}
