//! Blackbox logs of Betaflight, INAV and EmuFlight, read against the "Blackbox logging
//! internals" document (Betaflight and INAV `docs/development`), with blackbox-tools' rules for
//! what counts as a good frame.
//!
//! A file holds one or more logs, each starting with the line
//! `H Product:Blackbox flight data recorder by Nicholas Sherlock`. A log is text header lines
//! (`H name:value`), then frames: a type byte (`I` intra, `P` inter, `S` slow, `G` GPS, `H` GPS
//! home, `E` event) and the fields, each decoded by its encoding and then corrected by its
//! predictor (the previous frames, a header value, ...). Arithmetic is the firmware's: 32-bit,
//! signed or unsigned per the header's `Field I signed`.
//!
//! Damage handling (blackbox-tools, `parser.c`): there is no checksum, so a frame is accepted
//! when it decodes to at most 256 bytes and the byte after it starts another frame (or the log
//! ends). Otherwise it is corrupt: reading resumes at the byte after its type byte, and inter
//! frames are dropped until the next intra frame. A main frame is also dropped when its loop
//! iteration or time moves backwards or leaps ahead (5,000 iterations, 10 s) from the last good
//! one; a "logging resume" event moves that reference forward. The 32-bit µs clock wraps after
//! 71.6 minutes; the wrap is undone as blackbox-tools does. Erased flash (trailing `0xFF`) after
//! the last frame is not damage.

mod decode;

use std::f64::consts::PI;
use std::path::Path;
use std::sync::OnceLock;

use decode::{Cursor, R, Stop};

use crate::error::Error;
use crate::select;
use crate::unit::{STANDARD_GRAVITY_M_S2, Scale, US_PER_S, Unit, UnitRule};
use crate::{Column, FieldInfo, Request, Skips, Table, TopicInfo};

/// The first line of every log.
pub(crate) const MARKER: &[u8] = b"H Product:Blackbox flight data recorder by Nicholas Sherlock\n";
/// blackbox-tools' bound on the payload of one frame.
const MAX_FRAME_BYTES: usize = 256;
/// blackbox-tools' bounds on the leap between good main frames.
const MAX_ITERATION_JUMP: u64 = 5_000;
const MAX_TIME_JUMP_US: i64 = 10_000_000;
/// A header line longer than this is not a header line.
const MAX_HEADER_LINE: usize = 8192;

pub(crate) fn contains_log(bytes: &[u8]) -> bool {
    memchr::memmem::find(bytes, MARKER).is_some()
}

fn is_frame_byte(b: u8) -> bool {
    matches!(b, b'I' | b'P' | b'S' | b'G' | b'H' | b'E')
}

/// One field encoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Enc {
    Svb,
    Uvb,
    Neg14,
    Tag8_8Svb,
    Tag2_3S32,
    Tag8_4S16,
    Null,
}

impl Enc {
    fn from_id(id: i64) -> Option<Enc> {
        Some(match id {
            0 => Enc::Svb,
            1 => Enc::Uvb,
            3 => Enc::Neg14,
            6 => Enc::Tag8_8Svb,
            7 => Enc::Tag2_3S32,
            8 => Enc::Tag8_4S16,
            9 => Enc::Null,
            _ => return None,
        })
    }
}

/// How the fields of a frame are read: in order, one at a time or in encoder groups.
#[derive(Clone, Copy, Debug)]
enum Step {
    /// The loop-iteration predictor: nothing is stored.
    Increment(usize),
    /// One field.
    One(usize, Enc),
    /// `n` fields from index `i` share one group encoding.
    Group(usize, Enc, usize),
}

/// Predictor ids of the internals document (11, "min motor", is Betaflight's addition).
const P_ZERO: u8 = 0;
const P_PREVIOUS: u8 = 1;
const P_STRAIGHT_LINE: u8 = 2;
const P_AVERAGE_2: u8 = 3;
const P_MINTHROTTLE: u8 = 4;
const P_MOTOR_0: u8 = 5;
const P_INCREMENT: u8 = 6;
const P_HOME_COORD: u8 = 7;
const P_1500: u8 = 8;
const P_VBATREF: u8 = 9;
const P_LAST_MAIN_FRAME_TIME: u8 = 10;
const P_MINMOTOR: u8 = 11;

/// A frame kind's definition from the header, with its read plan.
#[derive(Clone, Debug, Default)]
struct FrameDef {
    names: Vec<String>,
    signed: Vec<bool>,
    predictor: Vec<u8>,
    plan: Vec<Step>,
    /// For GPS frames: which home coordinate (0 or 1) a home-coordinate predictor adds.
    home_slot: Vec<u8>,
}

impl FrameDef {
    fn uses(&self, p: u8) -> bool {
        self.predictor.contains(&p)
    }
}

/// One log's header, checked.
#[derive(Debug)]
struct Header {
    lines: Vec<(String, String)>,
    main: FrameDef,
    inter: FrameDef,
    slow: Option<FrameDef>,
    gps: Option<FrameDef>,
    home: Option<FrameDef>,
    i_interval: u32,
    p_num: u32,
    p_denom: u32,
    minthrottle: i64,
    vbatref: i64,
    motor_low: i64,
    motor_high: i64,
    /// rad/s per logged gyro count.
    gyro_rad_s_per_count: f64,
    /// The `gyro_scale` header as a float, for the logged-unit description.
    gyro_scale: f64,
    /// `gyro_scale` is in rad/µs (Baseflight) rather than deg/s.
    baseflight: bool,
    acc_1g: Option<f64>,
    debug_mode: Option<i64>,
    /// Betaflight's `blackbox_high_resolution`: gyro, setpoint and rcCommand logged ×10.
    high_resolution: bool,
    /// See [`skip_table`].
    skip_after: Vec<u32>,
    iteration: usize,
    time: usize,
    motor0: Option<usize>,
    gps_time: Option<usize>,
    home_index: [usize; 2],
    data_start: usize,
}

impl Header {
    fn get(&self, key: &str) -> Option<&str> {
        self.lines
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

/// Counts from one full decode of a log.
#[derive(Clone, Debug, Default)]
struct Summary {
    main: usize,
    gps: usize,
    main_span_us: Option<(i64, i64)>,
    gps_span_us: Option<(i64, i64)>,
    skips: Skips,
}

#[derive(Debug)]
struct Session {
    start: usize,
    end: usize,
    header: Result<Header, HeaderError>,
    summary: OnceLock<Summary>,
}

#[derive(Clone, Debug)]
struct HeaderError {
    offset: u64,
    reason: String,
    truncated: bool,
}

impl HeaderError {
    fn to_error(&self, path: &Path) -> Error {
        if self.truncated {
            Error::Truncated {
                path: path.into(),
                offset: self.offset,
                context: self.reason.clone(),
            }
        } else {
            Error::Malformed {
                path: path.into(),
                offset: self.offset,
                reason: self.reason.clone(),
            }
        }
    }
}

/// An opened blackbox file: its bytes and its logs.
#[derive(Debug)]
pub(crate) struct Blackbox {
    bytes: Vec<u8>,
    sessions: Vec<Session>,
}

impl Blackbox {
    pub(crate) fn parse(path: &Path, bytes: Vec<u8>) -> Result<Blackbox, Error> {
        let starts: Vec<usize> = memchr::memmem::find_iter(&bytes, MARKER).collect();
        let mut sessions = Vec::with_capacity(starts.len());
        for (k, &start) in starts.iter().enumerate() {
            let mut end = starts.get(k + 1).copied().unwrap_or(bytes.len());
            // Erased flash after the last frame.
            while end > start && bytes[end - 1] == 0xFF {
                end -= 1;
            }
            let header = parse_header(&bytes, start, end, k);
            sessions.push(Session {
                start,
                end,
                header,
                summary: OnceLock::new(),
            });
        }
        // A file is usable when at least one log's header is; the others fail when selected.
        if let Some(Session { header: Err(e), .. }) = sessions.first() {
            if sessions.iter().all(|s| s.header.is_err()) {
                return Err(e.to_error(path));
            }
        }
        Ok(Blackbox { bytes, sessions })
    }

    pub(crate) fn log_count(&self) -> usize {
        self.sessions.len()
    }

    fn header(&self, path: &Path, i: usize) -> Result<&Header, Error> {
        self.sessions[i]
            .header
            .as_ref()
            .map_err(|e| e.to_error(path))
    }

    fn summary(&self, path: &Path, i: usize) -> Result<&Summary, Error> {
        let h = self.header(path, i)?;
        let s = &self.sessions[i];
        Ok(s.summary.get_or_init(|| {
            let mut sink = CountSink {
                time: h.time,
                gps_time: h.gps_time,
                ..CountSink::default()
            };
            let skips = run(h, &self.bytes, s.end, &mut sink);
            Summary {
                main: sink.main,
                gps: sink.gps,
                main_span_us: sink.main_span,
                gps_span_us: sink.gps_span,
                skips,
            }
        }))
    }

    pub(crate) fn skips(&self, path: &Path, i: usize) -> Result<Skips, Error> {
        Ok(self.summary(path, i)?.skips.clone())
    }

    /// `"Betaflight 3.1.5 (4646f9d) OMNIBUSF4, craft CS110, ..."`, or why the header is bad.
    pub(crate) fn header_summary(&self, i: usize) -> String {
        let s = &self.sessions[i];
        let h = match &s.header {
            Ok(h) => h,
            Err(e) => {
                return format!(
                    "bytes {}..{}, unreadable header: {}",
                    s.start, s.end, e.reason
                );
            }
        };
        let mut parts = vec![
            h.get("Firmware revision")
                .unwrap_or("unknown firmware")
                .to_string(),
        ];
        if let Some(c) = h.get("Craft name").filter(|c| !c.is_empty()) {
            parts.push(format!("craft {c}"));
        }
        if let Some(l) = h.get("looptime") {
            parts.push(format!("looptime {l} us"));
        }
        parts.push(format!(
            "logging {}/{} of iterations, I every {}",
            h.p_num, h.p_denom, h.i_interval
        ));
        if let Some(d) = h.debug_mode {
            parts.push(format!("debug_mode {d}"));
        }
        parts.push(format!("bytes {}..{}", s.start, s.end));
        parts.join(", ")
    }

    /// Field names of a topic: `main` is the main frame fields then the slow frame fields;
    /// `gps` the GPS frame fields.
    fn topic_fields<'h>(h: &'h Header, topic: &str) -> Option<Vec<(&'h str, Source)>> {
        match topic {
            "main" => {
                let mut v: Vec<(&str, Source)> = h
                    .main
                    .names
                    .iter()
                    .enumerate()
                    .map(|(i, n)| (n.as_str(), Source::Main(i)))
                    .collect();
                if let Some(s) = &h.slow {
                    v.extend(
                        s.names
                            .iter()
                            .enumerate()
                            .map(|(i, n)| (n.as_str(), Source::Slow(i))),
                    );
                }
                Some(v)
            }
            "gps" => h.gps.as_ref().map(|g| {
                g.names
                    .iter()
                    .enumerate()
                    .map(|(i, n)| (n.as_str(), Source::Gps(i)))
                    .collect()
            }),
            _ => None,
        }
    }

    pub(crate) fn topic_infos(&self, path: &Path, i: usize) -> Result<Vec<TopicInfo>, Error> {
        let h = self.header(path, i)?;
        let sum = self.summary(path, i)?;
        let mut out = Vec::new();
        for (topic, samples, span) in [
            ("main", sum.main, sum.main_span_us),
            ("gps", sum.gps, sum.gps_span_us),
        ] {
            let Some(fields) = Self::topic_fields(h, topic) else {
                continue;
            };
            out.push(TopicInfo {
                name: topic.into(),
                instance: None,
                samples,
                span_s: span.map(|(a, b)| (a as f64 / US_PER_S, b as f64 / US_PER_S)),
                fields: fields
                    .iter()
                    .map(|&(n, src)| FieldInfo {
                        name: n.to_string(),
                        unit: unit_rule(h, n, src).si,
                        logged_type: if signed_of(h, src) {
                            "signed"
                        } else {
                            "unsigned"
                        }
                        .into(),
                    })
                    .collect(),
            });
        }
        Ok(out)
    }

    pub(crate) fn read(&self, path: &Path, request: &Request) -> Result<Table, Error> {
        let i = request.log_index;
        let h = self.header(path, i)?;
        let listing = |h: &Header, topic: &str| {
            let fields = Self::topic_fields(h, topic).unwrap_or_default();
            select::capped_list(
                fields
                    .iter()
                    .map(|&(n, src)| format!("{n} [{}]", unit_rule(h, n, src).si)),
                crate::FIELD_LIST_CAP,
            )
        };
        let topics: Vec<&str> = ["main", "gps"]
            .into_iter()
            .filter(|t| Self::topic_fields(h, t).is_some())
            .collect();
        let resolve_all = |topic: &str| -> Result<Vec<(String, Source)>, String> {
            let fields = Self::topic_fields(h, topic).unwrap_or_default();
            let names: Vec<&str> = fields.iter().map(|(n, _)| *n).collect();
            if request.fields.is_empty() {
                return Ok(fields
                    .iter()
                    .filter(|(n, _)| *n != "time")
                    .map(|&(n, s)| (n.to_string(), s))
                    .collect());
            }
            let mut out = Vec::new();
            for spec in &request.fields {
                let spec = if spec.trim() == "throttle" && !names.contains(&"throttle") {
                    "rcCommand[3]"
                } else {
                    spec.as_str()
                };
                for k in select::resolve(spec, &names)? {
                    out.push((names[k].to_string(), fields[k].1));
                }
            }
            Ok(out)
        };
        let (topic, selected) = match &request.topic {
            Some(t) => {
                if !topics.contains(&t.as_str()) {
                    return Err(Error::NoSuchTopic {
                        path: path.into(),
                        topic: t.clone(),
                        available: format!(
                            "a blackbox log has the topics {} (log {i})",
                            topics.join(", ")
                        ),
                    });
                }
                let sel = resolve_all(t).map_err(|field| Error::NoSuchField {
                    path: path.into(),
                    topic: format!("{t} (log {i})"),
                    field,
                    available: format!("its fields are: {}", listing(h, t)),
                })?;
                (t.clone(), sel)
            }
            None => match resolve_all("main") {
                Ok(sel) => ("main".to_string(), sel),
                Err(field) => match topics.contains(&"gps").then(|| resolve_all("gps")) {
                    Some(Ok(sel)) => ("gps".to_string(), sel),
                    _ => {
                        return Err(Error::NoSuchField {
                            path: path.into(),
                            topic: format!("main (log {i})"),
                            field,
                            available: format!("its fields are: {}", listing(h, "main")),
                        });
                    }
                },
            },
        };
        let rules: Vec<(Source, Scale, Unit)> = selected
            .iter()
            .map(|(n, src)| {
                let (scale, unit) = unit_rule(h, n, *src).for_scaling(request.scaling);
                (*src, scale, unit)
            })
            .collect();
        let mut sink = ReadSink {
            gps: topic == "gps",
            time_main: h.time,
            time_gps: h.gps_time,
            sources: rules.iter().map(|r| (r.0, r.1)).collect(),
            time_s: Vec::new(),
            values: vec![Vec::new(); rules.len()],
            slow: None,
        };
        let skips = run(h, &self.bytes, self.sessions[i].end, &mut sink);
        if sink.time_s.is_empty() {
            return Err(Error::NoSamples {
                path: path.into(),
                topic: format!("{topic} (log {i})"),
                skips: skips.summary(),
            });
        }
        let columns = selected
            .into_iter()
            .zip(rules)
            .zip(sink.values)
            .map(|(((name, _), (_, _, unit)), values)| Column { name, unit, values })
            .collect();
        Ok(Table {
            source: format!("{}, log {i}, topic {topic}", path.display()),
            time_s: sink.time_s,
            columns,
            skips,
        })
    }
}

/// Where a requested field comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Source {
    Main(usize),
    Slow(usize),
    Gps(usize),
}

fn signed_of(h: &Header, src: Source) -> bool {
    match src {
        Source::Main(i) => h.main.signed[i],
        Source::Slow(i) => h.slow.as_ref().is_some_and(|s| s.signed[i]),
        Source::Gps(i) => h.gps.as_ref().is_some_and(|g| g.signed[i]),
    }
}

// ---------------------------------------------------------------------------------------------
// Header

fn parse_header(b: &[u8], start: usize, end: usize, index: usize) -> Result<Header, HeaderError> {
    let bad = |offset: usize, reason: String| HeaderError {
        offset: offset as u64,
        reason: format!("log {index}: {reason}"),
        truncated: false,
    };
    let mut lines: Vec<(String, String)> = Vec::new();
    let mut pos = start;
    while b[pos..end].starts_with(b"H ") {
        let limit = end.min(pos + MAX_HEADER_LINE);
        let Some(nl) = memchr::memchr(b'\n', &b[pos..limit]) else {
            if limit == end {
                return Err(HeaderError {
                    offset: end as u64,
                    reason: format!(
                        "log {index}: the header line starting at byte {pos} has no end"
                    ),
                    truncated: true,
                });
            }
            return Err(bad(pos, "a header line is longer than 8 KiB".into()));
        };
        let line = String::from_utf8_lossy(&b[pos + 2..pos + nl]);
        if let Some((k, v)) = line.split_once(':') {
            lines.push((k.to_string(), v.trim_end_matches('\r').to_string()));
        }
        pos += nl + 1;
    }
    let data_start = pos;
    let get = |k: &str| lines.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
    let Some(main_names) = get("Field I name") else {
        if data_start >= end {
            return Err(HeaderError {
                offset: end as u64,
                reason: format!(
                    "log {index}: the file ends in the header, before the frame definitions"
                ),
                truncated: true,
            });
        }
        return Err(bad(start, "the header has no \"Field I name\" line".into()));
    };
    let ints = |key: &str| -> Result<Option<Vec<i64>>, HeaderError> {
        match get(key) {
            None => Ok(None),
            Some(v) => v
                .split(',')
                .map(|x| x.trim().parse::<i64>())
                .collect::<Result<Vec<_>, _>>()
                .map(Some)
                .map_err(|_| {
                    bad(
                        start,
                        format!("header \"{key}\" is not a list of integers: {v:?}"),
                    )
                }),
        }
    };
    let number = |key: &str, default: i64| -> Result<i64, HeaderError> {
        Ok(ints(key)?
            .and_then(|v| v.first().copied())
            .unwrap_or(default))
    };
    let names: Vec<String> = main_names.split(',').map(str::to_string).collect();
    let def = |kind: char,
               names: &[String],
               signed: Option<Vec<i64>>|
     -> Result<FrameDef, HeaderError> {
        let n = names.len();
        let pred = ints(&format!("Field {kind} predictor"))?.ok_or_else(|| {
            bad(
                start,
                format!("the header has no \"Field {kind} predictor\" line"),
            )
        })?;
        let enc = ints(&format!("Field {kind} encoding"))?.ok_or_else(|| {
            bad(
                start,
                format!("the header has no \"Field {kind} encoding\" line"),
            )
        })?;
        if pred.len() != n || enc.len() != n {
            return Err(bad(
                start,
                format!(
                    "frame {kind} has {n} fields but {} predictors and {} encodings",
                    pred.len(),
                    enc.len()
                ),
            ));
        }
        let mut signed_v: Vec<bool> = signed.unwrap_or_default().iter().map(|&s| s != 0).collect();
        signed_v.resize(n, false);
        let mut predictor = Vec::with_capacity(n);
        for (i, &p) in pred.iter().enumerate() {
            if !(0..=11).contains(&p) {
                return Err(bad(
                    start,
                    format!(
                        "field {} of frame {kind} has unknown predictor {p}",
                        names[i]
                    ),
                ));
            }
            predictor.push(p as u8);
        }
        let mut plan = Vec::new();
        let mut i = 0;
        while i < n {
            if predictor[i] == P_INCREMENT {
                plan.push(Step::Increment(i));
                i += 1;
                continue;
            }
            let e = Enc::from_id(enc[i]).ok_or_else(|| {
                bad(
                    start,
                    format!(
                        "field {} of frame {kind} has unsupported encoding {}",
                        names[i], enc[i]
                    ),
                )
            })?;
            let group = match e {
                Enc::Tag2_3S32 => 3,
                Enc::Tag8_4S16 => 4,
                Enc::Tag8_8Svb => (i + 1..n.min(i + 8)).take_while(|&j| enc[j] == 6).count() + 1,
                _ => 1,
            };
            if i + group > n {
                return Err(bad(
                    start,
                    format!(
                        "field {} of frame {kind} starts a group of {group} fields past the last field",
                        names[i]
                    ),
                ));
            }
            plan.push(if group == 1 && e != Enc::Tag8_8Svb {
                Step::One(i, e)
            } else {
                Step::Group(i, e, group)
            });
            i += group;
        }
        let mut home_slot = vec![0u8; n];
        for k in 1..n {
            if predictor[k] == P_HOME_COORD
                && predictor[k - 1] == P_HOME_COORD
                && home_slot[k - 1] == 0
            {
                home_slot[k] = 1;
            }
        }
        Ok(FrameDef {
            names: names.to_vec(),
            signed: signed_v,
            predictor,
            plan,
            home_slot,
        })
    };
    let main = def('I', &names, ints("Field I signed")?)?;
    let inter = def('P', &names, ints("Field I signed")?)?;
    let other = |kind: char| -> Result<Option<FrameDef>, HeaderError> {
        match get(&format!("Field {kind} name")) {
            None => Ok(None),
            Some(n) => {
                let names: Vec<String> = n.split(',').map(str::to_string).collect();
                def(kind, &names, ints(&format!("Field {kind} signed"))?).map(Some)
            }
        }
    };
    let slow = other('S')?;
    let gps = other('G')?;
    let home = other('H')?;
    let find = |d: &FrameDef, name: &str| d.names.iter().position(|n| n == name);
    let iteration = find(&main, "loopIteration")
        .ok_or_else(|| bad(start, "the main frame has no loopIteration field".into()))?;
    let time =
        find(&main, "time").ok_or_else(|| bad(start, "the main frame has no time field".into()))?;
    let motor0 = find(&main, "motor[0]");
    if (main.uses(P_MOTOR_0) || inter.uses(P_MOTOR_0)) && motor0.is_none() {
        return Err(bad(
            start,
            "a field is predicted from motor[0], which the log does not have".into(),
        ));
    }
    let any_home_use = [&main, &inter]
        .into_iter()
        .chain(slow.iter())
        .chain(gps.iter())
        .any(|d| d.uses(P_HOME_COORD));
    let home_index = match &home {
        Some(hd) => [find(hd, "GPS_home[0]"), find(hd, "GPS_home[1]")],
        None => [None, None],
    };
    let home_index = match home_index {
        [Some(a), Some(b)] => [a, b],
        _ if any_home_use => {
            return Err(bad(
                start,
                "GPS fields are predicted from a home position the log does not define".into(),
            ));
        }
        _ => [0, 0],
    };
    let data_version = get("Data version").unwrap_or("");
    if data_version.trim() != "2" {
        let old = [&main, &inter]
            .into_iter()
            .chain(slow.iter())
            .chain(gps.iter())
            .chain(home.iter())
            .any(|d| {
                d.plan
                    .iter()
                    .any(|s| matches!(s, Step::Group(_, Enc::Tag8_4S16, _)))
            });
        if old {
            return Err(bad(
                start,
                format!(
                    "data version {data_version:?}: its TAG8_4S16 layout (version 1) is not decoded by this reader"
                ),
            ));
        }
    }
    let i_interval = number("I interval", 32)?.max(1);
    // Betaflight and INAV keep it in 16 bits.
    if i_interval > u16::MAX as i64 {
        return Err(bad(
            start,
            format!("header \"I interval\" is {i_interval}, more than 65535"),
        ));
    }
    let (p_num, p_denom) = match get("P interval") {
        None => (1, 1),
        Some(v) => {
            let parsed = match v.split_once('/') {
                Some((a, b)) => a
                    .trim()
                    .parse::<u32>()
                    .ok()
                    .zip(b.trim().parse::<u32>().ok()),
                None => v.trim().parse::<u32>().ok().map(|d| (1, d)),
            };
            match parsed {
                Some((a, b)) if a >= 1 && b >= 1 && a <= b => (a, b),
                _ => {
                    return Err(bad(
                        start,
                        format!("header \"P interval\" is not N or num/denom: {v:?}"),
                    ));
                }
            }
        }
    };
    let minthrottle = number("minthrottle", 1150)?;
    let motor_output = ints("motorOutput")?;
    let motor_low = motor_output
        .as_ref()
        .and_then(|v| v.first().copied())
        .unwrap_or(minthrottle);
    let motor_high = motor_output
        .as_ref()
        .and_then(|v| v.get(1).copied())
        .unwrap_or_else(|| number("maxthrottle", 1850).unwrap_or(1850));
    let baseflight = get("Firmware type").is_some_and(|t| t.trim() != "Cleanflight");
    let gyro_scale = match get("gyro_scale").or_else(|| get("gyro.scale")) {
        // blackbox-tools reads the value as the hex bits of an f32.
        Some(v) => {
            let hex = v.trim().trim_start_matches("0x").trim_start_matches("0X");
            let bits = u32::from_str_radix(hex, 16).map_err(|_| {
                bad(
                    start,
                    format!("header \"gyro_scale\" is not a hex float: {v:?}"),
                )
            })?;
            f32::from_bits(bits) as f64
        }
        None => 1.0,
    };
    let gyro_rad_s_per_count = if baseflight {
        gyro_scale * 1e6
    } else {
        gyro_scale * PI / 180.0
    };
    let acc_1g = ints("acc_1G")?
        .and_then(|v| v.first().copied())
        .filter(|&a| a > 0)
        .map(|a| a as f64);
    let debug_mode = ints("debug_mode")?.and_then(|v| v.first().copied());
    let high_resolution = number("blackbox_high_resolution", 0)? != 0;
    let vbatref = number("vbatref", 4095)?;
    let gps_time = gps.as_ref().and_then(|g| find(g, "time"));
    Ok(Header {
        lines,
        main,
        inter,
        slow,
        gps,
        home,
        i_interval: i_interval as u32,
        p_num,
        p_denom,
        skip_after: skip_table(i_interval as u32, p_num, p_denom),
        minthrottle,
        vbatref,
        motor_low,
        motor_high,
        gyro_rad_s_per_count,
        gyro_scale,
        baseflight,
        acc_1g,
        debug_mode,
        high_resolution,
        iteration,
        time,
        motor0,
        gps_time,
        home_index,
        data_start,
    })
}

// ---------------------------------------------------------------------------------------------
// Units

/// Units of blackbox fields from Betaflight's and INAV's `blackbox.c` (what each field is
/// loaded from) and the header's scale factors.
fn unit_rule(h: &Header, name: &str, src: Source) -> UnitRule {
    let base = name.split('[').next().unwrap_or(name);
    let index: Option<usize> = name
        .split_once('[')
        .and_then(|(_, r)| r.strip_suffix(']'))
        .and_then(|k| k.parse().ok());
    let hi_res = if h.high_resolution { 10.0 } else { 1.0 };
    let hi_note = if h.high_resolution {
        " x10 (blackbox_high_resolution)"
    } else {
        ""
    };
    fn raw(s: impl Into<String>) -> UnitRule {
        UnitRule::raw(s)
    }
    let per_cm = Scale::Times(0.01);
    if let Source::Slow(_) = src {
        return raw("flags or enumeration, as logged");
    }
    if let Source::Gps(_) = src {
        return match base {
            "time" => UnitRule::micro_seconds(),
            "GPS_coord" => raw("degrees x 1e7"),
            "GPS_numSat" => raw("satellites"),
            "GPS_speed" => UnitRule::converted("m/s", per_cm, "cm/s"),
            _ => UnitRule::not_recorded(),
        };
    }
    let gyro_logged = || {
        if h.baseflight {
            format!("counts of {} rad/us{hi_note}", h.gyro_scale)
        } else if h.gyro_scale == 1.0 {
            format!("deg/s{hi_note}")
        } else {
            format!("counts of {} deg/s{hi_note}", h.gyro_scale)
        }
    };
    match (base, index) {
        ("time", _) => UnitRule::micro_seconds(),
        ("loopIteration", _) => raw("loop iterations"),
        ("gyroADC" | "gyroUnfilt" | "gyroData" | "gyroRaw", _) => UnitRule::converted(
            "rad/s",
            Scale::Times(h.gyro_rad_s_per_count / hi_res),
            gyro_logged(),
        ),
        ("setpoint", Some(0..=2)) => UnitRule::converted(
            "rad/s",
            Scale::Times(PI / 180.0 / hi_res),
            format!("deg/s{hi_note}"),
        ),
        ("setpoint", Some(3)) => raw("throttle setpoint, 0-1000"),
        ("accSmooth" | "accADC", _) => match h.acc_1g {
            Some(g) => UnitRule::converted(
                "m/s^2",
                Scale::Times(STANDARD_GRAVITY_M_S2 / g),
                format!("counts, {g} per g (acc_1G)"),
            ),
            None => raw("counts (no acc_1G in the header)"),
        },
        ("rcCommand", Some(3)) => raw(format!("throttle command, us of RC pulse{hi_note}")),
        ("rcCommand", _) => raw(format!("stick command, -500 to 500{hi_note}")),
        ("rcData" | "servo", _) => raw("us of pulse"),
        ("motor", _) => raw(format!("motor command ({}-{})", h.motor_low, h.motor_high)),
        ("eRPM" | "erpm", _) => raw("electrical rpm / 100"),
        ("debug", _) => raw(match h.debug_mode {
            Some(m) => format!("debug value (debug_mode {m})"),
            None => "debug value".into(),
        }),
        ("axisP" | "axisI" | "axisD" | "axisF" | "axisSum", _) => raw("PID term"),
        ("BaroAlt", _) => UnitRule::converted("m", per_cm, "cm"),
        ("vbatLatest", _) => raw("battery voltage, firmware units"),
        ("amperageLatest", _) => raw("current, firmware units"),
        ("magADC", _) => raw("magnetometer counts"),
        ("rssi", _) => raw("RSSI, 0-1023"),
        _ => UnitRule::not_recorded(),
    }
}

// ---------------------------------------------------------------------------------------------
// Decoding

/// Receives the frames a decode accepts.
trait Sink {
    fn main(&mut self, frame: &[i64]);
    fn slow(&mut self, frame: &[i64]);
    fn gps(&mut self, frame: &[i64]);
}

#[derive(Default)]
struct CountSink {
    main: usize,
    gps: usize,
    main_span: Option<(i64, i64)>,
    gps_span: Option<(i64, i64)>,
    time: usize,
    gps_time: Option<usize>,
}

impl Sink for CountSink {
    fn main(&mut self, f: &[i64]) {
        self.main += 1;
        let t = f[self.time];
        self.main_span = Some(self.main_span.map_or((t, t), |(a, _)| (a, t)));
    }
    fn slow(&mut self, _: &[i64]) {}
    fn gps(&mut self, f: &[i64]) {
        self.gps += 1;
        if let Some(ti) = self.gps_time {
            let t = f[ti];
            self.gps_span = Some(self.gps_span.map_or((t, t), |(a, _)| (a, t)));
        }
    }
}

struct ReadSink {
    gps: bool,
    time_main: usize,
    time_gps: Option<usize>,
    sources: Vec<(Source, Scale)>,
    time_s: Vec<f64>,
    values: Vec<Vec<f64>>,
    slow: Option<Vec<i64>>,
}

impl Sink for ReadSink {
    fn main(&mut self, f: &[i64]) {
        if self.gps {
            return;
        }
        self.time_s.push(f[self.time_main] as f64 / US_PER_S);
        for (col, &(src, scale)) in self.values.iter_mut().zip(&self.sources) {
            let v = match src {
                Source::Main(i) => f[i] as f64,
                Source::Slow(i) => self.slow.as_ref().map_or(f64::NAN, |s| s[i] as f64),
                Source::Gps(_) => f64::NAN,
            };
            col.push(scale.apply(v));
        }
    }
    fn slow(&mut self, f: &[i64]) {
        self.slow = Some(f.to_vec());
    }
    fn gps(&mut self, f: &[i64]) {
        if !self.gps {
            return;
        }
        let Some(ti) = self.time_gps else { return };
        self.time_s.push(f[ti] as f64 / US_PER_S);
        for (col, &(src, scale)) in self.values.iter_mut().zip(&self.sources) {
            let v = match src {
                Source::Gps(i) => f[i] as f64,
                _ => f64::NAN,
            };
            col.push(scale.apply(v));
        }
    }
}

/// Values a predictor may need besides the frame history.
struct Context {
    minthrottle: i64,
    vbatref: i64,
    motor_low: i64,
    motor0: Option<usize>,
    home: Option<[i64; 2]>,
    last_main_time: Option<i64>,
    skipped: i64,
}

/// Decodes the frames of `def` at the cursor into `out`.
fn parse_frame(
    def: &FrameDef,
    ctx: &Context,
    c: &mut Cursor<'_>,
    out: &mut [i64],
    prev: Option<&[i64]>,
    prev2: Option<&[i64]>,
) -> R<()> {
    let mut vals = [0i64; 8];
    for step in &def.plan {
        let (start, n) = match *step {
            Step::Increment(i) => {
                let v = ctx.skipped + 1 + prev.map_or(0, |p| p[i]);
                out[i] = wrap(v, def.signed[i]);
                continue;
            }
            Step::One(i, e) => {
                vals[0] = match e {
                    Enc::Svb => c.svb()? as i64,
                    Enc::Uvb => c.uvb()? as i64,
                    Enc::Neg14 => c.neg_14bit()? as i64,
                    _ => 0,
                };
                (i, 1)
            }
            Step::Group(i, e, n) => {
                // Groups are built only for the three group encodings.
                match e {
                    Enc::Tag2_3S32 => c.tag2_3s32(&mut vals)?,
                    Enc::Tag8_4S16 => c.tag8_4s16(&mut vals)?,
                    _ => c.tag8_8svb(n, &mut vals)?,
                }
                (i, n)
            }
        };
        for (k, &raw) in vals.iter().enumerate().take(n) {
            let i = start + k;
            let v = predict(def, ctx, i, raw, out, prev, prev2);
            out[i] = wrap(v, def.signed[i]);
        }
    }
    Ok(())
}

#[inline]
fn wrap(v: i64, signed: bool) -> i64 {
    if signed {
        v as i32 as i64
    } else {
        v as u32 as i64
    }
}

#[inline]
fn predict(
    def: &FrameDef,
    ctx: &Context,
    i: usize,
    v: i64,
    cur: &[i64],
    prev: Option<&[i64]>,
    prev2: Option<&[i64]>,
) -> i64 {
    match def.predictor[i] {
        P_ZERO => v,
        P_PREVIOUS => v + prev.map_or(0, |p| p[i]),
        P_STRAIGHT_LINE => match prev {
            Some(p) => v + 2 * p[i] - prev2.map_or(p[i], |q| q[i]),
            None => v,
        },
        P_AVERAGE_2 => match prev {
            Some(p) => v + (p[i] + prev2.map_or(p[i], |q| q[i])) / 2,
            None => v,
        },
        P_MINTHROTTLE => v + ctx.minthrottle,
        P_MOTOR_0 => v + ctx.motor0.map_or(0, |m| cur[m]),
        P_INCREMENT => v + ctx.skipped + 1 + prev.map_or(0, |p| p[i]),
        // Without a home frame yet the value is meaningless; the caller drops the frame.
        P_HOME_COORD => v + ctx.home.map_or(0, |h| h[def.home_slot[i] as usize]),
        P_1500 => v + 1500,
        P_VBATREF => v + ctx.vbatref,
        P_LAST_MAIN_FRAME_TIME => v + ctx.last_main_time.unwrap_or(0),
        P_MINMOTOR => v + ctx.motor_low,
        _ => v,
    }
}

/// Reads an event frame; `Ok(Some((iteration, time)))` for "logging resumed", `Ok(None)` for
/// the others, with `end` set when it is the end-of-log event.
fn parse_event(c: &mut Cursor<'_>, end: &mut bool) -> R<Option<(u32, u32)>> {
    match c.byte()? {
        0 | 15 | 40 => {
            c.uvb()?;
        }
        13 => {
            if c.byte()? > 127 {
                c.bytes(4)?;
            } else {
                c.svb()?;
            }
        }
        14 => {
            let iteration = c.uvb()?;
            let time = c.uvb()?;
            return Ok(Some((iteration, time)));
        }
        30 => {
            c.uvb()?;
            c.uvb()?;
        }
        255 => {
            if c.bytes(10)? != b"End of log" {
                return Err(Stop::Bad);
            }
            // INAV appends " (disarm reason:N)" before the terminating NUL.
            let mut tail = Vec::new();
            loop {
                let b = c.byte()?;
                if b == 0 {
                    break;
                }
                tail.push(b);
                if tail.len() > 32 {
                    return Err(Stop::Bad);
                }
            }
            let inav_reason = tail.starts_with(b" (disarm reason:") && tail.ends_with(b")");
            if !(tail.is_empty() || inav_reason) {
                return Err(Stop::Bad);
            }
            *end = true;
        }
        _ => return Err(Stop::Bad),
    }
    Ok(None)
}

/// Frames dropped by the sampling pattern between the last main frame and the next one
/// (`shouldHaveFrame` of blackbox-tools), from the table made with the header.
fn skipped_frames(h: &Header, last: Option<u32>) -> i64 {
    last.map_or(0, |l| h.skip_after[(l % h.i_interval) as usize] as i64)
}

/// For each iteration index modulo the I interval, how many iterations after it are not
/// logged before the next one that is: blackbox-tools' `shouldHaveFrame(k)` is
/// `(k % I + num - 1) % denom < num`, which repeats every I iterations.
fn skip_table(i_interval: u32, p_num: u32, p_denom: u32) -> Vec<u32> {
    let should = |k: u32| (k % i_interval + p_num - 1) % p_denom < p_num;
    // Iteration I (like every multiple of I) is an intra frame, so it is logged.
    let mut next = i_interval;
    let mut table = vec![0; i_interval as usize];
    for r in (0..i_interval).rev() {
        table[r as usize] = next - r - 1;
        if should(r) {
            next = r;
        }
    }
    table
}

/// Decodes one log from its data start to `end`, handing accepted frames to `sink`.
fn run(h: &Header, bytes: &[u8], end: usize, sink: &mut dyn Sink) -> Skips {
    let n = h.main.names.len();
    let (mut cur, mut prev, mut prev2) = (vec![0i64; n], vec![0i64; n], vec![0i64; n]);
    let mut have_prev = false;
    let mut valid = false;
    let mut last_iter: Option<u32> = None;
    let mut last_time: Option<i64> = None;
    let mut rollover: i64 = 0;
    let mut home: Option<[i64; 2]> = None;
    let mut slow = vec![0i64; h.slow.as_ref().map_or(0, |s| s.names.len())];
    let mut gps = vec![0i64; h.gps.as_ref().map_or(0, |g| g.names.len())];
    let mut home_buf = vec![0i64; h.home.as_ref().map_or(0, |g| g.names.len())];
    let mut skips = Skips::default();
    let mut resyncing = false;
    let data = &bytes[..end];
    let mut pos = h.data_start;

    // The 32-bit µs clock wrapped when a time is below the last main frame's (modulo 2^32) by
    // less than the plausible jump. Only main frames move the count of wraps: blackbox-tools
    // also counts a wrap seen first in a GPS frame, and then counts it again at the next main
    // frame, which loses the rest of the log.
    let unwrap_time = |t: i64, last_time: Option<i64>, rollover: &mut i64, main: bool| -> i64 {
        let t32 = t as u32;
        let mut wraps = *rollover;
        if let Some(lt) = last_time {
            let l32 = lt as u32;
            if t32 < l32 && (t32.wrapping_sub(l32) as i64) < MAX_TIME_JUMP_US {
                wraps += 1 << 32;
            }
        }
        if main {
            *rollover = wraps;
        }
        t32 as i64 + wraps
    };

    while pos < end {
        let kind = data[pos];
        if !is_frame_byte(kind) {
            if !resyncing {
                skips.damaged(pos);
                resyncing = true;
            }
            skips.skipped_bytes += 1;
            valid = false;
            have_prev = false;
            pos += 1;
            continue;
        }
        let mut c = Cursor {
            b: data,
            pos: pos + 1,
        };
        let ctx = Context {
            minthrottle: h.minthrottle,
            vbatref: h.vbatref,
            motor_low: h.motor_low,
            motor0: h.motor0,
            home,
            last_main_time: have_prev.then(|| prev[h.time]),
            skipped: if kind == b'P' {
                skipped_frames(h, last_iter)
            } else {
                0
            },
        };
        let mut log_end = false;
        let mut resume = None;
        let result: R<()> = match kind {
            b'I' => parse_frame(
                &h.main,
                &ctx,
                &mut c,
                &mut cur,
                have_prev.then_some(&prev[..]),
                None,
            ),
            b'P' => parse_frame(
                &h.inter,
                &ctx,
                &mut c,
                &mut cur,
                have_prev.then_some(&prev[..]),
                have_prev.then_some(&prev2[..]),
            ),
            b'S' => match &h.slow {
                Some(d) => parse_frame(d, &ctx, &mut c, &mut slow, None, None),
                None => Err(Stop::Bad),
            },
            b'G' => match &h.gps {
                Some(d) => parse_frame(d, &ctx, &mut c, &mut gps, None, None),
                None => Err(Stop::Bad),
            },
            b'H' => match &h.home {
                Some(d) => parse_frame(d, &ctx, &mut c, &mut home_buf, None, None),
                None => Err(Stop::Bad),
            },
            _ => parse_event(&mut c, &mut log_end).map(|r| resume = r),
        };
        let len = c.pos - (pos + 1);
        let complete = result.is_ok()
            && len <= MAX_FRAME_BYTES
            && (log_end || c.pos == end || is_frame_byte(data[c.pos]));
        if !complete {
            if !resyncing {
                skips.damaged(pos);
                resyncing = true;
            }
            if result == Err(Stop::Eof) {
                skips.truncated_at = Some(pos as u64);
            }
            skips.skipped_bytes += 1;
            valid = false;
            have_prev = false;
            pos += 1;
            continue;
        }
        resyncing = false;
        pos = c.pos;
        match kind {
            b'I' | b'P' => {
                cur[h.time] = unwrap_time(cur[h.time], last_time, &mut rollover, true);
                let iter = cur[h.iteration] as u32;
                let plausible = |li: Option<u32>, lt: Option<i64>| match (li, lt) {
                    (Some(li), Some(lt)) => {
                        let t = cur[h.time];
                        iter >= li
                            && (iter as u64) < li as u64 + MAX_ITERATION_JUMP
                            && t >= lt
                            && t < lt + MAX_TIME_JUMP_US
                    }
                    _ => true,
                };
                if kind == b'I' {
                    valid = plausible(last_iter, last_time);
                } else if valid && !plausible(last_iter, last_time) {
                    valid = false;
                }
                if valid {
                    last_iter = Some(iter);
                    last_time = Some(cur[h.time]);
                    sink.main(&cur);
                    if kind == b'I' {
                        prev.copy_from_slice(&cur);
                        prev2.copy_from_slice(&cur);
                    } else {
                        std::mem::swap(&mut prev, &mut prev2);
                        prev.copy_from_slice(&cur);
                    }
                    have_prev = true;
                } else {
                    skips.rejected_frames += 1;
                    have_prev = false;
                }
            }
            b'S' => sink.slow(&slow),
            b'G' => {
                if let Some(ti) = h.gps_time {
                    gps[ti] = unwrap_time(gps[ti], last_time, &mut rollover, false);
                }
                if home.is_none() && h.gps.as_ref().is_some_and(|g| g.uses(P_HOME_COORD)) {
                    skips.rejected_frames += 1;
                } else {
                    sink.gps(&gps);
                }
            }
            b'H' => home = Some([home_buf[h.home_index[0]], home_buf[h.home_index[1]]]),
            _ => {
                if let Some((iteration, time)) = resume {
                    last_iter = Some(iteration);
                    last_time = Some(time as i64 + rollover);
                }
                if log_end {
                    break;
                }
            }
        }
    }
    skips
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(lines: &str) -> Header {
        let mut b = MARKER.to_vec();
        b.extend_from_slice(lines.as_bytes());
        let end = b.len();
        parse_header(&b, 0, end, 0).unwrap()
    }

    const FIELDS: &str = "H Data version:2\nH I interval:32\nH P interval:1/4\n\
        H Field I name:loopIteration,time,gyroADC[0]\nH Field I signed:0,0,1\n\
        H Field I predictor:0,0,0\nH Field I encoding:1,1,0\n\
        H Field P predictor:6,2,3\nH Field P encoding:9,0,0\n";

    #[test]
    fn skipped_frames_follow_the_p_interval() {
        let h = header(FIELDS);
        assert_eq!((h.p_num, h.p_denom, h.i_interval), (1, 4, 32));
        // After iteration 0 the next logged one is 4: three skipped.
        assert_eq!(skipped_frames(&h, Some(0)), 3);
        assert_eq!(skipped_frames(&h, Some(28)), 3);
        assert_eq!(skipped_frames(&h, None), 0);
        // Betaflight 4 writes "P interval:N" for one frame in N.
        let h = header(&FIELDS.replace("1/4", "2"));
        assert_eq!((h.p_num, h.p_denom), (1, 2));
        assert_eq!(skipped_frames(&h, Some(2)), 1);
    }

    #[test]
    fn header_errors_name_the_problem() {
        let mut b = MARKER.to_vec();
        b.extend_from_slice(FIELDS.replace("H Field P encoding:9,0,0\n", "").as_bytes());
        let e = parse_header(&b, 0, b.len(), 0).unwrap_err();
        assert!(e.reason.contains("Field P encoding"), "{}", e.reason);
        let mut b = MARKER.to_vec();
        b.extend_from_slice(
            FIELDS
                .replace("encoding:1,1,0", "encoding:1,1,5")
                .as_bytes(),
        );
        let e = parse_header(&b, 0, b.len(), 0).unwrap_err();
        assert!(
            e.reason.contains("gyroADC[0]") && e.reason.contains("encoding 5"),
            "{}",
            e.reason
        );
        let mut b = MARKER.to_vec();
        b.extend_from_slice(b"H Data version:2\nH I interv");
        let e = parse_header(&b, 0, b.len(), 0).unwrap_err();
        assert!(e.truncated && e.offset == b.len() as u64, "{e:?}");
    }

    #[test]
    fn units_apply_gyro_scale_and_acc_1g() {
        let h = header(&format!(
            "{FIELDS}H gyro_scale:0x3f800000\nH acc_1G:2048\nH Firmware type:Cleanflight\n"
        ));
        let g = unit_rule(&h, "gyroADC[1]", Source::Main(2));
        assert_eq!(
            (g.si, g.scale),
            (Unit::Si("rad/s"), Scale::Times(PI / 180.0))
        );
        assert_eq!(g.logged, Unit::Raw("deg/s".into()));
        let a = unit_rule(&h, "accSmooth[2]", Source::Main(0));
        assert_eq!(
            (a.si, a.scale),
            (Unit::Si("m/s^2"), Scale::Times(9.80665 / 2048.0))
        );
        let t = unit_rule(&h, "rcCommand[3]", Source::Main(0));
        assert!(matches!(t.si, Unit::Raw(ref s) if s.contains("throttle")));
        let h = header(&format!(
            "{FIELDS}H gyro_scale:0x3f800000\nH blackbox_high_resolution:1\n"
        ));
        let g = unit_rule(&h, "gyroUnfilt[0]", Source::Main(2));
        assert_eq!(g.scale, Scale::Times(PI / 180.0 / 10.0));
    }
}
