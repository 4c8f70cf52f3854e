//! What an output path names, decided before anything is written: a regular file (or a new
//! name) is replaced atomically, a character device or FIFO is written straight through (that
//! is what `--out /dev/null` means), a symbolic link has its target replaced and stays a link;
//! a folder, a block device, a socket, or one of the run's own inputs is refused with exit
//! code 2, so nothing the user has is ever destroyed by a mistyped output.
//!
//! Inputs are compared by file identity (device and inode on Unix, via `same-file`), so
//! `./in.csv`, `dir/../in.csv` and hard or symbolic links to it are all recognized. Every
//! reader in [`super`] calls [`note_input`] when it opens a file.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::error::OutputError;

/// The regular files this run has read (see [`note_input`]).
static INPUTS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Records that this run reads `path`, so no output may replace it. Only regular files are
/// recorded: a FIFO or device is not replaced by an output anyway, and opening it again to
/// learn its identity could block or steal its data.
pub fn note_input(path: &Path) {
    if fs::metadata(path).is_ok_and(|m| m.is_file()) {
        let mut inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
        if !inputs.iter().any(|p| p == path) {
            inputs.push(path.to_path_buf());
        }
    }
}

/// The input `target` is the same file as, if any.
fn input_identical_to(target: &Path) -> Option<PathBuf> {
    let inputs = INPUTS.lock().unwrap_or_else(|e| e.into_inner());
    inputs
        .iter()
        .find(|input| same_file::is_same_file(input, target).unwrap_or(false))
        .cloned()
}

/// Where the bytes for an output go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// A regular file, new or existing (the final path, through any symbolic links):
    /// staged beside it and renamed over it.
    Replace(PathBuf),
    /// A character device or FIFO: opened for writing and written directly; not atomic, and
    /// never removed or replaced.
    Stream(PathBuf),
}

fn refused(path: &Path, why: impl Into<String>) -> OutputError {
    OutputError::Refused {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

/// Follows symbolic links from `path` to the name they finally point at (which need not exist
/// yet); a loop is refused.
fn follow_links(path: &Path) -> Result<PathBuf, OutputError> {
    let mut current = path.to_path_buf();
    for _ in 0..40 {
        match fs::symlink_metadata(&current) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = fs::read_link(&current).map_err(|cause| OutputError::Io {
                    path: current.clone(),
                    action: "read the symbolic link",
                    cause,
                })?;
                current = match current.parent() {
                    Some(parent) if link.is_relative() => parent.join(link),
                    _ => link,
                };
            }
            _ => return Ok(current),
        }
    }
    Err(refused(
        path,
        "the symbolic link does not resolve (a loop?); name a file",
    ))
}

/// Decides what writing the output `path` means (see the module docs).
pub fn resolve(path: &Path) -> Result<Target, OutputError> {
    let real = follow_links(path)?;
    let meta = match fs::metadata(&real) {
        Ok(m) => m,
        // A new name: nothing to protect.
        Err(_) => return Ok(Target::Replace(real)),
    };
    let kind = meta.file_type();
    if kind.is_dir() {
        return Err(refused(
            path,
            "is a folder; name a file inside it (this output is a single file)",
        ));
    }
    if kind.is_file() {
        if let Some(input) = input_identical_to(&real) {
            return Err(refused(
                path,
                format!(
                    "is the input {} (the same file); writing it would destroy the input: name another output",
                    input.display()
                ),
            ));
        }
        return Ok(Target::Replace(real));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_char_device() || kind.is_fifo() {
            return Ok(Target::Stream(real));
        }
        if kind.is_block_device() {
            return Err(refused(
                path,
                "is a block device (a disk); gyroaid does not write to disks: name a file",
            ));
        }
    }
    Err(refused(
        path,
        "is neither a file, a character device nor a FIFO (a socket?); name a file",
    ))
}

/// Opens a [`Target::Stream`] for writing (without creating or truncating anything).
pub fn open_stream(path: &Path) -> Result<fs::File, OutputError> {
    fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|cause| OutputError::Io {
            path: path.to_path_buf(),
            action: "open for writing",
            cause,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_are_refused_and_new_names_replaced() {
        let dir = tempfile::tempdir().unwrap();
        assert!(matches!(
            resolve(dir.path()),
            Err(OutputError::Refused { .. })
        ));
        let new = dir.path().join("new.csv");
        assert_eq!(resolve(&new).unwrap(), Target::Replace(new));
    }

    #[cfg(unix)]
    #[test]
    fn links_are_followed_to_their_target() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("real.csv");
        fs::write(&file, "x").unwrap();
        let link = dir.path().join("link.csv");
        std::os::unix::fs::symlink("real.csv", &link).unwrap();
        assert_eq!(resolve(&link).unwrap(), Target::Replace(file.clone()));
        let dangling = dir.path().join("dangling.csv");
        std::os::unix::fs::symlink("later.csv", &dangling).unwrap();
        assert_eq!(
            resolve(&dangling).unwrap(),
            Target::Replace(dir.path().join("later.csv"))
        );
        let looped = dir.path().join("loop");
        std::os::unix::fs::symlink("loop", &looped).unwrap();
        assert!(resolve(&looped).is_err());
    }

    #[test]
    fn an_input_is_never_an_output() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.csv");
        fs::write(&input, "t\n0\n").unwrap();
        note_input(&input);
        let spelled = dir.path().join(".").join("in.csv");
        assert!(matches!(
            resolve(&spelled),
            Err(OutputError::Refused { .. })
        ));
    }
}
