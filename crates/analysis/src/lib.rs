//! # gyroaid-analysis
//!
//! The host-side analysis of gyroaid, in `f64` and SI units: Welch PSD, noise levels, Allan
//! deviation and IEEE Std 952 noise terms; sensor and platform simulation and the platform file;
//! measured response and delay; the stabilization loop.

pub mod allan;
pub mod array_eval;
pub mod calibrate;
pub mod column_noise;
pub mod convert;
pub mod delay;
pub mod faults;
pub mod filter_kind;
pub mod filter_response;
pub mod ieee952;
pub mod levels;
pub mod log_filter;
pub mod platform;
pub mod progress;
pub mod psd;
pub mod rate_filter;
pub mod reproduce;
pub mod sim;
pub mod stabilize;
pub mod tune;
mod vec3;
