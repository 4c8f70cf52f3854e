//! Flight-controller logs (PX4 ULog, Betaflight-family blackbox) as inputs of the commands:
//! the format told by content, the columns a command asks for read through
//! [`gyroaid_logs`], their units checked against what the command needs, and the time stamps
//! put through the same checks as a CSV's ([`gyroaid_logs::csv::time`]), so that a command
//! sees one kind of [`Table`] whatever the log.

use std::fs::File;
use std::io::Read as _;
use std::path::Path;

use gyroaid_analysis::progress::Progress;
use gyroaid_logs::csv::time::regularize;
use gyroaid_logs::csv::units::{Quantity, Unit};
use gyroaid_logs::csv::{
    Column, ColumnRequest, InputError, Location, ReadOptions, Table, TimeAxis, TimeSource,
    time_defect_error,
};
use gyroaid_logs::{Format, Log, Request, Scaling};

use super::exit::UsageError;

/// How many bytes of a file are looked at to tell its format: a blackbox start line may follow
/// other data in a flash dump, so more than the first line.
const SNIFF_BYTES: u64 = 1 << 20;

/// Which log of a file and which topic (`--log-index`, `--topic`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FlightChoice {
    /// A ULog topic (`sensor_combined`, `sensor_gyro:1`) or a blackbox frame kind (`main`).
    pub topic: Option<String>,
    /// The log of a multi-log blackbox file, from 0.
    pub log_index: usize,
}

/// The format of the file at `path` by its first bytes: `Some` for a ULog or blackbox log,
/// `None` for anything else (CSV, gzip). A file that cannot be opened is `None` too: the CSV
/// reader then reports it with its usual message.
pub fn sniff(path: &Path) -> Option<Format> {
    let mut head = Vec::new();
    File::open(path)
        .ok()?
        .take(SNIFF_BYTES)
        .read_to_end(&mut head)
        .ok()?;
    gyroaid_logs::detect(&head)
}

/// A flight-controller log, opened; the topics and fields are read on [`FlightLog::read`].
#[derive(Debug)]
pub struct FlightLog {
    log: Log,
    choice: FlightChoice,
    options: ReadOptions,
}

impl FlightLog {
    /// Opens the log at `path` (read into memory whole, as the readers need), reporting its
    /// bytes to `progress`.
    pub fn open(
        path: &Path,
        choice: &FlightChoice,
        options: &ReadOptions,
        progress: &dyn Progress,
    ) -> anyhow::Result<FlightLog> {
        let name = path.display().to_string();
        if options.time != TimeSource::Auto || !options.has_header {
            return Err(UsageError(format!(
                "{name}: a {} log carries its own time stamps and field names; --time, --ignore-time and --no-header apply to CSV",
                sniff(path).map_or("flight-controller", Format::name)
            ))
            .into());
        }
        let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        progress.start(size, &format!("reading {name}"));
        let log = gyroaid_logs::open(path);
        progress.advance(size);
        progress.finish();
        Ok(FlightLog {
            log: log?,
            choice: choice.clone(),
            options: options.clone(),
        })
    }

    /// Whether the log has the field `request` names (in the chosen topic, or in any).
    pub fn has_column(&self, request: &ColumnRequest) -> bool {
        self.log.read(&self.request([request.name.clone()])).is_ok()
    }

    fn request(&self, fields: impl IntoIterator<Item = String>) -> Request {
        Request {
            log_index: self.choice.log_index,
            topic: self.choice.topic.clone(),
            fields: fields.into_iter().collect(),
            scaling: Scaling::Si,
        }
    }

    /// Reads the requested fields (one topic, one time base) into a [`Table`]: units from the
    /// format checked against each request's quantity, the time stamps checked and repaired
    /// by the options' [`gyroaid_logs::csv::TimePolicy`]. A request naming a whole array or a
    /// range (`gyroUnfilt`, `gyroADC[0..2]`) gives one column per element when `expand`;
    /// otherwise each request must name one field.
    pub fn read(&self, requests: &[ColumnRequest], expand: bool) -> anyhow::Result<Table> {
        let read = self
            .log
            .read(&self.request(requests.iter().map(|r| r.name.clone())))?;
        // Which request each column came from: one each, unless arrays were expanded.
        let owners: Vec<usize> = if read.columns.len() == requests.len() {
            (0..requests.len()).collect()
        } else {
            let mut owners = Vec::new();
            for (i, r) in requests.iter().enumerate() {
                let n = self
                    .log
                    .read(&self.request([r.name.clone()]))?
                    .columns
                    .len();
                if n != 1 && !expand {
                    return Err(UsageError(format!(
                        "{}: {:?} names {n} fields; name one (e.g. {:?})",
                        read.source,
                        r.spec,
                        format!("{}[0]", r.name.split('[').next().unwrap_or(&r.name))
                    ))
                    .into());
                }
                owners.extend(std::iter::repeat_n(i, n));
            }
            owners
        };
        let mut columns = Vec::with_capacity(read.columns.len());
        for (k, (c, &owner)) in read.columns.into_iter().zip(&owners).enumerate() {
            columns.push(self.column(&read.source, k, c, &requests[owner])?);
        }
        let mut values: Vec<Vec<f64>> = columns
            .iter_mut()
            .map(|c| std::mem::take(&mut c.values))
            .collect();
        let source = read.source.clone();
        let at = |row: usize| Location::file(&format!("{source}, sample {}", row + 1));
        let (times, mut report) = regularize(
            read.time_s,
            &mut values,
            self.options.rate_hz,
            &self.options.time_policy,
            &|row| row as u64 + 1,
        )
        .map_err(|defect| {
            time_defect_error(
                &source,
                &at,
                100.0 * self.options.time_policy.rate_tolerance,
                defect,
            )
        })?;
        for (c, v) in columns.iter_mut().zip(values) {
            c.values = v;
        }
        report.source = format!(
            "{} time stamps (us since boot, from the format)",
            self.log.format().name()
        );
        report.corrupt_records = read.skips.corrupt_records;
        report.rejected_frames = read.skips.rejected_frames;
        report.damage = (!read.skips.is_clean()).then(|| read.skips.summary());
        Ok(Table {
            source,
            columns,
            time: TimeAxis::Stamps(times),
            sample_rate_hz: report.sample_rate_hz,
            time_report: report,
        })
    }

    /// One column of the table: the reader's unit checked against the request.
    fn column(
        &self,
        source: &str,
        k: usize,
        c: gyroaid_logs::Column,
        request: &ColumnRequest,
    ) -> Result<Column, InputError> {
        let at = || Location {
            file: source.to_string(),
            line: 0,
            column: Some((k + 1, c.name.clone())),
        };
        let (unit, values) = match &c.unit {
            gyroaid_logs::Unit::Si(symbol) => {
                let unit = Unit::parse(symbol).filter(|u| u.measures(request.quantity));
                let Some(unit) = unit else {
                    return Err(InputError::UnitMismatch {
                        at: at(),
                        expected: request.quantity.describe(),
                        example: request.quantity.default_unit().symbol(),
                        found: symbol.to_string(),
                    });
                };
                if let Some(stated) = request.unit
                    && stated != unit
                {
                    return Err(InputError::BadOption {
                        at: at(),
                        message: format!(
                            "the log's format gives this field in [{symbol}] (converted from its own units); drop the [{stated}] from {:?}",
                            request.spec
                        ),
                    });
                }
                (unit, c.values)
            }
            // Numbers the format gives no physical unit: the request must say what they are,
            // unless it wants a plain number.
            raw => match request.unit {
                Some(unit) if unit.measures(request.quantity) => {
                    let values = c.values.iter().map(|&v| unit.to_si(v)).collect();
                    (unit, values)
                }
                None if matches!(request.quantity, Quantity::Dimensionless | Quantity::Any) => {
                    (Unit::One, c.values)
                }
                _ => {
                    return Err(InputError::BadOption {
                        at: at(),
                        message: format!(
                            "the field holds {} ({}); this needs {}: state the unit of its numbers, e.g. {:?}",
                            raw.label(),
                            if matches!(raw, gyroaid_logs::Unit::NotRecorded) {
                                "the log does not say what it measures"
                            } else {
                                "no physical unit gyroaid can know"
                            },
                            request.quantity.describe(),
                            format!("{}[{}]", c.name, request.quantity.default_unit().symbol())
                        ),
                    });
                }
            },
        };
        if !request.allow_non_finite
            && let Some(i) = values.iter().position(|v| !v.is_finite())
        {
            return Err(InputError::NonFinite {
                at: Location {
                    file: format!("{source}, sample {}", i + 1),
                    line: 0,
                    column: Some((k + 1, c.name.clone())),
                },
                found: values[i].to_string(),
            });
        }
        Ok(Column {
            header: format!("{}[{}]", c.name, unit.symbol()),
            name: c.name,
            unit,
            quantity: request.quantity,
            values,
        })
    }
}
