//! The straightforward implementation the kernels are measured against:
//! the BFS synchronous step written plainly, as one would write it from
//! the paper. Every window is summed by a loop with `%` indexing, every
//! site computes its acceptance with `f64::exp`, a site with flowing grains
//! draws its deposits from `rand_distr::Binomial`, and one `Pcg64Mcg` gives
//! every draw in site order. It implements the same rules with other random
//! numbers, so it agrees with the kernels in distribution, not bit for bit
//! (a test compares their statistics). Not a product kernel: it exists to
//! be timed beside them.

use crate::lattice::State;
use rand::RngExt;
use rand_distr::{Binomial, Distribution};
use rand_pcg::Pcg64Mcg;

/// A BFS bed advanced by the plain synchronous step (transport by one site).
pub struct Baseline {
    pub state: State,
    window: usize,
    shift: i64,
    beta_erosion: f64,
    beta_deposition: f64,
    rng: Pcg64Mcg,
    /// The heights a pass reads (start of step, then after deposition).
    before: Vec<u64>,
}

impl Baseline {
    pub fn new(state: State, window: u64, shift: i64, beta_erosion: f64, beta_deposition: f64, seed: u64) -> Self {
        let before = state.h.clone();
        let rng = Pcg64Mcg::new(u128::from(seed) | 1);
        Baseline { state, window: window as usize, shift, beta_erosion, beta_deposition, rng, before }
    }

    /// `Σ` of the window of site `i` over `h`: the `R` sites from
    /// `i − S − ⌊R/2⌋`, modulo `N`.
    fn window_sum(&self, h: &[u64], i: usize) -> u64 {
        let n = h.len();
        let start = (i as i64 - self.shift - (self.window / 2) as i64).rem_euclid(n as i64) as usize;
        let mut sum = 0;
        for k in 0..self.window {
            sum += h[(start + k) % n];
        }
        sum
    }

    /// One synchronous step: deposition against the start-of-step heights,
    /// erosion against the heights after deposition, then transport.
    pub fn step(&mut self) {
        let r = self.window as f64;
        let sites = self.state.sites();
        let mut before = std::mem::take(&mut self.before);
        before.copy_from_slice(&self.state.h);
        for i in 0..sites {
            let n = self.state.n[i];
            if n > 0 {
                let h_m = self.window_sum(&before, i) as f64 / r;
                let de = 2.0 * (before[i] as f64 - h_m + 0.5);
                let p = (-self.beta_deposition * de).exp().min(1.0);
                let d = Binomial::new(n, p).expect("0 <= p <= 1").sample(&mut self.rng);
                self.state.n[i] -= d;
                self.state.h[i] += d;
            }
        }
        before.copy_from_slice(&self.state.h);
        for i in 0..sites {
            if before[i] == 0 {
                continue;
            }
            let h_m = self.window_sum(&before, i) as f64 / r;
            let de = 2.0 * (h_m - before[i] as f64 + 0.5);
            let p = (-self.beta_erosion * de).exp().min(1.0);
            if self.rng.random::<f64>() < p {
                self.state.h[i] -= 1;
                self.state.n[i] += 1;
            }
        }
        self.state.n.rotate_right(1);
        self.state.step += 1;
        self.before = before;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::init::{Profile, build};

    use crate::update::Order;

    /// Mean flowing grains per site, the share of bare sites and the
    /// roughness (standard deviation of `h`).
    fn stats(s: &State) -> (f64, f64, f64) {
        let n = s.sites() as f64;
        let mean_h = s.resting() as f64 / n;
        let var = s.h.iter().map(|&h| (h as f64 - mean_h).powi(2)).sum::<f64>() / n;
        (s.flowing() as f64 / n, s.h.iter().filter(|&&h| h == 0).count() as f64 / n, var.sqrt())
    }

    /// The baseline implements the kernels' rules: from the same beds
    /// (a shallow one that develops bare patches, a growing one), it
    /// conserves mass exactly and reaches the same mean flowing count,
    /// share of bare sites and roughness as the synchronous kernel, within
    /// a few per cent (other random numbers, so not bit for bit). A rule
    /// written wrongly (a flipped shift, a missing `+½`, erosion against
    /// start-of-step heights) moves at least one of them by far more.
    #[test]
    fn the_baseline_follows_the_kernels_rules() {
        let sites = 1 << 13;
        for (height, steps) in [(6u64, 400u64), (50, 300)] {
            let init = build(&Profile::Flat { height, noise: 2 }, 0, sites, 3);
            let spec = crate::model::Kind::Bfs.facts().comparison.kernel(5, sites, Order::Synchronous);
            let mut sim = crate::engine::Simulation::from_state(init.clone(), &spec, crate::ensemble::one_thread());
            let mut base = Baseline::new(init.clone(), 32, 8, 1.0, 1.0, 9);
            for _ in 0..steps {
                sim.step();
                base.step();
            }
            assert_eq!(base.state.mass(), init.mass(), "mass");
            assert_eq!(base.state.step, sim.state.step);
            let (a, b) = (stats(&sim.state), stats(&base.state));
            assert!(a.0 > 1.0 && a.2 > 0.5, "a non-trivial bed: {a:?}");
            let close = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol * x.abs().max(y.abs());
            assert!(close(a.0, b.0, 0.03), "height {height}: mean flowing {} vs {}", a.0, b.0);
            assert!((a.1 - b.1).abs() < 0.03, "height {height}: bare share {} vs {}", a.1, b.1);
            assert!(close(a.2, b.2, 0.1), "height {height}: roughness {} vs {}", a.2, b.2);
        }
    }
}
