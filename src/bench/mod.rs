//! The benchmark cases: the fixtures of three regimes (a shallow developed
//! bed, a growing bed, a deep developed bed), the kernels that
//! `benches/step.rs` times with criterion, `ripples bench` times by itself
//! and `ci/perf-check` counts instructions of, and two straightforward
//! implementations of the same rules ([`baseline`]: the literal one and
//! the sliding one) timed beside them. One
//! definition for all three tools, so they measure the same thing.
//!
//! Every fixture is `N = 2^16`, `R = 32`, `S = 8`, `β_e = β_d = 1`, made by
//! a fixed run of the model ([`Regime`]); the reference regime is the
//! shallow bed (`20 ± 2` grains after 1500 synchronous steps, when the
//! instability has grown into ripples). [`targets`] turns the timings of a
//! run into its performance targets, [`timing`] takes them.

pub mod baseline;
pub mod history;
pub mod rates;
pub mod report;
pub mod targets;
pub mod timing;

use crate::engine::{Probe, RunSpec, Simulation, pool};
use crate::ensemble::{combined_digest, one_thread, replica_seed};
use crate::init::Profile;
use crate::lattice::State;
use crate::model::bfs::BfsParams;
use crate::model::{Avalanche, KernelSpec, ModelParams, NoParams};
use crate::report::probes::Observables;
use crate::update::{Effects, Order, Sampler};
use baseline::Sums;

/// Sites of every fixture.
pub const SITES: usize = 1 << 16;
/// Steps from the flat bed to the shallow (reference) fixture.
pub const FIXTURE_STEPS: u64 = 1500;
/// The fixtures' seed.
pub const FIXTURE_SEED: u64 = 1;

/// The beds the cases run on. Each is made by a fixed run of the model
/// (synchronous, exact binomial, seed [`FIXTURE_SEED`], `R = 32`, `S = 8`,
/// `β_e = β_d = 1`) from a flat bed with `± 2` grains of noise; the growing
/// and deep beds are run on `2^14` sites and laid four times side by side
/// (a periodic bed stays periodic; the ripples are far shorter than
/// `2^14` sites), which makes them four times cheaper to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Regime {
    /// 20 grains after 1500 steps: developed ripples with bedrock between
    /// them (on this bed 64 % of the sites carry no flowing grains and 63 %
    /// are bare), the cheap regime.
    Shallow,
    /// 50 grains after 1000 steps: the instability growing, no site bare
    /// and flowing grains at most sites, where runs from a flat bed spend
    /// their first thousands of steps.
    Growing,
    /// 1000 grains after 2000 steps: ripples formed on a bed that never
    /// reaches bedrock, with tens of flowing grains per site.
    Deep,
}

/// How a regime's fixture is made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Recipe {
    pub height: u64,
    pub steps: u64,
    /// Sites of the run; the fixture is `SITES / run_sites` copies of it.
    pub run_sites: usize,
}

impl Regime {
    pub const ALL: [Regime; 3] = [Regime::Shallow, Regime::Growing, Regime::Deep];

    pub fn name(self) -> &'static str {
        match self {
            Regime::Shallow => "shallow",
            Regime::Growing => "growing",
            Regime::Deep => "deep",
        }
    }

    pub fn from_name(name: &str) -> Option<Regime> {
        Regime::ALL.into_iter().find(|r| r.name() == name)
    }

    pub fn recipe(self) -> Recipe {
        match self {
            Regime::Shallow => Recipe { height: 20, steps: FIXTURE_STEPS, run_sites: SITES },
            Regime::Growing => Recipe { height: 50, steps: 1000, run_sites: SITES / 4 },
            Regime::Deep => Recipe { height: 1000, steps: 2000, run_sites: SITES / 4 },
        }
    }

    /// One line for tables and `bench --json`.
    pub fn describe(self) -> String {
        let r = self.recipe();
        let tiled = if r.run_sites == SITES { String::new() } else { format!(" on {} sites tiled", r.run_sites) };
        format!(
            "{}: N = {SITES}, R = 32, S = 8, beta_e = beta_d = 1, flat {} +- 2 after {} synchronous steps{tiled}, seed {FIXTURE_SEED}",
            self.name(),
            r.height,
            r.steps
        )
    }

    /// The regime's fixture, built by its run (about 1.5 s for the shallow
    /// bed, less for the others).
    pub fn fixture(self) -> State {
        let r = self.recipe();
        let spec = RunSpec {
            kernel: bfs_kernel(r.run_sites, Synchronous, Binomial, 32),
            steps: r.steps,
            profile: Profile::Flat { height: r.height, noise: 2 },
            flowing: 0,
            tracers: None,
        };
        let s = crate::engine::run(&spec, 1).expect("a one-thread pool");
        tile(&s, SITES / r.run_sites)
    }
}

/// The fixtures a set of cases runs on, built once each.
#[derive(Clone, Debug, Default)]
pub struct Fixtures {
    states: Vec<(Regime, State)>,
}

impl Fixtures {
    /// Every regime the cases need, built by its run unless given.
    pub fn for_cases(cases: &[Case], mut given: impl FnMut(Regime) -> Option<State>) -> Fixtures {
        let mut f = Fixtures::default();
        for c in cases {
            if f.states.iter().all(|(r, _)| *r != c.regime) {
                let s = given(c.regime).unwrap_or_else(|| c.regime.fixture());
                f.states.push((c.regime, s));
            }
        }
        f
    }

    /// The fixture of `regime`; panics unless [`Fixtures::for_cases`] built it.
    pub fn of(&self, regime: Regime) -> &State {
        &self.states.iter().find(|(r, _)| *r == regime).expect("a fixture for every case's regime").1
    }
}

/// What a case runs on the fixture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Bfs {
        order: Order,
        sampler: Sampler,
        window: u64,
    },
    /// Nishimori–Ouchi with the bundled scene's parameters (`q = 1,
    /// l0 = 20, b = 1, D = 0.1`), synchronous; with `avalanche`, SCA (`T = 3`).
    NishimoriOuchi {
        avalanche: bool,
    },
    /// [`SCENE`] loaded as `ripples run` loads it and advanced by the
    /// engine's run loop with the observables probe `ripples run` attaches
    /// (the scene observes nothing): the cost of the scene layer around
    /// the bare `synchronous` kernel.
    Scene,
    /// `replicas` copies of the fixture with replica seeds, replica-parallel
    /// as `ripples run --replicas` runs them (each replica on one thread).
    Ensemble {
        replicas: usize,
    },
    /// Not the model: a reference loop of the machine's own, eight
    /// independent scalar integer chains in each of two halves ([`churn`]),
    /// run by `threads` threads. It keeps a core's execution units busy,
    /// as the synchronous kernel does, and touches no memory, so its
    /// 2 / 1-thread ratio is what this machine's two cores give
    /// execution-bound code (two virtual CPUs on one physical core, or one
    /// disturbed by another tenant, give far less than 2×). Reported
    /// beside the thread-scaling targets, not as one.
    Machine,
    /// A straightforward implementation of the synchronous step
    /// ([`baseline::Baseline`]), what the kernel's speed is measured against:
    /// its windows summed literally or sliding.
    Baseline(Sums),
}

/// Iterations of each of the [`Kind::Machine`] loop's two halves per step
/// (its "site-updates" are these iterations).
pub const MACHINE_ITERS: usize = SITES / 2;

/// The scene of [`Kind::Scene`]: the fixture's model with only the three
/// BFS processes and no observables, tracers or outputs.
pub const SCENE: &str = "name: bare-kernel
seed: 1
steps: 1000000000
lattice: { sites: 65536 }
model: { window: 32, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0 }
effects: [deposition, erosion, transport]
initial: { kind: flat, height: 20, noise: 2 }
observe: { every: 1000000000, quantities: [] }
";

/// One benchmark case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Case {
    pub name: &'static str,
    pub kind: Kind,
    pub threads: usize,
    /// Copies of the fixture laid side by side (`N = tiles · 2^16`).
    pub tiles: usize,
    /// The bed it starts from.
    pub regime: Regime,
    /// Held in `u64` cells although the engine would hold it in `u32`
    /// ones (`Simulation::widened`), to time what the narrow state buys.
    pub wide: bool,
}

const fn bfs(name: &'static str, order: Order, sampler: Sampler, window: u64, threads: usize, tiles: usize) -> Case {
    Case { name, kind: Kind::Bfs { order, sampler, window }, threads, tiles, regime: Regime::Shallow, wide: false }
}

/// `c` in `u64` cells, named `name`.
const fn in_u64_cells(name: &'static str, c: Case) -> Case {
    Case { name, wide: true, ..c }
}

const fn on(regime: Regime, c: Case) -> Case {
    Case { regime, ..c }
}

const fn simple(name: &'static str, kind: Kind, threads: usize) -> Case {
    Case { name, kind, threads, tiles: 1, regime: Regime::Shallow, wide: false }
}

use Order::*;
use Sampler::*;

/// Every case, the reference (`synchronous`) first.
pub const CASES: &[Case] = &[
    bfs("synchronous", Synchronous, Binomial, 32, 1, 1),
    bfs("ascending", Ascending, Binomial, 32, 1, 1),
    bfs("descending", Descending, Binomial, 32, 1, 1),
    bfs("random", Random, Binomial, 32, 1, 1),
    bfs("synchronous/per-grain", Synchronous, PerGrain, 32, 1, 1),
    bfs("synchronous/grain16", Synchronous, Grain16, 32, 1, 1),
    bfs("synchronous/R=2", Synchronous, Binomial, 2, 1, 1),
    bfs("synchronous/R=1024", Synchronous, Binomial, 1024, 1, 1),
    bfs("synchronous/N=2^20/1-thread", Synchronous, Binomial, 32, 1, 16),
    bfs("synchronous/N=2^20/2-threads", Synchronous, Binomial, 32, 2, 16),
    simple("nishimori-ouchi", Kind::NishimoriOuchi { avalanche: false }, 1),
    simple("sca", Kind::NishimoriOuchi { avalanche: true }, 1),
    simple("scene/effects-only", Kind::Scene, 1),
    simple("ensemble/64/1-thread", Kind::Ensemble { replicas: 64 }, 1),
    simple("ensemble/64/2-threads", Kind::Ensemble { replicas: 64 }, 2),
    simple("machine/1-thread", Kind::Machine, 1),
    simple("machine/2-threads", Kind::Machine, 2),
    simple("baseline/literal", Kind::Baseline(Sums::Literal), 1),
    simple("baseline/sliding", Kind::Baseline(Sums::Sliding), 1),
    on(Regime::Growing, bfs("growing/synchronous", Synchronous, Binomial, 32, 1, 1)),
    on(Regime::Growing, simple("growing/baseline/literal", Kind::Baseline(Sums::Literal), 1)),
    on(Regime::Growing, simple("growing/baseline/sliding", Kind::Baseline(Sums::Sliding), 1)),
    on(Regime::Growing, bfs("growing/N=2^20/1-thread", Synchronous, Binomial, 32, 1, 16)),
    on(Regime::Growing, bfs("growing/N=2^20/2-threads", Synchronous, Binomial, 32, 2, 16)),
    on(Regime::Deep, bfs("deep/synchronous", Synchronous, Binomial, 32, 1, 1)),
    on(Regime::Deep, simple("deep/baseline/literal", Kind::Baseline(Sums::Literal), 1)),
    on(Regime::Deep, simple("deep/baseline/sliding", Kind::Baseline(Sums::Sliding), 1)),
    on(Regime::Deep, bfs("deep/N=2^20/1-thread", Synchronous, Binomial, 32, 1, 16)),
    on(Regime::Deep, bfs("deep/N=2^20/2-threads", Synchronous, Binomial, 32, 2, 16)),
    in_u64_cells("synchronous/u64-cells", bfs("", Synchronous, Binomial, 32, 1, 1)),
    in_u64_cells("random/u64-cells", bfs("", Random, Binomial, 32, 1, 1)),
    in_u64_cells("growing/N=2^20/1-thread/u64-cells", on(Regime::Growing, bfs("", Synchronous, Binomial, 32, 1, 16))),
    in_u64_cells("growing/N=2^20/2-threads/u64-cells", on(Regime::Growing, bfs("", Synchronous, Binomial, 32, 2, 16))),
];

/// Cases timed in the engine's `u32` cells and again in `u64` cells: the
/// narrow case, then the wide one.
pub const CELL_PAIRS: [(&str, &str); 4] = [
    ("synchronous", "synchronous/u64-cells"),
    ("random", "random/u64-cells"),
    ("growing/N=2^20/1-thread", "growing/N=2^20/1-thread/u64-cells"),
    ("growing/N=2^20/2-threads", "growing/N=2^20/2-threads/u64-cells"),
];

/// Per regime, the cases its figures compare: the kernel on one thread,
/// the two baselines, and `N = 2^20` on one and two threads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RegimeCases {
    pub regime: Regime,
    pub kernel: &'static str,
    /// The literal baseline's case, then the sliding one's ([`Sums::ALL`]).
    pub baselines: [&'static str; 2],
    pub one_thread: &'static str,
    pub two_threads: &'static str,
}

pub const REGIME_CASES: [RegimeCases; 3] = [
    RegimeCases {
        regime: Regime::Shallow,
        kernel: "synchronous",
        baselines: ["baseline/literal", "baseline/sliding"],
        one_thread: "synchronous/N=2^20/1-thread",
        two_threads: "synchronous/N=2^20/2-threads",
    },
    RegimeCases {
        regime: Regime::Growing,
        kernel: "growing/synchronous",
        baselines: ["growing/baseline/literal", "growing/baseline/sliding"],
        one_thread: "growing/N=2^20/1-thread",
        two_threads: "growing/N=2^20/2-threads",
    },
    RegimeCases {
        regime: Regime::Deep,
        kernel: "deep/synchronous",
        baselines: ["deep/baseline/literal", "deep/baseline/sliding"],
        one_thread: "deep/N=2^20/1-thread",
        two_threads: "deep/N=2^20/2-threads",
    },
];

pub fn find(name: &str) -> Option<Case> {
    CASES.iter().copied().find(|c| c.name == name)
}

/// The most tiles and the widest BFS window of any case: the bounds a
/// fixture's mass must satisfy for every case.
pub fn largest_case() -> (usize, u64) {
    let window = |c: &Case| if let Kind::Bfs { window, .. } = c.kind { window } else { 1 };
    (CASES.iter().map(|c| c.tiles).max().unwrap_or(1), CASES.iter().map(window).max().unwrap_or(1))
}

fn bfs_kernel(sites: usize, order: Order, sampler: Sampler, window: u64) -> KernelSpec {
    KernelSpec {
        seed: FIXTURE_SEED,
        sites,
        model: ModelParams::Bfs(BfsParams {
            window,
            shift: 8,
            beta_erosion: 1.0,
            beta_deposition: 1.0,
            defect: Default::default(),
        }),
        order,
        sampler,
        effects: Effects::ALL,
        hop: 1,
        avalanche: None,
    }
}

impl Case {
    /// Sites of one simulation.
    pub fn sites(&self) -> usize {
        SITES * self.tiles
    }

    /// Site-updates per step of the case (all replicas of an ensemble).
    pub fn site_updates_per_step(&self) -> usize {
        match self.kind {
            Kind::Ensemble { replicas } => self.sites() * replicas,
            Kind::Machine => 2 * MACHINE_ITERS,
            _ => self.sites(),
        }
    }

    pub fn kernel(&self) -> KernelSpec {
        match self.kind {
            Kind::Bfs { order, sampler, window } => bfs_kernel(self.sites(), order, sampler, window),
            Kind::NishimoriOuchi { avalanche } => {
                let p = NoParams { q: 1.0, l0: 20.0, b: 1.0, d: 0.1, saltation: true, creep: true };
                let mut k = bfs_kernel(self.sites(), Synchronous, Binomial, 32);
                k.model = if avalanche { ModelParams::Sca(p) } else { ModelParams::NishimoriOuchi(p) };
                k.effects = Effects { deposition: false, erosion: false, transport: false };
                k.avalanche = avalanche.then_some(Avalanche { slope: 3, lee_only: false });
                k
            }
            Kind::Scene | Kind::Ensemble { .. } | Kind::Machine | Kind::Baseline(_) => {
                bfs_kernel(self.sites(), Synchronous, Binomial, 32)
            }
        }
    }

    /// The case's work, started from `fixture` (tiled as the case asks).
    /// Nishimori–Ouchi has no flowing grains: they are laid down.
    pub fn work(&self, fixture: &State) -> Result<Work, BuildError> {
        let mut s = tile(fixture, self.tiles);
        if matches!(self.kind, Kind::NishimoriOuchi { .. }) {
            for (h, n) in s.h.iter_mut().zip(s.n.iter_mut()) {
                *h += std::mem::take(n);
            }
        }
        Ok(match self.kind {
            Kind::Scene => {
                let src = crate::scene::Source { origin: "bench scene".into(), text: SCENE.into(), dir: None };
                let loaded = crate::scene::load(&src, &[]).map_err(|e| BuildError::Scene(e.to_string()))?;
                let sim = Simulation::from_state(s, &loaded.run.kernel, pool(self.threads)?)
                    .with_final_step(loaded.run.steps);
                let obs = Observables::new(loaded.output.observe_every, loaded.output.quantities.clone());
                Work::Scene { sim, obs }
            }
            Kind::Ensemble { replicas } => Work::Ensemble {
                sims: (0..replicas)
                    .map(|r| {
                        let k = KernelSpec { seed: replica_seed(FIXTURE_SEED, r), ..self.kernel() };
                        Simulation::from_state(s.clone(), &k, one_thread())
                    })
                    .collect(),
                pool: pool(self.threads)?,
            },
            Kind::Baseline(sums) => {
                Work::Baseline(Box::new(baseline::Baseline::new(sums, s, 32, 8, 1.0, 1.0, FIXTURE_SEED)))
            }
            Kind::Machine => Work::Machine {
                halves: [[1, 2, 3, 4, 5, 6, 7, 8], [9, 10, 11, 12, 13, 14, 15, 16]],
                pool: (self.threads > 1).then(|| pool(self.threads)).transpose()?,
            },
            _ => {
                let sim = Simulation::from_state(s, &self.kernel(), pool(self.threads)?);
                Work::Sim(if self.wide { sim.widened() } else { sim })
            }
        })
    }
}

#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error(transparent)]
    Pool(#[from] rayon::ThreadPoolBuildError),
    #[error("the bench scene does not load: {0}")]
    Scene(String),
}

/// What a case advances.
pub enum Work {
    Sim(Simulation),
    Scene {
        sim: Simulation,
        obs: Observables,
    },
    /// Replicas advanced replica-parallel on `pool`, each stepping on its
    /// own one-thread pool, as `ensemble::run` runs them.
    Ensemble {
        sims: Vec<Simulation>,
        pool: std::sync::Arc<rayon::ThreadPool>,
    },
    /// The [`Kind::Machine`] loop's two halves; on the pool's threads when
    /// there is a pool, else one after the other on the calling thread.
    Machine {
        halves: [[u64; 8]; 2],
        pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    },
    Baseline(Box<baseline::Baseline>),
}

/// `iters` rounds of a widening 64 × 64 → 128-bit multiply, folded by an
/// xor, on each of eight independent chains: no memory, no branches, and
/// scalar code (no vector unit has that multiply, so the compiler keeps it
/// in general registers, as it does the kernel's draws), several
/// instructions ready every cycle.
#[inline(never)]
fn churn(x: &mut [u64; 8], iters: usize) {
    for _ in 0..iters {
        for v in x.iter_mut() {
            let p = u128::from(*v) * 0xbf58_476d_1ce4_e5b9;
            *v = (p as u64) ^ ((p >> 64) as u64);
        }
    }
}

impl Work {
    fn advance(&mut self, steps: u64) {
        match self {
            Work::Sim(sim) => (0..steps).for_each(|_| sim.step()),
            Work::Baseline(b) => (0..steps).for_each(|_| b.step()),
            Work::Scene { sim, obs } => {
                let until = sim.step_index() + steps;
                sim.run_to(until, &mut [obs as &mut dyn Probe], &mut |_| true);
            }
            Work::Ensemble { sims, pool } => {
                use rayon::prelude::*;
                pool.install(|| sims.par_iter_mut().for_each(|sim| (0..steps).for_each(|_| sim.step())));
            }
            Work::Machine { halves, pool } => {
                use rayon::prelude::*;
                let iters = MACHINE_ITERS * steps as usize;
                match pool {
                    Some(pool) => pool.install(|| halves.par_iter_mut().for_each(|x| churn(x, iters))),
                    None => halves.iter_mut().for_each(|x| churn(x, iters)),
                }
            }
        }
    }

    /// The digest of what the work reached (for checking that two builds
    /// did the same work).
    pub fn digest(&self) -> u64 {
        match self {
            Work::Sim(sim) | Work::Scene { sim, .. } => sim.digest(),
            Work::Ensemble { sims, .. } => combined_digest(&sims.iter().map(|s| s.digest()).collect::<Vec<_>>()),
            Work::Machine { halves, .. } => combined_digest(&halves.concat()),
            Work::Baseline(b) => b.state.digest(),
        }
    }
}

/// The reference (shallow) fixture, built by running the model (about 1.5 s).
pub fn fixture() -> State {
    Regime::Shallow.fixture()
}

/// Whether `s` can be a fixture: `2^16` sites, within the scene loader's
/// mass limit for the largest case (the fixture tiled to the most sites,
/// the widest window), beyond which the kernels' integers could wrap.
pub fn check_fixture(s: &State) -> Result<(), String> {
    if s.sites() != SITES {
        return Err(format!("{} sites; the fixture has {SITES}", s.sites()));
    }
    let mass: u128 = s.h.iter().chain(&s.n).map(|&x| x as u128).sum();
    let (tiles, window) = largest_case();
    let limit = crate::scene::mass_limit((SITES * tiles) as u64, window);
    if mass * tiles as u128 > limit {
        return Err(format!(
            "the fixture holds {mass} grains, {} when tiled for the largest case, above the limit \
             {limit} for window {window} on {} sites (window sums must stay below 2^63)",
            mass * tiles as u128,
            SITES * tiles
        ));
    }
    Ok(())
}

/// `copies` copies of `s` side by side (a periodic bed stays periodic).
pub fn tile(s: &State, copies: usize) -> State {
    let mut t = s.clone();
    t.h = s.h.repeat(copies);
    t.n = s.n.repeat(copies);
    t
}

/// The measured region: `steps` steps. Not inlined, so an instruction
/// counter can collect exactly this function (`ci/perf-check` passes
/// `--toggle-collect='*ripples::bench::measured_steps*'` to callgrind).
#[inline(never)]
pub fn measured_steps(work: &mut Work, steps: u64) {
    work.advance(steps);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each pair of cases of [`CELL_PAIRS`] is the same work in `u32` and
    /// `u64` cells: the same kernel and bed, the same states after a few
    /// steps. (On the shallow fixture; the growing pairs differ from these
    /// only in their bed and tiles.)
    #[test]
    fn cell_pairs_time_the_same_work_in_both_cells() {
        let fixture = fixture();
        for (narrow, wide) in CELL_PAIRS {
            let (a, b) = (find(narrow).expect("a case"), find(wide).expect("a case"));
            assert_eq!((a.kind, a.threads, a.tiles, a.regime), (b.kind, b.threads, b.tiles, b.regime), "{wide}");
            assert!(!a.wide && b.wide, "{wide}");
            if a.regime != Regime::Shallow || a.tiles != 1 {
                continue;
            }
            let (mut x, mut y) = (a.work(&fixture).unwrap(), b.work(&fixture).unwrap());
            let cells = |w: &Work| if let Work::Sim(s) = w { s.cell_bytes() } else { 0 };
            assert_eq!((cells(&x), cells(&y)), (4, 8), "{wide}");
            measured_steps(&mut x, 3);
            measured_steps(&mut y, 3);
            assert_eq!(x.digest(), y.digest(), "{wide}");
        }
    }
}
