//! A linear time-invariant rate estimator in state-space form, `x_k = A x_{k−1} + K z_k`,
//! `ω̂_k = c x_k`, with its two transfer paths (gyro, angular acceleration).

use num_complex::Complex64 as C64;

use gyroaid_core::model_kalman::lti::{transfer, transfer_work_len};

use super::mat::Mat;

/// Largest state of an [`Lti`] estimator run sample by sample in the stabilization loop.
pub const MAX_LOOP_STATES: usize = 16;

/// A steady-state estimator `x_k = A x_{k−1} + K z_k`, `ω̂_k = c x_k` (`z = [gyro, α]` or the
/// gyro alone).
#[derive(Clone, Debug, PartialEq)]
pub struct Lti {
    closed_loop: Mat,
    gain: Mat,
    output: Vec<f64>,
    sample_rate_hz: f64,
}

impl Lti {
    /// From the closed loop `A` (`n × n`), the gain `K` (`n × m`, `m` = 1 or 2) and the output
    /// row `c`.
    pub fn new(closed_loop: Mat, gain: Mat, output: Vec<f64>, sample_rate_hz: f64) -> Self {
        Self {
            closed_loop,
            gain,
            output,
            sample_rate_hz,
        }
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.output.len()
    }

    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.gain.cols()
    }

    /// Sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// The responses `(F_g, F_a)` at `freq_hz` from the gyro (unitless) and from the angular
    /// acceleration (s); `F_a = 0` without that input.
    pub fn paths(&self, freq_hz: f64) -> (C64, C64) {
        let n = self.states();
        let w = C64::from_polar(1.0, -core::f64::consts::TAU * freq_hz / self.sample_rate_hz);
        let m = self.inputs();
        let mut stack = [C64::new(0.0, 0.0); transfer_work_len(MAX_LOOP_STATES, 2)];
        let mut heap = Vec::new();
        let work: &mut [C64] = if n <= MAX_LOOP_STATES && m <= 2 {
            &mut stack[..transfer_work_len(n, m)]
        } else {
            heap.resize(transfer_work_len(n, m), C64::new(0.0, 0.0));
            &mut heap
        };
        let mut out = [C64::new(0.0, 0.0); 2];
        let nan = C64::new(f64::NAN, f64::NAN);
        match transfer(
            n,
            m,
            self.closed_loop.as_slice(),
            self.gain.as_slice(),
            &self.output,
            w,
            work,
            &mut out[..m],
        ) {
            Ok(()) if m == 1 => (out[0], C64::new(0.0, 0.0)),
            Ok(()) => (out[0], out[1]),
            Err(_) => (nan, nan),
        }
    }

    /// One sample with state `x` (length [`states`](Self::states)): gyro rate and angular
    /// acceleration; returns `ω̂`.
    pub fn step(&self, x: &mut [f64], gyro_rad_s: f64, accel_rad_s2: f64) -> f64 {
        let n = self.states();
        let z = [gyro_rad_s, accel_rad_s2];
        let mut next = [0.0; MAX_LOOP_STATES];
        for (i, v) in next.iter_mut().enumerate().take(n) {
            let mut acc = 0.0;
            for j in 0..self.inputs() {
                acc += self.gain[(i, j)] * z[j];
            }
            for j in 0..n {
                acc += self.closed_loop[(i, j)] * x[j];
            }
            *v = acc;
        }
        x[..n].copy_from_slice(&next[..n]);
        self.output.iter().zip(&x[..n]).map(|(c, v)| c * v).sum()
    }
}
