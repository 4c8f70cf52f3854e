//! The estimators beyond the classic five (TDEV, the total deviations, the Theo family, TIE)
//! over a run of factors, with their noise type, EDF and confidence intervals where they have
//! one (module docs of [`super`], "Confidence intervals").

use rayon::prelude::*;

use super::{AllanKind, AllanOptions, AllanPoint, DataKind, ci, sweep, theo, tie, total};
use crate::progress::Progress;

/// Work units of one `τ` for the progress bar (about one per inner term).
fn cost(kind: AllanKind, n_phase: usize, m: usize) -> u64 {
    let n = kind.terms(n_phase, m) as u64;
    let m = m as u64;
    match kind {
        AllanKind::ModifiedTotal | AllanKind::TimeTotal | AllanKind::HadamardTotal => n * 18 * m,
        AllanKind::Theo1 | AllanKind::TheoBr | AllanKind::TheoH => n * m.div_ceil(2),
        _ => n,
    }
}

/// Equivalent degrees of freedom of `kind` at `m` for noise `alpha`, where one is published:
/// TDEV as MDEV (Greenhall); TOTDEV `b·T/τ − c` (NIST SP 1065 table 7: white FM 1.50, 0;
/// flicker FM 1.17, 0.22; random-walk FM 0.93, 0.36), OADEV's Greenhall EDF for phase noise;
/// MTOTDEV and TTOTDEV `b·T/τ − c` (table 8: white PM 1.90, 2.1; flicker PM 1.20, 1.40; white
/// FM 1.10, 1.2; flicker FM 0.85, 0.50; random-walk FM 0.75, 0.31), `T/τ = (N − 1)/m`.
fn edf(kind: AllanKind, alpha: i32, m: usize, n_phase: usize) -> Option<f64> {
    let t_over_tau = n_phase.saturating_sub(1) as f64 / m as f64;
    let linear = |(b, c): (f64, f64)| {
        let e = b * t_over_tau - c;
        (e.is_finite() && e > 0.0).then_some(e)
    };
    match kind {
        AllanKind::Time => ci::edf(alpha, AllanKind::Modified, m, n_phase),
        AllanKind::Total => match alpha {
            0 => linear((1.50, 0.0)),
            -1 => linear((1.17, 0.22)),
            -2 => linear((0.93, 0.36)),
            _ => ci::edf(alpha, AllanKind::Overlapping, m, n_phase),
        },
        AllanKind::ModifiedTotal | AllanKind::TimeTotal => match alpha {
            2 => linear((1.90, 2.1)),
            1 => linear((1.20, 1.40)),
            0 => linear((1.10, 1.2)),
            -1 => linear((0.85, 0.50)),
            -2 => linear((0.75, 0.31)),
            _ => None,
        },
        _ => None,
    }
}

/// Whether `kind` gets a noise type (the estimators with an EDF, and HTOTDEV).
fn identified(kind: AllanKind) -> bool {
    matches!(
        kind,
        AllanKind::Time
            | AllanKind::Total
            | AllanKind::ModifiedTotal
            | AllanKind::TimeTotal
            | AllanKind::HadamardTotal
    )
}

/// The points of a run of the extended estimators; `z` is the stored mean-free phase in rate
/// samples, `offset` the per-sample phase step it lacks (TIE and MTIE read the measured phase).
pub(super) fn points(
    z: &[f64],
    offset: f64,
    data_kind: DataKind,
    sample_rate_hz: f64,
    opts: &AllanOptions,
    ms: &[usize],
    progress: &dyn Progress,
) -> Vec<AllanPoint> {
    let kind = opts.kind;
    let n_phase = z.len();
    let total: u64 = ms.iter().map(|&m| cost(kind, n_phase, m)).sum();
    progress.start(total, kind.name());
    let tau0 = 1.0 / sample_rate_hz;
    // The identification runs on the base estimator's factors within its own range; beyond it
    // the previous τ's α is repeated, as for the classic estimators.
    let alphas = (opts.confidence.is_some() && identified(kind))
        .then(|| ci::identify_run(&sweep::Phase::Stored(z), data_kind, kind.base(), ms));
    // TheoBR's bias ratio is one number for the whole record.
    let needs_ratio = matches!(kind, AllanKind::TheoBr | AllanKind::TheoH)
        && ms.iter().any(|&m| kind.tau_per_factor(n_phase, m) < 1.0);
    let ratio = needs_ratio
        .then(|| theo::bias_terms(n_phase).map(|k| theo::bias_ratio(z, k)))
        .flatten();
    // The measured phase, for MTIE (TIE rms adds the offset term by term).
    let measured: Option<Vec<f64>> = (kind == AllanKind::Mtie).then(|| {
        z.par_iter()
            .enumerate()
            .map(|(k, v)| v + k as f64 * offset)
            .collect()
    });
    let points = ms
        .par_iter()
        .enumerate()
        .with_max_len(1)
        .map(|(idx, &m)| {
            let n = kind.terms(n_phase, m);
            let mf = m as f64;
            let tau_s = mf * kind.tau_per_factor(n_phase, m) * tau0;
            let oadev = |m: usize| {
                let sum = super::variance(z, AllanKind::Overlapping, m, n);
                sum.max(0.0).sqrt()
            };
            let deviation = match kind {
                AllanKind::Time => {
                    let mvar = super::variance(z, AllanKind::Modified, m, n);
                    tau_s * (mvar.max(0.0) / 3.0).sqrt()
                }
                AllanKind::Total => (total::totvar_sum(z, m) / (2.0 * mf * mf * n as f64))
                    .max(0.0)
                    .sqrt(),
                AllanKind::ModifiedTotal => total::mtotvar(z, m).max(0.0).sqrt(),
                AllanKind::TimeTotal => tau_s * (total::mtotvar(z, m).max(0.0) / 3.0).sqrt(),
                AllanKind::HadamardTotal if m == 1 => {
                    super::variance(z, AllanKind::OverlappingHadamard, 1, n)
                        .max(0.0)
                        .sqrt()
                }
                AllanKind::HadamardTotal => total::htotvar(z, m).max(0.0).sqrt(),
                AllanKind::Theo1 => theo::theo1_var(z, m).max(0.0).sqrt(),
                AllanKind::TheoBr => (ratio.unwrap_or(f64::NAN) * theo::theo1_var(z, m))
                    .max(0.0)
                    .sqrt(),
                AllanKind::TheoH if kind.tau_per_factor(n_phase, m) == 1.0 => oadev(m),
                AllanKind::TheoH => (ratio.unwrap_or(f64::NAN) * theo::theo1_var(z, m))
                    .max(0.0)
                    .sqrt(),
                AllanKind::TieRms => (tie::tie_sum(z, m, offset) / n as f64).sqrt() * tau0,
                AllanKind::Mtie => tie::mtie(measured.as_deref().expect("made for MTIE"), m) * tau0,
                classic => unreachable!("{classic:?} is computed by the sweeps"),
            };
            let mut p = AllanPoint::new(tau_s, m, n, deviation);
            if let (Some(conf), Some(alphas)) = (opts.confidence, &alphas) {
                let alpha = alphas[idx];
                p.set_interval(alpha, edf(kind, alpha, m, n_phase), conf);
            }
            progress.advance(cost(kind, n_phase, m));
            p
        })
        .collect();
    progress.finish();
    points
}
