//! Small ULog files written here: multi-instance topics, nested types, padding, damage.

use super::*;

/// A ULog writer for tests: header, definitions, then data.
struct Ulog {
    b: Vec<u8>,
}

impl Ulog {
    fn new() -> Ulog {
        let mut b = b"ULog\x01\x12\x35\x01".to_vec();
        b.extend_from_slice(&1_000u64.to_le_bytes());
        let mut u = Ulog { b };
        u.msg(b'B', &[0u8; 40]);
        u
    }
    fn msg(&mut self, kind: u8, body: &[u8]) -> &mut Ulog {
        self.b.extend_from_slice(&(body.len() as u16).to_le_bytes());
        self.b.push(kind);
        self.b.extend_from_slice(body);
        self
    }
    fn format(&mut self, f: &str) -> &mut Ulog {
        self.msg(b'F', f.as_bytes())
    }
    fn subscribe(&mut self, instance: u8, msg_id: u16, name: &str) -> &mut Ulog {
        let mut body = vec![instance];
        body.extend_from_slice(&msg_id.to_le_bytes());
        body.extend_from_slice(name.as_bytes());
        self.msg(b'A', &body)
    }
    fn data(&mut self, msg_id: u16, payload: &[u8]) -> &mut Ulog {
        let mut body = msg_id.to_le_bytes().to_vec();
        body.extend_from_slice(payload);
        self.msg(b'D', &body)
    }
}

/// `sensor_gyro` payload: timestamp (µs), x, y, z (rad/s), 4 padding bytes (not written).
fn gyro(t_us: u64, xyz: [f32; 3]) -> Vec<u8> {
    let mut p = t_us.to_le_bytes().to_vec();
    for v in xyz {
        p.extend_from_slice(&v.to_le_bytes());
    }
    p
}

/// `esc_status` payload: timestamp, two nested `esc_report { int32 rpm; uint8[4] _padding0 }`.
fn esc(t_us: u64, rpm: [i32; 2]) -> Vec<u8> {
    let mut p = t_us.to_le_bytes().to_vec();
    for r in rpm {
        p.extend_from_slice(&r.to_le_bytes());
        p.extend_from_slice(&[0; 4]);
    }
    p
}

/// The small log and the length of its header and definitions.
fn small_ulog_and_definitions() -> (Ulog, usize) {
    let mut u = Ulog::new();
    u.format("sensor_gyro:uint64_t timestamp;float x;float y;float z;uint8_t[4] _padding0;")
        .format("esc_report:int32_t rpm;uint8_t[4] _padding0;")
        .format("esc_status:uint64_t timestamp;esc_report[2] esc;")
        .msg(b'I', b"\x10char[3] sys_namePX4");
    let definitions = u.b.len();
    u.subscribe(0, 0, "sensor_gyro")
        .subscribe(1, 1, "sensor_gyro")
        .subscribe(0, 2, "esc_status");
    for k in 0..10u64 {
        let t = 2_000_000 + 1_000 * k;
        u.data(0, &gyro(t, [k as f32, 0.5, -1.0]))
            .data(1, &gyro(t + 10, [-(k as f32), 0.25, 2.0]))
            .data(2, &esc(t, [1000 + k as i32, -7]));
    }
    (u, definitions)
}

fn small_ulog() -> Ulog {
    small_ulog_and_definitions().0
}

#[test]
fn ulog_instances_nesting_and_padding() {
    let u = small_ulog();
    let log = open_bytes("small.ulg", &u.b).unwrap();
    let topics = log.topics(0).unwrap();
    let ids: Vec<String> = topics.iter().map(|t| t.id()).collect();
    assert_eq!(ids, ["esc_status", "sensor_gyro", "sensor_gyro:1"]);
    let names: Vec<&str> = topics[0].fields.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["timestamp", "esc[0].rpm", "esc[1].rpm"]);
    assert!(
        topics[1]
            .fields
            .iter()
            .all(|f| !f.name.starts_with("_padding"))
    );
    let g1 = log
        .read(&Request::fields(["x", "z"]).topic("sensor_gyro:1"))
        .unwrap();
    assert_eq!(g1.source, "small.ulg, topic sensor_gyro:1");
    assert_eq!(
        g1.columns[0].values,
        (0..10).map(|k| -(k as f64)).collect::<Vec<_>>()
    );
    assert_eq!(g1.columns[1].values, vec![2.0; 10]);
    assert_eq!(g1.columns[0].unit, Unit::Si("rad/s"));
    assert_eq!(g1.time_s[3], 2.003010);
    // Without a topic, instance 0 of the one message that has the fields.
    let g0 = log.read(&Request::fields(["y"])).unwrap();
    assert_eq!(g0.source, "small.ulg, topic sensor_gyro");
    let e = log.read(&Request::fields(["esc[0].rpm"])).unwrap();
    assert_eq!(e.columns[0].values[9], 1009.0);
    assert_eq!(e.columns[0].unit, Unit::NotRecorded);
    assert!(log.describe(10).contains("sys_name PX4"));
    let e = log
        .read(&Request::fields(["x"]).topic("sensor_gyro:2"))
        .unwrap_err();
    assert!(e.to_string().contains("sensor_gyro:1"), "{e}");
}

#[test]
fn ulog_damage_is_skipped_and_counted() {
    let mut u = small_ulog();
    let good = u.b.len();
    // A data message too short for its format, one for an unknown subscription, a message of
    // an unknown type (skipped as the specification asks), then a garbage header, resynced at
    // a sync marker.
    u.data(0, &[1, 2, 3])
        .data(9, &gyro(1, [0.0; 3]))
        .msg(b'Z', b"new message type")
        .msg(0, &[0xAB; 20]);
    u.msg(b'S', &[0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12]);
    u.data(0, &gyro(3_000_000, [9.0, 9.0, 9.0]));
    let log = open_bytes("damaged.ulg", &u.b).unwrap();
    let t = log
        .read(&Request::fields(["x"]).topic("sensor_gyro"))
        .unwrap();
    assert_eq!(t.time_s.len(), 11);
    assert_eq!(t.columns[0].values[10], 9.0);
    assert_eq!(t.skips.corrupt_records, 3, "{}", t.skips.summary());
    assert_eq!(t.skips.first_damage_at, Some(good as u64));
    assert!(t.skips.skipped_bytes > 20, "{}", t.skips.summary());
}

#[test]
fn ulog_truncated_anywhere_errors_or_keeps_the_head() {
    let (u, definitions) = small_ulog_and_definitions();
    let dir = tempfile::tempdir().unwrap();
    for cut in 0..u.b.len() {
        let p = dir.path().join("cut.ulg");
        std::fs::write(&p, &u.b[..cut]).unwrap();
        match gyroaid_logs::open(&p) {
            Ok(log) => {
                assert!(cut > definitions, "cut at {cut} opened");
                if let Ok(t) = log.read(&Request::fields(["x"]).topic("sensor_gyro")) {
                    assert!(t.time_s.len() <= 10);
                    assert_eq!(
                        t.columns[0].values,
                        (0..t.time_s.len()).map(|k| k as f64).collect::<Vec<_>>()
                    );
                    let cut_in_message = !t.skips.is_clean();
                    assert_eq!(cut_in_message, t.skips.truncated_at.is_some());
                }
            }
            Err(e) => {
                let msg = e.to_string();
                assert!(msg.contains("cut.ulg"), "{msg}");
                if cut > 0 && cut <= definitions {
                    assert!(
                        matches!(&e, Error::Truncated { offset, .. } if *offset == cut as u64),
                        "cut at {cut}: {msg}"
                    );
                }
            }
        }
    }
}
