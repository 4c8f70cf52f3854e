//! The noise of records, as one result model: the Allan family (every estimator of
//! [`crate::allan`]) with confidence intervals for rate, frequency or phase data, and for rate
//! data (a gyro) also the Welch PSD, noise levels, the static check, the IEEE Std 952 terms
//! (slope-line readings and the weighted fit, compared) and the Kalman filter's `R`.
//!
//! Every column is analysed the same way ([`analyse`], in parallel over the columns):
//!
//! - each estimator asked for ([`NoiseConfig::kinds`]) at the τ set given, with 1-σ chi-square
//!   intervals; `τ` the record cannot support are dropped with a note, and an estimator the
//!   record is too short for gives no points and a note (never an error);
//! - rate data only: the Welch PSD of [`crate::psd`], the noise levels of [`crate::levels`]
//!   (mean, RMS about the mean, the paper's `RMS/√(fs/2)`, band density and RMS), the static
//!   check of [`crate::stationarity`] (a warning when the record moves), the IEEE-952 readings
//!   of [`ieee952::analyse`] on the overlapping Allan deviation (absent with a note when too few
//!   points), `R = (√2·N)²·fs/2` from the fitted `N` (or the slope reading), and the data of the
//!   report's Allan figure (the fitted model, the slope lines).
//!
//! Samples that are not finite (NaN gaps of a `filter --gaps fill` output) are not bridged:
//! the longest stretch where every column is finite is analysed, with a warning naming it.
//!
//! The model ([`NoiseAnalysis`]) carries its units in its field names (rate data: the degree
//! units of a datasheet, °/s, °/√h, °/h; the terms in SI beside, `si`) or, for the deviations,
//! in each run's `unit` ([`DataUnits`]).

use gyroaid_core::units::DEG_PER_RAD;
use rayon::prelude::*;
use serde::Serialize;

use crate::allan::{self, AllanKind, AllanOptions, AllanPoint, DataKind, TauSpec};
use crate::convert;
use crate::ieee952::{self, BIAS_INSTABILITY_FACTOR, Ieee952Terms, TermEstimate};
use crate::levels;
use crate::progress::{NoProgress, Progress};
use crate::psd::{self, Average, Detrend, Spectrum, WelchConfig, Window};
use crate::stationarity::{self, StaticCheck};

/// The units of a record's deviations, by [`DataKind`]: how SI values are shown and what
/// the CSV headers and the JSON say.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DataUnits {
    /// Unit of the rate-like deviations (ADEV, TOTDEV, Theo1, …): `deg/s` for rate data,
    /// `1` (fractional frequency) for frequency and phase data.
    pub rate: &'static str,
    /// Unit of the phase-like deviations (TDEV, TTOTDEV, TIE rms, MTIE): `deg` for rate data,
    /// `s` for frequency and phase data.
    pub phase: &'static str,
    /// Factor from the SI value to the shown one (rad → deg for rate data, 1 otherwise).
    #[serde(skip)]
    pub factor: f64,
}

impl DataUnits {
    /// The units of `data`: a rate in rad/s is shown in degrees; fractional frequency and
    /// phase in seconds (time error) as they are.
    pub fn of(data: DataKind) -> DataUnits {
        match data {
            DataKind::Rate => DataUnits {
                rate: "deg/s",
                phase: "deg",
                factor: DEG_PER_RAD,
            },
            DataKind::Frequency | DataKind::Phase => DataUnits {
                rate: "1",
                phase: "s",
                factor: 1.0,
            },
        }
    }

    /// The unit of estimator `kind`'s deviation.
    pub fn of_kind(self, kind: AllanKind) -> &'static str {
        if kind.in_phase_unit() {
            self.phase
        } else {
            self.rate
        }
    }
}

/// How the records are analysed.
#[derive(Debug, Clone)]
pub struct NoiseConfig {
    /// The Welch settings (the segment length set: see [`default_nperseg`]).
    pub welch: WelchConfig,
    /// Band of the mean density and the band RMS, Hz (within the Nyquist frequency).
    pub band_hz: [f64; 2],
    /// What the records hold.
    pub data: DataKind,
    /// The estimators to compute (in this order; the IEEE-952 terms of rate data always come
    /// from the overlapping Allan deviation, computed for them when not asked).
    pub kinds: Vec<AllanKind>,
    /// The averaging times.
    pub taus: TauSpec,
    /// The τ set as the caller names it (for the result).
    pub taus_label: String,
}

/// One record to analyse.
#[derive(Debug, Clone, Copy)]
pub struct NamedRecord<'a> {
    /// Its name (a column name).
    pub column: &'a str,
    /// Its header as written (with the unit).
    pub header: &'a str,
    /// The samples in SI: rad/s for [`DataKind::Rate`], fractional frequency, or phase
    /// (time error) in s.
    pub values: &'a [f64],
}

/// A step of the analysis, for messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The Welch PSD.
    Welch,
    /// Mean, RMS and the paper's level.
    Levels,
    /// The mean density over the band.
    BandDensity,
    /// The RMS over the band.
    BandRms,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stage::Welch => "Welch PSD",
            Stage::Levels => "noise levels",
            Stage::BandDensity => "band density",
            Stage::BandRms => "band RMS",
        })
    }
}

/// What went wrong analysing a record.
#[derive(Debug, thiserror::Error)]
pub enum ColumnNoiseError {
    /// A sample is NaN or infinite.
    #[error("column {column:?}: sample {index} (0-based) is not finite")]
    NonFinite {
        /// The record.
        column: String,
        /// The first such sample, 0-based.
        index: usize,
    },
    /// A step refused the record or the settings.
    #[error("column {column:?}: {stage}: {message}")]
    Stage {
        /// The record.
        column: String,
        /// The step.
        stage: Stage,
        /// What it said.
        message: String,
    },
}

/// The noise of every record, with the settings behind the numbers.
#[derive(Debug, Clone)]
pub struct NoiseAnalysis {
    /// The settings used.
    pub settings: NoiseSettings,
    /// One entry per record.
    pub columns: Vec<ColumnNoise>,
    /// Where the samples were not finite, the stretch analysed (`None`: every sample).
    pub stretch: Option<Stretch>,
}

/// The gap-free stretch analysed when a record holds non-finite samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Stretch {
    /// First sample analysed, 0-based.
    pub start: usize,
    /// One past the last sample analysed.
    pub end: usize,
    /// Samples of the records (the longest) that were not finite.
    pub non_finite: usize,
    /// Gaps (runs of non-finite samples).
    pub gaps: usize,
}

/// The data of one record's Allan figure beside its points: the weighted five-term fit at
/// every τ of the overlapping Allan deviation and the slope lines of the IEEE-952 readings.
#[derive(Debug, Clone, Default)]
pub struct AllanFigure {
    /// The τ of the model, s (those of the overlapping Allan deviation).
    pub tau_s: Vec<f64>,
    /// The fitted model at each τ, °/s (empty without a fit).
    pub model_deg_s: Vec<f64>,
    /// The slope lines of the readings present (N, K, B).
    pub slope_lines: Vec<SlopeLine>,
}

/// A line of slope `slope` through (`tau_s`, `deviation_deg_s`) on the Allan plot, marking a
/// slope-line reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlopeLine {
    /// The term's symbol (`N`, `K`, `B`).
    pub symbol: &'static str,
    /// Where the line is pinned, s.
    pub tau_s: f64,
    /// The deviation there, °/s.
    pub deviation_deg_s: f64,
    /// Its slope on the log–log plot.
    pub slope: f64,
    /// The term's value in datasheet units.
    pub value: f64,
    /// Those units (`°/√h`, `°/h/√h`, `°/h`).
    pub unit: &'static str,
}

/// The settings behind the numbers.
#[derive(Debug, Clone, Serialize)]
pub struct NoiseSettings {
    /// What the samples are (`rate`, `frequency`, `phase`).
    pub data: DataKind,
    /// The units of the deviations.
    pub units: DataUnits,
    /// Welch window name (rate data).
    pub window: String,
    /// Welch segment length, samples (0: no PSD, frequency or phase data).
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
    /// The estimators, by their short names (`oadev`, `tdev`, …); the first is `adev.csv`.
    pub kinds: Vec<&'static str>,
    /// The τ set as given.
    pub taus: String,
    /// Confidence level of the intervals.
    pub confidence: f64,
    /// Where the IEEE-952 terms come from (always the overlapping Allan deviation).
    pub terms_from: &'static str,
}

/// The noise of one column.
#[derive(Debug, Clone, Serialize)]
pub struct ColumnNoise {
    /// Column name as in the file.
    pub column: String,
    /// Header cell as written.
    pub header: String,
    /// Plain-language warnings (the record moves; gaps skipped).
    pub warnings: Vec<String>,
    /// The static check (rate data; `None` for frequency and phase data).
    pub static_check: Option<StaticCheck>,
    /// One run per estimator asked for, in the order asked.
    pub deviations: Vec<DeviationRun>,
    /// The gyro part (rate data only), flattened into the JSON.
    #[serde(flatten)]
    pub rate: Option<RateNoise>,
}

/// The part of a column's noise that only rate data (a gyro) has, in degree units.
#[derive(Debug, Clone, Serialize)]
pub struct RateNoise {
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
    /// The data of the Allan figure beside the points (not in the JSON).
    #[serde(skip)]
    pub figure: AllanFigure,
    /// IEEE-952 slope-line readings (from the overlapping Allan deviation; absent with a note
    /// in `terms_notes` when there are too few points).
    pub slope_readings: Option<Terms>,
    /// IEEE-952 weighted least-squares fit of the five-term model (absent likewise).
    pub fit: Option<FitOut>,
    /// Per term, the slope reading and the fit side by side.
    pub comparison: Vec<ComparisonOut>,
    /// `consistent` (both readings agree and the model fits), or what disagrees.
    pub verdict: String,
    /// Findings of the readings: what is absent and why, disagreements, misfit.
    pub terms_notes: Vec<String>,
    /// The Kalman filter's per-sample gyro variance from the angle random walk.
    pub filter_r: Option<FilterR>,
}

/// One estimator over the τ set.
#[derive(Debug, Clone, Serialize)]
pub struct DeviationRun {
    /// Its short name (`oadev`, `tdev`, `theo1`, …).
    pub kind: &'static str,
    /// The unit of `deviation`, `ci_low`, `ci_high` (`deg/s`, `deg`, `1`, `s`).
    pub unit: &'static str,
    /// The points, by τ.
    pub points: Vec<DeviationPoint>,
    /// Requested τ left out and why; why there are no points at all.
    pub notes: Vec<String>,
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

/// One averaging time, in the unit of its run.
#[derive(Debug, Clone, Serialize)]
pub struct DeviationPoint {
    /// τ, s.
    pub tau_s: f64,
    /// Averaging factor.
    pub m: usize,
    /// Terms in the sum.
    pub n: usize,
    /// The deviation.
    pub deviation: f64,
    /// Lower bound of the 1-σ interval.
    pub ci_low: Option<f64>,
    /// Upper bound of the 1-σ interval.
    pub ci_high: Option<f64>,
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
    /// The fitted terms (uncertainties include the model misfit).
    pub terms: Terms,
    /// Reduced χ² of the fit with the points' own uncertainties.
    pub reduced_chi2: f64,
    /// Relative model error added to every point's uncertainty (0: none needed).
    pub model_error: f64,
    /// Points used.
    pub points: usize,
    /// Whether the fitted curve is within its tolerance of the measured deviation over the
    /// τ range of every term.
    pub fits: bool,
    /// Per term, the worst misfit over the τ range it rests on.
    pub checks: Vec<ieee952::TermFitCheck>,
    /// Terms held at the ceiling the measured curve sets (e.g. `B ≤ σ_min/0.664`).
    pub at_ceiling: Vec<&'static str>,
}

/// A term read both ways, in datasheet units.
#[derive(Debug, Clone, Serialize)]
pub struct ComparisonOut {
    /// `N`, `B`, `K`, `Q` or `R`.
    pub term: &'static str,
    /// The datasheet unit of `slope` and `fit`.
    pub unit: &'static str,
    /// The slope-line reading and its 1-σ uncertainty.
    pub slope: Option<[f64; 2]>,
    /// The fitted value and its 1-σ uncertainty.
    pub fit: Option<[f64; 2]>,
    /// Their distance in combined standard uncertainties.
    pub z: Option<f64>,
    /// Whether they agree within 2 combined standard uncertainties.
    pub agree: Option<bool>,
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

/// The default Welch segment: the largest power of two ≤ 16384 giving ≥ 8 segments (at
/// least 256 samples, never more than the record).
pub fn default_nperseg(n: usize) -> usize {
    let mut p = 256usize;
    while p * 2 <= 16384 && p * 2 * 8 <= n {
        p *= 2;
    }
    p.min(n)
}

/// The longest stretch `[start, end)` where every record is finite, and what lies outside
/// (`None` when every sample is finite).
pub fn finite_stretch(records: &[NamedRecord<'_>]) -> Option<Stretch> {
    let len = records.iter().map(|r| r.values.len()).min().unwrap_or(0);
    let finite = |i: usize| records.iter().all(|r| r.values[i].is_finite());
    let non_finite = (0..len).filter(|&i| !finite(i)).count();
    if non_finite == 0 {
        return None;
    }
    let (mut best, mut start, mut gaps, mut in_gap) = ((0, 0), 0, 0, false);
    for i in 0..=len {
        if i == len || !finite(i) {
            if i - start > best.1 - best.0 {
                best = (start, i);
            }
            start = i + 1;
            if i < len && !in_gap {
                gaps += 1;
            }
            in_gap = i < len;
        } else {
            in_gap = false;
        }
    }
    Some(Stretch {
        start: best.0,
        end: best.1,
        non_finite,
        gaps,
    })
}

/// Analyses every record at `sample_rate_hz` (see the module docs). Progress counts records;
/// a single record reports the steps inside it instead (the every-τ sums of a long record are
/// most of the run).
pub fn analyse(
    records: &[NamedRecord<'_>],
    sample_rate_hz: f64,
    config: &NoiseConfig,
    progress: &dyn Progress,
) -> Result<NoiseAnalysis, ColumnNoiseError> {
    let fs = sample_rate_hz;
    let stretch = finite_stretch(records);
    let cut: Vec<NamedRecord<'_>> = records
        .iter()
        .map(|r| NamedRecord {
            values: match stretch {
                Some(s) => &r.values[s.start..s.end],
                None => r.values,
            },
            ..*r
        })
        .collect();
    if let Some(s) = stretch
        && s.end - s.start < 2
    {
        return Err(ColumnNoiseError::NonFinite {
            column: records[0].column.to_string(),
            index: s.start,
        });
    }
    let gap_warning = stretch.map(|s| {
        format!(
            "{} samples in {} gaps are not finite (NaN); gaps are not bridged: only the longest gap-free stretch, samples {}..{} ({:.6} s from t = {:.6} s), is analysed",
            s.non_finite,
            s.gaps,
            s.start,
            s.end,
            (s.end - s.start) as f64 / fs,
            s.start as f64 / fs
        )
    });

    let per_column: Vec<Result<(ColumnNoise, Option<Spectrum>), ColumnNoiseError>> =
        if cut.len() == 1 {
            vec![analyse_column(&cut[0], fs, config, progress)]
        } else {
            // The columns are independent: analyse them in parallel (each step is parallel
            // inside too, rayon shares the cores). Progress counts columns.
            progress.start(cut.len() as u64, "noise analysis");
            let r = cut
                .par_iter()
                .map(|rec| {
                    let r = analyse_column(rec, fs, config, &NoProgress);
                    progress.advance(1);
                    r
                })
                .collect();
            progress.finish();
            r
        };
    let mut columns = Vec::new();
    let mut first_spectrum = None;
    for r in per_column {
        let (mut c, s) = r?;
        if first_spectrum.is_none() {
            first_spectrum = s;
        }
        if let Some(w) = &gap_warning {
            c.warnings.push(w.clone());
        }
        columns.push(c);
    }
    let s = first_spectrum.as_ref();
    Ok(NoiseAnalysis {
        settings: NoiseSettings {
            data: config.data,
            units: DataUnits::of(config.data),
            window: window_name(&config.welch.window),
            nperseg: s.map_or(0, |s| s.nperseg),
            noverlap: s.map_or(0, |s| s.noverlap),
            segments: s.map_or(0, |s| s.segments),
            resolution_hz: s.map_or(f64::NAN, |s| s.resolution_hz()),
            enbw_hz: s.map_or(f64::NAN, |s| s.enbw_hz),
            detrend: config.welch.detrend,
            average: config.welch.average,
            band_hz: config.band_hz,
            kinds: config.kinds.iter().map(|k| k.name()).collect(),
            taus: config.taus_label.clone(),
            confidence: allan::ci::ONE_SIGMA,
            terms_from: "oadev",
        },
        columns,
        stretch,
    })
}

/// One estimator's run, its dropped τ and refusals as notes (never an error: a record too
/// short for the estimator gives no points).
fn deviation_run(
    values: &[f64],
    data: DataKind,
    fs: f64,
    kind: AllanKind,
    taus: &TauSpec,
    progress: &dyn Progress,
    scratch: &mut Vec<f64>,
) -> (DeviationRun, Vec<AllanPoint>) {
    let opts = AllanOptions {
        kind,
        taus: taus.clone(),
        confidence: Some(allan::ci::ONE_SIGMA),
    };
    let units = DataUnits::of(data);
    let (points, mut notes) =
        match allan::compute_run_with_scratch(values, data, fs, &opts, progress, scratch) {
            Ok(run) => (
                run.points,
                run.dropped.iter().map(|d| d.note()).collect::<Vec<_>>(),
            ),
            Err(e) => (Vec::new(), vec![format!("no {}: {e}", kind.name())]),
        };
    if points.is_empty() && notes.is_empty() {
        notes.push(format!(
            "no {}: the record supports none of the requested τ",
            kind.name()
        ));
    }
    let run = DeviationRun {
        kind: kind.name(),
        unit: units.of_kind(kind),
        points: points.iter().map(|p| point_out(p, units.factor)).collect(),
        notes,
    };
    (run, points)
}

fn analyse_column(
    record: &NamedRecord<'_>,
    fs: f64,
    config: &NoiseConfig,
    progress: &dyn Progress,
) -> Result<(ColumnNoise, Option<Spectrum>), ColumnNoiseError> {
    let (name, x) = (record.column, record.values);
    let mut scratch = Vec::new();
    let mut deviations = Vec::new();
    let mut oadev_points = None;
    for &kind in &config.kinds {
        let (run, points) = deviation_run(
            x,
            config.data,
            fs,
            kind,
            &config.taus,
            progress,
            &mut scratch,
        );
        if kind == AllanKind::Overlapping && oadev_points.is_none() {
            oadev_points = Some(points);
        }
        deviations.push(run);
    }
    let mut column = ColumnNoise {
        column: name.to_string(),
        header: record.header.to_string(),
        warnings: Vec::new(),
        static_check: None,
        deviations,
        rate: None,
    };
    if config.data != DataKind::Rate {
        return Ok((column, None));
    }
    let oadev = oadev_points.unwrap_or_else(|| {
        deviation_run(
            x,
            DataKind::Rate,
            fs,
            AllanKind::Overlapping,
            &config.taus,
            progress,
            &mut scratch,
        )
        .1
    });
    let check = stationarity::check(x);
    if let Some(w) = check.and_then(|c| c.warning()) {
        column.warnings.push(w);
    }
    column.static_check = check;
    let (rate, spectrum) =
        rate_noise(x, fs, config, &oadev, progress).map_err(|(stage, message)| {
            ColumnNoiseError::Stage {
                column: name.to_string(),
                stage,
                message,
            }
        })?;
    column.rate = Some(rate);
    Ok((column, Some(spectrum)))
}

/// The gyro part of a rate record: levels, PSD, IEEE-952 readings and `R`.
fn rate_noise(
    x_rad_s: &[f64],
    fs: f64,
    config: &NoiseConfig,
    oadev: &[AllanPoint],
    progress: &dyn Progress,
) -> Result<(RateNoise, Spectrum), (Stage, String)> {
    let err = |stage: Stage| move |e: &dyn std::fmt::Display| (stage, e.to_string());
    let band = config.band_hz;
    let spectrum =
        psd::welch(x_rad_s, fs, &config.welch, progress).map_err(|e| err(Stage::Welch)(&e))?;
    let summary = levels::summary(x_rad_s, fs).map_err(|e| err(Stage::Levels)(&e))?;
    let band_density = levels::band_density(&spectrum, band[0], band[1])
        .map_err(|e| err(Stage::BandDensity)(&e))?;
    let band_rms =
        levels::band_rms(&spectrum, band[0], band[1]).map_err(|e| err(Stage::BandRms)(&e))?;

    let terms = ieee952::analyse(oadev);
    let fit_terms = terms.fit.as_ref().map(|f| &f.terms);
    let filter_r = fit_terms
        .and_then(|t| t.angle_random_walk)
        .map(|e| ("fit", e))
        .or(terms
            .slope_readings
            .as_ref()
            .and_then(|s| s.angle_random_walk)
            .map(|e| ("slope", e)))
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
    let verdict = if terms.consistent() {
        "consistent: the slope-line readings and the fit agree within their uncertainties and the five-term model fits the curve where each term rests".to_string()
    } else if terms.fit.is_none() {
        "no fit: too few Allan points".to_string()
    } else if terms.slope_readings.is_none() {
        "fit only: too few Allan points for the slope-line readings".to_string()
    } else {
        "not consistent: the slope-line readings and the fit disagree, or the five-term model misses the curve where a term rests (terms_notes say where)".to_string()
    };
    let comparison = terms
        .comparison
        .iter()
        .map(|c| {
            let shown = |e: Option<TermEstimate>| {
                e.map(|e| {
                    [
                        c.term.display_value(e.value),
                        c.term.display_value(e.uncertainty),
                    ]
                })
            };
            ComparisonOut {
                term: c.term.symbol(),
                unit: c.term.display_unit(),
                slope: shown(c.slope),
                fit: shown(c.fit),
                z: c.z,
                agree: c.agree,
            }
        })
        .collect();
    let d = DEG_PER_RAD;
    let figure = allan_figure(oadev, terms.fit.as_ref(), terms.slope_readings.as_ref());
    let rate = RateNoise {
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
        figure,
        slope_readings: terms.slope_readings.as_ref().map(terms_out),
        fit: terms.fit.as_ref().map(|f| FitOut {
            terms: terms_out(&f.terms),
            reduced_chi2: f.reduced_chi2,
            model_error: f.model_error,
            points: f.points,
            fits: f.fits,
            checks: f.checks.clone(),
            at_ceiling: f.at_ceiling.iter().map(|t| t.symbol()).collect(),
        }),
        comparison,
        verdict,
        terms_notes: terms.notes.clone(),
        filter_r,
    };
    Ok((rate, spectrum))
}

/// The Allan figure's data (see [`AllanFigure`]): the model from the fitted SI terms, and the
/// lines of the slope readings: `N` on the −½ line at τ = 1 s, `K` on the +½ line at τ = 3 s,
/// `B` flat at its ADEV floor `0.664·B`.
fn allan_figure(
    oadev: &[AllanPoint],
    fit: Option<&ieee952::Ieee952Fit>,
    slope: Option<&Ieee952Terms>,
) -> AllanFigure {
    let tau_s: Vec<f64> = oadev.iter().map(|p| p.tau_s).collect();
    let model_deg_s = fit
        .map(|fit| {
            tau_s
                .iter()
                .map(|&tau| fit.model_adev(tau) * DEG_PER_RAD)
                .collect()
        })
        .unwrap_or_default();
    let mut slope_lines = Vec::new();
    let Some(slope) = slope else {
        return AllanFigure {
            tau_s,
            model_deg_s,
            slope_lines,
        };
    };
    if let Some(n) = slope.angle_random_walk {
        slope_lines.push(SlopeLine {
            symbol: "N",
            tau_s: 1.0,
            deviation_deg_s: n.value * DEG_PER_RAD,
            slope: -0.5,
            value: convert::rad_rt_s_to_deg_rt_h(n.value),
            unit: "°/√h",
        });
    }
    if let Some(k) = slope.rate_random_walk {
        slope_lines.push(SlopeLine {
            symbol: "K",
            tau_s: 3.0,
            deviation_deg_s: k.value * DEG_PER_RAD,
            slope: 0.5,
            value: convert::rad_s_rt_s_to_deg_h_rt_h(k.value),
            unit: "°/h/√h",
        });
    }
    if let Some(b) = slope.bias_instability {
        slope_lines.push(SlopeLine {
            symbol: "B",
            tau_s: b.tau_min_s,
            deviation_deg_s: b.value * BIAS_INSTABILITY_FACTOR * DEG_PER_RAD,
            slope: 0.0,
            value: convert::rad_s_to_deg_h(b.value),
            unit: "°/h",
        });
    }
    AllanFigure {
        tau_s,
        model_deg_s,
        slope_lines,
    }
}

/// The name of a Welch window as the settings show it (`hann`, `hamming`, ...).
fn window_name(w: &Window) -> String {
    match w {
        Window::Hann => "hann",
        Window::Hamming => "hamming",
        Window::Blackman => "blackman",
        Window::Flattop => "flattop",
        Window::Bartlett => "bartlett",
        Window::Boxcar => "boxcar",
        Window::Tukey(alpha) => return format!("tukey({alpha})"),
        Window::Custom(_) => "custom",
    }
    .to_string()
}

/// A point in display units (`d`: the factor of [`DataUnits`]).
fn point_out(p: &AllanPoint, d: f64) -> DeviationPoint {
    DeviationPoint {
        tau_s: p.tau_s,
        m: p.m,
        n: p.n,
        deviation: p.deviation * d,
        ci_low: p.ci_low.map(|v| v * d),
        ci_high: p.ci_high.map(|v| v * d),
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
