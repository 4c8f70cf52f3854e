//! The unit every column carries, and the choice between SI values and the logged numbers.

use std::fmt;

/// Whether [`crate::Log::read`] converts values to SI or returns the numbers as logged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scaling {
    /// Physical quantities in SI (rad/s, m/s², s, m, T, °C) with the header's scale factors
    /// applied; quantities without a physical unit (throttle, motor commands, PID terms, debug
    /// values, flags) stay as logged and say so in their [`Unit::Raw`].
    #[default]
    Si,
    /// Every value exactly as the file stores it (after the format's own decoding: blackbox
    /// predictors, ULog field types), with the logged unit stated. Useful to compare with other
    /// decoders' exports digit for digit.
    AsLogged,
}

/// The unit of a column.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Unit {
    /// An SI unit or one accepted with SI, after any conversion the reader made: `"rad/s"`,
    /// `"m/s^2"`, `"s"`, `"m"`, `"m/s"`, `"T"`, `"degC"`, or `"1"` for a dimensionless number
    /// (a quaternion component, a normalized command).
    Si(&'static str),
    /// A value kept in the units the firmware logs, described for a reader: for example
    /// `"throttle command, us of RC pulse (1000-2000)"` or `"debug value (debug_mode 8)"`.
    Raw(String),
    /// Neither the file nor this reader knows the unit (a ULog field of a topic the reader has
    /// no table for). The value is the logged number.
    NotRecorded,
}

impl Unit {
    /// The short label used in listings: the SI symbol, the raw description, or
    /// `"unit not recorded"`.
    pub fn label(&self) -> &str {
        match self {
            Unit::Si(s) => s,
            Unit::Raw(s) => s,
            Unit::NotRecorded => "unit not recorded",
        }
    }

    /// True for [`Unit::Si`].
    pub fn is_si(&self) -> bool {
        matches!(self, Unit::Si(_))
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// Standard gravity (m/s²), CGPM 1901; the blackbox accelerometer is logged in units of
/// `acc_1G` counts per g.
pub(crate) const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// One gauss in tesla.
pub(crate) const TESLA_PER_GAUSS: f64 = 1e-4;

/// Microseconds per second. Times divide by it (one correctly rounded operation, so 2003010 µs
/// is exactly the double nearest 2.00301 s).
pub(crate) const US_PER_S: f64 = 1e6;

/// How a logged number becomes the SI value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Scale {
    /// Multiply by this factor.
    Times(f64),
    /// Divide by this divisor (for µs to s, one correctly rounded operation).
    Per(f64),
}

impl Scale {
    #[inline]
    pub(crate) fn apply(self, v: f64) -> f64 {
        match self {
            Scale::Times(1.0) => v,
            Scale::Times(f) => v * f,
            Scale::Per(d) => v / d,
        }
    }
}

/// The unit of a field in SI (and how to get there from the logged number) and as logged.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct UnitRule {
    pub(crate) si: Unit,
    pub(crate) scale: Scale,
    pub(crate) logged: Unit,
}

impl UnitRule {
    /// Logged in this SI unit already.
    pub(crate) fn same(u: &'static str) -> UnitRule {
        UnitRule {
            si: Unit::Si(u),
            scale: Scale::Times(1.0),
            logged: Unit::Si(u),
        }
    }

    /// Converted to `si` by `scale` from the unit described by `logged`.
    pub(crate) fn converted(si: &'static str, scale: Scale, logged: impl Into<String>) -> UnitRule {
        UnitRule {
            si: Unit::Si(si),
            scale,
            logged: Unit::Raw(logged.into()),
        }
    }

    /// Kept as logged, described.
    pub(crate) fn raw(s: impl Into<String>) -> UnitRule {
        let s = s.into();
        UnitRule {
            si: Unit::Raw(s.clone()),
            scale: Scale::Times(1.0),
            logged: Unit::Raw(s),
        }
    }

    /// Microseconds, read as seconds.
    pub(crate) fn micro_seconds() -> UnitRule {
        UnitRule::converted("s", Scale::Per(US_PER_S), "us")
    }

    /// Not known.
    pub(crate) fn not_recorded() -> UnitRule {
        UnitRule {
            si: Unit::NotRecorded,
            scale: Scale::Times(1.0),
            logged: Unit::NotRecorded,
        }
    }

    /// The unit and scale a read uses.
    pub(crate) fn for_scaling(&self, scaling: Scaling) -> (Scale, Unit) {
        match scaling {
            Scaling::Si => (self.scale, self.si.clone()),
            Scaling::AsLogged => (Scale::Times(1.0), self.logged.clone()),
        }
    }
}
