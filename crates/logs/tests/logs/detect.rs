//! The format comes from the content, not the file name.

use super::*;

#[test]
fn format_comes_from_content_not_the_name() {
    let dir = tempfile::tempdir().unwrap();
    if let Some(ulg) = shared(ULG) {
        let p = dir.path().join("looks_like.csv");
        std::fs::copy(ulg, &p).unwrap();
        assert_eq!(gyroaid_logs::open(&p).unwrap().format(), Format::Ulog);
    }
    if let Some(bbl) = shared(BBL) {
        let p = dir.path().join("flight.ulg");
        std::fs::copy(bbl, &p).unwrap();
        assert_eq!(gyroaid_logs::open(&p).unwrap().format(), Format::Blackbox);
    }
    assert_eq!(gyroaid_logs::detect(b"time,gyro_x\n0,1\n"), None);
    assert_eq!(
        gyroaid_logs::detect(b"ULog\x01\x12\x35\x01"),
        Some(Format::Ulog)
    );
    let p = dir.path().join("data.ulg");
    std::fs::write(&p, b"time,gyro_x\n0,1\n").unwrap();
    let e = gyroaid_logs::open(&p).unwrap_err();
    assert!(matches!(e, Error::UnknownFormat { .. }), "{e}");
    assert!(
        e.to_string().contains("data.ulg") && e.to_string().contains("time,gyro_x"),
        "{e}"
    );
    let p = dir.path().join("empty.bbl");
    std::fs::write(&p, b"").unwrap();
    assert!(
        gyroaid_logs::open(&p)
            .unwrap_err()
            .to_string()
            .contains("empty")
    );
    let e = gyroaid_logs::open(dir.path().join("absent.ulg")).unwrap_err();
    assert!(
        matches!(e, Error::Io { .. }) && e.to_string().contains("absent.ulg"),
        "{e}"
    );
}
