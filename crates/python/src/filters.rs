//! The rate filters of the core: over whole arrays (`gyroaid.kalman`, …) and as per-sample
//! objects for simulation loops (`gyroaid.Kalman`, …, all subclasses of `gyroaid.Filter`), each
//! in double or single precision (`dtype`): the single-precision filters are the core's `f32`
//! filters, the arithmetic of the C library's `_f32` functions.

use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman};
use gyroaid_core::butterworth;
use gyroaid_core::kalman::{RateKalman, RateKalmanConfig, SteadyStateRate};
use gyroaid_core::notch;
use gyroaid_core::pt1::Pt1;
use gyroaid_core::{Error, RateFilter, Real};
use numpy::{PyArray1, PyArrayDescrMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::args::{Floats, array, choice, floats, rate, samples, value_error};

/// The float type a filter computes in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dtype {
    /// `float64`, the core's `f64` filters.
    F64,
    /// `float32`, the core's `f32` filters (the C library's `_f32` functions).
    F32,
}

/// The float type from `dtype` (`"float64"`/`"float32"`, any numpy dtype-like such as
/// `np.float32`), or else that of `like` when it is a float32 numpy array, or else float64.
pub fn resolve_dtype(
    dtype: Option<&Bound<'_, PyAny>>,
    like: Option<&Bound<'_, PyAny>>,
) -> PyResult<Dtype> {
    let names = [("float64", Dtype::F64), ("float32", Dtype::F32)];
    if let Some(d) = dtype {
        let name = match d.extract::<String>() {
            Ok(s) => s,
            // A numpy dtype or scalar type: its canonical name.
            Err(_) => d
                .py()
                .import("numpy")?
                .call_method1("dtype", (d,))?
                .getattr("name")?
                .extract()?,
        };
        return choice("dtype", &name, &names);
    }
    let py = match like {
        Some(a) => a.py(),
        None => return Ok(Dtype::F64),
    };
    let is_f32 = like
        .and_then(|a| a.cast::<PyUntypedArray>().ok())
        .is_some_and(|a| a.dtype().is_equiv_to(&numpy::dtype::<f32>(py)));
    Ok(if is_f32 { Dtype::F32 } else { Dtype::F64 })
}

/// A core filter and its state, behind one object-safe interface (samples in and out as `f64`;
/// a single-precision filter rounds each input to `f32` and widens its output exactly).
pub(crate) trait Running: Send + Sync {
    fn step(&mut self, gyro_rad_s: f64, accel_rad_s2: f64) -> f64;
    fn run(&mut self, gyro_rad_s: &[f64], accel_rad_s2: &[f64], out_rad_s: &mut [f64]);
    fn reset(&mut self, x0: f64);
    fn uses_acceleration(&self) -> bool;
    fn steady_gain(&self) -> Option<f64>;
    fn crossover_hz(&self) -> Option<f64>;
    fn dtype(&self) -> Dtype;
    fn lag_samples(&self) -> usize;
}

/// A filter of scalar `T` and its state.
pub(crate) struct Slot<T: Real, F: RateFilter<T>> {
    filter: F,
    state: F::State,
    _t: core::marker::PhantomData<T>,
}

impl<F> Running for Slot<f64, F>
where
    F: RateFilter<f64> + Send + Sync,
    F::State: Send + Sync,
{
    fn step(&mut self, gyro_rad_s: f64, accel_rad_s2: f64) -> f64 {
        self.filter.step(&mut self.state, gyro_rad_s, accel_rad_s2)
    }
    fn run(&mut self, gyro_rad_s: &[f64], accel_rad_s2: &[f64], out_rad_s: &mut [f64]) {
        self.filter
            .step_slice(&mut self.state, gyro_rad_s, accel_rad_s2, out_rad_s);
    }
    fn reset(&mut self, x0: f64) {
        self.filter.reset(&mut self.state, x0);
    }
    fn uses_acceleration(&self) -> bool {
        self.filter.uses_acceleration()
    }
    fn steady_gain(&self) -> Option<f64> {
        self.filter.steady_gain()
    }
    fn crossover_hz(&self) -> Option<f64> {
        self.filter.crossover_hz()
    }
    fn dtype(&self) -> Dtype {
        Dtype::F64
    }
    fn lag_samples(&self) -> usize {
        self.filter.lag_samples()
    }
}

impl<F> Running for Slot<f32, F>
where
    F: RateFilter<f32> + Send + Sync,
    F::State: Send + Sync,
{
    fn step(&mut self, gyro_rad_s: f64, accel_rad_s2: f64) -> f64 {
        f64::from(
            self.filter
                .step(&mut self.state, gyro_rad_s as f32, accel_rad_s2 as f32),
        )
    }
    /// Sample by sample, as the C library's `_f32_step` (a block form may reassociate).
    fn run(&mut self, gyro_rad_s: &[f64], accel_rad_s2: &[f64], out_rad_s: &mut [f64]) {
        for (k, (o, &z)) in out_rad_s.iter_mut().zip(gyro_rad_s).enumerate() {
            let a = accel_rad_s2.get(k).copied().unwrap_or(f64::NAN);
            *o = self.step(z, a);
        }
    }
    fn reset(&mut self, x0: f64) {
        self.filter.reset(&mut self.state, x0 as f32);
    }
    fn uses_acceleration(&self) -> bool {
        self.filter.uses_acceleration()
    }
    fn steady_gain(&self) -> Option<f64> {
        self.filter.steady_gain().map(f64::from)
    }
    fn crossover_hz(&self) -> Option<f64> {
        self.filter.crossover_hz().map(f64::from)
    }
    fn dtype(&self) -> Dtype {
        Dtype::F32
    }
    fn lag_samples(&self) -> usize {
        self.filter.lag_samples()
    }
}

/// A boxed filter of scalar `T` started at `x0` (rounded to `T`).
pub(crate) fn start<T, F>(filter: Result<F, Error>, x0: f64) -> PyResult<Box<dyn Running>>
where
    T: Real,
    F: RateFilter<T> + 'static,
    Slot<T, F>: Running,
{
    let filter = filter.map_err(value_error)?;
    if !x0.is_finite() {
        return Err(PyValueError::new_err(format!(
            "`x0` must be finite, got {x0}"
        )));
    }
    let state = filter.start(T::from_f64(x0));
    Ok(Box::new(Slot {
        filter,
        state,
        _t: core::marker::PhantomData,
    }))
}

/// [`start`] in the float type `dtype`: `$make` is the core's generic constructor call.
macro_rules! typed {
    ($dtype:expr, $make:expr, $x0:expr) => {
        match $dtype {
            Dtype::F64 => start::<f64, _>($make, $x0),
            Dtype::F32 => start::<f32, _>($make, $x0),
        }
    };
}

fn kalman_config(rate_hz: f64, r: f64, q: f64) -> PyResult<RateKalmanConfig> {
    Ok(RateKalmanConfig::physical(1.0 / rate(rate_hz)?, r, q))
}

/// A per-sample rate filter; construct one of its subclasses.
#[pyclass(subclass, module = "gyroaid")]
pub struct Filter {
    inner: Box<dyn Running>,
}

impl Filter {
    /// The base object of a subclass.
    pub(crate) fn new(inner: Box<dyn Running>) -> Self {
        Self { inner }
    }
}

#[pymethods]
impl Filter {
    /// One sample: gyro rate (rad/s) and angular acceleration (rad/s², NaN when missing;
    /// ignored by the gyro-only filters). Returns the rate estimate, rad/s.
    #[pyo3(signature = (gyro_rad_s, alpha_rad_s2 = f64::NAN))]
    fn step(&mut self, gyro_rad_s: f64, alpha_rad_s2: f64) -> f64 {
        self.inner.step(gyro_rad_s, alpha_rad_s2)
    }

    /// Runs a block, continuing from the current state; returns the estimates, rad/s.
    #[pyo3(signature = (gyro_rad_s, alpha_rad_s2 = None))]
    fn run(
        &mut self,
        py: Python<'_>,
        gyro_rad_s: &Bound<'_, PyAny>,
        alpha_rad_s2: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        let gyro = floats(gyro_rad_s)?;
        let alpha = alpha_rad_s2.map(floats).transpose()?;
        let out = run(py, self.inner.as_mut(), &gyro, alpha.as_ref())?;
        Ok(output(py, self.inner.as_ref(), out))
    }

    /// Restarts at rate `x0` (rad/s) as if it had been constant forever.
    fn reset(&mut self, x0: f64) -> PyResult<()> {
        if !x0.is_finite() {
            return Err(PyValueError::new_err(format!(
                "`x0` must be finite, got {x0}"
            )));
        }
        self.inner.reset(x0);
        Ok(())
    }

    /// Whether the filter reads the angular acceleration.
    #[getter]
    fn uses_acceleration(&self) -> bool {
        self.inner.uses_acceleration()
    }

    /// Steady-state gain K of the Kalman filters (None for the low-passes).
    #[getter]
    fn steady_gain(&self) -> Option<f64> {
        self.inner.steady_gain()
    }

    /// Complementary-filter crossover, Hz (None for the low-passes).
    #[getter]
    fn crossover_hz(&self) -> Option<f64> {
        self.inner.crossover_hz()
    }

    /// The float type the filter computes in, `"float64"` or `"float32"`.
    #[getter]
    fn dtype(&self) -> &'static str {
        match self.inner.dtype() {
            Dtype::F64 => "float64",
            Dtype::F32 => "float32",
        }
    }

    /// Samples between an input and the estimate returned for it (0 for a filter, the lag of a
    /// smoother).
    #[getter]
    fn lag_samples(&self) -> usize {
        self.inner.lag_samples()
    }
}

/// The estimates as a numpy array of the filter's float type (float32 values widened to f64
/// on the way are exact, so narrowing them back is too).
pub(crate) fn output(py: Python<'_>, f: &dyn Running, out: Vec<f64>) -> Py<PyAny> {
    match f.dtype() {
        Dtype::F64 => array(py, out).into_any(),
        Dtype::F32 => {
            let v: Vec<f32> = out.into_iter().map(|x| x as f32).collect();
            PyArray1::from_vec(py, v).into_any().unbind()
        }
    }
}

pub(crate) fn run(
    py: Python<'_>,
    f: &mut dyn Running,
    gyro: &Floats<'_>,
    alpha: Option<&Floats<'_>>,
) -> PyResult<Vec<f64>> {
    if f.uses_acceleration() {
        match alpha {
            Some(a) if a.len() == gyro.len() => {}
            Some(a) => {
                return Err(PyValueError::new_err(format!(
                    "`alpha_rad_s2` has {} samples, `gyro_rad_s` {}",
                    a.len(),
                    gyro.len()
                )));
            }
            None => {
                return Err(PyValueError::new_err(
                    "this filter needs `alpha_rad_s2` (pass NaN where it is missing)",
                ));
            }
        }
    }
    let g = samples(gyro);
    let a = alpha.map(samples);
    let mut out = vec![0.0; g.len()];
    py.detach(|| f.run(&g, a.as_deref().unwrap_or(&[]), &mut out));
    Ok(out)
}

/// The first finite sample, or 0: where a filter over an array starts by default.
pub(crate) fn first(gyro: &Floats<'_>) -> f64 {
    samples(gyro)
        .iter()
        .copied()
        .find(|v| v.is_finite())
        .unwrap_or(0.0)
}

/// The paper's time-varying rate Kalman filter (physical reading).
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct Kalman;

#[pymethods]
impl Kalman {
    #[new]
    #[pyo3(signature = (rate_hz, r, q, x0 = 0.0, dtype = None))]
    fn new(
        rate_hz: f64,
        r: f64,
        q: f64,
        x0: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let cfg = kalman_config(rate_hz, r, q)?;
        let inner = typed!(resolve_dtype(dtype, None)?, RateKalman::new(cfg), x0)?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(Kalman))
    }
}

/// The steady-state rate filter (the Kalman filter at its converged gain).
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct SteadyKalman;

#[pymethods]
impl SteadyKalman {
    #[new]
    #[pyo3(signature = (rate_hz, r = None, q = None, x0 = 0.0, gain = None, dtype = None))]
    fn new(
        rate_hz: f64,
        r: Option<f64>,
        q: Option<f64>,
        x0: f64,
        gain: Option<f64>,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let inner = steady(resolve_dtype(dtype, None)?, rate_hz, r, q, gain, x0)?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(SteadyKalman))
    }
}

fn steady(
    dtype: Dtype,
    rate_hz: f64,
    r: Option<f64>,
    q: Option<f64>,
    gain: Option<f64>,
    x0: f64,
) -> PyResult<Box<dyn Running>> {
    match (r, q, gain) {
        (Some(r), Some(q), None) => {
            let cfg = kalman_config(rate_hz, r, q)?;
            typed!(dtype, SteadyStateRate::new(cfg), x0)
        }
        (None, None, Some(k)) => {
            let t = 1.0 / rate(rate_hz)?;
            typed!(dtype, SteadyStateRate::with_gain(t, k), x0)
        }
        _ => Err(PyValueError::new_err("give either `r` and `q`, or `gain`")),
    }
}

/// The bias-aware two-state filter [ω, b_α].
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct BiasKalman;

#[pymethods]
impl BiasKalman {
    #[new]
    #[pyo3(signature = (rate_hz, r, q, bias_q_per_step, x0 = 0.0, dtype = None))]
    fn new(
        rate_hz: f64,
        r: f64,
        q: f64,
        bias_q_per_step: f64,
        x0: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let cfg = bias(rate_hz, r, q, bias_q_per_step)?;
        let inner = typed!(resolve_dtype(dtype, None)?, BiasAwareKalman::new(cfg), x0)?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(BiasKalman))
    }
}

fn bias(rate_hz: f64, r: f64, q: f64, bias_q_per_step: f64) -> PyResult<BiasAwareConfig> {
    Ok(BiasAwareConfig {
        rate: kalman_config(rate_hz, r, q)?,
        bias_q_per_step,
    })
}

/// A Butterworth low-pass (scipy.signal.butter's sections).
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct Butterworth;

#[pymethods]
impl Butterworth {
    #[new]
    #[pyo3(signature = (order, cutoff_hz, rate_hz, x0 = 0.0, dtype = None))]
    fn new(
        order: usize,
        cutoff_hz: f64,
        rate_hz: f64,
        x0: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let inner = typed!(
            resolve_dtype(dtype, None)?,
            butterworth::lowpass(order, cutoff_hz, rate_hz),
            x0
        )?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(Butterworth))
    }
}

/// The PT1 low-pass of flight controllers (Betaflight's gain).
#[pyclass(extends = Filter, module = "gyroaid", name = "Pt1")]
pub struct Pt1Filter;

#[pymethods]
impl Pt1Filter {
    #[new]
    #[pyo3(signature = (cutoff_hz, rate_hz, x0 = 0.0, dtype = None))]
    fn new(
        cutoff_hz: f64,
        rate_hz: f64,
        x0: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let inner = typed!(
            resolve_dtype(dtype, None)?,
            Pt1::new(cutoff_hz, rate_hz),
            x0
        )?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(Pt1Filter))
    }
}

/// A biquad notch (scipy.signal.iirnotch with Q = centre / bandwidth).
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct Notch;

#[pymethods]
impl Notch {
    #[new]
    #[pyo3(signature = (centre_hz, bandwidth_hz, rate_hz, x0 = 0.0, dtype = None))]
    fn new(
        centre_hz: f64,
        bandwidth_hz: f64,
        rate_hz: f64,
        x0: f64,
        dtype: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let inner = typed!(
            resolve_dtype(dtype, None)?,
            notch::design(centre_hz, bandwidth_hz, rate_hz),
            x0
        )?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(Notch))
    }
}

/// The inputs of an array function: the gyro (its float type the default `dtype`), the
/// optional angular acceleration, and where the filter starts.
pub(crate) struct Inputs<'py> {
    pub(crate) gyro: Floats<'py>,
    pub(crate) alpha: Option<Floats<'py>>,
    pub(crate) dtype: Dtype,
    pub(crate) x0: f64,
}

impl<'py> Inputs<'py> {
    pub(crate) fn new(
        gyro: &Bound<'py, PyAny>,
        alpha: Option<&Bound<'py, PyAny>>,
        x0: Option<f64>,
        dtype: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Self> {
        let dtype = resolve_dtype(dtype, Some(gyro))?;
        let gyro = floats(gyro)?;
        let alpha = alpha.map(floats).transpose()?;
        let x0 = x0.unwrap_or_else(|| first(&gyro));
        Ok(Self {
            gyro,
            alpha,
            dtype,
            x0,
        })
    }

    /// Runs `f` over the inputs and returns the estimates in its float type.
    pub(crate) fn run(&self, py: Python<'_>, mut f: Box<dyn Running>) -> PyResult<Py<PyAny>> {
        let out = run(py, f.as_mut(), &self.gyro, self.alpha.as_ref())?;
        Ok(output(py, f.as_ref(), out))
    }
}

/// `gyroaid.kalman`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (gyro_rad_s, alpha_rad_s2, rate_hz, r, q, x0 = None, dtype = None))]
#[allow(clippy::too_many_arguments)]
fn kalman<'py>(
    py: Python<'py>,
    gyro_rad_s: &Bound<'py, PyAny>,
    alpha_rad_s2: &Bound<'py, PyAny>,
    rate_hz: f64,
    r: f64,
    q: f64,
    x0: Option<f64>,
    dtype: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let i = Inputs::new(gyro_rad_s, Some(alpha_rad_s2), x0, dtype)?;
    let cfg = kalman_config(rate_hz, r, q)?;
    i.run(py, typed!(i.dtype, RateKalman::new(cfg), i.x0)?)
}

/// `gyroaid.steady_kalman`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (gyro_rad_s, alpha_rad_s2, rate_hz, r = None, q = None, x0 = None, gain = None, dtype = None))]
#[allow(clippy::too_many_arguments)]
fn steady_kalman<'py>(
    py: Python<'py>,
    gyro_rad_s: &Bound<'py, PyAny>,
    alpha_rad_s2: &Bound<'py, PyAny>,
    rate_hz: f64,
    r: Option<f64>,
    q: Option<f64>,
    x0: Option<f64>,
    gain: Option<f64>,
    dtype: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let i = Inputs::new(gyro_rad_s, Some(alpha_rad_s2), x0, dtype)?;
    i.run(py, steady(i.dtype, rate_hz, r, q, gain, i.x0)?)
}

/// `gyroaid.bias_kalman`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (gyro_rad_s, alpha_rad_s2, rate_hz, r, q, bias_q_per_step, x0 = None, dtype = None))]
#[allow(clippy::too_many_arguments)]
fn bias_kalman<'py>(
    py: Python<'py>,
    gyro_rad_s: &Bound<'py, PyAny>,
    alpha_rad_s2: &Bound<'py, PyAny>,
    rate_hz: f64,
    r: f64,
    q: f64,
    bias_q_per_step: f64,
    x0: Option<f64>,
    dtype: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let i = Inputs::new(gyro_rad_s, Some(alpha_rad_s2), x0, dtype)?;
    let cfg = bias(rate_hz, r, q, bias_q_per_step)?;
    i.run(py, typed!(i.dtype, BiasAwareKalman::new(cfg), i.x0)?)
}

/// `gyroaid.butterworth`: see gyroaid.pyi.
#[pyfunction(name = "butterworth")]
#[pyo3(signature = (x, order, cutoff_hz, rate_hz, x0 = None, dtype = None))]
fn butterworth_fn<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    order: usize,
    cutoff_hz: f64,
    rate_hz: f64,
    x0: Option<f64>,
    dtype: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let i = Inputs::new(x, None, x0, dtype)?;
    i.run(
        py,
        typed!(
            i.dtype,
            butterworth::lowpass(order, cutoff_hz, rate_hz),
            i.x0
        )?,
    )
}

/// `gyroaid.pt1`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (x, cutoff_hz, rate_hz, x0 = None, dtype = None))]
fn pt1<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    cutoff_hz: f64,
    rate_hz: f64,
    x0: Option<f64>,
    dtype: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let i = Inputs::new(x, None, x0, dtype)?;
    i.run(py, typed!(i.dtype, Pt1::new(cutoff_hz, rate_hz), i.x0)?)
}

/// `gyroaid.notch`: see gyroaid.pyi.
#[pyfunction(name = "notch")]
#[pyo3(signature = (x, centre_hz, bandwidth_hz, rate_hz, x0 = None, dtype = None))]
#[allow(clippy::too_many_arguments)]
fn notch_fn<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    centre_hz: f64,
    bandwidth_hz: f64,
    rate_hz: f64,
    x0: Option<f64>,
    dtype: Option<&Bound<'py, PyAny>>,
) -> PyResult<Py<PyAny>> {
    let i = Inputs::new(x, None, x0, dtype)?;
    i.run(
        py,
        typed!(
            i.dtype,
            notch::design(centre_hz, bandwidth_hz, rate_hz),
            i.x0
        )?,
    )
}

/// Adds this module's functions and classes to the package.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Filter>()?;
    m.add_class::<Kalman>()?;
    m.add_class::<SteadyKalman>()?;
    m.add_class::<BiasKalman>()?;
    m.add_class::<Butterworth>()?;
    m.add_class::<Pt1Filter>()?;
    m.add_class::<Notch>()?;
    m.add_function(wrap_pyfunction!(kalman, m)?)?;
    m.add_function(wrap_pyfunction!(steady_kalman, m)?)?;
    m.add_function(wrap_pyfunction!(bias_kalman, m)?)?;
    m.add_function(wrap_pyfunction!(butterworth_fn, m)?)?;
    m.add_function(wrap_pyfunction!(pt1, m)?)?;
    m.add_function(wrap_pyfunction!(notch_fn, m)?)?;
    Ok(())
}
