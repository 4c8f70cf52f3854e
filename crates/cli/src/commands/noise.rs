//! `gyroaid noise`: the noise of chosen rate columns of a log — Welch PSD, noise levels, Allan
//! deviation with confidence intervals, the IEEE Std 952 terms (slope-line readings and the
//! weighted fit) and the Kalman filter's `R` that follows.
//!
//! One result model ([`NoiseResult`]) is rendered as the terminal table, `--json`,
//! `results.json`, `psd.csv`, `adev.csv` and the report. Files go into `--out` as one
//! transaction: a failed run leaves nothing behind.

use std::io::Write;
use std::path::PathBuf;

use gyroaid_analysis::allan::{self, AllanKind, AllanOptions, AllanPoint, DataKind, TauSpec};
use gyroaid_analysis::convert;
use gyroaid_analysis::ieee952::{self, BIAS_INSTABILITY_FACTOR, Ieee952Terms, TermEstimate};
use gyroaid_analysis::levels;
use gyroaid_analysis::progress::Progress;
use gyroaid_analysis::psd::{self, Average, Detrend, Spectrum, WelchConfig, Window};
use gyroaid_core::units::DEG_PER_RAD;
use rayon::prelude::*;
use serde::Serialize;

use super::Context;
use crate::io::atomic::{OutputDir, stage_bytes};
use crate::io::exit::UsageError;
use crate::io::log::ColumnLogArgs;
use crate::io::{Table, TimePolicy, TimeReport};
use crate::report::{Cell, Dash, Density, Figure, Report, Series, Table as ReportTable};

/// Which deviation of the Allan family `adev.csv` holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum KindArg {
    /// Overlapping Allan deviation (the IEEE-952 terms always come from it).
    Oadev,
    /// Modified Allan deviation.
    Mdev,
    /// Overlapping Hadamard deviation (blind to a rate ramp).
    Ohdev,
    /// Non-overlapping Allan deviation.
    Adev,
}

impl KindArg {
    fn kind(self) -> AllanKind {
        match self {
            KindArg::Oadev => AllanKind::Overlapping,
            KindArg::Mdev => AllanKind::Modified,
            KindArg::Ohdev => AllanKind::OverlappingHadamard,
            KindArg::Adev => AllanKind::Allan,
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
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log (CSV, `.gz`, or `-` for standard input).
    pub log: String,
    /// Rate columns to analyse, comma-separated (`gyro_x,gyro_y` or `gyro_x[rad/s]`; deg/s
    /// when the header names no unit).
    #[arg(long, required = true, value_delimiter = ',', value_name = "COLUMNS")]
    pub columns: Vec<String>,
    /// Output folder for psd.csv, adev.csv and results.json.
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
    /// The deviation written to adev.csv and plotted.
    #[arg(long, value_enum, default_value_t = KindArg::Oadev)]
    pub kind: KindArg,
    #[command(flatten)]
    /// How the log is read.
    pub input: ColumnLogArgs,
}

/// The whole result of `gyroaid noise`: what `results.json` and `--json` hold.
#[derive(Debug, Clone, Serialize)]
pub struct NoiseResult {
    /// The log as named.
    pub source: String,
    /// Samples per column.
    pub samples: usize,
    /// Sample rate used, Hz.
    pub sample_rate_hz: f64,
    /// Record length, s.
    pub duration_s: f64,
    /// What the time check found.
    pub time_report: TimeReport,
    /// The settings used.
    pub settings: NoiseSettings,
    /// One entry per analysed column.
    pub columns: Vec<ColumnNoise>,
}

/// The settings behind the numbers.
#[derive(Debug, Clone, Serialize)]
pub struct NoiseSettings {
    /// Welch window name.
    pub window: String,
    /// Welch segment length, samples.
    pub nperseg: usize,
    /// Welch overlap, samples.
    pub noverlap: usize,
    /// Segments averaged.
    pub segments: usize,
    /// Frequency resolution, Hz.
    pub resolution_hz: f64,
    /// Equivalent noise bandwidth of a bin, Hz.
    pub enbw_hz: f64,
    /// Per-segment detrend.
    pub detrend: Detrend,
    /// Segment averaging.
    pub average: Average,
    /// Band of the mean density, Hz.
    pub band_hz: [f64; 2],
    /// The deviation in `adev.csv`.
    pub kind: KindArg,
    /// The τ set as given.
    pub taus: String,
    /// Confidence level of the intervals.
    pub confidence: f64,
    /// Where the IEEE-952 terms come from (always the overlapping Allan deviation).
    pub terms_from: &'static str,
}

/// The noise of one column, in degree units.
#[derive(Debug, Clone, Serialize)]
pub struct ColumnNoise {
    /// Column name as in the file.
    pub column: String,
    /// Header cell as written.
    pub header: String,
    /// Mean (bias), °/s.
    pub mean_deg_s: f64,
    /// RMS about the mean, °/s.
    pub rms_deg_s: f64,
    /// The paper's level RMS/√(fs/2), °/s/√Hz.
    pub paper_level_deg_s_rt_hz: f64,
    /// √(mean one-sided PSD) over the band, °/s/√Hz.
    pub band_density_deg_s_rt_hz: f64,
    /// RMS within the band, °/s.
    pub band_rms_deg_s: f64,
    /// The amplitude spectral density (also in psd.csv).
    #[serde(skip)]
    pub spectrum: SpectrumOut,
    /// The deviation asked for (`settings.kind`).
    pub deviation: Vec<DeviationPoint>,
    /// IEEE-952 slope-line readings (from the overlapping Allan deviation).
    pub slope_readings: Terms,
    /// IEEE-952 weighted least-squares fit of the five-term model.
    pub fit: FitOut,
    /// The Kalman filter's per-sample gyro variance from the angle random walk.
    pub filter_r: Option<FilterR>,
}

/// A spectrum in degree units.
#[derive(Debug, Clone, Default)]
pub struct SpectrumOut {
    /// Bin frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// One-sided PSD, (°/s)²/Hz.
    pub psd_deg2_s2_hz: Vec<f64>,
    /// ASD, °/s/√Hz.
    pub asd_deg_s_rt_hz: Vec<f64>,
}

/// One averaging time, in °/s.
#[derive(Debug, Clone, Serialize)]
pub struct DeviationPoint {
    /// τ, s.
    pub tau_s: f64,
    /// Averaging factor.
    pub m: usize,
    /// Terms in the sum.
    pub n: usize,
    /// The deviation, °/s.
    pub deviation_deg_s: f64,
    /// Lower bound of the 1-σ interval, °/s.
    pub ci_low_deg_s: Option<f64>,
    /// Upper bound of the 1-σ interval, °/s.
    pub ci_high_deg_s: Option<f64>,
    /// Equivalent degrees of freedom.
    pub edf: Option<f64>,
    /// Identified power-law noise α.
    pub alpha: Option<i32>,
}

/// One IEEE-952 term in display units (the unit is in the key that holds it).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct TermOut {
    /// Value.
    pub value: f64,
    /// 1-σ uncertainty.
    pub uncertainty: f64,
    /// Shortest τ the value rests on (or where the term dominates the fit), s.
    pub tau_min_s: f64,
    /// Longest such τ, s.
    pub tau_max_s: f64,
    /// Allan points in that range.
    pub points: usize,
}

/// The five IEEE-952 terms in datasheet units (absent: no such region, or fitted to zero).
#[derive(Debug, Clone, Serialize)]
pub struct Terms {
    /// Angle random walk `N` (IEEE-952 coefficient, AVAR = N²/τ), °/√h.
    pub angle_random_walk_deg_rt_h: Option<TermOut>,
    /// The same as a one-sided white-noise density √2·N, °/s/√Hz.
    pub white_density_deg_s_rt_hz: Option<TermOut>,
    /// Bias instability `B` (flat ADEV floor / 0.664), °/h.
    pub bias_instability_deg_h: Option<TermOut>,
    /// Rate random walk `K`, °/h/√h.
    pub rate_random_walk_deg_h_rt_h: Option<TermOut>,
    /// Quantization `Q`, µrad.
    pub quantization_urad: Option<TermOut>,
    /// Rate ramp `R`, °/h².
    pub rate_ramp_deg_h2: Option<TermOut>,
    /// The terms in SI units, as the library returns them.
    pub si: Ieee952Terms,
}

/// The weighted fit.
#[derive(Debug, Clone, Serialize)]
pub struct FitOut {
    /// The fitted terms.
    pub terms: Terms,
    /// Reduced χ² of the fit.
    pub reduced_chi2: f64,
    /// Points used.
    pub points: usize,
}

/// The Kalman `R` that follows from the angle random walk.
#[derive(Debug, Clone, Serialize)]
pub struct FilterR {
    /// Which reading of `N` it uses: `"fit"` or `"slope"`.
    pub from: &'static str,
    /// One-sided white density √2·N, °/s/√Hz.
    pub white_density_deg_s_rt_hz: f64,
    /// `R = (√2·N)²·fs/2`, (rad/s)².
    pub r_rad2_s2: f64,
    /// The same in (°/s)² (the unit of `--r-deg2-s2`).
    pub r_deg2_s2: f64,
}

/// Runs `gyroaid noise`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let band = args.band.as_deref().map(parse_band).transpose()?;
    let taus = parse_taus(&args.taus)?;
    let progress = ctx.progress();
    let table = args
        .input
        .read_rates(&args.log, &args.columns, progress.as_ref())?;
    let result = analyse(args, &table, band, &taus, progress.as_ref())?;
    drop(progress);

    let mut out = OutputDir::begin(&args.out)?;
    write_psd_csv(&mut out, &result)?;
    write_adev_csv(&mut out, &result)?;
    out.write_json("results.json", &result)?;
    let report = args
        .report
        .as_ref()
        .map(|path| {
            let html = build_report(&result, &ctx.command_line).render();
            stage_bytes(path, html.as_bytes())
        })
        .transpose()?;
    let written = out.commit()?;
    if let Some(file) = report {
        file.commit()?;
    }

    if ctx.json {
        crate::io::json::print_json(&result)?;
    } else {
        print_table(&result)?;
    }
    ctx.say(&format!(
        "wrote {} files into {}{}",
        written.len(),
        args.out.display(),
        args.report
            .as_ref()
            .map(|r| format!(", report {}", r.display()))
            .unwrap_or_default()
    ));
    Ok(())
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

/// The τ set: `octave`, `decade`, `all`, `N-per-decade`, or a list of seconds.
pub fn parse_taus(text: &str) -> Result<TauSpec, UsageError> {
    let t = text.trim().to_ascii_lowercase();
    let bad = || {
        UsageError(format!(
            "--taus must be octave, decade, all, N-per-decade (e.g. 10-per-decade) or a comma-separated list of τ in seconds, got {text:?}"
        ))
    };
    Ok(match t.as_str() {
        "octave" => TauSpec::Octave,
        "decade" => TauSpec::Decade,
        "all" => TauSpec::All,
        _ => {
            if let Some(n) = t.strip_suffix("-per-decade") {
                let n: usize = n.parse().map_err(|_| bad())?;
                if n == 0 {
                    return Err(bad());
                }
                TauSpec::PerDecade(n)
            } else {
                let taus = t
                    .split(',')
                    .map(|s| s.trim().parse::<f64>())
                    .collect::<Result<Vec<f64>, _>>()
                    .map_err(|_| bad())?;
                if taus.is_empty() || taus.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                    return Err(bad());
                }
                TauSpec::Seconds(taus)
            }
        }
    })
}

/// The default Welch segment: the largest power of two ≤ 16384 giving ≥ 8 segments (at
/// least 256 samples, never more than the record).
fn default_nperseg(n: usize) -> usize {
    let mut p = 256usize;
    while p * 2 <= 16384 && p * 2 * 8 <= n {
        p *= 2;
    }
    p.min(n)
}

fn analyse(
    args: &Args,
    table: &Table,
    band: Option<[f64; 2]>,
    taus: &TauSpec,
    progress: &dyn Progress,
) -> anyhow::Result<NoiseResult> {
    let fs = table.sample_rate_hz;
    let n = table.len();
    let band = band.unwrap_or([0.05 * fs, 0.25 * fs]);
    if band[1] > fs / 2.0 {
        return Err(UsageError(format!(
            "--band {}:{} Hz reaches above the Nyquist frequency {} Hz",
            band[0],
            band[1],
            fs / 2.0
        ))
        .into());
    }
    let nperseg = args.nperseg.unwrap_or_else(|| default_nperseg(n));
    if nperseg < 2 || nperseg > n {
        return Err(UsageError(format!(
            "--nperseg must be between 2 and the record length {n}, got {nperseg}"
        ))
        .into());
    }
    if let Some(o) = args.noverlap
        && o >= nperseg
    {
        return Err(UsageError(format!(
            "--noverlap ({o}) must be smaller than --nperseg ({nperseg})"
        ))
        .into());
    }
    let welch_cfg = WelchConfig {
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
        scaling: psd::Scaling::Density,
        average: match args.average {
            AverageArg::Mean => Average::Mean,
            AverageArg::Median => Average::Median,
        },
    };
    let kind = args.kind.kind();

    // The columns are independent: analyse them in parallel (each step is parallel inside too,
    // rayon shares the cores). Progress is reported for the whole run, not per column.
    progress.start(table.columns.len() as u64, "noise analysis");
    let quiet = gyroaid_analysis::progress::NoProgress;
    let per_column: Vec<anyhow::Result<(ColumnNoise, Spectrum)>> = table
        .columns
        .par_iter()
        .map(|col| {
            let r = analyse_column(
                &col.name,
                &col.header,
                &col.values,
                fs,
                &welch_cfg,
                band,
                kind,
                taus,
                &quiet,
            );
            progress.advance(1);
            r
        })
        .collect();
    progress.finish();
    let mut columns = Vec::new();
    let mut first_spectrum = None;
    for r in per_column {
        let (c, s) = r?;
        if first_spectrum.is_none() {
            first_spectrum = Some(s);
        }
        columns.push(c);
    }
    let s = first_spectrum.expect("at least one column is requested");
    Ok(NoiseResult {
        source: table.source.clone(),
        samples: n,
        sample_rate_hz: fs,
        duration_s: n as f64 / fs,
        time_report: table.time_report.clone(),
        settings: NoiseSettings {
            window: format!("{:?}", args.window).to_ascii_lowercase(),
            nperseg: s.nperseg,
            noverlap: s.noverlap,
            segments: s.segments,
            resolution_hz: s.resolution_hz(),
            enbw_hz: s.enbw_hz,
            detrend: welch_cfg.detrend,
            average: welch_cfg.average,
            band_hz: band,
            kind: args.kind,
            taus: args.taus.clone(),
            confidence: allan::ci::ONE_SIGMA,
            terms_from: "oadev",
        },
        columns,
    })
}

/// Maps a library error on a column to a usage error naming the column (the data or the
/// settings are at fault, not the program).
fn column_error(column: &str, what: &str, e: impl std::fmt::Display) -> anyhow::Error {
    UsageError(format!("column {column:?}: {what}: {e}")).into()
}

#[allow(clippy::too_many_arguments)]
fn analyse_column(
    name: &str,
    header: &str,
    x_rad_s: &[f64],
    fs: f64,
    welch_cfg: &WelchConfig,
    band: [f64; 2],
    kind: AllanKind,
    taus: &TauSpec,
    progress: &dyn Progress,
) -> anyhow::Result<(ColumnNoise, Spectrum)> {
    let finite_hint = "the noise analysis needs finite samples (with --gaps fill, missing samples are NaN; use --gaps keep)";
    if let Some(i) = x_rad_s.iter().position(|v| !v.is_finite()) {
        return Err(UsageError(format!(
            "column {name:?}: sample {} (0-based) is not finite; {finite_hint}",
            i
        ))
        .into());
    }
    let spectrum = psd::welch(x_rad_s, fs, welch_cfg, progress)
        .map_err(|e| column_error(name, "Welch PSD", e))?;
    let summary =
        levels::summary(x_rad_s, fs).map_err(|e| column_error(name, "noise levels", e))?;
    let band_density = levels::band_density(&spectrum, band[0], band[1])
        .map_err(|e| column_error(name, "band density (choose another --band)", e))?;
    let band_rms = levels::band_rms(&spectrum, band[0], band[1])
        .map_err(|e| column_error(name, "band RMS", e))?;

    let opts = |kind| AllanOptions {
        kind,
        taus: taus.clone(),
        confidence: Some(allan::ci::ONE_SIGMA),
    };
    // One phase buffer for both estimators of the column.
    let mut phase = Vec::new();
    let oadev = allan::compute_with_scratch(
        x_rad_s,
        DataKind::Rate,
        fs,
        &opts(AllanKind::Overlapping),
        progress,
        &mut phase,
    )
    .map_err(|e| column_error(name, "Allan deviation", e))?;
    let shown = if kind == AllanKind::Overlapping {
        oadev.clone()
    } else {
        allan::compute_with_scratch(
            x_rad_s,
            DataKind::Rate,
            fs,
            &opts(kind),
            progress,
            &mut phase,
        )
        .map_err(|e| column_error(name, "deviation", e))?
    };
    let slope = ieee952::slope_readings(&oadev)
        .map_err(|e| column_error(name, "IEEE-952 slope readings (record too short?)", e))?;
    let fit = ieee952::fit(&oadev).map_err(|e| column_error(name, "IEEE-952 fit", e))?;

    let filter_r = fit
        .terms
        .angle_random_walk
        .map(|e| ("fit", e))
        .or(slope.angle_random_walk.map(|e| ("slope", e)))
        .map(|(from, e)| {
            let density = convert::density_from_arw(e.value);
            let r = convert::r_from_arw(e.value, fs);
            FilterR {
                from,
                white_density_deg_s_rt_hz: density * DEG_PER_RAD,
                r_rad2_s2: r,
                r_deg2_s2: r * DEG_PER_RAD * DEG_PER_RAD,
            }
        });

    let d = DEG_PER_RAD;
    let column = ColumnNoise {
        column: name.to_string(),
        header: header.to_string(),
        mean_deg_s: summary.mean * d,
        rms_deg_s: summary.rms * d,
        paper_level_deg_s_rt_hz: summary.paper_level_per_rt_hz * d,
        band_density_deg_s_rt_hz: band_density * d,
        band_rms_deg_s: band_rms * d,
        spectrum: SpectrumOut {
            frequency_hz: spectrum.frequency_hz.clone(),
            psd_deg2_s2_hz: spectrum.power.iter().map(|p| p * d * d).collect(),
            asd_deg_s_rt_hz: spectrum.power.iter().map(|p| p.sqrt() * d).collect(),
        },
        deviation: shown.iter().map(point_out).collect(),
        slope_readings: terms_out(&slope),
        fit: FitOut {
            terms: terms_out(&fit.terms),
            reduced_chi2: fit.reduced_chi2,
            points: fit.points,
        },
        filter_r,
    };
    Ok((column, spectrum))
}

fn point_out(p: &AllanPoint) -> DeviationPoint {
    let d = DEG_PER_RAD;
    DeviationPoint {
        tau_s: p.tau_s,
        m: p.m,
        n: p.n,
        deviation_deg_s: p.deviation * d,
        ci_low_deg_s: p.ci_low.map(|v| v * d),
        ci_high_deg_s: p.ci_high.map(|v| v * d),
        edf: p.edf,
        alpha: p.alpha,
    }
}

fn term_out(e: &Option<TermEstimate>, factor: f64) -> Option<TermOut> {
    e.map(|e| TermOut {
        value: e.value * factor,
        uncertainty: e.uncertainty * factor,
        tau_min_s: e.tau_min_s,
        tau_max_s: e.tau_max_s,
        points: e.points,
    })
}

/// The terms in display units; every conversion is linear, so uncertainties scale alike.
fn terms_out(t: &Ieee952Terms) -> Terms {
    Terms {
        angle_random_walk_deg_rt_h: term_out(
            &t.angle_random_walk,
            convert::rad_rt_s_to_deg_rt_h(1.0),
        ),
        white_density_deg_s_rt_hz: term_out(
            &t.angle_random_walk,
            convert::density_from_arw(1.0) * DEG_PER_RAD,
        ),
        bias_instability_deg_h: term_out(&t.bias_instability, convert::rad_s_to_deg_h(1.0)),
        rate_random_walk_deg_h_rt_h: term_out(
            &t.rate_random_walk,
            convert::rad_s_rt_s_to_deg_h_rt_h(1.0),
        ),
        quantization_urad: term_out(&t.quantization, 1e6),
        rate_ramp_deg_h2: term_out(&t.rate_ramp, convert::rad_s2_to_deg_h2(1.0)),
        si: t.clone(),
    }
}

/// `"gyro_x[deg/s]"` → `"gyro_x"` for CSV column names (letters, digits, `_`).
fn ident(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    s.trim_matches('_').to_string()
}

fn write_psd_csv(out: &mut OutputDir, r: &NoiseResult) -> anyhow::Result<()> {
    let first = &r.columns[0].spectrum;
    let mut headers = vec!["frequency[Hz]".to_string()];
    let mut cols: Vec<&[f64]> = vec![&first.frequency_hz];
    for c in &r.columns {
        headers.push(format!("psd_{}[deg^2/s^2/Hz]", ident(&c.column)));
        cols.push(&c.spectrum.psd_deg2_s2_hz);
        headers.push(format!("asd_{}[deg/s/rtHz]", ident(&c.column)));
        cols.push(&c.spectrum.asd_deg_s_rt_hz);
    }
    out.write_columns("psd.csv", &headers, &cols)?;
    Ok(())
}

fn write_adev_csv(out: &mut OutputDir, r: &NoiseResult) -> anyhow::Result<()> {
    let name = match r.settings.kind {
        KindArg::Oadev => "oadev",
        KindArg::Mdev => "mdev",
        KindArg::Ohdev => "ohdev",
        KindArg::Adev => "adev",
    };
    let pts = &r.columns[0].deviation;
    let tau: Vec<f64> = pts.iter().map(|p| p.tau_s).collect();
    let m: Vec<f64> = pts.iter().map(|p| p.m as f64).collect();
    let n: Vec<f64> = pts.iter().map(|p| p.n as f64).collect();
    let mut owned: Vec<Vec<f64>> = Vec::new();
    let mut headers = vec!["tau[s]".to_string(), "m".into(), "n".into()];
    for c in &r.columns {
        let id = ident(&c.column);
        let nan = f64::NAN;
        owned.push(c.deviation.iter().map(|p| p.deviation_deg_s).collect());
        owned.push(
            c.deviation
                .iter()
                .map(|p| p.ci_low_deg_s.unwrap_or(nan))
                .collect(),
        );
        owned.push(
            c.deviation
                .iter()
                .map(|p| p.ci_high_deg_s.unwrap_or(nan))
                .collect(),
        );
        owned.push(c.deviation.iter().map(|p| p.edf.unwrap_or(nan)).collect());
        headers.push(format!("{id}_{name}[deg/s]"));
        headers.push(format!("{id}_ci_low[deg/s]"));
        headers.push(format!("{id}_ci_high[deg/s]"));
        headers.push(format!("{id}_edf"));
    }
    let mut cols: Vec<&[f64]> = vec![&tau, &m, &n];
    cols.extend(owned.iter().map(|v| v.as_slice()));
    out.write_columns("adev.csv", &headers, &cols)?;
    Ok(())
}

/// A number with 4 significant digits for the terminal (`—` when absent).
fn sig4(v: f64) -> String {
    crate::report::format_sig(v, 4)
}

fn term_cell(t: &Option<TermOut>) -> String {
    match t {
        Some(t) => format!(
            "{} ± {}",
            sig4(t.value),
            crate::report::format_sig(t.uncertainty, 2)
        ),
        None => "—".to_string(),
    }
}

fn tau_cell(t: &Option<TermOut>) -> String {
    match t {
        Some(t) if t.tau_min_s == t.tau_max_s => format!("τ = {} s", sig4(t.tau_min_s)),
        Some(t) => format!("τ {}–{} s", sig4(t.tau_min_s), sig4(t.tau_max_s)),
        None => String::new(),
    }
}

/// The terminal table: one row per quantity, one column per analysed column.
fn print_table(r: &NoiseResult) -> anyhow::Result<()> {
    let mut rows: Vec<(String, String, Vec<String>)> = Vec::new();
    let mut row = |label: &str, unit: &str, f: &dyn Fn(&ColumnNoise) -> String| {
        rows.push((
            label.to_string(),
            unit.to_string(),
            r.columns.iter().map(f).collect(),
        ));
    };
    row("mean (bias)", "°/s", &|c| sig4(c.mean_deg_s));
    row("RMS about the mean", "°/s", &|c| sig4(c.rms_deg_s));
    row("paper level RMS/√(fs/2)", "°/s/√Hz", &|c| {
        sig4(c.paper_level_deg_s_rt_hz)
    });
    let band = format!(
        "density {}–{} Hz",
        sig4(r.settings.band_hz[0]),
        sig4(r.settings.band_hz[1])
    );
    row(&band, "°/s/√Hz", &|c| sig4(c.band_density_deg_s_rt_hz));
    type Get = fn(&Terms) -> &Option<TermOut>;
    let terms: [(&str, &str, Get); 6] = [
        ("angle random walk N", "°/√h", |t| {
            &t.angle_random_walk_deg_rt_h
        }),
        ("  as density √2·N", "°/s/√Hz", |t| {
            &t.white_density_deg_s_rt_hz
        }),
        ("bias instability B", "°/h", |t| &t.bias_instability_deg_h),
        ("rate random walk K", "°/h/√h", |t| {
            &t.rate_random_walk_deg_h_rt_h
        }),
        ("quantization Q", "µrad", |t| &t.quantization_urad),
        ("rate ramp R", "°/h²", |t| &t.rate_ramp_deg_h2),
    ];
    for (title, pick) in [
        ("IEEE-952 slope-line readings", 0usize),
        ("IEEE-952 weighted fit", 1usize),
    ] {
        rows.push((title.to_string(), String::new(), vec![]));
        for (label, unit, get) in terms {
            let term = |c: &ColumnNoise| -> Option<TermOut> {
                let t = if pick == 0 {
                    &c.slope_readings
                } else {
                    &c.fit.terms
                };
                *get(t)
            };
            if r.columns.iter().all(|c| term(c).is_none()) {
                continue;
            }
            rows.push((
                format!("  {label}"),
                unit.to_string(),
                r.columns.iter().map(|c| term_cell(&term(c))).collect(),
            ));
            if !label.starts_with(' ') {
                rows.push((
                    String::new(),
                    String::new(),
                    r.columns.iter().map(|c| tau_cell(&term(c))).collect(),
                ));
            }
        }
        if pick == 1 {
            rows.push((
                "  reduced χ²".into(),
                String::new(),
                r.columns
                    .iter()
                    .map(|c| crate::report::format_sig(c.fit.reduced_chi2, 3))
                    .collect(),
            ));
        }
    }
    rows.push((
        "Kalman R = (√2·N)²·fs/2".into(),
        "(°/s)²".into(),
        r.columns
            .iter()
            .map(|c| {
                c.filter_r
                    .as_ref()
                    .map(|f| format!("{} ({})", sig4(f.r_deg2_s2), f.from))
                    .unwrap_or_else(|| "—".into())
            })
            .collect(),
    ));
    rows.push((
        String::new(),
        "(rad/s)²".into(),
        r.columns
            .iter()
            .map(|c| {
                c.filter_r
                    .as_ref()
                    .map(|f| sig4(f.r_rad2_s2))
                    .unwrap_or_default()
            })
            .collect(),
    ));

    let width = |s: &str| s.chars().count();
    let lw = rows.iter().map(|r| width(&r.0)).max().unwrap_or(0);
    let uw = rows.iter().map(|r| width(&r.1)).max().unwrap_or(0);
    let cw: Vec<usize> = (0..r.columns.len())
        .map(|i| {
            rows.iter()
                .filter_map(|row| row.2.get(i).map(|s| width(s)))
                .chain([width(&r.columns[i].column)])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let pad = |s: &str, w: usize| format!("{s}{}", " ".repeat(w.saturating_sub(width(s))));
    let mut s = format!(
        "Noise of {}: {} samples at {} Hz ({} s); Welch {} × {} samples ({} Hz bins); {} over {} τ\n\n",
        r.source,
        r.samples,
        sig4(r.sample_rate_hz),
        sig4(r.duration_s),
        r.settings.segments,
        r.settings.nperseg,
        sig4(r.settings.resolution_hz),
        match r.settings.kind {
            KindArg::Oadev => "OADEV",
            KindArg::Mdev => "MDEV",
            KindArg::Ohdev => "OHDEV",
            KindArg::Adev => "ADEV",
        },
        r.settings.taus
    );
    let mut head = format!("{}  {}", pad("", lw), pad("", uw));
    for (i, c) in r.columns.iter().enumerate() {
        head.push_str(&format!("  {}", pad(&c.column, cw[i])));
    }
    s.push_str(head.trim_end());
    s.push('\n');
    for (label, unit, cells) in &rows {
        let mut line = format!("{}  {}", pad(label, lw), pad(unit, uw));
        for (i, cell) in cells.iter().enumerate() {
            line.push_str(&format!("  {}", pad(cell, cw[i])));
        }
        s.push_str(line.trim_end());
        s.push('\n');
    }
    s.push_str(
        "\nN is IEEE-952's coefficient (AVAR = N²/τ, ADEV(1 s) = N); the one-sided white density is √2·N. \
         Terms come from the overlapping Allan deviation; uncertainties are 1 σ.\n\n",
    );
    std::io::stdout().write_all(s.as_bytes())?;
    Ok(())
}

/// The report, built from the result model only.
pub fn build_report(r: &NoiseResult, command_line: &[String]) -> Report {
    let mut report = Report::new(format!("Noise analysis of {}", r.source));
    report.subtitle(format!(
        "{} samples at {} Hz ({} s)",
        r.samples,
        sig4(r.sample_rate_hz),
        sig4(r.duration_s)
    ));
    report
        .condition(
            "Welch PSD",
            format!(
                "{} window, {} samples per segment, {} overlap, {} segments, {} detrend, {:?} average",
                r.settings.window,
                r.settings.nperseg,
                r.settings.noverlap,
                r.settings.segments,
                format!("{:?}", r.settings.detrend).to_ascii_lowercase(),
                r.settings.average
            ),
        )
        .condition(
            "Band of the mean density",
            format!(
                "{}–{} Hz",
                sig4(r.settings.band_hz[0]),
                sig4(r.settings.band_hz[1])
            ),
        )
        .condition(
            "Allan deviation",
            format!(
                "{:?}, τ set {}, 1-σ chi-square intervals (Greenhall EDF); IEEE-952 terms from the overlapping ADEV",
                r.settings.kind, r.settings.taus
            ),
        );
    let summary = r.time_report.summary(&TimePolicy::default());
    if !summary.is_empty() {
        report.condition("Time stamps", summary);
    }
    report.command_line(command_line.iter().cloned());

    let mut levels = ReportTable::new("Noise levels");
    levels
        .column("Column", "")
        .column("Mean", "°/s")
        .column("RMS", "°/s")
        .column("Paper level RMS/√(fs/2)", "°/s/√Hz")
        .column(
            format!(
                "Density {}–{} Hz",
                sig4(r.settings.band_hz[0]),
                sig4(r.settings.band_hz[1])
            ),
            "°/s/√Hz",
        )
        .column("Kalman R", "(°/s)²");
    for c in &r.columns {
        levels.row([
            Cell::text(&c.column),
            Cell::num(c.mean_deg_s, 4),
            Cell::num(c.rms_deg_s, 4),
            Cell::num(c.paper_level_deg_s_rt_hz, 4),
            Cell::num(c.band_density_deg_s_rt_hz, 4),
            c.filter_r
                .as_ref()
                .map(|f| Cell::num(f.r_deg2_s2, 4))
                .unwrap_or_else(Cell::empty),
        ]);
    }
    levels.footnote(
        "Kalman R = (√2·N)²·fs/2, the per-sample variance of white rate noise with the measured angle random walk N.",
    );

    let mut terms = ReportTable::new("IEEE Std 952 noise terms");
    terms
        .column("Column", "")
        .column("Method", "")
        .column("N", "°/√h")
        .column("√2·N", "°/s/√Hz")
        .column("B", "°/h")
        .column("K", "°/h/√h")
        .column("Q", "µrad")
        .column("R", "°/h²");
    let cell = |t: &Option<TermOut>| match t {
        Some(t) => Cell::text(format!(
            "{} ± {} (τ {}–{} s)",
            sig4(t.value),
            crate::report::format_sig(t.uncertainty, 2),
            sig4(t.tau_min_s),
            sig4(t.tau_max_s)
        )),
        None => Cell::empty(),
    };
    for c in &r.columns {
        for (method, t) in [
            ("slope lines", &c.slope_readings),
            ("weighted fit", &c.fit.terms),
        ] {
            terms.row([
                Cell::text(&c.column),
                Cell::text(method),
                cell(&t.angle_random_walk_deg_rt_h),
                cell(&t.white_density_deg_s_rt_hz),
                cell(&t.bias_instability_deg_h),
                cell(&t.rate_random_walk_deg_h_rt_h),
                cell(&t.quantization_urad),
                cell(&t.rate_ramp_deg_h2),
            ]);
        }
    }
    terms.footnote(
        "Slope lines: N read at τ = 1 s on the −½ line, K at τ = 3 s on the +½ line, B = ADEV minimum / 0.664. \
         Fit: weighted non-negative least squares of the five-term AVAR model; τ range where each term dominates.",
    );

    {
        let s = report.section("Summary");
        s.table(levels);
        s.table(terms);
    }
    {
        let s = report.section("Spectra");
        let mut fig = Figure::psd("Amplitude spectral density", "°/s", Density::Amplitude);
        for c in &r.columns {
            // Skip the DC bin (log axis).
            fig.plot().line(
                &c.column,
                &c.spectrum.frequency_hz[1..],
                &c.spectrum.asd_deg_s_rt_hz[1..],
            );
        }
        fig.caption(format!(
            "Welch, {} window, {} samples per segment ({} Hz bins), one-sided.",
            r.settings.window,
            r.settings.nperseg,
            sig4(r.settings.resolution_hz)
        ));
        s.figure(fig);
    }
    {
        let s = report.section("Allan deviation and IEEE-952 terms");
        for c in &r.columns {
            let mut fig = Figure::allan(format!("{}: {:?}", c.column, r.settings.kind), "°/s");
            let tau: Vec<f64> = c.deviation.iter().map(|p| p.tau_s).collect();
            let dev: Vec<f64> = c.deviation.iter().map(|p| p.deviation_deg_s).collect();
            let lo: Vec<f64> = c
                .deviation
                .iter()
                .map(|p| p.ci_low_deg_s.unwrap_or(f64::NAN))
                .collect();
            let hi: Vec<f64> = c
                .deviation
                .iter()
                .map(|p| p.ci_high_deg_s.unwrap_or(f64::NAN))
                .collect();
            fig.plot().add(
                Series::line_points(format!("{:?}", r.settings.kind), &tau, &dev).errors(&lo, &hi),
            );
            // The fitted model, from the SI terms.
            let si = &c.fit.terms.si;
            let model: Vec<f64> = tau
                .iter()
                .map(|&t| {
                    [
                        &si.quantization,
                        &si.angle_random_walk,
                        &si.bias_instability,
                        &si.rate_random_walk,
                        &si.rate_ramp,
                    ]
                    .iter()
                    .filter_map(|o| o.map(|e| e.value * e.value * e.term.basis(t)))
                    .sum::<f64>()
                    .sqrt()
                        * DEG_PER_RAD
                })
                .collect();
            fig.plot()
                .add(Series::line("five-term fit", &tau, &model).dash(Dash::Dashed));
            let sr = &c.slope_readings.si;
            if let Some(n) = sr.angle_random_walk {
                fig.plot().slope_line(
                    1.0,
                    n.value * DEG_PER_RAD,
                    -0.5,
                    format!("N = {} °/√h", sig4(convert::rad_rt_s_to_deg_rt_h(n.value))),
                );
            }
            if let Some(k) = sr.rate_random_walk {
                fig.plot().slope_line(
                    3.0,
                    k.value * DEG_PER_RAD,
                    0.5,
                    format!(
                        "K = {} °/h/√h",
                        sig4(convert::rad_s_rt_s_to_deg_h_rt_h(k.value))
                    ),
                );
            }
            if let Some(b) = sr.bias_instability {
                fig.plot().slope_line(
                    b.tau_min_s,
                    b.value * BIAS_INSTABILITY_FACTOR * DEG_PER_RAD,
                    0.0,
                    format!("B = {} °/h", sig4(convert::rad_s_to_deg_h(b.value))),
                );
            }
            fig.caption(
                "Points with 1-σ intervals; dashed: the weighted five-term fit; marked lines: the IEEE-952 slope-line readings.",
            );
            s.figure(fig);
        }
    }
    report
}
