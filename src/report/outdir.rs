//! A run folder that appears complete or not at all.

use super::{Error, io};
use std::path::{Path, PathBuf};

/// A temporary sibling of the requested folder; renamed into place by
/// [`OutDir::commit`], removed if dropped before.
pub struct OutDir {
    tmp: PathBuf,
    target: PathBuf,
    done: bool,
}

impl OutDir {
    /// Refuses an existing non-empty target unless `force`.
    pub fn create(target: &Path, force: bool) -> Result<OutDir, Error> {
        Self::check_target(target, force)?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(io(&parent))?;
        let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
        let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(io(&tmp))?;
        }
        std::fs::create_dir(&tmp).map_err(io(&tmp))?;
        Ok(OutDir { tmp, target: target.to_path_buf(), done: false })
    }

    /// Fails early, before any work, when the target cannot be used.
    pub fn check_target(target: &Path, force: bool) -> Result<(), Error> {
        if let Ok(meta) = std::fs::symlink_metadata(target) {
            if !meta.is_dir() {
                return Err(Error::OutputNotDir { path: target.to_path_buf() });
            }
            let empty = std::fs::read_dir(target).map_err(io(target))?.next().is_none();
            if !empty && !force {
                return Err(Error::OutputExists { path: target.to_path_buf() });
            }
        }
        Ok(())
    }

    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Move the finished folder into place, replacing an old one (`--force`).
    pub fn commit(mut self) -> Result<PathBuf, Error> {
        if self.target.exists() {
            let old = self.tmp.with_extension("old");
            std::fs::rename(&self.target, &old).map_err(io(&self.target))?;
            std::fs::rename(&self.tmp, &self.target).map_err(io(&self.target))?;
            std::fs::remove_dir_all(&old).map_err(io(&old))?;
        } else {
            std::fs::rename(&self.tmp, &self.target).map_err(io(&self.target))?;
        }
        self.done = true;
        Ok(self.target.clone())
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}
