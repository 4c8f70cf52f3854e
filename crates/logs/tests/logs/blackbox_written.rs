//! A Betaflight 4 style log written here from the format document, read back value for value.

use super::*;

/// Blackbox encodings, written from the "Blackbox logging internals" document.
#[derive(Default)]
struct Bb {
    b: Vec<u8>,
}

impl Bb {
    fn uvb(&mut self, mut v: u32) {
        while v > 127 {
            self.b.push((v as u8) | 0x80);
            v >>= 7;
        }
        self.b.push(v as u8);
    }
    fn svb(&mut self, v: i32) {
        self.uvb(((v << 1) ^ (v >> 31)) as u32);
    }
    fn tag2_3s32(&mut self, v: [i32; 3]) {
        let fits = |bits: u32| {
            v.iter()
                .all(|&x| x >= -(1 << (bits - 1)) && x < 1 << (bits - 1))
        };
        let m = |x: i32, bits: u32| (x as u32 & ((1 << bits) - 1)) as u8;
        if fits(2) {
            self.b
                .push((m(v[0], 2) << 4) | (m(v[1], 2) << 2) | m(v[2], 2));
        } else if fits(4) {
            self.b.push(0x40 | m(v[0], 4));
            self.b.push((m(v[1], 4) << 4) | m(v[2], 4));
        } else if fits(6) {
            self.b.extend([0x80 | m(v[0], 6), m(v[1], 6), m(v[2], 6)]);
        } else {
            let width = |x: i32| match x {
                -128..=127 => 1,
                -32768..=32767 => 2,
                -8_388_608..=8_388_607 => 3,
                _ => 4,
            };
            let w: Vec<usize> = v.iter().map(|&x| width(x)).collect();
            self.b
                .push(0xC0 | ((w[2] - 1) << 4 | (w[1] - 1) << 2 | (w[0] - 1)) as u8);
            for (x, n) in v.iter().zip(w) {
                self.b.extend_from_slice(&x.to_le_bytes()[..n]);
            }
        }
    }
    fn tag8_4s16(&mut self, v: [i32; 4]) {
        let mut tags = 0u8;
        let mut nibbles: Vec<u8> = Vec::new();
        for (i, &x) in v.iter().enumerate() {
            let (tag, n) = match x {
                0 => (0, 0),
                -8..=7 => (1, 1),
                -128..=127 => (2, 2),
                _ => (3, 4),
            };
            tags |= tag << (2 * i);
            for k in (0..n).rev() {
                nibbles.push(((x as u32 >> (4 * k)) & 0xF) as u8);
            }
        }
        self.b.push(tags);
        for pair in nibbles.chunks(2) {
            self.b
                .push(pair[0] << 4 | pair.get(1).copied().unwrap_or(0));
        }
    }
    fn tag8_8svb(&mut self, v: &[i32]) {
        if v.len() == 1 {
            return self.svb(v[0]);
        }
        let header = v
            .iter()
            .enumerate()
            .fold(0u8, |h, (i, &x)| h | u8::from(x != 0) << i);
        self.b.push(header);
        for &x in v.iter().filter(|&&x| x != 0) {
            self.svb(x);
        }
    }
}

const BF4_HEADER: &str = "H Product:Blackbox flight data recorder by Nicholas Sherlock
H Data version:2
H I interval:8
H P interval:2
H Field I name:loopIteration,time,gyroADC[0],gyroADC[1],gyroADC[2],rcCommand[3],vbatLatest,setpoint[0],motor[0],motor[1],debug[0],debug[1],debug[2]
H Field I signed:0,0,1,1,1,0,0,1,0,0,1,1,1
H Field I predictor:0,0,0,0,0,4,9,0,11,5,0,0,0
H Field I encoding:1,1,0,0,0,1,3,0,1,0,0,0,0
H Field P predictor:6,2,3,3,3,1,1,1,3,3,1,1,1
H Field P encoding:9,0,7,7,7,8,8,8,8,6,6,6,0
H Field S name:flightModeFlags
H Field S signed:0
H Field S predictor:0
H Field S encoding:1
H Field G name:time,GPS_numSat,GPS_coord[0],GPS_coord[1],GPS_speed
H Field G signed:0,0,1,1,0
H Field G predictor:10,0,7,7,0
H Field G encoding:1,1,0,0,1
H Field H name:GPS_home[0],GPS_home[1]
H Field H signed:1,1
H Field H predictor:0,0
H Field H encoding:0,0
H Firmware type:Cleanflight
H Firmware revision:Betaflight 4.5.1 (77d01ba3b) STM32F405
H minthrottle:1070
H motorOutput:158,2047
H vbatref:1680
H gyro_scale:0x3f800000
H acc_1G:2048
H blackbox_high_resolution:1
H debug_mode:6
";

const MIN_THROTTLE: i64 = 1070;
const MIN_MOTOR: i64 = 158;
const VBATREF: i64 = 1680;

/// A main frame's true values, in the header's field order.
type Row = [i64; 13];

/// Writes a log of main frames at iterations `first..first + n` logged per the header (I every
/// 8, P every 2nd), starting with a "logging resume" event, with slow, home and GPS frames along
/// the way and the end-of-log event. Returns the bytes, the rows in log order and the byte
/// offset of each main frame.
fn bf4_log(first: u32, n: u32, t0_us: u32, rng: &mut Rng) -> (Vec<u8>, Vec<Row>, Vec<usize>) {
    let mut w = Bb {
        b: BF4_HEADER.as_bytes().to_vec(),
    };
    w.b.extend_from_slice(b"E\x0e");
    w.uvb(first);
    w.uvb(t0_us);
    w.b.push(b'S');
    w.uvb(5);
    let (mut rows, mut offsets): (Vec<Row>, Vec<usize>) = (Vec::new(), Vec::new());
    let mut v: Row = [0, 0, 100, -200, 300, 1500, 1600, 0, 1000, 1100, 0, 0, 0];
    let small = |rng: &mut Rng, span: i64| rng.below(2 * span as usize + 1) as i64 - span;
    for it in first..first + n {
        let in_cycle = it % 8;
        if in_cycle % 2 != 0 {
            continue;
        }
        // The firmware's values: 32-bit µs time that wraps, noisy gyro, slow sticks.
        v[0] = it as i64;
        v[1] = t0_us.wrapping_add((it - first) * 125) as i64;
        for k in 2..5 {
            v[k] = (v[k] + small(rng, 3000)).clamp(-20_000, 20_000);
        }
        v[5] = (v[5] + small(rng, 40)).clamp(1000, 2000); // below minthrottle too
        v[6] = (v[6] + small(rng, 2)).clamp(VBATREF - 900, VBATREF);
        v[7] = (v[7] + small(rng, 100)).clamp(-30_000, 30_000);
        v[8] = (v[8] + small(rng, 60)).clamp(MIN_MOTOR, 2047);
        v[9] = (v[9] + small(rng, 60)).clamp(MIN_MOTOR, 2047);
        v[10] = small(rng, 40_000);
        v[11] = if it % 16 == 0 { 7 } else { v[11] };
        v[12] = small(rng, 5);
        offsets.push(w.b.len());
        if in_cycle == 0 {
            w.b.push(b'I');
            w.uvb(v[0] as u32);
            w.uvb(v[1] as u32);
            for k in 2..5 {
                w.svb(v[k] as i32);
            }
            w.uvb((v[5] - MIN_THROTTLE) as u32); // wraps below minthrottle, as the firmware
            w.uvb(((VBATREF - v[6]) & 0x3FFF) as u32);
            w.svb(v[7] as i32);
            w.uvb((v[8] - MIN_MOTOR) as u32);
            w.svb((v[9] - v[8]) as i32);
            for k in 10..13 {
                w.svb(v[k] as i32);
            }
        } else {
            let (p, q) = {
                // The previous two logged frames (both the I frame right after one).
                let last = rows.last().unwrap();
                let before = if last[0] % 8 == 0 {
                    last
                } else {
                    &rows[rows.len() - 2]
                };
                (*last, *before)
            };
            w.b.push(b'P');
            let line = 2 * (p[1] as u32 as i64) - q[1] as u32 as i64;
            w.svb(((v[1] as u32 as i64) - line) as i32);
            let avg = |k: usize| (p[k] + q[k]) / 2;
            w.tag2_3s32([2, 3, 4].map(|k| (v[k] - avg(k)) as i32));
            w.tag8_4s16([
                (v[5] - p[5]) as i32,
                (v[6] - p[6]) as i32,
                (v[7] - p[7]) as i32,
                (v[8] - avg(8)) as i32,
            ]);
            w.tag8_8svb(&[
                (v[9] - avg(9)) as i32,
                (v[10] - p[10]) as i32,
                (v[11] - p[11]) as i32,
            ]);
            w.svb((v[12] - p[12]) as i32);
        }
        rows.push(v);
        if it == first + 40 {
            w.b.push(b'H');
            w.svb(473_977_420);
            w.svb(85_123_456);
        }
        if it % 64 == 0 && it > first + 40 {
            w.b.push(b'G');
            w.uvb(40); // µs after the last main frame
            w.uvb(12);
            w.svb(1234);
            w.svb(-5678);
            w.uvb(250);
        }
        if it == first + 100 {
            w.b.push(b'S');
            w.uvb(9);
            w.b.extend_from_slice(b"E\x00");
            w.uvb(v[1] as u32);
        }
    }
    w.b.extend_from_slice(b"E\xffEnd of log\0");
    (w.b, rows, offsets)
}

#[test]
fn betaflight4_log_written_from_the_document_reads_back_exactly() {
    let mut rng = Rng(44);
    // Start 40 ms before the 32-bit µs clock wraps (71.6 min after boot).
    let t0 = u32::MAX - 40_000;
    let (bytes, rows, _) = bf4_log(8000, 2400, t0, &mut rng);
    let log = open_bytes("bf4.bbl", &bytes).unwrap();
    let t = log
        .read(&Request::default().scaling(Scaling::AsLogged))
        .unwrap();
    assert!(t.skips.is_clean(), "{}", t.skips.summary());
    assert_eq!(t.time_s.len(), rows.len());
    let names = [
        "loopIteration",
        "gyroADC[0]",
        "gyroADC[1]",
        "gyroADC[2]",
        "rcCommand[3]",
        "vbatLatest",
        "setpoint[0]",
        "motor[0]",
        "motor[1]",
        "debug[0]",
        "debug[1]",
        "debug[2]",
    ];
    for name in names {
        let k = [
            "loopIteration",
            "time",
            "gyroADC[0]",
            "gyroADC[1]",
            "gyroADC[2]",
            "rcCommand[3]",
            "vbatLatest",
            "setpoint[0]",
            "motor[0]",
            "motor[1]",
            "debug[0]",
            "debug[1]",
            "debug[2]",
        ]
        .iter()
        .position(|n| *n == name)
        .unwrap();
        let expected: Vec<f64> = rows.iter().map(|r| r[k] as f64).collect();
        assert_eq!(column(&t, name).values, expected, "{name}");
    }
    // Time: the wrap undone, so it keeps rising past 2^32 µs.
    for (r, &ts) in rows.iter().zip(&t.time_s) {
        let unwrapped = t0 as i64 + (r[0] - 8000) * 125;
        assert_eq!(ts, unwrapped as f64 / 1e6);
    }
    assert!(t.time_s.last().unwrap() * 1e6 > u32::MAX as f64);
    // Slow frames are held; the second one comes at iteration 8100.
    let fm = column(&t, "flightModeFlags");
    let at = rows.iter().position(|r| r[0] > 8100).unwrap();
    assert!(fm.values[..at].iter().all(|&v| v == 5.0));
    assert!(fm.values[at..].iter().all(|&v| v == 9.0));
    // GPS frames: time predicted from the last main frame, coordinates from home.
    let g = log
        .read(&Request::default().topic("gps").scaling(Scaling::AsLogged))
        .unwrap();
    let gps_iterations: Vec<i64> = rows
        .iter()
        .map(|r| r[0])
        .filter(|i| i % 64 == 0 && *i > 8040)
        .collect();
    assert_eq!(g.time_s.len(), gps_iterations.len());
    assert_eq!(
        column(&g, "GPS_coord[0]").values[0],
        (473_977_420 + 1234) as f64
    );
    assert_eq!(
        column(&g, "GPS_coord[1]").values[0],
        (85_123_456 - 5678) as f64
    );
    let main_time = |it: i64| t0 as i64 + (it - 8000) * 125;
    // Including the GPS frame right at the wrap of the clock (iteration 8320).
    assert!(gps_iterations.contains(&8320));
    for (k, &it) in gps_iterations.iter().enumerate() {
        assert_eq!(
            g.time_s[k],
            (main_time(it) + 40) as f64 / 1e6,
            "GPS frame {k}"
        );
    }
    // SI: high resolution divides gyro and setpoint by 10 before deg -> rad.
    let si = log.read(&Request::fields(["gyroADC[0]", "setpoint[0]", "GPS_speed"]).topic("main"));
    assert!(matches!(si, Err(Error::NoSuchField { .. })));
    let si = log
        .read(&Request::fields(["gyroADC[0]", "setpoint[0]"]))
        .unwrap();
    let scale = std::f64::consts::PI / 180.0 / 10.0;
    assert_eq!(si.columns[0].values[5], rows[5][2] as f64 * scale);
    assert_eq!(si.columns[1].values[5], rows[5][7] as f64 * scale);
    assert!(column(&t, "gyroADC[0]").unit.label().contains("x10"));
    let d = log.describe(3);
    assert!(
        d.contains("Betaflight 4.5.1") && d.contains("debug_mode 6"),
        "{d}"
    );
    assert!(d.contains("logging 1/2 of iterations, I every 8"), "{d}");
}

#[test]
fn betaflight4_log_with_lost_bytes_drops_until_the_next_intra_frame() {
    let mut rng = Rng(45);
    let (mut bytes, rows, offsets) = bf4_log(0, 800, 1_000_000, &mut rng);
    // Lose 5 bytes inside the P frame at iteration 202 (a buffer overrun on the FC).
    let k = rows.iter().position(|r| r[0] == 202).unwrap();
    bytes.drain(offsets[k] + 2..offsets[k] + 7);
    let log = open_bytes("lost.bbl", &bytes).unwrap();
    let t = log
        .read(&Request::fields(["loopIteration", "gyroADC"]).scaling(Scaling::AsLogged))
        .unwrap();
    let got: Vec<i64> = t.columns[0].values.iter().map(|&v| v as i64).collect();
    // Frames up to 200 survive, 202-206 are lost, the I frame at 208 resynchronizes.
    let expected: Vec<i64> = rows
        .iter()
        .map(|r| r[0])
        .filter(|&i| !(202..208).contains(&i))
        .collect();
    assert_eq!(got, expected, "{}", t.skips.summary());
    assert!(t.skips.corrupt_records >= 1, "{}", t.skips.summary());
    assert!(t.skips.first_damage_at.unwrap() >= offsets[k] as u64);
    for (r, row) in expected.iter().zip(0..) {
        let truth = rows.iter().find(|x| x[0] == *r).unwrap();
        assert_eq!(t.columns[1].values[row], truth[2] as f64);
    }
}
