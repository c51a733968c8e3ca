//! The model layer: every model is a way to advance a [`State`] by one step.
//!
//! A model lives in its own module and exposes a constructor that returns a
//! boxed [`Stepper`] specialised for the scene (order, sampler, effects), so
//! the engine, the scenes, the digest and the outputs are shared and a new
//! model is a new module plus one arm in [`stepper`].

pub mod bfs;

use crate::lattice::State;
use crate::update::{Effects, Order, Sampler};
use std::sync::Arc;

/// Advances a state by one step. Implementations own their scratch buffers
/// (allocated at construction) and never allocate inside `step`.
pub trait Stepper: Send {
    fn step(&mut self, state: &mut State);

    /// The probability that one flowing grain at `site` deposits, for the
    /// heights `h` (passive tracers use it; not on the kernel's hot path).
    fn deposition_acceptance(&self, h: &[u64], site: usize) -> f64;
}

/// Model parameters in core form, one variant per model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModelParams {
    Bfs(bfs::BfsParams),
}

/// Everything that determines the step function, independent of I/O.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelSpec {
    pub seed: u64,
    pub sites: usize,
    pub model: ModelParams,
    pub order: Order,
    pub sampler: Sampler,
    pub effects: Effects,
    /// Transport distance in sites (taken modulo `N`).
    pub hop: u64,
}

/// The stepper for `spec`. `pool` runs the parallel parts; its size never
/// changes the result.
pub fn stepper(spec: &KernelSpec, pool: Arc<rayon::ThreadPool>) -> Box<dyn Stepper> {
    match spec.model {
        ModelParams::Bfs(p) => {
            let k = bfs::Kernel::new(spec.seed, spec.sites, &p, spec.effects, spec.hop);
            bfs::stepper(k, spec.order, spec.sampler, pool)
        }
    }
}
