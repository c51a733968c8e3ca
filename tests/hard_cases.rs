//! The hard-case table: extreme parameters and states, each run for 10^4
//! steps through every update order with 1 and 2 threads, asserting no
//! panic, no NaN or infinity (probabilities, observables), exact mass
//! conservation at every step, no wrapped count, and the same digest for 1
//! and 2 threads.
//!
//! Decisions recorded here (and in the README): `β = ∞` and NaN are rejected
//! by the loader; `R > N` is defined (the window wraps, counting sites with
//! multiplicity); `S` and `hop` are taken modulo `N`.

use ripples::engine::{Simulation, pool};
use ripples::lattice::State;
use ripples::metropolis::Accept;
use ripples::model::bfs::{BfsParams, acceptances};
use ripples::model::{KernelSpec, ModelParams};
use ripples::observe::{Quantity, measure};
use ripples::update::{Effects, Order, Sampler};

struct Case {
    name: &'static str,
    sites: usize,
    window: u64,
    shift: i64,
    beta_e: f64,
    beta_d: f64,
    hop: u64,
    h: fn(usize) -> u64,
    n: fn(usize) -> u64,
}

const fn case(name: &'static str, sites: usize) -> Case {
    Case { name, sites, window: 8, shift: 2, beta_e: 1.0, beta_d: 1.0, hop: 1, h: |i| 5 + (i as u64 * 7) % 5, n: |_| 1 }
}

/// Heights at the loader's mass limit for 8 sites and R = 4.
fn near_limit(_: usize) -> u64 {
    let limit = ripples::scene::mass_limit(8, 4) as u64;
    limit / 8 - 1
}

fn table() -> Vec<Case> {
    vec![
        Case { beta_e: 0.0, beta_d: 0.0, ..case("beta_zero_every_move_certain", 32) },
        Case { beta_e: 1e-300, beta_d: 1e-300, ..case("beta_1e-300", 32) },
        Case { beta_e: 1e300, beta_d: 1e300, ..case("beta_1e300", 32) },
        // R = 2, S = 0: window {i−1, i}; a staircase h_i = i + 1 has ΔE_er = 0 exactly.
        Case { window: 2, shift: 0, h: |i| i as u64 + 1, n: |_| 0, ..case("delta_e_zero_exactly", 16) },
        Case { beta_e: 1e-5, beta_d: 1e5, ..case("beta_e_ten_orders_below_beta_d", 32) },
        Case { beta_e: 1e5, beta_d: 1e-5, ..case("beta_d_ten_orders_below_beta_e", 32) },
        Case { window: 1, ..case("window_1", 32) },
        Case { window: 32, ..case("window_equals_sites", 32) },
        Case { window: 3 * 32 + 1, ..case("window_above_sites", 32) },
        Case { shift: -5, ..case("shift_negative", 32) },
        Case { shift: 32 + 3, ..case("shift_above_sites", 32) },
        Case { shift: -3 * 32 - 1, ..case("shift_below_minus_sites", 32) },
        case("one_site", 1),
        case("two_sites", 2),
        Case { hop: 32, ..case("hop_equals_sites", 32) },
        Case { hop: 3 * 32 + 2, ..case("hop_above_sites", 32) },
        Case { h: |_| 0, n: |_| 0, ..case("empty_bed", 32) },
        Case { h: |i| (i == 7) as u64, n: |_| 0, ..case("single_grain", 32) },
        Case { h: |_| 0, n: |_| 5, ..case("all_mass_flowing", 32) },
        Case { window: 4, h: near_limit, n: |_| 0, ..case("heights_at_the_mass_limit", 8) },
        Case { n: |i| if i == 3 { 1_000_000_000_000 } else { 0 }, ..case("1e12_flowing_grains_at_one_site", 32) },
    ]
}

const STEPS: u64 = 10_000;

fn kernel(c: &Case, order: Order, sampler: Sampler) -> KernelSpec {
    KernelSpec {
        seed: 77,
        sites: c.sites,
        model: ModelParams::Bfs(BfsParams {
            window: c.window,
            shift: c.shift,
            beta_erosion: c.beta_e,
            beta_deposition: c.beta_d,
            defect: Default::default(),
        }),
        order,
        sampler,
        effects: Effects::ALL,
        hop: c.hop,
        avalanche: None,
    }
}

fn finite(a: Accept) -> bool {
    a.p.is_finite() && a.q.is_finite() && (0.0..=1.0).contains(&a.p) && (0.0..=1.0).contains(&a.q)
}

fn run_case(c: &Case, order: Order, threads: usize) -> u64 {
    let h: Vec<u64> = (0..c.sites).map(c.h).collect();
    let n: Vec<u64> = (0..c.sites).map(c.n).collect();
    let init = State::new(h, n);
    let mass = init.mass();
    let k = kernel(c, order, Sampler::Binomial);
    let ModelParams::Bfs(p) = k.model else { panic!("a BFS kernel") };
    let mut sim = Simulation::from_state(init, &k, pool(threads).unwrap());
    for t in 0..STEPS {
        sim.step();
        let s = &*sim.state();
        assert_eq!(s.mass(), mass, "{} {order:?}: mass changed at step {t}", c.name);
        assert!(s.h.iter().chain(&s.n).all(|&x| x <= mass), "{} {order:?}: a count wrapped at step {t}", c.name);
        if t % 1000 == 0 || t + 1 == STEPS {
            assert!(acceptances(&p, &s.h).into_iter().all(|(d, e)| finite(d) && finite(e)), "{}: probability", c.name);
            for v in measure(s, &Quantity::ALL) {
                assert!(v.as_f64().is_none_or(f64::is_finite), "{}: observable {v:?}", c.name);
            }
        }
    }
    sim.digest()
}

#[test]
fn hard_cases_stay_exact_finite_and_thread_independent() {
    let mut rows = Vec::new();
    for c in table() {
        for order in Order::ALL {
            let one = run_case(&c, order, 1);
            let two = run_case(&c, order, 2);
            assert_eq!(one, two, "{} {order:?}: 1 and 2 threads differ", c.name);
            rows.push(format!("{:<36} {:<12} {one:016x}", c.name, order.name()));
        }
    }
    println!("{}", rows.join("\n"));
}

/// The per-grain sampler on the cases where it has work to do.
#[test]
fn hard_cases_with_the_per_grain_sampler() {
    for c in table().into_iter().filter(|c| !c.name.starts_with("1e12")) {
        let h: Vec<u64> = (0..c.sites).map(c.h).collect();
        let n: Vec<u64> = (0..c.sites).map(c.n).collect();
        let init = State::new(h, n);
        let mass = init.mass();
        let k = kernel(&c, Order::Random, Sampler::PerGrain);
        let mut sim = Simulation::from_state(init, &k, pool(1).unwrap());
        for _ in 0..2000 {
            sim.step();
        }
        assert_eq!(sim.mass(), mass, "{}", c.name);
    }
}

#[test]
fn beta_infinity_and_nan_are_rejected_at_load() {
    for bad in [".inf", "-.inf", ".nan", "-1", "1e999"] {
        let text = format!(
            "name: b\nseed: 1\nsteps: 1\nlattice: {{ sites: 4 }}\nmodel: {{ window: 1, shift: 0, beta_erosion: {bad}, beta_deposition: 1 }}\ninitial: {{ kind: flat, height: 1 }}\n"
        );
        let e = ripples::scene::load(&ripples::scene::Source::from_text("b.yaml", text), &[]).unwrap_err();
        assert!(e.to_string().contains("model.beta_erosion") && e.at == Some((5, 45)), "{bad}: {e}");
    }
}

#[test]
fn the_loader_accepts_the_mass_limit_and_rejects_one_grain_more() {
    let limit = ripples::scene::mass_limit(8, 4) as u64;
    for (height, ok) in [(limit / 8, true), (limit / 8 + 1, false)] {
        let text = format!(
            "name: m\nseed: 1\nsteps: 1\nlattice: {{ sites: 8 }}\nmodel: {{ window: 4, shift: 0, beta_erosion: 1, beta_deposition: 1 }}\ninitial: {{ kind: flat, height: {height}, noise: 0 }}\n"
        );
        let r = ripples::scene::load(&ripples::scene::Source::from_text("m.yaml", text), &[]);
        assert_eq!(r.is_ok(), ok, "height {height}: {:?}", r.err());
        if let Err(e) = r {
            assert!(e.to_string().contains(&limit.to_string()), "the message names the limit: {e}");
        }
    }
}

/// 10^8 steps on a two-site lattice with a tracer: the step counter, the
/// counts, the tracer's distances and its histogram stay exact (ascending
/// order: no thread pool in the loop).
#[test]
fn hundred_million_steps_do_not_overflow_a_counter() {
    if !crate::common::process::slow_tier("10^8 steps of one run") {
        return;
    }
    use ripples::tracers::{TracerSpec, Tracers};
    let c = case("long_run", 2);
    let init = State::new(vec![3, 4], vec![1, 0]);
    let k = kernel(&c, Order::Ascending, Sampler::Binomial);
    let tracers = Tracers::new(TracerSpec { count: 1, max_distance: 1 << 20 }, 2, 1, 77);
    let mut sim = Simulation::from_state(init, &k, pool(1).unwrap()).with_tracers(Some(tracers));
    const STEPS: u64 = 100_000_000;
    for _ in 0..STEPS {
        sim.step();
    }
    assert_eq!(sim.step_index(), STEPS);
    assert_eq!(sim.mass(), 8);
    let t = sim.tracers.unwrap();
    // The tracer starts one hop out; each step it either deposits (its trip
    // is recorded and it restarts one hop out) or travels one more site, so
    // the recorded distances plus the current trip add up to STEPS + 1.
    assert!(*t.hist.last().unwrap() == 0, "no trip reached the overflow bin");
    let recorded: u64 = t.hist.iter().enumerate().map(|(l, &c)| l as u64 * c).sum();
    assert_eq!(recorded + t.dist[0], STEPS + 1);
    assert!(t.deposited() > STEPS / 10);
}

/// Binomial(10^12, p) from the site sampler: mean and variance against
/// theory. z-scores for the mean and for the variance (normal approximation
/// of the sample variance, Var(s²) ≈ 2σ⁴/(m−1)) must be below 4.
#[test]
fn binomial_with_1e12_trials_has_the_right_mean_and_variance() {
    use rand::Rng;
    let m = 20_000;
    let n = 1_000_000_000_000u64;
    for p in [1e-11, 1e-9, 0.3, 0.5, 0.97] {
        let a = Accept { p, q: 1.0 - p };
        let mut g = ripples::rng::stream(5, 0, 0, ripples::rng::Lane::Deposition);
        let xs: Vec<f64> = (0..m).map(|_| ripples::binomial::sample(n, a, || g.next_u64()) as f64).collect();
        let mean = xs.iter().sum::<f64>() / m as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m - 1) as f64;
        let (mu, sigma2) = (n as f64 * p, n as f64 * p * (1.0 - p));
        let z_mean = (mean - mu) / (sigma2 / m as f64).sqrt();
        let z_var = (var - sigma2) / (sigma2 * (2.0 / (m - 1) as f64).sqrt());
        println!("p = {p}: mean {mean} (theory {mu}, z {z_mean:.2}), variance {var} (theory {sigma2}, z {z_var:.2})");
        assert!(z_mean.abs() < 4.0 && z_var.abs() < 4.0, "p = {p}: z_mean {z_mean}, z_var {z_var}");
    }
}

/// Fits on degenerate series — constant, two points, all undetermined —
/// return "undetermined" with a reason, never NaN or a panic.
#[test]
fn fits_on_degenerate_series_are_undetermined_with_a_reason() {
    use ripples::stats::{self, SaturationOptions};
    let t: Vec<f64> = (1..=20).map(f64::from).collect();
    let constant = vec![7.0; 20];
    let nan = vec![f64::NAN; 20];
    let series: [(&str, &[f64], &[f64]); 3] =
        [("constant", &t, &constant), ("two points", &t[..2], &constant[..2]), ("all undetermined", &t, &nan)];
    for (what, x, y) in series {
        let reasons = [
            stats::linear_fit(x, y, 0.95).map(|_| ()),
            stats::power_law_fit(x, y, 0.95).map(|_| ()),
            stats::log_fit(x, y, 0.95).map(|_| ()),
            stats::saturation_fit(x, y, &SaturationOptions::default()).map(|_| ()),
            stats::spearman(x, y, 0.95, 200, 1).map(|_| ()),
            stats::mean_ci(y, 0.95).map(|_| ()),
        ];
        for (i, r) in reasons.into_iter().enumerate() {
            match r {
                Err(u) => assert!(!u.reason.is_empty(), "{what}: fit {i} has an empty reason"),
                Ok(()) => panic!("{what}: fit {i} claims a result on degenerate data"),
            }
        }
    }
    assert!(stats::geometric_length(&[], 0.95).is_err());
}
