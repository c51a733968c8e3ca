//! Value stability, in the manner of `rand`: the first outputs of every
//! portable algorithm are pinned, so a dependency update or an innocent
//! refactor that changes values fails here, loudly, before the goldens.
//! Changing an expected value below is a value-breaking change: it needs a
//! CHANGELOG entry.

use crate::common;

use rand::Rng;
use ripples::binomial;
use ripples::metropolis::Accept;
use ripples::rng::{Lane, mix64, stream, substream};

#[test]
fn stream_derivation_is_stable() {
    let mut g = stream(42, 7, 3, Lane::Deposition);
    let got: Vec<u64> = (0..4).map(|_| g.next_u64()).collect();
    assert_eq!(got, [0x7827a2b5356eb66c, 0xe8ac95d3053a65a2, 0x9f1f90c6288b3160, 0x4870b4608c989404]);
    let mut g = stream(42, 7, 3, Lane::Erosion);
    assert_eq!([g.next_u64(), g.next_u64()], [0x26d9f57602f890ec, 0xa642552f6f272cfb]);
    let mut g = substream(0x0123_4567_89ab_cdef);
    assert_eq!([g.next_u64(), g.next_u64()], [0xe2c6a10e73bcea38, 0x77bc0cf7e77bff9e]);
    assert_eq!(mix64(1), 0x5692161d100b05e5);
}

#[test]
fn binomial_sampler_is_stable_on_both_branches() {
    let mut d = stream(1, 0, 0, Lane::Deposition);
    let small: Vec<u64> = (0..4).map(|_| binomial::sample(20, Accept { p: 0.3, q: 0.7 }, || d.next_u64())).collect();
    let large: Vec<u64> = (0..4)
        .map(|_| binomial::sample(1_000_000_000_000, Accept { p: 1e-6, q: 1.0 - 1e-6 }, || d.next_u64()))
        .collect();
    assert_eq!(small, [4, 7, 6, 6]);
    assert_eq!(large, [1000260, 999354, 1000105, 1001318]);
}

const SCENE: &str = "
name: value-stability
seed: 2024
steps: 60
lattice: { sites: 1500 }
model: { window: 16, shift: 5, beta_erosion: 0.8, beta_deposition: 1.3 }
initial: { kind: uniform, lo: 3, hi: 9, flowing: 2 }
";

/// The opt-in approximation `update.precision: grain16` is an algorithm of
/// its own: pinned like the exact kernel.
#[test]
fn the_grain16_approximation_is_stable() {
    let text = SCENE.replace("initial:", "update: { precision: grain16 }\ninitial:");
    let s = common::run(&common::from_text(&text).run, 2);
    assert_eq!(ripples::lattice::digest_hex(s.digest()), "737f70bd963ec0cb");
}

/// One short run per order (1500 sites: two random-number chunks).
#[test]
fn short_runs_are_stable_for_every_order() {
    let expected = [
        ("synchronous", "7c572063ace720ea"),
        ("ascending", "23c081723a6cadb1"),
        ("descending", "a8c3907812e787ac"),
        ("random", "aa15b3c60f4b43c3"),
    ];
    for (order, digest) in expected {
        let text = SCENE.replace("initial:", &format!("update: {{ order: {order} }}\ninitial:"));
        let s = common::run(&common::from_text(&text).run, 2);
        assert_eq!(ripples::lattice::digest_hex(s.digest()), digest, "order {order}");
    }
}

/// The random order on a bed with bare sites, where it shuffles only the
/// sites with resting or flowing grains (the run above has none bare).
#[test]
fn the_random_order_is_stable_on_a_bed_with_bare_sites() {
    let text = SCENE
        .replace(
            "initial: { kind: uniform, lo: 3, hi: 9, flowing: 2 }",
            "initial: { kind: uniform, lo: 0, hi: 2, flowing: 0 }",
        )
        .replace("initial:", "update: { order: random }\ninitial:");
    assert!(text.contains("lo: 0"));
    let s = common::run(&common::from_text(&text).run, 2);
    assert_eq!(ripples::lattice::digest_hex(s.digest()), "d60932a6bc017d26");
}
