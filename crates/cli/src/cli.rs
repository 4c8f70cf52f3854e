//! What was typed: the command-line grammar (clap derive). Each subcommand's flags live with
//! the command in [`crate::commands`]; validation into a working configuration happens there.

use clap::{Parser, Subcommand};

use crate::commands;

/// gyroaid: rate sensors of stabilized platforms, and the accelerometer-aided Kalman filter of
/// Lin et al. (2011).
#[derive(Debug, Parser)]
#[command(
    name = "gyroaid",
    version,
    about = "Filter, characterize and simulate the rate gyros of stabilized platforms",
    long_about = "gyroaid fuses a gyro's angular rate with the angular acceleration measured by pairs of \
linear accelerometers in a Kalman filter (Lin et al., 2011): gyro noise falls about fourfold with almost no \
phase lag, where a Butterworth low-pass trades lag for noise. It reproduces the paper on a simulated platform, \
filters and characterizes real logs (PSD, Allan deviation, IEEE-952 terms), measures delays, and writes \
reports.\n\nStart with `gyroaid reproduce`. Units: files and flags use degrees (deg/s) and the units named \
in CSV headers (`gyro_x[deg/s]`); everything inside is SI.",
    after_help = "Exit codes: 0 success, 1 internal failure, 2 bad usage or bad input, 3 an output could not be written, 4 some logs of a multi-log run failed (the summary names them).\nDocumentation: docs/cli.md"
)]
pub struct Cli {
    /// Print results as JSON on standard output (keys carry their units).
    #[arg(long, global = true)]
    pub json: bool,
    /// Quiet: only errors on standard error, and on standard output only what was asked for
    /// (--json, the data of --out -): no tables, summaries or progress bars.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Reproduce the paper's experiments on the default (or a given) platform.
    Reproduce(commands::reproduce::Args),
    /// Calibrate accelerometer biases and scale factors (and gyro biases) from still orientations.
    Calibrate(commands::calibrate::Args),
    /// Leave-one-out evaluation of the filters on a gyro array (reference: mean of the other gyros).
    ArrayEval(commands::array_eval::Args),
    /// Print the built-in default platform as a commented TOML file to start from.
    Platform(commands::platform::Args),
    /// Stabilization accuracy (line-of-sight jitter, margins) with each gyro filter (paper Fig. 10).
    Stabilize(commands::stabilize::Args),
    /// Simulate a platform through a motion and write the log (CSV, docs/design.md §4 columns).
    Simulate(commands::simulate::Args),
    /// Filter a log: Kalman (gyro + accelerometer array), bias-aware Kalman, Butterworth or PT1.
    Filter(commands::filter::Args),
    /// Measure the Kalman filter's R and Q from a static log; print a [filter] table.
    Tune(commands::tune::Args),
    /// PSD, noise levels, Allan deviation and IEEE-952 terms of rate columns of a log.
    Noise(commands::noise::Args),
    /// Gain, phase, phase delay and group delay of a filter at given frequencies; Bode plot.
    Response(commands::response::Args),
    /// Delay and gain of one column behind another, measured from the data.
    Delay(commands::delay::Args),
    /// The gyro's and the accelerometer channel's bandwidths from a log with a known true rate.
    Identify(commands::identify::Args),
}
