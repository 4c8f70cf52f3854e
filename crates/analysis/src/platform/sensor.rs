//! The validated sensor models of a platform, in SI units: the rate gyro, the linear
//! accelerometer, and the analog bandwidth model both share.
//!
//! A sensor's bandwidth is a continuous low-pass of unit DC gain ([`Response`]):
//!
//! * first order, `H(s) = ω_c / (s + ω_c)`, `ω_c = 2π f_c`, `f_c` the −3 dB frequency;
//! * second order, `H(s) = ω_n² / (s² + 2ζω_n s + ω_n²)`, with `ω_n` chosen so that the −3 dB
//!   frequency is the given bandwidth: `ω_3dB = ω_n √(1 − 2ζ² + √((1 − 2ζ²)² + 1))`
//!   (`ω_n = ω_3dB` for the Butterworth damping `ζ = 1/√2`).
//!
//! The simulator discretizes this model exactly (`sim::dynamics`); the analysis evaluates it
//! analytically.

use core::f64::consts::PI;

use gyroaid_core::Axis;
use gyroaid_core::units::{MILLI, RAD_PER_DEG, STANDARD_GRAVITY_M_S2};

use crate::vec3::{cross, dot};

/// The bandwidth model of a sensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Response {
    /// No dynamics: the sensor samples its input directly.
    Ideal,
    /// First-order low-pass with −3 dB frequency `bandwidth_hz`.
    FirstOrder {
        /// −3 dB frequency, Hz.
        bandwidth_hz: f64,
    },
    /// Second-order low-pass with −3 dB frequency `bandwidth_hz` and damping ratio `damping`.
    SecondOrder {
        /// −3 dB frequency, Hz.
        bandwidth_hz: f64,
        /// Damping ratio ζ (1/√2 is Butterworth).
        damping: f64,
    },
}

impl Response {
    /// The −3 dB frequency, Hz (`None` for [`Response::Ideal`]).
    pub fn bandwidth_hz(&self) -> Option<f64> {
        match *self {
            Response::Ideal => None,
            Response::FirstOrder { bandwidth_hz } | Response::SecondOrder { bandwidth_hz, .. } => {
                Some(bandwidth_hz)
            }
        }
    }

    /// Natural frequency `ω_n`, rad/s, of the second-order model with the given −3 dB point.
    fn natural_rad_s(bandwidth_hz: f64, damping: f64) -> f64 {
        let a = 1.0 - 2.0 * damping * damping;
        2.0 * PI * bandwidth_hz / (a + (a * a + 1.0).sqrt()).sqrt()
    }

    /// The continuous response `H(j2πf)` at `frequency_hz` and its continuous phase, rad
    /// (0 at DC, falling to −π/2 or −π): the model the simulator integrates, for analytic
    /// delays and responses elsewhere.
    pub fn complex_response(&self, frequency_hz: f64) -> (num_complex::Complex64, f64) {
        let w = 2.0 * PI * frequency_hz;
        let s = num_complex::Complex64::new(0.0, w);
        match *self {
            Response::Ideal => (num_complex::Complex64::new(1.0, 0.0), 0.0),
            Response::FirstOrder { bandwidth_hz } => (
                1.0 / (1.0 + s / (2.0 * PI * bandwidth_hz)),
                -(frequency_hz / bandwidth_hz).atan(),
            ),
            Response::SecondOrder {
                bandwidth_hz,
                damping,
            } => {
                let wn = Self::natural_rad_s(bandwidth_hz, damping);
                (
                    wn * wn / (s * s + 2.0 * damping * wn * s + wn * wn),
                    -(2.0 * damping * wn * w).atan2(wn * wn - w * w),
                )
            }
        }
    }

    /// Magnitude of the continuous response `|H(j2πf)|` at `frequency_hz`.
    pub fn gain(&self, frequency_hz: f64) -> f64 {
        let w = 2.0 * PI * frequency_hz;
        match *self {
            Response::Ideal => 1.0,
            Response::FirstOrder { bandwidth_hz } => {
                let r = frequency_hz / bandwidth_hz;
                1.0 / (1.0 + r * r).sqrt()
            }
            Response::SecondOrder {
                bandwidth_hz,
                damping,
            } => {
                let wn = Self::natural_rad_s(bandwidth_hz, damping);
                let re = wn * wn - w * w;
                let im = 2.0 * damping * wn * w;
                wn * wn / (re * re + im * im).sqrt()
            }
        }
    }

    /// One-sided noise-equivalent bandwidth `∫₀^∞ |H(j2πf)|² df`, Hz: `π f_c / 2` for first
    /// order, `ω_n / (8ζ)` for second order, `None` for [`Response::Ideal`] (the sampler's
    /// Nyquist band applies).
    pub fn noise_bandwidth_hz(&self) -> Option<f64> {
        match *self {
            Response::Ideal => None,
            Response::FirstOrder { bandwidth_hz } => Some(0.5 * PI * bandwidth_hz),
            Response::SecondOrder {
                bandwidth_hz,
                damping,
            } => Some(Self::natural_rad_s(bandwidth_hz, damping) / (8.0 * damping)),
        }
    }

    /// The continuous state-space model `(A, B)` (row-major, `n × n` and `n`), `C = [1, 0]`.
    pub(crate) fn state_space(&self) -> (usize, [[f64; 2]; 2], [f64; 2]) {
        match *self {
            Response::Ideal => (0, [[0.0; 2]; 2], [0.0; 2]),
            Response::FirstOrder { bandwidth_hz } => {
                let wc = 2.0 * PI * bandwidth_hz;
                (1, [[-wc, 0.0], [0.0, 0.0]], [wc, 0.0])
            }
            Response::SecondOrder {
                bandwidth_hz,
                damping,
            } => {
                let wn = Self::natural_rad_s(bandwidth_hz, damping);
                (
                    2,
                    [[0.0, 1.0], [-wn * wn, -2.0 * damping * wn]],
                    [0.0, wn * wn],
                )
            }
        }
    }
}

/// A channel unit of a log column, with its factor to SI.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnUnit {
    /// Degrees per second.
    DegPerS,
    /// Radians per second.
    RadPerS,
    /// Metres per second squared.
    MPerS2,
    /// Standard gravity.
    G,
    /// Milli-g.
    MilliG,
}

impl ColumnUnit {
    /// The unit as written in a header bracket (`deg/s`, `m/s^2`, …).
    pub fn symbol(self) -> &'static str {
        match self {
            ColumnUnit::DegPerS => "deg/s",
            ColumnUnit::RadPerS => "rad/s",
            ColumnUnit::MPerS2 => "m/s^2",
            ColumnUnit::G => "g",
            ColumnUnit::MilliG => "mg",
        }
    }

    /// Factor from this unit to SI (`value_si = value · factor`).
    pub fn to_si(self) -> f64 {
        match self {
            ColumnUnit::DegPerS => RAD_PER_DEG,
            ColumnUnit::RadPerS | ColumnUnit::MPerS2 => 1.0,
            ColumnUnit::G => STANDARD_GRAVITY_M_S2,
            ColumnUnit::MilliG => STANDARD_GRAVITY_M_S2 * MILLI,
        }
    }
}

/// A validated rate gyro (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct Gyro {
    /// Name.
    pub name: String,
    /// Sensitive axis.
    pub axis: Axis,
    /// Column name in logs and simulated output.
    pub column: String,
    /// Unit of the column when the header does not say.
    pub column_unit: ColumnUnit,
    /// White rate noise density, rad/s/√Hz (one-sided).
    pub noise_density_rad_s_rt_hz: f64,
    /// Whether the white noise passes through the bandwidth model.
    pub noise_filtered: bool,
    /// Constant bias, rad/s.
    pub bias_rad_s: f64,
    /// Bias instability `B`, rad/s.
    pub bias_instability_rad_s: f64,
    /// Band of the flicker's 1/f spectrum, Hz.
    pub bias_instability_band_hz: [f64; 2],
    /// Rate random walk `K`, rad/s/√s.
    pub rate_random_walk_rad_s_rt_s: f64,
    /// Scale-factor error (fraction).
    pub scale_factor_error: f64,
    /// Bandwidth model.
    pub response: Response,
    /// LSB, rad/s (0: none).
    pub quantization_rad_s: f64,
    /// Full scale ±, rad/s (infinite: none).
    pub range_rad_s: f64,
    /// Sensitivity to specific force at the origin, (rad/s)/(m/s²).
    pub g_sensitivity_rad_s_per_m_s2: [f64; 3],
}

impl Gyro {
    /// Variance of one sample of the white noise, (rad/s)²: `N² · B_n`, `B_n` the model's
    /// noise bandwidth when the noise is filtered, `fs/2` otherwise. This is the Kalman `R`.
    pub fn white_noise_variance_rad2_s2(&self, sample_rate_hz: f64) -> f64 {
        let n = self.noise_density_rad_s_rt_hz;
        n * n * noise_band_hz(&self.response, self.noise_filtered, sample_rate_hz)
    }
}

/// A validated linear accelerometer (SI).
#[derive(Clone, Debug, PartialEq)]
pub struct Accelerometer {
    /// Name.
    pub name: String,
    /// Column name in logs and simulated output.
    pub column: String,
    /// Unit of the column when the header does not say.
    pub column_unit: ColumnUnit,
    /// Position in the platform frame, m.
    pub position_m: [f64; 3],
    /// Nominal sensitive axis (unit vector): what the processing assumes.
    pub axis: [f64; 3],
    /// White noise density, m/s²/√Hz (one-sided).
    pub noise_density_m_s2_rt_hz: f64,
    /// Whether the white noise passes through the bandwidth model.
    pub noise_filtered: bool,
    /// Bandwidth model.
    pub response: Response,
    /// Constant bias, m/s².
    pub bias_m_s2: f64,
    /// Bias drift (Gauss–Markov) RMS, m/s².
    pub bias_drift_m_s2: f64,
    /// Bias drift correlation time, s.
    pub bias_drift_tau_s: f64,
    /// Scale-factor error (fraction).
    pub scale_factor_error: f64,
    /// Misalignment rotation vector, rad.
    pub misalignment_rad: [f64; 3],
    /// LSB, m/s² (0: none).
    pub quantization_m_s2: f64,
    /// Full scale ±, m/s² (infinite: none).
    pub range_m_s2: f64,
}

impl Accelerometer {
    /// The actual sensitive axis: the nominal axis turned by the misalignment rotation vector
    /// `θ` (exact rotation, Rodrigues), a unit vector.
    pub fn sensing_axis(&self) -> [f64; 3] {
        let t = self.misalignment_rad;
        let th = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        let u = self.axis;
        if th == 0.0 {
            return u;
        }
        let k = [t[0] / th, t[1] / th, t[2] / th];
        let (s, c) = (libm::sin(th), libm::cos(th));
        let kxu = cross(&k, &u);
        let kdu = dot(&k, &u);
        [
            u[0] * c + kxu[0] * s + k[0] * kdu * (1.0 - c),
            u[1] * c + kxu[1] * s + k[1] * kdu * (1.0 - c),
            u[2] * c + kxu[2] * s + k[2] * kdu * (1.0 - c),
        ]
    }

    /// Variance of one sample of the white noise, (m/s²)² (see [`Gyro::white_noise_variance_rad2_s2`]).
    pub fn noise_variance_m2_s4(&self, sample_rate_hz: f64) -> f64 {
        let n = self.noise_density_m_s2_rt_hz;
        n * n * noise_band_hz(&self.response, self.noise_filtered, sample_rate_hz)
    }
}

/// The band over which white noise of a sensor is integrated into one sample's variance, Hz.
pub(crate) fn noise_band_hz(response: &Response, filtered: bool, sample_rate_hz: f64) -> f64 {
    match (filtered, response.noise_bandwidth_hz()) {
        (true, Some(b)) => b,
        _ => 0.5 * sample_rate_hz,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_order_minus_3db_point() {
        for damping in [0.3, 0.5, 1.0 / 2f64.sqrt(), 1.0, 1.5] {
            let r = Response::SecondOrder {
                bandwidth_hz: 50.0,
                damping,
            };
            assert!(
                (r.gain(50.0) - 0.5f64.sqrt()).abs() < 1e-12,
                "ζ = {damping}"
            );
        }
    }
}
