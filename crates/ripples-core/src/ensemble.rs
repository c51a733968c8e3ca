//! Ensembles of replicas: the same run with different seeds, run
//! replica-parallel, each replica on one thread, results in replica order
//! (so an ensemble's result does not depend on the thread count either).

use crate::engine::{RunSpec, Simulation, pool};
use crate::lattice::State;
use crate::rng::mix64;
use crate::tracers::Tracers;
use rayon::prelude::*;

/// The seed of replica `r` of an ensemble with base seed `base`. Replica `r`
/// has the same seed in every variant of a comparison (common random
/// numbers).
pub fn replica_seed(base: u64, r: usize) -> u64 {
    mix64(base ^ mix64(r as u64 + 0x5851_f42d_4c95_7f2d))
}

/// What one replica recorded.
#[derive(Clone, Debug)]
pub struct Replica {
    pub seed: u64,
    /// Observation steps: 0, every, 2·every, …, steps.
    pub steps: Vec<u64>,
    /// `series[k]` = the measured values at `steps[k]`.
    pub series: Vec<Vec<f64>>,
    pub last: State,
    pub tracers: Option<Tracers>,
}

/// `f(r)` for every replica `r < replicas`, replica-parallel on a pool of
/// `threads`, results in replica order. Each replica should step on a
/// one-thread pool ([`one_thread`]): replicas, not sites, are the parallel
/// unit, so there is no synchronisation inside a step.
pub fn map_replicas<T: Send>(replicas: usize, threads: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let outer = pool(threads).expect("thread pool");
    outer.install(|| (0..replicas).into_par_iter().map(&f).collect())
}

/// The pool a replica steps on.
pub fn one_thread() -> std::sync::Arc<rayon::ThreadPool> {
    pool(1).expect("thread pool")
}

/// xxh3-64 of replica digests as little-endian u64, in replica order: one
/// value that changes when any replica does.
pub fn combined_digest(digests: &[u64]) -> u64 {
    let mut x = xxhash_rust::xxh3::Xxh3::new();
    for d in digests {
        x.update(&d.to_le_bytes());
    }
    x.digest()
}

/// What one replica recorded, and what `finish` made of its simulation.
pub struct Recorded<T> {
    pub seed: u64,
    pub steps: Vec<u64>,
    pub series: Vec<Vec<f64>>,
    pub end: T,
}

/// Run `replicas` copies of `spec` (seed replaced by `replica_seed`), each
/// measured by `measure` every `every` steps, on a pool of `threads`.
pub fn run<F>(spec: &RunSpec, base_seed: u64, replicas: usize, every: u64, threads: usize, measure: F) -> Vec<Replica>
where
    F: Fn(&State) -> Vec<f64> + Sync,
{
    let never = std::sync::atomic::AtomicBool::new(false);
    run_with(spec, base_seed, replicas, every, threads, &never, measure, |mut sim| {
        (sim.tracers.take(), sim.into_state())
    })
    .into_iter()
    .map(|r| Replica { seed: r.seed, steps: r.steps, series: r.series, last: r.end.1, tracers: r.end.0 })
    .collect()
}

/// [`run`], keeping only what `finish` returns of each finished simulation
/// (so an ensemble need not hold every final state). When `stop` is set,
/// every replica stops at its next step boundary and the result is
/// incomplete: the caller must check `stop` and discard it.
#[allow(clippy::too_many_arguments)]
pub fn run_with<F, G, T>(
    spec: &RunSpec,
    base_seed: u64,
    replicas: usize,
    every: u64,
    threads: usize,
    stop: &std::sync::atomic::AtomicBool,
    measure: F,
    finish: G,
) -> Vec<Recorded<T>>
where
    F: Fn(&State) -> Vec<f64> + Sync,
    G: Fn(Simulation) -> T + Sync,
    T: Send,
{
    map_replicas(replicas, threads, |r| {
        let mut s = spec.clone();
        s.kernel.seed = replica_seed(base_seed, r);
        let mut sim = Simulation::new(&s, one_thread());
        let (mut steps, mut series) = (vec![0], vec![measure(&sim.state())]);
        let mut t = 0;
        while t < s.steps {
            t = (t + every).min(s.steps);
            if !sim.run_to(t, &mut [], &mut |_| !stop.load(std::sync::atomic::Ordering::Relaxed)) {
                break;
            }
            steps.push(t);
            series.push(measure(&sim.state()));
        }
        Recorded { seed: s.kernel.seed, steps, series, end: finish(sim) }
    })
}
