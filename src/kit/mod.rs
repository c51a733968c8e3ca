//! The conformance kit at the boundary: its cases (`scenes/conformance/`),
//! the kit folder an outside implementation reads, the reference tables
//! (`golden/conformance/`), the file protocol for the outside program's
//! profiles, running that program, and the reports of a check. The
//! judgement itself is the core's (`conformance`).

pub mod cases;
pub mod check;
pub mod exec;
pub mod folder;
pub mod protocol;
pub mod reference;
pub mod report;
pub mod sweep;

pub use cases::KitCase;

use std::path::PathBuf;

/// Replicas of a first-step case (each holds 4096 sites, so 16 give 65 536
/// samples of the step's distribution).
pub const FIRST_STEP_REPLICAS: usize = 16;
/// Replicas of a statistical case unless `--replicas` says otherwise.
pub const STATISTICAL_REPLICAS: usize = 1000;
/// The first replica seed of a check unless `--seed-base` says otherwise;
/// replica `r` gets `seed_base + r`.
pub const SEED_BASE: u64 = 1;

/// Replicas of a case of `tier` when statistical cases get `statistical`.
pub fn replicas(tier: crate::conformance::Tier, statistical: usize) -> usize {
    use crate::conformance::Tier;
    match tier {
        Tier::Exact => 1,
        Tier::FirstStep => FIRST_STEP_REPLICAS,
        Tier::Statistical => statistical,
    }
}

/// Errors of the kit.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The bundled cases or reference tables do not fit this build (a
    /// defect of the build, not of the input).
    #[error("the conformance cases of this build: {0}")]
    Cases(String),
    /// Something the user asked for cannot be done as asked (exit 2).
    #[error("{0}")]
    Input(String),
    #[error("{path}: {message}")]
    Folder { path: PathBuf, message: String },
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error(transparent)]
    Report(#[from] crate::report::Error),
}

impl Error {
    pub fn is_input(&self) -> bool {
        match self {
            Error::Input(_) | Error::Folder { .. } => true,
            Error::Report(e) => e.is_input(),
            Error::Cases(_) | Error::Io { .. } => false,
        }
    }
}

pub(crate) fn io(path: &std::path::Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |source| Error::Io { path: path.to_path_buf(), source }
}
