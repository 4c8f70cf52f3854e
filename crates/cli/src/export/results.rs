//! The results as a command hands them to its exporters, when the analysis result needs the
//! command's context beside it: the log it read (name, samples, time report) and the files it
//! wrote. Each struct is also the command's JSON (`--json`, `results.json`): keys carry their
//! units.

use gyroaid_analysis::column_noise::{ColumnNoise, NoiseAnalysis, NoiseSettings, Stretch};
use gyroaid_analysis::delay::{AutoFrequency, DelayMeasurement, SignalDelay};
use gyroaid_analysis::log_filter::{AccelerationOrigin, AxisFiltered, FilteredLog, NoiseOrigin};
use gyroaid_analysis::platform::NoiseSource;
use gyroaid_analysis::tune::{AxisTune, QSource, Tuning};
use serde::Serialize;

use crate::io::{Table, TimeReport};

/// The result of `gyroaid filter`.
#[derive(Debug, Clone, Serialize)]
pub struct FilterResult {
    /// The log.
    pub input: String,
    /// The platform's name.
    pub platform: String,
    /// The filter as `--filter` spells it, every value filled in (`kalman`,
    /// `butterworth:2:25`, `optimal:rate`, `smoother:40`, `pt1:80+notch:220:40`).
    pub kind: String,
    /// The filter in words (the first axis's; each axis's `settings` has the values).
    pub settings: String,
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
    /// Whether the log was read, filtered and written in blocks (in the memory of a block)
    /// rather than read whole (docs/cli.md, `filter`).
    pub streamed: bool,
    /// Whether the input of every axis looks static (detrended RMS within 3 × the gyro's
    /// specified per-sample σ): the noise levels are then the sensor's noise.
    pub static_ish: bool,
    /// Per axis.
    pub axes: Vec<AxisFiltered>,
    /// The CSV written.
    pub out: String,
    /// The report written.
    pub report: Option<String>,
    /// Remarks and warnings.
    pub notes: Vec<String>,
}

/// What [`FilterResult`] reports of the log filtered: a table in memory, or a streamed read.
#[derive(Debug, Clone)]
pub struct LogShape {
    /// The input's display name.
    pub source: String,
    /// Rows filtered (after the time window).
    pub samples: usize,
    /// From the first to the last row filtered, s.
    pub duration_s: f64,
    /// The time check of the whole log.
    pub time_report: TimeReport,
    /// Whether the log was read, filtered and written in blocks.
    pub streamed: bool,
}

impl LogShape {
    /// The shape of a table read into memory.
    pub fn of(table: &Table) -> Self {
        LogShape {
            source: table.source.clone(),
            samples: table.len(),
            duration_s: table.duration_s(),
            time_report: table.time_report.clone(),
            streamed: false,
        }
    }
}

impl FilterResult {
    /// The filtered log `log` of the log `table` describes (read from `input` on
    /// `platform`), written to `out` (and `report`); `notes` of the reading come before the
    /// analysis's.
    pub fn new(
        log: &FilteredLog,
        table: LogShape,
        platform: &str,
        out: String,
        report: Option<String>,
        mut notes: Vec<String>,
    ) -> Self {
        notes.extend(log.notes.iter().cloned());
        FilterResult {
            input: table.source,
            platform: platform.to_string(),
            kind: log.spec.clone(),
            settings: log
                .axes
                .first()
                .map(|a| a.filter.clone())
                .unwrap_or_default(),
            noise_source: log.noise.as_ref().map(describe_noise),
            acceleration_source: log.acceleration.as_ref().map(describe_acceleration),
            sample_rate_hz: log.sample_rate_hz,
            samples: table.samples,
            duration_s: table.duration_s,
            time_report: table.time_report,
            streamed: table.streamed,
            static_ish: log.static_ish,
            axes: log.axes.clone(),
            out,
            report,
            notes,
        }
    }
}

/// Where `R` and `Q` came from, in the words of the command line.
pub fn describe_noise(origin: &NoiseOrigin) -> String {
    match origin {
        NoiseOrigin::Given { .. } => "flags --r-deg2-s2, --q-deg2-s4".into(),
        NoiseOrigin::PaperLiteral | NoiseOrigin::Platform(NoiseSource::PaperLiteral) => {
            "paper-literal: R = 35, Q = 0.3 per step, Γ = 1".into()
        }
        NoiseOrigin::Measured { log, q_source, .. } => {
            format!("measured on the static log {log} (R from the gyro, Q from the {q_source})")
        }
        NoiseOrigin::Platform(NoiseSource::Specs) => "the platform's specifications".into(),
        NoiseOrigin::Platform(NoiseSource::Explicit { .. }) => {
            "the platform file's [filter] r_deg2_s2, q_deg2_s4".into()
        }
    }
}

/// Where the angular acceleration came from, in words.
pub fn describe_acceleration(origin: &AccelerationOrigin) -> String {
    match origin {
        AccelerationOrigin::Records(columns) => format!(
            "columns {}",
            columns
                .iter()
                .map(|(a, c)| format!("{a}: {c}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        AccelerationOrigin::Array(columns) => format!(
            "accelerometer array ({}), least squares, centripetal term from the gyros",
            columns.join(", ")
        ),
    }
}

/// The result of `gyroaid tune`.
#[derive(Debug, Clone, Serialize)]
pub struct TuneResult {
    /// The log.
    pub input: String,
    /// The platform's name.
    pub platform: String,
    /// The log's sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Samples used.
    pub samples: usize,
    /// Duration of the log, s.
    pub duration_s: f64,
    /// What the time check found.
    pub time_report: TimeReport,
    /// Where `Q` came from: `"accelerometers"` or `"specs"`.
    pub q_source: QSource,
    /// Per axis.
    pub axes: Vec<AxisTune>,
    /// The `[filter]` table to paste into the platform file (mean over the axes).
    pub filter_toml: String,
    /// Warnings and remarks.
    pub notes: Vec<String>,
}

impl TuneResult {
    /// The tuning of `table` on `platform`; `notes` of the reading come before the
    /// analysis's.
    pub fn new(tuning: &Tuning, table: &Table, platform: &str, mut notes: Vec<String>) -> Self {
        notes.extend(tuning.notes.iter().cloned());
        TuneResult {
            input: table.source.clone(),
            platform: platform.to_string(),
            sample_rate_hz: tuning.sample_rate_hz,
            samples: table.len(),
            duration_s: table.duration_s(),
            time_report: table.time_report.clone(),
            q_source: tuning.q_source,
            axes: tuning.axes.clone(),
            filter_toml: super::toml::filter_table(tuning, &table.source),
            notes,
        }
    }
}

/// The result of `gyroaid noise`.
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
    /// With non-finite samples (NaN gaps), the gap-free stretch analysed (`null`: all).
    pub analysed: Option<Stretch>,
    /// One entry per analysed column.
    pub columns: Vec<ColumnNoise>,
}

impl NoiseResult {
    /// The analysis of the columns of `table`.
    pub fn new(table: &Table, analysis: NoiseAnalysis) -> Self {
        let n = table.len();
        NoiseResult {
            source: table.source.clone(),
            samples: n,
            sample_rate_hz: table.sample_rate_hz,
            duration_s: n as f64 / table.sample_rate_hz,
            time_report: table.time_report.clone(),
            settings: analysis.settings,
            analysed: analysis.stretch,
            columns: analysis.columns,
        }
    }
}

/// The result of `gyroaid delay`.
#[derive(Debug, Clone, Serialize)]
pub struct DelayResult {
    /// The log as named.
    pub source: String,
    /// Samples per column.
    pub samples: usize,
    /// Sample rate used, Hz.
    pub sample_rate_hz: f64,
    /// What the time check found.
    pub time_report: TimeReport,
    /// The reference column.
    pub reference: String,
    /// The dominant frequency found with `--auto`.
    pub auto_frequency: Option<AutoFrequency>,
    /// One entry per signal column.
    pub signals: Vec<SignalDelay>,
}

impl DelayResult {
    /// The delays measured on `table` (its first column the reference).
    pub fn new(table: &Table, measured: DelayMeasurement) -> Self {
        DelayResult {
            source: table.source.clone(),
            samples: table.len(),
            sample_rate_hz: table.sample_rate_hz,
            time_report: table.time_report.clone(),
            reference: table.columns[0].name.clone(),
            auto_frequency: measured.auto_frequency,
            signals: measured.signals,
        }
    }
}

/// What `gyroaid simulate` did.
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
