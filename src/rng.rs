//! Random-number layout: which generator produces which draw.
//!
//! Every random value of a run is a pure function of `(seed, step, chunk,
//! lane)` and a position inside that stream. Nothing depends on the thread
//! count, the visit order or on which sites happen to need a draw, so the
//! synchronous and sequential variants see the same numbers at each site
//! (common random numbers) and a parallel kernel is thread-independent by
//! construction. Changing anything in this file changes the values of every
//! scene: it is a value-breaking change (see CHANGELOG.md).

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
    /// The visit permutation of the `random` order (chunk 0).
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
