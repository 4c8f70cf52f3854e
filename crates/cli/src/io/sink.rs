//! Tables written in row blocks, so an output never needs the whole table in memory.

use std::path::{Path, PathBuf};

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

/// A sink handing `inner` blocks of exactly `rows` rows (the last one shorter): the blocks
/// [`super::columnar_out::write_in_blocks`] makes of a whole table, so that a table written in
/// blocks of any length gives the file written whole (the columnar formats write a batch per
/// block). [`Rechunk::flush`] writes the rest.
pub struct Rechunk<'s> {
    inner: &'s mut dyn TableSink,
    rows: usize,
    path: PathBuf,
    fixed: FixedColumns,
    /// Names, units and the rows not yet handed on.
    held: Vec<(String, Unit, Vec<f64>)>,
    wrote: bool,
}

impl<'s> Rechunk<'s> {
    /// Blocks of `rows` rows (at least 1) for `inner`; `path` names the output in messages.
    pub fn new(inner: &'s mut dyn TableSink, rows: usize, path: &Path) -> Self {
        Rechunk {
            inner,
            rows: rows.max(1),
            path: path.to_path_buf(),
            fixed: FixedColumns::default(),
            held: Vec::new(),
            wrote: false,
        }
    }

    fn held_rows(&self) -> usize {
        self.held.first().map_or(0, |(_, _, v)| v.len())
    }

    fn write_held(&mut self) -> Result<(), OutputError> {
        let block: Vec<CsvColumn<'_>> = self
            .held
            .iter()
            .map(|(name, unit, v)| CsvColumn::new(name, *unit, v))
            .collect();
        self.inner.write_block(&block)?;
        self.wrote = true;
        for (_, _, v) in &mut self.held {
            v.clear();
        }
        Ok(())
    }

    /// Writes the rows held (or, for a table of no rows, its one empty block).
    pub fn flush(mut self) -> Result<(), OutputError> {
        if self.held_rows() > 0 || !self.wrote {
            self.write_held()?;
        }
        Ok(())
    }
}

impl TableSink for Rechunk<'_> {
    fn write_block(&mut self, columns: &[CsvColumn<'_>]) -> Result<(), OutputError> {
        if self.fixed.check(&self.path, columns)? {
            self.held = columns
                .iter()
                .map(|c| (c.name.to_string(), c.unit, Vec::with_capacity(self.rows)))
                .collect();
        }
        let n = columns.first().map_or(0, |c| c.values_si.len());
        let mut start = 0;
        // Fill the rows held up to a block first, then hand whole blocks on as they are.
        if self.held_rows() > 0 {
            start = (self.rows - self.held_rows()).min(n);
            for ((_, _, h), c) in self.held.iter_mut().zip(columns) {
                h.extend_from_slice(&c.values_si[..start]);
            }
            if self.held_rows() < self.rows {
                return Ok(());
            }
            self.write_held()?;
        }
        while n - start >= self.rows {
            let end = start + self.rows;
            let block: Vec<CsvColumn<'_>> = columns
                .iter()
                .map(|c| CsvColumn::new(c.name, c.unit, &c.values_si[start..end]))
                .collect();
            self.inner.write_block(&block)?;
            self.wrote = true;
            start = end;
        }
        for ((_, _, h), c) in self.held.iter_mut().zip(columns) {
            h.extend_from_slice(&c.values_si[start..]);
        }
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<(), OutputError> {
        (*self).flush()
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

    /// Records the row count of every block it is given, and the values.
    #[derive(Default)]
    struct Blocks(Vec<usize>, Vec<f64>);

    impl TableSink for Blocks {
        fn write_block(&mut self, columns: &[CsvColumn<'_>]) -> Result<(), OutputError> {
            self.0.push(columns[0].values_si.len());
            self.1.extend_from_slice(columns[0].values_si);
            Ok(())
        }
        fn finish(self: Box<Self>) -> Result<(), OutputError> {
            Ok(())
        }
    }

    #[test]
    fn rechunked_blocks_are_those_of_the_whole_table() {
        let values: Vec<f64> = (0..23).map(f64::from).collect();
        for cuts in [
            vec![23],
            vec![1, 22],
            vec![5, 5, 0, 13],
            vec![10, 10, 3],
            vec![0, 23],
        ] {
            let mut inner = Blocks::default();
            let mut chunked = Rechunk::new(&mut inner, 5, Path::new("o.parquet"));
            let mut at = 0;
            for n in cuts.iter().copied() {
                let block = [CsvColumn::new("t", Unit::Second, &values[at..at + n])];
                chunked.write_block(&block).unwrap();
                at += n;
            }
            chunked.flush().unwrap();
            assert_eq!(inner.0, vec![5, 5, 5, 5, 3], "{cuts:?}");
            assert_eq!(inner.1, values);
        }
        let mut inner = Blocks::default();
        let mut chunked = Rechunk::new(&mut inner, 5, Path::new("o.parquet"));
        chunked
            .write_block(&[CsvColumn::new("t", Unit::Second, &[])])
            .unwrap();
        chunked.flush().unwrap();
        assert_eq!(inner.0, vec![0], "an empty table still has its one block");
    }
}
