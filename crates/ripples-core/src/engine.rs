//! Runs a scene in memory: builds the state and the stepper, advances it and
//! hands the state to probes at the steps they ask for. No I/O: probes that
//! write files live in `report`.

use crate::init::{self, Profile};
use crate::lattice::State;
use crate::model::{self, KernelSpec, Stepper};
use crate::tracers::{TracerSpec, Tracers};
use std::sync::Arc;

/// A complete, validated run description in core form.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    pub kernel: KernelSpec,
    pub steps: u64,
    pub profile: Profile,
    /// Flowing grains initially on every site.
    pub flowing: u64,
    /// Passive tracers, when the scene asks for them.
    pub tracers: Option<TracerSpec>,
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
    /// Passive tracers (they do not enter the state or its digest).
    pub tracers: Option<Tracers>,
    stepper: Box<dyn Stepper>,
    seed: u64,
    /// Tracer moves per step: `hop mod N` when transport is on, else 0.
    tracer_hop: usize,
    /// The scene's last step: probes also record there.
    final_step: u64,
    /// Whether the probes still have to see the initial state.
    initial_pending: bool,
}

/// How far tracers move per step: `hop mod N` with transport, else 0.
pub fn tracer_hop(k: &KernelSpec) -> usize {
    if k.effects.transport { (k.hop % k.sites as u64) as usize } else { 0 }
}

/// A rayon pool of exactly `threads` workers (`0` means all cores).
pub fn pool(threads: usize) -> Result<Arc<rayon::ThreadPool>, rayon::ThreadPoolBuildError> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().map(Arc::new)
}

impl Simulation {
    pub fn new(spec: &RunSpec, pool: Arc<rayon::ThreadPool>) -> Simulation {
        let k = &spec.kernel;
        let hop = tracer_hop(k);
        Simulation {
            state: init::build(&spec.profile, spec.flowing, k.sites, k.seed),
            tracers: spec.tracers.map(|t| Tracers::new(t, k.sites, hop, k.seed)),
            stepper: model::stepper(k, pool),
            seed: k.seed,
            tracer_hop: hop,
            final_step: spec.steps,
            initial_pending: true,
        }
    }

    /// Continue from an arbitrary state (a checkpoint, a hand-made state).
    /// The state must have `kernel.sites` sites.
    pub fn from_state(state: State, kernel: &KernelSpec, pool: Arc<rayon::ThreadPool>) -> Simulation {
        assert_eq!(state.sites(), kernel.sites, "state and kernel disagree on the number of sites");
        Simulation {
            state,
            tracers: None,
            stepper: model::stepper(kernel, pool),
            seed: kernel.seed,
            tracer_hop: tracer_hop(kernel),
            final_step: u64::MAX,
            initial_pending: false,
        }
    }

    /// Continue with tracers restored from a checkpoint.
    pub fn with_tracers(mut self, tracers: Option<Tracers>) -> Simulation {
        self.tracers = tracers;
        self
    }

    /// Set the step at which probes take their last record.
    pub fn with_final_step(mut self, step: u64) -> Simulation {
        self.final_step = step;
        self
    }

    pub fn step(&mut self) {
        if let Some(t) = self.tracers.as_mut() {
            t.step(&self.state.h, &*self.stepper, self.seed, self.state.step, self.tracer_hop);
        }
        self.stepper.step(&mut self.state);
    }

    /// Advance to step `until`, calling the probes on their schedule and
    /// `after_step` after every step; it returns `false` to stop at that step
    /// boundary. Returns whether `until` was reached.
    pub fn run_to(
        &mut self,
        until: u64,
        probes: &mut [&mut dyn Probe],
        after_step: &mut dyn FnMut(u64) -> bool,
    ) -> bool {
        let last = self.final_step;
        let due = |p: &dyn Probe, t: u64| t.is_multiple_of(p.every()) || t == last;
        if self.initial_pending {
            for p in probes.iter_mut() {
                p.record(&self.state);
            }
            self.initial_pending = false;
        }
        while self.state.step < until {
            self.step();
            let t = self.state.step;
            for p in probes.iter_mut() {
                if due(&**p, t) {
                    p.record(&self.state);
                }
            }
            if !after_step(t) && t < until {
                return false;
            }
        }
        true
    }
}

/// Run `spec` to the end without probes and return the final state.
pub fn run(spec: &RunSpec, threads: usize) -> Result<State, rayon::ThreadPoolBuildError> {
    let mut sim = Simulation::new(spec, pool(threads)?);
    sim.run_to(spec.steps, &mut [], &mut |_| true);
    Ok(sim.state)
}
