//! Issue 15's reader leftovers: a gzipped `.ulg.gz` / `.bbl.gz` told by its content and read
//! as the raw file; standard input sniffed (ULog, blackbox, gzip, Parquet, CSV) instead of
//! taken for CSV; bare array names (`gyroADC`, `gyro_rad`) standing for their elements in
//! every command that names columns, through one resolution. Every file is made in a
//! temporary folder; the tests on the shipped flight logs print a notice and pass when the
//! datasets are absent.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Output;

use gyroaid_testkit::cmd::{gyroaid, json};
use gyroaid_testkit::data::{data, skip};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs `args` in `dir` (standard input from `stdin` when given; temporary files under
/// `dir/tmp`, which must be empty again afterwards).
fn run_in(dir: &Path, args: &[&str], stdin: Option<&Path>) -> Output {
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let mut c = gyroaid();
    c.current_dir(dir).env("TMPDIR", &tmp).args(args);
    if let Some(f) = stdin {
        c.pipe_stdin(f).unwrap();
    }
    let out = c.output().unwrap();
    let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().collect();
    assert!(left.is_empty(), "{args:?} left temporary files: {left:?}");
    out
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The terminal output of a successful run without its first line (which names the input).
fn text(dir: &Path, args: &[&str], stdin: Option<&Path>) -> String {
    let out = run_in(dir, args, stdin);
    assert!(out.status.success(), "{args:?}: {}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    stdout.lines().skip(1).collect::<Vec<_>>().join("\n")
}

fn gzip(from: &Path, to: &Path) {
    let bytes = std::fs::read(from).unwrap();
    let mut enc = flate2::write::GzEncoder::new(
        std::fs::File::create(to).unwrap(),
        flate2::Compression::fast(),
    );
    enc.write_all(&bytes).unwrap();
    enc.finish().unwrap();
}

struct Shipped {
    name: &'static str,
    rel: &'static str,
    columns: &'static str,
    explicit: &'static str,
}

const ULOG: Shipped = Shipped {
    name: "sample.ulg",
    rel: "px4-ulog-sample/sample.ulg",
    columns: "gyro_rad",
    explicit: "gyro_rad[0],gyro_rad[1],gyro_rad[2]",
};

const BLACKBOX: Shipped = Shipped {
    name: "flight.BBL",
    rel: "betaflight-cs110/example_smooth_tune.BBL",
    columns: "gyroADC",
    explicit: "gyroADC[0..2]",
};

/// The shipped log copied into a temporary folder, or `None` after a skip notice.
fn shipped(log: &Shipped) -> Option<(tempfile::TempDir, PathBuf)> {
    let src = data(log.rel)?;
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join(log.name);
    std::fs::copy(src, &raw).unwrap();
    Some((dir, raw))
}

fn noise_args<'a>(log: &'a str, columns: &'a str, out: &'a str) -> Vec<&'a str> {
    let mut a = vec!["noise", log, "--columns", columns];
    a.extend(["--gaps", "keep", "--irregular", "accept", "--out", out]);
    a
}

/// The gzip of a shipped log, named `.gz` or not, and the same bytes on standard input (raw
/// and gzipped), print what the raw file prints; the bare array name prints what its
/// elements named one by one print.
fn same_as_raw(log: &Shipped) {
    let Some((dir, raw)) = shipped(log) else {
        return skip(log.rel);
    };
    let d = dir.path();
    let gz = d.join(format!("{}.gz", log.name));
    gzip(&raw, &gz);
    let unnamed = d.join("log.bin");
    std::fs::copy(&gz, &unnamed).unwrap();
    let reference = text(d, &noise_args(log.name, log.explicit, "o0"), None);
    assert!(reference.contains("[2]"), "{reference}");
    for (k, (input, stdin)) in [
        (log.name, None),
        (s(&gz), None),
        ("log.bin", None),
        ("-", Some(raw.as_path())),
        ("-", Some(gz.as_path())),
    ]
    .into_iter()
    .enumerate()
    {
        let out = format!("o{}", k + 1);
        let got = text(d, &noise_args(input, log.columns, &out), stdin);
        assert_eq!(got, reference, "{input} (stdin {stdin:?})");
        assert!(d.join(&out).join("results.json").exists());
    }
}

#[test]
fn a_gzipped_or_piped_ulog_reads_as_the_raw_file() {
    same_as_raw(&ULOG);
}

#[test]
fn a_gzipped_or_piped_blackbox_log_reads_as_the_raw_file() {
    same_as_raw(&BLACKBOX);
}

/// Truncated and corrupted gzip copies: exit code 2, a message naming the file and how far it
/// decompressed, no output folder, no temporary file.
#[test]
fn cut_and_corrupted_gzip_flight_logs_exit_2_and_leave_nothing() {
    let Some((dir, raw)) = shipped(&ULOG) else {
        return skip(ULOG.rel);
    };
    let d = dir.path();
    let gz = d.join("sample.ulg.gz");
    gzip(&raw, &gz);
    let bytes = std::fs::read(&gz).unwrap();
    let cut = d.join("cut.ulg.gz");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let mut flipped = bytes.clone();
    let n = flipped.len();
    for b in &mut flipped[n / 2..n / 2 + 256] {
        *b ^= 0x5a;
    }
    let bad = d.join("bad.ulg.gz");
    std::fs::write(&bad, &flipped).unwrap();
    for (file, stdin) in [
        ("cut.ulg.gz", None),
        ("bad.ulg.gz", None),
        ("-", Some(cut.as_path())),
    ] {
        let o = run_in(d, &noise_args(file, "gyro_rad", "out"), stdin);
        assert_eq!(o.status.code(), Some(2), "{file}: {}", stderr(&o));
        let err = stderr(&o);
        let name = if file == "-" { "<stdin>" } else { file };
        assert!(
            err.contains(name)
                && err.contains("stops here")
                && err.contains("damaged or cut short"),
            "{file}: {err}"
        );
        assert!(err.lines().count() <= 2, "one message: {err}");
        assert!(!d.join("out").exists(), "{file}: an output was left");
    }
}

/// A CSV log made here: a 3 Hz sine `ref` (deg/s), the array `g[0..2]` (the sine plus white
/// noise), the array `a[0..2]` and a throttle `thr` (white noise).
fn array_csv(dir: &Path) -> PathBuf {
    let path = dir.join("arr.csv");
    let mut text = String::from("t,ref,g[0],g[1],g[2],a[0],a[1],a[2],thr\n");
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for i in 0..4000 {
        let t = i as f64 / 200.0;
        let w = (2.0 * std::f64::consts::PI * 3.0 * t).sin();
        text.push_str(&format!(
            "{t},{},{},{},{},{},{},{},{}\n",
            10.0 * w,
            10.0 * w + next(),
            10.0 * w + next(),
            10.0 * w + next(),
            next(),
            next(),
            9.8 + next(),
            1000.0 + 100.0 * next()
        ));
    }
    std::fs::write(&path, text).unwrap();
    path
}

/// A platform file whose x gyro column is `x_column` (y and z: `g[1]`, `g[2]`).
fn platform(dir: &Path, x_column: &str) -> PathBuf {
    let path = dir.join(format!("p-{}.toml", x_column.replace(['[', ']'], "_")));
    let mut text =
        String::from("name = \"arr\"\nsample_rate_hz = 200.0\naxes = [\"x\", \"y\", \"z\"]\n");
    for (axis, col) in [("x", x_column), ("y", "g[1]"), ("z", "g[2]")] {
        text.push_str(&format!(
            "\n[[gyro]]\naxis = \"{axis}\"\ncolumn = \"{col}\"\ncolumn_unit = \"deg/s\"\n"
        ));
    }
    text.push_str("\n[filter]\nkind = \"pt1\"\npt1_cutoff_hz = 20.0\n");
    std::fs::write(&path, text).unwrap();
    path
}

/// `noise --columns g` is `--columns g[0],g[1],g[2]` (and `g[deg/s]` the same with the unit,
/// `g[0..2]` the range); the results agree exactly.
#[test]
fn a_bare_array_name_stands_for_its_elements_in_noise() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    array_csv(d);
    let run = |columns: &str, out: &str| {
        let o = run_in(
            d,
            &[
                "--json",
                "noise",
                "arr.csv",
                "--columns",
                columns,
                "--out",
                out,
            ],
            None,
        );
        assert!(o.status.success(), "{columns}: {}", stderr(&o));
        let mut v = json(&o.stdout);
        v.as_object_mut().unwrap().remove("out");
        v.to_string().replace(out, "OUT")
    };
    let reference = run("g[0],g[1],g[2]", "o0");
    assert!(reference.contains("g[2]"), "{reference}");
    for (k, spec) in ["g", "g[deg/s]", "g[0..2]", "g[..]"].iter().enumerate() {
        assert_eq!(
            run(spec, &format!("o{}", k + 1)),
            reference,
            "--columns {spec}"
        );
    }
    // Named twice once expanded: refused, as a column named twice is.
    let o = run_in(
        d,
        &["noise", "arr.csv", "--columns", "g,g[1]", "--out", "o9"],
        None,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("twice"), "{}", stderr(&o));
}

/// `delay`: `--signal g` is the three elements; `--reference g`, which must be one column,
/// is refused naming them.
#[test]
fn a_bare_array_name_in_delay_expands_the_signals_and_is_refused_as_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    array_csv(d);
    let base = [
        "--json",
        "delay",
        "arr.csv",
        "--reference",
        "ref",
        "--freqs",
        "3",
    ];
    let o = run_in(
        d,
        &[&base[..], &["--signal", "g", "--out", "o1"]].concat(),
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let bare = json(&o.stdout);
    let o = run_in(
        d,
        &[&base[..], &["--signal", "g[0],g[1],g[2]", "--out", "o2"]].concat(),
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let explicit = json(&o.stdout);
    let strip = |v: &serde_json::Value| v.to_string().replace("o1", "OUT").replace("o2", "OUT");
    assert_eq!(strip(&bare), strip(&explicit));
    let o = run_in(
        d,
        &[
            "delay",
            "arr.csv",
            "--reference",
            "g",
            "--signal",
            "g[1]",
            "--out",
            "o3",
        ],
        None,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("\"g\" names 3 columns (g[0], g[1], g[2])"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("o3").exists());
}

/// The commands that take one column per platform axis or per flag (`filter`, `tune`,
/// `identify`, `filter --throttle-column`) refuse a bare array name, naming its elements,
/// where they used to say the column was missing.
#[test]
fn a_bare_array_name_where_one_column_is_needed_is_refused_naming_the_elements() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    array_csv(d);
    let bare = platform(d, "g");
    let good = platform(d, "g[0]");
    let cases: Vec<Vec<&str>> = vec![
        vec![
            "filter",
            "arr.csv",
            "--platform",
            s(&bare),
            "--out",
            "f.csv",
        ],
        vec!["tune", "arr.csv", "--platform", s(&bare)],
        vec![
            "identify",
            "arr.csv",
            "--platform",
            s(&bare),
            "--true-rate",
            "g[0]",
            "--axis",
            "x",
        ],
        vec![
            "identify",
            "arr.csv",
            "--platform",
            s(&good),
            "--true-rate",
            "g",
            "--axis",
            "x",
        ],
        vec![
            "filter",
            "arr.csv",
            "--platform",
            s(&good),
            "--throttle-column",
            "a",
            "--report",
            "r.html",
            "--out",
            "f.csv",
        ],
    ];
    for args in &cases {
        let o = run_in(d, args, None);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains("names 3 columns"), "{args:?}: {err}");
        assert!(!d.join("f.csv").exists() && !d.join("r.html").exists());
    }
    // The same platform with one column per axis runs.
    let o = run_in(
        d,
        &[
            "filter",
            "arr.csv",
            "--platform",
            s(&good),
            "--out",
            "f.csv",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

/// A Parquet log on standard input is copied to a temporary file (removed afterwards) and
/// gives what the file gives; CSV on standard input still streams.
#[cfg(feature = "columnar")]
#[test]
fn parquet_and_csv_on_standard_input_read_as_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for f in ["sim.csv", "sim.parquet"] {
        let o = run_in(
            d,
            &["simulate", "--duration", "3", "--seed", "15", "--out", f],
            None,
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for f in ["sim.csv", "sim.parquet"] {
        let args = |log: &'static str, out: &'static str| -> Vec<&'static str> {
            vec!["noise", log, "--columns", "gyro_x,gyro_y", "--out", out]
        };
        let from_file = text(d, &args(f, "a"), None);
        let from_stdin = text(d, &args("-", "b"), Some(&d.join(f)));
        assert_eq!(from_stdin, from_file, "{f}");
    }
}
