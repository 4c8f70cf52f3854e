//! The header row: its fields, and the requests resolved against them into a [`Plan`] for the
//! row parsers.

use std::io::Read;

use super::options::{
    BLOCK_BYTES, ColumnRequest, KNOWN_UNITS, MAX_LINE_BYTES, ReadOptions, TIME_COLUMN_NAMES,
    TimeSource,
};
use super::scan::{
    Blocks, bytecount, count_fields, echo_text, escape_bytes, first_content_line, trim_cr,
};

/// How many columns a "no column named" message lists before it counts the rest.
const COLUMN_LIST_CAP: usize = 24;
use crate::csv::error::{InputError, Location};
use crate::csv::units::{Quantity, Unit, UnitSuffix, split_name_unit};

/// The header: the first line that is neither blank nor a comment (without a header row, the
/// field count of the first data line, the fields named `1`, `2`, ...). Returns the fields and
/// the lines consumed before the data.
pub(super) fn read_header<R: Read>(
    name: &str,
    source: &mut Blocks<R>,
    options: &ReadOptions,
) -> Result<(Vec<HeaderField>, u64), InputError> {
    let mut consumed_lines = 0u64;
    let mut first_block = true;
    let fields = loop {
        source.fill(BLOCK_BYTES)?;
        // A UTF-8 byte-order mark (spreadsheets write one) is not part of the first name.
        if std::mem::take(&mut first_block) && source.buf.starts_with(b"\xEF\xBB\xBF") {
            source.buf.drain(..3);
        }
        match first_content_line(&source.buf, options.comment) {
            Some((skipped, start, end, next)) if end < source.buf.len() || source.eof => {
                let header_line = consumed_lines + skipped + 1;
                let line = trim_cr(&source.buf[start..end]);
                if let Some(cr) = memchr::memchr(b'\r', line) {
                    return Err(InputError::BadOption {
                        at: Location::line(name, header_line),
                        message: format!(
                            "a carriage return (CR) inside the first line, at byte {}: the line ends look CR-only (classic Mac OS); convert them to LF or CRLF (e.g. tr '\\r' '\\n')",
                            cr + 1
                        ),
                    });
                }
                let fields = if options.has_header {
                    let fields = parse_header(name, header_line, line, options.delimiter)?;
                    source.buf.drain(..next);
                    consumed_lines = header_line;
                    fields
                } else {
                    let n = count_fields(line, options.delimiter);
                    let fields = (1..=n)
                        .map(|i| HeaderField {
                            header: i.to_string(),
                            name: i.to_string(),
                            unit: UnitSuffix::None,
                        })
                        .collect();
                    consumed_lines += skipped;
                    source.buf.drain(..start);
                    fields
                };
                break fields;
            }
            Some((skipped, ..)) => {
                // A line longer than the buffer: read more, up to the limit.
                if source.buf.len() > MAX_LINE_BYTES {
                    return Err(InputError::LineTooLong {
                        at: Location::line(name, consumed_lines + skipped + 1),
                        limit_bytes: MAX_LINE_BYTES,
                    });
                }
                let want = (source.buf.len() * 2).min(MAX_LINE_BYTES + 1);
                source.fill(want)?;
            }
            None if source.eof => {
                return Err(InputError::Empty {
                    at: Location::file(name),
                });
            }
            None => match memchr::memrchr(b'\n', &source.buf) {
                // Only blank and comment lines so far: drop the whole ones.
                Some(i) => {
                    consumed_lines += bytecount(&source.buf[..=i], b'\n');
                    source.buf.drain(..=i);
                }
                None => {
                    let want = source.buf.len() * 2;
                    source.fill(want)?;
                }
            },
        }
    };
    Ok((fields, consumed_lines))
}

/// One header cell: as written, and split into name and unit.
pub(crate) struct HeaderField {
    pub(crate) header: String,
    pub(crate) name: String,
    pub(crate) unit: UnitSuffix,
}

pub(crate) fn delimiter_name(d: u8) -> &'static str {
    match d {
        b';' => "semicolon",
        b'\t' => "tab",
        b',' => "comma",
        b'|' => "pipe",
        _ => "space",
    }
}

fn parse_header(
    name: &str,
    line_no: u64,
    line: &[u8],
    delimiter: u8,
) -> Result<Vec<HeaderField>, InputError> {
    let mut fields = Vec::new();
    for (i, cell) in line.split(|&b| b == delimiter).enumerate() {
        let text = std::str::from_utf8(cell).map_err(|_| InputError::NotUtf8 {
            at: Location::cell(name, line_no, i + 1, &escape_bytes(cell)),
            found: escape_bytes(cell),
        })?;
        let text = text.trim();
        let text = text
            .strip_prefix('"')
            .and_then(|t| t.strip_suffix('"'))
            .unwrap_or(text);
        let split = split_name_unit(text);
        fields.push(HeaderField {
            header: text.to_string(),
            name: split.name,
            unit: split.unit,
        });
    }
    if fields.len() == 1
        && let Some(&found) = [b';', b'\t', b',', b'|']
            .iter()
            .find(|&&d| d != delimiter && line.contains(&d))
    {
        return Err(InputError::WrongDelimiter {
            at: Location::line(name, line_no),
            expected: delimiter as char,
            found: found as char,
            found_name: delimiter_name(found),
        });
    }
    Ok(fields)
}

/// A request matched to its header field.
pub(crate) struct Resolved {
    pub(crate) field: usize,
    pub(crate) unit: Unit,
    pub(crate) quantity: Quantity,
    pub(crate) allow_non_finite: bool,
}

/// The header fields a request names: by header text or name, else by name ignoring case.
pub(crate) fn matching_fields(fields: &[HeaderField], request: &ColumnRequest) -> Vec<usize> {
    let find = |pred: &dyn Fn(&HeaderField) -> bool| -> Vec<usize> {
        fields
            .iter()
            .enumerate()
            .filter(|(_, f)| pred(f))
            .map(|(i, _)| i)
            .collect()
    };
    let matches = find(&|f| f.header == request.spec.trim() || f.name == request.name);
    if matches.is_empty() {
        find(&|f| f.name.eq_ignore_ascii_case(&request.name))
    } else {
        matches
    }
}

/// Matches a request to its header field and settles its unit.
pub(crate) fn resolve(
    name: &str,
    header_line: u64,
    fields: &[HeaderField],
    request: &ColumnRequest,
) -> Result<Resolved, InputError> {
    let field = match matching_fields(fields, request)[..] {
        [] => {
            let mut available = fields
                .iter()
                .take(COLUMN_LIST_CAP)
                .map(|f| format!("{:?}", echo_text(&f.header)))
                .collect::<Vec<_>>()
                .join(", ");
            if fields.len() > COLUMN_LIST_CAP {
                available.push_str(&format!(
                    ", ... and {} more",
                    fields.len() - COLUMN_LIST_CAP
                ));
            }
            return Err(InputError::MissingColumn {
                at: Location::line(name, header_line),
                requested: request.spec.clone(),
                available,
            });
        }
        [one] => one,
        [first, second, ..] => {
            return Err(InputError::AmbiguousColumn {
                at: Location::line(name, header_line),
                requested: request.spec.clone(),
                first: first + 1,
                second: second + 1,
            });
        }
    };
    let f = &fields[field];
    let at = || Location::cell(name, header_line, field + 1, &f.header);
    let unit = match (&f.unit, request.unit) {
        (UnitSuffix::Unknown(unit), _) => {
            return Err(InputError::UnknownUnit {
                at: at(),
                unit: unit.clone(),
                known: KNOWN_UNITS,
            });
        }
        (UnitSuffix::Known(header_unit), Some(asked)) if *header_unit != asked => {
            return Err(InputError::BadOption {
                at: at(),
                message: format!(
                    "the header says [{header_unit}] but the column was asked for as [{asked}]"
                ),
            });
        }
        (UnitSuffix::Known(unit), _) => *unit,
        (UnitSuffix::None, Some(asked)) => asked,
        (UnitSuffix::None, None) => request.quantity.default_unit(),
    };
    if !unit.measures(request.quantity) {
        return Err(InputError::UnitMismatch {
            at: at(),
            expected: request.quantity.describe(),
            example: request.quantity.si_unit().symbol(),
            found: unit.symbol().to_string(),
        });
    }
    let quantity = match request.quantity {
        Quantity::Any => unit.quantity(),
        q => q,
    };
    Ok(Resolved {
        field,
        unit,
        quantity,
        allow_non_finite: request.allow_non_finite,
    })
}

/// The time column to read: the one named, one named as in [`TIME_COLUMN_NAMES`], or none
/// (uniform samples at the given rate; an error when no rate is given).
pub(crate) fn time_request(
    name: &str,
    header_line: u64,
    header_fields: &[HeaderField],
    options: &ReadOptions,
) -> Result<Option<ColumnRequest>, InputError> {
    let time_request = match &options.time {
        TimeSource::Column(spec) => Some(ColumnRequest::parse(spec, Quantity::Time)?),
        TimeSource::RateOnly => None,
        TimeSource::Auto => header_fields
            .iter()
            .find(|f| {
                TIME_COLUMN_NAMES
                    .iter()
                    .any(|t| f.name.eq_ignore_ascii_case(t))
            })
            .map(|f| ColumnRequest {
                name: f.name.clone(),
                spec: f.header.clone(),
                unit: None,
                quantity: Quantity::Time,
                allow_non_finite: false,
            }),
    };
    if time_request.is_none() && options.rate_hz.is_none() {
        return Err(InputError::NoTime {
            at: Location::line(name, header_line),
            looked_for: "t, time",
        });
    }
    Ok(time_request)
}

pub(crate) const NO_SLOT: u32 = u32::MAX;

/// What the chunk parsers need to know.
pub(crate) struct Plan {
    pub(crate) delimiter: u8,
    pub(crate) comment: Option<u8>,
    pub(crate) n_fields: usize,
    /// For each field, the output slot, or [`NO_SLOT`].
    pub(crate) slot_of_field: Vec<u32>,
    pub(crate) slot_allow: Vec<bool>,
}

/// Where each requested column goes: the requests matched to fields (data columns first, then
/// the time column), one output slot per distinct field, and the parsers' [`Plan`].
pub(crate) struct Layout {
    /// The requests, in order, then the time request.
    pub(crate) resolved: Vec<Resolved>,
    /// The field of each slot.
    pub(crate) slot_fields: Vec<usize>,
    /// The slot of each request.
    pub(crate) slot_of_request: Vec<usize>,
    /// What the row parsers need.
    pub(crate) plan: Plan,
}

/// Resolves the requests against the header (see [`Layout`]).
pub(crate) fn layout(
    name: &str,
    header_line: u64,
    header_fields: &[HeaderField],
    requests: impl Iterator<Item = ColumnRequest>,
    options: &ReadOptions,
) -> Result<Layout, InputError> {
    let mut resolved = Vec::new();
    for request in requests {
        resolved.push(resolve(name, header_line, header_fields, &request)?);
    }
    let mut slot_of_field = vec![NO_SLOT; header_fields.len()];
    let mut slot_fields: Vec<usize> = Vec::new();
    let mut slot_allow: Vec<bool> = Vec::new();
    let mut slot_of_request = Vec::new();
    for r in &resolved {
        let slot = if slot_of_field[r.field] == NO_SLOT {
            slot_of_field[r.field] = slot_fields.len() as u32;
            slot_fields.push(r.field);
            slot_allow.push(r.allow_non_finite);
            slot_fields.len() - 1
        } else {
            let slot = slot_of_field[r.field] as usize;
            let first = resolved
                .iter()
                .find(|o| o.field == r.field)
                .expect("slot from a request");
            if first.unit != r.unit {
                return Err(InputError::BadOption {
                    at: Location::cell(
                        name,
                        header_line,
                        r.field + 1,
                        &header_fields[r.field].header,
                    ),
                    message: format!(
                        "the column is asked for twice, as [{}] and as [{}]",
                        first.unit, r.unit
                    ),
                });
            }
            slot_allow[slot] &= r.allow_non_finite;
            slot
        };
        slot_of_request.push(slot);
    }
    let plan = Plan {
        delimiter: options.delimiter,
        comment: options.comment,
        n_fields: header_fields.len(),
        slot_of_field,
        slot_allow,
    };

    Ok(Layout {
        resolved,
        slot_fields,
        slot_of_request,
        plan,
    })
}
