//! The platform file a command runs on: read, parsed and validated in one place, and matched
//! to the sample rate of the log it meets.

use std::path::Path;

use anyhow::Context as _;
use gyroaid_analysis::platform::{Platform, PlatformFile};

use super::exit::UsageError;

/// A platform file as written and the validated platform it describes.
#[derive(Debug, Clone)]
pub struct LoadedPlatform {
    /// The file as written (what `calibrate` fills in, what `reproduce` records).
    pub file: PlatformFile,
    /// The validated platform, SI units.
    pub platform: Platform,
}

/// Reads, parses and validates a platform file; `None` is the built-in default platform
/// (docs/platform-file.md). A file that cannot be read is a usage error naming it; a file that
/// does not parse names the line and key; a value out of range names the file and the key.
pub fn load_platform(path: Option<&Path>) -> anyhow::Result<LoadedPlatform> {
    let file = match path {
        None => PlatformFile::paper_default(),
        Some(path) => {
            super::target::note_input(path);
            let text = std::fs::read_to_string(path).map_err(|e| {
                UsageError(format!(
                    "cannot read the platform file {}: {e}",
                    path.display()
                ))
            })?;
            PlatformFile::from_toml_str(&text, Some(path))?
        }
    };
    let platform = Platform::from_file(&file).with_context(|| match path {
        Some(p) => format!("platform file {}", p.display()),
        None => "the built-in platform".to_string(),
    })?;
    Ok(LoadedPlatform { file, platform })
}

/// [`load_platform`] of a file that must be given (`calibrate`, `array-eval`).
pub fn load_platform_file(path: &Path) -> anyhow::Result<LoadedPlatform> {
    load_platform(Some(path))
}

/// The platform at the log's sample rate: the specs' `R` (white to Nyquist) and the filters
/// depend on the rate, and the log's is what the samples have. A note when they differ by
/// more than 1 %.
pub fn platform_at_rate(platform: &Platform, sample_rate_hz: f64) -> (Platform, Option<String>) {
    let mut p = platform.clone();
    let note = ((sample_rate_hz / platform.sample_rate_hz - 1.0).abs() > 0.01).then(|| {
        format!(
            "the log is sampled at {} Hz and the platform file says {} Hz; the log's rate is used",
            seven_digits(sample_rate_hz),
            platform.sample_rate_hz
        )
    });
    p.sample_rate_hz = sample_rate_hz;
    (p, note)
}

/// `x` rounded to 7 significant digits (a measured rate printed without its float noise).
fn seven_digits(x: f64) -> f64 {
    format!("{x:.6e}").parse().unwrap_or(x)
}
