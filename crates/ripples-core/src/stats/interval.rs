//! Confidence intervals for a location: Student-t and percentile bootstrap.

use super::resample::{Purpose, below, generator};
use super::{
    Estimate, Outcome, Undetermined, check_level, check_sample, dist, is_constant, mean_unchecked, percentile_estimate,
    variance_unchecked,
};

/// The largest fraction of bootstrap resamples on which the statistic may
/// be undefined (non-finite, or a refit that fails). Those resamples are
/// left out; above this fraction the interval is Undetermined, because
/// leaving out more would bias it.
pub const MAX_FAILED_FRACTION: f64 = 0.05;

/// The mean of `xs` with its Student-t confidence interval at `level`:
/// `x̄ ± t_{n-1, (1+level)/2} · s/√n`.
///
/// Assumes independent, identically distributed values (replicas) whose
/// mean is close to normal (exact for normal data, asymptotically valid
/// otherwise). Undetermined for fewer than 2 values, a non-finite value, or
/// a constant sample (zero variance: no interval can be given).
pub fn mean_ci(xs: &[f64], level: f64) -> Outcome<Estimate> {
    check_level(level)?;
    check_sample("xs", xs, 2)?;
    if is_constant(xs) {
        return Err(Undetermined::new(format!(
            "all {} values equal {}: zero variance, the t interval is degenerate",
            xs.len(),
            xs[0]
        )));
    }
    let n = xs.len() as f64;
    let m = mean_unchecked(xs);
    let se = (variance_unchecked(xs, m) / n).sqrt();
    Estimate::symmetric(m, dist::student_t_critical(level, n - 1.0) * se, level)
}

/// The smallest number of resamples accepted at `level`: each tail of the
/// percentile interval must hold at least one resample,
/// `⌈2 / (1 - level)⌉` (40 at 95 %).
pub fn min_resamples(level: f64) -> usize {
    (2.0 / (1.0 - level)).ceil() as usize
}

/// `statistic(xs)` with a percentile-bootstrap confidence interval at
/// `level`: the `(1-level)/2` and `(1+level)/2` quantiles (type 7) of the
/// statistic over `resamples` resamples of `xs` drawn with replacement.
///
/// Assumes the values are independent replicas (never resample a time
/// series this way). Reproducible: the resamples are a pure function of
/// `seed`. Resamples on which `statistic` is not finite are left out, up to
/// [`MAX_FAILED_FRACTION`]. The point estimate may lie outside the interval
/// for a skewed statistic. Undetermined for fewer than 2 values, a
/// non-finite value, a constant sample, fewer than [`min_resamples`]
/// resamples, or a non-finite `statistic(xs)`.
pub fn bootstrap_ci(
    xs: &[f64],
    statistic: impl Fn(&[f64]) -> f64,
    resamples: usize,
    level: f64,
    seed: u64,
) -> Outcome<Estimate> {
    check_level(level)?;
    check_sample("xs", xs, 2)?;
    check_resamples(resamples, level)?;
    if is_constant(xs) {
        return Err(Undetermined::new(format!(
            "all {} values equal {}: resampling cannot vary the statistic",
            xs.len(),
            xs[0]
        )));
    }
    let value = statistic(xs);
    if !value.is_finite() {
        return Err(Undetermined::new(format!("the statistic of the full sample is {value}")));
    }
    let mut g = generator(seed, Purpose::Bootstrap);
    let mut buf = vec![0.0; xs.len()];
    let mut values = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        for slot in buf.iter_mut() {
            *slot = xs[below(&mut g, xs.len())];
        }
        let s = statistic(&buf);
        if s.is_finite() {
            values.push(s);
        }
    }
    check_failures(resamples, resamples - values.len(), "the statistic was not finite")?;
    Ok(percentile_estimate(value, &mut values, level))
}

pub(crate) fn check_resamples(resamples: usize, level: f64) -> Outcome<()> {
    let min = min_resamples(level);
    if resamples < min {
        return Err(Undetermined::new(format!(
            "{resamples} resamples are too few for a {}% percentile interval (at least {min})",
            level * 100.0
        )));
    }
    Ok(())
}

pub(crate) fn check_failures(resamples: usize, failed: usize, what: &str) -> Outcome<()> {
    if failed as f64 > MAX_FAILED_FRACTION * resamples as f64 {
        return Err(Undetermined::new(format!(
            "in {failed} of {resamples} resamples {what} (more than {}% allowed)",
            MAX_FAILED_FRACTION * 100.0
        )));
    }
    Ok(())
}

/// The median of `xs` (type 7, as [`super::quantile`]) with the
/// distribution-free order-statistic interval `[x_(k), x_(n+1-k)]`, `k` the
/// largest rank with `2·P(B < k) ≤ 1 − level` for `B ~ Binomial(n, ½)`.
///
/// Assumes independent values with a common continuous distribution and
/// nothing about its shape (timings on a shared machine: skewed, with a
/// long tail of disturbed samples). The interval covers the median with
/// probability `1 − 2·P(B < k) ≥ level`, conservative because `k` is an
/// integer (96.5 % for 15 values at 95 %). Values that drift together
/// (timings on a machine whose load changes) make that coverage nominal.
/// The rank costs O(log n) incomplete-beta evaluations, then one sort.
/// Undetermined for a non-finite value or
/// too few values for any interval at `level` (6 at 95 %: with fewer, even
/// `[min, max]` covers less).
pub fn median_ci(xs: &[f64], level: f64) -> Outcome<Estimate> {
    check_level(level)?;
    check_sample("xs", xs, 1)?;
    let Some(k) = median_rank(xs.len(), level) else {
        return Err(Undetermined::new(format!(
            "{} value(s) cannot give a {}% interval for the median: even [min, max] covers less",
            xs.len(),
            level * 100.0
        )));
    };
    let mut sorted = xs.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    Ok(Estimate { value: super::quantile_sorted(&sorted, 0.5), lo: sorted[k - 1], hi: sorted[n - k], level })
}

/// The rank `k ≥ 1` of [`median_ci`]'s lower end for `n` values, if any:
/// the largest `k ≤ n/2` with `2·P(B < k) ≤ 1 − level`, found by bisection
/// (`P(B < k) = P(B ≤ k − 1) = I_½(n − k + 1, k)` grows with `k`). The
/// relative slack keeps an exact boundary (n = 6 at level 1 − 2^-5) on the
/// side the rule puts it, whatever the rounding of the incomplete beta.
fn median_rank(n: usize, level: f64) -> Option<usize> {
    let holds = |k: usize| 2.0 * dist::beta_inc((n - k + 1) as f64, k as f64, 0.5) <= (1.0 - level) * (1.0 + 1e-12);
    if n < 2 || !holds(1) {
        return None;
    }
    let (mut lo, mut hi) = (1, n / 2);
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        if holds(mid) { lo = mid } else { hi = mid - 1 }
    }
    Some(lo)
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{assert_undetermined, normals, seeded};
    use super::super::{mean, quantile};
    use super::*;
    use rand::Rng;

    fn median(xs: &[f64]) -> f64 {
        quantile(xs, 0.5).unwrap()
    }

    #[test]
    fn median_ci_ranks_are_the_binomial_ones() {
        // n = 15 at 95 %: 2·P(B ≤ 3) = 2·576/32768 = 0.035 ≤ 0.05 (coverage
        // 96.5 %), 2·P(B ≤ 4) = 0.118 is too much, so [x_(4), x_(12)].
        assert_eq!(median_rank(15, 0.95), Some(4));
        // n = 6: 2·2^-6 = 0.031 ≤ 0.05, so [min, max]; n = 5: 0.0625 > 0.05.
        assert_eq!(median_rank(6, 0.95), Some(1));
        assert_eq!(median_rank(5, 0.95), None);
        // The exact boundary 2·P(B < 1) = 2^-5 for n = 6 belongs to the rule.
        assert_eq!(median_rank(6, 1.0 - 1.0 / 32.0), Some(1));
        // n = 2 at 50 %: 2·P(B < 1) = 2·1/4 = 1/2 ≤ 1/2, so [min, max]; one
        // value gives no interval at any level.
        assert_eq!(median_rank(2, 0.5), Some(1));
        assert_eq!(median_rank(1, 0.01), None);
        // An even count: the median is the mean of the two middle values.
        let e = median_ci(&[4.0, 1.0, 3.0, 2.0, 6.0, 5.0], 0.95).unwrap();
        assert_eq!((e.value, e.lo, e.hi), (3.5, 1.0, 6.0));
        let xs: Vec<f64> = (1..=15).rev().map(f64::from).collect();
        let e = median_ci(&xs, 0.95).unwrap();
        assert_eq!((e.value, e.lo, e.hi), (8.0, 4.0, 12.0));
        assert_undetermined(median_ci(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.95), "cannot give");
        assert_undetermined(median_ci(&[1.0, f64::NAN, 3.0, 4.0, 5.0, 6.0], 0.95), "finite");
    }

    /// Calibration (seed 61): over 4000 samples of 15 values from a skewed
    /// distribution (the exponential, median ln 2), the interval must cover
    /// the median in 96.48 % ± 0.87 % (3 standard errors) of them, as the
    /// binomial says: it covers 96.53 %. An interval one rank narrower on
    /// each side (the planted defect; 88.15 % by the binomial) covers
    /// 88.8 % and fails the same check.
    #[test]
    fn median_ci_covers_as_stated_and_a_narrower_interval_does_not() {
        let mut g = seeded(61);
        let (reps, n) = (4000, 15);
        let (mut hit, mut hit_narrow) = (0, 0);
        for _ in 0..reps {
            let xs: Vec<f64> = (0..n).map(|_| -libm::log(crate::rng::unit_open0(g.next_u64()))).collect();
            let e = median_ci(&xs, 0.95).unwrap();
            hit += e.contains(core::f64::consts::LN_2) as usize;
            let mut s = xs.clone();
            s.sort_by(f64::total_cmp);
            hit_narrow += (s[4] <= core::f64::consts::LN_2 && core::f64::consts::LN_2 <= s[n - 5]) as usize;
        }
        let covered = |hits: usize, p: f64| {
            let se = (p * (1.0 - p) / reps as f64).sqrt();
            (hits as f64 / reps as f64 - p).abs() <= 3.0 * se
        };
        let stated = 1.0 - 2.0 * 576.0 / 32768.0;
        assert!(covered(hit, stated), "coverage {} against {stated}", hit as f64 / reps as f64);
        assert!(!covered(hit_narrow, stated), "the narrower interval covered {}", hit_narrow as f64 / reps as f64);
    }

    #[test]
    fn mean_ci_known_values() {
        let e = mean_ci(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.95).unwrap();
        // s² = 2.5, se = √0.5, t_{4,0.975} = 2.7764451051977987.
        let half = 2.7764451051977987 * 0.5f64.sqrt();
        assert_eq!(e.value, 3.0);
        assert!((e.half_width() - half).abs() < 1e-12, "{e}");
        assert!((e.lo - (3.0 - half)).abs() < 1e-12 && (e.hi - (3.0 + half)).abs() < 1e-12);
        assert_eq!(e.level, 0.95);
        let e90 = mean_ci(&[1.0, 2.0, 3.0, 4.0, 5.0], 0.9).unwrap();
        assert!(e90.half_width() < e.half_width());
    }

    #[test]
    fn mean_ci_covers_truth_over_200_datasets() {
        let mut g = seeded(11);
        let mut covered = 0;
        let mut width = 0.0;
        for _ in 0..200 {
            let xs = normals(&mut g, 10, 4.0, 2.0);
            let e = mean_ci(&xs, 0.95).unwrap();
            covered += e.contains(4.0) as usize;
            width += e.hi - e.lo;
        }
        let rate = covered as f64 / 200.0;
        assert!((0.90..=0.99).contains(&rate), "coverage {rate}");
        // Expected width 2 · t_{9} · E[s]/√10 ≈ 2 · 2.262 · 1.945 / 3.162 ≈ 2.78.
        let w = width / 200.0;
        assert!((2.5..3.1).contains(&w), "mean width {w}");
    }

    #[test]
    fn mean_ci_degenerate_inputs() {
        assert_undetermined(mean_ci(&[], 0.95), "empty");
        assert_undetermined(mean_ci(&[1.0], 0.95), "at least 2");
        assert_undetermined(mean_ci(&[0.1, 0.1, 0.1], 0.95), "zero variance");
        assert_undetermined(mean_ci(&[1.0, f64::NAN, 2.0], 0.95), "non-finite");
        assert_undetermined(mean_ci(&[f64::NAN, f64::NAN], 0.95), "non-finite");
        assert_undetermined(mean_ci(&[1.0, 2.0], 1.0), "level");
        assert_undetermined(mean_ci(&[1.0, 2.0], f64::NAN), "level");
        assert_undetermined(mean_ci(&[1.7e308, 1.7e308, 1.0], 0.95), "overflow");
    }

    #[test]
    fn bootstrap_median_and_mean() {
        let mut g = seeded(12);
        let xs = normals(&mut g, 200, 5.0, 1.0);
        let e = bootstrap_ci(&xs, median, 1000, 0.95, 3).unwrap();
        assert_eq!(e.value, median(&xs));
        assert!(e.contains(5.0), "{e}");
        // The median's standard error is ≈ 1.2533/√200 = 0.089: half width ≈ 0.17.
        assert!((0.11..0.25).contains(&e.half_width()), "{e}");
        // For the mean the bootstrap agrees with the t interval.
        let b = bootstrap_ci(&xs, |s| mean(s).unwrap(), 2000, 0.95, 4).unwrap();
        let t = mean_ci(&xs, 0.95).unwrap();
        assert!((b.half_width() / t.half_width() - 1.0).abs() < 0.1, "{b} vs {t}");
        assert!((b.lo - t.lo).abs() < 0.03 && (b.hi - t.hi).abs() < 0.03, "{b} vs {t}");
    }

    #[test]
    fn bootstrap_is_reproducible_per_seed() {
        let xs: Vec<f64> = (0..30).map(|i| ((i * 37) % 11) as f64).collect();
        let a = bootstrap_ci(&xs, median, 200, 0.9, 99).unwrap();
        let b = bootstrap_ci(&xs, median, 200, 0.9, 99).unwrap();
        assert_eq!(a.lo.to_bits(), b.lo.to_bits());
        assert_eq!(a.hi.to_bits(), b.hi.to_bits());
        let c = bootstrap_ci(&xs, |s| mean(s).unwrap(), 200, 0.9, 99).unwrap();
        let d = bootstrap_ci(&xs, |s| mean(s).unwrap(), 200, 0.9, 100).unwrap();
        assert_ne!((c.lo, c.hi), (d.lo, d.hi));
    }

    #[test]
    fn up_to_five_percent_of_the_resamples_may_fail() {
        assert!(check_failures(100, 5, "failed").is_ok());
        assert_undetermined(check_failures(100, 6, "failed"), "6 of 100 resamples failed");
        assert!(check_failures(400, 20, "failed").is_ok());
        assert!(check_failures(400, 0, "failed").is_ok());
    }

    #[test]
    fn bootstrap_degenerate_inputs() {
        let m = |s: &[f64]| mean(s).unwrap();
        assert_undetermined(bootstrap_ci(&[], m, 100, 0.95, 0), "empty");
        assert_undetermined(bootstrap_ci(&[1.0], m, 100, 0.95, 0), "at least 2");
        assert_undetermined(bootstrap_ci(&[2.0, 2.0, 2.0], m, 100, 0.95, 0), "equal");
        assert_undetermined(bootstrap_ci(&[2.0, f64::NAN], m, 100, 0.95, 0), "non-finite");
        assert_undetermined(bootstrap_ci(&[1.0, 2.0, 3.0], m, 39, 0.95, 0), "too few");
        // 40 = ⌈2 / (1 − 0.95)⌉ resamples are enough.
        assert!(bootstrap_ci(&[1.0, 2.0, 3.0], m, 40, 0.95, 0).is_ok());
        assert_undetermined(bootstrap_ci(&[1.0, 2.0, 3.0], |_| f64::NAN, 100, 0.95, 0), "full sample");
        // Undefined on every resample that repeats one value: half of them for n = 2.
        let spread = |s: &[f64]| if s[0] == s[1] { f64::NAN } else { 1.0 };
        assert_undetermined(bootstrap_ci(&[1.0, 2.0], spread, 400, 0.95, 0), "not finite");
    }
}
