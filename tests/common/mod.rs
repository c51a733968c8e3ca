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
    let mut out = vec![sim.state().into_owned()];
    for _ in 0..steps {
        sim.step();
        out.push(sim.state().into_owned());
    }
    out
}

/// Write `dir`'s manifest anew over its files as they are now, as its
/// writer would have: a test that edits a result to stand for another
/// build's (or another task's) result does so, where an edit alone is a
/// damaged result. A manifest listing some files lists them anew.
pub fn reseal(dir: &std::path::Path) {
    use ripples::report::manifest::{Manifest, Scope};
    let old = Manifest::read(dir).unwrap_or_else(|e| panic!("{e}"));
    let m = match old.scope {
        Scope::Folder => Manifest::of_folder(dir, &[]).unwrap(),
        Scope::Listed => Manifest::of_files(dir, &old.names().collect::<Vec<_>>(), Scope::Listed).unwrap(),
    };
    m.write(dir).unwrap();
}

/// Run the bundled scene `name` with `sets` (of 400 steps or more) into
/// `out` in this process, checkpointing every 100 steps, and stop it at
/// step 200: `out.partial` holds its checkpoint.
pub fn interrupted(out: &std::path::Path, name: &str, sets: &[&str]) {
    let loaded = bundled(name, sets);
    let stop = std::sync::atomic::AtomicBool::new(false);
    let outcome = ripples::report::execute(
        &loaded,
        ripples::report::RunOptions {
            out,
            threads: 1,
            force: false,
            checkpoint_every: Some(100),
            progress: &mut |t| stop.store(t >= 200, std::sync::atomic::Ordering::Relaxed),
            stop: &stop,
            lock: None,
        },
    )
    .unwrap();
    assert!(matches!(outcome, ripples::report::Outcome::Interrupted { step: 200, .. }));
}
