//! The integration tests, as one test crate (one binary to build and link):
//! each module is one area, named for what it guards.
//!
//! Run one area with `cargo test --release --test tests golden::`, one test
//! by (part of) its name.

mod common;

mod acceptance;
mod cli;
mod conformance;
mod figures;
mod fuzz_scene;
mod golden;
mod hard_cases;
mod integrity;
mod json;
mod layers;
mod models;
mod no_alloc;
mod progress;
mod properties;
mod reference;
mod resume;
mod scenes;
mod slurm;
mod sweep;
mod value_stability;
