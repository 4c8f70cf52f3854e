//! OADEV at every `τ` (or any long run of factors) in `O(N log² N)` instead of `O(N²)`.
//!
//! With `y_t = z_{t+1} − z_t` (the mean-free rate, `N_y` samples) and the second difference
//! `d_i = z_{i+2m} − 2z_{i+m} + z_i = Σ_k K_k y_{i+k}` (`K = −1` on `k < m`, `+1` on
//! `m ≤ k < 2m`), the overlapping sum `S(m) = Σ_{i=0}^{N_y−2m} d_i²` is the same sum over *all*
//! integers `i` with `y` zero outside the record, minus the partial differences at both ends:
//!
//! * the full sum is `Σ_δ c_m(δ) R(δ)`, `R` the autocorrelation of `y` (one FFT for all `m`)
//!   and `c_m(δ) = Σ_k K_k K_{k+δ}` piecewise linear (`2m − 3|δ|` up to `m`, `|δ| − 2m` to
//!   `2m`): `O(1)` per `m` from prefix sums of `R(δ)` and `δ·R(δ)`;
//! * the head's partial differences are `Z(j)` (`j = 1 … m`) and `Z(j + m) − 2Z(j)`
//!   (`j = 1 … m − 1`), `Z(j) = Σ_{t<j} y_t`: prefix sums of `Z²` and the "triangle"
//!   `T(m) = Σ_{j<m} Z(j) Z(j + m)`, which a divide and conquer over dyadic blocks of `j`
//!   gives for all `m` with FFT correlations in `O(N log² N)`; the tail is the same with the
//!   sums of the last `j` samples.
//!
//! A linear drift of `y` is removed first and its exact contribution added back
//! (`d_i = d̃_i + b m²`), so that a drifting record does not inflate `R`. Factors below
//! [`DIRECT_BELOW`] are left to the direct sweep (where the cancellation in `Σ c R` would be
//! largest relative to `S`), and every result is spot-checked against the direct sum at a few
//! factors: if any differs by more than [`CHECK_TOLERANCE`] the direct sweep is used for all.

use realfft::RealFftPlanner;
use realfft::num_complex::Complex;

use super::Sum;

/// Factors below this go through the direct sweep.
pub(super) const DIRECT_BELOW: usize = 512;
/// The FFT path is used when at least this many factors lie above [`DIRECT_BELOW`].
pub(super) const MIN_FACTORS: usize = 128;
/// Largest relative difference from the direct sums allowed at the spot checks.
pub(super) const CHECK_TOLERANCE: f64 = 1e-11;

/// A double-double prefix sum: `(hi, lo)` after each element.
fn prefix(values: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, 0.0)];
    let mut s = Sum::default();
    for v in values {
        s.add(v);
        out.push((s.s, s.c));
    }
    out
}

/// `P[b] − P[a]` of a double-double prefix.
fn range(p: &[(f64, f64)], a: usize, b: usize) -> f64 {
    (p[b].0 - p[a].0) + (p[b].1 - p[a].1)
}

/// `c[q] = Σ_v a_v b_{v+q}` for `q < count` (`b.len() ≥ a.len() + count − 1` assumed padded
/// with zeros beyond its end).
fn correlate(planner: &mut RealFftPlanner<f64>, a: &[f64], b: &[f64], count: usize) -> Vec<f64> {
    let n = (b.len().max(a.len() + count)).next_power_of_two().max(2);
    let fwd = planner.plan_fft_forward(n);
    let inv = planner.plan_fft_inverse(n);
    let mut ta = vec![0.0; n];
    ta[..a.len()].copy_from_slice(a);
    let mut tb = vec![0.0; n];
    tb[..b.len()].copy_from_slice(b);
    let mut fa = fwd.make_output_vec();
    let mut fb = fwd.make_output_vec();
    fwd.process(&mut ta, &mut fa).expect("sizes from the plan");
    fwd.process(&mut tb, &mut fb).expect("sizes from the plan");
    let mut prod: Vec<Complex<f64>> = fa.iter().zip(&fb).map(|(x, y)| x.conj() * y).collect();
    // The DC and Nyquist bins of a real signal's product are real.
    prod[0].im = 0.0;
    if let Some(last) = prod.last_mut() {
        last.im = 0.0;
    }
    let mut out = inv.make_output_vec();
    inv.process(&mut prod, &mut out)
        .expect("sizes from the plan");
    out.truncate(count);
    out.iter_mut().for_each(|v| *v /= n as f64);
    out
}

/// `T[ℓ] = Σ_{u<ℓ} g_u h_{u+ℓ}` for `ℓ < len` (terms past the ends of `g`, `h` are zero).
fn triangle(planner: &mut RealFftPlanner<f64>, g: &[f64], h: &[f64], len: usize) -> Vec<f64> {
    let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
    let mut t = vec![0.0; len];
    if len <= 96 {
        for (l, tl) in t.iter_mut().enumerate() {
            *tl = (0..l).map(|u| at(g, u) * at(h, u + l)).sum();
        }
        return t;
    }
    // u = 0 counts for every ℓ ≥ 1.
    for (l, tl) in t.iter_mut().enumerate().skip(1) {
        *tl += at(g, 0) * at(h, l);
    }
    let mut s = 1;
    while s < len && s < g.len() {
        // The block u ∈ [s, 2s) (u < ℓ < len, and within g).
        let a = &g[s..(2 * s).min(len).min(g.len())];
        // ℓ ≥ 2s: every u of the block is below ℓ. C(2s + q) = Σ_v a_v h_{s+v+2s+q}.
        if 2 * s < len && !a.is_empty() {
            let count = len - 2 * s;
            let from = (3 * s).min(h.len());
            let b_end = (3 * s + a.len() + count).min(h.len());
            let b = &h[from..b_end.max(from)];
            let c = if s <= 32 {
                (0..count)
                    .map(|q| a.iter().enumerate().map(|(v, av)| av * at(b, v + q)).sum())
                    .collect()
            } else {
                correlate(planner, a, b, count)
            };
            for (q, cq) in c.iter().enumerate() {
                t[2 * s + q] += cq;
            }
        }
        // s < ℓ < 2s: u = s + a', ℓ = s + b' with a' < b': the same problem, smaller.
        let sub_len = s.min(len - s);
        if sub_len > 1 {
            let gs = &g[s.min(g.len())..];
            let hs = &h[(2 * s).min(h.len())..];
            let sub = triangle(planner, gs, hs, sub_len);
            for (b, v) in sub.iter().enumerate() {
                t[s + b] += v;
            }
        }
        s *= 2;
    }
    t
}

/// `Σ_{j=1}^{m} V(j)² + Σ_{j=1}^{m−1} (V(j+m) − 2V(j))²` for every `m < count`, from `V`
/// (`V(0) = 0`).
fn end_partials(planner: &mut RealFftPlanner<f64>, v: &[f64], count: usize) -> Vec<f64> {
    let sq = prefix(v.iter().map(|x| x * x));
    let tri = triangle(planner, v, v, count);
    (0..count)
        .map(|m| {
            if m == 0 || 2 * m > v.len() - 1 {
                return f64::NAN;
            }
            let ends = range(&sq, 1, m + 1);
            let upper = range(&sq, m + 1, 2 * m);
            let lower = range(&sq, 1, m);
            ends + upper + 4.0 * lower - 4.0 * tri[m]
        })
        .collect()
}

/// The overlapping Allan sums `S(m)` for the ascending factors `ms` (`2m < N`), from the
/// stored mean-free phase `z`; `work` progress units are reported in four steps.
pub(super) fn oadev_sums(
    z: &[f64],
    ms: &[usize],
    progress: &dyn crate::progress::Progress,
    work: u64,
) -> Vec<f64> {
    let quarter = work / 4;
    let n_phase = z.len();
    let ny = n_phase - 1;
    let max_m = *ms.last().expect("factors");
    // Detrend y: y = ỹ + b (t − t̄).
    let y: Vec<f64> = z.windows(2).map(|w| w[1] - w[0]).collect();
    let tbar = (ny as f64 - 1.0) / 2.0;
    let (mut sty, mut stt) = (Sum::default(), Sum::default());
    for (t, v) in y.iter().enumerate() {
        let dt = t as f64 - tbar;
        sty.add(dt * v);
        stt.add(dt * dt);
    }
    let b = sty.value() / stt.value();
    let mean = y.iter().sum::<f64>() / ny as f64;
    let yt: Vec<f64> = y
        .iter()
        .enumerate()
        .map(|(t, v)| v - mean - b * (t as f64 - tbar))
        .collect();
    // The detrended phase and its partial sums from the end.
    let mut zt = Vec::with_capacity(n_phase);
    let mut acc = Sum::default();
    zt.push(0.0);
    for v in &yt {
        acc.add(*v);
        zt.push(acc.value());
    }
    let total = zt[ny];
    let wt: Vec<f64> = (0..=ny).map(|j| total - zt[ny - j]).collect();
    let mut planner = RealFftPlanner::<f64>::new();
    let acf = correlate(&mut planner, &yt, &yt, 2 * max_m + 1);
    progress.advance(quarter);
    let pa = prefix(acf.iter().copied());
    let pb = prefix(acf.iter().enumerate().map(|(d, r)| d as f64 * r));
    let count = max_m + 1;
    let head = end_partials(&mut planner, &zt, count);
    progress.advance(quarter);
    let tail = end_partials(&mut planner, &wt, count);
    progress.advance(quarter);
    let pz = prefix(zt.iter().copied());
    let sums = ms
        .iter()
        .map(|&m| {
            let mf = m as f64;
            let n = n_phase - 2 * m;
            let first = 2.0 * mf * range(&pa, 1, m + 1) - 3.0 * range(&pb, 1, m + 1);
            let second = range(&pb, m + 1, 2 * m) - 2.0 * mf * range(&pa, m + 1, 2 * m);
            let full = 2.0 * mf * acf[0] + 2.0 * (first + second);
            let s_detrended = full - head[m] - tail[m];
            // d_i = d̃_i + b m²: S = S̃ + 2 b m² Σ d̃_i + n b² m⁴.
            let sum_d =
                range(&pz, 2 * m, 2 * m + n) - 2.0 * range(&pz, m, m + n) + range(&pz, 0, n);
            let bm2 = b * mf * mf;
            s_detrended + 2.0 * bm2 * sum_d + n as f64 * bm2 * bm2
        })
        .collect();
    progress.advance(work - 3 * quarter);
    sums
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_is_its_definition() {
        let g: Vec<f64> = (0..700)
            .map(|k| ((k * 37 % 101) as f64 - 50.0) * 0.01)
            .collect();
        let h: Vec<f64> = (0..1500)
            .map(|k| ((k * 53 % 97) as f64 - 48.0) * 0.02)
            .collect();
        let mut planner = RealFftPlanner::<f64>::new();
        let t = triangle(&mut planner, &g, &h, 700);
        for l in [0, 1, 2, 63, 64, 65, 97, 128, 300, 511, 512, 699] {
            let want: f64 = (0..l)
                .map(|u| g[u] * h.get(u + l).copied().unwrap_or(0.0))
                .sum();
            assert!(
                (t[l] - want).abs() < 1e-9 * (1.0 + want.abs()),
                "l={l}: {} vs {want}",
                t[l]
            );
        }
    }
}
