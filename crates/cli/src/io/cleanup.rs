//! Nothing left behind when a run is interrupted: a journal of what the run has on disk that
//! is not final yet (staged temporary files, files it moved aside, files it placed, folders it
//! created), undone by a signal handler on SIGINT, SIGTERM and SIGHUP before the process exits
//! with `128 + signal`; and a sweep, at the next run into the same folder, of what a process
//! that could not clean up (SIGKILL, power loss) left there.
//!
//! Every change to the disk that the journal describes is made while holding its lock
//! ([`with_journal`]), so the handler always sees a state it can undo. Only renames and
//! removals happen under the lock; the writing itself does not.
//!
//! Temporary names are `.NAME.<pid>.<n>.tmp` (a staged file) and `.NAME.<pid>.<n>.old` (a file
//! moved aside while its replacement is placed). The sweep removes the `.tmp` files of
//! processes that no longer run and puts an `.old` file back when `NAME` is missing (the
//! process died between moving it aside and placing the new one), else removes it.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What undoing one journal entry means.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Undo {
    /// Remove a temporary file.
    RemoveFile(PathBuf),
    /// Put the file moved aside (`backup`) back at `target`.
    Restore {
        /// The `.old` name.
        backup: PathBuf,
        /// Where it came from.
        target: PathBuf,
    },
    /// Remove a folder the run created (if empty).
    RemoveDir(PathBuf),
}

impl Undo {
    fn run(&self) {
        match self {
            Undo::RemoveFile(p) => {
                let _ = fs::remove_file(p);
            }
            Undo::Restore { backup, target } => {
                let _ = fs::rename(backup, target);
            }
            Undo::RemoveDir(p) => {
                let _ = fs::remove_dir(p);
            }
        }
    }
}

/// The entries, in the order they were made; undone last first.
#[derive(Debug, Default)]
pub struct Journal {
    entries: Vec<(u64, Undo)>,
    next: u64,
}

impl Journal {
    /// Records an entry; returns its key for [`Journal::remove`].
    pub fn add(&mut self, undo: Undo) -> u64 {
        self.next += 1;
        self.entries.push((self.next, undo));
        self.next
    }

    /// Forgets an entry (it was done, undone or is final).
    pub fn remove(&mut self, key: u64) {
        self.entries.retain(|(k, _)| *k != key);
    }

    fn undo_all(&mut self) {
        for (_, undo) in self.entries.drain(..).rev() {
            undo.run();
        }
    }
}

static JOURNAL: Mutex<Journal> = Mutex::new(Journal {
    entries: Vec::new(),
    next: 0,
});

/// Runs `f` with the journal locked: the disk changes `f` makes and the entries it records are
/// one step for the signal handler.
pub fn with_journal<R>(f: impl FnOnce(&mut Journal) -> R) -> R {
    let mut journal = JOURNAL.lock().unwrap_or_else(|e| e.into_inner());
    f(&mut journal)
}

/// Installs the handler for SIGINT, SIGTERM and SIGHUP (once, from `main`): it undoes the
/// journal and exits with `128 + signal`, as a shell reports a process killed by it.
pub fn install_signal_handler() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        use signal_hook::iterator::Signals;
        let Ok(mut signals) = Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return;
        };
        let _ = std::thread::Builder::new()
            .name("gyroaid-signals".into())
            .spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    // Held until exit: no step of the run starts after the undo.
                    let mut journal = JOURNAL.lock().unwrap_or_else(|e| e.into_inner());
                    journal.undo_all();
                    std::process::exit(128 + signal);
                }
            });
    }
}

/// `(NAME, pid, is_backup)` of a temporary name made by [`temp_name`], else `None`.
fn parse_temp_name(file_name: &str) -> Option<(&str, u32, bool)> {
    let rest = file_name.strip_prefix('.')?;
    let (rest, backup) = if let Some(r) = rest.strip_suffix(".tmp") {
        (r, false)
    } else {
        (rest.strip_suffix(".old")?, true)
    };
    let (rest, n) = rest.rsplit_once('.')?;
    n.parse::<u64>().ok()?;
    let (name, pid) = rest.rsplit_once('.')?;
    let pid = pid.parse::<u32>().ok()?;
    (!name.is_empty()).then_some((name, pid, backup))
}

/// The temporary name of `name` for this process: `.NAME.<pid>.<n>.tmp` (or `.old`).
pub fn temp_name(name: &str, n: u64, backup: bool) -> String {
    let ext = if backup { "old" } else { "tmp" };
    format!(".{name}.{}.{n}.{ext}", std::process::id())
}

/// Whether process `pid` is running; `None` where that cannot be told (no `/proc`).
fn process_alive(pid: u32) -> Option<bool> {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return None;
    }
    Some(proc.join(pid.to_string()).exists())
}

/// Removes (or, for a file moved aside whose name is free, restores) the temporary files that
/// processes no longer running left in `dir`. Returns how many it handled.
pub fn sweep_stale(dir: &Path) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let own = std::process::id();
    let mut handled = 0;
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some((name, pid, backup)) = file_name.to_str().and_then(parse_temp_name) else {
            continue;
        };
        if pid == own || process_alive(pid) != Some(false) {
            continue;
        }
        let path = entry.path();
        with_journal(|_| {
            let target = dir.join(name);
            if backup && fs::symlink_metadata(&target).is_err() {
                let _ = fs::rename(&path, &target);
            } else {
                let _ = fs::remove_file(&path);
            }
        });
        handled += 1;
    }
    handled
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temp_names_parse_back() {
        let name = temp_name("psd.csv", 7, false);
        assert_eq!(
            parse_temp_name(&name),
            Some(("psd.csv", std::process::id(), false))
        );
        assert_eq!(parse_temp_name(".a.b.12.3.old"), Some(("a.b", 12, true)));
        for not_ours in [
            ".a.tmp",
            "a.1.2.tmp",
            ".a.x.2.tmp",
            "..1.2.tmp",
            ".a.1.2.txt",
        ] {
            assert_eq!(parse_temp_name(not_ours), None, "{not_ours}");
        }
    }

    #[test]
    fn stale_files_of_dead_processes_are_swept() {
        if process_alive(1).is_none() {
            eprintln!("skipped: no /proc to tell running processes");
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        // A pid above the kernel's limit (2^22) never runs.
        let dead = 4_194_305_u32;
        fs::write(dir.path().join(format!(".a.csv.{dead}.0.tmp")), "half").unwrap();
        fs::write(dir.path().join(format!(".b.csv.{dead}.1.old")), "old b").unwrap();
        fs::write(dir.path().join("c.csv"), "new c").unwrap();
        fs::write(dir.path().join(format!(".c.csv.{dead}.2.old")), "old c").unwrap();
        let mine = dir.path().join(temp_name("d.csv", 3, false));
        fs::write(&mine, "mine").unwrap();
        assert_eq!(sweep_stale(dir.path()), 3);
        let mut names: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        let own = mine.file_name().unwrap().to_string_lossy().into_owned();
        assert_eq!(names, vec![own, "b.csv".to_string(), "c.csv".to_string()]);
        assert_eq!(
            fs::read_to_string(dir.path().join("b.csv")).unwrap(),
            "old b"
        );
        assert_eq!(
            fs::read_to_string(dir.path().join("c.csv")).unwrap(),
            "new c"
        );
    }
}
