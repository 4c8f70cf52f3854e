//! Bytes and lines: reading the input in blocks, and the byte-level helpers of the header and
//! row parsers.

use std::io::Read;

use crate::csv::error::{InputError, Location};

/// Lines before each data row beyond one line per row: `(row, extra)` where `extra` is the
/// count of blank and comment lines before `row` since the data began.
pub(crate) struct LineMap {
    /// Lines up to and including the header.
    pub(super) base: u64,
    pub(super) skips: Vec<(usize, u64)>,
}

impl LineMap {
    pub(super) fn line_of_row(&self, row: usize) -> u64 {
        let i = self.skips.partition_point(|&(r, _)| r <= row);
        let extra = if i == 0 { 0 } else { self.skips[i - 1].1 };
        self.base + row as u64 + extra + 1
    }
}

/// The input, read in blocks: `buf` holds what is read and not yet consumed.
pub(super) struct Blocks<R> {
    name: String,
    pub(super) reader: R,
    pub(super) buf: Vec<u8>,
    pub(super) eof: bool,
}

impl<R: Read> Blocks<R> {
    /// Nothing read yet; `name` is used in messages.
    pub(super) fn new(name: &str, reader: R) -> Self {
        Blocks {
            name: name.to_string(),
            reader,
            buf: Vec::new(),
            eof: false,
        }
    }

    /// Reads until the buffer holds `want` bytes or the input ends.
    pub(super) fn fill(&mut self, want: usize) -> Result<(), InputError> {
        if !self.eof {
            self.eof = fill_into(&mut self.reader, &mut self.buf, want, &self.name)?;
        }
        Ok(())
    }
}

/// Appends to `buf` until it holds `want` bytes; returns whether the input ended.
pub(super) fn fill_into(
    reader: &mut impl Read,
    buf: &mut Vec<u8>,
    want: usize,
    name: &str,
) -> Result<bool, InputError> {
    while buf.len() < want {
        let missing = (want - buf.len()) as u64;
        let n = reader
            .take(missing)
            .read_to_end(buf)
            .map_err(|cause| InputError::Io {
                at: Location::file(name),
                cause,
            })?;
        if n == 0 {
            return Ok(true);
        }
    }
    Ok(false)
}

pub(super) fn bytecount(bytes: &[u8], byte: u8) -> u64 {
    // Byte-wide counters over runs of at most 255 bytes: LLVM turns the inner fold into SIMD
    // compares and byte adds (several GB/s), where a plain `filter().count()` widens to 64 bits.
    bytes
        .chunks(255)
        .map(|run| run.iter().fold(0u8, |n, &b| n + u8::from(b == byte)) as u64)
        .sum()
}

pub(super) fn trim_cr(line: &[u8]) -> &[u8] {
    line.strip_suffix(b"\r").unwrap_or(line)
}

pub(super) fn is_blank(line: &[u8]) -> bool {
    line.iter().all(|&b| b == b' ' || b == b'\t' || b == b'\r')
}

/// The first line that is not blank or a comment: (lines skipped, start, end, start of next).
pub(super) fn first_content_line(
    buf: &[u8],
    comment: Option<u8>,
) -> Option<(u64, usize, usize, usize)> {
    let mut pos = 0;
    let mut skipped = 0;
    while pos < buf.len() {
        let end = memchr::memchr(b'\n', &buf[pos..]).map_or(buf.len(), |i| pos + i);
        let line = &buf[pos..end];
        let next = (end + 1).min(buf.len());
        if is_blank(line) || comment.is_some_and(|c| line.first() == Some(&c)) {
            skipped += 1;
            pos = end + 1;
            continue;
        }
        return Some((skipped, pos, end, next));
    }
    None
}

pub(super) fn count_fields(line: &[u8], delimiter: u8) -> usize {
    bytecount(line, delimiter) as usize + 1
}

/// Non-UTF-8 bytes shown as `\xNN`, the rest as text.
/// How many bytes of an input a message echoes; the rest is counted.
pub(super) const ECHO_BYTES: usize = 200;

/// Input bytes as a message shows them: bytes that are not UTF-8 as `\xNN`, control
/// characters (ESC, BEL, CR, ...) escaped so that no input reaches the terminal as a control
/// sequence, and at most [`ECHO_BYTES`] of them, with a count of the rest.
pub(super) fn escape_bytes(bytes: &[u8]) -> String {
    let (shown, rest) = bytes.split_at(bytes.len().min(ECHO_BYTES));
    let mut out = String::new();
    for chunk in shown.utf8_chunks() {
        for ch in chunk.valid().chars() {
            if ch.is_control() {
                out.extend(ch.escape_default());
            } else {
                out.push(ch);
            }
        }
        for b in chunk.invalid() {
            out.push_str(&format!("\\x{b:02X}"));
        }
    }
    if !rest.is_empty() {
        out.push_str(&format!("... ({} more bytes)", rest.len()));
    }
    out
}

/// A cell's text for a message (quoted with `{:?}`, which escapes control characters): at
/// most [`ECHO_BYTES`] bytes, then a count of the rest.
pub(super) fn echo_text(text: &str) -> String {
    if text.len() <= ECHO_BYTES {
        return text.to_string();
    }
    let mut end = ECHO_BYTES;
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    format!("{}... ({} more bytes)", &text[..end], text.len() - end)
}

pub(super) fn split_at_newlines(block: &[u8], n: usize) -> Vec<&[u8]> {
    let mut chunks = Vec::with_capacity(n);
    let mut start = 0;
    let target = block.len().div_ceil(n).max(1 << 16);
    while start < block.len() {
        let guess = start + target;
        let end = if guess >= block.len() {
            block.len()
        } else {
            memchr::memchr(b'\n', &block[guess..]).map_or(block.len(), |i| guess + i + 1)
        };
        chunks.push(&block[start..end]);
        start = end;
    }
    if chunks.is_empty() {
        chunks.push(block);
    }
    chunks
}
