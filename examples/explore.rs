use ripples::engine::{RunSpec, Simulation, pool};
use ripples::init::Profile;
use ripples::model::{KernelSpec, ModelParams, bfs::BfsParams};
use ripples::observe::ripples::{Segmentation, stats};
use ripples::update::{Effects, Order, Sampler};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a[1].parse().unwrap();
    let h: u64 = a[2].parse().unwrap();
    let steps: u64 = a[3].parse().unwrap();
    let shift: i64 = a[4].parse().unwrap();
    let every: u64 = a[5].parse().unwrap();
    let bd: f64 = a.get(6).map_or(1.0, |s| s.parse().unwrap());
    let spec = RunSpec {
        kernel: KernelSpec {
            seed: 1,
            sites: n,
            model: ModelParams::Bfs(BfsParams {
                window: 32,
                shift,
                beta_erosion: 1.0,
                beta_deposition: bd,
                defect: Default::default(),
            }),
            order: Order::Synchronous,
            sampler: Sampler::Binomial,
            effects: Effects::ALL,
            hop: 1,
        },
        steps,
        profile: Profile::Flat { height: h, noise: 2 },
        flowing: 0,
        tracers: None,
    };
    let mut sim = Simulation::new(&spec, pool(1).unwrap());
    let seg = Segmentation::default();
    let mut t = 0;
    while t <= steps {
        sim.run_to(t, &mut [], &mut |_| true);
        let s = stats(&sim.state.h, &seg);
        let hmax = sim.state.h.iter().max().unwrap() - sim.state.h.iter().min().unwrap();
        println!(
            "t={t:6} hmax={hmax:4} n={:3} wl={:?} sig_med={:?} sig_mean={:?} rep={:?} hmean={:?} flow={}",
            s.count,
            s.wavelength_count.map(|x| x.round()),
            s.sigma_median.map(|x| (x * 100.0).round() / 100.0),
            s.sigma_mean.map(|x| (x * 100.0).round() / 100.0),
            s.repose_mean.map(|x| (x * 100.0).round() / 100.0),
            s.height_mean.map(|x| x.round()),
            sim.state.flowing()
        );
        t += every;
    }
}
