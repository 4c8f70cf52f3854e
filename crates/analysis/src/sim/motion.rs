//! Rigid-body motion of the platform: angular rate per axis, translational vibration and gravity,
//! and the kinematics at every point of the platform.
//!
//! # Frames and signs
//!
//! Everything is in the platform (body) frame. `ω(t)` is the body angular rate (rad/s), `α = ω'`
//! (rad/s²), `a0(t)` the translational acceleration of the platform origin (m/s²), and `g_b(t)`
//! the gravity vector seen in the body frame, of magnitude `g` and pointing down. The specific
//! force at the origin is `f0 = a0 − g_b` (a level platform at rest has `f0 = (0, 0, +g)`: a level
//! accelerometer with its axis up reads +1 g), and a point at `r` feels
//! `f(r) = f0 + α × r + ω × (ω × r)` — the model of `gyroaid_core::accel`.
//!
//! Gravity starts from the attitude `roll_rad` (about x), then `pitch_rad` (about y), body to
//! world `R = Rx(roll) Ry(pitch)`, so `g_b(0) = g (sin θ cos φ, −sin φ, −cos θ cos φ)`, and then
//! follows the rotation, `g_b' = g_b × ω`. That ODE is integrated on the half-sample grid with a
//! fourth-order Magnus step that uses `ω` and `α` at both ends of each sub-step
//! (`∫ω ≈ h(ω_a + ω_b)/2 + h²(α_a − α_b)/12`, commutator term `h² ω_a × ω_b / 12`) and an exact
//! rotation, so `|g_b|` is kept to rounding. Rate, angular acceleration and translation are
//! analytic (exact) for every waveform.
//!
//! # Waveforms (one per axis, for the rate and for the translation)
//!
//! * `Constant`: a constant value.
//! * `Sine`: `A sin(2πft + φ) + offset`.
//! * `MultiSine`: a sum of sines, plus an offset.
//! * `Chirp`: `A sin ψ(t)` with instantaneous frequency going from `f0` to `f1` over
//!   `duration_s`, linearly (`f = f0 + (f1 − f0) t/D`) or logarithmically
//!   (`f = f0 (f1/f0)^{t/D}`); after `D` it stays at `f1` with continuous phase.
//! * `Step`: from `offset` to `offset + A` at `time_s`, smoothed by a raised cosine over
//!   `rise_time_s`: `offset + A (1 − cos(π s))/2`, `s = (t − t0)/t_r ∈ [0, 1]`. Its derivative
//!   `A π/(2 t_r) sin(π s)` is finite and continuous (so a rate step has a finite angular
//!   acceleration, at most `A π / (2 t_r)`).
//! * `Random`: a stationary Gaussian signal with a one-sided PSD given as a table of
//!   `(frequency_hz, psd)` points, interpolated log-log between points and zero outside the
//!   table. It is synthesized on the half-sample grid as a periodic random-phase sum of
//!   harmonics of `df = 1/(N h)` (`N` a power of two covering the record, `h = T/2`), each
//!   harmonic of complex amplitude `√(S(f) df)/2 · (a + ib)`, `a, b` standard normal, so the
//!   signal and its derivative are exact trigonometric sums evaluated by FFT. Content at or above
//!   the platform's Nyquist frequency is dropped.

use core::f64::consts::PI;

use gyroaid_core::units::{RAD_PER_DEG, STANDARD_GRAVITY_M_S2};
use serde::{Deserialize, Serialize};

use super::SimError;
use super::fft;
use super::noise::NoiseRng;
use crate::vec3::{cross, dot};

/// One sine component.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tone {
    /// Amplitude, in the unit of the waveform (rad/s for a rate, m/s² for a translation).
    pub amplitude: f64,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Phase at t = 0, rad.
    pub phase_rad: f64,
}

/// A scalar signal of time with its derivative (validated, SI units of the quantity).
#[derive(Clone, Debug, PartialEq)]
pub enum Waveform {
    /// A constant value.
    Constant(f64),
    /// A sum of sines plus an offset (a single sine is a one-tone sum).
    MultiSine {
        /// The components.
        tones: Vec<Tone>,
        /// Constant offset.
        offset: f64,
    },
    /// A swept sine.
    Chirp {
        /// Amplitude.
        amplitude: f64,
        /// Start frequency, Hz.
        start_hz: f64,
        /// End frequency, Hz.
        end_hz: f64,
        /// Sweep duration, s.
        duration_s: f64,
        /// Logarithmic (true) or linear (false) sweep.
        logarithmic: bool,
    },
    /// A raised-cosine smoothed step.
    Step {
        /// Value before the step.
        offset: f64,
        /// Size of the step.
        amplitude: f64,
        /// Start of the rise, s.
        time_s: f64,
        /// Duration of the rise, s (> 0).
        rise_time_s: f64,
    },
    /// Stationary Gaussian noise with a tabulated one-sided PSD (unit²/Hz), log-log interpolated.
    Random {
        /// `(frequency_hz, psd)` points, frequencies strictly increasing and positive.
        psd: Vec<(f64, f64)>,
    },
}

impl Default for Waveform {
    fn default() -> Self {
        Waveform::Constant(0.0)
    }
}

impl Waveform {
    /// A single sine `A sin(2πft + φ)`.
    pub fn sine(amplitude: f64, frequency_hz: f64, phase_rad: f64) -> Self {
        Waveform::MultiSine {
            tones: vec![Tone {
                amplitude,
                frequency_hz,
                phase_rad,
            }],
            offset: 0.0,
        }
    }

    /// Value and derivative at `t_s` for the analytic waveforms (`Random` gives zeros).
    pub fn eval(&self, t_s: f64) -> (f64, f64) {
        match self {
            Waveform::Constant(c) => (*c, 0.0),
            Waveform::MultiSine { tones, offset } => {
                let mut v = *offset;
                let mut d = 0.0;
                for tone in tones {
                    let w = 2.0 * PI * tone.frequency_hz;
                    // Reduce the cycle count first so long records keep their phase accuracy.
                    let cycles = tone.frequency_hz * t_s;
                    let arg = 2.0 * PI * (cycles - libm::floor(cycles)) + tone.phase_rad;
                    v += tone.amplitude * libm::sin(arg);
                    d += tone.amplitude * w * libm::cos(arg);
                }
                (v, d)
            }
            &Waveform::Chirp {
                amplitude,
                start_hz,
                end_hz,
                duration_s,
                logarithmic,
            } => {
                let tt = t_s.min(duration_s);
                let (cycles, freq_hz) = if logarithmic {
                    let k = libm::log(end_hz / start_hz) / duration_s;
                    let grow = libm::exp(k * tt);
                    (start_hz * (grow - 1.0) / k, start_hz * grow)
                } else {
                    let rate = (end_hz - start_hz) / duration_s;
                    (start_hz * tt + 0.5 * rate * tt * tt, start_hz + rate * tt)
                };
                let cycles = cycles + end_hz * (t_s - tt);
                let arg = 2.0 * PI * (cycles - libm::floor(cycles));
                (
                    amplitude * libm::sin(arg),
                    amplitude * 2.0 * PI * freq_hz * libm::cos(arg),
                )
            }
            &Waveform::Step {
                offset,
                amplitude,
                time_s,
                rise_time_s,
            } => {
                let s = (t_s - time_s) / rise_time_s;
                if s <= 0.0 {
                    (offset, 0.0)
                } else if s >= 1.0 {
                    (offset + amplitude, 0.0)
                } else {
                    (
                        offset + amplitude * 0.5 * (1.0 - libm::cos(PI * s)),
                        amplitude * PI / (2.0 * rise_time_s) * libm::sin(PI * s),
                    )
                }
            }
            Waveform::Random { .. } => (0.0, 0.0),
        }
    }

    /// The highest frequency the waveform contains, Hz (for the Nyquist check).
    pub fn max_frequency_hz(&self) -> f64 {
        match self {
            Waveform::Constant(_) | Waveform::Step { .. } | Waveform::Random { .. } => 0.0,
            Waveform::MultiSine { tones, .. } => {
                tones.iter().map(|t| t.frequency_hz).fold(0.0, f64::max)
            }
            Waveform::Chirp {
                start_hz, end_hz, ..
            } => start_hz.max(*end_hz),
        }
    }

    /// The tabulated PSD at `frequency_hz` (log-log interpolation, zero outside the table).
    pub fn psd_at(table: &[(f64, f64)], frequency_hz: f64) -> f64 {
        let (Some(first), Some(last)) = (table.first(), table.last()) else {
            return 0.0;
        };
        if frequency_hz < first.0 || frequency_hz > last.0 {
            return 0.0;
        }
        let i = table.partition_point(|p| p.0 <= frequency_hz);
        if i == 0 {
            return first.1;
        }
        if i >= table.len() {
            return last.1;
        }
        let (f0, s0) = table[i - 1];
        let (f1, s1) = table[i];
        if s0 <= 0.0 || s1 <= 0.0 {
            // A zero end point: interpolate linearly instead.
            return s0 + (s1 - s0) * (frequency_hz - f0) / (f1 - f0);
        }
        let x = libm::log(frequency_hz / f0) / libm::log(f1 / f0);
        s0 * libm::pow(s1 / s0, x)
    }

    fn validate(&self, key: &str) -> Result<(), SimError> {
        let bad = |what: &str, value: f64, allowed: &str| SimError::Motion {
            key: format!("{key}.{what}"),
            value,
            allowed: allowed.to_string(),
        };
        let finite = |what: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(bad(what, v, "a finite number"))
            }
        };
        match self {
            Waveform::Constant(c) => finite("value", *c),
            Waveform::MultiSine { tones, offset } => {
                finite("offset", *offset)?;
                for t in tones {
                    finite("amplitude", t.amplitude)?;
                    finite("phase", t.phase_rad)?;
                    if !(t.frequency_hz > 0.0 && t.frequency_hz.is_finite()) {
                        return Err(bad("frequency_hz", t.frequency_hz, "> 0"));
                    }
                }
                Ok(())
            }
            Waveform::Chirp {
                amplitude,
                start_hz,
                end_hz,
                duration_s,
                ..
            } => {
                finite("amplitude", *amplitude)?;
                for (name, v) in [
                    ("start_hz", *start_hz),
                    ("end_hz", *end_hz),
                    ("duration_s", *duration_s),
                ] {
                    if !(v > 0.0 && v.is_finite()) {
                        return Err(bad(name, v, "> 0"));
                    }
                }
                Ok(())
            }
            Waveform::Step {
                offset,
                amplitude,
                time_s,
                rise_time_s,
            } => {
                finite("offset", *offset)?;
                finite("amplitude", *amplitude)?;
                if !(*time_s >= 0.0 && time_s.is_finite()) {
                    return Err(bad("time_s", *time_s, ">= 0"));
                }
                if !(*rise_time_s > 0.0 && rise_time_s.is_finite()) {
                    return Err(bad("rise_time_s", *rise_time_s, "> 0"));
                }
                Ok(())
            }
            Waveform::Random { psd } => {
                if psd.is_empty() {
                    return Err(bad(
                        "psd",
                        f64::NAN,
                        "at least one [frequency_hz, psd] point",
                    ));
                }
                let mut prev = 0.0;
                for &(f, s) in psd {
                    if !(f > prev && f.is_finite()) {
                        return Err(bad("psd.frequency_hz", f, "> 0 and strictly increasing"));
                    }
                    if !(s >= 0.0 && s.is_finite()) {
                        return Err(bad("psd.value", s, ">= 0"));
                    }
                    prev = f;
                }
                Ok(())
            }
        }
    }
}

/// Gravity and the platform's initial attitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gravity {
    /// Magnitude of gravity, m/s².
    pub magnitude_m_s2: f64,
    /// Initial roll (rotation about x), rad.
    pub roll_rad: f64,
    /// Initial pitch (rotation about y, after roll), rad.
    pub pitch_rad: f64,
}

impl Default for Gravity {
    fn default() -> Self {
        Self {
            magnitude_m_s2: STANDARD_GRAVITY_M_S2,
            roll_rad: 0.0,
            pitch_rad: 0.0,
        }
    }
}

impl Gravity {
    /// The gravity vector in the body frame at the initial attitude, m/s².
    pub fn initial_body_m_s2(&self) -> [f64; 3] {
        let (sr, cr) = (libm::sin(self.roll_rad), libm::cos(self.roll_rad));
        let (sp, cp) = (libm::sin(self.pitch_rad), libm::cos(self.pitch_rad));
        let g = self.magnitude_m_s2;
        [g * sp * cr, -g * sr, -g * cp * cr]
    }
}

/// The platform's motion (validated, SI): body rate and origin acceleration per axis, gravity.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Motion {
    /// Body angular rate about x, y, z, rad/s.
    pub rate_rad_s: [Waveform; 3],
    /// Translational acceleration of the origin along x, y, z (body frame), m/s².
    pub translation_m_s2: [Waveform; 3],
    /// Gravity, `None` for a platform in free fall (no gravity).
    pub gravity: Option<Gravity>,
}

impl Motion {
    /// A platform at rest, level, in gravity.
    pub fn stationary() -> Self {
        Self {
            gravity: Some(Gravity::default()),
            ..Self::default()
        }
    }

    /// A level platform in gravity turning with a sine of rate `amplitude_rad_s` at
    /// `frequency_hz` about each of `axes`.
    pub fn sine_rate(axes: &[gyroaid_core::Axis], amplitude_rad_s: f64, frequency_hz: f64) -> Self {
        let mut m = Self::stationary();
        for a in axes {
            m.rate_rad_s[a.index()] = Waveform::sine(amplitude_rad_s, frequency_hz, 0.0);
        }
        m
    }

    /// Checks every waveform (finite values, positive frequencies, an increasing PSD table).
    pub fn validate(&self) -> Result<(), SimError> {
        for (i, w) in self.rate_rad_s.iter().enumerate() {
            w.validate(&format!("rate.{}", AXIS_NAMES[i]))?;
        }
        for (i, w) in self.translation_m_s2.iter().enumerate() {
            w.validate(&format!("translation.{}", AXIS_NAMES[i]))?;
        }
        if let Some(g) = &self.gravity {
            for (name, v) in [
                ("gravity.magnitude_m_s2", g.magnitude_m_s2),
                ("gravity.roll", g.roll_rad),
                ("gravity.pitch", g.pitch_rad),
            ] {
                if !v.is_finite() {
                    return Err(SimError::Motion {
                        key: name.into(),
                        value: v,
                        allowed: "a finite number".into(),
                    });
                }
            }
        }
        Ok(())
    }
}

const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// The kinematic state at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Kinematics {
    /// Body angular rate, rad/s.
    pub rate_rad_s: [f64; 3],
    /// Body angular acceleration, rad/s².
    pub accel_rad_s2: [f64; 3],
    /// Specific force at the origin `f0 = a0 − g_b`, m/s².
    pub specific_force_m_s2: [f64; 3],
}

impl Kinematics {
    /// Specific force at the body point `r_m`: `f0 + α × r + ω × (ω × r)`, m/s².
    #[inline]
    pub fn specific_force_at(&self, r_m: &[f64; 3]) -> [f64; 3] {
        let w = &self.rate_rad_s;
        let tang = cross(&self.accel_rad_s2, r_m);
        let cent = cross(w, &cross(w, r_m));
        [
            self.specific_force_m_s2[0] + tang[0] + cent[0],
            self.specific_force_m_s2[1] + tang[1] + cent[1],
            self.specific_force_m_s2[2] + tang[2] + cent[2],
        ]
    }
}

/// One waveform realized for a record: analytic, or a synthesized table on the half grid.
#[derive(Clone, Debug)]
enum Channel {
    Analytic(Waveform),
    Table { value: Vec<f64>, deriv: Vec<f64> },
}

impl Channel {
    fn realize(
        w: &Waveform,
        half_points: usize,
        half_step_s: f64,
        nyquist_hz: f64,
        seed: u64,
        stream: u64,
    ) -> Self {
        let Waveform::Random { psd } = w else {
            return Channel::Analytic(w.clone());
        };
        let n = half_points.next_power_of_two().max(4);
        let df = 1.0 / (n as f64 * half_step_s);
        // Scale the derivative into the imaginary part so both have similar magnitudes.
        let dscale = 1.0 / (2.0 * PI * nyquist_hz);
        let mut re = vec![0.0; n];
        let mut im = vec![0.0; n];
        let mut rng = NoiseRng::new(seed, stream);
        for m in 1..n / 2 {
            let f = m as f64 * df;
            if f >= nyquist_hz {
                break;
            }
            let s = Waveform::psd_at(psd, f);
            let (a, b) = (rng.normal(), rng.normal());
            if s <= 0.0 {
                continue;
            }
            let c = 0.5 * (s * df).sqrt();
            let (zr, zi) = (c * a, c * b);
            let k = 2.0 * PI * f * dscale;
            // X + iD with D = i 2πf Z (scaled): positive bin Z(1 − k), negative bin conj(Z)(1 + k).
            re[m] = zr * (1.0 - k);
            im[m] = zi * (1.0 - k);
            re[n - m] = zr * (1.0 + k);
            im[n - m] = -zi * (1.0 + k);
        }
        fft::inverse_in_place(&mut re, &mut im);
        re.truncate(half_points);
        im.truncate(half_points);
        im.iter_mut().for_each(|v| *v /= dscale);
        Channel::Table {
            value: re,
            deriv: im,
        }
    }

    #[inline]
    fn at(&self, j: usize, t_s: f64) -> (f64, f64) {
        match self {
            Channel::Analytic(w) => w.eval(t_s),
            Channel::Table { value, deriv } => (value[j], deriv[j]),
        }
    }
}

/// The motion realized for one record, stepped along the half-sample grid `t_j = j T / 2`.
#[derive(Clone, Debug)]
pub struct Trajectory {
    rate: [Channel; 3],
    translation: [Channel; 3],
    gravity_m_s2: Option<[f64; 3]>,
    half_step_s: f64,
    next: usize,
    last: Kinematics,
    half_points: usize,
}

/// Stream numbers of the random motion channels (sensors use small numbers).
const MOTION_STREAM_BASE: u64 = 1 << 32;

impl Trajectory {
    /// Realizes `motion` for `samples` samples at `sample_rate_hz` (random channels drawn from
    /// `seed`). Errors when a waveform's frequency reaches the Nyquist frequency.
    pub fn new(
        motion: &Motion,
        sample_rate_hz: f64,
        samples: usize,
        seed: u64,
    ) -> Result<Self, SimError> {
        motion.validate()?;
        let nyquist_hz = 0.5 * sample_rate_hz;
        for (kind, ws) in [
            ("rate", &motion.rate_rad_s),
            ("translation", &motion.translation_m_s2),
        ] {
            for (i, w) in ws.iter().enumerate() {
                let f = w.max_frequency_hz();
                if f >= nyquist_hz {
                    return Err(SimError::MotionAboveNyquist {
                        key: format!("{kind}.{}", AXIS_NAMES[i]),
                        frequency_hz: f,
                        nyquist_hz,
                    });
                }
            }
        }
        let half_step_s = 0.5 / sample_rate_hz;
        let half_points = 2 * samples.max(1) + 1;
        let mk = |w: &Waveform, stream: u64| {
            Channel::realize(w, half_points, half_step_s, nyquist_hz, seed, stream)
        };
        let rate = [
            mk(&motion.rate_rad_s[0], MOTION_STREAM_BASE),
            mk(&motion.rate_rad_s[1], MOTION_STREAM_BASE + 1),
            mk(&motion.rate_rad_s[2], MOTION_STREAM_BASE + 2),
        ];
        let translation = [
            mk(&motion.translation_m_s2[0], MOTION_STREAM_BASE + 3),
            mk(&motion.translation_m_s2[1], MOTION_STREAM_BASE + 4),
            mk(&motion.translation_m_s2[2], MOTION_STREAM_BASE + 5),
        ];
        Ok(Self {
            rate,
            translation,
            gravity_m_s2: motion.gravity.map(|g| g.initial_body_m_s2()),
            half_step_s,
            next: 0,
            last: Kinematics::default(),
            half_points,
        })
    }

    /// Number of half-grid points available (`2 · samples + 1`).
    pub fn half_points(&self) -> usize {
        self.half_points
    }

    /// Kinematics at the next half-grid point (`t = j T/2`, `j = 0, 1, 2, …`).
    pub fn advance(&mut self) -> Kinematics {
        let j = self.next;
        let t = j as f64 * self.half_step_s;
        let mut k = Kinematics::default();
        let mut a0 = [0.0; 3];
        for i in 0..3 {
            let (w, dw) = self.rate[i].at(j, t);
            k.rate_rad_s[i] = w;
            k.accel_rad_s2[i] = dw;
            a0[i] = self.translation[i].at(j, t).0;
        }
        if let Some(g) = self.gravity_m_s2.as_mut() {
            if j > 0 {
                *g = magnus_step(g, &self.last, &k, self.half_step_s);
            }
            for i in 0..3 {
                k.specific_force_m_s2[i] = a0[i] - g[i];
            }
        } else {
            k.specific_force_m_s2 = a0;
        }
        self.last = k;
        self.next += 1;
        k
    }
}

/// Advances the body-frame gravity vector over one sub-step of length `h` (fourth-order Magnus).
fn magnus_step(g: &[f64; 3], a: &Kinematics, b: &Kinematics, h: f64) -> [f64; 3] {
    let (wa, wb) = (&a.rate_rad_s, &b.rate_rad_s);
    let comm = cross(wa, wb);
    let mut v = [0.0; 3];
    for i in 0..3 {
        let integral =
            0.5 * h * (wa[i] + wb[i]) + h * h / 12.0 * (a.accel_rad_s2[i] - b.accel_rad_s2[i]);
        v[i] = -(integral + h * h / 12.0 * comm[i]);
    }
    rotate(g, &v)
}

/// Rotates `x` by the rotation vector `v` (Rodrigues).
fn rotate(x: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    let th2 = dot(v, v);
    let (s, c) = if th2 < 1e-8 {
        (
            1.0 - th2 / 6.0 + th2 * th2 / 120.0,
            0.5 - th2 / 24.0 + th2 * th2 / 720.0,
        )
    } else {
        let th = th2.sqrt();
        (libm::sin(th) / th, (1.0 - libm::cos(th)) / th2)
    };
    let vx = cross(v, x);
    let vvx = cross(v, &vx);
    [
        x[0] + s * vx[0] + c * vvx[0],
        x[1] + s * vx[1] + c * vvx[1],
        x[2] + s * vx[2] + c * vvx[2],
    ]
}

// ---------------------------------------------------------------------------------------------
// The motion file (what the user types; degrees allowed), converted to `Motion`.

macro_rules! waveform_file {
    ($(#[$doc:meta])* $name:ident, $amp:ident, $off:ident, $psd:ident, $scale:expr) => {
        $(#[$doc])*
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
        pub enum $name {
            /// No motion (zero, or a constant `offset`).
            Static {
                /// Constant value.
                #[serde(default)]
                $off: f64,
            },
            /// `amplitude sin(2π frequency_hz t + phase_deg) + offset`.
            Sine {
                /// Amplitude.
                $amp: f64,
                /// Frequency, Hz.
                frequency_hz: f64,
                /// Phase at t = 0, degrees.
                #[serde(default)]
                phase_deg: f64,
                /// Constant offset.
                #[serde(default)]
                $off: f64,
            },
            /// A sum of sines: equal-length lists of amplitudes, frequencies and (optional) phases.
            MultiSine {
                /// Amplitudes.
                $amp: Vec<f64>,
                /// Frequencies, Hz.
                frequency_hz: Vec<f64>,
                /// Phases at t = 0, degrees (default all 0).
                #[serde(default)]
                phase_deg: Vec<f64>,
                /// Constant offset.
                #[serde(default)]
                $off: f64,
            },
            /// A swept sine from `start_hz` to `end_hz` over `duration_s`.
            Chirp {
                /// Amplitude.
                $amp: f64,
                /// Start frequency, Hz.
                start_hz: f64,
                /// End frequency, Hz.
                end_hz: f64,
                /// Sweep duration, s.
                duration_s: f64,
                /// `"linear"` (default) or `"logarithmic"`.
                #[serde(default)]
                sweep: Sweep,
            },
            /// A step of `amplitude` starting at `time_s`, rising over `rise_time_s`
            /// (raised cosine).
            Step {
                /// Size of the step.
                $amp: f64,
                /// Start of the rise, s.
                time_s: f64,
                /// Rise time, s.
                rise_time_s: f64,
                /// Value before the step.
                #[serde(default)]
                $off: f64,
            },
            /// Gaussian noise with a one-sided PSD table `[[frequency_hz, psd], …]`.
            Random {
                /// PSD points, log-log interpolated, zero outside.
                $psd: Vec<[f64; 2]>,
            },
        }

        impl Default for $name {
            fn default() -> Self {
                $name::Static { $off: 0.0 }
            }
        }

        impl $name {
            /// Converts to a [`Waveform`] in SI units (not yet validated).
            pub fn to_waveform(&self) -> Result<Waveform, SimError> {
                let k: f64 = $scale;
                Ok(match self {
                    $name::Static { $off } => Waveform::Constant($off * k),
                    $name::Sine {
                        $amp,
                        frequency_hz,
                        phase_deg,
                        $off,
                    } => Waveform::MultiSine {
                        tones: vec![Tone {
                            amplitude: $amp * k,
                            frequency_hz: *frequency_hz,
                            phase_rad: phase_deg * RAD_PER_DEG,
                        }],
                        offset: $off * k,
                    },
                    $name::MultiSine {
                        $amp,
                        frequency_hz,
                        phase_deg,
                        $off,
                    } => {
                        if $amp.len() != frequency_hz.len()
                            || !(phase_deg.is_empty() || phase_deg.len() == $amp.len())
                        {
                            return Err(SimError::Motion {
                                key: "multi-sine".into(),
                                value: $amp.len() as f64,
                                allowed: format!(
                                    "as many {} as frequency_hz (and phase_deg, if given)",
                                    stringify!($amp)
                                ),
                            });
                        }
                        Waveform::MultiSine {
                            tones: $amp
                                .iter()
                                .zip(frequency_hz)
                                .enumerate()
                                .map(|(i, (a, f))| Tone {
                                    amplitude: a * k,
                                    frequency_hz: *f,
                                    phase_rad: phase_deg.get(i).copied().unwrap_or(0.0)
                                        * RAD_PER_DEG,
                                })
                                .collect(),
                            offset: $off * k,
                        }
                    }
                    $name::Chirp {
                        $amp,
                        start_hz,
                        end_hz,
                        duration_s,
                        sweep,
                    } => Waveform::Chirp {
                        amplitude: $amp * k,
                        start_hz: *start_hz,
                        end_hz: *end_hz,
                        duration_s: *duration_s,
                        logarithmic: *sweep == Sweep::Logarithmic,
                    },
                    $name::Step {
                        $amp,
                        time_s,
                        rise_time_s,
                        $off,
                    } => Waveform::Step {
                        offset: $off * k,
                        amplitude: $amp * k,
                        time_s: *time_s,
                        rise_time_s: *rise_time_s,
                    },
                    $name::Random { $psd } => Waveform::Random {
                        psd: $psd.iter().map(|p| (p[0], p[1] * k * k)).collect(),
                    },
                })
            }
        }
    };
}

waveform_file!(
    /// A rate waveform as typed in a motion file (degrees per second).
    RateWaveformFile,
    amplitude_deg_s,
    offset_deg_s,
    psd_deg2_s2_per_hz,
    RAD_PER_DEG
);

waveform_file!(
    /// A translational-acceleration waveform as typed in a motion file (m/s²).
    TranslationWaveformFile,
    amplitude_m_s2,
    offset_m_s2,
    psd_m2_s4_per_hz,
    1.0
);

/// Direction of a chirp's sweep.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sweep {
    /// Frequency linear in time.
    #[default]
    Linear,
    /// Frequency exponential in time.
    Logarithmic,
}

/// Per-axis waveforms of a motion file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxesFile<W> {
    /// About / along x.
    #[serde(default)]
    pub x: W,
    /// About / along y.
    #[serde(default)]
    pub y: W,
    /// About / along z.
    #[serde(default)]
    pub z: W,
}

/// Gravity section of a motion file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GravityFile {
    /// Include gravity (default true).
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Magnitude, m/s² (default standard gravity 9.80665).
    #[serde(default = "standard_gravity")]
    pub magnitude_m_s2: f64,
    /// Initial roll about x, degrees.
    #[serde(default)]
    pub roll_deg: f64,
    /// Initial pitch about y (after roll), degrees.
    #[serde(default)]
    pub pitch_deg: f64,
}

fn yes() -> bool {
    true
}

fn standard_gravity() -> f64 {
    STANDARD_GRAVITY_M_S2
}

impl Default for GravityFile {
    fn default() -> Self {
        Self {
            enabled: true,
            magnitude_m_s2: STANDARD_GRAVITY_M_S2,
            roll_deg: 0.0,
            pitch_deg: 0.0,
        }
    }
}

/// A motion file: `[rate.x]`, `[translation.z]`, … tables with a `kind`, and `[gravity]`.
///
/// ```toml
/// [rate.x]
/// kind = "sine"
/// amplitude_deg_s = 1.0
/// frequency_hz = 2.0
///
/// [rate.y]
/// kind = "random"
/// psd_deg2_s2_per_hz = [[0.5, 0.01], [20.0, 0.01], [40.0, 0.0001]]
///
/// [translation.z]
/// kind = "sine"
/// amplitude_m_s2 = 0.5
/// frequency_hz = 30.0
///
/// [gravity]
/// roll_deg = 2.0
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionFile {
    /// Body angular rate per axis.
    #[serde(default)]
    pub rate: AxesFile<RateWaveformFile>,
    /// Translational acceleration of the origin per axis (body frame).
    #[serde(default)]
    pub translation: AxesFile<TranslationWaveformFile>,
    /// Gravity and initial attitude (default: level, standard gravity).
    #[serde(default)]
    pub gravity: GravityFile,
}

impl MotionFile {
    /// Parses a motion file from TOML text (unknown keys are errors).
    pub fn from_toml_str(text: &str) -> Result<Self, SimError> {
        toml::from_str(text).map_err(|e| SimError::MotionFile {
            message: e.message().to_string(),
            line_column: e
                .span()
                .map(|s| crate::platform::line_column(text, s.start)),
        })
    }

    /// Converts to the validated SI [`Motion`].
    pub fn to_motion(&self) -> Result<Motion, SimError> {
        let m = Motion {
            rate_rad_s: [
                self.rate.x.to_waveform()?,
                self.rate.y.to_waveform()?,
                self.rate.z.to_waveform()?,
            ],
            translation_m_s2: [
                self.translation.x.to_waveform()?,
                self.translation.y.to_waveform()?,
                self.translation.z.to_waveform()?,
            ],
            gravity: self.gravity.enabled.then_some(Gravity {
                magnitude_m_s2: self.gravity.magnitude_m_s2,
                roll_rad: self.gravity.roll_deg * RAD_PER_DEG,
                pitch_rad: self.gravity.pitch_deg * RAD_PER_DEG,
            }),
        };
        m.validate()?;
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_derivative_matches_finite_difference() {
        let w = Waveform::Step {
            offset: 1.0,
            amplitude: 2.0,
            time_s: 0.1,
            rise_time_s: 0.05,
        };
        for t in [0.11, 0.125, 0.14] {
            let h = 1e-6;
            let fd = (w.eval(t + h).0 - w.eval(t - h).0) / (2.0 * h);
            assert!((fd - w.eval(t).1).abs() < 1e-5);
        }
        assert_eq!(w.eval(0.0), (1.0, 0.0));
        assert_eq!(w.eval(1.0), (3.0, 0.0));
    }

    #[test]
    fn chirp_derivative_matches_finite_difference() {
        for logarithmic in [false, true] {
            let w = Waveform::Chirp {
                amplitude: 0.3,
                start_hz: 1.0,
                end_hz: 40.0,
                duration_s: 2.0,
                logarithmic,
            };
            for t in [0.3, 1.7, 2.5] {
                let h = 1e-7;
                let fd = (w.eval(t + h).0 - w.eval(t - h).0) / (2.0 * h);
                assert!((fd - w.eval(t).1).abs() < 1e-5 * 0.3 * 2.0 * PI * 40.0);
            }
        }
    }

    #[test]
    fn psd_table_interpolates_log_log() {
        let t = [(1.0, 1.0), (100.0, 1e-4)];
        assert!((Waveform::psd_at(&t, 10.0) - 1e-2).abs() < 1e-15);
        assert_eq!(Waveform::psd_at(&t, 0.5), 0.0);
        assert_eq!(Waveform::psd_at(&t, 101.0), 0.0);
    }

    #[test]
    fn rotation_keeps_length() {
        let g = rotate(&[0.0, 0.0, -9.8], &[0.3, -0.2, 0.1]);
        assert!((dot(&g, &g).sqrt() - 9.8).abs() < 1e-14);
    }
}
