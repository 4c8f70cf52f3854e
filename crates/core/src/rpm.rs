//! RPM-harmonic notches: notches at the harmonics of every motor's rotation frequency, moved
//! sample by sample by the motor frequencies the ESCs report (bidirectional DShot telemetry),
//! after Betaflight's `rpm_filter.c`.
//!
//! For motor `m` at `f_m` Hz and harmonic `h = 1 … HARMONICS` the notch sits at `h·f_m`, clamped
//! to `[min_hz, max_hz]` with `max_hz = 0.48 fs`. Its output is blended with its input by a
//! weight that fades the notch in over `fade_range_hz` above `min_hz`,
//!
//! ```text
//! w = clamp((h f_m − min_hz) / fade_range_hz, 0, 1),   y = w · notch(x) + (1 − w) · x
//! ```
//!
//! so a slow motor (or one stopped) does not leave a deep notch in the control band. A harmonic
//! above `max_hz` is switched off (`w = 0`; Betaflight keeps it pinned at its ceiling): a notch
//! just below Nyquist removes nothing the lowpasses have not. Each notch runs whatever its
//! weight, so fading it back in has no transient. The motor frequencies may first go through a
//! PT1 (`motor_lpf_hz`, Betaflight's `rpm_filter_lpf_hz`), which smooths telemetry steps.
//!
//! The notches use the bilinear design of [`notch`](crate::notch) at `Q` (Betaflight's uses
//! `α = sin w0/(2Q)`, see there), in direct form I. A missing (non-finite) motor frequency keeps
//! that motor's notches where they were. Betaflight updates one notch per loop iteration;
//! here [`RpmNotch::step_rpm`] redesigns all `MOTORS × HARMONICS` notches (one `tan` and one
//! `cos` each), a bounded cost per sample.

use crate::biquad::Biquad;
use crate::error::{Error, count_in, non_negative, positive};
use crate::filter::RateFilter;
use crate::notch;
use crate::real::Real;
use crate::response::{Evaluator, Response};

/// The settings of an [`RpmNotch`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RpmNotchConfig {
    /// The sample rate of the gyro, Hz.
    pub sample_rate_hz: f64,
    /// Quality factor of each notch, `centre / bandwidth` (Betaflight's `rpm_filter_q / 100`).
    pub q: f64,
    /// Below this harmonic frequency a notch is off, Hz.
    pub min_hz: f64,
    /// The band above `min_hz` over which a notch fades in, Hz (0: on at once).
    pub fade_range_hz: f64,
    /// Cutoff of the PT1 on the motor frequencies, Hz; `None` takes them as they come.
    pub motor_lpf_hz: Option<f64>,
}

impl RpmNotchConfig {
    /// Betaflight's defaults (4.3 and later): `Q = 5` (`rpm_filter_q = 500`), 100 Hz minimum,
    /// 50 Hz fade, motor frequencies through a 150 Hz PT1; three harmonics
    /// (`RpmNotch<T, 4, 3>` for a quadcopter).
    pub fn betaflight(sample_rate_hz: f64) -> Self {
        Self {
            sample_rate_hz,
            q: 5.0,
            min_hz: 100.0,
            fade_range_hz: 50.0,
            motor_lpf_hz: Some(150.0),
        }
    }
}

/// Notches at `HARMONICS` harmonics of each of `MOTORS` motors (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RpmNotch<T, const MOTORS: usize, const HARMONICS: usize> {
    sample_rate_hz: T,
    q: T,
    min_hz: T,
    max_hz: T,
    fade_rcp_hz: T,
    motor_k: T,
}

/// The state of an [`RpmNotch`]: smoothed motor frequencies and every notch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RpmNotchState<T, const MOTORS: usize, const HARMONICS: usize> {
    motor_hz: [T; MOTORS],
    weight: [[T; HARMONICS]; MOTORS],
    sections: [[Biquad<T>; HARMONICS]; MOTORS],
    delay: [[[T; 4]; HARMONICS]; MOTORS],
}

impl<T: Real, const M: usize, const H: usize> RpmNotchState<T, M, H> {
    /// The motor frequencies the notches follow (after the PT1), Hz.
    pub fn motor_hz(&self) -> &[T; M] {
        &self.motor_hz
    }

    /// The weight of each notch, `[motor][harmonic − 1]`.
    pub fn weights(&self) -> &[[T; H]; M] {
        &self.weight
    }
}

impl<T: Real, const M: usize, const H: usize> RpmNotch<T, M, H> {
    /// The filter for `config`. `MOTORS` must be 1 to 8 and `HARMONICS` 1 to 6; `min_hz` must
    /// lie below `0.48 fs`.
    pub fn new(config: RpmNotchConfig) -> Result<Self, Error> {
        count_in("MOTORS", M, 1, 8)?;
        count_in("HARMONICS", H, 1, 6)?;
        let fs = positive("sample_rate_hz", config.sample_rate_hz)?;
        let max_hz = 0.48 * fs;
        let (q, min_hz, _) = notch::check_range(config.q, config.min_hz, max_hz, fs)?;
        let fade = non_negative("fade_range_hz", config.fade_range_hz)?;
        let motor_k = match config.motor_lpf_hz {
            None => 1.0,
            Some(fc) => {
                let fc = positive("motor_lpf_hz", fc)?;
                let omega = core::f64::consts::TAU * fc / fs;
                omega / (omega + 1.0)
            }
        };
        Ok(Self {
            sample_rate_hz: T::from_f64(fs),
            q: T::from_f64(q),
            min_hz: T::from_f64(min_hz),
            max_hz: T::from_f64(max_hz),
            fade_rcp_hz: if fade > 0.0 {
                T::from_f64(1.0 / fade)
            } else {
                T::infinity()
            },
            motor_k: T::from_f64(motor_k),
        })
    }

    /// The highest notch centre, `0.48 fs`, Hz.
    pub fn max_hz(&self) -> T {
        self.max_hz
    }

    /// A state whose delay lines hold `rate_rad_s` and whose notches already sit at the motor
    /// frequencies `motor_hz` (the PT1 on them settled there): a log starts without the
    /// transient of notches sweeping up from rest. A non-finite motor frequency leaves that
    /// motor at rest, its notches off.
    pub fn start_at(&self, rate_rad_s: T, motor_hz: &[T; M]) -> RpmNotchState<T, M, H> {
        let mut state = self.start(rate_rad_s);
        for (m, &f) in motor_hz.iter().enumerate() {
            if f.is_finite() {
                state.motor_hz[m] = f;
                self.place(&mut state, m);
            }
        }
        state
    }

    /// Moves motor `m`'s notches to the harmonics of its (smoothed) frequency.
    fn place(&self, state: &mut RpmNotchState<T, M, H>, m: usize) {
        let smoothed = state.motor_hz[m];
        for h in 0..H {
            let centre = smoothed * T::from_f64((h + 1) as f64);
            let w = if centre > self.max_hz {
                T::zero()
            } else {
                ((centre - self.min_hz) * self.fade_rcp_hz)
                    .max(T::zero())
                    .min(T::one())
            };
            // With a zero fade the ratio is ±∞, or NaN (0·∞) exactly at `min_hz`;
            // `max`/`min` make that 0 or 1, never NaN.
            state.weight[m][h] = w;
            let c = centre.max(self.min_hz).min(self.max_hz);
            state.sections[m][h] = notch::section(c, self.q, self.sample_rate_hz);
        }
    }

    /// One gyro sample with the motor frequencies of the same instant, Hz: moves the notches,
    /// then filters. A non-finite gyro sample gives NaN (the notches still move).
    pub fn step_rpm(
        &self,
        state: &mut RpmNotchState<T, M, H>,
        gyro_rad_s: T,
        motor_hz: &[T; M],
    ) -> T {
        for m in 0..M {
            let f = motor_hz[m];
            if !f.is_finite() {
                continue;
            }
            state.motor_hz[m] = state.motor_hz[m] + self.motor_k * (f - state.motor_hz[m]);
            self.place(state, m);
        }
        self.filter(state, gyro_rad_s)
    }

    /// The notches as they stand, applied to one sample.
    fn filter(&self, state: &mut RpmNotchState<T, M, H>, gyro_rad_s: T) -> T {
        if !gyro_rad_s.is_finite() {
            return T::nan();
        }
        let mut v = gyro_rad_s;
        for m in 0..M {
            for h in 0..H {
                let y = state.sections[m][h].step(&mut state.delay[m][h], v);
                let w = state.weight[m][h];
                v = w * y + (T::one() - w) * v;
            }
        }
        v
    }

    /// The response of the notches as they stand in `state` at `freq_hz`: each weighted notch
    /// is `(w·b(z) + (1 − w)·a(z)) / a(z)`.
    pub fn response_in(&self, state: &RpmNotchState<T, M, H>, freq_hz: T) -> Response<T> {
        let mut e = Evaluator::new(freq_hz, self.sample_rate_hz);
        for m in 0..M {
            for h in 0..H {
                let s = state.sections[m][h];
                let w = state.weight[m][h];
                let a = [T::one(), s.a[0], s.a[1]];
                let u = T::one() - w;
                e.factor(
                    [
                        w * s.b[0] + u * a[0],
                        w * s.b[1] + u * a[1],
                        w * s.b[2] + u * a[2],
                    ],
                    a,
                );
            }
        }
        e.finish(freq_hz, self.sample_rate_hz)
    }
}

/// The RPM notches as a gyro-only rate filter without motor input: [`step`](RateFilter::step)
/// filters with the notches where the last [`RpmNotch::step_rpm`] left them. Started at a rate
/// the motors are at rest, every notch off, so the analytic response through the trait is 1;
/// [`RpmNotch::response_in`] gives that of a running state.
impl<T: Real, const M: usize, const H: usize> RateFilter<T> for RpmNotch<T, M, H> {
    type State = RpmNotchState<T, M, H>;

    fn step(&self, state: &mut Self::State, gyro_rad_s: T, _accel_rad_s2: T) -> T {
        self.filter(state, gyro_rad_s)
    }

    fn start(&self, rate_rad_s: T) -> Self::State {
        let s = notch::section(self.min_hz, self.q, self.sample_rate_hz);
        RpmNotchState {
            motor_hz: [T::zero(); M],
            weight: [[T::zero(); H]; M],
            sections: [[s; H]; M],
            delay: [[[rate_rad_s; 4]; H]; M],
        }
    }

    fn sample_rate_hz(&self) -> T {
        self.sample_rate_hz
    }

    fn uses_acceleration(&self) -> bool {
        false
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.response_in(&self.start(T::zero()), freq_hz)
    }
}
