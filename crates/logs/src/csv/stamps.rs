//! The time base of a table: stamps checked and repaired, or a stated rate; time defects
//! turned into messages naming the line.

use super::header::{HeaderField, Layout};
use super::options::{ColumnRequest, ReadOptions, TimeAxis};
use super::parse::Rows;
use super::scan::LineMap;
use super::units::UnitSuffix;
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
    time_request: Option<&ColumnRequest>,
) -> Result<(TimeAxis, TimeReport), InputError> {
    let Rows { data, rows, lines } = rows;
    let lines: &LineMap = lines;
    let places = RowPlaces {
        line_of_row: &|row| lines.line_of_row(row),
        cell: &|row, field, header| Location::cell(name, lines.line_of_row(row), field + 1, header),
    };
    time_base_of(
        name,
        options,
        header_fields,
        layout,
        data,
        *rows,
        &places,
        n_columns,
        time_request,
    )
}

/// Where a row of a table is, for the time checks: the number its time report counts it by
/// (a CSV line, a columnar file's row) and the location of one of its cells in messages.
pub(crate) struct RowPlaces<'a> {
    /// The 1-based number of row `row` (0-based, as read).
    pub(crate) line_of_row: &'a dyn Fn(usize) -> u64,
    /// The cell of row `row` in field `field` (0-based) headed `header`.
    pub(crate) cell: &'a dyn Fn(usize, usize, &str) -> Location,
}

/// [`time_base`] for columns already decoded into the layout's slots (`data`, `rows` long),
/// rows placed by `places`: the one time check of every tabular reader.
#[allow(clippy::too_many_arguments)]
pub(crate) fn time_base_of(
    name: &str,
    options: &ReadOptions,
    header_fields: &[HeaderField],
    layout: &Layout,
    data: &mut [Vec<f64>],
    rows: usize,
    places: &RowPlaces<'_>,
    n_columns: usize,
    time_request: Option<&ColumnRequest>,
) -> Result<(TimeAxis, TimeReport), InputError> {
    let line_of_row = places.line_of_row;
    if let Some(time_request) = time_request {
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
        if time_request.unit.is_none() && header_fields[r.field].unit == UnitSuffix::None {
            check_unitless_time(name, r.field, &time_header, &times)?;
        }
        let result = regularize(
            times,
            &mut others,
            options.rate_hz,
            &options.time_policy,
            line_of_row,
        );
        let (times, mut report) = result.map_err(|defect| {
            let tolerance_percent = 100.0 * options.time_policy.rate_tolerance;
            let at = |row: usize| (places.cell)(row, r.field, &time_header);
            time_defect_error(name, &at, tolerance_percent, defect)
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

/// The error for a time defect that the policy refuses; `at` places a row (0-based, as read)
/// in the input: a CSV cell, or a sample of a flight-controller log. `name` is the input.
pub fn time_defect_error(
    name: &str,
    at: &dyn Fn(usize) -> Location,
    tolerance_percent: f64,
    defect: TimeDefect,
) -> InputError {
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

/// A time column with no unit is read as seconds; when its median step is a second or more,
/// the numbers are almost surely a microsecond or millisecond clock (PX4's `timestamp`,
/// Betaflight's `time`), so the read stops and says which unit to state rather than misread
/// them. A log that really steps by seconds states `[s]`.
fn check_unitless_time(
    name: &str,
    field: usize,
    header: &str,
    times: &[f64],
) -> Result<(), InputError> {
    let Some(step) = median_step(times) else {
        return Ok(());
    };
    if step < 1.0 {
        return Ok(());
    }
    let column = crate::csv::units::split_name_unit(header).name;
    let unit = if step >= 100.0 {
        "us"
    } else if step < 10.0 {
        "ms"
    } else {
        "ms or us"
    };
    let example = if unit == "ms" { "ms" } else { "us" };
    Err(InputError::UnstatedTimeUnit {
        at: Location {
            file: name.to_string(),
            line: 0,
            column: Some((field + 1, header.to_string())),
        },
        step,
        unit,
        suggestion: format!("--time '{column}[{example}]'"),
    })
}

/// The median of the positive steps of (at most 10 001 evenly spread) stamps.
fn median_step(times: &[f64]) -> Option<f64> {
    let stride = (times.len() / 10_000).max(1);
    let mut steps: Vec<f64> = times
        .windows(2)
        .step_by(stride)
        .map(|w| w[1] - w[0])
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    if steps.is_empty() {
        return None;
    }
    let mid = steps.len() / 2;
    let (_, m, _) = steps.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}
