//! This engine as the implementation under test: a case run with a given
//! seed, optionally with a planted defect — the wrong implementations the
//! kit's calibration must catch.
//!
//! The defects are the acceptance suite's ([`Planted`]) and the mistakes an
//! implementer is likely to make when writing the model again: the
//! synchronous order run as a sweep, transport two sites instead of one,
//! erosion before deposition, a window one site too wide, and `β` not divided
//! by `R` in the exponent. Each is a change of the run description or a
//! wrapper around the model's stepper; none touches a kernel.

use super::Case;
use crate::engine::RunSpec;
use crate::init;
use crate::lattice::State;
use crate::model::{self, Stepper};
use crate::update::{Effects, Order};
use crate::verify::Planted;

/// A deliberately wrong implementation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Defect {
    /// One of the acceptance suite's planted defects.
    Suite(Planted),
    /// The synchronous order executed as an ascending in-place sweep.
    SweepForSynchronous,
    /// Flowing grains move twice `hop` sites.
    DoubleHop,
    /// Each step erodes every site before any deposits.
    ErosionFirst,
    /// The window has `R + 1` sites (the mean over them).
    WideWindow,
    /// `exp(−β·k)` instead of `exp(−β·k/R)`.
    UnscaledBeta,
}

impl Defect {
    /// Every defect, in the order of the calibration table.
    pub fn all() -> Vec<Defect> {
        let mut v: Vec<Defect> = Planted::DEFECTS.iter().map(|&p| Defect::Suite(p)).collect();
        v.extend([
            Defect::SweepForSynchronous,
            Defect::DoubleHop,
            Defect::ErosionFirst,
            Defect::WideWindow,
            Defect::UnscaledBeta,
        ]);
        v
    }

    pub fn name(self) -> &'static str {
        match self {
            Defect::Suite(p) => p.name(),
            Defect::SweepForSynchronous => "synchronous order run as a sweep",
            Defect::DoubleHop => "hop 2 instead of 1",
            Defect::ErosionFirst => "erosion before deposition",
            Defect::WideWindow => "window one site too wide",
            Defect::UnscaledBeta => "beta not divided by R",
        }
    }

    /// A short name for command lines and files.
    pub fn key(self) -> &'static str {
        match self {
            Defect::Suite(Planted::FlipShift) => "flip-shift",
            Defect::Suite(Planted::SwapBetas) => "swap-betas",
            Defect::Suite(Planted::DropHalf) => "drop-half",
            Defect::Suite(Planted::NoTransport) => "no-transport",
            Defect::Suite(Planted::FrozenDeposition) => "frozen-deposition",
            Defect::Suite(Planted::LooseAvalanche) => "loose-avalanche",
            Defect::Suite(Planted::None) => "none",
            Defect::SweepForSynchronous => "sweep-for-synchronous",
            Defect::DoubleHop => "double-hop",
            Defect::ErosionFirst => "erosion-first",
            Defect::WideWindow => "wide-window",
            Defect::UnscaledBeta => "unscaled-beta",
        }
    }

    pub fn from_key(s: &str) -> Option<Defect> {
        Defect::all().into_iter().find(|d| d.key() == s)
    }

    /// The run description the defect changes.
    fn apply(self, spec: &mut RunSpec) {
        let k = &mut spec.kernel;
        match self {
            Defect::Suite(p) => p.apply(spec),
            Defect::SweepForSynchronous => {
                if k.order == Order::Synchronous {
                    k.order = Order::Ascending;
                }
            }
            Defect::DoubleHop => k.hop = k.hop.saturating_mul(2),
            Defect::ErosionFirst => {}
            Defect::WideWindow => {
                if let Some(p) = k.model.bfs_mut() {
                    p.window += 1;
                }
            }
            Defect::UnscaledBeta => {
                if let Some(p) = k.model.bfs_mut() {
                    p.beta_erosion *= p.window as f64;
                    p.beta_deposition *= p.window as f64;
                }
            }
        }
    }
}

/// Erosion over every site, then the rest of the step (deposition and
/// transport) at the same step number, so each process keeps its own draws.
struct ErosionFirst {
    erosion: Box<dyn Stepper>,
    rest: Box<dyn Stepper>,
}

impl Stepper for ErosionFirst {
    fn step(&mut self, s: &mut State) {
        let t = s.step;
        self.erosion.step(s);
        s.step = t;
        self.rest.step(s);
    }

    fn deposition_acceptance(&self, h: &[u64], site: usize) -> f64 {
        self.rest.deposition_acceptance(h, site)
    }
}

/// The profiles of `case` run with `seed` (and `defect`), at its record
/// steps, on one thread.
pub fn run(case: &Case, seed: u64, defect: Option<Defect>) -> Vec<State> {
    let mut spec = case.spec.clone();
    spec.kernel.seed = seed;
    if let Some(d) = defect {
        d.apply(&mut spec);
    }
    let pool = crate::ensemble::one_thread();
    let k = &spec.kernel;
    let mut stepper: Box<dyn Stepper> = match defect {
        Some(Defect::ErosionFirst) if k.effects.erosion && k.effects.deposition => {
            let only = |effects: Effects| model::stepper(&crate::model::KernelSpec { effects, ..*k }, pool.clone());
            Box::new(ErosionFirst {
                erosion: only(Effects { deposition: false, erosion: true, transport: false }),
                rest: only(Effects { erosion: false, ..k.effects }),
            })
        }
        _ => model::stepper(k, pool),
    };
    let mut state = init::build(&spec.profile, spec.flowing, k.sites, seed);
    let steps = case.record_steps();
    let mut out = Vec::with_capacity(steps.len());
    for &t in &steps {
        while state.step < t {
            stepper.step(&mut state);
        }
        out.push(state.clone());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defect_keys_are_unique_and_read_back() {
        let all = Defect::all();
        assert_eq!(all.len(), 11);
        for d in &all {
            assert_eq!(Defect::from_key(d.key()), Some(*d));
            assert_eq!(all.iter().filter(|e| e.key() == d.key()).count(), 1);
        }
        assert_eq!(Defect::from_key("none"), None, "the correct model is not a defect");
    }
}
