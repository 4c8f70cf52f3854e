//! Writing CSV with units in the header, in the format [`gyroaid_logs::csv`] reads back.
//!
//! Columns hold SI values and are written in the unit each names (degrees at the edges):
//! `t[s],gyro_x[deg/s]`. Numbers are printed by `ryu` (the shortest decimal that parses back
//! to the same `f64`, so a write–read round trip is exact in SI units, up to the one rounding of
//! a unit conversion); NaN is written `NaN`, infinities `inf` and `-inf`.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use super::atomic::OutputDir;
use super::error::OutputError;
use super::sink::{FixedColumns, TableSink};
use super::units::Unit;

/// One output column: a name, the unit to write it in, and its values in SI units.
#[derive(Clone, Copy, Debug)]
pub struct CsvColumn<'a> {
    /// Name without unit (`gyro_x`).
    pub name: &'a str,
    /// Unit of the written numbers; the header cell becomes `name[unit]` (`name` alone for
    /// [`Unit::One`]).
    pub unit: Unit,
    /// Values in SI units ([`Unit::quantity`]'s SI unit).
    pub values_si: &'a [f64],
}

impl<'a> CsvColumn<'a> {
    /// A column.
    pub fn new(name: &'a str, unit: Unit, values_si: &'a [f64]) -> Self {
        CsvColumn {
            name,
            unit,
            values_si,
        }
    }
}

/// The header cell `name[unit]` (or `name` for a plain number).
pub fn header_cell(name: &str, unit: Unit) -> String {
    match unit {
        Unit::One => name.to_string(),
        unit => format!("{name}[{unit}]"),
    }
}

/// Formats one number: shortest round-trip decimal, `NaN`, `inf`, `-inf`.
#[inline]
pub fn format_f64(buffer: &mut ryu::Buffer, value: f64) -> &str {
    if value.is_finite() {
        buffer.format_finite(value)
    } else if value.is_nan() {
        "NaN"
    } else if value > 0.0 {
        "inf"
    } else {
        "-inf"
    }
}

/// Checks that all columns have the same length.
pub fn check_columns(columns: &[CsvColumn<'_>]) -> Result<(), OutputError> {
    if let Some(first) = columns.first() {
        for c in columns {
            if c.values_si.len() != first.values_si.len() {
                return Err(OutputError::RaggedColumns {
                    name: c.name.to_string(),
                    expected: first.values_si.len(),
                    found: c.values_si.len(),
                });
            }
        }
    }
    Ok(())
}

fn quote_if_needed(cell: &str) -> std::borrow::Cow<'_, str> {
    if cell.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", cell.replace('"', "\"\"")).into()
    } else {
        cell.into()
    }
}

/// The header line of `columns` (`t[s],gyro_x[deg/s]`, quoted where needed), with its `\n`.
fn header_line(columns: &[CsvColumn<'_>]) -> String {
    let header: Vec<String> = columns
        .iter()
        .map(|c| quote_if_needed(&header_cell(c.name, c.unit)).into_owned())
        .collect();
    let mut text = header.join(",");
    text.push('\n');
    text
}

/// Writes the rows of `columns` (up to the shortest), `line` a reused buffer.
fn write_rows(
    out: &mut dyn Write,
    columns: &[CsvColumn<'_>],
    line: &mut Vec<u8>,
) -> io::Result<()> {
    let rows = columns.iter().map(|c| c.values_si.len()).min().unwrap_or(0);
    let mut buffer = ryu::Buffer::new();
    for row in 0..rows {
        line.clear();
        for (k, c) in columns.iter().enumerate() {
            if k > 0 {
                line.push(b',');
            }
            let value = c.unit.from_si(c.values_si[row]);
            line.extend_from_slice(format_f64(&mut buffer, value).as_bytes());
        }
        line.push(b'\n');
        out.write_all(line)?;
    }
    Ok(())
}

/// Writes the header and the rows. Columns must have equal lengths ([`check_columns`]);
/// a shorter column ends the table at its length.
pub fn write_csv(out: &mut dyn Write, columns: &[CsvColumn<'_>]) -> io::Result<()> {
    out.write_all(header_line(columns).as_bytes())?;
    write_rows(
        out,
        columns,
        &mut Vec::with_capacity(32 * columns.len().max(1)),
    )?;
    out.flush()
}

/// A [`TableSink`] writing CSV (the format of [`write_csv`]) to `out`: the header with the
/// first block, then each block's rows; the blocks of a table give the bytes [`write_csv`]
/// gives for the whole table.
pub struct CsvSink<W: Write> {
    out: W,
    /// The output's name, for messages.
    path: PathBuf,
    /// Names and units fixed by the first block.
    columns: FixedColumns,
    line: Vec<u8>,
}

impl<W: Write> CsvSink<W> {
    /// A sink writing to `out`; `path` names it in messages.
    pub fn new(out: W, path: impl Into<PathBuf>) -> Self {
        CsvSink {
            out,
            path: path.into(),
            columns: FixedColumns::default(),
            line: Vec::new(),
        }
    }

    fn io_error(&self) -> impl FnOnce(io::Error) -> OutputError + '_ {
        move |cause| OutputError::Io {
            path: self.path.clone(),
            action: "write",
            cause,
        }
    }

    /// Ends the table (a table of no block gets no header) and hands the writer back,
    /// flushed, for a caller that commits it.
    pub fn finish_into(mut self) -> Result<W, OutputError> {
        self.out.flush().map_err(self.io_error())?;
        Ok(self.out)
    }
}

impl<W: Write> TableSink for CsvSink<W> {
    fn write_block(&mut self, columns: &[CsvColumn<'_>]) -> Result<(), OutputError> {
        if self.columns.check(&self.path, columns)? {
            let header = header_line(columns);
            self.out
                .write_all(header.as_bytes())
                .map_err(self.io_error())?;
        }
        let mut line = std::mem::take(&mut self.line);
        let written = write_rows(&mut self.out, columns, &mut line);
        self.line = line;
        written.map_err(self.io_error())
    }

    fn finish(self: Box<Self>) -> Result<(), OutputError> {
        self.finish_into().map(drop)
    }
}

impl OutputDir {
    /// Stages a CSV of columns (see [`write_csv`]).
    pub fn write_csv(
        &mut self,
        name: &str,
        columns: &[CsvColumn<'_>],
    ) -> Result<PathBuf, OutputError> {
        check_columns(columns)?;
        self.write(name, |w| write_csv(w, columns))
    }

    /// Stages a CSV of numeric columns with the given header cells (units in brackets,
    /// values as they are written). Numbers are written by `ryu` (shortest round-trip form),
    /// NaN as `NaN`; a shorter column is padded with NaN.
    pub fn write_columns(
        &mut self,
        name: &str,
        headers: &[String],
        columns: &[&[f64]],
    ) -> Result<PathBuf, OutputError> {
        let rows = columns.iter().map(|c| c.len()).max().unwrap_or(0);
        self.write(name, |w| {
            let mut line = String::new();
            line.push_str(&headers.join(","));
            line.push('\n');
            w.write_all(line.as_bytes())?;
            let mut buf = ryu::Buffer::new();
            for k in 0..rows {
                line.clear();
                for (i, c) in columns.iter().enumerate() {
                    if i > 0 {
                        line.push(',');
                    }
                    let v = c.get(k).copied().unwrap_or(f64::NAN);
                    line.push_str(format_f64(&mut buf, v));
                }
                line.push('\n');
                w.write_all(line.as_bytes())?;
            }
            Ok(())
        })
    }
}

/// Writes a CSV file atomically (see [`crate::io::atomic`]).
pub fn write_csv_file(
    path: impl AsRef<Path>,
    columns: &[CsvColumn<'_>],
) -> Result<PathBuf, OutputError> {
    check_columns(columns)?;
    super::atomic::write_atomic(path, |w| write_csv(w, columns))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_units_in_the_header_and_converts_from_si() {
        let t = [0.0, 0.01];
        let rate = [std::f64::consts::PI, f64::NAN];
        let mut out = Vec::new();
        write_csv(
            &mut out,
            &[
                CsvColumn::new("t", Unit::Second, &t),
                CsvColumn::new("gyro_x", Unit::DegPerSecond, &rate),
                CsvColumn::new("a,b", Unit::One, &t),
            ],
        )
        .unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "t[s],gyro_x[deg/s],\"a,b\"\n0.0,180.0,0.0\n0.01,NaN,0.01\n"
        );
    }

    #[test]
    fn non_finite_values_are_spelled_as_the_reader_reads_them() {
        let mut b = ryu::Buffer::new();
        assert_eq!(format_f64(&mut b, f64::INFINITY), "inf");
        assert_eq!(format_f64(&mut b, f64::NEG_INFINITY), "-inf");
        assert_eq!(format_f64(&mut b, 1e-300), "1e-300");
        for s in ["NaN", "inf", "-inf"] {
            assert!(!s.parse::<f64>().unwrap().is_finite());
        }
    }

    #[test]
    fn blocks_through_the_sink_give_the_bytes_of_the_whole_table() {
        let t: Vec<f64> = (0..10).map(|i| i as f64 * 0.125).collect();
        let rate: Vec<f64> = (0..10).map(|i| (i as f64).sin()).collect();
        let whole = |t: &[f64], r: &[f64]| {
            let mut out = Vec::new();
            write_csv(
                &mut out,
                &[
                    CsvColumn::new("t", Unit::Second, t),
                    CsvColumn::new("gyro_x", Unit::DegPerSecond, r),
                ],
            )
            .unwrap();
            out
        };
        let mut sink = CsvSink::new(Vec::new(), "f.csv");
        for (a, b) in [(0, 0), (0, 3), (3, 4), (4, 10)] {
            sink.write_block(&[
                CsvColumn::new("t", Unit::Second, &t[a..b]),
                CsvColumn::new("gyro_x", Unit::DegPerSecond, &rate[a..b]),
            ])
            .unwrap();
        }
        assert_eq!(sink.finish_into().unwrap(), whole(&t, &rate));
        let mut sink = CsvSink::new(Vec::new(), "f.csv");
        sink.write_block(&[CsvColumn::new("t", Unit::Second, &t)])
            .unwrap();
        let err = sink.write_block(&[CsvColumn::new("t", Unit::Millisecond, &t)]);
        assert!(
            err.unwrap_err()
                .to_string()
                .contains("f.csv: a block of the table has other columns")
        );
    }

    #[test]
    fn ragged_columns_are_refused() {
        let err = check_columns(&[
            CsvColumn::new("a", Unit::One, &[1.0, 2.0]),
            CsvColumn::new("b", Unit::One, &[1.0]),
        ]);
        assert!(
            err.unwrap_err()
                .to_string()
                .contains("column \"b\" has 1 values, expected 2")
        );
    }
}
