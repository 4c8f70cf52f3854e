//! The columnar readers against the files pyarrow and numpy wrote
//! (`reference/columnar/make_columnar.py`, versions in its `expected.json`): every value equal
//! to what the script wrote (tolerance 0: the readers widen f32 and integers to f64, divide a
//! µs count by 10⁶ and apply the unit's SI factor, each exactly as the test does); then cut
//! and damaged copies, made in a temporary folder, refused with the file named, never a panic.

use gyroaid_logs::columnar::ColumnarReader;
use gyroaid_logs::csv::units::{Quantity, Unit};
use gyroaid_logs::csv::{ColumnRequest, ReadOptions, Table, TimeSource};
use gyroaid_testkit::golden;

use gyroaid_analysis::progress::NoProgress;

fn golden_path(name: &str) -> std::path::PathBuf {
    gyroaid_testkit::workspace_root()
        .join("reference/columnar")
        .join(name)
}

fn read(
    path: &std::path::Path,
    requests: &[ColumnRequest],
    options: &ReadOptions,
) -> Result<Table, String> {
    ColumnarReader::open(path, options)
        .and_then(|r| r.read(requests, &NoProgress))
        .map_err(|e| e.to_string())
}

fn req(spec: &str, q: Quantity) -> ColumnRequest {
    ColumnRequest::parse(spec, q).unwrap()
}

/// Expected values: digits in strings, parsed correctly rounded; `null` as NaN.
fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| {
            x.as_str()
                .map_or(f64::NAN, |s| s.parse().expect("a number"))
        })
        .collect()
}

/// Expected values in `unit`, to SI, nulls as NaN.
fn expected_si(v: &serde_json::Value, unit: Unit) -> Vec<f64> {
    floats(v).into_iter().map(|x| unit.to_si(x)).collect()
}

fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

#[test]
fn parquet_units_from_metadata_and_names_nulls_as_missing() {
    let expected = golden::json("columnar/expected.json");
    let e = &expected["units.parquet"];
    let path = golden_path("units.parquet");
    let table = read(
        &path,
        &[
            req("gyro_x", Quantity::AngularRate),
            req("gyro_y", Quantity::AngularRate).allow_non_finite(),
            req("acc_z", Quantity::Acceleration),
            req("count", Quantity::Dimensionless),
        ],
        &ReadOptions::default(),
    )
    .unwrap();
    assert_eq!(table.columns[0].header, "gyro_x[deg/s]");
    assert_eq!(table.columns[0].unit, Unit::DegPerSecond);
    assert!(same(
        &table.columns[0].values,
        &expected_si(&e["gyro_x"], Unit::DegPerSecond)
    ));
    assert!(same(
        &table.columns[1].values,
        &expected_si(&e["gyro_y"], Unit::RadPerSecond)
    ));
    assert!(same(&table.columns[2].values, &floats(&e["acc_z"])));
    assert!(same(&table.columns[3].values, &floats(&e["count"])));
    assert!(same(&table.times_s(), &floats(&e["t"])));
    assert!(
        (table.sample_rate_hz - 500.0).abs() < 1e-9,
        "{}",
        table.sample_rate_hz
    );

    // Without --allow-missing, the first null (row 8, in the first of two row groups) stops
    // the read; the second row group's rows are counted in it.
    let err = read(
        &path,
        &[req("gyro_y", Quantity::AngularRate)],
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert!(
        err.contains("units.parquet, row group 1, row 8 (row 8 of the file)"),
        "{err}"
    );
    assert!(
        err.contains("column 3 (gyro_y[rad/s])") && err.contains("null"),
        "{err}"
    );
    // A unit that is not a rate, a text column, a missing name: each said plainly.
    let err = read(
        &path,
        &[req("acc_z", Quantity::AngularRate)],
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert!(
        err.contains("expected an angular rate") && err.contains("[m/s^2]"),
        "{err}"
    );
    let err = read(
        &path,
        &[req("label", Quantity::Any)],
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert!(
        err.contains("column 6 (label)") && err.contains("Utf8"),
        "{err}"
    );
    let err = read(
        &path,
        &[req("gyro_z", Quantity::AngularRate)],
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert!(
        err.contains("no column named \"gyro_z\"") && err.contains("\"gyro_x[deg/s]\""),
        "{err}"
    );
    // The request may state the unit the metadata gives, not another.
    assert!(
        read(
            &path,
            &[req("gyro_x[deg/s]", Quantity::AngularRate)],
            &ReadOptions::default()
        )
        .is_ok()
    );
    let err = read(
        &path,
        &[req("gyro_x[rad/s]", Quantity::AngularRate)],
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert!(err.contains("the header says [deg/s]"), "{err}");
}

#[test]
fn feather_and_stream_timestamps_in_seconds_since_the_first_stamp() {
    let expected = golden::json("columnar/expected.json");
    let e = &expected["stamps.feather"];
    for file in ["stamps.feather", "stamps.arrows"] {
        let path = golden_path(file);
        let table = read(
            &path,
            &[
                req("gyro", Quantity::AngularRate),
                req("temp", Quantity::Any).allow_non_finite(),
            ],
            &ReadOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(same(&table.times_s(), &floats(&e["time"])), "{file}");
        assert_eq!(table.time_report.sample_rate_hz, 1000.0, "{file}");
        assert!(
            table
                .time_report
                .source
                .contains("seconds since its first stamp"),
            "{}",
            table.time_report.source
        );
        assert!(
            same(
                &table.columns[0].values,
                &expected_si(&e["gyro"], Unit::DegPerSecond)
            ),
            "{file}"
        );
        assert!(
            same(&table.columns[1].values, &floats(&e["temp"])),
            "{file}"
        );
        let err = read(
            &path,
            &[req("temp", Quantity::Any)],
            &ReadOptions::default(),
        )
        .unwrap_err();
        let at = if file.ends_with("arrows") {
            // Batches of 128 rows: row 151 is row 23 of the second.
            "batch 2, row 23 (row 151 of the file)"
        } else {
            "batch 1, row 151 (row 151 of the file)"
        };
        assert!(err.contains(at), "{file}: {err}");
    }
}

#[test]
fn npy_structured_plain_fortran_and_big_endian() {
    let expected = golden::json("columnar/expected.json");
    let e = &expected["structured.npy"];
    let table = read(
        &golden_path("structured.npy"),
        &[
            req("gyro_x", Quantity::AngularRate),
            req("n", Quantity::Dimensionless),
        ],
        &ReadOptions::default(),
    )
    .unwrap();
    assert!(same(&table.times_s(), &floats(&e["t"])));
    assert!(same(
        &table.columns[0].values,
        &expected_si(&e["gyro_x"], Unit::DegPerSecond)
    ));
    assert!(same(&table.columns[1].values, &floats(&e["n"])));

    let cols = &expected["plain.npy"]["columns"];
    let options = ReadOptions {
        time: TimeSource::Column("1[s]".into()),
        ..ReadOptions::default()
    };
    for file in ["plain.npy", "plain_fortran.npy"] {
        let table = read(
            &golden_path(file),
            &[req("3", Quantity::Any), req("2", Quantity::Any)],
            &options,
        )
        .unwrap();
        assert!(same(&table.times_s(), &floats(&cols[0])), "{file}");
        assert!(same(&table.columns[0].values, &floats(&cols[2])), "{file}");
        assert!(same(&table.columns[1].values, &floats(&cols[1])), "{file}");
        assert_eq!(table.sample_rate_hz, 200.0);
    }
    let options = ReadOptions {
        time: TimeSource::RateOnly,
        rate_hz: Some(200.0),
        ..ReadOptions::default()
    };
    let table = read(
        &golden_path("big_endian.npy"),
        &[req("1", Quantity::Any)],
        &options,
    )
    .unwrap();
    assert!(same(&table.columns[0].values, &floats(&cols[1])));
    // A plain array has no time column: it needs one named or a rate, as a header-less CSV.
    let err = read(
        &golden_path("plain.npy"),
        &[req("2", Quantity::Any)],
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert!(err.contains("no time column"), "{err}");
}

#[test]
fn cut_and_damaged_copies_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, Vec<ColumnRequest>, ReadOptions); 4] = [
        (
            "units.parquet",
            vec![req("gyro_x", Quantity::AngularRate)],
            ReadOptions::default(),
        ),
        (
            "stamps.feather",
            vec![req("gyro", Quantity::AngularRate)],
            ReadOptions::default(),
        ),
        (
            "stamps.arrows",
            vec![req("gyro", Quantity::AngularRate)],
            ReadOptions::default(),
        ),
        (
            "structured.npy",
            vec![req("gyro_x", Quantity::AngularRate)],
            ReadOptions::default(),
        ),
    ];
    for (file, requests, options) in &cases {
        let intact = std::fs::read(golden_path(file)).unwrap();
        let copy = dir.path().join(format!("cut-{file}"));
        // Cut at every 7th byte (and just before the end), then flip bytes in the middle.
        let mut cuts: Vec<usize> = (8..intact.len()).step_by(7).collect();
        cuts.push(intact.len() - 1);
        for cut in cuts {
            std::fs::write(&copy, &intact[..cut]).unwrap();
            match read(&copy, requests, options) {
                Err(e) => assert!(
                    e.contains(&format!("cut-{file}")),
                    "{file} cut at {cut}: {e}"
                ),
                Ok(_) => panic!("{file} cut at {cut} of {} bytes was read", intact.len()),
            }
        }
        for at in (16..intact.len().saturating_sub(16)).step_by(97) {
            let mut damaged = intact.clone();
            damaged[at] ^= 0x5a;
            std::fs::write(&copy, &damaged).unwrap();
            // A flipped data byte may still decode (to other numbers); a damaged structure must
            // be an error naming the file, never a panic.
            if let Err(e) = read(&copy, requests, options) {
                assert!(
                    e.contains(&format!("cut-{file}")),
                    "{file} damaged at {at}: {e}"
                );
            }
        }
    }
}
