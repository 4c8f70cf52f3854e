//! `gyroaid identify`: the sensors' bandwidths from a log with a known excitation.
//!
//! The model filter (`--filter optimal`) carries the gyro's and the accelerometer channel's
//! bandwidths; a data sheet's numbers are often nominal. With the true rate in the log (a rate
//! table's encoder, a reference gyro, the `rate_true_<axis>` column of `gyroaid simulate`), the
//! response of each channel to it is measured (H1 estimate, Welch averages) and a first- or
//! second-order bandwidth fitted over the coherent bins
//! ([`gyroaid_analysis::optimal::identify::estimate_bandwidth`]). The gyro is the platform's
//! gyro of the axis; the accelerometer channel is the angular acceleration the accelerometer
//! array gives about the axis. Printed: bandwidth (Hz), damping, DC gain, the bins used and
//! the fit's residual, and the platform-file lines to paste. Without a known excitation the
//! bandwidths cannot be told from the motion, and the command says so.

use std::fmt::Write as _;
use std::path::PathBuf;

use gyroaid_analysis::optimal::OptimalError;
use gyroaid_analysis::optimal::identify::{BandwidthFit, Channel, ModelOrder, estimate_bandwidth};
use gyroaid_analysis::rate_filter::angular_acceleration;
use gyroaid_core::Axis;
use gyroaid_logs::csv::{ColumnRequest, Quantity};
use serde::Serialize;

use super::Context;
use crate::io::Input;
use crate::io::exit::UsageError;
use crate::io::log::{
    PlatformLogArgs, accel_requests, gyro_requests, read_platform_log_with_group,
};
use crate::io::output::Outputs;
use crate::io::platform::{load_platform, platform_at_rate};

/// The order of the fitted bandwidth model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Order {
    /// `g/(1 + jf/f_c)`.
    First,
    /// `g ω_n²/(s² + 2ζω_n s + ω_n²)`, damping fitted too.
    Second,
}

impl Order {
    fn model(self) -> ModelOrder {
        match self {
            Order::First => ModelOrder::First,
            Order::Second => ModelOrder::Second,
        }
    }
}

/// Flags of `gyroaid identify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log with a known excitation (CSV, `.gz`, ULog, blackbox; `-` for standard input).
    pub log: String,
    /// The column of the true rate (e.g. `rate_true_x` of `gyroaid simulate`, a rate table's
    /// rate); deg/s when the header names no unit. Without it the bandwidths cannot be measured
    /// (the command says why).
    #[arg(long, value_name = "COLUMN")]
    pub true_rate: Option<String>,
    /// The axis the true rate is about.
    #[arg(long, default_value = "x", value_name = "AXIS")]
    pub axis: String,
    /// The platform file naming the log's columns; default: the built-in platform.
    #[arg(long, value_name = "FILE")]
    pub platform: Option<PathBuf>,
    /// The gyro's model: first or second order.
    #[arg(long, value_enum, default_value_t = Order::First, value_name = "ORDER")]
    pub gyro_order: Order,
    /// The accelerometer channel's model: first or second order.
    #[arg(long, value_enum, default_value_t = Order::First, value_name = "ORDER")]
    pub accel_order: Order,
    /// Also write the platform-file lines to this file (atomically).
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
    /// How the log is read.
    #[command(flatten)]
    pub read: PlatformLogArgs,
}

/// One fitted channel, as printed and as JSON.
#[derive(Debug, Clone, Serialize)]
pub struct ChannelFit {
    /// `gyro` or `angular-acceleration`.
    pub channel: Channel,
    /// The columns it came from.
    pub columns: Vec<String>,
    /// `first-order` or `second-order`.
    pub response: &'static str,
    /// −3 dB bandwidth, Hz.
    pub bandwidth_hz: f64,
    /// Damping ratio (second order).
    pub damping: Option<f64>,
    /// The platform file's bandwidth, Hz (absent: an ideal sampler).
    pub platform_bandwidth_hz: Option<f64>,
    /// DC gain (1 + scale-factor error).
    pub gain: f64,
    /// Frequency bins with coherence ≥ 0.9 the fit used.
    pub coherent_bins: usize,
    /// The band of those bins, Hz.
    pub band_hz: [f64; 2],
    /// RMS of `|H − model|` over the bins, relative to the gain (1 = 100 %).
    pub residual_rms: f64,
}

/// The result of `identify`.
#[derive(Debug, Clone, Serialize)]
pub struct IdentifyResult {
    /// The log.
    pub source: String,
    /// The axis.
    pub axis: Axis,
    /// Sample rate of the log, Hz.
    pub sample_rate_hz: f64,
    /// The true-rate column.
    pub true_rate: String,
    /// The gyro, then the accelerometer channel when the log has the accelerometers.
    pub fits: Vec<ChannelFit>,
    /// The platform-file lines to paste.
    pub platform_lines: String,
    /// What the reading found.
    pub notes: Vec<String>,
}

fn order_name(fit: &BandwidthFit) -> &'static str {
    if fit.response.damping.is_some() {
        "second-order"
    } else {
        "first-order"
    }
}

fn channel_fit(
    channel: Channel,
    columns: Vec<String>,
    fit: BandwidthFit,
    platform_bandwidth_hz: Option<f64>,
) -> ChannelFit {
    ChannelFit {
        channel,
        columns,
        response: order_name(&fit),
        bandwidth_hz: fit.response.bandwidth_hz,
        damping: fit.response.damping,
        platform_bandwidth_hz,
        gain: fit.gain,
        coherent_bins: fit.bins,
        band_hz: fit.band_hz,
        residual_rms: fit.residual_rms,
    }
}

/// The lines of a `[[gyro]]` or `[[accelerometer]]` table that state a fit.
fn lines(fit: &ChannelFit) -> String {
    let mut s = format!(
        "bandwidth_hz = {:.4}\nresponse = \"{}\"\n",
        fit.bandwidth_hz, fit.response
    );
    if let Some(z) = fit.damping {
        let _ = writeln!(s, "damping = {z:.4}");
    }
    s
}

/// Runs `identify`: read the log (gyros, accelerometers, the true rate) → fit each channel →
/// print the fits and the platform-file lines.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let axis = Axis::ALL
        .into_iter()
        .find(|a| a.name() == args.axis.to_ascii_lowercase())
        .ok_or_else(|| UsageError(format!("--axis must be x, y or z, found {:?}", args.axis)))?;
    let Some(true_rate) = &args.true_rate else {
        // The analysis states why; nothing is read.
        let why = match estimate_bandwidth(Channel::Gyro, &[], None, 1.0, ModelOrder::First) {
            Err(OptimalError::OutOfRange { allowed, .. }) => allowed,
            other => format!("{other:?}"),
        };
        return Err(UsageError(format!(
            "identify needs --true-rate COLUMN, the log's known excitation (a rate table's rate, a reference gyro, rate_true_<axis> of `gyroaid simulate`): it cannot proceed without {why}"
        ))
        .into());
    };
    let platform = load_platform(args.platform.as_deref())?.platform;
    let gyros = gyro_requests(&platform)?;
    let Some(gyro_index) = gyros.iter().position(|(a, _)| *a == axis) else {
        return Err(UsageError(format!("the platform has no gyro on the {axis} axis")).into());
    };
    let truth = ColumnRequest::parse(true_rate, Quantity::AngularRate)?;
    let mut required: Vec<_> = gyros.iter().map(|(_, r)| r.clone()).collect();
    required.push(truth.clone());
    let accels = accel_requests(&platform)?;
    let input = Input::from_arg(&args.log);
    let progress = ctx.progress();
    let (table, with_accels) = read_platform_log_with_group(
        &input,
        &required,
        &accels,
        &platform,
        &args.read,
        progress.as_ref(),
    )?;
    drop(progress);
    let fs = table.sample_rate_hz;
    let (platform, rate_note) = platform_at_rate(&platform, fs);
    let mut notes: Vec<String> = rate_note.into_iter().collect();
    let column = |r: &ColumnRequest| table.values(&r.name).unwrap_or(&[]);
    let x = column(&truth);
    let fit_error =
        |what: &str, e: OptimalError| UsageError(format!("{}: {what}: {e}", table.source));
    let gyro_req = &gyros[gyro_index].1;
    let g = estimate_bandwidth(
        Channel::Gyro,
        column(gyro_req),
        Some(x),
        fs,
        args.gyro_order.model(),
    )
    .map_err(|e| fit_error(&format!("the gyro {}", gyro_req.spec), e))?;
    let gyro_spec = platform
        .gyro_on(axis)
        .and_then(|s| s.response.bandwidth_hz());
    let mut fits = vec![channel_fit(
        Channel::Gyro,
        vec![gyro_req.spec.clone()],
        g,
        gyro_spec,
    )];
    if with_accels && !accels.is_empty() {
        let accel_cols: Vec<&[f64]> = accels.iter().map(column).collect();
        let gyro_cols: Vec<(Axis, &[f64])> = gyros.iter().map(|(a, r)| (*a, column(r))).collect();
        let alpha = angular_acceleration(&platform, &accel_cols, &gyro_cols)
            .map_err(|e| UsageError(format!("{}: {e}", table.source)))?;
        if let Some((_, alpha)) = alpha.iter().find(|(a, _)| *a == axis) {
            let a = estimate_bandwidth(
                Channel::AngularAcceleration,
                alpha,
                Some(x),
                fs,
                args.accel_order.model(),
            )
            .map_err(|e| fit_error("the accelerometer channel", e))?;
            let spec = platform
                .accelerometers
                .first()
                .and_then(|a| a.response.bandwidth_hz());
            fits.push(channel_fit(
                Channel::AngularAcceleration,
                accels.iter().map(|r| r.spec.clone()).collect(),
                a,
                spec,
            ));
        }
    } else {
        notes.push(
            "the log has no accelerometer columns (or not all of the platform's): only the gyro is identified"
                .into(),
        );
    }
    let mut platform_lines = format!("# [[gyro]] axis = \"{axis}\" ({})\n", fits[0].columns[0]);
    platform_lines.push_str(&lines(&fits[0]));
    if let Some(a) = fits.get(1) {
        platform_lines.push_str(
            "# every [[accelerometer]] of the array (the channel's bandwidth; one common value)\n",
        );
        platform_lines.push_str(&lines(a));
    }
    let result = IdentifyResult {
        source: table.source.clone(),
        axis,
        sample_rate_hz: fs,
        true_rate: truth.spec.clone(),
        fits,
        platform_lines,
        notes,
    };
    let mut files = Outputs::new();
    if let Some(out) = &args.out {
        files.write_bytes(out, result.platform_lines.as_bytes())?;
    }
    ctx.finish(files, &result, || text(&result))?;
    if let Some(out) = &args.out {
        ctx.say(&format!(
            "wrote the platform-file lines to {}",
            out.display()
        ));
    }
    Ok(())
}

fn text(r: &IdentifyResult) -> String {
    let mut s = format!(
        "{}: bandwidths about the {} axis against {} ({} Hz)\n\n",
        r.source, r.axis, r.true_rate, r.sample_rate_hz
    );
    let _ = writeln!(
        s,
        "  {:<22} {:<13} {:>12} {:>8} {:>8} {:>9} {:>15} {:>9} {:>14}",
        "channel",
        "model",
        "bandwidth Hz",
        "damping",
        "DC gain",
        "coh. bins",
        "band Hz",
        "residual",
        "platform Hz"
    );
    for f in &r.fits {
        let name = match f.channel {
            Channel::Gyro => format!("gyro {}", f.columns[0]),
            Channel::AngularAcceleration => "accelerometer channel".into(),
        };
        let _ = writeln!(
            s,
            "  {:<22} {:<13} {:>12.2} {:>8} {:>8.4} {:>9} {:>15} {:>8.2}% {:>14}",
            name,
            f.response,
            f.bandwidth_hz,
            f.damping.map_or("—".into(), |z| format!("{z:.3}")),
            f.gain,
            f.coherent_bins,
            format!("{:.1}–{:.1}", f.band_hz[0], f.band_hz[1]),
            100.0 * f.residual_rms,
            f.platform_bandwidth_hz
                .map_or("ideal".into(), |b| format!("{b:.2}"))
        );
    }
    for n in &r.notes {
        let _ = writeln!(s, "\nnote: {n}");
    }
    let _ = write!(
        s,
        "\nPlatform-file lines (bandwidths fitted over the coherent bins, coherence ≥ 0.9):\n\n{}",
        r.platform_lines
    );
    s
}
