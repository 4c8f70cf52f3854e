//! The input flags every command shares, as a clap `Args` group to `#[command(flatten)]`,
//! so that `--rate`, `--time`, `--gaps` and the rest mean the same everywhere (docs/cli.md,
//! "Input").

use super::exit::UsageError;
use super::flight::FlightChoice;
use gyroaid_logs::csv::time::{DuplicatePolicy, GapPolicy, IrregularPolicy, TimePolicy};
use gyroaid_logs::csv::{ReadOptions, TimeSource, num};

/// How to read the input log.
#[derive(clap::Args, Clone, Debug, PartialEq)]
pub struct ReadArgs {
    /// The time column (name, with or without its unit, e.g. `timestamp[us]`); by default a
    /// column named `t` or `time`.
    #[arg(long, value_name = "COLUMN")]
    pub time: Option<String>,
    /// Sample rate, Hz: the time base when there is no time column, else the nominal rate the
    /// stamps are checked against.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Ignore any time column and use --rate alone.
    #[arg(long, requires = "rate", conflicts_with = "time")]
    pub ignore_time: bool,
    /// Gaps in the time stamps (steps over 1.5 × nominal): refuse, fill with NaN samples, or keep.
    #[arg(long, value_enum, default_value_t = GapPolicy::Refuse, value_name = "POLICY")]
    pub gaps: GapPolicy,
    /// Steps off the nominal step by more than --rate-tolerance: refuse or accept.
    #[arg(long, value_enum, default_value_t = IrregularPolicy::Refuse, value_name = "POLICY")]
    pub irregular: IrregularPolicy,
    /// Rows repeating the previous row exactly: drop or refuse.
    #[arg(long, value_enum, default_value_t = DuplicatePolicy::Drop, value_name = "POLICY")]
    pub duplicates: DuplicatePolicy,
    /// Largest deviation of a regular step from the nominal step, percent.
    #[arg(long, default_value_t = 10.0, value_name = "PERCENT")]
    pub rate_tolerance: f64,
    /// Field delimiter: one character, or `tab`.
    #[arg(long, default_value = ",", value_name = "CHAR")]
    pub delimiter: String,
    /// The file has no header row; columns are named 1, 2, ... by position.
    #[arg(long)]
    pub no_header: bool,
    /// PX4 ULog or blackbox logs: the topic, e.g. `sensor_combined`, `sensor_gyro:1`
    /// (blackbox: `main`); by default the one topic that has all the columns.
    #[arg(long, value_name = "TOPIC")]
    pub topic: Option<String>,
    /// Blackbox files holding several flights: which log, counted from 0.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub log_index: usize,
}

/// The time window of a log command (`--from`, `--to`), s after the log's first sample.
#[derive(clap::Args, Clone, Debug, Default, PartialEq)]
pub struct WindowArgs {
    /// Use only the samples from this time on, s after the first sample (e.g. the static part
    /// of a log).
    #[arg(long, value_name = "S")]
    pub from: Option<f64>,
    /// Use only the samples up to this time, s after the first sample.
    #[arg(long, value_name = "S")]
    pub to: Option<f64>,
}

impl ReadArgs {
    /// The log and topic of a flight-controller file these flags choose.
    pub fn flight_choice(&self) -> FlightChoice {
        FlightChoice {
            topic: self.topic.clone(),
            log_index: self.log_index,
            platform_time: false,
        }
    }

    /// The reader options these flags ask for.
    pub fn to_options(&self) -> Result<ReadOptions, UsageError> {
        let delimiter = match self.delimiter.as_str() {
            "tab" | "\\t" | "\t" => b'\t',
            d if d.len() == 1 => d.as_bytes()[0],
            d => {
                return Err(UsageError(format!(
                    "--delimiter must be one character or `tab`, found {d:?}"
                )));
            }
        };
        if !(self.rate_tolerance.is_finite() && (0.0..50.0).contains(&self.rate_tolerance)) {
            return Err(UsageError(format!(
                "--rate-tolerance must be in [0, 50) percent, found {}",
                num(self.rate_tolerance)
            )));
        }
        if let Some(rate) = self.rate
            && !(rate.is_finite() && rate > 0.0)
        {
            return Err(UsageError(format!(
                "--rate must be a positive number of Hz, found {}",
                num(rate)
            )));
        }
        let time = match (&self.time, self.ignore_time) {
            (_, true) => TimeSource::RateOnly,
            (Some(column), false) => TimeSource::Column(column.clone()),
            (None, false) => TimeSource::Auto,
        };
        Ok(ReadOptions {
            delimiter,
            has_header: !self.no_header,
            time,
            rate_hz: self.rate,
            time_policy: TimePolicy {
                duplicates: self.duplicates,
                gaps: self.gaps,
                irregular: self.irregular,
                rate_tolerance: self.rate_tolerance / 100.0,
            },
            ..ReadOptions::default()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        read: ReadArgs,
    }

    fn parse(args: &[&str]) -> Result<ReadOptions, String> {
        let cli = Cli::try_parse_from(std::iter::once("gyroaid").chain(args.iter().copied()))
            .map_err(|e| e.to_string())?;
        cli.read.to_options().map_err(|e| e.to_string())
    }

    #[test]
    fn defaults_are_the_reader_defaults() {
        assert_eq!(parse(&[]).unwrap(), ReadOptions::default());
    }

    #[test]
    fn flags_map_to_options() {
        let o = parse(&[
            "--time",
            "timestamp[us]",
            "--rate",
            "250",
            "--gaps",
            "fill",
            "--irregular",
            "accept",
            "--duplicates",
            "refuse",
            "--rate-tolerance",
            "5",
            "--delimiter",
            "tab",
            "--no-header",
        ])
        .unwrap();
        assert_eq!(o.time, TimeSource::Column("timestamp[us]".into()));
        assert_eq!(o.rate_hz, Some(250.0));
        assert_eq!(o.delimiter, b'\t');
        assert!(!o.has_header);
        assert_eq!(
            o.time_policy,
            TimePolicy {
                duplicates: DuplicatePolicy::Refuse,
                gaps: GapPolicy::Fill,
                irregular: IrregularPolicy::Accept,
                rate_tolerance: 0.05,
            }
        );
        assert_eq!(
            parse(&["--rate", "100", "--ignore-time"]).unwrap().time,
            TimeSource::RateOnly
        );
    }

    #[test]
    fn bad_values_are_usage_errors() {
        assert!(
            parse(&["--delimiter", ";;"])
                .unwrap_err()
                .contains("one character")
        );
        assert!(parse(&["--rate", "0"]).unwrap_err().contains("positive"));
        assert!(
            parse(&["--rate-tolerance", "60"])
                .unwrap_err()
                .contains("[0, 50)")
        );
        assert!(parse(&["--gaps", "maybe"]).is_err());
        assert!(parse(&["--ignore-time"]).is_err(), "needs --rate");
    }
}
