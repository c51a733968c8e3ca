//! Runs a scene in memory: builds the state and the stepper, advances it and
//! hands the state to probes at the steps they ask for. No I/O: probes that
//! write files live in `report`.

use crate::init::{self, Profile};
use crate::lattice::State;
use crate::model::{self, KernelSpec, Stepper};
use std::sync::Arc;

/// A complete, validated run description in core form.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    pub kernel: KernelSpec,
    pub steps: u64,
    pub profile: Profile,
    /// Flowing grains initially on every site.
    pub flowing: u64,
}

/// Something that looks at the state on a schedule (observables, profiles,
/// space–time rows). Called at step 0, at multiples of `every`, and at the
/// final step.
pub trait Probe {
    fn every(&self) -> u64;
    fn record(&mut self, state: &State);
}

pub struct Simulation {
    pub state: State,
    stepper: Box<dyn Stepper>,
}

/// A rayon pool of exactly `threads` workers (`0` means all cores).
pub fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>, rayon::ThreadPoolBuildError> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().map(Arc::new)
}

impl Simulation {
    pub fn new(spec: &RunSpec, pool: Arc<rayon::ThreadPool>) -> Simulation {
        let k = &spec.kernel;
        Simulation {
            state: init::build(&spec.profile, spec.flowing, k.sites, k.seed),
            stepper: model::stepper(k, pool),
        }
    }

    /// Continue from an arbitrary state (tests, hand-made states). The state
    /// must have `spec.kernel.sites` sites.
    pub fn from_state(state: State, kernel: &KernelSpec, pool: Arc<rayon::ThreadPool>) -> Simulation {
        assert_eq!(state.sites(), kernel.sites, "state and kernel disagree on the number of sites");
        Simulation { state, stepper: model::stepper(kernel, pool) }
    }

    pub fn step(&mut self) {
        self.stepper.step(&mut self.state);
    }

    /// Advance to step `until`, calling the probes on their schedule and
    /// `progress` after every step.
    pub fn run_to(&mut self, until: u64, probes: &mut [&mut dyn Probe], progress: &mut dyn FnMut(u64)) {
        let due = |p: &dyn Probe, t: u64| t % p.every() == 0 || t == until;
        if self.state.step == 0 {
            for p in probes.iter_mut() {
                p.record(&self.state);
            }
        }
        while self.state.step < until {
            self.step();
            let t = self.state.step;
            for p in probes.iter_mut() {
                if due(&**p, t) {
                    p.record(&self.state);
                }
            }
            progress(t);
        }
    }
}

/// Run `spec` to the end without probes and return the final state.
pub fn run(spec: &RunSpec, threads: usize) -> Result<State, rayon::ThreadPoolBuildError> {
    let mut sim = Simulation::new(spec, pool(threads)?);
    sim.run_to(spec.steps, &mut [], &mut |_| {});
    Ok(sim.state)
}
