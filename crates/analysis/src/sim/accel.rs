//! The linear-accelerometer model.
//!
//! One sample of an accelerometer at `r` with actual sensitive axis `u'` (the nominal axis `u`
//! turned by the misalignment rotation vector):
//!
//! ```text
//! a_k = Q( S( H{ (1 + e_sf) u' · f(r) }(t_k) + n_k + b + b_d,k ) )
//! f(r) = f0 + α × r + ω × (ω × r)
//! ```
//!
//! with `H{…}` the bandwidth model discretized exactly, `n_k` white noise (through `H` when
//! `noise_filtered`, the default, or flat to Nyquist), `b` the constant bias, `b_d` a first-order
//! Gauss–Markov bias drift, `S` saturation and `Q` rounding to the LSB.

use super::dynamics::{Discrete, State};
use super::gyro::quantize;
use super::motion::Kinematics;
use super::noise::{GaussMarkov, NoiseRng, white_sigma};
use crate::platform::Accelerometer;
use crate::vec3::dot;

/// The running state of one simulated accelerometer.
#[derive(Clone, Debug)]
pub(crate) struct AccelSim {
    position_m: [f64; 3],
    axis: [f64; 3],
    gain: f64,
    dynamics: Discrete,
    signal: State,
    noise_state: Option<State>,
    noise_intensity_sqrt: f64,
    white_sigma: f64,
    bias: f64,
    drift: Option<GaussMarkov>,
    lsb: f64,
    range: f64,
    rng: NoiseRng,
}

impl AccelSim {
    pub(crate) fn new(
        a: &Accelerometer,
        sample_rate_hz: f64,
        seed: u64,
        stream: u64,
        k0: &Kinematics,
    ) -> Self {
        let step_s = 1.0 / sample_rate_hz;
        let mut rng = NoiseRng::new(seed, stream);
        let dynamics = Discrete::new(&a.response, step_s);
        let filtered = a.noise_filtered && dynamics.order() > 0;
        let n = a.noise_density_m_s2_rt_hz;
        let intensity = 0.5 * n * n;
        let noise_state = filtered.then(|| State::stationary_noise(&dynamics, intensity, &mut rng));
        let drift = (a.bias_drift_m_s2 > 0.0)
            .then(|| GaussMarkov::new(a.bias_drift_m_s2, a.bias_drift_tau_s, step_s, &mut rng));
        let mut s = Self {
            position_m: a.position_m,
            axis: a.sensing_axis(),
            gain: 1.0 + a.scale_factor_error,
            dynamics,
            signal: State::steady(0.0),
            noise_state,
            noise_intensity_sqrt: intensity.sqrt(),
            white_sigma: if filtered {
                0.0
            } else {
                white_sigma(n, sample_rate_hz)
            },
            bias: a.bias_m_s2,
            drift,
            lsb: a.quantization_m_s2,
            range: a.range_m_s2,
            rng,
        };
        s.signal = State::steady(s.input(k0));
        s
    }

    #[inline]
    fn input(&self, k: &Kinematics) -> f64 {
        self.gain * dot(&self.axis, &k.specific_force_at(&self.position_m))
    }

    /// The first sample (at t = 0).
    pub(crate) fn first(&mut self) -> f64 {
        let white = self.white_sigma * self.rng.normal();
        self.compose(white)
    }

    /// Advances over one step and returns the next sample.
    #[inline]
    pub(crate) fn step(&mut self, k0: &Kinematics, km: &Kinematics, k1: &Kinematics) -> f64 {
        let (u0, um, u1) = (self.input(k0), self.input(km), self.input(k1));
        self.signal.step_signal(&self.dynamics, u0, um, u1);
        let white = if let Some(ns) = self.noise_state.as_mut() {
            ns.step_noise(&self.dynamics, self.noise_intensity_sqrt, &mut self.rng);
            0.0
        } else {
            self.white_sigma * self.rng.normal()
        };
        if let Some(d) = self.drift.as_mut() {
            d.step(&mut self.rng);
        }
        self.compose(white)
    }

    #[inline]
    fn compose(&self, white: f64) -> f64 {
        let noise = white + self.noise_state.map_or(0.0, |s| s.output());
        let drift = self.drift.map_or(0.0, |d| d.value());
        quantize(
            self.signal.output() + noise + self.bias + drift,
            self.range,
            self.lsb,
        )
    }
}
