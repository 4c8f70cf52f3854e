//! `read_log`: PX4 ULog, blackbox and CSV logs through gyroaid-logs (the CSV reader the
//! command line uses), as numpy columns with units.

use gyroaid_logs::csv::time::{GapPolicy, IrregularPolicy, TimePolicy};
use gyroaid_logs::csv::units::Quantity;
use gyroaid_logs::csv::{ColumnRequest, Input, ReadOptions, TimeSource};
use gyroaid_logs::{Request, Scaling};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::args::{array, choice, value_error};

/// `gyroaid.read_log`: see gyroaid.pyi.
#[pyfunction]
#[pyo3(signature = (path, fields = None, topic = None, log = 0, scaling = "si", time = None))]
fn read_log<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    fields: Option<Vec<String>>,
    topic: Option<String>,
    log: usize,
    scaling: &str,
    time: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let scaling = choice(
        "scaling",
        scaling,
        &[("si", Scaling::Si), ("as_logged", Scaling::AsLogged)],
    )?;
    if !is_flight_log(&path) {
        if topic.is_some() || log != 0 {
            return Err(value_error(format!(
                "{}: topic and log choose within a PX4 ULog or blackbox log; this file is CSV",
                path.display()
            )));
        }
        return read_csv(py, &path, fields, scaling, time);
    }
    if time.is_some() {
        return Err(value_error(format!(
            "{}: time names a CSV time column; a ULog or blackbox log carries its own",
            path.display()
        )));
    }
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

/// Whether the file starts like a ULog or holds a blackbox start line (in its first MiB); a
/// file that cannot be read goes to the CSV reader, which names it in its error.
fn is_flight_log(path: &std::path::Path) -> bool {
    use std::io::Read as _;
    let mut head = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(1 << 20).read_to_end(&mut head))
        .is_ok()
        && gyroaid_logs::detect(&head).is_some()
}

/// A CSV (or gzip CSV) log: every column but the time (or `fields`), in SI from the header's
/// units (as written with `as_logged`); the time from `time` or a `t`/`time` column, gaps kept
/// and irregular steps accepted (a reader refuses nothing the data can mean), exact
/// duplicated rows dropped as the command line does.
fn read_csv<'py>(
    py: Python<'py>,
    path: &std::path::Path,
    fields: Option<Vec<String>>,
    scaling: Scaling,
    time: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let options = ReadOptions {
        time: time.map_or(TimeSource::Auto, TimeSource::Column),
        time_policy: TimePolicy {
            gaps: GapPolicy::Keep,
            irregular: IrregularPolicy::Accept,
            ..TimePolicy::default()
        },
        ..ReadOptions::default()
    };
    let input = Input::Path(path.to_path_buf());
    let table = py
        .detach(|| {
            let open = gyroaid_logs::csv::open_table(
                &input,
                &options,
                &gyroaid_analysis::progress::NoProgress,
            )?;
            let specs: Vec<String> = match fields {
                Some(f) => f,
                None => {
                    let time = open.time_header();
                    open.headers()
                        .filter(|h| Some(*h) != time.as_deref())
                        .map(str::to_string)
                        .collect()
                }
            };
            let requests = specs
                .iter()
                .map(|f| ColumnRequest::parse(f, Quantity::Any).map(|r| r.allow_non_finite()))
                .collect::<Result<Vec<_>, _>>()?;
            open.read(&requests)
        })
        .map_err(value_error)?;
    let time_s = table.times_s();
    let columns = PyDict::new(py);
    let units = PyDict::new(py);
    for c in table.columns {
        let (unit, values) = match scaling {
            Scaling::Si => (c.unit.quantity().si_unit().symbol(), c.values),
            Scaling::AsLogged => (
                c.unit.symbol(),
                c.values.iter().map(|&v| c.unit.from_si(v)).collect(),
            ),
        };
        units.set_item(&c.header, unit)?;
        columns.set_item(c.header, array(py, values))?;
    }
    let d = PyDict::new(py);
    d.set_item("source", table.source)?;
    d.set_item("time_s", array(py, time_s))?;
    d.set_item("columns", columns)?;
    d.set_item("units", units)?;
    d.set_item("damage", table.time_report.summary(&options.time_policy))?;
    d.set_item("clean", !table.time_report.has_defects())?;
    Ok(d)
}

/// Adds `read_log` to the package.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_log, m)?)
}
