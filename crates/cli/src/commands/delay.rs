//! `gyroaid delay`: the delay and gain of one or more columns of a log behind a reference
//! column, measured from the data — "one number for the total filter delay".
//!
//! At each frequency both signals are fitted with a sine of that frequency (least squares,
//! with offset and drift); the delay is the phase difference over `2πf` and the gain the
//! amplitude ratio, with standard errors from the spread over whole-cycle segments
//! ([`gyroaid_analysis::delay::delay_at`]). The cross-correlation delay (lag of the
//! correlation peak, sub-sample) is reported beside. `--auto` takes the frequency of the
//! reference's spectral peak, refined by maximizing the fitted sine's amplitude. The
//! measurement is [`gyroaid_analysis::delay::measure`].

use std::path::PathBuf;

use gyroaid_analysis::delay::{self, Frequencies, MeasureError, NamedSignal};

use super::Context;
use crate::export::results::DelayResult;
use crate::export::{csv, text};
use crate::io::Column;
use crate::io::exit::UsageError;
use crate::io::log::ColumnLogArgs;
use crate::io::output::Outputs;

/// Flags of `gyroaid delay`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log (CSV, `.gz`, or `-` for standard input).
    pub log: String,
    /// The reference column (the input of the system measured, e.g. the true rate or the raw
    /// gyro); an angular rate, deg/s when the header names no unit.
    #[arg(long, value_name = "COLUMN")]
    pub reference: String,
    /// The signal column(s) whose delay behind the reference is measured (e.g. a filter's
    /// output), comma-separated.
    #[arg(long, required = true, value_delimiter = ',', value_name = "COLUMN")]
    pub signal: Vec<String>,
    /// Frequencies to measure at, Hz, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "F1,F2,...",
        conflicts_with = "auto"
    )]
    pub freqs: Vec<f64>,
    /// Measure at the reference's dominant frequency, found from its spectrum (the default
    /// when no --freqs is given).
    #[arg(long)]
    pub auto: bool,
    /// Whole-cycle segments for the standard errors.
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub segments: usize,
    /// Largest lag searched by the cross-correlation, ms (default: just under half a period of
    /// the lowest frequency, at most 500 ms).
    #[arg(long, value_name = "MS")]
    pub max_lag_ms: Option<f64>,
    /// Output folder for delay.csv and results.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// How the log is read.
    #[command(flatten)]
    pub input: ColumnLogArgs,
}

/// Runs `gyroaid delay`: validate → read → measure ([`delay::measure`]) → export.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    if args.segments < 2 {
        return Err(UsageError(format!(
            "--segments must be at least 2, got {}",
            args.segments
        ))
        .into());
    }
    for &f in &args.freqs {
        if !(f.is_finite() && f > 0.0) {
            return Err(
                UsageError(format!("--freqs: {f} is not a positive frequency in Hz")).into(),
            );
        }
    }
    if let Some(l) = args.max_lag_ms
        && !(l.is_finite() && l > 0.0)
    {
        return Err(UsageError(format!("--max-lag-ms must be positive, got {l}")).into());
    }
    let mut names = vec![args.reference.clone()];
    names.extend(args.signal.iter().cloned());
    let progress = ctx.progress();
    let table = args
        .input
        .read_rates(&args.log, &names, progress.as_ref())?;
    drop(progress);
    let fs = table.sample_rate_hz;
    for c in &table.columns {
        if let Some(i) = c.values.iter().position(|v| !v.is_finite()) {
            return Err(UsageError(format!(
                "column {:?}: sample {i} (0-based) is not finite; the delay needs gap-free data (use --gaps keep instead of fill)",
                c.name
            ))
            .into());
        }
    }
    let frequencies = if args.freqs.is_empty() {
        Frequencies::Dominant
    } else {
        let nyquist = fs / 2.0;
        if let Some(f) = args.freqs.iter().find(|f| **f >= nyquist) {
            return Err(UsageError(format!(
                "--freqs: {f} Hz is not below the Nyquist frequency {nyquist} Hz"
            ))
            .into());
        }
        Frequencies::Given(args.freqs.clone())
    };
    fn signal(c: &Column) -> NamedSignal<'_> {
        NamedSignal {
            name: &c.name,
            values: &c.values,
        }
    }
    let signals: Vec<NamedSignal<'_>> = table.columns[1..].iter().map(signal).collect();
    let measured = delay::measure(
        signal(&table.columns[0]),
        &signals,
        fs,
        &frequencies,
        args.segments,
        args.max_lag_ms.map(|ms| ms / 1e3),
    )
    .map_err(|e| match e {
        MeasureError::NoDominantFrequency { .. } => UsageError(format!("{e}; give --freqs")),
        e => UsageError(e.to_string()),
    })?;
    let result = DelayResult::new(&table, measured);

    let mut files = Outputs::new();
    if let Some(dir) = &args.out {
        let out = files.folder(dir)?;
        csv::delay(out, &result)?;
        out.write_json("results.json", &result)?;
    }
    ctx.finish(files, &result, || text::delay(&result))?;
    Ok(())
}
