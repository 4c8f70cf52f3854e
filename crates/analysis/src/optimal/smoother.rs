//! The fixed-lag smoother of a model filter: the rate `L` samples back, estimated from every
//! sample up to now.
//!
//! With the model's steady a-priori covariance `P`, `S = H P Hᵀ + R`, the predictor gain
//! `K_p = Φ P Hᵀ S⁻¹` and `Ā = Φ − K_p H`, the innovation `ν_k = z_k − H x̂_{k|k−1}` updates
//! every past estimate (Anderson & Moore, *Optimal Filtering*, §7.3):
//!
//! ```text
//! x̂_{k−i|k} = x̂_{k−i|k−1} + W_i ν_k,     W_i = P (Āᵀ)ⁱ Hᵀ S⁻¹,     i = 0 … L
//! x̂_{k+1|k} = Φ x̂_{k|k−1} + K_p ν_k
//! ```
//!
//! so the smoothed rate is `ω̂_{j|j+L} = c x̂_{j|j−1} + Σ_{i=0}^{L} (c W_i) ν_{j+i}`
//! (`W₀ = K`, the filter's gain: lag 0 is the filter) and its error covariance is
//! `P − Σ_{i=0}^{L} P (Āᵀ)ⁱ Hᵀ S⁻¹ H Āⁱ P`. Per sample that is the predictor (`N² + N M`
//! multiply-adds) and `M (L + 1)` more for the output. At the end of a record the last `L`
//! samples get the lag that is left (down to the filter for the last one). A missing
//! measurement contributes no innovation.

use core::f64::consts::TAU;

use gyroaid_core::filter::{RateFilter, SampleCounts};
use gyroaid_core::model_kalman::lti::{transfer, transfer_work_len};
use gyroaid_core::{Real, Response};
use num_complex::{Complex, Complex64 as C64};

use super::OptimalError;
use super::filter::ModelFilter;
use super::mat::Mat;

/// A fixed-lag smoother of a [`ModelFilter`]'s model.
#[derive(Clone, Debug, PartialEq)]
pub struct FixedLagSmoother {
    phi: Mat,
    h: Mat,
    predictor_gain: Mat,
    /// `Ā = Φ − K_p H`.
    predictor_loop: Mat,
    /// Row `i`: `c W_i` (one weight per measurement), `i = 0 … L`.
    output_gain: Vec<Vec<f64>>,
    rate_row: Vec<f64>,
    lag_samples: usize,
    sample_rate_hz: f64,
    /// The model's own RMS error of the smoothed rate, rad/s.
    model_rate_std_rad_s: f64,
}

/// Longest lag, samples.
pub const MAX_LAG_SAMPLES: usize = 1 << 16;

impl FixedLagSmoother {
    /// The smoother of `filter`'s model with a lag of `lag_samples` samples.
    pub fn new(filter: &ModelFilter, lag_samples: usize) -> Result<Self, OptimalError> {
        if lag_samples > MAX_LAG_SAMPLES {
            return Err(OptimalError::OutOfRange {
                parameter: "lag_samples",
                value: lag_samples as f64,
                allowed: format!("0 … {MAX_LAG_SAMPLES} samples"),
            });
        }
        let d = &filter.discrete;
        let p = &filter.steady.p_prior;
        let s = d.h.mul(p).mul(&d.h.t()).add(&d.r);
        let m = d.measurements();
        let s_inv = s.solve(&Mat::identity(m)).ok_or(OptimalError::OutOfRange {
            parameter: "r",
            value: f64::NAN,
            allowed: "a positive definite innovation covariance".into(),
        })?;
        let pht_sinv = p.mul(&d.h.t()).mul(&s_inv);
        let predictor_gain = d.phi.mul(&pht_sinv);
        let predictor_loop = d.phi.sub(&predictor_gain.mul(&d.h));
        let c = &d.rate_row;
        // c W_i = c P (Āᵀ)ⁱ Hᵀ S⁻¹: the row v_i = c P (Āᵀ)ⁱ, v_{i+1} = v_i Āᵀ.
        let mut v = Mat::from_vec(1, c.len(), c.clone()).mul(p);
        let a_t = predictor_loop.t();
        let hts = d.h.t().mul(&s_inv);
        let mut output_gain = Vec::with_capacity(lag_samples + 1);
        let mut variance = p.quad(c);
        for _ in 0..=lag_samples {
            let g = v.mul(&hts);
            // Error reduction by this innovation: (c W_i) S (c W_i)ᵀ.
            let gs = g.mul(&s);
            variance -= (0..m).map(|j| gs[(0, j)] * g[(0, j)]).sum::<f64>();
            output_gain.push(g.row(0).to_vec());
            v = v.mul(&a_t);
        }
        Ok(Self {
            phi: d.phi.clone(),
            h: d.h.clone(),
            predictor_gain,
            predictor_loop,
            output_gain,
            rate_row: c.clone(),
            lag_samples,
            sample_rate_hz: filter.sensors.sample_rate_hz,
            model_rate_std_rad_s: variance.max(0.0).sqrt(),
        })
    }

    /// The lag, samples.
    pub fn lag_samples(&self) -> usize {
        self.lag_samples
    }

    /// The RMS error of the smoothed rate the model itself expects, rad/s.
    pub fn model_rate_std_rad_s(&self) -> f64 {
        self.model_rate_std_rad_s
    }

    /// The responses `(F_g, F_a)` at `freq_hz` from the inputs to the output sequence
    /// `ω̂_{k−L|k}` (module docs; the lag is not removed).
    pub fn paths(&self, freq_hz: f64) -> (C64, C64) {
        let n = self.rate_row.len();
        let m = self.h.rows();
        let w = C64::from_polar(1.0, -TAU * freq_hz / self.sample_rate_hz);
        // X = (I − Ā w)⁻¹ K_p: the rows H X and c X through the core's transfer.
        let mut work = vec![C64::new(0.0, 0.0); transfer_work_len(n, m)];
        let nan = C64::new(f64::NAN, f64::NAN);
        let mut row = |c: &[f64]| -> [C64; 2] {
            let mut out = [C64::new(0.0, 0.0); 2];
            if transfer(
                n,
                m,
                self.predictor_loop.as_slice(),
                self.predictor_gain.as_slice(),
                c,
                w,
                &mut work,
                &mut out[..m],
            )
            .is_err()
            {
                out = [nan; 2];
            }
            out
        };
        // Innovation response N = I − w H X (m × m); prior rate response p = w c X (1 × m).
        let mut nu = [[C64::new(0.0, 0.0); 2]; 2];
        for (r, nr) in nu.iter_mut().enumerate().take(m) {
            let hx = row(self.h.row(r));
            for j in 0..m {
                nr[j] = if r == j {
                    C64::new(1.0, 0.0)
                } else {
                    C64::new(0.0, 0.0)
                } - w * hx[j];
            }
        }
        let px = row(&self.rate_row);
        let prior: Vec<C64> = px.iter().map(|v| w * v).collect();
        // y = w^L p + Σ_i w^{L−i} (c W_i) N.
        let l = self.lag_samples;
        let mut out = [C64::new(0.0, 0.0); 2];
        for j in 0..m {
            let mut acc = prior[j] * w.powu(l as u32);
            let mut wp = C64::new(1.0, 0.0);
            for i in (0..=l).rev() {
                // wp = w^{L−i}
                let g: C64 = (0..m).map(|r| nu[r][j] * self.output_gain[i][r]).sum();
                acc += wp * g;
                wp *= w;
            }
            out[j] = acc;
        }
        (out[0], if m > 1 { out[1] } else { C64::new(0.0, 0.0) })
    }

    /// Smooths a record: gyro rates (rad/s) and, for a two-measurement model, the angular
    /// acceleration (rad/s²). `out[j]` is the rate at sample `j` from the samples up to
    /// `j + L` (fewer at the end of the record).
    pub fn run(
        &self,
        gyro_rad_s: &[f64],
        accel_rad_s2: Option<&[f64]>,
    ) -> Result<Vec<f64>, OptimalError> {
        let m = self.h.rows();
        let n_samples = gyro_rad_s.len();
        if m == 2 && accel_rad_s2.is_none_or(|a| a.len() != n_samples) {
            return Err(OptimalError::OutOfRange {
                parameter: "accel_rad_s2",
                value: accel_rad_s2.map_or(0.0, |a| a.len() as f64),
                allowed: format!("one sample per gyro sample ({n_samples})"),
            });
        }
        let n = self.rate_row.len();
        let z_at = |k: usize, j: usize| -> f64 {
            if j == 0 {
                gyro_rad_s[k]
            } else {
                accel_rad_s2.map_or(f64::NAN, |a| a[k])
            }
        };
        // Start at the predictor's DC state for the first finite sample: x = (I − Ā)⁻¹ K_p z.
        let first = (0..n_samples).find(|&k| (0..m).all(|j| z_at(k, j).is_finite()));
        let mut x = vec![0.0; n];
        if let Some(k0) = first {
            let z0 = Mat::from_vec(m, 1, (0..m).map(|j| z_at(k0, j)).collect());
            if let Some(x0) = Mat::identity(n)
                .sub(&self.predictor_loop)
                .solve(&self.predictor_gain.mul(&z0))
            {
                x = x0.col(0);
            }
        }
        let mut prior_rate = Vec::with_capacity(n_samples);
        let mut innovations = Vec::with_capacity(n_samples * m);
        let mut next = vec![0.0; n];
        for k in 0..n_samples {
            prior_rate.push(
                self.rate_row
                    .iter()
                    .zip(&x)
                    .map(|(c, v)| c * v)
                    .sum::<f64>(),
            );
            let mut nu = [0.0; 2];
            for (j, v) in nu.iter_mut().enumerate().take(m) {
                let z = z_at(k, j);
                if z.is_finite() {
                    *v = z - self
                        .h
                        .row(j)
                        .iter()
                        .zip(&x)
                        .map(|(h, x)| h * x)
                        .sum::<f64>();
                }
            }
            innovations.extend_from_slice(&nu[..m]);
            for (i, o) in next.iter_mut().enumerate() {
                let mut acc: f64 = self.phi.row(i).iter().zip(&x).map(|(a, b)| a * b).sum();
                for (j, v) in nu.iter().enumerate().take(m) {
                    acc += self.predictor_gain[(i, j)] * v;
                }
                *o = acc;
            }
            core::mem::swap(&mut x, &mut next);
        }
        let l = self.lag_samples;
        Ok((0..n_samples)
            .map(|j| {
                let mut v = prior_rate[j];
                for i in 0..=l.min(n_samples - 1 - j) {
                    let nu = &innovations[(j + i) * m..(j + i + 1) * m];
                    v += self.output_gain[i]
                        .iter()
                        .zip(nu)
                        .map(|(g, e)| g * e)
                        .sum::<f64>();
                }
                v
            })
            .collect())
    }
}

/// The running state of a [`FixedLagSmoother`] used as a [`RateFilter`]: the predictor's
/// state and the last `L + 1` prior rates and innovations.
#[derive(Clone, Debug, PartialEq)]
pub struct SmootherState {
    /// The predicted state `x̂_{k+1|k}` after the last sample.
    x: Vec<f64>,
    /// `c x̂_{j|j−1}` of the last `L + 1` samples, oldest at `head`.
    prior_rate: Vec<f64>,
    /// `ν_j` of the same samples, `M` per sample.
    innovations: Vec<f64>,
    /// The slot of the oldest sample.
    head: usize,
    /// Missing (non-finite) samples per measurement.
    missing: [u32; 2],
    /// Room for the next predicted state (no allocation per sample).
    next: Vec<f64>,
}

impl FixedLagSmoother {
    /// The state as if the measurements had been `z0` forever: the predictor's DC state and a
    /// history of `L + 1` samples at it, with no innovation.
    fn steady_state_at(&self, z0: &[f64]) -> SmootherState {
        let (n, m) = (self.rate_row.len(), self.h.rows());
        let z0 = Mat::from_vec(m, 1, z0.to_vec());
        let x = Mat::identity(n)
            .sub(&self.predictor_loop)
            .solve(&self.predictor_gain.mul(&z0))
            .map_or_else(|| vec![0.0; n], |x0| x0.col(0));
        let rate = dot(&self.rate_row, &x);
        SmootherState {
            x,
            prior_rate: vec![rate; self.lag_samples + 1],
            innovations: vec![0.0; (self.lag_samples + 1) * m],
            head: 0,
            missing: [0; 2],
            next: vec![0.0; n],
        }
    }

    /// One sample of the streaming smoother (module docs): returns `ω̂_{k−L|k}`.
    fn push(&self, s: &mut SmootherState, z: [f64; 2]) -> f64 {
        let m = self.h.rows();
        let slots = self.lag_samples + 1;
        let mut nu = [0.0; 2];
        for j in 0..m {
            if z[j].is_finite() {
                nu[j] = z[j] - dot(self.h.row(j), &s.x);
            } else {
                s.missing[j] = s.missing[j].saturating_add(1);
            }
        }
        // The newest sample takes the oldest slot; the oldest is then the one after it.
        let slot = s.head;
        s.prior_rate[slot] = dot(&self.rate_row, &s.x);
        s.innovations[slot * m..(slot + 1) * m].copy_from_slice(&nu[..m]);
        s.head = (slot + 1) % slots;
        for (i, o) in s.next.iter_mut().enumerate() {
            *o = dot(self.phi.row(i), &s.x)
                + (0..m)
                    .map(|j| self.predictor_gain[(i, j)] * nu[j])
                    .sum::<f64>();
        }
        core::mem::swap(&mut s.x, &mut s.next);
        // ω̂_{k−L|k} = c x̂_{k−L|k−L−1} + Σ_i (c W_i) ν_{k−L+i}, the oldest slot first.
        let oldest = s.head;
        let mut v = s.prior_rate[oldest];
        for (i, g) in self.output_gain.iter().enumerate() {
            let at = (oldest + i) % slots;
            v += dot(g, &s.innovations[at * m..(at + 1) * m]);
        }
        v
    }

    /// The response of input `j` with the lag, as the core's [`Response`]: the phase is the
    /// principal phase of the lag-free response `H e^{j2πfLT}` minus `2πfLT`, the group delay
    /// its central difference over `±10⁻⁶ fs`.
    fn response(&self, input: usize, freq_hz: f64) -> Response<f64> {
        let path = |f: f64| {
            let (g, a) = self.paths(f);
            if input == 0 { g } else { a }
        };
        let lag_s = self.lag_samples as f64 / self.sample_rate_hz;
        let phase =
            |f: f64| (path(f) * C64::from_polar(1.0, TAU * f * lag_s)).arg() - TAU * f * lag_s;
        let h = path(freq_hz);
        let phase_rad = phase(freq_hz);
        let df = 1e-6 * self.sample_rate_hz;
        let group_delay_s = -(phase(freq_hz + df) - phase(freq_hz - df)) / (TAU * 2.0 * df);
        Response {
            freq_hz,
            h,
            gain: h.norm(),
            phase_rad,
            phase_delay_s: if freq_hz == 0.0 {
                group_delay_s
            } else {
                -phase_rad / (TAU * freq_hz)
            },
            group_delay_s,
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn to_t<T: Real>(r: Response<f64>) -> Response<T> {
    Response {
        freq_hz: T::from_f64(r.freq_hz),
        h: Complex::new(T::from_f64(r.h.re), T::from_f64(r.h.im)),
        gain: T::from_f64(r.gain),
        phase_rad: T::from_f64(r.phase_rad),
        phase_delay_s: T::from_f64(r.phase_delay_s),
        group_delay_s: T::from_f64(r.group_delay_s),
    }
}

/// The smoother as a [`RateFilter`] for streams: at step `k` it returns the rate of sample
/// `k − L` ([`lag_samples`](RateFilter::lag_samples)); computed in `f64` whatever `T`. Unlike
/// [`FixedLagSmoother::run`] it does not shorten the lag at the end of a record (a stream has
/// no end): the last `L` samples' estimates come out only with `L` more inputs.
impl<T: Real> RateFilter<T> for FixedLagSmoother {
    type State = SmootherState;

    fn step(&self, state: &mut SmootherState, gyro_rad_s: T, accel_rad_s2: T) -> T {
        T::from_f64(self.push(state, [gyro_rad_s.to_f64(), accel_rad_s2.to_f64()]))
    }

    /// At the rate with zero acceleration, the `L` samples before the start at it too.
    fn start(&self, rate_rad_s: T) -> SmootherState {
        let z0 = [rate_rad_s.to_f64(), 0.0];
        self.steady_state_at(&z0[..self.h.rows()])
    }

    fn sample_rate_hz(&self) -> T {
        T::from_f64(self.sample_rate_hz)
    }

    fn uses_acceleration(&self) -> bool {
        self.h.rows() > 1
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        to_t(self.response(0, freq_hz.to_f64()))
    }

    fn accel_response(&self, freq_hz: T) -> Option<Response<T>> {
        (self.h.rows() > 1).then(|| to_t(self.response(1, freq_hz.to_f64())))
    }

    fn lag_samples(&self) -> usize {
        self.lag_samples
    }

    fn counts(&self, state: &SmootherState) -> Option<SampleCounts> {
        Some(SampleCounts {
            missing_gyro: state.missing[0],
            missing_accel: if self.h.rows() > 1 {
                state.missing[1]
            } else {
                0
            },
            rejected: 0,
        })
    }
}
