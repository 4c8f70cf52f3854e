//! The HTML reports of every command, built with [`crate::report`] from the result models only:
//! one module per command's report.

mod array_eval;
mod calibrate;
mod filter;
mod noise;
mod reproduce;
mod response;
mod stabilize;

pub use array_eval::array_eval;
pub use calibrate::calibrate;
pub use filter::filter;
pub use noise::noise;
pub use reproduce::reproduce;
pub use response::response;
pub use stabilize::{stabilize, stabilize_section};
