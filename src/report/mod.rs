//! Outputs of a run, written at the boundary: the run folder, its CSV files
//! and the space–time image. The step loop sees only [`Probe`]s.

pub mod caption;
pub mod checkpoint;
pub mod compare_report;
mod ensemble;
pub mod html;
pub mod lock;
pub mod manifest;
pub mod memory_limit;
mod outdir;
pub mod plot;
pub(crate) mod probes;
pub mod provenance;
pub mod reproduce;
pub mod spacetime;
pub mod verdicts;
pub mod verify_report;

mod error;
mod files;
mod memory;
mod run;

pub use ensemble::{EnsembleSummary, execute_ensemble};
pub(crate) use error::io;
pub use error::{Error, error_chain};
pub use files::*;
pub use memory::*;
pub use outdir::{OutDir, partial_path};
pub use run::*;

pub use crate::engine::OutputSpec;
