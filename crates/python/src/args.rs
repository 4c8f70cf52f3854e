//! Arguments shared by the functions: arrays in and out, errors as `ValueError`.

use std::borrow::Cow;

use numpy::{
    AllowTypeChange, PyArray1, PyArrayDescrMethods, PyArrayLike1, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A 1-D array of `f64` from any array-like (converted by numpy when it is not one already).
pub type Floats<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;

/// [`Floats`] from `obj`, a numpy array of another dtype (float32, int) converted by numpy's
/// `astype` in one pass: rust-numpy's own conversion of such an array goes through a Python
/// float per element (about a microsecond each).
pub fn floats<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Floats<'py>> {
    if let Ok(a) = obj.cast::<PyUntypedArray>() {
        if !a.dtype().is_equiv_to(&numpy::dtype::<f64>(obj.py())) {
            return obj.call_method1("astype", ("float64",))?.extract();
        }
    }
    obj.extract()
}

/// The samples of `a`: borrowed when contiguous, copied once otherwise (a strided view).
pub fn samples<'a>(a: &'a Floats<'_>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().iter().copied().collect()),
    }
}

/// Fails with `ValueError` naming `what` when `a` is empty.
pub fn non_empty(a: &Floats<'_>, what: &str) -> PyResult<()> {
    if a.len() == 0 {
        return Err(PyValueError::new_err(format!("`{what}` is empty")));
    }
    Ok(())
}

/// A `ValueError` with the library's message.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A numpy array owning `v` (no copy).
pub fn array(py: Python<'_>, v: Vec<f64>) -> Py<PyArray1<f64>> {
    PyArray1::from_vec(py, v).unbind()
}

/// Checks that a sample rate is finite and positive.
pub fn rate(rate_hz: f64) -> PyResult<f64> {
    if rate_hz.is_finite() && rate_hz > 0.0 {
        Ok(rate_hz)
    } else {
        Err(PyValueError::new_err(format!(
            "`rate_hz` must be finite and > 0, got {rate_hz}"
        )))
    }
}

/// One of `names` (case-insensitive), or a `ValueError` listing them.
pub fn choice<T: Copy>(what: &str, given: &str, names: &[(&str, T)]) -> PyResult<T> {
    let g = given.to_ascii_lowercase();
    names
        .iter()
        .find(|(n, _)| *n == g)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let all: Vec<&str> = names.iter().map(|(n, _)| *n).collect();
            PyValueError::new_err(format!(
                "`{what}` must be one of {}, got {given:?}",
                all.join(", ")
            ))
        })
}
