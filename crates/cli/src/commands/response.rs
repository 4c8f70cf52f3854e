//! `gyroaid response`: the analytic frequency response of rate filters — gain, phase, phase
//! delay and group delay at chosen frequencies — from the core's closed forms
//! ([`gyroaid_analysis::filter_response`]).
//!
//! For the Kalman filters both inputs are reported: the gyro path (gyro → output) and the
//! acceleration path (angular acceleration → output), the latter as its contribution to the
//! response to a rate sine, `jω·H_α(f)` with ideal accelerometers (so the two paths add up to
//! the total). `--total` adds the response of the output to the true rate through the
//! platform's sensor bandwidths: `G_g(f)·H_g(f) + G_a(f)·jω·H_α(f)` (`G` the first- or
//! second-order sensor models of the platform file).

use std::path::PathBuf;

use std::sync::Arc;

use gyroaid_analysis::filter_response::{
    self, ModelResponseFilter, ResponseFilter, Responses, SensorModels,
};
use gyroaid_analysis::filter_spec::{DEFAULT_SMOOTHER_LAG_MS, FilterSpec, Stage};
use gyroaid_analysis::log_filter;
use gyroaid_analysis::optimal::Objective;
use gyroaid_analysis::optimal::filter::ModelFilter;
use gyroaid_analysis::optimal::metrics::Estimator;
use gyroaid_analysis::optimal::smoother::FixedLagSmoother;
use gyroaid_analysis::platform::Response as SensorResponse;
use gyroaid_analysis::platform::{NoiseSource, Platform};
use gyroaid_analysis::rate_filter::{self, RateFilterSpec, Reading};
use gyroaid_core::Axis;
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG};

use super::Context;
use crate::export::{csv, html, text};
use crate::io::exit::UsageError;
use crate::io::output::Outputs;
use crate::io::platform::load_platform;

/// Flags of `gyroaid response`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("frequencies").required(true).args(["freqs", "sweep"])))]
pub struct Args {
    /// The filter, repeatable: `butterworth:ORDER:CUTOFF_HZ`, `pt1:CUTOFF_HZ`, `kalman`,
    /// `bias-aware`, `optimal[:rate|noise|los]` (the model filter; its total path always
    /// through the platform's sensors), `smoother[:LAG_MS]` (its fixed-lag smoother, lag
    /// removed), `raw`.
    #[arg(long, required = true, value_name = "SPEC")]
    pub filter: Vec<String>,
    /// Sample rate of the filter, Hz (default: the platform's).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Frequencies, Hz, comma-separated.
    #[arg(long, value_delimiter = ',', value_name = "F1,F2,...")]
    pub freqs: Vec<f64>,
    /// A log-spaced sweep `LO:HI:N` (Hz, Hz, points).
    #[arg(long, value_name = "LO:HI:N")]
    pub sweep: Option<String>,
    /// Platform file for the Kalman filters' R and Q (from its specifications or its
    /// `[filter]` table) and for `--total` (default: the built-in platform of docs/design.md §2).
    #[arg(long, value_name = "FILE")]
    pub platform: Option<PathBuf>,
    /// The platform axis whose R, Q and sensors are used.
    #[arg(long, value_enum, default_value = "x")]
    pub axis: AxisArg,
    /// `R`, the variance of one gyro sample, (°/s)² (with --q-deg2-s4).
    #[arg(
        long,
        value_name = "R",
        requires = "q_deg2_s4",
        conflicts_with = "paper_literal"
    )]
    pub r_deg2_s2: Option<f64>,
    /// `Q`, the variance of one sample of the angular acceleration, (°/s²)² (with
    /// --r-deg2-s2).
    #[arg(long, value_name = "Q", requires = "r_deg2_s2")]
    pub q_deg2_s4: Option<f64>,
    /// The paper's printed `R = 35`, `Q = 0.3` read per step with `Γ = 1`.
    #[arg(long)]
    pub paper_literal: bool,
    /// Random walk of the bias-aware filter's bias state, (°/s²)/√s (default: the platform's).
    #[arg(long, value_name = "SIGMA")]
    pub bias_rw_deg_s2_rt_s: Option<f64>,
    /// Add the response of each filter's output to the true rate through the platform's
    /// gyro and accelerometer bandwidths.
    #[arg(long)]
    pub total: bool,
    /// Output folder for response.csv and results.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also write an HTML report with the Bode plot and the delays.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
}

/// A platform axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum AxisArg {
    /// x.
    X,
    /// y.
    Y,
    /// z.
    Z,
}

impl From<AxisArg> for Axis {
    fn from(a: AxisArg) -> Axis {
        match a {
            AxisArg::X => Axis::X,
            AxisArg::Y => Axis::Y,
            AxisArg::Z => Axis::Z,
        }
    }
}

/// Runs `gyroaid response`: validate → evaluate → export.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let result = compute(args)?;
    let mut files = Outputs::new();
    if let Some(dir) = &args.out {
        let out = files.folder(dir)?;
        csv::response(out, &result)?;
        out.write_json("results.json", &result)?;
    }
    if let Some(path) = &args.report {
        let html = html::response(&result, &ctx.command_line).render();
        files.write_bytes(path, html.as_bytes())?;
    }
    ctx.finish(files, &result, || text::response(&result))?;
    Ok(())
}

/// The most points `--sweep` takes (a Bode plot needs a few hundred).
pub const MAX_SWEEP_POINTS: usize = 100_000;

/// The frequencies asked for, each checked against Nyquist.
fn frequencies(args: &Args, fs: f64) -> Result<Vec<f64>, UsageError> {
    let nyquist = fs / 2.0;
    let f = if let Some(sweep) = &args.sweep {
        let bad = || {
            UsageError(format!(
                "--sweep must be LO:HI:N with 0 < LO < HI (Hz) and N ≥ 2 points, got {sweep:?}"
            ))
        };
        let parts: Vec<&str> = sweep.split(':').collect();
        if parts.len() != 3 {
            return Err(bad());
        }
        let lo: f64 = parts[0].trim().parse().map_err(|_| bad())?;
        let hi: f64 = parts[1].trim().parse().map_err(|_| bad())?;
        let n: usize = parts[2].trim().parse().map_err(|_| bad())?;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo && n >= 2) {
            return Err(bad());
        }
        // Checked before anything is allocated: each point costs a few hundred bytes.
        if n > MAX_SWEEP_POINTS {
            return Err(UsageError(format!(
                "--sweep {sweep:?}: at most {MAX_SWEEP_POINTS} points, got {n}"
            )));
        }
        (0..n)
            .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
            .collect()
    } else {
        args.freqs.clone()
    };
    for &v in &f {
        if !(v.is_finite() && v > 0.0 && v < nyquist) {
            return Err(UsageError(format!(
                "frequency {v} Hz: frequencies must lie between 0 and the Nyquist frequency {nyquist} Hz (sample rate {fs} Hz)"
            )));
        }
    }
    Ok(f)
}

/// What a filter spec names, before the noise is known.
enum Parsed {
    Raw,
    Butterworth(usize, f64),
    Pt1(f64),
    Kalman,
    BiasAware,
    Model(Objective),
    Smoother(f64),
}

/// One spec in the spelling of [`gyroaid_analysis::filter_spec`] (`butterworth:2:50`,
/// `pt1:80`, `kalman`, `bias-aware`, `optimal[:OBJECTIVE]`, `smoother[:LAG_MS]`, `raw`).
fn parse_spec(spec: &str) -> Result<Parsed, UsageError> {
    let parsed: FilterSpec = spec
        .parse()
        .map_err(|e| UsageError(format!("--filter: {e}")))?;
    let [stage] = parsed.stages() else {
        return Err(UsageError(format!(
            "--filter {spec:?}: response evaluates one filter per --filter; give each stage its own --filter"
        )));
    };
    Ok(match *stage {
        Stage::Raw => Parsed::Raw,
        Stage::Butterworth { order, cutoff_hz } => Parsed::Butterworth(order, cutoff_hz),
        Stage::Pt1 { cutoff_hz } => Parsed::Pt1(cutoff_hz),
        Stage::Kalman => Parsed::Kalman,
        Stage::BiasAware => Parsed::BiasAware,
        Stage::Optimal { objective } => Parsed::Model(objective.unwrap_or_default()),
        Stage::Smoother { lag_ms } => Parsed::Smoother(lag_ms.unwrap_or(DEFAULT_SMOOTHER_LAG_MS)),
        Stage::DynNotch { .. } | Stage::Rpm { .. } => {
            return Err(UsageError(format!(
                "--filter {spec:?}: the {stage} notches move as the log runs (they follow the motor frequencies or the gyro spectrum), so they have no frequency response of their own; one notch where they stand is notch:CENTRE_HZ:BANDWIDTH_HZ (Q = centre / bandwidth), and gyroaid filter --report shows their effect as spectra before and after"
            )));
        }
        Stage::Pt2 { .. } | Stage::Pt3 { .. } | Stage::Notch { .. } => {
            return Err(UsageError(format!(
                "--filter {spec:?}: response evaluates butterworth, pt1, kalman, bias-aware, optimal, smoother and raw; {stage} is for gyroaid filter"
            )));
        }
    })
}

/// Validates the flags into the filters, their `R` and `Q` and the sensors, and evaluates the
/// responses ([`filter_response::responses`]).
fn compute(args: &Args) -> anyhow::Result<Responses> {
    let parsed: Vec<Parsed> = args
        .filter
        .iter()
        .map(|s| parse_spec(s))
        .collect::<Result<_, _>>()?;
    let needs_noise = parsed
        .iter()
        .any(|p| matches!(p, Parsed::Kalman | Parsed::BiasAware));
    let needs_models = parsed
        .iter()
        .any(|p| matches!(p, Parsed::Model(_) | Parsed::Smoother(_)));
    let explicit_noise = args.r_deg2_s2.is_some() || args.paper_literal;
    let needs_platform = args.total
        || args.platform.is_some()
        || (needs_noise && !explicit_noise)
        || needs_models
        || args.rate.is_none();
    let platform = if needs_platform {
        let mut p = load_platform(args.platform.as_deref())?.platform;
        if let Some(rate) = args.rate {
            // R and Q per sample and the filters depend on the rate: use the one asked for.
            p.sample_rate_hz = rate;
        }
        Some(p)
    } else {
        None
    };
    let fs = match (args.rate, &platform) {
        (Some(r), _) => r,
        (None, Some(p)) => p.sample_rate_hz,
        (None, None) => unreachable!("a platform is loaded when no rate is given"),
    };
    if !(fs.is_finite() && fs > 0.0) {
        return Err(UsageError(format!("--rate must be a positive number of Hz, got {fs}")).into());
    }
    let freqs = frequencies(args, fs)?;
    let axis: Axis = args.axis.into();

    let noise = if needs_noise {
        Some(kalman_noise(args, platform.as_ref(), axis, fs)?)
    } else {
        None
    };
    let bias_q_per_step = bias_q_per_step(args, platform.as_ref(), fs)?;

    let filters: Vec<ResponseFilter> = args
        .filter
        .iter()
        .zip(&parsed)
        .filter(|(_, p)| !matches!(p, Parsed::Model(_) | Parsed::Smoother(_)))
        .map(|(spec, p)| {
            let (r, q, reading, source) =
                noise
                    .clone()
                    .unwrap_or((0.0, 0.0, Reading::Physical, String::new()));
            let parameters = match *p {
                Parsed::Raw => RateFilterSpec::Raw,
                Parsed::Butterworth(order, cutoff_hz) => {
                    RateFilterSpec::Butterworth { order, cutoff_hz }
                }
                Parsed::Pt1(cutoff_hz) => RateFilterSpec::Pt1 { cutoff_hz },
                Parsed::Kalman => RateFilterSpec::Kalman {
                    r,
                    q,
                    reading,
                    gate: None,
                },
                Parsed::BiasAware => RateFilterSpec::BiasAware {
                    r,
                    q,
                    bias_q_per_step,
                    gate: None,
                },
                Parsed::Model(_) | Parsed::Smoother(_) => RateFilterSpec::Raw,
            };
            ResponseFilter {
                spec: spec.clone(),
                parameters,
                noise_source: Some(source),
            }
        })
        .collect();
    let sensors = sensors(args, platform.as_ref(), axis);
    let name = platform
        .as_ref()
        .filter(|_| needs_noise || args.total)
        .map(|p| p.name.clone());
    let mut result = filter_response::responses(&filters, fs, &freqs, sensors.as_ref(), name)
        .map_err(|e| UsageError(format!("--filter {e}")))?;
    if needs_models {
        // The model filters in the order given, among the others.
        let p = platform.as_ref().expect("loaded for the model filters");
        let mut others = std::mem::take(&mut result.filters).into_iter();
        for (spec, parsed) in args.filter.iter().zip(&parsed) {
            let model = match *parsed {
                Parsed::Model(objective) => model_filter(p, axis, spec, objective, None)?,
                Parsed::Smoother(lag_ms) => {
                    model_filter(p, axis, spec, Objective::Rate, Some(lag_ms))?
                }
                _ => {
                    result.filters.extend(others.next());
                    continue;
                }
            };
            result
                .filters
                .push(filter_response::model_response(&model, &freqs));
        }
        result.platform = Some(p.name.clone());
    }
    Ok(result)
}

/// The model filter (or, with a lag, its smoother) of `axis` on `platform`, as `response`
/// evaluates it.
fn model_filter(
    platform: &Platform,
    axis: Axis,
    spec: &str,
    objective: Objective,
    lag_ms: Option<f64>,
) -> anyhow::Result<ModelResponseFilter> {
    let design = |e: gyroaid_analysis::optimal::OptimalError| {
        UsageError(format!(
            "--filter {spec:?} on platform `{}`, axis {axis}: {e}",
            platform.name
        ))
    };
    let f = ModelFilter::for_platform(platform, axis, objective, None, true).map_err(design)?;
    let (mut settings, crossover_hz) = log_filter::model_settings(&f);
    let (label, estimator) = match lag_ms {
        None => (log_filter::model_label(&f), f.estimator()),
        Some(lag_ms) => {
            let fs = platform.sample_rate_hz;
            let lag_samples = (lag_ms * 1e-3 * fs).round() as usize;
            let s = FixedLagSmoother::new(&f, lag_samples).map_err(design)?;
            settings.lag_ms = Some(lag_samples as f64 / fs * 1e3);
            settings.lag_samples = Some(lag_samples);
            settings.model_rate_std_deg_s = Some(s.model_rate_std_rad_s() * DEG_PER_RAD);
            settings.spec = format!("smoother:{}", lag_samples as f64 / fs * 1e3);
            let label = format!(
                "fixed-lag smoother of the {}-state model, lag {} samples",
                f.states(),
                lag_samples
            );
            (label.clone(), Estimator::smoother(label, Arc::new(s), fs))
        }
    };
    Ok(ModelResponseFilter {
        spec: spec.to_string(),
        label,
        estimator,
        sensors: f.sensors.clone(),
        settings,
        crossover_hz,
    })
}

/// `R` and `Q` (SI) of the Kalman filters, their reading and where they came from, in the
/// words of the command line: the first of `--r-deg2-s2`/`--q-deg2-s4`, `--paper-literal`,
/// and the platform's `[filter]` noise source on `axis` at `fs`.
fn kalman_noise(
    args: &Args,
    platform: Option<&Platform>,
    axis: Axis,
    fs: f64,
) -> anyhow::Result<(f64, f64, Reading, String)> {
    Ok(
        if let (Some(r), Some(q)) = (args.r_deg2_s2, args.q_deg2_s4) {
            if !(r.is_finite() && r > 0.0 && q.is_finite() && q > 0.0) {
                return Err(UsageError(format!(
                    "--r-deg2-s2 and --q-deg2-s4 must be positive, got {r} and {q}"
                ))
                .into());
            }
            (
                r * RAD_PER_DEG * RAD_PER_DEG,
                q * RAD_PER_DEG * RAD_PER_DEG,
                Reading::Physical,
                format!("--r-deg2-s2 {r} --q-deg2-s4 {q}"),
            )
        } else if args.paper_literal {
            (
                NoiseSource::PAPER_R,
                NoiseSource::PAPER_Q,
                Reading::PaperLiteral,
                "the paper's printed R = 35, Q = 0.3 per step (Γ = 1)".to_string(),
            )
        } else {
            let p = platform.expect("loaded when noise is needed");
            let spec = rate_filter::spec_noise(p)
                .map_err(|e| UsageError(format!("platform `{}`: {e}", p.name)))?;
            let n = spec.iter().find(|n| n.axis == axis).ok_or_else(|| {
                UsageError(format!(
                    "platform `{}` has no {axis} axis (choose --axis)",
                    p.name
                ))
            })?;
            match p.filter.noise {
                NoiseSource::Explicit {
                    r_rad2_s2,
                    q_rad2_s4,
                } => (
                    r_rad2_s2,
                    q_rad2_s4,
                    Reading::Physical,
                    format!("platform `{}`, [filter] r and q", p.name),
                ),
                NoiseSource::PaperLiteral => (
                    NoiseSource::PAPER_R,
                    NoiseSource::PAPER_Q,
                    Reading::PaperLiteral,
                    format!("platform `{}`, paper-literal R and Q", p.name),
                ),
                NoiseSource::Specs => (
                    n.r_rad2_s2,
                    n.q_rad2_s4,
                    Reading::Physical,
                    format!(
                        "platform `{}` specifications ({axis} axis) at {fs} Hz",
                        p.name
                    ),
                ),
            }
        },
    )
}

/// The bias-aware filter's bias random walk per step, (rad/s²)²: `--bias-rw-deg-s2-rt-s`, else
/// the platform's.
fn bias_q_per_step(args: &Args, platform: Option<&Platform>, fs: f64) -> anyhow::Result<f64> {
    let sigma = match (args.bias_rw_deg_s2_rt_s, platform) {
        (Some(s), _) => s * RAD_PER_DEG,
        (None, Some(p)) => p.filter.bias_random_walk_rad_s2_rt_s,
        (None, None) => {
            load_platform(args.platform.as_deref())?
                .platform
                .filter
                .bias_random_walk_rad_s2_rt_s
        }
    };
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(UsageError(format!(
            "--bias-rw-deg-s2-rt-s must be positive, got {}",
            sigma * DEG_PER_RAD
        ))
        .into());
    }
    Ok(sigma * sigma / fs)
}

/// With `--total`, the platform's gyro on `axis` and its first accelerometer as the sensors
/// between the true rate and the filters.
fn sensors(args: &Args, platform: Option<&Platform>, axis: Axis) -> Option<SensorModels> {
    if args.total {
        let p = platform.expect("loaded for --total");
        Some(SensorModels {
            gyro: p
                .gyro_on(axis)
                .map(|g| g.response)
                .unwrap_or(SensorResponse::Ideal),
            accelerometer: p
                .accelerometers
                .first()
                .map(|a| a.response)
                .unwrap_or(SensorResponse::Ideal),
        })
    } else {
        None
    }
}
