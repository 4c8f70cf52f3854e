//! The rate filters of the core: over whole arrays (`gyroaid.kalman`, …) and as per-sample
//! objects for simulation loops (`gyroaid.Kalman`, …, all subclasses of `gyroaid.Filter`).

use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman};
use gyroaid_core::butterworth;
use gyroaid_core::kalman::{RateKalman, RateKalmanConfig, SteadyStateRate};
use gyroaid_core::notch;
use gyroaid_core::pt1::Pt1;
use gyroaid_core::{Error, RateFilter};
use numpy::{PyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::args::{Floats, array, rate, samples, value_error};

/// A core filter and its state, behind one object-safe interface.
trait Running: Send + Sync {
    fn step(&mut self, gyro_rad_s: f64, accel_rad_s2: f64) -> f64;
    fn run(&mut self, gyro_rad_s: &[f64], accel_rad_s2: &[f64], out_rad_s: &mut [f64]);
    fn reset(&mut self, x0: f64);
    fn uses_acceleration(&self) -> bool;
    fn steady_gain(&self) -> Option<f64>;
    fn crossover_hz(&self) -> Option<f64>;
}

struct Slot<F: RateFilter<f64>> {
    filter: F,
    state: F::State,
}

impl<F> Running for Slot<F>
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
}

fn start<F>(filter: Result<F, Error>, x0: f64) -> PyResult<Box<dyn Running>>
where
    F: RateFilter<f64> + Send + Sync + 'static,
    F::State: Send + Sync,
{
    let filter = filter.map_err(value_error)?;
    if !x0.is_finite() {
        return Err(PyValueError::new_err(format!(
            "`x0` must be finite, got {x0}"
        )));
    }
    let state = filter.start(x0);
    Ok(Box::new(Slot { filter, state }))
}

fn kalman_config(rate_hz: f64, r: f64, q: f64) -> PyResult<RateKalmanConfig> {
    Ok(RateKalmanConfig::physical(1.0 / rate(rate_hz)?, r, q))
}

/// A per-sample rate filter; construct one of its subclasses.
#[pyclass(subclass, module = "gyroaid")]
pub struct Filter {
    inner: Box<dyn Running>,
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
        gyro_rad_s: Floats<'_>,
        alpha_rad_s2: Option<Floats<'_>>,
    ) -> PyResult<Py<PyArray1<f64>>> {
        let out = run(py, self.inner.as_mut(), &gyro_rad_s, alpha_rad_s2.as_ref())?;
        Ok(array(py, out))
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
}

fn run(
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
fn first(gyro: &Floats<'_>) -> f64 {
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
    #[pyo3(signature = (rate_hz, r, q, x0 = 0.0))]
    fn new(rate_hz: f64, r: f64, q: f64, x0: f64) -> PyResult<PyClassInitializer<Self>> {
        let inner = start(RateKalman::new(kalman_config(rate_hz, r, q)?), x0)?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(Kalman))
    }
}

/// The steady-state rate filter (the Kalman filter at its converged gain).
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct SteadyKalman;

#[pymethods]
impl SteadyKalman {
    #[new]
    #[pyo3(signature = (rate_hz, r = None, q = None, x0 = 0.0, gain = None))]
    fn new(
        rate_hz: f64,
        r: Option<f64>,
        q: Option<f64>,
        x0: f64,
        gain: Option<f64>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let inner = start(steady(rate_hz, r, q, gain)?, x0)?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(SteadyKalman))
    }
}

fn steady(
    rate_hz: f64,
    r: Option<f64>,
    q: Option<f64>,
    gain: Option<f64>,
) -> PyResult<Result<SteadyStateRate<f64>, Error>> {
    Ok(match (r, q, gain) {
        (Some(r), Some(q), None) => SteadyStateRate::new(kalman_config(rate_hz, r, q)?),
        (None, None, Some(k)) => SteadyStateRate::with_gain(1.0 / rate(rate_hz)?, k),
        _ => {
            return Err(PyValueError::new_err("give either `r` and `q`, or `gain`"));
        }
    })
}

/// The bias-aware two-state filter [ω, b_α].
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct BiasKalman;

#[pymethods]
impl BiasKalman {
    #[new]
    #[pyo3(signature = (rate_hz, r, q, bias_q_per_step, x0 = 0.0))]
    fn new(
        rate_hz: f64,
        r: f64,
        q: f64,
        bias_q_per_step: f64,
        x0: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let inner = start(bias(rate_hz, r, q, bias_q_per_step)?, x0)?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(BiasKalman))
    }
}

fn bias(
    rate_hz: f64,
    r: f64,
    q: f64,
    bias_q_per_step: f64,
) -> PyResult<Result<BiasAwareKalman<f64>, Error>> {
    Ok(BiasAwareKalman::new(BiasAwareConfig {
        rate: kalman_config(rate_hz, r, q)?,
        bias_q_per_step,
    }))
}

/// A Butterworth low-pass (scipy.signal.butter's sections).
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct Butterworth;

#[pymethods]
impl Butterworth {
    #[new]
    #[pyo3(signature = (order, cutoff_hz, rate_hz, x0 = 0.0))]
    fn new(
        order: usize,
        cutoff_hz: f64,
        rate_hz: f64,
        x0: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let inner = start(butterworth::lowpass(order, cutoff_hz, rate_hz), x0)?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(Butterworth))
    }
}

/// The PT1 low-pass of flight controllers (Betaflight's gain).
#[pyclass(extends = Filter, module = "gyroaid", name = "Pt1")]
pub struct Pt1Filter;

#[pymethods]
impl Pt1Filter {
    #[new]
    #[pyo3(signature = (cutoff_hz, rate_hz, x0 = 0.0))]
    fn new(cutoff_hz: f64, rate_hz: f64, x0: f64) -> PyResult<PyClassInitializer<Self>> {
        let inner = start(Pt1::new(cutoff_hz, rate_hz), x0)?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(Pt1Filter))
    }
}

/// A biquad notch (scipy.signal.iirnotch with Q = centre / bandwidth).
#[pyclass(extends = Filter, module = "gyroaid")]
pub struct Notch;

#[pymethods]
impl Notch {
    #[new]
    #[pyo3(signature = (centre_hz, bandwidth_hz, rate_hz, x0 = 0.0))]
    fn new(
        centre_hz: f64,
        bandwidth_hz: f64,
        rate_hz: f64,
        x0: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let inner = start(notch::design(centre_hz, bandwidth_hz, rate_hz), x0)?;
        Ok(PyClassInitializer::from(Filter { inner }).add_subclass(Notch))
    }
}

/// `gyroaid.kalman`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (gyro_rad_s, alpha_rad_s2, rate_hz, r, q, x0 = None))]
fn kalman(
    py: Python<'_>,
    gyro_rad_s: Floats<'_>,
    alpha_rad_s2: Floats<'_>,
    rate_hz: f64,
    r: f64,
    q: f64,
    x0: Option<f64>,
) -> PyResult<Py<PyArray1<f64>>> {
    let x0 = x0.unwrap_or_else(|| first(&gyro_rad_s));
    let mut f = start(RateKalman::new(kalman_config(rate_hz, r, q)?), x0)?;
    Ok(array(
        py,
        run(py, f.as_mut(), &gyro_rad_s, Some(&alpha_rad_s2))?,
    ))
}

/// `gyroaid.steady_kalman`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (gyro_rad_s, alpha_rad_s2, rate_hz, r = None, q = None, x0 = None, gain = None))]
#[allow(clippy::too_many_arguments)]
fn steady_kalman(
    py: Python<'_>,
    gyro_rad_s: Floats<'_>,
    alpha_rad_s2: Floats<'_>,
    rate_hz: f64,
    r: Option<f64>,
    q: Option<f64>,
    x0: Option<f64>,
    gain: Option<f64>,
) -> PyResult<Py<PyArray1<f64>>> {
    let x0 = x0.unwrap_or_else(|| first(&gyro_rad_s));
    let mut f = start(steady(rate_hz, r, q, gain)?, x0)?;
    Ok(array(
        py,
        run(py, f.as_mut(), &gyro_rad_s, Some(&alpha_rad_s2))?,
    ))
}

/// `gyroaid.bias_kalman`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (gyro_rad_s, alpha_rad_s2, rate_hz, r, q, bias_q_per_step, x0 = None))]
#[allow(clippy::too_many_arguments)]
fn bias_kalman(
    py: Python<'_>,
    gyro_rad_s: Floats<'_>,
    alpha_rad_s2: Floats<'_>,
    rate_hz: f64,
    r: f64,
    q: f64,
    bias_q_per_step: f64,
    x0: Option<f64>,
) -> PyResult<Py<PyArray1<f64>>> {
    let x0 = x0.unwrap_or_else(|| first(&gyro_rad_s));
    let mut f = start(bias(rate_hz, r, q, bias_q_per_step)?, x0)?;
    Ok(array(
        py,
        run(py, f.as_mut(), &gyro_rad_s, Some(&alpha_rad_s2))?,
    ))
}

/// `gyroaid.butterworth`: see gyroaid.pyi.
#[pyfunction(name = "butterworth")]
#[pyo3(signature = (x, order, cutoff_hz, rate_hz, x0 = None))]
fn butterworth_fn(
    py: Python<'_>,
    x: Floats<'_>,
    order: usize,
    cutoff_hz: f64,
    rate_hz: f64,
    x0: Option<f64>,
) -> PyResult<Py<PyArray1<f64>>> {
    let x0 = x0.unwrap_or_else(|| first(&x));
    let mut f = start(butterworth::lowpass(order, cutoff_hz, rate_hz), x0)?;
    Ok(array(py, run(py, f.as_mut(), &x, None)?))
}

/// `gyroaid.pt1`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (x, cutoff_hz, rate_hz, x0 = None))]
fn pt1(
    py: Python<'_>,
    x: Floats<'_>,
    cutoff_hz: f64,
    rate_hz: f64,
    x0: Option<f64>,
) -> PyResult<Py<PyArray1<f64>>> {
    let x0 = x0.unwrap_or_else(|| first(&x));
    let mut f = start(Pt1::new(cutoff_hz, rate_hz), x0)?;
    Ok(array(py, run(py, f.as_mut(), &x, None)?))
}

/// `gyroaid.notch`: see gyroaid.pyi.
#[pyfunction(name = "notch")]
#[pyo3(signature = (x, centre_hz, bandwidth_hz, rate_hz, x0 = None))]
fn notch_fn(
    py: Python<'_>,
    x: Floats<'_>,
    centre_hz: f64,
    bandwidth_hz: f64,
    rate_hz: f64,
    x0: Option<f64>,
) -> PyResult<Py<PyArray1<f64>>> {
    let x0 = x0.unwrap_or_else(|| first(&x));
    let mut f = start(notch::design(centre_hz, bandwidth_hz, rate_hz), x0)?;
    Ok(array(py, run(py, f.as_mut(), &x, None)?))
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
