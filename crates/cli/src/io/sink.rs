//! Tables written in row blocks, so an output never needs the whole table in memory.

use std::path::Path;

use super::csv_out::CsvColumn;
use super::error::OutputError;
use super::units::Unit;

/// A table written in blocks of rows. Every block has the same columns (names and units), in
/// the same order; values are SI and written in each column's unit. The first block fixes the
/// columns (a zero-row block is allowed and still fixes them).
pub trait TableSink {
    /// Writes the next rows: `columns[k].values_si[i]` is row `i` of column `k`.
    fn write_block(&mut self, columns: &[CsvColumn<'_>]) -> Result<(), OutputError>;
    /// Ends the table (flushes, writes footers). Staged outputs become visible only when the
    /// command's output transaction commits, as today.
    fn finish(self: Box<Self>) -> Result<(), OutputError>;
}

/// The columns (names and units) a table's first block fixes, which every later block must
/// repeat: the one check of every [`TableSink`].
#[derive(Clone, Debug, Default)]
pub struct FixedColumns(Option<Vec<(String, Unit)>>);

impl FixedColumns {
    /// Checks a block (equal lengths, the columns of the first block); `Ok(true)` for the
    /// first block, whose columns are fixed now (the sink starts its table).
    pub fn check(&mut self, path: &Path, columns: &[CsvColumn<'_>]) -> Result<bool, OutputError> {
        super::csv_out::check_columns(columns)?;
        match &self.0 {
            None => {
                self.0 = Some(
                    columns
                        .iter()
                        .map(|c| (c.name.to_string(), c.unit))
                        .collect(),
                );
                Ok(true)
            }
            Some(fixed) => {
                let same = fixed.len() == columns.len()
                    && fixed
                        .iter()
                        .zip(columns)
                        .all(|((name, unit), c)| name == c.name && *unit == c.unit);
                if same {
                    Ok(false)
                } else {
                    Err(OutputError::Refused {
                        path: path.to_path_buf(),
                        why: "a block of the table has other columns than its first block".into(),
                    })
                }
            }
        }
    }

    /// Whether a first block came.
    pub fn is_fixed(&self) -> bool {
        self.0.is_some()
    }
}

/// A run's own error (a read or analysis error mid-way) carried out of an output writer that
/// passes only its own errors: [`RunError::pass`] inside the writer, [`RunError::outcome`]
/// after it. The writer stops at the error and the transaction removes what it staged.
#[derive(Debug, Default)]
pub struct RunError(Option<anyhow::Error>);

impl RunError {
    /// `result`, its error kept here (an output error passes as it is) and stood for by a
    /// refusal of `path` that ends the writer.
    pub fn pass<T>(&mut self, path: &Path, result: anyhow::Result<T>) -> Result<T, OutputError> {
        result.map_err(|e| match e.downcast::<OutputError>() {
            Ok(e) => e,
            Err(e) => {
                self.0 = Some(e);
                OutputError::Refused {
                    path: path.to_path_buf(),
                    why: "the run stopped".into(),
                }
            }
        })
    }

    /// What the writer gave, the run's own error before the writer's.
    pub fn outcome(self, written: Result<(), OutputError>) -> anyhow::Result<()> {
        match self.0 {
            Some(e) => Err(e),
            None => Ok(written?),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn later_blocks_must_repeat_the_first_blocks_columns() {
        let v = [1.0, 2.0];
        let mut fixed = FixedColumns::default();
        let path = Path::new("out.csv");
        let a = [CsvColumn::new("t", Unit::Second, &v)];
        assert!(!fixed.is_fixed());
        assert!(fixed.check(path, &a).unwrap());
        assert!(fixed.is_fixed());
        assert!(!fixed.check(path, &a).unwrap());
        for other in [
            vec![CsvColumn::new("u", Unit::Second, &v)],
            vec![CsvColumn::new("t", Unit::One, &v)],
            vec![],
            vec![
                CsvColumn::new("t", Unit::Second, &v),
                CsvColumn::new("t", Unit::Second, &v),
            ],
        ] {
            let e = fixed.check(path, &other).unwrap_err().to_string();
            assert!(e.contains("out.csv") && e.contains("other columns"), "{e}");
        }
        let short = [1.0];
        let ragged = [
            CsvColumn::new("t", Unit::Second, &v),
            CsvColumn::new("g", Unit::Second, &short),
        ];
        assert!(FixedColumns::default().check(path, &ragged).is_err());
    }
}
