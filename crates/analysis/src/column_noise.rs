//! The noise of rate records, as one result model: Welch PSD, noise levels, the Allan family
//! with confidence intervals, the IEEE Std 952 terms (slope-line readings and the weighted fit)
//! and the Kalman filter's `R` that follows from the angle random walk.
//!
//! Every column is analysed the same way ([`analyse`], in parallel over the columns):
//!
//! - the Welch PSD of [`crate::psd`] with the caller's settings, and the noise levels of
//!   [`crate::levels`] (mean, RMS about the mean, the paper's `RMS/√(fs/2)`, the mean density
//!   and the RMS over a band);
//! - the overlapping Allan deviation (the IEEE-952 terms always come from it) and the deviation
//!   asked for ([`Deviation`]), at the τ set given, with 1-σ chi-square intervals;
//! - the IEEE-952 slope-line readings and the weighted fit of the five-term model
//!   ([`crate::ieee952`]), and `R = (√2·N)²·fs/2` from the fitted `N` (or the slope reading);
//! - the data of the report's Allan figure: the fitted model at every τ and the slope lines.
//!
//! The model ([`NoiseAnalysis`]) carries its units in its field names, in the degree units of a
//! datasheet (°/s, °/√h, °/h); the terms in SI are kept beside (`si`).

use gyroaid_core::units::DEG_PER_RAD;
use rayon::prelude::*;
use serde::Serialize;

use crate::allan::{self, AllanKind, AllanOptions, AllanPoint, DataKind, TauSpec};
use crate::convert;
use crate::ieee952::{self, BIAS_INSTABILITY_FACTOR, Ieee952Terms, TermEstimate};
use crate::levels;
use crate::progress::{NoProgress, Progress};
use crate::psd::{self, Average, Detrend, Spectrum, WelchConfig, Window};

/// Which deviation of the Allan family is shown, by its usual abbreviation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Deviation {
    /// Overlapping Allan deviation (the IEEE-952 terms always come from it).
    Oadev,
    /// Modified Allan deviation.
    Mdev,
    /// Overlapping Hadamard deviation (blind to a rate ramp).
    Ohdev,
    /// Non-overlapping Allan deviation.
    Adev,
}

impl Deviation {
    /// The estimator.
    pub fn kind(self) -> AllanKind {
        match self {
            Deviation::Oadev => AllanKind::Overlapping,
            Deviation::Mdev => AllanKind::Modified,
            Deviation::Ohdev => AllanKind::OverlappingHadamard,
            Deviation::Adev => AllanKind::Allan,
        }
    }

    /// `oadev`, `mdev`, `ohdev`, `adev`.
    pub fn name(self) -> &'static str {
        match self {
            Deviation::Oadev => "oadev",
            Deviation::Mdev => "mdev",
            Deviation::Ohdev => "ohdev",
            Deviation::Adev => "adev",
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
    /// The deviation shown beside the overlapping Allan deviation.
    pub deviation: Deviation,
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
    /// The rates, rad/s.
    pub rate_rad_s: &'a [f64],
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
    /// The overlapping Allan deviation.
    Allan,
    /// The deviation asked for.
    Deviation,
    /// The IEEE-952 slope-line readings.
    SlopeReadings,
    /// The IEEE-952 fit.
    Fit,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stage::Welch => "Welch PSD",
            Stage::Levels => "noise levels",
            Stage::BandDensity => "band density",
            Stage::BandRms => "band RMS",
            Stage::Allan => "Allan deviation",
            Stage::Deviation => "deviation",
            Stage::SlopeReadings => "IEEE-952 slope readings (record too short?)",
            Stage::Fit => "IEEE-952 fit",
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
}

/// The data of one record's Allan figure beside its points: the weighted five-term fit at
/// every τ and the slope lines of the IEEE-952 readings.
#[derive(Debug, Clone, Default)]
pub struct AllanFigure {
    /// The fitted model at each τ of the deviation shown, °/s.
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
    /// The deviation shown (`adev.csv`).
    pub kind: Deviation,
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
    /// The data of the Allan figure beside the points (not in the JSON).
    #[serde(skip)]
    pub figure: AllanFigure,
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

/// The default Welch segment: the largest power of two ≤ 16384 giving ≥ 8 segments (at
/// least 256 samples, never more than the record).
pub fn default_nperseg(n: usize) -> usize {
    let mut p = 256usize;
    while p * 2 <= 16384 && p * 2 * 8 <= n {
        p *= 2;
    }
    p.min(n)
}

/// Analyses every record at `sample_rate_hz` (see the module docs); progress counts records.
pub fn analyse(
    records: &[NamedRecord<'_>],
    sample_rate_hz: f64,
    config: &NoiseConfig,
    progress: &dyn Progress,
) -> Result<NoiseAnalysis, ColumnNoiseError> {
    let fs = sample_rate_hz;
    let kind = config.deviation.kind();

    // The columns are independent: analyse them in parallel (each step is parallel inside too,
    // rayon shares the cores). Progress is reported for the whole run, not per column.
    progress.start(records.len() as u64, "noise analysis");
    let per_column: Vec<Result<(ColumnNoise, Spectrum), ColumnNoiseError>> = records
        .par_iter()
        .map(|rec| {
            let r = analyse_column(rec, fs, config, kind, &NoProgress);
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
    let s = first_spectrum.expect("at least one record is given");
    Ok(NoiseAnalysis {
        settings: NoiseSettings {
            window: window_name(&config.welch.window),
            nperseg: s.nperseg,
            noverlap: s.noverlap,
            segments: s.segments,
            resolution_hz: s.resolution_hz(),
            enbw_hz: s.enbw_hz,
            detrend: config.welch.detrend,
            average: config.welch.average,
            band_hz: config.band_hz,
            kind: config.deviation,
            taus: config.taus_label.clone(),
            confidence: allan::ci::ONE_SIGMA,
            terms_from: "oadev",
        },
        columns,
    })
}

fn analyse_column(
    record: &NamedRecord<'_>,
    fs: f64,
    config: &NoiseConfig,
    kind: AllanKind,
    progress: &dyn Progress,
) -> Result<(ColumnNoise, Spectrum), ColumnNoiseError> {
    let (name, x_rad_s) = (record.column, record.rate_rad_s);
    if let Some(index) = x_rad_s.iter().position(|v| !v.is_finite()) {
        return Err(ColumnNoiseError::NonFinite {
            column: name.to_string(),
            index,
        });
    }
    let err = |stage: Stage| {
        move |e: &dyn std::fmt::Display| ColumnNoiseError::Stage {
            column: name.to_string(),
            stage,
            message: e.to_string(),
        }
    };
    let band = config.band_hz;
    let taus = &config.taus;
    let spectrum =
        psd::welch(x_rad_s, fs, &config.welch, progress).map_err(|e| err(Stage::Welch)(&e))?;
    let summary = levels::summary(x_rad_s, fs).map_err(|e| err(Stage::Levels)(&e))?;
    let band_density = levels::band_density(&spectrum, band[0], band[1])
        .map_err(|e| err(Stage::BandDensity)(&e))?;
    let band_rms =
        levels::band_rms(&spectrum, band[0], band[1]).map_err(|e| err(Stage::BandRms)(&e))?;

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
    .map_err(|e| err(Stage::Allan)(&e))?;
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
        .map_err(|e| err(Stage::Deviation)(&e))?
    };
    let slope = ieee952::slope_readings(&oadev).map_err(|e| err(Stage::SlopeReadings)(&e))?;
    let fit = ieee952::fit(&oadev).map_err(|e| err(Stage::Fit)(&e))?;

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
    let deviation: Vec<DeviationPoint> = shown.iter().map(point_out).collect();
    let figure = allan_figure(&deviation, &fit.terms, &slope);
    let column = ColumnNoise {
        column: name.to_string(),
        header: record.header.to_string(),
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
        deviation,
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

/// The Allan figure's data (see [`AllanFigure`]): the model from the fitted SI terms, and the
/// lines of the slope readings: `N` on the −½ line at τ = 1 s, `K` on the +½ line at τ = 3 s,
/// `B` flat at its ADEV floor `0.664·B`.
fn allan_figure(
    deviation: &[DeviationPoint],
    fit: &Ieee952Terms,
    slope: &Ieee952Terms,
) -> AllanFigure {
    let model_deg_s = deviation
        .iter()
        .map(|p| {
            [
                &fit.quantization,
                &fit.angle_random_walk,
                &fit.bias_instability,
                &fit.rate_random_walk,
                &fit.rate_ramp,
            ]
            .iter()
            .filter_map(|o| o.map(|e| e.value * e.value * e.term.basis(p.tau_s)))
            .sum::<f64>()
            .sqrt()
                * DEG_PER_RAD
        })
        .collect();
    let mut slope_lines = Vec::new();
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
        Window::Custom(_) => "custom",
    }
    .to_string()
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
