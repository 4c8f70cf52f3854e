//! The docs cannot drift from the program:
//!
//! - every module of every crate is named in `docs/architecture.md`;
//! - nothing in the repository points outside it (the team's notes, the shared folder);
//! - every `gyroaid …` / `cargo run … -- …` command line in a code block of the README and
//!   `docs/*.md` parses with the command's own clap definition, every flag of a usage synopsis
//!   or an inline `` `gyroaid …` `` span is a flag of that subcommand, and every inline
//!   `` `--flag` `` is a flag of some command;
//! - the examples run: the console sessions (`$ gyroaid …` followed by what it prints) are
//!   replayed in a temporary folder per page and their standard output compared with the page
//!   (snapbox: `...` on a line of its own stands for any lines, `[..]` for any text within a
//!   line); the other command lines run and must succeed. A block whose inputs are absent (the
//!   external datasets) is skipped with a notice; a block preceded by
//!   `<!-- docs-test: skip REASON -->` is checked but not run, and
//!   `<!-- docs-test: data PATH -->` puts the dataset file `PATH` into the page's folder first.
//!
//! Standard error (progress, "wrote …" notes) is not compared: the pages show what a command
//! prints on standard output.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use clap::{CommandFactory, Parser};
use gyroaid_testkit::cmd::gyroaid;
use gyroaid_testkit::data::{DATA_ENV, data_dir, skip};
use gyroaid_testkit::workspace_root;
use snapbox::IntoData;

/// The pages whose examples are checked: the README and every page of `docs/`.
fn pages() -> Vec<PathBuf> {
    let root = workspace_root();
    let mut v: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    v.sort();
    v.insert(0, root.join("README.md"));
    v
}

fn rel_name(path: &Path) -> String {
    path.strip_prefix(workspace_root())
        .unwrap_or(path)
        .display()
        .to_string()
}

// ------------------------------------------------------------------------------------------
// Every module named.

/// Module paths declared in a crate's `src` (`mod` items; test modules left out), with the
/// file that declares each.
fn modules(src: &Path) -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            // The module path of this file: lib.rs/main.rs the root, a/mod.rs `a`, a/b.rs `a::b`.
            let rel = path.strip_prefix(src).unwrap();
            let mut parts: Vec<String> = rel
                .with_extension("")
                .iter()
                .map(|c| c.to_string_lossy().into_owned())
                .collect();
            if matches!(
                parts.last().map(String::as_str),
                Some("mod" | "lib" | "main")
            ) {
                parts.pop();
            }
            let text = std::fs::read_to_string(&path).unwrap();
            let mut previous = "";
            for line in text.lines() {
                let t = line.trim();
                let item = t
                    .strip_prefix("pub(crate) ")
                    .or_else(|| t.strip_prefix("pub(super) "))
                    .or_else(|| t.strip_prefix("pub "))
                    .unwrap_or(t);
                if let Some(rest) = item.strip_prefix("mod ") {
                    let name: String = rest
                        .chars()
                        .take_while(|c| c.is_alphanumeric() || *c == '_')
                        .collect();
                    let is_test = name == "tests" || previous.starts_with("#[cfg(test)]");
                    if !name.is_empty() && !is_test {
                        let mut p = parts.clone();
                        p.push(name);
                        out.push((p.join("::"), path.clone()));
                    }
                }
                if !t.is_empty() {
                    previous = t;
                }
            }
        }
    }
    out.sort();
    out
}

/// The section of architecture.md about one crate: from its heading (naming `crates/<dir>`) to
/// the next heading of the same level.
fn crate_section<'a>(doc: &'a str, dir: &str) -> Option<&'a str> {
    let marker = format!("(`crates/{dir}`");
    let start = doc
        .match_indices("\n## ")
        .map(|(i, _)| i + 1)
        .find(|&i| doc[i..].lines().next().unwrap_or("").contains(&marker))?;
    let end = doc[start + 3..]
        .find("\n## ")
        .map_or(doc.len(), |i| start + 3 + i);
    Some(&doc[start..end])
}

#[test]
fn architecture_md_names_every_module_of_every_crate() {
    let root = workspace_root();
    let doc = std::fs::read_to_string(root.join("docs/architecture.md")).unwrap();
    let mut missing = Vec::new();
    let mut crates: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("src").is_dir())
        .collect();
    crates.sort();
    assert!(crates.len() >= 4, "{crates:?}");
    let mut named = 0;
    for krate in &crates {
        let dir = krate.file_name().unwrap().to_string_lossy();
        let Some(section) = crate_section(&doc, &dir) else {
            missing.push(format!(
                "a section (heading naming `crates/{dir}`) for the crate"
            ));
            continue;
        };
        for (module, file) in modules(&krate.join("src")) {
            if section.contains(&format!("`{module}`")) {
                named += 1;
            } else {
                missing.push(format!(
                    "module `{module}` of crates/{dir} (declared in {})",
                    rel_name(&file)
                ));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "docs/architecture.md does not name:\n  {}\n(add a row to the crate's module table)",
        missing.join("\n  ")
    );
    // The scan found the modules (a broken scan must not pass silently).
    assert!(named > 60, "only {named} modules found");
}

// ------------------------------------------------------------------------------------------
// The repository stands alone.

#[test]
fn nothing_points_outside_the_repository() {
    // Assembled so that this file does not match itself.
    let forbidden = [
        concat!("DESIGN", ".md"),
        concat!("STYLE", ".md"),
        concat!("../", "shared"),
        concat!("/work/", "shared"),
        concat!("notes/", "field-anchors"),
        concat!("notes/", "style-anchors"),
    ];
    let root = workspace_root();
    // The one place that knows where the team keeps the datasets (tests only).
    let allowed = [root.join("crates/testkit/src/data.rs")];
    let mut found = Vec::new();
    let mut scanned = 0;
    let mut stack = vec![root.clone()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                // Build output, version control and CI machinery are not the repository's text.
                if !matches!(
                    name.as_str(),
                    "target" | ".git" | ".ci" | "corpus" | "artifacts"
                ) {
                    stack.push(path);
                }
                continue;
            }
            let text_file = ["rs", "md", "toml", "py", "sh", "html", "css"]
                .iter()
                .any(|e| path.extension().is_some_and(|x| x == *e));
            if !text_file || allowed.contains(&path) {
                continue;
            }
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            scanned += 1;
            for (n, line) in text.lines().enumerate() {
                for f in forbidden {
                    if line.contains(f) {
                        found.push(format!("{}:{}: {f}", rel_name(&path), n + 1));
                    }
                }
            }
        }
    }
    assert!(scanned > 100, "only {scanned} files scanned");
    assert!(
        found.is_empty(),
        "references outside the repository (cite docs/ instead; datasets through \
         gyroaid_testkit::data):\n  {}",
        found.join("\n  ")
    );
}

// ------------------------------------------------------------------------------------------
// Command examples.

/// One `gyroaid` command line of a page.
#[derive(Clone, Debug)]
struct CommandLine {
    /// `file:line` of its first line.
    at: String,
    /// The words after `gyroaid` (quotes removed, variables not yet expanded).
    words: Vec<String>,
    /// A usage synopsis (`[--flag VALUE]`, `A | B`, `...`) rather than a command to run.
    synopsis: bool,
    /// Typed at a `$ ` prompt, with the output shown after it.
    console: bool,
}

/// A code block: its command lines, shell variable assignments, console sessions (each
/// command with the output shown after it) and the directive before it.
#[derive(Debug, Default)]
struct Block {
    commands: Vec<CommandLine>,
    sessions: Vec<(CommandLine, String)>,
    vars: Vec<(String, String)>,
    directive: Option<String>,
}

/// The words of a command line after the program, or `None` when the line runs something
/// else. `cargo run [flags] -- ARGS` runs gyroaid when it names no other package or target.
fn gyroaid_words(words: &[String]) -> Option<Vec<String>> {
    match words.first().map(String::as_str) {
        Some("gyroaid") => Some(words[1..].to_vec()),
        Some("cargo") if words.get(1).is_some_and(|w| w == "run") => {
            let sep = words.iter().position(|w| w == "--")?;
            let flags = &words[2..sep];
            let other = flags.windows(2).any(|w| {
                (w[0] == "-p" || w[0] == "--package") && w[1] != "gyroaid"
                    || w[0] == "--example"
                    || w[0] == "--bin" && w[1] != "gyroaid"
            });
            (!other).then(|| words[sep + 1..].to_vec())
        }
        _ => None,
    }
}

fn is_synopsis(words: &[String]) -> bool {
    words.iter().any(|w| {
        w.starts_with('[') || w.starts_with('(') || w == "|" || w.contains("...") || w == "…"
    })
}

/// Splits a page into its code blocks (fenced, or indented by four spaces).
fn blocks(path: &Path) -> Vec<Block> {
    let text = std::fs::read_to_string(path).unwrap();
    let name = rel_name(path);
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    let mut directive: Option<String> = None;
    while i < lines.len() {
        let line = lines[i];
        let t = line.trim();
        if let Some(d) = t
            .strip_prefix("<!-- docs-test:")
            .and_then(|d| d.strip_suffix("-->"))
        {
            directive = Some(d.trim().to_string());
            i += 1;
            continue;
        }
        let fenced = t.starts_with("```");
        let indented = line.starts_with("    ") && i > 0 && lines[i - 1].trim().is_empty();
        if !fenced && !indented {
            if !t.is_empty() {
                directive = None;
            }
            i += 1;
            continue;
        }
        let first = if fenced { i + 1 } else { i };
        let mut end = first;
        while end < lines.len() {
            let l = lines[end];
            let done = if fenced {
                l.trim().starts_with("```")
            } else {
                !(l.starts_with("    ") || l.trim().is_empty())
            };
            if done {
                break;
            }
            end += 1;
        }
        let body: Vec<(usize, &str)> = (first..end).map(|k| (k + 1, lines[k])).collect();
        out.push(parse_block(&name, &body, directive.take()));
        i = if fenced { end + 1 } else { end };
    }
    out
}

fn parse_block(name: &str, body: &[(usize, &str)], directive: Option<String>) -> Block {
    let mut block = Block {
        directive,
        ..Block::default()
    };
    let mut k = 0;
    let mut session: Option<(CommandLine, Vec<String>)> = None;
    while k < body.len() {
        let (n, raw) = body[k];
        let t = raw.trim();
        let (console, t) = match t.strip_prefix("$ ") {
            Some(rest) => (true, rest),
            None => (false, t),
        };
        // A command line with its continuations: `\` at the end, or (for a synopsis) the
        // indented lines of optional flags below it.
        let mut line = t.to_string();
        while line.ends_with('\\') && k + 1 < body.len() {
            line.pop();
            k += 1;
            line.push(' ');
            line.push_str(body[k].1.trim());
        }
        let mut words = shlex::split(&line).unwrap_or_default();
        // A shell comment ends the command.
        if let Some(c) = words.iter().position(|w| w.starts_with('#')) {
            words.truncate(c);
        }
        if let Some(mut args) = gyroaid_words(&words) {
            let mut synopsis = is_synopsis(&args);
            while synopsis && k + 1 < body.len() {
                let next = body[k + 1].1;
                let nt = next.trim_start();
                if next.starts_with(' ') && (nt.starts_with('[') || nt.starts_with('(')) {
                    args.extend(shlex::split(nt).unwrap_or_default());
                    k += 1;
                } else {
                    break;
                }
            }
            synopsis |= is_synopsis(&args);
            let cmd = CommandLine {
                at: format!("{name}:{n}"),
                words: args,
                synopsis,
                console,
            };
            if let Some((c, out)) = session.take() {
                block.sessions.push((c, out.join("\n")));
            }
            if console && !synopsis {
                session = Some((cmd.clone(), Vec::new()));
            }
            block.commands.push(cmd);
        } else if console {
            // A prompt running something else ends the session before it.
            if let Some((c, out)) = session.take() {
                block.sessions.push((c, out.join("\n")));
            }
        } else if let Some((_, out)) = session.as_mut() {
            out.push(raw.to_string());
        } else if let Some((var, value)) = t.split_once('=') {
            let is_name = !var.is_empty()
                && var
                    .chars()
                    .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_');
            if is_name {
                let value = shlex::split(value).unwrap_or_default().join(" ");
                block.vars.push((var.to_string(), value));
            }
        }
        k += 1;
    }
    if let Some((c, out)) = session.take() {
        block.sessions.push((c, out.join("\n")));
    }
    block
}

/// Expands `$NAME` and `${NAME}` from `vars`; `None` names the first undefined variable.
fn expand(word: &str, vars: &BTreeMap<String, String>) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = word;
    while let Some(i) = rest.find('$') {
        out.push_str(&rest[..i]);
        let after = &rest[i + 1..];
        let (name, tail) = if let Some(b) = after.strip_prefix('{') {
            let j = b
                .find('}')
                .ok_or_else(|| format!("unclosed ${{ in {word:?}"))?;
            (&b[..j], &b[j + 1..])
        } else {
            let j = after
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(after.len());
            (&after[..j], &after[j..])
        };
        let value = vars
            .get(name)
            .ok_or_else(|| format!("undefined variable ${name}"))?;
        out.push_str(value);
        rest = tail;
    }
    out.push_str(rest);
    Ok(out)
}

/// The variables a page's commands may use: the datasets folder, then the block's own.
fn variables(block: &Block) -> BTreeMap<String, String> {
    let mut vars = BTreeMap::new();
    vars.insert(DATA_ENV.to_string(), data_dir().display().to_string());
    for (k, v) in &block.vars {
        let v = expand(v, &vars).unwrap_or_else(|e| panic!("{k}={v}: {e}"));
        vars.insert(k.clone(), v);
    }
    vars
}

/// Every long flag of every subcommand (and the global ones), by subcommand name.
fn flags() -> BTreeMap<String, BTreeSet<String>> {
    let app = gyroaid::cli::Cli::command();
    let mut global: BTreeSet<String> = app
        .get_arguments()
        .filter_map(|a| a.get_long().map(String::from))
        .collect();
    global.extend(["help", "version"].map(String::from));
    let mut out = BTreeMap::new();
    for sub in app.get_subcommands() {
        let mut set = global.clone();
        for a in sub.get_arguments() {
            if let Some(longs) = a.get_long_and_visible_aliases() {
                set.extend(longs.into_iter().map(String::from));
            }
        }
        out.insert(sub.get_name().to_string(), set);
    }
    out.insert(String::new(), global);
    out
}

/// The `--flag` names in some words (`[--rate`, `--gaps=fill`, `--band,` all name a flag).
fn flag_names(words: &[String]) -> Vec<String> {
    words
        .iter()
        .filter_map(|w| {
            let w = w.trim_start_matches(['[', '(']);
            let f = w.strip_prefix("--")?;
            let name: String = f
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                .collect();
            (!name.is_empty()).then_some(name)
        })
        .collect()
}

/// Checks that every flag in `words` belongs to the subcommand they name.
fn check_flags(
    at: &str,
    words: &[String],
    flags: &BTreeMap<String, BTreeSet<String>>,
    problems: &mut Vec<String>,
) {
    let Some(sub) = words.iter().find(|w| !w.starts_with('-')) else {
        return;
    };
    let Some(known) = flags.get(sub.as_str()) else {
        problems.push(format!("{at}: no subcommand {sub:?}"));
        return;
    };
    for f in flag_names(words) {
        if !known.contains(&f) {
            problems.push(format!("{at}: `gyroaid {sub}` has no flag --{f}"));
        }
    }
}

/// The inline code spans of the page's prose (outside code blocks), with their line numbers.
fn inline_spans(path: &Path) -> Vec<(usize, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = Vec::new();
    let mut fenced = false;
    for (n, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || line.starts_with("    ") && !line.trim_start().starts_with(['-', '|', '*']) {
            continue;
        }
        let mut parts = line.split('`');
        parts.next();
        while let (Some(span), Some(_)) = (parts.next(), parts.next()) {
            out.push((n + 1, span.to_string()));
        }
    }
    out
}

#[test]
fn command_examples_use_only_flags_the_command_has() {
    let flags = flags();
    let mut problems = Vec::new();
    let mut parsed = 0;
    let mut checked = 0;
    for page in pages() {
        let name = rel_name(&page);
        for block in blocks(&page) {
            let vars = variables(&block);
            for c in &block.commands {
                if c.synopsis {
                    check_flags(&c.at, &c.words, &flags, &mut problems);
                    checked += 1;
                    continue;
                }
                let words: Result<Vec<String>, String> =
                    c.words.iter().map(|w| expand(w, &vars)).collect();
                let words = match words {
                    Ok(w) => w,
                    Err(e) => {
                        problems.push(format!("{}: {e}", c.at));
                        continue;
                    }
                };
                let argv = std::iter::once("gyroaid".to_string()).chain(words);
                match gyroaid::cli::Cli::try_parse_from(argv) {
                    Ok(_) => parsed += 1,
                    Err(e) if e.exit_code() == 0 => parsed += 1, // --help, --version
                    Err(e) => problems.push(format!("{}: {}", c.at, e.render())),
                }
            }
        }
        for (n, span) in inline_spans(&page) {
            let at = format!("{name}:{n}");
            let words = shlex::split(&span).unwrap_or_default();
            if let Some(args) = gyroaid_words(&words) {
                check_flags(&at, &args, &flags, &mut problems);
                checked += 1;
            } else if span.starts_with("--") {
                // A flag on its own: some command must have it.
                for f in flag_names(&words) {
                    checked += 1;
                    if !flags.values().any(|s| s.contains(&f)) {
                        problems.push(format!("{at}: no command has the flag --{f}"));
                    }
                }
            }
        }
    }
    assert!(
        problems.is_empty(),
        "the docs use flags the command does not have:\n{}",
        problems.join("\n")
    );
    assert!(
        parsed >= 10 && checked >= 30,
        "{parsed} parsed, {checked} checked"
    );
}

// ------------------------------------------------------------------------------------------
// Running the examples.

/// Output flags: their values are made, not read.
const OUTPUT_FLAGS: [&str; 2] = ["--out", "--report"];

/// The inputs a command line reads (words that look like files, except the outputs' values),
/// that are absent from `dir`.
fn absent_inputs(words: &[String], dir: &Path) -> Vec<String> {
    let mut absent = Vec::new();
    let mut k = 0;
    while k < words.len() {
        let w = &words[k];
        if OUTPUT_FLAGS.contains(&w.as_str()) {
            k += 2;
            continue;
        }
        let looks_like_file = !w.starts_with('-')
            && [".csv", ".toml", ".gz", ".txt"]
                .iter()
                .any(|e| w.ends_with(e));
        if looks_like_file && !dir.join(w).exists() {
            absent.push(w.clone());
        }
        k += 1;
    }
    absent
}

/// The folder a page's examples run in: empty but for `examples/` (the repository's, as in a
/// clone, where the pages' commands are typed).
fn page_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    link(
        &workspace_root().join("examples"),
        &dir.path().join("examples"),
    );
    dir
}

fn link(from: &Path, to: &Path) {
    #[cfg(unix)]
    std::os::unix::fs::symlink(from, to).unwrap();
    #[cfg(not(unix))]
    std::fs::copy(from, to).map(|_| ()).unwrap();
}

/// What running a page's examples did.
#[derive(Default)]
struct PageRun {
    ran: usize,
    compared: usize,
    /// Blocks not run because a dataset they read is absent.
    skipped: usize,
}

/// Runs the examples of `page` in a fresh folder, pushing what differs from the page onto
/// `failures`.
fn run_page(page: &Path, failures: &mut Vec<String>) -> PageRun {
    let assert = snapbox::Assert::new().normalize_paths(false);
    let mut run = PageRun::default();
    let dir = page_folder();
    for block in blocks(page) {
        let runnable: Vec<&CommandLine> = block.commands.iter().filter(|c| !c.synopsis).collect();
        if runnable.is_empty() {
            continue;
        }
        let at = &runnable[0].at;
        match block.directive.as_deref() {
            Some(d) if d.starts_with("skip") => {
                skip(&format!("{at}: not run ({d})"));
                continue;
            }
            Some(d) if d.starts_with("data ") => {
                let rel = d["data ".len()..].trim();
                let Some(file) = gyroaid_testkit::data::data(rel) else {
                    run.skipped += 1;
                    continue;
                };
                let target = dir.path().join(file.file_name().unwrap());
                if !target.exists() {
                    link(&file, &target);
                }
            }
            Some(d) => panic!("{at}: unknown docs-test directive {d:?}"),
            None => {}
        }
        let vars = variables(&block);
        let expanded = |c: &CommandLine| -> Vec<String> {
            c.words.iter().map(|w| expand(w, &vars).unwrap()).collect()
        };
        // The inputs of the block's first command must exist (later ones may be made by
        // the commands before them).
        let absent = absent_inputs(&expanded(runnable[0]), dir.path());
        if !absent.is_empty() {
            skip(&format!(
                "{at}: not run, inputs absent: {}",
                absent.join(", ")
            ));
            run.skipped += 1;
            continue;
        }
        let expected: BTreeMap<&str, &str> = block
            .sessions
            .iter()
            .map(|(c, out)| (c.at.as_str(), out.as_str()))
            .collect();
        for c in runnable {
            let out = gyroaid()
                .current_dir(dir.path())
                .args(expanded(c))
                .output()
                .unwrap();
            run.ran += 1;
            let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
            if !out.status.success() {
                failures.push(format!(
                    "{}: `gyroaid {}` failed ({}):\n{}",
                    c.at,
                    c.words.join(" "),
                    out.status,
                    String::from_utf8_lossy(&out.stderr)
                ));
                break;
            }
            if let Some(shown) = expected.get(c.at.as_str()).filter(|_| c.console) {
                run.compared += 1;
                // Trailing blank lines are not visible on a page.
                let actual = stdout.trim_end().to_string();
                let shown = shown.trim_end().to_string();
                if let Err(e) = assert.try_eq(None, actual.into_data(), shown.into_data()) {
                    failures.push(format!(
                        "{}: `gyroaid {}` prints something else than the page shows:\n{e}",
                        c.at,
                        c.words.join(" ")
                    ));
                }
            }
        }
    }
    if page.ends_with("README.md") {
        readme_tables_match_the_run(dir.path(), failures);
    }
    run
}

/// The page walking the real logs from the raw files, run on its own (below).
const REAL_DATA_PAGE: &str = "real-data.md";

#[test]
fn examples_run_and_print_what_the_pages_show() {
    let mut failures = Vec::new();
    let (mut ran, mut compared) = (0, 0);
    for page in pages().iter().filter(|p| !p.ends_with(REAL_DATA_PAGE)) {
        let run = run_page(page, &mut failures);
        ran += run.ran;
        compared += run.compared;
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    // docs/cli.md's sessions need no external data, so they always run.
    assert!(ran >= 5 && compared >= 3, "{ran} run, {compared} compared");
}

/// docs/real-data.md stays true: its sessions (`noise`, `filter --report`, `delay`, `tune` on
/// the raw `.ulg` and `.BBL` and on the x-io CSV logs) run on the datasets, each file put into
/// the page's folder under the name the page uses, and print the numbers the page shows, to
/// the digits shown. Without the datasets the page's blocks are skipped with a notice; with
/// them, none may be.
#[test]
fn real_data_md_prints_what_the_datasets_give() {
    let page = workspace_root().join("docs").join(REAL_DATA_PAGE);
    let mut failures = Vec::new();
    let run = run_page(&page, &mut failures);
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    let datasets = [
        "px4-ulog-sample/sample.ulg",
        "betaflight-cs110/example_smooth_tune.BBL",
        "xio-ngimu-gait/short_walk.csv",
        "xio-fusion-example/sensor_data.csv",
    ];
    if datasets.iter().all(|d| data_dir().join(d).exists()) {
        assert!(
            run.compared >= 12,
            "{} sessions compared, {} blocks skipped",
            run.compared,
            run.skipped
        );
    } else {
        skip("docs/real-data.md: the datasets are absent, its sessions were not run");
    }
}

/// The README's tables of what `reproduce` shows are the numbers its example run (the first
/// command of the README, run above in `dir`) wrote, as rounded on the page.
fn readme_tables_match_the_run(dir: &Path, failures: &mut Vec<String>) {
    let results = dir.join("gyroaid-out/reproduce/results.json");
    let Ok(text) = std::fs::read_to_string(&results) else {
        failures.push(format!(
            "README.md: the reproduce example wrote no {}",
            results.display()
        ));
        return;
    };
    let r: serde_json::Value = serde_json::from_str(&text).unwrap();
    let readme = std::fs::read_to_string(workspace_root().join("README.md")).unwrap();
    let cells = |row: &str| -> Vec<String> {
        row.trim_matches('|')
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    let rows = |first: &str| -> Vec<Vec<String>> {
        readme
            .lines()
            .skip_while(|l| !l.starts_with(first))
            .skip(2)
            .take_while(|l| l.starts_with('|'))
            .map(cells)
            .collect()
    };
    fn compare(failures: &mut Vec<String>, what: &str, shown: &str, measured: String) {
        if shown != measured {
            failures.push(format!(
                "README.md: {what} shows {shown}, `reproduce` measures {measured}"
            ));
        }
    }
    let levels = rows("| signal | noise level");
    let measured = r["zero_position"]["rows"].as_array().unwrap();
    let count = |v: &[serde_json::Value]| v.len().to_string();
    compare(
        failures,
        "the noise-level table's row count",
        &levels.len().to_string(),
        count(measured),
    );
    for (row, m) in levels.iter().zip(measured) {
        let level = m["level_deg_s_rt_hz"].as_f64().unwrap();
        compare(failures, &row[0], &row[1], format!("{level:.5}"));
    }
    let leads = rows("| sine test | lead");
    let measured = r["open_loop"].as_array().unwrap();
    compare(
        failures,
        "the sine table's row count",
        &leads.len().to_string(),
        count(measured),
    );
    for (row, m) in leads.iter().zip(measured) {
        let f = m["freq_hz"].as_f64().unwrap();
        let lead = m["kalman_lead_ms"].as_f64().unwrap();
        let se = m["kalman_lead_std_error_ms"].as_f64().unwrap();
        compare(failures, &row[0], &row[0], format!("{f} Hz"));
        compare(
            failures,
            &row[0],
            &row[1],
            format!("{lead:.2} ± {se:.2} ms"),
        );
    }
}
