//! `gyroaid filter`: a log → the filtered channels beside the inputs.
//!
//! 1. The platform file names the log's columns: one gyro per platform axis and, for the
//!    Kalman filters, the accelerometers (or `--alpha-column` gives the angular acceleration
//!    directly). Everything is read through [`crate::io`] (units from the header, time checks,
//!    messages naming file, line and column).
//! 2. The angular acceleration of every sample comes from the accelerometer array by least
//!    squares, with the gyros' rates for the centripetal term
//!    ([`gyroaid_analysis::rate_filter::angular_acceleration`]).
//! 3. The filter (the platform's `[filter]` table, or `--filter`) runs on each axis; `R` and
//!    `Q` come from the specs, from `--r-deg2-s2`/`--q-deg2-s4`, from `--paper-literal`, or
//!    from a static log (`--tune-from`, as `gyroaid tune` measures them).
//! 4. The output CSV holds `t[s]`, the columns read, the angular acceleration used
//!    (`alpha_array_<axis>[deg/s^2]` when computed) and the filtered rates
//!    (`rate_kalman_x[deg/s]`, `rate_butterworth_x[deg/s]`, ...). The counts of missing and
//!    gated samples, the filter's gain and crossover, and the noise levels of input and output
//!    (the paper's `RMS/√(fs/2)`, meaningful for a static log) are printed, in `--json`, and in
//!    the report (`--report FILE.html`: time series, spectra before and after, Bode plot of the
//!    filter used).
//!
//! The CSV and the report are one transaction: after a failure neither exists.

use std::io::Write;
use std::path::PathBuf;

use gyroaid_analysis::levels;
use gyroaid_analysis::platform::{FilterKind, NoiseSource, Platform};
use gyroaid_analysis::psd::{self, WelchConfig};
use gyroaid_analysis::rate_filter::{self, AxisFilter, AxisNoise, RateFilterSpec};
use gyroaid_core::Axis;
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG};
use serde::Serialize;

use super::Context;
use super::simulate::{OutputFiles, is_gzip, load_platform, write_maybe_gzip};
use crate::io::csv_out::CsvColumn;
use crate::io::exit::UsageError;
use crate::io::{
    ColumnRequest, GapPolicy, Input, Quantity, ReadArgs, ReadOptions, Table, TimeReport,
    TimeSource, Unit, read_table_with_progress,
};
use crate::report::{Axis as PlotAxis, Cell, Density, Figure, Report, Series, Table as RTable};

/// How a log is read (shared by `filter` and `tune`): the input flags every command shares
/// ([`ReadArgs`], docs/cli.md "Input") and `--allow-missing`.
#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// The shared input flags.
    #[command(flatten)]
    pub input: ReadArgs,
    /// Accept NaN and empty cells in the sensor columns as missing samples (the Kalman filters
    /// predict through them; the low-passes output NaN).
    #[arg(long)]
    pub allow_missing: bool,
}

impl LogArgs {
    /// The reader's options. The filters need uniform samples, so `--gaps keep` is refused;
    /// without `--time`, the platform's `[log] time_column` names the time column.
    fn options(&self, platform: &Platform) -> Result<ReadOptions, UsageError> {
        if self.input.gaps == GapPolicy::Keep {
            return Err(UsageError(
                "--gaps keep leaves the samples unevenly spaced, and the filters and noise estimates need uniform samples; use --gaps refuse or --gaps fill"
                    .into(),
            ));
        }
        let mut options = self.input.to_options()?;
        if options.time == TimeSource::Auto && platform.log.time_column != "t" {
            options.time = TimeSource::Column(platform.log.time_column.clone());
        }
        Ok(options)
    }
}

/// The filter to run (`--filter`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FilterArg {
    /// The paper's Kalman filter: gyro rate fused with the measured angular acceleration.
    Kalman,
    /// The two-state Kalman filter that also estimates an angular-acceleration bias.
    BiasAware,
    /// A Butterworth low-pass on the gyro (order and cutoff from the platform file).
    Butterworth,
    /// A first-order low-pass on the gyro (cutoff from the platform file).
    Pt1,
    /// The raw gyro.
    None,
}

impl From<FilterArg> for FilterKind {
    fn from(f: FilterArg) -> Self {
        match f {
            FilterArg::Kalman => FilterKind::Kalman,
            FilterArg::BiasAware => FilterKind::BiasAware,
            FilterArg::Butterworth => FilterKind::Butterworth,
            FilterArg::Pt1 => FilterKind::Pt1,
            FilterArg::None => FilterKind::None,
        }
    }
}

/// Flags of `gyroaid filter`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("noise").args(["r_deg2_s2", "paper_literal", "tune_from"])))]
pub struct Args {
    /// The log (CSV as in docs/cli.md; `-` for standard input, `.gz` decompressed).
    #[arg(value_name = "LOG")]
    pub log: String,
    /// The platform file naming the columns and giving the filter settings; default: the
    /// built-in platform of docs/design.md §2.
    #[arg(long, value_name = "FILE")]
    pub platform: Option<PathBuf>,
    /// The filter (default: the platform's `[filter] kind`).
    #[arg(long, value_enum)]
    pub filter: Option<FilterArg>,
    /// `R`, the variance of one gyro sample, (°/s)² (with --q-deg2-s4).
    #[arg(
        long,
        value_name = "R",
        requires = "q_deg2_s4",
        allow_negative_numbers = true
    )]
    pub r_deg2_s2: Option<f64>,
    /// `Q`, the variance of one sample of the angular acceleration, (°/s²)² (with --r-deg2-s2).
    #[arg(
        long,
        value_name = "Q",
        requires = "r_deg2_s2",
        allow_negative_numbers = true
    )]
    pub q_deg2_s4: Option<f64>,
    /// The paper's printed `R = 35`, `Q = 0.3` read per step with `Γ = 1`.
    #[arg(long)]
    pub paper_literal: bool,
    /// Measure `R` and `Q` on this static log first (as `gyroaid tune` does), per axis.
    #[arg(long, value_name = "STATIC_LOG")]
    pub tune_from: Option<String>,
    /// Angular-acceleration columns to use instead of the accelerometers, one per platform
    /// axis in order, or `AXIS=COLUMN` (default unit rad/s², e.g. `alpha_true_x[deg/s^2]`).
    #[arg(long, value_name = "COLUMN")]
    pub alpha_column: Vec<String>,
    /// Output CSV (`-` for standard output; a name ending in `.gz` is gzip-compressed).
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Also write an HTML report: time series, spectra before and after, Bode plot.
    #[arg(long, value_name = "FILE.html")]
    pub report: Option<PathBuf>,
    /// How the log is read.
    #[command(flatten)]
    pub read: LogArgs,
}

/// Column requests for the gyro of every platform axis, in axis order.
pub fn gyro_requests(platform: &Platform) -> anyhow::Result<Vec<(Axis, ColumnRequest)>> {
    platform
        .axes
        .iter()
        .map(|&axis| {
            let g = platform.gyro_on(axis).ok_or_else(|| {
                UsageError(format!("the platform has no gyro on the {axis} axis"))
            })?;
            let spec = match g.column_unit.symbol() {
                "deg/s" => g.column.clone(),
                unit => format!("{}[{unit}]", g.column),
            };
            Ok((axis, ColumnRequest::parse(&spec, Quantity::AngularRate)?))
        })
        .collect()
}

/// Column requests for the accelerometers, in platform order.
pub fn accel_requests(platform: &Platform) -> anyhow::Result<Vec<ColumnRequest>> {
    platform
        .accelerometers
        .iter()
        .map(|a| {
            let spec = match a.column_unit.symbol() {
                "m/s^2" => a.column.clone(),
                unit => format!("{}[{unit}]", a.column),
            };
            Ok(ColumnRequest::parse(&spec, Quantity::Acceleration)?)
        })
        .collect()
}

/// Reads the requested columns of a log with the flags' options and a progress bar.
pub fn read_log(
    input: &Input,
    requests: &[ColumnRequest],
    platform: &Platform,
    read: &LogArgs,
    ctx: &Context,
) -> anyhow::Result<Table> {
    let options = read.options(platform)?;
    let requests: Vec<ColumnRequest> = requests
        .iter()
        .map(|r| {
            if read.allow_missing {
                r.clone().allow_non_finite()
            } else {
                r.clone()
            }
        })
        .collect();
    let progress = ctx.progress();
    let table = read_table_with_progress(input, &requests, &options, progress.as_ref())?;
    Ok(table)
}

/// The platform at the log's sample rate: the specs' `R` (white to Nyquist) and the filters
/// depend on the rate, and the log's is what the samples have. A note when they differ by
/// more than 1 %.
pub fn platform_at_rate(platform: &Platform, sample_rate_hz: f64) -> (Platform, Option<String>) {
    let mut p = platform.clone();
    let note = ((sample_rate_hz / platform.sample_rate_hz - 1.0).abs() > 0.01).then(|| {
        format!(
            "the log is sampled at {} Hz and the platform file says {} Hz; the log's rate is used",
            sig(sample_rate_hz),
            platform.sample_rate_hz
        )
    });
    p.sample_rate_hz = sample_rate_hz;
    (p, note)
}

fn sig(x: f64) -> f64 {
    format!("{x:.6e}").parse().unwrap_or(x)
}

/// Results of one axis.
#[derive(Debug, Clone, Serialize)]
pub struct AxisResult {
    /// The axis.
    pub axis: Axis,
    /// The gyro column read.
    pub gyro_column: String,
    /// The output column written.
    pub output_column: String,
    /// The filter on this axis, in words.
    pub filter: String,
    /// `R`, (°/s)² (physical reading only).
    pub r_deg2_s2: Option<f64>,
    /// `Q`, (°/s²)² (physical reading only).
    pub q_deg2_s4: Option<f64>,
    /// Steady-state gain of a Kalman filter.
    pub steady_gain: Option<f64>,
    /// Its crossover `−ln(1 − K)/(2πT)`, Hz.
    pub crossover_hz: Option<f64>,
    /// Gyro samples that were missing (NaN, or filled gaps).
    pub missing_gyro: u32,
    /// Angular-acceleration samples that were missing.
    pub missing_accel: u32,
    /// Gyro samples rejected by the innovation gate (faults).
    pub rejected: u32,
    /// The bias-aware filter's final estimate of the angular-acceleration bias, °/s².
    pub final_bias_deg_s2: Option<f64>,
    /// Whether this axis's input looks static (see [`FilterResult::static_ish`]).
    pub static_ish: bool,
    /// The input's noise level `RMS/√(fs/2)` after the first second, °/s/√Hz.
    pub input_level_deg_s_rt_hz: Option<f64>,
    /// The output's noise level, °/s/√Hz.
    pub output_level_deg_s_rt_hz: Option<f64>,
    /// Output level over input level.
    pub level_ratio: Option<f64>,
    /// The input's RMS about its mean, °/s.
    pub input_rms_deg_s: Option<f64>,
    /// The output's RMS about its mean, °/s.
    pub output_rms_deg_s: Option<f64>,
}

/// The result of `filter` (the `--json` output).
#[derive(Debug, Clone, Serialize)]
pub struct FilterResult {
    /// The log.
    pub input: String,
    /// The platform's name.
    pub platform: String,
    /// The filter kind (`kalman`, `bias-aware`, `butterworth`, `pt1`, `none`).
    pub kind: String,
    /// Where `R` and `Q` came from (Kalman filters).
    pub noise_source: Option<String>,
    /// Where the angular acceleration came from (Kalman filters).
    pub acceleration_source: Option<String>,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Rows written.
    pub samples: usize,
    /// Duration, s.
    pub duration_s: f64,
    /// What the time check found and did.
    pub time_report: TimeReport,
    /// Whether the input of every axis looks static (detrended RMS within 3 × the gyro's
    /// specified per-sample σ): the noise levels are then the sensor's noise.
    pub static_ish: bool,
    /// Per axis.
    pub axes: Vec<AxisResult>,
    /// The CSV written.
    pub out: String,
    /// The report written.
    pub report: Option<String>,
    /// Remarks and warnings.
    pub notes: Vec<String>,
}

/// The figures' data, made with the result (the report draws, it does not compute).
#[derive(Debug, Clone, Default)]
pub struct FilterPlots {
    /// Time of the excerpt, s.
    pub excerpt_time_s: Vec<f64>,
    /// Per axis: (axis, input °/s, output °/s) over the excerpt.
    pub excerpt: Vec<(Axis, Vec<f64>, Vec<f64>)>,
    /// Per axis: the spectra of input and output.
    pub spectra: Vec<AxisSpectrum>,
    /// Frequencies of the Bode plot, Hz.
    pub bode_freq_hz: Vec<f64>,
    /// Gain of the gyro path, dB, and phase, °, of the first axis's filter.
    pub bode_gain_db: Vec<f64>,
    /// Phase, °.
    pub bode_phase_deg: Vec<f64>,
    /// Filter label of the Bode curve.
    pub bode_label: String,
}

/// Amplitude spectral densities of one axis's input and output.
#[derive(Debug, Clone)]
pub struct AxisSpectrum {
    /// The axis.
    pub axis: Axis,
    /// Frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// The input gyro's ASD, °/s/√Hz.
    pub input_asd_deg_s_rt_hz: Vec<f64>,
    /// The output's ASD, °/s/√Hz.
    pub output_asd_deg_s_rt_hz: Vec<f64>,
}

/// The filter kind's name in columns and JSON.
fn kind_name(kind: FilterKind) -> &'static str {
    match kind {
        FilterKind::Kalman => "kalman",
        FilterKind::BiasAware => "bias-aware",
        FilterKind::Butterworth => "butterworth",
        FilterKind::Pt1 => "pt1",
        FilterKind::None => "none",
    }
}

fn output_column(kind: FilterKind, axis: Axis) -> String {
    let k = match kind {
        FilterKind::None => "raw",
        FilterKind::BiasAware => "bias_aware",
        k => kind_name(k),
    };
    format!("rate_{k}_{axis}")
}

/// Splits `AXIS=COLUMN` (an axis prefix is optional).
fn split_alpha(spec: &str) -> (Option<Axis>, &str) {
    if let Some((a, rest)) = spec.split_once('=') {
        let axis = match a.trim() {
            "x" | "X" => Some(Axis::X),
            "y" | "Y" => Some(Axis::Y),
            "z" | "Z" => Some(Axis::Z),
            _ => None,
        };
        if axis.is_some() {
            return (axis, rest.trim());
        }
    }
    (None, spec)
}

/// The finite samples after the start-up (the first second, at most a quarter of the record).
fn settled(x: &[f64], fs: f64) -> Vec<f64> {
    let skip = (fs as usize).min(x.len() / 4);
    x[skip..]
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect()
}

/// Runs `filter`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let to_stdout = args.out.as_os_str() == "-";
    if to_stdout && ctx.json {
        return Err(UsageError(
            "--json prints the results on standard output, so --out - cannot write the CSV there too; name a file"
                .into(),
        )
        .into());
    }
    if let Some(report) = &args.report {
        if report == &args.out {
            return Err(UsageError("--report and --out name the same file".into()).into());
        }
    }
    for (name, v) in [
        ("--r-deg2-s2", args.r_deg2_s2),
        ("--q-deg2-s4", args.q_deg2_s4),
    ] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) {
                return Err(UsageError(format!("{name} must be a number ≥ 0, got {v}")).into());
            }
        }
    }
    let platform = load_platform(args.platform.as_deref())?;
    let kind: FilterKind = args
        .filter
        .map(FilterKind::from)
        .unwrap_or(platform.filter.kind);
    let needs_alpha = matches!(kind, FilterKind::Kalman | FilterKind::BiasAware);
    let input = Input::from_arg(&args.log);
    let mut notes = Vec::new();

    // What to read.
    let gyros = gyro_requests(&platform)?;
    let mut requests: Vec<ColumnRequest> = gyros.iter().map(|(_, r)| r.clone()).collect();
    let mut alpha_requests: Vec<(Axis, ColumnRequest)> = Vec::new();
    let mut accels: Vec<ColumnRequest> = Vec::new();
    if !args.alpha_column.is_empty() {
        if !needs_alpha {
            return Err(UsageError(format!(
                "--alpha-column is for the Kalman filters; the filter is {}",
                kind_name(kind)
            ))
            .into());
        }
        if args.alpha_column.len() != platform.axes.len() {
            return Err(UsageError(format!(
                "--alpha-column is given {} times; the platform has {} axes ({}), give one column per axis",
                args.alpha_column.len(),
                platform.axes.len(),
                axes_list(&platform.axes)
            ))
            .into());
        }
        for (i, spec) in args.alpha_column.iter().enumerate() {
            let (axis, col) = split_alpha(spec);
            let axis = axis.unwrap_or(platform.axes[i]);
            if !platform.axes.contains(&axis) {
                return Err(UsageError(format!(
                    "--alpha-column {spec:?}: the platform has no {axis} axis"
                ))
                .into());
            }
            alpha_requests.push((
                axis,
                ColumnRequest::parse(col, Quantity::AngularAcceleration)?,
            ));
        }
        requests.extend(alpha_requests.iter().map(|(_, r)| r.clone()));
    } else if needs_alpha {
        if platform.accelerometers.is_empty() {
            return Err(UsageError(format!(
                "the {} filter needs angular acceleration, and the platform has no accelerometers; give --alpha-column or choose --filter butterworth|pt1|none",
                kind_name(kind)
            ))
            .into());
        }
        accels = accel_requests(&platform)?;
        requests.extend(accels.iter().cloned());
    }

    let table = read_log(&input, &requests, &platform, &args.read, ctx)?;
    let fs = table.sample_rate_hz;
    let (platform, rate_note) = platform_at_rate(&platform, fs);
    notes.extend(rate_note);
    if table.time_report.has_defects() {
        let policy = args.read.options(&platform)?.time_policy;
        notes.push(format!(
            "time stamps: {}",
            table.time_report.summary(&policy)
        ));
    }

    let gyro_cols: Vec<(Axis, &[f64])> = gyros
        .iter()
        .map(|(axis, r)| (*axis, table.values(&r.name).unwrap_or(&[])))
        .collect();

    // Angular acceleration per axis.
    let mut alpha_computed: Vec<(Axis, Vec<f64>)> = Vec::new();
    let acceleration_source = if !alpha_requests.is_empty() {
        Some(format!(
            "columns {}",
            alpha_requests
                .iter()
                .map(|(a, r)| format!("{a}: {}", r.spec))
                .collect::<Vec<_>>()
                .join(", ")
        ))
    } else if needs_alpha {
        let acc: Vec<&[f64]> = accels
            .iter()
            .map(|r| table.values(&r.name).unwrap_or(&[]))
            .collect();
        alpha_computed = rate_filter::angular_acceleration(&platform, &acc, &gyro_cols)
            .map_err(|e| UsageError(format!("platform `{}`: {e}", platform.name)))?;
        Some(format!(
            "accelerometer array ({}), least squares, centripetal term from the gyros",
            accels
                .iter()
                .map(|r| r.spec.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ))
    } else {
        None
    };
    let alpha_of = |axis: Axis| -> &[f64] {
        if let Some((_, r)) = alpha_requests.iter().find(|(a, _)| *a == axis) {
            return table.values(&r.name).unwrap_or(&[]);
        }
        alpha_computed
            .iter()
            .find(|(a, _)| *a == axis)
            .map(|(_, v)| v.as_slice())
            .unwrap_or(&[])
    };

    // R and Q per axis.
    let (noise, noise_source) = if !needs_alpha {
        (Vec::new(), None)
    } else if let (Some(r), Some(q)) = (args.r_deg2_s2, args.q_deg2_s4) {
        let n = platform
            .axes
            .iter()
            .map(|&axis| AxisNoise {
                axis,
                r_rad2_s2: r * RAD_PER_DEG * RAD_PER_DEG,
                q_rad2_s4: q * RAD_PER_DEG * RAD_PER_DEG,
            })
            .collect();
        (n, Some("flags --r-deg2-s2, --q-deg2-s4".to_string()))
    } else if args.paper_literal {
        (
            Vec::new(),
            Some("paper-literal: R = 35, Q = 0.3 per step, Γ = 1".to_string()),
        )
    } else if let Some(static_log) = &args.tune_from {
        let tuned =
            super::tune::tune_log(&platform, &Input::from_arg(static_log), &args.read, ctx)?;
        let r2 = RAD_PER_DEG * RAD_PER_DEG;
        let n = tuned
            .axes
            .iter()
            .map(|a| AxisNoise {
                axis: a.axis,
                r_rad2_s2: a.r_deg2_s2 * r2,
                q_rad2_s4: a.q_deg2_s4 * r2,
            })
            .collect();
        (
            n,
            Some(format!(
                "measured on the static log {static_log} (R from the gyro, Q from the {})",
                tuned.q_source
            )),
        )
    } else {
        match platform.filter.noise {
            NoiseSource::Specs => (
                rate_filter::spec_noise(&platform).map_err(|e| {
                    UsageError(format!(
                        "R and Q from the specifications of platform `{}`: {e}; give --r-deg2-s2 and --q-deg2-s4",
                        platform.name
                    ))
                })?,
                Some("the platform's specifications".to_string()),
            ),
            NoiseSource::Explicit {
                r_rad2_s2,
                q_rad2_s4,
            } => (
                platform
                    .axes
                    .iter()
                    .map(|&axis| AxisNoise {
                        axis,
                        r_rad2_s2,
                        q_rad2_s4,
                    })
                    .collect(),
                Some("the platform file's [filter] r_deg2_s2, q_deg2_s4".to_string()),
            ),
            NoiseSource::PaperLiteral => (
                Vec::new(),
                Some("paper-literal: R = 35, Q = 0.3 per step, Γ = 1".to_string()),
            ),
        }
    };
    let paper_literal = noise_source
        .as_deref()
        .is_some_and(|s| s.starts_with("paper-literal"));

    // Run.
    let mut settings = platform.filter;
    settings.kind = kind;
    let gyro_sigma = |axis: Axis| {
        platform
            .gyro_on(axis)
            .map(|g| g.white_noise_variance_rad2_s2(fs).sqrt())
            .unwrap_or(0.0)
    };
    let mut axes = Vec::new();
    let mut outputs: Vec<Vec<f64>> = Vec::new();
    let mut built: Vec<AxisFilter> = Vec::new();
    let mut static_ish = true;
    for (axis, gyro) in &gyro_cols {
        let axis_noise = noise.iter().find(|n| n.axis == *axis).copied();
        settings.noise = if paper_literal {
            NoiseSource::PaperLiteral
        } else {
            match axis_noise {
                Some(n) => NoiseSource::Explicit {
                    r_rad2_s2: n.r_rad2_s2,
                    q_rad2_s4: n.q_rad2_s4,
                },
                None => NoiseSource::Specs,
            }
        };
        let dummy = AxisNoise {
            axis: *axis,
            r_rad2_s2: 0.0,
            q_rad2_s4: 0.0,
        };
        let spec = RateFilterSpec::from_settings(&settings, &axis_noise.unwrap_or(dummy), fs);
        let filter = spec
            .build(fs)
            .map_err(|e| UsageError(format!("axis {axis}: {e}")))?;
        let alpha = if needs_alpha { alpha_of(*axis) } else { &[] };
        let run = filter.run(gyro, alpha);
        let gain = filter.steady_gain().map(|g| g[0]);
        let input_settled = settled(gyro, fs);
        let output_settled = settled(&run.rate_rad_s, fs);
        let level = |x: &[f64]| levels::summary(x, fs).ok();
        let (li, lo) = (level(&input_settled), level(&output_settled));
        let sigma = gyro_sigma(*axis);
        let detrended_rms = {
            let r = super::tune::detrended(&input_settled);
            (r.iter().map(|v| v * v).sum::<f64>() / r.len().max(1) as f64).sqrt()
        };
        let axis_static = sigma > 0.0 && detrended_rms <= 3.0 * sigma;
        static_ish &= axis_static;
        let physical = needs_alpha && !paper_literal;
        axes.push(AxisResult {
            axis: *axis,
            gyro_column: gyros
                .iter()
                .find(|(a, _)| a == axis)
                .map(|(_, r)| r.spec.clone())
                .unwrap_or_default(),
            output_column: format!("{}[deg/s]", output_column(kind, *axis)),
            filter: spec.label(),
            r_deg2_s2: axis_noise
                .filter(|_| physical)
                .map(|n| n.r_rad2_s2 * DEG_PER_RAD * DEG_PER_RAD),
            q_deg2_s4: axis_noise
                .filter(|_| physical)
                .map(|n| n.q_rad2_s4 * DEG_PER_RAD * DEG_PER_RAD),
            steady_gain: gain,
            crossover_hz: filter.crossover_hz(),
            missing_gyro: if needs_alpha {
                run.missing_gyro
            } else {
                gyro.iter().filter(|v| !v.is_finite()).count() as u32
            },
            missing_accel: run.missing_accel,
            rejected: run.rejected,
            final_bias_deg_s2: run.final_bias_rad_s2.map(|b| b * DEG_PER_RAD),
            static_ish: axis_static,
            input_level_deg_s_rt_hz: li.as_ref().map(|s| s.paper_level_per_rt_hz * DEG_PER_RAD),
            output_level_deg_s_rt_hz: lo.as_ref().map(|s| s.paper_level_per_rt_hz * DEG_PER_RAD),
            level_ratio: li
                .as_ref()
                .zip(lo.as_ref())
                .map(|(i, o)| o.paper_level_per_rt_hz / i.paper_level_per_rt_hz),
            input_rms_deg_s: li.as_ref().map(|s| s.rms * DEG_PER_RAD),
            output_rms_deg_s: lo.as_ref().map(|s| s.rms * DEG_PER_RAD),
        });
        outputs.push(run.rate_rad_s);
        built.push(filter);
    }
    if !static_ish {
        let moving: Vec<String> = axes
            .iter()
            .filter(|a: &&AxisResult| !a.static_ish)
            .map(|a| a.axis.to_string())
            .collect();
        notes.push(format!(
            "the input of axis {} is not static (it varies more than 3 × the gyro's specified noise): its levels measure motion as well as noise",
            moving.join(", ")
        ));
    }

    let result = FilterResult {
        input: input.display_name(),
        platform: platform.name.clone(),
        kind: kind_name(kind).into(),
        noise_source,
        acceleration_source,
        sample_rate_hz: fs,
        samples: table.len(),
        duration_s: table.duration_s(),
        time_report: table.time_report.clone(),
        static_ish,
        axes,
        out: args.out.display().to_string(),
        report: args.report.as_ref().map(|p| p.display().to_string()),
        notes,
    };

    // The CSV: t, the columns read, α computed, the outputs.
    let times = table.times_s();
    let alpha_names: Vec<String> = alpha_computed
        .iter()
        .map(|(a, _)| format!("alpha_array_{a}"))
        .collect();
    let out_names: Vec<String> = result
        .axes
        .iter()
        .map(|a| output_column(kind, a.axis))
        .collect();
    let mut csv: Vec<CsvColumn<'_>> = vec![CsvColumn::new("t", Unit::Second, &times)];
    for c in &table.columns {
        let unit = match c.quantity {
            Quantity::AngularRate => Unit::DegPerSecond,
            Quantity::AngularAcceleration => Unit::DegPerSecond2,
            Quantity::Acceleration => Unit::MeterPerSecond2,
            _ => c.unit,
        };
        csv.push(CsvColumn::new(&c.name, unit, &c.values));
    }
    for (name, (_, v)) in alpha_names.iter().zip(&alpha_computed) {
        csv.push(CsvColumn::new(name, Unit::DegPerSecond2, v));
    }
    for (name, v) in out_names.iter().zip(&outputs) {
        csv.push(CsvColumn::new(name, Unit::DegPerSecond, v));
    }
    crate::io::csv_out::check_columns(&csv)?;
    let gzip = is_gzip(&args.out);

    let report = args.report.as_ref().map(|_| {
        let plots = make_plots(&result, &gyro_cols, &outputs, &built, fs);
        build_report(&result, &plots, &ctx.command_line)
    });

    if to_stdout {
        let stdout = std::io::stdout();
        let mut lock = std::io::BufWriter::with_capacity(1 << 20, stdout.lock());
        let mut files = OutputFiles::new();
        if let (Some(path), Some(report)) = (&args.report, &report) {
            let html = report.render();
            files.write(path, |w| w.write_all(html.as_bytes()))?;
        }
        write_maybe_gzip(&mut lock, gzip, |w| crate::io::csv_out::write_csv(w, &csv))
            .and_then(|_| lock.flush())
            .map_err(|cause| crate::io::OutputError::Io {
                path: PathBuf::from("<stdout>"),
                action: "write",
                cause,
            })?;
        files.commit()?;
    } else {
        let mut files = OutputFiles::new();
        files.write(&args.out, |w| {
            write_maybe_gzip(w, gzip, |w| crate::io::csv_out::write_csv(w, &csv))
        })?;
        if let (Some(path), Some(report)) = (&args.report, &report) {
            let html = report.render();
            files.write(path, |w| w.write_all(html.as_bytes()))?;
        }
        files.commit()?;
    }

    if ctx.json {
        crate::io::json::print_json(&result)?;
    } else {
        print_summary(&result, ctx, to_stdout);
    }
    Ok(())
}

fn axes_list(axes: &[Axis]) -> String {
    axes.iter()
        .map(|a| a.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map(|v| format!("{v:.digits$}"))
        .unwrap_or_else(|| "—".into())
}

/// The human summary: on standard output, or on standard error when the CSV goes there.
fn print_summary(r: &FilterResult, ctx: &Context, csv_on_stdout: bool) {
    let mut s = format!(
        "Filtered {} ({} samples, {:.2} s at {} Hz) with {}{}\n",
        r.input,
        r.samples,
        r.duration_s,
        r.sample_rate_hz,
        r.kind,
        r.noise_source
            .as_ref()
            .map(|n| format!("; R, Q from {n}"))
            .unwrap_or_default()
    );
    if let Some(a) = &r.acceleration_source {
        s.push_str(&format!("angular acceleration: {a}\n"));
    }
    s.push_str(&format!(
        "  {:<5} {:<22} {:>9} {:>8} {:>8} {:>8} {:>8} {:>12} {:>12} {:>7}\n",
        "axis",
        "output",
        "K",
        "fc [Hz]",
        "miss.g",
        "miss.a",
        "gated",
        "in °/s/√Hz",
        "out °/s/√Hz",
        "ratio"
    ));
    for a in &r.axes {
        s.push_str(&format!(
            "  {:<5} {:<22} {:>9} {:>8} {:>8} {:>8} {:>8} {:>12} {:>12} {:>7}\n",
            a.axis.to_string(),
            a.output_column,
            opt(a.steady_gain, 5),
            opt(a.crossover_hz, 2),
            a.missing_gyro,
            a.missing_accel,
            a.rejected,
            opt(a.input_level_deg_s_rt_hz, 6),
            opt(a.output_level_deg_s_rt_hz, 6),
            opt(a.level_ratio, 3),
        ));
    }
    for a in &r.axes {
        if let Some(b) = a.final_bias_deg_s2 {
            s.push_str(&format!(
                "  axis {}: estimated angular-acceleration bias {b:.4} °/s²\n",
                a.axis
            ));
        }
    }
    for n in &r.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    s.push_str(&format!("wrote {}", r.out));
    if let Some(rep) = &r.report {
        s.push_str(&format!(" and {rep}"));
    }
    s.push('\n');
    if csv_on_stdout {
        ctx.say(s.trim_end());
    } else if !ctx.quiet {
        print!("{s}");
    }
}

/// The data of the report's figures.
fn make_plots(
    r: &FilterResult,
    gyros: &[(Axis, &[f64])],
    outputs: &[Vec<f64>],
    filters: &[AxisFilter],
    fs: f64,
) -> FilterPlots {
    let n = gyros.first().map(|g| g.1.len()).unwrap_or(0);
    let skip = (fs as usize).min(n / 4);
    let m = ((2.0 * fs) as usize).min(n - skip);
    let mut p = FilterPlots {
        excerpt_time_s: (0..m).map(|k| (skip + k) as f64 / fs).collect(),
        ..FilterPlots::default()
    };
    let deg = |v: &[f64]| v.iter().map(|x| x * DEG_PER_RAD).collect::<Vec<f64>>();
    for ((axis, g), out) in gyros.iter().zip(outputs) {
        p.excerpt
            .push((*axis, deg(&g[skip..skip + m]), deg(&out[skip..skip + m])));
        let (gi, go) = (settled(g, fs), settled(out, fs));
        if gi.len() >= 64 && go.len() >= 64 {
            let nperseg = ((fs * 4.0) as usize)
                .next_power_of_two()
                .min((gi.len() / 4).next_power_of_two())
                .max(64)
                .min(gi.len().min(go.len()));
            let cfg = WelchConfig {
                nperseg: Some(nperseg),
                ..WelchConfig::default()
            };
            let np = gyroaid_analysis::progress::NoProgress;
            if let (Ok(si), Ok(so)) = (
                psd::welch(&gi, fs, &cfg, &np),
                psd::welch(&go, fs, &cfg, &np),
            ) {
                let asd = |s: &psd::Spectrum| {
                    s.power
                        .iter()
                        .skip(1)
                        .map(|v| v.sqrt() * DEG_PER_RAD)
                        .collect::<Vec<f64>>()
                };
                p.spectra.push(AxisSpectrum {
                    axis: *axis,
                    frequency_hz: si.frequency_hz.iter().skip(1).copied().collect(),
                    input_asd_deg_s_rt_hz: asd(&si),
                    output_asd_deg_s_rt_hz: asd(&so),
                });
            }
        }
    }
    if let (Some(f), Some(a)) = (filters.first(), r.axes.first()) {
        let lo: f64 = 0.1;
        let hi = 0.49 * fs;
        let k = 240;
        p.bode_freq_hz = (0..k)
            .map(|i| lo * (hi / lo).powf(i as f64 / (k - 1) as f64))
            .collect();
        for &freq in &p.bode_freq_hz {
            let resp = f.gyro_response(freq);
            p.bode_gain_db.push(20.0 * resp.gain.log10());
            p.bode_phase_deg.push(resp.phase_rad * DEG_PER_RAD);
        }
        p.bode_label = format!("{} (axis {})", a.filter, a.axis);
    }
    p
}

/// The report, from the result and the figures' data.
pub fn build_report(r: &FilterResult, p: &FilterPlots, command_line: &[String]) -> Report {
    let mut report = Report::new(format!("Filtered log {}", r.input));
    report.subtitle(format!(
        "{} filter on platform `{}`, {} samples at {} Hz",
        r.kind, r.platform, r.samples, r.sample_rate_hz
    ));
    report.condition("Filter", r.kind.clone());
    if let Some(n) = &r.noise_source {
        report.condition("R, Q from", n.clone());
    }
    if let Some(a) = &r.acceleration_source {
        report.condition("Angular acceleration", a.clone());
    }
    report.condition(
        "Time stamps",
        format!(
            "{} rows read, {} written; {} gaps, {} filled samples, {} duplicates dropped, {} irregular steps",
            r.time_report.rows_read,
            r.time_report.rows_out,
            r.time_report.gaps,
            r.time_report.filled_samples,
            r.time_report.duplicates,
            r.time_report.irregular_steps
        ),
    );
    report.command_line(command_line.iter().cloned());

    let mut t = RTable::new("Per axis");
    t.column("Axis", "")
        .column("Output", "")
        .column("R", "(°/s)²")
        .column("Q", "(°/s²)²")
        .column("Gain K", "")
        .column("Crossover", "Hz")
        .column("Missing gyro", "")
        .column("Missing α", "")
        .column("Gated", "")
        .column("Input level", "°/s/√Hz")
        .column("Output level", "°/s/√Hz")
        .column("Ratio", "");
    let num = |v: Option<f64>, d: usize| v.map(|v| Cell::num(v, d)).unwrap_or_else(Cell::empty);
    for a in &r.axes {
        t.row([
            Cell::text(a.axis.to_string()),
            Cell::text(&a.output_column),
            num(a.r_deg2_s2, 4),
            num(a.q_deg2_s4, 4),
            num(a.steady_gain, 4),
            num(a.crossover_hz, 3),
            Cell::text(a.missing_gyro.to_string()),
            Cell::text(a.missing_accel.to_string()),
            Cell::text(a.rejected.to_string()),
            num(a.input_level_deg_s_rt_hz, 3),
            num(a.output_level_deg_s_rt_hz, 3),
            num(a.level_ratio, 3),
        ]);
    }
    t.footnote(
        "Noise level as the paper measures it, RMS/√(fs/2), after the first second. It is the sensor's noise only when the log is static.",
    );
    {
        let s = report.section("Summary");
        s.table(t);
        if !r.static_ish {
            s.warning("The input is not static: the levels include the motion.");
        }
        for n in &r.notes {
            s.note(n.clone());
        }
    }
    {
        let s = report.section("Signals");
        for (axis, input, output) in &p.excerpt {
            let mut fig =
                Figure::time_series(format!("Axis {axis}"), PlotAxis::linear("Rate", "°/s"));
            fig.plot()
                .add(Series::line("input gyro", &p.excerpt_time_s, input).opacity(0.45))
                .line(format!("output ({})", r.kind), &p.excerpt_time_s, output);
            fig.caption("Two seconds after the start-up second.");
            s.figure(fig);
        }
        for sp in &p.spectra {
            let (f, i, o) = (
                &sp.frequency_hz,
                &sp.input_asd_deg_s_rt_hz,
                &sp.output_asd_deg_s_rt_hz,
            );
            let mut fig = Figure::psd(
                format!("Amplitude spectral density, axis {}", sp.axis),
                "°/s",
                Density::Amplitude,
            );
            fig.plot()
                .line("input gyro", f, i)
                .line(format!("output ({})", r.kind), f, o);
            fig.caption("Welch, periodic Hann, 50 % overlap, after the start-up second.");
            s.figure(fig);
        }
    }
    if !p.bode_freq_hz.is_empty() {
        let s = report.section("The filter");
        let mut fig = Figure::bode("Response from the gyro to the output");
        fig.bode_line(
            &p.bode_label,
            &p.bode_freq_hz,
            &p.bode_gain_db,
            &p.bode_phase_deg,
        );
        fig.caption(
            "Analytic response of the filter used. For the Kalman filters this is the gyro path only: the acceleration path fills in above the crossover, so the rate itself passes with gain 1.",
        );
        s.figure(fig);
    }
    report
}
