//! The time base of a table: stamps checked and repaired block by block; time defects turned
//! into messages naming the line.

use super::header::{HeaderField, Layout};
use super::options::{ColumnRequest, ReadOptions, TimeAxis};
use super::scan::LineMap;
use super::units::UnitSuffix;
use crate::csv::error::{InputError, Location};
use crate::csv::time::{Refused, TimeCheck, TimeDefect, TimeReport};

/// The time column of a read, checked and repaired buffer by buffer ([`TimeCheck`]): the
/// data columns (the first `n_columns` requests) take part in the repair and in the duplicate
/// test.
pub(super) struct TimeColumn {
    slot: usize,
    field: usize,
    header: String,
    /// Whether the time slot is also a data column's (then it is copied, not taken).
    shared: bool,
    /// The data columns' slots, each once.
    others: Vec<usize>,
    check: TimeCheck,
    tolerance_percent: f64,
    /// A unitless time column is checked for a ms/us clock on the first buffer.
    unit_unchecked: bool,
    /// Rows of the current buffer that passed [`TimeCheck::check_rows`].
    checked: usize,
}

impl TimeColumn {
    pub(super) fn new(
        options: &ReadOptions,
        header_fields: &[HeaderField],
        layout: &Layout,
        n_columns: usize,
        time_request: &ColumnRequest,
    ) -> Self {
        let slot = *layout
            .slot_of_request
            .last()
            .expect("time request resolved");
        let r = layout.resolved.last().expect("time request resolved");
        let mut others = Vec::new();
        for &s in &layout.slot_of_request[..n_columns] {
            if !others.contains(&s) {
                others.push(s);
            }
        }
        TimeColumn {
            slot,
            field: r.field,
            header: header_fields[r.field].header.clone(),
            shared: others.contains(&slot),
            others,
            check: TimeCheck::new(options.rate_hz, &options.time_policy),
            tolerance_percent: 100.0 * options.time_policy.rate_tolerance,
            unit_unchecked: time_request.unit.is_none()
                && header_fields[r.field].unit == UnitSuffix::None,
            checked: 0,
        }
    }

    /// Checks and repairs the rows buffered in `data` (slot columns; `rows` places them in
    /// the input) and returns their stamps, the data slots repaired in place; `None` when the
    /// nominal step needs more rows first (they stay in `data`). `eof`: no rows follow.
    pub(super) fn step(
        &mut self,
        name: &str,
        data: &mut [Vec<f64>],
        rows: &RowLocator<'_>,
        eof: bool,
    ) -> Result<Option<Vec<f64>>, InputError> {
        let (field, header, tolerance) = (self.field, self.header.clone(), self.tolerance_percent);
        let place = |r: Refused| refused_error(name, rows, field, &header, tolerance, r);
        let mut times = if self.shared {
            data[self.slot].clone()
        } else {
            std::mem::take(&mut data[self.slot])
        };
        let mut others: Vec<Vec<f64>> = self
            .others
            .iter()
            .map(|&s| std::mem::take(&mut data[s]))
            .collect();
        if std::mem::take(&mut self.unit_unchecked) {
            check_unitless_time(name, self.field, &self.header, &times)?;
        }
        let start = self.check.report().rows_read;
        let line = |row: usize| rows.number(row - start);
        let checked = self.check.check_rows(&times, &others, self.checked, &line);
        checked.map_err(place)?;
        self.checked = times.len();
        let mut ready = true;
        if !self.check.has_nominal() {
            if self.check.positive_steps() == 0 && !eof {
                ready = false;
            } else {
                let fixed = self.check.fix_nominal(&times);
                fixed.map_err(place)?;
            }
        }
        if ready {
            self.check.repair(&mut times, &mut others, &line);
            self.checked = 0;
        } else if !self.shared {
            data[self.slot] = std::mem::take(&mut times);
        }
        for (&s, values) in self.others.iter().zip(others) {
            data[s] = values;
        }
        Ok(ready.then_some(times))
    }

    /// The sample rate so far (see [`TimeCheck::sample_rate_hz`]).
    pub(super) fn sample_rate_hz(&self) -> Option<f64> {
        self.check.sample_rate_hz()
    }

    /// Whether the log will be refused whatever follows (see [`TimeCheck::will_refuse`]).
    pub(super) fn will_refuse(&self) -> bool {
        self.check.will_refuse()
    }

    /// The report of the whole log, or the defect the policy refuses (placed by `rows`).
    pub(super) fn finish(
        self,
        name: &str,
        rows: &RowLocator<'_>,
    ) -> Result<TimeReport, InputError> {
        let (field, tolerance) = (self.field, self.tolerance_percent);
        let place = |r| refused_error(name, rows, field, &self.header, tolerance, r);
        let mut report = self.check.finish().map_err(place)?;
        report.source = self.header;
        Ok(report)
    }
}

/// The message for a time defect refused in field `field` (0-based) headed `header`.
fn refused_error(
    name: &str,
    rows: &RowLocator<'_>,
    field: usize,
    header: &str,
    tolerance_percent: f64,
    refused: Refused,
) -> InputError {
    let at = |row: usize| match rows {
        RowLocator::Lines(_) => Location::cell(name, refused.line, field + 1, header),
        RowLocator::Rows(cell) => cell(row, field, header),
    };
    time_defect_error(name, &at, tolerance_percent, refused.defect)
}

/// Where the rows of a read are, for the time checks: the number the report gives a row, and
/// the cell a message names.
pub(crate) enum RowLocator<'a> {
    /// The rows buffered from a CSV: numbered by their file lines; a defect is placed at the
    /// line its row had when it was seen (a streamed read reports some defects at the end).
    Lines(&'a LineMap),
    /// The rows of a table decoded whole (a columnar file): numbered 1, 2, ... in the report;
    /// `cell(row, field, header)` places row `row` (0-based, as read) of field `field`
    /// (0-based) headed `header` in messages.
    Rows(&'a dyn Fn(usize, usize, &str) -> Location),
}

impl RowLocator<'_> {
    /// The report's number of row `row` of the buffer: its line, or `row + 1`.
    fn number(&self, row: usize) -> u64 {
        match self {
            RowLocator::Lines(lines) => lines.line_of_row(row),
            RowLocator::Rows(_) => row as u64 + 1,
        }
    }
}

/// The time base of a table already decoded into the layout's slots (`data`, `rows` long;
/// a columnar file): the same checks and repairs as a CSV's, run over the one buffer, the
/// rows placed by `places` ([`RowLocator::Rows`]). Without a time request, uniform samples at
/// the stated rate.
#[allow(clippy::too_many_arguments)]
pub(crate) fn time_base_of(
    name: &str,
    options: &ReadOptions,
    header_fields: &[HeaderField],
    layout: &Layout,
    data: &mut [Vec<f64>],
    rows: usize,
    places: &RowLocator<'_>,
    n_columns: usize,
    time_request: Option<&ColumnRequest>,
) -> Result<(TimeAxis, TimeReport), InputError> {
    let Some(time_request) = time_request else {
        let rate_hz = options
            .rate_hz
            .expect("a read without a time column states its rate");
        let report = TimeReport {
            source: "rate".to_string(),
            sample_rate_hz: rate_hz,
            nominal_dt_s: 1.0 / rate_hz,
            rows_read: rows,
            rows_out: rows,
            ..TimeReport::default()
        };
        let time = TimeAxis::Uniform {
            rate_hz,
            samples: rows,
        };
        return Ok((time, report));
    };
    let mut column = TimeColumn::new(options, header_fields, layout, n_columns, time_request);
    let times = column
        .step(name, data, places, true)?
        .expect("the last buffer is always checked");
    let report = column.finish(name, places)?;
    Ok((TimeAxis::Stamps(times), report))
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
