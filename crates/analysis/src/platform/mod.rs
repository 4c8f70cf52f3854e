//! The platform file: one TOML file that describes a platform's sensors, their geometry and the
//! filter settings, for simulation and for processing real logs.
//!
//! Two layers, as a command-line tool separates what was typed from what drives the work:
//!
//! * [`PlatformFile`] and its tables are what the user writes: keys carry their unit in their
//!   name (`noise_density_deg_s_rt_hz`, `bias_mg`, `position_m`), degrees, g and µg allowed,
//!   unknown keys rejected (`deny_unknown_fields`);
//! * [`Platform`] is the validated model in SI units (rad/s, m/s², m, s, Hz), built by
//!   [`Platform::from_file`]; every out-of-range value is an error naming the key (with a
//!   1-based table index, `accelerometer[2].bandwidth_hz`) and the allowed range.
//!
//! [`Platform::paper_default`] is the built-in default platform of docs/design.md §2, and
//! [`default_platform_toml`] renders it as a commented file to start from. The reference of
//! every key is `docs/platform-file.md`.
//!
//! # Noise conventions
//!
//! Densities are one-sided. A sensor's white noise either passes through the sensor's bandwidth
//! model (`noise_filtered = true`: it originates in the sensing element) or is added at the
//! output, flat up to the Nyquist frequency (`false`: electronics and conversion noise, the flat
//! raw spectrum of the paper's gyro). A noise given as an RMS (`noise_rms_*`) is the standard
//! deviation of one output sample; the density follows as
//! `N = RMS / √B_n`, with `B_n` the noise-equivalent bandwidth of the bandwidth model when the
//! noise is filtered (`π f_c/2` first order, `ω_n/(8ζ)` second order) and `fs/2` otherwise. So
//! the paper's CF-1 accelerometer, "300 µg RMS over a 100 Hz bandwidth", is
//! `noise_rms_ug = 300`, `bandwidth_hz = 100` (first order, filtered): `N = 23.9 µg/√Hz`.
//!
//! # Layout
//!
//! One file per job: `schema` (the file as typed), `keys` (each key's unit, range and comment,
//! stated once), `validate` (file → model), `sensor` and `model` (the validated model),
//! `to_file` (model → file), `render` (the commented file) and `default` (the built-in
//! platform).

mod default;
mod error;
mod keys;
mod model;
mod render;
mod schema;
mod sensor;
mod to_file;
mod validate;

#[cfg(test)]
mod tests;

/// Which filter the platform runs (one list for the whole tool).
pub use crate::filter_kind::FilterKind;
pub use default::default_platform_toml;
pub use error::PlatformError;
pub(crate) use error::line_column;
pub use keys::MAX_SAMPLE_RATE_HZ;
pub use model::{FilterSettings, LogSettings, NoiseSource, Platform};
pub use render::render_commented;
pub use schema::{
    AccelerometerFile, AxisName, FilterFile, GyroFile, LogFile, NoiseSourceKind, PlatformFile,
    ResponseKind,
};
pub use sensor::{Accelerometer, ColumnUnit, Gyro, Response};
