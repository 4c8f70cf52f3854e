//! Errors of the readers: each names the file, and where the bytes are at fault, the byte offset.

use std::path::PathBuf;

/// Why a log could not be opened or a selection could not be read.
///
/// Damage inside the data of a log (a corrupt frame, a bad message, a cut tail) is not an error:
/// it is skipped and counted in [`crate::Skips`]. These errors are for files that cannot be read
/// at all and for selections the log cannot satisfy.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The bytes are neither a ULog nor a blackbox log.
    #[error(
        "{}: not a PX4 ULog (which starts with the bytes \"ULog\" 01 12 35) nor a \
         Betaflight/INAV/EmuFlight blackbox log (which contains the line \"H Product:Blackbox \
         flight data recorder by Nicholas Sherlock\"); the file starts with {start}",
        path.display()
    )]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// The first bytes of the file, escaped for printing.
        start: String,
    },
    /// The file ends where the format requires more bytes (in a header or the definitions,
    /// before any data could be read).
    #[error("{}: truncated at byte {offset}: {context}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// The file length, where the missing bytes would start.
        offset: u64,
        /// What was being read.
        context: String,
    },
    /// The header or definitions are damaged beyond what the reader can skip.
    #[error("{}: byte {offset}: {reason}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// Byte offset of the damaged record.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// A multi-log file (several flights in one blackbox file) has no log with this index.
    #[error("{}: no log {index}: the file holds {count} log(s), numbered from 0", path.display())]
    NoSuchLog {
        /// The file.
        path: PathBuf,
        /// The index asked for.
        index: usize,
        /// How many logs the file holds.
        count: usize,
    },
    /// The log has no topic (ULog message, blackbox frame kind) of this name.
    #[error("{}: no topic \"{topic}\"; {available}", path.display())]
    NoSuchTopic {
        /// The file.
        path: PathBuf,
        /// The topic asked for.
        topic: String,
        /// The topics there are, listed and capped.
        available: String,
    },
    /// The topic has no field matching the request.
    #[error("{}: topic {topic} has no field \"{field}\"; {available}", path.display())]
    NoSuchField {
        /// The file.
        path: PathBuf,
        /// The topic read.
        topic: String,
        /// The field asked for.
        field: String,
        /// The fields there are, with units, listed and capped.
        available: String,
    },
    /// The topic exists but no sample of it survived decoding.
    #[error("{}: topic {topic} has no readable samples ({skips})", path.display())]
    NoSamples {
        /// The file.
        path: PathBuf,
        /// The topic read.
        topic: String,
        /// What was skipped, in words.
        skips: String,
    },
}
