//! Counts: geometric deposition distances and binomial proportions.

use super::dist::{beta_inc_inverse, chi_squared_sf, normal_critical};
use super::{Estimate, Outcome, Undetermined, check_level};

/// The geometric law of deposition distances `l = 1, 2, ...`,
/// `P(l) = (1 - p)^(l-1) p`, fitted by maximum likelihood.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GeometricFit {
    /// The decay length λ, defined as the mean distance `λ = 1/p`
    /// (estimate: the sample mean), with an exact interval.
    pub length: Estimate,
    /// The per-step deposition probability `p` (estimate `n / Σl`), with
    /// the exact interval that `length`'s is the image of.
    pub p: Estimate,
    /// Number of samples.
    pub n: usize,
    /// Sum of the samples.
    pub total: u128,
}

impl GeometricFit {
    /// The e-folding length `ξ = -1 / ln(1 - p)` of `P(l) ∝ exp(-l/ξ)`, an
    /// alternative definition of the decay length (`ξ ≈ λ - 1/2` for large
    /// λ; 0 when `p = 1`), with its interval mapped from `p`'s.
    pub fn e_folding_length(&self) -> Estimate {
        self.p.map_monotone(|p| if p >= 1.0 { 0.0 } else { -1.0 / libm::log1p(-p) })
    }
}

/// The maximum-likelihood fit of a geometric distribution on `{1, 2, ...}`
/// to `samples` (independent distances), with exact (Clopper–Pearson-type)
/// intervals at `level`.
///
/// λ = 1/p is estimated by the mean `S/n` (`S` the sum). The interval
/// inverts the distribution of `S - n`, negative binomial with `n`
/// successes: with `F = S - n` failures, `p_lo` solves
/// `I_p(n, F + 1) = (1 - level)/2` and `p_hi` solves
/// `I_p(n, F) = (1 + level)/2` (`p_hi = 1` when `F = 0`), so each tail has
/// at most `(1 - level)/2` probability. Undetermined for no samples, a
/// distance 0 (outside the support), or a level outside (0, 1).
pub fn geometric_length(samples: &[u64], level: f64) -> Outcome<GeometricFit> {
    check_level(level)?;
    if samples.is_empty() {
        return Err(Undetermined::new("no distances given"));
    }
    if let Some(i) = samples.iter().position(|&l| l == 0) {
        return Err(Undetermined::new(format!(
            "distance 0 at index {i}: a geometric distance has support l = 1, 2, ..."
        )));
    }
    let total: u128 = samples.iter().map(|&l| l as u128).sum();
    geometric_from_totals(samples.len() as u64, total, level)
}

/// [`geometric_length`] from a histogram: `counts[l]` samples at distance
/// `l` (so `counts[0]` must be 0). No per-sample memory.
pub fn geometric_length_counts(counts: &[u64], level: f64) -> Outcome<GeometricFit> {
    check_level(level)?;
    if counts.first().is_some_and(|&c| c > 0) {
        return Err(Undetermined::new("distance 0 occurs: a geometric distance has support l = 1, 2, ..."));
    }
    let n: u64 = counts.iter().sum();
    if n == 0 {
        return Err(Undetermined::new("no distances given"));
    }
    let total: u128 = counts.iter().enumerate().map(|(l, &c)| l as u128 * c as u128).sum();
    geometric_from_totals(n, total, level)
}

fn geometric_from_totals(count: u64, total: u128, level: f64) -> Outcome<GeometricFit> {
    let n = count as f64;
    let failures = (total - count as u128) as f64;
    let tail = 0.5 * (1.0 - level);
    let p_hat = n / total as f64;
    let p_lo = beta_inc_inverse(n, failures + 1.0, tail);
    let p_hi = if failures == 0.0 { 1.0 } else { beta_inc_inverse(n, failures, 1.0 - tail) };
    if p_lo.is_nan() || p_lo <= 0.0 {
        return Err(Undetermined::new(format!(
            "the lower bound of p underflows (n = {n}, sum = {total}): distances too long to bound"
        )));
    }
    let p = Estimate { value: p_hat, lo: p_lo.min(p_hat), hi: p_hi.max(p_hat), level };
    let length = Estimate { value: total as f64 / n, lo: 1.0 / p.hi, hi: 1.0 / p.lo, level };
    Ok(GeometricFit { length, p, n: count as usize, total })
}

/// Counts of distances per value.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct Histogram {
    /// `counts[k]` is the number of samples equal to `k + 1`, for
    /// `k + 1 <= max_bins`; trimmed after the largest distance observed, so
    /// the last entry (if any) is non-zero.
    pub counts: Vec<u64>,
    /// Samples equal to 0 (outside the geometric support).
    pub zeros: u64,
    /// Samples larger than `max_bins`.
    pub overflow: u64,
}

impl Histogram {
    /// All samples counted: `Σ counts + zeros + overflow`.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum::<u64>() + self.zeros + self.overflow
    }
}

/// The counts of `samples` per distance `l = 1 ..= max_bins`, with zeros
/// and distances above `max_bins` counted apart. Never fails: an empty
/// input gives an empty histogram. Memory is one counter per distance up to
/// `min(max_bins, largest sample)`, so `max_bins` should be a real bound
/// (e.g. the lattice length).
pub fn histogram(samples: &[u64], max_bins: usize) -> Histogram {
    let largest = samples.iter().copied().filter(|&l| l as u128 <= max_bins as u128).max().unwrap_or(0);
    let mut h = Histogram { counts: vec![0; largest as usize], zeros: 0, overflow: 0 };
    for &l in samples {
        if l == 0 {
            h.zeros += 1;
        } else if l as u128 > max_bins as u128 {
            h.overflow += 1;
        } else {
            h.counts[(l - 1) as usize] += 1;
        }
    }
    h
}

/// A chi-squared goodness-of-fit test.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GoodnessOfFit {
    /// Pearson's `Σ (O - E)² / E`.
    pub statistic: f64,
    /// Degrees of freedom: bins − 1 − 1 (one fitted parameter).
    pub df: usize,
    /// `P(χ²_df > statistic)`: small values reject the model.
    pub p_value: f64,
    /// Number of bins (the last is the tail `l >= bins`).
    pub bins: usize,
    /// The fitted `p`.
    pub p: f64,
}

/// Pearson's chi-squared test that `samples` follow a geometric
/// distribution on `{1, 2, ...}` with `p` fitted by maximum likelihood.
///
/// Bins are `l = 1, 2, ...` while both the bin and the remaining tail
/// expect at least `min_expected` counts (5 is customary); the last bin is
/// the tail. Undetermined as [`geometric_length`], when fewer than 3 bins
/// are possible (too few samples, or all at 1), or `min_expected <= 0`.
pub fn geometric_goodness_of_fit(samples: &[u64], min_expected: f64) -> Outcome<GoodnessOfFit> {
    if min_expected.is_nan() || min_expected <= 0.0 {
        return Err(Undetermined::new(format!("min_expected = {min_expected} must be positive")));
    }
    let fit = geometric_length(samples, 0.95)?;
    let p = fit.p.value;
    let n = fit.n as f64;
    // Expected counts: bin l has n p (1-p)^(l-1); the tail from l has n (1-p)^(l-1).
    let mut expected = Vec::new();
    let mut survive = n; // n (1-p)^(l-1)
    loop {
        let e = survive * p;
        let rest = survive - e;
        if e >= min_expected && rest >= min_expected {
            expected.push(e);
            survive = rest;
        } else {
            expected.push(survive);
            break;
        }
    }
    let bins = expected.len();
    if bins < 3 {
        return Err(Undetermined::new(format!(
            "only {bins} bin(s) expect at least {min_expected} counts (n = {}, p = {p}): too few for a chi-squared test",
            fit.n
        )));
    }
    let mut observed = vec![0u64; bins];
    for &l in samples {
        observed[((l - 1) as usize).min(bins - 1)] += 1;
    }
    let mut statistic = 0.0;
    for (&o, &e) in observed.iter().zip(&expected) {
        statistic += (o as f64 - e) * (o as f64 - e) / e;
    }
    let df = bins - 2;
    Ok(GoodnessOfFit { statistic, df, p_value: chi_squared_sf(statistic, df as f64), bins, p })
}

/// The fraction `successes / trials` with its Wilson score interval at
/// `level` (e.g. "merged in 17 of 20 replicas").
///
/// Assumes independent trials with a common probability. The interval stays
/// inside [0, 1] and is informative at 0/n and n/n (where it is `[0, hi]`
/// and `[lo, 1]`). Undetermined for no trials or more successes than trials.
pub fn wilson(successes: u64, trials: u64, level: f64) -> Outcome<Estimate> {
    check_level(level)?;
    if trials == 0 {
        return Err(Undetermined::new("no trials: the proportion is undefined"));
    }
    if successes > trials {
        return Err(Undetermined::new(format!("{successes} successes in {trials} trials")));
    }
    let n = trials as f64;
    let phat = successes as f64 / n;
    let z = normal_critical(level);
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let center = (phat + z2 / (2.0 * n)) / denom;
    let half = z * (phat * (1.0 - phat) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    let lo = if successes == 0 { 0.0 } else { (center - half).max(0.0) };
    let hi = if successes == trials { 1.0 } else { (center + half).min(1.0) };
    Ok(Estimate { value: phat, lo, hi, level })
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // reference values as computed
mod tests {
    use super::super::testutil::{assert_undetermined, geometric, seeded};
    use super::*;

    #[test]
    fn geometric_recovers_p_03() {
        let mut g = seeded(51);
        let xs: Vec<u64> = (0..2000).map(|_| geometric(&mut g, 0.3)).collect();
        let f = geometric_length(&xs, 0.95).unwrap();
        assert!(f.p.contains(0.3) && f.length.contains(1.0 / 0.3), "{f:?}");
        // sd(λ̂) = √(λ(λ-1)/n) = √(7.78/2000) = 0.062: half width ≈ 0.12.
        assert!((0.09..0.16).contains(&f.length.half_width()), "{}", f.length);
        assert_eq!(f.n, 2000);
        assert_eq!(f.length.value, f.total as f64 / 2000.0);
        let xi = f.e_folding_length();
        let truth = -1.0 / libm::log(0.7);
        assert!(xi.contains(truth) && xi.lo < xi.value && xi.value < xi.hi, "{xi}");
    }

    #[test]
    fn geometric_exact_interval_matches_asymptotics_and_covers() {
        // Large n: the exact interval approaches λ̂ ± z √(λ̂(λ̂-1)/n).
        let mut g = seeded(52);
        let xs: Vec<u64> = (0..100_000).map(|_| geometric(&mut g, 0.05)).collect();
        let f = geometric_length(&xs, 0.95).unwrap();
        let l = f.length.value;
        let half = 1.959963984540054 * (l * (l - 1.0) / 1e5).sqrt();
        assert!((f.length.lo - (l - half)).abs() < 0.02 * half, "{} vs ±{half}", f.length);
        assert!((f.length.hi - (l + half)).abs() < 0.02 * half, "{} vs ±{half}", f.length);
        assert!(f.length.contains(20.0));
        // Small samples: coverage of λ = 4 over 200 datasets of 15 distances.
        let mut covered = 0;
        for _ in 0..200 {
            let xs: Vec<u64> = (0..15).map(|_| geometric(&mut g, 0.25)).collect();
            covered += geometric_length(&xs, 0.95).unwrap().length.contains(4.0) as usize;
        }
        assert!((180..=199).contains(&covered), "coverage {covered} / 200");
    }

    #[test]
    fn geometric_exact_interval_reference_values() {
        // n = 50, S = 200: p_lo solves I_p(50, 151) = 0.025 and p_hi solves
        // I_p(50, 150) = 0.975 (references in 40-digit arithmetic).
        let mut xs = vec![4u64; 50];
        xs[0] = 3;
        xs[1] = 5;
        let f = geometric_length(&xs, 0.95).unwrap();
        assert_eq!((f.n, f.total, f.length.value, f.p.value), (50, 200, 4.0, 0.25));
        assert!((f.p.lo - 0.19160716962258650).abs() < 1e-12, "{}", f.p);
        assert!((f.p.hi - 0.31213099326807306).abs() < 1e-12, "{}", f.p);
        assert!((f.length.lo - 1.0 / 0.31213099326807306).abs() < 1e-11, "{}", f.length);
        assert!((f.length.hi - 1.0 / 0.19160716962258650).abs() < 1e-11, "{}", f.length);
    }

    #[test]
    fn geometric_all_ones_and_degenerate_inputs() {
        let f = geometric_length(&[1; 10], 0.95).unwrap();
        assert_eq!((f.length.value, f.length.lo, f.p.value, f.p.hi), (1.0, 1.0, 1.0, 1.0));
        // p_lo solves p^10 = 0.025.
        assert!((f.p.lo - libm::pow(0.025, 0.1)).abs() < 1e-12, "{}", f.p);
        assert_eq!(f.e_folding_length().value, 0.0);
        assert_undetermined(geometric_length(&[], 0.95), "no distances");
        assert_undetermined(geometric_length(&[3, 0, 2], 0.95), "support");
        assert_undetermined(geometric_length(&[3, 2], 1.5), "level");
    }

    #[test]
    fn geometric_fit_from_a_histogram_is_the_fit_of_its_samples() {
        // counts[l] samples at distance l: 3 at 1, 2 at 2, 1 at 4.
        let from_counts = geometric_length_counts(&[0, 3, 2, 0, 1], 0.95).unwrap();
        assert_eq!(from_counts, geometric_length(&[1, 1, 1, 2, 2, 4], 0.95).unwrap());
        // n = 6 distances summing to 3 + 4 + 4 = 11.
        assert_eq!((from_counts.n, from_counts.total), (6, 11));
        assert_undetermined(geometric_length_counts(&[1, 3, 2], 0.95), "distance 0");
        assert_undetermined(geometric_length_counts(&[0, 0, 0], 0.95), "no distances");
        assert_undetermined(geometric_length_counts(&[], 0.95), "no distances");
    }

    #[test]
    fn goodness_of_fit_known_bins_and_statistic() {
        // Distances 1, 2, 2, 3: n = 4, sum 8, p = 1/2. Expected counts with
        // at least 1 in a bin and in the rest: 2 at l = 1, 1 at l = 2, and the
        // remaining 1 for l ≥ 3 (its next bin would expect 1/2). Observed
        // 1, 2, 1: χ² = 1/2 + 1 + 0 = 1.5 on 3 − 2 = 1 degree of freedom.
        let t = geometric_goodness_of_fit(&[1, 2, 2, 3], 1.0).unwrap();
        assert_eq!((t.bins, t.df, t.statistic, t.p), (3, 1, 1.5, 0.5));
        assert_eq!(t.p_value, chi_squared_sf(1.5, 1.0));
        // Distances 1, 3, 5, 7: p = 1/4. The first bin expects 1 and leaves 3;
        // the next would expect 3/4 < 1, so the 3 are the tail: two bins, too
        // few for the test.
        assert_undetermined(geometric_goodness_of_fit(&[1, 3, 5, 7], 1.0), "2 bin(s)");
    }

    #[test]
    fn histogram_counts_per_distance() {
        let h = histogram(&[1, 3, 3, 0, 7, 2, 3, 9], 7);
        assert_eq!(h.counts, vec![1, 1, 3, 0, 0, 0, 1]);
        assert_eq!((h.zeros, h.overflow, h.total()), (1, 1, 8));
        let h = histogram(&[1, 2, 2], 100);
        assert_eq!(h.counts, vec![1, 2]);
        let h = histogram(&[], 5);
        assert_eq!((h.counts.len(), h.total()), (0, 0));
        let h = histogram(&[4, u64::MAX], 0);
        assert_eq!((h.counts.len(), h.overflow), (0, 2));
    }

    #[test]
    fn goodness_of_fit_accepts_geometric_rejects_uniform() {
        let mut g = seeded(53);
        let xs: Vec<u64> = (0..2000).map(|_| geometric(&mut g, 0.3)).collect();
        let t = geometric_goodness_of_fit(&xs, 5.0).unwrap();
        assert!(t.bins >= 10 && t.df == t.bins - 2, "{t:?}");
        assert!(t.p_value > 0.01, "{t:?}");
        let uniform: Vec<u64> = (0..2000).map(|i| 1 + (i * 7919 % 10) as u64).collect();
        let u = geometric_goodness_of_fit(&uniform, 5.0).unwrap();
        assert!(u.p_value < 1e-10 && u.statistic > 100.0, "{u:?}");
        assert_undetermined(geometric_goodness_of_fit(&[1; 50], 5.0), "bin");
        assert_undetermined(geometric_goodness_of_fit(&[1, 2, 3], 5.0), "bin");
        assert_undetermined(geometric_goodness_of_fit(&[], 5.0), "no distances");
        assert_undetermined(geometric_goodness_of_fit(&xs, 0.0), "positive");
    }

    #[test]
    fn wilson_intervals() {
        let z2 = 1.959963984540054f64.powi(2);
        let e = wilson(0, 20, 0.95).unwrap();
        assert_eq!((e.value, e.lo), (0.0, 0.0));
        assert!((e.hi - z2 / (20.0 + z2)).abs() < 1e-12, "{e}");
        let e = wilson(20, 20, 0.95).unwrap();
        assert_eq!((e.value, e.hi), (1.0, 1.0));
        assert!((e.lo - 20.0 / (20.0 + z2)).abs() < 1e-12, "{e}");
        let e = wilson(17, 20, 0.95).unwrap();
        assert!((e.lo - 0.6396).abs() < 1e-4 && (e.hi - 0.9476).abs() < 1e-4, "{e}");
        assert_eq!(e.value, 0.85);
        for k in 0..=20 {
            let e = wilson(k, 20, 0.9).unwrap();
            assert!(0.0 <= e.lo && e.lo <= e.value && e.value <= e.hi && e.hi <= 1.0, "{k}: {e}");
        }
        assert_undetermined(wilson(0, 0, 0.95), "no trials");
        assert_undetermined(wilson(3, 2, 0.95), "successes");
        assert_undetermined(wilson(1, 2, -0.1), "level");
    }

    #[test]
    fn a_lower_bound_of_p_at_zero_is_undetermined_not_an_infinite_length() {
        // A lower tail of probability 0 (level 1, which the public functions
        // refuse) puts p_lo at 0, where 1/p_lo would be an infinite length.
        assert_undetermined(geometric_from_totals(10, 100, 1.0), "underflows");
        assert!(geometric_from_totals(10, 100, 0.95).is_ok());
    }

    #[test]
    fn the_longest_representable_distances_are_still_bounded() {
        // Σl = u128::MAX with one sample: b ≈ 3.4e38 in the incomplete beta
        // function, whose term budget once overflowed here.
        let f = geometric_from_totals(1, u128::MAX, 0.95).unwrap();
        assert!(f.p.lo > 0.0 && f.p.lo < f.p.value && f.p.value < f.p.hi, "{:?}", f.p);
        assert!(f.length.hi.is_finite() && f.length.lo > 1e37, "{:?}", f.length);
    }

    #[test]
    fn goodness_of_fit_statistic_is_pearsons_sum_to_the_bit() {
        // Σ (o − e)² / e equals Σ o²/e − n whenever Σ o = Σ e, as here, so
        // the statistic is pinned to the bit against the sum written out: the
        // two forms differ only in rounding. p = 12/26 has no short binary
        // expansion.
        let samples = [1, 1, 1, 2, 2, 3, 4, 1, 2, 5, 1, 3];
        let t = geometric_goodness_of_fit(&samples, 1.0).unwrap();
        let p = 12.0 / 26.0;
        assert_eq!(t.p, p);
        // Bins l = 1, 2, 3 and the tail l ≥ 4 (the next bin would expect
        // less than 1): expected n p (1 − p)^(l−1), the tail the rest.
        let mut survive = 12.0;
        let mut expected = Vec::new();
        for _ in 0..3 {
            expected.push(survive * p);
            survive -= survive * p;
        }
        expected.push(survive);
        assert_eq!(t.bins, 4);
        let observed = [5.0, 3.0, 2.0, 2.0];
        let pearson: f64 = observed.iter().zip(&expected).map(|(o, e)| (o - e) * (o - e) / e).fold(0.0, |a, x| a + x);
        assert_eq!(t.statistic.to_bits(), pearson.to_bits(), "{} vs {pearson}", t.statistic);
    }
}
