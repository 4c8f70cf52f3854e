//! The one error type of the core: every variant names the parameter at fault.

use core::fmt;

use crate::axis::Axis;

/// What went wrong with a parameter. Values are carried as `f64` whatever the filter's scalar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// A parameter is NaN or infinite.
    NonFinite {
        /// Name of the parameter, as in the API (`"sample_rate_hz"`).
        parameter: &'static str,
    },
    /// A parameter must be strictly positive.
    NotPositive {
        /// Name of the parameter.
        parameter: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter must not be negative.
    Negative {
        /// Name of the parameter.
        parameter: &'static str,
        /// The value given.
        value: f64,
    },
    /// A parameter lies outside its allowed range (inclusive bounds).
    OutOfRange {
        /// Name of the parameter.
        parameter: &'static str,
        /// The value given.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
    },
    /// A filter cutoff at or above the Nyquist frequency.
    CutoffAboveNyquist {
        /// The cutoff given, Hz.
        cutoff_hz: f64,
        /// Half the sample rate, Hz.
        nyquist_hz: f64,
    },
    /// An accelerometer's sensitive axis has zero length.
    ZeroSensitiveAxis {
        /// Index of the accelerometer in the array.
        accelerometer: usize,
    },
    /// The accelerometer layout cannot resolve the angular acceleration about this axis.
    UnresolvableAxis {
        /// The axis the layout cannot see (or cannot tell apart from the other unknowns).
        axis: Axis,
    },
    /// No angular-acceleration axis was requested from an accelerometer array.
    NoAxisRequested,
    /// A slice or list has the wrong length.
    LengthMismatch {
        /// Name of the parameter.
        parameter: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A matrix that must be symmetric positive definite is not (a covariance, a gain solve).
    NotPositiveDefinite {
        /// Name of the matrix parameter.
        parameter: &'static str,
    },
    /// An iterative solve (the bias-aware filter's steady state) did not converge.
    NoConvergence {
        /// What was being solved.
        what: &'static str,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite { parameter } => write!(f, "`{parameter}` must be finite"),
            Error::NotPositive { parameter, value } => {
                write!(f, "`{parameter}` must be > 0, got {value}")
            }
            Error::Negative { parameter, value } => {
                write!(f, "`{parameter}` must be >= 0, got {value}")
            }
            Error::OutOfRange {
                parameter,
                value,
                min,
                max,
            } => write!(f, "`{parameter}` must lie in [{min}, {max}], got {value}"),
            Error::CutoffAboveNyquist {
                cutoff_hz,
                nyquist_hz,
            } => write!(
                f,
                "cutoff {cutoff_hz} Hz must lie below the Nyquist frequency {nyquist_hz} Hz"
            ),
            Error::ZeroSensitiveAxis { accelerometer } => write!(
                f,
                "accelerometer {accelerometer} has a zero-length sensitive axis"
            ),
            Error::UnresolvableAxis { axis } => write!(
                f,
                "the accelerometer layout cannot resolve angular acceleration about the {axis} axis"
            ),
            Error::LengthMismatch {
                parameter,
                expected,
                got,
            } => write!(f, "`{parameter}` must have length {expected}, got {got}"),
            Error::NoAxisRequested => {
                f.write_str("no angular-acceleration axis was requested from the array")
            }
            Error::NotPositiveDefinite { parameter } => {
                write!(f, "`{parameter}` must be symmetric positive definite")
            }
            Error::NoConvergence { what } => write!(f, "{what} did not converge"),
        }
    }
}

impl core::error::Error for Error {}

/// Checks that `value` is finite.
pub(crate) fn finite(parameter: &'static str, value: f64) -> Result<f64, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite { parameter })
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(parameter: &'static str, value: f64) -> Result<f64, Error> {
    finite(parameter, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(Error::NotPositive { parameter, value })
    }
}

/// Checks that a count (a const generic, an order) lies in `[min, max]`.
pub(crate) fn count_in(
    parameter: &'static str,
    value: usize,
    min: usize,
    max: usize,
) -> Result<usize, Error> {
    if (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            parameter,
            value: value as f64,
            min: min as f64,
            max: max as f64,
        })
    }
}

/// Checks that `value` (already checked positive) lies below `limit_hz`, the Nyquist frequency.
pub(crate) fn below(parameter: &'static str, value: f64, limit_hz: f64) -> Result<f64, Error> {
    if value < limit_hz {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            parameter,
            value,
            min: 0.0,
            max: limit_hz,
        })
    }
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(parameter: &'static str, value: f64) -> Result<f64, Error> {
    finite(parameter, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::Negative { parameter, value })
    }
}

/// Converts a validated parameter to the filter's scalar `T`, refusing values that overflow it
/// or (for a positive value) underflow to zero, so that a filter built in `f32` from `f64`
/// parameters cannot produce a non-finite output from finite input.
pub(crate) fn representable<T: crate::real::Real>(
    parameter: &'static str,
    value: f64,
) -> Result<T, Error> {
    let v = T::from_f64(value);
    let max = T::max_value().to_f64();
    let min = T::min_positive_value().to_f64();
    if !v.is_finite() || (value != 0.0 && v == T::zero()) {
        return Err(Error::OutOfRange {
            parameter,
            value,
            min,
            max,
        });
    }
    Ok(v)
}

/// Largest sample period the filters accept, s (slower than any rate loop; keeps `T²·P`
/// representable).
pub(crate) const MAX_SAMPLE_PERIOD_S: f64 = 1e3;
/// Smallest sample period the filters accept, s (1 GHz).
pub(crate) const MIN_SAMPLE_PERIOD_S: f64 = 1e-9;
/// Largest noise variance (`R`, `Q`, bias random walk) the filters accept, in any unit.
pub(crate) const MAX_VARIANCE: f64 = 1e100;

/// Checks a sample period against the supported range.
pub(crate) fn sample_period(value: f64) -> Result<f64, Error> {
    let t = positive("sample_period_s", value)?;
    if !(MIN_SAMPLE_PERIOD_S..=MAX_SAMPLE_PERIOD_S).contains(&t) {
        return Err(Error::OutOfRange {
            parameter: "sample_period_s",
            value: t,
            min: MIN_SAMPLE_PERIOD_S,
            max: MAX_SAMPLE_PERIOD_S,
        });
    }
    Ok(t)
}

/// Checks a variance against the supported range (0 allowed when `allow_zero`).
pub(crate) fn variance(
    parameter: &'static str,
    value: f64,
    allow_zero: bool,
) -> Result<f64, Error> {
    let v = if allow_zero {
        non_negative(parameter, value)?
    } else {
        positive(parameter, value)?
    };
    if v > MAX_VARIANCE {
        return Err(Error::OutOfRange {
            parameter,
            value: v,
            min: 0.0,
            max: MAX_VARIANCE,
        });
    }
    Ok(v)
}
