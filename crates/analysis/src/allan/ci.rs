//! Confidence intervals of the Allan family: power-law noise identification, equivalent degrees
//! of freedom (Greenhall & Riley) and chi-square bounds.
//!
//! This follows what Stable32 1.60 (W. J. Riley) reports:
//!
//! 1. **Noise identification**, the dominant power-law exponent `α` of `S_y(f) ∝ f^α` at each
//!    averaging factor `m` of a run (`N` phase points, `N − 1` rate points, `n` the estimator's
//!    term count, Stable32's `#`):
//!    - *Identification limit.* `α` is identified only while at least `2r` non-overlapping
//!      `m`-averages exist, `r` being Stable32's stop ratio (5 for the normal Allan and Hadamard
//!      variances, 4 for the overlapping and modified ones; a Stable32 octave run ends at
//!      `m = N/r`). Beyond it the `α` of the next shorter `τ` of the run is repeated
//!      ([`identify_noise_run`]; `τ` by `τ`, as `compute` asks today, a lone `m` repeats the
//!      `α` of the largest `m/2ᵏ` within the limit, the previous point of an octave run).
//!    - *Lag-1 ACF* (Riley & Greenhall, EFTF 2004; NIST SP 1065, "Noise Identification")
//!      when at least 30 points remain: the non-overlapping `m`-sample means of rate data, or
//!      every `m`-th phase point.
//!      No trend is removed (Stable32 leaves drift removal to the user). With
//!      `r₁ = (1/N′)Σ_{t<N′−1} z̃_t z̃_{t+1} / ((1/(N′−1))Σ_t z̃_t²)` (`z̃` the series minus its
//!      mean, `N′` its length: the plain lag-1 ratio times `(N′−1)/N′`) and `δ = r₁/(1+r₁)`,
//!      the series is differenced `d` times until `δ < 0.25` (or `d = d_max`, 2 for Allan, 3
//!      for Hadamard); `α = −round(2δ) − 2d`, +2 for phase data.
//!    - *B1 ratio* (Barnes; Howe, Beard, Greenhall, Riley, PTTI 2000) below 30 points: the
//!      sample variance (÷ (M−1)) of the `M` non-overlapping `m`-averages over their
//!      (non-overlapping) Allan variance, compared with Howe's theoretical `B1(N, μ)` for
//!      `N = n`, the estimator's own term count (so the overlapping estimators, with many
//!      terms, decide differently from the normal ones at the same `m`); the decision
//!      boundaries are the geometric means of neighbouring theoretical values. For `μ = −2`
//!      (white or flicker PM) `R(n) = MVAR/AVAR` decides, its boundary the geometric mean of
//!      `1/m` (white PM) and the flicker-PM value (IEEE 1139, `f_h = 1/(2τ₀)`).
//!
//!    These rules reproduce all 2086 `α` of the 17 Stable32 1.60 result files in
//!    `reference/noise/stable32/` (octave and all-`τ` runs, 5 estimators, phase and frequency
//!    data); the evidence for each rule is in `reference/noise/README.md`. The lag-1 ACF uses
//!    at most the first 2²⁰ averaged points (its standard error is then ~1e-3, far below the
//!    0.25 steps between noise types).
//! 2. **EDF** from Greenhall's generalized algorithm (C. A. Greenhall, W. J. Riley, "Uncertainty
//!    of stability variances based on finite differences", PTTI 2003), the same cases and tables
//!    allantools' `edf_greenhall` uses, for the normal, overlapping and modified variances of
//!    order `d` (2 Allan, 3 Hadamard).
//! 3. **Bounds**: `σ_low = σ·sqrt(edf/χ²(1−p, edf))`, `σ_high = σ·sqrt(edf/χ²(p, edf))` with
//!    `p = (1 − c)/2` for the confidence `c` (NIST SP 1065 eq. 45); `c = 0.683` (Stable32's
//!    "Confidence Factor", `erf(1/√2)`) gives the 1-σ interval.

use super::sweep::{Cursor, Phase};
use super::{AllanKind, DataKind};

/// The 1-σ confidence level `erf(1/√2) = 0.682689…`.
pub const ONE_SIGMA: f64 = 0.682_689_492_137_085_9;

/// Which variance the EDF is for.
#[derive(Clone, Copy, Debug)]
pub(crate) struct EdfKind {
    /// Order of the phase difference: 2 Allan, 3 Hadamard.
    pub d: u32,
    /// Overlapping estimator (stride 1).
    pub overlapping: bool,
    /// Modified variance (phase averaged over `m`).
    pub modified: bool,
}

// ---------------------------------------------------------------- noise identification

/// Stable32's lag-1 autocorrelation of `x`: the lag-1 autocovariance averaged over all `N`
/// points, `(1/N)Σ_{t<N−1} x̃_t x̃_{t+1}`, over the sample variance `(1/(N−1))Σ x̃_t²`, with
/// `x̃ = x − x̄` (the plain ratio of the two sums times `(N−1)/N`).
fn lag1_acf(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let mu = x.iter().sum::<f64>() / n;
    let (mut a, mut b) = (0.0, 0.0);
    for w in x.windows(2) {
        a += (w[0] - mu) * (w[1] - mu);
    }
    for v in x {
        b += (v - mu) * (v - mu);
    }
    if b == 0.0 { 0.0 } else { a / b * (n - 1.0) / n }
}

/// Lag-1 ACF noise identification on an already averaged (rate) or decimated (phase) series,
/// without detrending. Returns the integer `α`.
pub(crate) fn acf_noise_id(mut x: Vec<f64>, phase: bool, d_max: u32) -> i32 {
    let mut d = 0u32;
    loop {
        let r1 = lag1_acf(&x);
        let rho = r1 / (1.0 + r1);
        if rho < 0.25 || d >= d_max || x.len() < 3 {
            let add = if phase { 2 } else { 0 };
            return (-(2.0 * rho).round()) as i32 - 2 * d as i32 + add;
        }
        for i in 0..x.len() - 1 {
            x[i] = x[i + 1] - x[i];
        }
        x.pop();
        d += 1;
    }
}

/// Expected B1 ratio for a series of `n` values and Allan-variance slope `mu` (Howe, Beard,
/// Greenhall, Riley, PTTI 2000, table 3).
fn b1_theory(n: f64, mu: i32) -> f64 {
    match mu {
        2 => n * (n + 1.0) / 6.0,
        1 => n / 2.0,
        0 => n * n.ln() / (2.0 * (n - 1.0) * 2f64.ln()),
        -1 => 1.0,
        -2 => (n * n - 1.0) / (1.5 * n * (n - 1.0)),
        _ => {
            let mu = mu as f64;
            n * (1.0 - n.powf(mu)) / (2.0 * (n - 1.0) * (1.0 - 2f64.powf(mu)))
        }
    }
}

/// `μ` of the Allan variance for frequency-noise exponent `α`.
fn alpha_to_mu(alpha: i32) -> i32 {
    match alpha {
        2 | 1 => -2,
        a => -a - 1,
    }
}

/// Theoretical `R(n) = MVAR/AVAR` for white (`alpha = 2`) and flicker (`alpha = 1`) phase noise
/// at averaging factor `m` (IEEE 1139 coefficients with `f_h = 1/(2τ₀)`).
fn rn_theory(m: f64, alpha: i32) -> f64 {
    use std::f64::consts::PI;
    match alpha {
        2 => 1.0 / m,
        1 => {
            let avar = (1.038 + 3.0 * (2.0 * PI * 0.5 * m).ln()) / (4.0 * PI * PI);
            let mvar = 3.0 * (256.0f64 / 27.0).ln() / (8.0 * PI * PI);
            mvar / avar
        }
        _ => 1.0,
    }
}

/// B1 / R(n) noise identification for short series (Stable32 below 30 averaged points).
///
/// `b1` is the ratio of the sample variance of the non-overlapping `m`-means to their
/// two-sample (Allan) variance; `n_terms` is the analysed estimator's term count, the `N` of
/// the theoretical B1 (at least 2); `rn` the measured MVAR/AVAR at `m` (`None` when it cannot
/// be formed; evaluated only for `μ = −2`). `alpha_min` is the lowest admissible `α`.
pub(crate) fn b1_noise_id(
    b1: f64,
    n_terms: usize,
    rn: impl FnOnce() -> Option<f64>,
    m: usize,
    alpha_min: i32,
) -> i32 {
    let n = n_terms as f64;
    // Candidate α from high to low; the first whose boundary with the next lower one (the
    // geometric mean of their theoretical B1) lies above the measured ratio.
    let candidates: Vec<i32> = (alpha_min..=1).rev().collect();
    let mut alpha = *candidates.last().unwrap_or(&alpha_min);
    for pair in candidates.windows(2) {
        let (hi, lo) = (pair[0], pair[1]);
        let (b_hi, b_lo) = (b1_theory(n, alpha_to_mu(hi)), b1_theory(n, alpha_to_mu(lo)));
        let boundary = (b_hi * b_lo).sqrt();
        if b1 < boundary {
            alpha = hi;
            break;
        }
    }
    if alpha == 1 {
        // μ = −2: white or flicker PM; resolve with R(n).
        if let Some(rn) = rn() {
            let boundary = (rn_theory(m as f64, 2) * rn_theory(m as f64, 1)).sqrt();
            alpha = if rn < boundary { 2 } else { 1 };
        }
    }
    alpha
}

/// The lag-1 ACF noise identification looks at no more than this many averaged points (the
/// first ones): its estimate's standard error there is ~1e-3, far below the 0.25 steps between
/// noise types, and it keeps the identification cheap on 10⁸-sample records.
const ACF_MAX_POINTS: usize = 1 << 20;

/// Fewest averaged points for the lag-1 ACF method (below: B1 and R(n)).
const ACF_MIN_POINTS: usize = 30;

/// Stable32's stop ratio `r` of an estimator: its octave runs end at `m = N/r` (5 for the normal
/// Allan and Hadamard variances, 4 for the overlapping and modified ones, as tabulated from
/// Riley's Stable32 documentation by allantoolkit, `tables.yml`; the octave sets here stop at
/// the same `τ`, see [`super::TauSpec`]).
fn stop_ratio(kind: AllanKind) -> usize {
    match kind.base() {
        AllanKind::Allan | AllanKind::Hadamard => 5,
        _ => 4,
    }
}

/// Whether `α` is identified at factor `m` (else the previous `τ`'s is repeated): at least
/// `2r` non-overlapping `m`-averages of the `N − 1` rate points (`r` the stop ratio).
fn within_identification_limit(n_phase: usize, kind: AllanKind, m: usize) -> bool {
    n_phase.saturating_sub(1) / m.max(1) >= 2 * stop_ratio(kind)
}

/// Noise `α` identified at factor `m` itself (lag-1 ACF or B1/R(n)), no limit applied.
fn identify_at(z: &Phase<'_>, data_kind: DataKind, kind: AllanKind, m: usize) -> i32 {
    let d_max = kind.order();
    let alpha_min = if d_max == 3 { -4 } else { -2 };
    let n_phase = z.len();
    let n_avg = n_phase.saturating_sub(1) / m;
    let averages_upto = |limit: usize| -> Vec<f64> {
        let x = z.every(m, n_avg.min(limit) + 1);
        x.windows(2).map(|w| (w[1] - w[0]) / m as f64).collect()
    };
    let alpha = match data_kind {
        DataKind::Rate | DataKind::Frequency if n_avg >= ACF_MIN_POINTS => {
            acf_noise_id(averages_upto(ACF_MAX_POINTS), false, d_max)
        }
        DataKind::Phase if n_phase.div_ceil(m) >= ACF_MIN_POINTS => acf_noise_id(
            z.every(m, n_phase.div_ceil(m).min(ACF_MAX_POINTS)),
            true,
            d_max,
        ),
        _ => {
            // B1 ratio of the m-averages, R(n) = MVAR/AVAR to split white / flicker PM.
            let y = averages_upto(usize::MAX);
            let n_terms = kind.terms(n_phase, m);
            if y.len() < 2 || n_terms < 2 {
                return 0;
            }
            let nf = y.len() as f64;
            let mean = y.iter().sum::<f64>() / nf;
            let var = y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (nf - 1.0);
            let avar =
                y.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum::<f64>() / (2.0 * (nf - 1.0));
            let b1 = if avar > 0.0 { var / avar } else { 1.0 };
            // R(n) costs a pass over the record: only evaluated when B1 leaves white vs flicker PM.
            let rn = || {
                let (nm, na) = (
                    AllanKind::Modified.terms(n_phase, m),
                    AllanKind::Allan.terms(n_phase, m),
                );
                (nm >= 1 && na >= 1).then(|| {
                    let x = z.every(m, na + 2);
                    let mf = m as f64;
                    let av = super::allan_sum(|k| x[k], na) / (2.0 * mf * mf * na as f64);
                    if av > 0.0 {
                        let sum = match z {
                            Phase::Stored(z) => super::modified_sum(|| *z, m, nm),
                            Phase::Rate(_) => super::modified_sum(|| Cursor::new(z), m, nm),
                        };
                        sum / (2.0 * mf.powi(4) * nm as f64) / av
                    } else {
                        1.0
                    }
                })
            };
            b1_noise_id(b1, n_terms, rn, m, alpha_min)
        }
    };
    alpha.clamp(alpha_min, 2)
}

/// Dominant noise `α` at every factor of a run `ms` (any order; returned in the order of `ms`),
/// as Stable32 reports it (see [`self`]): identified at each `m` within the identification
/// limit, and beyond it the `α` of the next shorter factor of the run. When no shorter factor
/// of the run is within the limit, the `α` of the largest `m/2ᵏ` within it is used.
///
/// `z` is the mean-free phase in rate samples (`N` points): for rate data `y`, `z_0 = 0`,
/// `z_k = Σ_{i<k} (y_i − ȳ)`. [`super::compute`] with a confidence level reports the same `α`
/// for its `τ` list (it runs this on the phase it rebuilds from the samples).
pub fn identify_noise_run(
    z: &[f64],
    data_kind: DataKind,
    kind: AllanKind,
    ms: &[usize],
) -> Vec<i32> {
    identify_run(&Phase::Stored(z), data_kind, kind, ms)
}

/// [`identify_noise_run`] on a stored or rebuilt phase (the results are the same).
pub(super) fn identify_run(
    z: &Phase<'_>,
    data_kind: DataKind,
    kind: AllanKind,
    ms: &[usize],
) -> Vec<i32> {
    use rayon::prelude::*;
    let n_phase = z.len();
    let mut order: Vec<usize> = (0..ms.len()).collect();
    order.sort_by_key(|&i| ms[i]);
    let identified: Vec<Option<i32>> = ms
        .par_iter()
        .with_max_len(1)
        .map(|&m| {
            (m >= 1 && within_identification_limit(n_phase, kind, m))
                .then(|| identify_at(z, data_kind, kind, m))
        })
        .collect();
    let mut alphas = vec![0; ms.len()];
    let mut previous: Option<i32> = None;
    for i in order {
        let alpha = match (identified[i], previous) {
            (Some(a), _) => a,
            (None, Some(p)) => p,
            (None, None) => {
                let mut m = ms[i].max(1);
                while m > 1 && !within_identification_limit(n_phase, kind, m) {
                    m /= 2;
                }
                identify_at(z, data_kind, kind, m)
            }
        };
        alphas[i] = alpha;
        previous = Some(alpha);
    }
    alphas
}

// ---------------------------------------------------------------- Greenhall EDF

fn sw(t: f64, alpha: i32) -> f64 {
    let tl = |p: i32| {
        if t == 0.0 {
            0.0
        } else {
            t.powi(p) * t.abs().ln()
        }
    };
    match alpha {
        2 => -t.abs(),
        1 => tl(2),
        0 => t.abs().powi(3),
        -1 => tl(4),
        -2 => t.abs().powi(5),
        -3 => tl(6),
        _ => t.abs().powi(7),
    }
}

/// `F = None` stands for `F = ∞`.
fn sx(t: f64, f: Option<f64>, alpha: i32) -> f64 {
    match f {
        None => sw(t, alpha + 2),
        Some(f) => f * f * (2.0 * sw(t, alpha) - sw(t - 1.0 / f, alpha) - sw(t + 1.0 / f, alpha)),
    }
}

fn sz(t: f64, f: Option<f64>, alpha: i32, d: u32) -> f64 {
    let s = |u: f64| sx(u, f, alpha);
    match d {
        1 => 2.0 * s(t) - s(t - 1.0) - s(t + 1.0),
        2 => 6.0 * s(t) - 4.0 * s(t - 1.0) - 4.0 * s(t + 1.0) + s(t - 2.0) + s(t + 2.0),
        _ => {
            20.0 * s(t) - 15.0 * s(t - 1.0) - 15.0 * s(t + 1.0)
                + 6.0 * s(t - 2.0)
                + 6.0 * s(t + 2.0)
                - s(t - 3.0)
                - s(t + 3.0)
        }
    }
}

fn basic_sum(j: f64, m_terms: f64, s: f64, f: Option<f64>, alpha: i32, d: u32) -> f64 {
    let mut total =
        sz(0.0, f, alpha, d).powi(2) + (1.0 - j / m_terms) * sz(j / s, f, alpha, d).powi(2);
    let mut k = 1.0;
    while k < j {
        total += 2.0 * (1.0 - k / m_terms) * sz(k / s, f, alpha, d).powi(2);
        k += 1.0;
    }
    total
}

fn table1(alpha: i32, d: u32) -> (f64, f64) {
    const T: [[(f64, f64); 3]; 7] = [
        [
            (2.0 / 3.0, 1.0 / 3.0),
            (7.0 / 9.0, 0.5),
            (22.0 / 25.0, 2.0 / 3.0),
        ],
        [(0.840, 0.345), (0.997, 0.616), (1.141, 0.843)],
        [(1.079, 0.368), (1.033, 0.607), (1.184, 0.848)],
        [(-1.0, -1.0), (1.048, 0.534), (1.180, 0.816)],
        [(-1.0, -1.0), (1.302, 0.535), (1.175, 0.777)],
        [(-1.0, -1.0), (-1.0, -1.0), (1.194, 0.703)],
        [(-1.0, -1.0), (-1.0, -1.0), (1.489, 0.702)],
    ];
    T[(2 - alpha) as usize][(d - 1) as usize]
}

fn table2(alpha: i32, d: u32) -> (f64, f64) {
    const T: [[(f64, f64); 3]; 7] = [
        [(1.5, 0.5), (35.0 / 18.0, 1.0), (231.0 / 100.0, 1.5)],
        [(78.6, 25.2), (790.0, 410.0), (9950.0, 6520.0)],
        [
            (2.0 / 3.0, 1.0 / 6.0),
            (2.0 / 3.0, 1.0 / 3.0),
            (7.0 / 9.0, 0.5),
        ],
        [(-1.0, -1.0), (0.852, 0.375), (0.997, 0.617)],
        [(-1.0, -1.0), (1.079, 0.368), (1.033, 0.607)],
        [(-1.0, -1.0), (-1.0, -1.0), (1.053, 0.553)],
        [(-1.0, -1.0), (-1.0, -1.0), (1.302, 0.535)],
    ];
    T[(2 - alpha) as usize][(d - 1) as usize]
}

fn table3(d: u32) -> (f64, f64) {
    [(6.0, 4.0), (15.23, 12.0), (47.8, 40.0)][(d - 1) as usize]
}

fn binom(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// Greenhall's EDF of the estimator `kind` for noise `alpha` at averaging factor `m` with
/// `n_phase` phase points (rate data: samples + 1). `None` when it does not exist
/// (`α + 2d ≤ 1`, or fewer points than the estimator's span).
pub fn edf(alpha: i32, kind: super::AllanKind, m: usize, n_phase: usize) -> Option<f64> {
    edf_greenhall(alpha, kind.edf_kind(), m, n_phase)
}

/// Greenhall's EDF for noise `alpha`, averaging factor `m` and `n_phase` phase points.
/// Returns `None` when `alpha + 2d ≤ 1` (the variance does not converge) or too few points.
pub(crate) fn edf_greenhall(alpha: i32, kind: EdfKind, m: usize, n_phase: usize) -> Option<f64> {
    let d = kind.d;
    if alpha + 2 * d as i32 <= 1 || !(-4..=2).contains(&alpha) {
        return None;
    }
    let mf = m as f64;
    let f = if kind.modified { 1.0 } else { mf };
    let s = if kind.overlapping { mf } else { 1.0 };
    let l = mf / f + mf * d as f64;
    if (n_phase as f64) < l {
        return None;
    }
    let m_terms = 1.0 + (s * (n_phase as f64 - l) / mf).floor();
    let j = m_terms.min((d as f64 + 1.0) * s);
    const J_MAX: f64 = 100.0;
    let r = m_terms / s;
    let df = d as f64;
    let inv = if kind.modified {
        if j <= J_MAX {
            basic_sum(j, m_terms, s, Some(1.0), alpha, d)
                / (sz(0.0, Some(1.0), alpha, d).powi(2) * m_terms)
        } else if r > df + 1.0 {
            let (a0, a1) = table1(alpha, d);
            (a0 - a1 / r) / r
        } else {
            let mp = J_MAX / r;
            basic_sum(J_MAX, J_MAX, mp, Some(1.0), alpha, d)
                / (sz(0.0, Some(1.0), alpha, d).powi(2) * J_MAX)
        }
    } else if alpha <= 0 {
        if j <= J_MAX {
            let fp = if mf * (df + 1.0) <= J_MAX {
                Some(mf)
            } else {
                None
            };
            basic_sum(j, m_terms, s, fp, alpha, d) / (sz(0.0, fp, alpha, d).powi(2) * m_terms)
        } else if r > df + 1.0 {
            let (a0, a1) = table2(alpha, d);
            (a0 - a1 / r) / r
        } else {
            let mp = J_MAX / r;
            basic_sum(J_MAX, J_MAX, mp, None, alpha, d) / (sz(0.0, None, alpha, d).powi(2) * J_MAX)
        }
    } else if alpha == 1 {
        if j <= J_MAX {
            basic_sum(j, m_terms, s, Some(mf), 1, d) / (sz(0.0, Some(mf), 1, d).powi(2) * m_terms)
        } else if r > df + 1.0 {
            let (a0, a1) = table2(1, d);
            let (b0, b1) = table3(d);
            (a0 - a1 / r) / ((b0 + b1 * mf.ln()).powi(2) * r)
        } else {
            let mp = J_MAX / r;
            let (b0, b1) = table3(d);
            basic_sum(J_MAX, J_MAX, mp, Some(mp), 1, d) / ((b0 + b1 * mf.ln()).powi(2) * J_MAX)
        }
    } else {
        // alpha = 2, unmodified.
        let k = r.ceil();
        if k <= df {
            // Too few terms for the asymptotic form: the exact basic sum (Greenhall eq. 10).
            basic_sum(j, m_terms, s, Some(mf), 2, d) / (sz(0.0, Some(mf), 2, d).powi(2) * m_terms)
        } else {
            let a0 = binom(4 * d, 2 * d) / binom(2 * d, d).powi(2);
            let a1 = df / 2.0;
            (a0 - a1 / r) / m_terms
        }
    };
    let edf = 1.0 / inv;
    (edf.is_finite() && edf > 0.0).then_some(edf)
}

// ---------------------------------------------------------------- chi-square quantiles

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, n = 9; ~1e-15 relative).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularized lower incomplete gamma `P(a, x)` (series / Lentz continued fraction).
fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let gln = ln_gamma(a);
    if x < a + 1.0 {
        let (mut ap, mut sum) = (a, 1.0 / a);
        let mut del = sum;
        for _ in 0..100_000 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        sum * (-x + a * x.ln() - gln).exp()
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..100_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        1.0 - (-x + a * x.ln() - gln).exp() * h
    }
}

/// Chi-square CDF with `k` (real, > 0) degrees of freedom.
pub fn chi2_cdf(x: f64, k: f64) -> f64 {
    gamma_p(k / 2.0, x / 2.0)
}

/// Chi-square quantile: the `x` with `chi2_cdf(x, k) = p`, `0 < p < 1` (bisection on a
/// bracketing interval, then Newton polish; relative accuracy ~1e-13).
pub fn chi2_ppf(p: f64, k: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, k.max(1.0));
    while chi2_cdf(hi, k) < p {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_cdf(mid, k) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Chi-square bounds `(σ_low, σ_high)` of a deviation `dev` with `edf` degrees of freedom at
/// confidence `confidence` (NIST SP 1065 eq. 45).
pub fn chi2_bounds(dev: f64, edf: f64, confidence: f64) -> (f64, f64) {
    let pl = (1.0 - confidence).abs().min(confidence.abs()) / 2.0;
    let ph = 1.0 - pl;
    let (cl, ch) = (chi2_ppf(pl, edf), chi2_ppf(ph, edf));
    (dev * (edf / ch).sqrt(), dev * (edf / cl).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi2_quantiles_match_tables() {
        // scipy.stats.chi2.ppf values.
        let cases = [
            (0.158655253931457, 10.0, 5.680617711186439),
            (0.841344746068543, 10.0, 14.32550634452189),
            (0.158655253931457, 1.5, 0.1606435674915431),
            (0.841344746068543, 1234.5, 1284.1756396651608),
        ];
        for (p, k, want) in cases {
            let got = chi2_ppf(p, k);
            assert!(
                ((got - want) / want).abs() < 1e-9,
                "ppf({p},{k}) = {got}, want {want}"
            );
        }
    }
}
