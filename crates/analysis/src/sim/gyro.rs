//! The rate-gyro model.
//!
//! One sample of a gyro on axis `i` (unit vector `e_i`):
//!
//! ```text
//! y_k = Q( S( H{ (1 + e_sf) ω_i + k_g · f0 }(t_k) + n_k + b + b_fl,k + b_rrw,k ) )
//! ```
//!
//! * `H{…}` the bandwidth model ([`Response`](crate::platform::Response)), discretized exactly
//!   with the input interpolated through its values at `t_k`, `t_k + T/2`, `t_{k+1}`;
//! * `e_sf` the scale-factor error, `k_g` the g-sensitivity (rad/s per m/s²) on the specific
//!   force at the origin `f0`;
//! * `n_k` white noise of density `N`: with `noise_filtered = false` independent samples of
//!   variance `N² fs/2` (flat to Nyquist); with `true` the continuous noise passed through `H`
//!   and sampled exactly (PSD `N² |H|²`, folded about Nyquist);
//! * `b` the constant bias, `b_fl` flicker of bias instability `B` ([`Flicker`]), `b_rrw` a
//!   rate random walk of coefficient `K` ([`RandomWalk`]);
//! * `S` saturation at ± range, then `Q` rounding to the LSB.

use super::dynamics::{Discrete, State};
use super::motion::Kinematics;
use super::noise::{Flicker, NoiseRng, RandomWalk, white_sigma};
use crate::platform::Gyro;
use crate::vec3::dot;

/// The running state of one simulated gyro.
#[derive(Clone, Debug)]
pub(crate) struct GyroSim {
    axis: usize,
    gain: f64,
    g_sens: [f64; 3],
    dynamics: Discrete,
    signal: State,
    noise_state: Option<State>,
    noise_intensity_sqrt: f64,
    white_sigma: f64,
    bias: f64,
    flicker: Flicker,
    rrw: RandomWalk,
    lsb: f64,
    range: f64,
    rng: NoiseRng,
}

impl GyroSim {
    pub(crate) fn new(
        g: &Gyro,
        sample_rate_hz: f64,
        seed: u64,
        stream: u64,
        k0: &Kinematics,
    ) -> Self {
        let step_s = 1.0 / sample_rate_hz;
        let mut rng = NoiseRng::new(seed, stream);
        let dynamics = Discrete::new(&g.response, step_s);
        let filtered = g.noise_filtered && dynamics.order() > 0;
        let n = g.noise_density_rad_s_rt_hz;
        let intensity = 0.5 * n * n;
        let noise_state = filtered.then(|| State::stationary_noise(&dynamics, intensity, &mut rng));
        let flicker = Flicker::new(
            g.bias_instability_rad_s,
            g.bias_instability_band_hz,
            step_s,
            &mut rng,
        );
        let mut s = Self {
            axis: g.axis.index(),
            gain: 1.0 + g.scale_factor_error,
            g_sens: g.g_sensitivity_rad_s_per_m_s2,
            dynamics,
            signal: State::steady(0.0),
            noise_state,
            noise_intensity_sqrt: intensity.sqrt(),
            white_sigma: if filtered {
                0.0
            } else {
                white_sigma(n, sample_rate_hz)
            },
            bias: g.bias_rad_s,
            flicker,
            rrw: RandomWalk::new(g.rate_random_walk_rad_s_rt_s, step_s),
            lsb: g.quantization_rad_s,
            range: g.range_rad_s,
            rng,
        };
        s.signal = State::steady(s.input(k0));
        s
    }

    #[inline]
    fn input(&self, k: &Kinematics) -> f64 {
        self.gain * k.rate_rad_s[self.axis] + dot(&self.g_sens, &k.specific_force_m_s2)
    }

    /// The first sample (at t = 0, the state already set up).
    pub(crate) fn first(&mut self) -> f64 {
        let white = self.white_sigma * self.rng.normal();
        self.compose(white)
    }

    /// Advances over one step `[t_k, t_{k+1}]` and returns sample `k + 1`.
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
        self.flicker.step(&mut self.rng);
        self.rrw.step(&mut self.rng);
        self.compose(white)
    }

    #[inline]
    fn compose(&self, white: f64) -> f64 {
        let noise = white + self.noise_state.map_or(0.0, |s| s.output());
        let y = self.signal.output() + noise + self.bias + self.flicker.value() + self.rrw.value();
        quantize(y, self.range, self.lsb)
    }
}

/// Saturates at `± range`, then rounds to a multiple of `lsb` (0: no rounding).
#[inline]
pub(crate) fn quantize(y: f64, range: f64, lsb: f64) -> f64 {
    let y = y.clamp(-range, range);
    if lsb > 0.0 {
        (y / lsb).round() * lsb
    } else {
        y
    }
}
