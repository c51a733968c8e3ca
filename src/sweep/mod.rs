//! Sweeps: a base scene, axes of overrides and a range of seeds, expanded
//! into independent tasks that any runner can execute — this machine
//! (`ripples sweep run`), GNU parallel (`commands.txt`) or a Slurm job array
//! (`slurm.sh`) — and merged back into one table that does not depend on
//! which runner ran which task, or in which order they finished.
//!
//! A task is one `ripples run` of the base scene with its `--set`
//! overrides; its id (`t000042`) and seed depend only on the sweep file.
//! Its result is its run folder, `runs/<id>/`: the resolved scene, the
//! observables, the final state and its digest, and its provenance. A
//! result is accepted only when its resolved scene is the task's, its
//! digest is that of its final state, and its provenance names this build
//! (unless results of other builds are accepted).

mod expand;
pub mod file;
mod local;
mod merge;
mod plan;
pub mod status;
pub mod suite;

pub use expand::load;
pub use local::*;
pub use merge::{Merged, Problem, merge, suite_other_build, suite_record};
pub use plan::*;

use crate::report;
use crate::report::provenance::OtherBuilds;
use crate::scene::SceneError;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Tasks per sweep.
pub const MAX_TASKS: u64 = 1_000_000;

/// An expanded sweep, as `plan.yaml` stores it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub name: String,
    /// A bundled scene's name, or the base scene file's absolute path.
    pub scene: String,
    /// Axis key paths, in the file's order.
    pub axes: Vec<String>,
    pub quantities: Vec<String>,
    pub from_step: Option<u64>,
    pub tasks: Vec<Task>,
    /// A suite's work (`verify --plan-only`, `reproduce --plan-only`)
    /// instead of scene runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub suite: Option<Suite>,
}

/// Suites that can emit their work as a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Suite {
    /// One task per law; each writes its rows to `runs/<id>.yaml`.
    Verify,
    /// One task per figure group; each writes a figure folder `runs/<id>/`.
    Reproduce,
    /// One task per conformance case and batch of replicas
    /// (`conform check --exec … --plan-only`); each writes the outside
    /// program's validated files into a folder `runs/<id>/`.
    Conform,
}

impl Suite {
    /// Whether a task's result is a folder with its record (`task.yaml`),
    /// provenance and manifest, rather than a rows file.
    pub fn folder_results(self) -> bool {
        matches!(self, Suite::Reproduce | Suite::Conform)
    }
}

/// What a suite task records beside its output, to be matched to its task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuiteRecord {
    pub version: String,
    /// The task's arguments (without the output path).
    pub args: Vec<String>,
    /// The verification rows (verify tasks).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rows: Vec<RowRecord>,
    /// The build and run that wrote the rows (verify tasks; a figure
    /// group's folder has its own `provenance.yaml`). A record without it
    /// is of an unknown build, refused by merge unless other builds are
    /// accepted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<crate::report::provenance::Provenance>,
}

/// A verification row in a file: everything `verify --json` writes of it,
/// so a merged suite plan writes the same JSON as one process.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RowRecord {
    pub law: String,
    pub regime: String,
    pub measured: String,
    pub expected: String,
    pub verdict: String,
    #[serde(default)]
    pub reason: String,
    #[serde(default)]
    pub params: Vec<crate::verify::Param>,
    #[serde(default)]
    pub checks: Vec<crate::verify::Check>,
    #[serde(default)]
    pub seeds: Vec<u64>,
    #[serde(default)]
    pub seconds: f64,
    /// The reading the row was judged under (`verify --variant`).
    #[serde(default = "reference_variant")]
    pub variant: String,
}

fn reference_variant() -> String {
    crate::verify::Variant::REFERENCE.name().into()
}

impl From<&crate::verify::Row> for RowRecord {
    fn from(r: &crate::verify::Row) -> Self {
        RowRecord {
            law: r.law.into(),
            regime: r.regime.clone(),
            measured: r.measured.clone(),
            expected: r.expected.clone(),
            verdict: r.verdict.name().into(),
            reason: r.reason.clone(),
            params: r.params.clone(),
            checks: r.checks.clone(),
            seeds: r.seeds.clone(),
            seconds: r.seconds,
            variant: r.variant.into(),
        }
    }
}

/// The record file of a reproduce task's folder.
pub const SUITE_RECORD: &str = "task.yaml";

/// A suite's work as a plan: one task per `(label, args)`; each task's
/// command is `ripples <args> <result path>`.
pub fn suite_plan(name: &str, suite: Suite, tasks: Vec<(String, Vec<String>)>) -> Plan {
    Plan {
        name: name.into(),
        scene: String::new(),
        axes: vec!["task".into()],
        quantities: Vec::new(),
        from_step: None,
        tasks: tasks
            .into_iter()
            .enumerate()
            .map(|(i, (label, args))| Task {
                id: format!("t{i:06}"),
                cell: i,
                values: vec![label],
                seed: 0,
                sets: Vec::new(),
                args,
            })
            .collect(),
        suite: Some(suite),
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Task {
    pub id: String,
    /// Index of the task's cell (its combination of axis values).
    pub cell: usize,
    /// The cell's axis values, as YAML.
    pub values: Vec<String>,
    pub seed: u64,
    /// `--set` overrides, in order: fixed, axes, observation, seed.
    pub sets: Vec<String>,
    /// A suite task's arguments (the command is `ripples <args> <result>`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub args: Vec<String>,
}

/// Errors of the sweep layer.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad sweep file (exit code 2).
    #[error("{0}")]
    Input(#[from] SceneError),
    #[error("{path}: {message}")]
    Folder { path: PathBuf, message: String },
    /// A plan whose files are not what `sweep plan` wrote (exit code 2).
    #[error(
        "{0}; plan the sweep again (ripples sweep plan SWEEP --out DIR: the results in runs/ that still verify are kept)"
    )]
    Plan(report::manifest::Mismatch),
    #[error(transparent)]
    Report(#[from] report::Error),
}

impl Error {
    pub fn is_input(&self) -> bool {
        match self {
            Error::Input(_) | Error::Folder { .. } | Error::Plan(_) => true,
            Error::Report(e) => e.is_input(),
        }
    }
}

fn folder(path: &Path, message: impl Into<String>) -> Error {
    Error::Folder { path: path.to_path_buf(), message: message.into() }
}
