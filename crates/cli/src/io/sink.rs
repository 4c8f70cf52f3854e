//! Tables written in row blocks, so an output never needs the whole table in memory.

use super::csv_out::CsvColumn;
use super::error::OutputError;

/// A table written in blocks of rows. Every block has the same columns (names and units), in
/// the same order; values are SI and written in each column's unit. The first block fixes the
/// columns (a zero-row block is allowed and still fixes them).
pub trait TableSink: Send {
    /// Writes the next rows: `columns[k].values_si[i]` is row `i` of column `k`.
    fn write_block(&mut self, columns: &[CsvColumn<'_>]) -> Result<(), OutputError>;
    /// Ends the table (flushes, writes footers). Staged outputs become visible only when the
    /// command's output transaction commits, as today.
    fn finish(self: Box<Self>) -> Result<(), OutputError>;
}
