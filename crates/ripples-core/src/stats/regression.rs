//! Least-squares fits: straight lines, power laws and logarithms.

use super::{Estimate, Outcome, Undetermined, check_finite, check_level, dist, is_constant, mean_unchecked, same_len};

/// An ordinary-least-squares straight line `y = intercept + slope · x`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LinearFit {
    /// The slope with its Student-t interval (`n - 2` degrees of freedom).
    pub slope: Estimate,
    /// The intercept with its Student-t interval.
    pub intercept: Estimate,
    /// Coefficient of determination `1 - SSE / Σ(y - ȳ)²`, in [0, 1].
    pub r_squared: f64,
    /// Residual standard deviation `√(SSE / (n - 2))`.
    pub residual_sd: f64,
    /// Two-sided p-value for "the slope is zero" (a trend test).
    pub slope_p_value: f64,
    /// Number of points.
    pub n: usize,
}

impl LinearFit {
    /// The fitted value at `x`.
    pub fn predict(&self, x: f64) -> f64 {
        self.intercept.value + self.slope.value * x
    }
}

/// The OLS line through `(x[i], y[i])` with Student-t intervals at `level`
/// for slope and intercept, and R².
///
/// Assumes independent errors of constant variance, close to normal; for
/// the late-time slope of one time series the errors are usually
/// autocorrelated and the interval too narrow, so prefer fitting each
/// replica and taking [`super::mean_ci`] of the slopes. Undetermined for
/// unequal lengths, fewer than 3 points, a non-finite value, a constant `x`
/// (singular fit) or a constant `y` (R² undefined). A perfect line is not
/// degenerate: it gets zero-width intervals and R² = 1.
pub fn linear_fit(x: &[f64], y: &[f64], level: f64) -> Outcome<LinearFit> {
    check_level(level)?;
    same_len("x", x, "y", y)?;
    check_finite("x", x)?;
    check_finite("y", y)?;
    let n = x.len();
    if n < 3 {
        return Err(Undetermined::new(format!("{n} point(s): a line with an interval needs at least 3")));
    }
    if is_constant(x) {
        return Err(Undetermined::new(format!("all {n} x values equal {}: the fit is singular", x[0])));
    }
    if is_constant(y) {
        return Err(Undetermined::new(format!("all {n} y values equal {}: R² is undefined", y[0])));
    }
    let (mx, my) = (mean_unchecked(x), mean_unchecked(y));
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (&xi, &yi) in x.iter().zip(y) {
        let (dx, dy) = (xi - mx, yi - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    if !(sxx.is_finite() && syy.is_finite()) || sxx <= 0.0 || syy <= 0.0 {
        return Err(Undetermined::new("the sums of squares are zero or overflow: the fit is singular"));
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let mut sse = 0.0;
    for (&xi, &yi) in x.iter().zip(y) {
        let r = yi - intercept - slope * xi;
        sse += r * r;
    }
    let df = (n - 2) as f64;
    let s2 = sse / df;
    let se_slope = (s2 / sxx).sqrt();
    let se_intercept = (s2 * (1.0 / n as f64 + mx * mx / sxx)).sqrt();
    let tc = dist::student_t_critical(level, df);
    let slope_p_value = if se_slope > 0.0 { dist::student_t_two_sided(slope / se_slope, df) } else { 0.0 };
    Ok(LinearFit {
        slope: Estimate::symmetric(slope, tc * se_slope, level)?,
        intercept: Estimate::symmetric(intercept, tc * se_intercept, level)?,
        r_squared: (1.0 - sse / syy).clamp(0.0, 1.0),
        residual_sd: s2.sqrt(),
        slope_p_value,
        n,
    })
}

/// A power law `y = prefactor · t^exponent`, fitted on logarithms.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PowerLawFit {
    /// The exponent `b` (slope of `ln y` on `ln t`) with its t interval.
    pub exponent: Estimate,
    /// The prefactor `A = exp(intercept)`; its interval is the image of the
    /// intercept's.
    pub prefactor: Estimate,
    /// R² of the fitted curve in the units of `y`, `1 - Σ(y - A t^b)² /
    /// Σ(y - ȳ)²` over the points used: comparable with [`LogFit::r_squared`]
    /// (it can be negative for a poor fit).
    pub r_squared: f64,
    /// R² of the straight line in log–log coordinates (what OLS maximised).
    pub r_squared_log: f64,
    /// Points used (`t > 0` and `y > 0`).
    pub n_used: usize,
    /// Points skipped for a non-positive `t` or `y`.
    pub n_skipped: usize,
}

impl PowerLawFit {
    /// The fitted value at `t`.
    pub fn predict(&self, t: f64) -> f64 {
        self.prefactor.value * libm::pow(t, self.exponent.value)
    }
}

/// The power law `y = A t^b` by OLS of `ln y` on `ln t`, with t intervals
/// at `level` (multiplicative, log-normal errors assumed).
///
/// Points with `t <= 0` or `y <= 0` are skipped and counted. Undetermined
/// for unequal lengths, a non-finite value, fewer than 3 points left, or
/// when the remaining `t` or `y` are constant.
pub fn power_law_fit(t: &[f64], y: &[f64], level: f64) -> Outcome<PowerLawFit> {
    check_level(level)?;
    same_len("t", t, "y", y)?;
    check_finite("t", t)?;
    check_finite("y", y)?;
    let (mut lt, mut ly, mut used_y) = (Vec::new(), Vec::new(), Vec::new());
    for (&ti, &yi) in t.iter().zip(y) {
        if ti > 0.0 && yi > 0.0 {
            lt.push(libm::log(ti));
            ly.push(libm::log(yi));
            used_y.push(yi);
        }
    }
    if lt.len() < 3 {
        return Err(Undetermined::new(format!(
            "{} point(s) with t > 0 and y > 0 (of {}): a power law needs at least 3",
            lt.len(),
            t.len()
        )));
    }
    let line = linear_fit(&lt, &ly, level).map_err(|e| Undetermined::new(format!("log-log fit: {}", e.reason)))?;
    let (a, b) = (libm::exp(line.intercept.value), line.slope.value);
    let my = mean_unchecked(&used_y);
    let (mut sse, mut syy) = (0.0, 0.0);
    for (&l, &yi) in lt.iter().zip(&used_y) {
        let r = yi - a * libm::exp(b * l);
        sse += r * r;
        syy += (yi - my) * (yi - my);
    }
    Ok(PowerLawFit {
        exponent: line.slope,
        prefactor: line.intercept.map_monotone(libm::exp),
        r_squared: 1.0 - sse / syy,
        r_squared_log: line.r_squared,
        n_used: lt.len(),
        n_skipped: t.len() - lt.len(),
    })
}

/// A logarithmic law `y = a + b ln t`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LogFit {
    /// `a` with its t interval.
    pub intercept: Estimate,
    /// `b`, the slope of `y` on `ln t`, with its t interval.
    pub slope: Estimate,
    /// R² in the units of `y`.
    pub r_squared: f64,
    /// Points used (`t > 0`).
    pub n_used: usize,
    /// Points skipped for a non-positive `t`.
    pub n_skipped: usize,
}

impl LogFit {
    /// The fitted value at `t`.
    pub fn predict(&self, t: f64) -> f64 {
        self.intercept.value + self.slope.value * libm::log(t)
    }
}

/// The law `y = a + b ln t` by OLS of `y` on `ln t`, with t intervals at
/// `level` (additive errors assumed).
///
/// Points with `t <= 0` are skipped and counted. Undetermined for unequal
/// lengths, a non-finite value, fewer than 3 points left, or a constant `t`
/// or `y` among them.
pub fn log_fit(t: &[f64], y: &[f64], level: f64) -> Outcome<LogFit> {
    check_level(level)?;
    same_len("t", t, "y", y)?;
    check_finite("t", t)?;
    check_finite("y", y)?;
    let (mut lt, mut yy) = (Vec::new(), Vec::new());
    for (&ti, &yi) in t.iter().zip(y) {
        if ti > 0.0 {
            lt.push(libm::log(ti));
            yy.push(yi);
        }
    }
    if lt.len() < 3 {
        return Err(Undetermined::new(format!(
            "{} point(s) with t > 0 (of {}): a logarithmic law needs at least 3",
            lt.len(),
            t.len()
        )));
    }
    let line = linear_fit(&lt, &yy, level).map_err(|e| Undetermined::new(format!("y on ln t fit: {}", e.reason)))?;
    Ok(LogFit {
        intercept: line.intercept,
        slope: line.slope,
        r_squared: line.r_squared,
        n_used: lt.len(),
        n_skipped: t.len() - lt.len(),
    })
}

/// Which law describes a coarsening curve better.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum CoarseningLaw {
    /// `y = A t^b`.
    PowerLaw,
    /// `y = a + b ln t`.
    Logarithmic,
}

/// Both coarsening laws fitted on the same points, and the better one.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CoarseningComparison {
    /// The power law fit.
    pub power: PowerLawFit,
    /// The logarithmic fit.
    pub log: LogFit,
    /// The law with the larger R² in the units of `y` (both have two
    /// parameters, so R² compares them fairly).
    pub preferred: CoarseningLaw,
}

/// [`power_law_fit`] and [`log_fit`] on the same points (`t > 0`, `y > 0`),
/// and which has the larger R² in the units of `y`. Undetermined when
/// either fit is.
pub fn compare_coarsening(t: &[f64], y: &[f64], level: f64) -> Outcome<CoarseningComparison> {
    let power = power_law_fit(t, y, level)?;
    let (tp, yp): (Vec<f64>, Vec<f64>) = t.iter().zip(y).filter(|(a, b)| **a > 0.0 && **b > 0.0).unzip();
    let mut log = log_fit(&tp, &yp, level)?;
    log.n_skipped = power.n_skipped;
    let preferred = if power.r_squared >= log.r_squared { CoarseningLaw::PowerLaw } else { CoarseningLaw::Logarithmic };
    Ok(CoarseningComparison { power, log, preferred })
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{assert_undetermined, normal, seeded};
    use super::*;

    #[test]
    fn linear_fit_known_values() {
        // Built as -0.8 + 1.9 x plus residuals [0.2, -0.4, 0, 0.4, -0.2], which
        // sum to zero and are orthogonal to x: SSE = 0.4, Syy = 36.1 + 0.4.
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = [-0.6, 0.7, 3.0, 5.3, 6.6];
        let f = linear_fit(&x, &y, 0.95).unwrap();
        assert!((f.slope.value - 1.9).abs() < 1e-12 && (f.intercept.value + 0.8).abs() < 1e-12, "{f:?}");
        assert!((f.r_squared - (1.0 - 0.4 / 36.5)).abs() < 1e-12);
        let s2: f64 = 0.4 / 3.0;
        let tc = 3.182446305284263;
        assert!((f.slope.half_width() - tc * (s2 / 10.0).sqrt()).abs() < 1e-12);
        assert!((f.intercept.half_width() - tc * (s2 * (0.2 + 0.4)).sqrt()).abs() < 1e-12);
        assert!(f.slope_p_value < 1e-3 && f.n == 5);
        assert!((f.predict(10.0) - 18.2).abs() < 1e-12);
        // A perfect line: zero-width intervals, not an error.
        let p = linear_fit(&x, &[1.0, 3.0, 5.0, 7.0, 9.0], 0.95).unwrap();
        assert_eq!((p.slope.value, p.intercept.value, p.r_squared), (2.0, 1.0, 1.0));
        assert!(p.slope.half_width() < 1e-12);
    }

    #[test]
    fn linear_fit_recovers_slope_from_noise() {
        let mut g = seeded(31);
        let x: Vec<f64> = (0..51).map(|i| i as f64).collect();
        let y: Vec<f64> = x.iter().map(|&x| 3.0 + 2.0 * x + 0.5 * normal(&mut g)).collect();
        let f = linear_fit(&x, &y, 0.95).unwrap();
        assert!(f.slope.contains(2.0) && f.intercept.contains(3.0), "{f:?}");
        // se(slope) = 0.5/√Sxx = 0.5/√11050 ≈ 0.0048: half width ≈ 0.0096.
        assert!((0.006..0.014).contains(&f.slope.half_width()), "{}", f.slope);
        assert!((0.2..0.4).contains(&f.intercept.half_width()), "{}", f.intercept);
        assert!(f.r_squared > 0.999 && (f.residual_sd - 0.5).abs() < 0.15, "{f:?}");
    }

    #[test]
    fn linear_fit_slope_coverage() {
        let mut g = seeded(32);
        let x: Vec<f64> = (0..12).map(|i| i as f64 * 0.5).collect();
        let mut covered = 0;
        let mut trend_detected = 0;
        for _ in 0..200 {
            let y: Vec<f64> = x.iter().map(|&x| -1.0 + 0.3 * x + normal(&mut g)).collect();
            let f = linear_fit(&x, &y, 0.95).unwrap();
            covered += f.slope.contains(0.3) as usize;
            trend_detected += f.slope.excludes_zero() as usize;
            assert_eq!(f.slope.excludes_zero(), f.slope_p_value < 0.05);
        }
        assert!((180..=198).contains(&covered), "coverage {covered} / 200");
        // Power of the trend test: se ≈ 1/√35.75 = 0.167, slope/se ≈ 1.8: ≈ 40 %.
        assert!((40..=130).contains(&trend_detected), "{trend_detected}");
    }

    #[test]
    fn power_law_recovers_exponent() {
        let mut g = seeded(33);
        let mut t: Vec<f64> = (1..=100).map(|i| i as f64 * 10.0).collect();
        let mut y: Vec<f64> = t.iter().map(|&t| 2.0 * libm::pow(t, 0.5) * libm::exp(0.02 * normal(&mut g))).collect();
        // Points that must be skipped.
        t.push(0.0);
        y.push(1.0);
        t.push(5.0);
        y.push(-1.0);
        let f = power_law_fit(&t, &y, 0.95).unwrap();
        assert_eq!((f.n_used, f.n_skipped), (100, 2));
        assert!(f.exponent.contains(0.5) && f.prefactor.contains(2.0), "{f:?}");
        assert!((f.exponent.value - 0.5).abs() < 0.01 && f.exponent.half_width() < 0.01, "{}", f.exponent);
        assert!(f.prefactor.lo < f.prefactor.value && f.prefactor.value < f.prefactor.hi);
        assert!(f.r_squared > 0.99 && f.r_squared_log > 0.99, "{f:?}");
        assert!((f.predict(400.0) / 40.0 - 1.0).abs() < 0.02);
    }

    #[test]
    fn log_fit_and_coarsening_comparison() {
        let mut g = seeded(34);
        let t: Vec<f64> = (1..=200).map(|i| i as f64 * 5.0).collect();
        let ylog: Vec<f64> = t.iter().map(|&t| 1.0 + 3.0 * libm::log(t) + 0.1 * normal(&mut g)).collect();
        let f = log_fit(&t, &ylog, 0.95).unwrap();
        assert!(f.slope.contains(3.0) && f.intercept.contains(1.0), "{f:?}");
        assert!(f.slope.half_width() < 0.05 && f.r_squared > 0.99);
        assert!((f.predict(100.0) - (1.0 + 3.0 * libm::log(100.0))).abs() < 0.05);
        let c = compare_coarsening(&t, &ylog, 0.95).unwrap();
        assert_eq!(c.preferred, CoarseningLaw::Logarithmic, "{c:?}");
        let ypow: Vec<f64> = t.iter().map(|&t| libm::pow(t, 0.7) * libm::exp(0.01 * normal(&mut g))).collect();
        let c = compare_coarsening(&t, &ypow, 0.95).unwrap();
        assert_eq!(c.preferred, CoarseningLaw::PowerLaw, "{c:?}");
        assert!(c.power.r_squared > c.log.r_squared + 0.02);
        assert!(c.power.exponent.contains(0.7));
    }

    #[test]
    fn three_points_are_enough() {
        // x = 0, 1, 2 around 1, y = 1, 3, 2 around 2: Sxx = 2, Sxy = 1,
        // Syy = 2, slope 1/2, intercept 2 − 1/2 = 3/2, R² = 1²/(2·2) = 1/4.
        let f = linear_fit(&[0.0, 1.0, 2.0], &[1.0, 3.0, 2.0], 0.95).unwrap();
        assert_eq!((f.slope.value, f.intercept.value, f.r_squared, f.n), (0.5, 1.5, 0.25, 3));
        // y = 2t on t = 1, 2, 4 (and two points the power law cannot use):
        // exponent 1, prefactor 2, R² = 1 in both units.
        let p = power_law_fit(&[1.0, 2.0, 4.0, 0.0, 3.0], &[2.0, 4.0, 8.0, 1.0, -1.0], 0.95).unwrap();
        assert_eq!((p.n_used, p.n_skipped), (3, 2));
        assert!((p.exponent.value - 1.0).abs() < 1e-12 && (p.prefactor.value - 2.0).abs() < 1e-12, "{p:?}");
        assert!((p.r_squared - 1.0).abs() < 1e-12 && (p.r_squared_log - 1.0).abs() < 1e-12, "{p:?}");
        // y = 1 + 2 ln t on t = 1, e, e² (t = 0 and −1 cannot be used).
        let e = std::f64::consts::E;
        let l = log_fit(&[0.0, 1.0, e, e * e, -1.0], &[5.0, 1.0, 3.0, 5.0, 0.0], 0.95).unwrap();
        assert_eq!((l.n_used, l.n_skipped), (3, 2));
        assert!((l.intercept.value - 1.0).abs() < 1e-12 && (l.slope.value - 2.0).abs() < 1e-12, "{l:?}");
    }

    #[test]
    fn the_power_law_residuals_are_in_the_units_of_y() {
        // y = t² + (0, 1, 0, −1) on t = 1..=4. The log-log line is fitted
        // first; R² then compares y with A t^b, not ln y with a line.
        let (t, y) = ([1.0, 2.0, 3.0, 4.0], [1.0, 5.0, 9.0, 15.0]);
        let p = power_law_fit(&t, &y, 0.95).unwrap();
        let (a, b) = (p.prefactor.value, p.exponent.value);
        let sse: f64 = t.iter().zip(&y).map(|(t, y)| (y - a * libm::pow(*t, b)).powi(2)).sum();
        // Σ(y − 7.5)² = 42.25 + 6.25 + 2.25 + 56.25 = 107.
        assert!((p.r_squared - (1.0 - sse / 107.0)).abs() < 1e-12, "{p:?} {sse}");
    }

    #[test]
    fn both_coarsening_laws_are_fitted_on_the_same_points() {
        // t = 0 and y = 0 are left out of both fits.
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [1.0, 1.0, 0.0, 2.0, 3.0, 4.0];
        let c = compare_coarsening(&t, &y, 0.95).unwrap();
        assert_eq!((c.power.n_used, c.log.n_used), (4, 4));
        assert_eq!((c.power.n_skipped, c.log.n_skipped), (2, 2));
    }

    #[test]
    fn sums_of_squares_that_overflow_or_vanish_make_the_fit_singular() {
        let y = [1.0, 2.0, 4.0, 3.0];
        // (x − mean)² overflows to ∞ for x, then for y, near 1e200; for x
        // spaced 1e-200 apart it underflows to 0.
        let huge = [-1e200, 0.0, 1e200, 2e200];
        assert_undetermined(linear_fit(&huge, &y, 0.95), "sums of squares");
        assert_undetermined(linear_fit(&y, &huge, 0.95), "sums of squares");
        assert_undetermined(linear_fit(&[0.0, 1e-200, 2e-200, 3e-200], &y, 0.95), "sums of squares");
    }

    #[test]
    fn fits_degenerate_inputs() {
        let x = [1.0, 2.0, 3.0, 4.0];
        assert_undetermined(linear_fit(&[], &[], 0.95), "0 point");
        assert_undetermined(linear_fit(&[1.0], &[1.0], 0.95), "at least 3");
        assert_undetermined(linear_fit(&[1.0, 2.0], &[1.0, 3.0], 0.95), "at least 3");
        assert_undetermined(linear_fit(&x, &[1.0, 2.0], 0.95), "values");
        assert_undetermined(linear_fit(&[2.0; 4], &x, 0.95), "singular");
        assert_undetermined(linear_fit(&x, &[5.0; 4], 0.95), "r² is undefined");
        assert_undetermined(linear_fit(&x, &[1.0, f64::NAN, 2.0, 3.0], 0.95), "non-finite");
        assert_undetermined(linear_fit(&x, &[f64::NAN; 4], 0.95), "non-finite");
        assert_undetermined(linear_fit(&x, &[1e300, -1e300, 1e300, -1e300], 0.95), "overflow");
        assert_undetermined(power_law_fit(&x, &[1.0, -2.0, 0.0, 3.0], 0.95), "at least 3");
        assert_undetermined(power_law_fit(&[0.0, 0.0, 0.0, 1.0], &x, 0.95), "at least 3");
        assert_undetermined(power_law_fit(&x, &[2.0; 4], 0.95), "log-log fit");
        assert_undetermined(power_law_fit(&x, &[f64::NAN; 4], 0.95), "non-finite");
        assert_undetermined(log_fit(&[-1.0, 0.0, 1.0, 2.0], &x, 0.95), "at least 3");
        assert_undetermined(log_fit(&x, &[7.0; 4], 0.95), "r² is undefined");
        assert_undetermined(compare_coarsening(&[], &[], 0.95), "at least 3");
    }

    #[test]
    fn a_perfect_line_has_a_slope_p_value_of_zero() {
        // The residuals vanish exactly, so does the slope's standard error,
        // and the t statistic would be infinite.
        let x = [0.0, 1.0, 2.0, 3.0, 4.0];
        let y = x.map(|x| 2.0 * x + 1.0);
        let f = linear_fit(&x, &y, 0.95).unwrap();
        assert_eq!((f.slope.value, f.slope.half_width(), f.r_squared), (2.0, 0.0, 1.0));
        assert_eq!(f.slope_p_value, 0.0);
    }

    #[test]
    fn power_law_r_squared_in_the_units_of_y_is_the_textbook_sum_to_the_bit() {
        // R² = 1 − SSE / Σ (y − ȳ)². The sum of squares about the mean is
        // written out here as the definition; Σ (y + ȳ)(y − ȳ) agrees with it
        // in exact arithmetic only, and differs in the last bits.
        for seed in 77..87 {
            let mut g = seeded(seed);
            let t: Vec<f64> = (1..=30).map(|i| i as f64 * 1.5).collect();
            let y: Vec<f64> = t.iter().map(|&t| 7.3 * libm::pow(t, 0.4) * (1.0 + 0.05 * normal(&mut g))).collect();
            let f = power_law_fit(&t, &y, 0.95).unwrap();
            let (a, b) = (f.prefactor.value, f.exponent.value);
            let my = y.iter().sum::<f64>() / y.len() as f64;
            let (mut sse, mut syy) = (0.0, 0.0);
            for (&ti, &yi) in t.iter().zip(&y) {
                let r = yi - a * libm::exp(b * libm::log(ti));
                sse += r * r;
                syy += (yi - my) * (yi - my);
            }
            let r2 = 1.0 - sse / syy;
            assert_eq!(f.r_squared.to_bits(), r2.to_bits(), "seed {seed}: {} vs {r2}", f.r_squared);
        }
    }

    #[test]
    fn both_coarsening_laws_leave_out_the_same_points() {
        // A zero-size point at t > 0 is left out of the power law (no
        // logarithm); the logarithmic law must be fitted on the same points.
        let t = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];
        let y = [0.0, 2.1, 2.9, 4.2, 4.8, 6.1];
        let c = compare_coarsening(&t, &y, 0.95).unwrap();
        assert_eq!((c.power.n_used, c.power.n_skipped, c.log.n_used, c.log.n_skipped), (5, 1, 5, 1));
        let alone = log_fit(&t[1..], &y[1..], 0.95).unwrap();
        assert_eq!((c.log.slope, c.log.intercept, c.log.r_squared), (alone.slope, alone.intercept, alone.r_squared));
    }
}
