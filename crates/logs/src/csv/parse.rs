//! The rows: blocks of the input split at newlines and parsed in parallel, each chunk straight
//! into its window of the output columns; parse errors turned into messages naming the line,
//! the column and its header.

use std::io::Read;

use rayon::prelude::*;

use super::header::{HeaderField, Layout, NO_SLOT, Plan, delimiter_name};
use super::number;
use super::options::{BLOCK_BYTES, MAX_BLOCK_LINES, MAX_LINE_BYTES};
use super::scan::{
    Blocks, LineMap, bytecount, count_fields, echo_text, escape_bytes, fill_into, is_blank,
    split_at_newlines, trim_cr,
};
use crate::csv::error::{InputError, Location};

/// Rows of one block of the input, appended to the caller's slot columns.
pub(super) struct BlockRows {
    /// Data rows in the block.
    pub(super) rows: usize,
    /// The file line of every row of the block (row 0 is the block's first).
    pub(super) lines: LineMap,
}

/// Where the rows after the header stand: lines consumed, the partial line carried over.
pub(super) struct RowCursor {
    /// Lines consumed, the header's included.
    lines: u64,
    /// The bytes read while the last block was parsed (they follow the source's buffer).
    next: Vec<u8>,
    reserved: bool,
    done: bool,
    /// Bytes and lines of a block (the constants; small in tests of block boundaries).
    pub(super) block_bytes: usize,
    pub(super) block_lines: usize,
}

impl RowCursor {
    /// Rows start after `consumed_lines` lines (the header's).
    pub(super) fn new(consumed_lines: u64) -> Self {
        RowCursor {
            lines: consumed_lines,
            next: Vec::new(),
            reserved: false,
            done: false,
            block_bytes: BLOCK_BYTES,
            block_lines: MAX_BLOCK_LINES,
        }
    }
}

/// Reads the next block of data rows (at most [`BLOCK_BYTES`] and [`MAX_BLOCK_LINES`] lines,
/// cut at a line end) into the layout's slots after their first `rows_before` rows,
/// converting the new rows to SI units; `None` at the end of the input. The slot columns may
/// be longer than the rows they hold (values the next blocks overwrite: see [`ensure_rows`]).
/// `size_hint` (bytes of the whole input) sizes the columns once when `reserve` (a read that
/// keeps every row).
#[allow(clippy::too_many_arguments)]
pub(super) fn next_rows<R: Read + Send>(
    name: &str,
    source: &mut Blocks<R>,
    cursor: &mut RowCursor,
    size_hint: Option<u64>,
    reserve: bool,
    header_fields: &[HeaderField],
    layout: &Layout,
    data: &mut [Vec<f64>],
    rows_before: usize,
) -> Result<Option<BlockRows>, InputError> {
    let plan = &layout.plan;
    // Each value is converted to SI units as it is stored (a product by 1 changes nothing).
    let factors: Vec<f64> = layout
        .slot_fields
        .iter()
        .map(|&field| {
            let r = layout.resolved.iter().find(|r| r.field == field);
            r.expect("slot from a request").unit.to_si_factor()
        })
        .collect();
    let rows = Rows {
        plan,
        factors: &factors,
    };
    loop {
        if cursor.done {
            return Ok(None);
        }
        if source.buf.len() < cursor.block_bytes && !source.eof {
            source.fill(cursor.block_bytes)?;
        }
        if source.buf.is_empty() {
            cursor.done = true;
            return Ok(None);
        }
        let mut end = match memchr::memrchr(b'\n', &source.buf) {
            Some(i) => i + 1,
            None if source.buf.len() > MAX_LINE_BYTES => {
                return Err(InputError::LineTooLong {
                    at: Location::line(name, cursor.lines + 1),
                    limit_bytes: MAX_LINE_BYTES,
                });
            }
            None if source.eof => source.buf.len(),
            None => {
                // A line longer than the buffer: read more, up to the limit.
                let want = (source.buf.len() * 2).min(MAX_LINE_BYTES + 1);
                source.fill(want)?;
                continue;
            }
        };
        if source.eof {
            // The last line, unterminated, ends the input and this block.
            if source.buf.len() - end > MAX_LINE_BYTES {
                let line = cursor.lines + bytecount(&source.buf[..end], b'\n') + 1;
                return Err(InputError::LineTooLong {
                    at: Location::line(name, line),
                    limit_bytes: MAX_LINE_BYTES,
                });
            }
            end = source.buf.len();
        }
        let input_done = source.eof;
        let at_eof = input_done && end == source.buf.len();
        // The rest starts the next buffer, which is read while this block is parsed (with
        // 2 cores, reading from the page cache or gunzip overlaps the parsing).
        cursor.next.clear();
        cursor.next.extend_from_slice(&source.buf[end..]);
        let Blocks {
            reader, buf, eof, ..
        } = source;
        let block = &buf[..end];
        let reserve_for = if reserve && !cursor.reserved {
            cursor.reserved = true;
            size_hint
        } else {
            None
        };
        let (block_bytes, block_lines) = (cursor.block_bytes, cursor.block_lines);
        let next = &mut cursor.next;
        let (parsed, filled) = rayon::join(
            || {
                parse_in_pieces(
                    &rows,
                    block,
                    block_lines,
                    data,
                    rows_before,
                    at_eof,
                    reserve_for,
                )
            },
            || {
                if input_done {
                    Ok(true)
                } else {
                    fill_into(reader, next, block_bytes, name)
                }
            },
        );
        let lines_before = cursor.lines;
        let out = match parsed {
            Ok(out) => out,
            Err(err) => {
                let line = lines_before + err.line + 1;
                return Err(chunk_error(name, line, header_fields, plan, err.kind));
            }
        };
        *eof = filled?;
        std::mem::swap(buf, &mut cursor.next);
        cursor.lines += out.lines;
        cursor.done = at_eof;

        return Ok(Some(BlockRows {
            rows: out.rows,
            lines: LineMap {
                base: lines_before,
                skips: out.skips,
            },
        }));
    }
}

/// Grows `column` to at least `rows` values. An empty column gets a fresh zeroed allocation,
/// which the kernel zeroes page by page when the parsing threads first write them (instead of
/// one thread writing zeros over all of it first); a column that holds rows grows by an
/// eighth at least, so a slightly short estimate does not grow it on every block.
pub(super) fn ensure_rows(column: &mut Vec<f64>, rows: usize) {
    if column.len() >= rows {
        return;
    }
    if column.is_empty() {
        *column = vec![0.0; rows];
    } else {
        let more = rows.max(column.len() + column.len() / 8);
        column.resize(more, 0.0);
    }
}

/// A block split at line ends into chunks for the threads, with their line ends counted:
/// the only pass over the block before the parse.
struct Chunks<'a> {
    chunks: Vec<&'a [u8]>,
    /// Rows each chunk can hold: its line ends, plus one for an unterminated last line.
    capacity: Vec<usize>,
    newlines: u64,
}

impl<'a> Chunks<'a> {
    fn of(block: &'a [u8]) -> Self {
        // Several chunks per thread: the thread that reads the next block meanwhile joins
        // late, and small chunks even out the end.
        let n_chunks = (rayon::current_num_threads() * 8).max(1);
        let chunks = split_at_newlines(block, n_chunks);
        let counts: Vec<u64> = chunks.par_iter().map(|c| bytecount(c, b'\n')).collect();
        let capacity = chunks
            .iter()
            .zip(&counts)
            .map(|(c, &n)| n as usize + usize::from(!c.ends_with(b"\n")))
            .collect();
        Chunks {
            chunks,
            capacity,
            newlines: counts.iter().sum(),
        }
    }
}

/// [`parse_chunks`] on pieces of at most `max_lines` lines of a block: blank lines cost no
/// row, but a piece's row windows are sized by its line ends, so this bounds their memory
/// whatever the runs of blank lines. `reserve_for` (bytes of the whole input) sizes the
/// columns for the whole input from this block's rows per byte.
fn parse_in_pieces(
    rows: &Rows<'_>,
    block: &[u8],
    max_lines: usize,
    data: &mut [Vec<f64>],
    rows_before: usize,
    at_eof: bool,
    reserve_for: Option<u64>,
) -> Result<ChunkOut, ChunkErr> {
    let chunks = Chunks::of(block);
    if let Some(size) = reserve_for {
        let rows_here = chunks.newlines.max(1) as f64;
        let estimate = (size as f64 / block.len().max(1) as f64 * rows_here * 1.01) as usize;
        for column in data.iter_mut() {
            ensure_rows(column, rows_before + estimate + 16);
        }
    }
    if chunks.newlines <= max_lines as u64 {
        return parse_chunks(rows, &chunks, data, rows_before, at_eof);
    }
    let mut out = ChunkOut {
        rows: 0,
        lines: 0,
        skips: Vec::new(),
    };
    let mut rest = block;
    while !rest.is_empty() {
        let (piece, tail) = rest.split_at(after_nth_line_end(rest, max_lines));
        rest = tail;
        let piece_out = parse_chunks(
            rows,
            &Chunks::of(piece),
            data,
            rows_before + out.rows,
            at_eof && rest.is_empty(),
        )
        .map_err(|mut err| {
            err.line += out.lines;
            err
        })?;
        // Lines before the piece beyond one per row, blank lines that ended the last piece
        // included.
        let extra = out.lines - out.rows as u64;
        if out.skips.last().map_or(0, |&(_, e)| e) != extra {
            out.skips.push((out.rows, extra));
        }
        out.skips.extend(
            piece_out
                .skips
                .iter()
                .map(|&(row, s)| (out.rows + row, extra + s)),
        );
        out.rows += piece_out.rows;
        out.lines += piece_out.lines;
    }
    Ok(out)
}

/// The index after the `n`-th line end of `block`, or its length when it has fewer.
fn after_nth_line_end(block: &[u8], n: usize) -> usize {
    let mut seen = 0;
    for (k, piece) in block.chunks(1 << 16).enumerate() {
        let here = bytecount(piece, b'\n') as usize;
        if seen + here >= n {
            let i = memchr::memchr_iter(b'\n', piece)
                .nth(n - seen - 1)
                .expect("counted");
            return (k << 16) + i + 1;
        }
        seen += here;
    }
    block.len()
}

/// What the row parser needs: the plan, and the factor to SI units of each slot.
struct Rows<'a> {
    plan: &'a Plan,
    factors: &'a [f64],
}

struct ChunkOut {
    rows: usize,
    lines: u64,
    /// (row, skipped lines before it in this chunk, cumulative).
    skips: Vec<(usize, u64)>,
}

struct ChunkErr {
    /// 0-based line within the block.
    line: u64,
    kind: ChunkErrKind,
}

enum ChunkErrKind {
    Cell {
        field: usize,
        problem: CellProblem,
        text: Vec<u8>,
        line: Vec<u8>,
    },
    FieldCount {
        found: usize,
        line: Vec<u8>,
    },
    Truncated {
        found: usize,
    },
}

#[derive(Clone, Copy)]
enum CellProblem {
    NotANumber,
    NonFinite,
}

/// Parses the chunks of a block (whole lines, the last one unterminated only at the end of
/// input) into the columns after their first `rows_before` rows, growing them as needed.
fn parse_chunks(
    rows: &Rows<'_>,
    chunks: &Chunks<'_>,
    data: &mut [Vec<f64>],
    rows_before: usize,
    at_eof: bool,
) -> Result<ChunkOut, ChunkErr> {
    let Chunks {
        chunks, capacity, ..
    } = chunks;
    let total: usize = capacity.iter().sum();
    for column in data.iter_mut() {
        ensure_rows(column, rows_before + total);
    }
    let mut windows: Vec<Vec<&mut [f64]>> = chunks.iter().map(|_| Vec::new()).collect();
    for column in data.iter_mut() {
        let mut rest = &mut column[rows_before..];
        for (k, &cap) in capacity.iter().enumerate() {
            let (window, tail) = rest.split_at_mut(cap);
            windows[k].push(window);
            rest = tail;
        }
    }
    let last = chunks.len() - 1;
    let results: Vec<Result<ChunkOut, ChunkErr>> = chunks
        .par_iter()
        .zip(windows.par_iter_mut())
        .enumerate()
        .map(|(k, (chunk, window))| parse_chunk(rows, chunk, window, at_eof && k == last))
        .collect();

    // Join: line offsets, errors (the first in file order wins), compaction.
    let mut out = ChunkOut {
        rows: 0,
        lines: 0,
        skips: Vec::new(),
    };
    let mut write = rows_before;
    let mut read = rows_before;
    for (k, result) in results.into_iter().enumerate() {
        match result {
            Ok(chunk) => {
                let skipped_before = out.lines - out.rows as u64;
                out.skips.extend(
                    chunk
                        .skips
                        .iter()
                        .map(|&(row, s)| (out.rows + row, skipped_before + s)),
                );
                if write != read {
                    for column in data.iter_mut() {
                        column.copy_within(read..read + chunk.rows, write);
                    }
                }
                write += chunk.rows;
                read += capacity[k];
                out.rows += chunk.rows;
                out.lines += chunk.lines;
            }
            Err(mut err) => {
                err.line += out.lines;
                return Err(err);
            }
        }
    }
    Ok(out)
}

/// The hot loop: one chunk of whole lines into its windows of the columns.
///
/// One pass over the bytes: each cell is decoded where it starts and must end at a delimiter
/// or the line end, so lines are not searched for their end first; a line's end is looked
/// for only to skip a blank or comment line and to quote a line in an error.
fn parse_chunk(
    rows: &Rows<'_>,
    chunk: &[u8],
    window: &mut [&mut [f64]],
    at_eof: bool,
) -> Result<ChunkOut, ChunkErr> {
    let (plan, factors) = (rows.plan, rows.factors);
    let delimiter = plan.delimiter;
    let tabs = delimiter != b'\t';
    let is_space = |b: u8| b == b' ' || (tabs && b == b'\t');
    let n = chunk.len();
    let mut out = ChunkOut {
        rows: 0,
        lines: 0,
        skips: Vec::new(),
    };
    let mut skipped = 0u64;
    let mut pos = 0;
    while pos < n {
        let line_start = pos;
        let line_index = out.lines;
        out.lines += 1;
        let first = chunk[pos];
        if matches!(first, b'\n' | b'\r' | b' ' | b'\t') || plan.comment == Some(first) {
            let (line, next) = line_at(chunk, pos);
            if line.is_empty() || plan.comment.is_some_and(|c| line[0] == c) || is_blank(line) {
                skipped += 1;
                pos = next;
                continue;
            }
        }
        if skipped > 0 && out.skips.last().is_none_or(|&(_, s)| s != skipped) {
            out.skips.push((out.rows, skipped));
        }
        let row = out.rows;
        let mut p = pos;
        let mut field = 0;
        // Each turn reads the cell starting at `p` up to `stop`, the delimiter or line end after it.
        let next = loop {
            if field == plan.n_fields {
                let line = line_at(chunk, line_start).0;
                return Err(ChunkErr {
                    line: line_index,
                    kind: ChunkErrKind::FieldCount {
                        found: count_fields(line, delimiter),
                        line: line.to_vec(),
                    },
                });
            }
            let slot = plan.slot_of_field[field];
            let stop;
            if slot == NO_SLOT {
                stop = memchr::memchr2(delimiter, b'\n', &chunk[p..]).map_or(n, |i| p + i);
            } else {
                let mut start = p;
                while start < n && is_space(chunk[start]) {
                    start += 1;
                }
                let parsed = number::parse_partial(&chunk[start..]);
                // The common cells: a number right before the delimiter, or before the line
                // end in the last field.
                if let Some((value, used)) = parsed
                    && (value.is_finite() || plan.slot_allow[slot as usize])
                {
                    match chunk.get(start + used) {
                        Some(&b) if b == delimiter => {
                            window[slot as usize][row] = value * factors[slot as usize];
                            field += 1;
                            p = start + used + 1;
                            continue;
                        }
                        Some(b'\n') if field + 1 == plan.n_fields => {
                            window[slot as usize][row] = value * factors[slot as usize];
                            field += 1;
                            break start + used + 1;
                        }
                        _ => {}
                    }
                }
                let mut after = parsed.map_or(start, |(_, used)| start + used);
                while after < n && is_space(chunk[after]) {
                    after += 1;
                }
                let ends = match chunk.get(after) {
                    None => true,
                    Some(&b) => {
                        b == delimiter
                            || b == b'\n'
                            || (b == b'\r' && chunk.get(after + 1).is_none_or(|&c| c == b'\n'))
                    }
                };
                let problem = if !ends {
                    Some(CellProblem::NotANumber)
                } else if plan.slot_allow[slot as usize] {
                    None
                } else {
                    // An empty cell, or inf or NaN where they are not allowed.
                    match parsed {
                        Some((value, _)) if value.is_finite() => None,
                        _ => Some(CellProblem::NonFinite),
                    }
                };
                if let Some(problem) = problem {
                    let line = line_at(chunk, line_start).0;
                    let from = p - line_start;
                    let text = match problem {
                        CellProblem::NotANumber => {
                            let to = memchr::memchr(delimiter, &line[from..])
                                .map_or(line.len(), |i| from + i);
                            &line[from..to]
                        }
                        CellProblem::NonFinite => &line[from..after - line_start],
                    };
                    return Err(cell_err(line_index, field, problem, text, line));
                }
                window[slot as usize][row] =
                    parsed.map_or(f64::NAN, |(value, _)| value) * factors[slot as usize];
                stop = after;
            }
            field += 1;
            match chunk.get(stop) {
                None => break n,
                Some(&b) if b == delimiter => p = stop + 1,
                Some(b'\n') => break stop + 1,
                // A CR before the LF, or ending the input.
                Some(_) => break (stop + 2).min(n),
            }
        };
        pos = next;
        if field != plan.n_fields {
            let terminated = chunk[next - 1] == b'\n';
            let kind = if !terminated && at_eof {
                ChunkErrKind::Truncated { found: field }
            } else {
                ChunkErrKind::FieldCount {
                    found: field,
                    line: line_at(chunk, line_start).0.to_vec(),
                }
            };
            return Err(ChunkErr {
                line: line_index,
                kind,
            });
        }
        out.rows += 1;
    }
    Ok(out)
}

/// The line starting at `start` without its line end, and where the next line starts.
fn line_at(chunk: &[u8], start: usize) -> (&[u8], usize) {
    let (end, next) = match memchr::memchr(b'\n', &chunk[start..]) {
        Some(i) => (start + i, start + i + 1),
        None => (chunk.len(), chunk.len()),
    };
    (trim_cr(&chunk[start..end]), next)
}

fn cell_err(line: u64, field: usize, problem: CellProblem, text: &[u8], whole: &[u8]) -> ChunkErr {
    ChunkErr {
        line,
        kind: ChunkErrKind::Cell {
            field,
            problem,
            text: text.to_vec(),
            line: whole.to_vec(),
        },
    }
}

fn chunk_error(
    name: &str,
    line: u64,
    fields: &[HeaderField],
    plan: &Plan,
    kind: ChunkErrKind,
) -> InputError {
    match kind {
        ChunkErrKind::Cell {
            field,
            problem,
            text,
            line: whole,
        } => {
            if let Some(err) = wrong_delimiter(name, line, plan, &whole) {
                return err;
            }
            let at = Location::cell(name, line, field + 1, &fields[field].header);
            let trimmed = text.trim_ascii();
            match (std::str::from_utf8(trimmed), problem) {
                (Err(_), _) => InputError::NotUtf8 {
                    at,
                    found: escape_bytes(trimmed),
                },
                (Ok(found), CellProblem::NotANumber) => InputError::NotANumber {
                    at,
                    found: echo_text(found),
                },
                (Ok(found), CellProblem::NonFinite) => InputError::NonFinite {
                    at,
                    found: echo_text(found),
                },
            }
        }
        ChunkErrKind::FieldCount { found, line: text } => {
            if let Some(err) = wrong_delimiter(name, line, plan, &text) {
                return err;
            }
            InputError::FieldCount {
                at: Location::line(name, line),
                expected: plan.n_fields,
                found,
            }
        }
        ChunkErrKind::Truncated { found } => InputError::TruncatedLastLine {
            at: Location::line(name, line),
            expected: plan.n_fields,
            found,
        },
    }
}

/// A data line that is one field holding another delimiter, in a file of several columns.
fn wrong_delimiter(name: &str, line: u64, plan: &Plan, text: &[u8]) -> Option<InputError> {
    if plan.n_fields < 2 || count_fields(text, plan.delimiter) != 1 {
        return None;
    }
    let d = [b';', b'\t', b',', b'|']
        .into_iter()
        .find(|&d| d != plan.delimiter && text.contains(&d))?;
    Some(InputError::WrongDelimiter {
        at: Location::line(name, line),
        expected: plan.delimiter as char,
        found: d as char,
        found_name: delimiter_name(d),
    })
}
