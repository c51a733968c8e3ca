//! What accuracy costs in time (`ripples cost`): ensembles of the
//! acceptance observables at several sizes, each timed, so a CI user can
//! pick the cheapest run that resolves an effect; and the update orders'
//! cost beside the size of their effect (from [`crate::compare`]).
//!
//! Every estimate is per replica, then a t interval over replicas, so its
//! half-width falls like `1/√replicas`; longer runs change what is
//! measured (a plateau is reached, more deposits are counted), which the
//! table shows as the estimate moving. This module times the runs it does
//! (a clock, not I/O); the numbers are this machine's.

use crate::engine::RunSpec;
use crate::ensemble::{self, Replica};
use crate::lattice::State;
use crate::observe::ripples::{Segmentation, stats as ripple_stats};
use crate::stats::{self, Estimate};
use crate::tracers::TracerSpec;
use crate::update::Effects;
use crate::verify::bfs;
use std::time::Instant;

/// Seeds of the cost ensembles (replica seeds derive from these).
const SEED: u64 = 77_000;
const LEVEL: f64 = 0.95;

/// An acceptance observable, the regime it is measured in and its
/// per-replica estimator.
pub struct Observable {
    pub name: &'static str,
    pub regime: &'static str,
    /// Steps of the short and the long run.
    pub steps: [u64; 2],
    every: u64,
    spec: fn(steps: u64) -> RunSpec,
    measure: fn(&State) -> Vec<f64>,
    estimate: fn(&Replica, &RunSpec) -> Option<f64>,
}

fn sigma_and_wavelength(s: &State) -> Vec<f64> {
    let st = ripple_stats(&s.h, &Segmentation::default());
    vec![st.sigma_median.unwrap_or(f64::NAN), st.wavelength_count.unwrap_or(f64::NAN)]
}

fn hmax(s: &State) -> Vec<f64> {
    vec![crate::observe::measure_one(s, crate::observe::Quantity::HMax).as_f64().unwrap_or(f64::NAN)]
}

/// Mean of column `col` over the observations in the last third.
fn late_mean(r: &Replica, col: usize) -> Option<f64> {
    let end = *r.steps.last()?;
    let xs: Vec<f64> = r.steps.iter().zip(&r.series).filter(|(t, _)| 3 * **t >= 2 * end).map(|(_, v)| v[col]).collect();
    stats::mean(&stats::finite(&xs)).ok()
}

fn tracer_length(r: &Replica, spec: &RunSpec) -> Option<f64> {
    let hop = crate::engine::tracer_hop(&spec.kernel) as u64;
    r.tracers.as_ref()?.fit(hop, LEVEL).ok().map(|f| f.decay_length().value)
}

/// Power-law exponent of the wavelength over `t ≥ 1000` (as the
/// coarsening law fits it: before, ripples are still forming).
fn coarsening_exponent(r: &Replica, _: &RunSpec) -> Option<f64> {
    let (t, y): (Vec<f64>, Vec<f64>) = r
        .steps
        .iter()
        .zip(&r.series)
        .filter(|(t, v)| **t >= 1000 && v[1].is_finite())
        .map(|(t, v)| (*t as f64, v[1]))
        .unzip();
    stats::power_law_fit(&t, &y, LEVEL).ok().map(|f| f.exponent.value)
}

pub const OBSERVABLES: &[Observable] = &[
    Observable {
        name: "sigma_as",
        regime: "N=2048 R=32 S=8 beta=1, bed 20±2; mean median-sigma over the last third",
        steps: [1000, 3000],
        every: 100,
        spec: |steps| bfs(2048, 20, 8, 1.0, 1.0, steps),
        measure: sigma_and_wavelength,
        estimate: |r, _| late_mean(r, 0),
    },
    Observable {
        name: "h_sat",
        regime: "N=1024 R=32 S=8 beta=1, bed 15±2; mean h_max over the last third",
        steps: [1000, 3000],
        every: 50,
        spec: |steps| bfs(1024, 15, 8, 1.0, 1.0, steps),
        measure: hmax,
        estimate: |r, _| late_mean(r, 0),
    },
    Observable {
        name: "lambda",
        regime: "flat frozen bed N=512, beta_d=1, 200 tracers; fitted decay length",
        steps: [500, 2000],
        every: 500,
        spec: |steps| {
            let mut s = bfs(512, 20, 8, 1.0, 1.0, steps);
            s.profile = crate::init::Profile::Flat { height: 20, noise: 0 };
            s.kernel.effects = Effects { deposition: false, erosion: false, transport: true };
            s.tracers = Some(TracerSpec { count: 200, max_distance: 1 << 20 });
            s
        },
        measure: hmax,
        estimate: tracer_length,
    },
    Observable {
        name: "coarsening_z",
        regime: "N=4096 R=32 S=8 beta=1, bed 45±2; wavelength N/count ~ t^z over t >= 1000",
        steps: [3000, 6000],
        every: 250,
        spec: |steps| bfs(4096, 45, 8, 1.0, 1.0, steps),
        measure: sigma_and_wavelength,
        estimate: coarsening_exponent,
    },
];

/// Replica counts of the precision table.
pub const REPLICAS: [usize; 2] = [4, 16];

/// One ensemble of the precision table.
pub struct PrecisionRow {
    pub observable: &'static str,
    pub replicas: usize,
    pub steps: u64,
    pub site_updates: f64,
    /// Mean over replicas with its 95 % t interval.
    pub estimate: Result<Estimate, String>,
    pub seconds: f64,
}

/// Every observable × [`REPLICAS`] × its two run lengths, each ensemble
/// timed on `threads` threads.
pub fn precision(threads: usize, progress: &mut dyn FnMut(&PrecisionRow)) -> Vec<PrecisionRow> {
    let mut rows = Vec::new();
    for (k, o) in OBSERVABLES.iter().enumerate() {
        for &steps in &o.steps {
            for &replicas in &REPLICAS {
                let spec = (o.spec)(steps);
                let (xs, seconds) = estimates(o, &spec, SEED + k as u64, replicas, threads);
                let estimate = xs.and_then(|xs| stats::mean_ci(&xs, LEVEL).map_err(|u| u.reason));
                let row = PrecisionRow {
                    observable: o.name,
                    replicas,
                    steps,
                    site_updates: replicas as f64 * steps as f64 * spec.kernel.sites as f64,
                    estimate,
                    seconds,
                };
                progress(&row);
                rows.push(row);
            }
        }
    }
    rows
}

/// An opt-in approximation of the kernel, as a scene selects it.
pub struct Approximation {
    /// The scene value (`update.precision`).
    pub name: &'static str,
    pub sampler: crate::update::Sampler,
    pub what: &'static str,
    /// Its kernel among the benchmark cases (`crate::bench::CASES`).
    pub bench_case: &'static str,
}

pub const APPROXIMATIONS: &[Approximation] = &[Approximation {
    name: "grain16",
    sampler: crate::update::Sampler::Grain16,
    what: "sites with <= 4 flowing grains deposit grain by grain against 16-bit uniforms (P_dep rounded up to 2^-16)",
    bench_case: "synchronous/grain16",
}];

/// Replicas per variant of the fidelity table.
pub const FIDELITY_REPLICAS: usize = 16;

/// One approximation on one observable, against the exact kernel on the
/// same replica seeds (the long run of [`OBSERVABLES`]).
pub struct FidelityRow {
    pub approximation: &'static str,
    pub observable: &'static str,
    pub exact: Result<Estimate, String>,
    /// Approximate minus exact, paired by replica seed.
    pub bias: Result<Estimate, String>,
    /// Wall time of the exact ensemble over the approximate one (the faster
    /// of two runs of each).
    pub speedup: f64,
}

/// A timed ensemble's per-replica estimates (all of them, or why not), and
/// its wall time in seconds.
fn estimates(
    o: &Observable,
    spec: &RunSpec,
    seed: u64,
    replicas: usize,
    threads: usize,
) -> (Result<Vec<f64>, String>, f64) {
    let start = Instant::now();
    let reps = ensemble::run(spec, seed, replicas, o.every, threads, o.measure);
    let seconds = start.elapsed().as_secs_f64();
    let xs: Vec<f64> = reps.iter().filter_map(|r| (o.estimate)(r, spec)).collect();
    if xs.len() < reps.len() {
        return (Err(format!("{} of {} replicas undetermined", reps.len() - xs.len(), reps.len())), seconds);
    }
    (Ok(xs), seconds)
}

/// Every approximation × observable: the exact estimate, the paired bias
/// with its 95 % interval, and the wall-time speed-up, measured in one run.
pub fn fidelity(threads: usize, progress: &mut dyn FnMut(&FidelityRow)) -> Vec<FidelityRow> {
    let mut rows = Vec::new();
    for a in APPROXIMATIONS {
        for (k, o) in OBSERVABLES.iter().enumerate() {
            let exact_spec = (o.spec)(o.steps[1]);
            let mut approx_spec = exact_spec.clone();
            approx_spec.kernel.sampler = a.sampler;
            let seed = SEED + 100 + k as u64;
            // Each variant twice, alternating, keeping the faster time: one
            // ensemble's wall time on a shared machine is too noisy alone.
            let (exact, t1) = estimates(o, &exact_spec, seed, FIDELITY_REPLICAS, threads);
            let (approx, t2) = estimates(o, &approx_spec, seed, FIDELITY_REPLICAS, threads);
            let (_, t3) = estimates(o, &exact_spec, seed, FIDELITY_REPLICAS, threads);
            let (_, t4) = estimates(o, &approx_spec, seed, FIDELITY_REPLICAS, threads);
            let (t_exact, t_approx) = (t1.min(t3), t2.min(t4));
            let bias = match (&exact, &approx) {
                (Ok(e), Ok(x)) if e == x => Err("identical in every replica".into()),
                (Ok(e), Ok(x)) => stats::paired_difference(x, e, LEVEL).map(|d| d.difference).map_err(|u| u.reason),
                (Err(why), _) | (_, Err(why)) => Err(why.clone()),
            };
            let row = FidelityRow {
                approximation: a.name,
                observable: o.name,
                exact: exact.and_then(|e| stats::mean_ci(&e, LEVEL).map_err(|u| u.reason)),
                bias,
                speedup: t_exact / t_approx,
            };
            progress(&row);
            rows.push(row);
        }
    }
    rows
}
