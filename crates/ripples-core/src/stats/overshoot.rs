//! Whether a saturating series rises above its own late level before it
//! settles: the monotone law `c + A (1 - exp(-t/τ))` cannot describe such
//! a peak, so a poor fit there says "overshoots", not "does not saturate".
//!
//! The test is across replicas (independent seeds), so correlation in time
//! within a replica does not inflate it. The observations before the late
//! window are cut into a few contiguous blocks; in each, every replica's
//! excess is its block mean less its late mean, and a one-sided Student-t
//! test asks whether the excesses' mean is above 0. The level is split
//! over the blocks (Bonferroni), so a series that approaches its plateau
//! from below is called overshooting with probability at most `alpha`
//! whatever its autocorrelation. Blocks rather than single observations:
//! a peak spans many observations, whose average is less noisy than any
//! one, and fewer tests cost less of the level.

use super::dist::student_t_quantile;
use super::{Outcome, Undetermined, mean_unchecked};

/// The most significant peak above the late level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overshoot {
    /// The block's observations (indices into the series).
    pub from: usize,
    pub to: usize,
    /// The mean excess over the replicas' late levels there.
    pub excess: f64,
    /// Its t statistic, and the critical value it exceeds.
    pub t: f64,
    pub critical: f64,
}

/// The peak of `replicas` (each a series, observation `i` at index `i`)
/// above their late level (the mean from observation `late` on), if one of
/// `blocks` contiguous blocks of the observations before `late` is above
/// it at `alpha` overall; `None` when none is. Non-finite values are left
/// out; a block where fewer than 3 replicas have a value is not tested.
/// Undetermined when no block can be tested.
pub fn overshoot<S: AsRef<[f64]>>(
    replicas: &[S],
    late: usize,
    blocks: usize,
    alpha: f64,
) -> Outcome<Option<Overshoot>> {
    if !(alpha > 0.0 && alpha < 1.0) {
        return Err(Undetermined::new(format!("alpha {alpha} is not in (0, 1)")));
    }
    let finite_mean = |xs: &[f64]| {
        let f: Vec<f64> = xs.iter().copied().filter(|v| v.is_finite()).collect();
        (!f.is_empty()).then(|| mean_unchecked(&f))
    };
    let levels: Vec<Option<f64>> =
        replicas.iter().map(|r| finite_mean(r.as_ref().get(late..).unwrap_or(&[]))).collect();
    let blocks = blocks.clamp(1, late.max(1));
    let bounds: Vec<(usize, usize)> = (0..blocks).map(|b| (b * late / blocks, (b + 1) * late / blocks)).collect();
    let excesses: Vec<Vec<f64>> = bounds
        .iter()
        .map(|&(from, to)| {
            replicas
                .iter()
                .zip(&levels)
                .filter_map(|(r, l)| Some(finite_mean(r.as_ref().get(from..to)?)? - (*l)?))
                .collect()
        })
        .collect();
    let tested = excesses.iter().filter(|d| d.len() >= 3).count();
    if tested == 0 {
        return Err(Undetermined::new("no block before the late window has 3 replicas with a value"));
    }
    let critical_of = |n: f64| student_t_quantile(1.0 - alpha / tested as f64, n - 1.0);
    let mut best: Option<Overshoot> = None;
    for (&(from, to), d) in bounds.iter().zip(&excesses).filter(|(_, d)| d.len() >= 3) {
        let n = d.len() as f64;
        let m = mean_unchecked(d);
        let var = d.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
        let se = (var / n).sqrt();
        // Identical excesses: one with no spread is certain.
        let t = if se > 0.0 {
            m / se
        } else if m > 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
        let critical = critical_of(n);
        if t > critical && best.is_none_or(|b| t > b.t) {
            best = Some(Overshoot { from, to: to - 1, excess: m, t, critical });
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{normal, seeded};
    use super::*;

    /// `replicas` series of `n` points: `shape(i)` plus normal noise of sd
    /// `sd`, each from its own seed.
    fn ensemble(replicas: u64, n: usize, sd: f64, shape: impl Fn(usize) -> f64) -> Vec<Vec<f64>> {
        (0..replicas)
            .map(|s| {
                let mut g = seeded(100 + s);
                (0..n).map(|i| shape(i) + sd * normal(&mut g)).collect()
            })
            .collect()
    }

    #[test]
    fn a_peak_above_the_plateau_is_found_where_it_is() {
        let peak =
            |i: usize| 10.0 * (1.0 - (-(i as f64) / 5.0).exp()) + 3.0 * (-((i as f64 - 20.0) / 4.0).powi(2)).exp();
        let o = overshoot(&ensemble(16, 100, 0.5, peak), 60, 10, 0.001).unwrap().expect("an overshoot");
        assert_eq!((o.from, o.to), (18, 23), "{o:?}");
        // The block's mean of the peak, about 2.3 of its height 3.
        assert!((1.8..2.8).contains(&o.excess), "{o:?}");
        assert!(o.t > o.critical);
    }

    #[test]
    fn a_monotone_approach_is_not_an_overshoot_in_any_of_200_ensembles() {
        // Noise of a fifth of the rise, 8 replicas: the Bonferroni level
        // holds under the null, so none of 200 calls at 0.001 may fire
        // (probability of a false call at most 0.2 over all 200).
        let rise = |i: usize| 10.0 * (1.0 - (-(i as f64) / 8.0).exp());
        let fired = (0..200u64)
            .filter(|&k| {
                let e: Vec<Vec<f64>> = (0..8)
                    .map(|s| {
                        let mut g = seeded(10_000 * k + s);
                        (0..80).map(|i| rise(i) + 2.0 * normal(&mut g)).collect()
                    })
                    .collect();
                overshoot(&e, 50, 10, 0.001).unwrap().is_some()
            })
            .count();
        assert_eq!(fired, 0);
    }

    #[test]
    fn values_missing_in_some_replicas_are_left_out_and_too_few_are_undetermined() {
        let mut e = ensemble(4, 30, 0.1, |i| if i == 5 { 4.0 } else { 1.0 });
        e[0][4] = f64::NAN;
        e[0][5] = f64::NAN;
        let o = overshoot(&e, 20, 10, 0.01).unwrap().expect("three replicas still show the peak");
        assert_eq!((o.from, o.to), (4, 5));
        let two = &e[..2];
        assert!(overshoot(two, 20, 10, 0.01).is_err());
        assert!(overshoot(&e, 20, 10, 0.0).is_err());
    }
}
