//! Atomic writes: a failed run leaves no file behind, and no reader ever sees half a file.
//!
//! Every output is written to a temporary file in the same folder as its target (so the final
//! rename stays on one file system and is atomic), flushed and `fsync`ed, then renamed over the
//! target; the folder is `fsync`ed after the rename so the new name survives a crash. Until then
//! a guard owns the temporary file and removes it when dropped, on errors and panics alike.
//!
//! [`OutputDir`] extends this to a set of files: all are staged first and renamed into place
//! only by [`OutputDir::commit`], so a run that fails half-way through its outputs leaves the
//! folder as it was (and removes the folder itself if the run created it).
//!
//! This is the bottom layer of the output side: it knows bytes, not formats. The formats add
//! their own staging methods to [`OutputDir`] (`write_json` in [`super::json`], `write_csv` and
//! `write_columns` in [`super::csv_out`]), and [`super::output`] makes one transaction of the
//! folders and files a command writes.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::error::OutputError;

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A unique temporary name beside `target`: `.<name>.<pid>.<n>.tmp`.
fn temp_path_for(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let temp = format!(".{name}.{}.{n}.tmp", std::process::id());
    target.with_file_name(temp)
}

fn io_error<'a>(
    path: &'a Path,
    action: &'static str,
) -> impl FnOnce(io::Error) -> OutputError + 'a {
    move |cause| OutputError::Io {
        path: path.to_path_buf(),
        action,
        cause,
    }
}

/// Makes a rename durable: `fsync` of the folder holding `path` (ignored where folders cannot
/// be opened, as on some platforms).
fn sync_parent(path: &Path) {
    if let Some(parent) = path.parent() {
        let parent = if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        };
        if let Ok(dir) = File::open(parent) {
            let _ = dir.sync_all();
        }
    }
}

/// A file being written atomically: write to it, then [`AtomicFile::commit`]; dropped without
/// a commit it removes its temporary file and the target is untouched.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `target` (its folder must exist).
    pub fn create(target: impl AsRef<Path>) -> Result<AtomicFile, OutputError> {
        let target = target.as_ref().to_path_buf();
        let temp = temp_path_for(&target);
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
            .map_err(io_error(&target, "create"))?;
        Ok(AtomicFile {
            target,
            temp,
            writer: Some(BufWriter::with_capacity(1 << 20, file)),
        })
    }

    /// The final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flushes and syncs the temporary file, leaving it staged under its temporary name;
    /// returns the temporary path. Used by [`OutputDir`], which renames later.
    fn finish_staged(&mut self) -> Result<PathBuf, OutputError> {
        let writer = self.writer.take().expect("an AtomicFile is finished once");
        let file = writer
            .into_inner()
            .map_err(|e| io_error(&self.target, "write")(e.into_error()))?;
        file.sync_all().map_err(io_error(&self.target, "sync"))?;
        Ok(self.temp.clone())
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        let temp = self.finish_staged()?;
        fs::rename(&temp, &self.target).map_err(io_error(&self.target, "rename into place"))?;
        sync_parent(&self.target);
        // Renamed: nothing left for Drop to remove.
        self.temp = PathBuf::new();
        Ok(self.target.clone())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer.as_mut().expect("write after finish").write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        self.writer
            .as_mut()
            .expect("write after finish")
            .write_all(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.writer.as_mut().map_or(Ok(()), |w| w.flush())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        drop(self.writer.take());
        if !self.temp.as_os_str().is_empty() {
            let _ = fs::remove_file(&self.temp);
        }
    }
}

/// Writes `target` atomically with `write`; on any error nothing is left behind.
pub fn write_atomic(
    target: impl AsRef<Path>,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<PathBuf, OutputError> {
    let target = target.as_ref();
    let mut file = AtomicFile::create(target)?;
    write(&mut file).map_err(io_error(target, "write"))?;
    file.commit()
}

/// `bytes` written to a staged `target`, not yet committed: it appears on
/// [`AtomicFile::commit`] (after the other outputs of a command are ready), and dropping it
/// leaves nothing behind.
pub fn stage_bytes(target: impl AsRef<Path>, bytes: &[u8]) -> Result<AtomicFile, OutputError> {
    let target = target.as_ref();
    let mut file = AtomicFile::create(target)?;
    file.write_all(bytes).map_err(io_error(target, "write"))?;
    Ok(file)
}

/// Writes `bytes` to `target` atomically.
pub fn write_bytes_atomic(target: impl AsRef<Path>, bytes: &[u8]) -> Result<PathBuf, OutputError> {
    write_atomic(target, |w| w.write_all(bytes))
}

/// Checks that `name` is a relative path of plain components (no `..`, no root).
fn check_name(name: &str) -> Result<PathBuf, OutputError> {
    let path = PathBuf::from(name);
    let plain = !name.is_empty() && path.components().all(|c| matches!(c, Component::Normal(_)));
    if plain {
        Ok(path)
    } else {
        Err(OutputError::BadName {
            name: name.to_string(),
        })
    }
}

#[derive(Debug)]
struct Staged {
    temp: PathBuf,
    target: PathBuf,
}

/// An output folder written as one transaction: files are staged with [`OutputDir::write`]
/// (and friends) and appear only at [`OutputDir::commit`]. Dropped without a commit (an error,
/// a panic), it removes every staged file and the folders it created.
///
/// Commit renames each staged file into place, keeping any file it replaces under a backup
/// name until all renames succeeded; if one fails, the files already placed are removed and
/// the replaced ones restored, so the folder is as before the run.
#[derive(Debug)]
pub struct OutputDir {
    dir: PathBuf,
    /// Folders this transaction created, outermost first.
    created: Vec<PathBuf>,
    staged: Vec<Staged>,
    committed: bool,
}

impl OutputDir {
    /// Opens (creating if needed) the output folder `dir`.
    pub fn begin(dir: impl AsRef<Path>) -> Result<OutputDir, OutputError> {
        let dir = dir.as_ref().to_path_buf();
        let mut out = OutputDir {
            dir: dir.clone(),
            created: Vec::new(),
            staged: Vec::new(),
            committed: false,
        };
        out.create_dirs(&dir)?;
        Ok(out)
    }

    fn create_dirs(&mut self, dir: &Path) -> Result<(), OutputError> {
        let mut missing = Vec::new();
        let mut d = dir;
        while !d.as_os_str().is_empty() && !d.exists() {
            missing.push(d.to_path_buf());
            match d.parent() {
                Some(p) => d = p,
                None => break,
            }
        }
        for m in missing.into_iter().rev() {
            fs::create_dir(&m).map_err(io_error(&m, "create the folder"))?;
            self.created.push(m);
        }
        Ok(())
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Where `name` will be once committed.
    pub fn target(&self, name: &str) -> Result<PathBuf, OutputError> {
        Ok(self.dir.join(check_name(name)?))
    }

    /// Stages the file `name` (a relative path inside the folder), written by `write`.
    pub fn write(
        &mut self,
        name: &str,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        let target = self.target(name)?;
        if let Some(parent) = target.parent() {
            let parent = parent.to_path_buf();
            self.create_dirs(&parent)?;
        }
        if self.staged.iter().any(|s| s.target == target) {
            return Err(OutputError::BadName {
                name: format!("{name} (written twice)"),
            });
        }
        let mut file = AtomicFile::create(&target)?;
        write(&mut file).map_err(io_error(&target, "write"))?;
        let temp = file.finish_staged()?;
        // The transaction owns the temporary file from here.
        file.temp = PathBuf::new();
        self.staged.push(Staged {
            temp,
            target: target.clone(),
        });
        Ok(target)
    }

    /// Stages `bytes` as `name`.
    pub fn write_bytes(&mut self, name: &str, bytes: &[u8]) -> Result<PathBuf, OutputError> {
        self.write(name, |w| w.write_all(bytes))
    }

    /// Renames every staged file into place; returns their paths. See the type's docs for
    /// what happens when a rename fails.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, OutputError> {
        let mut placed: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
        let mut failure = None;
        for s in &self.staged {
            let backup = if s.target.exists() {
                let backup = temp_path_for(&s.target);
                if let Err(e) = fs::rename(&s.target, &backup) {
                    failure = Some(io_error(&s.target, "move the old file aside")(e));
                    break;
                }
                Some(backup)
            } else {
                None
            };
            if let Err(e) = fs::rename(&s.temp, &s.target) {
                if let Some(b) = &backup {
                    let _ = fs::rename(b, &s.target);
                }
                failure = Some(io_error(&s.target, "rename into place")(e));
                break;
            }
            placed.push((s.target.clone(), backup));
        }
        if let Some(err) = failure {
            for (target, backup) in placed.into_iter().rev() {
                let _ = fs::remove_file(&target);
                if let Some(b) = backup {
                    let _ = fs::rename(b, &target);
                }
            }
            return Err(err); // Drop removes the remaining temporary files and new folders.
        }
        for (_, backup) in &placed {
            if let Some(b) = backup {
                let _ = fs::remove_file(b);
            }
        }
        for (target, _) in &placed {
            sync_parent(target);
        }
        self.committed = true;
        Ok(placed.into_iter().map(|(t, _)| t).collect())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        for s in &self.staged {
            let _ = fs::remove_file(&s.temp);
        }
        for d in self.created.iter().rev() {
            // Only empty folders go; anything else there was not ours.
            let _ = fs::remove_dir(d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn atomic_file_appears_only_on_commit() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a.csv");
        let mut f = AtomicFile::create(&target).unwrap();
        f.write_all(b"x\n").unwrap();
        assert!(!target.exists());
        f.commit().unwrap();
        assert_eq!(fs::read(&target).unwrap(), b"x\n");
        assert_eq!(names(dir.path()), vec!["a.csv"]);
    }

    #[test]
    fn failed_write_leaves_nothing_and_keeps_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a.csv");
        fs::write(&target, b"old").unwrap();
        let err = write_atomic(&target, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("disk full"))
        });
        assert!(err.unwrap_err().to_string().contains("disk full"));
        assert_eq!(fs::read(&target).unwrap(), b"old");
        assert_eq!(names(dir.path()), vec!["a.csv"]);
    }

    #[test]
    fn output_dir_is_all_or_nothing() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("run/out");
        {
            let mut tx = OutputDir::begin(&out).unwrap();
            tx.write_bytes("a.json", b"{}").unwrap();
            tx.write_bytes("figs/b.svg", b"<svg/>").unwrap();
            // Dropped without commit, as after an error.
        }
        assert!(
            !root.path().join("run").exists(),
            "created folders are removed"
        );

        let mut tx = OutputDir::begin(&out).unwrap();
        tx.write_bytes("a.json", b"{}").unwrap();
        tx.write_bytes("figs/b.svg", b"<svg/>").unwrap();
        assert!(!out.join("a.json").exists() && !out.join("figs/b.svg").exists());
        let placed = tx.commit().unwrap();
        assert_eq!(placed.len(), 2);
        assert_eq!(names(&out), vec!["a.json", "figs"]);
        assert_eq!(names(&out.join("figs")), vec!["b.svg"]);
    }

    #[test]
    fn names_must_stay_inside_the_folder() {
        let root = tempfile::tempdir().unwrap();
        let mut tx = OutputDir::begin(root.path()).unwrap();
        for bad in ["../x", "/etc/x", "", "a/../../b"] {
            assert!(tx.write_bytes(bad, b"").is_err(), "{bad}");
        }
        tx.write_bytes("x", b"1").unwrap();
        assert!(tx.write_bytes("x", b"2").is_err(), "written twice");
    }
}
