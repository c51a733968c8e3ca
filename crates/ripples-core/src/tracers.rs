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
