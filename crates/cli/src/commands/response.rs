//! `gyroaid response`: the analytic frequency response of rate filters — gain, phase, phase
//! delay and group delay at chosen frequencies — from the core's closed forms.
//!
//! For the Kalman filters both inputs are reported: the gyro path (gyro → output) and the
//! acceleration path (angular acceleration → output), the latter as its contribution to the
//! response to a rate sine, `jω·H_α(f)` with ideal accelerometers (so the two paths add up to
//! the total). `--total` adds the response of the output to the true rate through the
//! platform's sensor bandwidths: `G_g(f)·H_g(f) + G_a(f)·jω·H_α(f)` (`G` the first- or
//! second-order sensor models of the platform file).

use std::f64::consts::{PI, TAU};
use std::io::Write;
use std::path::PathBuf;

use gyroaid_analysis::platform::{NoiseSource, Platform, PlatformFile};
use gyroaid_analysis::rate_filter::{self, AxisFilter, RateFilterSpec, Reading};
use gyroaid_analysis::sim::dynamics::Response as SensorResponse;
use gyroaid_core::Axis;
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG};
use num_complex::Complex64;
use serde::Serialize;

use super::{Context, write_columns_csv};
use crate::io::atomic::{OutputDir, stage_bytes};
use crate::io::exit::UsageError;
use crate::report::{Axis as PlotAxis, Cell, Figure, Report, Series, Table as ReportTable};

/// Flags of `gyroaid response`.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("frequencies").required(true).args(["freqs", "sweep"])))]
pub struct Args {
    /// The filter, repeatable: `butterworth:ORDER:CUTOFF_HZ`, `pt1:CUTOFF_HZ`, `kalman`,
    /// `bias-aware`, `raw`.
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

/// The whole result: what `results.json` and `--json` hold.
#[derive(Debug, Clone, Serialize)]
pub struct ResponseResult {
    /// Sample rate of the filters, Hz.
    pub sample_rate_hz: f64,
    /// The platform used for R, Q and the sensors (name), if any filter needed one.
    pub platform: Option<String>,
    /// One entry per `--filter`.
    pub filters: Vec<FilterResponse>,
}

/// The responses of one filter.
#[derive(Debug, Clone, Serialize)]
pub struct FilterResponse {
    /// The spec as typed.
    pub spec: String,
    /// A label for tables and legends.
    pub label: String,
    /// The filter's parameters (SI).
    pub parameters: RateFilterSpec,
    /// Steady-state gain K of a Kalman filter (`[k_rate, k_bias]` for the bias-aware one).
    pub steady_gain: Option<[f64; 2]>,
    /// The Kalman filter's crossover `−ln(1 − K)·fs/(2π)`, Hz.
    pub crossover_hz: Option<f64>,
    /// Where R and Q came from.
    pub noise_source: Option<String>,
    /// gyro, acceleration (Kalman filters), total (with --total).
    pub paths: Vec<PathResponse>,
}

/// The response along one path.
#[derive(Debug, Clone, Serialize)]
pub struct PathResponse {
    /// `gyro`, `acceleration` or `total`.
    pub path: &'static str,
    /// What the path is, in words.
    pub description: String,
    /// One point per frequency.
    pub points: Vec<ResponsePoint>,
}

/// The response at one frequency.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ResponsePoint {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// |H| (unitless: output rate per input rate).
    pub gain: f64,
    /// 20·log10 |H|, dB.
    pub gain_db: f64,
    /// Continuous phase, deg (negative: the output lags).
    pub phase_deg: f64,
    /// Phase delay −φ/(2πf), ms.
    pub phase_delay_ms: f64,
    /// Group delay −dφ/dω, ms.
    pub group_delay_ms: f64,
    /// Acceleration path only: |H_α| of the literal acceleration → rate response, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accel_gain_s: Option<f64>,
}

impl ResponsePoint {
    fn new(freq_hz: f64, h: Complex64, phase_rad: f64, group_delay_s: f64) -> Self {
        let gain = h.norm();
        ResponsePoint {
            freq_hz,
            gain,
            gain_db: 20.0 * gain.log10(),
            phase_deg: phase_rad * DEG_PER_RAD,
            phase_delay_ms: -phase_rad / (TAU * freq_hz) * 1e3,
            group_delay_ms: group_delay_s * 1e3,
            accel_gain_s: None,
        }
    }
}

/// Runs `gyroaid response`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let result = compute(args)?;
    let mut out = match &args.out {
        Some(dir) => Some(OutputDir::begin(dir)?),
        None => None,
    };
    if let Some(out) = out.as_mut() {
        write_csv(out, &result)?;
        out.write_json("results.json", &result)?;
    }
    let report = args
        .report
        .as_ref()
        .map(|path| {
            let html = build_report(&result, &ctx.command_line).render();
            stage_bytes(path, html.as_bytes())
        })
        .transpose()?;
    if let Some(out) = out {
        out.commit()?;
    }
    if let Some(file) = report {
        file.commit()?;
    }
    if ctx.json {
        crate::io::json::print_json(&result)?;
    } else {
        print_table(&result)?;
    }
    Ok(())
}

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
}

fn parse_spec(spec: &str) -> Result<Parsed, UsageError> {
    let bad = |why: &str| {
        UsageError(format!(
            "--filter {spec:?}: {why}; expected butterworth:ORDER:CUTOFF_HZ, pt1:CUTOFF_HZ, kalman, bias-aware or raw"
        ))
    };
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    let number = |s: &str, what: &str| -> Result<f64, UsageError> {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| bad(&format!("{what} {s:?} is not a positive number")))
    };
    match parts[0].to_ascii_lowercase().as_str() {
        "raw" | "none" if parts.len() == 1 => Ok(Parsed::Raw),
        "kalman" if parts.len() == 1 => Ok(Parsed::Kalman),
        "bias-aware" | "bias_aware" if parts.len() == 1 => Ok(Parsed::BiasAware),
        "butterworth" | "bw" if parts.len() == 3 => {
            let order: usize = parts[1]
                .parse()
                .ok()
                .filter(|o| (1..=8).contains(o))
                .ok_or_else(|| bad(&format!("order {:?} must be an integer 1–8", parts[1])))?;
            Ok(Parsed::Butterworth(order, number(parts[2], "cutoff")?))
        }
        "pt1" if parts.len() == 2 => Ok(Parsed::Pt1(number(parts[1], "cutoff")?)),
        "butterworth" | "bw" => Err(bad("give the order and the cutoff")),
        "pt1" => Err(bad("give the cutoff")),
        _ => Err(bad("unknown filter")),
    }
}

/// The platform, when a filter or `--total` needs one.
fn load_platform(args: &Args) -> anyhow::Result<Platform> {
    Ok(match &args.platform {
        Some(path) => Platform::read(path)?,
        None => Platform::from_file(&PlatformFile::paper_default())?,
    })
}

fn compute(args: &Args) -> anyhow::Result<ResponseResult> {
    let parsed: Vec<Parsed> = args
        .filter
        .iter()
        .map(|s| parse_spec(s))
        .collect::<Result<_, _>>()?;
    let needs_noise = parsed
        .iter()
        .any(|p| matches!(p, Parsed::Kalman | Parsed::BiasAware));
    let explicit_noise = args.r_deg2_s2.is_some() || args.paper_literal;
    let needs_platform = args.total
        || args.platform.is_some()
        || (needs_noise && !explicit_noise)
        || args.rate.is_none();
    let platform = if needs_platform {
        let mut p = load_platform(args)?;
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

    // R and Q (SI) of the Kalman filters, with their source.
    let noise = if needs_noise {
        Some(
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
                let p = platform.as_ref().expect("loaded when noise is needed");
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
    } else {
        None
    };
    let bias_q_per_step = {
        let sigma = match (args.bias_rw_deg_s2_rt_s, &platform) {
            (Some(s), _) => s * RAD_PER_DEG,
            (None, Some(p)) => p.filter.bias_random_walk_rad_s2_rt_s,
            (None, None) => load_platform(args)?.filter.bias_random_walk_rad_s2_rt_s,
        };
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(UsageError(format!(
                "--bias-rw-deg-s2-rt-s must be positive, got {}",
                sigma * DEG_PER_RAD
            ))
            .into());
        }
        sigma * sigma / fs
    };

    let mut filters = Vec::new();
    for (spec, p) in args.filter.iter().zip(&parsed) {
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
        };
        let filter = parameters
            .build(fs)
            .map_err(|e| UsageError(format!("--filter {spec:?} at {fs} Hz: {e}")))?;
        let steady_gain = filter.steady_gain();
        let kalman = parameters.needs_acceleration();
        let mut paths = vec![PathResponse {
            path: "gyro",
            description: "gyro rate → output".into(),
            points: freqs
                .iter()
                .map(|&f| {
                    let r = filter.gyro_response(f);
                    ResponsePoint::new(f, r.h, r.phase_rad, r.group_delay_s)
                })
                .collect(),
        }];
        if kalman {
            paths.push(PathResponse {
                path: "acceleration",
                description: "angular acceleration → output, as its part of the response to a rate sine (× jω, ideal accelerometers)".into(),
                points: freqs
                    .iter()
                    .map(|&f| {
                        let r = filter
                            .accel_response(f)
                            .expect("a Kalman filter has an acceleration path");
                        let jw = Complex64::new(0.0, TAU * f);
                        let mut pt =
                            ResponsePoint::new(f, r.h * jw, r.phase_rad + PI / 2.0, r.group_delay_s);
                        pt.accel_gain_s = Some(r.gain);
                        pt
                    })
                    .collect(),
            });
        }
        if args.total {
            let p = platform.as_ref().expect("loaded for --total");
            let gyro = p
                .gyro_on(axis)
                .map(|g| g.response)
                .unwrap_or(SensorResponse::Ideal);
            let acc = p
                .accelerometers
                .first()
                .map(|a| a.response)
                .unwrap_or(SensorResponse::Ideal);
            paths.push(PathResponse {
                path: "total",
                description: format!(
                    "true rate → output through the platform's sensors (gyro {}, accelerometers {})",
                    describe(&gyro),
                    describe(&acc)
                ),
                points: freqs
                    .iter()
                    .map(|&f| {
                        let (h, phase) = total(&filter, kalman, &gyro, &acc, f);
                        let df = f * 1e-5;
                        let (_, lo) = total(&filter, kalman, &gyro, &acc, f - df);
                        let (_, hi) = total(&filter, kalman, &gyro, &acc, f + df);
                        let group_delay_s = -(hi - lo) / (TAU * 2.0 * df);
                        ResponsePoint::new(f, h, phase, group_delay_s)
                    })
                    .collect(),
            });
        }
        filters.push(FilterResponse {
            spec: spec.clone(),
            label: parameters.label(),
            parameters,
            steady_gain,
            crossover_hz: filter.crossover_hz(),
            noise_source: kalman.then_some(source),
            paths,
        });
    }
    Ok(ResponseResult {
        sample_rate_hz: fs,
        platform: platform
            .filter(|_| needs_noise || args.total)
            .map(|p| p.name),
        filters,
    })
}

fn describe(r: &SensorResponse) -> String {
    match *r {
        SensorResponse::Ideal => "ideal".into(),
        SensorResponse::FirstOrder { bandwidth_hz } => format!("first-order {bandwidth_hz} Hz"),
        SensorResponse::SecondOrder {
            bandwidth_hz,
            damping,
        } => format!("second-order {bandwidth_hz} Hz, ζ = {damping}"),
    }
}

/// A sensor's continuous-time bandwidth model at `f` and its continuous phase (rad): the
/// simulator's own model (`sim::dynamics::Response::complex_response`).
fn sensor(r: &SensorResponse, f: f64) -> (Complex64, f64) {
    r.complex_response(f)
}

/// The output's response to the true rate and its continuous phase: the gyro path's
/// continuous phase plus the principal argument of `1 + acceleration part / gyro part` (the
/// two parts are complementary, so that ratio never winds around zero).
fn total(
    filter: &AxisFilter,
    kalman: bool,
    gyro: &SensorResponse,
    acc: &SensorResponse,
    f: f64,
) -> (Complex64, f64) {
    let g = filter.gyro_response(f);
    let (gs, gs_phase) = sensor(gyro, f);
    let hg = g.h * gs;
    let phase_g = g.phase_rad + gs_phase;
    if !kalman {
        return (hg, phase_g);
    }
    let a = filter
        .accel_response(f)
        .expect("a Kalman filter has an acceleration path");
    let (as_, _) = sensor(acc, f);
    let ha = a.h * Complex64::new(0.0, TAU * f) * as_;
    let h = hg + ha;
    (h, phase_g + (h / hg).arg())
}

fn path_label(f: &FilterResponse, p: &PathResponse) -> String {
    match p.path {
        "gyro" if f.paths.len() == 1 => f.label.clone(),
        "gyro" => format!("{}: gyro path", f.label),
        "acceleration" => format!("{}: acceleration path (×jω)", f.label),
        _ => format!("{}: total from true rate", f.label),
    }
}

fn write_csv(out: &mut OutputDir, r: &ResponseResult) -> anyhow::Result<()> {
    out.write("response.csv", |w| {
        writeln!(
            w,
            "filter,path,frequency[Hz],gain,gain[dB],phase[deg],phase_delay[ms],group_delay[ms],accel_gain[s]"
        )?;
        let mut buf = ryu::Buffer::new();
        for f in &r.filters {
            for p in &f.paths {
                for pt in &p.points {
                    let mut line = format!("\"{}\",{}", f.spec.replace('"', "\"\""), p.path);
                    for v in [
                        pt.freq_hz,
                        pt.gain,
                        pt.gain_db,
                        pt.phase_deg,
                        pt.phase_delay_ms,
                        pt.group_delay_ms,
                        pt.accel_gain_s.unwrap_or(f64::NAN),
                    ] {
                        line.push(',');
                        line.push_str(crate::io::csv_out::format_f64(&mut buf, v));
                    }
                    writeln!(w, "{line}")?;
                }
            }
        }
        Ok(())
    })?;
    // Also a wide table of the frequencies and each path's gain and phase for plotting tools.
    let freqs: Vec<f64> = r.filters[0].paths[0]
        .points
        .iter()
        .map(|p| p.freq_hz)
        .collect();
    let mut headers = vec!["frequency[Hz]".to_string()];
    let mut owned = Vec::new();
    for (i, f) in r.filters.iter().enumerate() {
        for p in &f.paths {
            headers.push(format!("f{}_{}_gain[dB]", i + 1, p.path));
            owned.push(p.points.iter().map(|x| x.gain_db).collect::<Vec<f64>>());
            headers.push(format!("f{}_{}_phase[deg]", i + 1, p.path));
            owned.push(p.points.iter().map(|x| x.phase_deg).collect::<Vec<f64>>());
        }
    }
    let mut cols: Vec<&[f64]> = vec![&freqs];
    cols.extend(owned.iter().map(|v| v.as_slice()));
    write_columns_csv(out, "bode.csv", &headers, &cols)?;
    Ok(())
}

fn print_table(r: &ResponseResult) -> anyhow::Result<()> {
    let mut s = format!("Frequency response at {} Hz\n", r.sample_rate_hz);
    for f in &r.filters {
        s.push_str(&format!("\n{} (--filter {})", f.label, f.spec));
        if let Some(k) = f.steady_gain {
            s.push_str(&format!(
                "; steady-state gain K = {:.5}{}",
                k[0],
                f.crossover_hz
                    .map(|c| format!(", crossover −ln(1 − K)·fs/2π = {c:.2} Hz"))
                    .unwrap_or_default()
            ));
        }
        s.push('\n');
        if let Some(src) = &f.noise_source {
            s.push_str(&format!("  R, Q from {src}\n"));
        }
        for p in &f.paths {
            s.push_str(&format!("  {}: {}\n", p.path, p.description));
            s.push_str(&format!(
                "  {:>10} {:>10} {:>9} {:>10} {:>12} {:>12}\n",
                "f [Hz]", "gain", "gain [dB]", "phase [°]", "phase [ms]", "group [ms]"
            ));
            for pt in &p.points {
                s.push_str(&format!(
                    "  {:>10} {:>10.5} {:>9.3} {:>10.3} {:>12.4} {:>12.4}\n",
                    crate::report::format_sig(pt.freq_hz, 4),
                    pt.gain,
                    pt.gain_db,
                    pt.phase_deg,
                    pt.phase_delay_ms,
                    pt.group_delay_ms
                ));
            }
        }
    }
    s.push_str("\nphase = phase delay −φ/(2πf); group = group delay −dφ/dω; positive numbers are delays.\n");
    std::io::stdout().write_all(s.as_bytes())?;
    Ok(())
}

/// The report, from the result model only.
pub fn build_report(r: &ResponseResult, command_line: &[String]) -> Report {
    let mut report = Report::new("Filter frequency response");
    report.subtitle(format!("Analytic responses at {} Hz", r.sample_rate_hz));
    for f in &r.filters {
        if let Some(src) = &f.noise_source {
            report.condition(format!("R, Q of {}", f.label), src.clone());
        }
    }
    report.command_line(command_line.iter().cloned());
    let mut bode = Figure::bode("Bode plot");
    let mut delay = Figure::xy(
        "Phase delay",
        PlotAxis::frequency_hz_log(),
        PlotAxis::linear("Phase delay", "ms"),
    );
    let mut table = ReportTable::new("Response at each frequency");
    table
        .column("Filter and path", "")
        .column("Frequency", "Hz")
        .column("Gain", "")
        .column("Gain", "dB")
        .column("Phase", "°")
        .column("Phase delay", "ms")
        .column("Group delay", "ms");
    for f in &r.filters {
        for p in &f.paths {
            let label = path_label(f, p);
            let x: Vec<f64> = p.points.iter().map(|q| q.freq_hz).collect();
            let g: Vec<f64> = p.points.iter().map(|q| q.gain_db).collect();
            let ph: Vec<f64> = p.points.iter().map(|q| q.phase_deg).collect();
            let d: Vec<f64> = p.points.iter().map(|q| q.phase_delay_ms).collect();
            if x.len() > 12 {
                bode.bode_line(&label, &x, &g, &ph);
                delay.plot().line(&label, &x, &d);
            } else {
                bode.bode_series(
                    Series::line_points(&label, &x, &g),
                    Series::line_points("", &x, &ph),
                );
                delay.plot().line_points(&label, &x, &d);
            }
            if p.points.len() <= 40 {
                for q in &p.points {
                    table.row([
                        Cell::text(&label),
                        Cell::num(q.freq_hz, 4),
                        Cell::num(q.gain, 5),
                        Cell::fixed(q.gain_db, 3),
                        Cell::fixed(q.phase_deg, 3),
                        Cell::fixed(q.phase_delay_ms, 4),
                        Cell::fixed(q.group_delay_ms, 4),
                    ]);
                }
            }
        }
    }
    bode.caption("Gain and continuous phase. Acceleration paths are shown as their part of the response to a rate sine (× jω).");
    delay.caption(
        "Phase delay −φ/(2πf): the time by which a sine at that frequency comes out late.",
    );
    let s = report.section("Response");
    s.figure(bode);
    s.figure(delay);
    if !table.is_empty() {
        s.table(table);
    }
    report
}
