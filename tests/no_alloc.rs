//! The invariant "the step kernel never allocates" (ARCHITECTURE.md), held
//! by counting allocations: every kernel of every model, order, sampler and
//! precision, on one thread, and the benchmark's scene case through the run
//! loop with its probe, makes no allocation in 20 steps after its first.
//! (On several threads rayon's scheduler may allocate; our code does not.)

use crate::common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Only the measuring thread counts (other tests run beside it).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.load(Ordering::Relaxed) - before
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
