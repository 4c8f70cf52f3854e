//! Parquet and Arrow IPC through the arrow-rs crates: the schema as header fields, the
//! requested columns decoded batch by batch (only those: a projection) into `f64`.

use std::fs::File;
use std::path::{Path, PathBuf};

use arrow_array::cast::AsArray;
use arrow_array::types::{
    DurationMicrosecondType, DurationMillisecondType, DurationNanosecondType, DurationSecondType,
    Float16Type, Float32Type, Float64Type, Int8Type, Int16Type, Int32Type, Int64Type,
    TimestampMicrosecondType, TimestampMillisecondType, TimestampNanosecondType,
    TimestampSecondType, UInt8Type, UInt16Type, UInt32Type, UInt64Type,
};
use arrow_array::{Array, ArrowPrimitiveType, RecordBatch};
use arrow_ipc::reader::{FileReader, StreamReader};
use arrow_schema::{ArrowError, DataType, SchemaRef, TimeUnit};
use parquet::arrow::ProjectionMask;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

use gyroaid_analysis::progress::Progress;

use super::{ColumnarFormat, Decoded, FieldType, RowGroups, SlotColumn, UNIT_KEY, null_error};
use crate::csv::{InputError, Location};

/// Rows per batch asked of the Parquet reader.
const BATCH_ROWS: usize = 64 * 1024;

/// A Parquet or Arrow IPC file whose schema has been read.
pub(crate) struct ArrowSource {
    path: PathBuf,
    format: ColumnarFormat,
    schema: SchemaRef,
    /// Parquet: the first row of each row group.
    row_group_starts: Vec<usize>,
    /// Parquet: rows in the file (from the footer).
    total_rows: usize,
}

fn damaged(
    name: &str,
    format: ColumnarFormat,
    where_: &str,
    e: impl std::fmt::Display,
) -> InputError {
    InputError::BadOption {
        at: Location::file(name),
        message: format!(
            "cannot read it as {}{where_}: {e} (is it cut short or damaged?)",
            format.name()
        ),
    }
}

fn open_file(name: &str, path: &Path) -> Result<File, InputError> {
    File::open(path).map_err(|cause| InputError::Io {
        at: Location::file(name),
        cause,
    })
}

impl ArrowSource {
    pub(crate) fn open(
        name: &str,
        path: &Path,
        format: ColumnarFormat,
    ) -> Result<ArrowSource, InputError> {
        let file = open_file(name, path)?;
        let bad = |e: &dyn std::fmt::Display| damaged(name, format, "", e);
        let (schema, row_group_starts, total_rows) = match format {
            ColumnarFormat::Parquet => {
                let builder =
                    ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| bad(&e))?;
                let mut starts = Vec::new();
                let mut total = 0usize;
                for rg in builder.metadata().row_groups() {
                    starts.push(total);
                    total += usize::try_from(rg.num_rows()).unwrap_or(0);
                }
                (builder.schema().clone(), starts, total)
            }
            ColumnarFormat::ArrowFile => {
                check_compressed_sizes(name, &file, format)?;
                let reader = FileReader::try_new_buffered(file, None).map_err(|e| bad(&e))?;
                (reader.schema(), Vec::new(), 0)
            }
            _ => {
                check_stream_end(name, &file)?;
                check_compressed_sizes(name, &file, format)?;
                let reader = StreamReader::try_new_buffered(file, None).map_err(|e| bad(&e))?;
                (reader.schema(), Vec::new(), 0)
            }
        };
        Ok(ArrowSource {
            path: path.to_path_buf(),
            format,
            schema,
            row_group_starts,
            total_rows,
        })
    }

    /// The top-level fields: name, unit from the metadata, type.
    pub(crate) fn fields(&self) -> Vec<(String, Option<String>, FieldType)> {
        self.schema
            .fields()
            .iter()
            .map(|f| {
                (
                    f.name().clone(),
                    f.metadata().get(UNIT_KEY).cloned(),
                    field_type(f.data_type()),
                )
            })
            .collect()
    }

    pub(crate) fn types(&self) -> Vec<FieldType> {
        self.fields().into_iter().map(|(_, _, t)| t).collect()
    }

    /// Decodes the columns of `slots` (every batch, only those columns).
    pub(crate) fn decode(
        self,
        name: &str,
        slots: &[SlotColumn<'_>],
        progress: &dyn Progress,
    ) -> Result<Decoded, InputError> {
        let mut projection: Vec<usize> = slots.iter().map(|s| s.field).collect();
        projection.sort_unstable();
        projection.dedup();
        let position: Vec<usize> = slots
            .iter()
            .map(|s| projection.binary_search(&s.field).expect("projected"))
            .collect();
        let file = open_file(name, &self.path)?;
        let batches: Box<dyn Iterator<Item = Result<RecordBatch, ArrowError>>> = match self.format {
            ColumnarFormat::Parquet => {
                let builder = ParquetRecordBatchReaderBuilder::try_new(file)
                    .map_err(|e| damaged(name, self.format, "", e))?;
                let mask = ProjectionMask::roots(builder.parquet_schema(), projection.clone());
                Box::new(
                    builder
                        .with_projection(mask)
                        .with_batch_size(BATCH_ROWS)
                        .build()
                        .map_err(|e| damaged(name, self.format, "", e))?,
                )
            }
            ColumnarFormat::ArrowFile => Box::new(
                FileReader::try_new_buffered(file, Some(projection.clone()))
                    .map_err(|e| damaged(name, self.format, "", e))?,
            ),
            _ => Box::new(
                StreamReader::try_new_buffered(file, Some(projection.clone()))
                    .map_err(|e| damaged(name, self.format, "", e))?,
            ),
        };
        let parquet = self.format == ColumnarFormat::Parquet;
        let mut groups = RowGroups {
            noun: if parquet { "row group" } else { "batch" },
            starts: if parquet {
                self.row_group_starts.clone()
            } else {
                Vec::new()
            },
        };
        let mut data: Vec<Vec<f64>> = slots
            .iter()
            .map(|_| Vec::with_capacity(self.total_rows))
            .collect();
        let mut first_stamp: Vec<Option<i64>> = vec![None; slots.len()];
        let mut rows = 0usize;
        progress.start(
            if parquet { self.total_rows as u64 } else { 0 },
            &format!("reading {name}"),
        );
        for (b, batch) in batches.enumerate() {
            let batch = batch.map_err(|e| {
                let at = if parquet {
                    format!(" at {}", groups.place(rows).split(',').next().unwrap_or(""))
                } else {
                    format!(" at batch {}", b + 1)
                };
                damaged(name, self.format, &at, e)
            })?;
            if !parquet {
                groups.starts.push(rows);
            }
            for (k, slot) in slots.iter().enumerate() {
                let array = batch.column(position[k]);
                if !slot.allow_missing
                    && let Some(nulls) = array.logical_nulls()
                    && let Some(i) = (0..array.len()).find(|&i| nulls.is_null(i))
                {
                    return Err(null_error(name, &groups, rows + i, slot));
                }
                append_f64(&mut data[k], array.as_ref(), &mut first_stamp[k]);
            }
            rows += batch.num_rows();
            progress.advance(batch.num_rows() as u64);
        }
        progress.finish();
        Ok(Decoded { data, rows, groups })
    }
}

/// The end-of-stream marker every writer closes an Arrow IPC stream with (format ≥ 0.15).
const END_OF_STREAM: [u8; 8] = [0xff, 0xff, 0xff, 0xff, 0, 0, 0, 0];

/// A stream cut at a message boundary would read as a shorter valid stream: the marker at the
/// end tells a whole stream from a cut one.
fn check_stream_end(name: &str, file: &File) -> Result<(), InputError> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = file;
    let mut tail = [0u8; 8];
    let whole = f.seek(SeekFrom::End(-8)).is_ok() && f.read_exact(&mut tail).is_ok();
    f.seek(SeekFrom::Start(0)).map_err(|cause| InputError::Io {
        at: Location::file(name),
        cause,
    })?;
    if whole && tail == END_OF_STREAM {
        Ok(())
    } else {
        Err(InputError::BadOption {
            at: Location::file(name),
            message: "the Arrow IPC stream does not end with its end-of-stream marker: it is cut short (or its writer was never closed)".into(),
        })
    }
}

/// Checks the sizes the compressed buffers of an Arrow IPC file or stream declare before the
/// arrow-rs reader allocates them: a damaged length would otherwise ask for petabytes and
/// abort the process. A buffer may declare at most what 16 bytes per row (the widest fixed-
/// width value) or 255 bytes per compressed byte (LZ4's largest ratio) come to, whichever is
/// more; only the metadata and 8 bytes per buffer are read.
fn check_compressed_sizes(
    name: &str,
    file: &File,
    format: ColumnarFormat,
) -> Result<(), InputError> {
    use std::io::{Read, Seek, SeekFrom};
    let mut f = file;
    let bad = |what: String| damaged(name, format, "", what);
    let io = |cause| InputError::Io {
        at: Location::file(name),
        cause,
    };
    let size = f.metadata().map_err(io)?.len();
    let mut read_at = |offset: u64, len: usize| -> Option<Vec<u8>> {
        let mut buf = vec![0u8; len];
        (offset.checked_add(len as u64)? <= size).then_some(())?;
        f.seek(SeekFrom::Start(offset)).ok()?;
        f.read_exact(&mut buf).ok()?;
        Some(buf)
    };
    // (message offset, its metadata length or None to read it from the prefix)
    let check = |read_at: &mut dyn FnMut(u64, usize) -> Option<Vec<u8>>,
                 at: u64,
                 batch: usize|
     -> Result<Option<u64>, InputError> {
        let cut = || bad(format!("message {batch} at byte {at} is cut short"));
        let prefix = read_at(at, 8).ok_or_else(cut)?;
        let (len, start) = if prefix[..4] == [0xff; 4] {
            (
                i32::from_le_bytes(prefix[4..8].try_into().expect("4 bytes")),
                at + 8,
            )
        } else {
            (
                i32::from_le_bytes(prefix[..4].try_into().expect("4 bytes")),
                at + 4,
            )
        };
        if len == 0 {
            return Ok(None);
        }
        let len = usize::try_from(len).map_err(|_| cut())?;
        if len as u64 > size {
            return Err(cut());
        }
        let meta = read_at(start, len).ok_or_else(cut)?;
        let message = arrow_ipc::root_as_message(&meta)
            .map_err(|e| bad(format!("message {batch} at byte {at}: {e}")))?;
        let body = start + len as u64;
        let body_len = u64::try_from(message.bodyLength()).map_err(|_| cut())?;
        let batch_header = message
            .header_as_record_batch()
            .or_else(|| message.header_as_dictionary_batch().and_then(|d| d.data()));
        if let Some(rb) = batch_header
            && rb.compression().is_some()
        {
            let rows = u64::try_from(rb.length()).unwrap_or(u64::MAX);
            for b in rb.buffers().iter().flatten() {
                let (offset, length) = (b.offset() as u64, b.length() as u64);
                if length < 8 {
                    continue;
                }
                let head = read_at(body + offset, 8).ok_or_else(cut)?;
                let declared = i64::from_le_bytes(head.try_into().expect("8 bytes"));
                if declared == -1 {
                    // Stored uncompressed.
                    continue;
                }
                let limit = rows.saturating_mul(16).max(length.saturating_mul(255)) + 64;
                if declared < -1 || declared as u64 > limit {
                    return Err(bad(format!(
                        "record batch {batch} declares a compressed buffer of {declared} bytes, more than {length} compressed bytes for {rows} rows can hold"
                    )));
                }
            }
        }
        Ok(Some(body + body_len))
    };
    if format == ColumnarFormat::ArrowFile {
        let tail = read_at(size.saturating_sub(10), 10)
            .ok_or_else(|| bad("the file ends before its footer".into()))?;
        let footer_len = u64::from(u32::from_le_bytes(tail[..4].try_into().expect("4 bytes")));
        let footer = (footer_len + 10 <= size)
            .then(|| read_at(size - 10 - footer_len, footer_len as usize))
            .flatten()
            .ok_or_else(|| bad("the footer is cut short".into()))?;
        let footer =
            arrow_ipc::root_as_footer(&footer).map_err(|e| bad(format!("the footer: {e}")))?;
        let mut offsets: Vec<i64> = Vec::new();
        for blocks in [footer.dictionaries(), footer.recordBatches()]
            .into_iter()
            .flatten()
        {
            offsets.extend(blocks.iter().map(|b| b.offset()));
        }
        for (k, offset) in offsets.into_iter().enumerate() {
            let at = u64::try_from(offset).map_err(|_| bad("a negative block offset".into()))?;
            check(&mut read_at, at, k + 1)?;
        }
    } else {
        let mut at = 0u64;
        let mut k = 0;
        while at < size {
            match check(&mut read_at, at, k)? {
                Some(next) => at = next,
                None => break,
            }
            k += 1;
        }
    }
    f.seek(SeekFrom::Start(0)).map_err(io)?;
    Ok(())
}

fn field_type(dt: &DataType) -> FieldType {
    let numeric = matches!(
        dt,
        DataType::Float16
            | DataType::Float32
            | DataType::Float64
            | DataType::Int8
            | DataType::Int16
            | DataType::Int32
            | DataType::Int64
            | DataType::UInt8
            | DataType::UInt16
            | DataType::UInt32
            | DataType::UInt64
            | DataType::Boolean
            | DataType::Timestamp(..)
            | DataType::Duration(_)
    );
    FieldType {
        label: dt.to_string(),
        numeric,
        seconds: matches!(dt, DataType::Timestamp(..) | DataType::Duration(_)),
    }
}

/// Appends a primitive array's values, nulls as NaN.
fn extend<T: ArrowPrimitiveType>(
    out: &mut Vec<f64>,
    array: &dyn Array,
    convert: impl Fn(T::Native) -> f64,
) {
    let a = array.as_primitive::<T>();
    if a.null_count() == 0 {
        out.extend(a.values().iter().map(|&v| convert(v)));
    } else {
        out.extend(a.iter().map(|v| v.map_or(f64::NAN, &convert)));
    }
}

/// Seconds from an integer count of `unit`: divided, so the result is correctly rounded.
fn seconds(count: i64, unit: TimeUnit) -> f64 {
    let c = count as f64;
    match unit {
        TimeUnit::Second => c,
        TimeUnit::Millisecond => c / 1e3,
        TimeUnit::Microsecond => c / 1e6,
        TimeUnit::Nanosecond => c / 1e9,
    }
}

/// Appends `array` (a type [`field_type`] calls numeric) as `f64`. Timestamps become seconds
/// since the column's first stamp (`first`, set by the first batch that has one).
fn append_f64(out: &mut Vec<f64>, array: &dyn Array, first: &mut Option<i64>) {
    match array.data_type() {
        DataType::Float64 => extend::<Float64Type>(out, array, |v| v),
        DataType::Float32 => extend::<Float32Type>(out, array, f64::from),
        DataType::Float16 => extend::<Float16Type>(out, array, |v| v.to_f64()),
        DataType::Int8 => extend::<Int8Type>(out, array, f64::from),
        DataType::Int16 => extend::<Int16Type>(out, array, f64::from),
        DataType::Int32 => extend::<Int32Type>(out, array, f64::from),
        DataType::Int64 => extend::<Int64Type>(out, array, |v| v as f64),
        DataType::UInt8 => extend::<UInt8Type>(out, array, f64::from),
        DataType::UInt16 => extend::<UInt16Type>(out, array, f64::from),
        DataType::UInt32 => extend::<UInt32Type>(out, array, f64::from),
        DataType::UInt64 => extend::<UInt64Type>(out, array, |v| v as f64),
        DataType::Boolean => {
            let a = array.as_boolean();
            out.extend(
                a.iter()
                    .map(|v| v.map_or(f64::NAN, |b| if b { 1.0 } else { 0.0 })),
            );
        }
        DataType::Timestamp(unit, _) => {
            let unit = *unit;
            let stamps: Vec<Option<i64>> = match unit {
                TimeUnit::Second => array.as_primitive::<TimestampSecondType>().iter().collect(),
                TimeUnit::Millisecond => array
                    .as_primitive::<TimestampMillisecondType>()
                    .iter()
                    .collect(),
                TimeUnit::Microsecond => array
                    .as_primitive::<TimestampMicrosecondType>()
                    .iter()
                    .collect(),
                TimeUnit::Nanosecond => array
                    .as_primitive::<TimestampNanosecondType>()
                    .iter()
                    .collect(),
            };
            if first.is_none() {
                *first = stamps.iter().flatten().next().copied();
            }
            let t0 = first.unwrap_or(0);
            out.extend(
                stamps
                    .iter()
                    .map(|s| s.map_or(f64::NAN, |v| seconds(v.wrapping_sub(t0), unit))),
            );
        }
        DataType::Duration(unit) => {
            let unit = *unit;
            match unit {
                TimeUnit::Second => extend::<DurationSecondType>(out, array, |v| seconds(v, unit)),
                TimeUnit::Millisecond => {
                    extend::<DurationMillisecondType>(out, array, |v| seconds(v, unit))
                }
                TimeUnit::Microsecond => {
                    extend::<DurationMicrosecondType>(out, array, |v| seconds(v, unit))
                }
                TimeUnit::Nanosecond => {
                    extend::<DurationNanosecondType>(out, array, |v| seconds(v, unit))
                }
            }
        }
        other => unreachable!("{other} is refused before decoding"),
    }
}
