//! A run folder that appears complete or not at all, with one writer.
//!
//! A run works in `DIR.partial/` next to the requested `DIR`. When it
//! completes, its manifest is written into the partial folder and the
//! folder is renamed to `DIR`. An interrupted run leaves `DIR.partial/`
//! with its last checkpoint, which `ripples resume DIR` continues; a run
//! that failed before its first checkpoint leaves nothing. The writer holds
//! `DIR.lock` from before it looks at `DIR` until it is done, so a second
//! writer is refused, naming the first, rather than taking its partial
//! folder for a leftover.

use super::lock::{self, Lock};
use super::manifest::Manifest;
use super::{Error, checkpoint, io};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

pub struct OutDir {
    partial: PathBuf,
    target: PathBuf,
    /// Keep the partial folder on drop (it holds a usable checkpoint).
    pub keep: bool,
    done: bool,
    /// Held until the folder is dropped (after the commit, too).
    _lock: Lock,
}

/// `DIR.partial` for `DIR`.
pub fn partial_path(target: &Path) -> PathBuf {
    let mut name: OsString = target.file_name().map(OsString::from).unwrap_or_else(|| "out".into());
    name.push(".partial");
    target.with_file_name(name)
}

/// `target` without `.` components (`out/.` is the folder `out`, and the
/// partial folder and the final rename must name it so). A path whose last
/// component is `..`, a root or `.` alone names no folder of its own that a
/// run could create and rename into place: refused.
pub fn folder_path(target: &Path) -> Result<PathBuf, Error> {
    use std::path::Component;
    let clean: PathBuf = target.components().filter(|c| !matches!(c, Component::CurDir)).collect();
    match clean.components().next_back() {
        Some(Component::Normal(_)) => Ok(clean),
        _ => Err(Error::OutputNoName { path: target.to_path_buf() }),
    }
}

/// Whether `target` is a folder with something in it (a run finishing
/// there would replace it); absent or empty is `false`, anything but a
/// folder is refused.
fn occupied(target: &Path) -> Result<bool, Error> {
    match std::fs::symlink_metadata(target) {
        Ok(meta) if !meta.is_dir() => Err(Error::OutputNotDir { path: target.to_path_buf() }),
        Ok(_) => Ok(std::fs::read_dir(target).map_err(io(target))?.next().is_some()),
        Err(_) => Ok(false),
    }
}

/// Folders a killed commit left beside `target` (`DIR.partial.replaced-<pid>`,
/// the replaced result moved aside): the lock's holder removes them.
fn remove_replaced(target: &Path) {
    let Some(prefix) = partial_path(target).file_name().map(|n| format!("{}.replaced-", n.to_string_lossy())) else {
        return;
    };
    let parent = target.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    for e in std::fs::read_dir(parent).into_iter().flatten().flatten() {
        if e.file_name().to_str().is_some_and(|n| n.starts_with(&prefix)) {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

impl OutDir {
    /// Take the lock of the run folder `target` (`DIR.lock`), which its
    /// writer holds, making the folder it goes in if missing; the caller
    /// passes it to [`OutDir::create`] after looking at the folder.
    pub fn lock(target: &Path) -> Result<Lock, Error> {
        let target = &folder_path(target)?;
        if let Some(parent) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .map_err(|source| Error::OutputUnusable { path: parent.to_path_buf(), source })?;
        }
        Lock::acquire(&lock::beside(target), target)
    }

    /// Start a fresh run folder, holding its lock (`lock`, or taken here).
    /// Refuses another writer, an existing non-empty target, or an
    /// interrupted run's partial folder, unless `force`.
    pub fn create(target: &Path, force: bool, lock: Option<Lock>) -> Result<OutDir, Error> {
        let lock = match lock {
            Some(l) => l,
            None => Self::lock(target)?,
        };
        let target = &folder_path(target)?;
        Self::check_unlocked(target, force)?;
        remove_replaced(target);
        let partial = partial_path(target);
        if partial.exists() {
            std::fs::remove_dir_all(&partial).map_err(io(&partial))?;
        }
        std::fs::create_dir_all(&partial).map_err(|source| Error::OutputUnusable { path: partial.clone(), source })?;
        Ok(OutDir { partial, target: target.to_path_buf(), keep: false, done: false, _lock: lock })
    }

    /// Continue in the partial folder of an interrupted run, holding its
    /// lock. Refuses another writer, and a target that is not an empty
    /// folder or absent, unless `force`: finishing replaces it.
    pub fn reopen(target: &Path, force: bool) -> Result<OutDir, Error> {
        let target = folder_path(target)?;
        let partial = partial_path(&target);
        if !partial.is_dir() {
            // Nothing to lock: the checks below say why.
            return Err(Self::no_partial(target, partial));
        }
        let lock = Lock::acquire(&lock::beside(&target), &target)?;
        remove_replaced(&target);
        if !partial.is_dir() {
            return Err(Self::no_partial(target, partial));
        }
        if occupied(&target)? && !force {
            return Err(Error::ResumeTargetExists { path: target });
        }
        // A checkpoint being written when its process was killed.
        let _ = std::fs::remove_file(partial.join(checkpoint::TEMPORARY));
        Ok(OutDir { partial, target, keep: true, done: false, _lock: lock })
    }

    fn no_partial(target: PathBuf, partial: PathBuf) -> Error {
        if partial.exists() {
            return Error::OutputNotDir { path: partial };
        }
        let finished = target.join(super::DIGEST_FILE).is_file();
        Error::NothingToResume { path: target, finished }
    }

    /// The folder the run ends in.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Fails early, before any work, when the target cannot be used
    /// (another process writes it, or it holds something `force` would
    /// replace).
    pub fn check_target(target: &Path, force: bool) -> Result<(), Error> {
        let target = &folder_path(target)?;
        Lock::probe(&lock::beside(target), target)?;
        Self::check_unlocked(target, force)
    }

    /// [`OutDir::check_target`] for the holder of the lock.
    fn check_unlocked(target: &Path, force: bool) -> Result<(), Error> {
        // `folder_path` leaves a final name.
        if target.file_name().is_some_and(|n| n.to_string_lossy().ends_with(".partial")) {
            return Err(Error::OutputNamedPartial { path: target.to_path_buf() });
        }
        if occupied(target)? && !force {
            return Err(Error::OutputExists { path: target.to_path_buf() });
        }
        let partial = partial_path(target);
        if partial.exists() && !force {
            let path = target.to_path_buf();
            return Err(if partial.join(super::checkpoint::FILE).is_file() {
                Error::PartialExists { path }
            } else {
                Error::PartialStale { path }
            });
        }
        Ok(())
    }

    pub fn path(&self) -> &Path {
        &self.partial
    }

    /// Write the finished folder's manifest (every file but a checkpoint)
    /// and move the folder into place, replacing an old one (`--force`).
    /// The old folder is first moved aside under a name of this process, so
    /// a stale leftover of a crashed run cannot block the rename. If a
    /// rename fails, the finished partial folder is kept, never deleted.
    /// The lock is held until the `OutDir` is dropped.
    pub fn commit(&mut self) -> Result<PathBuf, Error> {
        self.keep = true;
        Manifest::of_folder(&self.partial, &[checkpoint::FILE, checkpoint::TEMPORARY])?.write(&self.partial)?;
        if self.target.exists() {
            let mut aside = self.partial.clone().into_os_string();
            aside.push(format!(".replaced-{}", std::process::id()));
            let aside = PathBuf::from(aside);
            if aside.exists() {
                std::fs::remove_dir_all(&aside).map_err(io(&aside))?;
            }
            std::fs::rename(&self.target, &aside).map_err(io(&self.target))?;
            if let Err(e) = std::fs::rename(&self.partial, &self.target) {
                let _ = std::fs::rename(&aside, &self.target);
                return Err(Error::Io { path: self.target.clone(), source: e });
            }
            // Cleaning up the replaced folder is not part of the result.
            let _ = std::fs::remove_dir_all(&aside);
        } else {
            std::fs::rename(&self.partial, &self.target).map_err(io(&self.target))?;
        }
        if let Some(parent) = self.target.parent().filter(|p| !p.as_os_str().is_empty()) {
            super::manifest::sync_folder(parent);
        }
        self.done = true;
        Ok(self.target.clone())
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if !self.done && !self.keep {
            let _ = std::fs::remove_dir_all(&self.partial);
        }
    }
}
