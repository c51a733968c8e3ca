//! Comparisons of two samples: paired (common random numbers) and Welch.

use super::{
    Estimate, Outcome, Undetermined, check_level, check_sample, dist, is_constant, mean_unchecked, same_len,
    variance_unchecked,
};

/// The mean difference of paired samples and its t test.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PairedComparison {
    /// Mean of `a[i] - b[i]` with its Student-t interval.
    pub difference: Estimate,
    /// `mean(d) / (sd(d) / √n)`.
    pub t_statistic: f64,
    /// Degrees of freedom, `n - 1`.
    pub df: f64,
    /// Two-sided p-value for "the mean difference is zero".
    pub p_value: f64,
    /// Number of pairs.
    pub n: usize,
}

/// The mean of `a[i] - b[i]` with a Student-t interval at `level` and the
/// two-sided p-value of the paired t test.
///
/// For comparing two variants run on the same seeds (common random
/// numbers): pair `i` is one seed. Assumes the pairs are independent and
/// their differences close to normal. Undetermined for unequal lengths,
/// fewer than 2 pairs, a non-finite value, or differences that are all equal
/// (zero variance; identical samples included).
pub fn paired_difference(a: &[f64], b: &[f64], level: f64) -> Outcome<PairedComparison> {
    check_level(level)?;
    same_len("a", a, "b", b)?;
    check_sample("a", a, 2)?;
    check_sample("b", b, 2)?;
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    if is_constant(&d) {
        return Err(Undetermined::new(format!(
            "all {} paired differences equal {}: zero variance, the t statistic is undefined",
            d.len(),
            d[0]
        )));
    }
    let n = d.len() as f64;
    let m = mean_unchecked(&d);
    let se = (variance_unchecked(&d, m) / n).sqrt();
    let df = n - 1.0;
    let (difference, t_statistic, p_value) = t_test(m, se, df, level)?;
    Ok(PairedComparison { difference, t_statistic, df, p_value, n: d.len() })
}

/// How much variance pairing removes: `1 - Var(a - b) / (Var(a) + Var(b))`
/// (sample variances), which equals `2 Cov(a, b) / (Var(a) + Var(b))`.
///
/// 0 for independent samples, near 1 when common random numbers make the
/// pairs move together, negative when they anti-correlate. Undetermined for
/// unequal lengths, fewer than 2 pairs, a non-finite value, or
/// `Var(a) + Var(b) = 0`.
pub fn variance_reduction(a: &[f64], b: &[f64]) -> Outcome<f64> {
    same_len("a", a, "b", b)?;
    check_sample("a", a, 2)?;
    check_sample("b", b, 2)?;
    if is_constant(a) && is_constant(b) {
        return Err(Undetermined::new("a and b are both constant: Var(a) + Var(b) = 0"));
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let var = |xs: &[f64]| variance_unchecked(xs, mean_unchecked(xs));
    Ok(1.0 - var(&d) / (var(a) + var(b)))
}

/// The difference of the means of two independent samples and Welch's t test.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct WelchComparison {
    /// `mean(a) - mean(b)` with its Welch interval.
    pub difference: Estimate,
    /// `(mean(a) - mean(b)) / √(s_a²/n_a + s_b²/n_b)`.
    pub t_statistic: f64,
    /// Welch–Satterthwaite degrees of freedom (fractional).
    pub df: f64,
    /// Two-sided p-value for "the means are equal".
    pub p_value: f64,
    /// Size of `a`.
    pub n_a: usize,
    /// Size of `b`.
    pub n_b: usize,
}

/// `mean(a) - mean(b)` for independent samples (unequal variances allowed)
/// with Welch's t interval at `level` and two-sided p-value; degrees of
/// freedom by Welch–Satterthwaite.
///
/// Assumes independent values within and between samples, each mean close
/// to normal. Undetermined for fewer than 2 values in a sample, a
/// non-finite value, or two constant samples.
pub fn welch(a: &[f64], b: &[f64], level: f64) -> Outcome<WelchComparison> {
    check_level(level)?;
    check_sample("a", a, 2)?;
    check_sample("b", b, 2)?;
    if is_constant(a) && is_constant(b) {
        return Err(Undetermined::new(format!(
            "a (all {}) and b (all {}) are both constant: zero variance, the t statistic is undefined",
            a[0], b[0]
        )));
    }
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (ma, mb) = (mean_unchecked(a), mean_unchecked(b));
    let (va, vb) = (variance_unchecked(a, ma) / na, variance_unchecked(b, mb) / nb);
    let se2 = va + vb;
    let se = se2.sqrt();
    let df = se2 * se2 / (va * va / (na - 1.0) + vb * vb / (nb - 1.0));
    let (difference, t_statistic, p_value) = t_test(ma - mb, se, df, level)?;
    Ok(WelchComparison { difference, t_statistic, df, p_value, n_a: a.len(), n_b: b.len() })
}

/// A difference with standard error `se` and `df` degrees of freedom: its t
/// interval, t statistic and two-sided p-value.
fn t_test(diff: f64, se: f64, df: f64, level: f64) -> Outcome<(Estimate, f64, f64)> {
    let t = diff / se;
    Ok((
        Estimate::symmetric(diff, dist::student_t_critical(level, df) * se, level)?,
        t,
        dist::student_t_two_sided(t, df),
    ))
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{assert_undetermined, normal, normals, seeded};
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn paired_known_values() {
        let r = paired_difference(&[1.0, 2.0, 3.0, 4.0], &[0.0, 2.0, 1.0, 3.0], 0.95).unwrap();
        // d = [1, 0, 2, 1]: mean 1, s² = 2/3, se = √(1/6), t = √6, df = 3.
        let t = 6f64.sqrt();
        assert_eq!(r.n, 4);
        assert_eq!(r.df, 3.0);
        assert!((r.t_statistic - t).abs() < 1e-12);
        let s3 = 3f64.sqrt();
        let cdf = 0.5 + (t / (s3 * (1.0 + t * t / 3.0)) + (t / s3).atan()) / PI;
        assert!((r.p_value - 2.0 * (1.0 - cdf)).abs() < 1e-12, "{}", r.p_value);
        assert!((r.difference.half_width() - 3.182446305284263 / 6f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn pairing_with_common_random_numbers() {
        // A common per-seed component (sd 5) dominates; the true shift is 0.1.
        let mut g = seeded(21);
        let mut a = Vec::new();
        let mut b = Vec::new();
        for _ in 0..40 {
            let common = 5.0 * normal(&mut g);
            a.push(10.0 + common + 0.05 * normal(&mut g));
            b.push(10.1 + common + 0.05 * normal(&mut g));
        }
        let p = paired_difference(&a, &b, 0.95).unwrap();
        assert!(p.difference.contains(-0.1), "{}", p.difference);
        assert!(p.difference.excludes_zero() && p.p_value < 1e-6, "{p:?}");
        // Expected half width 2.02 · 0.0707 / √40 ≈ 0.023.
        assert!((0.015..0.035).contains(&p.difference.half_width()), "{}", p.difference);
        let vr = variance_reduction(&a, &b).unwrap();
        assert!(vr > 0.999, "{vr}");
        let w = welch(&a, &b, 0.95).unwrap();
        assert!(w.difference.contains(-0.1) && !w.difference.excludes_zero(), "{}", w.difference);
        assert!(w.difference.half_width() > 50.0 * p.difference.half_width());
        assert!(w.p_value > 0.5);
    }

    #[test]
    fn paired_p_values_are_calibrated_under_the_null() {
        let mut g = seeded(22);
        let mut rejections = 0;
        for _ in 0..200 {
            let a = normals(&mut g, 12, 0.0, 1.0);
            let b = normals(&mut g, 12, 0.0, 1.0);
            let p = paired_difference(&a, &b, 0.95).unwrap();
            assert_eq!(p.p_value < 0.05, p.difference.excludes_zero());
            rejections += (p.p_value < 0.05) as usize;
            let vr = variance_reduction(&a, &b).unwrap();
            assert!(vr.abs() < 0.9, "{vr}");
        }
        assert!((3..=20).contains(&rejections), "{rejections} of 200 rejected at 5 %");
    }

    #[test]
    fn welch_known_values() {
        let a = [1.0, 2.0, 3.0, 4.0];
        let b = [2.0, 4.0, 6.0, 8.0, 10.0, 12.0];
        let w = welch(&a, &b, 0.95).unwrap();
        // va/na = (5/3)/4, vb/nb = 14/6.
        let (va, vb): (f64, f64) = (5.0 / 12.0, 14.0 / 6.0);
        let se = (va + vb).sqrt();
        let df = (va + vb) * (va + vb) / (va * va / 3.0 + vb * vb / 5.0);
        assert!((w.df - df).abs() < 1e-12 && (w.t_statistic - (2.5 - 7.0) / se).abs() < 1e-12);
        assert!((w.difference.value + 4.5).abs() < 1e-12);
        let tc = dist::student_t_critical(0.95, df);
        assert!((w.difference.half_width() - tc * se).abs() < 1e-12);
        assert!(w.p_value > 0.0 && w.p_value < 0.05 && w.difference.excludes_zero());
        // One constant sample is fine.
        let c = welch(&[3.0, 3.0, 3.0], &b, 0.95).unwrap();
        assert!((c.df - 5.0).abs() < 1e-12);
    }

    #[test]
    fn comparisons_degenerate_inputs() {
        let a = [1.0, 2.0, 3.0];
        assert_undetermined(paired_difference(&a, &a, 0.95), "zero variance");
        assert_undetermined(paired_difference(&a, &[1.0, 2.0], 0.95), "values");
        assert_undetermined(paired_difference(&[1.0], &[2.0], 0.95), "at least 2");
        assert_undetermined(paired_difference(&[], &[], 0.95), "empty");
        assert_undetermined(paired_difference(&[1.0, f64::NAN], &[1.0, 2.0], 0.95), "non-finite");
        assert_undetermined(variance_reduction(&[1.0, 1.0], &[2.0, 2.0]), "constant");
        // One constant sample is fine: a − b = 0, −1, −2 varies as b does,
        // 1 − Var(a − b)/(0 + Var(b)) = 1 − 1/1 = 0.
        assert_eq!(variance_reduction(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]), Ok(0.0));
        assert_undetermined(variance_reduction(&[1.0], &[2.0]), "at least 2");
        assert_undetermined(welch(&[1.0, 1.0], &[2.0, 2.0, 2.0], 0.95), "constant");
        assert_undetermined(welch(&[1.0], &[2.0, 3.0], 0.95), "at least 2");
        assert_undetermined(welch(&[f64::NAN, 1.0], &[2.0, 3.0], 0.95), "non-finite");
        assert_undetermined(welch(&a, &a, 0.0), "level");
        assert_undetermined(welch(&[1.7e308, -1.7e308], &a, 0.95), "overflow");
        assert_undetermined(paired_difference(&[1.7e308, -1.7e308], &[-1.7e308, 1.7e308], 0.95), "overflow");
    }
}
