//! One step of every benchmark case (`ripples::bench::CASES`: each update
//! order and sampler, R = 2 … 1024, N = 2^16 and 2^20 on 1 and 2 threads,
//! the comparison models, the full scene path, a 64-replica ensemble on
//! 1 and 2 threads, the machine's own reference loop on 1 and 2 threads,
//! and per regime the two straightforward implementations (literal and
//! sliding) beside the kernel)
//! on the fixtures of three regimes (N = 2^16, R = 32, S = 8,
//! β_e = β_d = 1): the shallow developed bed (the reference), a growing
//! bed and a deep developed bed (`ripples::bench::Regime`).
//! Throughput is in site-updates per second (all replicas of an ensemble).
//! `ripples bench` times the same cases without criterion; `ci/perf-check`
//! counts their instructions.
//!
//! Every sample starts again from the fixture and times its steps from
//! there (the setup is not timed), as `ripples bench` does: a case whose
//! bed keeps changing (a window other than the fixture's) is then timed on
//! the same bed by both, not on one that drifts through the whole run.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ripples::bench::{CASES, Fixtures, measured_steps};
use std::time::Instant;

fn step(c: &mut Criterion) {
    let fixtures = Fixtures::for_cases(CASES, |_| None);
    let mut g = c.benchmark_group("step");
    for case in CASES {
        g.throughput(Throughput::Elements(case.site_updates_per_step() as u64));
        g.bench_function(case.name, |b| {
            b.iter_custom(|steps| {
                let mut work = case.work(fixtures.of(case.regime)).expect("bench case");
                let t = Instant::now();
                measured_steps(&mut work, steps);
                t.elapsed()
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = step
}
criterion_main!(benches);
