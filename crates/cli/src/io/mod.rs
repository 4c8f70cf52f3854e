//! Input and output: everything a command reads and writes goes through here. The commands
//! validate their flags, call the analysis and hand the results to [`crate::export`]; they
//! open no file themselves. See `docs/cli.md` for the user's view.
//!
//! Reading:
//! - [`log`]: how a command reads its log (the flag groups, a platform's column map, the
//!   sensor-array reader) on top of the library's CSV reader [`gyroaid_logs::csv`] (CSV, gzip,
//!   stdin → [`Table`], columns chosen by name, units converted), re-exported here with its
//!   [`units`] (units in headers, `gyro_x[deg/s]`, and their SI factors) and [`time`] (time
//!   stamps checked and repaired: duplicates, gaps, irregular rate);
//! - [`flight`]: PX4 ULog and blackbox logs (told by content) read into the same [`Table`];
//!   Parquet, Arrow IPC and `.npy` logs (told by content too) are read by
//!   [`gyroaid_logs::columnar`] into it as well;
//! - [`args`]: the shared input flags (`--rate`, `--time`, `--gaps`, ...) for clap;
//! - [`platform`]: the platform file, loaded and validated once, matched to a log's rate.
//!
//! Writing:
//! - [`output`]: one transaction for all the files of a run (any folders, gzip, `--out -`) on
//!   top of
//! - [`atomic`]: atomic file writes and output-folder staging;
//! - [`csv_out`]: CSV with unit headers, fast float formatting;
//! - [`sink`]: tables written in row blocks ([`sink::TableSink`]);
//! - [`columnar_out`]: Parquet, Arrow IPC (Feather) and `.npy` tables, by extension;
//! - [`json`]: JSON results with units in their keys;
//! - [`target`]: what an output path is (file, folder, device, link, one of the inputs) and
//!   how it may be written;
//! - [`cleanup`]: the journal a signal handler undoes on SIGINT/SIGTERM/SIGHUP, and the sweep
//!   of temporary files that dead processes left behind.
//!
//! And: [`progress`], a terminal progress bar for [`gyroaid_analysis::progress::Progress`];
//! [`exit`], the exit-code scheme.

pub mod args;
pub mod atomic;
pub mod cleanup;
pub mod columnar_out;
pub mod csv_out;
mod error;
pub mod exit;
pub mod flight;
pub mod json;
pub mod log;
pub mod motors;
pub mod output;
pub mod platform;
pub mod progress;
pub mod sink;
pub mod target;

pub use args::ReadArgs;
pub use error::OutputError;
pub use gyroaid_logs::csv::{
    Column, ColumnRequest, CsvReader, DuplicatePolicy, GapPolicy, Input, InputError,
    IrregularPolicy, Location, OpenTable, Quantity, ReadOptions, Table, TimeAxis, TimePolicy,
    TimeReport, TimeSource, Unit, read_table_from,
};
pub use gyroaid_logs::csv::{time, units};
pub use log::{open_table, read_table, read_table_with_progress};
