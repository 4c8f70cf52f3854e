//! Theo1, TheoBR and TheoH (Howe & Tasset; NIST SP 1065 §5.2.15–5.2.17).
//!
//! * **Theo1** at an even factor `m` (`2 ≤ m ≤ N − 1`, `N` phase points, `h = m/2`):
//!   `Theo1(m) = Σ_{i=0}^{N−m−1} Σ_{δ=0}^{h−1} (x_i − x_{i+h−δ} + x_{i+m} − x_{i+h+δ})² / (h − δ)
//!   / (0.75 (N − m) (m τ₀)²)`, which estimates the Allan variance at **`τ = 0.75 m τ₀`**, the `τ`
//!   reported here. (allantools labels the same value `τ = m τ₀`; its `m` is ours.) `N − m`
//!   outer terms are reported as `n`. Cost `O((N − m)·m)` per `τ`.
//! * **TheoBR**, the bias-removed Theo1 (SP 1065 eq. 31):
//!   `TheoBR(m) = Theo1(m) · (1/(k+1)) Σ_{i=0}^{k} AVAR(9 + 3i) / Theo1(12 + 4i)`,
//!   `k = ⌊0.1·N/3 − 3⌋`, AVAR the overlapping Allan variance (at `τ = (9 + 3i) τ₀`, the same
//!   `τ` as Theo1 at `12 + 4i`). The ratio corrects Theo1's noise-type dependent bias with the
//!   record's own AVAR at short `τ`, where AVAR is trustworthy. Needs `k ≥ 0`, i.e. `N ≥ 90`.
//! * **TheoH** (eq. 32): the overlapping Allan deviation for `τ < τ_k` and TheoBR for
//!   `τ ≥ τ_k`, with `τ_k = 0.2 T`, `T = (N − 1) τ₀` the record length (SP 1065: "k the largest
//!   τ ≤ 20 % of T").

use super::par;

/// `Σ_i Σ_δ (x_i − x_{i+h−δ} + x_{i+m} − x_{i+h+δ})² / (h − δ)` for even `m`.
fn theo1_sum(z: &[f64], m: usize) -> f64 {
    let (n, h) = (z.len(), m / 2);
    let outer = n - m;
    // Pieces of outer indices; within a piece, δ outer and i inner (four contiguous streams).
    par::pieces(0..outer, 2048, |r| {
        let mut total = 0.0;
        for d in 0..h {
            let w = 1.0 / (h - d) as f64;
            let mut acc = [0.0f64; 4];
            let mut i = r.start;
            let term = |i: usize| {
                let v = (z[i] - z[i + h - d]) + (z[i + m] - z[i + h + d]);
                v * v
            };
            while i + 4 <= r.end {
                for (l, a) in acc.iter_mut().enumerate() {
                    *a += term(i + l);
                }
                i += 4;
            }
            let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
            for j in i..r.end {
                s += term(j);
            }
            total += w * s;
        }
        total
    })
}

/// Theo1 variance (rate units²) at even factor `m`, `2 ≤ m ≤ N − 1`.
pub(super) fn theo1_var(z: &[f64], m: usize) -> f64 {
    let mf = m as f64;
    theo1_sum(z, m) / (0.75 * (z.len() - m) as f64 * mf * mf)
}

/// TheoBR's `k = ⌊0.1·N/3 − 3⌋` for `n_phase` points, `None` when negative.
pub(super) fn bias_terms(n_phase: usize) -> Option<usize> {
    let k = (0.1 * n_phase as f64 / 3.0 - 3.0).floor();
    (k >= 0.0).then_some(k as usize)
}

/// TheoBR's bias ratio `(1/(k+1)) Σ AVAR(9 + 3i) / Theo1(12 + 4i)`.
pub(super) fn bias_ratio(z: &[f64], k: usize) -> f64 {
    use rayon::prelude::*;
    let avar_ms: Vec<usize> = (0..=k).map(|i| 9 + 3 * i).collect();
    let n_phase = z.len();
    let sums = super::sweep::blocked_sums(
        &super::sweep::Phase::Stored(z),
        super::AllanKind::Overlapping,
        &avar_ms,
        &crate::progress::NoProgress,
    );
    let ratios: Vec<f64> = (0..k + 1)
        .into_par_iter()
        .with_max_len(1)
        .map(|i| {
            let m = avar_ms[i];
            let terms = super::AllanKind::Overlapping.terms(n_phase, m) as f64;
            let avar = sums[i] / (2.0 * (m * m) as f64 * terms);
            avar / theo1_var(z, 12 + 4 * i)
        })
        .collect();
    ratios.iter().sum::<f64>() / (k + 1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn theo1_is_its_definition() {
        let x: Vec<f64> = (0..120)
            .map(|k| ((k * 53 % 97) as f64 - 48.0) * 0.02 + 0.3 * k as f64)
            .collect();
        let n = x.len();
        for m in [2, 4, 10, 36, 118] {
            let h = m / 2;
            let mut want = 0.0;
            for i in 0..n - m {
                for d in 0..h {
                    let v = x[i] - x[i - d + h] + x[i + m] - x[i + d + h];
                    want += v * v / (h - d) as f64;
                }
            }
            want /= 0.75 * (n - m) as f64 * (m * m) as f64;
            let got = theo1_var(&x, m);
            assert!((got / want - 1.0).abs() < 1e-12, "m={m}: {got} vs {want}");
        }
    }
}
