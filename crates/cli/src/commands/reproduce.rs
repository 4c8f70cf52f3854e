//! `gyroaid reproduce`: the paper's experiments on the default platform, end to end.
//!
//! Writes into `--out` (default `gyroaid-out/reproduce`), as one transaction (a failed run
//! leaves nothing behind): `results.json` (the whole result model), `stabilize.json` (the
//! stabilization loop of paper Fig. 10, as `gyroaid stabilize` computes it, with the model
//! filters), `optimal.json` (every filter against the causal optimum and the ±20 % bandwidth
//! robustness, [`compare_to_optimum`]), the CSV behind
//! every figure, and `report.html`. Prints the comparison table beside the paper's numbers.

use std::path::PathBuf;

use anyhow::Context as _;
use gyroaid_analysis::optimal::comparison::compare_to_optimum;
use gyroaid_analysis::reproduce::{self, ReproduceConfig};
use gyroaid_analysis::stabilize::{self, FilterCase, StabilizeConfig};

use super::Context;
use crate::export::{csv, html, text};
use crate::io::exit::UsageError;
use crate::io::output::Outputs;
use crate::io::platform::load_platform;

/// Flags of `gyroaid reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "gyroaid-out/reproduce")]
    pub out: PathBuf,
    /// A platform file instead of the built-in default platform (see `gyroaid platform`).
    #[arg(long)]
    pub platform: Option<PathBuf>,
    /// Seed of the simulations.
    #[arg(long, default_value_t = 2011)]
    pub seed: u64,
    /// Length of the zero-position record, s.
    #[arg(long, default_value_t = 60.0)]
    pub duration: f64,
}

/// Runs the reproduction and writes its outputs: validate → [`reproduce::reproduce`] and
/// [`stabilize::compare`] → export.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    // Validated here, so a bad platform file fails before any work.
    let loaded = load_platform(args.platform.as_deref())?;
    if !(args.duration.is_finite() && args.duration >= 5.0) {
        return Err(UsageError(format!(
            "--duration must be at least 5 s, got {}",
            args.duration
        ))
        .into());
    }
    let config = ReproduceConfig {
        seed: args.seed,
        zero_position_s: args.duration,
        ..ReproduceConfig::default()
    };
    let progress = ctx.progress();
    let result = reproduce::reproduce(&loaded.file, &config, progress.as_ref())
        .context("reproducing the paper")?;
    // The stabilization loop (paper Fig. 10) on the same platform.
    let mut stab_cfg = StabilizeConfig::paper_default();
    stab_cfg.platform = loaded.platform;
    stab_cfg.axes = stab_cfg.platform.axes.clone();
    stab_cfg.seed = args.seed;
    let stab = stabilize::compare(&stab_cfg, &FilterCase::fig10(), progress.as_ref())
        .context("running the stabilization loop")?;
    // Every filter against the optimum (issue 13), on the first axis.
    let axis = stab_cfg.platform.axes[0];
    let optimum = compare_to_optimum(&stab_cfg.platform, axis)
        .context("comparing the filters with the optimum")?;
    drop(progress);

    let mut files = Outputs::new();
    let out = files.folder(&args.out)?;
    out.write_json("results.json", &result)?;
    csv::reproduce(out, &result)?;
    out.write_json("stabilize.json", &stab)?;
    out.write_json("optimal.json", &optimum)?;
    let html = html::reproduce(&result, &stab, &optimum, &ctx.command_line).render();
    out.write_bytes("report.html", html.as_bytes())?;
    let written = ctx.finish(files, &result, || {
        format!(
            "{}{}",
            text::reproduce(&result, &args.out),
            text::optimum(&optimum, &stab)
        )
    })?;
    ctx.say(&format!(
        "wrote {} files into {}",
        written.len(),
        args.out.display()
    ));
    Ok(())
}
