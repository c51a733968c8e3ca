//! The model layer: every model is a way to advance a [`State`] by one step.
//!
//! A model lives in its own module and exposes a constructor that returns a
//! boxed [`Stepper`] specialised for the scene (order, sampler, effects), so
//! the engine, the scenes, the digest and the outputs are shared and a new
//! model is a new module plus one arm in [`stepper`]. Effects that apply to
//! any model (avalanches) wrap the model's stepper.

pub mod avalanche;
pub mod bfs;
pub mod nishimori_ouchi;

pub use avalanche::Avalanche;
pub use nishimori_ouchi::NoParams;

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
    NishimoriOuchi(NoParams),
    /// The SCA-style model: Nishimori–Ouchi saltation and creep, with the
    /// avalanche effect required (its threshold is in [`KernelSpec`]).
    Sca(NoParams),
}

impl ModelParams {
    /// The scene name of the model kind.
    pub fn kind(&self) -> &'static str {
        match self {
            ModelParams::Bfs(_) => "bfs",
            ModelParams::NishimoriOuchi(_) => "nishimori_ouchi",
            ModelParams::Sca(_) => "sca",
        }
    }

    /// The BFS parameters, if this is the BFS model.
    pub fn bfs_mut(&mut self) -> Option<&mut bfs::BfsParams> {
        match self {
            ModelParams::Bfs(p) => Some(p),
            _ => None,
        }
    }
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
    /// Avalanches after every step (any model); `None` is off.
    pub avalanche: Option<Avalanche>,
}

/// The stepper for `spec`. `pool` runs the parallel parts; its size never
/// changes the result.
pub fn stepper(spec: &KernelSpec, pool: Arc<rayon::ThreadPool>) -> Box<dyn Stepper> {
    let inner = match spec.model {
        ModelParams::Bfs(p) => {
            let k = bfs::Kernel::new(spec.seed, spec.sites, &p, spec.effects, spec.hop);
            bfs::stepper(k, spec.order, spec.sampler, pool)
        }
        ModelParams::NishimoriOuchi(p) | ModelParams::Sca(p) => {
            Box::new(nishimori_ouchi::NishimoriOuchi::new(p, spec.seed, spec.sites, spec.order))
        }
    };
    match spec.avalanche {
        Some(a) => Box::new(avalanche::WithAvalanche { inner, relaxer: avalanche::Relaxer::new(a, spec.sites) }),
        None => inner,
    }
}
