//! `ripples`: a seed-deterministic implementation of the Bagnoli–Fanelli–
//! Sguanci lattice model of aeolian sand ripples, and the tools to verify it.
//!
//! The core (`lattice`, `rng`, `metropolis`, `binomial`, `model`, `update`,
//! `init`, `observe`, `engine`) does no I/O. `scene` turns YAML into core
//! types; `report` writes outputs. See ARCHITECTURE.md.

pub mod bench;
pub mod binomial;
pub mod bundled;
pub mod compare;
pub mod cost;
pub mod engine;
pub mod ensemble;
pub mod fenwick;
pub mod init;
pub mod lattice;
pub mod metropolis;
pub mod model;
pub mod observe;
pub mod report;
pub mod rng;
pub mod scene;
pub mod stats;
pub mod sweep;
pub mod tracers;
pub mod update;
pub mod verify;

/// The crate version, recorded in every resolved scene.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
