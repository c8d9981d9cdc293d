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
    _file: File,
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
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| Error::config(option, format!("cannot write in {}: {e}", dir.display())))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            let mut holder = String::new();
            let _ = file.read_to_string(&mut holder);
            let holder = holder.trim();
            return Err(Error::Other(format!(
                "{} is in use by another brittle process{}; wait for it to end (or stop it) and run again",
                dir.display(),
                if holder.is_empty() { String::new() } else { format!(" ({holder})") }
            )));
        }
        Err(TryLockError::Error(e)) => {
            return Err(Error::Other(format!(
                "cannot lock {}: {e}. brittle locks its output directory so that only one process writes it; use a directory on a filesystem that supports file locks",
                path.display()
            )));
        }
    }
    // Who holds it, for the message another process prints.
    let _ = file.set_len(0);
    let _ = write!(file, "process {}", std::process::id());
    let _ = file.flush();
    Ok(DirLock {
        _file: file,
        dir: dir.to_path_buf(),
    })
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
        lock_dir(&d, "--out").unwrap();
    }
}
