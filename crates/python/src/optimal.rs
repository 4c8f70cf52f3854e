//! The optimal (model) filter and its fixed-lag smoother, designed for a platform by
//! [`gyroaid_analysis::optimal`]: over arrays (`gyroaid.optimal`, `gyroaid.smoother`) and as
//! per-sample objects (`gyroaid.Optimal`, `gyroaid.Smoother`). An `Optimal` carries its discrete
//! model and steady filter as numpy matrices, and prints them as C for `gyroaid_optimal_init`.

use gyroaid_analysis::optimal::filter::core_model;
use gyroaid_analysis::optimal::mat::Mat;
use gyroaid_analysis::optimal::model::AxisSensors;
use gyroaid_analysis::optimal::smoother::FixedLagSmoother;
use gyroaid_analysis::optimal::{ModelFilter, Objective, Scenario};
use gyroaid_analysis::platform::Platform as PlatformModel;
use gyroaid_analysis::stabilize::StabilizeConfig;
use gyroaid_core::model_kalman::ModelKalman;
use gyroaid_core::{Axis, Real};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::args::{choice, rate, value_error};
use crate::filters::{Dtype, Filter, Inputs, Running, resolve_dtype, start};
use crate::sim::Platform;

/// What a design is asked for.
struct Request {
    platform: PlatformModel,
    axis: Axis,
    objective: Objective,
    gyro_only: bool,
    jerk_density_rad_s3_rt_hz: Option<f64>,
}

impl Request {
    fn new(
        platform: Option<&Platform>,
        rate_hz: Option<f64>,
        objective: &str,
        axis: &str,
        gyro_only: bool,
        jerk_density_rad_s3_rt_hz: Option<f64>,
    ) -> PyResult<Self> {
        let mut platform =
            platform.map_or_else(PlatformModel::paper_default, |p| p.model().clone());
        if let Some(r) = rate_hz {
            // The arrays' sample rate: the same sensors, the model discretized at this rate.
            platform.sample_rate_hz = rate(r)?;
        }
        let objective = choice(
            "objective",
            objective,
            &[
                ("rate", Objective::Rate),
                ("noise", Objective::Noise),
                ("los", Objective::Los),
            ],
        )?;
        let axis = choice(
            "axis",
            axis,
            &[("x", Axis::X), ("y", Axis::Y), ("z", Axis::Z)],
        )?;
        Ok(Self {
            platform,
            axis,
            objective,
            gyro_only,
            jerk_density_rad_s3_rt_hz,
        })
    }

    /// The designed filter (the search of the `noise` and `los` objectives takes up to seconds;
    /// run with the GIL released).
    fn design(&self, py: Python<'_>) -> PyResult<ModelFilter> {
        py.detach(|| {
            let sensors = AxisSensors::from_platform(&self.platform, self.axis, !self.gyro_only)?;
            let mut stabilize = StabilizeConfig::paper_default();
            stabilize.platform = self.platform.clone();
            stabilize.axes = vec![self.axis];
            let scenario = Scenario::with_sensors(sensors, Some(stabilize));
            ModelFilter::for_objective(&scenario, self.objective, self.jerk_density_rad_s3_rt_hz)
        })
        .map_err(value_error)
    }
}

/// The core's filter of `design` with `N` states and `M` measurements in `T`.
fn core_filter<T, const N: usize, const M: usize>(
    design: &ModelFilter,
    x0: f64,
) -> PyResult<Box<dyn Running>>
where
    T: Real,
    ModelKalman<T, N, M>: gyroaid_core::RateFilter<T> + Send + Sync + 'static,
    crate::filters::Slot<T, ModelKalman<T, N, M>>: Running,
{
    let model = core_model::<N, M>(&design.discrete).map_err(value_error)?;
    start::<T, _>(ModelKalman::<T, N, M>::new(&model), x0)
}

/// The per-sample filter of a design, in `dtype`, started at the rate `x0` (rad/s, zero
/// angular acceleration).
fn filter_of(design: &ModelFilter, dtype: Dtype, x0: f64) -> PyResult<Box<dyn Running>> {
    macro_rules! dispatch {
        ($($n:literal),*) => {
            match (design.states(), design.measurements(), dtype) {
                $(($n, 1, Dtype::F64) => core_filter::<f64, $n, 1>(design, x0),
                  ($n, 2, Dtype::F64) => core_filter::<f64, $n, 2>(design, x0),
                  ($n, 1, Dtype::F32) => core_filter::<f32, $n, 1>(design, x0),
                  ($n, 2, Dtype::F32) => core_filter::<f32, $n, 2>(design, x0),)*
                (n, m, _) => Err(PyValueError::new_err(format!(
                    "a model of {n} states and {m} measurements is not supported (2 to 10 states, 1 or 2 measurements)"
                ))),
            }
        };
    }
    dispatch!(2, 3, 4, 5, 6, 7, 8, 9, 10)
}

fn matrix(py: Python<'_>, m: &Mat) -> PyResult<Py<PyArray2<f64>>> {
    Ok(PyArray1::from_slice(py, m.as_slice())
        .reshape([m.rows(), m.cols()])?
        .unbind())
}

/// C source for `gyroaid_optimal_init`: the matrices as row-major `static const double` arrays.
fn c_source(d: &ModelFilter, name: &str) -> PyResult<String> {
    if name.is_empty()
        || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        || name.starts_with(|c: char| c.is_ascii_digit())
    {
        return Err(PyValueError::new_err(format!(
            "`name` must be a C identifier, got {name:?}"
        )));
    }
    let m = &d.discrete;
    let (n, k) = (m.states(), m.measurements());
    let c_type = match (n, k) {
        (4, 2) => "gyroaid_optimal",
        (3, 1) => "gyroaid_optimal_gyro",
        _ => {
            "(no C type: the C library has 4-state/2-measurement and 3-state/1-measurement filters)"
        }
    };
    let mut s = format!(
        "/* gyroaid optimal filter: axis {axis}, objective {obj}, {n} states ({labels}), {k} \
         measurement{plural}, {rate} Hz. For {c_type}_init(&f, {name}_t_s, {name}_phi, \
         {name}_q, {name}_h, {name}_r, x0). */\n",
        plural = if k == 1 { "" } else { "s" },
        axis = d.axis.name(),
        obj = d.objective.name(),
        labels = m.labels.join(", "),
        rate = 1.0 / m.sample_period_s,
    );
    s += &format!(
        "static const double {name}_t_s = {:?};\n",
        m.sample_period_s
    );
    for (suffix, mat) in [("phi", &m.phi), ("q", &m.q), ("h", &m.h), ("r", &m.r)] {
        s += &format!(
            "static const double {name}_{suffix}[{}] = {{\n",
            mat.rows() * mat.cols()
        );
        for i in 0..mat.rows() {
            let row: Vec<String> = mat.row(i).iter().map(|v| format!("{v:?}")).collect();
            s += &format!("    {},\n", row.join(", "));
        }
        s += "};\n";
    }
    Ok(s)
}

/// The optimal (model) filter, designed for a platform; see gyroaid.pyi.
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct Optimal {
    design: ModelFilter,
}

#[pymethods]
impl Optimal {
    #[new]
    #[pyo3(signature = (platform = None, rate_hz = None, objective = "rate", axis = "x", gyro_only = false, jerk_density_rad_s3_rt_hz = None, x0 = 0.0, dtype = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        platform: Option<PyRef<'_, Platform>>,
        rate_hz: Option<f64>,
        objective: &str,
        axis: &str,
        gyro_only: bool,
        jerk_density_rad_s3_rt_hz: Option<f64>,
        x0: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let req = Request::new(
            platform.as_deref(),
            rate_hz,
            objective,
            axis,
            gyro_only,
            jerk_density_rad_s3_rt_hz,
        )?;
        let design = req.design(py)?;
        let inner = filter_of(&design, resolve_dtype(dtype, None)?, x0)?;
        Ok(PyClassInitializer::from(Filter::new(inner)).add_subclass(Optimal { design }))
    }

    /// Sample period `T`, s.
    #[getter]
    fn sample_period_s(&self) -> f64 {
        self.design.discrete.sample_period_s
    }

    /// `Φ`, the state transition over one sample (states × states).
    #[getter]
    fn phi(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix(py, &self.design.discrete.phi)
    }

    /// `Q`, the process-noise covariance per sample (states × states).
    #[getter]
    fn q(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix(py, &self.design.discrete.q)
    }

    /// `H`, the measurement matrix (measurements × states; row 0 the gyro, row 1 the angular
    /// acceleration).
    #[getter]
    fn h(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix(py, &self.design.discrete.h)
    }

    /// `R`, the measurement-noise covariance ((rad/s)², (rad/s²)² on the diagonal).
    #[getter]
    fn r(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix(py, &self.design.discrete.r)
    }

    /// `K`, the steady gain (states × measurements).
    #[getter]
    fn gain(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix(py, &self.design.steady.gain)
    }

    /// The steady a-priori covariance `P` (root of the Riccati equation).
    #[getter]
    fn p_prior(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix(py, &self.design.steady.p_prior)
    }

    /// The closed loop `A = (I − K H) Φ`: `x_k = A x_{k−1} + K z_k`.
    #[getter]
    fn closed_loop(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix(py, &self.design.steady.closed_loop)
    }

    /// A short name per state (`rate`, `accel`, `gyro0`, `accel0.0`, …); state 0 is the rate.
    #[getter]
    fn labels(&self) -> Vec<String> {
        self.design.discrete.labels.clone()
    }

    /// The objective the filter was designed for.
    #[getter]
    fn objective(&self) -> &'static str {
        self.design.objective.name()
    }

    /// The rate's standard deviation the model expects, rad/s.
    #[getter]
    fn model_rate_std_rad_s(&self) -> f64 {
        self.design.model_rate_std_rad_s()
    }

    /// The factor on the accelerometer noise the design assumed (above 1 from the `los` search).
    #[getter]
    fn accel_noise_scale(&self) -> f64 {
        self.design.accel_noise_scale
    }

    /// The matrices as C source for `gyroaid_optimal_init` (or `gyroaid_optimal_gyro_init`):
    /// `static const double NAME_t_s, NAME_phi[], NAME_q[], NAME_h[], NAME_r[]`, row-major,
    /// printed to round-trip exactly.
    #[pyo3(signature = (name = "gyroaid_model"))]
    fn c_source(&self, name: &str) -> PyResult<String> {
        c_source(&self.design, name)
    }

    fn __repr__(&self) -> String {
        format!(
            "gyroaid.Optimal(axis={:?}, objective={:?}, states={}, measurements={}, rate_hz={})",
            self.design.axis.name(),
            self.design.objective.name(),
            self.design.states(),
            self.design.measurements(),
            1.0 / self.design.discrete.sample_period_s
        )
    }
}

/// The fixed-lag smoother of a design; see gyroaid.pyi.
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct Smoother;

fn lag_samples(lag_ms: f64, sample_period_s: f64) -> PyResult<usize> {
    if !(lag_ms.is_finite() && lag_ms >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "`lag_ms` must be finite and >= 0, got {lag_ms}"
        )));
    }
    let samples = (lag_ms * 1e-3 / sample_period_s).round();
    if samples > 1e9 {
        return Err(PyValueError::new_err(format!(
            "`lag_ms` = {lag_ms} is too long"
        )));
    }
    Ok(samples as usize)
}

fn smoother_of(design: &ModelFilter, lag_ms: f64) -> PyResult<FixedLagSmoother> {
    let lag = lag_samples(lag_ms, design.discrete.sample_period_s)?;
    FixedLagSmoother::new(design, lag).map_err(value_error)
}

#[pymethods]
impl Smoother {
    #[new]
    #[pyo3(signature = (lag_ms, platform = None, rate_hz = None, objective = "rate", axis = "x", gyro_only = false, jerk_density_rad_s3_rt_hz = None, x0 = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        lag_ms: f64,
        platform: Option<PyRef<'_, Platform>>,
        rate_hz: Option<f64>,
        objective: &str,
        axis: &str,
        gyro_only: bool,
        jerk_density_rad_s3_rt_hz: Option<f64>,
        x0: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let req = Request::new(
            platform.as_deref(),
            rate_hz,
            objective,
            axis,
            gyro_only,
            jerk_density_rad_s3_rt_hz,
        )?;
        let s = smoother_of(&req.design(py)?, lag_ms)?;
        let inner = start::<f64, _>(Ok(s), x0)?;
        Ok(PyClassInitializer::from(Filter::new(inner)).add_subclass(Smoother))
    }
}

/// `gyroaid.optimal`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (gyro_rad_s, alpha_rad_s2 = None, rate_hz = None, platform = None, objective = "rate", axis = "x", jerk_density_rad_s3_rt_hz = None, x0 = None, dtype = None))]
#[allow(clippy::too_many_arguments)]
fn optimal<'py>(
    py: Python<'py>,
    gyro_rad_s: &Bound<'py, PyAny>,
    alpha_rad_s2: Option<&Bound<'py, PyAny>>,
    rate_hz: Option<f64>,
    platform: Option<PyRef<'py, Platform>>,
    objective: &str,
    axis: &str,
    jerk_density_rad_s3_rt_hz: Option<f64>,
    x0: Option<f64>,
    dtype: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let i = Inputs::new(gyro_rad_s, alpha_rad_s2, x0, dtype)?;
    let req = Request::new(
        platform.as_deref(),
        rate_hz,
        objective,
        axis,
        alpha_rad_s2.is_none(),
        jerk_density_rad_s3_rt_hz,
    )?;
    let design = req.design(py)?;
    i.run(py, filter_of(&design, i.dtype, i.x0)?)
}

/// `gyroaid.smoother`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (gyro_rad_s, alpha_rad_s2 = None, rate_hz = None, platform = None, objective = "rate", lag_ms = 10.0, axis = "x", jerk_density_rad_s3_rt_hz = None))]
#[allow(clippy::too_many_arguments)]
fn smoother<'py>(
    py: Python<'py>,
    gyro_rad_s: &Bound<'py, PyAny>,
    alpha_rad_s2: Option<&Bound<'py, PyAny>>,
    rate_hz: Option<f64>,
    platform: Option<PyRef<'py, Platform>>,
    objective: &str,
    lag_ms: f64,
    axis: &str,
    jerk_density_rad_s3_rt_hz: Option<f64>,
) -> PyResult<Py<PyArray1<f64>>> {
    let i = Inputs::new(gyro_rad_s, alpha_rad_s2, None, None)?;
    let req = Request::new(
        platform.as_deref(),
        rate_hz,
        objective,
        axis,
        alpha_rad_s2.is_none(),
        jerk_density_rad_s3_rt_hz,
    )?;
    let s = smoother_of(&req.design(py)?, lag_ms)?;
    if let Some(a) = &i.alpha {
        if a.len() != i.gyro.len() {
            return Err(PyValueError::new_err(format!(
                "`alpha_rad_s2` has {} samples, `gyro_rad_s` {}",
                a.len(),
                i.gyro.len()
            )));
        }
    }
    let g = crate::args::samples(&i.gyro);
    let a = i.alpha.as_ref().map(crate::args::samples);
    let out = py.detach(|| s.run(&g, a.as_deref())).map_err(value_error)?;
    Ok(crate::args::array(py, out))
}

/// Adds this module's functions and classes to the package.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Optimal>()?;
    m.add_class::<Smoother>()?;
    m.add_function(wrap_pyfunction!(optimal, m)?)?;
    m.add_function(wrap_pyfunction!(smoother, m)?)?;
    Ok(())
}
