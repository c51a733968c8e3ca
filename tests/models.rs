//! Property tests of the Nishimori–Ouchi and SCA-style models, and of the
//! avalanche effect on BFS: exact mass conservation, heights that never
//! wrap, the slope bound after every step, determinism and thread
//! independence, over random small scenes.
//!
//! Run more cases with e.g. `PROPTEST_CASES=5000 cargo test --release --test tests models::`.

use crate::common;

use common::simulate;
use proptest::prelude::*;
use ripples::lattice::State;
use ripples::model::avalanche::{steepest, steepest_lee};
use ripples::model::bfs::BfsParams;
use ripples::model::{Avalanche, KernelSpec, ModelParams, NoParams};
use ripples::update::{Effects, Order, Sampler};

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64)
}

fn order() -> impl Strategy<Value = Order> {
    prop_oneof![Just(Order::Synchronous), Just(Order::Ascending), Just(Order::Descending), Just(Order::Random)]
}

fn avalanche() -> impl Strategy<Value = Avalanche> {
    (1u64..6, any::<bool>()).prop_map(|(slope, lee_only)| Avalanche { slope, lee_only })
}

/// NO or SCA parameters, including q below 1 and above the heights, jumps
/// longer than the lattice, D at both ends of [0, 1].
fn no_params() -> impl Strategy<Value = NoParams> {
    (
        prop_oneof![Just(1.0), 0.01..5.0f64, Just(1e6)],
        prop_oneof![Just(0.0), 0.0..50.0f64, Just(1e9)],
        prop_oneof![Just(0.0), 0.0..4.0f64],
        prop_oneof![Just(0.0), Just(1.0), 0.0..1.0f64],
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(q, l0, b, d, saltation, creep)| NoParams { q, l0, b, d, saltation, creep })
}

/// A kernel of any of the three models (BFS always with avalanches) and an
/// initial state with heights up to `top` (or 10).
///
/// Heights are bounded because relaxing a rough bed costs about
/// `N²·log(h/T)` bond checks on the first step (avalanches spread the
/// excess diffusively); 2^40 on 40 sites is cheap, not on 3000.
fn scene(max_sites: usize, top: u64) -> impl Strategy<Value = (KernelSpec, State)> {
    let model = prop_oneof![
        no_params().prop_map(ModelParams::NishimoriOuchi),
        no_params().prop_map(ModelParams::Sca),
        (1u64..40, -50i64..50).prop_map(|(window, shift)| ModelParams::Bfs(BfsParams {
            window,
            shift,
            beta_erosion: 1.0,
            beta_deposition: 1.0,
            defect: Default::default()
        })),
    ];
    (1..=max_sites, model, order(), avalanche(), any::<bool>(), any::<u64>(), prop_oneof![Just(10u64), Just(top)])
        .prop_flat_map(|(sites, model, order, aval, no_aval, seed, top)| {
            let bfs = matches!(model, ModelParams::Bfs(_));
            // SCA and BFS-with-avalanches relax; NO may or may not.
            let avalanche = match model {
                ModelParams::NishimoriOuchi(_) if no_aval => None,
                _ => Some(aval),
            };
            let k = KernelSpec {
                seed,
                sites,
                model,
                order,
                sampler: Sampler::Binomial,
                effects: if bfs {
                    Effects::ALL
                } else {
                    Effects { deposition: false, erosion: false, transport: false }
                },
                hop: 1,
                avalanche,
            };
            let flowing = if bfs { 0u64..4 } else { 0u64..1 };
            (Just(k), proptest::collection::vec(0..=top, sites), proptest::collection::vec(flowing, sites))
        })
        .prop_map(|(k, h, n)| (k, State::new(h, n)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// Σh + Σn is exactly conserved and no height wraps (a wrapped u64 would
    /// exceed the mass); NO and SCA never create flowing grains.
    #[test]
    fn mass_is_conserved_and_no_height_wraps((k, s) in scene(40, 1 << 40)) {
        let mass = s.mass();
        for (t, st) in simulate(&k, &s, 30, 1).iter().enumerate() {
            prop_assert_eq!(st.mass(), mass, "step {}", t);
            prop_assert!(st.h.iter().chain(&st.n).all(|&x| x <= mass), "a count exceeds the mass at step {}", t);
            if !matches!(k.model, ModelParams::Bfs(_)) {
                prop_assert_eq!(st.flowing(), 0);
            }
        }
    }

    /// After every step with avalanches, no slope exceeds the threshold
    /// (lee faces only, when only they topple).
    #[test]
    fn no_slope_exceeds_the_avalanche_threshold((k, s) in scene(40, 1 << 40).prop_filter("avalanches", |(k, _)| k.avalanche.is_some())) {
        let a = k.avalanche.unwrap();
        for (t, st) in simulate(&k, &s, 30, 1).iter().enumerate().skip(1) {
            let worst = if a.lee_only { steepest_lee(&st.h) } else { steepest(&st.h) };
            prop_assert!(worst <= a.slope, "step {}: slope {} > {}", t, worst, a.slope);
        }
    }

    /// The same scene and seed give the same states.
    #[test]
    fn same_seed_gives_the_same_run((k, s) in scene(40, 1 << 40)) {
        prop_assert_eq!(simulate(&k, &s, 8, 1), simulate(&k, &s, 8, 1));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases().div_ceil(4)))]

    /// 1, 2 and 4 threads give the same digest, on lattices of several
    /// random-number chunks.
    #[test]
    fn thread_count_does_not_change_the_digest((k, s) in scene(3 * ripples::rng::CHUNK + 100, 200)
        .prop_filter("several chunks", |(k, _)| k.sites > ripples::rng::CHUNK)) {
        let one = simulate(&k, &s, 4, 1).pop().unwrap();
        for threads in [2, 4] {
            prop_assert_eq!(one.digest(), simulate(&k, &s, 4, threads).pop().unwrap().digest(), "{} threads", threads);
        }
    }
}
