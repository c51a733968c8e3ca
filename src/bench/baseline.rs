//! The straightforward implementations the kernels are measured against:
//! the BFS synchronous step written plainly, as one would write it from
//! the paper, in two forms that differ only in how they sum the windows.
//!
//! - **literal** ([`Sums::Literal`]): every window summed by a loop with
//!   `%` indexing where a rule reads it, the paper's definition read
//!   literally;
//! - **sliding** ([`Sums::Sliding`]): the window sums kept sliding along
//!   the lattice (add the site that enters, subtract the one that leaves),
//!   what a competent programmer writes.
//!
//! Both compute each acceptance with `f64::exp` where a rule reads it,
//! draw a site's deposits from `rand_distr::Binomial` where it has flowing
//! grains, and take every draw from one `Pcg64Mcg` in site order. They
//! implement the kernels' rules with other random numbers, so they agree
//! with the kernels in distribution, not bit for bit, except where no move
//! is random (the tests check both). Not product kernels: they exist to be
//! timed beside them.

use crate::lattice::State;
use rand::RngExt;
use rand_distr::{Binomial, Distribution};
use rand_pcg::Pcg64Mcg;

/// How a baseline sums its windows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sums {
    /// `R` heights added with `%` indexing, at every site a rule reads.
    Literal,
    /// One sum slid along the lattice per pass.
    Sliding,
}

impl Sums {
    pub const ALL: [Sums; 2] = [Sums::Literal, Sums::Sliding];

    /// The name in case names, tables and `bench --json`.
    pub fn name(self) -> &'static str {
        match self {
            Sums::Literal => "literal",
            Sums::Sliding => "sliding",
        }
    }
}

/// A BFS bed advanced by the plain synchronous step (transport by one site).
pub struct Baseline {
    pub state: State,
    sums: Sums,
    window: usize,
    shift: i64,
    beta_erosion: f64,
    beta_deposition: f64,
    rng: Pcg64Mcg,
    /// The heights a pass reads (start of step, then after deposition).
    before: Vec<u64>,
}

impl Baseline {
    pub fn new(
        sums: Sums,
        state: State,
        window: u64,
        shift: i64,
        beta_erosion: f64,
        beta_deposition: f64,
        seed: u64,
    ) -> Self {
        let before = state.h.clone();
        let rng = Pcg64Mcg::new(u128::from(seed) | 1);
        Baseline { state, sums, window: window as usize, shift, beta_erosion, beta_deposition, rng, before }
    }

    /// The first site of site `i`'s window: `i − S − ⌊R/2⌋`, modulo `N`.
    fn window_start(&self, i: usize) -> usize {
        let n = self.state.sites() as i64;
        (i as i64 - self.shift - (self.window / 2) as i64).rem_euclid(n) as usize
    }

    /// `Σ` of the window of site `i` over `h`, summed with `%` indexing.
    fn window_sum(&self, h: &[u64], i: usize) -> u64 {
        let start = self.window_start(i);
        let mut sum = 0;
        for k in 0..self.window {
            sum += h[(start + k) % h.len()];
        }
        sum
    }

    /// One synchronous step: deposition against the start-of-step heights,
    /// erosion against the heights after deposition, then transport.
    pub fn step(&mut self) {
        match self.sums {
            Sums::Literal => self.step_with::<Literal>(),
            Sums::Sliding => self.step_with::<Sliding>(),
        }
    }

    fn step_with<W: Window>(&mut self) {
        let mut before = std::mem::take(&mut self.before);
        before.copy_from_slice(&self.state.h);
        let (r, sites) = (self.window as f64, before.len());
        let mut w = W::at(self, &before);
        for i in 0..sites {
            let n = self.state.n[i];
            if n > 0 {
                let h_m = w.sum(self, &before, i) as f64 / r;
                let de = 2.0 * (before[i] as f64 - h_m + 0.5);
                let p = (-self.beta_deposition * de).exp().min(1.0);
                let d = Binomial::new(n, p).expect("0 <= p <= 1").sample(&mut self.rng);
                self.state.n[i] -= d;
                self.state.h[i] += d;
            }
            w.next(&before);
        }
        before.copy_from_slice(&self.state.h);
        let mut w = W::at(self, &before);
        for i in 0..sites {
            if before[i] > 0 {
                let h_m = w.sum(self, &before, i) as f64 / r;
                let de = 2.0 * (h_m - before[i] as f64 + 0.5);
                let p = (-self.beta_erosion * de).exp().min(1.0);
                if self.rng.random::<f64>() < p {
                    self.state.h[i] -= 1;
                    self.state.n[i] += 1;
                }
            }
            w.next(&before);
        }
        self.state.n.rotate_right(1);
        self.state.step += 1;
        self.before = before;
    }
}

/// The window sum of the site a pass is at, monomorphised per form.
trait Window {
    /// At site 0 of a pass over `h`.
    fn at(b: &Baseline, h: &[u64]) -> Self;
    /// The sum of site `i`'s window, asked only where a rule reads it.
    fn sum(&self, b: &Baseline, h: &[u64], i: usize) -> u64;
    /// On to the next site.
    fn next(&mut self, h: &[u64]);
}

struct Literal;

impl Window for Literal {
    fn at(_: &Baseline, _: &[u64]) -> Self {
        Literal
    }

    #[inline]
    fn sum(&self, b: &Baseline, h: &[u64], i: usize) -> u64 {
        b.window_sum(h, i)
    }

    #[inline]
    fn next(&mut self, _: &[u64]) {}
}

/// The current sum and the window's first site and the site past its end.
struct Sliding {
    sum: u64,
    lo: usize,
    hi: usize,
}

impl Window for Sliding {
    fn at(b: &Baseline, h: &[u64]) -> Self {
        let lo = b.window_start(0);
        Sliding { sum: b.window_sum(h, 0), lo, hi: (lo + b.window) % h.len() }
    }

    #[inline]
    fn sum(&self, _: &Baseline, _: &[u64], _: usize) -> u64 {
        self.sum
    }

    #[inline]
    fn next(&mut self, h: &[u64]) {
        self.sum = self.sum + h[self.hi] - h[self.lo];
        self.lo = if self.lo + 1 == h.len() { 0 } else { self.lo + 1 };
        self.hi = if self.hi + 1 == h.len() { 0 } else { self.hi + 1 };
    }
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Simulation;
    use crate::init::{Profile, build};
    use crate::model::bfs::BfsParams;
    use crate::model::{KernelSpec, ModelParams};
    use crate::update::Order;

    /// The bench's model (`R = 32`, `S = 8`) with these `β`s.
    fn params(beta_erosion: f64, beta_deposition: f64) -> BfsParams {
        BfsParams { window: 32, shift: 8, beta_erosion, beta_deposition, defect: Default::default() }
    }

    /// Its synchronous kernel.
    fn kernel(sites: usize, p: BfsParams) -> KernelSpec {
        let k = crate::model::Kind::Bfs.facts().comparison.kernel(5, sites, Order::Synchronous);
        KernelSpec { model: ModelParams::Bfs(p), ..k }
    }

    /// Where no move is random the baselines are the kernel, bit for bit:
    /// with `β_e = 0` every site with grains erodes one, and with
    /// `β_d = 10^9` a site's flowing grains all deposit where `ΔE_dep ≤ 0`
    /// and none elsewhere, so the draws decide nothing and any difference
    /// is a difference of rules (a window off by one site, erosion against
    /// start-of-step heights, transport). Both forms, every step of 60 from
    /// a bed with flowing grains on a lattice that is no whole number of
    /// chunks; the bed keeps moving and both outcomes of deposition occur,
    /// and a baseline with the shift reversed departs from the kernel.
    #[test]
    fn where_no_move_is_random_the_baselines_are_the_kernel_bit_for_bit() {
        let sites = 3000;
        let init = build(&Profile::Flat { height: 20, noise: 2 }, 3, sites, 3);
        let certain = params(0.0, 1e9);
        for sums in Sums::ALL {
            let mut sim = Simulation::from_state(init.clone(), &kernel(sites, certain), crate::ensemble::one_thread());
            let mut base = Baseline::new(sums, init.clone(), 32, 8, 0.0, 1e9, 9);
            let mut reversed = Baseline::new(sums, init.clone(), 32, -8, 0.0, 1e9, 9);
            let (mut deposited, mut kept, mut departed) = (0, 0, false);
            for _ in 0..60 {
                let acceptances = crate::model::bfs::acceptances(&certain, &sim.state().h);
                for ((dep, _), &n) in acceptances.iter().zip(&sim.state().n).filter(|&(_, &n)| n > 0) {
                    if dep.p == 1.0 { deposited += n } else { kept += n }
                }
                sim.step();
                base.step();
                reversed.step();
                assert_eq!(base.state, *sim.state(), "{} baseline, step {}", sums.name(), sim.step_index());
                departed |= reversed.state != *sim.state();
            }
            assert!(
                deposited > 1000 && kept > 1000,
                "both outcomes of deposition: {deposited} grains deposited, {kept} kept"
            );
            assert!(departed, "{}: a reversed shift must change the states", sums.name());
            assert_ne!(sim.state().h, init.h, "the bed moved");
        }
    }

    /// Mean flowing grains per site, the share of bare sites and the
    /// roughness (standard deviation of `h`).
    fn stats(s: &State) -> (f64, f64, f64) {
        let n = s.sites() as f64;
        let mean_h = s.resting() as f64 / n;
        let var = s.h.iter().map(|&h| (h as f64 - mean_h).powi(2)).sum::<f64>() / n;
        (s.flowing() as f64 / n, s.h.iter().filter(|&&h| h == 0).count() as f64 / n, var.sqrt())
    }

    /// The baselines implement the kernels' rules where moves are random
    /// too: from the same beds (a shallow one that develops bare patches,
    /// a growing one), each conserves mass exactly and reaches the same mean
    /// flowing count, share of bare sites and roughness as the synchronous
    /// kernel, within a few per cent (other random numbers, so not bit for
    /// bit). A rule written wrongly (a flipped shift, a missing `+½`,
    /// erosion against start-of-step heights) moves at least one of them by
    /// far more.
    #[test]
    fn the_baselines_follow_the_kernels_rules() {
        let sites = 1 << 13;
        for (height, steps) in [(6u64, 400u64), (50, 300)] {
            let init = build(&Profile::Flat { height, noise: 2 }, 0, sites, 3);
            let mut sim =
                Simulation::from_state(init.clone(), &kernel(sites, params(1.0, 1.0)), crate::ensemble::one_thread());
            let mut bases: Vec<Baseline> =
                Sums::ALL.iter().map(|&s| Baseline::new(s, init.clone(), 32, 8, 1.0, 1.0, 9)).collect();
            for _ in 0..steps {
                sim.step();
                bases.iter_mut().for_each(Baseline::step);
            }
            let a = stats(&sim.state());
            assert!(a.0 > 1.0 && a.2 > 0.5, "a non-trivial bed: {a:?}");
            for base in &bases {
                let name = base.sums.name();
                assert_eq!(base.state.mass(), init.mass(), "{name}: mass");
                assert_eq!(base.state.step, sim.step_index());
                let b = stats(&base.state);
                let close = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol * x.abs().max(y.abs());
                assert!(close(a.0, b.0, 0.03), "{name}, height {height}: mean flowing {} vs {}", a.0, b.0);
                assert!((a.1 - b.1).abs() < 0.03, "{name}, height {height}: bare share {} vs {}", a.1, b.1);
                assert!(close(a.2, b.2, 0.1), "{name}, height {height}: roughness {} vs {}", a.2, b.2);
            }
        }
    }
}
