//! One step of each update variant on a developed ripple bed
//! (N = 2^16, R = 32, S = 8, β_e = β_d = 1, shallow bed after 1500 steps).
//! Throughput is in site-updates per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ripples::engine::{RunSpec, Simulation, pool};
use ripples::init::Profile;
use ripples::model::bfs::BfsParams;
use ripples::model::{KernelSpec, ModelParams};
use ripples::update::{Effects, Order, Sampler};
use std::hint::black_box;

const SITES: usize = 1 << 16;

fn kernel(order: Order, sampler: Sampler) -> KernelSpec {
    KernelSpec {
        seed: 1,
        sites: SITES,
        model: ModelParams::Bfs(BfsParams {
            window: 32,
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

/// The bench fixture: a shallow bed after the instability has grown.
fn developed() -> ripples::lattice::State {
    let spec = RunSpec {
        kernel: kernel(Order::Synchronous, Sampler::Binomial),
        steps: 1500,
        profile: Profile::Flat { height: 20, noise: 2 },
        flowing: 0,
        tracers: None,
    };
    ripples::engine::run(&spec, 0).expect("thread pool")
}

fn step(c: &mut Criterion) {
    let fixture = developed();
    let mut g = c.benchmark_group("step");
    g.throughput(Throughput::Elements(SITES as u64));
    for sampler in [Sampler::Binomial, Sampler::PerGrain] {
        for order in Order::ALL {
            let k = kernel(order, sampler);
            let mut sim = Simulation::from_state(fixture.clone(), &k, pool(1).expect("thread pool"));
            g.bench_function(format!("{}/{sampler:?}/1-thread", order.name()), |b| b.iter(|| black_box(sim.step())));
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = step
}
criterion_main!(benches);
