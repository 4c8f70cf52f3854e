//! What can be wrong with a platform file, and where.

use std::path::PathBuf;

/// What is wrong with a platform file.
#[derive(Debug, thiserror::Error)]
pub enum PlatformError {
    /// The file could not be read.
    #[error("cannot read platform file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML does not parse, has an unknown key, a missing key or a value of the wrong type.
    #[error("{}line {line}, column {column}: {message}", file.as_ref().map(|f| format!("{}: ", f.display())).unwrap_or_default())]
    Syntax {
        /// The file, if read from one.
        file: Option<PathBuf>,
        /// 1-based line.
        line: usize,
        /// 1-based column (characters).
        column: usize,
        /// The parser's message (it names the key).
        message: String,
    },
    /// A value lies outside its allowed range.
    #[error("`{key}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The key, e.g. `accelerometer[2].bandwidth_hz`.
        key: String,
        /// The value as written.
        value: String,
        /// The allowed range, with its unit.
        allowed: String,
    },
    /// A key is required in this context.
    #[error("`{key}` is required: {why}")]
    Missing {
        /// The missing key.
        key: String,
        /// Why it is needed.
        why: String,
    },
    /// Two keys exclude each other.
    #[error("`{key}` and `{other}` cannot both be given")]
    Conflict {
        /// The first key.
        key: String,
        /// The key it conflicts with.
        other: String,
    },
    /// Any other inconsistency, naming the key.
    #[error("`{key}`: {message}")]
    Invalid {
        /// The key.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}
