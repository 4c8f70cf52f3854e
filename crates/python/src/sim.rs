//! `Platform` (the platform file) and `simulate` (a sensor record of a platform in motion).

use gyroaid_analysis::platform::Platform as PlatformModel;
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::sim::{self as sim_core, SimOptions, motion::Motion};
use gyroaid_core::Axis;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::args::{array, value_error};

/// A validated platform: sensors, their noise and geometry, the sample rate (SI inside).
#[pyclass(frozen, module = "gyroaid")]
pub struct Platform {
    inner: PlatformModel,
}

impl Platform {
    /// The validated platform.
    pub(crate) fn model(&self) -> &PlatformModel {
        &self.inner
    }
}

#[pymethods]
impl Platform {
    /// Reads and validates a platform file (TOML, docs/platform-file.md).
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        let inner = PlatformModel::read(&path).map_err(value_error)?;
        Ok(Self { inner })
    }

    /// The default platform: the paper's two-axis platform, 800 Hz.
    #[staticmethod]
    fn default() -> Self {
        Self {
            inner: PlatformModel::paper_default(),
        }
    }

    /// The platform's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// Sample rate, Hz.
    #[getter]
    fn sample_rate_hz(&self) -> f64 {
        self.inner.sample_rate_hz
    }

    /// The sensed axes ("x", "y", "z").
    #[getter]
    fn axes(&self) -> Vec<&'static str> {
        self.inner.axes.iter().map(|a| a.name()).collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "gyroaid.Platform({:?}, {} Hz, axes {:?})",
            self.inner.name,
            self.inner.sample_rate_hz,
            self.axes()
        )
    }
}

fn axes(text: &str) -> PyResult<Vec<Axis>> {
    text.chars()
        .map(|c| match c.to_ascii_lowercase() {
            'x' => Ok(Axis::X),
            'y' => Ok(Axis::Y),
            'z' => Ok(Axis::Z),
            _ => Err(PyValueError::new_err(format!(
                "`axes` must be letters of \"xyz\", got {text:?}"
            ))),
        })
        .collect()
}

/// The motion: `"stationary"`, or a dict `{"sine_rate": {"axes": "xy", "amplitude_rad_s": …,
/// "frequency_hz": …}}`.
fn motion(m: &Bound<'_, PyAny>) -> PyResult<Motion> {
    let bad = || {
        PyValueError::new_err(
            "`motion` must be \"stationary\" or {\"sine_rate\": {\"axes\": \"xy\", \"amplitude_rad_s\": A, \"frequency_hz\": F}}",
        )
    };
    if let Ok(s) = m.cast::<PyString>() {
        return match s.to_str()? {
            "stationary" => Ok(Motion::stationary()),
            _ => Err(bad()),
        };
    }
    let d = m.cast::<PyDict>().map_err(|_| bad())?;
    let sine = d.get_item("sine_rate")?.ok_or_else(bad)?;
    let sine = sine.cast::<PyDict>().map_err(|_| bad())?;
    let get = |k: &str| -> PyResult<Bound<'_, PyAny>> { sine.get_item(k)?.ok_or_else(bad) };
    let axes = axes(&get("axes")?.extract::<String>()?)?;
    let amplitude: f64 = get("amplitude_rad_s")?.extract()?;
    let frequency: f64 = get("frequency_hz")?.extract()?;
    let motion = Motion::sine_rate(&axes, amplitude, frequency);
    motion.validate().map_err(value_error)?;
    Ok(motion)
}

/// `gyroaid.simulate`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (platform, motion = None, duration_s = 10.0, seed = 1, dataframe = None))]
fn simulate<'py>(
    py: Python<'py>,
    platform: &Platform,
    motion: Option<&Bound<'py, PyAny>>,
    duration_s: f64,
    seed: u64,
    dataframe: Option<bool>,
) -> PyResult<Bound<'py, PyAny>> {
    let motion = match motion {
        Some(m) => self::motion(m)?,
        None => Motion::stationary(),
    };
    let opts = SimOptions {
        duration_s,
        seed,
        accel_truth: false,
    };
    let out = py
        .detach(|| sim_core::simulate(&platform.inner, &motion, &opts, &NoProgress))
        .map_err(value_error)?;
    let d = PyDict::new(py);
    let n = out.len();
    d.set_item("t_s", array(py, (0..n).map(|k| out.time_s(k)).collect()))?;
    for g in out.gyros {
        d.set_item(format!("{}_rad_s", g.column), array(py, g.values))?;
    }
    for a in out.accelerometers {
        d.set_item(format!("{}_m_s2", a.column), array(py, a.values))?;
    }
    for r in out.rate_true_rad_s {
        d.set_item(format!("rate_true_{}_rad_s", r.axis), array(py, r.values))?;
    }
    for r in out.accel_true_rad_s2 {
        d.set_item(format!("alpha_true_{}_rad_s2", r.axis), array(py, r.values))?;
    }
    let pandas = match dataframe {
        Some(false) => None,
        Some(true) => Some(py.import("pandas")?),
        None => py.import("pandas").ok(),
    };
    match pandas {
        Some(pd) => pd.getattr("DataFrame")?.call1((d,)),
        None => Ok(d.into_any()),
    }
}

/// Adds `Platform` and `simulate` to the package.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Platform>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)
}
