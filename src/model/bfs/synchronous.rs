//! The synchronous (paper's) step, parallel over random-number chunks.
//!
//! Each pass reads the heights as they were when the pass began: deposition
//! reads `h` and writes the new heights into a scratch buffer, erosion reads
//! the scratch buffer and writes `h`. A chunk's results depend only on its
//! draws and on read-only heights, so the outcome does not depend on how
//! chunks meet threads.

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
    /// Post-deposition heights, then the transported flowing grains
    /// (allocated once).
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

/// The window sums of the chunk at `first` (as long as `out`), from
/// start-of-pass heights.
fn window_sums(k: &Kernel, h: &[u64], total: u64, first: usize, out: &mut [u64]) {
    Slider::at(&k.geo, h, first, total).fill(h, out);
}

/// Deposition against the start-of-step heights `h`: takes each site's
/// deposits from `n` in place and writes the post-deposition heights
/// `h_i + d_i` into `after` (so `h` stays intact for the other chunks).
fn deposition<D: Deposit>(par: bool, k: &Kernel, step: u64, h: &[u64], n: &mut [u64], after: &mut [u64]) {
    let total = total_if_needed(k, h);
    zip_chunks(par, n, after, |c, n, after| {
        let first = c * CHUNK;
        let mut g = stream(k.seed, step, c as u64, Lane::Deposition);
        let mut sums = [0u64; CHUNK];
        let sums = &mut sums[..n.len()];
        window_sums(k, h, total, first, sums);
        for (((n, a), &h_i), &sum) in n.iter_mut().zip(after.iter_mut()).zip(&h[first..]).zip(&*sums) {
            let dep = D::deposits_inline(&k.rule, *n, h_i, sum, g.next_u64());
            *n -= dep;
            *a = h_i + dep;
        }
    });
}

/// Erosion against the post-deposition heights `from`: writes the final
/// heights `from_i − e_i` into `h` (no chunk reads `h` in this pass) and
/// adds `e_i` to `n` in place.
fn erosion(par: bool, k: &Kernel, step: u64, from: &[u64], h: &mut [u64], n: &mut [u64]) {
    let total = total_if_needed(k, from);
    zip_chunks(par, h, n, |c, h, n| {
        let first = c * CHUNK;
        let mut g = stream(k.seed, step, c as u64, Lane::Erosion);
        let mut sums = [0u64; CHUNK];
        let sums = &mut sums[..h.len()];
        window_sums(k, from, total, first, sums);
        for (((h, n), &f), &sum) in h.iter_mut().zip(n.iter_mut()).zip(&from[first..]).zip(&*sums) {
            let e = k.rule.erodes(f, sum, g.next_u64()) as u64;
            *h = f - e;
            *n += e;
            // An `exp` per site (about 50 instructions, ≈ 30 %), result
            // discarded: values are unchanged.
            #[cfg(feature = "planted-slowdown")]
            std::hint::black_box(libm::exp(-(std::hint::black_box(sum) as f64) * 1e-9));
        }
    });
}

/// `out[j] = from[first + j − hop (mod N)]`: the chunk at `first` after
/// transport by `hop < N` sites, as at most two contiguous copies.
fn upwind_copy(from: &[u64], first: usize, hop: usize, out: &mut [u64]) {
    let sites = from.len();
    let start = if first >= hop { first - hop } else { first + sites - hop };
    let head = out.len().min(sites - start);
    out[..head].copy_from_slice(&from[start..start + head]);
    let rest = out.len() - head;
    out[head..].copy_from_slice(&from[..rest]);
}

impl<D: Deposit> Stepper for Synchronous<D> {
    fn step(&mut self, s: &mut State) {
        let k = &self.k;
        let scratch = &mut self.scratch;
        let t = s.step;
        let par = self.pool.is_some();
        let mut passes = || {
            // Three passes at most: deposition into the scratch buffer,
            // erosion from it back into `h`, transport. Each reads only what
            // no chunk writes in the same pass.
            if k.effects.deposition {
                deposition::<D>(par, k, t, &s.h, &mut s.n, scratch);
            } else if k.effects.erosion {
                scratch.copy_from_slice(&s.h);
            }
            if k.effects.erosion {
                erosion(par, k, t, scratch, &mut s.h, &mut s.n);
            } else if k.effects.deposition {
                std::mem::swap(&mut s.h, scratch);
            }
            if par && k.effects.transport && k.hop != 0 {
                // Transport as a parallel copy into the scratch buffer (free
                // again) and a swap: the rotation's values, without a
                // serial pass over the lattice between the parallel ones.
                let n = &s.n;
                chunks(true, scratch, |c, out| upwind_copy(n, c * CHUNK, k.hop, out));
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
