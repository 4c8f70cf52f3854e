//! The hostile-input suite (issue 17): outputs that never destroy what they replace, no panics
//! or aborts, bounded messages. Every case runs the real binary in a temporary folder of its
//! own, on files it makes there; device nodes are made there too (`mknod` as root, else a FIFO
//! from `mkfifo`), never the machine's `/dev` (only `/dev/full` is opened, as a full standard
//! output, and those cases print a skip notice where it is missing).

use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};

use gyroaid_testkit::cmd::gyroaid;

use super::bad_input::names;

/// Runs `gyroaid args…` in `dir`.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    gyroaid().current_dir(dir).args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A temporary folder with a 1 s simulated log `s.csv`.
fn with_log() -> tempfile::TempDir {
    let tmp = tempfile::tempdir().unwrap();
    let o = run_in(
        tmp.path(),
        &["-q", "simulate", "--duration", "1", "--out", "s.csv"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    tmp
}

fn assert_refused(o: &Output, needle: &str) {
    assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
    assert!(stderr(o).contains(needle), "{}", stderr(o));
    assert!(!stderr(o).contains("panicked"), "{}", stderr(o));
}

/// A folder named as a single-file output is refused and left as it was.
#[test]
fn a_folder_named_as_a_file_output_is_refused() {
    let tmp = with_log();
    let d = tmp.path().join("d");
    fs::create_dir(&d).unwrap();
    fs::write(d.join("f"), "x").unwrap();
    let cases: &[&[&str]] = &[
        &["simulate", "--duration", "1", "--out", "d"],
        &["filter", "s.csv", "--out", "d"],
        &["filter", "s.csv", "--out", "f.csv", "--report", "d"],
        &["tune", "s.csv", "--out", "d"],
        &["platform", "--out", "d"],
    ];
    for args in cases {
        let o = run_in(tmp.path(), args);
        assert_refused(&o, "d: is a folder");
        assert_eq!(names(&d), vec!["f"], "{args:?}");
        assert_eq!(fs::read_to_string(d.join("f")).unwrap(), "x");
    }
    assert_eq!(names(tmp.path()), vec!["d", "s.csv"], "nothing else left");
}

/// A folder output named `-` is refused (standard output holds one stream, not a folder).
#[test]
fn a_folder_output_cannot_be_standard_output() {
    let tmp = with_log();
    let o = run_in(
        tmp.path(),
        &["noise", "s.csv", "--columns", "gyro_x", "--out", "-"],
    );
    assert_refused(&o, "standard output cannot hold a folder");
    assert_eq!(names(tmp.path()), vec!["s.csv"]);
}

/// An output that is an input, by any spelling or link, is refused and the input kept.
#[test]
fn an_output_equal_to_an_input_is_refused() {
    let tmp = with_log();
    let before = fs::read(tmp.path().join("s.csv")).unwrap();
    fs::create_dir(tmp.path().join("sub")).unwrap();
    fs::hard_link(tmp.path().join("s.csv"), tmp.path().join("hard.csv")).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink("s.csv", tmp.path().join("soft.csv")).unwrap();
    let p = run_in(tmp.path(), &["platform", "--out", "p.toml"]);
    assert_eq!(p.status.code(), Some(0));
    let platform = fs::read(tmp.path().join("p.toml")).unwrap();
    let mut cases: Vec<Vec<&str>> = vec![
        vec!["filter", "s.csv", "--out", "s.csv"],
        vec!["filter", "s.csv", "--out", "./s.csv"],
        vec!["filter", "s.csv", "--out", "sub/../s.csv"],
        vec!["filter", "s.csv", "--out", "hard.csv"],
        vec!["filter", "s.csv", "--out", "f.csv", "--report", "s.csv"],
        vec!["tune", "s.csv", "--out", "s.csv"],
        vec![
            "simulate",
            "--duration",
            "1",
            "--platform",
            "p.toml",
            "--out",
            "p.toml",
        ],
        vec!["filter", "s.csv", "--platform", "p.toml", "--out", "p.toml"],
    ];
    if cfg!(unix) {
        cases.push(vec!["filter", "s.csv", "--out", "soft.csv"]);
    }
    for args in &cases {
        let o = run_in(tmp.path(), args);
        assert_refused(&o, "writing it would destroy the input");
        assert_eq!(
            fs::read(tmp.path().join("s.csv")).unwrap(),
            before,
            "{args:?}"
        );
        assert_eq!(fs::read(tmp.path().join("p.toml")).unwrap(), platform);
        assert!(!tmp.path().join("f.csv").exists(), "{args:?}");
    }
}

/// A noise output folder holding its own input: the input is not replaced.
#[test]
fn a_file_of_an_output_folder_equal_to_the_input_is_refused() {
    let tmp = with_log();
    let o = run_in(
        tmp.path(),
        &["-q", "noise", "s.csv", "--columns", "gyro_x", "--out", "n"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let psd = tmp.path().join("n/psd.csv");
    let before = fs::read(&psd).unwrap();
    let o = run_in(
        tmp.path(),
        &[
            "noise",
            "n/psd.csv",
            "--columns",
            "psd_gyro_x",
            "--rate",
            "1",
            "--out",
            "n",
        ],
    );
    assert_ne!(o.status.code(), Some(0));
    assert!(!stderr(&o).contains("panicked"));
    assert_eq!(fs::read(&psd).unwrap(), before);
    assert_eq!(
        names(&tmp.path().join("n")),
        vec!["adev.csv", "psd.csv", "results.json"]
    );
}

/// Makes a character device like /dev/null in `dir` (root), else a FIFO; returns its path and
/// whether it is a FIFO.
#[cfg(unix)]
fn make_node(dir: &Path, name: &str) -> (std::path::PathBuf, bool) {
    let path = dir.join(name);
    let root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| o.stdout == b"0\n");
    if root.unwrap_or(false) {
        let ok = Command::new("mknod")
            .args(["-m", "666"])
            .arg(&path)
            .args(["c", "1", "3"])
            .status()
            .is_ok_and(|s| s.success());
        if ok {
            return (path, false);
        }
    }
    eprintln!("note: not root (or no mknod): testing the device case on a FIFO");
    let ok = Command::new("mkfifo")
        .arg(&path)
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "mkfifo failed");
    (path, true)
}

/// A character device or a FIFO given as the output is written to, never replaced.
#[cfg(unix)]
#[test]
fn devices_and_fifos_are_written_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let tmp = with_log();
    let (node, fifo) = make_node(tmp.path(), "null");
    let reader = fifo.then(|| {
        let node = node.clone();
        std::thread::spawn(move || fs::read(node).unwrap())
    });
    let o = run_in(tmp.path(), &["-q", "filter", "s.csv", "--out", "null"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    if let Some(r) = reader {
        let got = r.join().unwrap();
        assert!(got.starts_with(b"t[s],"), "the FIFO's reader got the CSV");
    }
    let kind = fs::symlink_metadata(&node).unwrap().file_type();
    assert!(kind.is_char_device() || kind.is_fifo(), "still a node");
    assert_eq!(
        names(tmp.path()),
        vec!["null", "s.csv"],
        "no temporary files"
    );

    // A FIFO always (any user can make one).
    let pipe = tmp.path().join("pipe");
    assert!(
        Command::new("mkfifo")
            .arg(&pipe)
            .status()
            .unwrap()
            .success()
    );
    let reader = {
        let pipe = pipe.clone();
        std::thread::spawn(move || fs::read(pipe).unwrap())
    };
    let o = run_in(tmp.path(), &["-q", "platform", "--out", "pipe"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        String::from_utf8(reader.join().unwrap())
            .unwrap()
            .contains("[filter]")
    );
    assert!(fs::symlink_metadata(&pipe).unwrap().file_type().is_fifo());
}

/// A symbolic link given as the output keeps being a link; its target is replaced (or made).
#[cfg(unix)]
#[test]
fn a_symlink_output_replaces_its_target_and_stays_a_link() {
    let tmp = with_log();
    fs::create_dir(tmp.path().join("real")).unwrap();
    fs::write(tmp.path().join("real/f.csv"), "old").unwrap();
    std::os::unix::fs::symlink("real/f.csv", tmp.path().join("link.csv")).unwrap();
    std::os::unix::fs::symlink("real/new.csv", tmp.path().join("dangling.csv")).unwrap();
    for (link, target) in [("link.csv", "real/f.csv"), ("dangling.csv", "real/new.csv")] {
        let o = run_in(tmp.path(), &["-q", "filter", "s.csv", "--out", link]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let meta = fs::symlink_metadata(tmp.path().join(link)).unwrap();
        assert!(meta.file_type().is_symlink(), "{link} is still a link");
        assert!(
            fs::read_to_string(tmp.path().join(target))
                .unwrap()
                .starts_with("t[s],")
        );
    }
    assert_eq!(names(&tmp.path().join("real")), vec!["f.csv", "new.csv"]);
}

/// The binary as a plain `std` command (whose standard output can be set).
fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gyroaid"))
}

/// `/dev/full` as standard output, or `None` (with a notice) where it does not exist.
fn dev_full() -> Option<fs::File> {
    match fs::OpenOptions::new().write(true).open("/dev/full") {
        Ok(f) => Some(f),
        Err(_) => {
            eprintln!("skipped: no /dev/full to stand for a full standard output");
            None
        }
    }
}

/// Runs `args` in `dir` with standard output full.
fn run_full(dir: &Path, args: &[&str]) -> Option<Output> {
    let full = dev_full()?;
    Some(
        bin()
            .current_dir(dir)
            .args(args)
            .stdout(full)
            .output()
            .unwrap(),
    )
}

/// Runs `args` in `dir` with a standard output whose reader has already gone: the write end
/// of a pipe whose only reader, `true`, has exited.
fn run_closed(dir: &Path, args: &[&str]) -> Output {
    let mut reader = Command::new("true").stdin(Stdio::piped()).spawn().unwrap();
    let writer = reader.stdin.take().unwrap();
    reader.wait().unwrap();
    bin()
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::from(writer))
        .output()
        .unwrap()
}

/// A full standard output is exit 3 with one message (never a panic), and the run's files are
/// removed again; the file an output replaced is put back.
#[test]
fn a_full_stdout_is_exit_3_and_leaves_nothing() {
    let tmp = with_log();
    fs::write(tmp.path().join("old.csv"), "old").unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (&["tune", "s.csv"], &[]),
        (&["platform"], &[]),
        (&["filter", "s.csv", "--out", "f.csv"], &["f.csv"]),
        (&["--json", "filter", "s.csv", "--out", "f.csv"], &["f.csv"]),
        (&["--json", "filter", "s.csv", "--out", "old.csv"], &[]),
        (
            &[
                "--json",
                "noise",
                "s.csv",
                "--columns",
                "gyro_x",
                "--out",
                "n",
            ],
            &["n"],
        ),
        (
            &["response", "--filter", "kalman", "--sweep", "1:100:1000"],
            &[],
        ),
        (
            &["--json", "simulate", "--duration", "1", "--out", "sim.csv"],
            &["sim.csv"],
        ),
        (&["simulate", "--duration", "1", "--out", "-"], &[]),
    ];
    for (args, gone) in cases {
        let Some(o) = run_full(tmp.path(), args) else {
            return;
        };
        assert_eq!(o.status.code(), Some(3), "{args:?}: {}", stderr(&o));
        assert_eq!(
            stderr(&o),
            "gyroaid: error: <stdout>: cannot write: No space left on device (os error 28)\n",
            "{args:?}"
        );
        for g in *gone {
            assert!(!tmp.path().join(g).exists(), "{args:?} left {g}");
        }
        assert_eq!(
            fs::read_to_string(tmp.path().join("old.csv")).unwrap(),
            "old"
        );
        assert_eq!(names(tmp.path()), vec!["old.csv", "s.csv"], "{args:?}");
    }
}

/// A closed standard output (`| head`) is a quiet exit 141, never a panic or exit 1.
#[test]
fn a_closed_stdout_is_a_quiet_exit() {
    let tmp = with_log();
    let cases: &[&[&str]] = &[
        &["tune", "s.csv"],
        &["platform"],
        &["response", "--filter", "kalman", "--sweep", "1:100:1000"],
        &["filter", "s.csv", "--out", "f.csv"],
        &["filter", "s.csv", "--out", "-"],
        &["simulate", "--duration", "1", "--out", "-"],
    ];
    for args in cases {
        let o = run_closed(tmp.path(), args);
        assert_eq!(o.status.code(), Some(141), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o), "", "{args:?}: quiet");
        assert_eq!(names(tmp.path()), vec!["s.csv"], "{args:?}");
    }
}

/// No `print!`/`println!` in the command's sources: standard output has one writer
/// (`io::output::write_stdout`), which returns errors instead of panicking.
#[test]
fn the_cli_has_one_stdout_writer() {
    fn visit(dir: &Path, found: &mut Vec<String>) {
        for e in fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                visit(&p, found);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = fs::read_to_string(&p).unwrap();
                // The unit tests may print their skip notices.
                let code_part = text.split("#[cfg(test)]").next().unwrap_or("");
                for (i, line) in code_part.lines().enumerate() {
                    let code = line.split("//").next().unwrap_or("");
                    for m in ["print!(", "println!(", "eprint!(", "eprintln!(", "stdout()"] {
                        let hit = code.match_indices(m).any(|(at, _)| {
                            !code[..at].ends_with(|c: char| c.is_alphanumeric() || c == '_')
                        });
                        if hit && !(m == "stdout()" && p.ends_with("io/output.rs")) {
                            found.push(format!("{}:{}: {line}", p.display(), i + 1));
                        }
                    }
                }
            }
        }
    }
    let mut found = Vec::new();
    visit(Path::new("src"), &mut found);
    assert!(
        found.is_empty(),
        "direct terminal writes:\n{}",
        found.join("\n")
    );
}

/// The columns an output folder of `noise` was written for, read from each of its files.
fn noise_columns(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for (file, column) in [
        ("psd.csv", "gyro_x"),
        ("psd.csv", "gyro_y"),
        ("adev.csv", "gyro_x"),
        ("adev.csv", "gyro_y"),
        ("results.json", "gyro_x"),
        ("results.json", "gyro_y"),
    ] {
        let text = fs::read_to_string(dir.join(file)).unwrap_or_default();
        if text.contains(column) {
            found.push(format!("{file}:{column}"));
        }
    }
    found
}

/// Many runs at once writing one folder (existing, then new): every run exits 0, and the
/// folder is the complete output of one of them (all three files, of one column), with no
/// temporary file left.
#[test]
fn concurrent_runs_on_one_folder_lose_nothing() {
    const RUNS: usize = 32;
    let tmp = with_log();
    fs::create_dir(tmp.path().join("out")).unwrap();
    for folder in ["out", "new"] {
        let children: Vec<_> = (0..RUNS)
            .map(|i| {
                let column = if i % 2 == 0 { "gyro_x" } else { "gyro_y" };
                bin()
                    .current_dir(tmp.path())
                    .args(["-q", "noise", "s.csv", "--columns", column, "--out", folder])
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        let mut failed = Vec::new();
        for c in children {
            let o = c.wait_with_output().unwrap();
            if o.status.code() != Some(0) {
                failed.push(stderr(&o));
            }
        }
        assert!(
            failed.is_empty(),
            "{folder}: {} of {RUNS} failed: {failed:?}",
            failed.len()
        );
        let dir = tmp.path().join(folder);
        assert_eq!(
            names(&dir),
            vec!["adev.csv", "psd.csv", "results.json"],
            "{folder}"
        );
        let columns = noise_columns(&dir);
        let one_run = columns == ["psd.csv:gyro_x", "adev.csv:gyro_x", "results.json:gyro_x"]
            || columns == ["psd.csv:gyro_y", "adev.csv:gyro_y", "results.json:gyro_y"];
        assert!(one_run, "{folder} mixes runs: {columns:?}");
    }
}

/// Waits until a staged temporary file appears in `dir` (the run is writing), up to 60 s.
#[cfg(unix)]
fn wait_for_temp(dir: &Path) -> bool {
    for _ in 0..6000 {
        if names(dir).iter().any(|n| n.ends_with(".tmp")) {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    false
}

/// Starts a run that writes `keep.csv.gz` in `dir` for a few seconds.
#[cfg(unix)]
fn long_write(dir: &Path) -> std::process::Child {
    bin()
        .current_dir(dir)
        .args([
            "-q",
            "simulate",
            "--duration",
            "1000",
            "--out",
            "keep.csv.gz",
        ])
        .spawn()
        .unwrap()
}

/// SIGINT, SIGTERM and SIGHUP during a write remove the staged file (exit 128 + signal); the
/// file a SIGKILL leaves is swept by the next run into the folder, and a file moved aside by a
/// killed run is put back when its name is free.
#[cfg(unix)]
#[test]
fn signals_leave_no_temporary_files() {
    let tmp = with_log();
    fs::write(tmp.path().join("keep.csv.gz"), "old").unwrap();
    for (signal, code) in [("INT", Some(130)), ("TERM", Some(143)), ("HUP", Some(129))] {
        let child = long_write(tmp.path());
        assert!(
            wait_for_temp(tmp.path()),
            "SIG{signal}: the run never started writing"
        );
        let pid = child.id().to_string();
        assert!(
            Command::new("kill")
                .args([&format!("-{signal}"), &pid])
                .status()
                .unwrap()
                .success()
        );
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), code, "SIG{signal}");
        assert_eq!(
            names(tmp.path()),
            vec!["keep.csv.gz", "s.csv"],
            "SIG{signal}"
        );
        assert_eq!(
            fs::read_to_string(tmp.path().join("keep.csv.gz")).unwrap(),
            "old"
        );
    }

    let mut child = long_write(tmp.path());
    assert!(wait_for_temp(tmp.path()));
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        names(tmp.path()).len(),
        3,
        "SIGKILL leaves its temporary file"
    );
    // A killed run's file moved aside, with its name free again.
    fs::rename(
        tmp.path().join("keep.csv.gz"),
        tmp.path().join(".keep.csv.gz.4194305.9.old"),
    )
    .unwrap();
    let o = run_in(
        tmp.path(),
        &["-q", "simulate", "--duration", "1", "--out", "other.csv"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(names(tmp.path()), vec!["keep.csv.gz", "other.csv", "s.csv"]);
    assert_eq!(
        fs::read_to_string(tmp.path().join("keep.csv.gz")).unwrap(),
        "old"
    );
}

/// Limits checked before allocating: a sweep of 10⁹ points, a simulation of more than 2³¹ samples, and
/// a motion whose samples overflow are refused with exit 2 (not an abort), writing nothing.
#[test]
fn limits_are_checked_before_allocating() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "response",
                "--filter",
                "kalman",
                "--sweep",
                "1:100:1000000000",
            ],
            "at most 100000 points, got 1000000000",
        ),
        (
            &["simulate", "--duration", "2684354.57", "--out", "s.csv"],
            "at most 2147483648 samples",
        ),
        (
            &[
                "simulate",
                "--duration",
                "1",
                "--sine",
                "x:1e308:1",
                "--out",
                "s.csv",
            ],
            "is not finite at sample",
        ),
    ];
    for (args, needle) in cases {
        let o = run_in(tmp.path(), args);
        assert_refused(&o, needle);
        assert!(names(tmp.path()).is_empty(), "{args:?}");
    }
}

/// A UTF-8 byte-order mark before the header is not part of the first column's name.
#[test]
fn a_byte_order_mark_is_skipped() {
    let tmp = with_log();
    let mut bytes = b"\xEF\xBB\xBF".to_vec();
    bytes.extend(fs::read(tmp.path().join("s.csv")).unwrap());
    fs::write(tmp.path().join("bom.csv"), bytes).unwrap();
    let o = run_in(
        tmp.path(),
        &[
            "-q",
            "--json",
            "noise",
            "bom.csv",
            "--columns",
            "gyro_x",
            "--out",
            "n",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// The same column twice in `--columns` is refused (it gave duplicate headers).
#[test]
fn duplicate_columns_are_refused() {
    let tmp = with_log();
    let o = run_in(
        tmp.path(),
        &[
            "noise",
            "s.csv",
            "--columns",
            "gyro_x,gyro_y,gyro_x",
            "--out",
            "n",
        ],
    );
    assert_refused(&o, "--columns names \"gyro_x\" twice (entries 1 and 3)");
    assert_eq!(names(tmp.path()), vec!["s.csv"]);
}

/// Issue 17 items 10–12: what a message echoes of the input is escaped and capped, and the
/// numbers it prints are readable.
fn noise_err(dir: &Path, file: &str, extra: &[&str]) -> String {
    let mut args = vec!["noise", file, "--columns", "x"];
    args.extend(extra);
    let o = run_in(dir, &args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    stderr(&o)
}

#[test]
fn messages_escape_control_bytes_of_the_input() {
    let tmp = tempfile::tempdir().unwrap();
    let mut bytes = b"t[s],x[deg/s]\n0,1\n0.01,\x1b]0;pwned\x07\x1b[2J\xff\n".to_vec();
    fs::write(tmp.path().join("esc.csv"), &bytes).unwrap();
    let err = noise_err(tmp.path(), "esc.csv", &[]);
    assert!(!err.contains('\u{1b}') && !err.contains('\u{7}'), "{err:?}");
    assert!(err.contains("\\u{1b}]0;pwned\\u{7}"), "{err}");
    // Valid UTF-8, so "not a number", quoted with escapes too; and an escape in a header.
    bytes = b"t[s],x[deg/s],\x1b[31mred\n0,1,2\n0.01,\x1b[2J,3\n".to_vec();
    fs::write(tmp.path().join("esc2.csv"), &bytes).unwrap();
    let err = noise_err(tmp.path(), "esc2.csv", &[]);
    assert!(!err.contains('\u{1b}'), "{err:?}");
    let err = noise_err(tmp.path(), "esc2.csv", &["--columns", "y"]);
    assert!(!err.contains('\u{1b}'), "{err:?}");
}

#[test]
fn messages_cap_what_they_echo_and_count_the_rest() {
    let tmp = tempfile::tempdir().unwrap();
    // A 4 MB cell (the cap does not depend on the size; 100 MB gave 100 MB of stderr).
    let mut text = String::from("t[s],x[deg/s]\n0,1\n0.01,");
    text.push_str(&"a".repeat(4 << 20));
    text.push('\n');
    fs::write(tmp.path().join("cell.csv"), text).unwrap();
    let err = noise_err(tmp.path(), "cell.csv", &[]);
    assert!(err.len() < 1000, "{} bytes", err.len());
    assert!(
        err.contains(&format!("({} more bytes)", (4 << 20) - 200)),
        "{err}"
    );
    // A 100 000-column header without the column asked for.
    let header: Vec<String> = (0..100_000).map(|i| format!("c{i}")).collect();
    let row = vec!["0"; 100_000].join(",");
    fs::write(
        tmp.path().join("wide.csv"),
        format!("t[s],{}\n0,{row}\n1,{row}\n", header.join(",")),
    )
    .unwrap();
    let err = noise_err(tmp.path(), "wide.csv", &[]);
    assert!(err.len() < 2000, "{} bytes", err.len());
    assert!(err.contains("... and 99977 more"), "{err}");
}

#[test]
fn cr_only_line_ends_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(tmp.path().join("mac.csv"), "t[s],x[deg/s]\r0,1\r0.01,2\r").unwrap();
    let err = noise_err(tmp.path(), "mac.csv", &[]);
    assert!(err.contains("CR-only"), "{err}");
}

#[test]
fn a_zero_rate_tolerance_shows_the_steps_apart_and_huge_numbers_stay_short() {
    let tmp = tempfile::tempdir().unwrap();
    // Decimal stamps 0.00125·i: their steps differ from 0.00125 s by an ulp or so.
    let mut text = String::from("t[s],x[deg/s]\n");
    for i in 0..64 {
        text.push_str(&format!("{},{}\n", i as f64 * 0.00125, i % 3));
    }
    fs::write(tmp.path().join("t.csv"), text).unwrap();
    let err = noise_err(tmp.path(), "t.csv", &["--rate-tolerance", "0"]);
    let tail = err.split("expected a step of ").nth(1).expect(&err);
    let (expected, rest) = tail.split_once(" s ± 0%, found ").expect(&err);
    let found = rest.split(' ').next().unwrap();
    assert_ne!(expected, found, "{err}");
    let err = noise_err(tmp.path(), "t.csv", &["--rate-tolerance", "1e300"]);
    assert!(err.contains("found 1e300") && err.len() < 300, "{err}");
}

/// Writes `parts` gzip-compressed (fastest level) to `path`; returns the compressed size.
fn write_gzip(path: &Path, parts: &[&[u8]]) -> u64 {
    use std::io::Write;
    let file = fs::File::create(path).unwrap();
    let mut z = flate2::write::GzEncoder::new(file, flate2::Compression::fast());
    for part in parts {
        z.write_all(part).unwrap();
    }
    z.finish().unwrap();
    fs::metadata(path).unwrap().len()
}

/// A line longer than the reader's limit (64 MiB) is an error naming the file, the line and
/// the limit, at the real limit: a plain file with one endless last line, and gzip bombs of
/// NUL bytes (a few hundred KB that expand to 256 MiB without a line end, as 10 GB of zeros
/// in 10 MB would), as header and after a row; the reader stops at the limit (exit 2, nothing
/// written) instead of reading the stream into memory.
#[test]
fn a_line_longer_than_the_limit_is_an_error_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let head = b"t[s],gyro_x[deg/s]\n0,1\n0.01,2\n".as_slice();
    let limit = gyroaid_logs::csv::MAX_LINE_BYTES;
    assert_eq!(limit, 64 << 20, "the limit docs/reliability.md states");
    let endless = vec![b'1'; limit + 10];
    let mut plain = head.to_vec();
    plain.extend_from_slice(&endless);
    fs::write(tmp.path().join("long.csv"), &plain).unwrap();
    drop(plain);
    let zeros = vec![0u8; 256 << 20];
    let bomb = write_gzip(&tmp.path().join("bomb.csv.gz"), &[&zeros]);
    let late = write_gzip(&tmp.path().join("late.csv.gz"), &[head, &zeros]);
    assert!(bomb < 2 << 20 && late < 2 << 20, "{bomb} {late} bytes");
    for (file, line) in [("long.csv", 4), ("bomb.csv.gz", 1), ("late.csv.gz", 4)] {
        let o = run_in(
            tmp.path(),
            &["noise", file, "--columns", "gyro_x", "--out", "n"],
        );
        assert_refused(
            &o,
            &format!(
                "{file}:{line}: the line is longer than 64 MiB, the longest the reader accepts"
            ),
        );
        assert!(!tmp.path().join("n").exists(), "{file}");
    }
}

/// A run of blank lines costs no memory: 64 Mi blank lines (gzipped, 64 KB) in the middle of
/// a 1 s log read under a 300 MB address-space limit (`ulimit -v`; the reader of b962387 sized
/// the rows of a block by its line ends, 16 Mi blank lines × 8 B × 10 columns, and aborted),
/// giving the output of the same log without them.
#[test]
fn blank_line_runs_cost_no_memory() {
    let tmp = with_log();
    let log = fs::read(tmp.path().join("s.csv")).unwrap();
    let split = log
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .nth(400)
        .unwrap()
        .0
        + 1;
    let blank = vec![b'\n'; 64 << 20];
    write_gzip(
        &tmp.path().join("b.csv.gz"),
        &[&log[..split], &blank, b"# a comment\n", &log[split..]],
    );
    drop(blank);
    let o = run_in(tmp.path(), &["-q", "filter", "s.csv", "--out", "plain.csv"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let o = Command::new("sh")
        .current_dir(tmp.path())
        .env("MALLOC_ARENA_MAX", "2")
        .args([
            "-c",
            "ulimit -v 300000 && exec \"$0\" -q filter b.csv.gz --out blank.csv",
            env!("CARGO_BIN_EXE_gyroaid"),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        fs::read(tmp.path().join("plain.csv")).unwrap()
            == fs::read(tmp.path().join("blank.csv")).unwrap()
    );
}
