//! One owner per output folder: an advisory lock (`flock`) on `DIR/.runup.lock`, held for a
//! run's life and released by the kernel when the process ends however it ends, so a second
//! `runup run` or `resume` into the same folder is refused instead of splicing its log and
//! diagnostics into the first one's.

use anyhow::{bail, Context, Result};
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::fd::AsRawFd;
use std::path::Path;

/// The lock file's name inside the output folder.
pub const LOCK_FILE: &str = ".runup.lock";

/// A held lock on an output folder (released on drop or exit).
#[derive(Debug)]
pub struct OutputLock {
    _file: File,
}

impl OutputLock {
    /// Takes the folder's lock, or refuses naming the process that holds it. The file holds
    /// the owner's PID; it stays behind after the run (the lock, not the file, is what counts).
    pub fn acquire(dir: &Path) -> Result<Self> {
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .with_context(|| format!("cannot open the lock file {}", path.display()))?;
        // SAFETY: flock on a descriptor this function owns.
        let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        if rc != 0 {
            let err = std::io::Error::last_os_error();
            if err.raw_os_error() == Some(libc::EWOULDBLOCK) {
                let mut pid = String::new();
                let _ = file.read_to_string(&mut pid);
                bail!(
                    "{}: another runup (PID {}) is writing to this folder; wait for it to end, \
                     or give this run another --out",
                    dir.display(),
                    pid.trim()
                );
            }
            return Err(err).with_context(|| format!("cannot lock {}", path.display()));
        }
        file.set_len(0)?;
        file.rewind()?;
        writeln!(file, "{}", std::process::id())?;
        file.flush()?;
        Ok(Self { _file: file })
    }
}

#[cfg(test)]
mod tests {
    use super::OutputLock;

    /// A second lock on the same folder is refused naming this process; after the first is
    /// dropped the folder can be locked again.
    #[test]
    fn a_folder_has_one_owner_at_a_time() {
        let dir = tempfile::tempdir().unwrap();
        let first = OutputLock::acquire(dir.path()).unwrap();
        let err = OutputLock::acquire(dir.path()).unwrap_err().to_string();
        assert!(
            err.contains(&format!("PID {}", std::process::id())) && err.contains("--out"),
            "{err}"
        );
        drop(first);
        OutputLock::acquire(dir.path()).unwrap();
    }
}
