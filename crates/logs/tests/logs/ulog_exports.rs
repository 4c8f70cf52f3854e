//! PX4 ULog against pyulog 1.3.0's `ulog2csv` export of the same file.

use super::*;

#[test]
fn ulog_sensor_combined_equals_the_pyulog_export() {
    let (Some(ulg), Some(export)) = (shared(ULG), shared(ULG_CSV)) else {
        return;
    };
    let (header, rows) = csv(&export);
    let log = gyroaid_logs::open(&ulg).unwrap();
    assert_eq!(log.format(), Format::Ulog);
    let request = Request::default()
        .topic("sensor_combined")
        .scaling(Scaling::AsLogged);
    let mut with_ts = request.clone();
    with_ts.fields = header.clone();
    let t = log.read(&with_ts).unwrap();
    assert_eq!(t.time_s.len(), 17_070);
    assert_eq!(t.time_s.len(), rows.len());
    let info = log.topics(0).unwrap();
    let types: Vec<(String, String)> = info
        .iter()
        .find(|t| t.name == "sensor_combined")
        .unwrap()
        .fields
        .iter()
        .map(|f| (f.name.clone(), f.logged_type.clone()))
        .collect();
    for (k, name) in header.iter().enumerate() {
        let col = column(&t, name);
        let ty = &types.iter().find(|(n, _)| n == name).unwrap().1;
        for (r, row) in rows.iter().enumerate() {
            let text = &row[k];
            let ours = col.values[r];
            if ty == "float" {
                let theirs: f32 = text.parse().unwrap();
                assert_eq!(ours, theirs as f64, "{name} row {r}: {text}");
            } else {
                let theirs: i64 = text.parse().unwrap();
                assert_eq!(ours, theirs as f64, "{name} row {r}: {text}");
            }
        }
    }
    // Time is the timestamp in seconds.
    let ts = column(&t, "timestamp");
    for (a, b) in t.time_s.iter().zip(&ts.values) {
        assert_eq!(*a, b / 1e6);
    }
}

#[test]
fn ulog_si_units_and_conversions() {
    let Some(ulg) = shared(ULG) else { return };
    let log = gyroaid_logs::open(&ulg).unwrap();
    let fields = [
        "gyro_rad[0..2]",
        "magnetometer_ga",
        "accelerometer_m_s2[2]",
        "accelerometer_timestamp_relative",
    ];
    let si = log.read(&Request::fields(fields)).unwrap();
    let raw = log
        .read(&Request::fields(fields).scaling(Scaling::AsLogged))
        .unwrap();
    assert_eq!(
        si.source,
        format!("{}, topic sensor_combined", ulg.display())
    );
    let units: Vec<&str> = si.columns.iter().map(|c| c.unit.label()).collect();
    assert_eq!(
        units,
        ["rad/s", "rad/s", "rad/s", "T", "T", "T", "m/s^2", "s"]
    );
    assert_eq!(raw.columns[3].unit, Unit::Raw("gauss".into()));
    for (s, r) in si.columns.iter().zip(&raw.columns) {
        let factor = match s.unit.label() {
            "T" => 1e-4,
            _ => 1.0,
        };
        for (a, b) in s.values.iter().zip(&r.values) {
            let expected = if s.unit.label() == "s" {
                b / 1e6
            } else {
                b * factor
            };
            assert_eq!(*a, expected, "{}", s.name);
        }
    }
    // The README: |B| about 0.48 G, the static gyro mean a few mrad/s.
    let b: f64 = (3..6)
        .map(|k| si.columns[k].values[16_000].powi(2))
        .sum::<f64>()
        .sqrt();
    assert!((b - 0.48e-4).abs() < 0.03e-4, "|B| = {b} T");
}

#[test]
fn ulog_description_lists_topics_with_units_and_dropouts() {
    let Some(ulg) = shared(ULG) else { return };
    let log = gyroaid_logs::open(&ulg).unwrap();
    let d = log.describe(4);
    assert!(d.contains("PX4 ULog"), "{d}");
    assert!(d.contains("4 logger dropout(s)"), "{d}");
    // pyulog lists 15 topics with data; 4 shown, then the rest counted.
    assert!(d.contains("... and 11 more topic(s)"), "{d}");
    let topics = log.topics(0).unwrap();
    assert_eq!(topics.len(), 15);
    let sc = topics.iter().find(|t| t.name == "sensor_combined").unwrap();
    assert_eq!(sc.samples, 17_070);
    let (a, b) = sc.span_s.unwrap();
    // README: 17,070 samples over 68.879 s.
    assert!((b - a - 68.879).abs() < 0.001, "{a} {b}");
    let skips = log.skips(0).unwrap();
    assert_eq!(skips.corrupt_records, 0);
    assert_eq!(skips.dropouts, 4);
}

#[test]
fn missing_ulog_field_names_the_file_and_lists_fields() {
    let Some(ulg) = shared(ULG) else { return };
    let log = gyroaid_logs::open(&ulg).unwrap();
    let e = log
        .read(&Request::fields(["gyro[0]"]).topic("sensor_combined"))
        .unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::NoSuchField { .. }), "{msg}");
    assert!(
        msg.contains("sample.ulg") && msg.contains("\"gyro[0]\""),
        "{msg}"
    );
    assert!(msg.contains("gyro_rad[0] [rad/s]"), "{msg}");
    let e = log
        .read(&Request::fields(["x"]).topic("sensor_gyro"))
        .unwrap_err();
    assert!(matches!(e, Error::NoSuchTopic { .. }), "{e}");
    assert!(e.to_string().contains("sensor_combined"), "{e}");
    // A range past the array's end names the first element that is missing.
    let e = log.read(&Request::fields(["gyro_rad[0..3]"])).unwrap_err();
    assert!(e.to_string().contains("gyro_rad[0..3]"), "{e}");
    // q[0] is in two topics of this log (vehicle_attitude, control_state).
    let e = log.read(&Request::fields(["q[0]"])).unwrap_err();
    assert!(e.to_string().contains("several topics"), "{e}");
}
