//! `read_log`: PX4 ULog and blackbox logs through gyroaid-logs, as numpy columns with units.

use gyroaid_logs::{Request, Scaling};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args::{array, choice, value_error};

/// `gyroaid.read_log`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (path, fields = None, topic = None, log = 0, scaling = "si"))]
fn read_log<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    fields: Option<Vec<String>>,
    topic: Option<String>,
    log: usize,
    scaling: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let scaling = choice(
        "scaling",
        scaling,
        &[("si", Scaling::Si), ("as_logged", Scaling::AsLogged)],
    )?;
    let request = Request {
        log_index: log,
        topic,
        fields: fields.unwrap_or_default(),
        scaling,
    };
    let table = py
        .detach(|| gyroaid_logs::open(&path).and_then(|l| l.read(&request)))
        .map_err(value_error)?;
    let columns = PyDict::new(py);
    let units = PyDict::new(py);
    for c in table.columns {
        units.set_item(&c.name, c.unit.label())?;
        columns.set_item(c.name, array(py, c.values))?;
    }
    let d = PyDict::new(py);
    d.set_item("source", table.source)?;
    d.set_item("time_s", array(py, table.time_s))?;
    d.set_item("columns", columns)?;
    d.set_item("units", units)?;
    d.set_item("damage", table.skips.summary())?;
    d.set_item("clean", table.skips.is_clean())?;
    Ok(d)
}

/// Adds `read_log` to the package.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_log, m)?)
}
