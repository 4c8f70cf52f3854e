//! Library side of the `gyroaid` command. `main.rs` is a thin shell over [`main_entry`]: it
//! parses the flags, calls [`run`], prints the error chain once and maps it to an exit code
//! ([`io::exit`]).
//!
//! - [`cli`]: what was typed (clap);
//! - [`commands`]: one leaf per subcommand: validate the flags, read, call the analysis,
//!   export;
//! - [`io`]: everything read and written (logs, platform files, output transactions);
//! - [`export`]: the exporters, one per format (terminal text, CSV, TOML, HTML; JSON is the
//!   serialized result);
//! - [`report`]: the HTML report and its SVG figures.

pub mod cli;
pub mod commands;
pub mod export;
pub mod fleet;
pub mod io;
pub mod report;

use std::io::Write as _;

use clap::Parser;

use cli::{Cli, Command};
use commands::Context;

/// Runs one parsed command line.
pub fn run(cli: Cli, command_line: Vec<String>) -> anyhow::Result<()> {
    let ctx = Context {
        json: cli.json,
        quiet: cli.quiet,
        command_line,
        fleet: None,
    };
    run_in(&cli, &ctx)
}

/// Runs one parsed command line in `ctx` (the one log of a run over several, for
/// [`fleet::summarize`]).
pub fn run_in(cli: &Cli, ctx: &Context) -> anyhow::Result<()> {
    match &cli.command {
        Command::Reproduce(args) => commands::reproduce::run(args, ctx),
        Command::Calibrate(args) => commands::calibrate::run(args, ctx),
        Command::ArrayEval(args) => commands::array_eval::run(args, ctx),
        Command::Platform(args) => commands::platform::run(args, ctx),
        Command::Stabilize(args) => commands::stabilize::run(args, ctx),
        Command::Simulate(args) => commands::simulate::run(args, ctx),
        Command::Filter(args) => commands::filter::run(args, ctx),
        Command::Tune(args) => commands::tune::run(args, ctx),
        Command::Noise(args) => commands::noise::run(args, ctx),
        Command::Response(args) => commands::response::run(args, ctx),
        Command::Delay(args) => commands::delay::run(args, ctx),
        Command::Identify(args) => commands::identify::run(args, ctx),
    }
}

/// Parses `std::env::args`, runs, reports an error once on standard error, and returns the
/// process exit code.
pub fn main_entry() -> i32 {
    io::cleanup::install_signal_handler();
    let args: Vec<String> = std::env::args().collect();
    let cli = match Cli::try_parse_from(&args) {
        Ok(cli) => cli,
        Err(e) => {
            // clap prints help and version to stdout (exit 0) and usage errors to stderr (2).
            let _ = e.print();
            return e.exit_code();
        }
    };
    match run(cli, args) {
        Ok(()) => io::exit::SUCCESS,
        // The reader of standard output went away (`| head -1`): quiet, as Unix tools are.
        Err(e) if io::output::is_broken_pipe(&e) => io::exit::BROKEN_PIPE,
        Err(e) => {
            // A closed standard error is no reason to panic.
            let _ = writeln!(std::io::stderr(), "{}", io::exit::message(&e));
            io::exit::exit_code(&e)
        }
    }
}
