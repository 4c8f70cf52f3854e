//! Readers for flight-controller logs: PX4 ULog (`.ulg`) and the blackbox logs of Betaflight,
//! INAV and EmuFlight (`.bbl`, `.bfl`, `.txt`), into time-stamped `f64` columns whose units are
//! stated.
//!
//! ```no_run
//! use gyroaid_logs::{Request, Scaling};
//!
//! let log = gyroaid_logs::open("flight.ulg")?;
//! let table = log.read(&Request::fields(["gyro_rad[0..2]"]).topic("sensor_combined"))?;
//! for c in &table.columns {
//!     println!("{} [{}]: {} samples", c.name, c.unit, c.values.len());
//! }
//! if !table.skips.is_clean() {
//!     eprintln!("{}", table.skips.summary());
//! }
//! # Ok::<(), gyroaid_logs::Error>(())
//! ```
//!
//! # What the readers promise
//!
//! - **Format by content.** [`detect`] looks at the bytes (the ULog magic, the blackbox start
//!   line), never at the file name.
//! - **Time from the format.** ULog topics are timed by their `timestamp` field (µs since boot),
//!   blackbox main frames by their `time` field (µs since boot, with the 32-bit wrap undone as
//!   blackbox-tools does); both become seconds since boot. Nothing is guessed from a sample rate.
//! - **Units stated.** Every [`Column`] carries a [`Unit`]. Under [`Scaling::Si`] physical
//!   quantities are in SI with the header's scale factors applied: blackbox `gyroADC`,
//!   `gyroUnfilt` and the rate `setpoint`s are multiplied by `gyro_scale` and π/180 (rad/s),
//!   `accSmooth` is divided by `acc_1G` and multiplied by g₀ = 9.80665 (m/s²), ULog gauss become
//!   tesla. Quantities without a physical unit (throttle, motor commands, PID terms, `debug`) keep
//!   their logged numbers and say what they are. [`Scaling::AsLogged`] returns every number as
//!   stored.
//! - **Damage is skipped and counted, never fatal.** A corrupt blackbox frame or ULog message is
//!   skipped by the format's own resync rules, and [`Skips`] says how many and from which byte.
//!   A file that cannot be read at all (a cut header, no definitions) is an [`Error`] naming the
//!   file and the byte offset.
//! - **Several flights in one file.** A blackbox file may hold several logs (one per arming);
//!   [`Request::log`] picks one by index, counted from 0 in file order.
//!
//! Selection spellings are the same for both formats: an exact field (`gyro_rad[0]`,
//! `rcCommand[3]`), a range with both ends included (`gyroADC[0..2]`), or a whole array by its
//! base name (`gyroUnfilt`, `motor`, `motor[..]`). Blackbox also knows `throttle` for
//! `rcCommand[3]`. ULog topics with several instances are named `name:N` (`sensor_gyro:1`); the
//! bare name is instance 0.

mod blackbox;
#[cfg(feature = "columnar")]
pub mod columnar;
pub mod csv;
mod error;
pub mod select;
mod ulog;
mod unit;

/// How many topics or fields an error message lists before it says how many more there are.
pub(crate) const FIELD_LIST_CAP: usize = 24;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use error::Error;
pub use unit::{Scaling, Unit};

/// The log formats the readers know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// PX4 ULog.
    Ulog,
    /// The blackbox format of Betaflight, INAV, EmuFlight (and their Cleanflight ancestor).
    Blackbox,
}

impl Format {
    /// A name for messages: `"PX4 ULog"` or `"blackbox"`.
    pub fn name(self) -> &'static str {
        match self {
            Format::Ulog => "PX4 ULog",
            Format::Blackbox => "blackbox",
        }
    }
}

/// The format of `bytes` by content: a ULog starts with its magic bytes; a blackbox file
/// contains the blackbox start line (usually at byte 0, but flash dumps may have other data
/// first). `None` for anything else (CSV text, for example).
pub fn detect(bytes: &[u8]) -> Option<Format> {
    if bytes.starts_with(&ulog::MAGIC) {
        Some(Format::Ulog)
    } else if blackbox::contains_log(bytes) {
        Some(Format::Blackbox)
    } else {
        None
    }
}

/// Reads the file at `path` and opens it as the format its content shows.
pub fn open(path: impl AsRef<Path>) -> Result<Log, Error> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.into(),
        source,
    })?;
    from_bytes(path, bytes)
}

/// Opens a log already in memory; `path` names it in messages.
pub fn from_bytes(path: impl Into<PathBuf>, bytes: Vec<u8>) -> Result<Log, Error> {
    let path = path.into();
    let inner = match detect(&bytes) {
        Some(Format::Ulog) => Inner::Ulog(ulog::Ulog::parse(&path, bytes)?),
        Some(Format::Blackbox) => Inner::Blackbox(blackbox::Blackbox::parse(&path, bytes)?),
        None => {
            // A file cut inside the ULog magic or the blackbox start line.
            if !bytes.is_empty()
                && (ulog::MAGIC.starts_with(&bytes) || blackbox::MARKER.starts_with(&bytes))
            {
                return Err(Error::Truncated {
                    path,
                    offset: bytes.len() as u64,
                    context: "the file ends inside the first line or magic bytes of a log".into(),
                });
            }
            return Err(Error::UnknownFormat {
                start: escape_start(&bytes),
                path,
            });
        }
    };
    Ok(Log { path, inner })
}

fn escape_start(bytes: &[u8]) -> String {
    if bytes.is_empty() {
        return "nothing (the file is empty)".into();
    }
    let head = &bytes[..bytes.len().min(24)];
    let text: String = head.escape_ascii().to_string();
    format!(
        "\"{text}\"{}",
        if bytes.len() > head.len() { "..." } else { "" }
    )
}

/// An opened log.
#[derive(Debug)]
pub struct Log {
    path: PathBuf,
    inner: Inner,
}

#[derive(Debug)]
enum Inner {
    Ulog(ulog::Ulog),
    Blackbox(blackbox::Blackbox),
}

/// What to read: which log of the file, which topic, which fields, in which units.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Request {
    /// Index of the log in a multi-log file, from 0 (always 0 for ULog).
    pub log_index: usize,
    /// The topic: a ULog message name (`sensor_combined`, `sensor_gyro:1`) or a blackbox frame
    /// kind (`main`, `gps`). `None` picks the one topic that has all the fields (blackbox:
    /// `main` first).
    pub topic: Option<String>,
    /// Field selections (see the crate docs for the spellings). Empty reads every field of the
    /// topic except its time.
    pub fields: Vec<String>,
    /// SI or as logged.
    pub scaling: Scaling,
}

impl Request {
    /// A request for these fields, in SI, from log 0, topic chosen by the fields.
    pub fn fields<I, S>(fields: I) -> Request
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        Request {
            fields: fields.into_iter().map(Into::into).collect(),
            ..Request::default()
        }
    }

    /// The same request from topic `topic`.
    pub fn topic(mut self, topic: impl Into<String>) -> Request {
        self.topic = Some(topic.into());
        self
    }

    /// The same request from log `index` of a multi-log file.
    pub fn log(mut self, index: usize) -> Request {
        self.log_index = index;
        self
    }

    /// The same request with this scaling.
    pub fn scaling(mut self, scaling: Scaling) -> Request {
        self.scaling = scaling;
        self
    }
}

/// Time-stamped columns read from one topic.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Where the data came from, for messages: `"sample.ulg, topic sensor_combined"`.
    pub source: String,
    /// Time of each sample, seconds since boot of the flight controller.
    pub time_s: Vec<f64>,
    /// The selected fields, in request order, each as long as `time_s`.
    pub columns: Vec<Column>,
    /// What was skipped while decoding (for blackbox: this log; for ULog: the file).
    pub skips: Skips,
}

/// One named column with its unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// The field name as the log spells it (`gyroADC[0]`, `gyro_rad[2]`).
    pub name: String,
    /// The unit of `values`.
    pub unit: Unit,
    /// One value per sample. Blackbox slow-frame fields are held from their last frame and are
    /// NaN before the first one.
    pub values: Vec<f64>,
}

/// A topic of a log and its fields.
#[derive(Clone, Debug, PartialEq)]
pub struct TopicInfo {
    /// The message name (ULog) or frame kind (`main`, `gps`).
    pub name: String,
    /// The ULog multi-instance index; `None` for blackbox.
    pub instance: Option<u8>,
    /// Samples that decoded.
    pub samples: usize,
    /// First and last sample time (s since boot), when there are samples and a time field.
    pub span_s: Option<(f64, f64)>,
    /// The fields, in log order.
    pub fields: Vec<FieldInfo>,
}

impl TopicInfo {
    /// How to name this topic in a [`Request`]: `name`, or `name:N` for ULog instance N > 0.
    pub fn id(&self) -> String {
        ulog::topic_id(&self.name, self.instance.unwrap_or(0))
    }
}

/// A field of a topic.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldInfo {
    /// The name as the log spells it.
    pub name: String,
    /// Its unit under [`Scaling::Si`].
    pub unit: Unit,
    /// How it is stored: a ULog C type (`float`, `uint64_t`) or the blackbox signedness
    /// (`signed`, `unsigned`).
    pub logged_type: String,
}

/// Damage skipped while decoding. All zero for an intact log.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Skips {
    /// Records (blackbox frames, ULog messages) that failed to decode or check and were skipped.
    pub corrupt_records: usize,
    /// Blackbox main frames that decoded but were dropped: inter frames after a corrupt frame
    /// until the next intra frame (they are predicted from a lost frame), and frames whose loop
    /// iteration or time went backwards or leapt ahead (blackbox-tools' checks).
    pub rejected_frames: usize,
    /// Bytes passed over while looking for the next record.
    pub skipped_bytes: u64,
    /// Byte offset of the first damage.
    pub first_damage_at: Option<u64>,
    /// Byte offset where the file ends inside a record (a log cut by power loss).
    pub truncated_at: Option<u64>,
    /// ULog dropout messages: data the logger itself reported lost (not damage of the file).
    pub dropouts: usize,
    /// Their total duration, ms.
    pub dropout_ms: u64,
}

impl Skips {
    /// True when nothing was skipped and no dropout was reported.
    pub fn is_clean(&self) -> bool {
        *self == Skips::default()
    }

    pub(crate) fn damaged(&mut self, offset: usize) {
        self.corrupt_records += 1;
        self.first_damage_at.get_or_insert(offset as u64);
    }

    /// One line in words: `"no damage"`, or the counts.
    pub fn summary(&self) -> String {
        let mut parts = Vec::new();
        if self.corrupt_records > 0 {
            let mut s = format!("{} corrupt record(s) skipped", self.corrupt_records);
            if let Some(at) = self.first_damage_at {
                let _ = write!(s, ", the first at byte {at}");
            }
            parts.push(s);
        }
        if self.skipped_bytes > 0 {
            parts.push(format!("{} byte(s) passed over", self.skipped_bytes));
        }
        if self.rejected_frames > 0 {
            parts.push(format!(
                "{} frame(s) dropped for lost sync or implausible time",
                self.rejected_frames
            ));
        }
        if let Some(at) = self.truncated_at {
            parts.push(format!("the file is cut inside a record at byte {at}"));
        }
        if self.dropouts > 0 {
            parts.push(format!(
                "{} logger dropout(s), {} ms in all",
                self.dropouts, self.dropout_ms
            ));
        }
        if parts.is_empty() {
            "no damage".into()
        } else {
            parts.join("; ")
        }
    }
}

impl Log {
    /// The file this log was read from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its format.
    pub fn format(&self) -> Format {
        match self.inner {
            Inner::Ulog(_) => Format::Ulog,
            Inner::Blackbox(_) => Format::Blackbox,
        }
    }

    /// How many logs the file holds (blackbox: one per arming; ULog: 1).
    pub fn log_count(&self) -> usize {
        match &self.inner {
            Inner::Ulog(_) => 1,
            Inner::Blackbox(b) => b.log_count(),
        }
    }

    fn check_index(&self, index: usize) -> Result<(), Error> {
        let count = self.log_count();
        if index < count {
            Ok(())
        } else {
            Err(Error::NoSuchLog {
                path: self.path.clone(),
                index,
                count,
            })
        }
    }

    /// The topics of log `log_index` with their fields and units (for blackbox this decodes the
    /// log to count its frames).
    pub fn topics(&self, log_index: usize) -> Result<Vec<TopicInfo>, Error> {
        self.check_index(log_index)?;
        match &self.inner {
            Inner::Ulog(u) => Ok(u.topic_infos()),
            Inner::Blackbox(b) => b.topic_infos(&self.path, log_index),
        }
    }

    /// What was skipped decoding log `log_index`.
    pub fn skips(&self, log_index: usize) -> Result<Skips, Error> {
        self.check_index(log_index)?;
        match &self.inner {
            Inner::Ulog(u) => Ok(u.skips().clone()),
            Inner::Blackbox(b) => b.skips(&self.path, log_index),
        }
    }

    /// Reads the request into a table.
    pub fn read(&self, request: &Request) -> Result<Table, Error> {
        self.check_index(request.log_index)?;
        match &self.inner {
            Inner::Ulog(u) => self.read_ulog(u, request),
            Inner::Blackbox(b) => b.read(&self.path, request),
        }
    }

    fn read_ulog(&self, u: &ulog::Ulog, request: &Request) -> Result<Table, Error> {
        let (t, fields) = match &request.topic {
            Some(id) => {
                let (name, instance) = parse_topic_id(id);
                if instance.is_some_and(|i| u.subscribed_without_data(name, i)) {
                    return Err(Error::NoSamples {
                        path: self.path.clone(),
                        topic: id.clone(),
                        skips: format!(
                            "it is subscribed but never logged; {}",
                            u.skips().summary()
                        ),
                    });
                }
                let t = instance
                    .and_then(|i| u.find_topic(name, i))
                    .ok_or_else(|| Error::NoSuchTopic {
                        path: self.path.clone(),
                        topic: id.clone(),
                        available: format!(
                            "the topics are: {}",
                            self.topic_list(0, FIELD_LIST_CAP)
                        ),
                    })?;
                (t, self.resolve_in(u, t, request)?)
            }
            None => self.find_ulog_topic(u, request)?,
        };
        let (time_s, columns) = u.read(&self.path, t, &fields, request.scaling)?;
        let topic = u.id(t);
        if time_s.is_empty() {
            return Err(Error::NoSamples {
                path: self.path.clone(),
                topic,
                skips: u.skips().summary(),
            });
        }
        Ok(Table {
            source: format!("{}, topic {topic}", self.path.display()),
            time_s,
            columns,
            skips: u.skips().clone(),
        })
    }

    /// Field indexes of `request` in ULog topic `t` (all but `timestamp` when none are asked).
    fn resolve_in(&self, u: &ulog::Ulog, t: usize, request: &Request) -> Result<Vec<usize>, Error> {
        let names = u.field_names(t);
        if request.fields.is_empty() {
            return Ok((0..names.len())
                .filter(|&i| names[i] != "timestamp")
                .collect());
        }
        let mut out = Vec::new();
        for spec in &request.fields {
            match select::resolve(spec, &names) {
                Ok(ix) => out.extend(ix),
                Err(field) => {
                    return Err(Error::NoSuchField {
                        path: self.path.clone(),
                        topic: u.id(t),
                        field,
                        available: format!(
                            "its fields are: {}",
                            u.field_listing(t, FIELD_LIST_CAP)
                        ),
                    });
                }
            }
        }
        Ok(out)
    }

    fn find_ulog_topic(
        &self,
        u: &ulog::Ulog,
        request: &Request,
    ) -> Result<(usize, Vec<usize>), Error> {
        let first = request.fields.first().cloned().unwrap_or_default();
        let mut found: Vec<(usize, Vec<usize>)> = Vec::new();
        for t in u.readable_topics() {
            let names = u.field_names(t);
            let all: Option<Vec<usize>> = request
                .fields
                .iter()
                .map(|s| select::resolve(s, &names).ok())
                .collect::<Option<Vec<Vec<usize>>>>()
                .map(|v| v.concat());
            if let (Some(ix), false) = (all, request.fields.is_empty()) {
                // Instances of one message are one choice; instance 0 comes first.
                if !found.iter().any(|(f, _)| u.name(*f) == u.name(t)) {
                    found.push((t, ix));
                }
            }
        }
        match found.len() {
            1 => Ok(found.remove(0)),
            0 => Err(Error::NoSuchField {
                path: self.path.clone(),
                topic: "(any topic)".into(),
                field: first,
                available: format!(
                    "no topic has all of {:?}; name one with a topic; the topics are: {}",
                    request.fields,
                    self.topic_list(0, FIELD_LIST_CAP)
                ),
            }),
            _ => Err(Error::NoSuchTopic {
                path: self.path.clone(),
                topic: "(none given)".into(),
                available: format!(
                    "the fields {:?} are in several topics ({}); name one",
                    request.fields,
                    select::capped_list(found.iter().map(|(t, _)| u.id(*t)), 12)
                ),
            }),
        }
    }

    fn topic_list(&self, log_index: usize, cap: usize) -> String {
        match self.topics(log_index) {
            Ok(ts) => select::capped_list(ts.iter().map(|t| t.id()), cap),
            Err(e) => format!("(unreadable: {e})"),
        }
    }

    /// A description for people: the format, the firmware, each log's topics with their sample
    /// counts, time spans and fields with units, and what was skipped. At most `cap` topics per
    /// log and `cap` fields per topic are listed, then how many more there are. This is what a
    /// tool should print when a requested field is not there.
    pub fn describe(&self, cap: usize) -> String {
        let cap = cap.max(1);
        let mut s = String::new();
        let name = self.path.display();
        match &self.inner {
            Inner::Ulog(u) => {
                let _ = write!(
                    s,
                    "{name}: {} (version {})",
                    Format::Ulog.name(),
                    u.version()
                );
                for key in ["sys_name", "ver_hw", "ver_sw_release_str"] {
                    if let Some(v) = u.info(key) {
                        let _ = write!(s, ", {key} {v}");
                    }
                }
                let _ = writeln!(s, "; {}", u.skips().summary());
                describe_topic_lines(&mut s, "  ", &u.topic_infos(), cap);
            }
            Inner::Blackbox(b) => {
                let _ = writeln!(
                    s,
                    "{name}: {}, {} log(s)",
                    Format::Blackbox.name(),
                    b.log_count()
                );
                for i in 0..b.log_count() {
                    let _ = write!(s, "  log {i}: {}", b.header_summary(i));
                    match (b.topic_infos(&self.path, i), b.skips(&self.path, i)) {
                        (Ok(ts), Ok(sk)) => {
                            let _ = writeln!(s, "; {}", sk.summary());
                            describe_topic_lines(&mut s, "    ", &ts, cap);
                        }
                        (Err(e), _) | (_, Err(e)) => {
                            let _ = writeln!(s, "; unreadable: {e}");
                        }
                    }
                }
            }
        }
        s
    }
}

fn describe_topic_lines(s: &mut String, indent: &str, topics: &[TopicInfo], cap: usize) {
    for t in topics.iter().take(cap) {
        let _ = write!(s, "{indent}{}: {} sample(s)", t.id(), t.samples);
        if let Some((a, b)) = t.span_s {
            let _ = write!(s, ", {a:.3} to {b:.3} s");
        }
        let _ = writeln!(s, "; {}", field_list(t, cap));
    }
    if topics.len() > cap {
        let _ = writeln!(s, "{indent}... and {} more topic(s)", topics.len() - cap);
    }
}

/// `name [unit], ...`, capped.
fn field_list(t: &TopicInfo, cap: usize) -> String {
    select::capped_list(
        t.fields.iter().map(|f| format!("{} [{}]", f.name, f.unit)),
        cap,
    )
}

/// `name` or `name:N`; `None` for the instance when the suffix is not a number in 0..=255.
fn parse_topic_id(id: &str) -> (&str, Option<u8>) {
    match id.rsplit_once(':') {
        Some((name, n)) => (name, n.parse().ok()),
        None => (id, Some(0)),
    }
}
