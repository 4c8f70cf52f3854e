//! Frequency response of a discrete state-space filter `x_k = A x_{k−1} + b u_k`, `y_k = c x_k`,
//! on row-major slices: `H(w) = c (I − A w)⁻¹ b` at `w = z⁻¹ = e^{−jωT}`.
//!
//! The value comes from a complex linear solve (accurate wherever `I − A w` is well
//! conditioned). The continuous phase follows the core's convention ([`crate::response`]): the
//! branch is taken from the factored form `H(w) = N(w)/D(w)`, `D(w) = det(I − A w) = Π(1 − p_i w)`
//! with the `p_i` the eigenvalues of `A`, and `N(w) = e_s w^s Π(1 − r_i w)`, whose coefficients
//! come from the Faddeev–LeVerrier recursion and whose roots come from Durand–Kerner
//! iterations; the value then picks the nearest branch, so rounding in the roots never reaches
//! the result.

use num_complex::Complex;

use super::dense::complex_solve;
use crate::error::Error;

/// Length of the complex `work` slice [`transfer`] needs for `n` states and `m` inputs.
pub const fn transfer_work_len(n: usize, m: usize) -> usize {
    n * n + n * m
}

/// `H_j(w) = c (I − A w)⁻¹ b_j` for the `m` columns `b_j` of `b` (`n × m` row-major), `n`
/// states: `a` `n × n` row-major, `c` of length `n`, `work` of [`transfer_work_len`]`(n, m)`;
/// writes `out[j] = H_j(w)`. An error when `I − A w` is singular (a pole on the unit circle at
/// this frequency) or a length is wrong.
#[allow(clippy::too_many_arguments)]
pub fn transfer(
    n: usize,
    m: usize,
    a: &[f64],
    b: &[f64],
    c: &[f64],
    w: Complex<f64>,
    work: &mut [Complex<f64>],
    out: &mut [Complex<f64>],
) -> Result<(), Error> {
    let need = transfer_work_len(n, m);
    for (parameter, got, expected) in [
        ("a", a.len(), n * n),
        ("b", b.len(), n * m),
        ("c", c.len(), n),
        ("out", out.len(), m),
        ("work", work.len().min(need), need),
    ] {
        if got != expected {
            return Err(Error::LengthMismatch {
                parameter,
                expected,
                got,
            });
        }
    }
    let (mat, x) = work[..need].split_at_mut(n * n);
    for i in 0..n {
        for j in 0..n {
            let id = if i == j { 1.0 } else { 0.0 };
            mat[i * n + j] = Complex::new(id, 0.0) - w * a[i * n + j];
        }
        for j in 0..m {
            x[i * m + j] = Complex::new(b[i * m + j], 0.0);
        }
    }
    if !complex_solve(mat, x, n, m) {
        return Err(Error::NoConvergence {
            what: "frequency response (a pole on the unit circle)",
        });
    }
    for (j, o) in out.iter_mut().enumerate() {
        *o = (0..n).map(|i| x[i * m + j] * c[i]).sum();
    }
    Ok(())
}

/// Length of the complex `work` slice of the value-and-derivative evaluation for `n` states.
pub(crate) const fn derivative_work_len(n: usize) -> usize {
    4 * n * n + 2 * n
}

/// `(H(w), w H′(w))` from the block system `[[I − A w, −A], [0, I − A w]] [x₂; x₁] = [0; b]`
/// (`x₁ = (I − A w)⁻¹ b`, `x₂ = (I − A w)⁻¹ A x₁`, `H′ = c x₂`); `work` of
/// [`derivative_work_len`]`(n)`.
pub(crate) fn transfer_and_derivative(
    n: usize,
    a: &[f64],
    b: &[f64],
    c: &[f64],
    w: Complex<f64>,
    work: &mut [Complex<f64>],
) -> Option<(Complex<f64>, Complex<f64>)> {
    let nn = 2 * n;
    let (m, x) = work[..derivative_work_len(n)].split_at_mut(nn * nn);
    m.fill(Complex::new(0.0, 0.0));
    x.fill(Complex::new(0.0, 0.0));
    for i in 0..n {
        for j in 0..n {
            let id = if i == j { 1.0 } else { 0.0 };
            let v = Complex::new(id, 0.0) - w * a[i * n + j];
            m[i * nn + j] = v;
            m[(n + i) * nn + n + j] = v;
            m[i * nn + n + j] = Complex::new(-a[i * n + j], 0.0);
        }
        x[n + i] = Complex::new(b[i], 0.0);
    }
    if !complex_solve(m, x, nn, 1) {
        return None;
    }
    let h: Complex<f64> = (0..n).map(|i| x[n + i] * c[i]).sum();
    let d: Complex<f64> = (0..n).map(|i| x[i] * c[i]).sum();
    Some((h, w * d))
}

/// Faddeev–LeVerrier: the coefficients of `D(w) = det(I − A w) = Σ d_k w^k` (`den`, length
/// `n + 1`, `d₀ = 1`) and of `N(w) = c adj(I − A w) b = Σ e_k w^k` (`num`, length `n`).
/// `scratch` holds `3 n²` values.
pub(crate) fn polynomials(
    n: usize,
    a: &[f64],
    b: &[f64],
    c: &[f64],
    den: &mut [f64],
    num: &mut [f64],
    scratch: &mut [f64],
) {
    let (bk, rest) = scratch.split_at_mut(n * n);
    let ab = &mut rest[..n * n];
    bk.fill(0.0);
    for i in 0..n {
        bk[i * n + i] = 1.0;
    }
    den[0] = 1.0;
    for k in 0..n {
        // e_k = c B_k b.
        let mut e = 0.0;
        for i in 0..n {
            let mut row = 0.0;
            for j in 0..n {
                row += bk[i * n + j] * b[j];
            }
            e += c[i] * row;
        }
        num[k] = e;
        // A B_k, d_{k+1} = −tr(A B_k)/(k + 1), B_{k+1} = A B_k + d_{k+1} I.
        super::dense::mul(a, bk, n, n, n, ab);
        let tr: f64 = (0..n).map(|i| ab[i * n + i]).sum();
        let d = -tr / (k + 1) as f64;
        den[k + 1] = d;
        bk.copy_from_slice(ab);
        for i in 0..n {
            bk[i * n + i] += d;
        }
    }
}

/// The factored form of a polynomial in `w` for the phase branch: sign of the lowest nonzero
/// coefficient, its index (a pure delay `w^s`) and the roots `r_i` of `Π (1 − r_i w)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Factored<const N: usize> {
    pub(crate) negative: bool,
    pub(crate) shift: usize,
    pub(crate) roots: [Complex<f64>; N],
    pub(crate) count: usize,
}

impl<const N: usize> Factored<N> {
    /// Factors `Σ p_k w^k` (`p.len() ≤ N + 1`); coefficients below `1e-11` of the largest
    /// count as zero (rounding in the recursion, not a root at infinity).
    pub(crate) fn new(p: &[f64]) -> Self {
        let mut f = Self {
            negative: false,
            shift: 0,
            roots: [Complex::new(0.0, 0.0); N],
            count: 0,
        };
        let scale = p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if scale == 0.0 || !scale.is_finite() {
            return f;
        }
        let tiny = 1e-11 * scale;
        let Some(lo) = p.iter().position(|v| v.abs() > tiny) else {
            return f;
        };
        let hi = p.iter().rposition(|v| v.abs() > tiny).unwrap_or(lo);
        f.negative = p[lo] < 0.0;
        f.shift = lo;
        let d = hi - lo;
        if d == 0 || d > N {
            return f;
        }
        // Roots r of z^d + (p_{lo+1}/p_lo) z^{d−1} + … + p_hi/p_lo.
        let mut monic = [0.0f64; N];
        for (i, m) in monic.iter_mut().enumerate().take(d) {
            *m = p[lo + 1 + i] / p[lo];
        }
        durand_kerner(&monic[..d], &mut f.roots[..d]);
        f.count = d;
        f
    }

    /// The continuous phase of the factored polynomial at `ω` rad/sample (`w = e^{−jω}`).
    pub(crate) fn phase(&self, omega: f64, w: Complex<f64>) -> f64 {
        let one = Complex::new(1.0, 0.0);
        let mut phase = if self.negative {
            core::f64::consts::PI
        } else {
            0.0
        };
        phase -= self.shift as f64 * omega;
        for r in &self.roots[..self.count] {
            if r.norm() <= 1.0 {
                phase += (one - r * w).arg();
            } else {
                phase += (-r).arg() - omega + (one - one / (r * w)).arg();
            }
        }
        phase
    }
}

/// Roots of the monic polynomial `z^d + c₀ z^{d−1} + … + c_{d−1}` (Durand–Kerner / Weierstrass
/// iteration from the usual spiral start), into `roots[..d]`.
fn durand_kerner(c: &[f64], roots: &mut [Complex<f64>]) {
    let d = c.len();
    let bound = 1.0 + c.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let seed = Complex::new(0.4, 0.9);
    let mut z = Complex::new(1.0, 0.0);
    for r in roots.iter_mut().take(d) {
        *r = z * bound;
        z *= seed;
    }
    let eval = |x: Complex<f64>| {
        let mut v = Complex::new(1.0, 0.0);
        for &ci in c {
            v = v * x + ci;
        }
        v
    };
    for _ in 0..2000 {
        let mut largest = 0.0f64;
        for i in 0..d {
            let mut den = Complex::new(1.0, 0.0);
            for j in 0..d {
                if j != i {
                    den *= roots[i] - roots[j];
                }
            }
            if den.norm() == 0.0 {
                roots[i] += Complex::new(1e-9 * bound, 1e-9 * bound);
                continue;
            }
            let step = eval(roots[i]) / den;
            if step.re.is_finite() && step.im.is_finite() {
                roots[i] -= step;
                largest = largest.max(step.norm() / (1.0 + roots[i].norm()));
            }
        }
        if largest < 1e-14 {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_section_matches_closed_form() {
        // x = a x + b u, y = c x: H(w) = c b / (1 − a w).
        let (a, b, c) = (0.9, 0.1, 2.0);
        let w = Complex::from_polar(1.0, -0.3);
        let mut work = [Complex::new(0.0, 0.0); 2];
        let mut h = [Complex::new(0.0, 0.0)];
        transfer(1, 1, &[a], &[b], &[c], w, &mut work, &mut h).unwrap();
        let h = h[0];
        let exact = c * b / (Complex::new(1.0, 0.0) - a * w);
        assert!((h - exact).norm() < 1e-15);
        let mut work = [Complex::new(0.0, 0.0); 8];
        let (h2, wd) = transfer_and_derivative(1, &[a], &[b], &[c], w, &mut work).unwrap();
        assert!((h2 - exact).norm() < 1e-15);
        // w H′(w) = w c b a / (1 − a w)².
        let d =
            w * c * b * a / ((Complex::new(1.0, 0.0) - a * w) * (Complex::new(1.0, 0.0) - a * w));
        assert!((wd - d).norm() < 1e-14);
    }

    #[test]
    fn faddeev_leverrier_and_roots() {
        // A = [[0.5, 1], [0, −0.25]]: D(w) = (1 − 0.5 w)(1 + 0.25 w) = 1 − 0.25 w − 0.125 w².
        let a = [0.5, 1.0, 0.0, -0.25];
        let (b, c) = ([0.0, 1.0], [1.0, 0.0]);
        let mut den = [0.0; 3];
        let mut num = [0.0; 2];
        let mut scratch = [0.0; 12];
        polynomials(2, &a, &b, &c, &mut den, &mut num, &mut scratch);
        for (g, e) in den.iter().zip([1.0, -0.25, -0.125]) {
            assert!((g - e).abs() < 1e-15, "{den:?}");
        }
        // N(w) = c adj(I − A w) b = w (the (0,1) entry of adj is w).
        assert!(
            num[0].abs() < 1e-15 && (num[1] - 1.0).abs() < 1e-15,
            "{num:?}"
        );
        let f = Factored::<2>::new(&den);
        let mut r: [f64; 2] = [f.roots[0].re, f.roots[1].re];
        r.sort_by(f64::total_cmp);
        assert!(
            (r[0] + 0.25).abs() < 1e-12 && (r[1] - 0.5).abs() < 1e-12,
            "{r:?}"
        );
        let fnum = Factored::<2>::new(&num);
        assert_eq!((fnum.shift, fnum.count, fnum.negative), (1, 0, false));
    }
}
