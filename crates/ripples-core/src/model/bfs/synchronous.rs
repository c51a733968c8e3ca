//! The synchronous (paper's) step, in place, parallel over blocks of
//! random-number chunks.
//!
//! Deposition must see the heights as they were when the step began, and
//! erosion the heights after every site's deposition, while both overwrite
//! them. Each block of chunks is walked in order; deposition runs
//! `⌈fwd/1024⌉` chunks ahead of erosion in the same sweep (one for the
//! bench's window, none for a window wholly behind its site), and each keeps
//! a delay line of the heights it still needs (see [`Reach`]):
//! - deposition reads start-of-step heights: the lattice from its chunk on
//!   (not yet written), a ring of the `back` sites before it (filled just
//!   before erosion overwrites them), and copies of the `fwd` sites past the
//!   block's end taken before the sweep (another thread may overwrite them);
//! - erosion reads post-deposition heights from a ring that deposition fills
//!   (`h + d`, never written into the lattice), which starts with the `back`
//!   sites before the block and ends with the `fwd` sites past it, computed
//!   before the sweep by the same rule and draws as their own block will.
//!
//! So every site sees the heights the paper's synchronous step gives it,
//! whatever the blocks; the lattice is read and written once per step; and
//! the buffers grow with the reach `R + 2|S|`, not with `N` (apart from the
//! transport carry, [`buffer_bytes`]). Windows over the whole lattice
//! (`R ≥ N`) need the post-deposition total before erosion starts, and
//! windows reaching over a quarter of it would need buffers larger than a
//! scratch lattice: both take one sweep per process.

use super::slide::{Lanes, slide};
use super::{Deposit, Geometry, Kernel, Slider};
use crate::lattice::State;
use crate::model::Stepper;
use crate::rng::{CHUNK, Lane, Positions};
use crate::update::Effects;
use rayon::prelude::*;
use std::marker::PhantomData;
use std::sync::Arc;

/// Most blocks a sweep is cut into (with several threads, four per thread,
/// so a disturbed core holds the sweep up by at most a quarter of its share).
const MAX_BLOCKS: usize = 64;

/// Fewest chunks per thread for a parallel sweep. Handing a step to the
/// pool's threads costs tens of microseconds, more than a small lattice's
/// sweep saves, so smaller lattices are swept by the calling thread alone
/// (docs/performance.md has the measurements).
const MIN_CHUNKS_PER_THREAD: usize = 16;

/// Where the windows of a chunk's sites lie, relative to the chunk: site
/// `i` reads the `rem` positions from `i + a` (unwrapped), so a chunk reads
/// `back` sites before its first site and `fwd` past its last. Of the two
/// readings of the window offset (`offset` and `offset − N`) the one with
/// the shorter reach is taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Reach {
    a: i64,
    back: usize,
    fwd: usize,
}

impl Reach {
    fn of(geo: &Geometry) -> Reach {
        let rem = geo.rem as i64;
        let reach = |a: i64| Reach { a, back: (-a).max(0) as usize, fwd: (a + rem - 1).max(0) as usize };
        let (down, up) = (reach(geo.offset as i64), reach(geo.offset as i64 - geo.sites as i64));
        if up.back + up.fwd < down.back + down.fwd { up } else { down }
    }

    /// Chunks deposition runs ahead of erosion: erosion of a chunk reads
    /// post-deposition heights up to `fwd` sites past it.
    fn lead(&self) -> usize {
        self.fwd.div_ceil(CHUNK)
    }

    /// Ring index of block-relative position 0 in the post-deposition ring
    /// (whole chunks, at least `back`, so each chunk is one slice of it).
    fn post_base(&self) -> usize {
        self.back.div_ceil(CHUNK) * CHUNK
    }

    /// Length of the post-deposition ring: the `back` sites erosion reads
    /// behind its chunk up to the end of deposition's chunk.
    fn post_len(&self) -> usize {
        self.post_base() + (self.lead() + 1) * CHUNK
    }
}

/// How a sweep cuts the lattice: `chunks` chunks per block (the last block
/// may be shorter). One thread, or a lattice of fewer than
/// `MIN_CHUNKS_PER_THREAD` chunks per thread, takes the whole lattice as one
/// block; several threads take up to four blocks each, fewer when the delay
/// lines' copies would exceed half the lattice.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Layout {
    reach: Reach,
    chunks: usize,
    blocks: usize,
    /// Deposition and erosion in one sweep (both on, `R < N`).
    pipelined: bool,
}

impl Layout {
    fn new(geo: &Geometry, effects: Effects, threads: usize) -> Layout {
        Layout::with_min_chunks(geo, effects, threads, MIN_CHUNKS_PER_THREAD)
    }

    /// The layout with at least `min_chunks` chunks per thread (tests take
    /// 1, to sweep small lattices in many blocks).
    fn with_min_chunks(geo: &Geometry, effects: Effects, threads: usize, min_chunks: usize) -> Layout {
        let reach = Reach::of(geo);
        let all = geo.sites.div_ceil(CHUNK);
        let want = if threads <= 1 || all < min_chunks * threads { 1 } else { (4 * threads).min(MAX_BLOCKS) };
        let copies = 2 * (reach.back + reach.fwd) + 1;
        let blocks = want.min(all).min((geo.sites / (2 * copies)).max(1));
        let chunks = all.div_ceil(blocks);
        // The pipelined sweep keeps about two copies of the reach per block:
        // for windows reaching over a quarter of the lattice, one sweep per
        // process keeps the buffers below the one-value-per-site scratch of a
        // double-buffered step.
        let narrow = 4 * (reach.back + reach.fwd) <= geo.sites;
        let pipelined = effects.deposition && effects.erosion && geo.cycles == 0 && narrow;
        Layout { reach, chunks, blocks: all.div_ceil(chunks), pipelined }
    }

    fn block_sites(&self) -> usize {
        self.chunks * CHUNK
    }
}

/// A block's delay lines and buffers (allocated once).
struct Lag<C> {
    /// Start-of-step heights of the `back` sites before deposition's chunk;
    /// block-relative position `r` (from `−back`) at `(r + back) mod back`.
    ring: Vec<C>,
    /// Start-of-step heights of the `fwd` sites past the block's end.
    ahead: Vec<C>,
    /// Post-deposition heights, position `r` at `(r + post_base) mod len`
    /// (pipelined); one chunk's start-of-pass heights (two sweeps).
    post: Vec<C>,
    /// Post-deposition heights of the `fwd` sites past the block's end
    /// (pipelined).
    post_ahead: Vec<C>,
    /// The window sums of the chunk at hand.
    sums: Vec<u64>,
    /// When erosion moves the grains itself ([`carry_hop`] > 0): each of
    /// the block's chunks' last `hop` flowing counts, which belong to the
    /// next chunk. Empty otherwise.
    carry: Vec<C>,
}

impl<C: Lanes> Lag<C> {
    /// The lengths of `ring`, `ahead`, `post`, `post_ahead`, `sums` and
    /// `carry`, in that order (what [`Lag::new`] allocates and
    /// [`buffer_bytes`] counts).
    fn lens(layout: &Layout, sites: usize, carry_hop: usize) -> [usize; 6] {
        let r = layout.reach;
        let chunk = CHUNK.min(sites);
        let (post, post_ahead) = if layout.pipelined { (r.post_len(), r.fwd) } else { (chunk, 0) };
        [r.back, r.fwd, post, post_ahead, chunk, carry_hop * layout.chunks]
    }

    fn new(layout: &Layout, sites: usize, carry_hop: usize) -> Lag<C> {
        let [ring, ahead, post, post_ahead, sums, carry] = Lag::<C>::lens(layout, sites, carry_hop);
        let cells = |l| vec![C::default(); l];
        Lag {
            ring: cells(ring),
            ahead: cells(ahead),
            post: cells(post),
            post_ahead: cells(post_ahead),
            sums: vec![0; sums],
            carry: cells(carry),
        }
    }
}

/// Bytes of the synchronous stepper's buffers for `threads` threads (the
/// most over every thread count when `None`), in `u64` cells (an upper
/// estimate for `u32` ones). They grow with the reach
/// `R + 2|S|` and the number of blocks, not with `N`, apart from the
/// transport carry (`hop` counts per chunk, when erosion moves the grains).
pub fn buffer_bytes(geo: &Geometry, effects: Effects, hop: usize, threads: Option<usize>) -> u64 {
    let bytes = |threads| {
        let l = Layout::new(geo, effects, threads);
        8 * (l.blocks * Lag::<u64>::lens(&l, geo.sites, carry_hop(geo, effects, hop)).iter().sum::<usize>()) as u64
    };
    // Rounding the chunks to whole blocks makes the carry depend on the
    // layout, so take every layout there is (one per thread count up to
    // MAX_BLOCKS / 4; more threads give the same layout).
    threads.map_or_else(|| (1..=MAX_BLOCKS / 4 + 1).map(bytes).max().unwrap_or(0), bytes)
}

pub struct Synchronous<D, C = u64> {
    k: Kernel,
    /// `None` for one block (one thread, or a small lattice): the sweeps
    /// then run inline, because handing them to a pool thread and waiting
    /// for it only adds context switches, which dominate an ensemble of
    /// small runs. The chunks and their draws are the same.
    pool: Option<Arc<rayon::ThreadPool>>,
    layout: Layout,
    lags: Vec<Lag<C>>,
    /// The hop when erosion moves the grains as it writes them ([`carry_hop`]),
    /// 0 otherwise.
    carry_hop: usize,
    _d: PhantomData<D>,
}

/// The hop when the erosion pass applies transport as it writes (`0 < hop`
/// and shorter than every chunk, so each chunk's grains land in itself or
/// in the next chunk's first `hop` sites); 0 when transport is its own step.
fn carry_hop(geo: &Geometry, effects: Effects, hop: usize) -> usize {
    let last = geo.sites - (geo.sites - 1) / CHUNK * CHUNK;
    let fused = effects.erosion && effects.transport && hop != 0 && hop < last.min(CHUNK);
    if fused { hop } else { 0 }
}

impl<D: Deposit, C: Lanes> Synchronous<D, C> {
    pub fn new(k: Kernel, pool: Arc<rayon::ThreadPool>) -> Self {
        let layout = Layout::new(&k.geo, k.effects, pool.current_num_threads());
        Synchronous::with_layout(k, pool, layout)
    }

    fn with_layout(k: Kernel, pool: Arc<rayon::ThreadPool>, layout: Layout) -> Self {
        let carry_hop = carry_hop(&k.geo, k.effects, k.hop);
        let lags = (0..layout.blocks).map(|_| Lag::new(&layout, k.geo.sites, carry_hop)).collect();
        let pool = (layout.blocks > 1).then_some(pool);
        Synchronous { k, pool, layout, lags, carry_hop, _d: PhantomData }
    }
}

/// `out[j] = h[(start + j) mod N]`.
fn copy_wrapped<C: Copy>(h: &[C], start: usize, out: &mut [C]) {
    let (mut pos, mut done) = (start % h.len(), 0);
    while done < out.len() {
        let m = (out.len() - done).min(h.len() - pos);
        out[done..done + m].copy_from_slice(&h[pos..pos + m]);
        done += m;
        pos = 0;
    }
}

/// The site `back` sites before site `start`, modulo `N`.
fn site_before(start: usize, back: usize, sites: usize) -> usize {
    (start + sites * back.div_ceil(sites) - back) % sites
}

/// `out[j]`: the post-deposition height of site `first + j (mod N)`, from
/// start-of-step `h` and `n` and the site's own draw, as its chunk's
/// deposition computes it. `R < N`.
fn post_deposition<D: Deposit, C: Lanes>(
    k: &Kernel,
    t: u64,
    h: &[C],
    n: &[C],
    first: usize,
    out: &mut [C],
    sums: &mut [u64],
) {
    let sites = h.len();
    let (mut p, mut done) = (first % sites, 0);
    while done < out.len() {
        let off = p % CHUNK;
        let m = (out.len() - done).min(CHUNK - off).min(sites - p).min(sums.len());
        Slider::at(&k.geo, h, p, 0).fill(h, &mut sums[..m]);
        let g = Positions::new(k.seed, t, (p / CHUNK) as u64, Lane::Deposition);
        for (j, (o, &sum)) in out[done..done + m].iter_mut().zip(&sums[..m]).enumerate() {
            let i = p + j;
            let hi = h[i].into();
            *o = C::of(hi + D::deposits(&k.rule, n[i].into(), hi, sum, || g.at(off + j)));
        }
        done += m;
        p = (p + m) % sites;
    }
}

/// Before a sweep, from start-of-step `h` (and `n`, pipelined): each
/// block's delay lines get the sites before and past it.
/// In parallel over the blocks when `par`: the lattice is only read, and
/// the sweep starts after every block is prepared.
fn prepare<D: Deposit, C: Lanes>(
    par: bool,
    k: &Kernel,
    t: u64,
    layout: &Layout,
    h: &[C],
    n: &[C],
    lags: &mut [Lag<C>],
) {
    let (sites, bs, r) = (h.len(), layout.block_sites(), layout.reach);
    let one = |b: usize, lag: &mut Lag<C>| {
        let (start, end) = (b * bs, ((b + 1) * bs).min(sites));
        // Position −back + j at ring index j.
        copy_wrapped(h, site_before(start, r.back, sites), &mut lag.ring);
        copy_wrapped(h, end, &mut lag.ahead);
        if layout.pipelined {
            let base = r.post_base();
            let before = &mut lag.post[base - r.back..base];
            post_deposition::<D, C>(k, t, h, n, site_before(start, r.back, sites), before, &mut lag.sums);
            post_deposition::<D, C>(k, t, h, n, end, &mut lag.post_ahead, &mut lag.sums);
        }
    };
    if par {
        lags.par_iter_mut().enumerate().for_each(|(b, lag)| one(b, lag));
    } else {
        lags.iter_mut().enumerate().for_each(|(b, lag)| one(b, lag));
    }
}

/// Heights of one moment (start of step, or after deposition) at
/// block-relative positions, held in three places: positions below `done`
/// in `ring` (position `r` at `(r + base) mod ring.len()`), the next
/// `mid.len()` in `mid`, and positions from `end` on in `ahead`.
struct View<'a, C> {
    ring: &'a [C],
    base: usize,
    done: usize,
    mid: &'a [C],
    end: usize,
    ahead: &'a [C],
}

impl<C> View<'_, C> {
    /// The longest run of consecutive positions from `r` (at most `max`)
    /// held in one place. Only positions the chunk at hand reads are asked
    /// for.
    #[inline]
    fn run(&self, r: i64, max: usize) -> &[C] {
        let s = if r < self.done as i64 {
            let cap = self.ring.len();
            let i = (r + self.base as i64) as usize % cap;
            &self.ring[i..i + max.min(cap - i).min((self.done as i64 - r) as usize)]
        } else if (r as usize) - self.done < self.mid.len() {
            let j = r as usize - self.done;
            &self.mid[j..j + max.min(self.mid.len() - j)]
        } else {
            let j = r as usize - self.end;
            &self.ahead[j..j + max.min(self.ahead.len() - j)]
        };
        debug_assert!(!s.is_empty(), "a read outside the delay line: r {r}");
        s
    }
}

/// The window sums of the chunk at block-relative `start` (as long as
/// `out`), from the heights `view` holds.
#[inline]
fn window_sums<C: Lanes>(k: &Kernel, reach: Reach, view: &View<C>, start: usize, total: u64, out: &mut [u64]) {
    let lo0 = start as i64 + reach.a;
    let mut sum = k.geo.cycles * total;
    let (mut r, mut left) = (lo0, k.geo.rem);
    while left > 0 {
        let s = view.run(r, left);
        sum += C::run_sum(s);
        r += s.len() as i64;
        left -= s.len();
    }
    out[0] = sum;
    // Window(i+1) = window(i) − {lo} + {lo + rem}, in runs that each lie
    // in one place.
    let (mut lo, mut hi, mut done) = (lo0, lo0 + k.geo.rem as i64, 1);
    while done < out.len() {
        let a = view.run(lo, out.len() - done);
        let b = view.run(hi, a.len());
        let m = b.len();
        sum = slide(sum, &a[..m], b, &mut out[done..done + m]);
        lo += m as i64;
        hi += m as i64;
        done += m;
    }
}

/// Into the ring, just before the chunk at block-relative `start` can be
/// overwritten: the last `back` of its start-of-step heights.
fn remember<C: Copy>(ring: &mut [C], start: usize, chunk: &[C]) {
    let back = ring.len();
    let keep = chunk.len().min(back);
    if keep == 0 {
        return;
    }
    let skip = chunk.len() - keep;
    let i = (start + skip + back) % back;
    let head = keep.min(back - i);
    ring[i..i + head].copy_from_slice(&chunk[skip..skip + head]);
    ring[..keep - head].copy_from_slice(&chunk[skip + head..]);
}

/// Deposition of one chunk against start-of-step heights `h` (window sums
/// `sums`): takes each site's deposits from `n` and writes `h + d` to `post`.
#[inline]
fn deposit_chunk<D: Deposit, C: Lanes>(
    k: &Kernel,
    t: u64,
    c: usize,
    sums: &[u64],
    h: &[C],
    n: &mut [C],
    post: &mut [C],
) {
    // Draws by position, taken only by sites that use them.
    let g = Positions::new(k.seed, t, c as u64, Lane::Deposition);
    D::deposit_chunk(&k.rule, &g, sums, h, n, post);
}

/// Erosion of one chunk against post-deposition heights `post`: writes the
/// final heights to `h` and adds each site's grain to `n`. With a carry
/// `slot` (of `k.hop` counts) it also moves the grains `hop` sites downwind
/// within the chunk: the chunk's last `hop` counts go to the slot, its first
/// `hop` sites are left for [`land_carry`].
#[inline]
#[allow(clippy::too_many_arguments)]
fn erode_chunk<C: Lanes>(
    k: &Kernel,
    t: u64,
    c: usize,
    sums: &[u64],
    post: &[C],
    h: &mut [C],
    n: &mut [C],
    slot: &mut [C],
) {
    let g = Positions::new(k.seed, t, c as u64, Lane::Erosion);
    let len = h.len();
    let (sums, post, n) = (&sums[..len], &post[..len], &mut n[..len]);
    for j in 0..len {
        let f: u64 = post[j].into();
        // A bare site neither reads its window nor writes its flowing
        // count; the others apply their outcome without a branch on it.
        // The height is stored once in each branch (as in deposition).
        if f != 0 {
            let e = k.rule.erodes(f, sums[j], move || g.at(j)) as u64;
            h[j] = C::of(f - e);
            n[j] = C::of(n[j].into() + e);
        } else {
            h[j] = C::default();
        }
        // An `exp` per site (about 50 instructions, ≈ 30 %), result
        // discarded: values are unchanged.
        #[cfg(feature = "planted-slowdown")]
        std::hint::black_box(libm::exp(-(std::hint::black_box(sums[j]) as f64) * 1e-9));
    }
    if !slot.is_empty() {
        let (len, hop) = (n.len(), slot.len());
        slot.copy_from_slice(&n[len - hop..]);
        n.copy_within(..len - hop, hop);
    }
}

/// `block(block index, (h, n), lag)` over the blocks, in parallel or inline.
fn blocks<C: Lanes, F>(par: bool, layout: &Layout, lags: &mut [Lag<C>], h: &mut [C], n: &mut [C], block: F)
where
    F: Fn(usize, &mut [C], &mut [C], &mut Lag<C>) + Sync,
{
    let bs = layout.block_sites();
    if par {
        h.par_chunks_mut(bs)
            .zip(n.par_chunks_mut(bs))
            .zip(lags.par_iter_mut())
            .enumerate()
            .for_each(|(b, ((h, n), lag))| block(b, h, n, lag));
    } else {
        h.chunks_mut(bs)
            .zip(n.chunks_mut(bs))
            .zip(lags.iter_mut())
            .enumerate()
            .for_each(|(b, ((h, n), lag))| block(b, h, n, lag));
    }
}

/// The view of start-of-step heights for deposition's chunk at `start`.
fn start_view<'a, C>(ring: &'a [C], ahead: &'a [C], h: &'a [C], start: usize) -> View<'a, C> {
    View { ring, base: ring.len(), done: start, mid: &h[start..], end: h.len(), ahead }
}

impl<D: Deposit, C: Lanes> Synchronous<D, C> {
    /// Deposition and erosion in one sweep per block: deposition of chunk
    /// `j` (filling the post-deposition ring), then erosion of chunk
    /// `j − lead`, whose windows reach `fwd` sites (at most `lead` chunks)
    /// past it.
    fn pipelined(&mut self, s: &mut State<C>) {
        let (k, layout, t, hop) = (&self.k, &self.layout, s.step, self.carry_hop);
        let (r, lead, base) = (layout.reach, layout.reach.lead(), layout.reach.post_base());
        prepare::<D, C>(self.pool.is_some(), k, t, layout, &s.h, &s.n, &mut self.lags);
        let block = |b: usize, h: &mut [C], n: &mut [C], lag: &mut Lag<C>| {
            let (chunks, cap) = (h.len().div_ceil(CHUNK), lag.post.len());
            let c0 = b * layout.chunks;
            for j in 0..chunks + lead {
                if j < chunks {
                    let (start, len) = (j * CHUNK, CHUNK.min(h.len() - j * CHUNK));
                    window_sums(k, r, &start_view(&lag.ring, &lag.ahead, h, start), start, 0, &mut lag.sums[..len]);
                    // Erosion overwrites this chunk before deposition is
                    // done with its heights.
                    remember(&mut lag.ring, start, &h[start..start + len]);
                    let at = (start + base) % cap;
                    let (sums, post) = (&lag.sums[..len], &mut lag.post[at..at + len]);
                    deposit_chunk::<D, C>(k, t, c0 + j, sums, &h[start..start + len], &mut n[start..start + len], post);
                }
                if j >= lead {
                    let e = j - lead;
                    let (start, len) = (e * CHUNK, CHUNK.min(h.len() - e * CHUNK));
                    let done = ((j + 1) * CHUNK).min(h.len());
                    let view = View { ring: &lag.post, base, done, mid: &[], end: h.len(), ahead: &lag.post_ahead };
                    window_sums(k, r, &view, start, 0, &mut lag.sums[..len]);
                    let at = (start + base) % cap;
                    let slot = &mut lag.carry[e * hop..(e + 1) * hop];
                    let (sums, post) = (&lag.sums[..len], &lag.post[at..at + len]);
                    erode_chunk(k, t, c0 + e, sums, post, &mut h[start..start + len], &mut n[start..start + len], slot);
                }
            }
        };
        blocks(self.pool.is_some(), layout, &mut self.lags, &mut s.h, &mut s.n, block);
    }

    /// One process as its own sweep (one effect on, `R ≥ N`, or a reach
    /// over a quarter of the lattice): each chunk's start-of-sweep heights
    /// are copied aside and the process writes the lattice.
    fn sweep(&mut self, s: &mut State<C>, erosion: bool) {
        let (k, layout, t, hop) = (&self.k, &self.layout, s.step, self.carry_hop);
        let r = layout.reach;
        // The heights' sum, only when a window wraps the whole lattice.
        let total = if k.geo.cycles > 0 { s.resting() } else { 0 };
        prepare::<D, C>(self.pool.is_some(), k, t, layout, &s.h, &s.n, &mut self.lags);
        let block = |b: usize, h: &mut [C], n: &mut [C], lag: &mut Lag<C>| {
            for (j, start) in (0..h.len()).step_by(CHUNK).enumerate() {
                let len = CHUNK.min(h.len() - start);
                window_sums(k, r, &start_view(&lag.ring, &lag.ahead, h, start), start, total, &mut lag.sums[..len]);
                remember(&mut lag.ring, start, &h[start..start + len]);
                let from = &mut lag.post[..len];
                from.copy_from_slice(&h[start..start + len]);
                let (c, sums, h, n) =
                    (b * layout.chunks + j, &lag.sums[..len], &mut h[start..start + len], &mut n[start..start + len]);
                if erosion {
                    erode_chunk(k, t, c, sums, from, h, n, &mut lag.carry[j * hop..(j + 1) * hop]);
                } else {
                    deposit_chunk::<D, C>(k, t, c, sums, from, n, h);
                }
            }
        };
        blocks(self.pool.is_some(), layout, &mut self.lags, &mut s.h, &mut s.n, block);
    }
}

/// The grains each chunk passed on: chunk `c`'s slot fills the first `hop`
/// sites of chunk `c + 1` (the last chunk's, of chunk 0).
fn land_carry<C: Lanes>(lags: &[Lag<C>], per_block: usize, hop: usize, n: &mut [C]) {
    let chunks = n.len().div_ceil(CHUNK);
    for c in 0..chunks {
        let from = if c == 0 { chunks - 1 } else { c - 1 };
        let slot = (from % per_block) * hop;
        n[c * CHUNK..c * CHUNK + hop].copy_from_slice(&lags[from / per_block].carry[slot..slot + hop]);
    }
}

impl<D: Deposit, C: Lanes> Stepper<C> for Synchronous<D, C> {
    fn step(&mut self, s: &mut State<C>) {
        let pool = self.pool.clone();
        let mut sweeps = || {
            let e = self.k.effects;
            if self.layout.pipelined {
                self.pipelined(s);
            } else {
                if e.deposition {
                    self.sweep(s, false);
                }
                if e.erosion {
                    self.sweep(s, true);
                }
            }
            if self.carry_hop > 0 {
                land_carry(&self.lags, self.layout.chunks, self.carry_hop, &mut s.n);
            } else {
                self.k.transport(&mut s.n);
            }
        };
        match &pool {
            Some(p) => p.install(sweeps),
            None => sweeps(),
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
    use crate::model::bfs::tests::direct_sum;
    use crate::model::bfs::{BfsParams, BinomialDeposit};
    use crate::update::Effects;

    /// The paper's synchronous step, literally: every window summed
    /// directly on copies of the heights.
    fn literal_step(k: &Kernel, s: &mut State, window: u64, shift: i64) {
        let (sites, t) = (s.sites(), s.step);
        let draws = |lane| {
            let mut d = vec![0; sites];
            for (c, out) in d.chunks_mut(CHUNK).enumerate() {
                crate::rng::fill(k.seed, t, c as u64, lane, out);
            }
            d
        };
        let (dep, ero) = (draws(Lane::Deposition), draws(Lane::Erosion));
        if k.effects.deposition {
            let h0 = s.h.clone();
            for i in 0..sites {
                let d = BinomialDeposit::deposits(&k.rule, s.n[i], h0[i], direct_sum(&h0, i, window, shift), || dep[i]);
                s.n[i] -= d;
                s.h[i] += d;
            }
        }
        if k.effects.erosion {
            let h1 = s.h.clone();
            for i in 0..sites {
                let e = k.rule.erodes(h1[i], direct_sum(&h1, i, window, shift), || ero[i]) as u64;
                s.h[i] -= e;
                s.n[i] += e;
            }
        }
        k.transport(&mut s.n);
        s.step += 1;
    }

    /// The in-place stepper (deposition and erosion in one sweep, or one
    /// sweep per process) gives the literal step's states, for windows
    /// reaching behind, ahead and across several blocks, windows over the
    /// whole lattice (R ≥ N) or a quarter of it, short last chunks, each
    /// effect alone, and 1 to 8 threads (up to 16 blocks).
    #[test]
    fn in_place_sweeps_are_the_literal_synchronous_step() {
        let only = |deposition, erosion| Effects { deposition, erosion, transport: true };
        for sites in [1usize, 7, 1024, 3000, 9 * 1024 + 5, 16 * 1024] {
            let windows = [(1u64, 0i64), (32, 8), (5, -2), (12, 900), (1024, 8), (300, -2500), (3, 5000)];
            // Whole-lattice windows on the smaller lattices (the literal
            // sums cost N·R).
            let whole = if sites <= 3000 { vec![(sites as u64, 3), (2 * sites as u64 + 1, -1)] } else { vec![] };
            for (window, shift) in windows.into_iter().chain(whole) {
                for effects in [Effects::ALL, only(true, false), only(false, true)] {
                    let p = BfsParams {
                        window,
                        shift,
                        beta_erosion: 0.6,
                        beta_deposition: 0.9,
                        defect: Default::default(),
                    };
                    let k = Kernel::new(3, sites, &p, effects, 1);
                    let init = build(&Profile::Uniform { lo: 0, hi: 9 }, 4, sites, 5);
                    let mut states = vec![init.clone()];
                    for _ in 0..3 {
                        let mut next = states.last().unwrap().clone();
                        literal_step(&k, &mut next, window, shift);
                        states.push(next);
                    }
                    for threads in [1, 2, 8] {
                        // One chunk per thread suffices here, so that small
                        // lattices are swept in many blocks too.
                        let layout = Layout::with_min_chunks(&k.geo, effects, threads, 1);
                        let pool = crate::threads::pool(threads).unwrap();
                        let mut st = Synchronous::<BinomialDeposit>::with_layout(k.clone(), pool, layout);
                        let r = Reach::of(&k.geo);
                        let narrow = 4 * (r.back + r.fwd) <= sites;
                        assert_eq!(st.layout.pipelined, effects == Effects::ALL && window < sites as u64 && narrow);
                        if threads == 8 && sites == 16 * 1024 && window == 32 {
                            assert_eq!(st.layout.blocks, 16, "several blocks per thread");
                        }
                        let mut a = init.clone();
                        for want in &states[1..] {
                            st.step(&mut a);
                            assert_eq!(
                                &a, want,
                                "N {sites} R {window} S {shift} threads {threads} {effects:?} step {}",
                                a.step
                            );
                        }
                    }
                }
            }
        }
    }

    /// The delay line's buffers do not grow with the lattice: the same
    /// bytes at N = 2^16 and 2^20 for a thread count (apart from the
    /// transport carry, `hop` counts per chunk), and a few KiB per block for
    /// the bench fixture's window.
    #[test]
    fn buffers_are_fixed_in_the_lattice_size() {
        let geo = |n| Geometry::new(n, 32, 8);
        let plain = Effects { transport: false, ..Effects::ALL };
        for threads in [1, 2] {
            let small = buffer_bytes(&geo(1 << 16), plain, 1, Some(threads));
            assert_eq!(small, buffer_bytes(&geo(1 << 20), plain, 1, Some(threads)), "{threads} threads");
        }
        assert_eq!(Reach::of(&geo(1 << 16)), Reach { a: -24, back: 24, fwd: 7 });
        // Rings of 24 and 3 · 1024 (deposition a chunk ahead), 7 sites past
        // the block twice, the sums; then the carry of 64 chunks.
        let one = 8 * (24 + 7 + 3 * 1024 + 7 + 1024);
        assert_eq!(buffer_bytes(&geo(1 << 16), plain, 1, Some(1)), one);
        assert_eq!(buffer_bytes(&geo(1 << 16), Effects::ALL, 1, Some(1)), one + 8 * 64);
        assert_eq!(buffer_bytes(&geo(1 << 16), plain, 1, Some(2)), 8 * one);
        // Any thread count: 64 blocks at most (2^16 has 64 chunks, so 4
        // threads at most with 16 chunks each: 16 blocks).
        assert_eq!(buffer_bytes(&geo(1 << 20), plain, 1, None), 64 * one);
        assert_eq!(buffer_bytes(&geo(1 << 16), plain, 1, None), 16 * one);
        // The count is what a stepper built on that many threads holds.
        for (window, threads, effects) in
            [(32, 1, Effects::ALL), (32, 2, Effects::ALL), (1024, 2, plain), (7, 3, Effects::ALL)]
        {
            let p = BfsParams { window, shift: 8, beta_erosion: 1.0, beta_deposition: 1.0, defect: Default::default() };
            let k = Kernel::new(1, 1 << 16, &p, effects, 1);
            let st = Synchronous::<BinomialDeposit>::new(k.clone(), crate::threads::pool(threads).unwrap());
            let held: usize = st
                .lags
                .iter()
                .map(|l| {
                    [&l.ring, &l.ahead, &l.post, &l.post_ahead, &l.sums, &l.carry]
                        .iter()
                        .map(|v| v.len())
                        .sum::<usize>()
                })
                .sum();
            assert_eq!(
                8 * held as u64,
                buffer_bytes(&k.geo, effects, 1, Some(threads)),
                "R {window}, {threads} threads"
            );
        }
        // Small lattices are one block, swept inline.
        assert_eq!(buffer_bytes(&geo(16 << 10), plain, 1, Some(2)), one);
        // Windows reaching over a quarter of the lattice take one sweep per
        // process: at most about one value per site, as a scratch lattice.
        for (window, shift) in [((1 << 16) - 1, 0), (1 << 15, 0), (1, 1 << 15), (20_000, -3)] {
            let g = Geometry::new(1 << 16, window, shift);
            let bytes = buffer_bytes(&g, Effects::ALL, 1, None);
            assert!(bytes <= 8 * ((1 << 16) + 2 * 1024 + 64), "R {window} S {shift}: {bytes} bytes");
        }
        // Every thread count's layout is within the bound (the carry depends
        // on how chunks round to blocks).
        let g = Geometry::new(664_576, 1, 0);
        let bound = buffer_bytes(&g, Effects::ALL, 1023, None);
        assert!((1..=80).all(|t| buffer_bytes(&g, Effects::ALL, 1023, Some(t)) <= bound));
    }

    /// Erosion that moves the grains itself (with the carry between chunks)
    /// gives the states of erosion followed by a separate transport, for
    /// hops up to and around the chunk length and lattices with a short
    /// last chunk, in one block and in a block per chunk on 2 threads (the
    /// carry crossing blocks).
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
                    let pool = crate::threads::pool(threads).unwrap();
                    let layout = Layout::with_min_chunks(&k.geo, k.effects, threads, 1);
                    assert_eq!(layout.blocks, if threads == 1 { 1 } else { sites.div_ceil(CHUNK) });
                    let mut fused = Synchronous::<BinomialDeposit>::with_layout(k.clone(), pool.clone(), layout);
                    let mut plain = Synchronous::<BinomialDeposit>::with_layout(k, pool, layout);
                    let expect_fused = hop % sites != 0 && hop % sites < last.min(CHUNK);
                    assert_eq!(fused.carry_hop, if expect_fused { hop % sites } else { 0 }, "N {sites} hop {hop}");
                    assert_eq!(fused.lags.iter().any(|l| !l.carry.is_empty()), expect_fused);
                    plain.carry_hop = 0;
                    plain.lags.iter_mut().for_each(|l| l.carry.clear());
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
