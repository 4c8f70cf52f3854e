//! The commented platform file: every key of [`super::keys`] in table order, with its comment;
//! unset keys commented out, so the file shows what else can be set.
//!
//! Values are read through the file's serde form, so a key is printed under the name serde
//! parses it by; a test holds the key table and the schema to the same names.

use std::fmt::Write as _;

use super::keys::{self, Table};
use super::model::Platform;
use super::schema::PlatformFile;

/// The lines that open every rendered file.
const PREAMBLE: &str = "# gyroaid platform file (TOML). Units are in the key names; see docs/platform-file.md.\n\
     # Unknown keys are errors. Densities are one-sided. Degrees, g and µg appear only here:\n\
     # the program converts to SI once. Commented-out keys show what else can be set.\n";

/// The column at which comments start.
const COMMENT_COLUMN: usize = 44;

impl Platform {
    /// Renders this platform as a commented TOML platform file.
    pub fn to_commented_toml(&self) -> String {
        render_commented(&self.to_file())
    }
}

/// Renders a platform file with a comment on every key (units and allowed values).
pub fn render_commented(f: &PlatformFile) -> String {
    // A file always serializes (every field is a string, a number, a boolean or a list of
    // them); an empty table would render every key commented out.
    let root = toml::Table::try_from(f).unwrap_or_default();
    let mut out = String::new();
    let _ = writeln!(out, "{PREAMBLE}");
    for table in keys::TABLES {
        if table.name.is_empty() {
            render_table(&mut out, table, &root);
            continue;
        }
        match root.get(table.name) {
            Some(toml::Value::Array(items)) if table.array => {
                for item in items.iter().filter_map(toml::Value::as_table) {
                    render_table(&mut out, table, item);
                }
            }
            Some(toml::Value::Table(t)) if !table.array => render_table(&mut out, table, t),
            _ if !table.array => render_table(&mut out, table, &toml::Table::new()),
            _ => {}
        }
    }
    out
}

/// One table: its comment and header (below the top level), then one line per key.
fn render_table(out: &mut String, table: &Table, values: &toml::Table) {
    if !table.name.is_empty() {
        let _ = writeln!(out, "\n# {}\n{}", table.comment, table.header());
    }
    for key in table.keys {
        match values.get(key.name) {
            Some(v) => {
                let entry = format!("{} = {}", key.name, value(v));
                let _ = writeln!(out, "{entry:<COMMENT_COLUMN$} # {}", key.comment);
            }
            None if table.show_unset => {
                let entry = format!("# {} =", key.name);
                let _ = writeln!(out, "{entry:<COMMENT_COLUMN$} # {}", key.comment);
            }
            None => {}
        }
    }
}

/// A value as TOML writes it, floats always with a fraction or an exponent.
fn value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => quoted(s),
        toml::Value::Float(x) => num(*x),
        toml::Value::Array(items) => {
            let items: Vec<String> = items.iter().map(value).collect();
            format!("[{}]", items.join(", "))
        }
        other => other.to_string(),
    }
}

fn num(v: f64) -> String {
    let s = format!("{v:?}");
    // TOML floats need a fraction or exponent; Debug gives "800.0", "1e-5", "0.005".
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn quoted(s: &str) -> String {
    // TOML basic strings share JSON's escapes for the characters that matter here.
    let mut out = String::from("\"");
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
