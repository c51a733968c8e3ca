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
    /// `None` for a one-thread pool: the passes then run inline, because
    /// handing each pass to a single pool thread and waiting for it only
    /// adds two context switches (measured: about 40 % of an ensemble's
    /// time went to them). The chunks and their draws are the same.
    pool: Option<Arc<rayon::ThreadPool>>,
    /// Per-site changes of the current pass (allocated once).
    scratch: Vec<u64>,
    _d: PhantomData<D>,
}

impl<D: Deposit> Synchronous<D> {
    pub fn new(k: Kernel, pool: Arc<rayon::ThreadPool>) -> Self {
        let scratch = vec![0; k.geo.sites];
        let pool = (pool.current_num_threads() > 1).then_some(pool);
        Synchronous { k, pool, scratch, _d: PhantomData }
    }
}

/// `f(chunk index, a's chunk, b's chunk)` over the random-number chunks, in
/// parallel or inline.
fn zip_chunks<A: Send, B: Send>(par: bool, a: &mut [A], b: &mut [B], f: impl Fn(usize, &mut [A], &mut [B]) + Sync) {
    if par {
        a.par_chunks_mut(CHUNK).zip(b.par_chunks_mut(CHUNK)).enumerate().for_each(|(c, (a, b))| f(c, a, b));
    } else {
        a.chunks_mut(CHUNK).zip(b.chunks_mut(CHUNK)).enumerate().for_each(|(c, (a, b))| f(c, a, b));
    }
}

/// `f(chunk index, a's chunk)` over the random-number chunks.
fn chunks<A: Send>(par: bool, a: &mut [A], f: impl Fn(usize, &mut [A]) + Sync) {
    if par {
        a.par_chunks_mut(CHUNK).enumerate().for_each(|(c, a)| f(c, a));
    } else {
        a.chunks_mut(CHUNK).enumerate().for_each(|(c, a)| f(c, a));
    }
}

/// Heights sum, only when a window wraps the whole lattice (`R ≥ N`).
fn total_if_needed(k: &Kernel, h: &[u64]) -> u64 {
    if k.geo.cycles > 0 { h.iter().sum() } else { 0 }
}

fn deposition<D: Deposit>(par: bool, k: &Kernel, step: u64, h: &[u64], n: &mut [u64], d: &mut [u64]) {
    let total = total_if_needed(k, h);
    zip_chunks(par, n, d, |c, n, d| {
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

fn erosion(par: bool, k: &Kernel, step: u64, h: &[u64], e: &mut [u64]) {
    let total = total_if_needed(k, h);
    chunks(par, e, |c, e| {
        let first = c * CHUNK;
        let mut g = stream(k.seed, step, c as u64, Lane::Erosion);
        let mut w = Slider::at(&k.geo, h, first, total);
        for (j, e) in e.iter_mut().enumerate() {
            let draw = g.next_u64();
            *e = k.rule.erodes(h[first + j], w.sum, draw) as u64;
            // An `exp` per site (about 50 instructions, ≈ 30 %), result
            // discarded: values are unchanged.
            #[cfg(feature = "planted-slowdown")]
            std::hint::black_box(libm::exp(-(std::hint::black_box(w.sum) as f64) * 1e-9));
            w.forward(h);
        }
    });
}

impl<D: Deposit> Stepper for Synchronous<D> {
    fn step(&mut self, s: &mut State) {
        let k = &self.k;
        let scratch = &mut self.scratch;
        let t = s.step;
        let par = self.pool.is_some();
        let mut passes = || {
            if k.effects.deposition {
                deposition::<D>(par, k, t, &s.h, &mut s.n, scratch);
                let d = &*scratch;
                chunks(par, &mut s.h, |c, h| h.iter_mut().zip(&d[c * CHUNK..]).for_each(|(h, d)| *h += d));
            }
            if k.effects.erosion {
                erosion(par, k, t, &s.h, scratch);
                let e = &*scratch;
                zip_chunks(par, &mut s.h, &mut s.n, |c, h, n| {
                    for ((h, n), e) in h.iter_mut().zip(n).zip(&e[c * CHUNK..]) {
                        *h -= e;
                        *n += e;
                    }
                });
            }
            if par && k.effects.transport && k.hop != 0 {
                // Transport as a parallel copy into the scratch buffer and a
                // swap: the rotation's values, without a serial pass over
                // the lattice between the parallel ones.
                let (hop, sites, n) = (k.hop, k.geo.sites, &s.n);
                chunks(true, scratch, |c, out| {
                    for (j, o) in out.iter_mut().enumerate() {
                        let i = c * CHUNK + j;
                        *o = n[if i >= hop { i - hop } else { i + sites - hop }];
                    }
                });
                std::mem::swap(&mut s.n, scratch);
            } else {
                k.transport(&mut s.n);
            }
        };
        match &self.pool {
            Some(p) => p.install(passes),
            None => passes(),
        }
        s.step += 1;
    }

    fn deposition_acceptance(&self, h: &[u64], site: usize) -> f64 {
        self.k.deposition_acceptance(h, site)
    }
}
