//! numpy `.npy` arrays (format versions 1.0, 2.0 and 3.0, as `numpy.lib.format` documents
//! them): the magic `\x93NUMPY`, the version, the header length, then a header that is a
//! Python dict literal — `{'descr': '<f8', 'fortran_order': False, 'shape': (1000, 3), }` —
//! and the raw data. The header is parsed here (a small literal grammar) rather than through
//! a crate: the readers need structured dtypes whose fields are known only at run time and a
//! row-block read of only the requested fields, which no npy crate offers without building
//! ndarrays or compile-time record types.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};

use gyroaid_analysis::progress::Progress;

use super::{Decoded, FieldType, RowGroups, SlotColumn};
use crate::csv::{InputError, Location};

/// Rows decoded per read.
const BLOCK_ROWS: usize = 64 * 1024;

/// The largest header accepted (numpy itself refuses headers over 10 000 bytes by default).
const MAX_HEADER_BYTES: usize = 1 << 20;

/// One numeric element type: kind (`f`, `i`, `u`, `b`), byte size, byte order.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Scalar {
    kind: u8,
    size: usize,
    big_endian: bool,
}

/// A field of a record: name, byte offset in the record, type (or why it cannot be read).
#[derive(Clone, Debug)]
struct NpyField {
    name: String,
    offset: usize,
    label: String,
    scalar: Option<Scalar>,
}

/// An opened `.npy`: its fields, rows and where the data starts.
pub(crate) struct NpySource {
    file: File,
    fields: Vec<NpyField>,
    rows: usize,
    /// Bytes of one record (one row of a C-ordered 2-D array).
    record_bytes: usize,
    data_start: u64,
    /// A Fortran-ordered 2-D array: the columns are contiguous.
    fortran: bool,
}

fn bad(name: &str, message: String) -> InputError {
    InputError::BadOption {
        at: Location::file(name),
        message,
    }
}

impl NpySource {
    pub(crate) fn open(name: &str, mut file: File) -> Result<NpySource, InputError> {
        let io = |cause| InputError::Io {
            at: Location::file(name),
            cause,
        };
        file.seek(SeekFrom::Start(0)).map_err(io)?;
        let mut reader = BufReader::new(&file);
        let mut pre = [0u8; 8];
        read_exact_or(name, &mut reader, &mut pre, "the .npy preamble")?;
        let (major, minor) = (pre[6], pre[7]);
        let len_bytes = match major {
            1 => 2,
            2 | 3 => 4,
            _ => {
                return Err(bad(
                    name,
                    format!(
                        "a .npy file of format version {major}.{minor}, which this reader does not know (it reads 1.0, 2.0 and 3.0)"
                    ),
                ));
            }
        };
        let mut len = [0u8; 4];
        read_exact_or(
            name,
            &mut reader,
            &mut len[..len_bytes],
            "the .npy header length",
        )?;
        let header_len = u32::from_le_bytes(len) as usize;
        if header_len > MAX_HEADER_BYTES {
            return Err(bad(
                name,
                format!("the .npy header claims {header_len} bytes; the file is damaged"),
            ));
        }
        let mut header = vec![0u8; header_len];
        read_exact_or(name, &mut reader, &mut header, "the .npy header")?;
        drop(reader);
        let text = std::str::from_utf8(&header)
            .map_err(|_| bad(name, "the .npy header is not text".into()))?;
        let dict = Parser::new(text)
            .value()
            .map_err(|e| bad(name, format!("cannot parse the .npy header {text:?}: {e}")))?;
        let get = |key: &str| match &dict {
            Value::Dict(entries) => entries.iter().find(|(k, _)| k == key).map(|(_, v)| v),
            _ => None,
        };
        let missing = |key: &str| bad(name, format!("the .npy header has no {key:?}: {text:?}"));
        let descr = get("descr").ok_or_else(|| missing("descr"))?;
        let fortran = matches!(get("fortran_order"), Some(Value::Bool(true)));
        let shape: Vec<usize> = match get("shape").ok_or_else(|| missing("shape"))? {
            Value::Tuple(items) => items
                .iter()
                .map(|v| match v {
                    Value::Int(n) => Ok(*n),
                    _ => Err(bad(name, format!("a .npy shape of non-integers: {text:?}"))),
                })
                .collect::<Result<_, _>>()?,
            _ => {
                return Err(bad(
                    name,
                    format!("a .npy shape that is no tuple: {text:?}"),
                ));
            }
        };
        let (fields, record_bytes, rows) = match (descr, shape.as_slice()) {
            (Value::Str(d), [rows]) => {
                let (scalar, label) = scalar(d);
                let size = scalar.map_or(0, |s| s.size);
                let field = NpyField {
                    name: "1".into(),
                    offset: 0,
                    label,
                    scalar,
                };
                (vec![field], size, *rows)
            }
            (Value::Str(d), [rows, cols]) => {
                let (scalar, label) = scalar(d);
                let size = scalar.map_or(0, |s| s.size);
                let fields = (0..*cols)
                    .map(|c| NpyField {
                        name: (c + 1).to_string(),
                        offset: c * size,
                        label: label.clone(),
                        scalar,
                    })
                    .collect();
                (fields, size * cols, *rows)
            }
            (Value::List(items), [rows]) => {
                let (fields, bytes) = record_fields(name, items)?;
                (fields, bytes, *rows)
            }
            (Value::List(_), dims) => {
                return Err(bad(
                    name,
                    format!(
                        "a structured .npy array of {} dimensions; the reader takes a 1-D array of records",
                        dims.len()
                    ),
                ));
            }
            (_, dims) => {
                return Err(bad(
                    name,
                    format!(
                        "a .npy array of {} dimensions (shape {shape:?}); the reader takes a 1-D array (one column), a 2-D array (rows × columns) or a 1-D array of records",
                        dims.len()
                    ),
                ));
            }
        };
        let data_start = (8 + len_bytes + header_len) as u64;
        let size = file.metadata().map(|m| m.len()).map_err(io)?;
        let expected = (rows as u128) * (record_bytes as u128);
        let have = size.saturating_sub(data_start) as u128;
        if have < expected {
            let whole_rows = if record_bytes > 0 {
                have / record_bytes as u128
            } else {
                0
            };
            return Err(InputError::BadOption {
                at: Location::file(name),
                message: format!(
                    "the file is cut short: the header promises {rows} rows ({expected} bytes of data), the file holds {have} bytes (the data ends inside row {})",
                    whole_rows + 1
                ),
            });
        }
        if fortran && fields.len() > 1 && !matches!(descr, Value::Str(_)) {
            return Err(bad(name, "a Fortran-ordered structured array".into()));
        }
        Ok(NpySource {
            file,
            fields,
            rows,
            record_bytes,
            data_start,
            fortran,
        })
    }

    pub(crate) fn fields(&self) -> Vec<(String, Option<String>, FieldType)> {
        self.fields
            .iter()
            .map(|f| (f.name.clone(), None, field_type(f)))
            .collect()
    }

    pub(crate) fn types(&self) -> Vec<FieldType> {
        self.fields.iter().map(field_type).collect()
    }

    /// Reads the columns of `slots`, row blocks at a time (Fortran order: column by column).
    pub(crate) fn decode(
        mut self,
        name: &str,
        slots: &[SlotColumn<'_>],
        progress: &dyn Progress,
    ) -> Result<Decoded, InputError> {
        let io = |cause| InputError::Io {
            at: Location::file(name),
            cause,
        };
        let mut data: Vec<Vec<f64>> = slots
            .iter()
            .map(|_| Vec::with_capacity(self.rows))
            .collect();
        progress.start(self.rows as u64, &format!("reading {name}"));
        if self.fortran {
            let item = self.record_bytes / self.fields.len().max(1);
            for (k, slot) in slots.iter().enumerate() {
                let f = &self.fields[slot.field];
                let scalar = f.scalar.expect("checked numeric");
                let start = self.data_start + (slot.field * self.rows * item) as u64;
                self.file.seek(SeekFrom::Start(start)).map_err(io)?;
                let mut reader = BufReader::with_capacity(1 << 20, &self.file);
                let mut buf = vec![0u8; BLOCK_ROWS * item];
                let mut done = 0;
                while done < self.rows {
                    let n = (self.rows - done).min(BLOCK_ROWS);
                    read_exact_or(name, &mut reader, &mut buf[..n * item], "the data")?;
                    data[k].extend(
                        buf[..n * item]
                            .chunks_exact(item)
                            .map(|b| decode(scalar, b)),
                    );
                    done += n;
                }
            }
            progress.advance(self.rows as u64);
        } else {
            self.file
                .seek(SeekFrom::Start(self.data_start))
                .map_err(io)?;
            let mut reader = BufReader::with_capacity(1 << 20, &self.file);
            let mut buf = vec![0u8; BLOCK_ROWS * self.record_bytes];
            let mut done = 0;
            while done < self.rows {
                let n = (self.rows - done).min(BLOCK_ROWS);
                let block = &mut buf[..n * self.record_bytes];
                read_exact_or(name, &mut reader, block, "the data")?;
                for (k, slot) in slots.iter().enumerate() {
                    let f = &self.fields[slot.field];
                    let scalar = f.scalar.expect("checked numeric");
                    let (off, size) = (f.offset, scalar.size);
                    data[k].extend(
                        block
                            .chunks_exact(self.record_bytes)
                            .map(|rec| decode(scalar, &rec[off..off + size])),
                    );
                }
                done += n;
                progress.advance(n as u64);
            }
        }
        progress.finish();
        Ok(Decoded {
            data,
            rows: self.rows,
            groups: RowGroups::default(),
        })
    }
}

fn field_type(f: &NpyField) -> FieldType {
    FieldType {
        label: f.label.clone(),
        numeric: f.scalar.is_some(),
        seconds: false,
    }
}

fn read_exact_or(
    name: &str,
    reader: &mut impl Read,
    buf: &mut [u8],
    what: &str,
) -> Result<(), InputError> {
    reader.read_exact(buf).map_err(|cause| {
        if cause.kind() == std::io::ErrorKind::UnexpectedEof {
            bad(name, format!("the file is cut short inside {what}"))
        } else {
            InputError::Io {
                at: Location::file(name),
                cause,
            }
        }
    })
}

/// A numpy type string (`<f8`, `|u1`, `>i4`, `|b1`) as a scalar, when it is one gyroaid reads.
fn scalar(descr: &str) -> (Option<Scalar>, String) {
    let label = descr.to_string();
    let b = descr.as_bytes();
    if b.len() < 3 {
        return (None, label);
    }
    let big_endian = match b[0] {
        b'<' | b'|' | b'=' => false,
        b'>' => true,
        _ => return (None, label),
    };
    let Ok(size) = descr[2..].parse::<usize>() else {
        return (None, label);
    };
    let ok = match b[1] {
        b'f' => matches!(size, 2 | 4 | 8),
        b'i' | b'u' => matches!(size, 1 | 2 | 4 | 8),
        b'b' => size == 1,
        _ => false,
    };
    (
        ok.then_some(Scalar {
            kind: b[1],
            size,
            big_endian,
        }),
        label,
    )
}

/// The fields of a structured dtype: `[('t', '<f8'), ('gyro_x', '<f4')]` (a field with a
/// sub-array shape, `('gyro', '<f8', (3,))`, is refused by name).
fn record_fields(name: &str, items: &[Value]) -> Result<(Vec<NpyField>, usize), InputError> {
    let mut fields = Vec::new();
    let mut offset = 0usize;
    for item in items {
        let Value::Tuple(parts) = item else {
            return Err(bad(
                name,
                format!("a structured dtype entry that is no tuple: {item:?}"),
            ));
        };
        let (field_name, ty) = match parts.as_slice() {
            [Value::Str(n), Value::Str(t)] => (n.clone(), t.clone()),
            [Value::Str(n), _, ..] => {
                return Err(bad(
                    name,
                    format!(
                        "the field {n:?} of the structured dtype is a sub-array or nested record; give each value its own field"
                    ),
                ));
            }
            _ => {
                return Err(bad(
                    name,
                    format!("a structured dtype entry gyroaid cannot read: {item:?}"),
                ));
            }
        };
        let (scalar, label) = scalar(&ty);
        let size = match scalar {
            Some(s) => s.size,
            None => type_size(&ty).ok_or_else(|| {
                bad(
                    name,
                    format!("the field {field_name:?} has the type {ty:?}, whose size this reader cannot tell"),
                )
            })?,
        };
        fields.push(NpyField {
            // numpy names padding fields '' when a dtype has gaps (offsets, align=True).
            name: field_name,
            offset,
            label,
            scalar,
        });
        offset += size;
    }
    Ok((fields, offset))
}

/// The byte size of other simple numpy types (`<U8` is 8 UCS-4 characters, `|S4` 4 bytes,
/// `|V8` 8 bytes of padding, `<c16`, `<M8[us]`), so that the fields after them are found.
fn type_size(ty: &str) -> Option<usize> {
    let b = ty.as_bytes();
    if b.len() < 3 {
        return None;
    }
    let digits: String = ty[2..].chars().take_while(char::is_ascii_digit).collect();
    let n: usize = digits.parse().ok()?;
    Some(if b[1] == b'U' { 4 * n } else { n })
}

fn decode(s: Scalar, b: &[u8]) -> f64 {
    macro_rules! num {
        ($t:ty, $n:literal) => {{
            let mut a = [0u8; $n];
            a.copy_from_slice(b);
            if s.big_endian {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            }
        }};
    }
    match (s.kind, s.size) {
        (b'f', 8) => num!(f64, 8),
        (b'f', 4) => f64::from(num!(f32, 4)),
        (b'f', 2) => f16_to_f64(num!(u16, 2)),
        (b'i', 1) => f64::from(b[0] as i8),
        (b'i', 2) => f64::from(num!(i16, 2)),
        (b'i', 4) => f64::from(num!(i32, 4)),
        (b'i', 8) => num!(i64, 8) as f64,
        (b'u', 1) | (b'b', 1) => f64::from(b[0]),
        (b'u', 2) => f64::from(num!(u16, 2)),
        (b'u', 4) => f64::from(num!(u32, 4)),
        (b'u', 8) => num!(u64, 8) as f64,
        _ => f64::NAN,
    }
}

/// IEEE 754 half precision to `f64` (exact: every half is a double).
fn f16_to_f64(h: u16) -> f64 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let frac = f64::from(h & 0x3ff);
    match exp {
        0 => sign * frac * 2f64.powi(-24),
        31 if frac == 0.0 => sign * f64::INFINITY,
        31 => f64::NAN,
        e => sign * (1.0 + frac / 1024.0) * 2f64.powi(e - 15),
    }
}

/// A Python literal of the header.
#[derive(Clone, Debug, PartialEq)]
enum Value {
    Str(String),
    Int(usize),
    Bool(bool),
    Tuple(Vec<Value>),
    List(Vec<Value>),
    Dict(Vec<(String, Value)>),
}

/// A recursive-descent parser of the literals numpy writes in a header: strings, integers,
/// `True`/`False`, tuples, lists and dicts with string keys.
struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str) -> Self {
        Parser {
            s: text.as_bytes(),
            i: 0,
        }
    }

    fn skip_space(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_space();
        self.s.get(self.i).copied()
    }

    fn expect(&mut self, c: u8) -> Result<(), String> {
        if self.peek() == Some(c) {
            self.i += 1;
            Ok(())
        } else {
            Err(format!("expected {:?} at byte {}", c as char, self.i))
        }
    }

    /// Items up to `close`, separated by commas, a trailing comma allowed.
    fn items(
        &mut self,
        close: u8,
        mut item: impl FnMut(&mut Self) -> Result<(), String>,
    ) -> Result<(), String> {
        loop {
            if self.peek() == Some(close) {
                self.i += 1;
                return Ok(());
            }
            item(self)?;
            match self.peek() {
                Some(b',') => self.i += 1,
                Some(c) if c == close => {}
                _ => {
                    return Err(format!(
                        "expected ',' or {:?} at byte {}",
                        close as char, self.i
                    ));
                }
            }
        }
    }

    fn value(&mut self) -> Result<Value, String> {
        match self.peek() {
            Some(b'{') => {
                self.i += 1;
                let mut entries = Vec::new();
                self.items(b'}', |p| {
                    let Value::Str(key) = p.value()? else {
                        return Err("a dict key that is no string".into());
                    };
                    p.expect(b':')?;
                    entries.push((key, p.value()?));
                    Ok(())
                })?;
                Ok(Value::Dict(entries))
            }
            Some(open @ (b'(' | b'[')) => {
                self.i += 1;
                let close = if open == b'(' { b')' } else { b']' };
                let mut items = Vec::new();
                self.items(close, |p| {
                    items.push(p.value()?);
                    Ok(())
                })?;
                Ok(if open == b'(' {
                    Value::Tuple(items)
                } else {
                    Value::List(items)
                })
            }
            Some(q @ (b'\'' | b'"')) => {
                self.i += 1;
                let start = self.i;
                while self.i < self.s.len() && self.s[self.i] != q {
                    if self.s[self.i] == b'\\' {
                        self.i += 1;
                    }
                    self.i += 1;
                }
                if self.i >= self.s.len() {
                    return Err("a string without its closing quote".into());
                }
                let text = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
                self.i += 1;
                Ok(Value::Str(text))
            }
            Some(c) if c.is_ascii_digit() => {
                let start = self.i;
                while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                    self.i += 1;
                }
                // Python 2 wrote long integers with an `L`.
                let digits = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
                if self.s.get(self.i) == Some(&b'L') {
                    self.i += 1;
                }
                digits
                    .parse()
                    .map(Value::Int)
                    .map_err(|_| format!("the integer {digits} is too large"))
            }
            Some(_) => {
                for (word, v) in [("True", true), ("False", false)] {
                    if self.s[self.i..].starts_with(word.as_bytes()) {
                        self.i += word.len();
                        return Ok(Value::Bool(v));
                    }
                }
                Err(format!("unexpected text at byte {}", self.i))
            }
            None => Err("the header ends early".into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_parse_as_numpy_writes_them() {
        let v = Parser::new(
            "{'descr': [('t[s]', '<f8'), ('g', '>f4')], 'fortran_order': False, 'shape': (10,), }",
        )
        .value()
        .unwrap();
        let Value::Dict(entries) = v else { panic!() };
        assert_eq!(
            entries[2],
            ("shape".into(), Value::Tuple(vec![Value::Int(10)]))
        );
        assert_eq!(entries[1].1, Value::Bool(false));
        assert!(Parser::new("{'descr': '<f8'").value().is_err());
    }

    #[test]
    fn scalars_decode_in_both_byte_orders() {
        let (s, _) = scalar(">f8");
        assert_eq!(decode(s.unwrap(), &1.5f64.to_be_bytes()), 1.5);
        let (s, _) = scalar("<i2");
        assert_eq!(decode(s.unwrap(), &(-7i16).to_le_bytes()), -7.0);
        assert_eq!(scalar("<U8").0, None);
        assert_eq!(type_size("<U8"), Some(32));
        // 1.0, -2.0, the smallest subnormal and 65504 as halves.
        assert_eq!(f16_to_f64(0x3c00), 1.0);
        assert_eq!(f16_to_f64(0xc000), -2.0);
        assert_eq!(f16_to_f64(0x0001), 2f64.powi(-24));
        assert_eq!(f16_to_f64(0x7bff), 65504.0);
    }
}
