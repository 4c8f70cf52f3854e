//! Exact discretization (Van Loan) and the steady Kalman filter of a discrete model.
//!
//! For `x′ = A x + w(t)`, `E[w(t) w(s)ᵀ] = W δ(t − s)`, sampled every `T`:
//!
//! ```text
//! x_{k+1} = Φ x_k + w_k,   Φ = e^{AT},   Q = E[w_k w_kᵀ] = ∫₀ᵀ e^{Aτ} W e^{Aᵀτ} dτ
//! ```
//!
//! Van Loan (1978): with `M = [[−A, W], [0, Aᵀ]] T` and `e^M = [[·, F₁₂], [0, F₂₂]]`,
//! `Φ = F₂₂ᵀ` and `Q = F₂₂ᵀ F₁₂`. The matrix exponential is the simulator's (scaling and
//! squaring of a Taylor series, `crate::sim::dynamics`).

use gyroaid_core::model_kalman::dare;

use super::OptimalError;
use super::mat::Mat;
use super::model::ContinuousModel;
use crate::sim::dynamics::expm;

/// `(Φ, Q)` of `x′ = A x + w`, `W` the two-sided intensity of `w`, at step `t` (module docs).
pub fn van_loan(a: &Mat, w: &Mat, t: f64) -> (Mat, Mat) {
    let n = a.rows();
    if n == 0 {
        return (Mat::zeros(0, 0), Mat::zeros(0, 0));
    }
    let m = 2 * n;
    let mut big = vec![0.0; m * m];
    for i in 0..n {
        for j in 0..n {
            big[i * m + j] = -a[(i, j)] * t;
            big[i * m + n + j] = w[(i, j)] * t;
            big[(n + i) * m + n + j] = a[(j, i)] * t;
        }
    }
    let e = expm(&big, m);
    let mut phi = Mat::zeros(n, n);
    let mut f12 = Mat::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            phi[(i, j)] = e[(n + j) * m + n + i];
            f12[(i, j)] = e[i * m + n + j];
        }
    }
    let q = phi.mul(&f12).symmetrized();
    (phi, q)
}

/// A discrete model `x_{k+1} = Φ x_k + w_k`, `z_k = H x_k + v_k` (dynamic size).
#[derive(Clone, Debug, PartialEq)]
pub struct DiscreteModel {
    /// `Φ`.
    pub phi: Mat,
    /// `Q`.
    pub q: Mat,
    /// `H`.
    pub h: Mat,
    /// `R`.
    pub r: Mat,
    /// The rate as a row over the states.
    pub rate_row: Vec<f64>,
    /// State names.
    pub labels: Vec<String>,
    /// Sample period, s.
    pub sample_period_s: f64,
}

/// The steady filter of a [`DiscreteModel`]: `x_k = A x_{k−1} + K z_k`.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyFilter {
    /// A-priori covariance `P`.
    pub p_prior: Mat,
    /// A-posteriori covariance.
    pub p_posterior: Mat,
    /// Gain `K` (`n × m`).
    pub gain: Mat,
    /// Closed loop `A = (I − K H) Φ`.
    pub closed_loop: Mat,
    /// Single-channel gains (`m × n`).
    pub single_channel_gain: Mat,
    /// Doubling iterations of the Riccati solve.
    pub iterations: u32,
}

impl ContinuousModel {
    /// The exact discretization (module docs).
    pub fn discretize(&self) -> DiscreteModel {
        let (phi, q) = van_loan(&self.a, &self.w, self.sample_period_s);
        DiscreteModel {
            phi,
            q,
            h: self.h.clone(),
            r: self.r.clone(),
            rate_row: self.rate_row.clone(),
            labels: self.labels.clone(),
            sample_period_s: self.sample_period_s,
        }
    }
}

impl DiscreteModel {
    /// Number of states.
    pub fn states(&self) -> usize {
        self.phi.rows()
    }

    /// Number of measurements.
    pub fn measurements(&self) -> usize {
        self.h.rows()
    }

    /// Solves the Riccati equation (the core's doubling solver) and derives the steady filter.
    pub fn steady(&self) -> Result<SteadyFilter, OptimalError> {
        let (n, m) = (self.states(), self.measurements());
        let core = |source| OptimalError::Core {
            context: "Riccati equation of the model filter".into(),
            source,
        };
        let mut p = Mat::zeros(n, n);
        let mut work = vec![0.0; dare::work_len(n, m).max(dare::gains_work_len(n, m))];
        let iterations = dare::solve(
            n,
            m,
            self.phi.as_slice(),
            self.q.as_slice(),
            self.h.as_slice(),
            self.r.as_slice(),
            p.as_mut_slice(),
            &mut work,
        )
        .map_err(core)?;
        let mut gain = Mat::zeros(n, m);
        let mut closed_loop = Mat::zeros(n, n);
        let mut p_posterior = Mat::zeros(n, n);
        let mut single = Mat::zeros(m, n);
        dare::gains(
            n,
            m,
            self.phi.as_slice(),
            self.h.as_slice(),
            self.r.as_slice(),
            p.as_slice(),
            dare::GainsOut {
                gain: gain.as_mut_slice(),
                closed_loop: closed_loop.as_mut_slice(),
                p_posterior: p_posterior.as_mut_slice(),
                single_channel_gain: single.as_mut_slice(),
            },
            &mut work[..dare::gains_work_len(n, m)],
        )
        .map_err(core)?;
        Ok(SteadyFilter {
            p_prior: p,
            p_posterior,
            gain,
            closed_loop,
            single_channel_gain: single,
            iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn van_loan_of_a_random_walk_is_closed_form() {
        // x = [ω, α], α′ = j of two-sided intensity q: Φ = [[1, T], [0, 1]],
        // Q = q [[T³/3, T²/2], [T²/2, T]].
        let (t, q) = (1.25e-3, 7.0);
        let a = Mat::from_vec(2, 2, vec![0.0, 1.0, 0.0, 0.0]);
        let w = Mat::from_vec(2, 2, vec![0.0, 0.0, 0.0, q]);
        let (phi, qd) = van_loan(&a, &w, t);
        let want = [q * t * t * t / 3.0, q * t * t / 2.0, q * t * t / 2.0, q * t];
        for (g, e) in qd.as_slice().iter().zip(want) {
            assert!((g - e).abs() <= 1e-12 * e, "{g} vs {e}");
        }
        for (g, e) in phi.as_slice().iter().zip([1.0, t, 0.0, 1.0]) {
            assert!((g - e).abs() <= 1e-15, "{g} vs {e}");
        }
    }
}
