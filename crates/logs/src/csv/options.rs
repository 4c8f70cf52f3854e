//! What a read asks for and what it returns: the input, the column requests, the options, and
//! the [`Table`] of SI columns.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::csv::error::{InputError, Location};
use crate::csv::time::{TimePolicy, TimeReport};
use crate::csv::units::{Quantity, Unit, UnitSuffix, split_name_unit};

/// Bytes read and parsed per step.
pub const BLOCK_BYTES: usize = 16 << 20;

/// The longest line the reader accepts, bytes (64 MiB: a header of a million columns fits).
/// A longer line is an error naming it; so a gzip stream of endless bytes without a line end
/// (10 GB of zeros in 10 MB) stops after this much, instead of filling the memory.
pub const MAX_LINE_BYTES: usize = 64 << 20;

/// The most lines (blank and comment lines included) parsed in one block: the block's row
/// windows are sized by its line ends, so this bounds their memory (8 MiB per column) even
/// for a run of billions of blank lines.
pub const MAX_BLOCK_LINES: usize = 1 << 20;

/// Rows a streamed read ([`crate::csv::CsvReader::blocks`]) holds back at its start, when no
/// rate is given, to learn the nominal time step from their median step (the whole-table read
/// learns it from the whole log; the two agree for logs of up to this many rows).
pub const STREAM_LOOKAHEAD_ROWS: usize = 1 << 20;

/// Names recognized as the time column when none is named (compared without case, after the
/// unit is split off: `t[s]`, `Time (s)`, `time[ms]`).
pub const TIME_COLUMN_NAMES: &[&str] = &["t", "time"];

/// The units listed in "unknown unit" messages.
pub(super) const KNOWN_UNITS: &str = "s ms us ns, rad/s mrad/s deg/s dps deg/h, rad/s^2 deg/s^2, m/s^2 g mg ug, rad mrad deg, m mm, Hz, 1";

/// Where a log comes from: a file (gzip when its name ends in `.gz`) or standard input
/// (gzip when it starts with the gzip magic bytes).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Input {
    /// A file.
    Path(PathBuf),
    /// Standard input.
    Stdin,
}

impl Input {
    /// `-` is standard input, anything else a path.
    pub fn from_arg(arg: &str) -> Input {
        if arg == "-" {
            Input::Stdin
        } else {
            Input::Path(PathBuf::from(arg))
        }
    }

    /// The name used in messages: the path as given, or `<stdin>`.
    pub fn display_name(&self) -> String {
        match self {
            Input::Path(p) => p.display().to_string(),
            Input::Stdin => "<stdin>".to_string(),
        }
    }
}

impl From<&Path> for Input {
    fn from(path: &Path) -> Self {
        Input::Path(path.to_path_buf())
    }
}

/// A column the command needs: its name in the file and what quantity it must hold.
#[derive(Clone, Debug, PartialEq)]
pub struct ColumnRequest {
    /// The name without unit (`gyro_x`, `gyro_rad[0]`, `Gyroscope X`).
    pub name: String,
    /// The spec as given, for messages.
    pub spec: String,
    /// A unit given in the request, for a header that names none (`gx1[rad/s]` for the
    /// MIMU4444 files' `gx1`). It must agree with the header's unit if the header has one.
    pub unit: Option<Unit>,
    /// What the command needs; decides the SI conversion and the default unit.
    pub quantity: Quantity,
    /// Whether NaN, ±inf and empty cells (read as NaN) are accepted.
    pub allow_non_finite: bool,
}

impl ColumnRequest {
    /// Parses a spec as a user types it: a column name, with or without the unit suffix
    /// (`gyro_x`, `gyro_x[deg/s]`, `gyro_rad[0][rad/s]`, `Gyroscope X (deg/s)`).
    pub fn parse(spec: &str, quantity: Quantity) -> Result<ColumnRequest, InputError> {
        let split = split_name_unit(spec);
        let unit = match split.unit {
            UnitSuffix::None => None,
            UnitSuffix::Known(unit) => Some(unit),
            UnitSuffix::Unknown(unit) => {
                return Err(InputError::UnknownUnit {
                    at: Location::file(&format!("column {spec:?}")),
                    unit,
                    known: KNOWN_UNITS,
                });
            }
        };
        Ok(ColumnRequest {
            name: split.name,
            spec: spec.to_string(),
            unit,
            quantity,
            allow_non_finite: false,
        })
    }

    /// Accepts NaN, ±inf and empty cells (as NaN) in this column.
    pub fn allow_non_finite(mut self) -> Self {
        self.allow_non_finite = true;
        self
    }
}

/// Where the time base comes from.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum TimeSource {
    /// A column named as in [`TIME_COLUMN_NAMES`] if there is one, else
    /// [`ReadOptions::rate_hz`], else an error.
    #[default]
    Auto,
    /// This column (a spec as for [`ColumnRequest::parse`], default unit s).
    Column(String),
    /// No time column: uniform samples at [`ReadOptions::rate_hz`] (which must be given).
    RateOnly,
}

/// How to read a log.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// Field delimiter (`b','`).
    pub delimiter: u8,
    /// Lines starting with this byte are skipped (`Some(b'#')`).
    pub comment: Option<u8>,
    /// Whether the first line (after comments) names the columns.
    pub has_header: bool,
    /// Where the time base comes from.
    pub time: TimeSource,
    /// The sample rate, Hz: the time base when there is no time column, otherwise the
    /// nominal rate the stamps are checked against.
    pub rate_hz: Option<f64>,
    /// How time stamps are checked and repaired.
    pub time_policy: TimePolicy,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            delimiter: b',',
            comment: Some(b'#'),
            has_header: true,
            time: TimeSource::Auto,
            rate_hz: None,
            time_policy: TimePolicy::default(),
        }
    }
}

/// One column of a [`Table`], in SI units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Column {
    /// The name without unit, as in the file (`gyro_x`).
    pub name: String,
    /// The header cell as written (`gyro_x[deg/s]`), or the name for a headerless file.
    pub header: String,
    /// The unit the file used (after defaults); values were converted from it.
    pub unit: Unit,
    /// The quantity; `values` are in its SI unit ([`Quantity::si_unit`]).
    pub quantity: Quantity,
    /// The values in SI units.
    #[serde(skip)]
    pub values: Vec<f64>,
}

/// The time base of a [`Table`].
#[derive(Clone, Debug, PartialEq)]
pub enum TimeAxis {
    /// Uniform samples at a stated rate, starting at 0 s.
    Uniform {
        /// Sample rate, Hz.
        rate_hz: f64,
        /// Number of samples.
        samples: usize,
    },
    /// Stamps from a time column, s, after the checks of [`crate::csv::time`].
    Stamps(Vec<f64>),
}

impl TimeAxis {
    /// Number of samples.
    pub fn samples(&self) -> usize {
        match self {
            TimeAxis::Stamps(t) => t.len(),
            TimeAxis::Uniform { samples, .. } => *samples,
        }
    }
}

/// A log read into memory: the requested columns in SI units, the time base and what the time
/// check found.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// The input's display name.
    pub source: String,
    /// The requested columns, in request order (the time column is not among them unless it
    /// was requested too).
    pub columns: Vec<Column>,
    /// The time base.
    pub time: TimeAxis,
    /// The sample rate, Hz (given, or measured from the stamps: see [`TimeReport`]).
    pub sample_rate_hz: f64,
    /// What the time check found and did.
    pub time_report: TimeReport,
}

impl Table {
    /// Number of samples (rows after the time repair).
    pub fn len(&self) -> usize {
        self.time.samples()
    }

    /// Whether the table has no samples (never true for a table returned by the reader).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The column with this name (without unit) or this header text.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns
            .iter()
            .find(|c| c.name == name || c.header == name)
    }

    /// The SI values of a column, by name; see [`Table::column`].
    pub fn values(&self, name: &str) -> Option<&[f64]> {
        self.column(name).map(|c| c.values.as_slice())
    }

    /// The time of every sample, s (stamps, or `i / rate`).
    pub fn times_s(&self) -> Vec<f64> {
        match &self.time {
            TimeAxis::Stamps(t) => t.clone(),
            TimeAxis::Uniform { rate_hz, samples } => {
                (0..*samples).map(|i| i as f64 / rate_hz).collect()
            }
        }
    }

    /// Duration from the first to the last sample, s.
    pub fn duration_s(&self) -> f64 {
        match &self.time {
            TimeAxis::Stamps(t) if !t.is_empty() => t[t.len() - 1] - t[0],
            TimeAxis::Stamps(_) => 0.0,
            TimeAxis::Uniform { rate_hz, samples } => samples.saturating_sub(1) as f64 / rate_hz,
        }
    }
}
