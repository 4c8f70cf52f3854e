//! The exporters: one per format, each rendering the result models of every command and
//! computing nothing (the numbers, the figure data and the notes come with the results, from
//! `gyroaid-analysis`). Modelled on hyperfine's `src/export/`.
//!
//! - [`results`]: what a command hands to its exporters when the analysis result needs the
//!   command's context beside it (the log's name and time report, the files written); these
//!   structs are also the JSON of `--json` and `results.json`, serialized by [`crate::io::json`].
//! - [`text`]: the terminal tables and summaries.
//! - [`csv`]: the CSV files, through [`crate::io::csv_out`].
//! - [`toml`]: TOML for the platform file (`tune`'s `[filter]` table, `calibrate`'s file).
//! - [`html`]: the HTML reports, built with [`crate::report`].
//!
//! Where the exporters write (files, standard output, `-q`) is the commands' business, through
//! [`crate::io::output`] and [`crate::commands::Context`].

pub mod csv;
pub mod html;
pub mod results;
pub mod text;
pub mod toml;
