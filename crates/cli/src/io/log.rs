//! Reading a log for a command: the flag groups that say how ([`PlatformLogArgs`] for the
//! commands that find their columns through a platform file, [`ColumnLogArgs`] for those whose
//! columns are named on the command line), the column requests a platform's column map makes,
//! and the reads themselves, on top of the library's CSV reader [`gyroaid_logs::csv`].

use anyhow::Context as _;
use gyroaid_analysis::calibrate::ArrayRecord;
use gyroaid_analysis::platform::{ColumnUnit, Platform};
use gyroaid_analysis::progress::Progress;
use gyroaid_analysis::tune::GyroRecord;
use gyroaid_core::Axis;

use gyroaid_analysis::progress::NoProgress;
use gyroaid_logs::csv::time::{GapPolicy, IrregularPolicy, TimePolicy, TimeReport};
use gyroaid_logs::csv::units::{Quantity, Unit};
use gyroaid_logs::csv::{
    self, ColumnRequest, Input, InputError, OpenTable, ReadOptions, Table, TimeAxis, TimeSource,
    num,
};

use super::args::{ReadArgs, WindowArgs};
use super::exit::UsageError;
use super::flight::{FlightChoice, FlightLog, is_gzip, read_bounded, read_head, sniff};
use super::platform::platform_at_rate;
use super::target::note_input;
use flate2::read::MultiGzDecoder;
use gyroaid_logs::csv::units::split_name_unit;

/// A log opened by its content (the one entry every command reads through): a PX4 ULog or
/// blackbox log ([`super::flight`]), else CSV (plain or gzip), its header read.
pub enum OpenLog<'p> {
    /// A CSV log.
    Csv(OpenTable<'p>),
    /// A flight-controller log.
    Flight(FlightLog),
    /// A Parquet, Arrow IPC or `.npy` log, its schema read.
    #[cfg(feature = "columnar")]
    Columnar(ColumnarLog<'p>),
}

/// A columnar log ([`gyroaid_logs::columnar`]) and the progress bar its read reports to.
#[cfg(feature = "columnar")]
pub struct ColumnarLog<'p> {
    reader: gyroaid_logs::columnar::ColumnarReader,
    progress: &'p dyn Progress,
    /// The temporary copy read, for standard input or a gzip file; removed with the log.
    _spool: Option<Spool>,
}

impl OpenLog<'_> {
    /// Whether the log has a column (CSV) or field (flight log) this request names.
    pub fn has_column(&self, request: &ColumnRequest) -> bool {
        match self {
            OpenLog::Csv(t) => t.has_column(request),
            OpenLog::Flight(f) => f.has_column(request),
            #[cfg(feature = "columnar")]
            OpenLog::Columnar(c) => c.reader.has_column(request),
        }
    }

    /// The log's column names without units (a flight log: the fields of the chosen topic,
    /// or of every topic), which column specs are resolved against ([`expand_columns`]).
    pub fn column_names(&self) -> Vec<String> {
        let bare = |h: &str| split_name_unit(h).name;
        match self {
            OpenLog::Csv(t) => t.headers().map(bare).collect(),
            OpenLog::Flight(f) => f.field_names(),
            #[cfg(feature = "columnar")]
            OpenLog::Columnar(c) => c.reader.headers().map(bare).collect(),
        }
    }

    /// Refuses a request that names a whole array or a range (`gyroADC`) where one column is
    /// read per request, naming its elements; a flight log's reader gives the same refusal.
    pub fn refuse_arrays(&self, requests: &[ColumnRequest]) -> Result<(), UsageError> {
        if !matches!(self, OpenLog::Flight(_)) {
            let names = self.column_names();
            for r in requests.iter().filter(|r| !self.has_column(r)) {
                single_column(r, &names)?;
            }
        }
        Ok(())
    }

    /// Reads the requested columns, one column per request: a request naming a whole array
    /// or a range (`gyroADC`) is refused, naming its elements, in every format.
    pub fn read(self, requests: &[ColumnRequest]) -> anyhow::Result<Table> {
        self.refuse_arrays(requests)?;
        match self {
            OpenLog::Csv(t) => Ok(t.read(requests)?),
            OpenLog::Flight(f) => f.read(requests, false),
            #[cfg(feature = "columnar")]
            OpenLog::Columnar(c) => Ok(c.reader.read(requests, c.progress)?),
        }
    }
}

/// The columns `specs` stand for in a log with these column names, each spec through
/// [`gyroaid_logs::select::expand`] (the one resolution of a bare array name, `gyroADC` or
/// `gyro_rad`, and of a range, `gyroADC[0..2]`, for every format); the first `singles` specs
/// must stand for one column each (`delay --reference`).
pub fn expand_columns(
    specs: &[String],
    names: &[String],
    singles: usize,
) -> Result<Vec<String>, UsageError> {
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut out = Vec::new();
    for (i, spec) in specs.iter().enumerate() {
        let columns = gyroaid_logs::select::expand(spec, &names);
        if i < singles && columns.len() > 1 {
            return Err(many_columns(spec, &columns));
        }
        out.extend(columns);
    }
    Ok(out)
}

/// A request that must name one column, checked against the log's names: a bare array name
/// or a range that stands for several is an error naming them.
fn single_column(request: &ColumnRequest, names: &[String]) -> Result<(), UsageError> {
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let columns = gyroaid_logs::select::expand(&request.spec, &names);
    if columns.len() > 1 {
        return Err(many_columns(&request.spec, &columns));
    }
    Ok(())
}

fn many_columns(spec: &str, columns: &[String]) -> UsageError {
    UsageError(format!(
        "{spec:?} names {} columns ({}); this takes one column: name one, e.g. {:?}",
        columns.len(),
        columns.join(", "),
        columns[0]
    ))
}

/// Opens `input` by its content: a file (or the stream it decompresses to, when gzip) starting
/// with the ULog magic bytes or holding the blackbox start line is a flight-controller log
/// (`choice` picks the log and topic); one starting with `PAR1`, `ARROW1`, an Arrow stream's
/// schema message or `\x93NUMPY` a columnar log (feature `columnar`); anything else is CSV.
/// Standard input and pipes (FIFOs) are told the same way from their first [`super::flight::SNIFF_BYTES`]: a flight log is then read
/// into memory (at most [`super::flight::MAX_IN_MEMORY_BYTES`]), a columnar log copied to a temporary file (at
/// most [`MAX_SPOOL_BYTES`]; removed when the log is, and on a signal), CSV read as it
/// streams.
pub fn open_log<'p>(
    input: &Input,
    options: &ReadOptions,
    choice: &FlightChoice,
    progress: &'p dyn Progress,
) -> anyhow::Result<OpenLog<'p>> {
    let name = input.display_name();
    let not_flight = |kind: &str| -> anyhow::Result<()> {
        if choice.is_chosen() {
            return Err(UsageError(format!(
                "{name}: --topic and --log-index choose within a PX4 ULog or blackbox log; this input is {kind}"
            ))
            .into());
        }
        Ok(())
    };
    let path = match input {
        Input::Path(path) => path,
        Input::Stdin => {
            return open_stream(
                &name,
                std::io::stdin(),
                options,
                choice,
                progress,
                &not_flight,
            );
        }
    };
    // A pipe (a FIFO, `<(...)`) cannot be looked into and rewound: it is read as a stream.
    if let Ok(file) = std::fs::File::open(path)
        && file.metadata().is_ok_and(|m| !m.is_file() && !m.is_dir())
    {
        note_input(path);
        return open_stream(&name, file, options, choice, progress, &not_flight);
    }
    #[cfg(feature = "columnar")]
    if let Some(format) = gyroaid_logs::columnar::sniff(path) {
        not_flight(format.name())?;
        note_input(path);
        return Ok(OpenLog::Columnar(ColumnarLog {
            reader: gyroaid_logs::columnar::ColumnarReader::open(path, options)?,
            progress,
            _spool: None,
        }));
    }
    if sniff(path).is_some() {
        note_input(path);
        return Ok(OpenLog::Flight(FlightLog::open(
            path, choice, options, progress,
        )?));
    }
    #[cfg(feature = "columnar")]
    if let Ok(file) = std::fs::File::open(path) {
        let head = read_head(&file);
        // A columnar log inside gzip: copied out to a file the reader can seek in.
        if is_gzip(&head)
            && let Some(format) =
                gyroaid_logs::columnar::detect(&read_head(MultiGzDecoder::new(&head[..])))
        {
            not_flight(format.name())?;
            note_input(path);
            drop(file);
            let file = std::fs::File::open(path).map_err(|cause| InputError::Io {
                at: csv::Location::file(&name),
                cause,
            })?;
            let decoded = MultiGzDecoder::new(std::io::BufReader::new(file));
            return open_spooled(&name, "the gzip stream", decoded, options, progress);
        }
    }
    not_flight("CSV")?;
    Ok(OpenLog::Csv(open_table(input, options, progress)?))
}

/// The largest columnar log copied from standard input (or out of a gzip file) to a temporary
/// file: the columnar readers seek, so they need a file.
pub const MAX_SPOOL_BYTES: u64 = 16 << 30;

/// [`open_log`] for standard input or a pipe, `name` in messages: its first bytes
/// (decompressed, when gzip) tell the format; they are then read again, in front of the rest.
fn open_stream<'p>(
    name: &str,
    mut input: impl std::io::Read + Send + 'static,
    options: &ReadOptions,
    choice: &FlightChoice,
    progress: &'p dyn Progress,
    not_flight: &dyn Fn(&str) -> anyhow::Result<()>,
) -> anyhow::Result<OpenLog<'p>> {
    use std::io::{Cursor, Read};
    let raw_head = read_head(&mut input);
    let gzip = is_gzip(&raw_head);
    let (peek, rest): (Vec<u8>, Box<dyn Read + Send>) = if gzip {
        let raw = Cursor::new(raw_head).chain(input);
        let mut decoded = MultiGzDecoder::new(std::io::BufReader::new(raw));
        (read_head(&mut decoded), Box::new(decoded))
    } else {
        (raw_head, Box::new(input))
    };
    let format = gyroaid_logs::detect(&peek);
    #[cfg(feature = "columnar")]
    let columnar = gyroaid_logs::columnar::detect(&peek);
    // The head is read again, in front of the rest of the stream.
    let stream = Cursor::new(peek).chain(rest);
    if format.is_some() {
        let what = if gzip {
            "the gzip stream"
        } else {
            "the stream"
        };
        let bytes = read_bounded(std::path::Path::new(name), what, stream)?;
        return Ok(OpenLog::Flight(FlightLog::from_bytes(
            name, bytes, choice, options,
        )?));
    }
    #[cfg(feature = "columnar")]
    if let Some(format) = columnar {
        not_flight(format.name())?;
        return open_spooled(name, "the stream", stream, options, progress);
    }
    not_flight("CSV")?;
    Ok(OpenLog::Csv(csv::open_reader(
        name,
        Box::new(stream),
        options,
        progress,
    )?))
}

/// A temporary copy of a columnar log that came through a pipe or out of a gzip file,
/// removed when dropped, and by the signal handler ([`super::cleanup`]) if the run is stopped.
#[cfg(feature = "columnar")]
pub struct Spool {
    file: tempfile::TempPath,
    key: u64,
}

#[cfg(feature = "columnar")]
impl Drop for Spool {
    fn drop(&mut self) {
        let key = self.key;
        // The journal entry goes first; the file goes with `self.file`, dropped next.
        super::cleanup::with_journal(|j| j.remove(key));
    }
}

/// Copies `reader` (at most [`MAX_SPOOL_BYTES`]) to a temporary file and opens it as the
/// columnar log `name`; nothing is left behind when the copy or the open fails.
#[cfg(feature = "columnar")]
fn open_spooled<'p>(
    name: &str,
    what: &str,
    reader: impl std::io::Read,
    options: &ReadOptions,
    progress: &'p dyn Progress,
) -> anyhow::Result<OpenLog<'p>> {
    use super::cleanup::{Undo, with_journal};
    let io_err = |cause| InputError::Io {
        at: csv::Location::file(name),
        cause,
    };
    let spool = with_journal(|j| -> std::io::Result<Spool> {
        let file = tempfile::Builder::new()
            .prefix(".gyroaid-spool-")
            .tempfile()?
            .into_temp_path();
        let key = j.add(Undo::RemoveFile(file.to_path_buf()));
        Ok(Spool { file, key })
    })
    .map_err(io_err)?;
    let mut out = std::fs::File::create(&spool.file).map_err(io_err)?;
    let copied = std::io::copy(&mut reader.take(MAX_SPOOL_BYTES + 1), &mut out).map_err(|e| {
        io_err(std::io::Error::new(
            e.kind(),
            format!("{what} could not be read whole ({e})"),
        ))
    })?;
    if copied > MAX_SPOOL_BYTES {
        return Err(io_err(std::io::Error::other(format!(
            "{what} holds more than {} GiB, the most gyroaid copies to a temporary file to read a columnar log; write it to a file and name that",
            MAX_SPOOL_BYTES >> 30
        )))
        .into());
    }
    drop(out);
    let reader = gyroaid_logs::columnar::ColumnarReader::open_named(&spool.file, name, options)?;
    Ok(OpenLog::Columnar(ColumnarLog {
        reader,
        progress,
        _spool: Some(spool),
    }))
}

/// Opens a CSV log and reads its header ([`gyroaid_logs::csv::open_table`]), recording the
/// file as one of the run's inputs so that no output may replace it ([`note_input`]).
pub fn open_table<'p>(
    input: &Input,
    options: &ReadOptions,
    progress: &'p dyn Progress,
) -> Result<OpenTable<'p>, InputError> {
    if let Input::Path(path) = input {
        note_input(path);
    }
    csv::open_table(input, options, progress)
}

/// [`open_table`], then the requested columns read, the bytes of a file reported to
/// `progress`.
pub fn read_table_with_progress(
    input: &Input,
    columns: &[ColumnRequest],
    options: &ReadOptions,
    progress: &dyn Progress,
) -> Result<Table, InputError> {
    open_table(input, options, progress)?.read(columns)
}

/// [`read_table_with_progress`] without a progress bar.
pub fn read_table(
    input: &Input,
    columns: &[ColumnRequest],
    options: &ReadOptions,
) -> Result<Table, InputError> {
    read_table_with_progress(input, columns, options, &NoProgress)
}

/// How a log is read through a platform's column map (`filter`, `tune`): the input flags every
/// command shares ([`ReadArgs`], docs/cli.md "Input") and `--allow-missing`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlatformLogArgs {
    /// The shared input flags.
    #[command(flatten)]
    pub input: ReadArgs,
    /// Accept NaN and empty cells in the sensor columns as missing samples (the Kalman filters
    /// predict through them; the low-passes output NaN).
    #[arg(long)]
    pub allow_missing: bool,
    /// The time window.
    #[command(flatten)]
    pub window: WindowArgs,
}

impl PlatformLogArgs {
    /// The reader's options. The filters need uniform samples, so `--gaps keep` is refused;
    /// without `--time`, the platform's `[log] time_column` names the time column.
    pub fn options(&self, platform: &Platform) -> Result<ReadOptions, UsageError> {
        if self.input.gaps == GapPolicy::Keep {
            return Err(UsageError(
                "--gaps keep leaves the samples unevenly spaced, and the filters and noise estimates need uniform samples; use --gaps refuse or --gaps fill"
                    .into(),
            ));
        }
        let mut options = self.input.to_options()?;
        if options.time == TimeSource::Auto && platform.log.time_column != "t" {
            options.time = TimeSource::Column(platform.log.time_column.clone());
        }
        Ok(options)
    }

    /// Opens the log ([`open_log`]) with these options; a flight log passes over the
    /// platform's time column.
    fn open<'p>(
        &self,
        input: &Input,
        platform: &Platform,
        progress: &'p dyn Progress,
    ) -> anyhow::Result<OpenLog<'p>> {
        let choice = FlightChoice {
            platform_time: self.input.time.is_none(),
            ..self.input.flight_choice()
        };
        open_log(input, &self.options(platform)?, &choice, progress)
    }

    /// The requests as read: with `--allow-missing`, non-finite samples are accepted.
    pub fn requests(&self, requests: &[ColumnRequest]) -> Vec<ColumnRequest> {
        requests
            .iter()
            .map(|r| {
                if self.allow_missing {
                    r.clone().allow_non_finite()
                } else {
                    r.clone()
                }
            })
            .collect()
    }
}

/// Column requests for the gyro of every platform axis, in axis order.
pub fn gyro_requests(platform: &Platform) -> anyhow::Result<Vec<(Axis, ColumnRequest)>> {
    platform
        .axes
        .iter()
        .map(|&axis| {
            let g = platform.gyro_on(axis).ok_or_else(|| {
                UsageError(format!("the platform has no gyro on the {axis} axis"))
            })?;
            let spec = match g.column_unit.symbol() {
                "deg/s" => g.column.clone(),
                unit => format!("{}[{unit}]", g.column),
            };
            Ok((axis, ColumnRequest::parse(&spec, Quantity::AngularRate)?))
        })
        .collect()
}

/// Column requests for the accelerometers, in platform order.
pub fn accel_requests(platform: &Platform) -> anyhow::Result<Vec<ColumnRequest>> {
    platform
        .accelerometers
        .iter()
        .map(|a| {
            let spec = match a.column_unit.symbol() {
                "m/s^2" => a.column.clone(),
                unit => format!("{}[{unit}]", a.column),
            };
            Ok(ColumnRequest::parse(&spec, Quantity::Acceleration)?)
        })
        .collect()
}

/// Reads the requested columns of a log with the flags' options.
pub fn read_platform_log(
    input: &Input,
    requests: &[ColumnRequest],
    platform: &Platform,
    args: &PlatformLogArgs,
    progress: &dyn Progress,
) -> anyhow::Result<Table> {
    let log = args.open(input, platform, progress)?;
    args.window.apply(log.read(&args.requests(requests))?)
}

/// Reads `required` and, when the log has every one of them, the columns of `group` too (one
/// read: the header is looked at first). Returns the table and whether `group` was read.
pub fn read_platform_log_with_group(
    input: &Input,
    required: &[ColumnRequest],
    group: &[ColumnRequest],
    platform: &Platform,
    args: &PlatformLogArgs,
    progress: &dyn Progress,
) -> anyhow::Result<(Table, bool)> {
    let log = args.open(input, platform, progress)?;
    let with_group = group.iter().all(|r| log.has_column(r));
    let mut requests = required.to_vec();
    if with_group {
        requests.extend(group.iter().cloned());
    }
    let table = args.window.apply(log.read(&args.requests(&requests))?)?;
    Ok((table, with_group))
}

/// A static log read for measuring `R` and `Q` (`tune`, `filter --tune-from`): the gyro of
/// every platform axis and, when the log has all of them, the accelerometers; the platform at
/// the log's rate; notes on what is missing.
#[derive(Debug, Clone)]
pub struct StaticLog {
    /// The columns read.
    pub table: Table,
    /// The platform at the log's sample rate ([`platform_at_rate`]).
    pub platform: Platform,
    /// The gyro requests, per platform axis.
    pub gyros: Vec<(Axis, ColumnRequest)>,
    /// The accelerometer requests, when the log has every one of them.
    pub accels: Option<Vec<ColumnRequest>>,
    /// What the reading found: accelerometer columns missing, a sample rate other than the
    /// platform file's.
    pub notes: Vec<String>,
}

impl StaticLog {
    /// The gyro records, in platform axis order.
    pub fn gyro_records(&self) -> Vec<GyroRecord<'_>> {
        self.gyros
            .iter()
            .map(|(axis, r)| GyroRecord {
                axis: *axis,
                column: &r.spec,
                rate_rad_s: self.table.values(&r.name).unwrap_or(&[]),
            })
            .collect()
    }

    /// The accelerometer records (m/s², platform order), when read.
    pub fn accel_records(&self) -> Option<Vec<&[f64]>> {
        self.accels.as_ref().map(|accels| {
            accels
                .iter()
                .map(|r| self.table.values(&r.name).unwrap_or(&[]))
                .collect()
        })
    }
}

/// Reads a static log (see [`StaticLog`]): one read, the header looked at first for the
/// accelerometer columns.
pub fn read_static_log(
    input: &Input,
    platform: &Platform,
    args: &PlatformLogArgs,
    progress: &dyn Progress,
) -> anyhow::Result<StaticLog> {
    let gyros = gyro_requests(platform)?;
    let mut notes = Vec::new();
    // One triad at one point (a flight controller's IMU) measures no angular acceleration:
    // its columns are not read, and R is still measured from the gyros.
    let accels = match gyroaid_analysis::rate_filter::platform_array(platform) {
        Err(e) if !platform.accelerometers.is_empty() => {
            notes.push(format!(
                "the platform's accelerometers measure no angular acceleration ({e}): Q is taken from the specifications"
            ));
            Vec::new()
        }
        _ => accel_requests(platform)?,
    };
    let gyro_only: Vec<_> = gyros.iter().map(|(_, r)| r.clone()).collect();
    let (table, all_accels) =
        read_platform_log_with_group(input, &gyro_only, &accels, platform, args, progress)?;
    if !all_accels {
        notes.push(
            "the log has no accelerometer columns (or not all of them): Q is taken from the specifications"
                .into(),
        );
    }
    if platform.accelerometers.is_empty() {
        notes.push(
            "the platform has no accelerometers: Q is taken from the specifications (none there either: Q = 0)"
                .into(),
        );
    }
    let (platform, rate_note) = platform_at_rate(platform, table.sample_rate_hz);
    notes.extend(rate_note);
    Ok(StaticLog {
        table,
        platform,
        gyros,
        accels: (all_accels && !accels.is_empty()).then_some(accels),
        notes,
    })
}

/// How a log is read when its columns are named on the command line (`noise`, `delay`): the
/// shared input flags ([`ReadArgs`], docs/cli.md "Input") and a time window.
#[derive(Debug, Clone, clap::Args)]
pub struct ColumnLogArgs {
    /// The shared input flags.
    #[command(flatten)]
    pub read: ReadArgs,
    /// The time window.
    #[command(flatten)]
    pub window: WindowArgs,
}

impl ColumnLogArgs {
    /// Reads the columns (angular rates, SI) of `log`.
    pub fn read_rates(
        &self,
        log: &str,
        columns: &[String],
        progress: &dyn Progress,
    ) -> anyhow::Result<Table> {
        self.read_columns(log, columns, Quantity::AngularRate, false, 0, progress)
    }

    /// [`ColumnLogArgs::read_rates`]; with `allow_missing`, NaN and empty cells are read as
    /// missing samples (NaN); the first `singles` specs must name one column each.
    pub fn read_rates_with(
        &self,
        log: &str,
        columns: &[String],
        allow_missing: bool,
        singles: usize,
        progress: &dyn Progress,
    ) -> anyhow::Result<Table> {
        self.read_columns(
            log,
            columns,
            Quantity::AngularRate,
            allow_missing,
            singles,
            progress,
        )
    }

    /// Reads the columns of `log` as `quantity` (SI; [`Quantity::Any`]: as the header's unit
    /// says, as written without one); with `allow_gaps`, NaN, infinite and empty cells are
    /// read as NaN instead of refused (`noise` reads a `filter --gaps fill` output). A bare
    /// array name or a range stands for its elements ([`expand_columns`]), except in the first
    /// `singles` specs, which must name one column each.
    pub fn read_columns(
        &self,
        log: &str,
        columns: &[String],
        quantity: Quantity,
        allow_gaps: bool,
        singles: usize,
        progress: &dyn Progress,
    ) -> anyhow::Result<Table> {
        let options = self.read.to_options()?;
        let input = Input::from_arg(log);
        let log = open_log(&input, &options, &self.read.flight_choice(), progress)?;
        let columns = expand_columns(columns, &log.column_names(), singles)?;
        if let Some((i, c)) = columns
            .iter()
            .enumerate()
            .find(|(i, c)| columns[..*i].contains(c))
        {
            return Err(UsageError(format!(
                "--columns names {c:?} twice (entries {} and {}); name each column once",
                columns.iter().position(|x| x == c).unwrap_or(0) + 1,
                i + 1
            ))
            .into());
        }
        let requests = columns
            .iter()
            .map(|c| {
                ColumnRequest::parse(c, quantity)
                    .map(|r| if allow_gaps { r.allow_non_finite() } else { r })
            })
            .collect::<Result<Vec<_>, InputError>>()?;
        let table = match log {
            OpenLog::Flight(f) => f.read(&requests, true)?,
            log => log.read(&requests)?,
        };
        self.window.apply(table)
    }
}

impl WindowArgs {
    /// Keeps the samples with `from ≤ t − t₀ ≤ to` (`--from`, `--to`).
    pub fn apply(&self, mut table: Table) -> anyhow::Result<Table> {
        let Some((from, to)) = self.bounds()? else {
            return Ok(table);
        };
        let times = table.times_s();
        let t0 = times.first().copied().unwrap_or(0.0);
        let start = times
            .iter()
            .position(|&t| t - t0 >= from)
            .unwrap_or(times.len());
        let end = times
            .iter()
            .rposition(|&t| t - t0 <= to)
            .map(|i| i + 1)
            .unwrap_or(0);
        if end <= start + 1 {
            return Err(self.empty(table.duration_s()));
        }
        for c in &mut table.columns {
            c.values = c.values[start..end].to_vec();
        }
        table.time = match table.time {
            TimeAxis::Stamps(t) => TimeAxis::Stamps(t[start..end].to_vec()),
            TimeAxis::Uniform { rate_hz, .. } => TimeAxis::Uniform {
                rate_hz,
                samples: end - start,
            },
        };
        Ok(table)
    }

    /// `(from, to)`, s after the first sample (infinite where not given); `None` without
    /// either flag; an error when they leave no interval.
    pub fn bounds(&self) -> anyhow::Result<Option<(f64, f64)>> {
        if self.from.is_none() && self.to.is_none() {
            return Ok(None);
        }
        let from = self.from.unwrap_or(f64::NEG_INFINITY);
        let to = self.to.unwrap_or(f64::INFINITY);
        if from.is_nan() || to.is_nan() || from >= to {
            return Err(UsageError(format!(
                "--from {} s must lie before --to {} s",
                num(from),
                num(to)
            ))
            .into());
        }
        Ok(Some((from, to)))
    }

    /// The error of a window that keeps fewer than 2 samples of a record `duration_s` long.
    pub fn empty(&self, duration_s: f64) -> anyhow::Error {
        let from = self.from.unwrap_or(f64::NEG_INFINITY);
        let to = self.to.unwrap_or(f64::INFINITY);
        UsageError(format!(
            "--from {} s / --to {} s leave no samples of the {:.3} s record",
            num(from),
            num(to),
            duration_s
        ))
        .into()
    }
}

fn unit_of(u: ColumnUnit) -> Unit {
    match u {
        ColumnUnit::DegPerS => Unit::DegPerSecond,
        ColumnUnit::RadPerS => Unit::RadPerSecond,
        ColumnUnit::MPerS2 => Unit::MeterPerSecond2,
        ColumnUnit::G => Unit::StandardGravity,
        ColumnUnit::MilliG => Unit::MilliG,
    }
}

/// Reads every gyro and accelerometer column of a sensor array (and its exclusion column)
/// from a log into an [`ArrayRecord`], with the time checks of [`crate::io::time`] at the
/// platform's rate (`calibrate`, `array-eval`).
pub fn read_array_log(log: &str, platform: &Platform) -> anyhow::Result<(ArrayRecord, TimeReport)> {
    let mut requests = Vec::new();
    for g in &platform.gyros {
        requests.push(ColumnRequest {
            name: g.column.clone(),
            spec: g.column.clone(),
            unit: Some(unit_of(g.column_unit)),
            quantity: Quantity::AngularRate,
            allow_non_finite: true,
        });
    }
    for a in &platform.accelerometers {
        requests.push(ColumnRequest {
            name: a.column.clone(),
            spec: a.column.clone(),
            unit: Some(unit_of(a.column_unit)),
            quantity: Quantity::Acceleration,
            allow_non_finite: true,
        });
    }
    if let Some(flag) = &platform.log.exclude_column {
        requests.push(
            ColumnRequest::parse(flag, Quantity::Dimensionless)
                .context("the platform's [log] exclude_column")?
                .allow_non_finite(),
        );
    }
    // Duplicated rows are dropped, gaps filled with NaN rows (the evaluation excludes them) and
    // irregular steps accepted; the time report counts each. The default time column `t`
    // falls back to the platform's rate when the log has none.
    let options = ReadOptions {
        time: if platform.log.time_column == "t" {
            TimeSource::Auto
        } else {
            TimeSource::Column(platform.log.time_column.clone())
        },
        rate_hz: Some(platform.sample_rate_hz),
        time_policy: TimePolicy {
            gaps: GapPolicy::Fill,
            irregular: IrregularPolicy::Accept,
            ..TimePolicy::default()
        },
        ..ReadOptions::default()
    };
    let table = open_log(
        &Input::from_arg(log),
        &options,
        &FlightChoice {
            platform_time: true,
            ..FlightChoice::default()
        },
        &NoProgress,
    )?
    .read(&requests)?;
    let ng = platform.gyros.len();
    let na = platform.accelerometers.len();
    let record = ArrayRecord {
        sample_rate_hz: table.sample_rate_hz,
        gyro_rad_s: table.columns[..ng]
            .iter()
            .map(|c| c.values.clone())
            .collect(),
        accel_m_s2: table.columns[ng..ng + na]
            .iter()
            .map(|c| c.values.clone())
            .collect(),
        flagged: table
            .columns
            .get(ng + na)
            .map(|c| c.values.iter().map(|&v| v != 0.0).collect())
            .unwrap_or_default(),
    };
    Ok((record, table.time_report))
}
