//! The CSV files of every command, from the result models only, through
//! [`crate::io::csv_out`] (units in the header, shortest round-trip numbers).

use std::io::{self, Write};

use gyroaid_analysis::log_filter::{FilteredLog, output_name};

use crate::io::csv_out::{CsvColumn, check_columns, write_csv};
use crate::io::{Quantity, Table, Unit};

/// `gyroaid filter`'s log: `t[s]`, every column read (rates in deg/s, angular accelerations in
/// deg/s², accelerations in m/s²), the angular acceleration solved from the array
/// (`alpha_array_<axis>[deg/s^2]`) and the filtered rates (`rate_<filter>_<axis>[deg/s]`).
pub fn filtered_log(w: &mut dyn Write, table: &Table, log: &FilteredLog) -> io::Result<()> {
    let times = table.times_s();
    let alpha_names: Vec<String> = log
        .alpha_from_array_rad_s2
        .iter()
        .map(|(a, _)| format!("alpha_array_{a}"))
        .collect();
    let out_names: Vec<String> = log
        .axes
        .iter()
        .map(|a| output_name(log.kind, a.axis))
        .collect();
    let mut csv: Vec<CsvColumn<'_>> = vec![CsvColumn::new("t", Unit::Second, &times)];
    for c in &table.columns {
        let unit = match c.quantity {
            Quantity::AngularRate => Unit::DegPerSecond,
            Quantity::AngularAcceleration => Unit::DegPerSecond2,
            Quantity::Acceleration => Unit::MeterPerSecond2,
            _ => c.unit,
        };
        csv.push(CsvColumn::new(&c.name, unit, &c.values));
    }
    for (name, (_, v)) in alpha_names.iter().zip(&log.alpha_from_array_rad_s2) {
        csv.push(CsvColumn::new(name, Unit::DegPerSecond2, v));
    }
    for (name, v) in out_names.iter().zip(&log.outputs_rad_s) {
        csv.push(CsvColumn::new(name, Unit::DegPerSecond, v));
    }
    check_columns(&csv).map_err(io::Error::other)?;
    write_csv(w, &csv)
}
