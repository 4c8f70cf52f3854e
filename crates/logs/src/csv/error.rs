//! The errors of reading a CSV log, each naming its culprit: file, line, column.

use std::fmt;

/// Where in an input a problem is: file, line (1-based, as an editor shows it) and, when one
/// cell is at fault, the column (1-based) with its header text.
///
/// Displays as `data.csv:1042:3 (gyro_x[deg/s])`, or `data.csv:1042` without a column, or
/// `data.csv` when no line applies.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file as the user named it (`-` is shown as `<stdin>`).
    pub file: String,
    /// 1-based line number; 0 when the problem concerns the whole file.
    pub line: u64,
    /// 1-based column number and the column's header text, when one column is at fault.
    pub column: Option<(usize, String)>,
}

impl Location {
    /// The whole file.
    pub fn file(file: &str) -> Self {
        Location {
            file: file.to_string(),
            line: 0,
            column: None,
        }
    }

    /// A line of the file.
    pub fn line(file: &str, line: u64) -> Self {
        Location {
            file: file.to_string(),
            line,
            column: None,
        }
    }

    /// One cell: line and 1-based column with its header text.
    pub fn cell(file: &str, line: u64, column: usize, header: &str) -> Self {
        Location {
            file: file.to_string(),
            line,
            column: Some((column, header.to_string())),
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.file)?;
        if self.line > 0 {
            write!(f, ":{}", self.line)?;
            if let Some((column, header)) = &self.column {
                write!(f, ":{column} ({})", shown(header))?;
            }
        } else if let Some((column, header)) = &self.column {
            write!(f, ": column {column} ({})", shown(header))?;
        }
        Ok(())
    }
}

/// A header cell as a location shows it: control characters escaped (no input reaches a
/// terminal as a control sequence), at most 200 bytes, then a count of the rest.
fn shown(header: &str) -> String {
    let mut out = String::new();
    for (i, ch) in header.char_indices() {
        if i >= 200 {
            out.push_str(&format!("... ({} more bytes)", header.len() - i));
            break;
        }
        if ch.is_control() {
            out.extend(ch.escape_default());
        } else {
            out.push(ch);
        }
    }
    out
}

/// Two numbers for a message that says they differ: 9 significant digits, or as many as it
/// takes to tell them apart (a step off by an ulp under `--rate-tolerance 0`).
fn apart(a: f64, b: f64) -> (String, String) {
    if sig(a) != sig(b) {
        (num(sig(a)), num(sig(b)))
    } else {
        (num(a), num(b))
    }
}

/// A number as a message shows it: plain decimals in the usual range, else scientific
/// notation (never the 300 digits of `1e300` written out).
pub fn num(x: f64) -> String {
    let ax = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-5..1e15).contains(&ax) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A number for messages: 9 significant digits, shortest form (`0.01`, not
/// `0.010000000000000002`).
pub(crate) fn sig(x: f64) -> f64 {
    format!("{x:.8e}").parse().unwrap_or(x)
}

/// A problem with an input file: the user can fix it by changing the file or the options.
///
/// Every variant carries a [`Location`]; messages read
/// `data.csv:1042:3 (gyro_x[deg/s]): expected a number, found "abc"`.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file could not be opened or read.
    #[error("{at}: cannot read: {cause}")]
    Io {
        /// The file.
        at: Location,
        /// The operating system's error (part of the message, not a separate cause).
        cause: std::io::Error,
    },
    /// The file holds no bytes (or only comments and blank lines).
    #[error("{at}: the file is empty (expected a header row, then data rows)")]
    Empty {
        /// The file.
        at: Location,
    },
    /// A header but no data rows.
    #[error("{at}: the file has a header but no data rows")]
    HeaderOnly {
        /// The header line.
        at: Location,
    },
    /// Bytes that are not UTF-8 in the header or in a cell that was read.
    #[error("{at}: expected UTF-8 text, found the bytes {found}")]
    NotUtf8 {
        /// The line (and column) holding the bytes.
        at: Location,
        /// The offending cell, non-UTF-8 bytes shown as `\xNN`.
        found: String,
    },
    /// The header looks separated by another delimiter than the one expected.
    #[error(
        "{at}: expected fields separated by {expected:?}, but the line is one field containing \
         {found:?}; the file looks {found_name}-separated (choose the delimiter {found:?})"
    )]
    WrongDelimiter {
        /// The line.
        at: Location,
        /// The delimiter the reader was told to use.
        expected: char,
        /// The delimiter the line seems to use.
        found: char,
        /// A name for `found` ("semicolon", "tab").
        found_name: &'static str,
    },
    /// A requested column is not in the header.
    #[error("{at}: no column named {requested:?}; the columns are {available}")]
    MissingColumn {
        /// The header line.
        at: Location,
        /// The name asked for.
        requested: String,
        /// The header's columns, quoted and comma-separated.
        available: String,
    },
    /// Two header columns have the name that was asked for.
    #[error("{at}: the column name {requested:?} is ambiguous: it is columns {first} and {second}")]
    AmbiguousColumn {
        /// The header line.
        at: Location,
        /// The name asked for.
        requested: String,
        /// 1-based number of the first match.
        first: usize,
        /// 1-based number of the second match.
        second: usize,
    },
    /// A unit in brackets that this tool does not know.
    #[error("{at}: unknown unit [{unit}] (known: {known})")]
    UnknownUnit {
        /// The header cell (or `<request>` for a column request).
        at: Location,
        /// The text between the brackets.
        unit: String,
        /// The units this tool knows.
        known: &'static str,
    },
    /// The column's unit is not a unit of the quantity the command needs.
    #[error("{at}: expected {expected} (e.g. [{example}]), found the unit [{found}]")]
    UnitMismatch {
        /// The header cell.
        at: Location,
        /// What the command needs ("an angular rate").
        expected: &'static str,
        /// A unit of the expected quantity.
        example: &'static str,
        /// The unit written.
        found: String,
    },
    /// A cell that is not a number.
    #[error("{at}: expected a number, found {found:?}")]
    NotANumber {
        /// The cell.
        at: Location,
        /// The cell's text.
        found: String,
    },
    /// NaN, ±Inf or an empty cell in a column that must be finite.
    #[error(
        "{at}: expected a finite number, found {found:?} (missing or non-finite values are not allowed in this column)"
    )]
    NonFinite {
        /// The cell.
        at: Location,
        /// The cell's text.
        found: String,
    },
    /// A row with more or fewer fields than the header.
    #[error("{at}: expected {expected} fields as in the header, found {found}")]
    FieldCount {
        /// The line.
        at: Location,
        /// The header's field count.
        expected: usize,
        /// This line's field count.
        found: usize,
    },
    /// The last line ends without a newline and has fewer fields than the header: the file
    /// was cut off while it was being written.
    #[error(
        "{at}: the last line is truncated: expected {expected} fields, found {found} and no line end"
    )]
    TruncatedLastLine {
        /// The last line.
        at: Location,
        /// The header's field count.
        expected: usize,
        /// This line's field count.
        found: usize,
    },
    /// A line longer than the reader's limit ([`crate::csv::MAX_LINE_BYTES`]).
    #[error(
        "{at}: the line is longer than {} MiB, the longest the reader accepts (is this a CSV? a file of one endless line, or binary data?)",
        limit_bytes >> 20
    )]
    LineTooLong {
        /// The line.
        at: Location,
        /// The limit, bytes.
        limit_bytes: usize,
    },
    /// No time column and no sample rate.
    #[error(
        "{at}: no time column (looked for {looked_for}) and no sample rate given; name the time column or give the rate (--time COLUMN or --rate HZ)"
    )]
    NoTime {
        /// The header line.
        at: Location,
        /// The names tried.
        looked_for: &'static str,
    },
    /// A time stamp smaller than the one before.
    #[error("{at}: time goes backwards: expected a time after {} s, found {} s", num(sig(*.previous_s)), num(sig(*.found_s)))]
    DecreasingTime {
        /// The cell.
        at: Location,
        /// The previous row's time, s.
        previous_s: f64,
        /// This row's time, s.
        found_s: f64,
    },
    /// A repeated time stamp, refused by the options or with values that differ from the
    /// previous row (so it is no mere duplicated row).
    #[error("{at}: duplicated time stamp {} s {why}", num(sig(*.time_s)))]
    DuplicateTime {
        /// The cell.
        at: Location,
        /// The repeated time, s.
        time_s: f64,
        /// Why it is an error.
        why: &'static str,
    },
    /// Missing samples, refused by the options.
    #[error(
        "{at}: gap in the time stamps: expected a step of {} s, found {} s after {} s (about \
         {missing} missing samples); {count} gaps in all; fill them with missing (NaN) samples or \
         keep them (--gaps fill|keep)",
        num(sig(*.nominal_dt_s)), num(sig(*.dt_s)), num(sig(*.previous_s))
    )]
    Gap {
        /// The cell after the gap.
        at: Location,
        /// The expected step, s.
        nominal_dt_s: f64,
        /// The step found, s.
        dt_s: f64,
        /// The time before the gap, s.
        previous_s: f64,
        /// Samples missing in this gap.
        missing: u64,
        /// The number of gaps in the file.
        count: usize,
    },
    /// Steps that differ from the nominal step by more than the tolerance.
    #[error(
        "{at}: irregular sample rate: expected a step of {} s ± {}%, found {} s; {count} \
         irregular steps in all; accept them or widen the tolerance (--irregular accept, \
         --rate-tolerance PERCENT)",
        apart(*.nominal_dt_s, *.dt_s).0, sig(*.tolerance_percent), apart(*.nominal_dt_s, *.dt_s).1
    )]
    IrregularRate {
        /// The cell after the irregular step.
        at: Location,
        /// The expected step, s.
        nominal_dt_s: f64,
        /// The step found, s.
        dt_s: f64,
        /// The tolerance, percent of the nominal step.
        tolerance_percent: f64,
        /// The number of irregular steps.
        count: usize,
    },
    /// A time column without a unit whose steps only make sense as ms or µs.
    #[error(
        "{at}: the time column states no unit, and read as seconds its median step \
         is {} s; it looks like a clock in {unit}: state the unit ({suggestion}), or [s] if \
         the steps really are seconds", num(sig(*.step))
    )]
    UnstatedTimeUnit {
        /// The file and the time column.
        at: Location,
        /// The median step, in the column's numbers.
        step: f64,
        /// The likely unit(s): `"us"`, `"ms"`, `"ms or us"`.
        unit: &'static str,
        /// The flag that says so.
        suggestion: String,
    },
    /// An option value that cannot work (a rate ≤ 0, a delimiter that is a digit, ...).
    #[error("{at}: {message}")]
    BadOption {
        /// The file the option applied to.
        at: Location,
        /// What is wrong.
        message: String,
    },
}

impl InputError {
    /// Where the problem is.
    pub fn location(&self) -> &Location {
        match self {
            InputError::Io { at, .. }
            | InputError::Empty { at }
            | InputError::HeaderOnly { at }
            | InputError::NotUtf8 { at, .. }
            | InputError::WrongDelimiter { at, .. }
            | InputError::MissingColumn { at, .. }
            | InputError::AmbiguousColumn { at, .. }
            | InputError::UnknownUnit { at, .. }
            | InputError::UnitMismatch { at, .. }
            | InputError::NotANumber { at, .. }
            | InputError::NonFinite { at, .. }
            | InputError::FieldCount { at, .. }
            | InputError::TruncatedLastLine { at, .. }
            | InputError::LineTooLong { at, .. }
            | InputError::NoTime { at, .. }
            | InputError::DecreasingTime { at, .. }
            | InputError::DuplicateTime { at, .. }
            | InputError::Gap { at, .. }
            | InputError::IrregularRate { at, .. }
            | InputError::UnstatedTimeUnit { at, .. }
            | InputError::BadOption { at, .. } => at,
        }
    }
}
