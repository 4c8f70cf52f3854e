//! Noise analysis: the Allan family, Welch's PSD, the IEEE-952 terms and the noise levels.

use gyroaid_analysis::allan::{
    self as allan_core, AllanKind, AllanOptions, AllanPoint, DataKind, TauSpec,
};
use gyroaid_analysis::ieee952::{self as ieee952_core, Ieee952Terms, TermEstimate};
use gyroaid_analysis::levels;
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::psd::{self, Average, Detrend, Scaling, WelchConfig, Window};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::args::{Floats, array, choice, non_empty, rate, samples, value_error};

/// The estimators by name (allantools' function names, `tierms` also as `tie`): every
/// estimator of the analysis crate.
pub fn kinds() -> Vec<(&'static str, AllanKind)> {
    let mut v: Vec<(&'static str, AllanKind)> =
        AllanKind::ALL.iter().map(|k| (k.name(), *k)).collect();
    v.push(("tie", AllanKind::TieRms));
    v
}

/// An Allan-family curve: one entry per averaging time, in numpy arrays.
#[pyclass(frozen, module = "gyroaid")]
pub struct Allan {
    /// The estimator's name (`"oadev"`, …).
    #[pyo3(get)]
    kind: String,
    /// Averaging times τ, s.
    #[pyo3(get)]
    tau_s: Py<PyArray1<f64>>,
    /// Averaging factors m = τ·rate_hz.
    #[pyo3(get)]
    m: Py<PyArray1<f64>>,
    /// The deviation σ(τ), in the unit of the rate data.
    #[pyo3(get)]
    deviation: Py<PyArray1<f64>>,
    /// Terms in each sum (Stable32's `#`).
    #[pyo3(get)]
    n: Py<PyArray1<f64>>,
    /// Lower confidence bound, unit of the rate data (NaN where none).
    #[pyo3(get)]
    ci_low: Py<PyArray1<f64>>,
    /// Upper confidence bound (NaN where none).
    #[pyo3(get)]
    ci_high: Py<PyArray1<f64>>,
    /// Dominant power-law noise α (S_y ∝ f^α; NaN where not identified).
    #[pyo3(get)]
    alpha: Py<PyArray1<f64>>,
    /// Equivalent degrees of freedom (NaN where none).
    #[pyo3(get)]
    edf: Py<PyArray1<f64>>,
    len: usize,
}

#[pymethods]
impl Allan {
    fn __len__(&self) -> usize {
        self.len
    }

    fn __repr__(&self) -> String {
        format!(
            "gyroaid.Allan(kind={:?}, {} averaging times)",
            self.kind, self.len
        )
    }
}

impl Allan {
    fn new(py: Python<'_>, kind: &str, points: &[AllanPoint]) -> Self {
        let col = |f: &dyn Fn(&AllanPoint) -> f64| array(py, points.iter().map(f).collect());
        let nan = f64::NAN;
        Self {
            kind: kind.to_string(),
            tau_s: col(&|p| p.tau_s),
            m: col(&|p| p.m as f64),
            deviation: col(&|p| p.deviation),
            n: col(&|p| p.n as f64),
            ci_low: col(&|p| p.ci_low.unwrap_or(nan)),
            ci_high: col(&|p| p.ci_high.unwrap_or(nan)),
            alpha: col(&|p| p.alpha.map_or(nan, f64::from)),
            edf: col(&|p| p.edf.unwrap_or(nan)),
            len: points.len(),
        }
    }
}

/// The τ set: `"octave"`, `"decade"`, `"all"`, `"N-per-decade"`, or a sequence of τ in seconds.
fn tau_spec(taus: &Bound<'_, PyAny>) -> PyResult<TauSpec> {
    let bad = |given: String| {
        PyValueError::new_err(format!(
            "`taus` must be \"octave\", \"decade\", \"all\", \"N-per-decade\" (e.g. \"10-per-decade\") or a sequence of τ in seconds (> 0), got {given}"
        ))
    };
    if let Ok(s) = taus.cast::<PyString>() {
        return TauSpec::parse(s.to_str()?)
            .map_err(|e| PyValueError::new_err(format!("`taus` {e}")));
    }
    let seconds: Vec<f64> = taus.extract().map_err(|_| bad(taus.to_string()))?;
    if seconds.is_empty() || seconds.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(bad(format!("{seconds:?}")));
    }
    Ok(TauSpec::Seconds(seconds))
}

fn data_kind(data: &str) -> PyResult<DataKind> {
    choice(
        "data",
        data,
        &[
            ("rate", DataKind::Rate),
            ("frequency", DataKind::Frequency),
            ("freq", DataKind::Frequency),
            ("phase", DataKind::Phase),
        ],
    )
}

/// The Allan-family deviation of `y` (module docs of the stub for the arguments).
fn allan_points(
    py: Python<'_>,
    y: &Floats<'_>,
    rate_hz: f64,
    kind: AllanKind,
    taus: TauSpec,
    data: DataKind,
    confidence: Option<f64>,
) -> PyResult<Vec<AllanPoint>> {
    non_empty(y, "y")?;
    let rate_hz = rate(rate_hz)?;
    if let Some(c) = confidence
        && !(c > 0.0 && c < 1.0)
    {
        return Err(PyValueError::new_err(format!(
            "`confidence` must lie in (0, 1), got {c}"
        )));
    }
    let y = samples(y);
    let opts = AllanOptions {
        kind,
        taus,
        confidence,
    };
    py.detach(|| allan_core::compute(&y, data, rate_hz, &opts, &NoProgress))
        .map_err(value_error)
}

/// `gyroaid.allan`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (y, rate_hz, kind = "oadev", taus = None, data = "rate", confidence = Some(0.683)))]
fn allan(
    py: Python<'_>,
    y: Floats<'_>,
    rate_hz: f64,
    kind: &str,
    taus: Option<&Bound<'_, PyAny>>,
    data: &str,
    confidence: Option<f64>,
) -> PyResult<Allan> {
    let k = choice("kind", kind, &kinds())?;
    let taus = match taus {
        Some(t) => tau_spec(t)?,
        None => TauSpec::Octave,
    };
    let points = allan_points(py, &y, rate_hz, k, taus, data_kind(data)?, confidence)?;
    Ok(Allan::new(py, &kind.to_ascii_lowercase(), &points))
}

/// A numpy array of `f64` owned by Python.
type Array = Py<PyArray1<f64>>;

/// `gyroaid.welch`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (x, rate_hz, nperseg = None, noverlap = None, window = None, detrend = None, average = "mean", nfft = None, scaling = "density"))]
#[allow(clippy::too_many_arguments)]
fn welch(
    py: Python<'_>,
    x: Floats<'_>,
    rate_hz: f64,
    nperseg: Option<usize>,
    noverlap: Option<usize>,
    window: Option<&Bound<'_, PyAny>>,
    detrend: Option<&Bound<'_, PyAny>>,
    average: &str,
    nfft: Option<usize>,
    scaling: &str,
) -> PyResult<(Array, Array)> {
    non_empty(&x, "x")?;
    let rate_hz = rate(rate_hz)?;
    let window = match window {
        None => Window::Hann,
        Some(w) => match w.cast::<PyString>() {
            Ok(s) => {
                let names = [
                    ("hann", 0),
                    ("hamming", 1),
                    ("blackman", 2),
                    ("flattop", 3),
                    ("bartlett", 4),
                    ("boxcar", 5),
                ];
                match choice("window", s.to_str()?, &names)? {
                    0 => Window::Hann,
                    1 => Window::Hamming,
                    2 => Window::Blackman,
                    3 => Window::Flattop,
                    4 => Window::Bartlett,
                    _ => Window::Boxcar,
                }
            }
            Err(_) => {
                let values: Vec<f64> = w.extract().map_err(|_| {
                    PyValueError::new_err("`window` must be a window name or an array of values")
                })?;
                // scipy takes nperseg from an array window.
                if nperseg.is_some_and(|n| n != values.len()) {
                    return Err(PyValueError::new_err(format!(
                        "`window` has {} values but `nperseg` is {}",
                        values.len(),
                        nperseg.unwrap_or(0)
                    )));
                }
                Window::Custom(values)
            }
        },
    };
    let nperseg = match &window {
        Window::Custom(v) => Some(v.len()),
        _ => nperseg,
    };
    let detrend = match detrend {
        None => Detrend::Constant,
        Some(d) => match d.cast::<PyString>() {
            Ok(s) => choice(
                "detrend",
                s.to_str()?,
                &[("constant", Detrend::Constant), ("linear", Detrend::Linear)],
            )?,
            Err(_) if d.is_truthy().ok() == Some(false) => Detrend::None,
            Err(_) => {
                return Err(PyValueError::new_err(
                    "`detrend` must be \"constant\", \"linear\" or False",
                ));
            }
        },
    };
    let cfg = WelchConfig {
        window,
        nperseg,
        noverlap,
        nfft,
        detrend,
        scaling: choice(
            "scaling",
            scaling,
            &[
                ("density", Scaling::Density),
                ("spectrum", Scaling::Spectrum),
            ],
        )?,
        average: choice(
            "average",
            average,
            &[("mean", Average::Mean), ("median", Average::Median)],
        )?,
    };
    let x = samples(&x);
    let s = py
        .detach(|| psd::welch(&x, rate_hz, &cfg, &NoProgress))
        .map_err(value_error)?;
    Ok((array(py, s.frequency_hz), array(py, s.power)))
}

fn term<'py>(py: Python<'py>, t: &Option<TermEstimate>) -> PyResult<Bound<'py, PyAny>> {
    let Some(t) = t else {
        return Ok(py.None().into_bound(py));
    };
    let d = PyDict::new(py);
    d.set_item("value", t.value)?;
    d.set_item("uncertainty", t.uncertainty)?;
    d.set_item("tau_min_s", t.tau_min_s)?;
    d.set_item("tau_max_s", t.tau_max_s)?;
    d.set_item("points", t.points)?;
    Ok(d.into_any())
}

fn terms<'py>(py: Python<'py>, t: &Ieee952Terms, d: &Bound<'py, PyDict>) -> PyResult<()> {
    d.set_item("quantization_rad", term(py, &t.quantization)?)?;
    d.set_item(
        "angle_random_walk_rad_rt_s",
        term(py, &t.angle_random_walk)?,
    )?;
    d.set_item("bias_instability_rad_s", term(py, &t.bias_instability)?)?;
    d.set_item(
        "rate_random_walk_rad_s_rt_s",
        term(py, &t.rate_random_walk)?,
    )?;
    d.set_item("rate_ramp_rad_s2", term(py, &t.rate_ramp)?)?;
    Ok(())
}

/// `gyroaid.ieee952`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (y, rate_hz, method = "fit", taus = None, data = "rate"))]
fn ieee952<'py>(
    py: Python<'py>,
    y: Floats<'py>,
    rate_hz: f64,
    method: &str,
    taus: Option<&Bound<'py, PyAny>>,
    data: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let fit = choice("method", method, &[("fit", true), ("slopes", false)])?;
    let taus = match taus {
        Some(t) => tau_spec(t)?,
        None => TauSpec::Octave,
    };
    let points = allan_points(
        py,
        &y,
        rate_hz,
        AllanKind::Overlapping,
        taus,
        data_kind(data)?,
        Some(allan_core::ci::ONE_SIGMA),
    )?;
    let d = PyDict::new(py);
    d.set_item("method", if fit { "fit" } else { "slopes" })?;
    if fit {
        let f = ieee952_core::fit(&points).map_err(value_error)?;
        terms(py, &f.terms, &d)?;
        d.set_item("reduced_chi2", f.reduced_chi2)?;
        d.set_item("points", f.points)?;
    } else {
        let t = ieee952_core::slope_readings(&points).map_err(value_error)?;
        terms(py, &t, &d)?;
    }
    d.set_item("allan", Py::new(py, Allan::new(py, "oadev", &points))?)?;
    Ok(d)
}

/// `gyroaid.noise_levels`: see gyroaid.pyi.
#[pyfunction]
fn noise_levels<'py>(
    py: Python<'py>,
    x: Floats<'py>,
    rate_hz: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let x = samples(&x);
    let s = py
        .detach(|| levels::summary(&x, rate_hz))
        .map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("samples", s.samples)?;
    d.set_item("rate_hz", s.sample_rate_hz)?;
    d.set_item("mean", s.mean)?;
    d.set_item("rms", s.rms)?;
    d.set_item("paper_level_per_rt_hz", s.paper_level_per_rt_hz)?;
    Ok(d)
}

/// Adds this module's functions and classes to the package.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Allan>()?;
    m.add_function(wrap_pyfunction!(allan, m)?)?;
    m.add_function(wrap_pyfunction!(welch, m)?)?;
    m.add_function(wrap_pyfunction!(ieee952, m)?)?;
    m.add_function(wrap_pyfunction!(noise_levels, m)?)?;
    Ok(())
}
