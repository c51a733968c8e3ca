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

use crate::lattice::{Cell, State};
use crate::update::{Effects, Order, Sampler};
use std::sync::Arc;

/// Advances a state by one step. Implementations own their scratch buffers
/// (allocated at construction) and never allocate inside `step`. Every
/// model steps [`State`]; BFS also steps `State<u32>` ([`narrow_stepper`]),
/// with the same values.
pub trait Stepper<C: Cell = u64>: Send {
    fn step(&mut self, state: &mut State<C>);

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

/// A model kind: what a scene's `model.kind` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Bfs,
    NishimoriOuchi,
    Sca,
}

/// What the rest of the program knows of a model kind, stated once, by
/// the kind's own module: the scene layer checks scenes against it, the
/// comparison of kinds takes its parameters from it.
#[derive(Debug)]
pub struct Facts {
    /// The scene name (`model.kind`).
    pub name: &'static str,
    /// The scene fields of its parameters, all required.
    pub params: &'static [&'static str],
    /// The effects (scene names) a scene may switch on, and those on when
    /// a scene lists none.
    pub effects: &'static [&'static str],
    pub default_effects: &'static [&'static str],
    /// Effects the kind cannot run without, each with what a scene that
    /// leaves it out is told.
    pub required_effects: &'static [(&'static str, &'static str)],
    /// Whether it has a layer of flowing grains (initial flowing grains,
    /// transport, the deposition sampler and its precision).
    pub flowing: bool,
    /// What it brings when a scene of another kind is run under it.
    pub comparison: Comparison,
    /// The bundled scene of the kind, whose parameters `comparison` repeats.
    pub scene: &'static str,
}

/// The part of a [`KernelSpec`] a kind brings to `compare --models`: the
/// parameters of the kind's bundled scene (a test holds them equal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    pub model: ModelParams,
    pub effects: Effects,
    pub sampler: Sampler,
    pub hop: u64,
    pub avalanche: Option<Avalanche>,
}

impl Comparison {
    /// A kernel of these parameters.
    pub fn kernel(&self, seed: u64, sites: usize, order: Order) -> KernelSpec {
        KernelSpec {
            seed,
            sites,
            model: self.model,
            order,
            sampler: self.sampler,
            effects: self.effects,
            hop: self.hop,
            avalanche: self.avalanche,
        }
    }
}

impl Kind {
    pub const ALL: [Kind; 3] = [Kind::Bfs, Kind::NishimoriOuchi, Kind::Sca];

    pub fn facts(self) -> &'static Facts {
        match self {
            Kind::Bfs => &bfs::FACTS,
            Kind::NishimoriOuchi => &nishimori_ouchi::FACTS,
            Kind::Sca => &nishimori_ouchi::SCA_FACTS,
        }
    }

    pub fn name(self) -> &'static str {
        self.facts().name
    }

    pub fn from_name(name: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Every kind's scene name, in [`Kind::ALL`]'s order.
    pub fn names() -> Vec<&'static str> {
        Kind::ALL.iter().map(|k| k.name()).collect()
    }
}

impl ModelParams {
    pub fn model_kind(&self) -> Kind {
        match self {
            ModelParams::Bfs(_) => Kind::Bfs,
            ModelParams::NishimoriOuchi(_) => Kind::NishimoriOuchi,
            ModelParams::Sca(_) => Kind::Sca,
        }
    }

    /// The scene name of the model kind.
    pub fn kind(&self) -> &'static str {
        self.model_kind().name()
    }

    pub fn facts(&self) -> &'static Facts {
        self.model_kind().facts()
    }

    /// The window of the mass bound (`bfs::mass_limit`): BFS's window;
    /// 1 for a model without window sums, whose heights alone must stay
    /// in range.
    pub fn mass_window(&self) -> u64 {
        match self {
            ModelParams::Bfs(p) => p.window,
            ModelParams::NishimoriOuchi(_) | ModelParams::Sca(_) => 1,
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

/// The bytes the stepper for `spec` allocates (buffers and tables), an
/// upper estimate for every thread count, known before it is built.
pub fn buffer_bytes(spec: &KernelSpec) -> u64 {
    let own = match spec.model {
        ModelParams::Bfs(p) => bfs::buffer_bytes(spec, &p),
        ModelParams::NishimoriOuchi(_) | ModelParams::Sca(_) => nishimori_ouchi::buffer_bytes(spec),
    };
    own + spec.avalanche.map_or(0, |_| avalanche::buffer_bytes(spec.sites))
}

/// A model's key parameters for a figure's caption, from its module.
#[derive(Clone, Debug, PartialEq)]
pub struct Description {
    /// `(symbol, value)`: `R`, `S`, `β_e`, `β_d` for BFS.
    pub params: Vec<(&'static str, String)>,
    /// What is switched off or approximate, then the avalanche slope.
    pub notes: Vec<String>,
}

pub fn describe(spec: &KernelSpec) -> Description {
    let mut d = match spec.model {
        ModelParams::Bfs(p) => bfs::describe(spec, &p),
        ModelParams::NishimoriOuchi(p) | ModelParams::Sca(p) => nishimori_ouchi::describe(&p),
    };
    if let Some(a) = spec.avalanche {
        d.notes.push(format!("avalanche slope {}{}", a.slope, if a.lee_only { " (lee faces)" } else { "" }));
    }
    d
}

/// The stepper for `spec`. `pool` runs the parallel parts; its size never
/// changes the result.
pub fn stepper(spec: &KernelSpec, pool: Arc<rayon::ThreadPool>) -> Box<dyn Stepper> {
    let inner = match spec.model {
        ModelParams::Bfs(p) => {
            let k = bfs::Kernel::new(spec.seed, spec.sites, &p, spec.effects, spec.hop);
            bfs::stepper::<u64>(k, spec.order, spec.sampler, pool)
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

/// The stepper for `spec` over `u32` cells, for a model that has one: BFS
/// without avalanches (`None` otherwise). The caller keeps the state's mass
/// within `u32::MAX` ([`State::into_narrow`]); every process of BFS conserves it.
pub fn narrow_stepper(spec: &KernelSpec, pool: Arc<rayon::ThreadPool>) -> Option<Box<dyn Stepper<u32>>> {
    match (spec.model, spec.avalanche) {
        (ModelParams::Bfs(p), None) => {
            let k = bfs::Kernel::new(spec.seed, spec.sites, &p, spec.effects, spec.hop);
            Some(bfs::stepper::<u32>(k, spec.order, spec.sampler, pool))
        }
        _ => None,
    }
}

/// Whether [`narrow_stepper`] has a stepper for `spec` (without building it).
pub fn has_narrow_stepper(spec: &KernelSpec) -> bool {
    matches!((spec.model, spec.avalanche), (ModelParams::Bfs(_), None))
}
