//! `gyroaid platform`: the built-in default platform as a commented TOML file.

use std::path::PathBuf;

use anyhow::Context as _;
use gyroaid_analysis::platform::default_platform_toml;

use super::Context;
use crate::io::atomic::write_bytes_atomic;

/// Flags of `gyroaid platform`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Write the file here instead of standard output (atomically).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// Prints or writes the default platform.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let text = default_platform_toml();
    match &args.out {
        Some(path) => {
            write_bytes_atomic(path, text.as_bytes())
                .with_context(|| format!("writing the platform file {}", path.display()))?;
            ctx.say(&format!("wrote {}", path.display()));
        }
        None => crate::io::output::print_text(&text)?,
    }
    Ok(())
}
