//! Time-interval error: TIE rms and MTIE (ITU-T G.810; as Stable32 and allantools).
//!
//! Unlike the variances, these are **not** blind to a frequency offset. Phase data are read as
//! measured, `x_k − x_0`, offset included; rate and frequency data are integrated after their
//! mean is removed (as allantools' `frequency2phase` does; remove the offset of phase data
//! first to compare them), so a gyro's bias or an oscillator's offset does not dominate.
//! For `N` phase points and factor `m` (`1 ≤ m ≤ N − 1`, `n = N − m` terms):
//!
//! * `TIE_rms(m) = √( (1/n) Σ_{i<n} (x_{i+m} − x_i)² )`;
//! * `MTIE(m) = max_{i<n} ( max_{i≤k≤i+m} x_k − min_{i≤k≤i+m} x_k )`, the largest peak-to-peak
//!   phase excursion in any window of `m + 1` points.
//!
//! Both in the phase unit (rate unit × s). TIE rms costs `O(N)` per `τ`; MTIE too, with the van
//! Herk–Gil-Werman running extrema (block prefix and suffix extrema, three comparisons per
//! point), in parallel over blocks.

use rayon::prelude::*;

use super::par;

/// `Σ_{i<N−m} ((z_{i+m} − z_i) + m·c)²`: the squared `m`-step phase changes of the measured
/// phase `z_k + k·c` (`z` mean-free, `c` the offset it lacks), in rate samples².
pub(super) fn tie_sum(z: &[f64], m: usize, c: f64) -> f64 {
    let mc = m as f64 * c;
    par::sum(0..z.len() - m, |i| {
        let d = (z[i + m] - z[i]) + mc;
        d * d
    })
}

/// One block's running extrema: prefix max, prefix min, suffix max, suffix min.
type Extrema = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// `max_i (max − min of x[i ..= i + m])` over `i < N − m` (van Herk–Gil-Werman).
pub(super) fn mtie(x: &[f64], m: usize) -> f64 {
    let w = m + 1;
    let n = x.len();
    let count = n - m;
    // Blocks of w points: within each, prefix extrema g (from the block start) and suffix
    // extrema h (to the block end); a window [i, i + m] spans at most two blocks, and its
    // extremum is ext(h[i], g[i + m]).
    let blocks: Vec<Extrema> = x
        .par_chunks(w)
        .map(|b| {
            let mut gmax = b.to_vec();
            let mut gmin = b.to_vec();
            for k in 1..b.len() {
                gmax[k] = gmax[k].max(gmax[k - 1]);
                gmin[k] = gmin[k].min(gmin[k - 1]);
            }
            let mut hmax = b.to_vec();
            let mut hmin = b.to_vec();
            for k in (0..b.len() - 1).rev() {
                hmax[k] = hmax[k].max(hmax[k + 1]);
                hmin[k] = hmin[k].min(hmin[k + 1]);
            }
            (gmax, gmin, hmax, hmin)
        })
        .collect();
    let at = |i: usize| (i / w, i % w);
    (0..count)
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| {
            let (bi, oi) = at(i);
            let (bj, oj) = at(i + m);
            let (hi_max, hi_min) = (blocks[bi].2[oi], blocks[bi].3[oi]);
            let (gj_max, gj_min) = (blocks[bj].0[oj], blocks[bj].1[oj]);
            hi_max.max(gj_max) - hi_min.min(gj_min)
        })
        .reduce(|| f64::NEG_INFINITY, f64::max)
}

#[cfg(test)]
mod tests {
    #[test]
    fn mtie_is_the_brute_force_maximum() {
        let x: Vec<f64> = (0..1000)
            .map(|k| ((k * 7919 % 613) as f64).sin() * 3.0 + 0.01 * k as f64)
            .collect();
        for m in [1, 2, 5, 63, 64, 65, 500, 999] {
            let mut want = f64::NEG_INFINITY;
            for i in 0..x.len() - m {
                let s = &x[i..=i + m];
                let hi = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let lo = s.iter().copied().fold(f64::INFINITY, f64::min);
                want = want.max(hi - lo);
            }
            assert_eq!(super::mtie(&x, m), want, "m={m}");
        }
    }
}
