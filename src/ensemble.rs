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

/// Run `replicas` copies of `spec` (seed replaced by `replica_seed`), each
/// measured by `measure` every `every` steps, on a pool of `threads`.
pub fn run<F>(spec: &RunSpec, base_seed: u64, replicas: usize, every: u64, threads: usize, measure: F) -> Vec<Replica>
where
    F: Fn(&State) -> Vec<f64> + Sync,
{
    let outer = pool(threads).expect("thread pool");
    outer.install(|| {
        (0..replicas)
            .into_par_iter()
            .map(|r| {
                let mut s = spec.clone();
                s.kernel.seed = replica_seed(base_seed, r);
                let mut sim = Simulation::new(&s, pool(1).expect("thread pool"));
                let (mut steps, mut series) = (vec![0], vec![measure(&sim.state)]);
                let mut t = 0;
                while t < s.steps {
                    t = (t + every).min(s.steps);
                    sim.run_to(t, &mut [], &mut |_| true);
                    steps.push(t);
                    series.push(measure(&sim.state));
                }
                Replica { seed: s.kernel.seed, steps, series, last: sim.state, tracers: sim.tracers }
            })
            .collect()
    })
}
