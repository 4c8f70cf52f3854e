//! Many logs at once: `gyroaid noise logs/`, `gyroaid filter 'flights/*.ulg' --out out/`.
//!
//! A log command given several logs, a folder or a glob runs the same single-log code on each
//! log, in parallel (rayon, `--jobs N`), each into its own folder `<out>/<stem>/`, and writes
//! the summary beside them: `summary.csv`, `summary.json`, `summary.parquet` (feature
//! `columnar`; one row per log and column, read
//! from each log's result JSON, [`summary`]) and `summary.html` ([`report`]). A log that fails
//! is a row naming its error; the others go on. Everything is one output transaction, so a
//! run that fails as a whole (bad flags, every log failing, the summary not writable) leaves
//! nothing behind. Exit codes: 0 when every log succeeded, 4 when some failed
//! ([`crate::io::exit::SOME_LOGS_FAILED`]).
//!
//! A command opts in with two lines: the flags [`FleetArgs`] beside its `log`, and at the top
//! of its `run` a call to [`plan`] that, for several logs, hands [`Plan::run`] a closure
//! running the command on one log into one folder. The per-log runs get a
//! [`crate::commands::Context`] holding a [`slot::LogSlot`]: they stage their files and give
//! their result to the runner instead of committing and printing.
//!
//! The per-log function is also what a distributed engine maps over ([`summarize`], the
//! Python package's `gyroaid.summarize`, `docs/fleet.md`).

pub mod inputs;
pub mod report;
pub mod slot;
pub mod summary;

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use clap::Parser as _;
use gyroaid_analysis::progress::{NoProgress, Progress};
use rayon::prelude::*;

use crate::commands::Context;
use crate::io::exit::{INTERNAL, LogsFailed, SOME_LOGS_FAILED, UsageError, exit_code};
use crate::io::output::{Outputs, is_stdout};
use crate::io::progress::TerminalProgress;
use inputs::LogInput;
pub use summary::{Kind, Row, Summary};

/// The flags of a log command for several logs.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct FleetArgs {
    /// More logs, folders (their CSV, .gz, ULog and blackbox files) or quoted globs
    /// (`'flights/*.ulg'`): each is analysed on its own, in parallel, into `<out>/<stem>/`, and
    /// summary.csv, summary.json and summary.html compare them (docs/fleet.md).
    #[arg(value_name = "LOG")]
    pub more: Vec<String>,
    /// With several logs: how many run at once (default: the number of cores).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
}

/// The logs of a multi-log run.
#[derive(Debug)]
pub struct Plan {
    logs: Vec<LogInput>,
    jobs: usize,
}

/// Whether `log` and `args` name several logs (more than one argument, or a folder or glob):
/// then the logs, expanded; `None` for one log, run as before. A run that is itself one log
/// of a multi-log run is never split again.
pub fn plan(log: &str, args: &FleetArgs, ctx: &Context) -> Result<Option<Plan>, UsageError> {
    if ctx.fleet.is_some() || (args.more.is_empty() && !inputs::is_many(log)) {
        return Ok(None);
    }
    let jobs = match args.jobs {
        Some(0) => return Err(UsageError("--jobs must be at least 1".into())),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let mut all = vec![log.to_string()];
    all.extend(args.more.iter().cloned());
    let logs = inputs::with_stems(inputs::expand(&all)?);
    Ok(Some(Plan { logs, jobs }))
}

/// With several logs, the folder a single-file flag (`filter --out FILE.csv`, `tune --out
/// FILE.toml`) names instead: refused when it looks like a file name, so a typo does not
/// scatter folders named `x.csv`.
pub fn folder_flag<'a>(flag: &str, path: &'a Path, per_log: &str) -> Result<&'a Path, UsageError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let file_like = matches!(
        ext.as_deref(),
        Some("csv" | "gz" | "toml" | "json" | "html" | "tsv" | "txt")
    );
    if file_like || path.is_file() {
        return Err(UsageError(format!(
            "with several logs, {flag} names a folder (one subfolder per log, each with {per_log}, and the summary); got {}",
            path.display()
        )));
    }
    Ok(path)
}

/// With several logs, a flag that is optional for one log (`delay --out`, `tune --out`) is
/// needed: the summary and the per-log folders go there.
pub fn required<'a>(flag: &str, path: Option<&'a Path>) -> Result<&'a Path, UsageError> {
    path.ok_or_else(|| {
        UsageError(format!(
            "with several logs, give {flag} DIR: each log's results go into DIR/<stem>/ and the summary into DIR"
        ))
    })
}

/// A per-log file a flag names (`--report r.html`) inside the log's folder, keeping its
/// file name.
pub fn in_folder(dir: &Path, file: Option<&Path>) -> Option<PathBuf> {
    file.map(|f| dir.join(f.file_name().unwrap_or(f.as_os_str())))
}

/// How one log's run ended.
enum Outcome {
    Done(slot::Captured),
    Failed { code: i32, message: String },
}

impl Plan {
    /// The logs, in order.
    pub fn logs(&self) -> &[LogInput] {
        &self.logs
    }

    /// Runs `one(log, folder, ctx)` on every log, `self.jobs` at a time, then commits every
    /// log's files with the summary in `out`, prints the summary (`--json`: its JSON), and
    /// reports the failed logs (exit code 4).
    pub fn run(
        self,
        ctx: &Context,
        kind: Kind,
        out: &Path,
        one: impl Fn(&str, &Path, &Context) -> anyhow::Result<()> + Sync,
    ) -> anyhow::Result<()> {
        if is_stdout(out) {
            return Err(UsageError(
                "with several logs, --out names a folder (one subfolder per log and the summary), not standard output"
                    .into(),
            )
            .into());
        }
        let mut all = Outputs::new();
        // Made first, so that each log's folder inside is that log's alone to remove.
        all.folder(out)?;
        let progress: Box<dyn Progress> = if ctx.quiet {
            Box::new(NoProgress)
        } else {
            Box::new(TerminalProgress::new())
        };
        progress.start(self.logs.len() as u64, &format!("{} logs", self.logs.len()));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.jobs)
            .build()?;
        let outcomes: Vec<Outcome> = pool.install(|| {
            self.logs
                .par_iter()
                .map(|log| {
                    let outcome = run_one(ctx, log, &out.join(&log.stem), &one);
                    progress.advance(1);
                    outcome
                })
                .collect()
        });
        progress.finish();
        drop(progress);

        let mut summary = Summary::new(kind);
        let mut failures: Vec<(String, i32, String)> = Vec::new();
        for (log, outcome) in self.logs.iter().zip(outcomes) {
            let format = inputs::format_of(Path::new(&log.name));
            match outcome {
                Outcome::Done(captured) => {
                    let (Some(mut files), Some(result)) = (captured.files, captured.result) else {
                        unreachable!("run_one returns Done only with files and a result");
                    };
                    summary.add_log(log, format, &result, &captured.notes);
                    if !kind.writes_results_json() {
                        files
                            .folder(&out.join(&log.stem))?
                            .write_json("results.json", &result)?;
                    }
                    all.absorb(files);
                }
                Outcome::Failed { code, message } => {
                    summary.add_failure(log, format, &message);
                    failures.push((log.name.clone(), code, message));
                }
            }
        }
        let list = |failures: &[(String, i32, String)]| {
            let mut s: Vec<String> = failures
                .iter()
                .take(10)
                .map(|(name, _, m)| format!("{name}: {m}"))
                .collect();
            if failures.len() > 10 {
                s.push(format!("and {} more", failures.len() - 10));
            }
            s.join("; ")
        };
        if failures.len() == self.logs.len() {
            // `all` is dropped: the folder made for the run goes again.
            return Err(LogsFailed {
                code: failures[0].1,
                message: format!(
                    "all {} logs failed, nothing was written: {}",
                    failures.len(),
                    list(&failures)
                ),
            }
            .into());
        }
        let dir = all.folder(out)?;
        dir.write("summary.csv", |w| summary.write_csv(w))?;
        #[cfg(feature = "columnar")]
        dir.write_bytes(
            "summary.parquet",
            &summary
                .parquet()
                .map_err(|e| anyhow::anyhow!("could not encode summary.parquet: {e}"))?,
        )?;
        let json = summary.json();
        dir.write_json("summary.json", &json)?;
        let html = report::summary_report(&summary, &ctx.command_line).render();
        dir.write_bytes("summary.html", html.as_bytes())?;
        ctx.finish(all, &json, || summary.text())?;
        ctx.say(&format!(
            "{} logs: each log's results in {}/<stem>/, the summary in {}/summary.csv, {}summary.json, summary.html",
            self.logs.len(),
            out.display(),
            out.display(),
            if cfg!(feature = "columnar") {
                "summary.parquet, "
            } else {
                ""
            }
        ));
        if failures.is_empty() {
            Ok(())
        } else {
            Err(LogsFailed {
                code: SOME_LOGS_FAILED,
                message: format!(
                    "{} of {} logs failed (their rows in {} say why; the others' results were written): {}",
                    failures.len(),
                    self.logs.len(),
                    out.join("summary.csv").display(),
                    list(&failures)
                ),
            }
            .into())
        }
    }
}

/// One log's run in its own quiet context with a slot; a panic is that log's failure, not
/// the run's.
fn run_one(
    ctx: &Context,
    log: &LogInput,
    dir: &Path,
    one: &(impl Fn(&str, &Path, &Context) -> anyhow::Result<()> + Sync),
) -> Outcome {
    let slot = slot::LogSlot::default();
    let sub = Context {
        json: false,
        quiet: true,
        command_line: ctx.command_line.clone(),
        fleet: Some(slot.clone()),
    };
    let ran = std::panic::catch_unwind(AssertUnwindSafe(|| one(&log.name, dir, &sub)));
    let captured = slot.take();
    match ran {
        Ok(Ok(())) if captured.files.is_some() && captured.result.is_some() => {
            Outcome::Done(captured)
        }
        Ok(Ok(())) => Outcome::Failed {
            code: INTERNAL,
            message: "the command finished without a result (please report this)".into(),
        },
        Ok(Err(e)) => Outcome::Failed {
            code: exit_code(&e),
            message: format!("{e:#}"),
        },
        Err(panic) => Outcome::Failed {
            code: INTERNAL,
            message: format!(
                "internal error (please report it): {}",
                panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "a panic".into())
            ),
        },
    }
}

/// One log's summary rows, exactly as `gyroaid COMMAND LOG SETTINGS… --out DIR` writes them
/// into `DIR/summary.csv` for that log in a multi-log run, without writing any file: the
/// function a distributed engine maps over a bucket of logs (`docs/fleet.md`).
///
/// `command` is `noise`, `filter`, `delay` or `tune`; `settings` are that command's flags
/// (`--columns`, `gyro_x`, …; no `--out`). Bad flags are an error; a log that cannot be
/// analysed is its failed row, as in the summary.
pub fn summarize(command: &str, log: &str, settings: &[String]) -> anyhow::Result<Vec<Row>> {
    let kind = Kind::from_command(command).ok_or_else(|| {
        UsageError(format!(
            "summarize runs noise, filter, delay or tune, not {command:?}"
        ))
    })?;
    if settings
        .iter()
        .any(|s| s == "--out" || s.starts_with("--out="))
    {
        return Err(UsageError("summarize writes no files: leave out --out".into()).into());
    }
    // The files are staged in a folder of their own and removed with it.
    static RUN: AtomicU64 = AtomicU64::new(0);
    let tmp = std::env::temp_dir().join(format!(
        "gyroaid-summarize-{}-{}",
        std::process::id(),
        RUN.fetch_add(1, Ordering::Relaxed)
    ));
    let out = match kind {
        Kind::Noise | Kind::Delay => tmp.clone(),
        Kind::Filter => tmp.join("filtered.csv"),
        Kind::Tune => tmp.join("filter.toml"),
    };
    let mut argv: Vec<String> = vec!["gyroaid".into(), command.into(), log.into()];
    argv.extend(settings.iter().cloned());
    argv.push("--out".into());
    argv.push(out.display().to_string());
    let cli = crate::cli::Cli::try_parse_from(&argv)?;
    let input = LogInput {
        name: log.to_string(),
        stem: String::new(),
    };
    let format = inputs::format_of(Path::new(log));
    let slot = slot::LogSlot::default();
    let ctx = Context {
        json: false,
        quiet: true,
        command_line: argv,
        fleet: Some(slot.clone()),
    };
    let ran = crate::run_in(&cli, &ctx);
    let captured = slot.take();
    let mut summary = Summary::new(kind);
    match (ran, captured.result) {
        (Ok(()), Some(result)) => summary.add_log(&input, format, &result, &captured.notes),
        (Ok(()), None) => {
            summary.add_failure(&input, format, "the command finished without a result")
        }
        (Err(e), _) => summary.add_failure(&input, format, &format!("{e:#}")),
    }
    drop(captured.files);
    let _ = std::fs::remove_dir(&tmp);
    Ok(summary.rows)
}
