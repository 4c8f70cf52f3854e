//! The model filter of one axis: designed from the platform's sensors for an objective, run
//! over records by the core's `ModelKalman`.
//!
//! # Objectives
//!
//! No single tuning wins every metric (`docs/optimal-filter.md` has the numbers), so the filter
//! is designed for one of:
//!
//! * [`Objective::Rate`]: the least rate error for a stated motion prior, the angular
//!   acceleration a random walk of jerk density `N_j` (default
//!   [`DEFAULT_JERK_DENSITY_RAD_S3_RT_HZ`](super::model::DEFAULT_JERK_DENSITY_RAD_S3_RT_HZ), the
//!   prior that meets the reference motion M1 at its upper corner);
//! * [`Objective::Noise`]: the paper's figure of merit, the lowest static noise level, subject
//!   to the paper's promise of little lag: the smallest `N_j` (so the lowest level; the level
//!   rises with `N_j`) whose response to the highest test sine (15 Hz) is within 0.5 % in
//!   amplitude and 0.1 ms in delay;
//! * [`Objective::Los`]: the least noise-driven line-of-sight jitter of the stabilization loop
//!   at its nominal gain: `N_j` and a factor `s_a ≥ 1` on the accelerometer noise the model
//!   assumes are searched (golden section in their logarithms, coordinate by coordinate) to
//!   minimize the loop's analytic jitter, with the static level held at or below the raw
//!   gyro's (a filter should not pass the motor more noise than the gyro it filters). The
//!   factor moves the gyro/accelerometer crossover up,
//!   out of the 1–10 Hz band that the `1/f²` of the LOS angle weights most, where integrated
//!   accelerometer noise exceeds the gyro's own.

use std::sync::Arc;

use gyroaid_core::Axis;
use gyroaid_core::model_kalman::{DiscreteModel as CoreModel, ModelKalman};
use serde::Serialize;

use super::OptimalError;
use super::discrete::{DiscreteModel, SteadyFilter};
use super::lti::Lti;
use super::metrics::{Estimator, Scenario};
use super::model::{AxisSensors, ContinuousModel, DEFAULT_JERK_DENSITY_RAD_S3_RT_HZ, MotionPrior};

/// What the model filter is tuned for (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// Least rate error for the motion prior.
    #[default]
    Rate,
    /// Lowest static noise level that still tracks the 15 Hz test sine.
    Noise,
    /// Least noise-driven LOS jitter of the stabilization loop.
    Los,
}

impl Objective {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Objective::Rate => "rate",
            Objective::Noise => "noise",
            Objective::Los => "los",
        }
    }
}

impl std::fmt::Display for Objective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Objective {
    type Err = String;

    /// `rate`, `noise` or `los`, any case.
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "rate" => Ok(Objective::Rate),
            "noise" => Ok(Objective::Noise),
            "los" => Ok(Objective::Los),
            _ => Err(format!("objective {s:?} is not one of rate, noise, los")),
        }
    }
}

/// Amplitude tolerance of the [`Objective::Noise`] tracking constraint (fraction).
pub const NOISE_OBJECTIVE_AMPLITUDE_TOLERANCE: f64 = 0.005;
/// Delay tolerance of the [`Objective::Noise`] tracking constraint, s.
pub const NOISE_OBJECTIVE_DELAY_TOLERANCE_S: f64 = 1e-4;
/// Largest factor on the accelerometer noise the [`Objective::Los`] search tries.
pub const LOS_MAX_ACCEL_NOISE_SCALE: f64 = 128.0;
/// Largest state a model filter runs with.
pub const MAX_STATES: usize = 10;

/// A designed model filter for one axis.
#[derive(Clone, Debug)]
pub struct ModelFilter {
    /// The axis.
    pub axis: Axis,
    /// The objective it was designed for.
    pub objective: Objective,
    /// The motion prior of its model.
    pub prior: MotionPrior,
    /// Factor on the accelerometer noise density the model assumes (1: the platform's).
    pub accel_noise_scale: f64,
    /// The sensors as the design assumed them.
    pub sensors: AxisSensors,
    /// The continuous model.
    pub continuous: ContinuousModel,
    /// Its exact discretization.
    pub discrete: DiscreteModel,
    /// The steady filter.
    pub steady: SteadyFilter,
    lti: Arc<Lti>,
}

impl ModelFilter {
    /// The filter of `sensors` under `prior`, assuming accelerometer noise `accel_noise_scale`
    /// times the stated one.
    pub fn design(
        sensors: &AxisSensors,
        prior: MotionPrior,
        accel_noise_scale: f64,
    ) -> Result<Self, OptimalError> {
        if !(accel_noise_scale.is_finite() && accel_noise_scale > 0.0) {
            return Err(OptimalError::OutOfRange {
                parameter: "accel_noise_scale",
                value: accel_noise_scale,
                allowed: "> 0".into(),
            });
        }
        let assumed = if accel_noise_scale == 1.0 {
            sensors.clone()
        } else {
            sensors.with_accel_noise_scale(accel_noise_scale)
        };
        let continuous = ContinuousModel::new(&assumed, &prior)?;
        if continuous.states() > MAX_STATES {
            return Err(OptimalError::TooManyStates {
                states: continuous.states(),
                max: MAX_STATES,
            });
        }
        let discrete = continuous.discretize();
        let steady = discrete.steady()?;
        let lti = Arc::new(Lti::new(
            steady.closed_loop.clone(),
            steady.gain.clone(),
            discrete.rate_row.clone(),
            sensors.sample_rate_hz,
        ));
        Ok(Self {
            axis: sensors.axis,
            objective: Objective::Rate,
            prior,
            accel_noise_scale,
            sensors: sensors.clone(),
            continuous,
            discrete,
            steady,
            lti,
        })
    }

    /// The filter for `objective` in `scenario` (its sensors are the design's; its loop is the
    /// one [`Objective::Los`] minimizes the jitter of). `jerk_density_rad_s3_rt_hz` sets the
    /// prior of [`Objective::Rate`] (default
    /// [`DEFAULT_JERK_DENSITY_RAD_S3_RT_HZ`]) and the start of the searches.
    pub fn for_objective(
        scenario: &Scenario,
        objective: Objective,
        jerk_density_rad_s3_rt_hz: Option<f64>,
    ) -> Result<Self, OptimalError> {
        let jerk = jerk_density_rad_s3_rt_hz.unwrap_or(DEFAULT_JERK_DENSITY_RAD_S3_RT_HZ);
        let rw = |j: f64| MotionPrior::RandomWalk {
            jerk_density_rad_s3_rt_hz: j,
        };
        rw(jerk).validate()?;
        let sensors = &scenario.sensors;
        let mut f = match objective {
            Objective::Rate => Self::design(sensors, rw(jerk), 1.0)?,
            Objective::Noise => {
                let tracks = |f: &ModelFilter| -> bool {
                    let top = scenario.sine_hz.iter().copied().fold(0.0, f64::max);
                    let d = f.estimator().rate_response(sensors, top);
                    (d.norm() - 1.0).abs() <= NOISE_OBJECTIVE_AMPLITUDE_TOLERANCE
                        && (-d.arg() / (core::f64::consts::TAU * top)).abs()
                            <= NOISE_OBJECTIVE_DELAY_TOLERANCE_S
                };
                let hi = Self::design(sensors, rw(jerk), 1.0)?;
                if !tracks(&hi) {
                    hi
                } else {
                    // The level rises with N_j and the tracking improves: bisect in log N_j.
                    let (mut lo_j, mut hi_j) = (jerk * 1e-4, jerk);
                    let mut best = hi;
                    for _ in 0..40 {
                        let mid = (lo_j * hi_j).sqrt();
                        let f = Self::design(sensors, rw(mid), 1.0)?;
                        if tracks(&f) {
                            hi_j = mid;
                            best = f;
                        } else {
                            lo_j = mid;
                        }
                        if hi_j / lo_j < 1.01 {
                            break;
                        }
                    }
                    best
                }
            }
            Objective::Los => Self::los_search(scenario, jerk)?,
        };
        f.objective = objective;
        Ok(f)
    }

    /// The filter of `axis` on `platform` for `objective`: the default scenario of the axis
    /// (the `los` objective's loop is the default stabilization loop on this platform), on the
    /// gyro alone when `with_accelerometers` is false or the platform has none.
    pub fn for_platform(
        platform: &crate::platform::Platform,
        axis: Axis,
        objective: Objective,
        jerk_density_rad_s3_rt_hz: Option<f64>,
        with_accelerometers: bool,
    ) -> Result<Self, OptimalError> {
        let sensors = AxisSensors::from_platform(platform, axis, with_accelerometers)?;
        let mut cfg = crate::stabilize::StabilizeConfig::paper_default();
        cfg.platform = platform.clone();
        cfg.axes = vec![axis];
        let scenario = Scenario::with_sensors(sensors, Some(cfg));
        Self::for_objective(&scenario, objective, jerk_density_rad_s3_rt_hz)
    }

    fn los_search(scenario: &Scenario, jerk: f64) -> Result<Self, OptimalError> {
        if scenario.stabilize.is_none() {
            return Err(OptimalError::OutOfRange {
                parameter: "stabilize",
                value: f64::NAN,
                allowed: "the los objective needs the stabilization loop of the scenario".into(),
            });
        }
        let sensors = &scenario.sensors;
        let raw = scenario.noise_variance_coarse(&Estimator::raw(sensors.sample_rate_hz)?);
        let cost = |log_j: f64, log_s: f64| -> Result<f64, OptimalError> {
            let f = Self::design(
                sensors,
                MotionPrior::RandomWalk {
                    jerk_density_rad_s3_rt_hz: log_j.exp(),
                },
                log_s.exp(),
            )?;
            let e = f.estimator();
            let los = scenario.los_noise_jitter_urad(&e)?.unwrap_or(f64::INFINITY);
            // Never noisier than the gyro it filters: a penalty beyond the raw gyro's level.
            let excess = (scenario.noise_variance_coarse(&e) / raw - 1.0).max(0.0);
            Ok(los * (1.0 + 10.0 * excess))
        };
        let (mut lj, mut ls) = (jerk.ln(), 0.0f64);
        let with_accel = sensors.has_accel();
        for _ in 0..2 {
            if with_accel {
                ls = golden(0.0, LOS_MAX_ACCEL_NOISE_SCALE.ln(), |s| cost(lj, s))?;
            }
            lj = golden(lj - 3.0, lj + 3.0, |j| cost(j, ls))?;
        }
        Self::design(
            sensors,
            MotionPrior::RandomWalk {
                jerk_density_rad_s3_rt_hz: lj.exp(),
            },
            ls.exp(),
        )
    }

    /// The estimator for the metrics.
    pub fn estimator(&self) -> Estimator {
        Estimator::lti(self.label(), self.lti.clone())
    }

    /// The state-space form.
    pub fn lti(&self) -> Arc<Lti> {
        self.lti.clone()
    }

    /// A label for tables: objective, states and prior.
    pub fn label(&self) -> String {
        format!(
            "model filter ({} states, objective {})",
            self.states(),
            self.objective.name()
        )
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.discrete.states()
    }

    /// Number of measurements (1: gyro only).
    pub fn measurements(&self) -> usize {
        self.discrete.measurements()
    }

    /// Multiply-adds per sample of the core's step, `N² + N M`.
    pub fn multiply_adds_per_sample(&self) -> usize {
        let (n, m) = (self.states(), self.measurements());
        n * n + n * m
    }

    /// The rate's standard deviation the model itself expects (posterior `P`), rad/s.
    pub fn model_rate_std_rad_s(&self) -> f64 {
        self.steady.p_posterior.quad(&self.discrete.rate_row).sqrt()
    }

    /// Runs the filter over a record: gyro rates (rad/s) and, for a two-measurement filter,
    /// the angular acceleration (rad/s²); starts at the DC state of the first finite sample.
    pub fn run(
        &self,
        gyro_rad_s: &[f64],
        accel_rad_s2: Option<&[f64]>,
    ) -> Result<Vec<f64>, OptimalError> {
        let (n, m) = (self.states(), self.measurements());
        let accel = match (m, accel_rad_s2) {
            (1, _) => None,
            (_, Some(a)) => {
                if a.len() != gyro_rad_s.len() {
                    return Err(OptimalError::OutOfRange {
                        parameter: "accel_rad_s2",
                        value: a.len() as f64,
                        allowed: format!("one sample per gyro sample ({})", gyro_rad_s.len()),
                    });
                }
                Some(a)
            }
            (_, None) => {
                return Err(OptimalError::OutOfRange {
                    parameter: "accel_rad_s2",
                    value: 0.0,
                    allowed: "the angular acceleration, for a filter with accelerometers".into(),
                });
            }
        };
        let mut out = vec![0.0; gyro_rad_s.len()];
        if !rate_is_state_zero(&self.discrete) && n <= super::lti::MAX_LOOP_STATES {
            // The rate is not a state (a spectrum prior, the optimum): run the state-space form
            // in f64 from rest; missing samples count as zero.
            let mut x = [0.0; super::lti::MAX_LOOP_STATES];
            for (k, o) in out.iter_mut().enumerate() {
                let z = |v: f64| if v.is_finite() { v } else { 0.0 };
                let a = accel.map_or(0.0, |a| z(a[k]));
                *o = self.lti.step(&mut x, z(gyro_rad_s[k]), a);
            }
            return Ok(out);
        }
        macro_rules! run {
            ($($n:literal),*) => {
                match (n, accel) {
                    $(($n, None) => run_fixed::<$n, 1>(&self.discrete, [gyro_rad_s], &mut out),
                      ($n, Some(a)) => run_fixed::<$n, 2>(&self.discrete, [gyro_rad_s, a], &mut out),)*
                    _ => Err(OptimalError::TooManyStates { states: n, max: MAX_STATES }),
                }
            };
        }
        run!(2, 3, 4, 5, 6, 7, 8, 9, 10)?;
        Ok(out)
    }

    /// The core's filter for this design, `N` states and `M` measurements (they must match).
    pub fn core_filter<const N: usize, const M: usize>(
        &self,
    ) -> Result<ModelKalman<f64, N, M>, OptimalError> {
        let model = core_model::<N, M>(&self.discrete)?;
        ModelKalman::new(&model).map_err(|source| OptimalError::Core {
            context: "model filter".into(),
            source,
        })
    }
}

/// Whether the rate is state 0 (the core's filters output state 0).
fn rate_is_state_zero(d: &DiscreteModel) -> bool {
    d.rate_row.first() == Some(&1.0) && d.rate_row[1..].iter().all(|v| *v == 0.0)
}

/// The core's fixed-size model of `d` (state 0 must be the rate).
pub fn core_model<const N: usize, const M: usize>(
    d: &DiscreteModel,
) -> Result<CoreModel<N, M>, OptimalError> {
    if d.states() != N || d.measurements() != M {
        return Err(OptimalError::TooManyStates {
            states: d.states(),
            max: N,
        });
    }
    if !rate_is_state_zero(d) {
        return Err(OptimalError::OutOfRange {
            parameter: "rate_row",
            value: f64::NAN,
            allowed: "the rate as state 0 (a random-walk or Gauss–Markov prior)".into(),
        });
    }
    let mut m = CoreModel {
        sample_period_s: d.sample_period_s,
        phi: [[0.0; N]; N],
        q: [[0.0; N]; N],
        h: [[0.0; N]; M],
        r: [[0.0; M]; M],
    };
    for i in 0..N {
        for j in 0..N {
            m.phi[i][j] = d.phi[(i, j)];
            m.q[i][j] = d.q[(i, j)];
        }
    }
    for i in 0..M {
        for j in 0..N {
            m.h[i][j] = d.h[(i, j)];
        }
        for j in 0..M {
            m.r[i][j] = d.r[(i, j)];
        }
    }
    Ok(m)
}

fn run_fixed<const N: usize, const M: usize>(
    d: &DiscreteModel,
    inputs: [&[f64]; M],
    out: &mut [f64],
) -> Result<(), OptimalError> {
    let model = core_model::<N, M>(d)?;
    let kf = ModelKalman::<f64, N, M>::new(&model).map_err(|source| OptimalError::Core {
        context: "model filter".into(),
        source,
    })?;
    let first = (0..out.len()).find(|&i| inputs.iter().all(|c| c[i].is_finite()));
    let mut s = match first {
        Some(i) => kf.state_for(core::array::from_fn(|j| inputs[j][i])),
        None => kf.state_zero(),
    };
    kf.process(&mut s, inputs, out);
    Ok(())
}

/// Golden-section minimum of `f` on `[a, b]` (to 3·10⁻³ of the bracket).
fn golden(
    mut a: f64,
    mut b: f64,
    f: impl Fn(f64) -> Result<f64, OptimalError>,
) -> Result<f64, OptimalError> {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    let width = b - a;
    while b - a > 3e-3 * width {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d)?;
        }
    }
    Ok(0.5 * (a + b))
}
