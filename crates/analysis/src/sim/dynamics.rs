//! The analog bandwidth of a sensor, discretized exactly.
//!
//! A sensor's bandwidth ([`Response`], the platform's sensor model, re-exported here) is a
//! continuous low-pass of unit DC gain in state-space form `x' = A x + B u`, `y = C x`: first
//! order `H(s) = ω_c / (s + ω_c)`, or second order `H(s) = ω_n² / (s² + 2ζω_n s + ω_n²)` with
//! `ω_n` set by the −3 dB frequency and the damping.
//!
//! **Signal path.** Over each sample step the input is the quadratic through its values at the
//! step's start, middle and end (the motion gives exact values there), and the state advances by
//! the exact solution of the ODE for that input: `x_{k+1} = Φ x_k + g0 u_k + gm u_{k+½} +
//! g1 u_{k+1}`, with `Φ = e^{AT}` and the `g` from the matrix exponential of the system augmented
//! with the input polynomial. The only error is the interpolation's: the cubic remainder
//! `u‴ τ(τ − T/2)(τ − T)/6` integrates to zero against a constant kernel, and against the
//! decaying kernel it leaves `−ω_c² u‴ T⁵/720` per step, so in steady state a sine of angular
//! frequency `ω` comes out with a relative error of about `(ω_c T)(ωT)³/720`: 2·10⁻⁶ for a
//! 20 Hz sine through a 50 Hz first-order model at 800 Hz, 3·10⁻⁵ at 50 Hz.
//!
//! **Noise path.** Continuous white noise of one-sided density `N` (two-sided `N²/2`) driving the
//! same dynamics is sampled exactly: the state gets a Gaussian increment of covariance
//! `Q_d = (N²/2) ∫₀ᵀ e^{Aτ} B Bᵀ e^{Aᵀτ} dτ` (Van Loan's method), and starts from the stationary
//! covariance. The sampled output then has the PSD of the continuous process folded about the
//! Nyquist frequency (the aliasing a real sampler without further anti-alias filtering shows),
//! e.g. for first order `S(f) = 2T σ_w² / |1 − φ e^{−j2πfT}|²` with `φ = e^{−ω_c T}`.

use super::noise::NoiseRng;

pub use crate::platform::Response;

/// A [`Response`] discretized exactly at one sample step, with its noise model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Discrete {
    n: usize,
    phi: [[f64; 2]; 2],
    g0: [f64; 2],
    gm: [f64; 2],
    g1: [f64; 2],
    /// Cholesky factor of the per-step noise covariance for unit two-sided intensity.
    noise_chol: [[f64; 2]; 2],
    /// Cholesky factor of the stationary noise covariance for unit two-sided intensity.
    stationary_chol: [[f64; 2]; 2],
}

impl Discrete {
    /// Discretizes `response` at step `step_s`.
    pub fn new(response: &Response, step_s: f64) -> Self {
        let (n, a, b) = response.state_space();
        let mut d = Self {
            n,
            phi: [[0.0; 2]; 2],
            g0: [0.0; 2],
            gm: [0.0; 2],
            g1: [0.0; 2],
            noise_chol: [[0.0; 2]; 2],
            stationary_chol: [[0.0; 2]; 2],
        };
        if n == 0 {
            return d;
        }
        // Signal: state [x (n), s0, s1, s2] with u = s0, s0' = s1, s1' = s2, s2' = 0.
        let m = n + 3;
        let mut aug = vec![0.0; m * m];
        for i in 0..n {
            for j in 0..n {
                aug[i * m + j] = a[i][j] * step_s;
            }
            aug[i * m + n] = b[i] * step_s;
        }
        aug[n * m + n + 1] = step_s;
        aug[(n + 1) * m + n + 2] = step_s;
        let e = expm(&aug, m);
        let t = step_s;
        for i in 0..n {
            for j in 0..n {
                d.phi[i][j] = e[i * m + j];
            }
            // Coefficients on the initial input state (u, u', u'') = (p0, c1, 2 c2).
            let e0 = e[i * m + n];
            let e1 = e[i * m + n + 1];
            let e2 = e[i * m + n + 2];
            // u(τ) = p0 + c1 τ + c2 τ², c1 = (4 pm − 3 p0 − p1)/T, 2 c2 = 4 (p1 − 2 pm + p0)/T².
            d.g0[i] = e0 - 3.0 * e1 / t + 4.0 * e2 / (t * t);
            d.gm[i] = 4.0 * e1 / t - 8.0 * e2 / (t * t);
            d.g1[i] = -e1 / t + 4.0 * e2 / (t * t);
        }
        // Noise: Van Loan, M = [[−A, B Bᵀ], [0, Aᵀ]] T, Q_d = F22ᵀ F12 for unit intensity.
        let m = 2 * n;
        let mut vl = vec![0.0; m * m];
        for i in 0..n {
            for j in 0..n {
                vl[i * m + j] = -a[i][j] * step_s;
                vl[i * m + n + j] = b[i] * b[j] * step_s;
                vl[(n + i) * m + n + j] = a[j][i] * step_s;
            }
        }
        let f = expm(&vl, m);
        let mut qd = [[0.0; 2]; 2];
        for i in 0..n {
            for j in 0..n {
                qd[i][j] = (0..n)
                    .map(|k| f[(n + k) * m + n + i] * f[k * m + n + j])
                    .sum();
            }
        }
        symmetrize(&mut qd, n);
        // Stationary covariance P = Φ P Φᵀ + Q_d by doubling.
        let mut p = qd;
        let mut ak = d.phi;
        for _ in 0..64 {
            let akp = mat_mul(&ak, &p, n);
            let add = mat_mul_t(&akp, &ak, n);
            for i in 0..n {
                for j in 0..n {
                    p[i][j] += add[i][j];
                }
            }
            ak = mat_mul(&ak, &ak, n);
            if ak.iter().flatten().all(|v| v.abs() < 1e-300) {
                break;
            }
        }
        symmetrize(&mut p, n);
        d.noise_chol = cholesky(&qd, n);
        d.stationary_chol = cholesky(&p, n);
        d
    }

    /// Number of states (0 for an ideal sensor).
    pub fn order(&self) -> usize {
        self.n
    }
}

/// The state of one [`Discrete`] model driven by a signal (and optionally noise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    x: [f64; 2],
}

impl State {
    /// The steady state for a constant input `u0` (DC gain 1): `x = [u0, 0]`.
    pub fn steady(u0: f64) -> Self {
        Self { x: [u0, 0.0] }
    }

    /// A state drawn from the stationary distribution of the model driven by white noise of
    /// two-sided intensity `intensity` (`N²/2` for one-sided density `N`).
    pub fn stationary_noise(d: &Discrete, intensity: f64, rng: &mut NoiseRng) -> Self {
        let mut s = Self { x: [0.0; 2] };
        s.add_gaussian(&d.stationary_chol, d.n, intensity.sqrt(), rng);
        s
    }

    fn add_gaussian(&mut self, l: &[[f64; 2]; 2], n: usize, scale: f64, rng: &mut NoiseRng) {
        let z = [rng.normal(), if n > 1 { rng.normal() } else { 0.0 }];
        for i in 0..n {
            self.x[i] += scale * (0..=i).map(|j| l[i][j] * z[j]).sum::<f64>();
        }
    }

    /// The output `y = C x`.
    #[inline]
    pub fn output(&self) -> f64 {
        self.x[0]
    }

    /// Advances one step with the input's values at the start, middle and end of the step.
    #[inline]
    pub fn step_signal(&mut self, d: &Discrete, u0: f64, um: f64, u1: f64) {
        match d.n {
            0 => self.x[0] = u1,
            1 => self.x[0] = d.phi[0][0] * self.x[0] + d.g0[0] * u0 + d.gm[0] * um + d.g1[0] * u1,
            _ => {
                let x0 = d.phi[0][0] * self.x[0] + d.phi[0][1] * self.x[1];
                let x1 = d.phi[1][0] * self.x[0] + d.phi[1][1] * self.x[1];
                self.x[0] = x0 + d.g0[0] * u0 + d.gm[0] * um + d.g1[0] * u1;
                self.x[1] = x1 + d.g0[1] * u0 + d.gm[1] * um + d.g1[1] * u1;
            }
        }
    }

    /// Advances one step driven by white noise whose two-sided intensity is `intensity_sqrt²`.
    #[inline]
    pub fn step_noise(&mut self, d: &Discrete, intensity_sqrt: f64, rng: &mut NoiseRng) {
        match d.n {
            0 => {}
            1 => self.x[0] *= d.phi[0][0],
            _ => {
                let x0 = d.phi[0][0] * self.x[0] + d.phi[0][1] * self.x[1];
                let x1 = d.phi[1][0] * self.x[0] + d.phi[1][1] * self.x[1];
                self.x = [x0, x1];
            }
        }
        self.add_gaussian(&d.noise_chol, d.n, intensity_sqrt, rng);
    }
}

fn symmetrize(m: &mut [[f64; 2]; 2], n: usize) {
    if n == 2 {
        let s = 0.5 * (m[0][1] + m[1][0]);
        m[0][1] = s;
        m[1][0] = s;
    }
}

fn mat_mul(a: &[[f64; 2]; 2], b: &[[f64; 2]; 2], n: usize) -> [[f64; 2]; 2] {
    let mut c = [[0.0; 2]; 2];
    for i in 0..n {
        for j in 0..n {
            c[i][j] = (0..n).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// `a · bᵀ`.
fn mat_mul_t(a: &[[f64; 2]; 2], b: &[[f64; 2]; 2], n: usize) -> [[f64; 2]; 2] {
    let mut c = [[0.0; 2]; 2];
    for i in 0..n {
        for j in 0..n {
            c[i][j] = (0..n).map(|k| a[i][k] * b[j][k]).sum();
        }
    }
    c
}

fn cholesky(p: &[[f64; 2]; 2], n: usize) -> [[f64; 2]; 2] {
    let mut l = [[0.0; 2]; 2];
    if n >= 1 {
        l[0][0] = p[0][0].max(0.0).sqrt();
    }
    if n == 2 {
        l[1][0] = if l[0][0] > 0.0 {
            p[1][0] / l[0][0]
        } else {
            0.0
        };
        l[1][1] = (p[1][1] - l[1][0] * l[1][0]).max(0.0).sqrt();
    }
    l
}

/// Matrix exponential of a small dense `m × m` matrix (row-major) by scaling and squaring of a
/// Taylor series; accurate to a few ulps of the largest entry for the well-scaled matrices here.
pub(crate) fn expm(a: &[f64], m: usize) -> Vec<f64> {
    let norm = (0..m)
        .map(|i| (0..m).map(|j| a[i * m + j].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let mut squarings = 0u32;
    let mut scale = 1.0;
    while norm * scale > 0.25 {
        scale *= 0.5;
        squarings += 1;
    }
    let scaled: Vec<f64> = a.iter().map(|v| v * scale).collect();
    let mut result = identity(m);
    let mut term = identity(m);
    for k in 1..=24 {
        term = mul(&term, &scaled, m);
        let inv = 1.0 / k as f64;
        term.iter_mut().for_each(|v| *v *= inv);
        for (r, t) in result.iter_mut().zip(&term) {
            *r += t;
        }
    }
    for _ in 0..squarings {
        result = mul(&result, &result, m);
    }
    result
}

fn identity(m: usize) -> Vec<f64> {
    let mut id = vec![0.0; m * m];
    for i in 0..m {
        id[i * m + i] = 1.0;
    }
    id
}

fn mul(a: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    let mut c = vec![0.0; m * m];
    for i in 0..m {
        for k in 0..m {
            let aik = a[i * m + k];
            for j in 0..m {
                c[i * m + j] += aik * b[k * m + j];
            }
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use core::f64::consts::PI;

    use super::*;

    #[test]
    fn first_order_closed_forms() {
        // Closed forms for the first-order model: Φ = e^{−aT}; stationary variance of the noise
        // state (unit two-sided intensity) a/2; per-step covariance (a/2)(1 − Φ²).
        let (fc, t) = (50.0, 1.0 / 800.0);
        let a = 2.0 * PI * fc;
        let d = Discrete::new(&Response::FirstOrder { bandwidth_hz: fc }, t);
        let phi = (-a * t).exp();
        assert!((d.phi[0][0] - phi).abs() < 1e-15);
        assert!((d.stationary_chol[0][0].powi(2) / (a / 2.0) - 1.0).abs() < 1e-12);
        assert!((d.noise_chol[0][0].powi(2) / (a / 2.0 * (1.0 - phi * phi)) - 1.0).abs() < 1e-12);
        // Constant input: g0 + gm + g1 = 1 − Φ.
        assert!((d.g0[0] + d.gm[0] + d.g1[0] - (1.0 - phi)).abs() < 1e-14);
    }

    #[test]
    fn expm_of_rotation_generator() {
        // exp([[0, −θ], [θ, 0]]) is the rotation by θ.
        let th = 2.5;
        let e = expm(&[0.0, -th, th, 0.0], 2);
        assert!((e[0] - th.cos()).abs() < 1e-14 && (e[2] - th.sin()).abs() < 1e-14);
    }
}
