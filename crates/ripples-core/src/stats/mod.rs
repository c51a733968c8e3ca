//! The statistics layer of the acceptance suite: point estimates with
//! confidence intervals for ensembles of replicas.
//!
//! Pure functions only: no I/O, no global state, and no randomness except
//! from a seed passed explicitly to the resampling functions, so every
//! result is bitwise reproducible. All loops are serial and run in the order
//! of their input; every transcendental goes through `libm` (as in the
//! dynamics, see `binomial`), so results do not depend on the platform's
//! math library either.
//!
//! Degenerate data (empty input, too few points, a constant series, a
//! non-finite value, a singular fit, a fit that does not converge inside its
//! search range) is reported as [`Undetermined`] with a human-readable
//! reason: no estimator of this module returns a NaN or panics on data
//! (the raw distribution functions of [`dist`] return NaN outside their
//! domain; the estimators validate before calling them). Observables that a replica could not determine are represented by
//! `None` or NaN by the caller and removed with [`present`], [`finite`] or
//! [`finite_pairs`] before the call; the estimators themselves reject
//! non-finite values instead of silently dropping them.
//!
//! Map:
//! - [`dist`]: normal, Student-t, chi-squared and beta distribution functions.
//! - intervals: [`mean_ci`], [`median_ci`], [`bootstrap_ci`], [`quantile`].
//! - comparisons: [`paired_difference`], [`variance_reduction`], [`welch`].
//! - fits: [`linear_fit`], [`power_law_fit`], [`log_fit`],
//!   [`compare_coarsening`], [`saturation_fit`], [`saturation_fit_ensemble`],
//!   and whether a saturating series [`overshoot`]s its late level.
//! - ranks: [`spearman`], [`spearman_rho`], [`ranks`].
//! - counts: [`geometric_length`], [`histogram`],
//!   [`geometric_goodness_of_fit`], [`wilson`].

use std::fmt;

mod compare;
mod counts;
pub mod dist;
mod interval;
mod overshoot;
mod rank;
mod regression;
mod resample;
mod saturation;

pub use compare::{PairedComparison, WelchComparison, paired_difference, variance_reduction, welch};
pub use counts::{
    GeometricFit, GoodnessOfFit, Histogram, geometric_goodness_of_fit, geometric_length, geometric_length_counts,
    histogram, wilson,
};
pub use interval::{MAX_FAILED_FRACTION, bootstrap_ci, mean_ci, median_ci, min_resamples};
pub use overshoot::{Overshoot, overshoot};
pub use rank::{ranks, spearman, spearman_rho};
pub use regression::{
    CoarseningComparison, CoarseningLaw, LinearFit, LogFit, PowerLawFit, compare_coarsening, linear_fit, log_fit,
    power_law_fit,
};
pub use saturation::{Offset, SaturationCi, SaturationFit, SaturationOptions, saturation_fit, saturation_fit_ensemble};

/// The conventional confidence level, 95 %.
pub const DEFAULT_LEVEL: f64 = 0.95;

/// A point estimate with a two-sided confidence interval `[lo, hi]` at
/// confidence `level` (e.g. 0.95).
///
/// `lo <= hi` always holds. For a bootstrap percentile interval the point
/// estimate (computed on the full data) need not lie inside `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// The point estimate.
    pub value: f64,
    /// Lower end of the confidence interval.
    pub lo: f64,
    /// Upper end of the confidence interval.
    pub hi: f64,
    /// Confidence level of the interval, in (0, 1).
    pub level: f64,
}

impl Estimate {
    /// Half the width of the interval, `(hi - lo) / 2`.
    pub fn half_width(&self) -> f64 {
        0.5 * (self.hi - self.lo)
    }

    /// Whether `x` lies in the closed interval `[lo, hi]`.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Whether the interval excludes zero, i.e. the estimate differs from
    /// zero at this confidence level (two-sided).
    pub fn excludes_zero(&self) -> bool {
        !self.contains(0.0)
    }

    /// The symmetric interval `value ± half`, used by the t-based
    /// estimators; Undetermined if the arithmetic overflowed.
    pub(crate) fn symmetric(value: f64, half: f64, level: f64) -> Outcome<Estimate> {
        let e = Estimate { value, lo: value - half, hi: value + half, level };
        if !(e.value.is_finite() && e.lo.is_finite() && e.hi.is_finite()) {
            return Err(Undetermined::new(format!(
                "arithmetic overflow (estimate {value}, half width {half}): the values are too large in magnitude"
            )));
        }
        Ok(e)
    }

    /// The image of this estimate under a monotone map `f` (increasing or
    /// decreasing); the ends are swapped when `f` is decreasing.
    pub(crate) fn map_monotone(&self, f: impl Fn(f64) -> f64) -> Estimate {
        let (a, b) = (f(self.lo), f(self.hi));
        Estimate { value: f(self.value), lo: a.min(b), hi: a.max(b), level: self.level }
    }
}

impl fmt::Display for Estimate {
    /// `value [lo, hi] (95%)`; a precision (`{:.3}`) applies to the three numbers.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let pct = self.level * 100.0;
        match f.precision() {
            Some(p) => write!(f, "{:.p$} [{:.p$}, {:.p$}] ({pct}%)", self.value, self.lo, self.hi),
            None => write!(f, "{} [{}, {}] ({pct}%)", self.value, self.lo, self.hi),
        }
    }
}

/// The outcome of a statistic that cannot be computed from the data given:
/// `reason` says why in words (too few points, constant series, non-finite
/// value, singular fit, fit at the edge of its search range, ...).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("undetermined: {reason}")]
pub struct Undetermined {
    /// Why the statistic could not be determined.
    pub reason: String,
}

impl Undetermined {
    /// An `Undetermined` with the given reason.
    pub fn new(reason: impl Into<String>) -> Self {
        Undetermined { reason: reason.into() }
    }
}

/// The result of every statistic that can fail on degenerate data.
pub type Outcome<T> = Result<T, Undetermined>;

/// The finite values of `xs`, in order: NaN and ±∞ (undetermined
/// observables) are dropped.
pub fn finite(xs: &[f64]) -> Vec<f64> {
    xs.iter().copied().filter(|x| x.is_finite()).collect()
}

/// The determined values of `xs`, in order: `None`, NaN and ±∞ are dropped.
pub fn present(xs: &[Option<f64>]) -> Vec<f64> {
    xs.iter().filter_map(|x| *x).filter(|x| x.is_finite()).collect()
}

/// The pairs `(x[i], y[i])` where both values are finite, as two vectors in
/// order (for fits, rank correlations and paired samples: a pair is dropped
/// as a whole). Undetermined if the lengths differ.
pub fn finite_pairs(x: &[f64], y: &[f64]) -> Outcome<(Vec<f64>, Vec<f64>)> {
    same_len("x", x, "y", y)?;
    Ok(x.iter().zip(y).filter(|(a, b)| a.is_finite() && b.is_finite()).map(|(a, b)| (*a, *b)).unzip())
}

/// A statistic over the determined replicas of an ensemble — the one rule
/// every table of means follows (`ensemble.csv`, `summary.csv`, `compare`;
/// docs/json.md, "Undetermined values"):
///
/// - `n` counts the determined (finite) values; the others are left out;
/// - `mean` is their mean, `None` when `n = 0` (never a mean of nothing);
/// - `[lo, hi]` is the Student-t interval at the level asked, only when
///   `n ≥ 2`: zero width when the values are all equal (an exact result),
///   `None` when `n < 2` (or the arithmetic overflows).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Summary {
    pub n: usize,
    pub mean: Option<f64>,
    pub lo: Option<f64>,
    pub hi: Option<f64>,
}

impl Summary {
    /// The mean with its interval, when both exist.
    pub fn estimate(&self, level: f64) -> Option<Estimate> {
        match (self.mean, self.lo, self.hi) {
            (Some(value), Some(lo), Some(hi)) => Some(Estimate { value, lo, hi, level }),
            _ => None,
        }
    }
}

/// [`Summary`] of the finite values of `xs` (NaN and ±∞ are undetermined
/// replicas) at confidence `level`.
pub fn summarize(xs: &[f64], level: f64) -> Summary {
    let xs = finite(xs);
    let n = xs.len();
    match n {
        0 => Summary { n, mean: None, lo: None, hi: None },
        1 => Summary { n, mean: Some(xs[0]), lo: None, hi: None },
        _ if is_constant(&xs) => Summary { n, mean: Some(xs[0]), lo: Some(xs[0]), hi: Some(xs[0]) },
        _ => match mean_ci(&xs, level) {
            Ok(e) => Summary { n, mean: Some(e.value), lo: Some(e.lo), hi: Some(e.hi) },
            Err(_) => Summary { n, mean: Some(mean_unchecked(&xs)), lo: None, hi: None },
        },
    }
}

/// Resamples of [`summarize_bootstrap`].
pub const BOOTSTRAP_RESAMPLES: usize = 2000;
/// The fewest values [`summarize_bootstrap`] gives an interval for: a
/// bootstrap of two values is no interval.
pub const BOOTSTRAP_MIN_VALUES: usize = 3;

/// [`Summary`] of the finite values of `xs` with the percentile-bootstrap
/// interval of the mean at `level` ([`BOOTSTRAP_RESAMPLES`] resamples,
/// drawn from `seed`). A resampled mean is a mean of the sample's own
/// values, so the interval stays inside their range, hence inside the
/// quantity's support (σ > 0, heights ≥ 0), where a t interval of a few
/// replicas reaches below zero. No interval below
/// [`BOOTSTRAP_MIN_VALUES`] values; a constant sample's is the value.
pub fn summarize_bootstrap(xs: &[f64], level: f64, seed: u64) -> Summary {
    let xs = finite(xs);
    let n = xs.len();
    if n == 0 {
        return Summary { n, mean: None, lo: None, hi: None };
    }
    let m = mean_unchecked(&xs);
    if n < BOOTSTRAP_MIN_VALUES {
        return Summary { n, mean: Some(m), lo: None, hi: None };
    }
    if is_constant(&xs) {
        return Summary { n, mean: Some(m), lo: Some(m), hi: Some(m) };
    }
    match bootstrap_ci(&xs, mean_unchecked, BOOTSTRAP_RESAMPLES, level, seed) {
        Ok(e) => Summary { n, mean: Some(m), lo: Some(e.lo), hi: Some(e.hi) },
        Err(_) => Summary { n, mean: Some(m), lo: None, hi: None },
    }
}

/// The arithmetic mean of `xs` (summed in order). Needs one finite value.
pub fn mean(xs: &[f64]) -> Outcome<f64> {
    check_sample("xs", xs, 1)?;
    Ok(mean_unchecked(xs))
}

/// The unbiased sample variance of `xs` (divisor `n - 1`, two-pass). Needs
/// two finite values.
pub fn variance(xs: &[f64]) -> Outcome<f64> {
    check_sample("xs", xs, 2)?;
    Ok(variance_unchecked(xs, mean_unchecked(xs)))
}

/// The `q`-quantile of `xs`, `q` in [0, 1], by linear interpolation between
/// order statistics (Hyndman–Fan type 7, the default of R and NumPy).
pub fn quantile(xs: &[f64], q: f64) -> Outcome<f64> {
    check_sample("xs", xs, 1)?;
    if !(0.0..=1.0).contains(&q) {
        return Err(Undetermined::new(format!("quantile order {q} is not in [0, 1]")));
    }
    let mut sorted = xs.to_vec();
    sorted.sort_by(f64::total_cmp);
    Ok(quantile_sorted(&sorted, q))
}

// ---------------------------------------------------------------------------
// Shared helpers.

pub(crate) fn mean_unchecked(xs: &[f64]) -> f64 {
    let mut s = 0.0;
    for &x in xs {
        s += x;
    }
    s / xs.len() as f64
}

pub(crate) fn variance_unchecked(xs: &[f64], m: f64) -> f64 {
    let mut s = 0.0;
    for &x in xs {
        s += (x - m) * (x - m);
    }
    s / (xs.len() - 1) as f64
}

/// Type-7 quantile of a sorted, non-empty slice.
pub(crate) fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let i = h.floor() as usize;
    if i + 1 >= sorted.len() {
        return sorted[sorted.len() - 1];
    }
    let frac = h - i as f64;
    sorted[i] + frac * (sorted[i + 1] - sorted[i])
}

/// Whether all values are equal to the first (exact comparison).
pub(crate) fn is_constant(xs: &[f64]) -> bool {
    xs.iter().all(|&x| x == xs[0])
}

/// `xs` has at least `min` values and all are finite.
pub(crate) fn check_sample(name: &str, xs: &[f64], min: usize) -> Outcome<()> {
    if xs.is_empty() {
        return Err(Undetermined::new(format!("{name} is empty")));
    }
    check_finite(name, xs)?;
    if xs.len() < min {
        return Err(Undetermined::new(format!("{name} has {} value(s), at least {min} needed", xs.len())));
    }
    Ok(())
}

/// All values of `xs` are finite.
pub(crate) fn check_finite(name: &str, xs: &[f64]) -> Outcome<()> {
    if let Some(i) = xs.iter().position(|x| !x.is_finite()) {
        let bad = xs.iter().filter(|x| !x.is_finite()).count();
        return Err(Undetermined::new(format!(
            "{name} has {bad} non-finite value(s) of {} (first at index {i}: {}); drop undetermined observables first \
             (stats::finite, stats::present, stats::finite_pairs)",
            xs.len(),
            xs[i]
        )));
    }
    Ok(())
}

pub(crate) fn same_len(an: &str, a: &[f64], bn: &str, b: &[f64]) -> Outcome<()> {
    if a.len() != b.len() {
        return Err(Undetermined::new(format!("{an} has {} values but {bn} has {}", a.len(), b.len())));
    }
    Ok(())
}

/// The confidence level is a number in (0, 1).
pub(crate) fn check_level(level: f64) -> Outcome<()> {
    if !(level > 0.0 && level < 1.0) {
        return Err(Undetermined::new(format!("confidence level {level} is not in (0, 1)")));
    }
    Ok(())
}

/// The percentile interval `[q((1-level)/2), q((1+level)/2)]` of `values`
/// (sorted in place), around `value`.
pub(crate) fn percentile_estimate(value: f64, values: &mut [f64], level: f64) -> Estimate {
    values.sort_by(f64::total_cmp);
    let tail = 0.5 * (1.0 - level);
    let lo = quantile_sorted(values, tail);
    let hi = quantile_sorted(values, 1.0 - tail);
    Estimate { value, lo, hi, level }
}

#[cfg(test)]
pub(crate) mod testutil {
    //! Seeded synthetic data for the tests.
    use rand::Rng;
    use rand_pcg::Pcg64Mcg;

    /// A test generator.
    pub fn seeded(seed: u64) -> Pcg64Mcg {
        crate::rng::stream(seed, 0, 0, crate::rng::Lane::Initial)
    }

    /// A standard normal deviate (Box–Muller, one of the pair).
    pub fn normal(g: &mut Pcg64Mcg) -> f64 {
        let u = crate::rng::unit_open0(g.next_u64());
        let v = crate::rng::unit(g.next_u64());
        libm::sqrt(-2.0 * libm::log(u)) * libm::cos(2.0 * std::f64::consts::PI * v)
    }

    /// `n` normal deviates with mean `mu` and standard deviation `sd`.
    pub fn normals(g: &mut Pcg64Mcg, n: usize, mu: f64, sd: f64) -> Vec<f64> {
        (0..n).map(|_| mu + sd * normal(g)).collect()
    }

    /// A geometric deviate on {1, 2, ...} with success probability `p`.
    pub fn geometric(g: &mut Pcg64Mcg, p: f64) -> u64 {
        let u = crate::rng::unit_open0(g.next_u64());
        1 + libm::floor(libm::log(u) / libm::log1p(-p)) as u64
    }

    /// Assert that `r` is `Undetermined` and its reason mentions `word`.
    #[track_caller]
    pub fn assert_undetermined<T: std::fmt::Debug>(r: super::Outcome<T>, word: &str) {
        match r {
            Ok(v) => panic!("expected Undetermined mentioning {word:?}, got Ok({v:?})"),
            Err(e) => assert!(
                e.reason.to_lowercase().contains(&word.to_lowercase()),
                "reason {:?} does not mention {word:?}",
                e.reason
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::testutil::assert_undetermined;
    use super::*;

    /// The one rule for undetermined values: over the determined values
    /// only, a mean from one, an interval from two (exact when all agree).
    #[test]
    fn summarize_uses_the_determined_values_only() {
        let nan = f64::NAN;
        assert_eq!(summarize(&[nan, nan], 0.95), Summary { n: 0, mean: None, lo: None, hi: None });
        assert_eq!(summarize(&[], 0.95), Summary { n: 0, mean: None, lo: None, hi: None });
        assert_eq!(summarize(&[nan, 3.0, f64::INFINITY], 0.95), Summary { n: 1, mean: Some(3.0), lo: None, hi: None });
        assert_eq!(summarize(&[4.0, nan, 4.0], 0.95), Summary { n: 2, mean: Some(4.0), lo: Some(4.0), hi: Some(4.0) });
        let s = summarize(&[1.0, nan, 2.0, 3.0], 0.95);
        let e = mean_ci(&[1.0, 2.0, 3.0], 0.95).unwrap();
        assert_eq!(s, Summary { n: 3, mean: Some(e.value), lo: Some(e.lo), hi: Some(e.hi) });
        assert_eq!(s.estimate(0.95), Some(e));
        assert_eq!(summarize(&[1.0, nan], 0.95).estimate(0.95), None);
    }

    /// The support-respecting summary: no interval below three values, and
    /// an interval inside the values' range where the t interval of the
    /// same skewed, positive sample reaches below zero.
    #[test]
    fn summarize_bootstrap_stays_inside_the_values_range() {
        let nan = f64::NAN;
        assert_eq!(
            summarize_bootstrap(&[1.0, 9.0, nan], 0.95, 1),
            Summary { n: 2, mean: Some(5.0), lo: None, hi: None }
        );
        let c = summarize_bootstrap(&[2.0, 2.0, 2.0], 0.95, 1);
        assert_eq!((c.lo, c.hi), (Some(2.0), Some(2.0)));
        let xs = [0.1, 0.2, 0.1, 30.0];
        assert!(summarize(&xs, 0.95).lo.unwrap() < 0.0, "the t interval reaches below zero");
        let b = summarize_bootstrap(&xs, 0.95, 7);
        let (lo, hi) = (b.lo.unwrap(), b.hi.unwrap());
        assert!(0.1 <= lo && lo < b.mean.unwrap() && hi <= 30.0, "{b:?}");
        assert_eq!(b, summarize_bootstrap(&xs, 0.95, 7), "a function of the values and the seed");
    }

    #[test]
    fn estimate_helpers() {
        let e = Estimate { value: 1.0, lo: 0.5, hi: 2.0, level: 0.95 };
        assert_eq!(e.half_width(), 0.75);
        assert!(e.contains(0.5) && e.contains(2.0) && e.contains(1.7));
        assert!(!e.contains(0.49) && !e.contains(2.01) && !e.contains(f64::NAN));
        assert!(e.excludes_zero());
        let z = Estimate { value: 0.1, lo: -0.2, hi: 0.3, level: 0.9 };
        assert!(!z.excludes_zero());
        let n = Estimate { value: -1.0, lo: -2.0, hi: -0.5, level: 0.9 };
        assert!(n.excludes_zero());
        assert_eq!(format!("{e:.2}"), "1.00 [0.50, 2.00] (95%)");
        assert_eq!(format!("{e}"), "1 [0.5, 2] (95%)");
        let m = e.map_monotone(|x| 1.0 / x);
        assert_eq!((m.value, m.lo, m.hi), (1.0, 0.5, 2.0));
    }

    #[test]
    fn filters_drop_undetermined_values() {
        assert_eq!(finite(&[1.0, f64::NAN, 2.0, f64::INFINITY, -3.0]), vec![1.0, 2.0, -3.0]);
        assert_eq!(present(&[Some(1.0), None, Some(f64::NAN), Some(4.0)]), vec![1.0, 4.0]);
        let (x, y) = finite_pairs(&[1.0, 2.0, f64::NAN, 4.0], &[5.0, f64::NAN, 7.0, 8.0]).unwrap();
        assert_eq!((x, y), (vec![1.0, 4.0], vec![5.0, 8.0]));
        assert_undetermined(finite_pairs(&[1.0], &[1.0, 2.0]), "values");
    }

    #[test]
    fn the_variance_far_from_zero_keeps_its_digits() {
        // Values near 1e9 and the same values moved near 0 (x − 1e9 is exact:
        // both are within a factor 2 of each other) have the same variance.
        // The two-pass form Σ(x − m)² squares only the small deviations;
        // forms equal to it in exact arithmetic that do not, such as
        // Σ(x + m)(x − m) = Σx² − n·m², keep about 6 digits here.
        let xs: Vec<f64> = [0.1, 0.4, 0.25, 0.7, 0.35].iter().map(|d| 1e9 + d).collect();
        let ys: Vec<f64> = xs.iter().map(|x| x - 1e9).collect();
        let (a, b) = (variance(&xs).unwrap(), variance(&ys).unwrap());
        assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}");
    }

    #[test]
    fn symmetric_intervals_that_overflow_are_undetermined() {
        assert!(Estimate::symmetric(1.0, 0.5, 0.95).is_ok());
        // value ± half: the upper end, then the lower end, overflows to ±∞.
        assert_undetermined(Estimate::symmetric(f64::MAX, f64::MAX, 0.95), "overflow");
        assert_undetermined(Estimate::symmetric(-f64::MAX, f64::MAX, 0.95), "overflow");
        assert_undetermined(Estimate::symmetric(f64::INFINITY, 0.0, 0.95), "overflow");
    }

    #[test]
    fn non_finite_values_are_counted_and_located() {
        let e = mean(&[1.0, f64::NAN, 2.0, 3.0, f64::INFINITY]).unwrap_err();
        assert!(e.reason.starts_with("xs has 2 non-finite value(s) of 5 (first at index 1: NaN)"), "{}", e.reason);
    }

    #[test]
    fn moments_and_quantiles() {
        assert_eq!(mean(&[1.0, 2.0, 6.0]).unwrap(), 3.0);
        assert_eq!(variance(&[1.0, 2.0, 6.0]).unwrap(), 7.0);
        let xs = [4.0, 1.0, 3.0, 2.0, 5.0];
        assert_eq!(quantile(&xs, 0.5).unwrap(), 3.0);
        assert_eq!(quantile(&xs, 0.0).unwrap(), 1.0);
        assert_eq!(quantile(&xs, 1.0).unwrap(), 5.0);
        assert_eq!(quantile(&xs, 0.1).unwrap(), 1.4);
        assert_undetermined(mean(&[]), "empty");
        assert_undetermined(mean(&[f64::NAN, f64::NAN]), "non-finite");
        assert_undetermined(variance(&[1.0]), "at least 2");
        assert_undetermined(quantile(&xs, 1.5), "not in [0, 1]");
        assert_undetermined(quantile(&[], 0.5), "empty");
    }
}
