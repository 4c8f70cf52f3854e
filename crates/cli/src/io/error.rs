//! The errors of writing outputs, each naming its culprit (the input errors are
//! [`gyroaid_logs::csv::InputError`]).

use std::path::PathBuf;

/// A problem writing an output; nothing is left behind when it happens (see
/// [`crate::io::atomic`]).
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Creating, writing, syncing or renaming a file failed.
    #[error("{}: cannot {action}: {cause}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What was being done ("create", "write", "rename into place").
        action: &'static str,
        /// The operating system's error (part of the message, not a separate cause).
        cause: std::io::Error,
    },
    /// Turning a result into JSON failed.
    #[error("{}: cannot encode JSON: {cause}", path.display())]
    Json {
        /// The file (or `<stdout>`).
        path: PathBuf,
        /// The encoder's error (part of the message).
        cause: serde_json::Error,
    },
    /// An output name that would escape the output folder or is not a plain file name.
    #[error("{name:?}: an output name must be a plain file name inside the output folder")]
    BadName {
        /// The name given.
        name: String,
    },
    /// An output the command refuses to write (exit code 2: the command line is at fault): a
    /// folder named as a file, an output that is one of the run's inputs, a block device.
    #[error("{}: {why}", path.display())]
    Refused {
        /// The output as given.
        path: PathBuf,
        /// Why, and what to do instead.
        why: String,
    },
    /// Columns of different lengths handed to the CSV writer.
    #[error("column {name:?} has {found} values, expected {expected} like the first column")]
    RaggedColumns {
        /// The column.
        name: String,
        /// The first column's length.
        expected: usize,
        /// This column's length.
        found: usize,
    },
}
