//! Small dense matrices on row-major slices, for the offline solves of the model filter (no
//! allocation: the caller owns every buffer). [`gauss_jordan`] is public for the host-side
//! model building, which solves its small systems with it.

use num_complex::Complex;

/// `out = a · b`, `a` `r × k`, `b` `k × c`.
pub(crate) fn mul(a: &[f64], b: &[f64], r: usize, k: usize, c: usize, out: &mut [f64]) {
    for i in 0..r {
        for j in 0..c {
            let mut acc = 0.0;
            for l in 0..k {
                acc += a[i * k + l] * b[l * c + j];
            }
            out[i * c + j] = acc;
        }
    }
}

/// `out = a · bᵀ`, `a` `r × k`, `b` `c × k`.
pub(crate) fn mul_nt(a: &[f64], b: &[f64], r: usize, k: usize, c: usize, out: &mut [f64]) {
    for i in 0..r {
        for j in 0..c {
            let mut acc = 0.0;
            for l in 0..k {
                acc += a[i * k + l] * b[j * k + l];
            }
            out[i * c + j] = acc;
        }
    }
}

/// `a ← (a + aᵀ)/2` for a square `n × n` matrix.
pub(crate) fn symmetrize(a: &mut [f64], n: usize) {
    for i in 0..n {
        for j in 0..i {
            let s = 0.5 * (a[i * n + j] + a[j * n + i]);
            a[i * n + j] = s;
            a[j * n + i] = s;
        }
    }
}

/// Sum of absolute values (the entrywise 1-norm).
pub(crate) fn norm1(a: &[f64]) -> f64 {
    a.iter().map(|v| v.abs()).sum()
}

/// Gauss–Jordan elimination with partial pivoting on the `n × w` row-major block `a` (`w ≥ n`):
/// on success the left `n × n` block is the identity and the right `n × (w − n)` block is
/// `A⁻¹ B` for `a = [A | B]`. `false` when `A` is singular (or not finite).
pub fn gauss_jordan(a: &mut [f64], n: usize, w: usize) -> bool {
    for col in 0..n {
        let mut p = col;
        let mut best = a[col * w + col].abs();
        for row in col + 1..n {
            let v = a[row * w + col].abs();
            if v > best {
                best = v;
                p = row;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        if p != col {
            for j in 0..w {
                a.swap(p * w + j, col * w + j);
            }
        }
        let inv = 1.0 / a[col * w + col];
        for j in 0..w {
            a[col * w + j] *= inv;
        }
        for row in 0..n {
            if row == col {
                continue;
            }
            let f = a[row * w + col];
            if f != 0.0 {
                for j in 0..w {
                    a[row * w + j] -= f * a[col * w + j];
                }
            }
        }
    }
    true
}

/// Cholesky test: whether the symmetric `n × n` matrix `a` is positive definite (`scratch`
/// holds `n²` values).
pub(crate) fn is_positive_definite(a: &[f64], n: usize, scratch: &mut [f64]) -> bool {
    let l = &mut scratch[..n * n];
    l.fill(0.0);
    for i in 0..n {
        for j in 0..=i {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if !(s > 0.0 && s.is_finite()) {
                    return false;
                }
                l[i * n + i] = libm_sqrt(s);
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
    }
    true
}

fn libm_sqrt(x: f64) -> f64 {
    num_traits::Float::sqrt(x)
}

/// Solves `a x = b` in place for complex `n × n` `a` (destroyed) and `n × c` `b` (replaced by
/// `x`), Gaussian elimination with partial pivoting. `false` when `a` is singular.
pub(crate) fn complex_solve(
    a: &mut [Complex<f64>],
    b: &mut [Complex<f64>],
    n: usize,
    c: usize,
) -> bool {
    for col in 0..n {
        let mut p = col;
        // Pivot on |re| + |im|: as good a choice as the modulus, without a square root.
        let l1 = |z: Complex<f64>| z.re.abs() + z.im.abs();
        let mut best = l1(a[col * n + col]);
        for row in col + 1..n {
            let v = l1(a[row * n + col]);
            if v > best {
                best = v;
                p = row;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        if p != col {
            for j in 0..n {
                a.swap(p * n + j, col * n + j);
            }
            for j in 0..c {
                b.swap(p * c + j, col * c + j);
            }
        }
        let inv = Complex::new(1.0, 0.0) / a[col * n + col];
        for row in col + 1..n {
            let f = a[row * n + col] * inv;
            if f.re != 0.0 || f.im != 0.0 {
                for j in col..n {
                    let v = a[col * n + j];
                    a[row * n + j] -= f * v;
                }
                for j in 0..c {
                    let v = b[col * c + j];
                    b[row * c + j] -= f * v;
                }
            }
        }
    }
    for col in (0..n).rev() {
        let inv = Complex::new(1.0, 0.0) / a[col * n + col];
        for j in 0..c {
            let mut s = b[col * c + j];
            for k in col + 1..n {
                s -= a[col * n + k] * b[k * c + j];
            }
            b[col * c + j] = s * inv;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_jordan_inverts() {
        // [[4, 1], [2, 3]]⁻¹ = [[0.3, −0.1], [−0.2, 0.4]].
        let mut a = [4.0, 1.0, 1.0, 0.0, 2.0, 3.0, 0.0, 1.0];
        assert!(gauss_jordan(&mut a, 2, 4));
        let inv = [a[2], a[3], a[6], a[7]];
        for (g, e) in inv.iter().zip([0.3, -0.1, -0.2, 0.4]) {
            assert!((g - e).abs() < 1e-15);
        }
        let mut singular = [1.0, 2.0, 2.0, 4.0];
        assert!(!gauss_jordan(&mut singular, 2, 2));
    }

    #[test]
    fn complex_solve_matches_closed_form() {
        let j = Complex::new(0.0, 1.0);
        let one = Complex::new(1.0, 0.0);
        // [[1, j], [j, 2]] x = [1, 0]: det = 2 + 1 = 3, x = [2, −j]/3.
        let mut a = [one, j, j, 2.0 * one];
        let mut b = [one, Complex::new(0.0, 0.0)];
        assert!(complex_solve(&mut a, &mut b, 2, 1));
        assert!((b[0] - 2.0 / 3.0 * one).norm() < 1e-15);
        assert!((b[1] + j / 3.0).norm() < 1e-15);
    }
}
