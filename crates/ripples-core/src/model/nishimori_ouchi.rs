//! The Nishimori–Ouchi model (PRL 71, 197, 1993) in integer grains.
//!
//! Each step: (1) saltation — every site `i` lifts `s_i = min(h_i, Q_i)`
//! grains and drops them `L_i = max(0, ⌊l0 + b·(h_i − h̄) + ½⌋)` sites
//! downwind (periodic), where `Q_i` is `q` rounded stochastically (`⌊q⌋`,
//! plus one with probability `q − ⌊q⌋`); (2) creep — the flux
//! `D/2·(h_i − h_{i+1})` across every bond `(i, i+1)`, rounded
//! stochastically to whole grains.
//!
//! `h̄ = Σh / N` is the mean bed level (conserved by both processes). The
//! original model writes `L0 + b·h` for a surface whose mean level is
//! arbitrary; here heights count grains above bedrock, so measuring from
//! the mean keeps the jump length independent of the bed's depth (without
//! it a 1000-grain bed would make every jump `b·1000` sites long).
//!
//! Why integers: every transfer moves whole grains between two sites, so
//! mass is conserved exactly and no sum depends on the order in which it is
//! formed; the stochastic rounding makes each integer transfer equal the
//! continuous model's in expectation. Creep is applied as a checkerboard
//! split (even bonds, then odd bonds, then — for odd `N` — the last bond):
//! within a half-sweep every site is in at most one bond, so a site never
//! gives more than it has (`⌈D/2·Δ⌉ ≤ Δ ≤ h_i` for `D ≤ 1`), and the
//! half-sweeps together apply `D·((h_{i−1} + h_{i+1})/2 − h_i)` to first
//! order in `D`, as the continuous creep does.
//!
//! Update orders apply to saltation: `synchronous` sends from the
//! start-of-step heights; the sequential orders visit sites one at a time
//! against the current heights. Draws belong to sites and bonds (lanes
//! `Saltation`, `Creep`), the same in every order. The step is serial: the
//! thread count cannot change it.

use crate::lattice::State;
use crate::model::Stepper;
use crate::rng::{CHUNK, Lane, fill, stream, unit};
use crate::update::{Effects, Order, Sampler};
use rand::seq::SliceRandom;

/// Nishimori–Ouchi parameters in core form (validated by the scene layer).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoParams {
    /// Grains each site sends per step (`q > 0`).
    pub q: f64,
    /// Jump length of a site at the mean height, sites (`l0 ≥ 0`).
    pub l0: f64,
    /// Growth of the jump length with height, sites per grain (`b ≥ 0`).
    pub b: f64,
    /// Creep coefficient `0 ≤ D ≤ 1`.
    pub d: f64,
    /// Which of the two processes run.
    pub saltation: bool,
    pub creep: bool,
}

impl NoParams {
    /// The saltation jump of a site of height `h` on a bed of mean level
    /// `mean`, reduced modulo `n`.
    #[inline]
    pub fn jump(&self, h: u64, mean: f64, n: usize) -> usize {
        let l = libm::floor(self.l0 + self.b * (h as f64 - mean) + 0.5);
        // `as` saturates: a negative length is 0, a huge one u64::MAX.
        (l.max(0.0) as u64 % n as u64) as usize
    }
}

/// Stochastic rounding of `x ≥ 0` with the draw `u`: `⌊x⌋ + [u < x − ⌊x⌋]`.
#[inline]
fn round(x: f64, draw: u64) -> u64 {
    let f = libm::floor(x);
    f as u64 + (unit(draw) < x - f) as u64
}

/// The parameters of the bundled `nishimori-ouchi` and `sca` scenes.
const BUNDLED: NoParams = NoParams { q: 1.0, l0: 20.0, b: 1.0, d: 0.1, saltation: true, creep: true };

/// Nishimori–Ouchi as the scene layer and the comparison of kinds see it.
pub const FACTS: super::Facts = super::Facts {
    name: "nishimori_ouchi",
    params: &["q", "l0", "b", "d"],
    effects: &["saltation", "creep", "avalanche"],
    default_effects: &["saltation", "creep"],
    required_effects: &[],
    flowing: false,
    comparison: super::Comparison {
        model: super::ModelParams::NishimoriOuchi(BUNDLED),
        effects: NO_BFS_EFFECTS,
        sampler: Sampler::Binomial,
        hop: 1,
        avalanche: None,
    },
    scene: "nishimori-ouchi",
};

/// The SCA-style model: these saltation and creep rules with avalanches.
pub const SCA_FACTS: super::Facts = super::Facts {
    name: "sca",
    default_effects: &["saltation", "creep", "avalanche"],
    required_effects: &[(
        "avalanche",
        "the sca model is saltation and creep with avalanches: it needs `avalanche` in effects (without it, use kind nishimori_ouchi)",
    )],
    comparison: super::Comparison {
        model: super::ModelParams::Sca(BUNDLED),
        avalanche: Some(super::Avalanche { slope: 3, lee_only: false }),
        ..FACTS.comparison
    },
    scene: "sca",
    ..FACTS
};

/// BFS's processes, all off: this model's are in [`NoParams`].
const NO_BFS_EFFECTS: Effects = Effects { deposition: false, erosion: false, transport: false };

/// The stepper's buffers (see [`super::buffer_bytes`]): the draws, plus
/// sends and targets (synchronous) or the permutation (random).
pub fn buffer_bytes(spec: &super::KernelSpec) -> u64 {
    let n = spec.sites as u64;
    match spec.order {
        Order::Synchronous => 24 * n,
        Order::Ascending | Order::Descending => 8 * n,
        Order::Random => 12 * n,
    }
}

/// `q`, `l₀`, `b`, `D`, then the processes switched off.
pub fn describe(p: &NoParams) -> super::Description {
    let params = vec![("q", p.q.to_string()), ("l₀", p.l0.to_string()), ("b", p.b.to_string()), ("D", p.d.to_string())];
    let notes = [(p.saltation, "no saltation"), (p.creep, "no creep")]
        .into_iter()
        .filter(|&(on, _)| !on)
        .map(|(_, note)| note.to_owned())
        .collect();
    super::Description { params, notes }
}

pub struct NishimoriOuchi {
    p: NoParams,
    seed: u64,
    order: Order,
    /// Draws of the whole lattice for this step (allocated once).
    draws: Vec<u64>,
    /// Grains each site sends and where they land (synchronous).
    sends: Vec<u64>,
    targets: Vec<usize>,
    perm: Vec<u32>,
}

impl NishimoriOuchi {
    pub fn new(p: NoParams, seed: u64, sites: usize, order: Order) -> NishimoriOuchi {
        NishimoriOuchi {
            p,
            seed,
            order,
            draws: vec![0; sites],
            sends: if order == Order::Synchronous { vec![0; sites] } else { Vec::new() },
            targets: if order == Order::Synchronous { vec![0; sites] } else { Vec::new() },
            perm: if order == Order::Random { vec![0; sites] } else { Vec::new() },
        }
    }

    fn fill_draws(&mut self, step: u64, lane: Lane) {
        for (c, chunk) in self.draws.chunks_mut(CHUNK).enumerate() {
            fill(self.seed, step, c as u64, lane, chunk);
        }
    }

    fn saltation(&mut self, s: &mut State) {
        let n = s.sites();
        let t = s.step;
        self.fill_draws(t, Lane::Saltation);
        let p = self.p;
        let mean = s.resting() as f64 / n as f64;
        let send = |h: &mut [u64], i: usize, draw: u64| {
            let k = round(p.q, draw).min(h[i]);
            let j = (i + p.jump(h[i], mean, n)) % n;
            h[i] -= k;
            h[j] += k;
        };
        match self.order {
            Order::Synchronous => {
                // Everything from the start-of-step heights first, then the
                // transfers (integer sums: their order cannot matter).
                for i in 0..n {
                    self.sends[i] = round(p.q, self.draws[i]).min(s.h[i]);
                    self.targets[i] = (i + p.jump(s.h[i], mean, n)) % n;
                }
                for i in 0..n {
                    s.h[i] -= self.sends[i];
                }
                for i in 0..n {
                    s.h[self.targets[i]] += self.sends[i];
                }
            }
            Order::Ascending => (0..n).for_each(|i| send(&mut s.h, i, self.draws[i])),
            Order::Descending => (0..n).rev().for_each(|i| send(&mut s.h, i, self.draws[i])),
            Order::Random => {
                for (i, x) in self.perm.iter_mut().enumerate() {
                    *x = i as u32;
                }
                self.perm.shuffle(&mut stream(self.seed, t, 0, Lane::Permutation));
                for &i in &self.perm {
                    send(&mut s.h, i as usize, self.draws[i as usize]);
                }
            }
        }
    }

    fn creep(&mut self, s: &mut State) {
        let n = s.sites();
        if n < 2 || self.p.d == 0.0 {
            return;
        }
        self.fill_draws(s.step, Lane::Creep);
        let half = self.p.d / 2.0;
        let bond = |h: &mut [u64], k: usize| {
            let (a, b) = (k, if k + 1 == n { 0 } else { k + 1 });
            let (from, to, diff) = if h[a] >= h[b] { (a, b, h[a] - h[b]) } else { (b, a, h[b] - h[a]) };
            let moved = round(half * diff as f64, self.draws[k]);
            h[from] -= moved;
            h[to] += moved;
        };
        // Even bonds, odd bonds, and for odd N the wrap-around bond, which
        // would otherwise share site 0 with bond 0. With N = 2 the two
        // bonds join the same pair of sites and run one after the other.
        let last = if n % 2 == 1 { n - 1 } else { n };
        (0..last).step_by(2).for_each(|k| bond(&mut s.h, k));
        (1..last).step_by(2).for_each(|k| bond(&mut s.h, k));
        if last < n {
            bond(&mut s.h, n - 1);
        }
    }
}

impl Stepper for NishimoriOuchi {
    fn step(&mut self, s: &mut State) {
        if self.p.saltation {
            self.saltation(s);
        }
        if self.p.creep {
            self.creep(s);
        }
        s.step += 1;
    }

    /// There are no flowing grains (tracers are refused for this model at
    /// load), so no grain deposits.
    fn deposition_acceptance(&self, _h: &[u64], _site: usize) -> f64 {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> NoParams {
        NoParams { q: 1.5, l0: 2.0, b: 0.25, d: 0.6, saltation: true, creep: true }
    }

    #[test]
    fn jump_rounds_half_up_and_wraps() {
        let p = NoParams { l0: 1.0, b: 0.5, ..params() };
        assert_eq!(p.jump(0, 0.0, 100), 1);
        assert_eq!(p.jump(1, 0.0, 100), 2); // 1.5 rounds up
        assert_eq!(p.jump(2, 0.0, 100), 2);
        assert_eq!(p.jump(400, 0.0, 100), 1); // 201 mod 100
        assert_eq!(p.jump(10, 10.0, 100), 1); // measured from the mean level
        assert_eq!(p.jump(0, 10.0, 100), 0); // 1 − 5 clips at 0
        assert_eq!(p.jump(u64::MAX, 0.0, 7), (u64::MAX % 7) as usize);
    }

    #[test]
    fn creep_never_overdraws_and_conserves_mass() {
        for n in [1usize, 2, 3, 5, 8] {
            for order in Order::ALL {
                let p = NoParams { d: 1.0, q: 3.7, ..params() };
                let mut m = NishimoriOuchi::new(p, 9, n, order);
                let mut s = State::new((0..n as u64).map(|i| (i * 7) % 4).collect(), vec![0; n]);
                let mass = s.mass();
                for _ in 0..500 {
                    m.step(&mut s); // an underflow would panic in debug builds
                    assert_eq!(s.mass(), mass, "n={n} {order:?}");
                }
            }
        }
    }

    #[test]
    fn stochastic_rounding_is_unbiased() {
        let mut g = stream(1, 0, 0, Lane::Creep);
        let x = 2.3;
        let total: u64 = (0..100_000).map(|_| round(x, rand::Rng::next_u64(&mut g))).sum();
        let mean = total as f64 / 100_000.0;
        // sd of one rounding is sqrt(0.3·0.7) ≈ 0.46: 5 standard errors.
        assert!((mean - x).abs() < 5.0 * 0.46 / 316.0, "mean {mean}");
    }
}
