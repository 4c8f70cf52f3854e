//! Units in column headers, and their conversion to SI.
//!
//! A header names its unit in brackets after the column name, as in docs/design.md §4:
//! `gyro_x[deg/s]`, `acc_1[m/s^2]`, `t[s]`. A trailing parenthesized unit, as x-io writes
//! them (`Gyroscope X (deg/s)`), is accepted too, but only when the text in parentheses is a
//! unit this module knows; otherwise it stays part of the name. A bracket that holds only
//! digits is an array index (`gyro_rad[0]` in PX4 logs) and stays part of the name as well.
//!
//! # How a column is known to be a rate or an acceleration
//!
//! The *command* says what it needs: a column is requested as a [`Quantity`] (the `filter`
//! command asks for its gyro column as an [`Quantity::AngularRate`], its accelerometer columns
//! as [`Quantity::Acceleration`]). The header's unit must then be a unit of that quantity
//! (`[g]` for a rate is an error), and a column without a unit takes the quantity's default
//! ([`Quantity::default_unit`]): deg/s for angular rates, m/s² for accelerations, s for time,
//! rad/s² for angular accelerations, rad for angles, m for lengths. Names are never guessed
//! from. A column requested as [`Quantity::Any`] keeps the quantity of its unit, and a unitless
//! one is read as a plain number.

use std::fmt;

use gyroaid_core::units::{RAD_PER_DEG, STANDARD_GRAVITY_M_S2};

/// A physical quantity a column can hold; decides the SI unit values are converted to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Time, SI unit s.
    Time,
    /// Angular rate, SI unit rad/s.
    AngularRate,
    /// Angular acceleration, SI unit rad/s².
    AngularAcceleration,
    /// Linear acceleration or specific force, SI unit m/s².
    Acceleration,
    /// Angle, SI unit rad.
    Angle,
    /// Length, SI unit m.
    Length,
    /// Frequency, SI unit Hz.
    Frequency,
    /// A plain number (counts, flags, ratios); no conversion.
    Dimensionless,
    /// Whatever the header's unit says; a column without a unit is [`Quantity::Dimensionless`].
    Any,
}

impl Quantity {
    /// The unit a column of this quantity takes when its header names none (docs/design.md §4).
    pub fn default_unit(self) -> Unit {
        match self {
            Quantity::Time => Unit::Second,
            Quantity::AngularRate => Unit::DegPerSecond,
            Quantity::AngularAcceleration => Unit::RadPerSecond2,
            Quantity::Acceleration => Unit::MeterPerSecond2,
            Quantity::Angle => Unit::Radian,
            Quantity::Length => Unit::Meter,
            Quantity::Frequency => Unit::Hertz,
            Quantity::Dimensionless | Quantity::Any => Unit::One,
        }
    }

    /// The SI unit values of this quantity are converted to.
    pub fn si_unit(self) -> Unit {
        match self {
            Quantity::Time => Unit::Second,
            Quantity::AngularRate => Unit::RadPerSecond,
            Quantity::AngularAcceleration => Unit::RadPerSecond2,
            Quantity::Acceleration => Unit::MeterPerSecond2,
            Quantity::Angle => Unit::Radian,
            Quantity::Length => Unit::Meter,
            Quantity::Frequency => Unit::Hertz,
            Quantity::Dimensionless | Quantity::Any => Unit::One,
        }
    }

    /// A short human name, used in error messages ("an angular rate").
    pub fn describe(self) -> &'static str {
        match self {
            Quantity::Time => "a time",
            Quantity::AngularRate => "an angular rate",
            Quantity::AngularAcceleration => "an angular acceleration",
            Quantity::Acceleration => "an acceleration",
            Quantity::Angle => "an angle",
            Quantity::Length => "a length",
            Quantity::Frequency => "a frequency",
            Quantity::Dimensionless => "a plain number",
            Quantity::Any => "any quantity",
        }
    }
}

/// A unit this tool reads and writes. Each converts to SI by a factor ([`Unit::to_si_factor`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Unit {
    /// s.
    Second,
    /// ms.
    Millisecond,
    /// µs (`us` or `µs`).
    Microsecond,
    /// ns.
    Nanosecond,
    /// rad/s.
    RadPerSecond,
    /// mrad/s.
    MilliradPerSecond,
    /// deg/s (`deg/s`, `°/s`, `dps`).
    DegPerSecond,
    /// deg/h (`deg/h`, `°/h`).
    DegPerHour,
    /// rad/s² (`rad/s^2`, `rad/s²`, `rad/s2`).
    RadPerSecond2,
    /// deg/s² (`deg/s^2`, `°/s²`).
    DegPerSecond2,
    /// m/s² (`m/s^2`, `m/s²`, `m/s2`).
    MeterPerSecond2,
    /// Standard gravity, 9.80665 m/s² (`g`).
    StandardGravity,
    /// Milli-g (`mg`).
    MilliG,
    /// Micro-g (`ug`, `µg`).
    MicroG,
    /// rad.
    Radian,
    /// mrad.
    Milliradian,
    /// deg (`deg`, `°`).
    Degree,
    /// m.
    Meter,
    /// mm.
    Millimeter,
    /// Hz.
    Hertz,
    /// A plain number (`1` or no unit).
    One,
}

/// Spellings accepted in headers, first one is how the unit is written back.
const SPELLINGS: &[(Unit, &[&str])] = &[
    (Unit::Second, &["s"]),
    (Unit::Millisecond, &["ms"]),
    (Unit::Microsecond, &["us", "µs", "μs"]),
    (Unit::Nanosecond, &["ns"]),
    (Unit::RadPerSecond, &["rad/s"]),
    (Unit::MilliradPerSecond, &["mrad/s"]),
    (Unit::DegPerSecond, &["deg/s", "°/s", "dps"]),
    (Unit::DegPerHour, &["deg/h", "°/h"]),
    (Unit::RadPerSecond2, &["rad/s^2", "rad/s²", "rad/s2"]),
    (
        Unit::DegPerSecond2,
        &["deg/s^2", "deg/s²", "°/s^2", "°/s²", "deg/s2"],
    ),
    (Unit::MeterPerSecond2, &["m/s^2", "m/s²", "m/s2"]),
    (Unit::StandardGravity, &["g"]),
    (Unit::MilliG, &["mg"]),
    (Unit::MicroG, &["ug", "µg", "μg"]),
    (Unit::Radian, &["rad"]),
    (Unit::Milliradian, &["mrad"]),
    (Unit::Degree, &["deg", "°"]),
    (Unit::Meter, &["m"]),
    (Unit::Millimeter, &["mm"]),
    (Unit::Hertz, &["Hz"]),
    (Unit::One, &["1"]),
];

impl Unit {
    /// Parses a unit as written between brackets (`deg/s`, `m/s^2`, `us`, ...).
    ///
    /// Case matters (`g` is gravity, `G` would be gauss); surrounding spaces are ignored.
    pub fn parse(text: &str) -> Option<Unit> {
        let text = text.trim();
        SPELLINGS
            .iter()
            .find(|(_, spellings)| spellings.contains(&text))
            .map(|(unit, _)| *unit)
    }

    /// The canonical spelling, as written in output headers (`deg/s`, `m/s^2`).
    pub fn symbol(self) -> &'static str {
        SPELLINGS
            .iter()
            .find(|(unit, _)| *unit == self)
            .map(|(_, spellings)| spellings[0])
            .unwrap_or("1")
    }

    /// The spelling used inside JSON keys and identifiers: `deg/s` → `deg_s`,
    /// `m/s^2` → `m_s2`, `us` → `us`, `Hz` → `hz` (docs/conventions.md "Units").
    pub fn key_suffix(self) -> String {
        self.symbol()
            .replace("^2", "2")
            .replace('/', "_")
            .to_ascii_lowercase()
    }

    /// The quantity this unit measures.
    pub fn quantity(self) -> Quantity {
        match self {
            Unit::Second | Unit::Millisecond | Unit::Microsecond | Unit::Nanosecond => {
                Quantity::Time
            }
            Unit::RadPerSecond
            | Unit::MilliradPerSecond
            | Unit::DegPerSecond
            | Unit::DegPerHour => Quantity::AngularRate,
            Unit::RadPerSecond2 | Unit::DegPerSecond2 => Quantity::AngularAcceleration,
            Unit::MeterPerSecond2 | Unit::StandardGravity | Unit::MilliG | Unit::MicroG => {
                Quantity::Acceleration
            }
            Unit::Radian | Unit::Milliradian | Unit::Degree => Quantity::Angle,
            Unit::Meter | Unit::Millimeter => Quantity::Length,
            Unit::Hertz => Quantity::Frequency,
            Unit::One => Quantity::Dimensionless,
        }
    }

    /// The factor that turns a value in this unit into its quantity's SI unit.
    pub fn to_si_factor(self) -> f64 {
        match self {
            Unit::Second
            | Unit::RadPerSecond
            | Unit::RadPerSecond2
            | Unit::MeterPerSecond2
            | Unit::Radian
            | Unit::Meter
            | Unit::Hertz
            | Unit::One => 1.0,
            Unit::Millisecond | Unit::MilliradPerSecond | Unit::Milliradian | Unit::Millimeter => {
                1e-3
            }
            Unit::Microsecond => 1e-6,
            Unit::Nanosecond => 1e-9,
            Unit::DegPerSecond | Unit::DegPerSecond2 | Unit::Degree => RAD_PER_DEG,
            Unit::DegPerHour => RAD_PER_DEG / 3600.0,
            Unit::StandardGravity => STANDARD_GRAVITY_M_S2,
            Unit::MilliG => STANDARD_GRAVITY_M_S2 * 1e-3,
            Unit::MicroG => STANDARD_GRAVITY_M_S2 * 1e-6,
        }
    }

    /// Converts a value in this unit to SI. Exact for the SI units themselves (factor 1).
    #[inline]
    pub fn to_si(self, value: f64) -> f64 {
        value * self.to_si_factor()
    }

    /// Converts a value in SI to this unit (for writing files in display units).
    #[inline]
    pub fn from_si(self, value_si: f64) -> f64 {
        match self.to_si_factor() {
            1.0 => value_si,
            // Divide rather than multiply by a rounded reciprocal, so that from_si(to_si(x))
            // round-trips as closely as the two roundings allow.
            factor => value_si / factor,
        }
    }

    /// Whether values in this unit can be read as `quantity` (always true for
    /// [`Quantity::Any`]).
    pub fn measures(self, quantity: Quantity) -> bool {
        quantity == Quantity::Any || self.quantity() == quantity
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

impl serde::Serialize for Unit {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.symbol())
    }
}

/// The unit part of a header or column request, before it is checked against a quantity.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum UnitSuffix {
    /// No unit written.
    None,
    /// A known unit.
    Known(Unit),
    /// Brackets holding text that is no unit this tool knows (reported as an error when the
    /// column is used).
    Unknown(String),
}

/// A header cell (or a column request) split into its name and its unit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NameAndUnit {
    /// The name without the unit suffix, trimmed: `gyro_x` for `gyro_x[deg/s]`.
    pub name: String,
    /// The unit written after the name.
    pub unit: UnitSuffix,
}

/// Splits `gyro_x[deg/s]` into `gyro_x` and deg/s; see the module docs for the rules.
///
/// - `name[unit]`: the last bracket group is the unit; if it is unknown the result is
///   [`UnitSuffix::Unknown`], except an all-digit group (`gyro_rad[0]`), which is an index and
///   stays in the name. `gyro_rad[0][rad/s]` is name `gyro_rad[0]`, unit rad/s.
/// - `Name (unit)`: a trailing parenthesized group counts only if it is a known unit.
/// - Anything else is a name without a unit.
pub fn split_name_unit(text: &str) -> NameAndUnit {
    let text = text.trim();
    if let Some(inner) = text.strip_suffix(']')
        && let Some(open) = inner.rfind('[')
    {
        let unit_text = &inner[open + 1..];
        let name = inner[..open].trim_end();
        let is_index = !unit_text.is_empty() && unit_text.bytes().all(|b| b.is_ascii_digit());
        if !is_index && !name.is_empty() {
            let unit = match Unit::parse(unit_text) {
                Some(unit) => UnitSuffix::Known(unit),
                None => UnitSuffix::Unknown(unit_text.to_string()),
            };
            return NameAndUnit {
                name: name.to_string(),
                unit,
            };
        }
    }
    if let Some(inner) = text.strip_suffix(')')
        && let Some(open) = inner.rfind('(')
    {
        let name = inner[..open].trim_end();
        if let (Some(unit), false) = (Unit::parse(&inner[open + 1..]), name.is_empty()) {
            return NameAndUnit {
                name: name.to_string(),
                unit: UnitSuffix::Known(unit),
            };
        }
    }
    NameAndUnit {
        name: text.to_string(),
        unit: UnitSuffix::None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_spelling_parses_to_its_unit_and_symbol_round_trips() {
        for (unit, spellings) in SPELLINGS {
            for s in *spellings {
                assert_eq!(Unit::parse(s), Some(*unit), "{s}");
            }
            assert_eq!(Unit::parse(unit.symbol()), Some(*unit));
        }
        assert_eq!(Unit::parse("G"), None, "gauss is not gravity");
        assert_eq!(Unit::parse("deg/sec"), None);
    }

    #[test]
    fn conversion_factors_match_their_definitions() {
        // Closed forms: 1 deg = π/180 rad, 1 g = 9.80665 m/s² (exact by definition).
        assert_eq!(Unit::DegPerSecond.to_si(180.0), std::f64::consts::PI);
        assert_eq!(Unit::StandardGravity.to_si(1.0), 9.80665);
        assert_eq!(Unit::MilliG.to_si(1000.0), 9.80665);
        assert_eq!(Unit::Microsecond.to_si(2_000_000.0), 2.0);
        assert_eq!(Unit::Millisecond.to_si(1500.0), 1.5);
        assert!((Unit::DegPerHour.to_si(3600.0) - std::f64::consts::PI / 180.0).abs() < 1e-18);
        assert_eq!(Unit::RadPerSecond.to_si(0.1), 0.1);
        for unit in SPELLINGS.iter().map(|(u, _)| *u) {
            let x = 0.123_456_789;
            let back = unit.from_si(unit.to_si(x));
            assert!((back - x).abs() <= 2.0 * f64::EPSILON * x, "{unit}: {back}");
        }
    }

    #[test]
    fn key_suffixes_are_identifiers() {
        assert_eq!(Unit::DegPerSecond.key_suffix(), "deg_s");
        assert_eq!(Unit::MeterPerSecond2.key_suffix(), "m_s2");
        assert_eq!(Unit::RadPerSecond.key_suffix(), "rad_s");
        assert_eq!(Unit::Hertz.key_suffix(), "hz");
    }

    #[test]
    fn default_units_follow_design_section_4() {
        assert_eq!(Quantity::AngularRate.default_unit(), Unit::DegPerSecond);
        assert_eq!(Quantity::Acceleration.default_unit(), Unit::MeterPerSecond2);
        assert_eq!(Quantity::Time.default_unit(), Unit::Second);
        for (unit, _) in SPELLINGS {
            assert!(unit.measures(unit.quantity()));
            assert_eq!(unit.quantity().si_unit().to_si_factor(), 1.0);
        }
        assert!(!Unit::StandardGravity.measures(Quantity::AngularRate));
    }

    fn split(text: &str) -> (String, UnitSuffix) {
        let s = split_name_unit(text);
        (s.name, s.unit)
    }

    #[test]
    fn headers_split_into_name_and_unit() {
        use UnitSuffix::*;
        assert_eq!(
            split("gyro_x[deg/s]"),
            ("gyro_x".into(), Known(Unit::DegPerSecond))
        );
        assert_eq!(
            split(" acc_1 [m/s^2] "),
            ("acc_1".into(), Known(Unit::MeterPerSecond2))
        );
        assert_eq!(split("t[s]"), ("t".into(), Known(Unit::Second)));
        assert_eq!(split("x[mg]"), ("x".into(), Known(Unit::MilliG)));
        assert_eq!(split("x[furlong]"), ("x".into(), Unknown("furlong".into())));
        assert_eq!(split("gyro_rad[0]"), ("gyro_rad[0]".into(), None));
        assert_eq!(
            split("gyro_rad[0][rad/s]"),
            ("gyro_rad[0]".into(), Known(Unit::RadPerSecond))
        );
        assert_eq!(
            split("Gyroscope X (deg/s)"),
            ("Gyroscope X".into(), Known(Unit::DegPerSecond))
        );
        assert_eq!(
            split("Magnetometer X (uT)"),
            ("Magnetometer X (uT)".into(), None)
        );
        assert_eq!(split("Time (s)"), ("Time".into(), Known(Unit::Second)));
        assert_eq!(split("gyro_x_dps"), ("gyro_x_dps".into(), None));
        assert_eq!(split("[s]"), ("[s]".into(), None), "a unit needs a name");
    }
}
