//! Comparing update-order variants of one scene with common random numbers:
//! replica `r` of every variant uses the same seed, and within a step every
//! site uses the same two draws in every order (see `rng`), so differences
//! between orders are measured on paired samples. [`models`] compares
//! model kinds on one scene.

pub mod models;

use crate::engine::RunSpec;
use crate::ensemble;
use crate::lattice::State;
use crate::observe::Quantity;
use crate::stats::{self, Summary};
use crate::update::Order;

/// The ripple statistics every comparison reports, beside the scene's own
/// quantities.
const RIPPLE_QUANTITIES: [Quantity; 3] = [Quantity::Ripples, Quantity::Sigma, Quantity::Wavelength];

/// The quantities compared: the scene's own, then those ripple statistics
/// the scene does not already observe (each once).
pub fn compared(quantities: &[Quantity]) -> Vec<Quantity> {
    let mut v: Vec<Quantity> = Vec::new();
    for &q in quantities.iter().chain(&RIPPLE_QUANTITIES) {
        if !v.contains(&q) {
            v.push(q);
        }
    }
    v
}

/// The names of [`compared`].
pub fn observables(quantities: &[Quantity]) -> Vec<String> {
    compared(quantities).iter().map(|q| q.name().to_owned()).collect()
}

fn measure(s: &State, quantities: &[Quantity]) -> Vec<f64> {
    crate::observe::measure(s, quantities).into_iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect()
}

/// One observable under one order: the statistic over the replicas that
/// determined it ([`stats::summarize`]).
pub struct Cell {
    pub mean: Summary,
    /// Against the reference order; `None` for the reference itself.
    pub versus_reference: Option<Versus>,
}

/// A paired comparison with the reference order, over the replicas where
/// both orders determined the observable.
pub struct Versus {
    /// Pairs with both values determined.
    pub n: usize,
    /// Mean of the paired differences (this order − the reference) with its
    /// 95 % t interval; the same rule as the means (zero width when every
    /// pair differs by the same amount, no interval for fewer than 2 pairs).
    pub difference: Summary,
    /// Two-sided p-value of the paired t test; `None` when it is undefined
    /// (fewer than 2 pairs, or equal differences), with `note` saying why.
    pub p_value: Option<f64>,
    /// How much variance the pairing removed, 1 − Var(a−b) / (Var a + Var b).
    pub variance_removed: Option<f64>,
    pub note: Option<String>,
}

/// Why the paired t test gives no p-value, in the table's words (the
/// statistics layer names its arguments `a` and `b`, which mean nothing
/// to a reader of the table).
fn why_no_p_value(x: &[f64], y: &[f64], d: &[f64], reason: String) -> String {
    match d.len() {
        0 => "no replica determined it under both orders".into(),
        1 => "one pair: a p-value needs at least two".into(),
        _ if x == y => "identical in every replica".into(),
        _ if stats::is_constant(d) => format!("every pair differs by the same amount ({:+})", d[0]),
        _ => reason,
    }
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
    let quantities = &compared(quantities)[..];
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
                    let mean = stats::summarize(&a, 0.95);
                    let versus_reference = (o > 0).then(|| {
                        let b = column(0, q);
                        let (x, y): (Vec<f64>, Vec<f64>) = a
                            .iter()
                            .zip(&b)
                            .filter(|(x, y)| x.is_finite() && y.is_finite())
                            .map(|(x, y)| (*x, *y))
                            .unzip();
                        let d: Vec<f64> = x.iter().zip(&y).map(|(x, y)| x - y).collect();
                        let (difference, p_value, note) = match stats::paired_difference(&x, &y, 0.95) {
                            Ok(c) => (
                                Summary {
                                    n: c.n,
                                    mean: Some(c.difference.value),
                                    lo: Some(c.difference.lo),
                                    hi: Some(c.difference.hi),
                                },
                                Some(c.p_value),
                                None,
                            ),
                            Err(u) => (stats::summarize(&d, 0.95), None, Some(why_no_p_value(&x, &y, &d, u.reason))),
                        };
                        let variance_removed = stats::variance_reduction(&x, &y).ok();
                        Versus { n: x.len(), difference, p_value, variance_removed, note }
                    });
                    Cell { mean, versus_reference }
                })
                .collect()
        })
        .collect();
    Comparison { observables: names, orders: orders.to_vec(), cells, ns_per_site_update: cost, replicas }
}

#[cfg(test)]
mod tests {
    use super::why_no_p_value;

    fn why(x: &[f64], y: &[f64]) -> String {
        let d: Vec<f64> = x.iter().zip(y).map(|(a, b)| a - b).collect();
        let reason = crate::stats::paired_difference(x, y, 0.95).expect_err("no p-value").reason;
        why_no_p_value(x, y, &d, reason)
    }

    /// The note says why in the table's terms, never in the statistics
    /// layer's argument names.
    #[test]
    fn a_missing_p_value_is_explained_in_the_tables_words() {
        assert_eq!(why(&[], &[]), "no replica determined it under both orders");
        assert_eq!(why(&[2.0], &[1.0]), "one pair: a p-value needs at least two");
        assert_eq!(why(&[3.0, 4.0], &[3.0, 4.0]), "identical in every replica");
        assert_eq!(why(&[3.0, 5.0], &[1.0, 3.0]), "every pair differs by the same amount (+2)");
        for w in [why(&[], &[]), why(&[2.0], &[1.0])] {
            assert!(!w.contains("a is") && !w.contains("a has"), "{w}");
        }
    }
}
