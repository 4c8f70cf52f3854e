//! JSON output: results as pretty JSON whose keys carry their units.
//!
//! Conventions for every command's `--json` (documented in `docs/cli.md`, "Output"):
//! - keys are `snake_case` and end in their unit as in the code (`noise_density_deg_s_rt_hz`,
//!   `delay_s`, `sample_rate_hz`); build them with [`key`] when they are made at run time;
//! - numbers are plain JSON numbers, shortest round-trip form; a NaN or infinite value is
//!   written as `null` (JSON has no such numbers; serde_json's behaviour);
//! - output is pretty-printed with two-space indents and ends in a newline.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::atomic::OutputDir;
use super::error::OutputError;
use super::units::Unit;

/// A key with its unit: `key("rate", Unit::DegPerSecond)` is `rate_deg_s`; plain numbers
/// ([`Unit::One`]) keep the bare name.
pub fn key(name: &str, unit: Unit) -> String {
    match unit {
        Unit::One => name.to_string(),
        unit => format!("{name}_{}", unit.key_suffix()),
    }
}

/// Pretty JSON text with a final newline.
pub fn to_pretty_string<T: Serialize + ?Sized>(value: &T) -> Result<String, OutputError> {
    let mut text = serde_json::to_string_pretty(value).map_err(|cause| OutputError::Json {
        path: PathBuf::from("<json>"),
        cause,
    })?;
    text.push('\n');
    Ok(text)
}

/// Prints pretty JSON to standard output (for `--json`).
pub fn print_json<T: Serialize + ?Sized>(value: &T) -> Result<(), OutputError> {
    super::output::print_text(&to_pretty_string(value)?)
}

impl OutputDir {
    /// Stages `value` as pretty JSON (see the module docs).
    pub fn write_json<T: Serialize + ?Sized>(
        &mut self,
        name: &str,
        value: &T,
    ) -> Result<PathBuf, OutputError> {
        let text = to_pretty_string(value)?;
        self.write(name, |w| w.write_all(text.as_bytes()))
    }
}

/// Writes pretty JSON to a file atomically.
pub fn write_json_file<T: Serialize + ?Sized>(
    path: impl AsRef<Path>,
    value: &T,
) -> Result<PathBuf, OutputError> {
    let text = to_pretty_string(value)?;
    super::atomic::write_bytes_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_carry_units() {
        assert_eq!(key("rate", Unit::DegPerSecond), "rate_deg_s");
        assert_eq!(key("acc", Unit::MeterPerSecond2), "acc_m_s2");
        assert_eq!(key("count", Unit::One), "count");
    }

    #[test]
    fn non_finite_numbers_become_null_and_text_ends_in_newline() {
        #[derive(Serialize)]
        struct R {
            delay_s: f64,
            gain: f64,
        }
        let text = to_pretty_string(&R {
            delay_s: 0.003,
            gain: f64::NAN,
        })
        .unwrap();
        assert_eq!(text, "{\n  \"delay_s\": 0.003,\n  \"gain\": null\n}\n");
    }
}
