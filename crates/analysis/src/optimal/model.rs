//! The continuous model of one axis: the motion prior, the gyro and the accelerometer channel
//! with their bandwidths and noise, from a platform.
//!
//! # States
//!
//! `x = [motion | gyro bandwidth | accelerometer channel]`:
//!
//! * motion ([`MotionPrior`]): `[ω, α]` with `α′ = j` (random walk, jerk `j` white of one-sided
//!   density `N_j`) or `α′ = −α/τ + j` (Gauss–Markov); or a shaping filter whose output is the
//!   rate ([`RateSpectrum`], the reference motion M1), for the optimum;
//! * gyro: none for an ideal sampler, one state for a first-order bandwidth
//!   `x_g′ = ω_c (c_g ω + n_g − x_g)`, two for a second-order one (`[y, y′/ω_n]`); `n_g` is the
//!   gyro's white noise when it is `noise_filtered`, else it is white measurement noise added
//!   after the bandwidth, flat to Nyquist (`R_g = N_g² fs/2`, the default platform's gyro);
//! * accelerometer channel: the array's angular acceleration about the axis,
//!   `Σ_i w_i a_i` with `w_i` the least-squares weights: accelerometers that share a bandwidth
//!   model form one group with one (or two) states driven by `c α + n`, `c = Σ w_i s_i` the
//!   group's sensitivity to `α` (`s_i = (r_i × u_i)·e_axis`), `n` the filtered noise of
//!   density² `Σ w_i² N_i²` (so the channel's noise is coloured by the same bandwidth as its
//!   signal: for the CF-1 class, AR(1) samples with `φ = e^{−2π·100/800}`).
//!
//! Measurements: `z = [gyro, angular acceleration]` (or the gyro alone), `z = H x + v`, with
//! `R` the variance of the white parts (noise not filtered, and the quantization `q²/12`). A
//! channel without any white part gets a floor of `10⁻¹²` of its stationary noise variance so
//! that the Riccati solve (which needs `R` positive definite) applies; it changes no result
//! above the 12th digit.
//!
//! Noise intensities are two-sided: white noise of one-sided density `N` drives the model with
//! intensity `N²/2`.

use core::f64::consts::{PI, TAU};

use gyroaid_core::Axis;
use gyroaid_core::model_kalman::lti::{transfer, transfer_work_len};
use gyroaid_core::units::RAD_PER_DEG;
use num_complex::Complex64 as C64;

use super::OptimalError;
use super::mat::Mat;
use crate::platform::Platform;
use crate::rate_filter::platform_array;
use crate::sim::dynamics::Response;
use crate::stabilize::model::sensor_response;

/// The reference random motion M1 of the analysis: a body rate with a one-sided PSD of
/// 0.01 (°/s)²/Hz, shaped by a 2nd-order Butterworth high-pass at 0.5 Hz and a 4th-order
/// Butterworth low-pass at 20 Hz (0.447 °/s RMS).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RateSpectrum {
    /// Level of the flat part, (rad/s)²/Hz, one-sided.
    pub level_rad2_s2_per_hz: f64,
    /// Corner of the Butterworth high-pass, Hz.
    pub highpass_hz: f64,
    /// Order of the high-pass (0: none).
    pub highpass_order: usize,
    /// Corner of the Butterworth low-pass, Hz.
    pub lowpass_hz: f64,
    /// Order of the low-pass (at least 2, so that the rate has a finite angular acceleration).
    pub lowpass_order: usize,
}

/// One-sided density of the default jerk noise, rad/s³/√Hz (1579 °/s³/√Hz): the random walk of
/// `α` whose rate spectrum `N_j²/(2πf)⁴` meets M1's level at its 20 Hz upper corner
/// ([`RateSpectrum::matching_jerk_density`]).
pub const DEFAULT_JERK_DENSITY_RAD_S3_RT_HZ: f64 = 0.1 * (TAU * 20.0) * (TAU * 20.0) * RAD_PER_DEG;

impl RateSpectrum {
    /// M1 (type docs).
    pub fn m1() -> Self {
        Self {
            level_rad2_s2_per_hz: 0.01 * RAD_PER_DEG * RAD_PER_DEG,
            highpass_hz: 0.5,
            highpass_order: 2,
            lowpass_hz: 20.0,
            lowpass_order: 4,
        }
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), OptimalError> {
        let bad = |parameter: &'static str, value: f64, allowed: &str| {
            Err(OptimalError::OutOfRange {
                parameter,
                value,
                allowed: allowed.into(),
            })
        };
        if !(self.level_rad2_s2_per_hz.is_finite() && self.level_rad2_s2_per_hz > 0.0) {
            return bad("level_rad2_s2_per_hz", self.level_rad2_s2_per_hz, "> 0");
        }
        if !(self.lowpass_hz.is_finite() && self.lowpass_hz > 0.0) {
            return bad("lowpass_hz", self.lowpass_hz, "> 0 Hz");
        }
        if !(2..=8).contains(&self.lowpass_order) {
            return bad("lowpass_order", self.lowpass_order as f64, "2 … 8");
        }
        if self.highpass_order > 8 {
            return bad("highpass_order", self.highpass_order as f64, "0 … 8");
        }
        if self.highpass_order > 0
            && !(self.highpass_hz.is_finite()
                && self.highpass_hz > 0.0
                && self.highpass_hz < self.lowpass_hz)
        {
            return bad("highpass_hz", self.highpass_hz, "0 < f < lowpass_hz");
        }
        Ok(())
    }

    /// The shaping filter's response at `f`: `√S₀ · HP(j2πf) · LP(j2πf)` per unit-density input.
    fn shape(&self, f: f64) -> C64 {
        let s = C64::new(0.0, TAU * f);
        let mut h = C64::new(1.0, 0.0);
        for zeta in butterworth_dampings(self.lowpass_order) {
            let w = TAU * self.lowpass_hz;
            h *= match zeta {
                Some(z) => w * w / (s * s + 2.0 * z * w * s + w * w),
                None => w / (s + w),
            };
        }
        if self.highpass_order > 0 {
            for zeta in butterworth_dampings(self.highpass_order) {
                let w = TAU * self.highpass_hz;
                h *= match zeta {
                    Some(z) => s * s / (s * s + 2.0 * z * w * s + w * w),
                    None => s / (s + w),
                };
            }
        }
        h
    }

    /// One-sided PSD of the rate at `f`, (rad/s)²/Hz.
    pub fn psd(&self, f: f64) -> f64 {
        self.level_rad2_s2_per_hz * self.shape(f).norm_sqr()
    }

    /// RMS of the rate, rad/s (the PSD integrated to `100 ×` the low-pass corner).
    pub fn rms_rad_s(&self) -> f64 {
        let (lo, hi) = (1e-6 * self.lowpass_hz, 100.0 * self.lowpass_hz);
        super::metrics::integrate_log(lo, hi, 20_000, |f| self.psd(f)).sqrt()
    }

    /// The jerk density whose random-walk rate spectrum `N_j²/(2πf)⁴` meets this spectrum's
    /// level at its low-pass corner: `N_j = √S₀ (2π f_lp)²`, rad/s³/√Hz. Below the corner the
    /// prior then lies above the motion (the filter follows it), above it the prior falls as
    /// fast as a 2nd-order low-pass would.
    pub fn matching_jerk_density(&self) -> f64 {
        let w = TAU * self.lowpass_hz;
        self.level_rad2_s2_per_hz.sqrt() * w * w
    }

    /// A PSD table for the simulator's random motion (`sim::motion::Waveform::Random`), log-
    /// spaced from `1e-3 ×` the high-pass corner (or 1e-3 Hz) to just below Nyquist, with
    /// `points` points (log-log interpolation between them is accurate to 1e-4 at 400 points).
    pub fn psd_table(&self, sample_rate_hz: f64, points: usize) -> Vec<(f64, f64)> {
        let lo = if self.highpass_order > 0 {
            1e-3 * self.highpass_hz
        } else {
            1e-3
        };
        let hi = 0.499 * sample_rate_hz;
        let points = points.max(2);
        (0..points)
            .map(|i| {
                let f = lo * (hi / lo).powf(i as f64 / (points - 1) as f64);
                (f, self.psd(f))
            })
            .collect()
    }

    /// The shaping filter as a cascade of balanced sections `(A, B, C_ω, C_α)` driven by white
    /// noise of one-sided density `√S₀`: high-pass sections first, then the low-pass, whose
    /// last section's states are `[ω, ω′/ω_lp]`, so `α = ω_lp · x_last`.
    fn realization(&self) -> (Mat, Vec<f64>, Vec<f64>, Vec<f64>) {
        // Each section maps input u to output y; sections are chained y → next u.
        struct Section {
            a: Mat,
            b: Vec<f64>,
            // y = c x + d u
            c: Vec<f64>,
            d: f64,
        }
        let mut sections = Vec::new();
        let lp = |zeta: Option<f64>, w: f64| match zeta {
            Some(z) => Section {
                a: Mat::from_vec(2, 2, vec![0.0, w, -w, -2.0 * z * w]),
                b: vec![0.0, w],
                c: vec![1.0, 0.0],
                d: 0.0,
            },
            None => Section {
                a: Mat::from_vec(1, 1, vec![-w]),
                b: vec![w],
                c: vec![1.0],
                d: 0.0,
            },
        };
        if self.highpass_order > 0 {
            let w = TAU * self.highpass_hz;
            for zeta in butterworth_dampings(self.highpass_order) {
                // HP = 1 − LP-part: y = u − p − 2ζ q for the 2nd order, u − p for the 1st.
                let mut s = lp(zeta, w);
                s.c = match zeta {
                    Some(z) => vec![-1.0, -2.0 * z],
                    None => vec![-1.0],
                };
                s.d = 1.0;
                sections.push(s);
            }
        }
        let w = TAU * self.lowpass_hz;
        for zeta in butterworth_dampings(self.lowpass_order) {
            sections.push(lp(zeta, w));
        }
        let n: usize = sections.iter().map(|s| s.b.len()).sum();
        let mut a = Mat::zeros(n, n);
        let mut b = vec![0.0; n];
        // The input of section k, as (row over states, coefficient on the white input).
        let mut u_row = vec![0.0; n];
        let mut u_d = 1.0;
        let mut off = 0;
        let mut last = (0, 0);
        for s in &sections {
            let k = s.b.len();
            a.set_block(off, off, &s.a);
            for i in 0..k {
                for j in 0..n {
                    a[(off + i, j)] += s.b[i] * u_row[j];
                }
                b[off + i] += s.b[i] * u_d;
            }
            let mut y_row = vec![0.0; n];
            for j in 0..n {
                y_row[j] = s.d * u_row[j];
            }
            for i in 0..k {
                y_row[off + i] += s.c[i];
            }
            u_row = y_row;
            u_d *= s.d;
            last = (off, k);
            off += k;
        }
        let scale = self.level_rad2_s2_per_hz.sqrt();
        let b: Vec<f64> = b.iter().map(|v| v * scale).collect();
        let c_rate = u_row;
        let mut c_accel = vec![0.0; n];
        // The last low-pass section: a 2nd-order one has y′ = ω x₁; a 1st-order one
        // (odd order) would need the input, which a 2nd-order section before it provides.
        if last.1 == 2 {
            c_accel[last.0 + 1] = w;
        } else {
            // y′ = w (u − y) with u the previous section's output.
            let prev: Vec<f64> = (0..n).map(|j| a[(last.0, j)] / w).collect();
            for j in 0..n {
                c_accel[j] = w * prev[j];
            }
            c_accel[last.0] = a[(last.0, last.0)];
        }
        (a, b, c_rate, c_accel)
    }
}

/// Damping ratios of the sections of an `order`-th Butterworth filter (`None`: the real pole of
/// an odd order).
fn butterworth_dampings(order: usize) -> Vec<Option<f64>> {
    let mut out: Vec<Option<f64>> = (1..=order / 2)
        .map(|k| Some((PI * (2 * k - 1) as f64 / (2 * order) as f64).sin()))
        .collect();
    if order % 2 == 1 {
        out.push(None);
    }
    out
}

/// The model's prior on the platform's motion about the axis.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum MotionPrior {
    /// `α′ = j`: the angular acceleration a random walk driven by jerk noise.
    RandomWalk {
        /// One-sided density of the jerk, rad/s³/√Hz.
        jerk_density_rad_s3_rt_hz: f64,
    },
    /// `α′ = −α/τ + j`: the angular acceleration a first-order Gauss–Markov process.
    GaussMarkov {
        /// One-sided density of the driving jerk, rad/s³/√Hz.
        jerk_density_rad_s3_rt_hz: f64,
        /// Correlation time `τ`, s.
        correlation_time_s: f64,
    },
    /// The rate is the given spectrum (a shaping filter; for the optimum).
    Spectrum(RateSpectrum),
}

impl Default for MotionPrior {
    fn default() -> Self {
        MotionPrior::RandomWalk {
            jerk_density_rad_s3_rt_hz: DEFAULT_JERK_DENSITY_RAD_S3_RT_HZ,
        }
    }
}

impl MotionPrior {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), OptimalError> {
        let jerk = |v: f64| {
            if v.is_finite() && v > 0.0 && v < 1e12 {
                Ok(())
            } else {
                Err(OptimalError::OutOfRange {
                    parameter: "jerk_density_rad_s3_rt_hz",
                    value: v,
                    allowed: "0 < N_j < 1e12 rad/s³/√Hz".into(),
                })
            }
        };
        match *self {
            MotionPrior::RandomWalk {
                jerk_density_rad_s3_rt_hz,
            } => jerk(jerk_density_rad_s3_rt_hz),
            MotionPrior::GaussMarkov {
                jerk_density_rad_s3_rt_hz,
                correlation_time_s,
            } => {
                jerk(jerk_density_rad_s3_rt_hz)?;
                if correlation_time_s.is_finite() && correlation_time_s > 0.0 {
                    Ok(())
                } else {
                    Err(OptimalError::OutOfRange {
                        parameter: "correlation_time_s",
                        value: correlation_time_s,
                        allowed: "> 0 s".into(),
                    })
                }
            }
            MotionPrior::Spectrum(s) => s.validate(),
        }
    }

    /// `(A, B, C_ω, C_α)` of the motion block, `B` scaled to unit-density white input.
    fn realization(&self) -> (Mat, Vec<f64>, Vec<f64>, Vec<f64>) {
        match *self {
            MotionPrior::RandomWalk {
                jerk_density_rad_s3_rt_hz,
            } => (
                Mat::from_vec(2, 2, vec![0.0, 1.0, 0.0, 0.0]),
                vec![0.0, jerk_density_rad_s3_rt_hz],
                vec![1.0, 0.0],
                vec![0.0, 1.0],
            ),
            MotionPrior::GaussMarkov {
                jerk_density_rad_s3_rt_hz,
                correlation_time_s,
            } => (
                Mat::from_vec(2, 2, vec![0.0, 1.0, 0.0, -1.0 / correlation_time_s]),
                vec![0.0, jerk_density_rad_s3_rt_hz],
                vec![1.0, 0.0],
                vec![0.0, 1.0],
            ),
            MotionPrior::Spectrum(s) => s.realization(),
        }
    }
}

/// One group of accelerometers sharing a bandwidth model, in the axis's channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelGroup {
    /// The shared bandwidth model.
    pub response: Response,
    /// Sensitivity of the group's share of the channel to `α` (1 for a consistent array with
    /// one group), rad/s² per rad/s².
    pub gain: f64,
    /// One-sided density² of the noise inside the bandwidth, (rad/s²)²/Hz.
    pub filtered_noise_psd: f64,
}

/// The sensors of one axis as the model sees them (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct AxisSensors {
    /// The axis.
    pub axis: Axis,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// The gyro's bandwidth model.
    pub gyro_response: Response,
    /// The gyro's gain `1 + scale-factor error`.
    pub gyro_gain: f64,
    /// One-sided density² of gyro noise inside the bandwidth, (rad/s)²/Hz.
    pub gyro_filtered_noise_psd: f64,
    /// Variance of the gyro's white measurement noise per sample, (rad/s)².
    pub gyro_white_variance: f64,
    /// The accelerometer channel's groups (empty: a gyro-only model).
    pub accel_groups: Vec<AccelGroup>,
    /// Sensitivity of the ideal (no bandwidth) accelerometers' share to `α`.
    pub accel_ideal_gain: f64,
    /// Variance of the channel's white measurement noise per sample, (rad/s²)².
    pub accel_white_variance: f64,
}

impl AxisSensors {
    /// The sensors of `axis` on `platform`; `with_accelerometers = false` (or a platform without
    /// accelerometers) gives the gyro-only model.
    pub fn from_platform(
        platform: &Platform,
        axis: Axis,
        with_accelerometers: bool,
    ) -> Result<Self, OptimalError> {
        let fs = platform.sample_rate_hz;
        let gyro = platform.gyro_on(axis).ok_or(OptimalError::NoGyro(axis))?;
        let n2 = gyro.noise_density_rad_s_rt_hz * gyro.noise_density_rad_s_rt_hz;
        let filtered = gyro.noise_filtered && gyro.response != Response::Ideal;
        let lsb = gyro.quantization_rad_s;
        let mut s = Self {
            axis,
            sample_rate_hz: fs,
            gyro_response: gyro.response,
            gyro_gain: 1.0 + gyro.scale_factor_error,
            gyro_filtered_noise_psd: if filtered { n2 } else { 0.0 },
            gyro_white_variance: if filtered { 0.0 } else { n2 * 0.5 * fs } + lsb * lsb / 12.0,
            accel_groups: Vec::new(),
            accel_ideal_gain: 0.0,
            accel_white_variance: 0.0,
        };
        if !with_accelerometers || platform.accelerometers.is_empty() {
            return Ok(s);
        }
        let array = platform_array(platform).map_err(OptimalError::Filter)?;
        let n = platform.accelerometers.len();
        for (i, a) in platform.accelerometers.iter().enumerate() {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            let sol = array
                .solve(&e, [0.0; 3])
                .map_err(|source| OptimalError::Core {
                    context: "accelerometer array".into(),
                    source,
                })?;
            let w = sol.angular_accel_rad_s2[axis.index()];
            if w == 0.0 {
                continue;
            }
            let u = a.sensing_axis();
            let r = a.position_m;
            let rxu = [
                r[1] * u[2] - r[2] * u[1],
                r[2] * u[0] - r[0] * u[2],
                r[0] * u[1] - r[1] * u[0],
            ];
            let gain = w * rxu[axis.index()] * (1.0 + a.scale_factor_error);
            let nd2 = w * w * a.noise_density_m_s2_rt_hz * a.noise_density_m_s2_rt_hz;
            let q = w * a.quantization_m_s2;
            s.accel_white_variance += q * q / 12.0;
            let filtered = a.noise_filtered && a.response != Response::Ideal;
            if !filtered {
                s.accel_white_variance += nd2 * 0.5 * fs;
            }
            if a.response == Response::Ideal {
                s.accel_ideal_gain += gain;
                continue;
            }
            match s.accel_groups.iter_mut().find(|g| g.response == a.response) {
                Some(g) => {
                    g.gain += gain;
                    if filtered {
                        g.filtered_noise_psd += nd2;
                    }
                }
                None => s.accel_groups.push(AccelGroup {
                    response: a.response,
                    gain,
                    filtered_noise_psd: if filtered { nd2 } else { 0.0 },
                }),
            }
        }
        Ok(s)
    }

    /// Whether the model has the accelerometer channel.
    pub fn has_accel(&self) -> bool {
        !self.accel_groups.is_empty() || self.accel_ideal_gain != 0.0
    }

    /// Continuous response from the true rate to the gyro samples at `f` (unitless).
    pub fn gyro_response_at(&self, f: f64) -> C64 {
        sensor_response(&self.gyro_response, C64::new(0.0, TAU * f)) * self.gyro_gain
    }

    /// Continuous response from the true angular acceleration to the channel at `f` (1 for
    /// ideal accelerometers in a consistent array).
    pub fn accel_response_at(&self, f: f64) -> C64 {
        let s = C64::new(0.0, TAU * f);
        self.accel_groups
            .iter()
            .map(|g| sensor_response(&g.response, s) * g.gain)
            .sum::<C64>()
            + self.accel_ideal_gain
    }

    /// The same sensors with every bandwidth multiplied: the gyro's by `gyro_scale`, the
    /// accelerometers' by `accel_scale` (mis-stated bandwidths).
    pub fn with_bandwidth_scale(&self, gyro_scale: f64, accel_scale: f64) -> Self {
        let scale = |r: Response, k: f64| match r {
            Response::Ideal => Response::Ideal,
            Response::FirstOrder { bandwidth_hz } => Response::FirstOrder {
                bandwidth_hz: bandwidth_hz * k,
            },
            Response::SecondOrder {
                bandwidth_hz,
                damping,
            } => Response::SecondOrder {
                bandwidth_hz: bandwidth_hz * k,
                damping,
            },
        };
        let mut s = self.clone();
        s.gyro_response = scale(s.gyro_response, gyro_scale);
        for g in &mut s.accel_groups {
            g.response = scale(g.response, accel_scale);
        }
        s
    }

    /// The same sensors with the accelerometer channel's noise multiplied by `factor` (in
    /// density; variances by `factor²`).
    pub fn with_accel_noise_scale(&self, factor: f64) -> Self {
        let mut s = self.clone();
        let f2 = factor * factor;
        s.accel_white_variance *= f2;
        for g in &mut s.accel_groups {
            g.filtered_noise_psd *= f2;
        }
        s
    }

    /// The sampled noise of both channels (for their PSDs).
    pub fn noise_model(&self) -> NoiseModel {
        let t = 1.0 / self.sample_rate_hz;
        let mut blocks = Vec::new();
        let mut push = |r: &Response, psd: f64, channel: usize| {
            if psd <= 0.0 || *r == Response::Ideal {
                return;
            }
            let (a, b, c) = response_block(r);
            let n = b.len();
            let mut w = Mat::zeros(n, n);
            for i in 0..n {
                for j in 0..n {
                    w[(i, j)] = 0.5 * psd * b[i] * b[j];
                }
            }
            let (phi, q) = super::discrete::van_loan(&a, &w, t);
            blocks.push(NoiseBlock {
                phi,
                factor: psd_factor(&q),
                c,
                channel,
            });
        };
        push(&self.gyro_response, self.gyro_filtered_noise_psd, 0);
        for g in &self.accel_groups {
            push(&g.response, g.filtered_noise_psd, 1);
        }
        NoiseModel {
            sample_period_s: t,
            white_variance: [self.gyro_white_variance, self.accel_white_variance],
            blocks,
        }
    }
}

/// One coloured noise source sampled exactly: `x_{k+1} = Φ x_k + w_k`, `E[w wᵀ] = Q = L Lᵀ`.
#[derive(Clone, Debug, PartialEq)]
struct NoiseBlock {
    phi: Mat,
    /// Columns `l_k` with `Q = Σ l_k l_kᵀ`.
    factor: Vec<Vec<f64>>,
    c: Vec<f64>,
    channel: usize,
}

/// The sampled measurement noise of an axis's channels.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseModel {
    sample_period_s: f64,
    white_variance: [f64; 2],
    blocks: Vec<NoiseBlock>,
}

impl NoiseModel {
    /// One-sided PSDs of the sampled noise of the gyro and of the accelerometer channel at `f`,
    /// `((rad/s)²/Hz, (rad/s²)²/Hz)`: `2T (C (zI − Φ)⁻¹ Q (zI − Φ)⁻ᴴ Cᵀ + R)`, the coloured
    /// part sampled exactly (aliases included), `z = e^{j2πfT}`.
    pub fn psd(&self, f: f64) -> (f64, f64) {
        let t = self.sample_period_s;
        let mut out = [
            2.0 * t * self.white_variance[0],
            2.0 * t * self.white_variance[1],
        ];
        let w = C64::from_polar(1.0, -TAU * f * t);
        for b in &self.blocks {
            let n = b.c.len();
            let mut work = vec![C64::new(0.0, 0.0); transfer_work_len(n, 1)];
            // |C (zI − Φ)⁻¹ l|² = |C (I − Φ w)⁻¹ l|² since |z⁻¹| = 1.
            let mut v = 0.0;
            for l in &b.factor {
                let mut h = [C64::new(0.0, 0.0)];
                if transfer(n, 1, b.phi.as_slice(), l, &b.c, w, &mut work, &mut h).is_ok() {
                    v += h[0].norm_sqr();
                }
            }
            out[b.channel] += 2.0 * t * v;
        }
        (out[0], out[1])
    }
}

/// Columns `l_k` with `Σ l_k l_kᵀ = q` for a symmetric positive semi-definite `q` (Cholesky,
/// skipping zero pivots).
fn psd_factor(q: &Mat) -> Vec<Vec<f64>> {
    let n = q.rows();
    let mut l = Mat::zeros(n, n);
    let scale = q.max_abs();
    for j in 0..n {
        let mut d = q[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if d <= 1e-15 * scale {
            continue;
        }
        let s = d.sqrt();
        l[(j, j)] = s;
        for i in j + 1..n {
            let mut v = q[(i, j)];
            for k in 0..j {
                v -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = v / s;
        }
    }
    (0..n)
        .map(|j| l.col(j))
        .filter(|c| c.iter().any(|v| *v != 0.0))
        .collect()
}

/// `(A, B, C)` of a unit-DC-gain bandwidth model: first order `x′ = ω_c (u − x)`, second order
/// `[y, y′/ω_n]`.
fn response_block(r: &Response) -> (Mat, Vec<f64>, Vec<f64>) {
    match *r {
        Response::Ideal => (Mat::zeros(0, 0), Vec::new(), Vec::new()),
        Response::FirstOrder { bandwidth_hz } => {
            let w = TAU * bandwidth_hz;
            (Mat::from_vec(1, 1, vec![-w]), vec![w], vec![1.0])
        }
        Response::SecondOrder {
            bandwidth_hz,
            damping,
        } => {
            let w = Response::natural_rad_s(bandwidth_hz, damping);
            (
                Mat::from_vec(2, 2, vec![0.0, w, -w, -2.0 * damping * w]),
                vec![0.0, w],
                vec![1.0, 0.0],
            )
        }
    }
}

/// The continuous model of one axis (module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct ContinuousModel {
    /// `A`.
    pub a: Mat,
    /// `W = G Q_c Gᵀ`, the two-sided intensity of the process noise.
    pub w: Mat,
    /// `H`, one row per measurement (gyro first).
    pub h: Mat,
    /// `R`, covariance of the white measurement noise per sample.
    pub r: Mat,
    /// The rate as a row over the states.
    pub rate_row: Vec<f64>,
    /// A short name for every state.
    pub labels: Vec<String>,
    /// Sample period, s.
    pub sample_period_s: f64,
}

impl ContinuousModel {
    /// The model of `sensors` under `prior`.
    pub fn new(sensors: &AxisSensors, prior: &MotionPrior) -> Result<Self, OptimalError> {
        prior.validate()?;
        let (am, bm, c_rate, c_accel) = prior.realization();
        let nm = am.rows();
        let (ag, bg, cg) = response_block(&sensors.gyro_response);
        let ng = bg.len();
        let groups: Vec<(Mat, Vec<f64>, Vec<f64>, &AccelGroup)> = sensors
            .accel_groups
            .iter()
            .map(|g| {
                let (a, b, c) = response_block(&g.response);
                (a, b, c, g)
            })
            .collect();
        let na: usize = groups.iter().map(|g| g.1.len()).sum();
        let n = nm + ng + na;
        let with_accel = sensors.has_accel();
        let m = if with_accel { 2 } else { 1 };
        // Noise inputs: motion, gyro (filtered), one per accelerometer group.
        let inputs = 2 + groups.len();
        let mut a = Mat::zeros(n, n);
        let mut g = Mat::zeros(n, inputs);
        let mut h = Mat::zeros(m, n);
        let mut labels = Vec::with_capacity(n);
        a.set_block(0, 0, &am);
        for i in 0..nm {
            g[(i, 0)] = bm[i];
        }
        let motion_labels: Vec<String> = match prior {
            MotionPrior::Spectrum(_) => (0..nm).map(|i| format!("motion{i}")).collect(),
            _ => vec!["rate".into(), "accel".into()],
        };
        labels.extend(motion_labels);
        // Gyro: x′ = A_g x + B_g (c_g ω + n_g), z_g = C_g x (+ white).
        a.set_block(nm, nm, &ag);
        let gyro_noise = sensors.gyro_filtered_noise_psd.sqrt();
        for i in 0..ng {
            for j in 0..nm {
                a[(nm + i, j)] += bg[i] * sensors.gyro_gain * c_rate[j];
            }
            g[(nm + i, 1)] = bg[i] * gyro_noise;
            labels.push(format!("gyro{i}"));
        }
        if ng == 0 {
            for j in 0..nm {
                h[(0, j)] = sensors.gyro_gain * c_rate[j];
            }
        } else {
            for i in 0..ng {
                h[(0, nm + i)] = cg[i];
            }
        }
        let mut off = nm + ng;
        for (k, (ab, bb, cb, grp)) in groups.iter().enumerate() {
            let nb = bb.len();
            a.set_block(off, off, ab);
            let noise = grp.filtered_noise_psd.sqrt();
            for i in 0..nb {
                for j in 0..nm {
                    a[(off + i, j)] += bb[i] * grp.gain * c_accel[j];
                }
                g[(off + i, 2 + k)] = bb[i] * noise;
                h[(1, off + i)] = cb[i];
                labels.push(format!("accel{k}.{i}"));
            }
            off += nb;
        }
        if with_accel && sensors.accel_ideal_gain != 0.0 {
            for j in 0..nm {
                h[(1, j)] += sensors.accel_ideal_gain * c_accel[j];
            }
        }
        // W = G (I/2) Gᵀ: unit one-sided densities, two-sided intensity ½.
        let w = g.mul(&g.t()).scale(0.5);
        let t = 1.0 / sensors.sample_rate_hz;
        let mut r = Mat::zeros(m, m);
        r[(0, 0)] = sensors.gyro_white_variance;
        if with_accel {
            r[(1, 1)] = sensors.accel_white_variance;
        }
        let model = Self {
            a,
            w,
            h,
            r,
            rate_row: c_rate
                .iter()
                .copied()
                .chain(core::iter::repeat_n(0.0, n - nm))
                .collect(),
            labels,
            sample_period_s: t,
        };
        Ok(model.with_measurement_floor(sensors))
    }

    /// Gives every measurement without white noise the floor of the module docs: `10⁻¹²` of the
    /// channel's stationary noise variance (`N² B_n` of each coloured part, `B_n` its noise
    /// bandwidth), or `10⁻²⁴` in SI units for a noiseless channel.
    fn with_measurement_floor(mut self, sensors: &AxisSensors) -> Self {
        let coloured = |r: &Response, psd: f64| psd * r.noise_bandwidth_hz().unwrap_or(0.0);
        let mut noise = [
            coloured(&sensors.gyro_response, sensors.gyro_filtered_noise_psd),
            0.0,
        ];
        for g in &sensors.accel_groups {
            noise[1] += coloured(&g.response, g.filtered_noise_psd) * 1.0;
        }
        for j in 0..self.h.rows() {
            if self.r[(j, j)] <= 0.0 {
                self.r[(j, j)] = if noise[j] > 0.0 {
                    1e-12 * noise[j]
                } else {
                    1e-24
                };
            }
        }
        self
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.a.rows()
    }

    /// Number of measurements (1: gyro only; 2: gyro and angular acceleration).
    pub fn measurements(&self) -> usize {
        self.h.rows()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn m1_rms_is_0_447_deg_s() {
        let s = RateSpectrum::m1();
        let rms_deg_s = s.rms_rad_s() / RAD_PER_DEG;
        assert!((rms_deg_s - 0.4469).abs() < 5e-4, "{rms_deg_s}");
    }

    #[test]
    fn m1_realization_reproduces_the_spectrum() {
        // |C_ω (sI − A)⁻¹ B|² = S(f) and C_α = C_ω A (α = ω′), at a few frequencies.
        let s = RateSpectrum::m1();
        let (a, b, c_rate, c_accel) = s.realization();
        let n = b.len();
        let ca = Mat::from_vec(1, n, c_rate.clone()).mul(&a);
        for j in 0..n {
            assert!((ca[(0, j)] - c_accel[j]).abs() < 1e-9 * ca.max_abs(), "{j}");
        }
        let cb: f64 = c_rate.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!(cb.abs() < 1e-12);
        for f in [0.1, 0.5, 3.0, 20.0, 60.0] {
            // C (sI − A)⁻¹ B = s⁻¹ · C (I − A s⁻¹)⁻¹ B.
            let inv_s = C64::new(1.0, 0.0) / C64::new(0.0, TAU * f);
            let mut work = vec![C64::new(0.0, 0.0); transfer_work_len(n, 1)];
            let mut h = [C64::new(0.0, 0.0)];
            transfer(n, 1, a.as_slice(), &b, &c_rate, inv_s, &mut work, &mut h).unwrap();
            let h = h[0] * inv_s;
            let want = s.psd(f);
            assert!(
                (h.norm_sqr() - want).abs() < 1e-9 * want,
                "{f}: {} {want}",
                h.norm_sqr()
            );
        }
    }
}
