//! `summarize`: one log's rows of a multi-log run's `summary.csv`, computed by the command
//! line's own code (`gyroaid::fleet::summarize`), for a distributed engine (Dask, Spark) to
//! map over a bucket of logs (docs/fleet.md).

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::args::value_error;

/// A keyword setting as the command's flag: `columns=["gyro_x", "gyro_y"]` is `--columns
/// gyro_x,gyro_y`, `paper_literal=True` is `--paper-literal` (`False` leaves it out).
fn flag(name: &str, value: &Bound<'_, PyAny>, out: &mut Vec<String>) -> PyResult<()> {
    let flag = format!("--{}", name.replace('_', "-"));
    if value.is_none() {
        return Ok(());
    }
    if let Ok(b) = value.cast::<PyBool>() {
        if b.is_true() {
            out.push(flag);
        }
        return Ok(());
    }
    let text = |v: &Bound<'_, PyAny>| -> PyResult<String> {
        if v.is_instance_of::<PyString>()
            || v.is_instance_of::<PyInt>()
            || v.is_instance_of::<PyFloat>()
        {
            Ok(v.str()?.to_string())
        } else {
            Err(value_error(format!(
                "setting {name}: expected text, a number, a bool or a list of them, got {}",
                v.get_type().name()?
            )))
        }
    };
    let joined = if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        value
            .try_iter()?
            .map(|v| text(&v?))
            .collect::<PyResult<Vec<_>>>()?
            .join(",")
    } else {
        text(value)?
    };
    out.push(flag);
    out.push(joined);
    Ok(())
}

/// `gyroaid.summarize`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (path, kind = "noise", **settings))]
fn summarize<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    kind: &str,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyList>> {
    let mut args = Vec::new();
    if let Some(settings) = settings {
        for (k, v) in settings.iter() {
            flag(&k.extract::<String>()?, &v, &mut args)?;
        }
    }
    let log = path.display().to_string();
    let rows = py
        .detach(|| gyroaid_cli::fleet::summarize(kind, &log, &args))
        .map_err(|e| value_error(format!("{e:#}")))?;
    let list = PyList::empty(py);
    for row in rows {
        let d = PyDict::new(py);
        for (header, value) in row.0 {
            d.set_item(header, to_py(py, &value)?)?;
        }
        list.append(d)?;
    }
    Ok(list)
}

/// A summary value as Python: None, bool, int, float or str.
fn to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i)) => i.into_pyobject(py)?.into_any(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        other => PyString::new(py, &other.to_string()).into_any(),
    })
}

/// Adds `summarize` to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(summarize, m)?)
}
