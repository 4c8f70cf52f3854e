//! Deterministic parallel sums: the index range is cut into pieces fixed by its length (not by
//! the thread count), each piece is summed on its own, and the pieces' sums are combined in
//! order with compensation, so results are the same for any number of threads.

use rayon::prelude::*;

use super::Sum;

/// Indices per piece of [`sum`].
const PIECE: usize = 1 << 14;

/// `Σ_{i ∈ range} f(i)`, four interleaved partial sums per piece.
pub(super) fn sum(range: core::ops::Range<usize>, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    pieces(range, PIECE, |r| {
        let mut acc = [0.0f64; 4];
        let mut i = r.start;
        while i + 4 <= r.end {
            for (l, a) in acc.iter_mut().enumerate() {
                *a += f(i + l);
            }
            i += 4;
        }
        let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        for j in i..r.end {
            s += f(j);
        }
        s
    })
}

/// `Σ piece(r)` over `range` cut into pieces of `step` indices (the last may be shorter),
/// computed in parallel and combined in order with compensation.
pub(super) fn pieces(
    range: core::ops::Range<usize>,
    step: usize,
    piece: impl Fn(core::ops::Range<usize>) -> f64 + Sync,
) -> f64 {
    let (start, len) = (range.start, range.end.saturating_sub(range.start));
    let step = step.max(1);
    let parts: Vec<f64> = (0..len.div_ceil(step))
        .into_par_iter()
        .map(|k| piece(start + k * step..start + ((k + 1) * step).min(len)))
        .collect();
    let mut total = Sum::default();
    parts.iter().for_each(|p| total.add(*p));
    total.value()
}

#[cfg(test)]
mod tests {
    #[test]
    fn sums_match_a_plain_loop() {
        let f = |i: usize| ((i * 7919) % 1000) as f64 * 0.001;
        for n in [0, 1, 3, 5, 100_003] {
            let want: f64 = (0..n).map(f).sum();
            let got = super::sum(0..n, f);
            assert!((got - want).abs() <= 1e-9 * want.abs().max(1.0), "{n}");
        }
        assert_eq!(super::sum(10..10, f), 0.0);
    }
}
