//! The subcommands: each takes its parsed flags and a [`Context`], does its work through the
//! library crates, and renders one result model as text, JSON, CSV and HTML.

pub mod array_eval;
pub mod calibrate;
pub mod delay;
pub mod filter;
pub mod noise;
pub mod platform;
pub mod reproduce;
pub mod response;
pub mod simulate;
pub mod stabilize;
pub mod tune;

use std::io::Write;

use gyroaid_analysis::progress::{NoProgress, Progress};

use crate::io::progress::TerminalProgress;

/// What every command gets besides its own flags.
#[derive(Debug, Clone)]
pub struct Context {
    /// `--json`: results as JSON on standard output.
    pub json: bool,
    /// `--quiet`: nothing on standard error but errors.
    pub quiet: bool,
    /// The command line, for reports.
    pub command_line: Vec<String>,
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
        if !self.quiet {
            let _ = writeln!(std::io::stderr(), "{text}");
        }
    }
}
