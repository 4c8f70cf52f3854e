//! The HTML reports of every command, built with [`crate::report`] from the result models only:
//! one module per command's report.

mod filter;

pub use filter::filter;
