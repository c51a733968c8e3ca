use ripples::engine::{RunSpec, Simulation, pool};
use ripples::init::Profile;
use ripples::model::{KernelSpec, ModelParams, bfs::BfsParams};
use ripples::observe::{Quantity, measure};
use ripples::update::{Effects, Order, Sampler};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a[1].parse().unwrap();
    let h: u64 = a[2].parse().unwrap();
    let steps: u64 = a[3].parse().unwrap();
    let shift: i64 = a[4].parse().unwrap();
    let order = match a.get(5).map(|s| s.as_str()) {
        Some("asc") => Order::Ascending,
        Some("desc") => Order::Descending,
        Some("rand") => Order::Random,
        _ => Order::Synchronous,
    };
    let spec = RunSpec {
        kernel: KernelSpec {
            seed: 1,
            sites: n,
            model: ModelParams::Bfs(BfsParams { window: 32, shift, beta_erosion: 1.0, beta_deposition: 1.0 }),
            order,
            sampler: Sampler::Binomial,
            effects: Effects::ALL,
            hop: 1,
        },
        steps,
        profile: Profile::Flat { height: h, noise: 2 },
        flowing: 0,
    };
    let mut sim = Simulation::new(&spec, pool(1).unwrap());
    let t0 = std::time::Instant::now();
    let q = [Quantity::HMax, Quantity::Roughness, Quantity::Flowing, Quantity::Trough];
    for k in 0..=10 {
        let until = steps * k / 10;
        sim.run_to(until, &mut [], &mut |_| {});
        let v = measure(&sim.state, &q);
        println!("t={until} {:?}", v);
    }
    let dt = t0.elapsed().as_secs_f64();
    println!("ns/site-update {:.2}", dt * 1e9 / (n as f64 * steps as f64));
    // coarse profile
    let s = &sim.state.h;
    let w = n / 64;
    println!("{:?}", (0..64).map(|i| s[i * w..(i + 1) * w].iter().sum::<u64>() / w as u64).collect::<Vec<_>>());
}
