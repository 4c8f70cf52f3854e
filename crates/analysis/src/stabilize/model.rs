//! The analytic loop: open-loop response, margins and the jitter predicted from the noise
//! spectra and the base motion.
//!
//! # Sampled-data model
//!
//! At frequency `f` (`z = e^{j2πf/fs}`, `s_m = j2π(f + m fs)`), with `C` the controller, `D = z⁻¹`
//! the computation delay, `F_g`, `F_a` the filter's responses from the gyro and from the angular
//! acceleration, `G_g` the gyro's bandwidth model (times its scale factor), `G_α` the
//! accelerometer channel's (the array's weights on each accelerometer's bandwidth model and
//! sensitivity), `P_u` the axis from current command to payload rate:
//!
//! ```text
//! P_g(z) = (1 − z⁻¹)/T · Σ_m P_u(s_m) G_g(s_m) / s_m       command (ZOH) → sampled gyro signal
//! P_a(z) = (1 − z⁻¹)/T · Σ_m P_u(s_m) G_α(s_m)              command (ZOH) → sampled α channel
//! P_θ(z) = (1 − z⁻¹)/T · Σ_m P_u(s_m) / s_m²                command (ZOH) → sampled LOS angle
//! L(z)   = C D (F_g P_g + F_a P_a)                          the rate loop, broken at the error
//! ```
//!
//! (the pulse transfer functions of the zero-order hold, `m = −60 … 60`). For the Kalman filter
//! the feedback is `F_g·(gyro dynamics) + F_a·(s · accelerometer dynamics)`: the accelerometers
//! measure the payload's angular acceleration directly. With the optional position loop
//! `Π = 1 + K_θ T/(1 − z⁻¹)` and `L' = Π L`, the sampled LOS angle is
//!
//! ```text
//! θ_p = −P_θ D C Π (F_g n_g + F_a n_α) / (1 + L')                                (sensor noise)
//!     + [G_b − P_θ D C Π Y_b / (1 + L')] θ_b                                     (base motion)
//! G_b = (c s + k)/(J s² + c s + k),   Y_b = (F_g G_g s + F_a G_α s²) G_b          at s = j2πf
//! ```
//!
//! # Jitter
//!
//! The jitter is the LOS angle through a 2nd-order Butterworth high-pass `H_j` at
//! `jitter_highpass_hz` (the same digital filter the simulation applies): slower LOS motion is
//! drift that the track loop removes. Its variance is
//! `∫₀^{fs/2} |H_j|² (|T_ng|² S_g + |T_nα|² S_α) df` for the noise (one-sided PSDs: white gyro
//! noise `N_g²` flat to Nyquist, or `N_g² Σ_m |G_g(f + m fs)|²` when it passes the bandwidth
//! model; `S_α = Σ_i w_i² S_i` over the accelerometers) and `Σ A²/2 |H_j T_b|²` over the base
//! motion's sines. Gyro bias instability, random walk and quantization are left out of the
//! prediction (the simulation includes them; their share above 1 Hz is below 1 %).

use core::f64::consts::TAU;

use gyroaid_core::Axis;
use gyroaid_core::FrequencyResponse;
use gyroaid_core::biquad::Sos;
use gyroaid_core::butterworth;
use num_complex::Complex64 as C64;
use serde::Serialize;

use super::controller::{GainScaling, RateController};
use super::filter::Feedback;
use super::plant::GimbalAxis;
use super::vibration::BaseTone;
use super::{StabilizeConfig, StabilizeError};
use crate::platform::{Platform, Response};
use crate::rate_filter::platform_array;

/// Alias terms each side of the base band in the pulse transfer functions.
const ALIASES: i32 = 60;

/// The continuous response of a sensor bandwidth model at `s`.
pub(crate) fn sensor_response(r: &Response, s: C64) -> C64 {
    match *r {
        Response::Ideal => C64::new(1.0, 0.0),
        Response::FirstOrder { bandwidth_hz } => {
            let wc = TAU * bandwidth_hz;
            wc / (s + wc)
        }
        Response::SecondOrder {
            bandwidth_hz,
            damping,
        } => {
            // ω_n from the −3 dB frequency, as `platform::Response`.
            let a = 1.0 - 2.0 * damping * damping;
            let wn = TAU * bandwidth_hz / (a + (a * a + 1.0).sqrt()).sqrt();
            wn * wn / (s * s + s * (2.0 * damping * wn) + wn * wn)
        }
    }
}

/// One accelerometer's share of the axis's angular-acceleration channel.
#[derive(Clone, Copy, Debug)]
struct AccelTerm {
    /// Array weight `w_i` on the reading, rad/s² per m/s².
    weight: f64,
    /// Sensitivity of the reading to the axis's angular acceleration, m/s² per rad/s².
    sensitivity_m: f64,
    response: Response,
    noise_density_m_s2_rt_hz: f64,
    noise_filtered: bool,
}

/// The analytic model of one axis's loop with one filter.
#[derive(Clone, Debug)]
pub(crate) struct AxisModel {
    fs: f64,
    gimbal: GimbalAxis,
    gyro_response: Response,
    gyro_gain: f64,
    gyro_noise_density: f64,
    gyro_noise_filtered: bool,
    accels: Vec<AccelTerm>,
    pub(crate) feedback: Feedback,
    controller: RateController,
    scaling: GainScaling,
    nominal: Sos<f64>,
    position_gain_per_s: Option<f64>,
    highpass: Sos<f64>,
}

/// The sampled plant seen from the command at one frequency.
#[derive(Clone, Copy, Debug)]
struct PlantPoint {
    gyro: C64,
    accel: C64,
    angle: C64,
}

impl AxisModel {
    /// The model of `axis` with `feedback`, for the case's `platform`.
    pub(crate) fn new(
        cfg: &StabilizeConfig,
        platform: &Platform,
        feedback: Feedback,
        axis: Axis,
    ) -> Result<Self, StabilizeError> {
        let fs = platform.sample_rate_hz;
        let gyro = platform
            .gyro_on(axis)
            .ok_or(StabilizeError::NoGyro { axis })?;
        let mut accels = Vec::new();
        if feedback.uses_accel() {
            let array = platform_array(platform).map_err(StabilizeError::Filter)?;
            let n = platform.accelerometers.len();
            for (i, a) in platform.accelerometers.iter().enumerate() {
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                let sol = array
                    .solve(&e, [0.0; 3])
                    .map_err(|source| StabilizeError::Core {
                        context: "accelerometer array".into(),
                        source,
                    })?;
                let u = a.sensing_axis();
                let r = a.position_m;
                // u · (α × r) = α · (r × u).
                let rxu = [
                    r[1] * u[2] - r[2] * u[1],
                    r[2] * u[0] - r[0] * u[2],
                    r[0] * u[1] - r[1] * u[0],
                ];
                accels.push(AccelTerm {
                    weight: sol.angular_accel_rad_s2[axis.index()],
                    sensitivity_m: rxu[axis.index()] * (1.0 + a.scale_factor_error),
                    response: a.response,
                    noise_density_m_s2_rt_hz: a.noise_density_m_s2_rt_hz,
                    noise_filtered: a.noise_filtered,
                });
            }
        }
        let highpass = butterworth::highpass(2, cfg.jitter_highpass_hz, fs).map_err(|source| {
            StabilizeError::Core {
                context: "jitter high-pass".into(),
                source,
            }
        })?;
        Ok(Self {
            fs,
            gimbal: cfg.gimbal,
            gyro_response: gyro.response,
            gyro_gain: 1.0 + gyro.scale_factor_error,
            gyro_noise_density: gyro.noise_density_rad_s_rt_hz,
            gyro_noise_filtered: gyro.noise_filtered,
            accels,
            feedback,
            controller: cfg.controller,
            scaling: cfg.gain_scaling,
            nominal: cfg.controller.sos(fs)?,
            position_gain_per_s: cfg.controller.position_gain_per_s,
            highpass,
        })
    }

    /// The angular-acceleration channel's continuous response at `s` (1 for ideal sensors in a
    /// consistent array).
    fn accel_channel(&self, s: C64) -> C64 {
        self.accels
            .iter()
            .map(|a| sensor_response(&a.response, s) * (a.weight * a.sensitivity_m))
            .sum()
    }

    fn plant(&self, f: f64) -> PlantPoint {
        let t = 1.0 / self.fs;
        let mut sum = PlantPoint {
            gyro: C64::new(0.0, 0.0),
            accel: C64::new(0.0, 0.0),
            angle: C64::new(0.0, 0.0),
        };
        let use_accel = !self.accels.is_empty();
        for m in -ALIASES..=ALIASES {
            let s = C64::new(0.0, TAU * (f + f64::from(m) * self.fs));
            let pu = self.gimbal.command_to_rate(s);
            sum.gyro += pu * sensor_response(&self.gyro_response, s) * self.gyro_gain / s;
            if use_accel {
                sum.accel += pu * self.accel_channel(s);
            }
            sum.angle += pu / (s * s);
        }
        let zoh = (C64::new(1.0, 0.0) - delay(f, self.fs)) / t;
        PlantPoint {
            gyro: sum.gyro * zoh,
            accel: sum.accel * zoh,
            angle: sum.angle * zoh,
        }
    }

    /// The controller at gain scale `g` (in the configured scaling mode); `None` when the
    /// scaled controller is invalid (a lead pushed past Nyquist).
    pub(crate) fn controller_at(&self, g: f64) -> Option<Sos<f64>> {
        if g == 1.0 {
            return Some(self.nominal);
        }
        self.controller.scaled_by(g, self.scaling).sos(self.fs).ok()
    }

    /// Everything of the rate loop but the controller: `D (F_g P_g + F_a P_a)`.
    pub(crate) fn loop_without_controller(&self, f: f64) -> C64 {
        let p = self.plant(f);
        delay(f, self.fs)
            * (self.feedback.gyro_path(f) * p.gyro + self.feedback.accel_path(f) * p.accel)
    }

    /// The rate loop's open-loop response `L` at the controller's nominal gain.
    pub(crate) fn open_loop(&self, f: f64) -> C64 {
        self.nominal.response(f).h * self.loop_without_controller(f)
    }

    /// The open loop with controller `c`.
    pub(crate) fn open_loop_with(&self, c: &Sos<f64>, f: f64) -> C64 {
        c.response(f).h * self.loop_without_controller(f)
    }

    /// `(T_ng, T_nα, T_b)` through the jitter high-pass with controller `ctrl`.
    fn closed(&self, f: f64, ctrl: &Sos<f64>) -> (C64, C64, C64) {
        let p = self.plant(f);
        let fg = self.feedback.gyro_path(f);
        let fa = self.feedback.accel_path(f);
        let d = delay(f, self.fs);
        let pi = match self.position_gain_per_s {
            Some(k) => C64::new(1.0, 0.0) + k / self.fs / (C64::new(1.0, 0.0) - d),
            None => C64::new(1.0, 0.0),
        };
        let c = ctrl.response(f).h * pi;
        let loop_gain = c * d * (fg * p.gyro + fa * p.accel);
        let s = C64::new(0.0, TAU * f);
        let gb = self.gimbal.base_to_angle(s);
        let yb = (fg * sensor_response(&self.gyro_response, s) * self.gyro_gain * s
            + fa * self.accel_channel(s) * s * s)
            * gb;
        let back = p.angle * d * c / (C64::new(1.0, 0.0) + loop_gain);
        let hp = self.highpass.response(f).h;
        (-back * fg * hp, -back * fa * hp, (gb - back * yb) * hp)
    }

    /// One-sided PSD of the gyro's noise samples at `f`, (rad/s)²/Hz.
    fn gyro_noise_psd(&self, f: f64) -> f64 {
        let n2 = self.gyro_noise_density * self.gyro_noise_density;
        if self.gyro_noise_filtered && self.gyro_response != Response::Ideal {
            n2 * folded_power(&self.gyro_response, f, self.fs)
        } else {
            n2
        }
    }

    /// One-sided PSD of the angular-acceleration channel's noise at `f`, (rad/s²)²/Hz.
    fn accel_noise_psd(&self, f: f64) -> f64 {
        self.accels
            .iter()
            .map(|a| {
                let n2 = a.noise_density_m_s2_rt_hz * a.noise_density_m_s2_rt_hz;
                let shape = if a.noise_filtered && a.response != Response::Ideal {
                    folded_power(&a.response, f, self.fs)
                } else {
                    1.0
                };
                a.weight * a.weight * n2 * shape
            })
            .sum()
    }

    /// Predicted noise-driven jitter variance at gain scale `g`, rad².
    pub(crate) fn noise_jitter_var(&self, g: f64) -> f64 {
        let Some(ctrl) = self.controller_at(g) else {
            return f64::NAN;
        };
        let f_lo = self.highpass_hz() / 300.0;
        let f_hi = 0.5 * self.fs;
        let n = 6000;
        let r = (f_hi / f_lo).ln();
        let mut prev: Option<(f64, f64)> = None;
        let mut sum = 0.0;
        for i in 0..=n {
            let f = f_lo * (r * i as f64 / n as f64).exp();
            let (tg, ta, _) = self.closed(f, &ctrl);
            let v =
                tg.norm_sqr() * self.gyro_noise_psd(f) + ta.norm_sqr() * self.accel_noise_psd(f);
            if let Some((f0, v0)) = prev {
                sum += 0.5 * (v0 + v) * (f - f0);
            }
            prev = Some((f, v));
        }
        sum
    }

    /// Predicted disturbance-driven jitter variance for the base sines `tones`, rad².
    pub(crate) fn disturbance_jitter_var(&self, g: f64, tones: &[BaseTone]) -> f64 {
        let Some(ctrl) = self.controller_at(g) else {
            return f64::NAN;
        };
        tones
            .iter()
            .map(|t| {
                0.5 * t.amplitude_rad
                    * t.amplitude_rad
                    * self.closed(t.frequency_hz, &ctrl).2.norm_sqr()
            })
            .sum()
    }

    fn highpass_hz(&self) -> f64 {
        // The −3 dB point of the 2nd-order high-pass is where |H| = 1/√2; the design cutoff.
        let mut lo = 1e-6 * self.fs;
        let mut hi = 0.49 * self.fs;
        for _ in 0..60 {
            let mid = (lo * hi).sqrt();
            if self.highpass.response(mid).gain < core::f64::consts::FRAC_1_SQRT_2 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Sample rate, Hz.
    pub(crate) fn sample_rate_hz(&self) -> f64 {
        self.fs
    }
}

/// `z⁻¹ = e^{−j2πf/fs}`.
fn delay(f: f64, fs: f64) -> C64 {
    C64::from_polar(1.0, -TAU * f / fs)
}

/// `Σ_m |H(f + m fs)|²`: the power gain of continuous white noise through `H`, sampled.
fn folded_power(r: &Response, f: f64, fs: f64) -> f64 {
    (-400..=400)
        .map(|m| {
            let s = C64::new(0.0, TAU * (f + f64::from(m) * fs));
            sensor_response(r, s).norm_sqr()
        })
        .sum()
}

/// Stability margins of a loop.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Margins {
    /// Gain crossover (the highest frequency where `|L|` falls through 1), Hz.
    pub crossover_hz: f64,
    /// Phase margin `180° + ∠L` at the crossover, deg, with `∠L` the continuous phase from
    /// low frequency (so a loop whose lag has passed −180° at the crossover has a negative
    /// margin, however many turns).
    pub phase_margin_deg: f64,
    /// Phase crossover above the gain crossover (where `∠L` reaches −180°), Hz.
    pub phase_crossover_hz: Option<f64>,
    /// Gain margin `−20 log10 |L|` at the phase crossover, dB.
    pub gain_margin_db: Option<f64>,
    /// Both margins positive (the Bode criterion; the open loop has no unstable poles).
    pub stable: bool,
}

/// The open loop on a log grid, with the continuous phase.
#[derive(Clone, Debug)]
pub(crate) struct LoopGrid {
    freq_hz: Vec<f64>,
    /// The loop without its controller at each frequency.
    rest: Vec<C64>,
    /// The nominal loop's continuous phase, rad.
    phase_rad: Vec<f64>,
}

impl LoopGrid {
    /// Evaluates `model`'s open loop from 0.02 Hz to just below Nyquist.
    pub(crate) fn new(model: &AxisModel) -> Self {
        let fs = model.sample_rate_hz();
        let (lo, hi) = (0.02_f64, 0.4995 * fs);
        let n = 2500;
        let r = (hi / lo).ln();
        let freq_hz: Vec<f64> = (0..=n)
            .map(|i| lo * (r * i as f64 / n as f64).exp())
            .collect();
        let rest: Vec<C64> = freq_hz
            .iter()
            .map(|&f| model.loop_without_controller(f))
            .collect();
        let l: Vec<C64> = freq_hz
            .iter()
            .zip(&rest)
            .map(|(&f, h)| model.nominal.response(f).h * h)
            .collect();
        Self {
            phase_rad: continuous_phase(&l),
            freq_hz,
            rest,
        }
    }

    /// The continuous phase at the grid point nearest `freq_hz`, rad.
    pub(crate) fn phase_near(&self, freq_hz: f64) -> f64 {
        let i = self.freq_hz.partition_point(|&f| f < freq_hz);
        let i = if i == 0 {
            0
        } else if i >= self.freq_hz.len() {
            self.freq_hz.len() - 1
        } else if (freq_hz / self.freq_hz[i - 1]).ln() < (self.freq_hz[i] / freq_hz).ln() {
            i - 1
        } else {
            i
        };
        self.phase_rad[i]
    }

    /// Margins at gain scale `scale`, refined by bisection on `model`.
    pub(crate) fn margins(&self, model: &AxisModel, scale: f64) -> Option<Margins> {
        let ctrl = model.controller_at(scale)?;
        let l: Vec<C64> = self
            .freq_hz
            .iter()
            .zip(&self.rest)
            .map(|(&f, h)| ctrl.response(f).h * h)
            .collect();
        let phase = continuous_phase(&l);
        let n = self.freq_hz.len();
        let ic = (0..n - 1)
            .rev()
            .find(|&i| l[i].norm() >= 1.0 && l[i + 1].norm() < 1.0)?;
        let open = |f: f64| model.open_loop_with(&ctrl, f);
        let phase_at = |f: f64, i: usize| -> f64 { phase[i] + wrap(open(f).arg() - phase[i]) };
        let fc = bisect(self.freq_hz[ic], self.freq_hz[ic + 1], |f| {
            open(f).norm() - 1.0
        });
        // The continuous phase is the accumulated lag from low frequency: a crossover past
        // −180° (however many turns) is an unstable loop, not a wrapped margin.
        let pm = phase_at(fc, ic).to_degrees() + 180.0;
        let q = |p: f64| p.to_degrees() + 180.0;
        let mut phase_crossover = None;
        for i in ic..n - 1 {
            let (a, b) = (q(phase[i]), q(phase[i + 1]));
            if a > 0.0 && b <= 0.0 && self.freq_hz[i + 1] > fc {
                let lo = self.freq_hz[i].max(fc);
                let f = bisect(lo, self.freq_hz[i + 1], |f| q(phase_at(f, i)));
                phase_crossover = Some(f);
                break;
            }
        }
        let gm = phase_crossover.map(|f| -20.0 * open(f).norm().log10());
        Some(Margins {
            crossover_hz: fc,
            phase_margin_deg: pm,
            phase_crossover_hz: phase_crossover,
            gain_margin_db: gm,
            stable: pm > 0.0 && gm.is_none_or(|g| g > 0.0),
        })
    }

    /// The largest gain scale in `[lo, hi]` whose loop is stable with a phase margin of at least
    /// `pm_deg`: a scan on a log grid, then bisection at the last passing point.
    pub(crate) fn max_scale_for_margin(
        &self,
        model: &AxisModel,
        pm_deg: f64,
        lo: f64,
        hi: f64,
    ) -> Option<f64> {
        let ok = |g: f64| {
            self.margins(model, g)
                .is_some_and(|m| m.stable && m.phase_margin_deg >= pm_deg)
        };
        let n = 240;
        let r = (hi / lo).ln();
        let grid: Vec<f64> = (0..=n)
            .map(|i| lo * (r * i as f64 / n as f64).exp())
            .collect();
        let last = (0..=n).rev().find(|&i| ok(grid[i]))?;
        if last == n {
            return Some(hi);
        }
        let (mut a, mut b) = (grid[last], grid[last + 1]);
        for _ in 0..40 {
            let m = (a * b).sqrt();
            if ok(m) {
                a = m;
            } else {
                b = m;
            }
        }
        Some(a)
    }
}

/// The continuous phase along a grid from low frequency. These loops start between −180° (no
/// stiffness: two integrators) and +90°.
fn continuous_phase(l: &[C64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(l.len());
    let mut last = 0.0;
    for (i, v) in l.iter().enumerate() {
        let p = if i == 0 {
            let a = v.arg();
            if a > core::f64::consts::FRAC_PI_2 {
                a - TAU
            } else {
                a
            }
        } else {
            last + wrap(v.arg() - last)
        };
        out.push(p);
        last = p;
    }
    out
}

/// Wraps an angle to (−π, π].
fn wrap(x: f64) -> f64 {
    let y = (x + core::f64::consts::PI).rem_euclid(TAU) - core::f64::consts::PI;
    if y <= -core::f64::consts::PI {
        y + TAU
    } else {
        y
    }
}

/// A root of `h` in `[a, b]` (sign change assumed) by bisection in log frequency.
fn bisect(mut a: f64, mut b: f64, h: impl Fn(f64) -> f64) -> f64 {
    let ha = h(a);
    for _ in 0..50 {
        let m = (a * b).sqrt();
        if (h(m) > 0.0) == (ha > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    (a * b).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoh_pulse_transfer_of_a_double_integrator() {
        // Z{ZOH · 1/s²} = T² z⁻¹ (1 + z⁻¹) / (2 (1 − z⁻¹)²): the alias sum reproduces it.
        let fs = 800.0;
        let t = 1.0 / fs;
        for f in [0.5, 7.0, 30.0, 150.0, 390.0] {
            let mut sum = C64::new(0.0, 0.0);
            for m in -ALIASES..=ALIASES {
                let s = C64::new(0.0, TAU * (f + f64::from(m) * fs));
                sum += 1.0 / (s * s * s);
            }
            let z1 = delay(f, fs);
            let one = C64::new(1.0, 0.0);
            let got = sum * (one - z1) / t;
            let exact = z1 * (one + z1) * (t * t) / (2.0 * (one - z1) * (one - z1));
            // Truncation: Σ_{|m|>M} 1/s_m³ is below (f/fs)³/M² of the main term.
            assert!(
                (got - exact).norm() < 1e-4 * exact.norm(),
                "{f}: {got} vs {exact}"
            );
        }
    }

    #[test]
    fn wrap_is_principal() {
        assert!((wrap(3.0 * core::f64::consts::PI) - core::f64::consts::PI).abs() < 1e-12);
        assert!((wrap(-0.5) + 0.5).abs() < 1e-15);
    }
}
