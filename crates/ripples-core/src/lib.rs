//! The simulation core of `ripples`: the Bagnoli–Fanelli–Sguanci lattice
//! model of aeolian sand ripples and its comparison models, the engine that
//! runs them, the observables and statistics computed from their states,
//! and the acceptance suite built from those.
//!
//! Nothing here does I/O: states come in and numbers go out. Reading
//! scenes and writing results is the `ripples` crate's boundary. See
//! ARCHITECTURE.md for the layers and the rules between them.

pub mod binomial;
pub mod compare;
pub mod conformance;
pub mod cost;
pub mod engine;
pub mod ensemble;
pub mod fenwick;
pub mod init;
pub mod junit;
pub mod lattice;
pub mod metropolis;
pub mod model;
pub mod observe;
pub mod rng;
pub mod stats;
pub mod threads;
pub mod tracers;
pub mod update;
pub mod verify;
