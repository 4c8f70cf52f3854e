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
use crate::fleet::{self, FleetArgs, Kind};
use crate::io::exit::UsageError;
use crate::io::log::ColumnLogArgs;
use crate::io::output::Outputs;
use crate::io::{Column, Table, TimeAxis};

/// Flags of `gyroaid delay`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The log (CSV, `.gz`, ULog, blackbox, or `-` for standard input), or a folder or glob
    /// of logs.
    pub log: String,
    /// Several logs at once.
    #[command(flatten)]
    pub fleet: FleetArgs,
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
    if let Some(plan) = fleet::plan(&args.log, &args.fleet, ctx)? {
        let out = fleet::required("--out", args.out.as_deref())?;
        return plan.run(ctx, Kind::Delay, out, |log, dir, ctx| {
            let one = Args {
                log: log.into(),
                fleet: FleetArgs::default(),
                out: Some(dir.into()),
                ..args.clone()
            };
            run(&one, ctx)
        });
    }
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
    let mut table = args
        .input
        .read_rates_with(&args.log, &names, true, 1, progress.as_ref())?;
    drop(progress);
    let fs = table.sample_rate_hz;
    if let Some(note) = keep_longest_finite_run(&mut table)? {
        ctx.say(&note);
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

/// Missing samples (NaN, as `--gaps fill` or a filter's output leaves them) break the sine
/// fits and the correlation, and filling them would invent data, so the measurement runs on
/// the longest stretch in which every column is finite. Returns a note when samples were left
/// out; an error when no stretch is long enough to measure.
fn keep_longest_finite_run(table: &mut Table) -> anyhow::Result<Option<String>> {
    let n = table.len();
    let finite = |i: usize| table.columns.iter().all(|c| c.values[i].is_finite());
    let (mut best, mut start) = ((0, 0), None);
    for i in 0..=n {
        match (i < n && finite(i), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                if i - s > best.1 - best.0 {
                    best = (s, i);
                }
                start = None;
            }
            _ => {}
        }
    }
    let (a, b) = best;
    if b - a == n {
        return Ok(None);
    }
    if b - a < 16 {
        return Err(UsageError(format!(
            "{}: no stretch of 16 samples without missing (NaN) values in every column; the delay needs continuous data",
            table.source
        ))
        .into());
    }
    let times = table.times_s();
    let t0 = times.first().copied().unwrap_or(0.0);
    let note = format!(
        "note: {} of {n} samples are missing or lie outside the longest stretch without missing samples; the delay is measured on samples {}..{} ({:.3} s to {:.3} s)",
        n - (b - a),
        a + 1,
        b,
        times[a] - t0,
        times[b - 1] - t0
    );
    for c in &mut table.columns {
        c.values = c.values[a..b].to_vec();
    }
    table.time = match &table.time {
        TimeAxis::Stamps(t) => TimeAxis::Stamps(t[a..b].to_vec()),
        TimeAxis::Uniform { rate_hz, .. } => TimeAxis::Uniform {
            rate_hz: *rate_hz,
            samples: b - a,
        },
    };
    Ok(Some(note))
}
