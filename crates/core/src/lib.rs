//! # gyroaid-core
//!
//! What ships in firmware: the accelerometer-aided rate Kalman filters of Lin et al. (2011),
//! Butterworth biquads and the PT1 low-pass, accelerometer-array kinematics, and the analytic
//! frequency response of every filter. `#![no_std]`, no allocation, generic over `f32` and `f64`,
//! constant time per sample, and no panics on bad parameters: constructors validate and return
//! an [`Error`] that names the parameter.
//!
//! Units are SI throughout: rad/s, rad/s², m/s², m, s, Hz.
//!
//! | module | what |
//! | --- | --- |
//! | [`filter`] | the [`RateFilter`] trait every per-sample filter implements, the crossover |
//! | [`accel`] | angular acceleration from accelerometer pairs, the paper's triangle, any array |
//! | [`kalman`] | the paper's rate Kalman filter (eqs. 6–10) and its steady state |
//! | [`model_kalman`] | the sensor-aware model filter (rate, acceleration and sensor states), its Riccati solve |
//! | [`bias`] | the bias-aware two-state filter `[ω, b_α]` |
//! | [`guard`] | sensor-fault detection and fallback to the gyro around the rate filter |
//! | [`biquad`], [`butterworth`], [`pt1`] | second-order sections, Butterworth design, PT1 |
//! | [`pt_n`], [`notch`] | PT2 and PT3 (Betaflight's cutoff correction), the biquad notch (scipy's `iirnotch`) |
//! | [`dyn_notch`], [`rpm`] | notches that track the gyro spectrum's peaks, or the motors' harmonics |
//! | [`chain`], [`betaflight`] | filters in series; Betaflight's default gyro low-pass chain |
//! | [`response`] | analytic gain, phase, phase delay and group delay |
//! | [`two_axis`] | one triangle feeding one filter per axis (the paper's two-axis platform) |
//! | [`axis`] | the axes of the platform frame |
//! | [`units`] | physical constants and unit conversions |
#![no_std]
#![forbid(unsafe_code)]

pub mod accel;
pub mod axis;
pub mod betaflight;
pub mod bias;
pub mod biquad;
pub mod butterworth;
pub mod chain;
pub mod dyn_notch;
pub mod error;
pub mod filter;
pub mod guard;
pub mod kalman;
pub mod model_kalman;
pub mod notch;
pub mod pt1;
pub mod pt_n;
pub mod real;
pub mod response;
pub mod rpm;
pub mod two_axis;
pub mod units;

pub use axis::Axis;
pub use error::Error;
pub use filter::RateFilter;
pub use real::Real;
pub use response::{FrequencyResponse, Response};
