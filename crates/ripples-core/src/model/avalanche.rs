//! Avalanches: after a model's step, grains topple downhill wherever the
//! slope between neighbours exceeds a threshold (`tan θ_r`, in grains per
//! site), until no slope does. The SCA-style model is Nishimori–Ouchi plus
//! this effect; a BFS scene may switch it on too.
//!
//! The relaxation is deterministic: bonds `(i, i+1)` are checked from a
//! first-in-first-out queue that starts with every bond in ascending order;
//! a bond whose height difference `Δ` exceeds `T` moves `⌈(Δ − T)/2⌉` resting
//! grains from the higher site to the lower one (leaving `Δ' ∈ {T−1, T}`)
//! and queues its two neighbouring bonds. Every move lowers `Σh²`, so the
//! relaxation ends, and it ends with every slope at most `T` (`T ≥ 1`; at
//! `T = 0` a single grain could hop back and forth forever). With
//! `faces: lee` only faces that descend downwind topple (grains move with
//! the wind); stoss faces keep whatever slope transport gives them. Flowing
//! grains do not topple.

use crate::lattice::State;
use crate::model::Stepper;
use std::collections::VecDeque;

/// The avalanche threshold `T ≥ 1` (grains per site) and which faces it
/// applies to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Avalanche {
    pub slope: u64,
    /// Only faces that descend downwind (`h_i > h_{i+1}`, lee faces) topple;
    /// stoss faces may be steeper.
    pub lee_only: bool,
}

/// The relaxation's buffers on `sites` sites: its queue (a `u32` per
/// site) and its flags.
pub fn buffer_bytes(sites: usize) -> u64 {
    5 * sites as u64
}

/// The queue and its membership flags, allocated once.
pub struct Relaxer {
    slope: u64,
    lee_only: bool,
    queue: VecDeque<u32>,
    queued: Vec<bool>,
}

impl Relaxer {
    pub fn new(a: Avalanche, sites: usize) -> Relaxer {
        assert!(a.slope >= 1, "the scene layer refuses slope 0");
        Relaxer {
            slope: a.slope,
            lee_only: a.lee_only,
            queue: VecDeque::with_capacity(sites),
            queued: vec![false; sites],
        }
    }

    /// Relax `h` until no neighbour difference exceeds the threshold;
    /// returns the number of grains moved.
    pub fn relax(&mut self, h: &mut [u64]) -> u64 {
        let n = h.len();
        if n < 2 {
            return 0;
        }
        let t = self.slope;
        let mut moved = 0u64;
        for k in 0..n {
            self.queue.push_back(k as u32);
            self.queued[k] = true;
        }
        while let Some(k) = self.queue.pop_front() {
            let k = k as usize;
            self.queued[k] = false;
            let (a, b) = (k, if k + 1 == n { 0 } else { k + 1 });
            let (hi, lo, diff) = if h[a] >= h[b] { (a, b, h[a] - h[b]) } else { (b, a, h[b] - h[a]) };
            if diff <= t || (self.lee_only && hi != a) {
                continue;
            }
            let m = (diff - t).div_ceil(2);
            h[hi] -= m;
            h[lo] += m;
            moved += m;
            for j in [if k == 0 { n - 1 } else { k - 1 }, if k + 1 == n { 0 } else { k + 1 }] {
                if !self.queued[j] {
                    self.queued[j] = true;
                    self.queue.push_back(j as u32);
                }
            }
        }
        moved
    }
}

/// A model's stepper followed by avalanches.
pub struct WithAvalanche {
    pub inner: Box<dyn Stepper>,
    pub relaxer: Relaxer,
}

impl Stepper for WithAvalanche {
    fn step(&mut self, s: &mut State) {
        self.inner.step(s);
        self.relaxer.relax(&mut s.h);
    }

    fn deposition_acceptance(&self, h: &[u64], site: usize) -> f64 {
        self.inner.deposition_acceptance(h, site)
    }
}

/// The largest neighbour difference `|h_i − h_{i+1}|` (periodic).
pub fn steepest(h: &[u64]) -> u64 {
    let n = h.len();
    (0..n).map(|i| h[i].abs_diff(h[(i + 1) % n])).max().unwrap_or(0)
}

/// The largest lee-face drop `h_i − h_{i+1}` (periodic; 0 if none).
pub fn steepest_lee(h: &[u64]) -> u64 {
    let n = h.len();
    (0..n).map(|i| h[i].saturating_sub(h[(i + 1) % n])).max().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relaxation_bounds_every_slope_and_conserves_mass() {
        for slope in [1u64, 2, 5] {
            for n in [2usize, 3, 10, 64] {
                let mut h: Vec<u64> = (0..n as u64).map(|i| (i * 7919 + 13) % 97).collect();
                h[0] = 1000;
                let mass: u64 = h.iter().sum();
                for lee_only in [false, true] {
                    let mut h = h.clone();
                    let mut r = Relaxer::new(Avalanche { slope, lee_only }, n);
                    let moved = r.relax(&mut h);
                    assert!(moved > 0);
                    assert_eq!(h.iter().sum::<u64>(), mass);
                    let bound = if lee_only { steepest_lee(&h) } else { steepest(&h) };
                    assert!(bound <= slope, "slope {bound} > {slope} on {n} sites (lee only {lee_only}): {h:?}");
                }
                let mut r = Relaxer::new(Avalanche { slope, lee_only: false }, n);
                r.relax(&mut h);
                // Relaxed is a fixed point.
                let before = h.clone();
                assert_eq!(r.relax(&mut h), 0);
                assert_eq!(h, before);
            }
        }
    }

    #[test]
    fn a_step_of_two_relaxes_to_the_threshold() {
        let mut h = vec![0, 0, 10, 0, 0];
        Relaxer::new(Avalanche { slope: 2, lee_only: false }, 5).relax(&mut h);
        assert!(steepest(&h) <= 2 && h.iter().sum::<u64>() == 10, "{h:?}");
    }
}
