//! The invariant "the step kernel never allocates" (ARCHITECTURE.md), held
//! by counting allocations: every kernel of every model, order, sampler and
//! precision, on one thread, and the benchmark's scene case through the run
//! loop with its probe, makes no allocation in 20 steps after its first.
//! (On several threads rayon's scheduler may allocate; our code does not.)
//! The same counter weighs what a simulation holds per site.

use crate::common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    /// Only the measuring thread counts, into its own counters (other tests
    /// run beside it).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    /// Bytes the thread holds: what it allocated less what it freed.
    static LIVE: Cell<isize> = const { Cell::new(0) };
}

/// While counting: one more allocation (when `alloc`), `bytes` more held.
fn count(alloc: bool, bytes: isize) {
    if COUNTING.with(|c| c.get()) {
        ALLOCATIONS.with(|a| a.set(a.get() + alloc as usize));
        LIVE.with(|l| l.set(l.get() + bytes));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(true, layout.size() as isize);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        count(false, -(layout.size() as isize));
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(true, new_size as isize - layout.size() as isize);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|a| a.get());
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(|a| a.get()) - before
}

#[test]
fn the_counter_sees_an_allocation() {
    // The test can fail: a Vec made inside is counted.
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 64]))) >= 1);
}

#[test]
fn no_kernel_allocates_inside_its_step_loop() {
    let scenes: &[(&str, &[&str])] = &[
        ("ripple-evolution", &[]),
        ("ripple-evolution", &["update.order=ascending"]),
        ("ripple-evolution", &["update.order=descending"]),
        ("ripple-evolution", &["update.order=random"]),
        ("ripple-evolution", &["update.order=random", "model.window=300"]),
        ("ripple-evolution", &["update.deposition=per_grain"]),
        ("ripple-evolution", &["update.precision=grain16"]),
        ("ripple-evolution", &["effects=[erosion, transport]"]),
        ("ripple-evolution", &["effects=[deposition, transport]"]),
        ("ripple-evolution", &["effects=[deposition, erosion]"]),
        ("ripple-evolution", &["effects=[deposition]"]),
        ("ripple-evolution", &["effects=[erosion]"]),
        ("ripple-evolution", &["effects=[transport]"]),
        ("ripple-evolution", &["effects=[erosion]", "update.order=ascending"]),
        ("nishimori-ouchi", &[]),
        ("nishimori-ouchi", &["update.order=random"]),
        ("sca", &[]),
        ("bfs-avalanche", &[]),
    ];
    for (name, sets) in scenes {
        let mut all = vec!["lattice.sites=3000"];
        all.extend(*sets);
        let loaded = common::bundled(name, &all);
        let pool = ripples::engine::pool(1).unwrap();
        let mut sim = ripples::engine::Simulation::new(&loaded.run, pool);
        sim.step();
        let n = allocations(|| (0..20).for_each(|_| sim.step()));
        assert_eq!(n, 0, "{name} {sets:?}: {n} allocations in 20 steps");
    }
}

#[test]
fn the_bench_scene_case_does_not_allocate_in_its_run_loop() {
    let case = ripples::bench::find("scene/effects-only").unwrap();
    let mut work = case.work(&ripples::bench::fixture()).unwrap();
    ripples::bench::measured_steps(&mut work, 1);
    let n = allocations(|| ripples::bench::measured_steps(&mut work, 20));
    assert_eq!(n, 0, "{n} allocations in 20 steps");
}

/// Bytes a simulation of `name` (with `sets`) on `sites` sites holds once
/// built, counted on this thread (its buffers, tables and state), in the
/// engine's cells or in `u64` cells.
fn held(name: &str, sets: &[&str], sites: usize, wide: bool) -> usize {
    let n = format!("lattice.sites={sites}");
    let mut all = vec![n.as_str()];
    all.extend(sets);
    let loaded = common::bundled(name, &all);
    let pool = ripples::engine::pool(1).unwrap();
    let before = LIVE.with(|l| l.get());
    COUNTING.with(|c| c.set(true));
    let sim = ripples::engine::Simulation::new(&loaded.run, pool);
    let sim = if wide { sim.widened() } else { sim };
    COUNTING.with(|c| c.set(false));
    let bytes = LIVE.with(|l| l.get()) - before;
    drop(sim);
    bytes as usize
}

/// What a simulation holds per site, from the growth of what it holds
/// between `2^18` and `2^20` sites (the tables are fixed): the state in
/// `u32` cells is 8 bytes per site, the random order adds its visit order
/// (4) and, with a window over 64 sites, its Fenwick tree in the state's
/// cells (4); the same runs held in `u64` cells take 16, 20 and 28.
#[test]
fn a_simulation_holds_at_most_16_bytes_per_site_in_u32_cells() {
    let per_site = |sets: &[&str], wide: bool| {
        let (small, large) = (1usize << 18, 1usize << 20);
        (held("ripple-evolution", sets, large, wide) - held("ripple-evolution", sets, small, wide)) as f64
            / (large - small) as f64
    };
    let cases: &[(&[&str], f64, f64)] = &[
        (&[], 8.0, 16.0),
        (&["update.order=ascending"], 8.0, 16.0),
        (&["update.order=random"], 12.0, 20.0),
        (&["update.order=random", "model.window=300"], 16.0, 28.0),
    ];
    for &(sets, narrow, wide) in cases {
        let (a, b) = (per_site(sets, false), per_site(sets, true));
        // The draws' streams and the delay lines add a fraction of a byte.
        assert!((narrow..narrow + 0.25).contains(&a), "{sets:?}: {a} bytes per site in u32 cells");
        assert!((wide..wide + 0.25).contains(&b), "{sets:?}: {b} bytes per site in u64 cells");
    }
}
