//! The model filter's recursion taken [`LOOKAHEAD`] samples at a time.
//!
//! Sample by sample, `x_k = A x_{k−1} + K z_k` puts a whole matrix-vector product on the
//! loop-carried path: every sample waits for the previous state. Unrolled over `B` samples,
//!
//! ```text
//! x_{k+B} = Aᴮ x_k + Σ_{m<B} A^{B−1−m} K z_{k+1+m}
//! y_{k+i} = e₀ᵀ Aⁱ x_k + Σ_{m<i} e₀ᵀ A^{i−1−m} K z_{k+1+m}      (i = 1 … B − 1)
//! ```
//!
//! the measurement terms no longer depend on the state, so they run beside the recursion, and
//! only `Aᴮ x_k` is carried from one block to the next: the chain of one multiply and
//! `⌈log₂ N⌉ + 1` adds is paid once per `B` samples instead of once per sample. The
//! intermediate samples need only the rate (row 0), so a block costs
//! `N² + B N M + (B − 1) N + M B (B − 1) / 2` multiply-adds: 72 for `B = 4`, `N = 4`, `M = 2`
//! (18 per sample against the 24 of one step), 36 for the gyro-only `N = 3`, `M = 1` (9 against
//! 12).
//!
//! The matrices are formed in `f64` when the filter is built and rounded once to `T`, so the
//! block result equals the sample-by-sample one to the rounding of `T` (the same sums, grouped
//! differently).

use crate::error::Error;
use crate::real::Real;

/// Samples per block of the look-ahead recursion.
pub const LOOKAHEAD: usize = 4;

/// The look-ahead coefficients of a steady model filter (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lookahead<T, const N: usize, const M: usize> {
    /// `Aᴮ`.
    carry: [[T; N]; N],
    /// `drive[m] = A^{B−1−m} K`: measurement `m` of the block into the state at its end.
    drive: [[[T; M]; N]; LOOKAHEAD],
    /// `rate_from_state[i − 1] = e₀ᵀ Aⁱ`.
    rate_from_state: [[T; N]; LOOKAHEAD - 1],
    /// `rate_from_z[i − 1][m] = e₀ᵀ A^{i−1−m} K` for `m < i`, zero otherwise.
    rate_from_z: [[[T; M]; LOOKAHEAD]; LOOKAHEAD - 1],
}

fn mat_mul<const N: usize, const C: usize>(a: &[[f64; N]; N], b: &[[f64; C]; N]) -> [[f64; C]; N] {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..N).map(|k| a[i][k] * b[k][j]).sum()))
}

fn cast<T: Real, const R: usize, const C: usize>(a: &[[f64; C]; R]) -> Result<[[T; C]; R], Error> {
    let mut out = [[T::zero(); C]; R];
    for (o, row) in out.iter_mut().zip(a) {
        for (v, &x) in o.iter_mut().zip(row) {
            // A stable closed loop keeps every power bounded; entries that underflow are zeros.
            *v = if x.abs() < 1e-30 {
                T::zero()
            } else {
                crate::error::representable("phi", x)?
            };
        }
    }
    Ok(out)
}

/// `Σ a[j] x[j]` in two interleaved partial sums (half the chain of adds).
#[inline(always)]
fn dot<T: Real, const N: usize>(a: &[T; N], x: &[T; N]) -> T {
    let mut even = T::zero();
    let mut odd = T::zero();
    let mut j = 0;
    while j + 1 < N {
        even = even + a[j] * x[j];
        odd = odd + a[j + 1] * x[j + 1];
        j += 2;
    }
    if j < N {
        even = even + a[j] * x[j];
    }
    even + odd
}

impl<T: Real, const N: usize, const M: usize> Lookahead<T, N, M> {
    /// The coefficients from the closed loop `A` and the gain `K` (`f64`), rounded once to `T`.
    pub fn new(closed_loop: &[[f64; N]; N], gain: &[[f64; M]; N]) -> Result<Self, Error> {
        // powers[p] = Aᵖ, p = 0 … B.
        let mut powers = [[[0.0f64; N]; N]; LOOKAHEAD + 1];
        for i in 0..N {
            powers[0][i][i] = 1.0;
        }
        for p in 1..=LOOKAHEAD {
            powers[p] = mat_mul(closed_loop, &powers[p - 1]);
        }
        let driven: [[[f64; M]; N]; LOOKAHEAD] =
            core::array::from_fn(|p| mat_mul(&powers[p], gain));
        let mut drive = [[[T::zero(); M]; N]; LOOKAHEAD];
        for (m, d) in drive.iter_mut().enumerate() {
            *d = cast(&driven[LOOKAHEAD - 1 - m])?;
        }
        let mut rate_from_state = [[0.0f64; N]; LOOKAHEAD - 1];
        let mut rate_from_z = [[[0.0f64; M]; LOOKAHEAD]; LOOKAHEAD - 1];
        for i in 1..LOOKAHEAD {
            rate_from_state[i - 1] = powers[i][0];
            for m in 0..i {
                rate_from_z[i - 1][m] = driven[i - 1 - m][0];
            }
        }
        let mut rz = [[[T::zero(); M]; LOOKAHEAD]; LOOKAHEAD - 1];
        for (o, r) in rz.iter_mut().zip(&rate_from_z) {
            *o = cast(r)?;
        }
        Ok(Self {
            carry: cast(&powers[LOOKAHEAD])?,
            drive,
            rate_from_state: cast(&rate_from_state)?,
            rate_from_z: rz,
        })
    }

    /// Runs one block: the rates of its `B` samples into `out`, the state at its end into `x`.
    /// Returns `false`, changing nothing, when a measurement of the block is not finite (the
    /// caller then runs it sample by sample, which handles missing samples).
    #[inline(always)]
    pub fn run(&self, x: &mut [T; N], z: &[[T; M]; LOOKAHEAD], out: &mut [T; LOOKAHEAD]) -> bool {
        // One test for the block: a sum of finite values is finite (a NaN or ±∞ anywhere
        // makes it not; a sum that overflows only sends the block the slow way).
        let mut sum = T::zero();
        for zm in z {
            for &v in zm {
                sum = sum + v;
            }
        }
        if !sum.is_finite() {
            return false;
        }
        let x0 = *x;
        for i in 1..LOOKAHEAD {
            let mut from_z = T::zero();
            for m in 0..i {
                for j in 0..M {
                    from_z = from_z + self.rate_from_z[i - 1][m][j] * z[m][j];
                }
            }
            out[i - 1] = from_z + dot(&self.rate_from_state[i - 1], &x0);
        }
        for r in 0..N {
            let mut from_z = T::zero();
            for m in 0..LOOKAHEAD {
                for j in 0..M {
                    from_z = from_z + self.drive[m][r][j] * z[m][j];
                }
            }
            // The state's product last: only it waits for the previous block.
            x[r] = from_z + dot(&self.carry[r], &x0);
        }
        out[LOOKAHEAD - 1] = x[0];
        true
    }
}
