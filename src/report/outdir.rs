//! A run folder that appears complete or not at all.
//!
//! A run works in `DIR.partial/` next to the requested `DIR`. When it
//! completes, the partial folder is renamed to `DIR`. An interrupted run
//! leaves `DIR.partial/` with its last checkpoint, which `ripples resume DIR`
//! continues; a run that failed before its first checkpoint leaves nothing.

use super::{Error, io};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

pub struct OutDir {
    partial: PathBuf,
    target: PathBuf,
    /// Keep the partial folder on drop (it holds a usable checkpoint).
    pub keep: bool,
    done: bool,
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

impl OutDir {
    /// Start a fresh run folder. Refuses an existing non-empty target, or an
    /// interrupted run's partial folder, unless `force`.
    pub fn create(target: &Path, force: bool) -> Result<OutDir, Error> {
        Self::check_target(target, force)?;
        let target = &folder_path(target)?;
        let partial = partial_path(target);
        if partial.exists() {
            std::fs::remove_dir_all(&partial).map_err(io(&partial))?;
        }
        std::fs::create_dir_all(&partial).map_err(|source| Error::OutputUnusable { path: partial.clone(), source })?;
        Ok(OutDir { partial, target: target.to_path_buf(), keep: false, done: false })
    }

    /// Continue in the partial folder of an interrupted run. Refuses a
    /// target that is not an empty folder or absent, unless `force`:
    /// finishing replaces it.
    pub fn reopen(target: &Path, force: bool) -> Result<OutDir, Error> {
        let target = folder_path(target)?;
        let partial = partial_path(&target);
        if partial.exists() && !partial.is_dir() {
            return Err(Error::OutputNotDir { path: partial });
        }
        if !partial.is_dir() {
            let finished = target.join(super::DIGEST_FILE).is_file();
            return Err(Error::NothingToResume { path: target, finished });
        }
        if occupied(&target)? && !force {
            return Err(Error::ResumeTargetExists { path: target });
        }
        Ok(OutDir { partial, target, keep: true, done: false })
    }

    /// The folder the run ends in.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Fails early, before any work, when the target cannot be used.
    pub fn check_target(target: &Path, force: bool) -> Result<(), Error> {
        let target = &folder_path(target)?;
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

    /// Move the finished folder into place, replacing an old one (`--force`).
    /// The old folder is first moved aside under a name of this process, so
    /// a stale leftover of a crashed run cannot block the rename. If a
    /// rename fails, the finished partial folder is kept, never deleted.
    pub fn commit(mut self) -> Result<PathBuf, Error> {
        self.keep = true;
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
        if let Some(parent) = self.target.parent().filter(|p| !p.as_os_str().is_empty())
            && let Ok(d) = std::fs::File::open(parent)
        {
            let _ = d.sync_all();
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
