//! Reading logs: CSV (optionally gzip) with units in the header into a [`Table`] of SI columns.
//!
//! # Format
//!
//! - A header row naming the columns, units in brackets (`gyro_x[deg/s]`, see
//!   [`crate::csv::units`]); or no header ([`ReadOptions::has_header`] = false), in which case
//!   the columns are named `1`, `2`, ... by position.
//! - One delimiter ([`ReadOptions::delimiter`], `,` by default); no quoting inside data cells
//!   (header cells may be double-quoted). Spaces around a cell are ignored. `\n` or `\r\n` line
//!   ends. Blank lines and lines starting with the comment byte (`#` by default) are skipped
//!   anywhere; line numbers in messages still count them.
//! - Numbers as Rust and C write them (`-1.5e-3`, `.5`, `inf`, `NaN`); decoded correctly
//!   rounded (the nearest `f64`, as `str::parse::<f64>`). NaN, ±inf and empty cells are an
//!   error unless the column request allows them ([`ColumnRequest::allow_non_finite`]); empty
//!   cells then read as NaN.
//! - Only the requested columns are decoded and kept; other cells are only counted (so bytes
//!   that are not UTF-8 in a column nobody asked for go unnoticed).
//!
//! # Speed
//!
//! The input is read in blocks of [`BLOCK_BYTES`], each block cut at its last newline and
//! split at newlines into chunks parsed in parallel (rayon), each chunk writing straight into
//! its own window of the output columns, so no cell and no row allocates; the next block is
//! read while this one is parsed. A chunk is parsed in one pass: each cell is decoded where it
//! starts and must end at a delimiter or the line end (a line's end is searched for only to
//! skip a blank or comment line, or to quote it in an error); cells nobody asked for are
//! skipped with `memchr`. Numbers with at most 19 significant digits and a power of ten within
//! ±22 (almost every number a logger prints) take the exact path of Clinger, with the digits
//! read 8 at a time; the others go to `fast-float2` (the Eisel–Lemire algorithm with a
//! big-decimal fallback). Both are correctly rounded, as `str::parse::<f64>`.
//!
//! # Layout
//!
//! [`CsvReader`] opens a CSV and reads its header first, so a command can ask which columns
//! are there ([`CsvReader::has_column`]) before it reads any row; [`CsvReader::read`] then
//! resolves the requests (`header`), parses the rows in parallel (`parse`) and checks the
//! time base (`stamps`). [`open_table`] does the same for an [`Input`] (gzip, stdin, a
//! progress bar); [`read_table`] and friends are the one-call forms.
//!
//! [`CsvReader::blocks`] reads the same rows in blocks ([`stream`]): the memory of a block,
//! whatever the length of the log; [`CsvReader::read`] is that loop holding every block back
//! until the end. The reader's limits (the longest line, the lines parsed at once) are
//! [`MAX_LINE_BYTES`] and [`MAX_BLOCK_LINES`].

mod error;
pub(crate) mod header;
mod number;
mod options;
mod parse;
mod scan;
pub(crate) mod stamps;
pub mod stream;
pub mod time;
pub mod units;

use std::fs::File;
use std::io::{BufRead, BufReader, Read};

use gyroaid_analysis::progress::{NoProgress, Progress};

pub use options::{
    BLOCK_BYTES, Column, ColumnRequest, Input, MAX_BLOCK_LINES, MAX_LINE_BYTES, ReadOptions,
    STREAM_LOOKAHEAD_ROWS, TIME_COLUMN_NAMES, Table, TimeAxis, TimeSource,
};

pub use error::{InputError, Location, num};
use header::HeaderField;
use scan::Blocks;
pub use stamps::time_defect_error;
pub use stream::{TableBlock, TableBlocks};
pub use time::{DuplicatePolicy, GapPolicy, IrregularPolicy, TimePolicy, TimeReport};
pub use units::{Quantity, Unit};

/// Reads a log: opens the input (gzip by extension, `-` for stdin), reads the requested
/// columns in SI units and checks the time base. See the module docs for the format.
pub fn read_table(
    input: &Input,
    columns: &[ColumnRequest],
    options: &ReadOptions,
) -> Result<Table, InputError> {
    read_table_with_progress(input, columns, options, &NoProgress)
}

/// [`read_table`] reporting the bytes read to `progress` (for files whose size is known).
pub fn read_table_with_progress(
    input: &Input,
    columns: &[ColumnRequest],
    options: &ReadOptions,
    progress: &dyn Progress,
) -> Result<Table, InputError> {
    open_table(input, options, progress)?.read(columns)
}

/// [`read_table`] from any reader (already decompressed); `name` is used in messages,
/// `size_hint` (bytes) lets the columns be sized once.
pub fn read_table_from(
    name: &str,
    reader: impl Read + Send,
    size_hint: Option<u64>,
    columns: &[ColumnRequest],
    options: &ReadOptions,
) -> Result<Table, InputError> {
    CsvReader::new(name, reader, size_hint, options)?.read(columns)
}

/// A log opened from an [`Input`], its header read: ask [`OpenTable::has_column`], then
/// [`OpenTable::read`]. The bytes read go to the progress reporter given to [`open_table`].
pub struct OpenTable<'p> {
    /// Taken by [`OpenTable::read`].
    reader: Option<CsvReader<Box<dyn Read + Send + 'p>>>,
    progress: Option<&'p dyn Progress>,
}

impl<'p> OpenTable<'p> {
    /// Whether the header has a column this request names (see [`CsvReader::has_column`]).
    pub fn has_column(&self, request: &ColumnRequest) -> bool {
        self.reader.as_ref().is_some_and(|r| r.has_column(request))
    }

    /// The header cells as written (see [`CsvReader::headers`]).
    pub fn headers(&self) -> impl Iterator<Item = &str> {
        self.reader.iter().flat_map(|r| r.headers())
    }

    /// The header cell of the time column (see [`CsvReader::time_header`]).
    pub fn time_header(&self) -> Option<String> {
        self.reader.as_ref().and_then(|r| r.time_header())
    }

    /// Reads the requested columns (see [`CsvReader::read`]).
    pub fn read(mut self, columns: &[ColumnRequest]) -> Result<Table, InputError> {
        let reader = self.reader.take().expect("an open table is read once");
        reader.read(columns)
    }

    /// The requested columns in blocks (see [`CsvReader::blocks`]); the progress bar ends
    /// with the last block.
    pub fn blocks(
        mut self,
        columns: &[ColumnRequest],
    ) -> Result<TableBlocks<'p, Box<dyn Read + Send + 'p>>, InputError> {
        let reader = self.reader.take().expect("an open table is read once");
        let progress = self.progress.take();
        let blocks = reader.blocks_with(columns, false);
        if blocks.is_err()
            && let Some(p) = progress
        {
            p.finish();
        }
        Ok(blocks?.with_progress(progress))
    }
}

impl Drop for OpenTable<'_> {
    fn drop(&mut self) {
        if let Some(progress) = self.progress {
            progress.finish();
        }
    }
}

/// Opens `input` (gzip when a file name ends in `.gz` or the input starts with the gzip
/// magic bytes) and reads its header; the bytes of a file are reported to `progress`.
pub fn open_table<'p>(
    input: &Input,
    options: &ReadOptions,
    progress: &'p dyn Progress,
) -> Result<OpenTable<'p>, InputError> {
    let name = input.display_name();
    let io_err = |cause| InputError::Io {
        at: Location::file(&name),
        cause,
    };
    match input {
        Input::Path(path) => {
            let file = File::open(path).map_err(io_err)?;
            let size = file.metadata().map(|m| m.len()).ok();
            let mut magic = [0u8; 2];
            // Only a regular file can be looked into and rewound; a FIFO is told by its name.
            let regular = file.metadata().is_ok_and(|m| m.is_file());
            let gzip_magic = regular && {
                use std::io::{Seek, SeekFrom};
                let mut f = &file;
                let n = f.read(&mut magic).unwrap_or(0);
                let _ = f.seek(SeekFrom::Start(0));
                n == 2 && magic == [0x1f, 0x8b]
            };
            let gzip = gzip_magic
                || path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
            progress.start(size.unwrap_or(0), &format!("reading {name}"));
            let counted = Counting {
                inner: file,
                progress,
            };
            let (reader, size): (Box<dyn Read + Send + 'p>, _) = if gzip {
                let decoded = flate2::read::MultiGzDecoder::new(BufReader::new(counted));
                (Box::new(decoded), None)
            } else {
                (Box::new(counted), size)
            };
            let opened = CsvReader::new(&name, reader, size, options);
            if opened.is_err() {
                progress.finish();
            }
            Ok(OpenTable {
                reader: Some(opened?),
                progress: Some(progress),
            })
        }
        Input::Stdin => {
            let mut reader = BufReader::with_capacity(1 << 20, std::io::stdin());
            let head = reader.fill_buf().map_err(io_err)?;
            let reader: Box<dyn Read + Send + 'p> = if head.starts_with(&[0x1f, 0x8b]) {
                Box::new(flate2::bufread::MultiGzDecoder::new(reader))
            } else {
                Box::new(reader)
            };
            Ok(OpenTable {
                reader: Some(CsvReader::new(&name, reader, None, options)?),
                progress: None,
            })
        }
    }
}

/// Reads the header of a stream already opened (standard input whose first bytes were looked
/// at, then put back in front); `name` names it in messages. No progress is reported: the
/// size of a stream is not known.
pub fn open_reader<'p>(
    name: &str,
    reader: Box<dyn Read + Send + 'p>,
    options: &ReadOptions,
    _progress: &'p dyn Progress,
) -> Result<OpenTable<'p>, InputError> {
    Ok(OpenTable {
        reader: Some(CsvReader::new(name, reader, None, options)?),
        progress: None,
    })
}

/// Counts bytes read for a progress bar.
struct Counting<'a, R> {
    inner: R,
    progress: &'a dyn Progress,
}

impl<R: Read> Read for Counting<'_, R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.progress.advance(n as u64);
        Ok(n)
    }
}

/// A CSV whose header has been read: which columns it has, then the rows of those asked for.
pub struct CsvReader<R> {
    name: String,
    source: Blocks<R>,
    size_hint: Option<u64>,
    options: ReadOptions,
    fields: Vec<HeaderField>,
    /// Lines up to and including the header.
    consumed_lines: u64,
}

impl<R: Read + Send> CsvReader<R> {
    /// Checks the options and reads the header of `reader` (already decompressed); `name` is
    /// used in messages, `size_hint` (bytes) lets the columns be sized once.
    pub fn new(
        name: &str,
        reader: R,
        size_hint: Option<u64>,
        options: &ReadOptions,
    ) -> Result<Self, InputError> {
        validate_options(name, options)?;
        let mut source = Blocks::new(name, reader);
        let (fields, consumed_lines) = header::read_header(name, &mut source, options)?;
        Ok(CsvReader {
            name: name.to_string(),
            source,
            size_hint,
            options: options.clone(),
            fields,
            consumed_lines,
        })
    }

    /// The header cells as written (`1`, `2`, ... without a header row).
    pub fn headers(&self) -> impl Iterator<Item = &str> {
        self.fields.iter().map(|f| f.header.as_str())
    }

    /// The header cell of the column the time will be read from, when it is there (the
    /// options' time column, or a `t`/`time` column).
    pub fn time_header(&self) -> Option<String> {
        let request = header::time_request(&self.name, 1, &self.fields, &self.options).ok()??;
        let field = *header::matching_fields(&self.fields, &request).first()?;
        Some(self.fields[field].header.clone())
    }

    /// Whether the header has a column this request names (by name or header text, else by
    /// name ignoring case); its unit is checked only by [`CsvReader::read`].
    pub fn has_column(&self, request: &ColumnRequest) -> bool {
        !header::matching_fields(&self.fields, request).is_empty()
    }

    /// Reads the requested columns in SI units, in request order, and checks the time base:
    /// the blocks of [`CsvReader::blocks`], all held back until the end.
    pub fn read(self, columns: &[ColumnRequest]) -> Result<Table, InputError> {
        collect(self.blocks_with(columns, true)?)
    }

    /// The requested columns in blocks of rows (see [`stream`]): memory bounded by a block,
    /// whatever the length of the log.
    pub fn blocks(self, columns: &[ColumnRequest]) -> Result<TableBlocks<'static, R>, InputError> {
        self.blocks_with(columns, false)
    }

    fn blocks_with<'p>(
        self,
        columns: &[ColumnRequest],
        keep_all: bool,
    ) -> Result<TableBlocks<'p, R>, InputError> {
        TableBlocks::new(
            self.name,
            self.source,
            self.consumed_lines,
            self.size_hint,
            self.options,
            self.fields,
            columns,
            keep_all,
        )
    }
}

/// The whole table from blocks held back until the end (one block).
fn collect<R: Read + Send>(mut blocks: TableBlocks<'_, R>) -> Result<Table, InputError> {
    let mut block = blocks.next_block()?.expect("a read of no rows is an error");
    while let Some(more) = blocks.next_block()? {
        // Not reached: the whole-table read holds every row back until the end.
        block
            .columns
            .iter_mut()
            .zip(more.columns)
            .for_each(|(c, m)| c.extend(m));
        if let (TimeAxis::Stamps(t), TimeAxis::Stamps(m)) = (&mut block.time, more.time) {
            t.extend(m);
        }
    }
    let report = blocks
        .time_report()
        .cloned()
        .expect("complete after the last block");
    let columns = blocks
        .columns()
        .iter()
        .zip(block.columns)
        .map(|(c, values)| Column {
            values,
            ..c.clone()
        })
        .collect();
    let time = match block.time {
        TimeAxis::Uniform { rate_hz, .. } => TimeAxis::Uniform {
            rate_hz,
            samples: report.rows_out,
        },
        stamps => stamps,
    };
    Ok(Table {
        source: blocks.source().to_string(),
        columns,
        time,
        sample_rate_hz: report.sample_rate_hz,
        time_report: report,
    })
}

/// The table of the first `n_requests` requests of `layout`, their values taken from the
/// slots `data` (shared by every tabular reader: CSV and the columnar formats).
pub(crate) fn assemble(
    source: String,
    fields: &[HeaderField],
    layout: &header::Layout,
    data: &mut [Vec<f64>],
    n_requests: usize,
    time: TimeAxis,
    report: TimeReport,
) -> Table {
    let values = take_slots(data, &layout.slot_of_request[..n_requests]);
    let columns = column_heads(fields, layout, n_requests)
        .into_iter()
        .zip(values)
        .map(|(head, values)| Column { values, ..head })
        .collect();
    Table {
        source,
        columns,
        time,
        sample_rate_hz: report.sample_rate_hz,
        time_report: report,
    }
}

/// The first `n_requests` requested columns of `layout` (name, header, unit, quantity;
/// `values` empty).
pub(crate) fn column_heads(
    fields: &[HeaderField],
    layout: &header::Layout,
    n_requests: usize,
) -> Vec<Column> {
    layout
        .resolved
        .iter()
        .take(n_requests)
        .map(|r| {
            let field = &fields[r.field];
            Column {
                name: field.name.clone(),
                header: field.header.clone(),
                unit: r.unit,
                quantity: r.quantity,
                values: Vec::new(),
            }
        })
        .collect()
}

/// The values of each request from its slot in `data` (`slot_of_request`, in request order):
/// a slot that a later request reads too is copied, the last request of a slot takes it.
pub(crate) fn take_slots(data: &mut [Vec<f64>], slot_of_request: &[usize]) -> Vec<Vec<f64>> {
    slot_of_request
        .iter()
        .enumerate()
        .map(|(i, &slot)| {
            if slot_of_request[i + 1..].contains(&slot) {
                data[slot].clone()
            } else {
                std::mem::take(&mut data[slot])
            }
        })
        .collect()
}

fn validate_options(name: &str, options: &ReadOptions) -> Result<(), InputError> {
    let bad = |message: String| InputError::BadOption {
        at: Location::file(name),
        message,
    };
    let d = options.delimiter;
    if d.is_ascii_alphanumeric()
        || matches!(d, b'.' | b'-' | b'+' | b'\n' | b'\r' | b'"')
        || !d.is_ascii()
    {
        return Err(bad(format!("{:?} cannot be a delimiter", d as char)));
    }
    if let Some(rate) = options.rate_hz
        && !(rate.is_finite() && rate > 0.0)
    {
        return Err(bad(format!(
            "the sample rate must be a positive number of Hz, found {}",
            num(rate)
        )));
    }
    let tol = options.time_policy.rate_tolerance;
    if !(tol.is_finite() && (0.0..0.5).contains(&tol)) {
        return Err(bad(format!(
            "the rate tolerance must be in [0, 50) %, found {} %",
            num(100.0 * tol)
        )));
    }
    if options.comment == Some(d) {
        return Err(bad("the comment byte cannot be the delimiter".to_string()));
    }
    if options.time == TimeSource::RateOnly && options.rate_hz.is_none() {
        return Err(bad(
            "without a time column a sample rate is needed".to_string()
        ));
    }
    Ok(())
}
