//! Variants of one scene side by side over time: model kinds, or update
//! orders. For model kinds, the scene's lattice, initial
//! bed, steps, seed and update order, run under each model — with the
//! scene's own parameters for the scene's kind and, for the others, the
//! parameters each kind's module states for comparison
//! ([`crate::model::Facts::comparison`], those of its bundled scene). For
//! orders, the scene itself under each order. Replica `r` has the same
//! seed under every variant, so the initial beds are identical.

use crate::engine::RunSpec;
use crate::ensemble::{self, Replica};
use crate::lattice::State;
use crate::model::Kind;
use crate::model::bfs::mass_excess;
use crate::observe::ripples::{Segmentation, stats as ripple_stats};
use crate::stats::{self, Summary};
use crate::update::Order;

/// Why a scene cannot run under a model kind.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum VariantError {
    #[error("unknown model {0:?}; allowed: {allowed}", allowed = Kind::names().join(", "))]
    UnknownKind(String),
    /// The bed is too massive for the kind's window sums.
    #[error("{kind}: {why}")]
    TooMassive { kind: &'static str, why: String },
}

/// `base` run under model `kind` (a scene name).
pub fn variant(base: &RunSpec, kind: &str) -> Result<RunSpec, VariantError> {
    let mut s = base.clone();
    if base.kernel.model.kind() != kind {
        let k = Kind::from_name(kind).ok_or_else(|| VariantError::UnknownKind(kind.to_owned()))?;
        let c = k.facts().comparison;
        s.kernel.model = c.model;
        s.kernel.effects = c.effects;
        s.kernel.avalanche = c.avalanche;
        s.kernel.sampler = c.sampler;
        s.kernel.hop = c.hop;
        if !k.facts().flowing {
            s.flowing = 0;
        }
        // Tracers follow BFS's flowing grains.
        if k != Kind::Bfs {
            s.tracers = None;
        }
        // The loader's bound for the scene's own kind does not cover BFS.
        let excess = mass_excess(s.kernel.sites as u64, c.model.mass_window(), s.profile.max_height(), s.flowing);
        if let Some(why) = excess {
            return Err(VariantError::TooMassive { kind: k.name(), why });
        }
    }
    Ok(s)
}

/// Median σ (NaN when undetermined) and h_max.
fn measure(s: &State) -> Vec<f64> {
    let st = ripple_stats(&s.h, &Segmentation::default());
    let hmax = s.h.iter().max().unwrap_or(&0) - s.h.iter().min().unwrap_or(&0);
    vec![st.sigma_median.unwrap_or(f64::NAN), hmax as f64]
}

/// The bootstrap seed of column `col` at step `t`: a band is a function
/// of the values alone.
pub fn band_seed(t: u64, col: usize) -> u64 {
    t ^ ((col as u64) << 56)
}

pub const SIGMA: usize = 0;
pub const HMAX: usize = 1;

/// One variant's ensemble, observed every `every` steps.
pub struct ModelRun {
    /// The variant: a model kind's name, or an update order's.
    pub name: &'static str,
    /// The parameters used, as the kernel records them.
    pub params: String,
    pub replicas: Vec<Replica>,
}

impl ModelRun {
    /// Column `col` at observation `k` over the replicas that determined
    /// it (σ has no value without ripples), by [`stats::summarize`] (the
    /// one rule of every table and file; figures draw bootstrap bands).
    pub fn at(&self, k: usize, col: usize) -> Summary {
        stats::summarize(&self.replicas.iter().map(|r| r.series[k][col]).collect::<Vec<_>>(), 0.95)
    }

    pub fn steps(&self) -> &[u64] {
        &self.replicas[0].steps
    }
}

/// A model's parameters as the scene names them (the table's header line).
fn describe(model: &crate::model::ModelParams, avalanche: Option<crate::model::Avalanche>) -> String {
    use crate::model::ModelParams::*;
    let mut s = match model {
        Bfs(p) => format!(
            "window {}, shift {}, beta_erosion {}, beta_deposition {}",
            p.window, p.shift, p.beta_erosion, p.beta_deposition
        ),
        NishimoriOuchi(p) | Sca(p) => format!(
            "q {}, l0 {}, b {}, d {}{}{}",
            p.q,
            p.l0,
            p.b,
            p.d,
            if p.saltation { "" } else { ", no saltation" },
            if p.creep { "" } else { ", no creep" }
        ),
    };
    if let Some(a) = avalanche {
        s += &format!("; avalanche slope {}{}", a.slope, if a.lee_only { ", lee faces only" } else { "" });
    }
    s
}

/// Run `base` under each of `kinds` (names from [`Kind::names`]).
/// Every variant is built before any runs, so a bad one costs nothing.
pub fn compare(
    base: &RunSpec,
    kinds: &[&'static str],
    replicas: usize,
    every: u64,
    threads: usize,
) -> Result<Vec<ModelRun>, VariantError> {
    let specs = kinds.iter().map(|&k| variant(base, k).map(|s| (k, s))).collect::<Result<Vec<_>, _>>()?;
    Ok(specs
        .into_iter()
        .map(|(kind, spec)| run_variant(kind, &spec, base.kernel.seed, replicas, every, threads))
        .collect())
}

/// Run `base` under each of `orders` (its own model and parameters).
pub fn orders(base: &RunSpec, orders: &[Order], replicas: usize, every: u64, threads: usize) -> Vec<ModelRun> {
    orders
        .iter()
        .map(|&o| {
            let mut spec = base.clone();
            spec.kernel.order = o;
            run_variant(o.name(), &spec, base.kernel.seed, replicas, every, threads)
        })
        .collect()
}

fn run_variant(name: &'static str, spec: &RunSpec, seed: u64, replicas: usize, every: u64, threads: usize) -> ModelRun {
    let reps = ensemble::run(spec, seed, replicas, every, threads, measure);
    ModelRun { name, params: describe(&spec.kernel.model, spec.kernel.avalanche), replicas: reps }
}
