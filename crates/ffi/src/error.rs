//! The error codes of the init functions and their messages.
//!
//! A code names the parameter at fault, so a firmware log line with the number alone says what
//! to fix; [`gyroaid_error_message`] gives the sentence. The codes are stable: new ones are
//! added at the end.

use core::ffi::{c_char, c_int};

use gyroaid_core::Error;

/// Success.
pub const GYROAID_OK: c_int = 0;
/// The filter pointer is NULL.
pub const GYROAID_ERR_NULL: c_int = -1;
/// `sample_period_s` is not finite or outside [1e-9, 1e3] s.
pub const GYROAID_ERR_SAMPLE_PERIOD_S: c_int = -2;
/// `r` is not finite, not > 0, above 1e100, or not representable in the filter's float type.
pub const GYROAID_ERR_R: c_int = -3;
/// `q` is not finite, negative, above 1e100, or not representable in the filter's float type.
pub const GYROAID_ERR_Q: c_int = -4;
/// `bias_q_per_step` is not finite, not > 0, above 1e100, or not representable.
pub const GYROAID_ERR_BIAS_Q_PER_STEP: c_int = -5;
/// The gain `k` is not finite or outside (0, 1].
pub const GYROAID_ERR_K: c_int = -6;
/// The Butterworth `order` is outside 1..=8.
pub const GYROAID_ERR_ORDER: c_int = -7;
/// `cutoff_hz` is not finite, not > 0, or not below the Nyquist frequency `rate_hz / 2`.
pub const GYROAID_ERR_CUTOFF_HZ: c_int = -8;
/// `rate_hz` (the sample rate) is not finite or not > 0.
pub const GYROAID_ERR_RATE_HZ: c_int = -9;
/// The initial rate `x0` is not finite.
pub const GYROAID_ERR_X0: c_int = -10;
/// A steady-state Riccati solve did not converge (the bias-aware filter's, or the optimal
/// filter's: a model with a mode that is unstable and that the measurements cannot see).
pub const GYROAID_ERR_NO_CONVERGENCE: c_int = -11;
/// Another parameter is invalid (not returned by the filters of this version; kept so that a
/// future parameter without its own code still fails loudly).
pub const GYROAID_ERR_PARAMETER: c_int = -12;
/// The filter was not initialized (or its init failed): returned by the reset functions.
pub const GYROAID_ERR_NOT_INITIALIZED: c_int = -13;
/// The notch's `centre_hz` is not finite, not > 0, or not below the Nyquist frequency.
pub const GYROAID_ERR_CENTRE_HZ: c_int = -14;
/// The notch's `bandwidth_hz` is not finite, not > 0, or not below the Nyquist frequency.
pub const GYROAID_ERR_BANDWIDTH_HZ: c_int = -15;
/// The optimal filter's `phi` (state transition) is NULL, not finite, or not representable in
/// the filter's float type.
pub const GYROAID_ERR_PHI: c_int = -16;
/// The optimal filter's `q_process` (process-noise covariance) is NULL, not finite, or not a
/// covariance (symmetric with a non-negative diagonal).
pub const GYROAID_ERR_Q_PROCESS: c_int = -17;
/// The optimal filter's `h` (measurement matrix) is NULL, not finite, or not representable.
pub const GYROAID_ERR_H: c_int = -18;
/// The optimal filter's `r_measurement` (measurement-noise covariance) is NULL, not finite, or
/// not symmetric positive definite.
pub const GYROAID_ERR_R_MEASUREMENT: c_int = -19;

/// Every code with its message, in code order; the messages are NUL-terminated.
const MESSAGES: [(c_int, &core::ffi::CStr); 20] = [
    (GYROAID_OK, c"success"),
    (GYROAID_ERR_NULL, c"the filter pointer is NULL"),
    (
        GYROAID_ERR_SAMPLE_PERIOD_S,
        c"sample_period_s must be finite and lie in [1e-9, 1e3] s",
    ),
    (
        GYROAID_ERR_R,
        c"r (gyro noise variance per sample, (rad/s)^2) must be finite and in (0, 1e100], with r*r representable in the filter's float type",
    ),
    (
        GYROAID_ERR_Q,
        c"q (angular-acceleration noise variance, (rad/s^2)^2) must be finite and in [0, 1e100], with T*T*q representable in the filter's float type",
    ),
    (
        GYROAID_ERR_BIAS_Q_PER_STEP,
        c"bias_q_per_step (bias random walk per step, (rad/s^2)^2) must be finite and in (0, 1e100], representable in the filter's float type",
    ),
    (GYROAID_ERR_K, c"k (the steady-state gain) must lie in (0, 1]"),
    (GYROAID_ERR_ORDER, c"order must lie in 1..8"),
    (
        GYROAID_ERR_CUTOFF_HZ,
        c"cutoff_hz must be finite, > 0 and below the Nyquist frequency rate_hz / 2",
    ),
    (GYROAID_ERR_RATE_HZ, c"rate_hz must be finite and > 0"),
    (GYROAID_ERR_X0, c"x0 (the initial rate, rad/s) must be finite"),
    (
        GYROAID_ERR_NO_CONVERGENCE,
        c"the steady-state Riccati solve did not converge (bias-aware filter: check r, q and bias_q_per_step; optimal filter: the model has an unstable mode the measurements cannot see)",
    ),
    (GYROAID_ERR_PARAMETER, c"a filter parameter is invalid"),
    (
        GYROAID_ERR_NOT_INITIALIZED,
        c"the filter is not initialized (its init function was not called or failed)",
    ),
    (
        GYROAID_ERR_CENTRE_HZ,
        c"centre_hz (the notch's centre frequency) must be finite, > 0 and below the Nyquist frequency rate_hz / 2",
    ),
    (
        GYROAID_ERR_BANDWIDTH_HZ,
        c"bandwidth_hz (the notch's -3 dB bandwidth) must be finite, > 0 and below the Nyquist frequency rate_hz / 2",
    ),
    (
        GYROAID_ERR_PHI,
        c"phi (the optimal filter's state transition, row-major N x N) must be non-NULL, finite and representable in the filter's float type",
    ),
    (
        GYROAID_ERR_Q_PROCESS,
        c"q_process (the optimal filter's process-noise covariance per sample, row-major N x N) must be non-NULL, finite, symmetric, with a non-negative diagonal",
    ),
    (
        GYROAID_ERR_H,
        c"h (the optimal filter's measurement matrix, row-major M x N) must be non-NULL, finite and representable in the filter's float type",
    ),
    (
        GYROAID_ERR_R_MEASUREMENT,
        c"r_measurement (the optimal filter's measurement-noise covariance, row-major M x M) must be non-NULL, finite, symmetric positive definite",
    ),
];

/// The code of a core error: the parameter it names.
/// The parameter a core error names, when it names one.
fn parameter(error: &Error) -> Option<&'static str> {
    match *error {
        Error::NonFinite { parameter }
        | Error::NotPositive { parameter, .. }
        | Error::Negative { parameter, .. }
        | Error::OutOfRange { parameter, .. }
        | Error::LengthMismatch { parameter, .. }
        | Error::NotPositiveDefinite { parameter } => Some(parameter),
        _ => None,
    }
}

pub(crate) fn code(error: Error) -> c_int {
    let parameter = match error {
        Error::CutoffAboveNyquist { .. } => "cutoff_hz",
        Error::NoConvergence { .. } => return GYROAID_ERR_NO_CONVERGENCE,
        Error::NonFinite { .. }
        | Error::NotPositive { .. }
        | Error::Negative { .. }
        | Error::OutOfRange { .. }
        | Error::LengthMismatch { .. }
        | Error::NotPositiveDefinite { .. } => parameter(&error).unwrap_or(""),
        // Accelerometer-array errors: not reachable from the filters exported here.
        Error::ZeroSensitiveAxis { .. }
        | Error::UnresolvableAxis { .. }
        | Error::NoAxisRequested => {
            return GYROAID_ERR_PARAMETER;
        }
    };
    match parameter {
        "sample_period_s" => GYROAID_ERR_SAMPLE_PERIOD_S,
        "r" => GYROAID_ERR_R,
        "q" | "missing_accel_q" => GYROAID_ERR_Q,
        "bias_q_per_step" => GYROAID_ERR_BIAS_Q_PER_STEP,
        "k" => GYROAID_ERR_K,
        "order" => GYROAID_ERR_ORDER,
        "cutoff_hz" => GYROAID_ERR_CUTOFF_HZ,
        "sample_rate_hz" => GYROAID_ERR_RATE_HZ,
        "centre_hz" => GYROAID_ERR_CENTRE_HZ,
        "bandwidth_hz" => GYROAID_ERR_BANDWIDTH_HZ,
        _ => GYROAID_ERR_PARAMETER,
    }
}

/// The code of a core error from the optimal filter's init: its matrices are named `phi`, `q`,
/// `h`, `r` by the core, `phi`, `q_process`, `h`, `r_measurement` in C.
pub(crate) fn model_code(error: Error) -> c_int {
    match parameter(&error) {
        Some("phi") => GYROAID_ERR_PHI,
        Some("q") => GYROAID_ERR_Q_PROCESS,
        Some("h") => GYROAID_ERR_H,
        Some("r") => GYROAID_ERR_R_MEASUREMENT,
        _ => code(error),
    }
}

/// The message of an error code returned by an init function: a static, NUL-terminated string
/// naming the parameter and what it must satisfy. An unknown code gives "unknown gyroaid error
/// code". Never NULL; the caller must not free it.
#[unsafe(no_mangle)]
pub extern "C" fn gyroaid_error_message(code: c_int) -> *const c_char {
    MESSAGES
        .iter()
        .find(|(c, _)| *c == code)
        .map_or(c"unknown gyroaid error code", |(_, m)| m)
        .as_ptr()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_consecutive_and_messages_name_their_parameter() {
        for (i, (c, m)) in MESSAGES.iter().enumerate() {
            assert_eq!(*c, -(i as c_int));
            assert!(!m.to_bytes().is_empty());
        }
        let named = [
            (GYROAID_ERR_SAMPLE_PERIOD_S, "sample_period_s"),
            (GYROAID_ERR_R, "r ("),
            (GYROAID_ERR_Q, "q ("),
            (GYROAID_ERR_BIAS_Q_PER_STEP, "bias_q_per_step"),
            (GYROAID_ERR_K, "k ("),
            (GYROAID_ERR_ORDER, "order"),
            (GYROAID_ERR_CUTOFF_HZ, "cutoff_hz"),
            (GYROAID_ERR_RATE_HZ, "rate_hz"),
            (GYROAID_ERR_X0, "x0"),
            (GYROAID_ERR_CENTRE_HZ, "centre_hz"),
            (GYROAID_ERR_BANDWIDTH_HZ, "bandwidth_hz"),
            (GYROAID_ERR_PHI, "phi ("),
            (GYROAID_ERR_Q_PROCESS, "q_process"),
            (GYROAID_ERR_H, "h ("),
            (GYROAID_ERR_R_MEASUREMENT, "r_measurement"),
        ];
        for (c, name) in named {
            let m = MESSAGES[(-c) as usize].1.to_str().unwrap();
            assert!(m.starts_with(name), "{c}: {m}");
        }
    }
}
