//! # gyroaid (Python)
//!
//! The Python package `gyroaid`: the analysis of [`gyroaid_analysis`], the rate filters of
//! [`gyroaid_core`] and the log readers of [`gyroaid_logs`] over numpy arrays. Inputs are read in place when they are contiguous `f64`
//! arrays (anything else array-like is converted once); outputs are numpy arrays that take over
//! the Rust vectors without a copy. Long work runs with the GIL released. Bad input raises
//! `ValueError` with the library's message, which names the parameter.
//!
//! | module | what |
//! | --- | --- |
//! | [`noise`] | `allan`, `welch`, `ieee952`, `noise_levels`, and the `Allan` result |
//! | [`filters`] | the filters over arrays (`kalman`, `butterworth`, `notch`, …) and per-sample `Filter` objects |
//! | [`optimal`] | the optimal filter and smoother designed for a platform (`optimal`, `Optimal`, `smoother`, `Smoother`) |
//! | [`logs`] | `read_log`: PX4 ULog and blackbox logs as numpy columns with units |
//! | [`sim`] | `Platform` (the platform file) and `simulate` |
//! | [`fleet`] | `summarize`: one log's rows of the command line's multi-log `summary.csv`, for Dask or Spark |
//! | [`args`] | the shared argument handling: arrays in and out, names of kinds and windows |

use pyo3::prelude::*;

pub mod args;
pub mod filters;
pub mod fleet;
pub mod logs;
pub mod noise;
pub mod optimal;
pub mod sim;

/// The extension module.
#[pymodule]
fn gyroaid(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    noise::register(m)?;
    filters::register(m)?;
    logs::register(m)?;
    sim::register(m)?;
    optimal::register(m)?;
    fleet::register(m)?;
    Ok(())
}
