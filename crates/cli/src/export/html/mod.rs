//! The HTML reports of every command, built with [`crate::report`] from the result models only:
//! one module per command's report.

mod filter;
mod noise;
mod response;

pub use filter::filter;
pub use noise::noise;
pub use response::response;
