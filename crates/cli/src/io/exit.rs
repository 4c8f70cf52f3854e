//! Exit codes: what the shell sees, so scripts can tell bad input from a bug.
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | internal failure: a bug or an unexpected condition (please report it) |
//! | 2 | bad usage or bad input: wrong flags (clap also exits 2), or an input file the tool refuses ([`InputError`]); fix the command line or the file |
//! | 3 | an output could not be written (disk full, no permission, standard output full); nothing was left behind |
//! | 4 | a run over several logs (`gyroaid noise logs/`) in which some logs failed: the others' result folders and the summary (with a row per failed log, naming its error) were written ([`LogsFailed`]; when every log fails, nothing is written and the code is the first failure's) |
//! | 141 | standard output was closed by its reader (`gyroaid … \| head -1`): no message, and the files of the run are removed again, as for 3 (128 + SIGPIPE, what a shell reports for a Unix tool stopped by a closed pipe) |
//! | 129, 130, 143 | stopped by SIGHUP, SIGINT, SIGTERM: the files being written are removed ([`super::cleanup`]) |
//!
//! `main` calls `run`, prints the error once as `gyroaid: error: <message>` and exits with
//! [`exit_code`] of it.

use super::error::OutputError;
use gyroaid_logs::csv::InputError;

/// Success.
pub const SUCCESS: i32 = 0;
/// Internal failure.
pub const INTERNAL: i32 = 1;
/// Bad usage or bad input.
pub const BAD_INPUT: i32 = 2;
/// An output could not be written.
pub const OUTPUT_FAILED: i32 = 3;

/// Some logs of a multi-log run failed; the others' results and the summary were written.
pub const SOME_LOGS_FAILED: i32 = 4;

/// Standard output was closed by its reader.
pub const BROKEN_PIPE: i32 = 141;

/// A usage problem found after parsing the flags (two flags that exclude each other, a value
/// out of range): exit code [`BAD_INPUT`].
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Logs of a multi-log run that failed ([`crate::fleet`]): the message lists them; the exit
/// code is [`SOME_LOGS_FAILED`] when the others' results were written, else the first
/// failure's own code.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct LogsFailed {
    /// The exit code.
    pub code: i32,
    /// Which logs failed and why.
    pub message: String,
}

/// The exit code for an error, from the first cause in its chain that is one of ours
/// ([`InputError`], a flight-log reader's [`gyroaid_logs::Error`], [`UsageError`], `clap::Error`, and the libraries' parameter errors — a bad
/// platform file, motion, filter, spectrum, level or delay parameter — → 2; [`OutputError`] → 3);
/// anything else is an internal failure (1).
pub fn exit_code(err: &anyhow::Error) -> i32 {
    for cause in err.chain() {
        if let Some(failed) = cause.downcast_ref::<LogsFailed>() {
            return failed.code;
        }
        if cause.is::<InputError>()
            || cause.is::<gyroaid_logs::Error>()
            || cause.is::<UsageError>()
            || cause.is::<clap::Error>()
            || cause.is::<gyroaid_analysis::platform::PlatformError>()
            || cause.is::<gyroaid_analysis::sim::SimError>()
            || cause.is::<gyroaid_analysis::rate_filter::RateFilterError>()
            || cause.is::<gyroaid_analysis::psd::PsdError>()
            || cause.is::<gyroaid_analysis::levels::LevelError>()
            || cause.is::<gyroaid_analysis::delay::DelayError>()
            || cause.is::<gyroaid_core::Error>()
            || matches!(
                cause.downcast_ref::<OutputError>(),
                Some(OutputError::Refused { .. })
            )
        {
            return BAD_INPUT;
        }
        if cause.is::<OutputError>() {
            return OUTPUT_FAILED;
        }
    }
    INTERNAL
}

/// The message `main` prints: the error and its causes, joined by `: `.
pub fn message(err: &anyhow::Error) -> String {
    format!("gyroaid: error: {err:#}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::Location;

    #[test]
    fn codes_follow_the_cause() {
        let input = anyhow::Error::new(InputError::Empty {
            at: Location::file("a.csv"),
        })
        .context("reading the log");
        assert_eq!(exit_code(&input), BAD_INPUT);
        assert_eq!(
            message(&input),
            "gyroaid: error: reading the log: a.csv: the file is empty (expected a header row, then data rows)"
        );
        let usage = anyhow::Error::new(UsageError("--rate must be positive".into()));
        assert_eq!(exit_code(&usage), BAD_INPUT);
        let output = anyhow::Error::new(OutputError::BadName { name: "..".into() });
        assert_eq!(exit_code(&output), OUTPUT_FAILED);
        assert_eq!(exit_code(&anyhow::anyhow!("index out of range")), INTERNAL);
    }
}
