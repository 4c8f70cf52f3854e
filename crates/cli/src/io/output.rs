//! Where a command's outputs go: every file a run writes, in any folders, and at most one data
//! stream on standard output (`--out -`), as one transaction ([`Outputs`]).
//!
//! The layers below: [`super::atomic`] stages files and renames them into place, folder by
//! folder; [`super::csv_out`] and [`super::json`] are the formats. A command stages everything
//! it writes here and calls [`Outputs::commit`] once, after its last computation: a run that
//! fails leaves nothing behind, and no reader sees half a file.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::atomic::OutputDir;
use super::columnar_out::TableFormat;
use super::error::OutputError;
use super::sink::TableSink;

/// Whether an output path is `-`, standard output.
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// The one writer of standard output: every byte the CLI prints goes through here. A full
/// disk is an [`OutputError`] (exit code 3); a closed pipe too, which `main` turns into a
/// quiet exit ([`is_broken_pipe`]) — never a panic as with `print!`.
pub fn write_stdout(
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let stdout = std::io::stdout();
    let mut lock = std::io::BufWriter::with_capacity(1 << 20, stdout.lock());
    write(&mut lock)
        .and_then(|_| lock.flush())
        .map_err(|cause| OutputError::Io {
            path: PathBuf::from("<stdout>"),
            action: "write",
            cause,
        })
}

/// Writes text to standard output ([`write_stdout`]).
pub fn print_text(text: &str) -> Result<(), OutputError> {
    write_stdout(|w| w.write_all(text.as_bytes()))
}

/// Whether an error is standard output's reader having gone away (`gyroaid … | head -1`).
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        matches!(
            cause.downcast_ref::<OutputError>(),
            Some(OutputError::Io { path, cause, .. })
                if path.as_os_str() == "<stdout>" && cause.kind() == std::io::ErrorKind::BrokenPipe
        )
    })
}

/// Whether a path names a gzip file (`.gz`).
pub fn is_gzip(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"))
}

/// Runs `write` on `w`, through a gzip encoder when `gzip`.
fn write_maybe_gzip(
    w: &mut dyn Write,
    gzip: bool,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    if gzip {
        let mut enc = flate2::write::GzEncoder::new(w, flate2::Compression::fast());
        write(&mut enc)?;
        enc.finish()?.flush()
    } else {
        write(w)
    }
}

/// A file's name and its folder (`.` for a bare name).
fn split_path(path: &Path) -> Result<(String, PathBuf), OutputError> {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| OutputError::BadName {
            name: path.display().to_string(),
        })?
        .to_string();
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((name, parent))
}

/// A refusal named as the user typed the path, not as `./name`.
fn named_as_typed(e: OutputError, path: &Path) -> OutputError {
    match e {
        OutputError::Refused { why, .. } => OutputError::Refused {
            path: path.to_path_buf(),
            why,
        },
        e => e,
    }
}

/// The outputs of one run: files staged in their folders' [`OutputDir`]s, nothing visible
/// until [`Outputs::commit`]; dropped without a commit (an error), every staged file and every
/// folder the run created are removed.
///
/// Files in one folder are renamed together (all or nothing, see [`OutputDir::commit`]);
/// folders are committed one after the other, so only a rename failing in a second folder,
/// after the first was committed, could leave part of the outputs.
#[derive(Debug, Default)]
pub struct Outputs {
    dirs: Vec<OutputDir>,
}

impl Drop for Outputs {
    /// Folders are dropped last-begun first: a folder begun inside another (a multi-log run's
    /// `<out>/<stem>/` after `<out>`) is removed before its parent, which can then go too.
    fn drop(&mut self) {
        while let Some(dir) = self.dirs.pop() {
            drop(dir);
        }
    }
}

impl Outputs {
    /// Nothing staged yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The output folder `dir` (created if missing, removed again if the run fails), to stage
    /// files into by name.
    pub fn folder(&mut self, dir: &Path) -> Result<&mut OutputDir, OutputError> {
        if is_stdout(dir) {
            return Err(OutputError::Refused {
                path: dir.to_path_buf(),
                why: "standard output cannot hold a folder of files; name a folder".into(),
            });
        }
        let index = match self.dirs.iter().position(|d| d.path() == dir) {
            Some(i) => i,
            None => {
                self.dirs.push(OutputDir::begin(dir)?);
                self.dirs.len() - 1
            }
        };
        Ok(&mut self.dirs[index])
    }

    /// Stages the file `path` (in any folder), written by `write`.
    pub fn write(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        let (name, parent) = split_path(path)?;
        self.folder(&parent)?
            .write(&name, write)
            .map_err(|e| named_as_typed(e, path))
    }

    /// Stages `bytes` as the file `path`.
    pub fn write_bytes(&mut self, path: &Path, bytes: &[u8]) -> Result<PathBuf, OutputError> {
        self.write(path, |w| w.write_all(bytes))
    }

    /// The data a command was asked for with `--out PATH`: staged as the file `path`, or, for
    /// `-`, written to standard output now (stage the other outputs first, so that an error
    /// in them leaves standard output empty). A name ending in `.gz` is gzip-compressed.
    pub fn write_data(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
    ) -> Result<(), OutputError> {
        let gzip = is_gzip(path);
        if is_stdout(path) {
            write_stdout(|w| write_maybe_gzip(w, gzip, write))
        } else {
            self.write(path, |w| write_maybe_gzip(w, gzip, write))
                .map(|_| ())
        }
    }

    /// Takes over the staged files of `other` (one log of a multi-log run, [`crate::fleet`]):
    /// they are committed, or removed, with this transaction's.
    pub fn absorb(&mut self, mut other: Outputs) {
        self.dirs.append(&mut other.dirs);
    }

    /// Where the staged files will be once committed.
    pub fn staged_paths(&self) -> Vec<PathBuf> {
        self.dirs.iter().flat_map(|d| d.staged_paths()).collect()
    }

    /// A table asked for with `--out PATH` in a columnar format ([`TableFormat`], chosen by
    /// the extension): staged as the file `path`, `fill` handing its rows to the format's
    /// [`TableSink`]. Refused for standard output, and (for `.npy`, which seeks back) for a
    /// device or FIFO; without the `columnar` feature, refused with a note saying so.
    pub fn write_table(
        &mut self,
        path: &Path,
        format: TableFormat,
        fill: impl FnOnce(&mut dyn TableSink) -> Result<(), OutputError>,
    ) -> Result<(), OutputError> {
        if is_stdout(path) {
            return Err(OutputError::Refused {
                path: path.to_path_buf(),
                why: format!(
                    "a {} table is written to a file, not standard output",
                    format.name()
                ),
            });
        }
        #[cfg(feature = "columnar")]
        {
            let (name, parent) = split_path(path)?;
            self.folder(&parent)?
                .write_seekable(&name, format.needs_seek(), |w| {
                    let mut sink = super::columnar_out::sink(format, path, w);
                    fill(sink.as_mut())
                        .and_then(|()| sink.finish())
                        .map_err(std::io::Error::other)
                })
                .map(|_| ())
                .map_err(|e| named_as_typed(e, path))
        }
        #[cfg(not(feature = "columnar"))]
        {
            let _ = fill;
            Err(OutputError::Refused {
                path: path.to_path_buf(),
                why: format!(
                    "this gyroaid was built without the `columnar` feature, so it cannot write {}; name a .csv output",
                    format.name()
                ),
            })
        }
    }

    /// Renames every staged file into place; returns their paths.
    pub fn commit(self) -> Result<Vec<PathBuf>, OutputError> {
        self.commit_then(|_| Ok(()))
    }

    /// Renames every staged file into place, then runs `after` (printing the result): if it
    /// fails (standard output full or closed), every file placed is removed again and the
    /// files they replaced are put back, so an exit code 3 leaves nothing behind.
    ///
    /// The output folders are locked, in one order, from placing to the end: a second run
    /// committing into the same folder waits, and each folder ends as the complete output of
    /// one run.
    pub fn commit_then(
        mut self,
        after: impl FnOnce(&[PathBuf]) -> Result<(), OutputError>,
    ) -> Result<Vec<PathBuf>, OutputError> {
        let mut folders: Vec<PathBuf> = self
            .dirs
            .iter()
            .map(|d| std::fs::canonicalize(d.path()).unwrap_or_else(|_| d.path().to_path_buf()))
            .collect();
        folders.sort();
        folders.dedup();
        let _locks: Vec<_> = folders
            .iter()
            .filter_map(|f| super::atomic::lock_folder(f))
            .collect();
        for i in 0..self.dirs.len() {
            if let Err(e) = self.dirs[i].place() {
                for d in &mut self.dirs[..i] {
                    d.rollback();
                }
                return Err(e); // Drop removes the staged files and the new folders.
            }
        }
        let placed: Vec<PathBuf> = self.dirs.iter().flat_map(|d| d.placed_paths()).collect();
        if let Err(e) = after(&placed) {
            for d in &mut self.dirs {
                d.rollback();
            }
            return Err(e);
        }
        Ok(self.dirs.iter_mut().flat_map(|d| d.finalize()).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_in_several_folders_appear_together_or_not_at_all() {
        let root = tempfile::tempdir().unwrap();
        let a = root.path().join("a/x.csv");
        let b = root.path().join("b/c/y.html");
        {
            let mut out = Outputs::new();
            out.write_data(&a, |w| w.write_all(b"1\n")).unwrap();
            out.write_bytes(&b, b"<p>").unwrap();
            // Dropped without a commit, as after an error.
        }
        assert!(!root.path().join("a").exists() && !root.path().join("b").exists());
        let mut out = Outputs::new();
        out.write_data(&a, |w| w.write_all(b"1\n")).unwrap();
        out.write_bytes(&b, b"<p>").unwrap();
        assert!(!a.exists());
        assert_eq!(out.commit().unwrap().len(), 2);
        assert_eq!(std::fs::read(&a).unwrap(), b"1\n");
        assert_eq!(std::fs::read(&b).unwrap(), b"<p>");
    }

    #[test]
    fn gz_names_are_compressed() {
        let root = tempfile::tempdir().unwrap();
        let path = root.path().join("x.csv.gz");
        let mut out = Outputs::new();
        out.write_data(&path, |w| w.write_all(b"t[s]\n0\n"))
            .unwrap();
        out.commit().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[..2], &[0x1f, 0x8b]);
        let mut text = String::new();
        std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(&bytes[..]), &mut text)
            .unwrap();
        assert_eq!(text, "t[s]\n0\n");
    }
}
