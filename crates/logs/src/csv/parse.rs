//! The rows: blocks of the input split at newlines and parsed in parallel, each chunk straight
//! into its window of the output columns; parse errors turned into messages naming the line,
//! the column and its header.

use std::io::Read;

use rayon::prelude::*;

use super::header::{HeaderField, Layout, NO_SLOT, Plan, delimiter_name};
use super::number;
use super::options::BLOCK_BYTES;
use super::scan::{
    Blocks, LineMap, bytecount, count_fields, echo_text, escape_bytes, fill_into, is_blank,
    split_at_newlines, trim_cr,
};
use crate::csv::error::{InputError, Location};

/// The rows of a CSV, parsed into one SI column per slot of the layout.
pub(super) struct Rows {
    /// One column per slot, SI units.
    pub(super) data: Vec<Vec<f64>>,
    /// Data rows read.
    pub(super) rows: usize,
    /// The file line of every row.
    pub(super) lines: LineMap,
}

/// Reads every data row after the header (`consumed_lines` lines) into the layout's slots and
/// converts them to SI units. `size_hint` (bytes of the whole input) sizes the columns once.
pub(super) fn read_rows<R: Read + Send>(
    name: &str,
    source: &mut Blocks<R>,
    consumed_lines: u64,
    size_hint: Option<u64>,
    header_fields: &[HeaderField],
    layout: &Layout,
) -> Result<Rows, InputError> {
    let plan = &layout.plan;
    let mut data: Vec<Vec<f64>> = vec![Vec::new(); layout.slot_fields.len()];
    let mut lines = LineMap {
        base: consumed_lines,
        skips: Vec::new(),
    };
    let mut rows = 0usize;
    let mut data_lines = 0u64;
    let mut reserved = false;
    let mut next: Vec<u8> = Vec::new();
    loop {
        source.fill(BLOCK_BYTES)?;
        if source.buf.is_empty() {
            break;
        }
        let end = if source.eof {
            source.buf.len()
        } else {
            match memchr::memrchr(b'\n', &source.buf) {
                Some(i) => i + 1,
                None => {
                    let want = source.buf.len() * 2;
                    source.fill(want)?;
                    continue;
                }
            }
        };
        let at_eof = source.eof;
        // The partial last line starts the next buffer, which is read while this block is
        // parsed (with 2 cores, reading from the page cache or gunzip overlaps the parsing).
        next.clear();
        next.extend_from_slice(&source.buf[end..]);
        let Blocks {
            reader, buf, eof, ..
        } = source;
        let block = &buf[..end];
        if !reserved {
            reserved = true;
            if let Some(size) = size_hint {
                let rows_here = bytecount(block, b'\n').max(1) as f64;
                let estimate = (size as f64 / block.len() as f64 * rows_here * 1.01) as usize;
                for column in data.iter_mut() {
                    column.reserve(estimate + 16);
                }
            }
        }
        let (parsed, filled) = rayon::join(
            || parse_block(plan, block, &mut data, rows, at_eof),
            || {
                if at_eof {
                    Ok(true)
                } else {
                    fill_into(reader, &mut next, BLOCK_BYTES, name)
                }
            },
        );
        match parsed {
            Ok(out) => {
                for (row, skipped) in out.skips {
                    lines
                        .skips
                        .push((rows + row, data_lines - rows as u64 + skipped));
                }
                rows += out.rows;
                data_lines += out.lines;
            }
            Err(err) => {
                let line = lines.base + data_lines + err.line + 1;
                return Err(chunk_error(name, line, header_fields, plan, err.kind));
            }
        }
        *eof = filled?;
        std::mem::swap(buf, &mut next);
        if at_eof {
            break;
        }
    }

    for (slot, &field) in layout.slot_fields.iter().enumerate() {
        let r = layout
            .resolved
            .iter()
            .find(|r| r.field == field)
            .expect("slot from a request");
        let factor = r.unit.to_si_factor();
        if factor != 1.0 {
            data[slot].par_iter_mut().for_each(|v| *v *= factor);
        }
    }

    Ok(Rows { data, rows, lines })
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

/// Parses one block (whole lines, the last one unterminated only at the end of input) into
/// the columns, growing them by the rows found. `rows_before` is their current length.
fn parse_block(
    plan: &Plan,
    block: &[u8],
    data: &mut [Vec<f64>],
    rows_before: usize,
    at_eof: bool,
) -> Result<ChunkOut, ChunkErr> {
    let n_chunks = (rayon::current_num_threads() * 2).max(1);
    let chunks = split_at_newlines(block, n_chunks);
    let capacity: Vec<usize> = chunks
        .par_iter()
        .map(|c| bytecount(c, b'\n') as usize + usize::from(!c.ends_with(b"\n")))
        .collect();
    let total: usize = capacity.iter().sum();
    for column in data.iter_mut() {
        column.resize(rows_before + total, 0.0);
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
        .map(|(k, (chunk, window))| parse_chunk(plan, chunk, window, at_eof && k == last))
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
    for column in data.iter_mut() {
        column.truncate(write);
    }
    Ok(out)
}

/// The hot loop: one chunk of whole lines into its windows of the columns.
///
/// One pass over the bytes: each cell is decoded where it starts and must end at a delimiter
/// or the line end, so lines are not searched for their end first; a line's end is looked
/// for only to skip a blank or comment line and to quote a line in an error.
fn parse_chunk(
    plan: &Plan,
    chunk: &[u8],
    window: &mut [&mut [f64]],
    at_eof: bool,
) -> Result<ChunkOut, ChunkErr> {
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
                // The common cell: a number right before the delimiter.
                if let Some((value, used)) = parsed
                    && chunk.get(start + used) == Some(&delimiter)
                    && (value.is_finite() || plan.slot_allow[slot as usize])
                {
                    window[slot as usize][row] = value;
                    field += 1;
                    p = start + used + 1;
                    continue;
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
                window[slot as usize][row] = parsed.map_or(f64::NAN, |(value, _)| value);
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
