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

/// Stages a CSV of numeric columns with the given header cells (units in brackets) into `out`.
/// Numbers are written by `ryu` (shortest round-trip form), NaN as `NaN`.
pub fn write_columns_csv(
    out: &mut crate::io::atomic::OutputDir,
    name: &str,
    headers: &[String],
    columns: &[&[f64]],
) -> Result<std::path::PathBuf, crate::io::OutputError> {
    let rows = columns.iter().map(|c| c.len()).max().unwrap_or(0);
    out.write(name, |w| {
        let mut line = String::new();
        line.push_str(&headers.join(","));
        line.push('\n');
        w.write_all(line.as_bytes())?;
        let mut buf = ryu::Buffer::new();
        for k in 0..rows {
            line.clear();
            for (i, c) in columns.iter().enumerate() {
                if i > 0 {
                    line.push(',');
                }
                let v = c.get(k).copied().unwrap_or(f64::NAN);
                line.push_str(crate::io::csv_out::format_f64(&mut buf, v));
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    })
}

/// Reads a platform file (`None`: the built-in default platform, docs/design.md §2). A file that
/// cannot be read is a usage error naming it; a file that does not parse names the line and key.
pub fn read_platform_file(
    path: Option<&std::path::Path>,
) -> anyhow::Result<gyroaid_analysis::platform::PlatformFile> {
    use gyroaid_analysis::platform::PlatformFile;
    let Some(path) = path else {
        return Ok(PlatformFile::paper_default());
    };
    let text = std::fs::read_to_string(path).map_err(|e| {
        crate::io::exit::UsageError(format!(
            "cannot read the platform file {}: {e}",
            path.display()
        ))
    })?;
    Ok(PlatformFile::from_toml_str(&text, Some(path))?)
}
