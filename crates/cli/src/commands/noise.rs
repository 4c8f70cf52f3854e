//! `gyroaid noise`: the noise of chosen rate columns of a log — Welch PSD, noise levels, Allan
//! deviation with confidence intervals, the IEEE Std 952 terms (slope-line readings and the
//! weighted fit) and the Kalman filter's `R` that follows.
//!
//! The analysis is [`gyroaid_analysis::column_noise`]; its one result model
//! ([`NoiseResult`]) is rendered as the terminal table, `--json`, `results.json`, `psd.csv`,
//! `adev.csv` and the report. Files go into `--out` as one transaction: a failed run leaves
//! nothing behind.

use std::path::PathBuf;

use gyroaid_analysis::allan::{AllanKind, DataKind, TauSpec};
use gyroaid_analysis::column_noise::{
    self, ColumnNoiseError, NamedRecord, NoiseConfig, Stage, default_nperseg,
};
use gyroaid_analysis::psd::{Average, Detrend, Scaling, WelchConfig, Window};

use super::Context;
use crate::export::results::NoiseResult;
use crate::export::{csv, html, text};
use crate::fleet::{self, FleetArgs, Kind};
use crate::io::Table;
use crate::io::exit::UsageError;
use crate::io::log::ColumnLogArgs;
use crate::io::output::Outputs;
use crate::io::units::Quantity;

/// An estimator of the Allan family (Stable32's and allantools' names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum KindArg {
    /// Non-overlapping Allan deviation.
    Adev,
    /// Overlapping Allan deviation (the IEEE-952 terms always come from it).
    Oadev,
    /// Modified Allan deviation.
    Mdev,
    /// Time deviation τ·MDEV/√3, in the phase unit (° for rate data, s otherwise).
    Tdev,
    /// Non-overlapping Hadamard deviation.
    Hdev,
    /// Overlapping Hadamard deviation (blind to a rate ramp).
    Ohdev,
    /// Total deviation.
    Totdev,
    /// Modified total deviation.
    Mtotdev,
    /// Time total deviation, in the phase unit.
    Ttotdev,
    /// Hadamard total deviation.
    Htotdev,
    /// Theo1 (τ = 0.75·m·τ0, even m).
    Theo1,
    /// TheoBR: Theo1 with its bias removed against the record's Allan variance.
    Theobr,
    /// TheoH: OADEV below 20 % of the record length, TheoBR above.
    Theoh,
    /// RMS time-interval error, in the phase unit.
    #[value(alias = "tierms")]
    Tie,
    /// Maximum time-interval error, in the phase unit.
    Mtie,
}

impl From<KindArg> for AllanKind {
    fn from(k: KindArg) -> AllanKind {
        match k {
            KindArg::Adev => AllanKind::Allan,
            KindArg::Oadev => AllanKind::Overlapping,
            KindArg::Mdev => AllanKind::Modified,
            KindArg::Tdev => AllanKind::Time,
            KindArg::Hdev => AllanKind::Hadamard,
            KindArg::Ohdev => AllanKind::OverlappingHadamard,
            KindArg::Totdev => AllanKind::Total,
            KindArg::Mtotdev => AllanKind::ModifiedTotal,
            KindArg::Ttotdev => AllanKind::TimeTotal,
            KindArg::Htotdev => AllanKind::HadamardTotal,
            KindArg::Theo1 => AllanKind::Theo1,
            KindArg::Theobr => AllanKind::TheoBr,
            KindArg::Theoh => AllanKind::TheoH,
            KindArg::Tie => AllanKind::TieRms,
            KindArg::Mtie => AllanKind::Mtie,
        }
    }
}

/// What the columns hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DataArg {
    /// An angular rate (a gyro; deg/s when the header names no unit), one sample per τ0.
    Rate,
    /// Fractional frequency (dimensionless), one sample per τ0.
    Frequency,
    /// Phase: time error in s (or the header's time unit), one value per τ0.
    Phase,
}

impl From<DataArg> for DataKind {
    fn from(d: DataArg) -> DataKind {
        match d {
            DataArg::Rate => DataKind::Rate,
            DataArg::Frequency => DataKind::Frequency,
            DataArg::Phase => DataKind::Phase,
        }
    }
}

/// The Welch window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WindowArg {
    /// Periodic Hann (default, as scipy).
    Hann,
    /// Hamming.
    Hamming,
    /// Blackman.
    Blackman,
    /// Flat-top (amplitude-accurate peaks).
    Flattop,
    /// Bartlett (triangular).
    Bartlett,
    /// Rectangular.
    Boxcar,
}

/// Per-segment detrend of the Welch estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DetrendArg {
    /// Nothing removed.
    None,
    /// The segment mean (default, as scipy).
    Constant,
    /// The least-squares line.
    Linear,
}

/// How the Welch segments are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AverageArg {
    /// Mean (default, as scipy).
    Mean,
    /// Median, bias-corrected (robust to bursts).
    Median,
}

/// Flags of `gyroaid noise`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The log (CSV, `.gz`, ULog, blackbox, or `-` for standard input), or a folder or glob
    /// of logs.
    pub log: String,
    /// Several logs at once.
    #[command(flatten)]
    pub fleet: FleetArgs,
    /// Columns to analyse, comma-separated (`gyro_x,gyro_y` or `gyro_x[rad/s]`; rate data is
    /// deg/s when the header names no unit; `1` for the first column of a file without header).
    #[arg(long, required = true, value_delimiter = ',', value_name = "COLUMNS")]
    pub columns: Vec<String>,
    /// Output folder for psd.csv (rate data), adev.csv (the first --kind), KIND.csv (each
    /// further kind) and results.json.
    #[arg(long, default_value = "gyroaid-out/noise", value_name = "DIR")]
    pub out: PathBuf,
    /// Also write an HTML report (PSD, Allan deviation with the terms, tables) to this file.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
    /// Welch segment length, samples (default: the largest power of two up to 16384 that
    /// gives at least 8 segments).
    #[arg(long, value_name = "N")]
    pub nperseg: Option<usize>,
    /// Welch overlap, samples (default nperseg/2).
    #[arg(long, value_name = "N")]
    pub noverlap: Option<usize>,
    /// Welch window.
    #[arg(long, value_enum, default_value_t = WindowArg::Hann)]
    pub window: WindowArg,
    /// Per-segment detrend.
    #[arg(long, value_enum, default_value_t = DetrendArg::Constant)]
    pub detrend: DetrendArg,
    /// Mean or median of the segment periodograms.
    #[arg(long, value_enum, default_value_t = AverageArg::Mean)]
    pub average: AverageArg,
    /// Band for the mean noise density, `LO:HI` in Hz (default: 5 % to 25 % of the sample
    /// rate).
    #[arg(long, value_name = "LO:HI")]
    pub band: Option<String>,
    /// Averaging times: `octave`, `decade`, `N-per-decade` (e.g. `10-per-decade`), `all`, or a
    /// comma-separated list of τ in seconds.
    #[arg(long, default_value = "octave", value_name = "SET")]
    pub taus: String,
    /// The estimators, comma-separated (e.g. `oadev,mdev,tdev`); the first goes to adev.csv.
    #[arg(long, value_enum, value_delimiter = ',', default_value = "oadev")]
    pub kind: Vec<KindArg>,
    /// What the columns hold: an angular rate (a gyro, with the IEEE-952 terms), fractional
    /// frequency, or phase (time error, s); NIST SP 1065 / Stable32 conventions.
    #[arg(long, value_enum, default_value_t = DataArg::Rate)]
    pub data: DataArg,
    #[command(flatten)]
    /// How the log is read.
    pub input: ColumnLogArgs,
}

/// Runs `gyroaid noise`: read → check the settings against the record → analyse
/// ([`column_noise::analyse`]) → export.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    if let Some(plan) = fleet::plan(&args.log, &args.fleet, ctx)? {
        return plan.run(ctx, Kind::Noise, &args.out, |log, dir, ctx| {
            let one = Args {
                log: log.into(),
                fleet: FleetArgs::default(),
                out: dir.into(),
                report: fleet::in_folder(dir, args.report.as_deref()),
                ..args.clone()
            };
            run(&one, ctx)
        });
    }
    let band = args.band.as_deref().map(parse_band).transpose()?;
    let taus = parse_taus(&args.taus)?;
    let progress = ctx.progress();
    let data = DataKind::from(args.data);
    let quantity = match data {
        DataKind::Rate => Quantity::AngularRate,
        _ => Quantity::Any,
    };
    let table = args.input.read_columns(
        &args.log,
        &args.columns,
        quantity,
        true,
        0,
        progress.as_ref(),
    )?;
    let config = config(args, &table, band, taus)?;
    let records: Vec<NamedRecord<'_>> = table
        .columns
        .iter()
        .map(|c| NamedRecord {
            column: &c.name,
            header: &c.header,
            values: &c.values,
        })
        .collect();
    let analysis =
        column_noise::analyse(&records, table.sample_rate_hz, &config, progress.as_ref())
            .map_err(column_error)?;
    drop(progress);
    let result = NoiseResult::new(&table, analysis);

    let mut files = Outputs::new();
    let out = files.folder(&args.out)?;
    if data == DataKind::Rate {
        csv::noise_psd(out, &result)?;
    }
    csv::noise_deviations(out, &result)?;
    out.write_json("results.json", &result)?;
    if let Some(path) = &args.report {
        let html = html::noise(&result, &ctx.command_line).render();
        files.write_bytes(path, html.as_bytes())?;
    }
    for c in &result.columns {
        for w in &c.warnings {
            ctx.say(&format!("warning: column {:?}: {w}", c.column));
        }
    }
    let written = ctx.finish(files, &result, || text::noise(&result))?;
    ctx.say(&format!(
        "wrote {} files into {}{}",
        written.len() - usize::from(args.report.is_some()),
        args.out.display(),
        args.report
            .as_ref()
            .map(|r| format!(", report {}", r.display()))
            .unwrap_or_default()
    ));
    Ok(())
}

/// The analysis settings the flags ask for, checked against the record (band below Nyquist,
/// segment no longer than the record).
fn config(
    args: &Args,
    table: &Table,
    band: Option<[f64; 2]>,
    taus: TauSpec,
) -> Result<NoiseConfig, UsageError> {
    let fs = table.sample_rate_hz;
    let n = table.len();
    let rate = args.data == DataArg::Rate;
    let band = band.unwrap_or([0.05 * fs, 0.25 * fs]);
    if rate && band[1] > fs / 2.0 {
        return Err(UsageError(format!(
            "--band {}:{} Hz reaches above the Nyquist frequency {} Hz",
            band[0],
            band[1],
            fs / 2.0
        )));
    }
    let nperseg = args.nperseg.unwrap_or_else(|| default_nperseg(n));
    if rate && (nperseg < 2 || nperseg > n) {
        return Err(UsageError(format!(
            "--nperseg must be between 2 and the record length {n}, got {nperseg}"
        )));
    }
    if let Some(o) = args.noverlap
        && o >= nperseg
    {
        return Err(UsageError(format!(
            "--noverlap ({o}) must be smaller than --nperseg ({nperseg})"
        )));
    }
    let welch = WelchConfig {
        window: match args.window {
            WindowArg::Hann => Window::Hann,
            WindowArg::Hamming => Window::Hamming,
            WindowArg::Blackman => Window::Blackman,
            WindowArg::Flattop => Window::Flattop,
            WindowArg::Bartlett => Window::Bartlett,
            WindowArg::Boxcar => Window::Boxcar,
        },
        nperseg: Some(nperseg),
        noverlap: args.noverlap,
        nfft: None,
        detrend: match args.detrend {
            DetrendArg::None => Detrend::None,
            DetrendArg::Constant => Detrend::Constant,
            DetrendArg::Linear => Detrend::Linear,
        },
        scaling: Scaling::Density,
        average: match args.average {
            AverageArg::Mean => Average::Mean,
            AverageArg::Median => Average::Median,
        },
    };
    Ok(NoiseConfig {
        welch,
        band_hz: band,
        data: args.data.into(),
        kinds: kinds(&args.kind),
        taus,
        taus_label: args.taus.clone(),
    })
}

/// The estimators asked for, each once, in the order given.
fn kinds(args: &[KindArg]) -> Vec<AllanKind> {
    let mut v: Vec<AllanKind> = Vec::new();
    for &k in args {
        let k = AllanKind::from(k);
        if !v.contains(&k) {
            v.push(k);
        }
    }
    v
}

/// A refused record as a usage error naming the column, with the flag that helps.
fn column_error(e: ColumnNoiseError) -> UsageError {
    match &e {
        ColumnNoiseError::NonFinite { .. } => UsageError(format!(
            "{e}; no two successive samples are finite (NaN gaps are not bridged: the longest gap-free stretch is analysed)"
        )),
        ColumnNoiseError::Stage {
            column,
            stage: Stage::BandDensity,
            message,
        } => UsageError(format!(
            "column {column:?}: band density (choose another --band): {message}"
        )),
        ColumnNoiseError::Stage { .. } => UsageError(e.to_string()),
    }
}

/// `LO:HI` in Hz.
fn parse_band(text: &str) -> Result<[f64; 2], UsageError> {
    let bad = || {
        UsageError(format!(
            "--band must be LO:HI in Hz with 0 ≤ LO < HI, got {text:?}"
        ))
    };
    let (lo, hi) = text.split_once(':').ok_or_else(bad)?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
    let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
        return Err(bad());
    }
    Ok([lo, hi])
}

/// The τ set ([`TauSpec::parse`]).
pub fn parse_taus(text: &str) -> Result<TauSpec, UsageError> {
    TauSpec::parse(text).map_err(|e| UsageError(format!("--taus {e}")))
}
