//! The optimised kernels (sliding sums, chunked parallel passes, a Fenwick
//! tree for the random order) against a literal transcription of the rules:
//! window sums by a loop with `%` indexing, one site at a time, the same
//! draws. Any difference is a bug in the fast path.

// The reference is index loops on purpose: the literal rules, site by site.
#![allow(clippy::needless_range_loop)]

use proptest::prelude::*;
use rand::Rng;
use rand::seq::SliceRandom;
use ripples::binomial;
use ripples::engine::{Simulation, pool};
use ripples::lattice::State;
use ripples::metropolis::Accept;
use ripples::model::bfs::{BfsParams, Deposit, Geometry, PerGrainDeposit, Rule};
use ripples::model::{KernelSpec, ModelParams};
use ripples::rng::{CHUNK, Lane, stream, unit};
use ripples::update::{Effects, Order, Sampler};

fn draws(seed: u64, t: u64, n: usize, lane: Lane) -> Vec<u64> {
    (0..n.div_ceil(CHUNK))
        .flat_map(|c| {
            let mut g = stream(seed, t, c as u64, lane);
            let len = CHUNK.min(n - c * CHUNK);
            (0..len).map(move |_| g.next_u64())
        })
        .collect()
}

fn window_sum(h: &[u64], i: usize, r: u64, s: i64) -> i64 {
    let n = h.len() as i128;
    (0..r as i128).map(|k| h[(i as i128 - s as i128 - (r / 2) as i128 + k).rem_euclid(n) as usize] as i64).sum()
}

/// ΔE_dep · R and ΔE_er · R as in the paper: 2(h − h_m + ½)·R, 2(h_m − h + ½)·R.
/// The per-grain sampler is the kernel's own site function (its
/// distribution is tested separately); what is checked here is the
/// kernels' bookkeeping around it (window sums, own-window updates).
fn deposits(p: &BfsParams, rule: Option<&Rule>, h: &[u64], n: u64, i: usize, draw: u64) -> u64 {
    let r = p.window as i64;
    let sum = window_sum(h, i, p.window, p.shift);
    match rule {
        None => {
            let k = 2 * r * h[i] as i64 - 2 * sum + r;
            binomial::sample(n, Accept::of(k, p.beta_deposition / p.window as f64), || draw)
        }
        Some(rule) => PerGrainDeposit::deposits(rule, n, h[i], sum as u64, || draw),
    }
}

fn erodes(p: &BfsParams, h: &[u64], i: usize, draw: u64) -> bool {
    let r = p.window as i64;
    let k = 2 * window_sum(h, i, p.window, p.shift) - 2 * r * h[i] as i64 + r;
    h[i] > 0 && unit(draw) < Accept::of(k, p.beta_erosion / p.window as f64).p
}

fn reference_step(k: &KernelSpec, s: &mut State) {
    let ModelParams::Bfs(p) = k.model else { panic!("a BFS kernel") };
    let (n, t, e) = (k.sites, s.step, k.effects);
    let dep = draws(k.seed, t, n, Lane::Deposition);
    let ero = draws(k.seed, t, n, Lane::Erosion);
    let rule = (k.sampler == Sampler::PerGrain).then(|| Rule::new(&p, &Geometry::new(n, p.window, p.shift)));
    let rule = rule.as_ref();
    if k.order == Order::Synchronous {
        if e.deposition {
            let d: Vec<u64> = (0..n).map(|i| deposits(&p, rule, &s.h, s.n[i], i, dep[i])).collect();
            for i in 0..n {
                s.h[i] += d[i];
                s.n[i] -= d[i];
            }
        }
        if e.erosion {
            let x: Vec<bool> = (0..n).map(|i| erodes(&p, &s.h, i, ero[i])).collect();
            for i in 0..n {
                if x[i] {
                    s.h[i] -= 1;
                    s.n[i] += 1;
                }
            }
        }
    } else {
        let visit: Vec<usize> = match k.order {
            Order::Ascending => (0..n).collect(),
            Order::Descending => (0..n).rev().collect(),
            _ => {
                // The sites where a process can act, in site order, then
                // shuffled (idle sites' visits would do nothing).
                let mut perm: Vec<u32> =
                    (0..n as u32).filter(|&i| s.h[i as usize] > 0 || s.n[i as usize] > 0).collect();
                perm.shuffle(&mut stream(k.seed, t, 0, Lane::Permutation));
                perm.into_iter().map(|i| i as usize).collect()
            }
        };
        for i in visit {
            if e.deposition {
                let d = deposits(&p, rule, &s.h, s.n[i], i, dep[i]);
                s.h[i] += d;
                s.n[i] -= d;
            }
            if e.erosion && erodes(&p, &s.h, i, ero[i]) {
                s.h[i] -= 1;
                s.n[i] += 1;
            }
        }
    }
    if e.transport {
        let hop = (k.hop % n as u64) as usize;
        s.n.rotate_right(hop);
    }
    s.step += 1;
}

/// The fast kernel on `threads` threads and [`reference_step`] side by side
/// from `init`, state by state: in the `u32` cells the engine holds these
/// light beds in, and in `u64` cells.
fn agrees_with_the_literal_rules(
    k: &KernelSpec,
    init: State,
    steps: usize,
    threads: usize,
) -> Result<(), TestCaseError> {
    let narrow = Simulation::from_state(init.clone(), k, pool(threads).unwrap());
    prop_assert_eq!(narrow.cell_bytes(), 4);
    let wide = Simulation::from_state(init.clone(), k, pool(threads).unwrap()).widened();
    prop_assert_eq!(wide.cell_bytes(), 8);
    let mut fast = [narrow, wide];
    let mut slow = init;
    for _ in 0..steps {
        reference_step(k, &mut slow);
        for f in &mut fast {
            f.step();
            prop_assert_eq!(&*f.state(), &slow, "{}-byte cells", f.cell_bytes());
        }
    }
    Ok(())
}

fn order() -> impl Strategy<Value = Order> {
    prop_oneof![Just(Order::Synchronous), Just(Order::Ascending), Just(Order::Descending), Just(Order::Random)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(64)))]

    #[test]
    fn fast_kernels_match_the_literal_rules(
        sites in prop_oneof![1usize..50, 1000usize..2600],
        // Wide windows: sums across several random-number chunks or the
        // whole lattice, and the larger acceptance tables of large R.
        window in prop_oneof![1u64..8, 8u64..70, 65u64..3000],
        shift in -100i64..100,
        be in 0.0..3.0f64, bd in 0.0..3.0f64,
        hop in 1u64..5,
        order in order(),
        effects in (any::<bool>(), any::<bool>(), any::<bool>()),
        seed in any::<u64>(),
        // Beds with bare sites and no flowing grains: the sites the random
        // order leaves out of its shuffle.
        lo in prop_oneof![Just(0u64), 0u64..30],
        flowing in 0u64..3,
        per_grain in any::<bool>(),
    ) {
        let k = KernelSpec {
            seed, sites,
            model: ModelParams::Bfs(BfsParams { window, shift, beta_erosion: be, beta_deposition: bd, defect: Default::default() }),
            order, sampler: if per_grain { Sampler::PerGrain } else { Sampler::Binomial },
            effects: Effects { deposition: effects.0, erosion: effects.1, transport: effects.2 },
            hop,
            avalanche: None,
        };
        let init = ripples::init::build(&ripples::init::Profile::Uniform { lo, hi: lo + 6 }, flowing, sites, seed);
        agrees_with_the_literal_rules(&k, init, 6, 2)?;
    }

    /// The random order on beds with bare, grain-free sites and erosion on
    /// (the only beds where the sites it shuffles differ from all sites):
    /// every case exercises the selection, which the general test above
    /// draws in about one case in forty.
    #[test]
    fn the_random_order_on_bare_beds_matches_the_literal_rules(
        sites in prop_oneof![2usize..50, 1000usize..2600],
        window in prop_oneof![1u64..8, 8u64..70, 65u64..3000],
        shift in -100i64..100,
        be in 0.1..3.0f64, bd in 0.0..3.0f64,
        hop in 1u64..5,
        deposition in any::<bool>(),
        transport in any::<bool>(),
        seed in any::<u64>(),
        hi in 1u64..6,
        per_grain in any::<bool>(),
    ) {
        let k = KernelSpec {
            seed, sites,
            model: ModelParams::Bfs(BfsParams { window, shift, beta_erosion: be, beta_deposition: bd, defect: Default::default() }),
            order: Order::Random, sampler: if per_grain { Sampler::PerGrain } else { Sampler::Binomial },
            effects: Effects { deposition, erosion: true, transport },
            hop,
            avalanche: None,
        };
        let init = ripples::init::build(&ripples::init::Profile::Uniform { lo: 0, hi }, 0, sites, seed);
        agrees_with_the_literal_rules(&k, init, 6, 2)?;
    }

    /// The in-place synchronous step on lattices of several blocks (32 to
    /// 70 chunks, with a short last chunk: a parallel sweep takes 16 chunks
    /// per thread at least), windows and shifts that reach across blocks,
    /// and 1 to 8 threads (up to 16 blocks).
    #[test]
    fn the_synchronous_step_matches_the_literal_rules_across_blocks(
        sites in 32_768usize..70_000,
        window in prop_oneof![1u64..40, 40u64..200],
        shift in prop_oneof![-60i64..60, -6000i64..6000],
        threads in 1usize..=8,
        hop in prop_oneof![1u64..4, 1020u64..1030],
        effects in (any::<bool>(), any::<bool>(), any::<bool>()),
        per_grain in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let k = KernelSpec {
            seed, sites,
            model: ModelParams::Bfs(BfsParams { window, shift, beta_erosion: 0.8, beta_deposition: 1.2, defect: Default::default() }),
            order: Order::Synchronous,
            sampler: if per_grain { Sampler::PerGrain } else { Sampler::Binomial },
            effects: Effects { deposition: effects.0, erosion: effects.1, transport: effects.2 },
            hop,
            avalanche: None,
        };
        let init = ripples::init::build(&ripples::init::Profile::Uniform { lo: 0, hi: 12 }, 2, sites, seed);
        agrees_with_the_literal_rules(&k, init, 3, threads)?;
    }
}
