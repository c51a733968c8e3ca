//! The synchronous (paper's) step, parallel over random-number chunks.
//!
//! Each pass reads the heights as they were when the pass began and writes
//! per-site changes into a scratch buffer; the changes are applied after the
//! pass. A chunk's results depend only on its draws and on read-only
//! heights, so the outcome does not depend on how chunks meet threads.

use super::{Deposit, Kernel, Slider};
use crate::lattice::State;
use crate::model::Stepper;
use crate::rng::{CHUNK, Lane, stream};
use rand::Rng;
use rayon::prelude::*;
use std::marker::PhantomData;
use std::sync::Arc;

pub struct Synchronous<D> {
    k: Kernel,
    pool: Arc<rayon::ThreadPool>,
    /// Per-site changes of the current pass (allocated once).
    scratch: Vec<u64>,
    _d: PhantomData<D>,
}

impl<D: Deposit> Synchronous<D> {
    pub fn new(k: Kernel, pool: Arc<rayon::ThreadPool>) -> Self {
        let scratch = vec![0; k.geo.sites];
        Synchronous { k, pool, scratch, _d: PhantomData }
    }
}

/// Heights sum, only when a window wraps the whole lattice (`R ≥ N`).
fn total_if_needed(k: &Kernel, h: &[u64]) -> u64 {
    if k.geo.cycles > 0 { h.iter().sum() } else { 0 }
}

fn deposition<D: Deposit>(k: &Kernel, step: u64, h: &[u64], n: &mut [u64], d: &mut [u64]) {
    let total = total_if_needed(k, h);
    n.par_chunks_mut(CHUNK).zip(d.par_chunks_mut(CHUNK)).enumerate().for_each(|(c, (n, d))| {
        let first = c * CHUNK;
        let mut g = stream(k.seed, step, c as u64, Lane::Deposition);
        let mut w = Slider::at(&k.geo, h, first, total);
        for (j, (n, d)) in n.iter_mut().zip(d.iter_mut()).enumerate() {
            let draw = g.next_u64();
            let dep = D::deposits(&k.rule, *n, h[first + j], w.sum, draw);
            *n -= dep;
            *d = dep;
            w.forward(h);
        }
    });
}

fn erosion(k: &Kernel, step: u64, h: &[u64], e: &mut [u64]) {
    let total = total_if_needed(k, h);
    e.par_chunks_mut(CHUNK).enumerate().for_each(|(c, e)| {
        let first = c * CHUNK;
        let mut g = stream(k.seed, step, c as u64, Lane::Erosion);
        let mut w = Slider::at(&k.geo, h, first, total);
        for (j, e) in e.iter_mut().enumerate() {
            let draw = g.next_u64();
            *e = k.rule.erodes(h[first + j], w.sum, draw) as u64;
            w.forward(h);
        }
    });
}

impl<D: Deposit> Stepper for Synchronous<D> {
    fn step(&mut self, s: &mut State) {
        let k = &self.k;
        let scratch = &mut self.scratch;
        let t = s.step;
        self.pool.install(|| {
            if k.effects.deposition {
                deposition::<D>(k, t, &s.h, &mut s.n, scratch);
                s.h.par_iter_mut().zip(scratch.par_iter()).for_each(|(h, d)| *h += d);
            }
            if k.effects.erosion {
                erosion(k, t, &s.h, scratch);
                s.h.par_iter_mut().zip(s.n.par_iter_mut()).zip(scratch.par_iter()).for_each(|((h, n), e)| {
                    *h -= e;
                    *n += e;
                });
            }
        });
        k.transport(&mut s.n);
        s.step += 1;
    }

    fn deposition_acceptance(&self, h: &[u64], site: usize) -> f64 {
        self.k.deposition_acceptance(h, site)
    }
}
