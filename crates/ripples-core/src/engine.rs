//! Runs a scene in memory: builds the state and the stepper, advances it and
//! hands the state to probes at the steps they ask for. No I/O: probes that
//! write files live in `report`.

use crate::init::{self, Profile};
use crate::lattice::{Cell, State};
use crate::model::{self, KernelSpec, Stepper};
use crate::observe::Quantity;
use crate::tracers::{TracerSpec, Tracers};
use std::borrow::Cow;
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

/// What a scene asks to record, in core form; the probes that record it
/// are the boundary's.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputSpec {
    pub observe_every: u64,
    pub quantities: Vec<Quantity>,
    pub profiles_every: Option<u64>,
    pub spacetime_every: Option<u64>,
}

/// At most this many space–time rows are recorded; the scene loader
/// refuses schedules that would record more (its default gives about 500).
pub const MAX_SPACETIME_ROWS: u64 = 4096;

/// Something that looks at the state on a schedule (observables, profiles,
/// space–time rows). Called at step 0, at multiples of `every`, and at the
/// final step.
pub trait Probe {
    fn every(&self) -> u64;
    fn record(&mut self, state: &State);
}

pub struct Simulation {
    /// The state and its stepper ([`Simulation::state`] reads the state).
    held: Held,
    /// Passive tracers (they do not enter the state or its digest).
    pub tracers: Option<Tracers>,
    kernel: KernelSpec,
    pool: Arc<rayon::ThreadPool>,
    /// Tracer moves per step: `hop mod N` when transport is on, else 0.
    tracer_hop: usize,
    /// The scene's last step: probes also record there.
    final_step: u64,
    /// Whether the probes still have to see the initial state.
    initial_pending: bool,
}

/// The state and its stepper in the cells the run is held in: `u32` (8
/// bytes per site, half the memory traffic of a step) when the model has a
/// stepper for them and the mass fits, else `u64`. The values, the digest
/// and every output are the same either way.
enum Held {
    Wide(State, Box<dyn Stepper>),
    Narrow(State<u32>, Box<dyn Stepper<u32>>),
}

impl Held {
    /// `spec`'s initial state, built in the cells [`cell_bytes`] gives it.
    fn build(spec: &RunSpec, pool: &Arc<rayon::ThreadPool>) -> Held {
        let k = &spec.kernel;
        if cell_bytes(spec) == u32::BYTES
            && let Some(stepper) = model::narrow_stepper(k, pool.clone())
        {
            let state: State<u32> = init::build_in(&spec.profile, spec.flowing, k.sites, k.seed);
            // The bound's proof, once per run: BFS conserves this mass.
            assert!(state.mass() <= u32::MAX_MASS, "an initial mass of {} beyond its bound", state.mass());
            return Held::Narrow(state, stepper);
        }
        Held::wide(init::build(&spec.profile, spec.flowing, k.sites, k.seed), k, pool)
    }

    /// `state` in the narrowest cells `kernel` can step it in.
    fn new(state: State, kernel: &KernelSpec, pool: &Arc<rayon::ThreadPool>) -> Held {
        let Some(stepper) = model::narrow_stepper(kernel, pool.clone()) else { return Held::wide(state, kernel, pool) };
        match state.into_narrow() {
            Ok(narrow) => Held::Narrow(narrow, stepper),
            Err(state) => Held::wide(state, kernel, pool),
        }
    }

    fn wide(state: State, kernel: &KernelSpec, pool: &Arc<rayon::ThreadPool>) -> Held {
        Held::Wide(state, model::stepper(kernel, pool.clone()))
    }

    fn step_index(&self) -> u64 {
        match self {
            Held::Wide(s, _) => s.step,
            Held::Narrow(s, _) => s.step,
        }
    }
}

/// Bytes per count of the cells [`Simulation::new`] holds `spec`'s run in:
/// 4 (`u32`) for a BFS run without avalanches or tracers (tracers read the
/// heights every step in `u64` cells) whose initial mass is bounded by
/// `u32::MAX` ([`init::mass_bound`]; BFS conserves it), else 8.
pub fn cell_bytes(spec: &RunSpec) -> u64 {
    let k = &spec.kernel;
    let light = init::mass_bound(&spec.profile, spec.flowing, k.sites) <= u32::MAX_MASS as u128;
    if model::has_narrow_stepper(k) && spec.tracers.is_none() && light { u32::BYTES } else { u64::BYTES }
}

/// How far tracers move per step: `hop mod N` with transport, else 0.
pub fn tracer_hop(k: &KernelSpec) -> usize {
    if k.effects.transport { (k.hop % k.sites as u64) as usize } else { 0 }
}

pub use crate::threads::pool;

impl Simulation {
    pub fn new(spec: &RunSpec, pool: Arc<rayon::ThreadPool>) -> Simulation {
        let k = &spec.kernel;
        let hop = tracer_hop(k);
        let held = Held::build(spec, &pool);
        let tracers = spec.tracers.map(|t| Tracers::new(t, k.sites, hop, k.seed));
        Simulation { held, tracers, kernel: *k, pool, tracer_hop: hop, final_step: spec.steps, initial_pending: true }
    }

    /// Continue from an arbitrary state (a checkpoint, a hand-made state).
    /// The state must have `kernel.sites` sites.
    pub fn from_state(state: State, kernel: &KernelSpec, pool: Arc<rayon::ThreadPool>) -> Simulation {
        assert_eq!(state.sites(), kernel.sites, "state and kernel disagree on the number of sites");
        Simulation {
            held: Held::new(state, kernel, &pool),
            tracers: None,
            kernel: *kernel,
            pool,
            tracer_hop: tracer_hop(kernel),
            final_step: u64::MAX,
            initial_pending: false,
        }
    }

    /// Continue with tracers restored from a checkpoint.
    pub fn with_tracers(mut self, tracers: Option<Tracers>) -> Simulation {
        if tracers.is_some() {
            self = self.widened();
        }
        self.tracers = tracers;
        self
    }

    /// The same run held in `u64` cells whatever its mass (the values are
    /// the same; for comparing the two and for timing them).
    pub fn widened(mut self) -> Simulation {
        if let Held::Narrow(s, _) = &self.held {
            self.held = Held::wide(s.widen(), &self.kernel, &self.pool);
        }
        self
    }

    /// Bytes per count of the cells the run is held in (4 or 8).
    pub fn cell_bytes(&self) -> u64 {
        match self.held {
            Held::Wide(..) => u64::BYTES,
            Held::Narrow(..) => u32::BYTES,
        }
    }

    /// Set the step at which probes take their last record.
    pub fn with_final_step(mut self, step: u64) -> Simulation {
        self.final_step = step;
        self
    }

    /// The state, in `u64` cells: borrowed when the run is held in them,
    /// else a copy.
    pub fn state(&self) -> Cow<'_, State> {
        match &self.held {
            Held::Wide(s, _) => Cow::Borrowed(s),
            Held::Narrow(s, _) => Cow::Owned(s.widen()),
        }
    }

    /// The state, in `u64` cells.
    pub fn into_state(self) -> State {
        match self.held {
            Held::Wide(s, _) => s,
            Held::Narrow(s, _) => s.widen(),
        }
    }

    /// The number of steps taken (the state's `step`).
    pub fn step_index(&self) -> u64 {
        self.held.step_index()
    }

    /// The state's digest ([`State::digest`]), without a copy.
    pub fn digest(&self) -> u64 {
        match &self.held {
            Held::Wide(s, _) => s.digest(),
            Held::Narrow(s, _) => s.digest(),
        }
    }

    /// The state's mass ([`State::mass`]), without a copy.
    pub fn mass(&self) -> u64 {
        match &self.held {
            Held::Wide(s, _) => s.mass(),
            Held::Narrow(s, _) => s.mass(),
        }
    }

    pub fn step(&mut self) {
        match &mut self.held {
            Held::Wide(s, stepper) => {
                if let Some(t) = self.tracers.as_mut() {
                    t.step(&s.h, &**stepper, self.kernel.seed, s.step, self.tracer_hop);
                }
                stepper.step(s);
            }
            Held::Narrow(s, stepper) => {
                debug_assert!(self.tracers.is_none(), "tracers run in u64 cells");
                stepper.step(s);
            }
        }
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
            let state = self.state();
            for p in probes.iter_mut() {
                p.record(&state);
            }
            self.initial_pending = false;
        }
        while self.step_index() < until {
            self.step();
            let t = self.step_index();
            // One copy of a narrow state per step that any probe records.
            if probes.iter().any(|p| due(&**p, t)) {
                let state = self.state();
                for p in probes.iter_mut() {
                    if due(&**p, t) {
                        p.record(&state);
                    }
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
    Ok(sim.into_state())
}

#[cfg(test)]
mod tracer_tests {
    use super::{RunSpec, Simulation, pool};
    use crate::init::Profile;
    use crate::model::bfs::BfsParams;
    use crate::model::{KernelSpec, ModelParams};
    use crate::update::{Effects, Order, Sampler};

    /// On a perfectly flat, frozen bed `P_dep = e^{−β_d}` everywhere, so the
    /// decay length of ρ(l) is `−1/ln(1 − e^{−β_d})` exactly; 2000 tracers
    /// over 3000 steps recover it within 2 % for β_d = 0.5, 1, 2, 3.
    #[test]
    fn flat_bed_deposition_length_matches_theory() {
        for bd in [0.5, 1.0, 2.0, 3.0] {
            let spec = RunSpec {
                kernel: KernelSpec {
                    seed: 9,
                    sites: 512,
                    model: ModelParams::Bfs(BfsParams {
                        window: 32,
                        shift: 8,
                        beta_erosion: 1.0,
                        beta_deposition: bd,
                        defect: Default::default(),
                    }),
                    order: Order::Synchronous,
                    sampler: Sampler::Binomial,
                    effects: Effects { deposition: false, erosion: false, transport: true },
                    hop: 1,
                    avalanche: None,
                },
                steps: 3000,
                profile: Profile::Flat { height: 20, noise: 0 },
                flowing: 0,
                tracers: Some(crate::tracers::TracerSpec { count: 2000, max_distance: 100_000 }),
            };
            let mut sim = Simulation::new(&spec, pool(1).unwrap());
            sim.run_to(spec.steps, &mut [], &mut |_| true);
            let t = sim.tracers.unwrap();
            let (n, travelled): (f64, f64) =
                t.hist.iter().enumerate().fold((0.0, 0.0), |(n, s), (l, &c)| (n + c as f64, s + (l as f64) * c as f64));
            let p = n / travelled; // MLE of a geometric on l = 1, 2, …
            let lambda = -1.0 / (1.0 - p).ln();
            let theory = -1.0 / (1.0 - (-bd).exp()).ln();
            assert!(n > 50_000.0, "β_d = {bd}: only {n} deposits");
            assert!((lambda / theory - 1.0).abs() < 0.02, "β_d = {bd}: λ = {lambda}, theory {theory}");
            assert_eq!(t.hist[0], 0, "every distance is at least one hop");
        }
    }
}

#[cfg(test)]
mod cell_tests {
    use super::{RunSpec, Simulation, cell_bytes, pool};
    use crate::init::Profile;
    use crate::model::bfs::BfsParams;
    use crate::model::{Avalanche, KernelSpec, ModelParams, NoParams};
    use crate::tracers::TracerSpec;
    use crate::update::{Effects, Order, Sampler};

    fn spec(model: ModelParams, height: u64, flowing: u64) -> RunSpec {
        RunSpec {
            kernel: KernelSpec {
                seed: 3,
                sites: 1000,
                model,
                order: Order::Synchronous,
                sampler: Sampler::Binomial,
                effects: Effects::ALL,
                hop: 1,
                avalanche: None,
            },
            steps: 20,
            profile: Profile::Flat { height, noise: 2 },
            flowing,
            tracers: None,
        }
    }

    /// A light BFS run is held in u32 cells; a run whose mass bound passes
    /// `u32::MAX` by one grain, one with tracers or avalanches, and the other
    /// models in u64 cells. Each reaches the state of the same run held in
    /// u64 cells, step for step.
    #[test]
    fn a_run_is_held_in_u32_cells_exactly_when_its_mass_allows() {
        let bfs = ModelParams::Bfs(BfsParams {
            window: 32,
            shift: 8,
            beta_erosion: 1.0,
            beta_deposition: 1.0,
            defect: Default::default(),
        });
        let no =
            ModelParams::NishimoriOuchi(NoParams { q: 1.0, l0: 20.0, b: 1.0, d: 0.1, saltation: true, creep: true });
        // 1000 sites × (height + 2 + flowing) against u32::MAX.
        let edge = u32::MAX as u64 / 1000 - 2 - 1;
        let mut cases =
            vec![(spec(bfs, 50, 1), 4), (spec(bfs, edge, 1), 4), (spec(bfs, edge, 2), 8), (spec(no, 50, 0), 8)];
        let mut traced = spec(bfs, 50, 1);
        traced.tracers = Some(TracerSpec { count: 10, max_distance: 100 });
        cases.push((traced, 8));
        let mut avalanching = spec(bfs, 50, 1);
        avalanching.kernel.avalanche = Some(Avalanche { slope: 3, lee_only: false });
        cases.push((avalanching, 8));
        for (i, (s, bytes)) in cases.iter().enumerate() {
            assert_eq!(cell_bytes(s), *bytes, "case {i}");
            let mut sim = Simulation::new(s, pool(1).unwrap());
            assert_eq!(sim.cell_bytes(), *bytes, "case {i}");
            let mut wide = Simulation::new(s, pool(1).unwrap()).widened();
            assert_eq!(wide.cell_bytes(), 8);
            for _ in 0..s.steps {
                sim.step();
                wide.step();
            }
            assert_eq!((sim.digest(), sim.mass()), (wide.digest(), wide.mass()), "case {i}");
            assert_eq!(*sim.state(), wide.into_state(), "case {i}");
        }
    }
}
