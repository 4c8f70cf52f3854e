//! Every file of the bad-input corpus (`tests/data/bad`) read through the public reader, with
//! the exact message (file, line, column) checked; the good files read with the right shapes,
//! SI values and time reports. The expected values are written by hand from the files.

use gyroaid::io::{
    ColumnRequest, DuplicatePolicy, GapPolicy, Input, InputError, IrregularPolicy, Quantity,
    ReadOptions, Table, TimeAxis, TimePolicy, TimeSource, read_table,
};
use std::f64::consts::PI;

/// The columns of the corpus files: a rate and an acceleration.
fn standard() -> Vec<ColumnRequest> {
    vec![
        ColumnRequest::parse("gyro_x", Quantity::AngularRate).unwrap(),
        ColumnRequest::parse("acc_1[m/s^2]", Quantity::Acceleration).unwrap(),
    ]
}

fn read_with(
    path: &str,
    columns: &[ColumnRequest],
    options: &ReadOptions,
) -> Result<Table, InputError> {
    // Integration tests run in the package folder, so this relative path is what messages show.
    read_table(&Input::from_arg(path), columns, options)
}

fn bad(name: &str) -> String {
    let path = format!("tests/data/bad/{name}");
    match read_with(&path, &standard(), &ReadOptions::default()) {
        Ok(t) => panic!("{name} was accepted: {} rows", t.len()),
        Err(e) => e.to_string(),
    }
}

fn bad_with(name: &str, options: &ReadOptions) -> InputError {
    let path = format!("tests/data/bad/{name}");
    read_with(&path, &standard(), options).expect_err(name)
}

const D: &str = "tests/data/bad/";

#[test]
fn missing_column_lists_the_columns() {
    let path = format!("{D}missing_column.csv");
    let err = read_with(
        &path,
        &[ColumnRequest::parse("gyro_y", Quantity::AngularRate).unwrap()],
        &ReadOptions::default(),
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "{D}missing_column.csv:1: no column named \"gyro_y\"; the columns are \"t[s]\", \"gyro_x[deg/s]\", \"acc_1[m/s^2]\""
        )
    );
    assert_eq!(err.location().line, 1);
}

#[test]
fn non_numeric_cell_names_line_and_column() {
    assert_eq!(
        bad("non_numeric.csv"),
        format!("{D}non_numeric.csv:4:2 (gyro_x[deg/s]): expected a number, found \"abc\"")
    );
}

#[test]
fn nan_inf_and_empty_cells_are_refused_where_not_allowed() {
    assert_eq!(
        bad("nan_cell.csv"),
        format!(
            "{D}nan_cell.csv:3:2 (gyro_x[deg/s]): expected a finite number, found \"NaN\" (missing or non-finite values are not allowed in this column)"
        )
    );
    assert!(bad("inf_cell.csv").starts_with(&format!(
        "{D}inf_cell.csv:4:3 (acc_1[m/s^2]): expected a finite number, found \"-inf\""
    )));
    assert!(bad("empty_cell.csv").starts_with(&format!(
        "{D}empty_cell.csv:3:2 (gyro_x[deg/s]): expected a finite number, found \"\""
    )));
}

#[test]
fn time_stamp_defects_are_located() {
    assert_eq!(
        bad("duplicate_time.csv"),
        format!(
            "{D}duplicate_time.csv:4:1 (t[s]): duplicated time stamp 0.01 s with values that differ from the previous row"
        )
    );
    assert_eq!(
        bad("decreasing_time.csv"),
        format!(
            "{D}decreasing_time.csv:5:1 (t[s]): time goes backwards: expected a time after 0.02 s, found 0.015 s"
        )
    );
    let gap = bad("gap.csv");
    assert!(
        gap.starts_with(&format!(
            "{D}gap.csv:12:1 (t[s]): gap in the time stamps: expected a step of 0.01 s,"
        )),
        "{gap}"
    );
    assert!(
        gap.contains("found 0.04 s after 0.09 s (about 3 missing samples); 1 gaps in all"),
        "{gap}"
    );
    let irregular = bad("irregular.csv");
    assert!(
        irregular.starts_with(&format!(
            "{D}irregular.csv:8:1 (t[s]): irregular sample rate: expected a step of 0.01"
        )),
        "{irregular}"
    );
    assert!(irregular.contains("± 10%, found 0.007"), "{irregular}");
}

#[test]
fn duplicated_rows_can_be_refused() {
    let options = ReadOptions {
        time_policy: TimePolicy {
            duplicates: DuplicatePolicy::Refuse,
            gaps: GapPolicy::Keep,
            ..TimePolicy::default()
        },
        ..ReadOptions::default()
    };
    let err = read_with(
        "tests/data/good/duplicates_and_gap.csv",
        &standard(),
        &options,
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "tests/data/good/duplicates_and_gap.csv:5:1 (t[s]): duplicated time stamp 0.02 s (a duplicated row; duplicates are refused by the options)"
    );
}

#[test]
fn structural_defects_are_located() {
    assert_eq!(
        bad("truncated_last_line.csv"),
        format!(
            "{D}truncated_last_line.csv:6: the last line is truncated: expected 3 fields, found 2 and no line end"
        )
    );
    assert_eq!(
        bad("extra_field.csv"),
        format!("{D}extra_field.csv:3: expected 3 fields as in the header, found 4")
    );
    assert_eq!(
        bad("missing_field.csv"),
        format!("{D}missing_field.csv:3: expected 3 fields as in the header, found 2")
    );
    assert_eq!(
        bad("semicolons.csv"),
        format!(
            "{D}semicolons.csv:1: expected fields separated by ',', but the line is one field containing ';'; the file looks semicolon-separated (choose the delimiter ';')"
        )
    );
    assert!(bad("semicolon_rows.csv").starts_with(&format!(
        "{D}semicolon_rows.csv:3: expected fields separated by ','"
    )));
    assert_eq!(
        bad("not_utf8_header.csv"),
        format!(
            "{D}not_utf8_header.csv:1:3 (acc_\\xFF[m/s^2]): expected UTF-8 text, found the bytes acc_\\xFF[m/s^2]"
        )
    );
    assert_eq!(
        bad("not_utf8_cell.csv"),
        format!(
            "{D}not_utf8_cell.csv:3:2 (gyro_x[deg/s]): expected UTF-8 text, found the bytes 0.\\xE95"
        )
    );
    assert_eq!(
        bad("empty.csv"),
        format!("{D}empty.csv: the file is empty (expected a header row, then data rows)")
    );
    assert_eq!(
        bad("header_only.csv"),
        format!("{D}header_only.csv:1: the file has a header but no data rows")
    );
}

#[test]
fn unit_and_time_base_problems_are_located() {
    assert!(bad("unknown_unit.csv").starts_with(&format!(
        "{D}unknown_unit.csv:1:2 (gyro_x[deg/sec]): unknown unit [deg/sec] (known: s ms"
    )));
    assert_eq!(
        bad("wrong_unit.csv"),
        format!(
            "{D}wrong_unit.csv:1:2 (gyro_x[g]): expected an angular rate (e.g. [rad/s]), found the unit [g]"
        )
    );
    assert_eq!(
        bad("no_time.csv"),
        format!(
            "{D}no_time.csv:1: no time column (looked for t, time) and no sample rate given; name the time column or give the rate (--time COLUMN or --rate HZ)"
        )
    );
}

#[test]
fn line_numbers_count_comments_blank_lines_and_crlf() {
    assert_eq!(
        bad("comments_crlf_bad.csv"),
        format!("{D}comments_crlf_bad.csv:8:2 (gyro_x[deg/s]): expected a number, found \"x1\"")
    );
}

#[test]
fn input_that_cannot_be_opened_is_an_input_error() {
    let err = bad("does_not_exist.csv");
    assert!(
        err.starts_with(&format!("{D}does_not_exist.csv: cannot read: ")),
        "{err}"
    );
}

// ---- good files ----

fn good(name: &str, columns: &[ColumnRequest], options: &ReadOptions) -> Table {
    read_with(&format!("tests/data/good/{name}"), columns, options)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn basic_file_reads_in_si_units() {
    let t = good("basic.csv", &standard(), &ReadOptions::default());
    assert_eq!(t.len(), 4);
    assert_eq!(t.columns.len(), 2);
    // deg → rad by the exact factor π/180; m/s² unchanged.
    assert_eq!(t.values("gyro_x").unwrap(), &[0.0, PI / 2.0, PI, -PI / 4.0]);
    assert_eq!(t.values("acc_1").unwrap(), &[9.8, -9.80665, 0.0, 1e-3]);
    assert_eq!(t.time, TimeAxis::Stamps(vec![0.0, 0.01, 0.02, 0.03]));
    assert!((t.sample_rate_hz - 100.0).abs() < 1e-9);
    assert!(!t.time_report.has_defects());
    assert_eq!(t.time_report.source, "t[s]");
}

#[test]
fn units_convert_and_unitless_columns_take_the_defaults() {
    let cols = [
        ColumnRequest::parse("w", Quantity::AngularRate).unwrap(),
        ColumnRequest::parse("a", Quantity::Acceleration).unwrap(),
        ColumnRequest::parse("b", Quantity::Acceleration).unwrap(),
        // Unitless rate: deg/s by default (docs/design.md §4).
        ColumnRequest::parse("c", Quantity::AngularRate).unwrap(),
        ColumnRequest::parse("d[dps]", Quantity::Any).unwrap(),
        // The same column twice, once with the unit in the request.
        ColumnRequest::parse("w[rad/s]", Quantity::Any).unwrap(),
    ];
    let t = good("units.csv", &cols, &ReadOptions::default());
    let g = 9.80665;
    assert_eq!(t.values("w").unwrap(), &[0.1, 0.2, 0.3]);
    assert_eq!(t.values("a").unwrap(), &[g, -g, 0.5 * g]);
    let b = t.values("b").unwrap();
    assert_eq!(b, &[1000.0 * (g * 1e-3), -500.0 * (g * 1e-3), 0.0]);
    let c = t.values("c").unwrap();
    let deg = PI / 180.0;
    assert_eq!(c, &[5.0 * deg, 6.0 * deg, 7.0 * deg]);
    assert_eq!(t.values("d").unwrap(), &[PI, PI / 2.0, 0.0]);
    assert_eq!(t.columns[4].quantity, Quantity::AngularRate);
    assert_eq!(t.columns[5].values, t.columns[0].values);
    // time[ms] found automatically and converted.
    assert_eq!(t.time, TimeAxis::Stamps(vec![0.0, 0.01, 0.02]));
}

#[test]
fn comments_blank_lines_crlf_spaces_and_no_final_newline() {
    let t = good("comments_crlf.csv", &standard(), &ReadOptions::default());
    assert_eq!(t.len(), 4);
    assert_eq!(t.values("acc_1").unwrap(), &[9.8; 4]);
    let deg = PI / 180.0;
    assert_eq!(
        t.values("gyro_x").unwrap(),
        &[0.0, 0.5 * deg, 1.0 * deg, 1.5 * deg]
    );
}

#[test]
fn gzip_and_tab_and_headerless_files() {
    let t = good("rows50.csv.gz", &standard(), &ReadOptions::default());
    assert_eq!(t.len(), 50);
    assert_eq!(t.values("gyro_x").unwrap()[49], 24.5 * PI / 180.0);

    let tabs = ReadOptions {
        delimiter: b'\t',
        ..ReadOptions::default()
    };
    assert_eq!(good("tabs.tsv", &standard(), &tabs).len(), 2);

    // Like PHASE.DAT: comments, CRLF, no header, one column named "1", a stated rate.
    let options = ReadOptions {
        has_header: false,
        rate_hz: Some(1.0),
        ..ReadOptions::default()
    };
    let t = good(
        "no_header.dat",
        &[ColumnRequest::parse("1", Quantity::Any).unwrap()],
        &options,
    );
    assert_eq!(t.values("1").unwrap(), &[0.0, 0.15, -2.25]);
    assert_eq!(
        t.time,
        TimeAxis::Uniform {
            rate_hz: 1.0,
            samples: 3
        }
    );
}

#[test]
fn duplicates_dropped_and_gaps_filled_or_kept() {
    let fill = ReadOptions {
        time_policy: TimePolicy {
            gaps: GapPolicy::Fill,
            ..TimePolicy::default()
        },
        ..ReadOptions::default()
    };
    let t = good("duplicates_and_gap.csv", &standard(), &fill);
    // Stamps 0,1,2,2,3,4,4,4,5,9,10,11 (×10 ms): 3 duplicates, one gap of 3 samples.
    let r = &t.time_report;
    assert_eq!(
        (r.rows_read, r.duplicates, r.gaps, r.missing_samples),
        (12, 3, 1, 3)
    );
    assert_eq!(r.first_duplicate_line, Some(5));
    assert_eq!(r.first_gaps[0].line, 11);
    assert_eq!(t.len(), 12);
    let gyro = t.values("gyro_x").unwrap();
    assert!(gyro[6..9].iter().all(|v| v.is_nan()));
    assert_eq!(gyro[9], 4.5 * PI / 180.0);

    let keep = ReadOptions {
        time_policy: TimePolicy {
            gaps: GapPolicy::Keep,
            ..TimePolicy::default()
        },
        ..ReadOptions::default()
    };
    let t = good("duplicates_and_gap.csv", &standard(), &keep);
    assert_eq!(t.len(), 9);
}

#[test]
fn non_finite_cells_where_allowed_read_as_nan_and_inf() {
    let cols = [ColumnRequest::parse("gyro_x", Quantity::AngularRate)
        .unwrap()
        .allow_non_finite()];
    let t = good("non_finite_allowed.csv", &cols, &ReadOptions::default());
    let v = t.values("gyro_x").unwrap();
    assert!(v[1].is_nan() && v[2].is_nan() && v[3] == f64::INFINITY);
}

#[test]
fn rate_only_ignores_a_time_column_and_bad_options_are_refused() {
    let options = ReadOptions {
        time: TimeSource::RateOnly,
        rate_hz: Some(50.0),
        ..ReadOptions::default()
    };
    let t = good("basic.csv", &standard(), &options);
    assert_eq!(
        t.time,
        TimeAxis::Uniform {
            rate_hz: 50.0,
            samples: 4
        }
    );
    assert_eq!(t.duration_s(), 3.0 / 50.0);

    let options = ReadOptions {
        rate_hz: Some(-1.0),
        ..ReadOptions::default()
    };
    let err = bad_with("gap.csv", &options).to_string();
    assert_eq!(
        err,
        format!("{D}gap.csv: the sample rate must be a positive number of Hz, found -1")
    );

    let accept = ReadOptions {
        time_policy: TimePolicy {
            irregular: IrregularPolicy::Accept,
            ..TimePolicy::default()
        },
        ..ReadOptions::default()
    };
    let t = read_with(&format!("{D}irregular.csv"), &standard(), &accept).unwrap();
    assert_eq!(t.time_report.irregular_steps, 1);
    assert_eq!(t.time_report.first_irregular_line, Some(8));
}

/// A file of several read blocks (16 MiB each) and many parallel chunks, with comment and blank
/// lines sprinkled in: values land in the right rows, and an error in the last block names its
/// line. Expected values are the row numbers written into the file.
#[test]
fn large_file_rows_and_line_numbers_across_blocks_and_chunks() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.csv");
    let rows = 1_200_000usize;
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    writeln!(f, "t[s],i,pad").unwrap();
    let mut line = 1u64;
    let mut extra_lines = 0u64;
    let mut bad_line = 0;
    for i in 0..rows {
        if i % 99_991 == 7 {
            writeln!(f, "# comment before row {i}").unwrap();
            writeln!(f).unwrap();
            line += 2;
            extra_lines += 2;
        }
        line += 1;
        if i == rows - 3 {
            bad_line = line;
            writeln!(f, "{},oops,{}", i as f64 * 0.001, "x".repeat(20)).unwrap();
        } else {
            writeln!(f, "{},{i},{}", i as f64 * 0.001, "x".repeat(20)).unwrap();
        }
    }
    drop(f);
    assert!(
        std::fs::metadata(&path).unwrap().len() > 40 << 20,
        "more than two blocks"
    );
    let cols = [ColumnRequest::parse("i", Quantity::Any).unwrap()];
    let err = read_table(&Input::Path(path.clone()), &cols, &ReadOptions::default()).unwrap_err();
    assert_eq!(err.location().line, bad_line, "{err}");
    assert_eq!(err.location().column, Some((2, "i".to_string())));

    // The same file with the bad cell allowed... is still not a number: rewrite it good.
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace(",oops,", &format!(",{},", rows - 3));
    std::fs::write(&path, text).unwrap();
    let t = read_table(&Input::Path(path), &cols, &ReadOptions::default()).unwrap();
    assert_eq!(t.len(), rows);
    let i = t.values("i").unwrap();
    assert!(i.iter().enumerate().all(|(k, &v)| v == k as f64));
    assert!(extra_lines > 20);
    assert!((t.sample_rate_hz - 1000.0).abs() < 1e-6);
}
