//! Blackbox against orangebox 0.5.0's export, and several logs in one file.

use super::*;

/// The export starts at loop iteration 80640: orangebox lost the log's first intra frame
/// (iteration 80608) and the seven inter frames after it, because it does not know the
/// "logging resume" event that precedes them, and emitted seven junk frames in their place,
/// which the export's README says were dropped. We decode those eight frames; the comparison
/// starts where the export does.
const EXPORT_FIRST_ITERATION: f64 = 80640.0;

#[test]
fn blackbox_main_frames_equal_the_orangebox_export() {
    let (Some(bbl), Some(export)) = (shared(BBL), shared(BBL_CSV)) else {
        return;
    };
    let (header, rows) = csv(&export);
    let log = gyroaid_logs::open(&bbl).unwrap();
    assert_eq!((log.format(), log.log_count()), (Format::Blackbox, 1));
    let mut request = Request::default().scaling(Scaling::AsLogged);
    request.fields = header.clone();
    let t = log.read(&request).unwrap();
    assert!(t.skips.is_clean(), "{}", t.skips.summary());
    let iter = column(&t, "loopIteration");
    let first = iter
        .values
        .iter()
        .position(|&v| v == EXPORT_FIRST_ITERATION)
        .unwrap();
    assert_eq!(first, 8);
    let expected: Vec<f64> = (0..8).map(|k| 80608.0 + 4.0 * k as f64).collect();
    assert_eq!(&iter.values[..8], &expected[..]);
    assert_eq!(t.time_s.len() - first, rows.len());
    assert_eq!(rows.len(), 76_329);
    let mut slow_compared = 0;
    for (k, name) in header.iter().enumerate() {
        let col = column(&t, name);
        for (r, row) in rows.iter().enumerate() {
            let text = &row[k];
            // Slow-frame fields are empty in the export until orangebox's first slow frame
            // (it lost the log's first one with the first intra frame).
            if text.is_empty() {
                continue;
            }
            let theirs: i64 = text.parse().unwrap();
            // The README's correction of orangebox's unsigned wrap of rcCommand[3].
            assert_eq!(col.values[first + r], theirs as f64, "{name} row {r}");
            if k >= 30 {
                slow_compared += 1;
            }
        }
    }
    assert!(slow_compared > 5 * 70_000, "{slow_compared}");
    // Time is `time` in seconds, and the frames before the export are in sequence.
    let time = column(&t, "time");
    for (a, b) in t.time_s.iter().zip(&time.values) {
        assert_eq!(*a, b / 1e6);
    }
    assert!(t.time_s.windows(2).all(|w| w[1] > w[0]));
    assert!((t.time_s[first] - 33.911193).abs() < 1e-12);
}

#[test]
fn blackbox_si_units_apply_the_header_scales() {
    let Some(bbl) = shared(BBL) else { return };
    let log = gyroaid_logs::open(&bbl).unwrap();
    let fields = [
        "gyroADC[0..2]",
        "accSmooth",
        "throttle",
        "motor",
        "debug[0]",
    ];
    let si = log.read(&Request::fields(fields)).unwrap();
    let raw = log
        .read(&Request::fields(fields).scaling(Scaling::AsLogged))
        .unwrap();
    assert_eq!(si.source, format!("{}, log 0, topic main", bbl.display()));
    let names: Vec<&str> = si.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "gyroADC[0]",
            "gyroADC[1]",
            "gyroADC[2]",
            "accSmooth[0]",
            "accSmooth[1]",
            "accSmooth[2]",
            "rcCommand[3]",
            "motor[0]",
            "motor[1]",
            "motor[2]",
            "motor[3]",
            "debug[0]"
        ]
    );
    // gyro_scale 0x3f800000 = 1.0 deg/s per count; acc_1G 2048 counts per g.
    for k in 0..3 {
        assert_eq!(si.columns[k].unit, Unit::Si("rad/s"));
        assert_eq!(raw.columns[k].unit, Unit::Raw("deg/s".into()));
        for (a, b) in si.columns[k].values.iter().zip(&raw.columns[k].values) {
            assert_eq!(*a, b * (std::f64::consts::PI / 180.0));
        }
        let acc = &si.columns[3 + k];
        assert_eq!(acc.unit, Unit::Si("m/s^2"));
        for (a, b) in acc.values.iter().zip(&raw.columns[3 + k].values) {
            assert_eq!(*a, b * (9.80665 / 2048.0));
        }
    }
    // README: accelerometer mean [-0.006, 0.017, 1.03] g.
    let z = &si.columns[5].values;
    let mean_g = z.iter().sum::<f64>() / z.len() as f64 / 9.80665;
    assert!((mean_g - 1.03).abs() < 0.01, "{mean_g}");
    for c in &si.columns[6..] {
        assert!(matches!(c.unit, Unit::Raw(_)), "{}: {}", c.name, c.unit);
        assert_eq!(
            c.values,
            raw.columns
                .iter()
                .find(|r| r.name == c.name)
                .unwrap()
                .values
        );
    }
    assert!(
        si.columns[7].unit.label().contains("138-2047"),
        "{}",
        si.columns[7].unit
    );
    assert!(si.columns[11].unit.label().contains("debug_mode 8"));
    // README: throttle 1000-1454.
    let thr = &si.columns[6].values;
    let (lo, hi) = thr
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    assert_eq!((lo, hi), (1000.0, 1454.0));
}

#[test]
fn blackbox_description_and_missing_field() {
    let Some(bbl) = shared(BBL) else { return };
    let log = gyroaid_logs::open(&bbl).unwrap();
    let d = log.describe(5);
    assert!(d.contains("Betaflight 3.1.5"), "{d}");
    assert!(d.contains("76337 sample(s)"), "{d}");
    assert!(d.contains("gyroADC") || d.contains("and 30 more"), "{d}");
    let e = log.read(&Request::fields(["gyroUnfilt"])).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("example_smooth_tune.BBL") && msg.contains("gyroUnfilt"),
        "{msg}"
    );
    assert!(
        msg.contains("gyroADC[0] [rad/s]") && msg.contains("... and 11 more"),
        "{msg}"
    );
    let e = log.read(&Request::fields(["gyroADC"]).log(1)).unwrap_err();
    assert!(
        matches!(
            e,
            Error::NoSuchLog {
                index: 1,
                count: 1,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn several_blackbox_logs_in_one_file_are_selected_by_index() {
    let Some(bbl) = shared(BBL) else { return };
    let one = std::fs::read(&bbl).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two_flights.bfl");
    // Flash dumps put other bytes before, between and after logs.
    let mut two = b"\xFF\xFFmsp junk".to_vec();
    two.extend_from_slice(&one);
    two.extend_from_slice(&one[..one.len() / 2]);
    std::fs::write(&path, &two).unwrap();
    let log = gyroaid_logs::open(&path).unwrap();
    assert_eq!(log.log_count(), 2);
    let a = log.read(&Request::fields(["gyroADC[0]"]).log(0)).unwrap();
    let b = log.read(&Request::fields(["gyroADC[0]"]).log(1)).unwrap();
    assert!(a.skips.is_clean(), "{}", a.skips.summary());
    assert_eq!(a.time_s.len(), 76_337);
    // The second log is cut in half: its frames are the first ones of the first log.
    assert!(
        b.time_s.len() > 30_000 && b.time_s.len() < 40_000,
        "{}",
        b.time_s.len()
    );
    assert_eq!(
        b.columns[0].values[..],
        a.columns[0].values[..b.time_s.len()]
    );
    assert!(b.skips.truncated_at.is_some(), "{}", b.skips.summary());
    assert!(log.describe(3).contains("log 1:"));
}
