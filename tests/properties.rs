//! Property tests of the kernel over random small scenes: conservation,
//! bounds, determinism and thread independence.
//!
//! The default case count keeps `cargo test` quick; run more with e.g.
//! `PROPTEST_CASES=5000 cargo test --release --test tests properties::`.

use crate::common;

use common::simulate;
use proptest::prelude::*;
use ripples::lattice::State;
use ripples::metropolis::Accept;
use ripples::model::bfs::BfsParams;
use ripples::model::{KernelSpec, ModelParams};
use ripples::update::{Effects, Order, Sampler};

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64)
}

fn beta() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1e-300), Just(1e300), 0.0..8.0f64, (-10.0..10.0f64).prop_map(|e| 10f64.powf(e)),]
}

fn order() -> impl Strategy<Value = Order> {
    prop_oneof![Just(Order::Synchronous), Just(Order::Ascending), Just(Order::Descending), Just(Order::Random)]
}

fn effects() -> impl Strategy<Value = Effects> {
    (any::<bool>(), any::<bool>(), any::<bool>()).prop_map(|(d, e, t)| Effects {
        deposition: d,
        erosion: e,
        transport: t,
    })
}

/// A kernel and an initial state. Heights go up to 2^40, and one site may
/// carry up to 10^12 flowing grains (only with the binomial sampler: the
/// per-grain sampler costs one iteration per deposit, so it gets 10^6).
fn scene(max_sites: usize) -> impl Strategy<Value = (KernelSpec, State)> {
    (1..=max_sites, 1u64..=80, -300i64..300, beta(), beta(), 1u64..100, order(), any::<bool>(), effects(), any::<u64>())
        .prop_flat_map(|(sites, window, shift, be, bd, hop, order, per_grain, effects, seed)| {
            let top = prop_oneof![Just(0u64), 0u64..60, 0u64..(1 << 40)];
            let max_n = if per_grain { 1_000_000u64 } else { 1_000_000_000_000 };
            (
                Just(KernelSpec {
                    seed,
                    sites,
                    model: ModelParams::Bfs(BfsParams {
                        window,
                        shift,
                        beta_erosion: be,
                        beta_deposition: bd,
                        defect: Default::default(),
                    }),
                    order,
                    sampler: if per_grain { Sampler::PerGrain } else { Sampler::Binomial },
                    effects,
                    hop,
                    avalanche: None,
                }),
                top.prop_flat_map(move |top| proptest::collection::vec(0..=top, sites)),
                proptest::collection::vec(0u64..4, sites),
                (0..sites, 0..=max_n),
            )
        })
        .prop_map(|(k, h, mut n, (big_at, big))| {
            n[big_at] = big;
            (k, State::new(h, n))
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// Σh + Σn is exactly conserved at every step, and no count wraps: every
    /// height and flowing count stays at most the total mass (a wrapped
    /// u64 would be far larger).
    #[test]
    fn mass_is_conserved_and_no_count_wraps((k, s) in scene(40)) {
        let mass = s.mass();
        for (t, st) in simulate(&k, &s, 40, 1).iter().enumerate() {
            prop_assert_eq!(st.mass(), mass, "step {}", t);
            prop_assert!(st.h.iter().chain(&st.n).all(|&x| x <= mass), "a count exceeds the mass at step {}", t);
            prop_assert_eq!(st.step, t as u64);
        }
    }

    /// The same scene and seed give the same digest.
    #[test]
    fn same_seed_gives_the_same_digest((k, s) in scene(40)) {
        let a = simulate(&k, &s, 8, 1).pop().unwrap();
        let b = simulate(&k, &s, 8, 1).pop().unwrap();
        prop_assert_eq!(a.digest(), b.digest());
    }

    /// Only S mod N matters: S and S + N are the same run.
    #[test]
    fn shift_and_shift_plus_sites_are_the_same_run((k, s) in scene(40)) {
        let ModelParams::Bfs(p) = k.model else { panic!("a BFS kernel") };
        let mut k2 = k;
        k2.model = ModelParams::Bfs(BfsParams { shift: p.shift + k.sites as i64, ..p });
        let a = simulate(&k, &s, 8, 1).pop().unwrap();
        let b = simulate(&k2, &s, 8, 1).pop().unwrap();
        prop_assert_eq!(a, b);
    }

    /// Acceptance probabilities are in [0, 1], complementary and never NaN,
    /// including β = 0, ΔE = 0 and the extremes of β and k.
    #[test]
    fn probabilities_stay_in_the_unit_interval(k in any::<i64>(), b in beta(), r in 1u64..(1 << 24)) {
        let a = Accept::of(k, b / r as f64);
        prop_assert!((0.0..=1.0).contains(&a.p) && (0.0..=1.0).contains(&a.q), "{:?}", a);
        prop_assert!((a.p + a.q - 1.0).abs() <= 1e-15, "{:?}", a);
        if k <= 0 || b == 0.0 { prop_assert_eq!(a.p, 1.0); }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases().div_ceil(4)))]

    /// 1, 2 and 4 threads give the same digest. Lattices span several
    /// random-number chunks so that the parallel kernel really splits work.
    #[test]
    fn thread_count_does_not_change_the_digest((k, s) in scene(3 * ripples::rng::CHUNK + 100)
        .prop_filter("several chunks", |(k, _)| k.sites > ripples::rng::CHUNK)) {
        let one = simulate(&k, &s, 4, 1).pop().unwrap();
        for threads in [2, 4] {
            let other = simulate(&k, &s, 4, threads).pop().unwrap();
            prop_assert_eq!(one.digest(), other.digest(), "{} threads", threads);
        }
    }
}
