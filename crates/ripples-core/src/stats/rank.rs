//! Rank correlation.

use super::interval::{check_failures, check_resamples};
use super::resample::{Purpose, below, generator};
use super::{Estimate, Outcome, Undetermined, check_finite, check_level, is_constant, percentile_estimate, same_len};

/// The ranks of `xs` (1-based), ties given the average of the ranks they
/// span: `[10, 20, 20, 30]` → `[1, 2.5, 2.5, 4]`. Values are compared with
/// `f64::total_cmp`, so the result is defined for any input.
pub fn ranks(xs: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..xs.len()).collect();
    order.sort_by(|&i, &j| xs[i].total_cmp(&xs[j]));
    let mut r = vec![0.0; xs.len()];
    let mut start = 0;
    while start < order.len() {
        let mut end = start + 1;
        while end < order.len() && xs[order[end]].total_cmp(&xs[order[start]]).is_eq() {
            end += 1;
        }
        // Positions start..end hold ranks start+1 ..= end.
        let avg = 0.5 * ((start + 1) + end) as f64;
        for &i in &order[start..end] {
            r[i] = avg;
        }
        start = end;
    }
    r
}

/// Pearson correlation of two equally long slices; NaN if either is constant.
fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mut mx, mut my) = (0.0, 0.0);
    for (&a, &b) in x.iter().zip(y) {
        mx += a;
        my += b;
    }
    mx /= n;
    my /= n;
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for (&a, &b) in x.iter().zip(y) {
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
        sxy += (a - mx) * (b - my);
    }
    if sxx > 0.0 && syy > 0.0 { (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0) } else { f64::NAN }
}

fn check_pairs(x: &[f64], y: &[f64]) -> Outcome<()> {
    same_len("x", x, "y", y)?;
    check_finite("x", x)?;
    check_finite("y", y)?;
    if x.len() < 3 {
        return Err(Undetermined::new(format!("{} pair(s): a rank correlation needs at least 3", x.len())));
    }
    for (name, v) in [("x", x), ("y", y)] {
        if is_constant(v) {
            return Err(Undetermined::new(format!("all {name} values equal {}: no ranking", v[0])));
        }
    }
    Ok(())
}

/// Spearman's rank correlation ρ of `(x[i], y[i])`: the Pearson correlation
/// of their ranks (average ranks for ties), in [-1, 1].
///
/// Undetermined for unequal lengths, fewer than 3 pairs, a non-finite
/// value, or a constant `x` or `y`.
pub fn spearman_rho(x: &[f64], y: &[f64]) -> Outcome<f64> {
    check_pairs(x, y)?;
    Ok(pearson(&ranks(x), &ranks(y)))
}

/// Spearman's ρ with a percentile-bootstrap interval at `level` over
/// `resamples` resamples of the pairs (drawn with replacement, seeded by
/// `seed`).
///
/// Assumes the pairs are independent (e.g. one per replica). Resamples in
/// which `x` or `y` is constant are left out, up to
/// [`super::MAX_FAILED_FRACTION`]. Undetermined as [`spearman_rho`], for
/// fewer than [`super::min_resamples`] resamples, or when too many
/// resamples are constant (very few distinct values).
pub fn spearman(x: &[f64], y: &[f64], level: f64, resamples: usize, seed: u64) -> Outcome<Estimate> {
    check_level(level)?;
    check_resamples(resamples, level)?;
    let rho = spearman_rho(x, y)?;
    let n = x.len();
    let mut g = generator(seed, Purpose::Spearman);
    let (mut bx, mut by) = (vec![0.0; n], vec![0.0; n]);
    let mut values = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        for k in 0..n {
            let i = below(&mut g, n);
            bx[k] = x[i];
            by[k] = y[i];
        }
        let r = pearson(&ranks(&bx), &ranks(&by));
        if r.is_finite() {
            values.push(r);
        }
    }
    check_failures(resamples, resamples - values.len(), "x or y was constant")?;
    Ok(percentile_estimate(rho, &mut values, level))
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{assert_undetermined, normal, seeded};
    use super::*;

    #[test]
    fn ranks_average_ties() {
        assert_eq!(ranks(&[10.0, 20.0, 20.0, 30.0]), vec![1.0, 2.5, 2.5, 4.0]);
        assert_eq!(ranks(&[3.0, 1.0, 2.0]), vec![3.0, 1.0, 2.0]);
        assert_eq!(ranks(&[5.0, 5.0, 5.0]), vec![2.0, 2.0, 2.0]);
        assert_eq!(ranks(&[]), Vec::<f64>::new());
    }

    #[test]
    fn spearman_known_values() {
        // Ranks of y: [1, 2, 3.5, 5, 3.5]; Sxy = 8, Sxx = 10, Syy = 9.5.
        let r = spearman_rho(&[1.0, 2.0, 3.0, 4.0, 5.0], &[5.0, 6.0, 7.0, 8.0, 7.0]).unwrap();
        assert!((r - 8.0 / 95f64.sqrt()).abs() < 1e-14, "{r}");
        let r = spearman_rho(&[1.0, 2.0, 3.0, 4.0], &[4.0, 3.0, 2.0, 1.0]).unwrap();
        assert_eq!(r, -1.0);
    }

    #[test]
    fn spearman_of_monotone_relation_is_one() {
        let x: Vec<f64> = (0..40).map(|i| i as f64 * 0.25).collect();
        let y: Vec<f64> = x.iter().map(|&x| libm::exp(x) - 3.0).collect();
        let e = spearman(&x, &y, 0.95, 400, 5).unwrap();
        assert!(e.value > 1.0 - 1e-12 && e.lo > 1.0 - 1e-12, "{e}");
    }

    /// `n` pairs `(a, exp(r a + √(1-r²) b))` of a bivariate normal with
    /// correlation `r` (the monotone map keeps the ranks), whose Spearman
    /// correlation is `(6/π) asin(r/2)`.
    fn bivariate(g: &mut rand_pcg::Pcg64Mcg, n: usize, r: f64) -> (Vec<f64>, Vec<f64>) {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for _ in 0..n {
            let a = normal(g);
            let b = normal(g);
            x.push(a);
            y.push(libm::exp(r * a + (1.0 - r * r).sqrt() * b));
        }
        (x, y)
    }

    #[test]
    fn spearman_recovers_bivariate_normal_value() {
        let mut g = seeded(41);
        let truth = 6.0 / std::f64::consts::PI * libm::asin(0.3);
        let (x, y) = bivariate(&mut g, 300, 0.6);
        let e = spearman(&x, &y, 0.95, 1000, 6).unwrap();
        assert!((e.value - truth).abs() < 0.1, "{e} vs {truth}");
        // se ≈ (1 - ρ²)/√n · 1.06 ≈ 0.04: half width ≈ 0.08.
        assert!((0.05..0.11).contains(&e.half_width()), "{e}");
        // Independent data: ρ near 0.
        let z: Vec<f64> = (0..300).map(|_| normal(&mut g)).collect();
        let e0 = spearman(&x, &z, 0.95, 1000, 7).unwrap();
        assert!(e0.value.abs() < 0.15 && (0.08..0.15).contains(&e0.half_width()), "{e0}");
        let again = spearman(&x, &z, 0.95, 1000, 7).unwrap();
        assert_eq!((e0.lo.to_bits(), e0.hi.to_bits()), (again.lo.to_bits(), again.hi.to_bits()));
    }

    #[test]
    fn spearman_interval_coverage() {
        let mut g = seeded(42);
        let truth = 6.0 / std::f64::consts::PI * libm::asin(0.25);
        let mut covered = 0;
        for k in 0..100 {
            let (x, y) = bivariate(&mut g, 60, 0.5);
            covered += spearman(&x, &y, 0.95, 200, k).unwrap().contains(truth) as usize;
        }
        assert!((85..=99).contains(&covered), "coverage {covered} / 100");
    }

    #[test]
    fn spearman_degenerate_inputs() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert_undetermined(spearman_rho(&[], &[]), "at least 3");
        assert_undetermined(spearman_rho(&[1.0], &[2.0]), "at least 3");
        assert_undetermined(spearman_rho(&x, &[1.0, 2.0]), "values");
        assert_undetermined(spearman_rho(&x, &[3.0; 4]), "equal");
        assert_undetermined(spearman_rho(&[3.0; 4], &x), "equal");
        assert_undetermined(spearman_rho(&x, &[1.0, f64::NAN, 2.0, 3.0]), "non-finite");
        assert_undetermined(spearman(&x, &x, 0.95, 10, 0), "too few");
        // Three pairs: 3 of 27 resamples repeat one pair, over 5 %.
        assert_undetermined(spearman(&[1.0, 2.0, 3.0], &[1.0, 3.0, 2.0], 0.95, 400, 0), "constant");
    }
}
