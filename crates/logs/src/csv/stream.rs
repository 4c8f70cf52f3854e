//! Streamed reads: the requested columns of a CSV in blocks of rows, each checked and repaired
//! on the time base as the whole table is, so a log never needs to be in memory at once.
//!
//! [`CsvReader::blocks`](super::CsvReader::blocks) hands out [`TableBlock`]s of about one
//! input block ([`super::BLOCK_BYTES`], at most [`super::MAX_BLOCK_LINES`] lines); the
//! whole-table [`CsvReader::read`](super::CsvReader::read) is the same loop holding every row
//! back until the end, so the two give the same rows, messages and report. What a streamed
//! read holds back: the first [`STREAM_LOOKAHEAD_ROWS`] rows when no rate is given (their
//! median step is the nominal step; the whole-table read uses the whole log's), and nothing
//! once a block is handed out. A time defect the policy refuses is reported at the end of the
//! input (its counts cover the whole log, as in the whole-table read); no block is handed out
//! after it is found.

use std::io::Read;

use gyroaid_analysis::progress::Progress;

use super::header::{HeaderField, Layout};
use super::options::{Column, ColumnRequest, ReadOptions, STREAM_LOOKAHEAD_ROWS, TimeAxis};
use super::parse::{self, RowCursor};
use super::scan::{Blocks, LineMap};
use super::stamps::{RowLocator, TimeColumn};
use crate::csv::error::{InputError, Location};
use crate::csv::time::TimeReport;

/// Rows of a streamed read, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct TableBlock {
    /// Index of the block's first row in the table (rows after the time repair).
    pub first_row: usize,
    /// The requested columns, in request order (see [`TableBlocks::columns`]).
    pub columns: Vec<Vec<f64>>,
    /// The block's time base: its stamps, or the rate (row `i` of the block is at
    /// `(first_row + i) / rate_hz` s; `samples` is the block's row count).
    pub time: TimeAxis,
}

impl TableBlock {
    /// Rows in the block.
    pub fn len(&self) -> usize {
        self.time.samples()
    }

    /// Whether the block has no rows (the reader never hands out one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The time of every row, s.
    pub fn times_s(&self) -> Vec<f64> {
        match &self.time {
            TimeAxis::Stamps(t) => t.clone(),
            TimeAxis::Uniform { rate_hz, samples } => (self.first_row..self.first_row + samples)
                .map(|i| i as f64 / rate_hz)
                .collect(),
        }
    }
}

/// A CSV read in blocks: [`TableBlocks::next_block`] until `None`, then
/// [`TableBlocks::time_report`] holds the report of the whole log. Bytes read go to the
/// progress reporter of [`super::open_table`].
pub struct TableBlocks<'p, R> {
    name: String,
    source: Blocks<R>,
    cursor: RowCursor,
    size_hint: Option<u64>,
    options: ReadOptions,
    fields: Vec<HeaderField>,
    layout: Layout,
    n_columns: usize,
    header_line: u64,
    columns: Vec<Column>,
    /// `None`: the rate is the time base.
    time: Option<TimeColumn>,
    /// Hold every row back until the end (the whole-table read).
    keep_all: bool,
    lookahead_rows: usize,
    /// Rows buffered, one column per slot of the layout (each at least `pending_rows` long:
    /// room for the next block), and their lines.
    pending: Vec<Vec<f64>>,
    pending_rows: usize,
    lines: LineMap,
    rows_read: usize,
    rows_out: usize,
    report: Option<TimeReport>,
    done: bool,
    progress: Option<&'p dyn Progress>,
}

impl<'p, R: Read + Send> TableBlocks<'p, R> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        name: String,
        source: Blocks<R>,
        consumed_lines: u64,
        size_hint: Option<u64>,
        options: ReadOptions,
        fields: Vec<HeaderField>,
        requests: &[ColumnRequest],
        keep_all: bool,
    ) -> Result<Self, InputError> {
        let header_line = consumed_lines.max(1);
        let time_request = super::header::time_request(&name, header_line, &fields, &options)?;
        let layout = super::header::layout(
            &name,
            header_line,
            &fields,
            requests.iter().chain(time_request.iter()).cloned(),
            &options,
        )?;
        let columns = super::column_heads(&fields, &layout, requests.len());
        let time = time_request
            .as_ref()
            .map(|t| TimeColumn::new(&options, &fields, &layout, requests.len(), t));
        let slots = layout.slot_fields.len();
        Ok(TableBlocks {
            name,
            source,
            cursor: RowCursor::new(consumed_lines),
            size_hint,
            options,
            fields,
            layout,
            n_columns: requests.len(),
            header_line,
            columns,
            time,
            keep_all,
            lookahead_rows: STREAM_LOOKAHEAD_ROWS,
            pending: vec![Vec::new(); slots],
            pending_rows: 0,
            lines: LineMap {
                base: consumed_lines,
                skips: Vec::new(),
            },
            rows_read: 0,
            rows_out: 0,
            report: None,
            done: false,
            progress: None,
        })
    }

    pub(super) fn with_progress(mut self, progress: Option<&'p dyn Progress>) -> Self {
        self.progress = progress;
        self
    }

    /// Small blocks and look-ahead, to test what crosses block boundaries.
    #[cfg(test)]
    pub(super) fn with_limits(mut self, bytes: usize, lines: usize, lookahead_rows: usize) -> Self {
        self.cursor.block_bytes = bytes;
        self.cursor.block_lines = lines;
        self.lookahead_rows = lookahead_rows;
        self
    }

    /// The input's display name.
    pub fn source(&self) -> &str {
        &self.name
    }

    /// The requested columns (name, header, unit, quantity; `values` empty), in request
    /// order: the columns of every block.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// The sample rate, Hz, once the first block is out: the given rate, or 1/mean of the
    /// regular steps so far (the whole log's in [`TableBlocks::time_report`] at the end).
    pub fn sample_rate_hz(&self) -> Option<f64> {
        match &self.time {
            Some(t) => t.sample_rate_hz(),
            None => self.options.rate_hz,
        }
        .filter(|_| self.rows_out > 0 || self.report.is_some())
    }

    /// The report of the whole log, once [`TableBlocks::next_block`] has returned `None`.
    pub fn time_report(&self) -> Option<&TimeReport> {
        self.report.as_ref()
    }

    /// The next block of rows, `None` after the last (then the time report is complete).
    pub fn next_block(&mut self) -> Result<Option<TableBlock>, InputError> {
        while !self.done {
            let block = parse::next_rows(
                &self.name,
                &mut self.source,
                &mut self.cursor,
                self.size_hint,
                self.keep_all,
                &self.fields,
                &self.layout,
                &mut self.pending,
                self.pending_rows,
            )?;
            let eof = match block {
                Some(block) => {
                    append_lines(&mut self.lines, self.pending_rows, block.lines);
                    self.pending_rows += block.rows;
                    self.rows_read += block.rows;
                    false
                }
                None => true,
            };
            // Rows are counted, not measured by the columns (longer: room for the next block;
            // none at all in a rate-only read of no column).
            let buffered = self.pending_rows;
            if eof {
                self.done = true;
                if self.rows_read == 0 {
                    return Err(InputError::HeaderOnly {
                        at: Location::line(&self.name, self.header_line),
                    });
                }
            } else {
                let wanted = match &self.time {
                    _ if self.keep_all => usize::MAX,
                    Some(t) if t.sample_rate_hz().is_none() => self.lookahead_rows,
                    _ => 1,
                };
                if buffered < wanted {
                    continue;
                }
            }
            let block = self.take_block(buffered, eof)?;
            if eof {
                self.finish()?;
            }
            if let Some(block) = block {
                return Ok(Some(block));
            }
        }
        Ok(None)
    }

    /// The buffered rows as a block, checked and repaired; `None` when none can go out yet.
    fn take_block(&mut self, buffered: usize, eof: bool) -> Result<Option<TableBlock>, InputError> {
        for c in self.pending.iter_mut() {
            c.truncate(self.pending_rows);
        }
        let time = match &mut self.time {
            Some(t) => {
                let Some(stamps) = t.step(
                    &self.name,
                    &mut self.pending,
                    &RowLocator::Lines(&self.lines),
                    eof,
                )?
                else {
                    return Ok(None);
                };
                if t.will_refuse() {
                    // The log will be refused at its end: nothing more goes out.
                    self.clear_pending();
                    return Ok(None);
                }
                TimeAxis::Stamps(stamps)
            }
            None => TimeAxis::Uniform {
                rate_hz: self.options.rate_hz.expect("checked when opened"),
                samples: buffered,
            },
        };
        let columns = super::take_slots(
            &mut self.pending,
            &self.layout.slot_of_request[..self.n_columns],
        );
        self.clear_pending();
        let block = TableBlock {
            first_row: self.rows_out,
            columns,
            time,
        };
        self.rows_out += block.len();
        Ok((!block.is_empty()).then_some(block))
    }

    fn clear_pending(&mut self) {
        for c in self.pending.iter_mut() {
            // A streamed read hands its columns out; the whole-table read ends here.
            *c = Vec::new();
        }
        self.pending_rows = 0;
        self.lines.skips.clear();
    }

    fn finish(&mut self) -> Result<(), InputError> {
        let report = match self.time.take() {
            Some(t) => t.finish(&self.name, &RowLocator::Lines(&self.lines))?,
            None => {
                let rate_hz = self.options.rate_hz.expect("checked when opened");
                TimeReport {
                    source: "rate".to_string(),
                    sample_rate_hz: rate_hz,
                    nominal_dt_s: 1.0 / rate_hz,
                    rows_read: self.rows_read,
                    rows_out: self.rows_out,
                    ..TimeReport::default()
                }
            }
        };
        self.report = Some(report);
        if let Some(progress) = self.progress.take() {
            progress.finish();
        }
        Ok(())
    }
}

impl<R> Drop for TableBlocks<'_, R> {
    fn drop(&mut self) {
        if let Some(progress) = self.progress.take() {
            progress.finish();
        }
    }
}

/// Appends the line map of a block whose first row is row `rows_before` of `map`'s buffer.
fn append_lines(map: &mut LineMap, rows_before: usize, block: LineMap) {
    if rows_before == 0 {
        *map = block;
        return;
    }
    // Lines before the block's first row beyond one per row of the buffer.
    let extra = block.base - map.base - rows_before as u64;
    if map.skips.last().map_or(0, |&(_, e)| e) != extra {
        map.skips.push((rows_before, extra));
    }
    map.skips.extend(
        block
            .skips
            .iter()
            .map(|&(r, s)| (rows_before + r, extra + s)),
    );
}

#[cfg(test)]
mod tests {
    use super::super::{CsvReader, Quantity};
    use super::*;
    use crate::csv::time::{DuplicatePolicy, GapPolicy, IrregularPolicy, TimePolicy};

    fn requests() -> Vec<ColumnRequest> {
        vec![
            ColumnRequest::parse("gyro_x", Quantity::AngularRate).unwrap(),
            ColumnRequest::parse("a", Quantity::Any).unwrap(),
            ColumnRequest::parse("gyro_x", Quantity::AngularRate).unwrap(),
        ]
    }

    /// 100 Hz, with duplicated rows, gaps, a comment, blank lines and a `\r\n` line end
    /// spread over the log, so that blocks of a few lines cut through each of them.
    fn log(rows: usize) -> String {
        let mut text = String::from("# a comment before the header\nt[s],gyro_x[deg/s],b,a\n");
        for i in 0..rows {
            if i % 17 == 5 {
                continue; // a gap of one sample
            }
            let line = format!("{},{}.5,7,{}\n", i as f64 * 0.01, i % 13, i % 3);
            text.push_str(&line);
            if i % 11 == 3 {
                text.push_str(&line); // a duplicated row
            }
            if i % 23 == 0 {
                text.push_str("\n  \n# comment\n");
            }
            if i % 29 == 0 {
                text.push_str(&format!("{},{}.5,7,{}\r\n", (i as f64 + 0.5) * 0.01, 1, 1));
            }
        }
        text
    }

    fn options(gaps: GapPolicy) -> ReadOptions {
        ReadOptions {
            time_policy: TimePolicy {
                duplicates: DuplicatePolicy::Drop,
                gaps,
                irregular: IrregularPolicy::Accept,
                rate_tolerance: 0.1,
            },
            ..ReadOptions::default()
        }
    }

    fn streamed(
        text: &str,
        options: &ReadOptions,
        bytes: usize,
        lines: usize,
    ) -> Result<(Vec<TableBlock>, TimeReport), InputError> {
        let reader = CsvReader::new("log.csv", text.as_bytes(), None, options)?;
        let mut blocks = reader.blocks(&requests())?.with_limits(bytes, lines, 1000);
        let mut out = Vec::new();
        while let Some(block) = blocks.next_block()? {
            assert_eq!(
                block.first_row,
                out.iter().map(TableBlock::len).sum::<usize>()
            );
            out.push(block);
        }
        Ok((out, blocks.time_report().unwrap().clone()))
    }

    #[test]
    fn blocks_give_the_rows_and_report_of_the_whole_table() {
        let text = log(700);
        for gaps in [GapPolicy::Fill, GapPolicy::Keep] {
            let options = options(gaps);
            let whole = CsvReader::new("log.csv", text.as_bytes(), None, &options)
                .unwrap()
                .read(&requests())
                .unwrap();
            for (bytes, lines) in [(64, 1), (97, 3), (300, 7), (1 << 20, 5), (1 << 20, 1 << 20)] {
                let (blocks, report) = streamed(&text, &options, bytes, lines).unwrap();
                assert_eq!(report, whole.time_report, "{bytes} bytes, {lines} lines");
                let times: Vec<f64> = blocks.iter().flat_map(TableBlock::times_s).collect();
                assert_eq!(times, whole.times_s());
                for (k, c) in whole.columns.iter().enumerate() {
                    let v: Vec<f64> = blocks.iter().flat_map(|b| b.columns[k].clone()).collect();
                    assert_eq!(v.len(), c.values.len());
                    for (a, b) in v.iter().zip(&c.values) {
                        assert!(a.to_bits() == b.to_bits(), "{a} {b}");
                    }
                }
            }
            assert!(whole.time_report.duplicates > 30 && whole.time_report.gaps > 30);
        }
    }

    #[test]
    fn whole_reads_of_any_block_size_hold_the_cells_in_si_units() {
        // The reference: every data line split at commas, each cell parsed by the standard
        // library, degrees converted with the one factor.
        let text = log(700);
        let mut want: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for line in text.lines().skip(2) {
            let line = line.trim_end_matches('\r');
            if line.trim().is_empty() || line.starts_with('#') {
                continue;
            }
            let cells: Vec<&str> = line.split(',').collect();
            want[0].push(cells[1].parse::<f64>().unwrap() * gyroaid_core::units::RAD_PER_DEG);
            want[1].push(cells[3].parse().unwrap());
        }
        let options = ReadOptions {
            time: crate::csv::TimeSource::RateOnly,
            rate_hz: Some(100.0),
            ..ReadOptions::default()
        };
        for (bytes, lines) in [
            (64, 1),
            (97, 3),
            (300, 7),
            (4096, 1 << 20),
            (1 << 20, 1 << 20),
        ] {
            // The size hint sizes the columns from the first block, short for small blocks of
            // the first lines: the columns grow as the rows come.
            let reader = CsvReader::new(
                "log.csv",
                text.as_bytes(),
                Some(text.len() as u64),
                &options,
            )
            .unwrap();
            let blocks = reader
                .blocks_with(&requests(), true)
                .unwrap()
                .with_limits(bytes, lines, 1000);
            let table = super::super::collect(blocks).unwrap();
            assert_eq!(table.time_report.rows_read, want[0].len());
            for (column, want) in table.columns.iter().zip([&want[0], &want[1], &want[0]]) {
                assert_eq!(column.values.len(), want.len(), "{bytes} bytes");
                for (a, b) in column.values.iter().zip(want.iter()) {
                    assert!(a.to_bits() == b.to_bits(), "{a} {b}, {bytes} bytes");
                }
            }
        }
    }

    #[test]
    fn errors_across_block_boundaries_name_the_same_line_and_column() {
        let text = log(300);
        let whole_err = |text: &str, options: &ReadOptions| {
            CsvReader::new("log.csv", text.as_bytes(), None, options)
                .unwrap()
                .read(&requests())
                .unwrap_err()
                .to_string()
        };
        // A refused gap: reported at the end, with the count of the whole log.
        let refuse = options(GapPolicy::Refuse);
        let expected = whole_err(&text, &refuse);
        assert!(expected.contains("log.csv:"), "{expected}");
        for (bytes, lines) in [(64, 1), (97, 3), (1 << 20, 5)] {
            let got = streamed(&text, &refuse, bytes, lines)
                .unwrap_err()
                .to_string();
            assert_eq!(got, expected);
        }
        // A bad cell, a duplicate stamp with other values and a decreasing stamp, late.
        for bad in ["1000,x,7,1\n", "2.99,5.5,7,2\n", "0.5,1,7,1\n"] {
            let mut text = log(300);
            text.push_str(bad);
            let keep = options(GapPolicy::Keep);
            let expected = whole_err(&text, &keep);
            for (bytes, lines) in [(64, 1), (97, 3), (1 << 20, 5)] {
                let got = streamed(&text, &keep, bytes, lines)
                    .unwrap_err()
                    .to_string();
                assert_eq!(got, expected, "{bad:?}");
            }
        }
    }
}
