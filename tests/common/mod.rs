//! Helpers shared by the integration tests.

pub mod process;

use ripples::engine::RunSpec;
use ripples::scene::{self, Loaded, Source};

/// A bundled scene with overrides applied.
pub fn bundled(name: &str, sets: &[&str]) -> Loaded {
    let b = ripples::bundled::find(name).unwrap_or_else(|| panic!("no bundled scene {name}"));
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    scene::load(&b.source(), &sets).unwrap_or_else(|e| panic!("{e}"))
}

/// A scene from text.
pub fn from_text(text: &str) -> Loaded {
    scene::load(&Source::from_text("test.yaml", text), &[]).unwrap_or_else(|e| panic!("{e}"))
}

pub fn run(spec: &RunSpec, threads: usize) -> ripples::lattice::State {
    ripples::engine::run(spec, threads).expect("thread pool")
}

/// Every state of a run of `steps` steps from `s` (the initial one first).
pub fn simulate(
    k: &ripples::model::KernelSpec,
    s: &ripples::lattice::State,
    steps: u64,
    threads: usize,
) -> Vec<ripples::lattice::State> {
    let pool = ripples::engine::pool(threads).unwrap();
    let mut sim = ripples::engine::Simulation::from_state(s.clone(), k, pool);
    let mut out = vec![sim.state.clone()];
    for _ in 0..steps {
        sim.step();
        out.push(sim.state.clone());
    }
    out
}
