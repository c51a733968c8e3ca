//! Passive tracers: marked grains that follow the flowing-grain rules
//! without changing the bed, to measure deposition distances.
//!
//! Each tracer sits at a site. At the start of every step it deposits with
//! the site's deposition probability `P_dep` (computed by the model from
//! the heights at the start of the step); a deposited tracer records the
//! distance it travelled and is released again at a uniformly random site,
//! as if eroded there. A tracer that does not deposit moves `hop` sites
//! downwind with the flowing grains. Released tracers move at once, so every
//! recorded distance is at least `hop`. With `P_dep = p` everywhere (a flat
//! bed) the distances in hops are geometric: `ρ(l) ∝ (1 − p)^l`, with decay
//! length `λ = −1 / ln(1 − p)`.
//!
//! Randomness: two draws per tracer per step from the `Tracer` lane, chunked
//! by tracer index like sites; the initial release from step `u64::MAX`.

use crate::model::Stepper;
use crate::rng::{CHUNK, Lane, stream, unit};
use rand::Rng;

/// A fit of tracer distances (see [`Tracers::fit`]).
#[derive(Clone, Copy, Debug)]
pub struct TracerFit {
    /// Geometric fit in hops.
    pub fit: crate::stats::GeometricFit,
    pub hop: u64,
    /// Deposits in the censored last bin, not used by the fit.
    pub censored: u64,
}

impl TracerFit {
    /// The decay length `λ = −1/ln(1 − p̂)` of `ρ(l) ∝ (1 − p)^l`, in sites.
    pub fn decay_length(&self) -> crate::stats::Estimate {
        let e = self.fit.e_folding_length();
        let h = self.hop as f64;
        crate::stats::Estimate { value: e.value * h, lo: e.lo * h, hi: e.hi * h, level: e.level }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TracerSpec {
    pub count: usize,
    /// Distances at or beyond this go into the last histogram bin.
    pub max_distance: u64,
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Tracers {
    pub pos: Vec<u32>,
    pub dist: Vec<u64>,
    /// `hist[l]` = deposits after travelling `l` sites; the last bin holds
    /// every `l ≥ max_distance`.
    pub hist: Vec<u64>,
}

/// A uniform site from a draw (multiply-shift; bias below N / 2^64).
#[inline]
fn site(draw: u64, sites: usize) -> usize {
    ((draw as u128 * sites as u128) >> 64) as usize
}

impl Tracers {
    pub fn new(spec: TracerSpec, sites: usize, hop: usize, seed: u64) -> Tracers {
        let mut pos = Vec::with_capacity(spec.count);
        for c in 0..spec.count.div_ceil(CHUNK) {
            let mut g = stream(seed, u64::MAX, c as u64, Lane::Tracer);
            for _ in 0..CHUNK.min(spec.count - c * CHUNK) {
                pos.push(((site(g.next_u64(), sites) + hop) % sites) as u32);
            }
        }
        Tracers { pos, dist: vec![hop as u64; spec.count], hist: vec![0; spec.max_distance as usize + 1] }
    }

    pub fn deposited(&self) -> u64 {
        self.hist.iter().sum()
    }

    /// The geometric fit of the deposition distances, in hops of `hop` sites
    /// (distances are multiples of `hop`). The last bin is censored (it
    /// holds every distance at or beyond it) and is left out of the fit; the
    /// result says how many deposits that was.
    pub fn fit(&self, hop: u64, level: f64) -> Result<TracerFit, crate::stats::Undetermined> {
        use crate::stats::Undetermined;
        if hop == 0 {
            return Err(Undetermined::new("the tracers never move (no transport, or hop a multiple of N)"));
        }
        let last = self.hist.len() - 1;
        let mut hops = vec![0u64; last / hop as usize + 1];
        for (l, &c) in self.hist[..last].iter().enumerate() {
            hops[l / hop as usize] += c;
        }
        let fit = crate::stats::geometric_length_counts(&hops, level)?;
        Ok(TracerFit { fit, hop, censored: self.hist[last] })
    }

    /// One step at step number `t`, before the bed update of that step.
    pub fn step(&mut self, h: &[u64], model: &dyn Stepper, seed: u64, t: u64, hop: usize) {
        let sites = h.len();
        let last = self.hist.len() - 1;
        for c in 0..self.pos.len().div_ceil(CHUNK) {
            let mut g = stream(seed, t, c as u64, Lane::Tracer);
            let first = c * CHUNK;
            for j in first..(first + CHUNK).min(self.pos.len()) {
                let (d_dep, d_site) = (g.next_u64(), g.next_u64());
                let i = self.pos[j] as usize;
                if unit(d_dep) < model.deposition_acceptance(h, i) {
                    self.hist[(self.dist[j] as usize).min(last)] += 1;
                    self.pos[j] = ((site(d_site, sites) + hop) % sites) as u32;
                    self.dist[j] = hop as u64;
                } else {
                    self.pos[j] = ((i + hop) % sites) as u32;
                    self.dist[j] = self.dist[j].saturating_add(hop as u64);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::engine::{RunSpec, Simulation, pool};
    use crate::init::Profile;
    use crate::model::bfs::BfsParams;
    use crate::model::{KernelSpec, ModelParams};
    use crate::update::{Effects, Order, Sampler};

    /// On a perfectly flat, frozen bed `P_dep = e^{−β_d}` everywhere, so the
    /// decay length of ρ(l) is `−1/ln(1 − e^{−β_d})` exactly; 2000 tracers
    /// over 3000 steps recover it within 2 % for β_d = 0.5, 1, 2, 3.
    #[test]
    fn flat_bed_deposition_length_matches_theory() {
        for bd in [0.5, 1.0, 2.0, 3.0] {
            let spec = RunSpec {
                kernel: KernelSpec {
                    seed: 9,
                    sites: 512,
                    model: ModelParams::Bfs(BfsParams {
                        window: 32,
                        shift: 8,
                        beta_erosion: 1.0,
                        beta_deposition: bd,
                        defect: Default::default(),
                    }),
                    order: Order::Synchronous,
                    sampler: Sampler::Binomial,
                    effects: Effects { deposition: false, erosion: false, transport: true },
                    hop: 1,
                    avalanche: None,
                },
                steps: 3000,
                profile: Profile::Flat { height: 20, noise: 0 },
                flowing: 0,
                tracers: Some(super::TracerSpec { count: 2000, max_distance: 100_000 }),
            };
            let mut sim = Simulation::new(&spec, pool(1).unwrap());
            sim.run_to(spec.steps, &mut [], &mut |_| true);
            let t = sim.tracers.unwrap();
            let (n, travelled): (f64, f64) =
                t.hist.iter().enumerate().fold((0.0, 0.0), |(n, s), (l, &c)| (n + c as f64, s + (l as f64) * c as f64));
            let p = n / travelled; // MLE of a geometric on l = 1, 2, …
            let lambda = -1.0 / (1.0 - p).ln();
            let theory = -1.0 / (1.0 - (-bd).exp()).ln();
            assert!(n > 50_000.0, "β_d = {bd}: only {n} deposits");
            assert!((lambda / theory - 1.0).abs() < 0.02, "β_d = {bd}: λ = {lambda}, theory {theory}");
            assert_eq!(t.hist[0], 0, "every distance is at least one hop");
        }
    }
}
