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

    // The values below come from an independent implementation (a short
    // Python script) of the key derivation, SplitMix64's finaliser, PCG-64
    // MCG (128-bit multiplier 0x2360ed051fc65da44385df649fccf645, XSL RR
    // output) and Lemire's method. Changing them changes every bootstrap
    // interval: a value-breaking change.

    #[test]
    fn generators_are_stable() {
        let mut g = generator(7, Purpose::Bootstrap);
        assert_eq!(
            [g.next_u64(), g.next_u64(), g.next_u64()],
            [0x5ccd73afd84bdd5d, 0x63794e248216330a, 0x1079da0ceb86bd9e]
        );
        let mut g = generator(0, Purpose::ReplicaBootstrap);
        assert_eq!([g.next_u64(), g.next_u64()], [0x6a2879fa8044bd0e, 0xf4c5d983a0ff8f1c]);
    }

    #[test]
    fn indices_are_stable() {
        let mut g = generator(1, Purpose::Bootstrap);
        let small: Vec<usize> = (0..12).map(|_| below(&mut g, 10)).collect();
        assert_eq!(small, [7, 6, 4, 3, 4, 0, 3, 0, 4, 8, 1, 4]);
    }

    #[cfg(target_pointer_width = "64")]
    #[test]
    fn indices_are_stable_when_half_the_draws_are_rejected() {
        // For n = 2^63 + 1 Lemire's method rejects about half the draws (4
        // of the 12 drawn here): the rejection path is exercised.
        let mut g = generator(1, Purpose::Bootstrap);
        let large: Vec<usize> = (0..8).map(|_| below(&mut g, (1 << 63) + 1)).collect();
        assert_eq!(
            large,
            [
                6758851715394077901,
                3834445657619780633,
                3233143111082849143,
                153367074052125759,
                3916053932421513031,
                7390805617442926830,
                1437277527405517278,
                4142152687505204414
            ]
        );
    }
}
