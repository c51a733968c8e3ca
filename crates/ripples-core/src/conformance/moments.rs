//! The statistical tier: an observable at one step, its sample moments and
//! the two tests of the SBML discrete stochastic test suite (DSMTS) — the
//! mean (`Z`) and the variance (`Y`) — in a form that stays calibrated for
//! observables that are not normal and for a reference that is itself an
//! estimate.
//!
//! DSMTS writes `Z = √n (x̄ − μ)/σ` and `Y = √(n/2) (s²/σ² − 1)` with exact
//! reference values `μ, σ`. Here the reference is a sample of `M` replicas,
//! and the observables (`h_max`, the roughness) have excess kurtosis, which
//! makes `Var(s²)` differ from the normal `2σ⁴/(n − 1)`. So:
//!
//! - `Z = (x̄ − μ̂) / (σ̂ √(1/n + 1/M))`;
//! - `Y = (ln s² − ln σ̂²) / √((v(n) + v(M)) / σ̂⁴)`, with
//!   `v(n) = (m̂₄ − σ̂⁴ (n − 3)/(n − 1)) / n` the variance of a sample
//!   variance of `n` values, from the reference's fourth central moment
//!   `m̂₄`. The logarithm makes the skewed distribution of `s²` nearly
//!   symmetric, so its normal tail stays honest far out, where a
//!   multiple-testing correction looks.
//!
//! Both are referred to the standard normal (two-sided p-values). DSMTS's
//! own `Y` is reported beside them.

use crate::stats::dist::normal_cdf;

/// Moments of one observable at one step over `n` replicas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Moments {
    pub n: u64,
    pub mean: f64,
    /// The unbiased sample variance (divisor `n − 1`).
    pub var: f64,
    /// The fourth central moment (divisor `n`).
    pub m4: f64,
}

impl Moments {
    /// The moments of `xs`, in two passes in the order given (so the same
    /// values give the same bits).
    pub fn of(xs: &[f64]) -> Moments {
        let n = xs.len();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let (mut s2, mut s4) = (0.0, 0.0);
        for &x in xs {
            let d = (x - mean) * (x - mean);
            s2 += d;
            s4 += d * d;
        }
        let var = if n > 1 { s2 / (n - 1) as f64 } else { f64::NAN };
        Moments { n: n as u64, mean, var, m4: s4 / n as f64 }
    }

    pub fn sd(&self) -> f64 {
        self.var.sqrt()
    }

    /// The standard error of the mean.
    pub fn se_mean(&self) -> f64 {
        (self.var / self.n as f64).sqrt()
    }

    /// The standard error of the standard deviation (delta method from the
    /// variance of `s²`).
    pub fn se_sd(&self) -> f64 {
        self.var_of_variance(self.n).sqrt() / (2.0 * self.sd())
    }

    /// The variance of the sample variance of `n` values drawn from a
    /// distribution with these moments.
    pub fn var_of_variance(&self, n: u64) -> f64 {
        let n = n as f64;
        (self.m4 - self.var * self.var * (n - 3.0) / (n - 1.0)) / n
    }
}

/// The two tests of an observable at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Test {
    pub z: f64,
    pub y: f64,
    /// DSMTS's `√(n/2)(s²/σ² − 1)`, for comparison with its ±5 band.
    pub y_dsmts: f64,
    pub p_mean: f64,
    pub p_var: f64,
}

/// Two-sided p-value of a standard normal statistic (`±inf` gives 0, NaN 0:
/// a statistic that cannot be computed is no evidence of conformance).
pub fn two_sided(z: f64) -> f64 {
    if z.is_nan() { 0.0 } else { 2.0 * normal_cdf(-z.abs()) }
}

/// Test `sample` (the outside implementation's replicas) against
/// `reference`. A reference without spread (every replica equal) admits only
/// samples equal to it.
pub fn test(reference: &Moments, sample: &Moments) -> Test {
    let (m, n) = (reference.n as f64, sample.n as f64);
    if reference.var == 0.0 {
        let same_mean = sample.mean == reference.mean;
        let no_spread = sample.var == 0.0 || sample.n < 2;
        let (z, y) = (if same_mean { 0.0 } else { f64::INFINITY }, if no_spread { 0.0 } else { f64::INFINITY });
        let p = |ok: bool| if ok { 1.0 } else { 0.0 };
        return Test { z, y, y_dsmts: y, p_mean: p(same_mean), p_var: p(no_spread) };
    }
    let z = (sample.mean - reference.mean) / (reference.sd() * (1.0 / n + 1.0 / m).sqrt());
    let v4 = reference.var * reference.var;
    let se_log = ((reference.var_of_variance(sample.n) + reference.var_of_variance(reference.n)) / v4).sqrt();
    let y = if sample.n < 2 { f64::NAN } else { (sample.var.ln() - reference.var.ln()) / se_log };
    let y_dsmts = (n / 2.0).sqrt() * (sample.var / reference.var - 1.0);
    Test { z, y, y_dsmts, p_mean: two_sided(z), p_var: if sample.n < 2 { 1.0 } else { two_sided(y) } }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::testutil::{normals, seeded};

    #[test]
    fn moments_of_a_small_sample_are_the_textbook_ones() {
        let m = Moments::of(&[1.0, 2.0, 3.0, 6.0]);
        assert_eq!(m.n, 4);
        assert_eq!(m.mean, 3.0);
        assert_eq!(m.var, 14.0 / 3.0);
        assert_eq!(m.m4, (16.0 + 1.0 + 0.0 + 81.0) / 4.0);
        assert!((m.se_mean() - (14.0f64 / 12.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn a_sample_of_the_reference_distribution_passes_and_a_shifted_one_fails() {
        let mut g = seeded(5);
        let reference = Moments::of(&normals(&mut g, 10_000, 10.0, 2.0));
        let same = Moments::of(&normals(&mut g, 1000, 10.0, 2.0));
        let t = test(&reference, &same);
        assert!(t.p_mean > 0.001 && t.p_var > 0.001, "{t:?}");
        let shifted = Moments::of(&normals(&mut g, 1000, 10.5, 2.0));
        assert!(test(&reference, &shifted).p_mean < 1e-6);
        let wider = Moments::of(&normals(&mut g, 1000, 10.0, 2.4));
        assert!(test(&reference, &wider).p_var < 1e-6);
    }

    /// For normal data `v(n)` is the textbook `2σ⁴/(n − 1)`, so `Y` is the
    /// delta-method version of DSMTS's.
    #[test]
    fn the_variance_of_a_variance_is_the_normal_one_for_normal_kurtosis() {
        let m = Moments { n: 1_000_000, mean: 0.0, var: 4.0, m4: 3.0 * 16.0 };
        for n in [10u64, 100, 1000] {
            let want = 2.0 * 16.0 / (n as f64 - 1.0);
            assert!((m.var_of_variance(n) / want - 1.0).abs() < 1e-12, "n = {n}");
        }
    }

    #[test]
    fn a_reference_without_spread_admits_only_itself() {
        let r = Moments::of(&[5.0; 100]);
        assert_eq!(test(&r, &Moments::of(&[5.0; 10])).p_mean, 1.0);
        let t = test(&r, &Moments::of(&[5.0, 5.0, 6.0]));
        assert_eq!((t.p_mean, t.p_var), (0.0, 0.0));
        let constant_elsewhere = test(&r, &Moments::of(&[6.0; 4]));
        assert_eq!(constant_elsewhere.p_mean, 0.0);
    }

    #[test]
    fn a_constant_sample_from_a_varying_reference_fails_the_variance() {
        let mut g = seeded(6);
        let r = Moments::of(&normals(&mut g, 10_000, 3.0, 1.0));
        assert_eq!(test(&r, &Moments::of(&[3.0; 50])).p_var, 0.0);
    }

    #[test]
    fn p_values_are_two_sided_and_nan_is_no_evidence() {
        assert!((two_sided(1.959963984540054) - 0.05).abs() < 1e-12);
        assert_eq!(two_sided(f64::INFINITY), 0.0);
        assert_eq!(two_sided(f64::NAN), 0.0);
        assert_eq!(two_sided(0.0), 1.0);
    }
}
