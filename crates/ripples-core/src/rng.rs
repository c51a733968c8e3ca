//! Random-number layout: which generator produces which draw.
//!
//! Every random value of a run is a pure function of `(seed, step, chunk,
//! lane)` and a position inside that stream. Nothing depends on the thread
//! count, the visit order or on which sites happen to need a draw, so the
//! synchronous and sequential variants see the same numbers at each site
//! (common random numbers) and a parallel kernel is thread-independent by
//! construction. Changing the layout (how streams are derived, the lanes,
//! the chunk size, which position a site's draw is taken from, the uniform
//! conversions) changes the values of every scene: it is a value-breaking
//! change (see CHANGELOG.md). How a draw is computed (in order or by
//! position) is not, as long as it is the same number.

use rand::Rng;
use rand_pcg::Pcg64Mcg;

/// Sites per random-number chunk. Fixed, never derived from the thread count.
pub const CHUNK: usize = 1024;

/// Independent streams of one (seed, step, chunk).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Lane {
    /// One draw per site: its deposition.
    Deposition = 0,
    /// One draw per site: its erosion.
    Erosion = 1,
    /// The initial condition (step and chunk 0).
    Initial = 2,
    /// The `random` order's shuffle (chunk 0): BFS shuffles its sites with
    /// grains, Nishimori–Ouchi all sites.
    Permutation = 3,
    /// Passive tracers: two draws per tracer per step.
    Tracer = 4,
    /// Nishimori–Ouchi saltation: one draw per site (rounding of `q`).
    Saltation = 5,
    /// Nishimori–Ouchi creep: one draw per bond (rounding of the flux).
    Creep = 6,
}

/// SplitMix64's finaliser: a bijection on u64 with full avalanche.
#[inline]
pub const fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// 128-bit generator state for one stream key.
#[inline]
fn state_of(key: u64) -> u128 {
    let hi = mix64(key);
    let lo = mix64(key ^ 0x9e37_79b9_7f4a_7c15);
    ((hi as u128) << 64) | lo as u128
}

/// The generator of stream `(seed, step, chunk, lane)`.
#[inline]
pub fn stream(seed: u64, step: u64, chunk: u64, lane: Lane) -> Pcg64Mcg {
    let key = mix64(mix64(mix64(mix64(seed) ^ step) ^ chunk) ^ lane as u64);
    Pcg64Mcg::new(state_of(key))
}

/// A private generator for a site whose rule needs more than its one draw
/// (large binomials, the per-grain sampler). Seeded from the draw itself so
/// the site still consumes exactly one value of its lane.
#[inline]
pub fn substream(draw: u64) -> Pcg64Mcg {
    Pcg64Mcg::new(state_of(draw ^ 0x6a09_e667_f3bc_c908))
}

/// Uniform in [0, 1) with 53 random bits.
#[inline]
pub fn unit(draw: u64) -> f64 {
    (draw >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Uniform in (0, 1] with 53 random bits (safe to take the logarithm of).
#[inline]
pub fn unit_open0(draw: u64) -> f64 {
    ((draw >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Fill `out` with the draws of one lane of one chunk, in site order.
#[inline]
pub fn fill(seed: u64, step: u64, chunk: u64, lane: Lane, out: &mut [u64]) {
    let mut g = stream(seed, step, chunk, lane);
    for x in out {
        *x = g.next_u64();
    }
}

/// PCG's XSL-RR output of a 128-bit state (what `Pcg64Mcg` returns for the
/// state it has just reached); [`Draws`] needs it for states it computes
/// itself. Checked draw for draw against the generator in the tests.
#[inline]
fn output(state: u128) -> u64 {
    let rot = (state >> 122) as u32;
    (((state >> 64) as u64) ^ state as u64).rotate_right(rot)
}

/// `Pcg64Mcg`'s multiplier (the crate keeps it private; the tests check
/// that a generator started from state 1 reaches it in one draw).
const MULTIPLIER: u128 = 0x2360_ed05_1fc6_5da4_4385_df64_9fcc_f645;

/// `M^(j+1)` for `j < CHUNK`, its low and high halves apart: a loop over
/// the sites reaches both by the site's own index (scaled by 8, where a
/// `u128` would need a pointer of its own). Built at compile time, so no
/// kernel allocates or initialises it.
struct Powers {
    lo: [u64; CHUNK],
    hi: [u64; CHUNK],
}

static POWERS: Powers = {
    let mut p = Powers { lo: [0; CHUNK], hi: [0; CHUNK] };
    let (mut m, mut j) = (MULTIPLIER, 0);
    while j < CHUNK {
        p.lo[j] = m as u64;
        p.hi[j] = (m >> 64) as u64;
        m = m.wrapping_mul(MULTIPLIER);
        j += 1;
    }
    p
};

/// Random access to the draws of one stream `(seed, step, chunk, lane)`:
/// the generator is a multiplicative LCG, so draw `j` is the output of
/// `s·M^(j+1)`, with `s` the stream's state before its first draw. A draw
/// costs one 128-bit multiply (by a power from a 16 KiB table), what
/// drawing in order costs, so a kernel can take only the draws its sites
/// use, at their positions, and skip the rest (values unchanged: every
/// site keeps its own draw).
#[derive(Clone, Copy)]
pub struct Positions {
    start: u128,
}

impl Positions {
    #[inline]
    pub fn new(seed: u64, step: u64, chunk: u64, lane: Lane) -> Positions {
        Positions { start: stream(seed, step, chunk, lane).state() }
    }

    /// Draw `j` of the stream, `j < CHUNK`.
    #[inline]
    pub fn at(&self, j: usize) -> u64 {
        debug_assert!(j < CHUNK, "draw {j} of a chunk");
        // The mask is the bounds check's cheaper equal (`CHUNK` is a power of two).
        let j = j % CHUNK;
        output(self.start.wrapping_mul((POWERS.hi[j] as u128) << 64 | POWERS.lo[j] as u128))
    }
}

/// One step's deposition and erosion draws of every site, by site: the
/// sequential orders visit sites one at a time (the random order in any
/// order) and take a draw only where a process can act. Two states per
/// chunk instead of 16 bytes per site.
pub struct Draws {
    chunks: Vec<ChunkDraws>,
}

/// A chunk's two streams.
#[derive(Clone, Copy)]
struct ChunkDraws {
    deposition: Positions,
    erosion: Positions,
}

impl Draws {
    pub fn new(sites: usize) -> Draws {
        let unset = Positions { start: 0 };
        Draws { chunks: vec![ChunkDraws { deposition: unset, erosion: unset }; sites.div_ceil(CHUNK)] }
    }

    /// Point at the draws of step `step`.
    pub fn at_step(&mut self, seed: u64, step: u64) {
        for (c, s) in self.chunks.iter_mut().enumerate() {
            let lane = |l| Positions::new(seed, step, c as u64, l);
            *s = ChunkDraws { deposition: lane(Lane::Deposition), erosion: lane(Lane::Erosion) };
        }
    }

    /// The deposition draw of site `i`.
    #[inline]
    pub fn deposition(&self, i: usize) -> u64 {
        self.chunks[i / CHUNK].deposition.at(i % CHUNK)
    }

    /// The erosion draw of site `i`.
    #[inline]
    pub fn erosion(&self, i: usize) -> u64 {
        self.chunks[i / CHUNK].erosion.at(i % CHUNK)
    }

    /// Bytes held (for memory estimates, without building it).
    pub fn bytes(sites: usize) -> u64 {
        (sites.div_ceil(CHUNK) * std::mem::size_of::<ChunkDraws>()) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_multiplier_is_the_generators() {
        let mut g = Pcg64Mcg::new(1);
        g.next_u64();
        assert_eq!(g.state(), MULTIPLIER);
    }

    /// Random access gives the streams' own draws, at every position of
    /// every chunk, including a short last chunk, and for another step.
    #[test]
    fn positional_draws_are_the_streams_draws() {
        let sites = 3 * CHUNK + 17;
        let mut d = Draws::new(sites);
        for (seed, step) in [(0u64, 0u64), (1, 1500), (u64::MAX, 7)] {
            d.at_step(seed, step);
            for c in 0..sites.div_ceil(CHUNK) {
                let len = CHUNK.min(sites - c * CHUNK);
                let (mut dep, mut ero) = (vec![0; len], vec![0; len]);
                fill(seed, step, c as u64, Lane::Deposition, &mut dep);
                fill(seed, step, c as u64, Lane::Erosion, &mut ero);
                for j in 0..len {
                    assert_eq!(
                        (d.deposition(c * CHUNK + j), d.erosion(c * CHUNK + j)),
                        (dep[j], ero[j]),
                        "seed {seed} step {step} chunk {c} site {j}"
                    );
                }
            }
        }
        assert_eq!(Draws::bytes(sites), 4 * 32);
        assert_eq!(d.chunks.len() * std::mem::size_of::<[Positions; 2]>(), 4 * 32);
    }
}
