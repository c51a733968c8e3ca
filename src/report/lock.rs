//! One writer per folder: an advisory lock (`flock`) on a lock file, which
//! records the holder (PID, host, command line) so that a second writer is
//! refused naming it.
//!
//! The operating system releases a `flock` when its process ends, however
//! it ends, so a lock file left by a killed process holds nothing: the next
//! writer takes it over. The holder removes the file when it is done; a
//! writer that locked a file its holder removed in the meantime notices (the
//! path names another file, or none) and tries again. Where the file system
//! has no locks (some cluster file systems without the `flock` mount
//! option), the lock is not held and the writer goes on: a second writer is
//! then not refused (docs/cli.md says so).

use super::Error;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// A held lock; released (and its file removed) on drop.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
    /// `None` where the file system has no locks.
    file: Option<File>,
    /// The holder the file named when this process took it over from a
    /// process that had ended without removing it.
    pub taken_over: Option<String>,
}

/// `DIR.lock`, the lock file of the folder `DIR` (beside it: the folder
/// itself is made and replaced by renames).
pub fn beside(folder: &Path) -> PathBuf {
    let mut name = folder.file_name().map(std::ffi::OsString::from).unwrap_or_else(|| "out".into());
    name.push(".lock");
    folder.with_file_name(name)
}

/// The holder a lock file names, as one line (`pid 123 on host: ripples …`).
pub fn holder(path: &Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let field = |key: &str| text.lines().find_map(|l| l.strip_prefix(key)).map(str::trim);
    let pid = field("pid:")?;
    let host = field("host:").unwrap_or("an unknown host");
    let command = field("command:").map(|c| format!(": {c}")).unwrap_or_default();
    Some(format!("pid {pid} on {host}{command}"))
}

/// What this process writes into a lock file it holds.
fn record() -> String {
    let command: Vec<String> = std::env::args_os().map(|a| a.to_string_lossy().into_owned()).collect();
    format!("pid: {}\nhost: {}\ncommand: {}\n", std::process::id(), super::provenance::host_name(), command.join(" "))
}

/// Whether `e` says the file system has no locks.
fn unsupported(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::Unsupported || e.raw_os_error() == Some(libc::ENOLCK)
}

fn same_file(f: &File, path: &Path) -> bool {
    match (f.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

impl Lock {
    /// Take the lock file `path` for `folder`, or refuse at once when
    /// another process holds it ([`Error::Locked`], naming the holder). The
    /// lock file's folder must exist.
    pub fn acquire(path: &Path, folder: &Path) -> Result<Lock, Error> {
        let unusable = |source| Error::OutputUnusable { path: path.to_path_buf(), source };
        // A reader that looks whether the lock is held ([`Lock::probe`])
        // holds it for a moment: a few tries before refusing.
        let mut busy = 0;
        for _ in 0..32 {
            let mut file =
                OpenOptions::new().read(true).write(true).create(true).truncate(false).open(path).map_err(unusable)?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) if busy < 5 => {
                    busy += 1;
                    std::thread::sleep(std::time::Duration::from_millis(10));
                    continue;
                }
                Err(std::fs::TryLockError::WouldBlock) => return Err(locked(path, folder)),
                Err(std::fs::TryLockError::Error(e)) if unsupported(&e) => {
                    return Ok(Lock { path: path.to_path_buf(), file: None, taken_over: None });
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(unusable(e)),
            }
            if !same_file(&file, path) {
                continue;
            }
            let taken_over = holder(path);
            file.set_len(0).map_err(unusable)?;
            file.write_all(record().as_bytes()).map_err(unusable)?;
            return Ok(Lock { path: path.to_path_buf(), file: Some(file), taken_over });
        }
        Err(locked(path, folder))
    }

    /// Refuse, as [`Lock::acquire`] would, when another process holds the
    /// lock file `path`; creates nothing.
    pub fn probe(path: &Path, folder: &Path) -> Result<(), Error> {
        let Ok(file) = File::open(path) else { return Ok(()) };
        match file.try_lock_shared() {
            Err(std::fs::TryLockError::WouldBlock) => Err(locked(path, folder)),
            _ => Ok(()),
        }
    }

    /// Whether another process holds the lock file `path` now, and who.
    pub fn held_by(path: &Path) -> Option<String> {
        Lock::probe(path, path).err().map(|_| holder(path).unwrap_or_else(|| "a process".into()))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

fn locked(path: &Path, folder: &Path) -> Error {
    // The holder writes its record just after it took the lock.
    let mut who = holder(path);
    for _ in 0..20 {
        if who.is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
        who = holder(path);
    }
    Error::Locked {
        path: folder.to_path_buf(),
        lock: path.to_path_buf(),
        holder: who.unwrap_or_else(|| "a process that has not recorded itself".into()),
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Removed while still locked, and only if the path is still this
        // file: a writer that opened it meanwhile finds it gone and retries.
        if let Some(f) = &self.file
            && same_file(f, &self.path)
        {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_writer_is_refused_naming_the_holder_and_the_lock_goes_with_its_holder() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.lock");
        let first = Lock::acquire(&path, &dir.path().join("r")).unwrap();
        let e = Lock::acquire(&path, &dir.path().join("r")).unwrap_err().to_string();
        let me = format!("pid {} on {}", std::process::id(), crate::report::provenance::host_name());
        assert!(e.contains(&me) && e.contains("r.lock"), "{e}");
        assert!(Lock::probe(&path, dir.path()).is_err());
        assert!(Lock::held_by(&path).is_some_and(|h| h.contains(&me)));
        drop(first);
        assert!(!path.exists(), "the holder removes its lock file");
        Lock::probe(&path, dir.path()).unwrap();
        assert_eq!(Lock::held_by(&path), None);
    }

    /// A lock file whose process ended holds no lock: it is taken over,
    /// and the process it named is reported.
    #[test]
    fn a_lock_file_left_by_an_ended_process_is_taken_over() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.lock");
        std::fs::write(&path, "pid: 999999\nhost: elsewhere\ncommand: ripples run x\n").unwrap();
        Lock::probe(&path, dir.path()).unwrap();
        let l = Lock::acquire(&path, dir.path()).unwrap();
        assert_eq!(l.taken_over.as_deref(), Some("pid 999999 on elsewhere: ripples run x"));
        assert!(holder(&path).unwrap().contains(&std::process::id().to_string()));
    }
}
