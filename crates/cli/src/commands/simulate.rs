//! `gyroaid simulate`: a platform file and a motion → a log in the conventions of docs/design.md §4.
//!
//! The log holds `t[s]`, every gyro (`gyro_x[deg/s]`), every accelerometer (`acc_1[m/s^2]`), the
//! true rate and angular acceleration about each platform axis (`rate_true_x[deg/s]`,
//! `alpha_true_x[deg/s^2]`) and, with `--accel-truth`, each accelerometer's noise-free reading
//! (`acc_true_1[m/s^2]`). It is written atomically (`-` writes to standard output, a name ending
//! in `.gz` is gzip-compressed), so `gyroaid filter` and `gyroaid tune` read it back as is.

use std::path::PathBuf;

use anyhow::Context as _;
use gyroaid_analysis::sim::motion::{Motion, MotionFile, Tone, Waveform};
use gyroaid_analysis::sim::{self, ColumnData, SimOptions, SimOutput, Simulation};
use gyroaid_core::Axis;
use gyroaid_core::units::RAD_PER_DEG;

use super::Context;
use crate::export::csv;
use crate::export::results::SimulateResult;
use crate::io::columnar_out::TableFormat;
use crate::io::exit::UsageError;
use crate::io::output::{Outputs, is_gzip, is_stdout};
use crate::io::platform::load_platform;
use crate::io::sink::RunError;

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
        crate::io::target::note_input(path);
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

/// Samples simulated and written per block: the memory of a run whatever its duration (a
/// random motion excepted, [`sim::Simulation`]); the columnar sinks' block, so that a table
/// gets the batches it got when it was written whole.
const BLOCK_SAMPLES: usize = crate::io::columnar_out::BLOCK_ROWS;

/// Runs the simulation and writes the log block by block: validate → [`sim::Simulation`] →
/// export. The blocks give the file [`sim::simulate`] and [`csv::simulated_log`] give for the
/// whole record, byte for byte.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let to_stdout = is_stdout(&args.out);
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
    let platform = load_platform(args.platform.as_deref())?.platform;
    let samples = (args.duration * platform.sample_rate_hz).round();
    if samples > sim::MAX_SAMPLES as f64 {
        return Err(UsageError(format!(
            "--duration {} s is {samples} samples at {} Hz; at most {} samples (2³¹) are simulated in one run: simulate shorter records",
            args.duration,
            platform.sample_rate_hz,
            sim::MAX_SAMPLES
        ))
        .into());
    }
    let (motion, motion_words) = motion_from_args(args)?;
    let options = SimOptions {
        duration_s: args.duration,
        seed: args.seed,
        accel_truth: args.accel_truth,
    };
    let mut simulation =
        Simulation::new(&platform, &motion, &options).context("simulating the platform")?;
    let n = simulation.len();
    let progress = ctx.progress();
    if to_stdout {
        // Standard output cannot take back a record refused late: a first pass checks it.
        let mut check = Simulation::new(&platform, &motion, &options)?;
        progress.start(n as u64, "checking the samples");
        while check.remaining() > 0 {
            check_finite(
                &check.next_block(BLOCK_SAMPLES, progress.as_ref()),
                platform.sample_rate_hz,
            )?;
        }
        progress.finish();
    }
    progress.start(n as u64, "simulating");
    let mut columns = Vec::new();
    let mut failure = RunError::default();
    // The next block, refused when a sample is not finite.
    let mut next_block = || -> anyhow::Result<Option<SimOutput>> {
        if simulation.remaining() == 0 {
            return Ok(None);
        }
        let block = simulation.next_block(BLOCK_SAMPLES, progress.as_ref());
        check_finite(&block, platform.sample_rate_hz)?;
        if columns.is_empty() {
            columns = block.columns().iter().map(|c| c.header()).collect();
        }
        Ok(Some(block))
    };
    let mut files = Outputs::new();
    let written = match TableFormat::of(&args.out) {
        Some(format) => files.write_table(&args.out, format, |sink| {
            while let Some(block) = failure.pass(&args.out, next_block())? {
                csv::simulated_log_table(sink, &block)?;
            }
            Ok(())
        }),
        None => files.write_data(&args.out, |w| {
            let mut first = true;
            while let Some(block) = failure
                .pass(&args.out, next_block())
                .map_err(std::io::Error::other)?
            {
                if std::mem::take(&mut first) {
                    csv::simulated_log_header(w, &block)?;
                }
                csv::simulated_log_rows(w, &block)?;
            }
            Ok(())
        }),
    };
    failure.outcome(written)?;
    progress.finish();
    drop(progress);

    let result = SimulateResult {
        platform: platform.name.clone(),
        sample_rate_hz: platform.sample_rate_hz,
        samples: n,
        duration_s: n.saturating_sub(1) as f64 / platform.sample_rate_hz,
        seed: args.seed,
        motion: motion_words,
        columns,
        out: args.out.display().to_string(),
        gzip: is_gzip(&args.out),
    };
    files.commit_then(|_| {
        if ctx.json {
            crate::io::json::print_json(&result)
        } else {
            Ok(())
        }
    })?;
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

/// Refuses a block with a sample that is not finite: a motion too large for f64
/// (`--sine x:1e308:1`) gives infinite or NaN samples, which are not written.
fn check_finite(block: &SimOutput, sample_rate_hz: f64) -> Result<(), UsageError> {
    for c in block.columns() {
        let ColumnData::Samples(values) = c.data else {
            continue;
        };
        if let Some(i) = values.iter().position(|v| !(v * c.scale).is_finite()) {
            let i = block.first_sample + i;
            return Err(UsageError(format!(
                "the simulated column {} is not finite at sample {i} (t = {} s): the motion is too large for the arithmetic; use smaller amplitudes",
                c.header(),
                i as f64 / sample_rate_hz
            )));
        }
    }
    Ok(())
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
