//! Damaged copies of the shipped logs: skipped and counted, never misread, never a panic.

use super::*;

#[test]
fn blackbox_corruption_is_skipped_never_misread() {
    let Some(bbl) = shared(BBL) else { return };
    let intact = std::fs::read(&bbl).unwrap();
    let fields = ["loopIteration", "gyroADC", "motor"];
    let reference = open_bytes("intact.bbl", &intact)
        .unwrap()
        .read(&Request::fields(fields).scaling(Scaling::AsLogged))
        .unwrap();
    let by_iteration: std::collections::HashMap<i64, usize> = reference.columns[0]
        .values
        .iter()
        .enumerate()
        .map(|(k, &v)| (v as i64, k))
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng(15);
    let mut wrong = 0usize;
    for trial in 0..20 {
        let mut b = intact.clone();
        // Damage the kind blackbox logs suffer: a run of bytes lost or overwritten.
        for _ in 0..5 {
            let at = 3000 + rng.below(b.len() - 4000);
            let n = 1 + rng.below(40);
            if trial % 2 == 0 {
                b.drain(at..at + n);
            } else {
                for x in &mut b[at..at + n] {
                    *x = rng.next() as u8;
                }
            }
        }
        let p = dir.path().join(format!("damaged{trial}.bbl"));
        std::fs::write(&p, &b).unwrap();
        let t = gyroaid_logs::open(&p)
            .unwrap()
            .read(&Request::fields(fields).scaling(Scaling::AsLogged))
            .unwrap();
        assert!(
            t.skips.corrupt_records >= 1,
            "trial {trial}: {}",
            t.skips.summary()
        );
        // Five damaged spots cost at most a few I-intervals of frames each.
        assert!(t.time_s.len() > 75_000, "trial {trial}: {}", t.time_s.len());
        for r in 0..t.time_s.len() {
            let it = t.columns[0].values[r] as i64;
            let same = by_iteration.get(&it).is_some_and(|&k| {
                t.columns
                    .iter()
                    .zip(&reference.columns)
                    .all(|(a, b)| a.values[r] == b.values[k])
            });
            wrong += usize::from(!same);
        }
    }
    // A damaged frame can pass the format's only check (the next byte starts a frame) by
    // chance; blackbox-tools accepts the same. Over 20 damaged copies that is rare.
    assert!(
        wrong <= 20,
        "{wrong} frames decoded to values not in the intact log"
    );
}

#[test]
fn blackbox_truncated_copies_error_or_keep_the_head() {
    let Some(bbl) = shared(BBL) else { return };
    let intact = std::fs::read(&bbl).unwrap();
    let header_end = 2515;
    let dir = tempfile::tempdir().unwrap();
    let mut rng = Rng(7);
    let cuts: Vec<usize> = (0..header_end)
        .step_by(97)
        .chain((0..30).map(|_| header_end + rng.below(intact.len() - header_end)))
        .collect();
    for cut in cuts {
        let p = dir.path().join("cut.bbl");
        std::fs::write(&p, &intact[..cut]).unwrap();
        match gyroaid_logs::open(&p) {
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains("cut.bbl"), "{msg}");
                assert!(cut < header_end, "cut at {cut}: {msg}");
                if cut >= 61 {
                    assert!(
                        matches!(&e, Error::Truncated { offset, .. } if *offset == cut as u64),
                        "cut at {cut}: {msg}"
                    );
                }
            }
            Ok(log) => {
                assert!(cut >= header_end, "cut at {cut} opened");
                match log.read(&Request::fields(["gyroADC[0]"])) {
                    Ok(t) => {
                        assert!(t.skips.truncated_at.is_some() || t.skips.is_clean());
                        assert!(t.time_s.len() <= 76_337);
                    }
                    Err(e) => assert!(matches!(e, Error::NoSamples { .. }), "{e}"),
                }
            }
        }
    }
}

#[test]
fn ulog_corrupted_copies_never_panic_and_count_damage() {
    let Some(ulg) = shared(ULG) else { return };
    let intact = std::fs::read(&ulg).unwrap();
    let reference = open_bytes("intact.ulg", &intact)
        .unwrap()
        .read(&Request::fields(["gyro_rad[0]"]))
        .unwrap();
    let by_time: std::collections::HashMap<u64, u64> = reference
        .time_s
        .iter()
        .zip(&reference.columns[0].values)
        .map(|(t, v)| (t.to_bits(), v.to_bits()))
        .collect();
    let mut rng = Rng(3);
    let mut damaged_copies_with_counts = 0;
    for trial in 0..20 {
        let mut b = intact.clone();
        for _ in 0..5 {
            let at = 40_000 + rng.below(b.len() - 41_000);
            for x in &mut b[at..at + 1 + rng.below(30)] {
                *x = rng.next() as u8;
            }
        }
        let log = open_bytes("damaged.ulg", &b).unwrap();
        let t = log.read(&Request::fields(["gyro_rad[0]"])).unwrap();
        // Damage inside a payload is invisible (ULog has no checksum); damage to a message
        // header is counted.
        damaged_copies_with_counts += usize::from(t.skips.corrupt_records > 0);
        assert!(
            t.time_s.len() > 16_000 && t.time_s.len() <= 17_070 + 5,
            "{}",
            t.time_s.len()
        );
        // Samples that survive keep their values (matched by timestamp); the few that a
        // damaged byte hit inside a message's payload (ULog has no checksum) are the exception.
        let matched = t
            .time_s
            .iter()
            .zip(&t.columns[0].values)
            .filter(|(ts, v)| by_time.get(&ts.to_bits()) == Some(&v.to_bits()))
            .count();
        assert!(
            matched + 10 >= t.time_s.len(),
            "trial {trial}: {matched} of {}",
            t.time_s.len()
        );
    }
    assert!(
        damaged_copies_with_counts >= 10,
        "{damaged_copies_with_counts}"
    );
    // A cut in the header or definitions names the offset; in the data it is counted.
    let e = open_bytes("cut.ulg", &intact[..10]).unwrap_err();
    assert!(
        e.to_string().contains("cut.ulg: truncated at byte 10"),
        "{e}"
    );
    let e = open_bytes("cut.ulg", &intact[..5000]).unwrap_err();
    assert!(e.to_string().contains("truncated at byte 5000"), "{e}");
    let log = open_bytes("cut.ulg", &intact[..2_000_001]).unwrap();
    let t = log.read(&Request::fields(["gyro_rad[0]"])).unwrap();
    assert!(t.time_s.len() < 17_070);
    assert_eq!(
        t.columns[0].values[..],
        reference.columns[0].values[..t.time_s.len()]
    );
}

#[test]
fn garbage_after_a_blackbox_header_is_an_error_naming_the_offset() {
    let Some(bbl) = shared(BBL) else { return };
    let intact = std::fs::read(&bbl).unwrap();
    let mut b = intact[..2515].to_vec();
    let mut rng = Rng(11);
    b.extend((0..5000).map(|_| (rng.next() % 64) as u8 + 0x80));
    let log = open_bytes("garbage.bbl", &b).unwrap();
    let e = log.read(&Request::fields(["gyroADC[0]"])).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::NoSamples { .. }), "{msg}");
    assert!(
        msg.contains("garbage.bbl") && msg.contains("the first at byte 2515"),
        "{msg}"
    );
}
