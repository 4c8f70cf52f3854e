//! The Allan-variance family: overlapping and non-overlapping Allan deviation, modified Allan
//! deviation, Hadamard and overlapping Hadamard deviation, with the term counts, noise type and
//! chi-square confidence intervals Stable32 reports.
//!
//! # Data and units
//!
//! *Rate data* `y_k` (a gyro's angular rate in rad/s, or a clock's fractional frequency) sampled
//! every `τ₀ = 1/fs` seconds; the deviations come out in the unit of `y`. *Phase data* `x_k`
//! (angle in rad, or time error in s) is accepted too: `y_k = (x_{k+1} − x_k)/τ₀`, so `N` phase
//! points are `N − 1` rate points. Internally everything works on the phase in rate-samples,
//! `z_k = Σ_{i<k} (y_i − ȳ)`: the mean removed first and the sums formed relative to the first
//! sample, so that a large bias (an OCXO's offset, a MEMS gyro's bias) costs little precision,
//! with compensated sums every 512 samples (see `sweep::RatePhase`); every estimator here is a
//! second or third difference of `z`, blind to the mean.
//!
//! With `N` phase points, averaging factor `m`, `τ = m τ₀` (NIST SP 1065 eqs. 10, 11, 14, 18, 19,
//! written in `z`, i.e. phase divided by `τ₀`):
//!
//! | kind | variance | terms `n` (Stable32's `#`) |
//! |---|---|---|
//! | [`AllanKind::Allan`] | `Σ_k (z_{(k+2)m} − 2z_{(k+1)m} + z_{km})² / (2 m² n)` | `⌊(N−1)/m⌋ − 1` |
//! | [`AllanKind::Overlapping`] | `Σ_{i=0}^{n−1} (z_{i+2m} − 2z_{i+m} + z_i)² / (2 m² n)` | `N − 2m` |
//! | [`AllanKind::Modified`] | `Σ_{j=0}^{n−1} (Σ_{i=j}^{j+m−1} z_{i+2m} − 2z_{i+m} + z_i)² / (2 m⁴ n)` | `N − 3m + 1` |
//! | [`AllanKind::Hadamard`] | `Σ_k (z_{(k+3)m} − 3z_{(k+2)m} + 3z_{(k+1)m} − z_{km})² / (6 m² n)` | `⌊(N−1)/m⌋ − 2` |
//! | [`AllanKind::OverlappingHadamard`] | `Σ_{i=0}^{n−1} (z_{i+3m} − 3z_{i+2m} + 3z_{i+m} − z_i)² / (6 m² n)` | `N − 3m` |
//!
//! Each `τ` costs `O(N)`. The overlapping estimators take all `τ` in a few cache-aware sweeps
//! over `z` (module `sweep`): factors below 8192 together in index order (octave-spaced OADEV
//! factors four at a time, sharing their loads), larger ones grouped by a base factor they are
//! multiples of and visited in residue order, so that each sweep streams `z` from memory about
//! once; the loops are compiled for AVX-512, AVX2 or the baseline and chosen at run time, with
//! results bit-identical across the vector widths and thread counts (only a CPU without fused
//! multiply-add rounds its last bits differently). The modified variance keeps a sliding window
//! sum per `τ`, re-summed exactly every `max(4m, 65536)` steps to stop rounding drift; the
//! non-overlapping ones touch `N/m` points. Memory: for rate data the estimators and the noise
//! identification store no phase (`z` is rebuilt from the samples in pieces of about 1 MB per
//! worker thread, plus one `f64` per 512 samples), except the modified variance; it and phase
//! data store `z`, one `f64` per sample ([`compute_with_scratch`] lets a caller reuse it). The noise
//! identification holds at most 2²⁰ averaged points per worker thread.
//!
//! The deviations agree with allantools 2024.06 (`adev`, `oadev`, `mdev`, `hdev`, `ohdev`) and
//! with Stable32 1.60; see `reference/noise/README.md` for the tolerances tested.
//!
//! # Confidence intervals
//!
//! See [`ci`]: noise identification per `τ` (lag-1 ACF, B1/R(n) below 30 points), Greenhall's
//! EDF and chi-square bounds at [`AllanOptions::confidence`] (default 0.683, 1 σ, as Stable32).

pub mod all_tau;
pub mod ci;
mod extended;
mod par;
mod sweep;
pub mod theo;
pub mod tie;
pub mod total;

use rayon::prelude::*;
use serde::Serialize;

use crate::progress::{NoProgress, Progress};

/// Errors of the Allan-family estimators.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum AllanError {
    /// Too few samples for any `τ`.
    #[error("need at least {needed} samples for this estimator, got {len}")]
    TooShort {
        /// Samples given.
        len: usize,
        /// Minimum for the estimator.
        needed: usize,
    },
    /// The sample rate is not positive and finite.
    #[error("sample_rate_hz must be positive and finite, got {sample_rate_hz}")]
    BadSampleRate {
        /// The rejected rate.
        sample_rate_hz: f64,
    },
    /// A sample is NaN or infinite.
    #[error("sample {index} is not finite")]
    NonFinite {
        /// Index of the first offending sample.
        index: usize,
    },
    /// The samples are finite but their sum overflows `f64` (rescale them).
    #[error("the samples' sum overflows f64: rescale the data (e.g. to SI units)")]
    Overflow,
    /// A requested `τ` is not a positive multiple of `τ₀` the record can support.
    #[error("tau {tau_s} s (m = {m}) is outside 1..={max_m} sample periods for this record")]
    TauOutOfRange {
        /// Requested `τ`.
        tau_s: f64,
        /// Its averaging factor.
        m: usize,
        /// Largest averaging factor with at least one term.
        max_m: usize,
    },
    /// `PerDecade(0)` or above [`MAX_PER_DECADE`], or a confidence outside `(0, 1)`.
    #[error("invalid option: {what}")]
    BadOption {
        /// What is wrong.
        what: String,
    },
}

/// Which member of the Allan family.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AllanKind {
    /// Non-overlapping Allan deviation (ADEV).
    Allan,
    /// Overlapping Allan deviation (OADEV), the one IEEE Std 952 uses.
    Overlapping,
    /// Modified Allan deviation (MDEV).
    Modified,
    /// Non-overlapping Hadamard deviation (HDEV).
    Hadamard,
    /// Overlapping Hadamard deviation (OHDEV), blind to a linear rate drift.
    OverlappingHadamard,
    /// Time deviation (TDEV) `τ·MDEV/√3`, in the phase unit (rate unit × s).
    Time,
    /// Total deviation (TOTDEV), odd reflection at both ends (module [`total`]).
    Total,
    /// Modified total deviation (MTOTDEV, module [`total`]).
    ModifiedTotal,
    /// Time total deviation (TTOTDEV) `τ·MTOTDEV/√3`, in the phase unit.
    TimeTotal,
    /// Hadamard total deviation (HTOTDEV, module [`total`]).
    HadamardTotal,
    /// Theo1 at `τ = 0.75 m τ₀`, even `m` (module [`theo`]).
    Theo1,
    /// TheoBR: Theo1 with its bias removed by the record's own Allan variance.
    TheoBr,
    /// TheoH: OADEV below 20 % of the record length, TheoBR above.
    TheoH,
    /// Root-mean-square time-interval error, in the phase unit (module [`tie`]).
    TieRms,
    /// Maximum time-interval error, in the phase unit (module [`tie`]).
    Mtie,
}

impl AllanKind {
    /// Every estimator, in the order of the module docs.
    pub const ALL: [AllanKind; 15] = [
        AllanKind::Allan,
        AllanKind::Overlapping,
        AllanKind::Modified,
        AllanKind::Hadamard,
        AllanKind::OverlappingHadamard,
        AllanKind::Time,
        AllanKind::Total,
        AllanKind::ModifiedTotal,
        AllanKind::TimeTotal,
        AllanKind::HadamardTotal,
        AllanKind::Theo1,
        AllanKind::TheoBr,
        AllanKind::TheoH,
        AllanKind::TieRms,
        AllanKind::Mtie,
    ];

    /// Stable32's / allantools' short name (`oadev`, `totdev`, `theo1`, `mtie`, …).
    pub fn name(self) -> &'static str {
        match self {
            AllanKind::Allan => "adev",
            AllanKind::Overlapping => "oadev",
            AllanKind::Modified => "mdev",
            AllanKind::Hadamard => "hdev",
            AllanKind::OverlappingHadamard => "ohdev",
            AllanKind::Time => "tdev",
            AllanKind::Total => "totdev",
            AllanKind::ModifiedTotal => "mtotdev",
            AllanKind::TimeTotal => "ttotdev",
            AllanKind::HadamardTotal => "htotdev",
            AllanKind::Theo1 => "theo1",
            AllanKind::TheoBr => "theobr",
            AllanKind::TheoH => "theoh",
            AllanKind::TieRms => "tierms",
            AllanKind::Mtie => "mtie",
        }
    }

    /// The estimator of [`AllanKind::name`] `name` (case-insensitive).
    pub fn from_name(name: &str) -> Option<AllanKind> {
        let lower = name.trim().to_ascii_lowercase();
        AllanKind::ALL.into_iter().find(|k| k.name() == lower)
    }

    /// Whether the deviation is in the phase unit (rate unit × s) rather than the rate unit.
    pub fn in_phase_unit(self) -> bool {
        matches!(
            self,
            AllanKind::Time | AllanKind::TimeTotal | AllanKind::TieRms | AllanKind::Mtie
        )
    }

    /// The classic estimator whose noise identification (and, for TDEV, EDF) this one uses:
    /// MDEV for TDEV, MTOTDEV and TTOTDEV, OHDEV for HTOTDEV, OADEV for the rest.
    pub fn base(self) -> AllanKind {
        match self {
            AllanKind::Time | AllanKind::ModifiedTotal | AllanKind::TimeTotal => {
                AllanKind::Modified
            }
            AllanKind::HadamardTotal => AllanKind::OverlappingHadamard,
            AllanKind::Total
            | AllanKind::Theo1
            | AllanKind::TheoBr
            | AllanKind::TheoH
            | AllanKind::TieRms
            | AllanKind::Mtie => AllanKind::Overlapping,
            classic => classic,
        }
    }

    /// Order of the phase difference: 2 for Allan, 3 for Hadamard (of [`AllanKind::base`]).
    pub fn order(self) -> u32 {
        match self.base() {
            AllanKind::Hadamard | AllanKind::OverlappingHadamard => 3,
            _ => 2,
        }
    }

    /// Number of terms at averaging factor `m` for `n_phase` phase points (Stable32's `#`);
    /// zero when `m` is not a valid factor of the estimator (too large; odd for Theo1).
    pub fn terms(self, n_phase: usize, m: usize) -> usize {
        if m == 0 {
            return 0;
        }
        let n = n_phase as i64;
        let mi = m as i64;
        let t = match self {
            AllanKind::Allan => (n - 1) / mi - 1,
            AllanKind::Overlapping => n - 2 * mi,
            AllanKind::Modified | AllanKind::Time => n - 3 * mi + 1,
            AllanKind::Hadamard => (n - 1) / mi - 2,
            AllanKind::OverlappingHadamard => n - 3 * mi,
            AllanKind::Total if mi < n && n >= 3 => n - 2,
            AllanKind::Total => 0,
            AllanKind::ModifiedTotal | AllanKind::TimeTotal => n - 3 * mi + 1,
            AllanKind::HadamardTotal if m == 1 => n - 3,
            AllanKind::HadamardTotal => (n - 1) - 3 * mi + 1,
            AllanKind::Theo1 if m % 2 == 0 && mi < n => n - mi,
            AllanKind::TheoBr if m % 2 == 0 && mi < n && theo::bias_terms(n_phase).is_some() => {
                n - mi
            }
            AllanKind::TheoH => match theo_h_part(n_phase, m) {
                Some(TheoHPart::Allan) => n - 2 * mi,
                Some(TheoHPart::Theo) => AllanKind::TheoBr.terms(n_phase, m) as i64,
                None => 0,
            },
            AllanKind::Theo1 | AllanKind::TheoBr => 0,
            AllanKind::TieRms | AllanKind::Mtie => n - mi,
        };
        t.max(0) as usize
    }

    /// `τ / (m τ₀)`: 0.75 for Theo1 and TheoBR (and TheoH above its switch), 1 otherwise.
    pub fn tau_per_factor(self, n_phase: usize, m: usize) -> f64 {
        match self {
            AllanKind::Theo1 | AllanKind::TheoBr => 0.75,
            AllanKind::TheoH if theo_h_part(n_phase, m) == Some(TheoHPart::Theo) => 0.75,
            _ => 1.0,
        }
    }

    fn edf_kind(self) -> ci::EdfKind {
        match self.base() {
            AllanKind::Allan => ci::EdfKind {
                d: 2,
                overlapping: false,
                modified: false,
            },
            AllanKind::Overlapping => ci::EdfKind {
                d: 2,
                overlapping: true,
                modified: false,
            },
            AllanKind::Modified => ci::EdfKind {
                d: 2,
                overlapping: true,
                modified: true,
            },
            AllanKind::Hadamard => ci::EdfKind {
                d: 3,
                overlapping: false,
                modified: false,
            },
            _ => ci::EdfKind {
                d: 3,
                overlapping: true,
                modified: false,
            },
        }
    }
}

/// Which part of TheoH a factor belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TheoHPart {
    /// `τ = m τ₀ < 0.2 T`: the overlapping Allan deviation.
    Allan,
    /// `τ = 0.75 m τ₀ ≥ 0.2 T`, even `m`: TheoBR.
    Theo,
}

/// TheoH's part for factor `m` (`None`: neither, e.g. `m τ₀ ≥ 0.2 T` but `0.75 m τ₀ < 0.2 T`).
fn theo_h_part(n_phase: usize, m: usize) -> Option<TheoHPart> {
    let switch = 0.2 * n_phase.saturating_sub(1) as f64;
    if (m as f64) < switch {
        (AllanKind::Overlapping.terms(n_phase, m) > 0).then_some(TheoHPart::Allan)
    } else if 0.75 * m as f64 >= switch {
        (AllanKind::TheoBr.terms(n_phase, m) > 0).then_some(TheoHPart::Theo)
    } else {
        None
    }
}

/// What the samples are (see the module docs, "Data and units").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DataKind {
    /// A rate `y` in any unit (a gyro's angular rate in rad/s), one sample per `τ₀`.
    Rate,
    /// Fractional frequency `y = (f − f₀)/f₀` (dimensionless), one sample per `τ₀`: the same
    /// arithmetic as [`DataKind::Rate`], named for clocks and oscillators.
    Frequency,
    /// Phase `x`: time error in s, or angle in rad, one value per `τ₀`
    /// (`y_k = (x_{k+1} − x_k)/τ₀`: `N + 1` phase points are `N` rate points).
    Phase,
}

impl DataKind {
    /// `rate`, `frequency` or `phase`.
    pub fn name(self) -> &'static str {
        match self {
            DataKind::Rate => "rate",
            DataKind::Frequency => "frequency",
            DataKind::Phase => "phase",
        }
    }

    /// Phase points of `len` samples of this kind (rate and frequency: `len + 1`).
    pub fn phase_points(self, len: usize) -> usize {
        match self {
            DataKind::Phase => len,
            _ => len + 1,
        }
    }
}

/// The set of averaging times.
///
/// The generated sets (`Octave`, `Decade`, `PerDecade`, `All`) stop at `m ≤ (N − 1)/(2d)` for
/// `N` phase points and difference order `d` (2 Allan, 3 Hadamard), and for the non-overlapping
/// estimators also where fewer than 4 terms remain; this reproduces the last `τ` of Stable32's
/// octave runs. Explicit lists may go up to the last `m` with one term.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TauSpec {
    /// `m = 1, 2, 4, 8, …`.
    Octave,
    /// `m = 1, 2, 4, 10, 20, 40, 100, …` (Stable32's decade set).
    Decade,
    /// About `n` log-spaced `m` per decade, rounded to integers, duplicates removed.
    PerDecade(usize),
    /// Every `m` (OADEV: the FFT path of [`all_tau`], `O(N log² N)`; the other estimators
    /// pay `O(N)` or `O(N·m)` per `m`, so every `m` of a long record is slow).
    All,
    /// Explicit averaging times in seconds (rounded to the nearest multiple of `τ₀`).
    Seconds(Vec<f64>),
    /// Explicit averaging factors `m`.
    Factors(Vec<usize>),
}

impl TauSpec {
    /// Parses a τ set as a user types it: `octave`, `decade`, `all`, `N-per-decade` (e.g.
    /// `10-per-decade`), or a comma-separated list of τ in seconds (the one spelling of the
    /// command line and the Python package). The error is the sentence to show.
    pub fn parse(text: &str) -> Result<TauSpec, String> {
        let t = text.trim().to_ascii_lowercase();
        let bad = || {
            format!(
                "must be octave, decade, all, N-per-decade (e.g. 10-per-decade) or a comma-separated list of τ in seconds, got {text:?}"
            )
        };
        Ok(match t.as_str() {
            "octave" => TauSpec::Octave,
            "decade" => TauSpec::Decade,
            "all" => TauSpec::All,
            _ => {
                if let Some(n) = t.strip_suffix("-per-decade") {
                    match n.parse::<usize>() {
                        Ok(n) if n > 0 => TauSpec::PerDecade(n),
                        _ => return Err(bad()),
                    }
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
}

/// Options of [`compute`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AllanOptions {
    /// Estimator.
    pub kind: AllanKind,
    /// Averaging times.
    pub taus: TauSpec,
    /// Confidence level of the interval (0.683 = 1 σ); `None` skips the noise identification
    /// and the intervals.
    pub confidence: Option<f64>,
}

impl Default for AllanOptions {
    fn default() -> Self {
        Self {
            kind: AllanKind::Overlapping,
            taus: TauSpec::Octave,
            confidence: Some(ci::ONE_SIGMA),
        }
    }
}

/// One averaging time of an Allan-family curve. Deviations are in the unit of the rate data.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AllanPoint {
    /// Averaging time `τ = m/fs`.
    pub tau_s: f64,
    /// Averaging factor.
    pub m: usize,
    /// Number of terms in the sum (Stable32's `#`).
    pub n: usize,
    /// The deviation `σ(τ)`.
    pub deviation: f64,
    /// Dominant power-law noise `α` (`S_y ∝ f^α`: 2 white PM … −2 random-walk FM; for a gyro
    /// 0 is angle random walk, −1 bias instability, −2 rate random walk).
    pub alpha: Option<i32>,
    /// Equivalent degrees of freedom (Greenhall).
    pub edf: Option<f64>,
    /// Lower confidence bound of the deviation.
    pub ci_low: Option<f64>,
    /// Upper confidence bound of the deviation.
    pub ci_high: Option<f64>,
}

impl AllanPoint {
    /// A point without noise type or interval.
    fn new(tau_s: f64, m: usize, n: usize, deviation: f64) -> Self {
        AllanPoint {
            tau_s,
            m,
            n,
            deviation,
            alpha: None,
            edf: None,
            ci_low: None,
            ci_high: None,
        }
    }

    /// Sets the noise type `alpha` and, when the EDF is known, the chi-square bounds at
    /// `confidence`.
    fn set_interval(&mut self, alpha: i32, edf: Option<f64>, confidence: f64) {
        self.alpha = Some(alpha);
        if let Some(e) = edf {
            let (lo, hi) = ci::chi2_bounds(self.deviation, e, confidence);
            self.edf = Some(e);
            self.ci_low = Some(lo);
            self.ci_high = Some(hi);
        }
    }
}

/// Overlapping-style deviation of rate data with 1-σ confidence intervals.
///
/// `rate` in any unit `u` (rad/s for a gyro), sampled at `sample_rate_hz`; deviations in `u`.
pub fn deviation(
    rate: &[f64],
    sample_rate_hz: f64,
    kind: AllanKind,
    taus: &TauSpec,
    progress: &dyn Progress,
) -> Result<Vec<AllanPoint>, AllanError> {
    let opts = AllanOptions {
        kind,
        taus: taus.clone(),
        confidence: Some(ci::ONE_SIGMA),
    };
    compute(rate, DataKind::Rate, sample_rate_hz, &opts, progress)
}

/// As [`deviation`], for phase (angle) data: `N` phase points give the rate deviations of the
/// `N − 1` rate samples `(x_{k+1} − x_k)·fs`.
pub fn deviation_from_phase(
    phase: &[f64],
    sample_rate_hz: f64,
    kind: AllanKind,
    taus: &TauSpec,
    progress: &dyn Progress,
) -> Result<Vec<AllanPoint>, AllanError> {
    let opts = AllanOptions {
        kind,
        taus: taus.clone(),
        confidence: Some(ci::ONE_SIGMA),
    };
    compute(phase, DataKind::Phase, sample_rate_hz, &opts, progress)
}

/// Neumaier-compensated accumulator.
#[derive(Clone, Copy, Default)]
struct Sum {
    s: f64,
    c: f64,
}

impl Sum {
    #[inline]
    fn add(&mut self, v: f64) {
        let t = self.s + v;
        if self.s.abs() >= v.abs() {
            self.c += (self.s - t) + v;
        } else {
            self.c += (v - t) + self.s;
        }
        self.s = t;
    }
    #[inline]
    fn value(self) -> f64 {
        self.s + self.c
    }
}

/// Phase data `x` as the mean-free phase in rate-samples `z`: the chord (mean frequency)
/// removed and divided by `τ₀`.
fn phase_samples(data: &[f64], sample_rate_hz: f64, z: &mut Vec<f64>) {
    let n = data.len();
    let (x0, slope) = (data[0], (data[n - 1] - data[0]) / (n - 1) as f64);
    z.clear();
    z.extend(
        data.iter()
            .enumerate()
            .map(|(k, x)| (x - x0 - slope * k as f64) * sample_rate_hz),
    );
}

/// Largest `m` with at least `min_terms` terms (0 if none); the term count falls with `m`.
fn last_with_terms(kind: AllanKind, n_phase: usize, min_terms: usize) -> usize {
    if kind.terms(n_phase, 1) < min_terms {
        return 0;
    }
    let (mut lo, mut hi) = (1usize, n_phase.max(1));
    while lo < hi {
        let mid = lo + (hi - lo).div_ceil(2);
        if kind.terms(n_phase, mid) >= min_terms {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    lo
}

/// Most points per decade [`TauSpec::PerDecade`] takes (at 10⁴ a decade already repeats every
/// factor below ~4000).
pub const MAX_PER_DECADE: usize = 10_000;

/// A requested averaging time the record cannot support, left out of the run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DroppedTau {
    /// The `τ` asked for, s.
    pub tau_s: f64,
    /// Its averaging factor (0 when `τ` is below `τ₀` or not finite).
    pub m: usize,
    /// Why, in words (e.g. "m = 4 is outside 1..=3 for this record").
    pub reason: String,
}

impl DroppedTau {
    /// One line for a report: `τ = 4 s dropped: m = 4 is outside 1..=3 for this record`.
    pub fn note(&self) -> String {
        format!("tau = {} s dropped: {}", self.tau_s, self.reason)
    }
}

/// A computed run: the points, and the requested `τ` that were left out.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AllanRun {
    /// One point per kept averaging factor, ascending.
    pub points: Vec<AllanPoint>,
    /// Requested `τ` the record cannot support (explicit lists only; generated sets stop at
    /// the last supported `τ`).
    pub dropped: Vec<DroppedTau>,
}

/// The generated sets' last factor (module docs of [`TauSpec`]).
fn generated_max(kind: AllanKind, n_phase: usize) -> usize {
    let d = kind.order() as usize;
    let overlapping_max = (n_phase.saturating_sub(1)) / (2 * d);
    match kind {
        // Non-overlapping estimators: Stable32 also wants at least 4 terms.
        AllanKind::Allan | AllanKind::Hadamard => {
            last_with_terms(kind, n_phase, 4).min(overlapping_max)
        }
        AllanKind::Total => n_phase.saturating_sub(1) / 2,
        AllanKind::ModifiedTotal | AllanKind::TimeTotal => n_phase / 3,
        AllanKind::HadamardTotal => n_phase.saturating_sub(1) / 3,
        AllanKind::Theo1 | AllanKind::TheoBr | AllanKind::TheoH => n_phase.saturating_sub(1),
        AllanKind::TieRms | AllanKind::Mtie => n_phase.saturating_sub(2),
        _ => overlapping_max,
    }
}

/// The factors `1 ..= max` of a generated set (before the estimator's own filter).
fn generated(spec: &TauSpec, max: usize) -> Result<Vec<usize>, AllanError> {
    Ok(match spec {
        TauSpec::Octave => (0..64)
            .map(|k| 1usize << k)
            .take_while(|m| *m <= max)
            .collect(),
        TauSpec::Decade => {
            let mut v = Vec::new();
            let mut dec = 1usize;
            'outer: loop {
                for f in [1, 2, 4] {
                    let m = f * dec;
                    if m > max {
                        break 'outer;
                    }
                    v.push(m);
                }
                dec *= 10;
            }
            v
        }
        TauSpec::PerDecade(per) => {
            if *per == 0 {
                return Err(AllanError::BadOption {
                    what: "PerDecade needs at least 1 point per decade".into(),
                });
            }
            if *per > MAX_PER_DECADE {
                return Err(AllanError::BadOption {
                    what: format!(
                        "PerDecade({per}): at most {MAX_PER_DECADE} points per decade (TauSpec::All gives every factor)"
                    ),
                });
            }
            let mut v: Vec<usize> = Vec::new();
            for k in 0.. {
                let m = 10f64.powf(k as f64 / *per as f64).round() as usize;
                if m > max {
                    break;
                }
                // Many k round to the same small m: keep it once.
                if v.last() != Some(&m) {
                    v.push(m);
                }
            }
            v
        }
        TauSpec::All => (1..=max).collect(),
        TauSpec::Seconds(_) | TauSpec::Factors(_) => Vec::new(),
    })
}

/// The averaging factors of `spec` for `n_phase` phase points, and the requested `τ` that were
/// dropped (out of range for the record; odd factors of the Theo estimators).
///
/// Theo1 and TheoBR take even factors only and report `τ = 0.75 m τ₀`: a generated set's
/// odd factors become the next even one, and an explicit `τ` in seconds maps to the even `m`
/// nearest `τ/(0.75 τ₀)`. TheoH maps `τ < 0.2 T` to the OADEV factor `τ/τ₀` and longer `τ` to
/// TheoBR's even factor.
pub fn plan_factors(
    n_phase: usize,
    kind: AllanKind,
    spec: &TauSpec,
    sample_rate_hz: f64,
) -> Result<(Vec<usize>, Vec<DroppedTau>), AllanError> {
    let theo = matches!(kind, AllanKind::Theo1 | AllanKind::TheoBr);
    let valid = |m: usize| kind.terms(n_phase, m) > 0;
    let range_reason = |m: usize| {
        let hard_max = (1..=n_phase).rev().find(|&m| valid(m)).unwrap_or(0);
        if theo && m % 2 == 1 {
            format!(
                "{} takes even averaging factors only (m = {m})",
                kind.name()
            )
        } else if kind == AllanKind::TheoBr && theo::bias_terms(n_phase).is_none() {
            format!("theobr needs at least 90 phase points (got {n_phase})")
        } else if kind == AllanKind::TheoH && m <= hard_max {
            format!(
                "m = {m} falls between theoh's OADEV part (m < {:.1}) and its TheoBR part (even m ≥ {:.1})",
                0.2 * n_phase.saturating_sub(1) as f64,
                0.2 * n_phase.saturating_sub(1) as f64 / 0.75
            )
        } else {
            format!(
                "m = {m} is outside 1..={hard_max} sample periods for {} on this record ({n_phase} phase points)",
                kind.name()
            )
        }
    };
    let mut dropped = Vec::new();
    let mut ms: Vec<usize> = match spec {
        TauSpec::Factors(f) => f
            .iter()
            .filter_map(|&m| {
                if valid(m) {
                    Some(m)
                } else {
                    dropped.push(DroppedTau {
                        tau_s: m as f64 * kind.tau_per_factor(n_phase, m) / sample_rate_hz,
                        m,
                        reason: range_reason(m),
                    });
                    None
                }
            })
            .collect(),
        TauSpec::Seconds(t) => t
            .iter()
            .filter_map(|&tau_s| {
                let samples = tau_s * sample_rate_hz;
                let round = |v: f64| {
                    if v.is_finite() && v >= 0.5 {
                        v.round() as usize
                    } else {
                        0
                    }
                };
                let even = |v: f64| 2 * round(v / 2.0);
                let switch = 0.2 * n_phase.saturating_sub(1) as f64;
                let m = match kind {
                    AllanKind::Theo1 | AllanKind::TheoBr => even(samples / 0.75),
                    AllanKind::TheoH if samples >= switch => even(samples / 0.75),
                    _ => round(samples),
                };
                if m > 0 && valid(m) {
                    Some(m)
                } else {
                    dropped.push(DroppedTau {
                        tau_s,
                        m,
                        reason: if m == 0 {
                            format!("it is below the sample period {} s", 1.0 / sample_rate_hz)
                        } else {
                            range_reason(m)
                        },
                    });
                    None
                }
            })
            .collect(),
        _ => {
            let max = generated_max(kind, n_phase);
            let mut v = generated(spec, max)?;
            if theo || kind == AllanKind::TheoH {
                for m in &mut v {
                    let theo_part = theo || theo_h_part(n_phase, *m) != Some(TheoHPart::Allan);
                    if theo_part && *m % 2 == 1 {
                        *m += 1;
                    }
                }
            }
            v.retain(|&m| valid(m));
            v
        }
    };
    ms.sort_unstable();
    ms.dedup();
    Ok((ms, dropped))
}

/// The averaging factors of `spec` for `n_phase` phase points (requested `τ` the record cannot
/// support are left out; [`plan_factors`] names them).
pub fn averaging_factors(
    n_phase: usize,
    kind: AllanKind,
    spec: &TauSpec,
    sample_rate_hz: f64,
) -> Result<Vec<usize>, AllanError> {
    plan_factors(n_phase, kind, spec, sample_rate_hz).map(|(ms, _)| ms)
}

/// The general entry point: any [`DataKind`], any [`AllanOptions`]. Requested `τ` the record
/// cannot support are left out ([`compute_run`] names them).
pub fn compute(
    data: &[f64],
    data_kind: DataKind,
    sample_rate_hz: f64,
    opts: &AllanOptions,
    progress: &dyn Progress,
) -> Result<Vec<AllanPoint>, AllanError> {
    compute_with_scratch(
        data,
        data_kind,
        sample_rate_hz,
        opts,
        progress,
        &mut Vec::new(),
    )
}

/// As [`compute`], with the requested `τ` that were dropped.
pub fn compute_run(
    data: &[f64],
    data_kind: DataKind,
    sample_rate_hz: f64,
    opts: &AllanOptions,
    progress: &dyn Progress,
) -> Result<AllanRun, AllanError> {
    compute_run_with_scratch(
        data,
        data_kind,
        sample_rate_hz,
        opts,
        progress,
        &mut Vec::new(),
    )
}

/// As [`compute`], with the phase buffer (`N + 1` points for `N` rate samples, `N` for phase
/// data) passed in. Repeated analyses of long
/// records (channels of a log, a benchmark) reuse its memory instead of allocating and
/// page-faulting 8 bytes per sample on every call. On return it holds the mean-free phase `z`
/// (rate-samples) when the computation stored it: for phase data, for the modified estimator
/// and for every estimator beyond the classic five; the other estimators of rate data (and the
/// noise identification) rebuild `z` piece by piece from the samples and leave the buffer as
/// it was.
pub fn compute_with_scratch(
    data: &[f64],
    data_kind: DataKind,
    sample_rate_hz: f64,
    opts: &AllanOptions,
    progress: &dyn Progress,
    scratch: &mut Vec<f64>,
) -> Result<Vec<AllanPoint>, AllanError> {
    compute_run_with_scratch(data, data_kind, sample_rate_hz, opts, progress, scratch)
        .map(|r| r.points)
}

/// Whether `kind` is one of the five classic estimators of the sweeps.
fn classic(kind: AllanKind) -> bool {
    matches!(
        kind,
        AllanKind::Allan
            | AllanKind::Overlapping
            | AllanKind::Modified
            | AllanKind::Hadamard
            | AllanKind::OverlappingHadamard
    )
}

/// As [`compute_run`], with the phase buffer of [`compute_with_scratch`].
pub fn compute_run_with_scratch(
    data: &[f64],
    data_kind: DataKind,
    sample_rate_hz: f64,
    opts: &AllanOptions,
    progress: &dyn Progress,
    scratch: &mut Vec<f64>,
) -> Result<AllanRun, AllanError> {
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(AllanError::BadSampleRate { sample_rate_hz });
    }
    let non_finite = |data: &[f64]| {
        data.iter()
            .position(|v| !v.is_finite())
            .map(|index| AllanError::NonFinite { index })
    };
    let is_phase = data_kind == DataKind::Phase;
    if is_phase {
        if let Some(e) = non_finite(data) {
            return Err(e);
        }
    }
    if let Some(c) = opts.confidence {
        if !(c > 0.0 && c < 1.0) {
            return Err(AllanError::BadOption {
                what: format!("confidence {c} is not in (0, 1)"),
            });
        }
    }
    let kind = opts.kind;
    let needed_phase = min_phase_points(kind);
    let n_phase = data_kind.phase_points(data.len());
    if n_phase < needed_phase {
        let needed = if is_phase {
            needed_phase
        } else {
            needed_phase - 1
        };
        return Err(AllanError::TooShort {
            len: data.len(),
            needed,
        });
    }
    let (ms, dropped) = plan_factors(n_phase, kind, &opts.taus, sample_rate_hz)?;
    // Rate data: the classic estimators but the modified one, and the noise identification,
    // rebuild the phase piece by piece from the samples; the modified variance, the other
    // estimators and phase data read it stored in `scratch`.
    let stored = kind == AllanKind::Modified || is_phase || !classic(kind) || fft_path(kind, &ms);
    let rate = (!is_phase).then(|| sweep::RatePhase::new(data));
    if let Some(r) = &rate {
        // A NaN or infinity anywhere makes the mean non-finite (no separate pass to check);
        // finite samples can too, when their sum overflows.
        if !r.mean.is_finite() {
            return Err(non_finite(data).unwrap_or(AllanError::Overflow));
        }
    }
    match &rate {
        Some(r) if stored => sweep::Phase::Rate(r).materialize(scratch),
        Some(_) => {}
        None => phase_samples(data, sample_rate_hz, scratch),
    }
    let z: &[f64] = scratch;
    let phase = match &rate {
        Some(r) if !stored => sweep::Phase::Rate(r),
        _ => sweep::Phase::Stored(z),
    };
    // What the mean-free phase lacks of the phase TIE and MTIE read, per sample: for rate data
    // (integrated from the mean-removed samples, as allantools' frequency2phase) only the
    // rounding of the mean (a ramp of up to half an ulp of ȳ per sample, 10⁻⁹ for readings of
    // 10⁷ Hz: TIE is not blind to it); for phase data the chord (read as measured).
    let offset = match &rate {
        Some(r) => -r.mean_residual,
        None => (data[n_phase - 1] - data[0]) / (n_phase - 1) as f64 * sample_rate_hz,
    };
    let points = if classic(kind) {
        classic_points(
            &phase,
            n_phase,
            data_kind,
            sample_rate_hz,
            opts,
            &ms,
            progress,
        )
    } else {
        extended::points(z, offset, data_kind, sample_rate_hz, opts, &ms, progress)
    };
    Ok(AllanRun { points, dropped })
}

/// Whether the OADEV sums of `ms` go through the FFT path of [`all_tau`] (many long factors).
fn fft_path(kind: AllanKind, ms: &[usize]) -> bool {
    kind == AllanKind::Overlapping
        && ms.iter().filter(|&&m| m >= all_tau::DIRECT_BELOW).count() >= all_tau::MIN_FACTORS
}

/// The overlapping Allan sums of `ms`: the direct sweep, or for many long factors the FFT path
/// for those (spot-checked against the direct sums at a few factors; on any disagreement
/// beyond [`all_tau::CHECK_TOLERANCE`] the direct sweep does them all).
fn overlapping_sums(phase: &sweep::Phase<'_>, ms: &[usize], progress: &dyn Progress) -> Vec<f64> {
    let kind = AllanKind::Overlapping;
    let (sweep::Phase::Stored(z), true) = (phase, fft_path(kind, ms)) else {
        return sweep::blocked_sums(phase, kind, ms, progress);
    };
    let split = ms.partition_point(|&m| m < all_tau::DIRECT_BELOW);
    let (small, large) = ms.split_at(split);
    let mut sums = if small.is_empty() {
        Vec::new()
    } else {
        sweep::blocked_sums(phase, kind, small, progress)
    };
    let n_phase = z.len();
    let work: u64 = large.iter().map(|&m| kind.terms(n_phase, m) as u64).sum();
    let fast = all_tau::oadev_sums(z, large, progress, work);
    // Spot checks: six factors across the range, directly.
    let picks: Vec<usize> = (0..6).map(|k| k * (large.len() - 1) / 5).collect();
    let picked: Vec<usize> = picks.iter().map(|&i| large[i]).collect();
    let direct = sweep::blocked_sums(phase, kind, &picked, &NoProgress);
    let agrees = picks
        .iter()
        .zip(&direct)
        .all(|(&i, d)| ((fast[i] - d) / d).abs() <= all_tau::CHECK_TOLERANCE);
    if agrees {
        sums.extend(fast);
    } else {
        sums.extend(sweep::blocked_sums(phase, kind, large, &NoProgress));
    }
    sums
}

/// Fewest phase points for any `τ` of `kind`.
fn min_phase_points(kind: AllanKind) -> usize {
    match kind {
        AllanKind::Theo1 => 3,
        AllanKind::TheoBr | AllanKind::TheoH => 90,
        AllanKind::TieRms | AllanKind::Mtie => 2,
        AllanKind::Total => 3,
        AllanKind::ModifiedTotal | AllanKind::TimeTotal => 3,
        AllanKind::HadamardTotal => 4,
        k => 2 * k.order() as usize,
    }
}

/// The five classic estimators over the factors `ms` (the sweeps of module `sweep`).
fn classic_points(
    phase: &sweep::Phase<'_>,
    n_phase: usize,
    data_kind: DataKind,
    sample_rate_hz: f64,
    opts: &AllanOptions,
    ms: &[usize],
    progress: &dyn Progress,
) -> Vec<AllanPoint> {
    let kind = opts.kind;
    let total: u64 = ms.iter().map(|&m| kind.terms(n_phase, m) as u64).sum();
    progress.start(total, "allan deviation");
    // Overlapping estimators: all taus in one cache-blocked sweep (see `blocked_sums`).
    let blocked = match kind {
        AllanKind::Overlapping => Some(overlapping_sums(phase, ms, progress)),
        AllanKind::OverlappingHadamard => Some(sweep::blocked_sums(phase, kind, ms, progress)),
        _ => None,
    };
    // The noise type of the whole run at once: beyond the identification limit Stable32 repeats
    // the previous τ's α (see `ci::identify_noise_run`).
    let alphas = opts
        .confidence
        .map(|_| ci::identify_run(phase, data_kind, kind, ms));
    let points = ms
        .par_iter()
        .enumerate()
        .with_max_len(1)
        .map(|(idx, &m)| {
            let n = kind.terms(n_phase, m);
            let var = match (&blocked, phase) {
                (Some(sums), _) => {
                    let mf = m as f64;
                    let d = if kind == AllanKind::Overlapping {
                        2.0
                    } else {
                        6.0
                    };
                    sums[idx] / (d * mf * mf * n as f64)
                }
                // Non-overlapping estimators of rate data: the decimated phase alone.
                (None, sweep::Phase::Rate(_)) => {
                    let x = phase.every(m, n + kind.order() as usize);
                    let mf = m as f64;
                    match kind {
                        AllanKind::Allan => allan_sum(|k| x[k], n) / (2.0 * mf * mf * n as f64),
                        _ => hadamard_sum(|k| x[k], n) / (6.0 * mf * mf * n as f64),
                    }
                }
                (None, sweep::Phase::Stored(z)) => variance(z, kind, m, n),
            };
            let dev = var.max(0.0).sqrt();
            let mut p = AllanPoint::new(m as f64 / sample_rate_hz, m, n, dev);
            if let (Some(conf), Some(alphas)) = (opts.confidence, &alphas) {
                let alpha = alphas[idx];
                let edf = ci::edf_greenhall(alpha, kind.edf_kind(), m, n_phase);
                p.set_interval(alpha, edf, conf);
            }
            if blocked.is_none() {
                progress.advance(n as u64);
            }
            p
        })
        .collect();
    progress.finish();
    points
}

/// `Σ_{k<n} (x_{k+2} − 2x_{k+1} + x_k)²` of the decimated phase `x_k = z_{km}` (compensated),
/// the non-overlapping Allan variance's sum.
pub(crate) fn allan_sum(x: impl Fn(usize) -> f64, n: usize) -> f64 {
    let mut s = Sum::default();
    for k in 0..n {
        let d = x(k + 2) - 2.0 * x(k + 1) + x(k);
        s.add(d * d);
    }
    s.value()
}

/// `Σ_{k<n} (x_{k+3} − 3x_{k+2} + 3x_{k+1} − x_k)²` of the decimated phase `x_k = z_{km}`
/// (compensated), the non-overlapping Hadamard variance's sum.
fn hadamard_sum(x: impl Fn(usize) -> f64, n: usize) -> f64 {
    let mut s = Sum::default();
    for k in 0..n {
        let d = x(k + 3) - 3.0 * x(k + 2) + 3.0 * x(k + 1) - x(k);
        s.add(d * d);
    }
    s.value()
}

/// Variance of `kind` at factor `m` with `n` terms, from the rate-sample phase `z`.
pub(crate) fn variance(z: &[f64], kind: AllanKind, m: usize, n: usize) -> f64 {
    let mf = m as f64;
    match kind {
        AllanKind::Overlapping | AllanKind::OverlappingHadamard => {
            let sum = sweep::blocked_sums(&sweep::Phase::Stored(z), kind, &[m], &NoProgress)[0];
            let d = if kind == AllanKind::Overlapping {
                2.0
            } else {
                6.0
            };
            sum / (d * mf * mf * n as f64)
        }
        AllanKind::Allan => allan_sum(|k| z[k * m], n) / (2.0 * mf * mf * n as f64),
        AllanKind::Hadamard => hadamard_sum(|k| z[k * m], n) / (6.0 * mf * mf * n as f64),
        AllanKind::Modified => sum_sq_modified(z, m, n) / (2.0 * mf.powi(4) * n as f64),
        other => unreachable!("{other:?} is not a classic estimator"),
    }
}

/// `Σ_{j<n} (Σ_{i=j}^{j+m−1} z[i+2m] − 2z[i+m] + z[i])²` with a sliding window sum, restarted
/// exactly (compensated) every `max(4m, 65536)` terms so that rounding cannot drift; those
/// segments run in parallel, each summing blocks of squares into a compensated sum, combined in
/// order.
fn sum_sq_modified(z: &[f64], m: usize, n: usize) -> f64 {
    modified_sum(|| z, m, n)
}

/// [`sum_sq_modified`] reading `z` through readers made by `reader` (one per stream of a
/// segment: the stored slice itself, or cursors over a rebuilt phase); the arithmetic, hence
/// the result, is the same for both.
pub(crate) fn modified_sum<R: sweep::Reader>(
    reader: impl Fn() -> R + Sync,
    m: usize,
    n: usize,
) -> f64 {
    let segment = (4 * m).max(1 << 16);
    par::pieces(0..n, segment, |r| {
        let (start, end) = (r.start, r.end);
        // `d2(i) = z[i + 2m] − 2z[i + m] + z[i]` with each of its points from its own reader.
        let d2 = |r: &mut [R; 3], i: usize| r[2].at(i + 2 * m) - 2.0 * r[1].at(i + m) + r[0].at(i);
        let mut first: [R; 3] = core::array::from_fn(|_| reader());
        let mut s = Sum::default();
        (start..start + m).for_each(|i| s.add(d2(&mut first, i)));
        let mut s = s.value();
        // The window's entering and leaving second differences, each point from its own
        // reader (increasing positions, so cursors rebuild each stretch once).
        let (mut entering, mut leaving): ([R; 3], [R; 3]) = (
            core::array::from_fn(|_| reader()),
            core::array::from_fn(|_| reader()),
        );
        let mut total = Sum::default();
        let mut block = s * s;
        for j in start + 1..end {
            s += d2(&mut entering, j + m - 1) - d2(&mut leaving, j - 1);
            block += s * s;
            if (j - start) % sweep::BLOCK == sweep::BLOCK - 1 {
                total.add(block);
                block = 0.0;
            }
        }
        total.add(block);
        total.value()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::NoProgress;
    use rand::{Rng, SeedableRng};

    fn oadev(y: &[f64], confidence: Option<f64>) -> Result<Vec<AllanPoint>, AllanError> {
        let opts = AllanOptions {
            kind: AllanKind::Overlapping,
            taus: TauSpec::Octave,
            confidence,
        };
        compute(y, DataKind::Rate, 1.0, &opts, &NoProgress)
    }

    #[test]
    fn a_large_bias_costs_no_precision() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let biased: Vec<f64> = (0..200_000)
            .map(|_| 1e6 + 0.3 * (rng.random::<f64>() - 0.5))
            .collect();
        // The same quantized noise without the bias (exact: Sterbenz).
        let centred: Vec<f64> = biased.iter().map(|v| v - 1e6).collect();
        let (a, b) = (
            oadev(&biased, None).unwrap(),
            oadev(&centred, None).unwrap(),
        );
        for (p, q) in a.iter().zip(&b) {
            // Equal in exact arithmetic. Measured 6e-15; with the bias inside the row sums
            // (totals of y instead of y − y₀) it was 1.1e-10 at m = 64.
            let rel = (p.deviation / q.deviation - 1.0).abs();
            assert!(rel < 1e-12, "m={}: {rel:e}", p.m);
        }
    }

    #[test]
    fn an_overflowing_sum_is_named() {
        let mut y = vec![0.0; 100];
        y[..4].copy_from_slice(&[f64::MAX, f64::MAX, -f64::MAX, -f64::MAX]);
        assert_eq!(oadev(&y, None).unwrap_err(), AllanError::Overflow);
        y[7] = f64::NAN;
        assert_eq!(
            oadev(&y, None).unwrap_err(),
            AllanError::NonFinite { index: 7 }
        );
    }

    #[test]
    fn per_decade_sets_are_distinct_and_bounded() {
        let spec =
            |per| averaging_factors(1001, AllanKind::Overlapping, &TauSpec::PerDecade(per), 1.0);
        // 10^(k/10) rounded: 1, 1.26, 1.58, 2.0, 2.51, 3.16, 3.98, 5.01, 6.31, 7.94, 10, …, up
        // to m = (N − 1)/4 = 250.
        assert_eq!(
            spec(10).unwrap(),
            [
                1, 2, 3, 4, 5, 6, 8, 10, 13, 16, 20, 25, 32, 40, 50, 63, 79, 100, 126, 158, 200
            ]
        );
        // The densest set gives every factor once (repeats used to be pushed one by one); more
        // points are refused with the limit named.
        let all = averaging_factors(1001, AllanKind::Overlapping, &TauSpec::All, 1.0).unwrap();
        assert_eq!(spec(MAX_PER_DECADE).unwrap(), all);
        let refused = spec(usize::MAX).unwrap_err().to_string();
        assert!(
            refused.contains("at most 10000 points per decade"),
            "{refused}"
        );
    }
}
