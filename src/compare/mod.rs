//! Comparing update-order variants of one scene with common random numbers:
//! replica `r` of every variant uses the same seed, and within a step every
//! site uses the same two draws in every order (see `rng`), so differences
//! between orders are measured on paired samples. [`models`] compares
//! model kinds on one scene.

pub mod models;

use crate::engine::RunSpec;
use crate::ensemble;
use crate::lattice::State;
use crate::observe::ripples::{Segmentation, stats as ripple_stats};
use crate::observe::{Quantity, measure_one};
use crate::stats::{self, Estimate, PairedComparison};
use crate::update::Order;

/// The observables compared: the scene's own plus the ripple statistics.
pub fn observables(quantities: &[Quantity]) -> Vec<String> {
    let mut v: Vec<String> = quantities.iter().map(|q| q.name().to_owned()).collect();
    v.extend(["ripples", "sigma", "wavelength"].map(String::from));
    v
}

fn measure(s: &State, quantities: &[Quantity]) -> Vec<f64> {
    let mut v: Vec<f64> = quantities.iter().map(|&q| measure_one(s, q).as_f64().unwrap_or(f64::NAN)).collect();
    let st = ripple_stats(&s.h, &Segmentation::default());
    v.push(st.count as f64);
    v.push(st.sigma_median.unwrap_or(f64::NAN));
    v.push(st.wavelength_count.unwrap_or(f64::NAN));
    v
}

/// One observable under one order.
pub struct Cell {
    pub mean: Result<Estimate, String>,
    /// Paired difference to the reference order, and how much variance the
    /// pairing removed (1 − Var(a−b) / (Var a + Var b)).
    pub versus_reference: Option<(Result<PairedComparison, String>, Option<f64>)>,
}

pub struct Comparison {
    pub observables: Vec<String>,
    pub orders: Vec<Order>,
    /// `cells[o][q]`.
    pub cells: Vec<Vec<Cell>>,
    /// Wall-clock seconds per step and site, per order (this machine).
    pub ns_per_site_update: Vec<f64>,
    pub replicas: usize,
}

/// Run `spec` under each order (the first is the reference) with `replicas`
/// replicas each and compare the observables at the last step.
pub fn compare(
    spec: &RunSpec,
    quantities: &[Quantity],
    orders: &[Order],
    replicas: usize,
    threads: usize,
) -> Comparison {
    let names = observables(quantities);
    let mut finals: Vec<Vec<Vec<f64>>> = Vec::new();
    let mut cost = Vec::new();
    for &o in orders {
        let mut s = spec.clone();
        s.kernel.order = o;
        let start = std::time::Instant::now();
        let reps = ensemble::run(&s, spec.kernel.seed, replicas, s.steps.max(1), threads, |st| measure(st, quantities));
        let secs = start.elapsed().as_secs_f64();
        let work = (replicas as f64) * (s.steps.max(1) as f64) * s.kernel.sites as f64;
        // Replica-parallel: at most `replicas` threads are busy.
        cost.push(secs * 1e9 * threads.clamp(1, replicas.max(1)) as f64 / work);
        finals.push(reps.iter().map(|r| r.series.last().cloned().unwrap_or_default()).collect());
    }
    let column = |o: usize, q: usize| -> Vec<f64> { finals[o].iter().map(|v| v[q]).collect() };
    let cells = (0..orders.len())
        .map(|o| {
            (0..names.len())
                .map(|q| {
                    let a = column(o, q);
                    let mean = exact_or(&stats::finite(&a), |x| stats::mean_ci(x, 0.95).map_err(|u| u.reason));
                    let versus_reference = (o > 0).then(|| {
                        let b = column(0, q);
                        let (x, y): (Vec<f64>, Vec<f64>) = a
                            .iter()
                            .zip(&b)
                            .filter(|(x, y)| x.is_finite() && y.is_finite())
                            .map(|(x, y)| (*x, *y))
                            .unzip();
                        let same = !x.is_empty() && x == y;
                        let diff = if same {
                            Err("identical in every replica".to_string())
                        } else {
                            stats::paired_difference(&x, &y, 0.95).map_err(|u| u.reason)
                        };
                        (diff, stats::variance_reduction(&x, &y).ok())
                    });
                    Cell { mean, versus_reference }
                })
                .collect()
        })
        .collect();
    Comparison { observables: names, orders: orders.to_vec(), cells, ns_per_site_update: cost, replicas }
}

/// A value shared by every replica is exact: a zero-width interval, not an
/// undetermined one.
pub(crate) fn exact_or(xs: &[f64], f: impl Fn(&[f64]) -> Result<Estimate, String>) -> Result<Estimate, String> {
    match xs.first() {
        Some(&v) if xs.iter().all(|&x| x == v) => Ok(Estimate { value: v, lo: v, hi: v, level: 0.95 }),
        _ => f(xs),
    }
}
