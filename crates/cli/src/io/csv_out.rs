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

/// Writes the header and the rows. Columns must have equal lengths ([`check_columns`]);
/// a shorter column ends the table at its length.
pub fn write_csv(out: &mut dyn Write, columns: &[CsvColumn<'_>]) -> io::Result<()> {
    let header: Vec<String> = columns
        .iter()
        .map(|c| quote_if_needed(&header_cell(c.name, c.unit)).into_owned())
        .collect();
    out.write_all(header.join(",").as_bytes())?;
    out.write_all(b"\n")?;
    let rows = columns.iter().map(|c| c.values_si.len()).min().unwrap_or(0);
    let mut buffer = ryu::Buffer::new();
    let mut line = Vec::with_capacity(32 * columns.len().max(1));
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
        out.write_all(&line)?;
    }
    out.flush()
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
