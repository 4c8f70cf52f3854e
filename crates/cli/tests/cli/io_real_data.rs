//! The real recordings of the datasets folder (`gyroaid_testkit::data`) read through column
//! maps, with the shapes and time defects their READMEs state (counted there independently,
//! with numpy/pandas). Each test prints a notice and passes when the datasets are absent.

use gyroaid::io::{
    ColumnRequest, GapPolicy, Input, IrregularPolicy, Quantity, ReadOptions, Table, TimeAxis,
    TimePolicy, TimeSource, read_table,
};
use gyroaid_testkit::data::data;
use gyroaid_testkit::oracle::mean;

fn req(spec: &str, q: Quantity) -> ColumnRequest {
    ColumnRequest::parse(spec, q).unwrap()
}

fn read(path: &std::path::Path, cols: &[ColumnRequest], options: &ReadOptions) -> Table {
    read_table(&Input::Path(path.to_path_buf()), cols, options).unwrap_or_else(|e| panic!("{e}"))
}

fn lenient() -> ReadOptions {
    ReadOptions {
        time_policy: TimePolicy {
            gaps: GapPolicy::Keep,
            irregular: IrregularPolicy::Accept,
            ..TimePolicy::default()
        },
        ..ReadOptions::default()
    }
}

fn xio_columns() -> Vec<ColumnRequest> {
    vec![
        req("Gyroscope X", Quantity::AngularRate),
        req("Gyroscope Y (deg/s)", Quantity::AngularRate),
        req("Gyroscope Z", Quantity::AngularRate),
        req("Accelerometer X", Quantity::Acceleration),
        req("Accelerometer Y", Quantity::Acceleration),
        req("Accelerometer Z", Quantity::Acceleration),
    ]
}

#[test]
fn xio_gait_walks_report_duplicates_and_gaps() {
    // README: rows, exact duplicate rows, gaps > 1.5 T, largest gap.
    for (file, rows, duplicates, gaps, max_gap_s) in [
        ("short_walk.csv", 16_539, 205, 165, 0.0126),
        ("long_walk.csv", 28_132, 252, 193, 0.0176),
    ] {
        let Some(path) = data(&format!("xio-ngimu-gait/{file}")) else {
            return;
        };
        // By default gaps are refused, naming the line of the first one.
        let err = read_table(
            &Input::Path(path.clone()),
            &xio_columns(),
            &ReadOptions::default(),
        )
        .unwrap_err();
        assert!(
            err.to_string().contains(&format!("{gaps} gaps in all")),
            "{err}"
        );
        assert_eq!(err.location().column, Some((1, "Time (s)".to_string())));

        let t = read(&path, &xio_columns(), &lenient());
        let r = &t.time_report;
        assert_eq!(r.rows_read, rows, "{file}");
        assert_eq!(r.duplicates, duplicates, "{file}");
        assert_eq!(r.gaps, gaps, "{file}");
        // README gives the longest step to 0.1 ms.
        assert!(
            (r.max_dt_s - max_gap_s).abs() < 1e-4,
            "{file}: {}",
            r.max_dt_s
        );
        assert_eq!(t.len(), rows - duplicates);
        assert_eq!(r.source, "Time (s)");
        // 400 Hz nominal; the median step is 2.51 ms (README), the rate of regular steps near it.
        assert!(
            (r.nominal_dt_s - 0.00251).abs() < 1e-5,
            "{}",
            r.nominal_dt_s
        );
        assert!(
            (t.sample_rate_hz - 398.0).abs() < 2.0,
            "{}",
            t.sample_rate_hz
        );
        // Units: deg/s → rad/s, g → m/s².
        assert_eq!(t.columns[0].unit.symbol(), "deg/s");
        assert_eq!(t.columns[3].unit.symbol(), "g");

        // Filling the gaps gives a time axis with no step above 1.5 T.
        let fill = ReadOptions {
            time_policy: TimePolicy {
                gaps: GapPolicy::Fill,
                irregular: IrregularPolicy::Accept,
                ..TimePolicy::default()
            },
            ..ReadOptions::default()
        };
        let t = read(&path, &xio_columns(), &fill);
        assert_eq!(
            t.len() as u64,
            (rows - duplicates) as u64 + t.time_report.missing_samples
        );
        let TimeAxis::Stamps(times) = &t.time else {
            panic!("stamps expected")
        };
        let max_step = times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
        assert!(max_step < 1.5 * t.time_report.nominal_dt_s, "{max_step}");
    }
}

#[test]
fn xio_gait_first_values_in_si() {
    let Some(path) = data("xio-ngimu-gait/short_walk.csv") else {
        return;
    };
    let t = read(&path, &xio_columns(), &lenient());
    // First row of the file: 0,-0.1428319,-0.7708032,-0.2320606,-0.4937814,0.2420433,0.8312204
    let deg = std::f64::consts::PI / 180.0;
    assert_eq!(t.columns[0].values[0], -0.1428319 * deg);
    assert_eq!(t.columns[3].values[0], -0.4937814 * 9.80665);
    assert_eq!(t.times_s()[0], 0.0);
}

#[test]
fn xio_fusion_example_has_irregular_steps_and_gaps() {
    let Some(path) = data("xio-fusion-example/sensor_data.csv") else {
        return;
    };
    // README: 13,514 rows, 427 steps of 7.56 ms (25 % short of the 10.08 ms median), 10 gaps
    // of 30.2 ms, no duplicates.
    let err = read_table(
        &Input::Path(path.clone()),
        &xio_columns(),
        &ReadOptions {
            time_policy: TimePolicy {
                gaps: GapPolicy::Keep,
                ..TimePolicy::default()
            },
            ..ReadOptions::default()
        },
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("427 irregular steps in all"),
        "{err}"
    );
    let t = read(&path, &xio_columns(), &lenient());
    let r = &t.time_report;
    assert_eq!(
        (r.rows_read, r.duplicates, r.gaps, r.irregular_steps),
        (13_514, 0, 10, 427)
    );
    assert!((r.nominal_dt_s - 0.01008).abs() < 1e-5);
}

#[test]
fn px4_sensor_combined_through_a_column_map() {
    let Some(path) = data("px4-ulog-sample/sample_sensor_combined_0.csv") else {
        return;
    };
    // `timestamp` is in µs and `gyro_rad[0]` in rad/s, neither says so in its header.
    let options = ReadOptions {
        time: TimeSource::Column("timestamp[us]".into()),
        ..lenient()
    };
    let cols = [
        req("gyro_rad[0][rad/s]", Quantity::AngularRate),
        req("gyro_rad[1][rad/s]", Quantity::AngularRate),
        req("gyro_rad[2][rad/s]", Quantity::AngularRate),
        req("accelerometer_m_s2[2][m/s^2]", Quantity::Acceleration),
    ];
    let t = read(&path, &cols, &options);
    let r = &t.time_report;
    // README: 17,070 samples, median dt 4.000 ms, 8 gaps longer than 6 ms, no non-monotonic
    // stamps, 68.879 s long.
    assert_eq!(t.len(), 17_070);
    assert_eq!((r.duplicates, r.gaps), (0, 8));
    assert!((r.nominal_dt_s - 0.004).abs() < 2e-6, "{}", r.nominal_dt_s);
    assert!((t.duration_s() - 68.879).abs() < 1e-3, "{}", t.duration_s());
    // First row: gyro_rad[0] = -0.0019249436 rad/s, accelerometer_m_s2[2] = -9.630395.
    assert_eq!(t.columns[0].values[0], -0.0019249436);
    assert_eq!(t.columns[3].values[0], -9.630395);
    assert_eq!(t.times_s()[0], 112.614307);
    // Static part (t ≥ 7.46 s from the start): gyro means (README) to 5e-5 rad/s.
    let t0 = t.times_s()[0];
    let times = t.times_s();
    for (axis, mean_ref) in [(0, -1.29e-3), (1, -2.13e-3), (2, -2.79e-3)] {
        let v: Vec<f64> = times
            .iter()
            .zip(&t.columns[axis].values)
            .filter(|(s, _)| **s - t0 >= 7.46)
            .map(|(_, v)| *v)
            .collect();
        assert_eq!(v.len(), 15_223);
        let mean = mean(&v);
        assert!((mean - mean_ref).abs() < 5e-5, "axis {axis}: {mean}");
    }
}

#[test]
fn mimu4444_array_columns_by_name_with_units_in_the_request() {
    let Some(path) = data("mimu4444-array/exp2_dynamic.csv") else {
        return;
    };
    let options = ReadOptions {
        time: TimeSource::Column("t_s[s]".into()),
        ..ReadOptions::default()
    };
    let mut cols = Vec::new();
    for i in 1..=8 {
        cols.push(req(&format!("gx{i}[rad/s]"), Quantity::AngularRate));
        cols.push(req(&format!("ax{i}"), Quantity::Acceleration));
    }
    // Strict time checks pass: every step is exactly 16 ms (README).
    let t = read(&path, &cols, &options);
    assert_eq!(t.len(), 7_346);
    assert!(!t.time_report.has_defects());
    assert!(
        (t.sample_rate_hz - 62.5).abs() < 1e-6,
        "{}",
        t.sample_rate_hz
    );
    assert_eq!(t.columns.len(), 16);
    // First row: ax1 = -0.2634 m/s², gx1 = -0.026606 rad/s.
    assert_eq!(t.values("ax1").unwrap()[0], -0.2634);
    assert_eq!(t.values("gx1").unwrap()[0], -0.026606);
}

#[test]
fn mimu4444_positions_with_padded_fields() {
    let Some(path) = data("mimu4444-array/IMU_positions.csv") else {
        return;
    };
    let options = ReadOptions {
        rate_hz: Some(1.0),
        ..ReadOptions::default()
    };
    let cols = [
        req("IMU 1", Quantity::Length),
        req("IMU 8", Quantity::Length),
    ];
    let t = read(&path, &cols, &options);
    assert_eq!(t.values("IMU 1").unwrap(), &[-0.00945, 0.00945, 0.001]);
    assert_eq!(t.values("IMU 8").unwrap(), &[0.00945, -0.00945, -0.001]);
}

#[test]
fn adis16405_has_no_time_column_and_reads_at_the_stated_rate() {
    let Some(path) = data("adis16405-static/adis16405_imu1_gyro_dps.csv") else {
        return;
    };
    let cols = [
        req("gyro_x_dps[deg/s]", Quantity::AngularRate),
        req("gyro_y_dps", Quantity::AngularRate),
        req("gyro_z_dps", Quantity::AngularRate),
    ];
    // Without a rate there is no time base.
    let err = read_table(&Input::Path(path.clone()), &cols, &ReadOptions::default()).unwrap_err();
    assert!(err.to_string().contains("no time column"), "{err}");
    let options = ReadOptions {
        rate_hz: Some(100.0),
        ..ReadOptions::default()
    };
    let t = read(&path, &cols, &options);
    assert_eq!(
        t.time,
        TimeAxis::Uniform {
            rate_hz: 100.0,
            samples: 1_000_000
        }
    );
    assert_eq!(t.duration_s(), 999_999.0 / 100.0);
    // README means (deg/s, 4 decimals): [0.4017, -0.4158, -0.2935].
    let deg = std::f64::consts::PI / 180.0;
    for (c, mean_deg) in t.columns.iter().zip([0.4017, -0.4158, -0.2935]) {
        let mean = mean(&c.values) / deg;
        assert!((mean - mean_deg).abs() < 6e-5, "{}: {mean}", c.name);
    }

    // The gzip 6-axis file: same gyro columns, plus the accelerometer in g.
    let Some(gz) = data("adis16405-static/adis16405_imu1_6axis.csv.gz") else {
        return;
    };
    let mut cols6 = cols.to_vec();
    cols6.push(req("accel_z_g[g]", Quantity::Acceleration));
    let t6 = read(&gz, &cols6, &options);
    assert_eq!(t6.len(), 1_000_000);
    for k in 0..3 {
        assert_eq!(t6.columns[k].values, t.columns[k].values);
    }
    let mean_g = t6.columns[3].values.iter().sum::<f64>() / 1e6 / 9.80665;
    assert!((mean_g - -1.01613).abs() < 6e-6, "{mean_g}");
}

#[test]
fn phase_dat_headerless_crlf_with_comments() {
    let Some(path) = data("allantools-stable32/phase_dat/PHASE.DAT") else {
        return;
    };
    let options = ReadOptions {
        has_header: false,
        rate_hz: Some(1.0),
        ..ReadOptions::default()
    };
    let t = read(&path, &[req("1", Quantity::Any)], &options);
    // README: 1001 points; first values from the file.
    assert_eq!(t.len(), 1001);
    let x = t.values("1").unwrap();
    assert_eq!(x[0], 0.0);
    assert_eq!(x[1], 8.511601033439709e-02);
    assert_eq!(x[2], -2.204754825860608e-01);
}
