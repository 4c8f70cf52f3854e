//! The discrete algebraic Riccati equation of a Kalman filter, on row-major slices.
//!
//! For the model `x_{k+1} = Φ x_k + w_k`, `z_k = H x_k + v_k`, `E[w wᵀ] = Q`, `E[v vᵀ] = R`,
//! the steady a-priori covariance `P` solves
//!
//! ```text
//! P = Φ P Φᵀ − Φ P Hᵀ (H P Hᵀ + R)⁻¹ H P Φᵀ + Q
//! ```
//!
//! (scipy's `solve_discrete_are(a = Φᵀ, b = Hᵀ, q = Q, r = R)`). [`solve`] finds the stabilizing
//! solution by structure-preserving doubling (Chu, Fan and Lin 2005): with `A₀ = Φᵀ`,
//! `G₀ = Hᵀ R⁻¹ H`, `H₀ = Q`,
//!
//! ```text
//! W = I + G_k H_k,   A_{k+1} = A_k W⁻¹ A_k,   G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ,
//! H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k
//! ```
//!
//! `H_k → P` quadratically: iteration `k` accounts for `2ᵏ` steps of the Riccati recursion, so
//! the iterations grow with the logarithm of the slowest closed-loop time constant (9 for the
//! default platform's 4-state model). It needs `R` positive definite (a channel without white
//! measurement noise must be given a small floor).

use super::dense::{gauss_jordan, is_positive_definite, mul, mul_nt, norm1, symmetrize};
use crate::error::Error;

/// Most doubling iterations (2⁶⁴ recursion steps: any stabilizable, detectable model converges
/// long before).
const MAX_ITERATIONS: u32 = 64;

/// Length of the `work` slice [`solve`] needs for `n` states and `m` measurements.
pub const fn work_len(n: usize, m: usize) -> usize {
    // aug (n × 3n), A, G, H, two temporaries (n × n), R⁻¹ block (m × 2m), H R⁻¹ (n × m).
    3 * n * n + 5 * n * n + 2 * m * m + n * m
}

fn check_finite(parameter: &'static str, v: &[f64]) -> Result<(), Error> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite { parameter })
    }
}

fn check_len(parameter: &'static str, v: &[f64], expected: usize) -> Result<(), Error> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            parameter,
            expected,
            got: v.len(),
        })
    }
}

/// Whether the square `n × n` matrix is symmetric to rounding and has a non-negative diagonal
/// (the cheap necessary conditions of a covariance).
fn looks_like_covariance(a: &[f64], n: usize) -> bool {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..n {
        if a[i * n + i] < 0.0 {
            return false;
        }
        for j in 0..i {
            if (a[i * n + j] - a[j * n + i]).abs() > 1e-12 * scale {
                return false;
            }
        }
    }
    true
}

/// Solves the filter Riccati equation (module docs) for `n` states and `m` measurements:
/// `phi` `n × n`, `q` `n × n` (symmetric, positive semi-definite), `h` `m × n`, `r` `m × m`
/// (symmetric positive definite), all row-major; writes the a-priori steady covariance to `p`
/// (`n × n`) and returns the number of doubling iterations. `work` must hold
/// [`work_len`]`(n, m)` values.
///
/// Errors name the argument: a wrong length, a non-finite entry, `r` not positive definite or
/// `q` not a covariance, and [`Error::NoConvergence`] when the doubling does not settle (a mode
/// that is unstable and cannot be seen by the measurements).
#[allow(clippy::too_many_arguments)]
pub fn solve(
    n: usize,
    m: usize,
    phi: &[f64],
    q: &[f64],
    h: &[f64],
    r: &[f64],
    p: &mut [f64],
    work: &mut [f64],
) -> Result<u32, Error> {
    if n == 0 {
        return Err(Error::NotPositive {
            parameter: "states",
            value: 0.0,
        });
    }
    if m == 0 {
        return Err(Error::NotPositive {
            parameter: "measurements",
            value: 0.0,
        });
    }
    check_len("phi", phi, n * n)?;
    check_len("q", q, n * n)?;
    check_len("h", h, m * n)?;
    check_len("r", r, m * m)?;
    check_len("p", p, n * n)?;
    if work.len() < work_len(n, m) {
        return Err(Error::LengthMismatch {
            parameter: "work",
            expected: work_len(n, m),
            got: work.len(),
        });
    }
    check_finite("phi", phi)?;
    check_finite("q", q)?;
    check_finite("h", h)?;
    check_finite("r", r)?;
    if !looks_like_covariance(q, n) {
        return Err(Error::NotPositiveDefinite { parameter: "q" });
    }
    let nn = n * n;
    let (aug, rest) = work.split_at_mut(3 * nn);
    let (a, rest) = rest.split_at_mut(nn);
    let (g, rest) = rest.split_at_mut(nn);
    let (hk, rest) = rest.split_at_mut(nn);
    let (t1, rest) = rest.split_at_mut(nn);
    let (t2, rest) = rest.split_at_mut(nn);
    let (rinv, rest) = rest.split_at_mut(2 * m * m);
    let hr = &mut rest[..n * m];
    let rs = (0..m).all(|i| {
        (0..i).all(|j| {
            (r[i * m + j] - r[j * m + i]).abs() <= 1e-12 * (r[i * m + i].abs() + r[j * m + j].abs())
        })
    });
    if !rs || !is_positive_definite(r, m, t1) {
        return Err(Error::NotPositiveDefinite { parameter: "r" });
    }
    // R⁻¹ from [R | I].
    for i in 0..m {
        for j in 0..m {
            rinv[i * 2 * m + j] = r[i * m + j];
            rinv[i * 2 * m + m + j] = if i == j { 1.0 } else { 0.0 };
        }
    }
    if !gauss_jordan(rinv, m, 2 * m) {
        return Err(Error::NotPositiveDefinite { parameter: "r" });
    }
    // Hᵀ R⁻¹ (n × m), then G₀ = Hᵀ R⁻¹ H.
    for i in 0..n {
        for j in 0..m {
            let mut acc = 0.0;
            for l in 0..m {
                acc += h[l * n + i] * rinv[l * 2 * m + m + j];
            }
            hr[i * m + j] = acc;
        }
    }
    mul(hr, h, n, m, n, g);
    symmetrize(g, n);
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = phi[j * n + i];
        }
    }
    hk.copy_from_slice(q);
    let w3 = 3 * n;
    for iteration in 1..=MAX_ITERATIONS {
        // aug = [I + G H | A | G]  →  [I | W⁻¹A | W⁻¹G].
        mul(g, hk, n, n, n, t1);
        for i in 0..n {
            for j in 0..n {
                aug[i * w3 + j] = t1[i * n + j] + if i == j { 1.0 } else { 0.0 };
                aug[i * w3 + n + j] = a[i * n + j];
                aug[i * w3 + 2 * n + j] = g[i * n + j];
            }
        }
        if !gauss_jordan(aug, n, w3) {
            return Err(Error::NoConvergence {
                what: "discrete Riccati equation (doubling step singular)",
            });
        }
        // H ← H + Aᵀ H (W⁻¹A).
        for i in 0..n {
            for j in 0..n {
                t2[i * n + j] = aug[i * w3 + n + j];
            }
        }
        mul(hk, t2, n, n, n, t1);
        let mut change = 0.0;
        // t1 = H W⁻¹A; next H = H + Aᵀ t1.
        for i in 0..n {
            for j in 0..n {
                let mut acc = 0.0;
                for l in 0..n {
                    acc += a[l * n + i] * t1[l * n + j];
                }
                change += acc.abs();
                hk[i * n + j] += acc;
            }
        }
        symmetrize(hk, n);
        // G ← G + A (W⁻¹G) Aᵀ.
        for i in 0..n {
            for j in 0..n {
                t2[i * n + j] = aug[i * w3 + 2 * n + j];
            }
        }
        mul(a, t2, n, n, n, t1);
        mul_nt(t1, a, n, n, n, t2);
        for (gv, add) in g.iter_mut().zip(t2.iter()) {
            *gv += add;
        }
        symmetrize(g, n);
        // A ← A (W⁻¹A).
        for i in 0..n {
            for j in 0..n {
                t2[i * n + j] = aug[i * w3 + n + j];
            }
        }
        mul(a, t2, n, n, n, t1);
        a.copy_from_slice(t1);
        let size = norm1(hk);
        if !size.is_finite() || !change.is_finite() {
            return Err(Error::NoConvergence {
                what: "discrete Riccati equation (not detectable)",
            });
        }
        if change <= 1e-15 * size || norm1(a) == 0.0 {
            p.copy_from_slice(hk);
            return Ok(iteration);
        }
    }
    Err(Error::NoConvergence {
        what: "discrete Riccati equation (not detectable)",
    })
}

/// Length of the `work` slice [`gains`] needs.
pub const fn gains_work_len(n: usize, m: usize) -> usize {
    3 * n * n + m * (m + n) + m * n + m * m
}

/// Where [`gains`] writes its results (row-major).
#[derive(Debug)]
pub struct GainsOut<'a> {
    /// `K = P Hᵀ (H P Hᵀ + R)⁻¹`, `n × m`.
    pub gain: &'a mut [f64],
    /// `A = (I − K H) Φ`, `n × n`.
    pub closed_loop: &'a mut [f64],
    /// `(I − K H) P (I − K H)ᵀ + K R Kᵀ`, `n × n`.
    pub p_posterior: &'a mut [f64],
    /// Row `j`: the gain of measurement `j` used alone, `P h_jᵀ / (h_j P h_jᵀ + R_jj)`, `m × n`.
    pub single_channel_gain: &'a mut [f64],
}

/// The steady filter of the a-priori covariance `p` ([`solve`]): gain, closed loop, posterior
/// covariance and single-channel gains (shapes as in [`solve`]; `work` of
/// [`gains_work_len`]`(n, m)`). [`Error::NoConvergence`] when the closed loop is not stable.
#[allow(clippy::too_many_arguments)]
pub fn gains(
    n: usize,
    m: usize,
    phi: &[f64],
    h: &[f64],
    r: &[f64],
    p: &[f64],
    out: GainsOut<'_>,
    work: &mut [f64],
) -> Result<(), Error> {
    let lens = [
        ("phi", phi.len(), n * n),
        ("h", h.len(), m * n),
        ("r", r.len(), m * m),
        ("p", p.len(), n * n),
        ("gain", out.gain.len(), n * m),
        ("closed_loop", out.closed_loop.len(), n * n),
        ("p_posterior", out.p_posterior.len(), n * n),
        ("single_channel_gain", out.single_channel_gain.len(), m * n),
        (
            "work",
            work.len().min(gains_work_len(n, m)),
            gains_work_len(n, m),
        ),
    ];
    for (parameter, got, expected) in lens {
        if got != expected {
            return Err(Error::LengthMismatch {
                parameter,
                expected,
                got,
            });
        }
    }
    let nn = n * n;
    let (ikh, rest) = work.split_at_mut(nn);
    let (t1, rest) = rest.split_at_mut(nn);
    let (t2, rest) = rest.split_at_mut(nn);
    let (aug, rest) = rest.split_at_mut(m * (m + n));
    let (hp, rest) = rest.split_at_mut(m * n);
    let s = &mut rest[..m * m];
    // S = H P Hᵀ + R; [S | H P] → [I | S⁻¹ H P] = [I | Kᵀ] (S and P symmetric).
    mul(h, p, m, n, n, hp);
    mul_nt(hp, h, m, n, m, s);
    let w = m + n;
    for i in 0..m {
        for j in 0..m {
            s[i * m + j] += r[i * m + j];
            aug[i * w + j] = s[i * m + j];
        }
        aug[i * w + m..(i + 1) * w].copy_from_slice(&hp[i * n..(i + 1) * n]);
    }
    if !gauss_jordan(aug, m, w) {
        return Err(Error::NotPositiveDefinite { parameter: "r" });
    }
    for i in 0..n {
        for j in 0..m {
            out.gain[i * m + j] = aug[j * w + m + i];
        }
    }
    for i in 0..n {
        for j in 0..n {
            let kh: f64 = (0..m).map(|l| out.gain[i * m + l] * h[l * n + j]).sum();
            ikh[i * n + j] = if i == j { 1.0 } else { 0.0 } - kh;
        }
    }
    mul(ikh, phi, n, n, n, out.closed_loop);
    mul(ikh, p, n, n, n, t1);
    mul_nt(t1, ikh, n, n, n, out.p_posterior);
    for i in 0..n {
        for j in 0..n {
            let mut krk = 0.0;
            for a in 0..m {
                for b in 0..m {
                    krk += out.gain[i * m + a] * r[a * m + b] * out.gain[j * m + b];
                }
            }
            out.p_posterior[i * n + j] += krk;
        }
    }
    symmetrize(out.p_posterior, n);
    for j in 0..m {
        let s_jj = s[j * m + j];
        for i in 0..n {
            out.single_channel_gain[j * n + i] = hp[j * n + i] / s_jj;
        }
    }
    if !is_schur_stable(out.closed_loop, n, t1, t2) {
        return Err(Error::NoConvergence {
            what: "model filter (the steady-state filter is not stable)",
        });
    }
    Ok(())
}

/// Whether all eigenvalues of the `n × n` matrix `a` lie strictly inside the unit circle:
/// `‖a^(2^k)‖ → 0` by repeated squaring (`t1`, `t2` scratch of `n²`).
fn is_schur_stable(a: &[f64], n: usize, t1: &mut [f64], t2: &mut [f64]) -> bool {
    t1[..n * n].copy_from_slice(&a[..n * n]);
    for _ in 0..64 {
        let size = norm1(&t1[..n * n]);
        if !size.is_finite() || size > 1e150 {
            return false;
        }
        if size < 1e-6 {
            return true;
        }
        mul(&t1[..n * n], &t1[..n * n], n, n, n, &mut t2[..n * n]);
        t1[..n * n].copy_from_slice(&t2[..n * n]);
    }
    false
}
