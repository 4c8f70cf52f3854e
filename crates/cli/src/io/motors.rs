//! The motor frequencies the RPM notches follow (`--motor-column`, `--motor-unit`,
//! `--motor-poles`): which columns to read, and their numbers turned into the motors'
//! mechanical rotation frequency in Hz.
//!
//! Where the numbers come from:
//!
//! - **Betaflight blackbox**: the `eRPM[0]` … `eRPM[7]` fields, logged with bidirectional DShot
//!   telemetry. Betaflight logs the ESC's telemetry value as is, the electrical rpm divided by
//!   100, so a field reads `f = eRPM[i] · 100 / (poles / 2) / 60` Hz: `--motor-poles` (the
//!   header's `motor_poles`, 14 on most quadcopter motors) is needed. A column named `eRPM[i]`
//!   without a unit (the blackbox field, or a CSV export of it) is read this way unless
//!   `--motor-unit` says otherwise. `motor[i]` is the motor *command*, not a frequency, and is
//!   refused. In `debug_mode = RPM_FILTER` the `debug[0..3]` fields hold the frequencies the
//!   firmware's RPM filter used; give `--motor-unit hz`.
//! - **CSV**: a column with the unit `[Hz]` in its header is read in Hz; a column without a unit
//!   needs `--motor-unit hz|rpm|erpm|erpm100`, or a unit on the request (`m0[rpm]`).
//!
//! Missing values (NaN, empty cells, blackbox frames before the first telemetry) keep that
//! motor's notches where they were.

use gyroaid_analysis::filter_spec::FilterSpec;

use crate::io::exit::UsageError;
use crate::io::{ColumnRequest, Quantity, Table, Unit};

/// The unit of a motor column's numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MotorUnit {
    /// Mechanical rotation frequency, Hz.
    Hz,
    /// Mechanical revolutions per minute.
    Rpm,
    /// Electrical revolutions per minute (needs --motor-poles).
    Erpm,
    /// Electrical rpm / 100, as Betaflight logs `eRPM[i]` (needs --motor-poles).
    Erpm100,
}

impl MotorUnit {
    fn name(self) -> &'static str {
        match self {
            MotorUnit::Hz => "Hz",
            MotorUnit::Rpm => "rpm",
            MotorUnit::Erpm => "eRPM",
            MotorUnit::Erpm100 => "eRPM/100",
        }
    }

    /// The unit a request's bracket names, for the units the table reader does not know.
    fn of_suffix(text: &str) -> Option<MotorUnit> {
        match text.to_ascii_lowercase().as_str() {
            "rpm" => Some(MotorUnit::Rpm),
            "erpm" => Some(MotorUnit::Erpm),
            "erpm100" | "erpm/100" => Some(MotorUnit::Erpm100),
            _ => None,
        }
    }
}

/// The flags of the motor frequencies.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct MotorArgs {
    /// The motor frequencies the `rpm` notches follow, one column per motor (repeat the flag or
    /// separate with commas): Betaflight's `eRPM[0]` … `eRPM[3]` (eRPM/100, with
    /// --motor-poles), or a column in Hz (`motor_0[Hz]`), rpm or eRPM (--motor-unit).
    #[arg(long, value_name = "COLUMN", value_delimiter = ',')]
    pub motor_column: Vec<String>,
    /// The unit of the motor columns' numbers when the log does not give one (`eRPM[i]`
    /// columns default to erpm100).
    #[arg(long, value_enum, value_name = "UNIT")]
    pub motor_unit: Option<MotorUnit>,
    /// Motor poles (magnets) for eRPM: mechanical rpm = eRPM / (poles / 2); Betaflight's
    /// `motor_poles` (14 on most quadcopter motors).
    #[arg(long, value_name = "N")]
    pub motor_poles: Option<u32>,
}

/// One motor column to read.
#[derive(Clone, Debug)]
pub struct MotorRequest {
    /// The column as the reader is asked for it.
    pub request: ColumnRequest,
    /// A unit the request named that the reader does not know (`m0[rpm]`).
    unit: Option<MotorUnit>,
}

/// Betaflight's `MAX_SUPPORTED_MOTORS`.
const MAX_MOTORS: usize = 8;

/// The motor columns to read for `spec`, after the checks that need no log: an `rpm` stage
/// needs them, any other filter refuses them.
pub fn requests(args: &MotorArgs, spec: &FilterSpec) -> Result<Vec<MotorRequest>, UsageError> {
    if !spec.needs_motors() {
        if !args.motor_column.is_empty() {
            return Err(UsageError(format!(
                "--motor-column is for the rpm notches (--filter rpm…); the filter is {spec}"
            )));
        }
        for (flag, given) in [
            ("--motor-unit", args.motor_unit.is_some()),
            ("--motor-poles", args.motor_poles.is_some()),
        ] {
            if given {
                return Err(UsageError(format!(
                    "{flag} is for --motor-column (the rpm notches); the filter is {spec}"
                )));
            }
        }
        return Ok(Vec::new());
    }
    if args.motor_column.is_empty() {
        return Err(UsageError(format!(
            "--filter {spec}: the rpm notches follow the motors' rotation frequencies; give one --motor-column per motor (a Betaflight blackbox log with bidirectional DShot: --motor-column 'eRPM[0],eRPM[1],eRPM[2],eRPM[3]' --motor-poles 14)"
        )));
    }
    if args.motor_column.len() > MAX_MOTORS {
        return Err(UsageError(format!(
            "--motor-column is given {} columns; at most {MAX_MOTORS} motors (Betaflight's limit)",
            args.motor_column.len()
        )));
    }
    if let Some(p) = args.motor_poles
        && (p < 2 || p % 2 != 0)
    {
        return Err(UsageError(format!(
            "--motor-poles must be an even number of magnets ≥ 2 (14 on most quadcopter motors), got {p}"
        )));
    }
    let mut out = Vec::new();
    for spec in &args.motor_column {
        let spec = spec.trim();
        let (text, unit) = match spec.rsplit_once('[') {
            Some((name, rest)) if rest.ends_with(']') => {
                match MotorUnit::of_suffix(&rest[..rest.len() - 1]) {
                    Some(u) => (name.trim_end(), Some(u)),
                    None => (spec, None),
                }
            }
            _ => (spec, None),
        };
        let request = ColumnRequest::parse(text, Quantity::Any)
            .map_err(|e| UsageError(format!("--motor-column {spec:?}: {e}")))?
            .allow_non_finite();
        out.push(MotorRequest { request, unit });
    }
    Ok(out)
}

/// The motor frequencies of the table, Hz, one record per request, each with its label
/// (`"eRPM[0] (eRPM/100, 14 poles)"`).
pub fn records(
    table: &Table,
    requests: &[MotorRequest],
    args: &MotorArgs,
) -> Result<Vec<(String, Vec<f64>)>, UsageError> {
    let mut out = Vec::new();
    for r in requests {
        let spec = &r.request.spec;
        let Some(column) = table.column(&r.request.name) else {
            return Err(UsageError(format!(
                "--motor-column {spec:?}: not read from {}",
                table.source
            )));
        };
        let base = column.name.split('[').next().unwrap_or(&column.name);
        let given = r.unit.or(args.motor_unit);
        let unit = match (column.unit, given) {
            (Unit::Hertz, None | Some(MotorUnit::Hz)) => MotorUnit::Hz,
            (Unit::Hertz, Some(u)) => {
                return Err(UsageError(format!(
                    "--motor-column {spec:?}: the log gives this column in Hz, but --motor-unit says {}",
                    u.name()
                )));
            }
            (Unit::One, Some(u)) => u,
            (Unit::One, None) if base.eq_ignore_ascii_case("erpm") => MotorUnit::Erpm100,
            (Unit::One, None) if base == "motor" => {
                return Err(UsageError(format!(
                    "--motor-column {spec:?}: Betaflight's motor[i] is the motor command, not a rotation frequency; the rpm notches need eRPM[i] (bidirectional DShot telemetry, with --motor-poles) or, in debug_mode RPM_FILTER, debug[i] with --motor-unit hz"
                )));
            }
            (Unit::One, None) => {
                return Err(UsageError(format!(
                    "--motor-column {spec:?}: the numbers have no unit; give --motor-unit hz, rpm, erpm or erpm100 (or a unit in the header, {base}[Hz])"
                )));
            }
            (other, _) => {
                return Err(UsageError(format!(
                    "--motor-column {spec:?}: the column holds [{}], not a rotation frequency (Hz, rpm or eRPM)",
                    other.symbol()
                )));
            }
        };
        let hz_per_unit = match unit {
            MotorUnit::Hz => 1.0,
            MotorUnit::Rpm => 1.0 / 60.0,
            MotorUnit::Erpm | MotorUnit::Erpm100 => {
                let Some(poles) = args.motor_poles else {
                    return Err(UsageError(format!(
                        "--motor-column {spec:?} is in {}: give --motor-poles (Betaflight's motor_poles, in the log header; 14 on most quadcopter motors)",
                        unit.name()
                    )));
                };
                let per_erpm = 1.0 / (f64::from(poles) / 2.0) / 60.0;
                if unit == MotorUnit::Erpm100 {
                    100.0 * per_erpm
                } else {
                    per_erpm
                }
            }
        };
        if let Some(i) = column.values.iter().position(|v| *v < 0.0) {
            return Err(UsageError(format!(
                "{}, sample {}: --motor-column {spec:?} is {} — a rotation frequency is not negative",
                table.source,
                i + 1,
                column.values[i]
            )));
        }
        let label = match unit {
            MotorUnit::Erpm | MotorUnit::Erpm100 => format!(
                "{} ({}, {} poles)",
                column.name,
                unit.name(),
                args.motor_poles.unwrap_or_default()
            ),
            _ => format!("{} ({})", column.name, unit.name()),
        };
        out.push((
            label,
            column.values.iter().map(|v| v * hz_per_unit).collect(),
        ));
    }
    Ok(out)
}
