//! Sensor faults: a rate filter that detects a failing accelerometer or gyro and falls back to
//! the gyro alone, without a transient, and returns when the sensor recovers.
//!
//! [`GuardedRate`] wraps the paper's filter ([`RateKalman`]) with three detectors, all constant
//! time and without buffers (exponential windows):
//!
//! * **Innovation statistics.** In normal operation the normalized innovation
//!   `ν_n = (z − x⁻)/√(P⁻ + R)` is white with unit variance. An exponential window of length
//!   `W` (`λ = 2/(W + 1)`) tracks its mean `m` and mean square `v`. A biased, drifting or stuck
//!   acceleration shows in the mean: `m² (2 − λ)/λ > mean_threshold` (chi-square, one degree of
//!   freedom, for unit white noise); a noisy one in the mean square: `v > variance_threshold`.
//! * **Consistency with the gyro.** While in fallback the filter cannot use its own
//!   innovations, so the same two statistics are kept on the shadow innovation
//!   `z_k − z_{k−1} − T α_k` (the acceleration against the gyro's own increment), normalized by
//!   `√(2R + T²Q)`; the accelerometer is taken back only when they have been in bounds for
//!   `recovery_samples` samples in a row.
//! * **Health of the inputs.** A NaN acceleration for `dead_samples` samples in a row, or the
//!   caller's flag that the accelerometers are unhealthy ([`AccelHealth`] tells stuck and
//!   saturated channels), is a fault at once. A gyro sample at or beyond `gyro_range_rad_s` is
//!   saturated: the update is skipped (the rate follows the acceleration alone) and counted; a
//!   gyro spike is rejected by the innovation gate of the wrapped filter.
//!
//! In fallback the output is the gyro, passed through or through a PT1 low-pass started at the
//! last output ([`Fallback`]). The Kalman filter keeps running in the shadow, so on recovery it
//! has converged again; neither switch makes a step larger than the gyro's own noise.

use num_traits::Float;

use crate::error::{Error, positive};
use crate::filter::RateFilter;
use crate::kalman::{RateKalman, RateKalmanConfig, RateState};
use crate::pt1::{Pt1, Pt1State};
use crate::real::Real;
use crate::response::Response;

/// What the filter does while the accelerometers are out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fallback {
    /// The gyro as it is.
    PassThrough,
    /// The gyro through a PT1 low-pass with this cutoff, Hz.
    LowPass {
        /// Cutoff, Hz.
        cutoff_hz: f64,
    },
}

/// Parameters of a [`GuardedRate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardConfig {
    /// The wrapped filter. Set its `innovation_gate` to reject gyro spikes.
    pub filter: RateKalmanConfig,
    /// Length `W` of the exponential windows, samples (≥ 2).
    pub window_samples: f64,
    /// Threshold on the windowed innovation mean, chi-square with one degree of freedom
    /// (e.g. 30: a false alarm every ~10⁷ windows).
    pub mean_threshold: f64,
    /// Threshold on the windowed mean square of the normalized innovation (1 when healthy;
    /// e.g. 4).
    pub variance_threshold: f64,
    /// A normalized innovation beyond this many standard deviations for `jump_samples` samples
    /// in a row is a fault at once (a sudden bias or a stuck reading under motion); e.g. 5.
    pub jump_sigma: f64,
    /// Consecutive samples beyond `jump_sigma`.
    pub jump_samples: u32,
    /// Consecutive NaN accelerations that make the accelerometers dead.
    pub dead_samples: u32,
    /// Consecutive healthy samples, in fallback, before the accelerometers are taken back.
    pub recovery_samples: u32,
    /// Gyro full scale, rad/s: samples with `|z| ≥` this are saturated (`f64::INFINITY`: off).
    pub gyro_range_rad_s: f64,
    /// What to output while the accelerometers are out.
    pub fallback: Fallback,
}

impl GuardConfig {
    /// Defaults for a filter: 200-sample windows, thresholds 30 (mean) and 4 (mean square),
    /// 5 NaN samples for a dead sensor, 400 samples to recover, no gyro range, pass-through.
    pub fn new(filter: RateKalmanConfig) -> Self {
        Self {
            filter,
            window_samples: 200.0,
            mean_threshold: 30.0,
            variance_threshold: 4.0,
            jump_sigma: 5.0,
            jump_samples: 3,
            dead_samples: 5,
            recovery_samples: 400,
            gyro_range_rad_s: f64::INFINITY,
            fallback: Fallback::PassThrough,
        }
    }
}

/// Why the accelerometers were taken out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaultKind {
    /// The windowed innovation mean left its bounds (bias, drift, stuck reading under motion).
    InnovationMean,
    /// The windowed innovation mean square left its bounds (a noisy sensor).
    InnovationVariance,
    /// Several innovations in a row beyond `jump_sigma` (a sudden fault).
    InnovationJump,
    /// NaN accelerations for `dead_samples` samples.
    Dead,
    /// The caller flagged the accelerometers as unhealthy (stuck, saturated).
    Flagged,
}

/// Counters of a [`GuardedRate`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct FaultCounts {
    /// Faults detected by the innovation mean.
    pub innovation_mean: u32,
    /// Faults detected by the innovation mean square.
    pub innovation_variance: u32,
    /// Faults detected by consecutive large innovations.
    pub innovation_jump: u32,
    /// Dead-accelerometer faults.
    pub dead: u32,
    /// Faults flagged by the caller.
    pub flagged: u32,
    /// Recoveries (returns to the Kalman filter).
    pub recoveries: u32,
    /// Samples spent in fallback.
    pub fallback_samples: u64,
    /// Saturated gyro samples.
    pub gyro_saturated: u32,
    /// Gyro samples rejected by the innovation gate (spikes).
    pub gyro_rejected: u32,
}

/// The mode of a [`GuardedRate`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// The Kalman filter runs on gyro and acceleration.
    Normal,
    /// The accelerometers are out; the output is the gyro (with the fallback filter).
    Fallback(FaultKind),
}

/// Exponentially windowed mean and mean square of a normalized statistic.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
struct Window<T> {
    mean: T,
    mean_square: T,
}

impl<T: Real> Window<T> {
    fn push(&mut self, lambda: T, v: T) {
        self.mean = self.mean + lambda * (v - self.mean);
        self.mean_square = self.mean_square + lambda * (v * v - self.mean_square);
    }
    fn reset(&mut self) {
        self.mean = T::zero();
        self.mean_square = T::one();
    }
}

/// The recovery test uses the mean threshold divided by this (hysteresis).
const RECOVERY_MARGIN: f64 = 3.0;
/// Largest windowed mean square of the normalized shadow innovation for a healthy
/// accelerometer (1 on average; a noisy accelerometer raises it).
const SHADOW_MEAN_SQUARE_LIMIT: f64 = 1.25;

/// The fault-tolerant rate filter (configuration; its estimate is a [`GuardState`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardedRate<T> {
    kalman: RateKalman<T>,
    lambda: T,
    /// `(2 − λ)/λ`: turns a windowed mean of unit white noise into a chi-square statistic.
    mean_scale: T,
    mean_threshold: T,
    variance_threshold: T,
    jump_sigma: T,
    jump_samples: u32,
    dead_samples: u32,
    recovery_samples: u32,
    gyro_range: T,
    shadow_sigma: T,
    /// Standard deviation of the windowed shadow mean for a healthy accelerometer (the gyro
    /// increments telescope, so it is about `λ√(2R)/σ_s`, far below the innovations').
    shadow_mean_sigma: T,
    fallback: Option<Pt1<T>>,
}

/// The state of a [`GuardedRate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardState<T> {
    /// The wrapped filter's estimate.
    pub kalman: RateState<T>,
    /// The current mode.
    pub mode: Mode,
    /// Counters.
    pub counts: FaultCounts,
    /// Last output, rad/s.
    pub output: T,
    innovations: Window<T>,
    shadow: Window<T>,
    nan_run: u32,
    jump_run: u32,
    healthy_run: u32,
    last_gyro: T,
    low_pass: Pt1State<T>,
}

impl<T: Real> GuardedRate<T> {
    /// Validates the configuration (errors name the field).
    pub fn new(config: GuardConfig) -> Result<Self, Error> {
        let kalman = RateKalman::new(config.filter)?;
        let w = positive("window_samples", config.window_samples)?;
        if w < 2.0 {
            return Err(Error::OutOfRange {
                parameter: "window_samples",
                value: w,
                min: 2.0,
                max: f64::INFINITY,
            });
        }
        positive("mean_threshold", config.mean_threshold)?;
        let variance_threshold = positive("variance_threshold", config.variance_threshold)?;
        if variance_threshold <= 1.0 {
            return Err(Error::OutOfRange {
                parameter: "variance_threshold",
                value: variance_threshold,
                min: 1.0,
                max: f64::INFINITY,
            });
        }
        if config.gyro_range_rad_s.is_nan() || config.gyro_range_rad_s <= 0.0 {
            return Err(Error::NotPositive {
                parameter: "gyro_range_rad_s",
                value: config.gyro_range_rad_s,
            });
        }
        let fs = 1.0 / config.filter.sample_period_s;
        let fallback = match config.fallback {
            Fallback::PassThrough => None,
            Fallback::LowPass { cutoff_hz } => Some(Pt1::new(cutoff_hz, fs)?),
        };
        let lambda = 2.0 / (w + 1.0);
        let r = config.filter.r;
        let q_step = config.filter.q_per_step();
        let shadow_var = 2.0 * r + q_step;
        let shadow_mean_var =
            (lambda * lambda * 2.0 * r + lambda / (2.0 - lambda) * q_step) / shadow_var;
        let jump_sigma = positive("jump_sigma", config.jump_sigma)?;
        Ok(Self {
            kalman,
            lambda: T::from_f64(lambda),
            mean_scale: T::from_f64((2.0 - lambda) / lambda),
            mean_threshold: T::from_f64(config.mean_threshold),
            variance_threshold: T::from_f64(variance_threshold),
            jump_sigma: T::from_f64(jump_sigma),
            jump_samples: config.jump_samples.max(1),
            dead_samples: config.dead_samples.max(1),
            recovery_samples: config.recovery_samples.max(1),
            gyro_range: T::from_f64(config.gyro_range_rad_s),
            shadow_sigma: T::from_f64(Float::sqrt(shadow_var)),
            shadow_mean_sigma: T::from_f64(Float::sqrt(shadow_mean_var)),
            fallback,
        })
    }

    /// The wrapped filter.
    pub fn kalman(&self) -> &RateKalman<T> {
        &self.kalman
    }

    /// A state starting at rate `x0` in normal mode, at the steady-state variance.
    pub fn state(&self, x0: T) -> GuardState<T> {
        let mut innovations = Window::default();
        innovations.reset();
        let mut shadow = Window::default();
        shadow.reset();
        GuardState {
            kalman: self.kalman.steady_state_start(x0),
            mode: Mode::Normal,
            counts: FaultCounts::default(),
            output: x0,
            innovations,
            shadow,
            nan_run: 0,
            jump_run: 0,
            healthy_run: 0,
            last_gyro: x0,
            low_pass: Pt1State { y: x0 },
        }
    }

    fn enter_fallback(&self, s: &mut GuardState<T>, kind: FaultKind) {
        match kind {
            FaultKind::InnovationMean => s.counts.innovation_mean += 1,
            FaultKind::InnovationVariance => s.counts.innovation_variance += 1,
            FaultKind::InnovationJump => s.counts.innovation_jump += 1,
            FaultKind::Dead => s.counts.dead += 1,
            FaultKind::Flagged => s.counts.flagged += 1,
        }
        s.mode = Mode::Fallback(kind);
        s.healthy_run = 0;
        s.jump_run = 0;
        s.shadow.reset();
        s.low_pass = Pt1State { y: s.output };
    }

    /// One step: gyro rate (rad/s), angular acceleration (rad/s²) and whether the caller
    /// considers the accelerometers healthy (see [`AccelHealth`]); returns the rate, rad/s.
    #[inline]
    pub fn step(
        &self,
        s: &mut GuardState<T>,
        gyro_rad_s: T,
        accel_rad_s2: T,
        accel_healthy: bool,
    ) -> T {
        let saturated = gyro_rad_s.abs() >= self.gyro_range;
        let gyro = if saturated {
            s.counts.gyro_saturated = s.counts.gyro_saturated.saturating_add(1);
            T::nan()
        } else {
            gyro_rad_s
        };
        s.nan_run = if accel_rad_s2.is_nan() {
            s.nan_run.saturating_add(1)
        } else {
            0
        };
        // Shadow statistic: the acceleration against the gyro's own increment.
        let t = self.kalman.sample_period_s();
        if !gyro.is_nan() && !s.last_gyro.is_nan() && !accel_rad_s2.is_nan() {
            let v = (gyro - s.last_gyro - t * accel_rad_s2) / self.shadow_sigma;
            s.shadow.push(self.lambda, v);
        }
        match s.mode {
            Mode::Normal => {
                if !accel_healthy {
                    self.enter_fallback(s, FaultKind::Flagged);
                } else if s.nan_run >= self.dead_samples {
                    self.enter_fallback(s, FaultKind::Dead);
                }
            }
            Mode::Fallback(_) => {
                let healthy = accel_healthy
                    && s.nan_run == 0
                    // Hysteresis: the way back is stricter than the way out.
                    && (s.shadow.mean / self.shadow_mean_sigma).powi(2) * T::from_f64(RECOVERY_MARGIN)
                        <= self.mean_threshold
                    && s.shadow.mean_square <= T::from_f64(SHADOW_MEAN_SQUARE_LIMIT);
                s.healthy_run = if healthy {
                    s.healthy_run.saturating_add(1)
                } else {
                    0
                };
                if s.healthy_run >= self.recovery_samples {
                    // Back to the Kalman filter. It kept running in the shadow, so after
                    // `recovery_samples` healthy samples it has forgotten the fault.
                    s.mode = Mode::Normal;
                    s.counts.recoveries += 1;
                    s.innovations.reset();
                    s.jump_run = 0;
                }
            }
        }
        let out = match s.mode {
            Mode::Normal => {
                let x_prior = s.kalman.x
                    + if accel_rad_s2.is_nan() {
                        T::zero()
                    } else {
                        t * accel_rad_s2
                    };
                let p_prior = s.kalman.p + self.kalman.q_per_step();
                let rejected_before = s.kalman.rejected;
                let x = self.kalman.step(&mut s.kalman, gyro, accel_rad_s2);
                if s.kalman.rejected > rejected_before {
                    s.counts.gyro_rejected = s.counts.gyro_rejected.saturating_add(1);
                } else if !gyro.is_nan() && !accel_rad_s2.is_nan() {
                    let nu = (gyro - x_prior) / (p_prior + self.kalman.r()).sqrt();
                    s.innovations.push(self.lambda, nu);
                    s.jump_run = if nu.abs() > self.jump_sigma {
                        s.jump_run + 1
                    } else {
                        0
                    };
                    let w = s.innovations;
                    if s.jump_run >= self.jump_samples {
                        self.enter_fallback(s, FaultKind::InnovationJump);
                    } else if w.mean * w.mean * self.mean_scale > self.mean_threshold {
                        self.enter_fallback(s, FaultKind::InnovationMean);
                    } else if w.mean_square > self.variance_threshold {
                        self.enter_fallback(s, FaultKind::InnovationVariance);
                    }
                }
                if matches!(s.mode, Mode::Fallback(_)) {
                    // Detected on this sample: output the gyro already.
                    self.fallback_output(s, gyro)
                } else {
                    x
                }
            }
            Mode::Fallback(_) => {
                // The Kalman filter runs on in the shadow (its output unused) so that it is
                // converged when the accelerometers come back; while they are unhealthy it is
                // held at the output, so a faulty acceleration cannot drive it away (or lock it
                // out behind its own innovation gate).
                if s.healthy_run == 0 {
                    let counts = (
                        s.kalman.rejected,
                        s.kalman.missing_gyro,
                        s.kalman.missing_accel,
                    );
                    s.kalman = self.kalman.steady_state_start(s.output);
                    (
                        s.kalman.rejected,
                        s.kalman.missing_gyro,
                        s.kalman.missing_accel,
                    ) = counts;
                } else {
                    self.kalman.step(&mut s.kalman, gyro, accel_rad_s2);
                }
                self.fallback_output(s, gyro)
            }
        };
        if matches!(s.mode, Mode::Fallback(_)) {
            s.counts.fallback_samples += 1;
        }
        if !gyro.is_nan() {
            s.last_gyro = gyro;
        }
        s.output = out;
        out
    }

    fn fallback_output(&self, s: &mut GuardState<T>, gyro: T) -> T {
        if gyro.is_nan() {
            return s.output; // hold through a missing or saturated gyro sample
        }
        match &self.fallback {
            None => gyro,
            Some(f) => f.process(&mut s.low_pass, gyro),
        }
    }
}

/// The guarded filter as a rate filter, with the accelerometers taken as healthy in every step
/// (give their health through [`GuardedRate::step`]); a NaN acceleration still counts toward a
/// dead sensor. Gain, crossover and responses are the wrapped Kalman filter's, the normal mode.
/// [`counts`](RateFilter::counts) is `None`: the state's [`FaultCounts`] say more.
impl<T: Real> RateFilter<T> for GuardedRate<T> {
    type State = GuardState<T>;

    #[inline]
    fn step(&self, state: &mut GuardState<T>, gyro_rad_s: T, accel_rad_s2: T) -> T {
        GuardedRate::step(self, state, gyro_rad_s, accel_rad_s2, true)
    }

    fn start(&self, rate_rad_s: T) -> GuardState<T> {
        self.state(rate_rad_s)
    }

    fn sample_rate_hz(&self) -> T {
        self.kalman.sample_rate_hz()
    }

    fn uses_acceleration(&self) -> bool {
        true
    }

    fn steady_gain(&self) -> Option<T> {
        self.kalman.steady_gain()
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.kalman.gyro_path_response(freq_hz)
    }

    fn accel_response(&self, freq_hz: T) -> Option<Response<T>> {
        Some(self.kalman.accel_path_response(freq_hz))
    }
}

/// Health of individual accelerometer channels: stuck (the same reading, bit for bit, for
/// `stuck_samples` samples in a row) or saturated (`|a| ≥ range`). Up to `N` channels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelHealth<T, const N: usize> {
    stuck_samples: u32,
    range_m_s2: T,
    last: [T; N],
    repeats: [u32; N],
    /// Stuck events seen per channel.
    pub stuck_events: [u32; N],
    /// Saturated samples seen per channel.
    pub saturated_samples: [u32; N],
}

impl<T: Real, const N: usize> AccelHealth<T, N> {
    /// A monitor: `stuck_samples` ≥ 2, `range_m_s2` the full scale (`f64::INFINITY`: off).
    pub fn new(stuck_samples: u32, range_m_s2: f64) -> Result<Self, Error> {
        if stuck_samples < 2 {
            return Err(Error::OutOfRange {
                parameter: "stuck_samples",
                value: f64::from(stuck_samples),
                min: 2.0,
                max: f64::from(u32::MAX),
            });
        }
        if range_m_s2.is_nan() || range_m_s2 <= 0.0 {
            return Err(Error::NotPositive {
                parameter: "range_m_s2",
                value: range_m_s2,
            });
        }
        Ok(Self {
            stuck_samples,
            range_m_s2: T::from_f64(range_m_s2),
            last: [T::nan(); N],
            repeats: [0; N],
            stuck_events: [0; N],
            saturated_samples: [0; N],
        })
    }

    /// Checks one sample of readings (m/s², at most `N`); true when every channel is healthy.
    pub fn check(&mut self, readings_m_s2: &[T]) -> bool {
        let mut ok = true;
        for (i, &a) in readings_m_s2.iter().enumerate().take(N) {
            if a == self.last[i] {
                self.repeats[i] = self.repeats[i].saturating_add(1);
                if self.repeats[i] + 1 == self.stuck_samples {
                    self.stuck_events[i] += 1;
                }
            } else {
                self.repeats[i] = 0;
            }
            self.last[i] = a;
            if self.repeats[i] + 1 >= self.stuck_samples {
                ok = false;
            }
            if a.abs() >= self.range_m_s2 {
                self.saturated_samples[i] = self.saturated_samples[i].saturating_add(1);
                ok = false;
            }
        }
        ok
    }
}
