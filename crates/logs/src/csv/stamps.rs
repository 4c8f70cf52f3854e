//! The time base of a table: stamps checked and repaired, or a stated rate; time defects
//! turned into messages naming the line.

use super::header::{HeaderField, Layout};
use super::options::{ReadOptions, TimeAxis};
use super::parse::Rows;
use super::scan::LineMap;
use crate::csv::error::{InputError, Location};
use crate::csv::time::{TimeDefect, TimeReport, regularize};

/// The time base of the rows: the time column checked and repaired by
/// [`regularize`] (the data columns, the first `n_columns` requests, take part in the
/// repair), or uniform samples at the given rate.
pub(super) fn time_base(
    name: &str,
    options: &ReadOptions,
    header_fields: &[HeaderField],
    layout: &Layout,
    rows: &mut Rows,
    n_columns: usize,
    has_time_column: bool,
) -> Result<(TimeAxis, TimeReport), InputError> {
    let Rows { data, rows, lines } = rows;
    let rows = *rows;
    let line_of_row = |row: usize| lines.line_of_row(row);
    if has_time_column {
        let time_slot = *layout
            .slot_of_request
            .last()
            .expect("time request resolved");
        let r = layout.resolved.last().expect("time request resolved");
        let time_header = header_fields[r.field].header.clone();
        let times = if layout.slot_of_request[..n_columns].contains(&time_slot) {
            data[time_slot].clone()
        } else {
            std::mem::take(&mut data[time_slot])
        };
        // Only the data columns take part in the repair (and in the duplicate test).
        let mut others: Vec<Vec<f64>> = Vec::new();
        let mut slots_in_order = Vec::new();
        for &slot in &layout.slot_of_request[..n_columns] {
            if !slots_in_order.contains(&slot) {
                slots_in_order.push(slot);
                others.push(std::mem::take(&mut data[slot]));
            }
        }
        let result = regularize(
            times,
            &mut others,
            options.rate_hz,
            &options.time_policy,
            &line_of_row,
        );
        let (times, mut report) = result.map_err(|defect| {
            let tolerance_percent = 100.0 * options.time_policy.rate_tolerance;
            time_error(
                name,
                lines,
                r.field,
                &time_header,
                tolerance_percent,
                defect,
            )
        })?;
        for (slot, values) in slots_in_order.into_iter().zip(others) {
            data[slot] = values;
        }
        report.source = time_header;
        Ok((TimeAxis::Stamps(times), report))
    } else {
        let rate_hz = options.rate_hz.expect("checked above");
        let report = TimeReport {
            source: "rate".to_string(),
            sample_rate_hz: rate_hz,
            nominal_dt_s: 1.0 / rate_hz,
            rows_read: rows,
            rows_out: rows,
            ..TimeReport::default()
        };
        Ok((
            TimeAxis::Uniform {
                rate_hz,
                samples: rows,
            },
            report,
        ))
    }
}

fn time_error(
    name: &str,
    lines: &LineMap,
    field: usize,
    header: &str,
    tolerance_percent: f64,
    defect: TimeDefect,
) -> InputError {
    let at = |row: usize| Location::cell(name, lines.line_of_row(row), field + 1, header);
    match defect {
        TimeDefect::NonFinite { row } => InputError::NonFinite {
            at: at(row),
            found: "NaN or inf".to_string(),
        },
        TimeDefect::Decreasing {
            row,
            previous_s,
            time_s,
        } => InputError::DecreasingTime {
            at: at(row),
            previous_s,
            found_s: time_s,
        },
        TimeDefect::DuplicateStamp {
            row,
            time_s,
            same_values,
        } => InputError::DuplicateTime {
            at: at(row),
            time_s,
            why: if same_values {
                "(a duplicated row; duplicates are refused by the options)"
            } else {
                "with values that differ from the previous row"
            },
        },
        TimeDefect::Gap {
            row,
            previous_s,
            dt_s,
            nominal_dt_s,
            missing,
            count,
        } => InputError::Gap {
            at: at(row),
            nominal_dt_s,
            dt_s,
            previous_s,
            missing,
            count,
        },
        TimeDefect::Irregular {
            row,
            dt_s,
            nominal_dt_s,
            count,
        } => InputError::IrregularRate {
            at: at(row),
            nominal_dt_s,
            dt_s,
            tolerance_percent,
            count,
        },
        TimeDefect::TooShort => InputError::BadOption {
            at: Location::file(name),
            message: "the time column needs at least two distinct stamps to give a rate"
                .to_string(),
        },
    }
}
