//! The subcommands. Each one is a leaf: it validates its flags into a configuration, reads
//! through [`crate::io`], calls the analysis in `gyroaid-analysis`, and hands the result to the
//! exporters of [`crate::export`] (terminal text, JSON, CSV, HTML). No command imports
//! another; what two of them share lives in `io` or `export`.
//!
//! What goes where on the terminal is decided here, once ([`Context`]): standard output gets
//! the result (JSON with `--json`, else the text table), standard error the progress bars and
//! the one-line summaries; `-q` keeps only what was asked for (`--json`, data to `--out -`)
//! and the errors.

pub mod array_eval;
pub mod calibrate;
pub mod delay;
pub mod filter;
pub mod identify;
pub mod noise;
pub mod platform;
pub mod reproduce;
pub mod response;
pub mod simulate;
pub mod stabilize;
pub mod tune;

use std::io::Write;
use std::path::PathBuf;

use gyroaid_analysis::progress::{NoProgress, Progress};
use serde::Serialize;

use crate::fleet::slot::LogSlot;
use crate::io::OutputError;
use crate::io::output::Outputs;
use crate::io::progress::TerminalProgress;

/// What every command gets besides its own flags.
#[derive(Debug, Clone)]
pub struct Context {
    /// `--json`: results as JSON on standard output.
    pub json: bool,
    /// `--quiet`: nothing on standard error but errors, nothing on standard output but what
    /// was asked for.
    pub quiet: bool,
    /// The command line, for reports.
    pub command_line: Vec<String>,
    /// Set when this run is one log of a run over several ([`crate::fleet`]): its files and
    /// result go to the runner instead of being committed and printed, and its notes become
    /// the log's.
    pub fleet: Option<LogSlot>,
}

impl Context {
    /// A progress reporter: a bar on a terminal, nothing when quiet or not a terminal.
    pub fn progress(&self) -> Box<dyn Progress> {
        if self.quiet {
            Box::new(NoProgress)
        } else {
            Box::new(TerminalProgress::new())
        }
    }

    /// Writes a human summary line to standard error unless quiet.
    pub fn say(&self, text: &str) {
        if let Some(slot) = &self.fleet {
            slot.note(text);
        } else if !self.quiet {
            let _ = writeln!(std::io::stderr(), "{text}");
        }
    }

    /// Prints the result on standard output: as JSON with `--json` (asked for, so also when
    /// quiet), else the terminal text unless quiet.
    pub fn print_result<T: Serialize + ?Sized>(
        &self,
        result: &T,
        text: impl FnOnce() -> String,
    ) -> Result<(), OutputError> {
        if self.json {
            crate::io::json::print_json(result)
        } else if self.quiet {
            Ok(())
        } else {
            crate::io::output::print_text(&text())
        }
    }

    /// Commits the run's files, then prints the result ([`Context::print_result`]); if the
    /// printing fails (standard output full or closed), the files are removed again and the
    /// ones they replaced put back ([`Outputs::commit_then`]). Returns the paths written.
    pub fn finish<T: Serialize + ?Sized>(
        &self,
        files: Outputs,
        result: &T,
        text: impl FnOnce() -> String,
    ) -> Result<Vec<PathBuf>, OutputError> {
        if let Some(slot) = &self.fleet {
            return slot.capture(files, result);
        }
        files.commit_then(|_| self.print_result(result, text))
    }
}
