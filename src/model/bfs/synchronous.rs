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
    /// When erosion moves the grains itself ([`fuses_transport`]): each
    /// chunk's last `hop` flowing counts, which belong to the next chunk.
    /// Empty otherwise.
    carry: Vec<u64>,
    _d: PhantomData<D>,
}

/// Whether the erosion pass applies transport as it writes: `0 < hop` and
/// shorter than every chunk, so each chunk's grains land in itself or in
/// the next chunk's first `hop` sites. Otherwise transport is its own step.
fn fuses_transport(k: &Kernel) -> bool {
    let last = k.geo.sites - (k.geo.sites - 1) / CHUNK * CHUNK;
    k.effects.erosion && k.effects.transport && k.hop != 0 && k.hop < last.min(CHUNK)
}

impl<D: Deposit> Synchronous<D> {
    pub fn new(k: Kernel, pool: Arc<rayon::ThreadPool>) -> Self {
        let scratch = vec![0; k.geo.sites];
        let carry = vec![0; if fuses_transport(&k) { k.hop * k.geo.sites.div_ceil(CHUNK) } else { 0 }];
        let pool = (pool.current_num_threads() > 1).then_some(pool);
        Synchronous { k, pool, scratch, carry, _d: PhantomData }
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
/// adds `e_i` to `n` in place. With a `carry` (one slot of `k.hop` per
/// chunk) it also moves the grains `hop` sites downwind within each chunk: the
/// chunk's last `hop` counts go to its slot, its first `hop` sites are left
/// for [`land_carry`].
fn erosion(par: bool, k: &Kernel, step: u64, from: &[u64], h: &mut [u64], n: &mut [u64], carry: &mut [u64]) {
    let total = total_if_needed(k, from);
    if carry.is_empty() {
        zip_chunks(par, h, n, |c, h, n| erode_chunk(k, step, from, total, c, h, n));
        return;
    }
    let hop = k.hop;
    let f = |c: usize, ((h, n), slot): ((&mut [u64], &mut [u64]), &mut [u64])| {
        erode_chunk(k, step, from, total, c, h, n);
        let len = n.len();
        slot.copy_from_slice(&n[len - hop..]);
        n.copy_within(..len - hop, hop);
    };
    if par {
        h.par_chunks_mut(CHUNK)
            .zip(n.par_chunks_mut(CHUNK))
            .zip(carry.par_chunks_mut(hop))
            .enumerate()
            .for_each(|(c, x)| f(c, x));
    } else {
        h.chunks_mut(CHUNK).zip(n.chunks_mut(CHUNK)).zip(carry.chunks_mut(hop)).enumerate().for_each(|(c, x)| f(c, x));
    }
}

/// The grains each chunk passed on: chunk `c`'s slot fills the first `hop`
/// sites of chunk `c + 1` (the last chunk's, of chunk 0).
fn land_carry(carry: &[u64], hop: usize, n: &mut [u64]) {
    let chunks = n.len().div_ceil(CHUNK);
    for c in 0..chunks {
        let from = if c == 0 { chunks - 1 } else { c - 1 };
        n[c * CHUNK..c * CHUNK + hop].copy_from_slice(&carry[from * hop..(from + 1) * hop]);
    }
}

fn erode_chunk(k: &Kernel, step: u64, from: &[u64], total: u64, c: usize, h: &mut [u64], n: &mut [u64]) {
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
        let carry = &mut self.carry;
        let t = s.step;
        let par = self.pool.is_some();
        let mut passes = || {
            // Deposition into the scratch buffer, erosion from it back into
            // `h` (moving the grains too, for hops shorter than a chunk),
            // transport otherwise. Each pass reads only what no chunk
            // writes in the same pass.
            if k.effects.deposition {
                deposition::<D>(par, k, t, &s.h, &mut s.n, scratch);
            } else if k.effects.erosion {
                scratch.copy_from_slice(&s.h);
            }
            if k.effects.erosion {
                erosion(par, k, t, scratch, &mut s.h, &mut s.n, carry);
            } else if k.effects.deposition {
                std::mem::swap(&mut s.h, scratch);
            }
            if !carry.is_empty() {
                // Erosion moved the grains within their chunks.
                land_carry(carry, k.hop, &mut s.n);
            } else if par && k.effects.transport && k.hop != 0 {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::init::{Profile, build};
    use crate::model::bfs::{BfsParams, BinomialDeposit};
    use crate::update::Effects;

    /// Erosion that moves the grains itself (with the carry between chunks)
    /// gives the states of erosion followed by a separate transport, for
    /// hops up to and around the chunk length and lattices with a short
    /// last chunk, on 1 and 2 threads.
    #[test]
    fn fused_transport_is_the_separate_transport() {
        let p = BfsParams { window: 12, shift: 3, beta_erosion: 0.7, beta_deposition: 1.1, defect: Default::default() };
        for sites in [1usize, 5, 1024, 1025, 2047, 3000] {
            let last = sites - (sites - 1) / CHUNK * CHUNK;
            for hop in [1, 2, 7, last.saturating_sub(1), last, 1023, 1024, 1025, sites.saturating_sub(1)] {
                if hop == 0 {
                    continue;
                }
                for threads in [1, 2] {
                    let k = Kernel::new(9, sites, &p, Effects::ALL, hop as u64);
                    let pool = crate::engine::pool(threads).unwrap();
                    let mut fused = Synchronous::<BinomialDeposit>::new(k.clone(), pool.clone());
                    let mut plain = Synchronous::<BinomialDeposit>::new(k, pool);
                    let expect_fused = hop % sites != 0 && hop % sites < last.min(CHUNK);
                    assert_eq!(!fused.carry.is_empty(), expect_fused, "N {sites} hop {hop}");
                    assert_eq!(fuses_transport(&fused.k), expect_fused);
                    plain.carry.clear();
                    let mut a = build(&Profile::Uniform { lo: 2, hi: 9 }, 3, sites, 4);
                    let mut b = a.clone();
                    for _ in 0..6 {
                        fused.step(&mut a);
                        plain.step(&mut b);
                        assert_eq!(a, b, "N {sites} hop {hop} threads {threads} step {}", a.step);
                    }
                }
            }
        }
    }
}
