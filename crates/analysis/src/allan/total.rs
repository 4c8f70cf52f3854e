//! The total variances (NIST SP 1065 §5.2.11–5.2.14): TOTVAR, MTOTVAR and HTOTVAR, as Stable32
//! and allantools compute them, without bias removal.
//!
//! All read the mean-free phase in rate samples `z` (`N` points; for rate data `y` the
//! `N − 1` rate samples are `z_{k+1} − z_k`). Every variance here is blind to a constant and a
//! linear phase (a frequency offset), so the mean and chord that `z` lacks change nothing.
//!
//! * **TOTVAR** (SP 1065 eq. 25): the phase is extended at both ends by odd reflection,
//!   `x*_{−j} = 2x_0 − x_j`, `x*_{N−1+j} = 2x_{N−1} − x_{N−1−j}` (`j = 1 … N − 2`), and
//!   `TOTVAR(m) = Σ_{i=1}^{N−2} (x*_{i−m} − 2x*_i + x*_{i+m})² / (2 m² (N − 2))`. `N − 2` terms
//!   (Stable32's `#`) for every `m ≤ N − 1`. `O(N)` per `τ`.
//! * **MTOTVAR** (eq. 27, Howe): for each of the `N − 3m + 1` subsequences of `3m` phase points,
//!   the linear trend is removed with the means of its first and last halves (`⌊3m/2⌋` points
//!   each, their centres `⌈3m/2⌉` apart), the result is extended to `9m` points by even
//!   (uninverted) reflection on both sides, and the `6m` squared second differences of its
//!   `m`-point means are averaged; `MTOTVAR = mean over subsequences / (2 m²)`. `O(N·m)` per `τ`
//!   (each subsequence has its own trend and reflection), parallel over subsequences.
//! * **HTOTVAR** (eq. 29): the same on subsequences of `3m` *rate* points, with `1/6` of the
//!   squared second differences of their `m`-point means (the Hadamard difference);
//!   `N − 1 − 3m + 1` terms. At `m = 1` it is the overlapping Hadamard variance, as Stable32 and
//!   allantools report it ("for best consistency", Riley).
//!
//! **Bias.** Stable32 prints these variances as computed; the published bias factors of
//! MTOTVAR (0.94 white PM … 0.69 random-walk FM) and HTOTVAR (0.995 white FM … 0.679) are
//! not applied here either, so values agree with both tools.

use super::par;

/// `Σ_{i=1}^{N−2} (x*_{i−m} − 2x_i + x*_{i+m})²` with odd reflection at both ends.
pub(super) fn totvar_sum(z: &[f64], m: usize) -> f64 {
    let n = z.len();
    let last = n - 1;
    let ext = |k: isize| -> f64 {
        if k < 0 {
            2.0 * z[0] - z[k.unsigned_abs()]
        } else if k as usize > last {
            2.0 * z[last] - z[2 * last - k as usize]
        } else {
            z[k as usize]
        }
    };
    let mi = m as isize;
    par::sum(1..n - 1, |i| {
        let i = i as isize;
        let d = ext(i - mi) - 2.0 * z[i as usize] + ext(i + mi);
        d * d
    })
}

/// `Σ_j (S1_j − 2S2_j + S3_j)²` over the `6m` positions of the even reflection of the detrended
/// window `w` (`3m` points), where `S1, S2, S3` are sums of `m` consecutive points at `j`,
/// `j + m`, `j + 2m` of the `9m`-point extension; `buf` is scratch of `9m` points.
fn reflected_second_differences(w: &[f64], m: usize, buf: &mut [f64]) -> f64 {
    let len = 3 * m;
    let half = len / 2;
    let (a, b) = (
        w[..half].iter().sum::<f64>(),
        w[len - half..].iter().sum::<f64>(),
    );
    // The half means' centres are ⌈3m/2⌉ apart; the window's first point is taken out too
    // (the differences are blind to it), so the values stay of the window's local size.
    let slope = (b - a) / half as f64 / len.div_ceil(2) as f64;
    let w0 = w[0];
    for (k, v) in w.iter().enumerate() {
        let x = (v - w0) - slope * k as f64;
        buf[len + k] = x;
        buf[len - 1 - k] = x;
        buf[3 * len - 1 - k] = x;
    }
    let (mut s1, mut s2, mut s3) = (
        buf[..m].iter().sum::<f64>(),
        buf[m..2 * m].iter().sum::<f64>(),
        buf[2 * m..3 * m].iter().sum::<f64>(),
    );
    let mut total = 0.0;
    for j in 0..6 * m {
        if j > 0 {
            s1 += buf[j + m - 1] - buf[j - 1];
            s2 += buf[j + 2 * m - 1] - buf[j + m - 1];
            s3 += buf[j + 3 * m - 1] - buf[j + 2 * m - 1];
        }
        let d = s1 - 2.0 * s2 + s3;
        total += d * d;
    }
    total
}

/// `Σ` over the subsequences of `series` of [`reflected_second_differences`].
fn subsequence_sum(series: &[f64], m: usize) -> f64 {
    let count = series.len() + 1 - 3 * m;
    // Pieces of subsequences, each with its own scratch; a piece costs about 18·m·len.
    let step = (1usize << 16).div_ceil(m).clamp(1, 4096);
    par::pieces(0..count, step, |r| {
        let mut buf = vec![0.0; 9 * m];
        r.map(|i| reflected_second_differences(&series[i..i + 3 * m], m, &mut buf))
            .sum()
    })
}

/// MTOTVAR of the phase `z` at factor `m` (`3m ≤ N`), in rate units².
pub(super) fn mtotvar(z: &[f64], m: usize) -> f64 {
    let count = z.len() + 1 - 3 * m;
    let mf = m as f64;
    // Each term: (S1 − 2S2 + S3)/m is the second difference of m-point phase means; /(6m)
    // averages the 6m of them; /(2 m²) makes it a variance of rate.
    subsequence_sum(z, m) / (mf * mf) / (6.0 * mf) / (2.0 * mf * mf * count as f64)
}

/// HTOTVAR at factor `m ≥ 2` of the rate samples `y_k = z_{k+1} − z_k` (`3m ≤ N − 1`).
pub(super) fn htotvar(z: &[f64], m: usize) -> f64 {
    let y: Vec<f64> = z.windows(2).map(|w| w[1] - w[0]).collect();
    let count = y.len() + 1 - 3 * m;
    let mf = m as f64;
    subsequence_sum(&y, m) / (mf * mf) / (6.0 * 6.0 * mf) / count as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// MTOTVAR straight from its definition, with the reflected sequence built in full.
    fn mtot_reference(x: &[f64], m: usize) -> f64 {
        let n = x.len();
        let mut total = 0.0;
        for i in 0..=n - 3 * m {
            let xs = &x[i..i + 3 * m];
            let h = 3 * m / 2;
            let mean1 = xs[..h].iter().sum::<f64>() / h as f64;
            let mean2 = xs[3 * m - h..].iter().sum::<f64>() / h as f64;
            let slope = (mean2 - mean1) / (3 * m).div_ceil(2) as f64;
            let x0: Vec<f64> = xs
                .iter()
                .enumerate()
                .map(|(k, v)| v - slope * k as f64)
                .collect();
            let mut star: Vec<f64> = x0.iter().rev().copied().collect();
            star.extend(&x0);
            star.extend(x0.iter().rev());
            let mut s = 0.0;
            for j in 0..6 * m {
                let avg = |a: usize| star[a..a + m].iter().sum::<f64>() / m as f64;
                let d = avg(j) - 2.0 * avg(j + m) + avg(j + 2 * m);
                s += d * d;
            }
            total += s / (6 * m) as f64;
        }
        total / (2.0 * (m * m) as f64 * (n - 3 * m + 1) as f64)
    }

    #[test]
    fn mtotvar_is_its_definition() {
        let x: Vec<f64> = (0..200)
            .map(|k| ((k * 37 % 101) as f64 - 50.0) * 0.01 + 1e-3 * (k * k) as f64)
            .collect();
        for m in [1, 2, 3, 7, 20, 66] {
            let (got, want) = (mtotvar(&x, m), mtot_reference(&x, m));
            assert!((got / want - 1.0).abs() < 1e-12, "m={m}: {got} vs {want}");
        }
    }
}
