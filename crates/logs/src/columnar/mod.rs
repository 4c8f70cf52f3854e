//! Columnar logs: Parquet, Arrow IPC (the file format, Feather v2, and the stream format) and
//! numpy `.npy`, read into the same [`Table`] as a CSV, with the same column requests, unit
//! rules, time column and time checks ([`crate::csv`]).
//!
//! # Formats, told by content
//!
//! [`detect`] looks at the first bytes: `PAR1` is Parquet, `ARROW1` an Arrow IPC file (what
//! pyarrow's `feather.write_feather` and `ipc.new_file` write), a continuation marker
//! `FF FF FF FF` followed by a schema message an Arrow IPC stream, `\x93NUMPY` a `.npy`
//! array. The file name plays no part.
//!
//! # Columns and units
//!
//! - **Arrow and Parquet**: the schema's top-level fields are the columns, by name. A field's
//!   unit is its metadata key `unit` (`{"unit": "deg/s"}`, as gyroaid writes and as
//!   `pyarrow.field("gyro_x", pa.float64(), metadata={"unit": "deg/s"})` sets it), or a bracket
//!   in its name (`gyro_x[deg/s]`), spelled as in a CSV header; both present and disagreeing is
//!   an error when the column is used. A column then matches a request as a CSV header cell
//!   `name[unit]` does.
//! - **`.npy`**: a 2-D array's columns are named `1`, `2`, ... (as a header-less CSV); a 1-D
//!   array is the one column `1`; a structured array's columns are its field names (a bracket
//!   there is the unit: `np.dtype([("t[s]", "<f8"), ("gyro_x[deg/s]", "<f4")])`).
//! - **Types**: floats (f32 widened to f64), signed and unsigned integers (widened to f64:
//!   exact up to 2⁵³), booleans (0 and 1). Arrow `timestamp` columns are seconds (from their own unit:
//!   s, ms, µs, ns) since the first stamp of the column, so the steps of a µs clock come out
//!   exact instead of rounded at 10⁹ s since 1970; their unit is `s`. Arrow `duration` columns
//!   are seconds too, as stored. Other types (text, lists, structs, decimals) are listed by
//!   name but refused when a request names them.
//! - **Nulls** are missing samples: like an empty CSV cell they are refused unless the request
//!   allows missing values ([`crate::csv::ColumnRequest::allow_non_finite`]), then read as NaN.
//!
//! Messages name the file, the column and, for a cell, where it lies: `row group 2, row 17
//! (row 1041 of the file)` for Parquet, `batch 3, row 5 (row 2053 of the file)` for Arrow,
//! `row 17` for `.npy`.

mod arrow;
mod npy;

use std::fs::File;
use std::io::Read as _;
use std::path::Path;

use gyroaid_analysis::progress::Progress;

use crate::csv::header::{self, HeaderField};
use crate::csv::stamps::{RowLocator, time_base_of};
use crate::csv::units::{Unit, UnitSuffix, split_name_unit};
use crate::csv::{ColumnRequest, InputError, Location, ReadOptions, Table, assemble, num};

/// The field-metadata key that holds a column's unit in Arrow and Parquet files.
pub const UNIT_KEY: &str = "unit";

/// The columnar formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnarFormat {
    /// Apache Parquet.
    Parquet,
    /// The Arrow IPC file format (Feather v2).
    ArrowFile,
    /// The Arrow IPC stream format.
    ArrowStream,
    /// A numpy `.npy` array.
    Npy,
}

impl ColumnarFormat {
    /// A name for messages.
    pub fn name(self) -> &'static str {
        match self {
            ColumnarFormat::Parquet => "Parquet",
            ColumnarFormat::ArrowFile => "Arrow IPC file (Feather v2)",
            ColumnarFormat::ArrowStream => "Arrow IPC stream",
            ColumnarFormat::Npy => "numpy .npy",
        }
    }
}

/// The columnar format of a file by its first bytes (at least 8 of them), `None` for
/// anything else.
pub fn detect(head: &[u8]) -> Option<ColumnarFormat> {
    if head.starts_with(b"PAR1") {
        Some(ColumnarFormat::Parquet)
    } else if head.starts_with(b"ARROW1") {
        Some(ColumnarFormat::ArrowFile)
    } else if head.starts_with(b"\x93NUMPY") {
        Some(ColumnarFormat::Npy)
    } else if head.len() >= 8 && head[..4] == [0xff; 4] && head[4..8] != [0; 4] {
        // A stream starts with its schema message: the continuation marker, then the
        // (non-zero) length of the message's flatbuffer.
        Some(ColumnarFormat::ArrowStream)
    } else {
        None
    }
}

/// The columnar format of the file at `path` by its first bytes; `None` for anything else and
/// for a file that cannot be read (the CSV reader then reports it).
pub fn sniff(path: &Path) -> Option<ColumnarFormat> {
    let mut head = [0u8; 8];
    let mut file = File::open(path).ok()?;
    let mut n = 0;
    while n < head.len() {
        match file.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(_) => return None,
        }
    }
    detect(&head[..n])
}

/// A columnar log opened, its schema read: ask [`ColumnarReader::has_column`], then
/// [`ColumnarReader::read`].
pub struct ColumnarReader {
    name: String,
    format: ColumnarFormat,
    fields: Vec<HeaderField>,
    options: ReadOptions,
    source: Source,
}

enum Source {
    Arrow(arrow::ArrowSource),
    Npy(npy::NpySource),
}

/// Decoded columns of the slots, and where their rows lie.
pub(crate) struct Decoded {
    /// One column per slot, in the field's stored unit (timestamps: seconds).
    pub(crate) data: Vec<Vec<f64>>,
    /// Rows read.
    pub(crate) rows: usize,
    /// Where each row lies in the file's groups (row groups, batches), for messages.
    pub(crate) groups: RowGroups,
}

/// The rows' grouping in the file: the first row of each group, and what a group is called.
#[derive(Clone, Debug, Default)]
pub(crate) struct RowGroups {
    /// `"row group"`, `"batch"`, or empty for a file of one block of rows.
    pub(crate) noun: &'static str,
    /// The first row (0-based, in the file) of each group.
    pub(crate) starts: Vec<usize>,
}

impl RowGroups {
    /// `row group 2, row 17 (row 1041 of the file)`, or `row 17`; everything 1-based.
    pub(crate) fn place(&self, row: usize) -> String {
        if self.noun.is_empty() || self.starts.is_empty() {
            return format!("row {}", row + 1);
        }
        let g = self.starts.partition_point(|&s| s <= row).max(1) - 1;
        format!(
            "{} {}, row {} (row {} of the file)",
            self.noun,
            g + 1,
            row - self.starts[g] + 1,
            row + 1
        )
    }
}

/// How one field is stored, for decoding and messages.
#[derive(Clone, Debug)]
pub(crate) struct FieldType {
    /// The type's name as the format spells it (`double`, `timestamp[us]`, `<f4`).
    pub(crate) label: String,
    /// Whether it can be read as numbers.
    pub(crate) numeric: bool,
    /// Whether the column is a time type read as seconds (its unit is then `s`).
    pub(crate) seconds: bool,
}

impl ColumnarReader {
    /// Opens the file at `path` and reads its schema (or `.npy` header).
    pub fn open(path: &Path, options: &ReadOptions) -> Result<ColumnarReader, InputError> {
        Self::open_named(path, &path.display().to_string(), options)
    }

    /// [`ColumnarReader::open`], the file named `name` in messages (a temporary copy of
    /// standard input is `<stdin>`).
    pub fn open_named(
        path: &Path,
        name: &str,
        options: &ReadOptions,
    ) -> Result<ColumnarReader, InputError> {
        let name = name.to_string();
        let file = File::open(path).map_err(|cause| InputError::Io {
            at: Location::file(&name),
            cause,
        })?;
        let mut head = [0u8; 8];
        let n = (&file).read(&mut head).unwrap_or(0);
        let format = detect(&head[..n]).ok_or_else(|| InputError::BadOption {
            at: Location::file(&name),
            message: "not a Parquet, Arrow IPC or .npy file".into(),
        })?;
        if !options.has_header && format != ColumnarFormat::Npy {
            return Err(InputError::BadOption {
                at: Location::file(&name),
                message: format!(
                    "a {} file names its columns itself; --no-header applies to CSV",
                    format.name()
                ),
            });
        }
        let (source, raw) = match format {
            ColumnarFormat::Npy => {
                let s = npy::NpySource::open(&name, file)?;
                let raw = s.fields();
                (Source::Npy(s), raw)
            }
            _ => {
                let s = guarded(&name, format, || {
                    arrow::ArrowSource::open(&name, path, format)
                })?;
                let raw = s.fields();
                (Source::Arrow(s), raw)
            }
        };
        let fields = raw
            .into_iter()
            .map(|(field_name, unit, ty)| header_field(&field_name, unit.as_deref(), &ty))
            .collect();
        Ok(ColumnarReader {
            name,
            format,
            fields,
            options: options.clone(),
            source,
        })
    }

    /// The format.
    pub fn format(&self) -> ColumnarFormat {
        self.format
    }

    /// The columns as a CSV header would spell them (`gyro_x[deg/s]`: the unit from the
    /// metadata or the name).
    pub fn headers(&self) -> impl Iterator<Item = &str> {
        self.fields.iter().map(|f| f.header.as_str())
    }

    /// Whether a column matches this request (by name or header text, else by name ignoring
    /// case), as for a CSV header.
    pub fn has_column(&self, request: &ColumnRequest) -> bool {
        !header::matching_fields(&self.fields, request).is_empty()
    }

    /// The column the time will be read from, when there is one.
    pub fn time_header(&self) -> Option<String> {
        let request = header::time_request(&self.name, 0, &self.fields, &self.options).ok()??;
        let field = *header::matching_fields(&self.fields, &request).first()?;
        Some(self.fields[field].header.clone())
    }

    /// Reads the requested columns in SI units, in request order, and checks the time base,
    /// as [`crate::csv::CsvReader::read`] does; `progress` hears of the rows decoded.
    pub fn read(
        self,
        columns: &[ColumnRequest],
        progress: &dyn Progress,
    ) -> Result<Table, InputError> {
        let name = self.name.as_str();
        let time_request = header::time_request(name, 0, &self.fields, &self.options)?;
        let layout = header::layout(
            name,
            0,
            &self.fields,
            columns.iter().chain(time_request.iter()).cloned(),
            &self.options,
        )?;
        let types = match &self.source {
            Source::Arrow(s) => s.types(),
            Source::Npy(s) => s.types(),
        };
        for &field in &layout.slot_fields {
            if !types[field].numeric {
                return Err(InputError::BadOption {
                    at: self.column_at(field),
                    message: format!(
                        "the column holds {} values, not numbers gyroaid can read (floats, integers, booleans, timestamps, durations)",
                        types[field].label
                    ),
                });
            }
        }
        let slot_columns: Vec<SlotColumn<'_>> = layout
            .slot_fields
            .iter()
            .zip(&layout.plan.slot_allow)
            .map(|(&field, &allow_missing)| SlotColumn {
                field,
                header: &self.fields[field].header,
                allow_missing,
            })
            .collect();
        let mut decoded = match self.source {
            Source::Arrow(s) => guarded(name, self.format, || {
                s.decode(name, &slot_columns, progress)
            })?,
            Source::Npy(s) => s.decode(name, &slot_columns, progress)?,
        };
        if decoded.rows == 0 {
            return Err(InputError::HeaderOnly {
                at: Location::file(name),
            });
        }
        let groups = decoded.groups.clone();
        let cell = |row: usize, field: usize, header: &str| Location {
            file: format!("{name}, {}", groups.place(row)),
            line: 0,
            column: Some((field + 1, header.to_string())),
        };
        for (slot, c) in slot_columns.iter().enumerate() {
            let values = &mut decoded.data[slot];
            if !c.allow_missing
                && let Some(row) = values.iter().position(|v| !v.is_finite())
            {
                return Err(InputError::NonFinite {
                    at: cell(row, c.field, c.header),
                    found: num(values[row]),
                });
            }
            let factor = layout
                .resolved
                .iter()
                .find(|r| r.field == c.field)
                .expect("slot from a request")
                .unit
                .to_si_factor();
            if factor != 1.0 {
                values.iter_mut().for_each(|v| *v *= factor);
            }
        }
        let places = RowLocator::Rows(&cell);
        let (time, mut report) = time_base_of(
            name,
            &self.options,
            &self.fields,
            &layout,
            &mut decoded.data,
            decoded.rows,
            &places,
            columns.len(),
            time_request.as_ref(),
        )?;
        if let Some(r) = layout.resolved.get(columns.len())
            && types[r.field].seconds
        {
            report.source = format!(
                "{} ({}, seconds since its first stamp)",
                report.source, types[r.field].label
            );
        }
        Ok(assemble(
            self.name.clone(),
            &self.fields,
            &layout,
            &mut decoded.data,
            columns.len(),
            time,
            report,
        ))
    }

    fn column_at(&self, field: usize) -> Location {
        Location {
            file: self.name.clone(),
            line: 0,
            column: Some((field + 1, self.fields[field].header.clone())),
        }
    }
}

/// A column to decode: its field, its header for messages, whether missing values (nulls)
/// are allowed.
pub(crate) struct SlotColumn<'a> {
    pub(crate) field: usize,
    pub(crate) header: &'a str,
    pub(crate) allow_missing: bool,
}

/// Runs a decoder of the arrow-rs crates, which can panic on a damaged file (a buffer offset
/// past its end, found while slicing) instead of returning an error: the panic becomes an
/// error naming the file, and its message is kept off standard error (the hook is silenced
/// for the call, then put back).
pub(crate) fn guarded<T>(
    name: &str,
    format: ColumnarFormat,
    f: impl FnOnce() -> Result<T, InputError>,
) -> Result<T, InputError> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(hook);
    result.unwrap_or_else(|panic| {
        let why = panic
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| panic.downcast_ref::<&str>().copied())
            .unwrap_or("a decoding failure");
        Err(InputError::BadOption {
            at: Location::file(name),
            message: format!(
                "cannot read it as {}: {why} (is it damaged?)",
                format.name()
            ),
        })
    })
}

/// The error for a null in a column that allows no missing values.
pub(crate) fn null_error(
    name: &str,
    groups: &RowGroups,
    row: usize,
    c: &SlotColumn<'_>,
) -> InputError {
    InputError::NonFinite {
        at: Location {
            file: format!("{name}, {}", groups.place(row)),
            line: 0,
            column: Some((c.field + 1, c.header.to_string())),
        },
        found: "null (a missing value)".into(),
    }
}

/// A field as a CSV header cell: the unit from the metadata when there is one (the type's
/// `s` for a time type), else from a bracket in the name.
fn header_field(field_name: &str, metadata_unit: Option<&str>, ty: &FieldType) -> HeaderField {
    let split = split_name_unit(field_name);
    let stated = if ty.seconds {
        Some(UnitSuffix::Known(Unit::Second))
    } else {
        metadata_unit
            .map(str::trim)
            .filter(|u| !u.is_empty())
            .map(|u| match Unit::parse(u) {
                Some(unit) => UnitSuffix::Known(unit),
                None => UnitSuffix::Unknown(u.to_string()),
            })
    };
    match stated {
        None => HeaderField {
            header: field_name.to_string(),
            name: split.name,
            unit: split.unit,
        },
        Some(unit) if split.unit == UnitSuffix::None => HeaderField {
            header: format!("{field_name}[{}]", suffix_text(&unit)),
            name: field_name.to_string(),
            unit,
        },
        Some(unit) if unit == split.unit => HeaderField {
            header: field_name.to_string(),
            name: split.name,
            unit,
        },
        Some(unit) => HeaderField {
            header: field_name.to_string(),
            unit: UnitSuffix::Unknown(format!(
                "{}] in the name but [{}] in the {} metadata or type; [...",
                suffix_text(&split.unit),
                suffix_text(&unit),
                UNIT_KEY
            )),
            name: split.name,
        },
    }
}

fn suffix_text(unit: &UnitSuffix) -> String {
    match unit {
        UnitSuffix::None => String::new(),
        UnitSuffix::Known(u) => u.symbol().to_string(),
        UnitSuffix::Unknown(text) => text.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_are_told_by_their_first_bytes() {
        assert_eq!(detect(b"PAR1\x15\x04"), Some(ColumnarFormat::Parquet));
        assert_eq!(detect(b"ARROW1\0\0"), Some(ColumnarFormat::ArrowFile));
        assert_eq!(detect(b"\x93NUMPY\x01\0"), Some(ColumnarFormat::Npy));
        assert_eq!(
            detect(&[0xff, 0xff, 0xff, 0xff, 0x78, 0, 0, 0]),
            Some(ColumnarFormat::ArrowStream)
        );
        assert_eq!(detect(b"t[s],gyro"), None);
        assert_eq!(detect(&[0xff; 4]), None);
    }

    #[test]
    fn row_places_name_the_group_and_the_row() {
        let g = RowGroups {
            noun: "row group",
            starts: vec![0, 100, 200],
        };
        assert_eq!(g.place(0), "row group 1, row 1 (row 1 of the file)");
        assert_eq!(g.place(150), "row group 2, row 51 (row 151 of the file)");
        assert_eq!(RowGroups::default().place(4), "row 5");
    }

    #[test]
    fn units_come_from_metadata_or_the_name_and_must_agree() {
        let float = FieldType {
            label: "double".into(),
            numeric: true,
            seconds: false,
        };
        let f = header_field("gyro_x", Some("deg/s"), &float);
        assert_eq!(
            (f.header.as_str(), f.name.as_str()),
            ("gyro_x[deg/s]", "gyro_x")
        );
        assert_eq!(f.unit, UnitSuffix::Known(Unit::DegPerSecond));
        let f = header_field("gyro_x[rad/s]", None, &float);
        assert_eq!(f.unit, UnitSuffix::Known(Unit::RadPerSecond));
        assert_eq!(f.name, "gyro_x");
        let f = header_field("gyro_x[rad/s]", Some("rad/s"), &float);
        assert_eq!(f.unit, UnitSuffix::Known(Unit::RadPerSecond));
        let f = header_field("gyro_x[rad/s]", Some("deg/s"), &float);
        assert!(matches!(f.unit, UnitSuffix::Unknown(_)));
    }
}
