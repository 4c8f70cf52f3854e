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
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::cleanup::{self, Undo};
use super::error::OutputError;
use super::target::{self, Target};

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A unique temporary name beside `target`: `.<name>.<pid>.<n>.tmp`, or `.old` for a file
/// moved aside (the names [`cleanup::sweep_stale`] knows).
fn temp_path_for(target: &Path, backup: bool) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".to_string());
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    target.with_file_name(cleanup::temp_name(&name, n, backup))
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

/// `path`'s folder, `.` for a bare name.
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Makes a rename durable: `fsync` of the folder holding `path` (ignored where folders cannot
/// be opened, as on some platforms).
fn sync_parent(path: &Path) {
    if let Ok(dir) = File::open(parent_of(path)) {
        let _ = dir.sync_all();
    }
}

/// An exclusive lock on an output folder (`flock` through `fs4`), released when dropped.
#[derive(Debug)]
pub struct FolderLock(File);

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Unlocked explicitly: closing alone would leave the lock to any copy of the
        // descriptor a child process still holds.
        let _ = fs4::FileExt::unlock(&self.0);
    }
}

/// An exclusive lock on the folder `dir`, held until dropped: two runs committing into one
/// folder take turns, so the folder ends as the complete output of one of them. The loser
/// waits. `None` where folders cannot be opened or locked (the commit then goes ahead
/// unlocked, as before).
pub fn lock_folder(dir: &Path) -> Option<FolderLock> {
    let file = File::open(dir).ok()?;
    fs4::FileExt::lock(&file).ok()?;
    Some(FolderLock(file))
}

/// Writes a character device or FIFO directly.
fn write_stream(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    let file = target::open_stream(path)?;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    write(&mut w)
        .and_then(|_| w.flush())
        .map_err(io_error(path, "write"))
}

/// A file being written atomically: write to it, then [`AtomicFile::commit`]; dropped without
/// a commit it removes its temporary file and the target is untouched.
#[derive(Debug)]
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    /// The journal entry that removes `temp` on a signal.
    key: u64,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `target` (its folder must exist; `target` is the final, resolved name:
    /// see [`target::resolve`]).
    pub fn create(target: impl AsRef<Path>) -> Result<AtomicFile, OutputError> {
        let target = target.as_ref().to_path_buf();
        let temp = temp_path_for(&target, false);
        let (file, key) = cleanup::with_journal(|j| {
            let file = OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&temp)?;
            Ok::<_, io::Error>((file, j.add(Undo::RemoveFile(temp.clone()))))
        })
        .map_err(io_error(&target, "create"))?;
        Ok(AtomicFile {
            target,
            temp,
            key,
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

    /// Hands the staged file over to an [`OutputDir`]: its temporary path and journal key.
    fn into_staged(mut self) -> (PathBuf, u64) {
        let temp = std::mem::take(&mut self.temp);
        (temp, self.key)
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        let temp = self.finish_staged()?;
        cleanup::with_journal(|j| {
            fs::rename(&temp, &self.target)?;
            j.remove(self.key);
            Ok(())
        })
        .map_err(io_error(&self.target, "rename into place"))?;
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

impl Seek for AtomicFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.writer.as_mut().expect("seek after finish").seek(pos)
    }
}

/// An output that can be written and sought: a staged file, for the columnar formats
/// ([`super::columnar_out`]).
pub trait WriteSeek: Write + Seek + Send {}

impl<T: Write + Seek + Send> WriteSeek for T {}

/// A stream (device, FIFO) handed to a writer that takes [`WriteSeek`] but never seeks.
struct NoSeek<W>(W);

impl<W: Write> Write for NoSeek<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.0.flush()
    }
}

impl<W> Seek for NoSeek<W> {
    fn seek(&mut self, _: SeekFrom) -> io::Result<u64> {
        Err(io::Error::new(
            io::ErrorKind::Unsupported,
            "a device or FIFO cannot seek",
        ))
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        drop(self.writer.take());
        if !self.temp.as_os_str().is_empty() {
            cleanup::with_journal(|j| {
                let _ = fs::remove_file(&self.temp);
                j.remove(self.key);
            });
        }
    }
}

/// Writes `target` atomically with `write`; on any error nothing is left behind. A character
/// device or FIFO is written directly, a folder or an input of the run refused
/// ([`target::resolve`]).
pub fn write_atomic(
    target: impl AsRef<Path>,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<PathBuf, OutputError> {
    let target = target.as_ref();
    match target::resolve(target)? {
        Target::Stream(path) => {
            write_stream(&path, write)?;
            Ok(path)
        }
        Target::Replace(path) => {
            cleanup::sweep_stale(parent_of(&path));
            let mut file = AtomicFile::create(&path)?;
            write(&mut file).map_err(io_error(target, "write"))?;
            file.commit()
        }
    }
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
    /// The journal entry that removes `temp`.
    key: u64,
}

/// A staged file renamed into place, until the transaction is final.
#[derive(Debug)]
struct Placed {
    target: PathBuf,
    /// Where the file it replaced waits, until [`OutputDir::finalize`] removes it.
    backup: Option<PathBuf>,
    /// The journal entry that undoes the placing.
    key: u64,
}

/// An output folder written as one transaction: files are staged with [`OutputDir::write`]
/// (and friends) and appear only at [`OutputDir::commit`]. Dropped without a commit (an error,
/// a panic), it removes every staged file and the folders it created.
///
/// Commit renames each staged file into place, keeping any file it replaces under a backup
/// name until all renames succeeded; if one fails, the files already placed are removed and
/// the replaced ones restored, so the folder is as before the run. Between placing and
/// finalizing ([`super::output::Outputs::commit_then`]) the run can still be undone whole.
#[derive(Debug)]
pub struct OutputDir {
    dir: PathBuf,
    /// Folders this transaction created, outermost first, with their journal entries.
    created: Vec<(PathBuf, u64)>,
    staged: Vec<Staged>,
    placed: Vec<Placed>,
    committed: bool,
}

impl OutputDir {
    /// Opens (creating if needed) the output folder `dir`, and sweeps the temporary files that
    /// dead processes left there ([`cleanup::sweep_stale`]).
    pub fn begin(dir: impl AsRef<Path>) -> Result<OutputDir, OutputError> {
        let dir = dir.as_ref().to_path_buf();
        let mut out = OutputDir {
            dir: dir.clone(),
            created: Vec::new(),
            staged: Vec::new(),
            placed: Vec::new(),
            committed: false,
        };
        out.create_dirs(&dir)?;
        cleanup::sweep_stale(&dir);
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
            let made = cleanup::with_journal(|j| match fs::create_dir(&m) {
                Ok(()) => Ok(Some(j.add(Undo::RemoveDir(m.clone())))),
                // Another run made it first: it is theirs, not ours to remove.
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists && m.is_dir() => Ok(None),
                Err(e) => Err(e),
            })
            .map_err(io_error(&m, "create the folder"))?;
            if let Some(key) = made {
                self.created.push((m, key));
            }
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

    /// [`OutputDir::write`] for a format written through [`Seek`] (a columnar table): the
    /// staged file can seek; a character device or FIFO is refused when `needs_seek` (a
    /// `.npy` patches its row count at the end), else written straight through, any seek
    /// failing.
    pub fn write_seekable(
        &mut self,
        name: &str,
        needs_seek: bool,
        write: impl FnOnce(&mut dyn WriteSeek) -> io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        let named = self.target(name)?;
        let parent = parent_of(&named).to_path_buf();
        self.create_dirs(&parent)?;
        let target = match target::resolve(&named)? {
            Target::Stream(path) if needs_seek => {
                return Err(OutputError::Refused {
                    path,
                    why: "this format writes its row count last, in its header, so it needs a regular file, not a device or FIFO".into(),
                });
            }
            Target::Stream(path) => {
                let file = target::open_stream(&path)?;
                let mut w = NoSeek(BufWriter::with_capacity(1 << 20, file));
                write(&mut w)
                    .and_then(|_| w.flush())
                    .map_err(io_error(&path, "write"))?;
                return Ok(named);
            }
            Target::Replace(path) => path,
        };
        self.check_unstaged(name, &target)?;
        let mut write = Some(write);
        self.stage(named, target, &mut |file| {
            (write.take().expect("written once"))(file)
        })
    }

    /// Stages the file `name` (a relative path inside the folder), written by `write`. What
    /// the name is decides how ([`target::resolve`]): a character device or FIFO is written
    /// now, directly; a folder or an input of the run is refused.
    pub fn write(
        &mut self,
        name: &str,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        let named = self.target(name)?;
        let parent = parent_of(&named).to_path_buf();
        self.create_dirs(&parent)?;
        let target = match target::resolve(&named)? {
            Target::Stream(path) => {
                write_stream(&path, write)?;
                return Ok(named);
            }
            Target::Replace(path) => path,
        };
        self.check_unstaged(name, &target)?;
        let mut write = Some(write);
        self.stage(named, target, &mut |file| {
            (write.take().expect("written once"))(file)
        })
    }

    fn check_unstaged(&self, name: &str, target: &Path) -> Result<(), OutputError> {
        if self.staged.iter().any(|s| s.target == target) {
            return Err(OutputError::BadName {
                name: format!("{name} (written twice)"),
            });
        }
        Ok(())
    }

    fn stage(
        &mut self,
        named: PathBuf,
        target: PathBuf,
        write: &mut dyn FnMut(&mut AtomicFile) -> io::Result<()>,
    ) -> Result<PathBuf, OutputError> {
        let mut file = match AtomicFile::create(&target) {
            // A run that failed at the same moment removed the folder it had created.
            Err(OutputError::Io { cause, .. }) if cause.kind() == io::ErrorKind::NotFound => {
                self.create_dirs(parent_of(&target))?;
                AtomicFile::create(&target)?
            }
            other => other?,
        };
        write(&mut file).map_err(io_error(&target, "write"))?;
        file.finish_staged()?;
        // The transaction owns the temporary file from here.
        let (temp, key) = file.into_staged();
        self.staged.push(Staged {
            temp,
            target: target.clone(),
            key,
        });
        Ok(named)
    }

    /// Stages `bytes` as `name`.
    pub fn write_bytes(&mut self, name: &str, bytes: &[u8]) -> Result<PathBuf, OutputError> {
        self.write(name, |w| w.write_all(bytes))
    }

    /// Renames every staged file into place, keeping the files they replace aside; on a
    /// failure, undoes what it placed. The caller holds the folder's lock ([`lock_folder`]).
    pub(crate) fn place(&mut self) -> Result<(), OutputError> {
        for s in std::mem::take(&mut self.staged) {
            let placed = cleanup::with_journal(|j| {
                let backup = if fs::symlink_metadata(&s.target).is_ok() {
                    let backup = temp_path_for(&s.target, true);
                    fs::rename(&s.target, &backup)
                        .map_err(io_error(&s.target, "move the old file aside"))?;
                    Some(backup)
                } else {
                    None
                };
                if let Err(e) = fs::rename(&s.temp, &s.target) {
                    if let Some(b) = &backup {
                        let _ = fs::rename(b, &s.target);
                    }
                    return Err(io_error(&s.target, "rename into place")(e));
                }
                j.remove(s.key);
                let key = j.add(match &backup {
                    Some(b) => Undo::Restore {
                        backup: b.clone(),
                        target: s.target.clone(),
                    },
                    None => Undo::RemoveFile(s.target.clone()),
                });
                Ok(Placed {
                    target: s.target.clone(),
                    backup,
                    key,
                })
            });
            match placed {
                Ok(p) => self.placed.push(p),
                Err(e) => {
                    // Put the unplaced one back for Drop to remove; undo the placed ones.
                    self.staged.push(s);
                    self.rollback();
                    return Err(e);
                }
            }
        }
        Ok(())
    }

    /// Undoes [`OutputDir::place`]: removes the placed files and puts back the ones they
    /// replaced.
    pub(crate) fn rollback(&mut self) {
        cleanup::with_journal(|j| {
            for p in self.placed.drain(..).rev() {
                match &p.backup {
                    Some(b) => {
                        let _ = fs::rename(b, &p.target);
                    }
                    None => {
                        let _ = fs::remove_file(&p.target);
                    }
                }
                j.remove(p.key);
            }
        });
    }

    /// Where the staged files will be once committed.
    pub(crate) fn staged_paths(&self) -> Vec<PathBuf> {
        self.staged.iter().map(|s| s.target.clone()).collect()
    }

    /// The paths placed so far.
    pub(crate) fn placed_paths(&self) -> Vec<PathBuf> {
        self.placed.iter().map(|p| p.target.clone()).collect()
    }

    /// Makes the placed files final: removes the replaced ones; returns the paths placed.
    pub(crate) fn finalize(&mut self) -> Vec<PathBuf> {
        let placed = cleanup::with_journal(|j| {
            for p in &self.placed {
                if let Some(b) = &p.backup {
                    let _ = fs::remove_file(b);
                }
                j.remove(p.key);
            }
            for (_, key) in &self.created {
                j.remove(*key);
            }
            std::mem::take(&mut self.placed)
        });
        for p in &placed {
            sync_parent(&p.target);
        }
        self.committed = true;
        placed.into_iter().map(|p| p.target).collect()
    }

    /// Renames every staged file into place (holding the folder's lock); returns their paths.
    /// See the type's docs for what happens when a rename fails.
    pub fn commit(mut self) -> Result<Vec<PathBuf>, OutputError> {
        let _lock = lock_folder(&self.dir);
        self.place()?;
        Ok(self.finalize())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        self.rollback();
        cleanup::with_journal(|j| {
            for s in &self.staged {
                let _ = fs::remove_file(&s.temp);
                j.remove(s.key);
            }
            for (d, key) in self.created.iter().rev() {
                // Only empty folders go; anything else there was not ours.
                let _ = fs::remove_dir(d);
                j.remove(*key);
            }
        });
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
