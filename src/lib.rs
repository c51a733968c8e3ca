//! `ripples`: a seed-deterministic implementation of the Bagnoli–Fanelli–
//! Sguanci lattice model of aeolian sand ripples, and the tools to verify it.
//!
//! The simulation core is the `ripples-core` crate, re-exported here module
//! by module; it does no I/O. This crate is the boundary: `scene` turns
//! YAML into core types, `report` writes outputs, `sweep` plans and merges
//! batch runs, `kit` holds the conformance kit's files and outside runs,
//! `bench` holds the benchmark cases. See ARCHITECTURE.md.

pub use ripples_core::{
    binomial, compare, conformance, cost, engine, ensemble, fenwick, init, junit, lattice, metropolis, model, observe,
    rng, stats, tracers, update, verify,
};

pub mod bench;
pub mod bundled;
pub mod kit;
pub mod report;
pub mod scene;
pub mod sweep;

/// The crate version, recorded in every resolved scene.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
