//! Distribution functions: normal, Student-t, chi-squared, and the
//! regularized incomplete beta and gamma functions they rest on.
//!
//! Every transcendental is `libm`, so values are the same on every platform.
//! Accuracy, checked against 40-digit references in the tests: relative
//! error around 1e-13 for moderate parameters, degrading to about 1e-10 for
//! Student-t with 10^5 – 10^7 degrees of freedom (the continued fraction
//! cancels there; above 10^7 an expansion around the normal takes over),
//! which is far below any statistical resolution. The
//! functions are total on their documented domain; outside it they return
//! NaN, which the callers in `stats` never let escape (they validate first).

use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// Relative tolerance of the series and continued fractions.
const EPS: f64 = 1e-16;
/// Guard against division by zero in Lentz's algorithm.
const TINY: f64 = 1e-300;
/// Above this many degrees of freedom the Student-t functions use an
/// expansion around the normal: `ln B(ν/2, 1/2)` would lose digits to
/// cancellation, while the expansion error is below 1e-15.
const T_NORMAL_DF: f64 = 1e7;

/// `ln Γ(x)` for `x > 0`.
pub fn ln_gamma(x: f64) -> f64 {
    libm::lgamma(x)
}

/// `ln Γ(x) - [(x - 1/2) ln x - x + ln √(2π)]` for `x >= 20`, by its
/// asymptotic series (truncation error below 1e-17 there).
fn stirling_remainder(x: f64) -> f64 {
    let r = 1.0 / x;
    let r2 = r * r;
    r * (1.0 / 12.0 - r2 * (1.0 / 360.0 - r2 * (1.0 / 1260.0 - r2 * (1.0 / 1680.0 - r2 / 1188.0))))
}

/// `ln B(a, b)`. When the larger argument is at least 20, the difference
/// `ln Γ(big) - ln Γ(big + small)` is formed from Stirling's series rather
/// than by subtracting two large `ln Γ` values, which would lose about
/// `log10(big ln big)` digits (9 at `big = 5·10^6`, as in a Student-t with
/// `10^7` degrees of freedom).
fn ln_beta(a: f64, b: f64) -> f64 {
    let (big, small) = if a >= b { (a, b) } else { (b, a) };
    if big < 20.0 {
        return ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b);
    }
    let sum = big + small;
    let diff = -(big - 0.5) * libm::log1p(small / big) - small * libm::log(sum)
        + small
        + (stirling_remainder(big) - stirling_remainder(sum));
    ln_gamma(small) + diff
}

/// The regularized incomplete beta function `I_x(a, b)` for `a, b > 0` and
/// `x` in [0, 1]: the CDF at `x` of a Beta(a, b) variable.
pub fn beta_inc(a: f64, b: f64, x: f64) -> f64 {
    beta_inc_xy(a, b, x, 1.0 - x)
}

/// `I_x(a, b)` with `y = 1 - x` supplied by the caller, who may know it more
/// accurately than `1 - x` would give.
pub(crate) fn beta_inc_xy(a: f64, b: f64, x: f64, y: f64) -> f64 {
    if !(a > 0.0 && b > 0.0) || x.is_nan() || y.is_nan() {
        return f64::NAN;
    }
    if x <= 0.0 {
        return 0.0;
    }
    if y <= 0.0 {
        return 1.0;
    }
    // ln x from y when x is near 1 (and vice versa): the small one is accurate.
    let ln_x = if x > 0.5 { libm::log1p(-y) } else { libm::log(x) };
    let ln_y = if y > 0.5 { libm::log1p(-x) } else { libm::log(y) };
    let front = libm::exp(a * ln_x + b * ln_y - ln_beta(a, b));
    if x < (a + 1.0) / (a + b + 2.0) { front * beta_cf(a, b, x, y) / a } else { 1.0 - front * beta_cf(b, a, y, x) / b }
}

/// The continued fraction of `I_x(a, b)` (modified Lentz; Numerical Recipes
/// `betacf`), `y = 1 - x`: O(√max(a, b)) terms where it is used, at most 10^7.
fn beta_cf(a: f64, b: f64, x: f64, y: f64) -> f64 {
    let max_iter = 1000 + (10.0 * libm::sqrt(a.max(b))).min(1e7) as usize;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    // 1 - (a+b) x / (a+1); for x near 1 this cancels, so use y instead.
    let mut d = if x > 0.5 { (1.0 - b + qab * y) / qap } else { 1.0 - qab * x / qap };
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=max_iter {
        let m = m as f64;
        let m2 = 2.0 * m;
        // One modified-Lentz step with coefficient aa: the factor for h.
        let mut lentz = |aa: f64| {
            d = 1.0 + aa * d;
            if d.abs() < TINY {
                d = TINY;
            }
            c = 1.0 + aa / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            d * c
        };
        h *= lentz(m * (b - m) * x / ((qam + m2) * (a + m2)));
        let del = lentz(-(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)));
        h *= del;
        if (del - 1.0).abs() < EPS {
            break;
        }
    }
    h
}

/// The regularized incomplete gamma functions `(P(a, x), Q(a, x))` for
/// `a > 0`, `x >= 0` (series below `a + 1`, continued fraction above).
pub fn gamma_inc(a: f64, x: f64) -> (f64, f64) {
    if a.is_nan() || x.is_nan() || a <= 0.0 || x < 0.0 {
        return (f64::NAN, f64::NAN);
    }
    if x == 0.0 {
        return (0.0, 1.0);
    }
    if x == f64::INFINITY {
        return (1.0, 0.0);
    }
    let front = libm::exp(-x + a * libm::log(x) - ln_gamma(a));
    let max_iter = 1000 + (10.0 * libm::sqrt(a)).min(1e7) as usize;
    if x < a + 1.0 {
        let mut ap = a;
        let mut del = 1.0 / a;
        let mut sum = del;
        for _ in 0..max_iter {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * EPS {
                break;
            }
        }
        let p = sum * front;
        (p, 1.0 - p)
    } else {
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..=max_iter {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < EPS {
                break;
            }
        }
        let q = front * h;
        (1.0 - q, q)
    }
}

/// The standard normal CDF `Φ(x)`.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x * FRAC_1_SQRT_2)
}

/// The standard normal quantile `Φ⁻¹(p)` for `p` in (0, 1) (±∞ at 0 and 1).
///
/// Acklam's rational approximation, polished by two Halley steps on the
/// `libm` CDF; computed in the lower half and mirrored (`1 - p` is exact for
/// `p >= 1/2`).
#[allow(clippy::excessive_precision)] // Acklam's coefficients as published
pub fn normal_quantile(p: f64) -> f64 {
    if p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p > 0.5 {
        return -normal_quantile(1.0 - p);
    }
    if p == 0.0 {
        return f64::NEG_INFINITY;
    }
    const A: [f64; 6] = [
        -3.969683028665376e+01,
        2.209460984245205e+02,
        -2.759285104469687e+02,
        1.383577518672690e+02,
        -3.066479806614716e+01,
        2.506628277459239e+00,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e+01,
        1.615858368580409e+02,
        -1.556989798598866e+02,
        6.680131188771972e+01,
        -1.328068155288572e+01,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-03,
        -3.223964580411365e-01,
        -2.400758277161838e+00,
        -2.549732539343734e+00,
        4.374664141464968e+00,
        2.938163982698783e+00,
    ];
    const D: [f64; 4] = [7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00];
    let mut x = if p < 0.02425 {
        let q = libm::sqrt(-2.0 * libm::log(p));
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    for _ in 0..2 {
        let e = normal_cdf(x) - p;
        let u = e * libm::sqrt(2.0 * PI) * libm::exp(0.5 * x * x);
        x -= u / (1.0 + 0.5 * x * u);
    }
    x
}

/// The two-sided critical value `z` with `P(|Z| > z) = 1 - level` for a
/// standard normal `Z`, `level` in (0, 1).
pub fn normal_critical(level: f64) -> f64 {
    -normal_quantile(0.5 * (1.0 - level))
}

/// The Student-t CDF `P(T <= t)` with `df > 0` degrees of freedom (`df` may
/// be fractional, as in Welch's test).
pub fn student_t_cdf(t: f64, df: f64) -> f64 {
    if t.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    let tail = 0.5 * student_t_two_sided(t, df); // P(T > |t|)
    if t > 0.0 { 1.0 - tail } else { tail }
}

/// The two-sided tail probability `P(|T| >= |t|)` of a Student-t variable
/// with `df > 0` degrees of freedom: the p-value of a two-sided t test.
pub fn student_t_two_sided(t: f64, df: f64) -> f64 {
    if t.is_nan() || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    if t.is_infinite() {
        return 0.0;
    }
    if df > T_NORMAL_DF {
        // A first-order correction to the normal (error O(1/df²)).
        let z = t.abs() * (1.0 - 0.25 / df) / libm::sqrt(1.0 + t * t / (2.0 * df));
        return libm::erfc(z * FRAC_1_SQRT_2);
    }
    let t2 = t * t;
    let s = df + t2;
    beta_inc_xy(0.5 * df, 0.5, df / s, t2 / s)
}

/// The Student-t quantile: `t` with `P(T <= t) = q`, `q` in (0, 1), `df > 0`.
pub fn student_t_quantile(q: f64, df: f64) -> f64 {
    if !(0.0..=1.0).contains(&q) || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    if q == 0.5 {
        return 0.0;
    }
    let (tail2, sign) = if q > 0.5 { (2.0 * (1.0 - q), 1.0) } else { (2.0 * q, -1.0) };
    sign * t_two_sided_inverse(tail2, df)
}

/// The two-sided critical value `t` with `P(|T| > t) = 1 - level`, `level`
/// in (0, 1), for `df > 0` degrees of freedom.
pub fn student_t_critical(level: f64, df: f64) -> f64 {
    if !(level > 0.0 && level < 1.0) || df.is_nan() || df <= 0.0 {
        return f64::NAN;
    }
    t_two_sided_inverse(1.0 - level, df)
}

/// `x > 0` with `P(|T| > x) = alpha`, `alpha` in (0, 1].
fn t_two_sided_inverse(alpha: f64, df: f64) -> f64 {
    if alpha <= 0.0 {
        return f64::INFINITY;
    }
    if alpha >= 1.0 {
        return 0.0;
    }
    if df > T_NORMAL_DF {
        // Cornish–Fisher expansion to O(1/df²); its error is O(1/df³).
        let z = normal_critical(1.0 - alpha);
        let (z3, z5) = (z * z * z, z * z * z * z * z);
        return z + (z3 + z) / (4.0 * df) + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * df * df);
    }
    // P(|T| > x) decreases in x: bracket, then bisect to full precision.
    let mut lo = 0.0;
    let mut hi = 1.0;
    while student_t_two_sided(hi, df) > alpha {
        lo = hi;
        hi *= 2.0;
        if hi > 1e300 {
            return f64::INFINITY;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if student_t_two_sided(mid, df) > alpha {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The chi-squared survival function `P(X > x)` with `k > 0` degrees of
/// freedom: the p-value of a chi-squared test.
pub fn chi_squared_sf(x: f64, k: f64) -> f64 {
    if x <= 0.0 {
        return if x.is_nan() { f64::NAN } else { 1.0 };
    }
    gamma_inc(0.5 * k, 0.5 * x).1
}

/// `x` in [0, 1] with `I_x(a, b) = q` (`I` increases in `x`), by bisection.
pub(crate) fn beta_inc_inverse(a: f64, b: f64, q: f64) -> f64 {
    if q <= 0.0 {
        return 0.0;
    }
    if q >= 1.0 {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..1100 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if beta_inc(a, b, mid) < q {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
#[allow(clippy::excessive_precision)] // reference values as computed
mod tests {
    use super::*;

    #[track_caller]
    fn close(a: f64, b: f64, rel: f64) {
        assert!((a - b).abs() <= rel * b.abs().max(1e-300), "{a} vs {b} (rel {})", (a - b).abs() / b.abs());
    }

    #[test]
    fn normal_matches_tables() {
        close(normal_quantile(0.975), 1.959963984540054, 1e-14);
        close(normal_quantile(0.995), 2.5758293035489004, 1e-14);
        close(normal_quantile(0.5 + 0.6826894921370859 / 2.0), 1.0, 1e-12);
        close(normal_quantile(1e-10), -6.361340902404056, 1e-12);
        close(normal_quantile(0.3), -0.5244005127080407, 1e-13);
        close(normal_cdf(1.96), 0.9750021048517795, 1e-14);
        close(normal_cdf(-3.0), 0.0013498980316300946, 1e-13);
        close(normal_critical(0.95), 1.959963984540054, 1e-14);
        assert_eq!(normal_quantile(0.5), 0.0);
        assert!(normal_quantile(1.5).is_nan());
    }

    #[test]
    fn student_t_matches_closed_forms() {
        for &q in &[0.6, 0.9, 0.975, 0.995, 0.9995, 0.05, 0.001] {
            // df = 1 is Cauchy, df = 2 has a closed form.
            close(student_t_quantile(q, 1.0), libm::tan(PI * (q - 0.5)), 1e-12);
            close(student_t_quantile(q, 2.0), (2.0 * q - 1.0) / libm::sqrt(2.0 * q * (1.0 - q)), 1e-12);
        }
        for &t in &[-7.0, -1.3, 0.2, 2.449489742783178, 10.0] {
            let s3 = libm::sqrt(3.0);
            let cdf3 = 0.5 + (t / (s3 * (1.0 + t * t / 3.0)) + libm::atan(t / s3)) / PI;
            close(student_t_cdf(t, 3.0), cdf3, 1e-13);
            close(student_t_cdf(t, 1.0), 0.5 + libm::atan(t) / PI, 1e-13);
        }
        // Tabulated two-sided 95 % critical values.
        close(student_t_critical(0.95, 4.0), 2.7764451051977987, 1e-12);
        close(student_t_critical(0.95, 10.0), 2.2281388519862735, 1e-12);
        close(student_t_critical(0.95, 30.0), 2.0422724563012373, 1e-12);
        close(student_t_critical(0.99, 1.0), 63.65674116287399, 1e-12);
        // Reference values (40-digit arithmetic), across the switch to the
        // expansion at 10^7 degrees of freedom and at fractional df.
        for &(df, crit, p2) in &[
            (10.0, 2.2281388519862747, 0.07338803477074037),
            (1e3, 1.962339080826408485, 0.045770346493251640),
            (1e5, 1.9599877075346096, 0.045502963457506463),
            (0.999e7, 1.9599642220046701, 0.045500290918865462),
            (1.001e7, 1.9599642215302153, 0.045500290864874436),
            (1e9, 1.9599639869123255, 0.045500264166313247),
        ] {
            close(student_t_critical(0.95, df), crit, 1e-10);
            close(student_t_two_sided(2.0, df), p2, 1e-9);
        }
        close(student_t_critical(0.95, 0.5), 164.55767348048853, 1e-12);
        close(student_t_critical(0.95, 3.7), 2.8675207071911895, 1e-13);
        close(student_t_critical(0.95, 1e4), 1.9602012398906263, 1e-12);
        // Round trip at fractional df.
        let t = student_t_quantile(0.9, 7.3);
        close(student_t_cdf(t, 7.3), 0.9, 1e-13);
        assert!(student_t_quantile(0.9, 0.0).is_nan());
    }

    #[test]
    fn student_t_functions_outside_their_domain_are_nan() {
        let bad = [
            (f64::NAN, 3.0),
            (1.0, f64::NAN),
            (1.0, 0.0),
            (1.0, -2.0),
            (f64::INFINITY, 0.0),
            (f64::INFINITY, f64::NAN),
        ];
        for (t, df) in bad {
            assert!(student_t_cdf(t, df).is_nan(), "cdf {t} {df}");
            assert!(student_t_two_sided(t, df).is_nan(), "two-sided {t} {df}");
        }
        for (q, df) in [(f64::NAN, 3.0), (1.5, 3.0), (-0.5, 3.0), (0.9, 0.0), (0.9, f64::NAN)] {
            assert!(student_t_quantile(q, df).is_nan(), "quantile {q} {df}");
        }
        for (level, df) in [(0.0, 3.0), (1.0, 3.0), (1.5, 3.0), (f64::NAN, 3.0), (0.95, 0.0), (0.95, f64::NAN)] {
            assert!(student_t_critical(level, df).is_nan(), "critical {level} {df}");
        }
        // The edges of the domain.
        assert_eq!(student_t_cdf(0.0, 3.0), 0.5);
        assert_eq!(student_t_two_sided(f64::INFINITY, 3.0), 0.0);
        assert_eq!(student_t_quantile(0.5, 3.0), 0.0);
    }

    #[test]
    fn student_t_critical_above_the_expansion_switch_to_the_last_digits() {
        // Cornish–Fisher to O(1/df²) at df = 1.001·10^7: the first omitted
        // term is about 3e-21, so the result is the 40-digit reference value
        // to rounding. The O(1/df²) term itself is 7.7e-15 of it.
        close(student_t_critical(0.95, 1.001e7), 1.9599642215302153, 1.5e-15);
    }

    #[test]
    fn student_t_critical_far_in_the_cauchy_tail() {
        // df = 1: P(|T| > x) = 1 − (2/π) atan x, so the critical value for
        // 1 − level = 2^-40 (exact) is cot(π 2^-41) (40-digit arithmetic),
        // 7·10^11, far beyond the bracket [0, 1] the search starts from (it
        // doubles the bracket 40 times).
        close(student_t_critical(1.0 - 2f64.powi(-40), 1.0), 699970842190.2659479, 1e-10);
    }

    #[test]
    fn ln_beta_paths_agree() {
        // Where ln Γ is small both paths are accurate; they must agree.
        for &(a, b) in &[(20.0, 0.5), (30.0, 2.5), (25.0, 25.0), (0.7, 40.0), (100.0, 3.0)] {
            let direct = ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b);
            assert!((ln_beta(a, b) - direct).abs() < 2e-13, "{a} {b}: {} vs {direct}", ln_beta(a, b));
        }
        // B(a, 1) = 1/a exactly, for any size.
        for &a in &[20.0, 1e3, 5e6, 1e12] {
            close(ln_beta(a, 1.0), -libm::log(a), 1e-14);
        }
        // B(a, 1/2) ≈ √(π/a) (1 + 1/(8a)) for large a.
        let a = 5e6;
        close(ln_beta(a, 0.5), 0.5 * libm::log(PI / a) + 1.0 / (8.0 * a), 1e-14);
    }

    #[test]
    fn stirling_remainder_matches_reference_values() {
        // ln Γ(x) − ((x − 1/2) ln x − x + ln √(2π)) in 40-digit arithmetic.
        // At x = 20 the first omitted term, 691/(360360 x^11), is 1e-17.
        close(stirling_remainder(20.0), 0.004166319691996922457, 1e-14);
        close(stirling_remainder(30.0), 0.002777674929752693604, 1e-14);
        close(stirling_remainder(100.0), 0.0008333305556349146834, 1e-14);
    }

    #[test]
    fn incomplete_beta_outside_its_domain_is_nan() {
        assert!(beta_inc(0.0, 1.0, 0.5).is_nan());
        assert!(beta_inc(2.0, 0.0, 0.5).is_nan());
        assert!(beta_inc(2.0, -1.0, 0.5).is_nan());
        assert!(beta_inc(2.0, 3.0, f64::NAN).is_nan());
        // A NaN complement is NaN too, whatever x is.
        assert!(beta_inc_xy(2.0, 3.0, 0.0, f64::NAN).is_nan());
        assert!(beta_inc_xy(2.0, 3.0, f64::NAN, 0.0).is_nan());
    }

    #[test]
    fn incomplete_gamma_edges_and_reference_values() {
        // Outside the domain: NaN (a = −1/2 has a finite ln Γ, so only the
        // check makes it NaN).
        for (a, x) in [(f64::NAN, 1.0), (1.0, f64::NAN), (0.0, 1.0), (-0.5, 0.5), (1.0, -1.0)] {
            let (p, q) = gamma_inc(a, x);
            assert!(p.is_nan() && q.is_nan(), "{a} {x}: {p} {q}");
        }
        assert_eq!(gamma_inc(2.0, 0.0), (0.0, 1.0));
        assert_eq!(gamma_inc(2.0, f64::INFINITY), (1.0, 0.0));
        // (P, Q) in 40-digit arithmetic, by the series (x < a + 1) and by the
        // continued fraction. At a = x = 10^6 the series needs about 8600
        // terms (they shrink like exp(−k²/2a)), within 1000 + 10√a; there
        // the prefactor exp(−x + a ln x − ln Γ(a)) holds about 9 digits.
        for (a, x, p_ref, q_ref, rel) in [
            (2.5, 1.0, 0.1508549639153903638, 0.8491450360846096362, 1e-14),
            (1.0, 20.0, 0.9999999979388463776, 2.061153622438557828e-9, 1e-14),
            (1e4, 1e4, 0.5013298083399552004, 0.4986701916600447996, 1e-10),
            (1e6, 1e6, 0.5001329807608725912, 0.4998670192391274088, 1e-8),
            (1e6, 1.002e6, 0.9771959041012301372, 0.02280409589876986276, 1e-8),
        ] {
            let (p, q) = gamma_inc(a, x);
            close(p, p_ref, rel);
            close(q, q_ref, rel);
        }
    }

    #[test]
    fn incomplete_beta_and_gamma_identities() {
        for &(a, b, x) in &[(2.0, 3.0, 0.3), (0.5, 0.5, 0.9), (50.0, 20.0, 0.7), (1e4, 3e4, 0.26)] {
            close(beta_inc(a, b, x) + beta_inc(b, a, 1.0 - x), 1.0, 1e-12);
        }
        close(beta_inc(1.0, 1.0, 0.37), 0.37, 1e-14);
        // I_{1/2}(a, a) = 1/2 by symmetry. x = 1/2 is the switch between the
        // two continued fractions, where they converge slowest: here in more
        // than 1000 terms, within the limit of 1000 + 10√a.
        close(beta_inc(1e8, 1e8, 0.5), 0.5, 1e-6);
        close(beta_inc(3.0, 1.0, 0.5), 0.125, 1e-14);
        close(beta_inc(2.0, 3.0, 0.4), 0.5248, 1e-13); // 1 - Σ_{k<2} C(4,k) .4^k .6^(4-k)
        close(beta_inc_inverse(2.0, 3.0, 0.5248), 0.4, 1e-12);
        // Chi-squared: df = 2 is exponential; the 95 % point of df = 1.
        for &x in &[0.1, 1.0, 5.0, 40.0] {
            close(chi_squared_sf(x, 2.0), libm::exp(-x / 2.0), 1e-13);
        }
        close(chi_squared_sf(3.841458820694124, 1.0), 0.05, 1e-12);
        close(chi_squared_sf(18.307038053275146, 10.0), 0.05, 1e-12);
        close(chi_squared_sf(12.5, 7.0), 0.08526927515826928, 1e-13);
        assert_eq!(chi_squared_sf(0.0, 3.0), 1.0);
        let (p, q) = gamma_inc(3.0, 2.0);
        close(p + q, 1.0, 1e-15);
        close(q, libm::exp(-2.0) * (1.0 + 2.0 + 2.0), 1e-13); // Poisson(2) P(N < 3)
    }

    #[test]
    fn ln_beta_takes_the_stirling_path_from_a_larger_argument_of_20_on() {
        let direct = |a: f64, b: f64| ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b);
        let below = libm::nextafter(20.0, 0.0);
        for small in [0.5, 1.5, 3.25, 7.0] {
            // Below 20 the value is the direct difference, to the bit.
            assert_eq!(ln_beta(below, small).to_bits(), direct(below, small).to_bits(), "{small}");
            assert_eq!(ln_beta(small, below).to_bits(), direct(small, below).to_bits(), "{small}");
            // From 20 on it is Stirling's, which differs from the direct
            // difference in the last digits (and is the accurate one).
            assert_ne!(ln_beta(20.0, small).to_bits(), direct(20.0, small).to_bits(), "{small}");
            assert!((ln_beta(20.0, small) - direct(20.0, small)).abs() < 1e-14, "{small}");
        }
    }

    /// `v` moved by `k` ulps (up for `k > 0`).
    fn ulps(v: f64, k: i32) -> f64 {
        let toward = if k > 0 { f64::INFINITY } else { f64::NEG_INFINITY };
        (0..k.unsigned_abs()).fold(v, |v, _| libm::nextafter(v, toward))
    }

    #[test]
    fn incomplete_beta_takes_the_smaller_of_x_and_y_as_exact() {
        // The caller passes y = 1 − x as well because it may know the smaller of the two better
        // than 1 − x would give it (Student-t: t²/(ν + t²)). Only the smaller one enters then: the
        // log of the larger is log1p of the smaller, and the continued fraction runs in the
        // smaller. So moving the larger by a few ulps changes no bit, and the value is I at the
        // smaller one (40 digits: mpmath betainc(a, b, 0, x, regularized=True), x = 1 − y for
        // the last two). At x = 1/2 (or y = 1/2) with the other just above 1/2, the one at 1/2
        // is the smaller.
        let half_up = ulps(0.5, 1);
        // (a, b, the smaller is x, smaller, larger, I)
        for (a, b, small_is_x, small, large, reference) in [
            // The fraction in x: x < (a + 1)/(a + b + 2).
            (24.0, 20.0, true, 0.5, half_up, 0.2711920059282419970259),
            (12.0, 30.0, true, 0.25, 0.75, 0.3176656858192169505634),
            // The fraction in y.
            (20.0, 24.0, false, 0.5, half_up, 0.7288079940717580029741),
            (40.0, 10.0, false, 0.2, 0.8, 0.4717042143266136718282),
        ] {
            let at =
                |large: f64| if small_is_x { beta_inc_xy(a, b, small, large) } else { beta_inc_xy(a, b, large, small) };
            let value = at(large);
            close(value, reference, 1e-13);
            // Next to 1/2 only upward, so that the larger stays above 1/2.
            let moves: &[i32] = if large == half_up { &[1, 2, 3] } else { &[-2, -1, 1, 2] };
            for &k in moves {
                assert_eq!(at(ulps(large, k)).to_bits(), value.to_bits(), "{a} {b} {small} {k}");
            }
        }
    }

    #[test]
    fn student_t_near_zero_keeps_its_distance_from_one_half() {
        // For |t| ≪ √ν the beta argument x = ν/(ν + t²) is 1 or next to it, and only
        // y = t²/(ν + t²) still carries t. 40 digits: 1/2 + atan(t)/π for ν = 1, else mpmath
        // 1 − betainc(1/2, ν/2, 0, t²/(ν + t²), regularized=True) for the two-sided p-value.
        close(student_t_cdf(1e-10, 1.0), 0.5000000000318309886184, 1e-15);
        close(student_t_cdf(-1e-10, 1.0), 0.4999999999681690113816, 1e-15);
        close(student_t_two_sided(1e-10, 3.0), 0.9999999999264894806104, 1e-15);
        close(student_t_cdf(1e-6, 3.0), 0.5000003675525969477797, 1e-15);
        close(student_t_two_sided(1e-6, 7.3), 0.9999992288968349023143, 1e-15);
    }

    #[test]
    fn incomplete_beta_and_its_mirror_share_one_continued_fraction() {
        // I_x(a, b) = 1 − I_y(b, a). The fraction runs in x while x < (a + 1)/(a + b + 2) and
        // in y from there on, including the switch point itself; the other side is 1 minus the
        // same fraction, so the identity holds to the bit with the fraction's side subtracted.
        let check = |a: f64, b: f64, x: f64, in_x: bool| {
            let y = 1.0 - x;
            let (direct, mirror) = (beta_inc_xy(a, b, x, y), beta_inc_xy(b, a, y, x));
            if in_x {
                assert_eq!(mirror.to_bits(), (1.0 - direct).to_bits(), "{a} {b} {x}: {direct} {mirror}");
            } else {
                assert_eq!(direct.to_bits(), (1.0 - mirror).to_bits(), "{a} {b} {x}: {direct} {mirror}");
            }
        };
        // (a, b, x, the fraction runs in x); 0.35, 0.3, 0.4 and 0.37 are above a/(a + b + 2).
        for (a, b, x, in_x) in [
            (2.0, 3.0, 0.2, true),
            (2.0, 3.0, 0.35, true),
            (2.0, 3.0, 0.6, false),
            (0.5, 0.5, 0.3, true),
            (1.0, 1.0, 0.4, true),
            (5.0, 8.0, 0.37, true),
            (5.0, 8.0, 0.45, false),
        ] {
            check(a, b, x, in_x);
        }
        // At the switch point (where 1 − x is also below the mirror's switch point).
        for (a, b) in [(7.5, 2.25), (4.0, 0.5), (12.0, 2.25), (1.5, 5.0), (6.5, 17.0)] {
            check(a, b, (a + 1.0) / (a + b + 2.0), false);
        }
    }

    #[test]
    fn continued_fraction_steps_over_a_vanishing_denominator() {
        // Lentz's method replaces a zero first denominator, a zero d or a zero c by TINY and goes
        // on. Where beta_inc_xy runs the fraction none of them vanishes for moderate a and b (a
        // zero first denominator needs a, b ≳ 5·10^15), but the fraction also converges beyond
        // that switch point, and there they vanish at simple arguments: 1 − (a + b)x/(a + 1) at
        // (1, 3, 1/2), d in the first step at (1, 4, 1/2), c in the first step at (3, 17, 1/2).
        // With an integer b the fraction ends after b steps. The fraction is
        // I_x(a, b) a B(a, b)/(x^a y^b) (40 digits, mpmath); past the switch it cancels some.
        close(beta_cf(1.0, 3.0, 0.5, 0.5), 14.0 / 3.0, 1e-15);
        close(beta_cf(1.0, 4.0, 0.5, 0.5), 7.5, 1e-15);
        close(beta_cf(3.0, 17.0, 0.5, 0.5), 1081.727554179566563467, 1e-12);
    }

    #[test]
    fn incomplete_beta_and_gamma_below_a_hundredth_match_reference_values() {
        // There 10√max(a, b) < 1: the term budget is the base 1000 alone. 40 digits: mpmath
        // betainc(a, b, 0, x, regularized=True), gammainc(a, 0, x, regularized=True) and
        // gammainc(a, x, inf, regularized=True).
        for (a, b, x, reference) in [
            (0.005, 0.005, 0.3, 0.4978969194461285509986),
            (0.002, 0.008, 0.9, 0.8034813934763538308188),
            (0.004, 0.001, 0.05, 0.1976593573321854979784),
        ] {
            close(beta_inc(a, b, x), reference, 1e-13);
        }
        // The series (x < a + 1), then the fraction.
        for (a, x, p_ref, q_ref) in [
            (0.001, 0.5, 0.9994399333435292501113, 0.0005600666564707498886849),
            (0.005, 0.02, 0.983346666449304594755, 0.01665333355069540524498),
            (0.001, 3.0, 0.9999869268601987862574, 0.00001307313980121374256866),
        ] {
            let (p, q) = gamma_inc(a, x);
            close(p, p_ref, 1e-14);
            close(q, q_ref, 1e-12);
        }
    }

    #[test]
    fn incomplete_gamma_of_a_nan_shape_is_nan_at_both_ends_of_the_range_too() {
        // x = 0 and x = ∞ have closed answers, (0, 1) and (1, 0), but only for a valid a.
        for x in [0.0, f64::INFINITY] {
            let (p, q) = gamma_inc(f64::NAN, x);
            assert!(p.is_nan() && q.is_nan(), "{x}: {p} {q}");
        }
        assert!(chi_squared_sf(f64::INFINITY, f64::NAN).is_nan());
    }

    #[test]
    fn incomplete_gamma_takes_the_series_below_a_plus_one_and_the_fraction_from_there() {
        // From x = a + 1 on, Q is the continued fraction, with its full relative precision, which
        // 1 − P from the series would not have where Q is small (40 digits: mpmath
        // gammainc(a, x, inf, regularized=True)).
        let at_a_plus_one =
            [(2f64.powi(-20), 2.092206932397089913384e-7), (2f64.powi(-10), 0.0002141054588692675161338)];
        for (a, q_ref) in at_a_plus_one {
            close(gamma_inc(a, a + 1.0).1, q_ref, 1e-14);
        }
        // Below a + 1 (here from a on), P is the series and Q is 1 − P, to the bit
        // (40 digits: mpmath gammainc(a, 0, x, regularized=True)).
        for (a, x, p_ref) in [
            (0.05, 1.0, 0.9884763470514600884927),
            (0.5, 1.25, 0.8861537019933419497214),
            (0.01, 0.5, 0.994373243806032815853),
            (0.125, 0.5, 0.9260542222853471225378),
            (2.0, 2.9, 0.7854094417800117926108),
        ] {
            let (p, q) = gamma_inc(a, x);
            close(p, p_ref, 1e-14);
            assert_eq!(q.to_bits(), (1.0 - p).to_bits(), "{a} {x}");
        }
    }

    /// `P(a, x)` by the series as documented: up to and including the first term below EPS
    /// times the partial sum.
    fn gamma_series_p(a: f64, x: f64) -> f64 {
        let (mut ap, mut term) = (a, 1.0 / a);
        let mut sum = term;
        loop {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term < sum * EPS {
                break;
            }
        }
        libm::exp(-x + a * libm::log(x) - ln_gamma(a)) * sum
    }

    #[test]
    fn incomplete_gamma_series_stops_at_the_first_term_below_eps_of_the_sum() {
        // The stopping rule is relative to the partial sum, and the terms after it still move
        // its last bits where they shrink slowly (x near a, a large). At the last two x (found
        // by search) one term equals EPS times the partial sum to the bit: it is not below, so
        // the series goes on to the next term, which moves the sum by an ulp.
        for (a, x) in [(1e4, 1e4), (300.0, 280.0), (1905.0, 1853.7208250447889), (1556.0, 1388.858532869274)] {
            assert_eq!(gamma_inc(a, x).0.to_bits(), gamma_series_p(a, x).to_bits(), "{a} {x}");
        }
    }

    #[test]
    fn normal_quantile_lands_on_the_nearest_double_where_halley_does() {
        // Two Halley steps x −= u/(1 + x u/2) on Acklam's start land within an ulp of the
        // quantile. At these p they land on the correctly rounded one (40 digits: mpmath
        // −√2 erfinv(1 − 2p)), while a Newton step, or Halley's with the sign of x u/2 flipped,
        // ends an ulp away (elsewhere it can be the other way round: they are as accurate, but
        // this is the documented polish).
        for (p, x) in [
            (0.00026, -3.470236645236638422488),
            (0.0022225, -2.844723425576161501303),
            (0.0158075, -2.149244795985738587687),
            (0.024985, -1.960220700362013605281),
            (0.029045, -1.89501812850594729735),
        ] {
            assert_eq!(normal_quantile(p), x, "{p}");
        }
    }

    #[test]
    fn student_t_at_ten_million_degrees_of_freedom_is_still_the_beta_function() {
        // The expansion around the normal takes over above T_NORMAL_DF, not at it: at 10^7
        // itself the p-value is I_x(ν/2, 1/2) (3e-10 from the true value there, where the
        // expansion would be closer), and the critical value is the root of that p-value.
        let df = T_NORMAL_DF;
        for t in [0.5, 2.0, 3.7] {
            let (t2, s) = (t * t, df + t * t);
            assert_eq!(
                student_t_two_sided(t, df).to_bits(),
                beta_inc_xy(0.5 * df, 0.5, df / s, t2 / s).to_bits(),
                "{t}"
            );
        }
        let c = student_t_critical(0.95, df);
        let (below, above) = (student_t_two_sided(c * (1.0 - 1e-13), df), student_t_two_sided(c * (1.0 + 1e-13), df));
        assert!(below > 0.05 && above < 0.05, "{c}: {below} {above}");
    }

    #[test]
    fn student_t_critical_just_above_the_switch_has_the_second_order_term() {
        // Cornish–Fisher to O(1/ν²): (5z⁵ + 16z³ + 3z)/(96ν²) is 1e-15 to 3e-15 of the value at
        // ν = 10^7 + 1, so the result is the reference to an ulp or two. Reference: the expansion
        // (Abramowitz & Stegun 26.7.5) to O(1/ν⁴) in 45 digits, for z at the level as passed
        // (1 − (1 − level) in doubles). At level 0.01, z itself is good to ~1e-14 only (near
        // p = 1/2 the quantile is ill-conditioned).
        for (level, df, reference, rel) in [
            (0.95, 1.0000001e7, 1.959964221767181387734, 3e-16),
            (0.5, 1.0000001e7, 0.6744897747295726992821, 3e-16),
            (0.95, 1.001e7, 1.959964221530214921187, 3e-16),
            (0.01, 1.0000001e7, 0.01253346982145520597374, 1e-14),
        ] {
            close(student_t_critical(level, df), reference, rel);
        }
    }

    #[test]
    fn student_t_critical_is_at_most_a_point_whose_p_value_is_the_level() {
        // The critical value is the least t with P(|T| > t) <= 1 − level. Taking 1 − level to be
        // the p-value at a point the search visits (an end of the bracket [2^(k−1), 2^k] or a
        // midpoint of the bisection), that point is such a t, so the result may not exceed it;
        // the p-value's last digits wobble, so the crossing is not sharp there.
        for (df, t) in [(1.0, 1.0), (7.0, 1.0), (1.0, 0.5), (2.0, 0.75), (3.0, 0.125), (10.0, 1.5), (30.0, 0.25)] {
            let alpha = student_t_two_sided(t, df);
            let level = 1.0 - alpha;
            assert_eq!(1.0 - level, alpha);
            let c = student_t_critical(level, df);
            assert!(c <= t, "{df} {t}: {c}");
        }
    }

    #[test]
    fn beta_inc_inverse_is_at_most_a_point_whose_value_is_q() {
        // The inverse is the least x with I_x(a, b) >= q; with q the value at a midpoint of the
        // bisection, that midpoint is such an x.
        let midpoints = [(2.0, 3.0, 0.75), (0.5, 0.5, 0.5), (3.0, 12.0, 0.125), (30.0, 20.0, 0.375), (1.5, 7.0, 0.625)];
        for (a, b, x) in midpoints {
            let inverse = beta_inc_inverse(a, b, beta_inc(a, b, x));
            assert!(inverse <= x, "{a} {b} {x}: {inverse}");
        }
    }

    #[test]
    fn incomplete_gamma_of_a_huge_shape_does_not_overflow_its_term_budget() {
        // 10·√a overflows usize above a ≈ 3.4e36 (and at a = ∞): the budget
        // is capped, as the incomplete beta function's is. Reachable through
        // a chi-squared tail with a huge number of degrees of freedom.
        let (p, q) = gamma_inc(1e38, 1e38);
        assert!((0.0..=1.0).contains(&p) || p.is_nan(), "{p}");
        assert!((0.0..=1.0).contains(&q) || q.is_nan(), "{q}");
        let (p, _) = gamma_inc(f64::INFINITY, 1.0);
        assert!(p == 0.0 || p.is_nan(), "{p}");
    }
}
