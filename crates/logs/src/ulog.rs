//! PX4 ULog (`.ulg`), read against the format specification of the PX4 user guide ("ULog File
//! Format") with pyulog's conventions for names and damage.
//!
//! A file is a 16-byte header (`"ULog"`, `01 12 35`, a version byte, the start time in µs), then
//! messages of `u16` size, `u8` type and payload, little-endian throughout. The definitions
//! section holds flag bits (`B`), formats (`F`), info (`I`, `M`) and parameters (`P`, `Q`); the
//! data section starts at the first subscription (`A`) and holds data (`D`), logged strings (`L`,
//! `C`), sync markers (`S`) and dropouts (`O`).
//!
//! Conventions taken from pyulog (the reference the shipped CSV exports were made with):
//!
//! - Nested and array fields flatten to `name[i]` and `outer.inner`; `_padding*` fields are not
//!   listed.
//! - A data message shorter than its format (up to the last non-padding field) or longer than the
//!   whole format is corrupt and skipped; so is a data message for an unknown subscription.
//! - A message header that cannot be right (type 0, size 0, or over 10,000 bytes with an unknown
//!   type) starts a resync: the reader jumps past the next sync marker (`S` payload
//!   `2F 73 13 20 25 0C BB 12`), or, when the file has none left, steps one byte at a time.
//! - A message cut off by the end of the file in the data section ends the read there (a log cut
//!   by power loss); the samples before it are kept.
//!
//! Each topic's time is its `timestamp` field (µs since boot), converted to seconds.

use std::collections::HashMap;
use std::path::Path;

use crate::error::Error;
use crate::unit::{Scale, TESLA_PER_GAUSS, US_PER_S, UnitRule};
use crate::{Column, FieldInfo, Scaling, Skips, TopicInfo};

/// The first seven bytes of every ULog file.
pub(crate) const MAGIC: [u8; 7] = [b'U', b'L', b'o', b'g', 0x01, 0x12, 0x35];
const SYNC_MAGIC: [u8; 8] = [0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12];
/// pyulog's bound on a plausible message of unknown type.
const MAX_PLAUSIBLE_UNKNOWN_SIZE: usize = 10_000;
/// Nesting depth past which a format is taken as damaged (PX4 messages nest two or three deep).
const MAX_NESTING: usize = 8;

/// The scalar types of ULog fields.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ty {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
    Bool,
    Char,
}

impl Ty {
    fn parse(s: &str) -> Option<Ty> {
        Some(match s {
            "int8_t" => Ty::I8,
            "uint8_t" => Ty::U8,
            "int16_t" => Ty::I16,
            "uint16_t" => Ty::U16,
            "int32_t" => Ty::I32,
            "uint32_t" => Ty::U32,
            "int64_t" => Ty::I64,
            "uint64_t" => Ty::U64,
            "float" => Ty::F32,
            "double" => Ty::F64,
            "bool" => Ty::Bool,
            "char" => Ty::Char,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Ty::I8 | Ty::U8 | Ty::Bool | Ty::Char => 1,
            Ty::I16 | Ty::U16 => 2,
            Ty::I32 | Ty::U32 | Ty::F32 => 4,
            Ty::I64 | Ty::U64 | Ty::F64 => 8,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Ty::I8 => "int8_t",
            Ty::U8 => "uint8_t",
            Ty::I16 => "int16_t",
            Ty::U16 => "uint16_t",
            Ty::I32 => "int32_t",
            Ty::U32 => "uint32_t",
            Ty::I64 => "int64_t",
            Ty::U64 => "uint64_t",
            Ty::F32 => "float",
            Ty::F64 => "double",
            Ty::Bool => "bool",
            Ty::Char => "char",
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Ty::F32 | Ty::F64)
    }

    /// The value at `b[0..size]` (the caller guarantees the length), widened to f64: exact for
    /// every type but 64-bit integers above 2^53.
    #[inline]
    fn get(self, b: &[u8]) -> f64 {
        match self {
            Ty::I8 => b[0] as i8 as f64,
            Ty::U8 | Ty::Bool | Ty::Char => b[0] as f64,
            Ty::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Ty::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Ty::I32 => i32::from_le_bytes(b[..4].try_into().unwrap_or_default()) as f64,
            Ty::U32 => u32::from_le_bytes(b[..4].try_into().unwrap_or_default()) as f64,
            Ty::F32 => f32::from_le_bytes(b[..4].try_into().unwrap_or_default()) as f64,
            Ty::I64 => i64::from_le_bytes(b[..8].try_into().unwrap_or_default()) as f64,
            Ty::U64 => u64::from_le_bytes(b[..8].try_into().unwrap_or_default()) as f64,
            Ty::F64 => f64::from_le_bytes(b[..8].try_into().unwrap_or_default()),
        }
    }
}

/// One flattened field of a topic.
#[derive(Clone, Debug)]
struct Field {
    name: String,
    ty: Ty,
    /// Byte offset within the data payload (after the 2-byte msg_id).
    offset: usize,
}

/// One (message name, instance) pair and where its samples are.
#[derive(Debug)]
struct Topic {
    name: String,
    instance: u8,
    fields: Vec<Field>,
    /// Payload size up to the end of the last non-padding field.
    size_min: usize,
    /// Payload size of the whole format, trailing padding included.
    size_max: usize,
    /// Index into `fields` of `timestamp`.
    timestamp: Option<usize>,
    /// Byte offset in the file of each accepted sample's payload (after msg_id).
    samples: Vec<usize>,
}

/// A parsed format (`F` message): field type, array length, name.
type Format = Vec<(String, Option<usize>, String)>;

/// An opened ULog: the bytes, the topics and where each sample sits.
#[derive(Debug)]
pub(crate) struct Ulog {
    bytes: Vec<u8>,
    version: u8,
    info: Vec<(String, String)>,
    topics: Vec<Topic>,
    skips: Skips,
}

struct Parser<'a> {
    path: &'a Path,
    b: &'a [u8],
    formats: HashMap<String, Format>,
    /// msg_id -> topic index.
    subscriptions: HashMap<u16, usize>,
    topic_index: HashMap<(String, u8), usize>,
    topics: Vec<Topic>,
    info: Vec<(String, String)>,
    skips: Skips,
    in_data: bool,
    sync_left: bool,
    appended: Vec<u64>,
}

impl Ulog {
    pub(crate) fn parse(path: &Path, bytes: Vec<u8>) -> Result<Ulog, Error> {
        if bytes.len() < 16 {
            return Err(Error::Truncated {
                path: path.into(),
                offset: bytes.len() as u64,
                context: "the ULog header needs 16 bytes".into(),
            });
        }
        if bytes[..7] != MAGIC {
            return Err(Error::Malformed {
                path: path.into(),
                offset: 0,
                reason: "not a ULog header".into(),
            });
        }
        let version = bytes[7];
        let mut p = Parser {
            path,
            b: &bytes,
            formats: HashMap::new(),
            subscriptions: HashMap::new(),
            topic_index: HashMap::new(),
            topics: Vec::new(),
            info: Vec::new(),
            skips: Skips::default(),
            in_data: false,
            sync_left: true,
            appended: Vec::new(),
        };
        let first_end = p.first_section_end();
        p.section(16, first_end)?;
        // Appended data (crash dumps and the like, flag bit 0) continues the data section.
        let mut starts = p.appended.clone();
        starts.sort_unstable();
        for (k, &start) in starts.iter().enumerate() {
            let end = starts.get(k + 1).map_or(bytes.len(), |&e| e as usize);
            let start = start as usize;
            if start < first_end || start >= bytes.len() || end > bytes.len() || start > end {
                p.skips.damaged(16);
                continue;
            }
            p.in_data = true;
            p.section(start, end)?;
        }
        if !p.in_data {
            return Err(Error::Truncated {
                path: path.into(),
                offset: bytes.len() as u64,
                context: "the file ends in the definitions section, before any data".into(),
            });
        }
        let Parser {
            mut topics,
            info,
            skips,
            ..
        } = p;
        if topics.is_empty() {
            if let Some(at) = skips.first_damage_at {
                return Err(Error::Malformed {
                    path: path.into(),
                    offset: at,
                    reason: format!(
                        "no topic could be read: the messages are damaged from here on ({})",
                        skips.summary()
                    ),
                });
            }
        }
        topics.sort_by(|a, b| (&a.name, a.instance).cmp(&(&b.name, b.instance)));
        Ok(Ulog {
            bytes,
            version,
            info,
            topics,
            skips,
        })
    }

    pub(crate) fn version(&self) -> u8 {
        self.version
    }

    pub(crate) fn info(&self, key: &str) -> Option<&str> {
        self.info
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    pub(crate) fn skips(&self) -> &Skips {
        &self.skips
    }

    /// The topics with at least one sample (pyulog, too, lists only those).
    pub(crate) fn topic_infos(&self) -> Vec<TopicInfo> {
        self.topics
            .iter()
            .filter(|t| !t.samples.is_empty())
            .map(|t| {
                let span_s = t.timestamp.and_then(|ti| {
                    let f = &t.fields[ti];
                    let first = t.samples.first()?;
                    let last = t.samples.last()?;
                    let at = |o: usize| f.ty.get(&self.bytes[o + f.offset..]) / US_PER_S;
                    Some((at(*first), at(*last)))
                });
                TopicInfo {
                    name: t.name.clone(),
                    instance: Some(t.instance),
                    samples: t.samples.len(),
                    span_s,
                    fields: t
                        .fields
                        .iter()
                        .map(|f| FieldInfo {
                            name: f.name.clone(),
                            unit: unit_rule(&t.name, &f.name, f.ty).si,
                            logged_type: f.ty.name().to_string(),
                        })
                        .collect(),
                }
            })
            .collect()
    }

    /// Index of the topic `name`, instance `instance`, if it has samples.
    pub(crate) fn find_topic(&self, name: &str, instance: u8) -> Option<usize> {
        self.topics
            .iter()
            .position(|t| t.name == name && t.instance == instance && !t.samples.is_empty())
    }

    /// True when the topic is subscribed in the file but has no sample.
    pub(crate) fn subscribed_without_data(&self, name: &str, instance: u8) -> bool {
        self.topics
            .iter()
            .any(|t| t.name == name && t.instance == instance && t.samples.is_empty())
    }

    /// Indexes of the topics with samples, in listing order.
    pub(crate) fn readable_topics(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.topics.len()).filter(|&t| !self.topics[t].samples.is_empty())
    }

    /// The message name of topic `t`.
    pub(crate) fn name(&self, t: usize) -> &str {
        &self.topics[t].name
    }

    /// `name` or `name:N` of topic `t`.
    pub(crate) fn id(&self, t: usize) -> String {
        topic_id(&self.topics[t].name, self.topics[t].instance)
    }

    /// `name [unit], ...` of topic `t`, capped.
    pub(crate) fn field_listing(&self, t: usize, cap: usize) -> String {
        let topic = &self.topics[t];
        crate::select::capped_list(
            topic
                .fields
                .iter()
                .map(|f| format!("{} [{}]", f.name, unit_rule(&topic.name, &f.name, f.ty).si)),
            cap,
        )
    }

    /// The field names of topic `t`, in order.
    pub(crate) fn field_names(&self, t: usize) -> Vec<&str> {
        self.topics[t]
            .fields
            .iter()
            .map(|f| f.name.as_str())
            .collect()
    }

    /// Reads time and the fields `fields` (indexes from [`Ulog::field_names`]) of topic `t`.
    pub(crate) fn read(
        &self,
        path: &Path,
        t: usize,
        fields: &[usize],
        scaling: Scaling,
    ) -> Result<(Vec<f64>, Vec<Column>), Error> {
        let topic = &self.topics[t];
        let Some(ti) = topic.timestamp else {
            return Err(Error::NoSuchField {
                path: path.into(),
                topic: topic_id(&topic.name, topic.instance),
                field: "timestamp".into(),
                available: "a ULog topic needs a timestamp field to be read as a time series"
                    .into(),
            });
        };
        let ts = &topic.fields[ti];
        let time_s: Vec<f64> = topic
            .samples
            .iter()
            .map(|&o| ts.ty.get(&self.bytes[o + ts.offset..]) / US_PER_S)
            .collect();
        let columns = fields
            .iter()
            .map(|&fi| {
                let f = &topic.fields[fi];
                let rule = unit_rule(&topic.name, &f.name, f.ty);
                let (scale, unit) = rule.for_scaling(scaling);
                let values = topic
                    .samples
                    .iter()
                    .map(|&o| scale.apply(f.ty.get(&self.bytes[o + f.offset..])))
                    .collect();
                Column {
                    name: f.name.clone(),
                    unit,
                    values,
                }
            })
            .collect();
        Ok((time_s, columns))
    }
}

/// How a topic is named in requests and listings: `name` for instance 0, `name:N` otherwise.
pub(crate) fn topic_id(name: &str, instance: u8) -> String {
    if instance == 0 {
        name.to_string()
    } else {
        format!("{name}:{instance}")
    }
}

impl Parser<'_> {
    fn malformed(&self, offset: usize, reason: String) -> Error {
        Error::Malformed {
            path: self.path.into(),
            offset: offset as u64,
            reason,
        }
    }

    /// The end of the first section: the first appended-data offset if the flag bits announce
    /// one, else the end of the file. Reads the flag bits message if it is the first message.
    fn first_section_end(&mut self) -> usize {
        let b = self.b;
        if b.len() >= 19 && b[18] == b'B' {
            let size = u16::from_le_bytes([b[16], b[17]]) as usize;
            if size >= 40 && b.len() >= 19 + size {
                let m = &b[19..19 + size];
                let offsets: Vec<u64> = (0..3)
                    .map(|k| {
                        u64::from_le_bytes(m[16 + 8 * k..24 + 8 * k].try_into().unwrap_or_default())
                    })
                    .filter(|&o| o != 0)
                    .collect();
                if m[8] & 1 != 0 && !offsets.is_empty() {
                    self.appended = offsets;
                    let first = *self.appended.iter().min().unwrap_or(&0) as usize;
                    if first > 19 + size && first <= b.len() {
                        return first;
                    }
                    self.skips.damaged(16);
                    self.appended.clear();
                }
            }
        }
        b.len()
    }

    fn section(&mut self, start: usize, end: usize) -> Result<(), Error> {
        let b = &self.b[..end];
        let mut pos = start;
        while pos < end {
            if pos + 3 > end {
                return self.cut(pos, end, "a message header");
            }
            let size = u16::from_le_bytes([b[pos], b[pos + 1]]) as usize;
            let kind = b[pos + 2];
            let body = pos + 3;
            let known = matches!(
                kind,
                b'B' | b'F'
                    | b'I'
                    | b'M'
                    | b'P'
                    | b'Q'
                    | b'A'
                    | b'R'
                    | b'D'
                    | b'L'
                    | b'C'
                    | b'S'
                    | b'O'
            );
            if !known && (kind == 0 || size == 0 || size > MAX_PLAUSIBLE_UNKNOWN_SIZE) {
                if !self.in_data && pos == start {
                    return Err(self.malformed(
                        pos,
                        format!(
                            "the first message after the header is not valid (type byte 0x{kind:02x}, size {size})"
                        ),
                    ));
                }
                self.skips.damaged(pos);
                pos = self.resync(pos + 1, end);
                continue;
            }
            if body + size > end {
                let what = format!(
                    "a '{}' message of {size} bytes starting at byte {pos}",
                    kind as char
                );
                return self.cut(pos, end, &what);
            }
            let m = &b[body..body + size];
            if !self.message(kind, m, body)? {
                self.skips.damaged(pos);
            }
            pos = body + size;
        }
        Ok(())
    }

    /// The file ends inside a message: an error in the definitions, a counted cut in the data.
    fn cut(&mut self, pos: usize, end: usize, what: &str) -> Result<(), Error> {
        if self.in_data {
            self.skips.damaged(pos);
            self.skips.truncated_at = Some(pos as u64);
            self.skips.skipped_bytes += (end - pos) as u64;
            Ok(())
        } else {
            Err(Error::Truncated {
                path: self.path.into(),
                offset: end as u64,
                context: format!("the definitions section ends inside {what}"),
            })
        }
    }

    /// Where reading resumes after a corrupt header at `from - 1`: past the next sync marker if
    /// there is one, else the next byte.
    fn resync(&mut self, from: usize, end: usize) -> usize {
        if self.sync_left {
            if let Some(k) = memchr::memmem::find(&self.b[from..end], &SYNC_MAGIC) {
                let to = from + k + SYNC_MAGIC.len();
                self.skips.skipped_bytes += (to - from + 1) as u64;
                return to;
            }
            self.sync_left = false;
        }
        self.skips.skipped_bytes += 1;
        from
    }

    /// Handles one complete message; `false` when it is damaged (and skipped).
    fn message(&mut self, kind: u8, m: &[u8], at: usize) -> Result<bool, Error> {
        if matches!(kind, b'A' | b'R' | b'D' | b'L' | b'C' | b'S' | b'O') {
            self.in_data = true;
        }
        match kind {
            b'B' => {
                if self.in_data || at != 19 {
                    return Ok(false);
                }
                if m.len() < 40 {
                    return Ok(false);
                }
                // Only "data appended" (bit 0 of byte 0) is understood; other incompatible bits
                // mean a newer format this reader cannot read correctly.
                if m[8] & !1 != 0 || m[9..16].iter().any(|&x| x != 0) {
                    return Err(self.malformed(
                        at,
                        format!(
                            "incompatible flag bits {:02x?} are set: the file uses a ULog feature newer than this reader",
                            &m[8..16]
                        ),
                    ));
                }
                Ok(true)
            }
            b'F' => {
                let Some((name, format)) = parse_format(m) else {
                    return Ok(false);
                };
                self.formats.insert(name, format);
                Ok(true)
            }
            b'I' => {
                if let Some((k, v)) = parse_info(m) {
                    self.info.push((k, v));
                    Ok(true)
                } else {
                    Ok(false)
                }
            }
            b'M' | b'P' | b'Q' | b'L' | b'C' | b'S' => Ok(true),
            b'A' => {
                if m.len() < 4 {
                    return Ok(false);
                }
                let instance = m[0];
                let msg_id = u16::from_le_bytes([m[1], m[2]]);
                let Ok(name) = std::str::from_utf8(trim_nul(&m[3..])) else {
                    return Ok(false);
                };
                let key = (name.to_string(), instance);
                let t = match self.topic_index.get(&key) {
                    Some(&t) => t,
                    None => {
                        let Some(topic) = self.build_topic(name, instance) else {
                            return Ok(false);
                        };
                        self.topics.push(topic);
                        self.topic_index.insert(key, self.topics.len() - 1);
                        self.topics.len() - 1
                    }
                };
                self.subscriptions.insert(msg_id, t);
                Ok(true)
            }
            b'R' => {
                if m.len() < 2 {
                    return Ok(false);
                }
                self.subscriptions.remove(&u16::from_le_bytes([m[0], m[1]]));
                Ok(true)
            }
            b'D' => {
                if m.len() < 2 {
                    return Ok(false);
                }
                let msg_id = u16::from_le_bytes([m[0], m[1]]);
                let Some(&t) = self.subscriptions.get(&msg_id) else {
                    return Ok(false);
                };
                let topic = &mut self.topics[t];
                let n = m.len() - 2;
                if n < topic.size_min || n > topic.size_max {
                    return Ok(false);
                }
                topic.samples.push(at + 2);
                Ok(true)
            }
            b'O' => {
                if m.len() < 2 {
                    return Ok(false);
                }
                self.skips.dropouts += 1;
                self.skips.dropout_ms += u16::from_le_bytes([m[0], m[1]]) as u64;
                Ok(true)
            }
            // A message type added after this reader: skipped, as the specification asks.
            _ => Ok(true),
        }
    }

    fn build_topic(&self, name: &str, instance: u8) -> Option<Topic> {
        let mut fields = Vec::new();
        let mut size_min = 0;
        let size_max = flatten(&self.formats, name, "", 0, 0, &mut fields, &mut size_min)?;
        let timestamp = fields.iter().position(|f| f.name == "timestamp");
        Some(Topic {
            name: name.to_string(),
            instance,
            fields,
            size_min,
            size_max,
            timestamp,
            samples: Vec::new(),
        })
    }
}

/// Appends the fields of format `name` under `prefix` starting at byte `offset`; returns the
/// offset after it. `size_min` tracks the end of the last non-padding field.
fn flatten(
    formats: &HashMap<String, Format>,
    name: &str,
    prefix: &str,
    mut offset: usize,
    depth: usize,
    out: &mut Vec<Field>,
    size_min: &mut usize,
) -> Option<usize> {
    if depth > MAX_NESTING {
        return None;
    }
    let format = formats.get(name)?;
    for (ty_name, len, field) in format {
        let padding = field.starts_with("_padding");
        let count = len.unwrap_or(1);
        match Ty::parse(ty_name) {
            Some(ty) => {
                for i in 0..count {
                    if !padding {
                        let name = match len {
                            Some(_) => format!("{prefix}{field}[{i}]"),
                            None => format!("{prefix}{field}"),
                        };
                        out.push(Field { name, ty, offset });
                        *size_min = offset + ty.size();
                    }
                    offset += ty.size();
                    if offset > u16::MAX as usize {
                        return None;
                    }
                }
            }
            None => {
                for i in 0..count {
                    let inner = match len {
                        Some(_) => format!("{prefix}{field}[{i}]."),
                        None => format!("{prefix}{field}."),
                    };
                    offset = flatten(formats, ty_name, &inner, offset, depth + 1, out, size_min)?;
                    if offset > u16::MAX as usize {
                        return None;
                    }
                }
            }
        }
    }
    Some(offset)
}

fn trim_nul(b: &[u8]) -> &[u8] {
    match b.iter().position(|&c| c == 0) {
        Some(k) => &b[..k],
        None => b,
    }
}

/// `name:type field;type[N] field;...`
fn parse_format(m: &[u8]) -> Option<(String, Format)> {
    let s = std::str::from_utf8(trim_nul(m)).ok()?;
    let (name, body) = s.split_once(':')?;
    if name.is_empty() {
        return None;
    }
    let mut fields = Vec::new();
    for item in body.split(';').filter(|f| !f.is_empty()) {
        let (ty, field) = item.trim().split_once(' ')?;
        let (ty, len) = match ty.split_once('[') {
            Some((t, rest)) => (t, Some(rest.strip_suffix(']')?.parse::<usize>().ok()?)),
            None => (ty, None),
        };
        if field.is_empty() || ty.is_empty() || len.is_some_and(|n| n == 0 || n > u16::MAX as usize)
        {
            return None;
        }
        fields.push((ty.to_string(), len, field.to_string()));
    }
    Some((name.to_string(), fields))
}

/// An `I` message: key length, `"type name"`, value. Strings and integers are kept as text.
fn parse_info(m: &[u8]) -> Option<(String, String)> {
    let klen = *m.first()? as usize;
    let key = std::str::from_utf8(m.get(1..1 + klen)?).ok()?;
    let value = m.get(1 + klen..)?;
    let (ty, name) = key.split_once(' ')?;
    let text = if ty.starts_with("char[") {
        String::from_utf8_lossy(trim_nul(value)).into_owned()
    } else {
        let t = Ty::parse(ty)?;
        if value.len() < t.size() {
            return None;
        }
        let v = t.get(value);
        if t.is_integer() {
            format!("{}", v as i64)
        } else {
            format!("{v}")
        }
    };
    Some((name.to_string(), text))
}

/// Units of the fields of the PX4 topics gyro work reads, from the comments of PX4's `msg/*.msg`
/// definitions (ULog itself stores no units). Time fields follow PX4's naming rule (`timestamp*`
/// in µs); everything else is [`Unit::NotRecorded`].
fn unit_rule(topic: &str, field: &str, ty: Ty) -> UnitRule {
    let same = UnitRule::same;
    let base = field.split('[').next().unwrap_or(field);
    let is_time = base == "timestamp"
        || base.starts_with("timestamp_")
        || base.ends_with("_timestamp")
        || base.ends_with("_timestamp_relative");
    if is_time && ty.is_integer() {
        return UnitRule::micro_seconds();
    }
    if base.ends_with("integral_dt") {
        // Older PX4 logged the integration interval in seconds as a float, newer in µs.
        return if ty.is_integer() {
            UnitRule::micro_seconds()
        } else {
            same("s")
        };
    }
    let gauss = || UnitRule::converted("T", Scale::Times(TESLA_PER_GAUSS), "gauss");
    // Topic names carry an instance suffix in some PX4 versions (`actuator_controls_0`).
    let topic = topic.trim_end_matches(|c: char| c.is_ascii_digit() || c == '_');
    match (topic, base) {
        ("sensor_combined", "gyro_rad") => same("rad/s"),
        ("sensor_combined", "accelerometer_m_s2") => same("m/s^2"),
        ("sensor_combined", "magnetometer_ga") => gauss(),
        ("sensor_combined", "baro_alt_meter") => same("m"),
        ("sensor_combined", "baro_temp_celcius") => same("degC"),
        ("sensor_gyro", "x" | "y" | "z") => same("rad/s"),
        ("sensor_accel", "x" | "y" | "z") => same("m/s^2"),
        ("sensor_mag", "x" | "y" | "z") => gauss(),
        ("sensor_gyro" | "sensor_accel" | "sensor_mag" | "sensor_baro", "temperature") => {
            same("degC")
        }
        ("vehicle_angular_velocity", "xyz") => same("rad/s"),
        ("vehicle_angular_velocity", "xyz_derivative") => same("rad/s^2"),
        ("vehicle_angular_acceleration", "xyz") => same("rad/s^2"),
        ("vehicle_acceleration", "xyz") => same("m/s^2"),
        ("vehicle_attitude", "rollspeed" | "pitchspeed" | "yawspeed") => same("rad/s"),
        ("vehicle_attitude", "q" | "delta_q_reset") => same("1"),
        ("vehicle_rates_setpoint", "roll" | "pitch" | "yaw") => same("rad/s"),
        ("vehicle_rates_setpoint", "thrust" | "thrust_body") => same("1"),
        ("vehicle_attitude_setpoint", "roll_body" | "pitch_body" | "yaw_body") => same("rad"),
        ("vehicle_attitude_setpoint", "q_d" | "thrust" | "thrust_body") => same("1"),
        ("control_state", "x_acc" | "y_acc" | "z_acc") => same("m/s^2"),
        ("control_state", "roll_rate" | "pitch_rate" | "yaw_rate") => same("rad/s"),
        ("control_state", "q") => same("1"),
        ("actuator_controls" | "actuator_motors", "control") => same("1"),
        ("actuator_outputs", "output") => {
            UnitRule::raw("actuator output in the driver's units (us for PWM)")
        }
        _ => UnitRule::not_recorded(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Unit;

    #[test]
    fn formats_parse_with_arrays_and_nested_types() {
        let (name, f) = parse_format(b"esc_status:uint64_t timestamp;esc_report[8] esc;").unwrap();
        assert_eq!(name, "esc_status");
        assert_eq!(f[1], ("esc_report".to_string(), Some(8), "esc".to_string()));
        assert!(parse_format(b"x:float[0] a;").is_none());
        assert!(parse_format(b"x:float").is_none());
        assert!(parse_format(b":float a;").is_none());
    }

    #[test]
    fn flattening_names_offsets_and_padding() {
        let mut formats = HashMap::new();
        for m in [
            &b"inner:int16_t a;uint8_t[2] _padding0;"[..],
            b"outer:uint64_t timestamp;inner[2] in;float[2] v;uint8_t[3] _padding1;",
        ] {
            let (n, f) = parse_format(m).unwrap();
            formats.insert(n, f);
        }
        let mut fields = Vec::new();
        let mut size_min = 0;
        let size = flatten(&formats, "outer", "", 0, 0, &mut fields, &mut size_min).unwrap();
        let names: Vec<_> = fields.iter().map(|f| (f.name.as_str(), f.offset)).collect();
        assert_eq!(
            names,
            [
                ("timestamp", 0),
                ("in[0].a", 8),
                ("in[1].a", 12),
                ("v[0]", 16),
                ("v[1]", 20)
            ]
        );
        assert_eq!((size_min, size), (24, 27));
    }

    #[test]
    fn self_nesting_is_rejected() {
        let mut formats = HashMap::new();
        let (n, f) = parse_format(b"loop:loop inner;").unwrap();
        formats.insert(n, f);
        let (mut fields, mut size_min) = (Vec::new(), 0);
        assert!(flatten(&formats, "loop", "", 0, 0, &mut fields, &mut size_min).is_none());
    }

    #[test]
    fn units_follow_px4_names() {
        assert_eq!(
            unit_rule("sensor_combined", "gyro_rad[1]", Ty::F32).si,
            Unit::Si("rad/s")
        );
        let mag = unit_rule("sensor_combined", "magnetometer_ga[0]", Ty::F32);
        assert_eq!((mag.si, mag.scale), (Unit::Si("T"), Scale::Times(1e-4)));
        let dt = unit_rule("sensor_combined", "gyro_integral_dt", Ty::U32);
        assert_eq!((dt.si, dt.scale), (Unit::Si("s"), Scale::Per(1e6)));
        let dt = unit_rule("sensor_combined", "gyro_integral_dt", Ty::F32);
        assert_eq!((dt.si, dt.scale), (Unit::Si("s"), Scale::Times(1.0)));
        let rel = unit_rule(
            "sensor_combined",
            "accelerometer_timestamp_relative",
            Ty::I32,
        );
        assert_eq!(rel.scale, Scale::Per(1e6));
        assert_eq!(
            unit_rule("actuator_controls_0", "control[3]", Ty::F32).si,
            Unit::Si("1")
        );
        assert_eq!(unit_rule("cpuload", "load", Ty::F32).si, Unit::NotRecorded);
    }
}
