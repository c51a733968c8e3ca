//! Seeded generators and uniform indices for resampling.
//!
//! A generator is a pure function of `(seed, purpose)`, and indices are drawn
//! from its 64-bit outputs with Lemire's unbiased multiply-and-reject, which
//! uses only integer arithmetic: the same seed gives the same resamples on
//! every platform and pointer width.

use crate::rng::mix64;
use rand::Rng;
use rand_pcg::Pcg64Mcg;

/// Which statistic a generator serves, so one seed given to two different
/// statistics does not replay the same index sequence in both.
#[derive(Clone, Copy, Debug)]
#[repr(u64)]
pub(crate) enum Purpose {
    Bootstrap = 1,
    Spearman = 2,
    ResidualBootstrap = 3,
    ReplicaBootstrap = 4,
}

/// The generator of `(seed, purpose)`.
pub(crate) fn generator(seed: u64, purpose: Purpose) -> Pcg64Mcg {
    // "STATS" in the top bytes keeps these keys apart from the run streams.
    let key = mix64(mix64(seed ^ 0x5354_4154_5300_0000) ^ purpose as u64);
    let hi = mix64(key);
    let lo = mix64(key ^ 0x9e37_79b9_7f4a_7c15);
    Pcg64Mcg::new(((hi as u128) << 64) | lo as u128)
}

/// A uniform index in `0..n`, `n >= 1`.
pub(crate) fn below(g: &mut Pcg64Mcg, n: usize) -> usize {
    let n = n as u64;
    let mut m = g.next_u64() as u128 * n as u128;
    if (m as u64) < n {
        let threshold = n.wrapping_neg() % n;
        while (m as u64) < threshold {
            m = g.next_u64() as u128 * n as u128;
        }
    }
    (m >> 64) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_are_uniform_and_reproducible() {
        let mut g = generator(7, Purpose::Bootstrap);
        let mut counts = [0u32; 5];
        for _ in 0..50_000 {
            counts[below(&mut g, 5)] += 1;
        }
        for c in counts {
            assert!((9_500..10_500).contains(&c), "{counts:?}");
        }
        let a: Vec<usize> = {
            let mut g = generator(7, Purpose::Spearman);
            (0..20).map(|_| below(&mut g, 1000)).collect()
        };
        let b: Vec<usize> = {
            let mut g = generator(7, Purpose::Spearman);
            (0..20).map(|_| below(&mut g, 1000)).collect()
        };
        let c: Vec<usize> = {
            let mut g = generator(7, Purpose::Bootstrap);
            (0..20).map(|_| below(&mut g, 1000)).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(below(&mut g, 1), 0);
    }
}
