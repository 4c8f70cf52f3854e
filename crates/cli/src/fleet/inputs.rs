//! The logs of a multi-log run: the arguments expanded (folders to the logs in them, quoted
//! globs in-process), each log's format told by its content, and one result-folder name per
//! log, unique within the run.

use std::collections::HashSet;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use crate::io::exit::UsageError;
use crate::io::flight::sniff;

/// One log of the run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogInput {
    /// The log as given or as found in a folder or by a glob (`flights/a.ulg`): the `log`
    /// column of the summary.
    pub name: String,
    /// Its result folder's name under `--out` (`a`, or `a-2` after another `a`).
    pub stem: String,
}

/// Whether an argument is a glob pattern rather than a path: it names no existing file and
/// has a wildcard.
fn is_glob(arg: &str) -> bool {
    !Path::new(arg).exists() && arg.contains(['*', '?', '['])
}

/// Whether `arg` asks for a run over several logs on its own: a folder or a glob.
pub fn is_many(arg: &str) -> bool {
    Path::new(arg).is_dir() || is_glob(arg)
}

/// The format of a log by its content, as the readers tell it: `ulog`, `blackbox`, `csv.gz`
/// (gzip magic bytes), else `csv`; `None` when the file cannot be read.
pub fn format_of(path: &Path) -> Option<&'static str> {
    if let Some(f) = sniff(path) {
        return Some(match f {
            gyroaid_logs::Format::Ulog => "ulog",
            gyroaid_logs::Format::Blackbox => "blackbox",
        });
    }
    let mut head = [0u8; 2];
    let mut file = std::fs::File::open(path).ok()?;
    let n = file.read(&mut head).ok()?;
    Some(if n == 2 && head == [0x1f, 0x8b] {
        "csv.gz"
    } else {
        "csv"
    })
}

/// Whether a file found in a folder is a log: a flight log or gzip by content, else CSV text
/// by its name (`.csv`, `.tsv`, `.txt`, any of them `.gz`); README files and the like are not.
fn is_log_file(path: &Path) -> bool {
    match format_of(path) {
        None => false,
        Some("ulog" | "blackbox" | "csv.gz") => true,
        Some(_) => {
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().to_ascii_lowercase())
                .unwrap_or_default();
            [".csv", ".tsv", ".txt"].iter().any(|e| name.ends_with(e))
        }
    }
}

/// The logs the arguments name, in order: a file as given; a folder's logs (not its
/// subfolders, not hidden files), sorted by name; a glob's matches, sorted (every matching
/// file: a broken one becomes a failed row, not a silent omission). A log named twice counts
/// once.
pub fn expand(args: &[String]) -> Result<Vec<PathBuf>, UsageError> {
    let mut out: Vec<PathBuf> = Vec::new();
    let mut seen: HashSet<PathBuf> = HashSet::new();
    let mut push = |p: PathBuf, out: &mut Vec<PathBuf>| {
        let key = std::fs::canonicalize(&p).unwrap_or_else(|_| p.clone());
        if seen.insert(key) {
            out.push(p);
        }
    };
    for arg in args {
        if arg == "-" {
            return Err(UsageError(
                "standard input (`-`) can be one log only; with several logs, name files".into(),
            ));
        }
        let path = Path::new(arg);
        if path.is_dir() {
            let entries = std::fs::read_dir(path)
                .map_err(|e| UsageError(format!("{arg}: cannot list the folder: {e}")))?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| {
                    p.is_file()
                        && !p
                            .file_name()
                            .is_some_and(|n| n.to_string_lossy().starts_with('.'))
                        && is_log_file(p)
                })
                .collect();
            if found.is_empty() {
                return Err(UsageError(format!(
                    "{arg}: the folder holds no log (CSV, .gz, ULog or blackbox files)"
                )));
            }
            found.sort();
            for p in found {
                push(p, &mut out);
            }
        } else if is_glob(arg) {
            let matches = glob::glob(arg)
                .map_err(|e| UsageError(format!("{arg}: not a valid glob pattern: {e}")))?;
            let mut found: Vec<PathBuf> = matches
                .filter_map(|m| m.ok())
                .filter(|p| p.is_file())
                .collect();
            if found.is_empty() {
                return Err(UsageError(format!("{arg}: no file matches the pattern")));
            }
            found.sort();
            for p in found {
                push(p, &mut out);
            }
        } else {
            push(path.to_path_buf(), &mut out);
        }
    }
    Ok(out)
}

/// The result-folder name of a log: its file name without `.gz` and the extension before
/// (`a.csv.gz` → `a`), `log` if nothing is left.
fn stem_of(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = name
        .strip_suffix(".gz")
        .or_else(|| name.strip_suffix(".GZ"))
        .unwrap_or(&name);
    let stem = match name.rsplit_once('.') {
        Some((s, _)) if !s.is_empty() => s,
        _ => name,
    };
    if stem.is_empty() {
        "log".into()
    } else {
        stem.to_string()
    }
}

/// The logs with their result folders: the stem, then `-2`, `-3`, … for the second and
/// later logs of the same stem, in order. Compared without case, so the folders stay apart
/// on case-insensitive file systems too.
pub fn with_stems(paths: Vec<PathBuf>) -> Vec<LogInput> {
    // Every log's plain stem is reserved, so that a numbered name never takes a later log's.
    let reserved: HashSet<String> = paths.iter().map(|p| stem_of(p).to_lowercase()).collect();
    let mut used: HashSet<String> = HashSet::new();
    paths
        .into_iter()
        .map(|p| {
            let base = stem_of(&p);
            let mut stem = base.clone();
            let mut k = 2;
            while used.contains(&stem.to_lowercase()) {
                stem = format!("{base}-{k}");
                k += 1;
                if reserved.contains(&stem.to_lowercase()) {
                    stem = base.clone();
                }
            }
            used.insert(stem.to_lowercase());
            LogInput {
                name: p.display().to_string(),
                stem,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stems_drop_compression_and_extension() {
        assert_eq!(stem_of(Path::new("a/b.csv.gz")), "b");
        assert_eq!(stem_of(Path::new("flight.ulg")), "flight");
        assert_eq!(stem_of(Path::new("LOG00001.BFL")), "LOG00001");
        assert_eq!(stem_of(Path::new(".csv")), ".csv");
        assert_eq!(stem_of(Path::new("noext")), "noext");
    }

    #[test]
    fn equal_stems_get_numbered_in_order_and_never_collide() {
        let paths: Vec<PathBuf> = ["x/a.csv", "y/a.csv.gz", "a-2.csv", "z/A.ulg"]
            .iter()
            .map(PathBuf::from)
            .collect();
        let stems: Vec<String> = with_stems(paths).into_iter().map(|l| l.stem).collect();
        assert_eq!(stems, ["a", "a-3", "a-2", "A-4"]);
        let unique: HashSet<String> = stems.iter().map(|s| s.to_lowercase()).collect();
        assert_eq!(unique.len(), stems.len());
    }
}
