//! Tables written as Parquet, Arrow IPC (Feather v2) or numpy `.npy`, chosen by the output's
//! extension ([`TableFormat::of`]), through the block interface [`TableSink`].
//!
//! Every format keeps the CSV header's `name[unit]`: Parquet and Arrow name each field by
//! its name (`gyro_x`) and put its unit in the field metadata under `unit` (`deg/s`; none for
//! a plain number), the key [`gyroaid_logs::columnar`] reads back; `.npy` is a 1-D structured
//! array of `<f8` fields named as the CSV header cells (`gyro_x[deg/s]`), since the format has
//! no metadata. Numbers are written in each column's unit, as in the CSV, as `f64`: a
//! write–read round trip gives the CSV's values exactly.
//!
//! - Parquet: snappy-compressed (pyarrow's and pandas' default), a row group per 1 Mi rows.
//! - Arrow IPC file: LZ4-frame compressed (pyarrow's Feather default), a record batch per
//!   block written.
//! - `.npy` (format 1.0, or 3.0 for non-ASCII names): the header is written first with a
//!   fixed-width row count, patched when the table ends; so the output must be a regular file
//!   (never standard output, a FIFO or a device).

use std::path::Path;

use super::csv_out::CsvColumn;
use super::error::OutputError;
use super::sink::TableSink;

/// The columnar output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableFormat {
    /// `.parquet`
    Parquet,
    /// `.arrow`, `.feather`: the Arrow IPC file format.
    ArrowFile,
    /// `.npy`
    Npy,
}

impl TableFormat {
    /// The format an output path's extension asks for (`.parquet`, `.arrow`, `.feather`,
    /// `.npy`, any case); `None` for every other name (CSV).
    pub fn of(path: &Path) -> Option<TableFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "parquet" => Some(TableFormat::Parquet),
            "arrow" | "feather" => Some(TableFormat::ArrowFile),
            "npy" => Some(TableFormat::Npy),
            _ => None,
        }
    }

    /// A name for messages.
    pub fn name(self) -> &'static str {
        match self {
            TableFormat::Parquet => "Parquet",
            TableFormat::ArrowFile => "Arrow IPC (Feather v2)",
            TableFormat::Npy => ".npy",
        }
    }

    /// Whether the writer seeks back (and so needs a regular file).
    pub fn needs_seek(self) -> bool {
        self == TableFormat::Npy
    }
}

/// Rows per block handed to a sink by [`write_in_blocks`].
pub const BLOCK_ROWS: usize = 64 * 1024;

/// Writes whole columns to `sink` in blocks of [`BLOCK_ROWS`] rows (at least one block, so
/// that an empty table still has its columns).
pub fn write_in_blocks(
    sink: &mut dyn TableSink,
    columns: &[CsvColumn<'_>],
) -> Result<(), OutputError> {
    super::csv_out::check_columns(columns)?;
    let rows = columns.first().map_or(0, |c| c.values_si.len());
    let mut start = 0;
    loop {
        let end = (start + BLOCK_ROWS).min(rows);
        let block: Vec<CsvColumn<'_>> = columns
            .iter()
            .map(|c| CsvColumn::new(c.name, c.unit, &c.values_si[start..end]))
            .collect();
        sink.write_block(&block)?;
        start = end;
        if start >= rows {
            return Ok(());
        }
    }
}

#[cfg(feature = "columnar")]
fn write_error(path: &Path, cause: impl std::fmt::Display) -> OutputError {
    OutputError::Io {
        path: path.to_path_buf(),
        action: "write",
        cause: std::io::Error::other(cause.to_string()),
    }
}

/// A sink of `format` writing into `out`; `path` names the output in messages.
#[cfg(feature = "columnar")]
pub fn sink<'w>(
    format: TableFormat,
    path: &Path,
    out: &'w mut dyn super::atomic::WriteSeek,
) -> Box<dyn TableSink + 'w> {
    match format {
        TableFormat::Parquet | TableFormat::ArrowFile => {
            Box::new(arrow_sink::ArrowSink::new(format, path.to_path_buf(), out))
        }
        TableFormat::Npy => Box::new(npy_sink::NpySink::new(path.to_path_buf(), out)),
    }
}

#[cfg(feature = "columnar")]
mod arrow_sink {
    use std::collections::HashMap;
    use std::path::PathBuf;
    use std::sync::Arc;

    use arrow_array::{ArrayRef, Float64Array, RecordBatch};
    use arrow_ipc::writer::{FileWriter, IpcWriteOptions};
    use arrow_schema::{DataType, Field, Schema, SchemaRef};
    use gyroaid_logs::columnar::UNIT_KEY;
    use parquet::arrow::ArrowWriter;
    use parquet::basic::Compression;
    use parquet::file::properties::WriterProperties;

    use super::{CsvColumn, OutputError, TableFormat, TableSink, write_error};
    use crate::io::atomic::WriteSeek;
    use crate::io::sink::FixedColumns;
    use crate::io::units::Unit;

    /// Rows per Parquet row group.
    const ROW_GROUP_ROWS: usize = 1 << 20;

    enum Writer<'w> {
        Parquet(ArrowWriter<&'w mut dyn WriteSeek>),
        Ipc(FileWriter<&'w mut dyn WriteSeek>),
    }

    /// Parquet or Arrow IPC: the schema from the first block, a record batch per block.
    pub(super) struct ArrowSink<'w> {
        format: TableFormat,
        path: PathBuf,
        out: Option<&'w mut dyn WriteSeek>,
        schema: Option<SchemaRef>,
        columns: FixedColumns,
        writer: Option<Writer<'w>>,
    }

    impl<'w> ArrowSink<'w> {
        pub(super) fn new(format: TableFormat, path: PathBuf, out: &'w mut dyn WriteSeek) -> Self {
            ArrowSink {
                format,
                path,
                out: Some(out),
                schema: None,
                columns: FixedColumns::default(),
                writer: None,
            }
        }

        fn start(&mut self, columns: &[CsvColumn<'_>]) -> Result<(), OutputError> {
            let fields: Vec<Field> = columns
                .iter()
                .map(|c| {
                    let field = Field::new(c.name, DataType::Float64, false);
                    match c.unit {
                        Unit::One => field,
                        unit => field.with_metadata(HashMap::from([(
                            UNIT_KEY.to_string(),
                            unit.symbol().to_string(),
                        )])),
                    }
                })
                .collect();
            let schema = Arc::new(Schema::new(fields));
            let out = self.out.take().expect("started once");
            let bad = |e: &dyn std::fmt::Display| write_error(&self.path, e);
            self.writer = Some(match self.format {
                TableFormat::Parquet => {
                    let props = WriterProperties::builder()
                        .set_compression(Compression::SNAPPY)
                        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
                        .build();
                    Writer::Parquet(
                        ArrowWriter::try_new(out, schema.clone(), Some(props))
                            .map_err(|e| bad(&e))?,
                    )
                }
                _ => {
                    let options = IpcWriteOptions::default()
                        .try_with_compression(Some(arrow_ipc::CompressionType::LZ4_FRAME))
                        .map_err(|e| bad(&e))?;
                    Writer::Ipc(
                        FileWriter::try_new_with_options(out, &schema, options)
                            .map_err(|e| bad(&e))?,
                    )
                }
            });
            self.schema = Some(schema);
            Ok(())
        }
    }

    impl TableSink for ArrowSink<'_> {
        fn write_block(&mut self, columns: &[CsvColumn<'_>]) -> Result<(), OutputError> {
            if self.columns.check(&self.path, columns)? {
                self.start(columns)?;
            }
            let schema = self.schema.as_ref().expect("started");
            let arrays: Vec<ArrayRef> = columns
                .iter()
                .map(|c| {
                    let values: Vec<f64> = c.values_si.iter().map(|&v| c.unit.from_si(v)).collect();
                    Arc::new(Float64Array::from(values)) as ArrayRef
                })
                .collect();
            let batch = RecordBatch::try_new(schema.clone(), arrays)
                .map_err(|e| write_error(&self.path, e))?;
            match self.writer.as_mut().expect("started") {
                Writer::Parquet(w) => w.write(&batch).map_err(|e| write_error(&self.path, e)),
                Writer::Ipc(w) => w.write(&batch).map_err(|e| write_error(&self.path, e)),
            }
        }

        fn finish(mut self: Box<Self>) -> Result<(), OutputError> {
            if self.writer.is_none() {
                self.start(&[])?;
            }
            let path = self.path.clone();
            let out = match self.writer.take().expect("started") {
                Writer::Parquet(w) => w.into_inner().map_err(|e| write_error(&path, e))?,
                Writer::Ipc(mut w) => {
                    w.finish().map_err(|e| write_error(&path, e))?;
                    w.into_inner().map_err(|e| write_error(&path, e))?
                }
            };
            out.flush().map_err(|cause| OutputError::Io {
                path,
                action: "write",
                cause,
            })
        }
    }
}

#[cfg(feature = "columnar")]
mod npy_sink {
    use std::io::SeekFrom;
    use std::path::{Path, PathBuf};

    use super::{CsvColumn, OutputError, TableSink};
    use crate::io::atomic::WriteSeek;
    use crate::io::csv_out::header_cell;
    use crate::io::sink::FixedColumns;

    /// Width of the row count in the header: any `usize` fits.
    const COUNT_WIDTH: usize = 20;

    /// A 1-D structured `.npy` of `<f8` fields; the row count patched in at the end.
    pub(super) struct NpySink<'w> {
        path: PathBuf,
        out: &'w mut dyn WriteSeek,
        /// The columns of the first block.
        columns: FixedColumns,
        /// The byte offset of the row count, once the header is written.
        count_at: Option<u64>,
        rows: usize,
        row_bytes: Vec<u8>,
    }

    impl<'w> NpySink<'w> {
        pub(super) fn new(path: PathBuf, out: &'w mut dyn WriteSeek) -> Self {
            NpySink {
                path,
                out,
                columns: FixedColumns::default(),
                count_at: None,
                rows: 0,
                row_bytes: Vec::new(),
            }
        }

        fn start(&mut self, columns: &[CsvColumn<'_>]) -> Result<(), OutputError> {
            let (header, count_at) = header(columns);
            self.out.write_all(&header).map_err(io_error(&self.path))?;
            self.count_at = Some(count_at);
            Ok(())
        }
    }

    fn io_error(path: &Path) -> impl Fn(std::io::Error) -> OutputError + '_ {
        move |cause| OutputError::Io {
            path: path.to_path_buf(),
            action: "write",
            cause,
        }
    }

    /// The preamble and header of a 1-D structured array of `<f8` fields named by the CSV
    /// header cells, with a blank row count of [`COUNT_WIDTH`] characters; and the byte
    /// offset of that count. Version 1.0 (header length in 2 bytes, latin-1 names) when it
    /// fits, else 2.0; 3.0 for names beyond ASCII (UTF-8).
    pub(super) fn header(columns: &[CsvColumn<'_>]) -> (Vec<u8>, u64) {
        let quote = |s: &str| s.replace('\\', "\\\\").replace('\'', "\\'");
        let descr: Vec<String> = columns
            .iter()
            .map(|c| format!("('{}', '<f8')", quote(&header_cell(c.name, c.unit))))
            .collect();
        let descr = if descr.is_empty() {
            // numpy cannot make a structured dtype without fields; a plain `<f8` of no rows.
            "'<f8'".to_string()
        } else {
            format!("[{}]", descr.join(", "))
        };
        let head = format!("{{'descr': {descr}, 'fortran_order': False, 'shape': (");
        let tail = ",), }";
        let ascii = head.is_ascii();
        let unpadded = head.len() + COUNT_WIDTH + tail.len() + 1;
        let (version, len_bytes) = match (ascii, unpadded + 10 <= u16::MAX as usize) {
            (true, true) => (1u8, 2usize),
            (true, false) => (2, 4),
            (false, _) => (3, 4),
        };
        // The data starts at a multiple of 64 bytes; the header ends in a newline.
        let pre = 6 + 2 + len_bytes;
        let total = (pre + unpadded).div_ceil(64) * 64;
        let header_len = total - pre;
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"\x93NUMPY");
        out.extend_from_slice(&[version, 0]);
        if len_bytes == 2 {
            out.extend_from_slice(&(header_len as u16).to_le_bytes());
        } else {
            out.extend_from_slice(&(header_len as u32).to_le_bytes());
        }
        out.extend_from_slice(head.as_bytes());
        let count_at = out.len() as u64;
        out.extend_from_slice(format!("{:>COUNT_WIDTH$}", 0).as_bytes());
        out.extend_from_slice(tail.as_bytes());
        out.resize(total - 1, b' ');
        out.push(b'\n');
        (out, count_at)
    }

    impl TableSink for NpySink<'_> {
        fn write_block(&mut self, columns: &[CsvColumn<'_>]) -> Result<(), OutputError> {
            if self.columns.check(&self.path, columns)? {
                self.start(columns)?;
            }
            let rows = columns.first().map_or(0, |c| c.values_si.len());
            let mut bytes = std::mem::take(&mut self.row_bytes);
            bytes.clear();
            bytes.reserve(rows * columns.len() * 8);
            for i in 0..rows {
                for c in columns {
                    bytes.extend_from_slice(&c.unit.from_si(c.values_si[i]).to_le_bytes());
                }
            }
            self.out.write_all(&bytes).map_err(io_error(&self.path))?;
            self.row_bytes = bytes;
            self.rows += rows;
            Ok(())
        }

        fn finish(mut self: Box<Self>) -> Result<(), OutputError> {
            if self.count_at.is_none() {
                self.start(&[])?;
            }
            let count_at = self.count_at.expect("started");
            let count = format!("{:>COUNT_WIDTH$}", self.rows);
            let io = io_error(&self.path);
            let end = self.out.stream_position().map_err(&io)?;
            self.out.seek(SeekFrom::Start(count_at)).map_err(&io)?;
            self.out.write_all(count.as_bytes()).map_err(&io)?;
            self.out.seek(SeekFrom::Start(end)).map_err(&io)?;
            self.out.flush().map_err(&io)
        }
    }
}

#[cfg(all(test, feature = "columnar"))]
mod tests {
    use super::*;
    use crate::io::units::Unit;

    #[test]
    fn formats_follow_the_extension() {
        assert_eq!(
            TableFormat::of(Path::new("a/b.PARQUET")),
            Some(TableFormat::Parquet)
        );
        assert_eq!(
            TableFormat::of(Path::new("b.feather")),
            Some(TableFormat::ArrowFile)
        );
        assert_eq!(
            TableFormat::of(Path::new("b.arrow")),
            Some(TableFormat::ArrowFile)
        );
        assert_eq!(TableFormat::of(Path::new("b.npy")), Some(TableFormat::Npy));
        assert_eq!(TableFormat::of(Path::new("b.csv")), None);
        assert_eq!(TableFormat::of(Path::new("b.parquet.gz")), None);
        assert_eq!(TableFormat::of(Path::new("-")), None);
    }

    #[test]
    fn npy_headers_are_aligned_and_the_count_is_patched_in_place() {
        let t = [0.0, 0.5];
        let g = [1.0, 2.0];
        let columns = [
            CsvColumn::new("t", Unit::Second, &t),
            CsvColumn::new("it's", Unit::One, &g),
        ];
        let (header, count_at) = npy_sink::header(&columns);
        assert_eq!(header.len() % 64, 0);
        assert_eq!(*header.last().unwrap(), b'\n');
        let text = std::str::from_utf8(&header[10..]).unwrap();
        assert!(
            text.starts_with(
                "{'descr': [('t[s]', '<f8'), ('it\\'s', '<f8')], 'fortran_order': False, 'shape': ("
            ),
            "{text}"
        );
        let mut file = std::io::Cursor::new(Vec::new());
        {
            let mut sink = sink(TableFormat::Npy, Path::new("x.npy"), &mut file);
            sink.write_block(&columns).unwrap();
            sink.write_block(&columns).unwrap();
            sink.finish().unwrap();
        }
        let bytes = file.into_inner();
        assert_eq!(
            &bytes[..header.len()][..count_at as usize],
            &header[..count_at as usize]
        );
        let count = std::str::from_utf8(&bytes[count_at as usize..count_at as usize + 20]).unwrap();
        assert_eq!(count.trim(), "4");
        assert_eq!(bytes.len(), header.len() + 4 * 2 * 8);
    }
}
