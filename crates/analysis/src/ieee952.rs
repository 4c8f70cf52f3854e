//! IEEE Std 952-1997 (Annex C) noise terms of a rate gyro from its overlapping Allan variance.
//!
//! # Model and units (SI)
//!
//! For rate data in rad/s the five-term model of the Allan variance is
//!
//! ```text
//! AVAR(τ) = 3Q²/τ² + N²/τ + (2 ln2/π)·B² + K²τ/3 + R²τ²/2
//! ```
//!
//! | term | symbol | SI unit | ADEV slope | slope-line reading |
//! |---|---|---|---|---|
//! | quantization | `Q` | rad | −1 | `Q = σ(√3 s)` on the −1 line |
//! | angle random walk | `N` | rad/√s | −½ | `N = σ(1 s)` on the −½ line |
//! | bias instability | `B` | rad/s | 0 | `B = min σ / √(2 ln2/π)` (`= min σ / 0.664`) |
//! | rate random walk | `K` | rad/s/√s | +½ | `K = σ(3 s)` on the +½ line |
//! | rate ramp | `R` | rad/s² | +1 | `R = σ(√2 s)` on the +1 line |
//!
//! **`N` here is IEEE-952's coefficient** (`AVAR = N²/τ`, the density of the *two-sided* PSD):
//! for white rate noise of one-sided density `N₁` (what [`crate::psd::welch`] measures)
//! `N = N₁/√2`; see [`crate::convert`]. The bias-instability model is IEEE-952's
//! flicker PSD `S(f) = B²/(2πf)` (two-sided), whose AVAR is flat at `(2 ln2/π)B²` for
//! `τ ≫ 1/f_h`.
//!
//! # Two readings
//!
//! * [`slope_readings`]: the classic graphical method. For each term, the points whose local
//!   log-log slope (central difference, end points one-sided) lies within ±0.15 of the term's
//!   slope are fitted with a line of that fixed slope (weighted mean of `ln σ − s ln τ`,
//!   weights from the confidence intervals), and the line is read at the term's `τ`.
//! * [`fit`]: weighted least squares of the five-term model to the AVAR values with
//!   non-negative coefficients (exact NNLS by enumerating the 31 supports of 5 unknowns). The
//!   weight of point `i` is `edf_i / (2 AVAR_i²)` (the inverse variance of a chi-square AVAR
//!   estimate), or `1/AVAR_i²` where the point carries no EDF; the relative uncertainty of a
//!   point is floored at `√(m/(2n))` (see `rel_sigma`). Each term's uncertainty comes from
//!   the covariance of the fitted support, treating the points as independent (fair for octave
//!   spacing, optimistic for denser sets); its `τ` range is where it is the largest term of the
//!   fitted model.
//!
//! [`Ieee952Terms::display`] gives the customary units: °/√h and °/s/√Hz (the latter as the
//! one-sided density `√2·N`), °/h, °/h/√h, °/h², µrad.

use serde::Serialize;

use crate::allan::AllanPoint;
use crate::convert;

/// `√(2 ln2/π) = 0.6643…`, the ratio of the flicker floor of ADEV to `B`.
pub const BIAS_INSTABILITY_FACTOR: f64 = 0.664_282_410_469_089_1;

/// Errors of the term extraction.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum Ieee952Error {
    /// Too few usable points (positive deviation, finite τ) for a fit.
    #[error("need at least {needed} Allan points with a positive deviation, got {got}")]
    TooFewPoints {
        /// Usable points given.
        got: usize,
        /// Needed.
        needed: usize,
    },
}

/// One of the five terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Term {
    /// Quantization noise `Q`, rad.
    Quantization,
    /// Angle random walk `N`, rad/√s.
    AngleRandomWalk,
    /// Bias instability `B`, rad/s.
    BiasInstability,
    /// Rate random walk `K`, rad/s/√s.
    RateRandomWalk,
    /// Rate ramp `R`, rad/s².
    RateRamp,
}

impl Term {
    /// All terms in model order.
    pub const ALL: [Term; 5] = [
        Term::Quantization,
        Term::AngleRandomWalk,
        Term::BiasInstability,
        Term::RateRandomWalk,
        Term::RateRamp,
    ];

    /// Slope of the term on a log-log ADEV plot.
    pub fn adev_slope(self) -> f64 {
        match self {
            Term::Quantization => -1.0,
            Term::AngleRandomWalk => -0.5,
            Term::BiasInstability => 0.0,
            Term::RateRandomWalk => 0.5,
            Term::RateRamp => 1.0,
        }
    }

    /// Basis function of the AVAR model: the term's AVAR per unit coefficient².
    pub fn basis(self, tau_s: f64) -> f64 {
        match self {
            Term::Quantization => 3.0 / (tau_s * tau_s),
            Term::AngleRandomWalk => 1.0 / tau_s,
            Term::BiasInstability => BIAS_INSTABILITY_FACTOR * BIAS_INSTABILITY_FACTOR,
            Term::RateRandomWalk => tau_s / 3.0,
            Term::RateRamp => tau_s * tau_s / 2.0,
        }
    }

    /// The customary symbol: `Q`, `N`, `B`, `K`, `R`.
    pub fn symbol(self) -> &'static str {
        match self {
            Term::Quantization => "Q",
            Term::AngleRandomWalk => "N",
            Term::BiasInstability => "B",
            Term::RateRandomWalk => "K",
            Term::RateRamp => "R",
        }
    }

    /// The datasheet unit of [`Term::display_value`].
    pub fn display_unit(self) -> &'static str {
        match self {
            Term::Quantization => "µrad",
            Term::AngleRandomWalk => "°/√h",
            Term::BiasInstability => "°/h",
            Term::RateRandomWalk => "°/h/√h",
            Term::RateRamp => "°/h²",
        }
    }

    /// An SI value of this term (rad-based, see [`Term`]) in its datasheet unit.
    pub fn display_value(self, si: f64) -> f64 {
        match self {
            Term::Quantization => si * 1e6,
            Term::AngleRandomWalk => convert::rad_rt_s_to_deg_rt_h(si),
            Term::BiasInstability => convert::rad_s_to_deg_h(si),
            Term::RateRandomWalk => convert::rad_s_rt_s_to_deg_h_rt_h(si),
            Term::RateRamp => convert::rad_s2_to_deg_h2(si),
        }
    }

    /// `value ± uncertainty unit` in datasheet units.
    fn describe_si(self, value: f64, uncertainty: f64) -> String {
        format!(
            "{} ± {} {}",
            significant(self.display_value(value)),
            significant(self.display_value(uncertainty)),
            self.display_unit()
        )
    }

    /// The `τ` at which the term's line equals its coefficient (slope-line reading).
    pub fn reading_tau_s(self) -> Option<f64> {
        match self {
            Term::Quantization => Some(3f64.sqrt()),
            Term::AngleRandomWalk => Some(1.0),
            Term::BiasInstability => None,
            Term::RateRandomWalk => Some(3.0),
            Term::RateRamp => Some(2f64.sqrt()),
        }
    }
}

/// `v` to 4 significant digits, in exponent form outside 1e-3..1e5: a note's number says no
/// more than the estimate knows (and reads the same from a log's f32 and its decimal export).
fn significant(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = v.abs().log10().floor() as i32;
    if (-3..5).contains(&e) {
        format!("{:.*}", (3 - e).max(0) as usize, v)
    } else {
        format!("{v:.3e}")
    }
}

/// A term's value (SI, see [`Term`]) with its 1-σ uncertainty and the `τ` range it rests on.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TermEstimate {
    /// Which term.
    pub term: Term,
    /// Coefficient in SI units.
    pub value: f64,
    /// 1-σ uncertainty, same unit.
    pub uncertainty: f64,
    /// Shortest `τ` used / dominated.
    pub tau_min_s: f64,
    /// Longest `τ` used / dominated.
    pub tau_max_s: f64,
    /// Number of Allan points in that range.
    pub points: usize,
}

/// The five terms (absent when the data show no such region / the fit put it to zero).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ieee952Terms {
    /// `Q`, rad.
    pub quantization: Option<TermEstimate>,
    /// `N` (IEEE-952, two-sided), rad/√s.
    pub angle_random_walk: Option<TermEstimate>,
    /// `B`, rad/s.
    pub bias_instability: Option<TermEstimate>,
    /// `K`, rad/s/√s.
    pub rate_random_walk: Option<TermEstimate>,
    /// `R`, rad/s².
    pub rate_ramp: Option<TermEstimate>,
}

impl Ieee952Terms {
    fn set(&mut self, e: TermEstimate) {
        let slot = match e.term {
            Term::Quantization => &mut self.quantization,
            Term::AngleRandomWalk => &mut self.angle_random_walk,
            Term::BiasInstability => &mut self.bias_instability,
            Term::RateRandomWalk => &mut self.rate_random_walk,
            Term::RateRamp => &mut self.rate_ramp,
        };
        *slot = Some(e);
    }

    /// The estimate of `term`, if present.
    pub fn get(&self, term: Term) -> Option<TermEstimate> {
        match term {
            Term::Quantization => self.quantization,
            Term::AngleRandomWalk => self.angle_random_walk,
            Term::BiasInstability => self.bias_instability,
            Term::RateRandomWalk => self.rate_random_walk,
            Term::RateRamp => self.rate_ramp,
        }
    }

    fn empty() -> Self {
        Self {
            quantization: None,
            angle_random_walk: None,
            bias_instability: None,
            rate_random_walk: None,
            rate_ramp: None,
        }
    }

    /// The terms in customary (degree) units.
    pub fn display(&self) -> Ieee952Display {
        let v = |o: &Option<TermEstimate>| o.map(|e| e.value);
        Ieee952Display {
            quantization_urad: v(&self.quantization).map(|q| q * 1e6),
            angle_random_walk_deg_rt_h: v(&self.angle_random_walk)
                .map(convert::rad_rt_s_to_deg_rt_h),
            angle_random_walk_density_deg_s_rt_hz: v(&self.angle_random_walk)
                .map(|n| convert::rad_s_rt_hz_to_deg_s_rt_hz(convert::density_from_arw(n))),
            bias_instability_deg_h: v(&self.bias_instability).map(convert::rad_s_to_deg_h),
            rate_random_walk_deg_h_rt_h: v(&self.rate_random_walk)
                .map(convert::rad_s_rt_s_to_deg_h_rt_h),
            rate_ramp_deg_h2: v(&self.rate_ramp).map(convert::rad_s2_to_deg_h2),
        }
    }
}

/// [`Ieee952Terms`] in the units of datasheets.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ieee952Display {
    /// `Q` in µrad.
    pub quantization_urad: Option<f64>,
    /// `N` in °/√h.
    pub angle_random_walk_deg_rt_h: Option<f64>,
    /// One-sided white-noise density `√2·N` in °/s/√Hz.
    pub angle_random_walk_density_deg_s_rt_hz: Option<f64>,
    /// `B` in °/h.
    pub bias_instability_deg_h: Option<f64>,
    /// `K` in °/h/√h.
    pub rate_random_walk_deg_h_rt_h: Option<f64>,
    /// `R` in °/h².
    pub rate_ramp_deg_h2: Option<f64>,
}

/// Usable points: positive deviation and `τ`.
fn usable(points: &[AllanPoint]) -> Vec<&AllanPoint> {
    let v = finite_points(points);
    let skip = bandwidth_limited(&v);
    v[skip..].to_vec()
}

/// Points with a positive, finite deviation and `τ`, by `τ`.
fn finite_points(points: &[AllanPoint]) -> Vec<&AllanPoint> {
    let mut v: Vec<&AllanPoint> = points
        .iter()
        .filter(|p| p.deviation > 0.0 && p.tau_s > 0.0 && p.deviation.is_finite())
        .collect();
    v.sort_by(|a, b| a.tau_s.total_cmp(&b.tau_s));
    v
}

/// Steepest slope that still counts as "flatter than white noise" at the short-`τ` end.
const FLAT_SLOPE: f64 = -0.5 + SLOPE_BAND;

/// How many leading points are shaped by the sensor's bandwidth rather than by the five
/// terms: a low-pass filter (a MEMS gyro's internal filter, an autopilot's) makes the curve
/// flat or rising at `τ` shorter than its time constant before it falls at −½, a shape no sum
/// of the five terms has. The leading points before the curve first falls at `−½ + 0.15` or
/// steeper over two successive intervals (within its first half) are left out; a curve that
/// never does (bias instability from the start) keeps them all.
fn bandwidth_limited(v: &[&AllanPoint]) -> usize {
    let slope =
        |i: usize| (v[i + 1].deviation / v[i].deviation).ln() / (v[i + 1].tau_s / v[i].tau_s).ln();
    if v.len() < 4 {
        return 0;
    }
    // The curve has settled where two successive slopes are at least that steep.
    (0..v.len() / 2)
        .find(|&i| slope(i) <= FLAT_SLOPE && slope(i + 1) <= FLAT_SLOPE)
        .unwrap_or(0)
}

/// Relative 1-σ uncertainty of a deviation: half the log width of its interval, or `1/√(2·edf)`,
/// or `1/√n` without either — but never below `√(m/(2n))`, the value for `n/m` independent
/// averages. The floor guards against the optimistic EDF that a mis-identified noise type
/// (short series at the longest `τ`) would give.
fn rel_sigma(p: &AllanPoint) -> f64 {
    let from_ci = match (p.ci_low, p.ci_high, p.edf) {
        (Some(lo), Some(hi), _) if lo > 0.0 && hi > lo => 0.5 * (hi / lo).ln(),
        (_, _, Some(edf)) if edf > 0.0 => 1.0 / (2.0 * edf).sqrt(),
        _ => 1.0 / (p.n.max(1) as f64).sqrt(),
    };
    from_ci.max((p.m.max(1) as f64 / (2.0 * p.n.max(1) as f64)).sqrt())
}

/// Slope-line readings of the five terms (module docs).
pub fn slope_readings(points: &[AllanPoint]) -> Result<Ieee952Terms, Ieee952Error> {
    let pts = usable(points);
    if pts.len() < 3 {
        return Err(Ieee952Error::TooFewPoints {
            got: pts.len(),
            needed: 3,
        });
    }
    let lt: Vec<f64> = pts.iter().map(|p| p.tau_s.ln()).collect();
    let ls: Vec<f64> = pts.iter().map(|p| p.deviation.ln()).collect();
    let k = pts.len();
    let slope = |i: usize| {
        let (a, b) = if i == 0 {
            (0, 1)
        } else if i == k - 1 {
            (k - 2, k - 1)
        } else {
            (i - 1, i + 1)
        };
        (ls[b] - ls[a]) / (lt[b] - lt[a])
    };
    let slopes: Vec<f64> = (0..k).map(slope).collect();
    let mut out = Ieee952Terms::empty();
    for term in Term::ALL {
        let s = term.adev_slope();
        let idx: Vec<usize> = (0..k)
            .filter(|&i| (slopes[i] - s).abs() <= SLOPE_BAND)
            .collect();
        if term == Term::BiasInstability {
            continue;
        }
        if idx.is_empty() {
            continue;
        }
        // The line through ln σ − s ln τ: a weighted mean, each point's uncertainty widened
        // by the model error the scatter shows (extra variance until χ²/dof = 1), so that a
        // curve that is not quite a −½ line is not read off its shortest-τ points alone.
        let r: Vec<f64> = idx.iter().map(|&i| ls[i] - s * lt[i]).collect();
        let u: Vec<f64> = idx.iter().map(|&i| rel_sigma(pts[i])).collect();
        let extra = extra_variance(&u, idx.len().saturating_sub(1), |w| {
            let mean = weighted_mean(&r, w);
            r.iter().map(|v| v - mean).collect()
        });
        let w: Vec<f64> = u.iter().map(|u| 1.0 / (u * u + extra)).collect();
        let ln_c = weighted_mean(&r, &w);
        let sw: f64 = w.iter().sum();
        // The points' own slopes differ from the line's (RMS difference), which moves the
        // reading by that much per unit of ln τ between the points and the reading τ.
        let tau_read = term.reading_tau_s().expect("line terms have a reading tau");
        let mean_lt = idx.iter().map(|&i| lt[i]).sum::<f64>() / idx.len() as f64;
        let slope_rms =
            (idx.iter().map(|&i| (slopes[i] - s).powi(2)).sum::<f64>() / idx.len() as f64).sqrt();
        let systematic = slope_rms * (tau_read.ln() - mean_lt).abs();
        let statistical = (1.0 / sw).sqrt();
        let value = (ln_c + s * tau_read.ln()).exp();
        out.set(TermEstimate {
            term,
            value,
            uncertainty: value * statistical.hypot(systematic),
            tau_min_s: pts[idx[0]].tau_s,
            tau_max_s: pts[*idx.last().expect("non-empty")].tau_s,
            points: idx.len(),
        });
    }
    // Bias instability: the flat minimum, if it is an interior minimum. The reading
    // σ_min/0.664 is an upper bound: the other terms' lines add to the curve there too, and
    // how much they add (from the lines just read) is part of its uncertainty.
    let (imin, _) = ls
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .expect("non-empty");
    if imin != 0 && imin != k - 1 {
        let p = pts[imin];
        let value = p.deviation / BIAS_INSTABILITY_FACTOR;
        let others: f64 = Term::ALL
            .iter()
            .filter_map(|&t| out.get(t).map(|e| e.value * e.value * t.basis(p.tau_s)))
            .sum();
        let corrected =
            (p.deviation * p.deviation - others).max(0.0).sqrt() / BIAS_INSTABILITY_FACTOR;
        out.set(TermEstimate {
            term: Term::BiasInstability,
            value,
            uncertainty: (value * rel_sigma(p)).hypot(value - corrected),
            tau_min_s: p.tau_s,
            tau_max_s: p.tau_s,
            points: 1,
        });
    }
    Ok(out)
}

/// `Σ w v / Σ w`.
fn weighted_mean(v: &[f64], w: &[f64]) -> f64 {
    v.iter().zip(w).map(|(v, w)| v * w).sum::<f64>() / w.iter().sum::<f64>()
}

/// The extra variance `s²` that, added to every point's variance `u_i²`, makes the weighted
/// residuals' `χ²/dof` one (0 when it is already at most one): the model error the scatter
/// shows. `residuals(w)` refits with weights `w` and returns the residuals.
fn extra_variance(u: &[f64], dof: usize, residuals: impl Fn(&[f64]) -> Vec<f64>) -> f64 {
    if dof == 0 {
        return 0.0;
    }
    let chi2 = |s2: f64| {
        let w: Vec<f64> = u.iter().map(|u| 1.0 / (u * u + s2)).collect();
        let r = residuals(&w);
        r.iter().zip(&w).map(|(r, w)| r * r * w).sum::<f64>() / dof as f64
    };
    if chi2(0.0) <= 1.0 {
        return 0.0;
    }
    // χ²(s²) falls with s²: bracket, then bisect in log s².
    let mut hi = u.iter().map(|u| u * u).fold(1e-30f64, f64::max);
    while chi2(hi) > 1.0 && hi < 1e6 {
        hi *= 4.0;
    }
    let mut lo = hi / 4.0;
    while chi2(lo) < 1.0 && lo > 1e-30 {
        lo /= 4.0;
    }
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if chi2(mid) > 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// Local slopes within this of a term's slope count as that term's line.
const SLOPE_BAND: f64 = 0.15;

/// How far the fitted curve may lie from a measured point over the `τ` range a term rests on:
/// `max(FIT_TOLERANCE_FLOOR, 2·u)` relative, `u` the point's relative 1-σ uncertainty.
pub const FIT_TOLERANCE_FLOOR: f64 = 0.05;

/// How well the fitted curve describes the measured deviation where one term rests.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TermFitCheck {
    /// Which term.
    pub term: Term,
    /// The `τ` range the term rests on (where it is the largest term of the model), s.
    pub tau_min_s: f64,
    /// Its upper end, s.
    pub tau_max_s: f64,
    /// Largest `|model/measured − 1|` of the deviation over that range.
    pub worst_relative_misfit: f64,
    /// At which `τ`, s.
    pub worst_tau_s: f64,
    /// The tolerance there, `max(5 %, 2·u)`.
    pub tolerance: f64,
    /// Whether every point of the range is within its tolerance.
    pub within: bool,
}

/// The fitted model: terms, plus the fit's quality.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ieee952Fit {
    /// Fitted terms (a term the fit put to zero is `None`). Uncertainties include the model
    /// misfit: the covariance is scaled by the reduced χ² when it exceeds 1.
    pub terms: Ieee952Terms,
    /// Weighted sum of squared residuals divided by the degrees of freedom, with the points'
    /// own uncertainties (≫ 1: the five-term model does not describe the curve that well).
    pub reduced_chi2: f64,
    /// The relative model error added in quadrature to every point's uncertainty to bring that
    /// χ²/dof to one before the final fit (0 when it already was).
    pub model_error: f64,
    /// Points used.
    pub points: usize,
    /// Terms held at their ceiling, the measured curve (a term alone can never exceed the
    /// deviation: `B ≤ σ_min/0.664`, and so on).
    pub at_ceiling: Vec<Term>,
    /// Per fitted term, how well the curve describes the data where the term rests.
    pub checks: Vec<TermFitCheck>,
    /// Whether every check is within its tolerance.
    pub fits: bool,
}

impl Ieee952Fit {
    /// The fitted model's Allan deviation at `tau_s`.
    pub fn model_adev(&self, tau_s: f64) -> f64 {
        let t = &self.terms;
        [
            &t.quantization,
            &t.angle_random_walk,
            &t.bias_instability,
            &t.rate_random_walk,
            &t.rate_ramp,
        ]
        .iter()
        .filter_map(|o| o.map(|e| e.value * e.value * e.term.basis(tau_s)))
        .sum::<f64>()
        .sqrt()
    }
}

/// How many of a point's standard uncertainties the ceilings of `K` and `R` allow above it.
///
/// They rest on the few long-`τ` averages, which stray jointly (neighbouring `τ` share most of
/// their data): a ceiling at each point's 1-σ upper bound is, over a dozen such points, almost
/// always set by one that strayed low, and held a simulated `K` 10–15 % under its true value.
pub const CEILING_SIGMAS: f64 = 3.0;

/// The largest coefficient `term²` the measured curve allows: a sum of positive terms is never
/// below one of them. For `B` the measured minimum itself (`B ≤ σ_min/0.664`); for `K` and
/// `R`, set by the few long-`τ` averages, each point's upper bound at [`CEILING_SIGMAS`]
/// (`σ·e^{3u}`, `u` its relative uncertainty). `Q` and `N` have none: their ceilings would come
/// from the shortest `τ`, where a sensor's bandwidth lowers the curve below the model.
fn ceiling(term: Term, pts: &[&AllanPoint]) -> f64 {
    match term {
        Term::Quantization | Term::AngleRandomWalk => f64::INFINITY,
        _ => pts
            .iter()
            .map(|p| {
                let high = if term == Term::BiasInstability {
                    p.deviation
                } else {
                    p.deviation * (CEILING_SIGMAS * rel_sigma(p)).exp()
                };
                high * high / term.basis(p.tau_s)
            })
            .fold(f64::INFINITY, f64::min),
    }
}

/// One solution of the bounded least squares.
#[derive(Clone)]
struct BoundedFit {
    rss: f64,
    coef: [f64; 5],
    /// Per coefficient: free (0), zero (1) or at its ceiling (2).
    state: [u8; 5],
    /// Variances of the free coefficients (0 for the others).
    var: Vec<f64>,
    free: usize,
}

impl BoundedFit {
    fn model_var(&self, tau_s: f64) -> f64 {
        (0..5)
            .map(|j| self.coef[j] * Term::ALL[j].basis(tau_s))
            .sum()
    }
}

/// Weighted residual sums of squares (χ² units) closer than this are equally good fits.
const RSS_TIE: f64 = 1e-9;

/// The weighted fit with relative deviation uncertainties `u` and coefficient ceilings,
/// solved exactly over the 3⁵ cases of which coefficients are free, zero or at the ceiling.
fn bounded_fit(pts: &[&AllanPoint], u: &[f64], ceiling: &[f64; 5]) -> Option<BoundedFit> {
    let k = pts.len();
    // Rows scaled by sqrt(weight): residual_i = (AVAR_i − model_i)·sqrt(w_i), with
    // w_i = 1/(AVAR_i·2·u_i)² since the relative uncertainty of AVAR is twice that of ADEV.
    let y: Vec<f64> = u.iter().map(|u| 1.0 / (2.0 * u)).collect(); // AVAR_i·√w_i
    let a: Vec<[f64; 5]> = pts
        .iter()
        .zip(&y)
        .map(|(p, yi)| {
            let avar = p.deviation * p.deviation;
            core::array::from_fn(|j| Term::ALL[j].basis(p.tau_s) / avar * yi)
        })
        .collect();
    let mut best: Option<BoundedFit> = None;
    for code in 0..243u32 {
        let state: [u8; 5] = core::array::from_fn(|j| ((code / 3u32.pow(j as u32)) % 3) as u8);
        let free: Vec<usize> = (0..5).filter(|&j| state[j] == 0).collect();
        if free.len() > k
            || state.iter().all(|&s| s == 1)
            || (0..5).any(|j| state[j] == 2 && !ceiling[j].is_finite())
        {
            continue;
        }
        let fixed: [f64; 5] =
            core::array::from_fn(|j| if state[j] == 2 { ceiling[j] } else { 0.0 });
        let rhs: Vec<f64> = (0..k)
            .map(|i| y[i] - (0..5).map(|j| a[i][j] * fixed[j]).sum::<f64>())
            .collect();
        let (coef_free, var) = if free.is_empty() {
            (Vec::new(), Vec::new())
        } else {
            match lstsq(&a, &rhs, &free) {
                Some(v) => v,
                None => continue,
            }
        };
        let mut coef = fixed;
        let mut feasible = true;
        for (c, &j) in coef_free.iter().zip(&free) {
            // A hair of tolerance: a free coefficient that lands on its bound is that case.
            if *c < 0.0 || *c > ceiling[j] * (1.0 + 1e-12) {
                feasible = false;
            }
            coef[j] = *c;
        }
        if !feasible {
            continue;
        }
        let rss: f64 = (0..k)
            .map(|i| (y[i] - (0..5).map(|j| a[i][j] * coef[j]).sum::<f64>()).powi(2))
            .sum();
        let mut var5 = vec![0.0; 5];
        for (v, &j) in var.iter().zip(&free) {
            var5[j] = *v;
        }
        // Equally good cases (an exactly determined fit of few points: two points are matched
        // by N alone and by Q with K) go to the one with the fewest terms.
        let terms = coef.iter().filter(|c| **c > 0.0).count();
        let better = best.as_ref().is_none_or(|b| {
            let tie = RSS_TIE.max(1e-12 * b.rss);
            let b_terms = b.coef.iter().filter(|c| **c > 0.0).count();
            rss < b.rss - tie || (rss <= b.rss + tie && terms < b_terms)
        });
        if better {
            best = Some(BoundedFit {
                rss,
                coef,
                state,
                var: var5,
                free: free.len(),
            });
        }
    }
    best
}

/// Weighted least squares of the five-term model with bounds (module docs).
///
/// Each coefficient `c_j = term²` is bounded by `0 ≤ c_j ≤ min_i AVAR_i / basis_j(τ_i)`: a sum
/// of positive terms is never below any one of them, so no term may rise above the measured
/// curve (for `B`: `B ≤ σ_min/0.664`). The bounded problem is solved exactly by enumerating
/// which coefficients are free, zero or at their ceiling (3⁵ cases, each a small QR).
pub fn fit(points: &[AllanPoint]) -> Result<Ieee952Fit, Ieee952Error> {
    let pts = usable(points);
    if pts.len() < 2 {
        return Err(Ieee952Error::TooFewPoints {
            got: pts.len(),
            needed: 2,
        });
    }
    let k = pts.len();
    let ceiling: [f64; 5] = core::array::from_fn(|j| ceiling(Term::ALL[j], &pts));
    let u0: Vec<f64> = pts.iter().map(|p| rel_sigma(p)).collect();
    let solve = |u: &[f64]| bounded_fit(&pts, u, &ceiling);
    // χ² of the points' own uncertainties (the misfit measure reported), then the model error
    // that brings it to one, added to every point's uncertainty before the final fit: the
    // coefficients' uncertainties then include the misfit, and a curve the model cannot follow
    // is not fitted to its most precise (shortest-τ) points alone.
    let first = solve(&u0).ok_or(Ieee952Error::TooFewPoints { got: k, needed: 2 })?;
    let dof_of = |f: &BoundedFit| (k as f64 - f.free as f64).max(1.0);
    let reduced_chi2 = first.rss / dof_of(&first);
    let extra = extra_variance(&u0, k.saturating_sub(first.free), |w| {
        let u: Vec<f64> = w.iter().map(|w| 1.0 / w.sqrt()).collect();
        match solve(&u) {
            Some(f) => pts
                .iter()
                .map(|p| (f.model_var(p.tau_s) / (p.deviation * p.deviation) - 1.0) / 2.0)
                .collect(),
            None => vec![0.0; k],
        }
    });
    let u: Vec<f64> = u0.iter().map(|u| (u * u + extra).sqrt()).collect();
    let fitted = solve(&u).unwrap_or(first);
    let BoundedFit {
        rss,
        coef,
        state,
        var,
        ..
    } = fitted.clone();
    let misfit_scale = (rss / dof_of(&fitted)).max(1.0);
    let model_var = |tau: f64| -> f64 {
        (0..5)
            .map(|j| coef[j] * Term::ALL[j].basis(tau))
            .sum::<f64>()
    };
    let mut terms = Ieee952Terms::empty();
    let mut at_ceiling = Vec::new();
    let mut checks = Vec::new();
    let p_min = pts
        .iter()
        .min_by(|a, b| a.deviation.total_cmp(&b.deviation))
        .expect("non-empty");
    for j in 0..5 {
        let c = coef[j];
        if c <= 0.0 {
            continue;
        }
        let term = Term::ALL[j];
        let value = c.sqrt();
        // Range where this term is the largest contribution.
        let dominated: Vec<&&AllanPoint> = pts
            .iter()
            .filter(|p| {
                let own = c * term.basis(p.tau_s);
                (0..5).all(|jj| coef[jj] * Term::ALL[jj].basis(p.tau_s) <= own)
            })
            .collect();
        let uncertainty = if state[j] == 2 {
            // At its ceiling: as uncertain as the point that sets it.
            let binding = pts
                .iter()
                .min_by(|a, b| {
                    let r = |p: &AllanPoint| p.deviation * p.deviation / term.basis(p.tau_s);
                    r(a).total_cmp(&r(b))
                })
                .unwrap_or(p_min);
            at_ceiling.push(term);
            value * rel_sigma(binding)
        } else {
            (var[j] * misfit_scale).sqrt() / (2.0 * value)
        };
        let (lo, hi) = dominated
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
                (lo.min(p.tau_s), hi.max(p.tau_s))
            });
        terms.set(TermEstimate {
            term,
            value,
            uncertainty,
            tau_min_s: if dominated.is_empty() { f64::NAN } else { lo },
            tau_max_s: if dominated.is_empty() { f64::NAN } else { hi },
            points: dominated.len(),
        });
        if let Some(check) = dominated
            .iter()
            .map(|p| {
                let misfit = (model_var(p.tau_s).sqrt() / p.deviation - 1.0).abs();
                let tolerance = FIT_TOLERANCE_FLOOR.max(2.0 * rel_sigma(p));
                (misfit, p.tau_s, tolerance)
            })
            .max_by(|a, b| (a.0 / a.2).total_cmp(&(b.0 / b.2)))
        {
            let within = dominated.iter().all(|p| {
                (model_var(p.tau_s).sqrt() / p.deviation - 1.0).abs()
                    <= FIT_TOLERANCE_FLOOR.max(2.0 * rel_sigma(p))
            });
            checks.push(TermFitCheck {
                term,
                tau_min_s: lo,
                tau_max_s: hi,
                worst_relative_misfit: check.0,
                worst_tau_s: check.1,
                tolerance: check.2,
                within,
            });
        }
    }
    let fits = checks.iter().all(|c| c.within);
    Ok(Ieee952Fit {
        terms,
        reduced_chi2,
        model_error: extra.sqrt(),
        points: k,
        at_ceiling,
        checks,
        fits,
    })
}

/// A term as read off the slope lines and as fitted, side by side.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TermComparison {
    /// Which term.
    pub term: Term,
    /// The slope-line reading (SI), if any.
    pub slope: Option<TermEstimate>,
    /// The fitted value (SI), if any.
    pub fit: Option<TermEstimate>,
    /// `|slope − fit| / √(u_slope² + u_fit²)` when both exist.
    pub z: Option<f64>,
    /// Whether they agree within 2 combined standard uncertainties (`None`: one is absent).
    pub agree: Option<bool>,
}

/// Both readings of the terms, their comparison and a plain verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ieee952Analysis {
    /// The slope-line readings (absent when fewer than 3 usable points).
    pub slope_readings: Option<Ieee952Terms>,
    /// The fit (absent when fewer than 2 usable points).
    pub fit: Option<Ieee952Fit>,
    /// Per term present in either reading.
    pub comparison: Vec<TermComparison>,
    /// Plain-language findings: what is absent and why, disagreements, misfit.
    pub notes: Vec<String>,
}

/// Readings farther apart than this many combined standard uncertainties disagree.
pub const AGREEMENT_SIGMAS: f64 = 2.0;

/// Slope readings, the fit and their comparison; too few points give absent readings with a
/// note, never an error.
pub fn analyse(points: &[AllanPoint]) -> Ieee952Analysis {
    let mut notes = Vec::new();
    let slope = match slope_readings(points) {
        Ok(s) => Some(s),
        Err(e) => {
            notes.push(format!("no slope-line readings: {e}"));
            None
        }
    };
    let fit = match fit(points) {
        Ok(f) => Some(f),
        Err(e) => {
            notes.push(format!("no fit of the five-term model: {e}"));
            None
        }
    };
    let get = |t: &Option<Ieee952Terms>, term: Term| t.as_ref().and_then(|t| t.get(term));
    let fit_terms = fit.as_ref().map(|f| f.terms.clone());
    let mut comparison = Vec::new();
    for term in Term::ALL {
        let (s, f) = (get(&slope, term), get(&fit_terms, term));
        if s.is_none() && f.is_none() {
            continue;
        }
        let z = s.zip(f).map(|(s, f)| {
            let u = s.uncertainty.hypot(f.uncertainty);
            if u > 0.0 {
                (s.value - f.value).abs() / u
            } else if s.value == f.value {
                0.0
            } else {
                f64::INFINITY
            }
        });
        let agree = z.map(|z| z <= AGREEMENT_SIGMAS);
        if agree == Some(false) {
            let (s, f) = (s.expect("both"), f.expect("both"));
            notes.push(format!(
                "{}: the slope-line reading {} and the fit {} disagree ({:.1} combined standard uncertainties apart)",
                term.symbol(),
                term.describe_si(s.value, s.uncertainty),
                term.describe_si(f.value, f.uncertainty),
                z.unwrap_or(f64::INFINITY)
            ));
        }
        comparison.push(TermComparison {
            term,
            slope: s,
            fit: f,
            z,
            agree,
        });
    }
    if let Some(f) = &fit {
        for c in f.checks.iter().filter(|c| !c.within) {
            notes.push(format!(
                "the five-term model does not fit where {} rests (τ = {:.3e} … {:.3e} s): {:.1} % off the measured deviation at τ = {:.3e} s, tolerance {:.1} %",
                c.term.symbol(),
                c.tau_min_s,
                c.tau_max_s,
                100.0 * c.worst_relative_misfit,
                c.worst_tau_s,
                100.0 * c.tolerance
            ));
        }
        for t in &f.at_ceiling {
            notes.push(format!(
                "{} is at its ceiling, the measured curve (a single term can never lie above it)",
                t.symbol()
            ));
        }
    }
    Ieee952Analysis {
        slope_readings: slope,
        fit,
        comparison,
        notes,
    }
}

impl Ieee952Analysis {
    /// Whether both readings exist, agree on every shared term and the fit is within its
    /// tolerance everywhere.
    pub fn consistent(&self) -> bool {
        self.fit.as_ref().is_some_and(|f| f.fits)
            && self.slope_readings.is_some()
            && self.comparison.iter().all(|c| c.agree != Some(false))
    }

    /// A plain-text table in datasheet units: term, slope reading, fit, verdict; then notes.
    pub fn table(&self) -> String {
        let mut out = String::new();
        out.push_str(&format!(
            "  {:<3} {:>24} {:>24}  {:<10} unit\n",
            "", "slope lines", "fit", "verdict"
        ));
        for c in &self.comparison {
            let cell = |e: Option<TermEstimate>| {
                e.map(|e| {
                    let (v, u) = (
                        c.term.display_value(e.value),
                        c.term.display_value(e.uncertainty),
                    );
                    format!("{v:.4} ± {u:.4}")
                })
                .unwrap_or_else(|| "—".into())
            };
            let verdict = match c.agree {
                Some(true) => "agree",
                Some(false) => "DISAGREE",
                None => "one only",
            };
            out.push_str(&format!(
                "  {:<3} {:>24} {:>24}  {:<10} {}\n",
                c.term.symbol(),
                cell(c.slope),
                cell(c.fit),
                verdict,
                c.term.display_unit()
            ));
        }
        if let Some(f) = &self.fit {
            out.push_str(&format!(
                "  fit: reduced chi2 {:.2}, {} points, {}\n",
                f.reduced_chi2,
                f.points,
                if f.fits {
                    "within tolerance where each term rests"
                } else {
                    "OUTSIDE its tolerance (see notes)"
                }
            ));
        }
        for n in &self.notes {
            out.push_str(&format!("  note: {n}\n"));
        }
        out
    }
}

/// Least squares on the columns `cols` of `a` (Householder QR after column scaling); returns
/// the coefficients and their variances (diagonal of `(AᵀA)⁻¹`).
fn lstsq(a: &[[f64; 5]], y: &[f64], cols: &[usize]) -> Option<(Vec<f64>, Vec<f64>)> {
    let k = a.len();
    let p = cols.len();
    let scale: Vec<f64> = cols
        .iter()
        .map(|&j| (0..k).map(|i| a[i][j] * a[i][j]).sum::<f64>().sqrt())
        .collect();
    if scale.iter().any(|s| *s == 0.0 || !s.is_finite()) {
        return None;
    }
    // Column-major copy of the scaled design, and the right-hand side.
    let mut m: Vec<Vec<f64>> = cols
        .iter()
        .zip(&scale)
        .map(|(&j, s)| (0..k).map(|i| a[i][j] / s).collect())
        .collect();
    let mut b = y.to_vec();
    let mut r = vec![vec![0.0; p]; p];
    for c in 0..p {
        let norm = (c..k).map(|i| m[c][i] * m[c][i]).sum::<f64>().sqrt();
        if norm < 1e-12 {
            return None;
        }
        let alpha = if m[c][c] > 0.0 { -norm } else { norm };
        let mut v: Vec<f64> = (c..k).map(|i| m[c][i]).collect();
        v[0] -= alpha;
        let vnorm2: f64 = v.iter().map(|x| x * x).sum();
        let reflect = |col: &mut Vec<f64>| {
            let dot: f64 = v.iter().zip(&col[c..]).map(|(a, b)| a * b).sum();
            let f = 2.0 * dot / vnorm2;
            col[c..].iter_mut().zip(&v).for_each(|(x, vi)| *x -= f * vi);
        };
        for col in m.iter_mut().skip(c) {
            reflect(col);
        }
        reflect(&mut b);
        for (cc, col) in m.iter().enumerate().skip(c) {
            r[c][cc] = col[c];
        }
    }
    // Back substitution R x = Qᵀb; R⁻¹ for the covariance.
    let mut x = vec![0.0; p];
    for i in (0..p).rev() {
        let s: f64 = (i + 1..p).map(|j| r[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / r[i][i];
    }
    let mut rinv = vec![vec![0.0; p]; p];
    for j in 0..p {
        rinv[j][j] = 1.0 / r[j][j];
        for i in (0..j).rev() {
            let s: f64 = (i + 1..=j).map(|l| r[i][l] * rinv[l][j]).sum();
            rinv[i][j] = -s / r[i][i];
        }
    }
    let var: Vec<f64> = (0..p)
        .map(|i| (i..p).map(|j| rinv[i][j] * rinv[i][j]).sum::<f64>() / (scale[i] * scale[i]))
        .collect();
    let coef: Vec<f64> = x.iter().zip(&scale).map(|(xi, s)| xi / s).collect();
    Some((coef, var))
}
