//! The errors of the output boundary.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Displayed without its source: callers print the chain (`{:#}`).
    #[error("{path}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path} exists and is not empty; choose another --out or pass --force to replace it")]
    OutputExists { path: PathBuf },
    #[error("{path} exists and is not a folder")]
    OutputNotDir { path: PathBuf },
    #[error("{path} names no folder of its own (it ends in `..`, is `.` or a root); give the run folder a name")]
    OutputNoName { path: PathBuf },
    #[error(
        "{path} exists and is not empty, and finishing the interrupted run would replace it; move it away, or \
         pass --force to replace it"
    )]
    ResumeTargetExists { path: PathBuf },
    #[error(
        "there is no interrupted run to resume: {path}.partial does not exist{}",
        if *finished { format!(" ({} is a finished run)", path.display()) } else { String::new() }
    )]
    NothingToResume { path: PathBuf, finished: bool },
    #[error("{path}: names ending in .partial are reserved for interrupted runs; choose another --out")]
    OutputNamedPartial { path: PathBuf },
    #[error("cannot create {path}")]
    OutputUnusable { path: PathBuf, source: std::io::Error },
    #[error("cannot write {path}: {reason}")]
    OutputFile { path: PathBuf, reason: String },
    #[error(
        "{path}.partial holds an interrupted run; continue it with `ripples resume {path}`, or pass --force to start over"
    )]
    PartialExists { path: PathBuf },
    /// A partial folder without a checkpoint (a run killed before its first
    /// one, or a command that keeps none, such as `reproduce`).
    #[error(
        "{path}.partial is left from an interrupted run with nothing to resume (it holds no checkpoint); \
         start the run again with --force"
    )]
    PartialStale { path: PathBuf },
    #[error("cannot resume from {path}: {reason}")]
    Checkpoint { path: PathBuf, reason: String },
    /// A checkpoint of another build (version or commit), which `resume`
    /// continues only when told to.
    #[error(
        "cannot resume from {path}: the run was {why}; finish it with the build that wrote it, or pass \
         --accept-other-build to continue it with this one (provenance.yaml then records both)"
    )]
    OtherBuild { path: PathBuf, why: String },
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error("cannot start {threads} worker threads")]
    Threads { threads: usize, source: rayon::ThreadPoolBuildError },
    /// The resource guard refused the scene.
    #[error("{0}")]
    TooLarge(String),
    /// Another process writes the folder (one writer per folder).
    #[error(
        "{path} is in use by another ripples process ({holder}); wait for it to finish or stop it (its lock: {lock})"
    )]
    Locked { path: PathBuf, lock: PathBuf, holder: String },
    /// A result that is not what its manifest says.
    #[error(transparent)]
    Manifest(#[from] super::manifest::Mismatch),
    /// An ensemble stopped by SIGINT: nothing was written.
    #[error("interrupted; nothing was written (an ensemble keeps no checkpoints: run it again)")]
    Stopped,
}

impl Error {
    /// Whether the user asked for something impossible (exit code 2)
    /// rather than the machine failing (exit code 1).
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Error::OutputExists { .. }
                | Error::OutputNotDir { .. }
                | Error::OutputNoName { .. }
                | Error::ResumeTargetExists { .. }
                | Error::NothingToResume { .. }
                | Error::OutputNamedPartial { .. }
                | Error::OutputUnusable { .. }
                | Error::OutputFile { .. }
                | Error::PartialExists { .. }
                | Error::PartialStale { .. }
                | Error::Checkpoint { .. }
                | Error::OtherBuild { .. }
                | Error::Scene(_)
                | Error::TooLarge(_)
                | Error::Locked { .. }
                | Error::Manifest(_)
        )
    }
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io { path: path.to_path_buf(), source }
}

/// `e` with every cause after it, `: `-separated, on one line (as the
/// binary prints errors): "cannot create …/t000000.partial: No space left
/// on device (os error 28)", where `e`'s own text would drop the cause.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        // A transparent wrapper shows its cause's text already.
        if !out.ends_with(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
        cause = c.source();
    }
    out.replace('\n', " ")
}
