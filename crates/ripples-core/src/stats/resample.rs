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

    #[test]
    fn generators_of_seeds_with_the_key_tags_bits_are_stable() {
        // The seed is xored with the "STATS" tag: seeds that share bits with
        // the tag (the small seeds above share none) would give other streams
        // if the two were combined any other way. Same independent script.
        let mut g = generator(u64::MAX, Purpose::Bootstrap);
        assert_eq!([g.next_u64(), g.next_u64()], [0x5c3d69c935304d1c, 0x25d205b20c4d226b]);
        let mut g = generator(0x5354_4154_5300_0000, Purpose::Bootstrap);
        assert_eq!([g.next_u64(), g.next_u64()], [0x37ac7b366b1aa03d, 0x061098994e4e3636]);
    }

    /// The inverse of an odd `a` modulo 2^128 (Newton: each step doubles the
    /// correct low bits, from 3 for `x = a`).
    fn inverse(a: u128) -> u128 {
        (0..7).fold(a, |x, _| x.wrapping_mul(2u128.wrapping_sub(a.wrapping_mul(x))))
    }

    #[test]
    fn a_draw_exactly_at_the_rejection_threshold_is_accepted() {
        // Lemire's method rejects a draw x when x·n mod 2^64 is below
        // 2^64 mod n; a draw equal to it is accepted. Build the generator
        // whose next output is that draw: PCG-64 MCG multiplies its state by
        // the multiplier, then outputs the xor of the state's halves rotated
        // by its top 6 bits (0 here).
        const MULTIPLIER: u128 = 0x2360_ed05_1fc6_5da4_4385_df64_9fcc_f645;
        // Odd n, which have an inverse modulo 2^64.
        for n in [3u64, 7, 1001, 123_456_789] {
            let threshold = n.wrapping_neg() % n;
            let x = (threshold as u128).wrapping_mul(inverse(n as u128)) as u64;
            assert_eq!(x.wrapping_mul(n), threshold);
            // A state after the step with an odd low half, as `new` keeps
            // the lowest bit set.
            let high = if x & 1 == 1 { 2 } else { 1 };
            let after = (high << 64) | (x ^ high as u64) as u128;
            let mut g = Pcg64Mcg::new(after.wrapping_mul(inverse(MULTIPLIER)));
            let mut fresh = g.clone();
            assert_eq!(fresh.next_u64(), x, "n = {n}");
            assert_eq!(below(&mut g, n as usize), ((x as u128 * n as u128) >> 64) as usize, "n = {n}");
            assert_eq!(g.next_u64(), fresh.next_u64(), "n = {n}: one draw, none rejected");
        }
    }
}
