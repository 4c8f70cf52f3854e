//! `gyroaid filter`: a log → the filtered channels beside the inputs.
//!
//! 1. The platform file names the log's columns: one gyro per platform axis and, for the
//!    Kalman filters, the accelerometers (or `--alpha-column` gives the angular acceleration
//!    directly). Everything is read through [`crate::io`] (units from the header, time checks,
//!    messages naming file, line and column).
//! 2. The angular acceleration of every sample comes from the accelerometer array by least
//!    squares, with the gyros' rates for the centripetal term
//!    ([`gyroaid_analysis::rate_filter::angular_acceleration`]).
//! 3. The filter (the platform's `[filter]` table, or `--filter SPEC` in the one spelling of
//!    [`gyroaid_analysis::filter_spec`]: `butterworth:2:50`, `pt1:80`, `notch:220:40`, chains
//!    with `+`, `kalman`, `bias-aware`, `optimal`, `smoother`, `raw`) runs on each axis; `R` and
//!    `Q` of the paper's filters come from the specs, from `--r-deg2-s2`/`--q-deg2-s4`, from
//!    `--paper-literal`, or from a static log (`--tune-from`, as `gyroaid tune` measures them);
//!    the model filter (`optimal`, objective `--objective`) and its smoother (`smoother`, lag
//!    `--lag-ms`) are designed from the platform's sensor models, on the gyro alone when there
//!    are no accelerometers.
//! 4. The output CSV holds `t[s]`, the columns read, the angular acceleration used
//!    (`alpha_array_<axis>[deg/s^2]` when computed) and the filtered rates
//!    (`rate_kalman_x[deg/s]`, `rate_butterworth_x[deg/s]`, ...). The counts of missing and
//!    gated samples, the filter's gain and crossover, and the noise levels of input and output
//!    (the paper's `RMS/√(fs/2)`, meaningful for a static log) are printed, in `--json`, and in
//!    the report (`--report FILE.html`: time series, spectra before and after, Bode plot of the
//!    filter used).
//!
//! The CSV and the report are one transaction: after a failure neither exists.

use std::path::PathBuf;

use gyroaid_analysis::filter_spec::{FilterSpec, Stage};
use gyroaid_analysis::log_filter::{
    self, Acceleration, AlphaRecord, LogFilterError, LogFilterInput, MotorRecord, NoiseOrigin,
};
use gyroaid_analysis::optimal::Objective;
use gyroaid_analysis::platform::Platform;
use gyroaid_analysis::progress::Progress;
use gyroaid_analysis::tune::{self, GyroRecord};
use gyroaid_core::Axis;
use gyroaid_core::units::RAD_PER_DEG;

use super::Context;
use crate::export::results::{FilterResult, LogShape};
use crate::export::{csv, html, text};
use crate::fleet::{self, FleetArgs, Kind};
use crate::io::columnar_out::TableFormat;
use crate::io::exit::UsageError;
use crate::io::log::{
    PlatformLogArgs, accel_requests, gyro_requests, read_platform_log, read_static_log,
};
use crate::io::motors::{self, MotorArgs, MotorRequest};
use crate::io::output::{Outputs, is_stdout};
use crate::io::platform::{load_platform, platform_at_rate};
use crate::io::{ColumnRequest, Input, Quantity, TimeReport};

mod streamed;

/// `--objective` of the model filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ObjectiveArg {
    /// Least rate error for the motion prior (`--jerk-density`).
    Rate,
    /// Lowest static noise level that still tracks a 15 Hz sine within 0.5 % and 0.1 ms.
    Noise,
    /// Least line-of-sight jitter of the stabilization loop at its nominal gain.
    Los,
}

impl From<ObjectiveArg> for Objective {
    fn from(o: ObjectiveArg) -> Self {
        match o {
            ObjectiveArg::Rate => Objective::Rate,
            ObjectiveArg::Noise => Objective::Noise,
            ObjectiveArg::Los => Objective::Los,
        }
    }
}

/// Flags of `gyroaid filter`.
#[derive(Debug, Clone, clap::Args)]
#[command(group(clap::ArgGroup::new("noise").args(["r_deg2_s2", "paper_literal", "tune_from"])))]
pub struct Args {
    /// The log (CSV as in docs/cli.md; `-` for standard input, `.gz` decompressed; ULog,
    /// blackbox), or a folder or glob of logs (then `--out` names a folder).
    #[arg(value_name = "LOG")]
    pub log: String,
    /// Several logs at once: each log's CSV is `<out>/<stem>/filtered.csv`.
    #[command(flatten)]
    pub fleet: FleetArgs,
    /// The platform file naming the columns and giving the filter settings; default: the
    /// built-in platform of docs/design.md §2.
    #[arg(long, value_name = "FILE")]
    pub platform: Option<PathBuf>,
    /// The filter: `butterworth:ORDER:CUTOFF_HZ`, `pt1:CUTOFF_HZ`, `pt2:…`, `pt3:…`,
    /// `notch:CENTRE_HZ:BANDWIDTH_HZ`, Betaflight's dynamic notch
    /// `dyn-notch[:COUNT[:MIN_HZ:MAX_HZ[:Q]]]` (default 3:100:600:3), RPM notches
    /// `rpm[:HARMONICS[:MIN_HZ[:Q]]]` (default 3:100:5, with --motor-column), chains with `+`
    /// (`rpm:3+dyn-notch:1:100:600+pt1:100`), `kalman`,
    /// `bias-aware`, `optimal[:rate|noise|los]`, `smoother[:LAG_MS]`, `raw`; bare `butterworth`
    /// and `pt1` take the platform's order and cutoff (default: the platform's `[filter] kind`).
    #[arg(long, value_name = "SPEC")]
    pub filter: Option<String>,
    /// What the `optimal` filter is tuned for (default rate).
    #[arg(long, value_enum)]
    pub objective: Option<ObjectiveArg>,
    /// The `smoother`'s lag, ms (default 40; the output at each sample uses the samples up to
    /// this much later).
    #[arg(long, value_name = "MS")]
    pub lag_ms: Option<f64>,
    /// The model filters' motion prior: the density of the jerk that drives the angular
    /// acceleration, °/s³/√Hz (default: the one that meets the reference motion M1, 57.3 × 0.75).
    #[arg(long, value_name = "DEG_S3_RT_HZ")]
    pub jerk_density: Option<f64>,
    /// `R`, the variance of one gyro sample, (°/s)² (with --q-deg2-s4).
    #[arg(
        long,
        value_name = "R",
        requires = "q_deg2_s4",
        allow_negative_numbers = true
    )]
    pub r_deg2_s2: Option<f64>,
    /// `Q`, the variance of one sample of the angular acceleration, (°/s²)² (with --r-deg2-s2).
    #[arg(
        long,
        value_name = "Q",
        requires = "r_deg2_s2",
        allow_negative_numbers = true
    )]
    pub q_deg2_s4: Option<f64>,
    /// The paper's printed `R = 35`, `Q = 0.3` read per step with `Γ = 1`.
    #[arg(long)]
    pub paper_literal: bool,
    /// Measure `R` and `Q` on this static log first (as `gyroaid tune` does), per axis.
    #[arg(long, value_name = "STATIC_LOG")]
    pub tune_from: Option<String>,
    /// Angular-acceleration columns to use instead of the accelerometers, one per platform
    /// axis in order, or `AXIS=COLUMN` (default unit rad/s², e.g. `alpha_true_x[deg/s^2]`).
    #[arg(long, value_name = "COLUMN")]
    pub alpha_column: Vec<String>,
    /// Output CSV (`-` for standard output; a name ending in `.gz` is gzip-compressed).
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// Also write an HTML report: time series, spectra before and after, Bode plot.
    #[arg(long, value_name = "FILE.html")]
    pub report: Option<PathBuf>,
    /// A throttle column for the report's frequency-vs-throttle maps (`rcCommand[3]`), read
    /// as a plain number in its own unit and binned over its range in the log.
    #[arg(long, value_name = "COLUMN", requires = "report")]
    pub throttle_column: Option<String>,
    /// The motor frequencies of the `rpm` notches.
    #[command(flatten)]
    pub motors: MotorArgs,
    /// Read the whole log into memory even where the job streams. A CSV log (plain or gzip)
    /// filtered by `butterworth`, `pt1`, `raw`, `kalman` or `bias-aware` into a file, without
    /// `--report`, is read, filtered and written in blocks, in the memory of a block; every
    /// other job reads the whole log. Both give the same file and summary.
    #[arg(long)]
    pub in_memory: bool,
    /// How the log is read.
    #[command(flatten)]
    pub read: PlatformLogArgs,
}

/// Runs `filter`: validate → read → filter ([`log_filter::filter_log`]) → export.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    if let Some(plan) = fleet::plan(&args.log, &args.fleet, ctx)? {
        let out = fleet::folder_flag("--out", &args.out, "filtered.csv")?;
        return plan.run(ctx, Kind::Filter, out, |log, dir, ctx| {
            let one = Args {
                log: log.into(),
                fleet: FleetArgs::default(),
                out: dir.join("filtered.csv"),
                report: fleet::in_folder(dir, args.report.as_deref()),
                ..args.clone()
            };
            run(&one, ctx)
        });
    }
    let to_stdout = is_stdout(&args.out);
    if to_stdout && ctx.json {
        return Err(UsageError(
            "--json prints the results on standard output, so --out - cannot write the CSV there too; name a file"
                .into(),
        )
        .into());
    }
    if let Some(report) = &args.report {
        if report == &args.out {
            return Err(UsageError("--report and --out name the same file".into()).into());
        }
    }
    // R is a variance the gain divides by (a gyro without noise has no filter to design), so
    // it must be positive; Q = 0 is a valid (constant-rate) model.
    for (name, v, zero_ok) in [
        ("--r-deg2-s2", args.r_deg2_s2, false),
        ("--q-deg2-s4", args.q_deg2_s4, true),
    ] {
        if let Some(v) = v {
            let ok = v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0));
            if !ok {
                let bound = if zero_ok { "≥ 0" } else { "> 0" };
                return Err(UsageError(format!("{name} must be a number {bound}, got {v}")).into());
            }
        }
    }
    let platform = load_platform(args.platform.as_deref())?.platform;
    let spec = filter_spec(args, &platform)?;
    let motor_requests = motors::requests(&args.motors, &spec)?;
    let needs_alpha = spec.uses_acceleration();
    let kalman =
        log_filter::spec_reads_acceleration(&spec, &platform, !args.alpha_column.is_empty());
    let input = Input::from_arg(&args.log);

    // What to read: the gyros, and the angular acceleration or the accelerometers.
    let gyros = gyro_requests(&platform)?;
    let alphas = alpha_requests(args, &platform, &spec)?;
    let accels = if kalman && alphas.is_empty() {
        if platform.accelerometers.is_empty() && needs_alpha {
            return Err(UsageError(format!(
                "the {spec} filter needs angular acceleration, and the platform has no accelerometers; give --alpha-column or choose --filter optimal (the gyro-only model filter), butterworth:2:50, pt1:80 or raw"
            ))
            .into());
        }
        accel_requests(&platform)?
    } else {
        Vec::new()
    };
    let mut requests: Vec<ColumnRequest> = gyros.iter().map(|(_, r)| r.clone()).collect();
    requests.extend(alphas.iter().map(|(_, r)| r.clone()));
    requests.extend(accels.iter().cloned());
    let throttle = match &args.throttle_column {
        Some(c) => Some(ColumnRequest::parse(c, Quantity::Any)?.allow_non_finite()),
        None => None,
    };
    requests.extend(throttle.iter().cloned());
    requests.extend(motor_requests.iter().map(|m| m.request.clone()));

    let job = Job {
        platform,
        spec,
        kalman,
        gyros,
        alphas,
        accels,
        throttle,
        motors: motor_requests,
        requests,
    };
    if streamed::chosen(args, &input, &job.spec) && streamed::run(args, ctx, &input, &job)? {
        return Ok(());
    }
    run_in_memory(args, ctx, &input, &job)
}

/// What `filter` reads and runs, fixed by the flags and the platform before the log is read.
struct Job {
    /// The platform as loaded (its rate is the file's; the log's comes with the read).
    platform: Platform,
    spec: FilterSpec,
    /// Whether the filter fuses the angular acceleration.
    kalman: bool,
    gyros: Vec<(Axis, ColumnRequest)>,
    alphas: Vec<(Axis, ColumnRequest)>,
    accels: Vec<ColumnRequest>,
    throttle: Option<ColumnRequest>,
    /// The motor frequencies of the `rpm` notches.
    motors: Vec<MotorRequest>,
    /// Every column read, in this order: gyros, alphas, accelerometers, throttle, motors.
    requests: Vec<ColumnRequest>,
}

impl Job {
    /// The gyro records and the angular acceleration of the filter's input, `column` giving
    /// each request's values (its index in [`Job::requests`] beside it).
    fn records<'a>(
        &'a self,
        column: &dyn Fn(&ColumnRequest, usize) -> &'a [f64],
    ) -> (Vec<GyroRecord<'a>>, Acceleration<'a>) {
        let (n_gyros, n_alphas) = (self.gyros.len(), self.alphas.len());
        let gyro_records = self
            .gyros
            .iter()
            .enumerate()
            .map(|(i, (axis, r))| GyroRecord {
                axis: *axis,
                column: &r.spec,
                rate_rad_s: column(r, i),
            })
            .collect();
        let acceleration = if !self.alphas.is_empty() {
            Acceleration::Records(
                self.alphas
                    .iter()
                    .enumerate()
                    .map(|(i, (axis, r))| AlphaRecord {
                        axis: *axis,
                        column: &r.spec,
                        alpha_rad_s2: column(r, n_gyros + i),
                    })
                    .collect(),
            )
        } else if self.kalman {
            Acceleration::Array {
                columns: self.accels.iter().map(|r| r.spec.as_str()).collect(),
                accel_m_s2: self
                    .accels
                    .iter()
                    .enumerate()
                    .map(|(i, r)| column(r, n_gyros + n_alphas + i))
                    .collect(),
            }
        } else {
            Acceleration::None
        };
        (gyro_records, acceleration)
    }

    /// The filter's input: `platform` at the log's rate, the records of [`Job::records`].
    #[allow(clippy::too_many_arguments)]
    fn input<'a>(
        &'a self,
        args: &Args,
        platform: &'a Platform,
        gyros: &'a [GyroRecord<'a>],
        acceleration: Acceleration<'a>,
        noise: NoiseOrigin,
        throttle: Option<(&'a str, &'a [f64])>,
        motors: &'a [MotorRecord<'a>],
    ) -> LogFilterInput<'a> {
        LogFilterInput {
            platform,
            filter: self.spec.clone(),
            jerk_density_rad_s3_rt_hz: args.jerk_density.map(|j| j * RAD_PER_DEG),
            low_pass_from_platform: args.filter.as_deref().is_none_or(|f| {
                ["butterworth", "bw", "pt1"].contains(&f.trim().to_ascii_lowercase().as_str())
            }),
            gyros,
            acceleration,
            noise,
            figures: args.report.is_some(),
            throttle,
            motors,
        }
    }
}

/// The filter's errors in the words of the command line.
fn usage_error(e: LogFilterError) -> UsageError {
    match e {
        LogFilterError::SpecNoise { .. } => {
            UsageError(format!("{e}; give --r-deg2-s2 and --q-deg2-s4"))
        }
        e => UsageError(e.to_string()),
    }
}

/// The notes of the reading: a rate other than the platform file's, time-stamp defects.
fn read_notes(
    args: &Args,
    platform: &Platform,
    rate_note: Option<String>,
    report: &TimeReport,
) -> anyhow::Result<Vec<String>> {
    let mut notes: Vec<String> = rate_note.into_iter().collect();
    if report.has_defects() {
        let policy = args.read.options(platform)?.time_policy;
        notes.push(format!("time stamps: {}", report.summary(&policy)));
    }
    Ok(notes)
}

/// Commits the outputs and prints the summary (on standard error when the CSV went to
/// standard output).
fn finish(args: &Args, ctx: &Context, files: Outputs, result: &FilterResult) -> anyhow::Result<()> {
    if is_stdout(&args.out) {
        files.commit()?;
        // The CSV is on standard output: the summary goes to standard error.
        ctx.say(text::filter(result).trim_end());
    } else {
        ctx.finish(files, result, || text::filter(result))?;
    }
    Ok(())
}

/// The whole log in memory: read, filter ([`log_filter::filter_log`]), report, write.
fn run_in_memory(args: &Args, ctx: &Context, input: &Input, job: &Job) -> anyhow::Result<()> {
    let progress = ctx.progress();
    let table = read_platform_log(
        input,
        &job.requests,
        &job.platform,
        &args.read,
        progress.as_ref(),
    )?;
    let (platform, rate_note) = platform_at_rate(&job.platform, table.sample_rate_hz);
    let notes = read_notes(args, &platform, rate_note, &table.time_report)?;
    let column = |r: &ColumnRequest, _: usize| table.values(&r.name).unwrap_or(&[]);
    let (gyro_records, acceleration) = job.records(&column);
    let motor_hz = motors::records(&table, &job.motors, &args.motors)?;
    let motor_records: Vec<MotorRecord<'_>> = motor_hz
        .iter()
        .map(|(column, hz)| MotorRecord {
            column,
            frequency_hz: hz,
        })
        .collect();
    let noise = noise_origin(args, job.kalman, &platform, progress.as_ref())?;
    drop(progress);

    let throttle = job
        .throttle
        .as_ref()
        .map(|r| (r.spec.as_str(), column(r, 0)));
    let filtered = log_filter::filter_log(&job.input(
        args,
        &platform,
        &gyro_records,
        acceleration,
        noise,
        throttle,
        &motor_records,
    ))
    .map_err(usage_error)?;
    let result = FilterResult::new(
        &filtered,
        LogShape::of(&table),
        &platform.name,
        args.out.display().to_string(),
        args.report.as_ref().map(|p| p.display().to_string()),
        notes,
    );

    // The report is staged first: if it fails, nothing has gone to standard output.
    let mut files = Outputs::new();
    if let (Some(path), Some(figures)) = (&args.report, &filtered.figures) {
        let html = html::filter(&result, figures, &ctx.command_line).render();
        files.write_bytes(path, html.as_bytes())?;
    }
    match TableFormat::of(&args.out) {
        Some(format) => files.write_table(&args.out, format, |sink| {
            csv::filtered_log_table(sink, &table, &filtered)
        })?,
        None => files.write_data(&args.out, |w| csv::filtered_log(w, &table, &filtered))?,
    }
    finish(args, ctx, files, &result)
}

/// Where `R` and `Q` come from: the first of `--r-deg2-s2`/`--q-deg2-s4`, `--paper-literal`,
/// `--tune-from` (measured on that static log as `gyroaid tune` does), the platform file.
fn noise_origin(
    args: &Args,
    kalman: bool,
    platform: &Platform,
    progress: &dyn Progress,
) -> anyhow::Result<NoiseOrigin> {
    if let (Some(r), Some(q)) = (args.r_deg2_s2, args.q_deg2_s4) {
        return Ok(NoiseOrigin::given(r, q));
    }
    if args.paper_literal {
        return Ok(NoiseOrigin::PaperLiteral);
    }
    match &args.tune_from {
        Some(static_log) if kalman => {
            let log =
                read_static_log(&Input::from_arg(static_log), platform, &args.read, progress)?;
            let tuning = tune::tune(
                &log.table.source,
                &log.platform,
                &log.gyro_records(),
                log.accel_records().as_deref(),
            )
            .map_err(|e| UsageError(e.to_string()))?;
            Ok(NoiseOrigin::Measured {
                log: static_log.clone(),
                q_source: tuning.q_source,
                noise: tuning.noise(),
            })
        }
        _ => Ok(NoiseOrigin::Platform(platform.filter.noise)),
    }
}

/// The `--alpha-column` requests, per platform axis (none without the flag).
fn alpha_requests(
    args: &Args,
    platform: &Platform,
    spec: &FilterSpec,
) -> anyhow::Result<Vec<(Axis, ColumnRequest)>> {
    if args.alpha_column.is_empty() {
        return Ok(Vec::new());
    }
    if !log_filter::spec_reads_acceleration(spec, platform, true) {
        return Err(UsageError(format!(
            "--alpha-column is for the filters that fuse the angular acceleration (kalman, bias-aware, optimal, smoother); the filter is {spec}"
        ))
        .into());
    }
    if args.alpha_column.len() != platform.axes.len() {
        return Err(UsageError(format!(
            "--alpha-column is given {} times; the platform has {} axes ({}), give one column per axis",
            args.alpha_column.len(),
            platform.axes.len(),
            axes_list(&platform.axes)
        ))
        .into());
    }
    let mut requests = Vec::new();
    for (i, spec) in args.alpha_column.iter().enumerate() {
        let (axis, col) = split_alpha(spec);
        let axis = axis.unwrap_or(platform.axes[i]);
        if !platform.axes.contains(&axis) {
            return Err(UsageError(format!(
                "--alpha-column {spec:?}: the platform has no {axis} axis"
            ))
            .into());
        }
        requests.push((
            axis,
            ColumnRequest::parse(col, Quantity::AngularAcceleration)?,
        ));
    }
    Ok(requests)
}

/// Splits `AXIS=COLUMN` (an axis prefix is optional).
fn split_alpha(spec: &str) -> (Option<Axis>, &str) {
    if let Some((a, rest)) = spec.split_once('=') {
        let axis = match a.trim() {
            "x" | "X" => Some(Axis::X),
            "y" | "Y" => Some(Axis::Y),
            "z" | "Z" => Some(Axis::Z),
            _ => None,
        };
        if axis.is_some() {
            return (axis, rest.trim());
        }
    }
    (None, spec)
}

fn axes_list(axes: &[Axis]) -> String {
    axes.iter()
        .map(|a| a.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The filter to run: `--filter` (bare `butterworth`/`pt1` with the platform's values), or the
/// platform's `[filter]`; `--objective` and `--lag-ms` fill in the model filters' values, and
/// are refused for any other filter or when the spec already gives a different one.
fn filter_spec(args: &Args, platform: &Platform) -> anyhow::Result<FilterSpec> {
    let spec = match args.filter.as_deref() {
        None => log_filter::platform_spec(platform),
        Some(text) => match text.trim().to_ascii_lowercase().as_str() {
            // The platform's order and cutoff, as before the spec had values.
            "butterworth" | "bw" | "pt1" => {
                let mut p = platform.clone();
                p.filter.kind = if text.trim().eq_ignore_ascii_case("pt1") {
                    gyroaid_analysis::platform::FilterKind::Pt1
                } else {
                    gyroaid_analysis::platform::FilterKind::Butterworth
                };
                log_filter::platform_spec(&p)
            }
            "none" => FilterSpec::single(Stage::Raw),
            _ => text
                .parse::<FilterSpec>()
                .map_err(|e| UsageError(format!("--filter: {e}")))?,
        },
    };
    let objective = args.objective.map(Objective::from);
    if let Some(lag) = args.lag_ms {
        if !(lag.is_finite() && lag >= 0.0) {
            return Err(
                UsageError(format!("--lag-ms must be a number of ms ≥ 0, got {lag}")).into(),
            );
        }
    }
    if let Some(j) = args.jerk_density {
        if !(j.is_finite() && j > 0.0) {
            return Err(UsageError(format!(
                "--jerk-density must be a positive number of °/s³/√Hz, got {j}"
            ))
            .into());
        }
    }
    let stages = match spec.stages() {
        [Stage::Optimal { objective: given }] => {
            if args.lag_ms.is_some() {
                return Err(UsageError("--lag-ms is for --filter smoother".into()).into());
            }
            match (given, objective) {
                (Some(a), Some(b)) if *a != b => {
                    return Err(UsageError(format!(
                        "--filter {spec} and --objective {b} disagree; give one"
                    ))
                    .into());
                }
                _ => vec![Stage::Optimal {
                    objective: Some(given.or(objective).unwrap_or_default()),
                }],
            }
        }
        [Stage::Smoother { lag_ms: given }] => {
            if objective.is_some_and(|o| o != Objective::Rate) {
                return Err(UsageError(
                    "--objective: the smoother minimizes the rate error; it has no other objective"
                        .into(),
                )
                .into());
            }
            match (given, args.lag_ms) {
                (Some(a), Some(b)) if *a != b => {
                    return Err(UsageError(format!(
                        "--filter {spec} and --lag-ms {b} disagree; give one"
                    ))
                    .into());
                }
                _ => vec![Stage::Smoother {
                    lag_ms: Some(
                        given
                            .or(args.lag_ms)
                            .unwrap_or(gyroaid_analysis::filter_spec::DEFAULT_SMOOTHER_LAG_MS),
                    ),
                }],
            }
        }
        stages => {
            if objective.is_some() {
                return Err(UsageError(format!(
                    "--objective is for --filter optimal; the filter is {spec}"
                ))
                .into());
            }
            if args.lag_ms.is_some() {
                return Err(UsageError(format!(
                    "--lag-ms is for --filter smoother; the filter is {spec}"
                ))
                .into());
            }
            if args.jerk_density.is_some() {
                return Err(UsageError(format!(
                    "--jerk-density is for --filter optimal and smoother; the filter is {spec}"
                ))
                .into());
            }
            stages.to_vec()
        }
    };
    Ok(FilterSpec::new(stages).unwrap_or(spec))
}
