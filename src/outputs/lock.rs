//! One writer per output directory: an exclusive lock on `DIR/.brittle.lock`, held for a
//! whole invocation, so that a second `brittle` on the same `--out` (a resubmitted job, a
//! second terminal) stops at once instead of mixing its records with the first's.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Name of the lock file in a locked directory.
pub const LOCK_FILE: &str = ".brittle.lock";

/// A held lock; released when dropped (or when the process ends, however it ends).
#[derive(Debug)]
pub struct DirLock {
    file: File,
    /// The directory.
    pub dir: PathBuf,
}

/// Creates `dir` if needed and locks it. `option` names the command-line option of the
/// directory: a directory that cannot be created or written is a config error on it
/// (exit 2); one held by another process, or a filesystem that cannot lock, an error
/// saying so (exit 1).
pub fn lock_dir(dir: &Path, option: &str) -> Result<DirLock> {
    std::fs::create_dir_all(dir).map_err(|e| {
        Error::config(
            option,
            format!("cannot create directory {}: {e}", dir.display()),
        )
    })?;
    let path = dir.join(LOCK_FILE);
    // A holder that ends unlinks the file (see `Drop`); a file opened just before that
    // is locked in vain, so it is opened again until the locked file is the one at `path`.
    let mut file = loop {
        let file = lock_file(&path, dir, option)?;
        if is_at(&file, &path) {
            break file;
        }
    };
    // Who holds it, for the message another process prints.
    let _ = file.set_len(0);
    let _ = write!(file, "process {}", std::process::id());
    let _ = file.flush();
    Ok(DirLock {
        file,
        dir: dir.to_path_buf(),
    })
}

/// `path` opened (created if absent) and locked: an error if another process holds it.
fn lock_file(path: &Path, dir: &Path, option: &str) -> Result<File> {
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map_err(|e| Error::config(option, format!("cannot write in {}: {e}", dir.display())))?;
    match file.try_lock() {
        Ok(()) => Ok(file),
        Err(TryLockError::WouldBlock) => {
            let mut holder = String::new();
            let _ = file.read_to_string(&mut holder);
            let holder = holder.trim();
            Err(Error::Other(format!(
                "{} is in use by another brittle process{}; wait for it to end (or stop it) and run again",
                dir.display(),
                if holder.is_empty() { String::new() } else { format!(" ({holder})") }
            )))
        }
        Err(TryLockError::Error(e)) => Err(Error::Other(format!(
            "cannot lock {}: {e}. brittle locks its output directory so that only one process writes it; use a directory on a filesystem that supports file locks",
            path.display()
        ))),
    }
}

/// Whether `file` is the file now at `path` (not one unlinked since it was opened).
#[cfg(unix)]
fn is_at(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Elsewhere the file is never unlinked, so the one opened is the one at the path.
#[cfg(not(unix))]
fn is_at(_file: &File, _path: &Path) -> bool {
    true
}

impl Drop for DirLock {
    /// Unlinks the lock file while still holding it, so that a finished directory holds
    /// only its results; a process killed before this leaves the file, unlocked, for the
    /// next one to take.
    fn drop(&mut self) {
        let path = self.dir.join(LOCK_FILE);
        if cfg!(unix) && is_at(&self.file, &path) {
            let _ = std::fs::remove_file(&path);
        }
    }
}

/// What an output directory holds: one run's outputs, or a study's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutKind {
    /// `brittle run`, `study --single`: `summary.json`, `timeseries.csv` and the pictures.
    Run,
    /// `brittle study`, `merge`: `study.json`, `runs.jsonl`, the tables and plots.
    Study,
}

/// Refuses (a config error on `--out`) a directory that already holds the other kind of
/// outputs: a run written among a study's files, or a study among a run's, would mix two
/// results in one place, and neither command could tell which files are its own.
pub fn check_kind(dir: &Path, kind: OutKind) -> Result<()> {
    let (markers, other, this): (&[&str], _, _) = match kind {
        OutKind::Run => (&["study.json", "runs.jsonl"], "a study", "a run"),
        OutKind::Study => (&["summary.json", "timeseries.csv"], "a run", "a study"),
    };
    match markers.iter().find(|m| dir.join(m).is_file()) {
        Some(m) => Err(Error::config(
            "--out",
            format!(
                "{} holds {other}'s outputs ({m}); writing {this} there would mix the two: use another directory",
                dir.display()
            ),
        )),
        None => Ok(()),
    }
}

/// Checks, writing nothing, that `dir` could be an output directory: it is a directory
/// (or does not exist yet and its nearest existing parent is one) and is not read-only.
pub fn check_writable(dir: &Path, option: &str) -> Result<()> {
    let mut d = dir.to_path_buf();
    loop {
        match std::fs::metadata(&d) {
            Ok(m) if !m.is_dir() => {
                return Err(Error::config(
                    option,
                    format!("{} exists and is not a directory", d.display()),
                ))
            }
            Ok(m) if m.permissions().readonly() => {
                return Err(Error::config(
                    option,
                    format!("{} is read-only", d.display()),
                ))
            }
            Ok(_) => return Ok(()),
            Err(_) => match d.parent() {
                Some(p) if !p.as_os_str().is_empty() => d = p.to_path_buf(),
                _ => return Ok(()),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_on_one_directory_is_refused_until_the_first_ends() {
        let d = std::env::temp_dir().join(format!("brittle-lock-{}", std::process::id()));
        let first = lock_dir(&d, "--out").unwrap();
        let e = lock_dir(&d, "--out").unwrap_err().to_string();
        assert!(e.contains("in use by another brittle process"), "{e}");
        assert!(
            e.contains(&format!("process {}", std::process::id())),
            "{e}"
        );
        drop(first);
        assert!(!d.join(LOCK_FILE).exists(), "an ended lock leaves no file");
        let second = lock_dir(&d, "--out").unwrap();
        assert!(d.join(LOCK_FILE).exists());
        drop(second);
        std::fs::remove_dir(&d).unwrap();
    }

    #[test]
    fn a_file_unlinked_by_its_ending_holder_is_not_taken_as_the_lock() {
        let d = std::env::temp_dir().join(format!("brittle-relock-{}", std::process::id()));
        let first = lock_dir(&d, "--out").unwrap();
        // A second process's open of the file, just before the first holder ends.
        let stale = OpenOptions::new()
            .read(true)
            .write(true)
            .open(d.join(LOCK_FILE))
            .unwrap();
        drop(first);
        stale.try_lock().unwrap();
        assert!(
            !is_at(&stale, &d.join(LOCK_FILE)),
            "the stale file is unlinked"
        );
        // A third process locks the directory at once: the stale lock does not count.
        let third = lock_dir(&d, "--out").unwrap();
        assert!(is_at(&third.file, &d.join(LOCK_FILE)));
        drop((stale, third));
        std::fs::remove_dir(&d).unwrap();
    }
}
