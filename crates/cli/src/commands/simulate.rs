//! `gyroaid simulate`: a platform file and a motion → a log in the conventions of docs/design.md §4.
//!
//! The log holds `t[s]`, every gyro (`gyro_x[deg/s]`), every accelerometer (`acc_1[m/s^2]`), the
//! true rate and angular acceleration about each platform axis (`rate_true_x[deg/s]`,
//! `alpha_true_x[deg/s^2]`) and, with `--accel-truth`, each accelerometer's noise-free reading
//! (`acc_true_1[m/s^2]`). It is written atomically (`-` writes to standard output, a name ending
//! in `.gz` is gzip-compressed), so `gyroaid filter` and `gyroaid tune` read it back as is.
//!
//! This module also holds the two helpers the other working commands share: loading a platform
//! ([`load_platform`]) and staging output files in several folders as one transaction
//! ([`OutputFiles`]).

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use gyroaid_analysis::platform::Platform;
use gyroaid_analysis::sim::motion::{Motion, MotionFile, Tone, Waveform};
use gyroaid_analysis::sim::{self, SimOptions};
use gyroaid_core::Axis;
use gyroaid_core::units::RAD_PER_DEG;
use serde::Serialize;

use super::Context;
use crate::io::OutputError;
use crate::io::atomic::OutputDir;
use crate::io::exit::UsageError;

/// Flags of `gyroaid simulate`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("motion_source").args(["motion", "static_", "sine"])))]
pub struct Args {
    /// A platform file (TOML, see `gyroaid platform`); default: the built-in platform of
    /// docs/design.md §2.
    #[arg(long, value_name = "FILE")]
    pub platform: Option<PathBuf>,
    /// A motion file (TOML: `[rate.x]`, `[translation.z]`, `[gravity]` tables; see docs/cli.md).
    #[arg(long, value_name = "FILE")]
    pub motion: Option<PathBuf>,
    /// The platform at rest, level, in gravity (the default motion).
    #[arg(long = "static")]
    pub static_: bool,
    /// A sine of the body rate, `AXIS:AMPLITUDE_DEG_S:FREQUENCY_HZ` (e.g. `x:2:15`); repeat for
    /// more axes or for a sum of sines on one axis.
    #[arg(long, value_name = "AXIS:AMP_DEG_S:FREQ_HZ")]
    pub sine: Vec<String>,
    /// Length of the record, s (`round(duration · fs)` samples).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: f64,
    /// Seed of every random stream (same seed, same bits on every machine).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also write each accelerometer's noise-free reading (`acc_true_<n>[m/s^2]`).
    #[arg(long)]
    pub accel_truth: bool,
    /// Output CSV (`-` for standard output; a name ending in `.gz` is gzip-compressed).
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
}

/// What `simulate` did (the `--json` output).
#[derive(Debug, Clone, Serialize)]
pub struct SimulateResult {
    /// The platform's name.
    pub platform: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Rows written.
    pub samples: usize,
    /// Duration from the first to the last sample, s.
    pub duration_s: f64,
    /// Seed used.
    pub seed: u64,
    /// The motion, in words.
    pub motion: String,
    /// The header cells written, in order.
    pub columns: Vec<String>,
    /// The file written (`-` for standard output).
    pub out: String,
    /// Whether the output is gzip-compressed.
    pub gzip: bool,
}

/// Reads and validates a platform file, or returns the built-in default platform.
pub fn load_platform(path: Option<&Path>) -> anyhow::Result<Platform> {
    let file = super::read_platform_file(path)?;
    let platform = Platform::from_file(&file).with_context(|| match path {
        Some(p) => format!("platform file {}", p.display()),
        None => "the built-in platform".to_string(),
    })?;
    Ok(platform)
}

/// Parses `AXIS:AMPLITUDE_DEG_S:FREQUENCY_HZ`.
fn parse_sine(spec: &str) -> Result<(Axis, Tone), UsageError> {
    let bad = |why: &str| {
        UsageError(format!(
            "--sine {spec:?}: {why}; expected AXIS:AMPLITUDE_DEG_S:FREQUENCY_HZ, e.g. x:2:15"
        ))
    };
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    let [axis, amp, freq] = parts.as_slice() else {
        return Err(bad("three fields separated by ':' are needed"));
    };
    let axis = match axis.to_ascii_lowercase().as_str() {
        "x" => Axis::X,
        "y" => Axis::Y,
        "z" => Axis::Z,
        _ => return Err(bad("the axis must be x, y or z")),
    };
    let amplitude_deg_s: f64 = amp
        .parse()
        .ok()
        .filter(|a: &f64| a.is_finite())
        .ok_or_else(|| bad("the amplitude is not a finite number"))?;
    let frequency_hz: f64 = freq
        .parse()
        .ok()
        .filter(|f: &f64| f.is_finite() && *f > 0.0)
        .ok_or_else(|| bad("the frequency must be a positive number"))?;
    Ok((
        axis,
        Tone {
            amplitude: amplitude_deg_s * RAD_PER_DEG,
            frequency_hz,
            phase_rad: 0.0,
        },
    ))
}

/// The motion the flags ask for, and a description of it.
fn motion_from_args(args: &Args) -> anyhow::Result<(Motion, String)> {
    if let Some(path) = &args.motion {
        let text = std::fs::read_to_string(path).map_err(|e| {
            UsageError(format!(
                "cannot read the motion file {}: {e}",
                path.display()
            ))
        })?;
        let motion = MotionFile::from_toml_str(&text)
            .and_then(|f| f.to_motion())
            .with_context(|| format!("{}", path.display()))?;
        return Ok((motion, format!("motion file {}", path.display())));
    }
    if args.sine.is_empty() {
        return Ok((Motion::stationary(), "static (level, at rest)".into()));
    }
    let mut motion = Motion::stationary();
    let mut words = Vec::new();
    for spec in &args.sine {
        let (axis, tone) = parse_sine(spec)?;
        words.push(format!(
            "{} °/s at {} Hz about {axis}",
            tone.amplitude / RAD_PER_DEG,
            tone.frequency_hz
        ));
        let w = &mut motion.rate_rad_s[axis.index()];
        match w {
            Waveform::MultiSine { tones, .. } => tones.push(tone),
            _ => {
                *w = Waveform::MultiSine {
                    tones: vec![tone],
                    offset: 0.0,
                }
            }
        }
    }
    motion.validate()?;
    Ok((motion, format!("sine rate: {}", words.join(", "))))
}

/// Runs the simulation and writes the log.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let to_stdout = args.out.as_os_str() == "-";
    if to_stdout && ctx.json {
        return Err(UsageError(
            "--json prints the summary on standard output, so --out - cannot write the log there too; name a file"
                .into(),
        )
        .into());
    }
    if !(args.duration.is_finite() && args.duration > 0.0) {
        return Err(UsageError(format!(
            "--duration must be a positive number of seconds, got {}",
            args.duration
        ))
        .into());
    }
    let platform = load_platform(args.platform.as_deref())?;
    let (motion, motion_words) = motion_from_args(args)?;
    let options = SimOptions {
        duration_s: args.duration,
        seed: args.seed,
        accel_truth: args.accel_truth,
    };
    let progress = ctx.progress();
    let output = sim::simulate(&platform, &motion, &options, progress.as_ref())
        .context("simulating the platform")?;
    drop(progress);

    let columns = output.columns();
    let headers: Vec<String> = columns.iter().map(|c| c.header()).collect();
    let n = output.len();
    let gzip = is_gzip(&args.out);
    let write = |w: &mut dyn Write| -> std::io::Result<()> {
        let mut buf = ryu::Buffer::new();
        let mut line = String::with_capacity(24 * columns.len());
        line.push_str(&headers.join(","));
        line.push('\n');
        w.write_all(line.as_bytes())?;
        for k in 0..n {
            line.clear();
            for (i, c) in columns.iter().enumerate() {
                if i > 0 {
                    line.push(',');
                }
                line.push_str(crate::io::csv_out::format_f64(&mut buf, c.value(k)));
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    };
    if to_stdout {
        let stdout = std::io::stdout();
        let mut lock = std::io::BufWriter::with_capacity(1 << 20, stdout.lock());
        write_maybe_gzip(&mut lock, gzip, write)
            .and_then(|_| lock.flush())
            .map_err(|cause| OutputError::Io {
                path: PathBuf::from("<stdout>"),
                action: "write",
                cause,
            })?;
    } else {
        let mut files = OutputFiles::new();
        files.write(&args.out, |w| write_maybe_gzip(w, gzip, write))?;
        files.commit()?;
    }

    let result = SimulateResult {
        platform: platform.name.clone(),
        sample_rate_hz: platform.sample_rate_hz,
        samples: n,
        duration_s: n.saturating_sub(1) as f64 / platform.sample_rate_hz,
        seed: args.seed,
        motion: motion_words,
        columns: headers,
        out: args.out.display().to_string(),
        gzip,
    };
    if ctx.json {
        crate::io::json::print_json(&result)?;
    }
    if !to_stdout {
        ctx.say(&format!(
            "wrote {} rows ({} s at {} Hz, {}) of platform `{}` to {}",
            result.samples,
            args.duration,
            result.sample_rate_hz,
            result.motion,
            result.platform,
            args.out.display()
        ));
    }
    Ok(())
}

/// Whether a path names a gzip file (`.gz`).
pub(crate) fn is_gzip(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
}

/// Runs `write` on `w`, through a gzip encoder when `gzip`.
pub(crate) fn write_maybe_gzip(
    w: &mut dyn Write,
    gzip: bool,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    if gzip {
        let mut enc = flate2::write::GzEncoder::new(w, flate2::Compression::fast());
        write(&mut enc)?;
        enc.finish()?.flush()
    } else {
        write(w)
    }
}

/// Output files in any folders, written as one transaction: each file is staged in its
/// folder's [`OutputDir`] and nothing appears until [`OutputFiles::commit`]; dropped without a
/// commit (an error), every staged file and every folder it created are removed.
///
/// Files in one folder are renamed together (all or nothing, see [`OutputDir::commit`]);
/// folders are committed one after the other, so only a rename failing in a second folder,
/// after the first was committed, could leave part of the outputs.
#[derive(Debug, Default)]
pub(crate) struct OutputFiles {
    dirs: Vec<OutputDir>,
}

impl OutputFiles {
    pub(crate) fn new() -> Self {
        Self::default()
    }

    /// Stages `path` written by `write`.
    pub(crate) fn write(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| OutputError::BadName {
                name: path.display().to_string(),
            })?
            .to_string();
        let parent = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let index = match self.dirs.iter().position(|d| d.path() == parent) {
            Some(i) => i,
            None => {
                self.dirs.push(OutputDir::begin(&parent)?);
                self.dirs.len() - 1
            }
        };
        self.dirs[index].write(&name, write)
    }

    /// Renames every staged file into place.
    pub(crate) fn commit(self) -> Result<Vec<PathBuf>, OutputError> {
        let mut placed = Vec::new();
        for d in self.dirs {
            placed.extend(d.commit()?);
        }
        Ok(placed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sine_specs_parse_and_refuse() {
        let (axis, tone) = parse_sine("y:2:15").unwrap();
        assert_eq!(axis, Axis::Y);
        assert!((tone.amplitude - 2.0 * RAD_PER_DEG).abs() < 1e-15);
        assert_eq!(tone.frequency_hz, 15.0);
        for bad in ["x:2", "w:1:1", "x:a:1", "x:1:0", "x:1:-3", "x:1:2:3"] {
            assert!(parse_sine(bad).is_err(), "{bad}");
        }
    }
}
