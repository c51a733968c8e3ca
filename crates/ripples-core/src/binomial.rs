//! Exact binomial sampling driven by one 64-bit draw.
//!
//! A site consumes exactly one value of its deposition lane whatever its
//! number of flowing grains. Small means are sampled by inversion of that
//! draw; large means (up to `n = 10^12` and beyond) by Hörmann's BTRS
//! transformed rejection, fed by a private substream seeded from the draw.
//!
//! Why not `rand_distr::Binomial`: its float math goes through `num-traits`,
//! which switches to the platform's `std` math whenever any crate in the
//! build graph enables `num-traits/std` (criterion does, in test and bench
//! builds). The same scene would then give different values in `cargo test`
//! and in the release binary. Here every transcendental is `libm`.

use crate::metropolis::Accept;
use crate::rng::{substream, unit, unit_open0};
use rand::Rng;

/// Below this mean (of the rarer outcome) inversion is used: its expected
/// cost is about `mean + 1` iterations.
const INVERSION_MEAN: f64 = 10.0;

/// Number of successes in `n` trials of probability `a.p`, from one draw,
/// taken only when the outcome is random (not for `n = 0`, `p = 0`, `p = 1`).
#[inline]
pub fn sample(n: u64, a: Accept, draw: impl FnOnce() -> u64) -> u64 {
    sample_with(n, a, || None, draw)
}

/// Constants of the inversion search for one probability of the rarer
/// outcome `s`, tabulated by a caller that samples the same `s` often (the
/// BFS deposition tables, per energy numerator): `ln(1 − s)`, the ratio
/// `s / (1 − s)`, and `P(X = 0) = (1 − s)^n` for `n < f0.len()`. Each is
/// computed by the search's own expression ([`SearchRow::fill`]), so a
/// sample taken with a row is the sample taken without, draw for draw.
#[derive(Clone, Copy, Debug)]
pub struct SearchRow<'a> {
    pub log_q: f64,
    pub ratio: f64,
    pub f0: &'a [f64],
}

impl SearchRow<'_> {
    /// `(ln(1 − s), s / (1 − s))` for `0 < s <= 0.5`, and `f0[n] = P(X = 0)`
    /// for `n` trials.
    pub fn fill(s: f64, f0: &mut [f64]) -> (f64, f64) {
        let log_q = libm::log1p(-s);
        for (n, f) in f0.iter_mut().enumerate() {
            *f = libm::exp(n as f64 * log_q);
        }
        (log_q, s / (1.0 - s))
    }

    /// `(P(X = 0), s / (1 − s))` for `n` trials.
    #[inline]
    fn start(&self, n: u64) -> (f64, f64) {
        let f = match self.f0.get(n as usize) {
            Some(&f) => f,
            None => libm::exp(n as f64 * self.log_q),
        };
        (f, self.ratio)
    }
}

/// Most numerators with a search row ([`SearchRows`]), and the trials each
/// row tabulates `P(X = 0)` for: at most `ROWS · ROW_TRIALS` values (1 MiB).
const ROWS: usize = 1024;
const ROW_TRIALS: usize = 128;

/// Rows stop where `p < 2^-64`: below it `n·p < 2^-57` for every tabulated
/// `n`, so the shortcut decides all but about one draw in 10^13 without
/// the search.
const ROW_MIN_P: f64 = 1.0 / 18_446_744_073_709_551_616.0;

/// [`SearchRow`]s of the acceptances `Accept::of(k, β/R)` of the first
/// numerators `k` of one parity (from `k = parity`, while `p ≥ 2^-64`, at
/// most [`ROWS`]), flat; other numerators have none and the search computes
/// its constants itself.
#[derive(Clone, Debug)]
pub struct SearchRows {
    parity: i64,
    /// `(ln(1 − s), s / (1 − s))` per numerator.
    consts: std::sync::Arc<[(f64, f64)]>,
    /// `P(X = 0)` for `n < ROW_TRIALS`, `ROW_TRIALS` per numerator.
    f0: std::sync::Arc<[f64]>,
}

impl SearchRows {
    pub fn build(beta_over_r: f64, parity: i64) -> SearchRows {
        let parity = parity & 1;
        let k = |m: usize| 2 * m as i64 + parity;
        let len = (0..ROWS).take_while(|&m| Accept::of(k(m), beta_over_r).p >= ROW_MIN_P).count();
        let mut f0 = vec![0.0; len * ROW_TRIALS];
        let consts = f0
            .chunks_mut(ROW_TRIALS)
            .enumerate()
            .map(|(m, row)| {
                let a = Accept::of(k(m), beta_over_r);
                // The rarer outcome's probability, as `sample` takes it
                // (rows of certain or impossible moves are never read).
                let s = if a.p <= 0.5 { a.p } else { a.q };
                SearchRow::fill(s, row)
            })
            .collect();
        SearchRows { parity, consts, f0: f0.into() }
    }

    /// The row of numerator `k`, if it has one.
    #[inline]
    pub fn get(&self, k: i64) -> Option<SearchRow<'_>> {
        if k <= 0 || (k ^ self.parity) & 1 != 0 {
            return None;
        }
        let m = (k >> 1) as usize;
        let &(log_q, ratio) = self.consts.get(m)?;
        Some(SearchRow { log_q, ratio, f0: &self.f0[m * ROW_TRIALS..(m + 1) * ROW_TRIALS] })
    }

    /// Bytes held at most (for memory estimates, without building them).
    pub fn bytes_max() -> u64 {
        (ROWS * (16 + 8 * ROW_TRIALS)) as u64
    }
}

/// [`sample`], with the search's constants for the rarer outcome's
/// probability from `row` when it gives them (asked only when the search
/// runs). The same outcome as [`sample`] for every draw.
#[inline]
pub fn sample_with<'a>(
    n: u64,
    a: Accept,
    row: impl FnOnce() -> Option<SearchRow<'a>>,
    draw: impl FnOnce() -> u64,
) -> u64 {
    if n == 0 || a.p == 0.0 {
        return 0;
    }
    if a.q == 0.0 {
        return n;
    }
    let draw = draw();
    // Sample the rarer outcome; both p and q are accurate (see Accept).
    let (s, flip) = if a.p <= 0.5 { (a.p, false) } else { (a.q, true) };
    let k = if (n as f64) * s < INVERSION_MEAN { inversion(n, s, unit(draw), row) } else { btrs(n, s, draw) };
    if flip { n - k } else { k }
}

/// Relative margin of [`inversion`]'s shortcut: far above the rounding of
/// both sides (the computed `P(X = 0)` is within about `30·2^-52` of
/// `(1 − s)^n` when `n·|ln(1 − s)| < 15`; `1 − n·s` within `2·2^-52` of
/// itself, absolutely, which is relative where `1 − n·s ≥ 1/2`).
const SHORTCUT_MARGIN: f64 = 1e-13;

/// Inversion, deciding the common outcome `0` without the `exp` where it
/// can: `(1 − s)^n ≥ 1 − n·s` (Bernoulli), so a draw below
/// `(1 − n·s)(1 − margin)` is below the computed `P(X = 0)` and the search
/// would stop at once. The result is the search's, draw for draw.
/// A row, when given, holds the search's constants for `s`.
#[inline]
fn inversion<'a>(n: u64, s: f64, u: f64, row: impl FnOnce() -> Option<SearchRow<'a>>) -> u64 {
    let ns = n as f64 * s;
    if ns <= 0.5 && u < (1.0 - ns) * (1.0 - SHORTCUT_MARGIN) {
        return 0;
    }
    match row() {
        Some(r) => {
            let (f, ratio) = r.start(n);
            search_from(n, s, u, f, ratio)
        }
        None => inversion_search(n, s, u),
    }
}

/// Sequential search of the CDF. `s <= 0.5`, `n·s < 10`.
#[inline(never)]
fn inversion_search(n: u64, s: f64, u: f64) -> u64 {
    let f = libm::exp(n as f64 * libm::log1p(-s)); // P(X = 0)
    search_from(n, s, u, f, s / (1.0 - s))
}

/// The search from `P(X = 0) = f` with the ratio `s / (1 − s)`.
#[inline(never)]
fn search_from(n: u64, s: f64, u: f64, mut f: f64, ratio: f64) -> u64 {
    let nf = n as f64;
    let mut cdf = f;
    let mean = nf * s;
    let mut k: u64 = 0;
    while u >= cdf && k < n {
        f *= (nf - k as f64) / (k as f64 + 1.0) * ratio;
        k += 1;
        cdf += f;
        // Past the mean the terms fall faster than geometrically; once they
        // are below the draw's 2^-53 resolution the remaining mass cannot
        // change the outcome except through rounding of `cdf` itself.
        if k as f64 > mean && f < 1e-17 {
            break;
        }
    }
    k
}

/// `ln k! - [(k + 1/2) ln(k + 1) - (k + 1) + ln √(2π)]`, the Stirling
/// remainder used by BTRS, exact for small k and by its series otherwise.
fn stirling_tail(k: f64) -> f64 {
    const HALF_LN_2PI: f64 = 0.918_938_533_204_672_8;
    if k < 10.0 {
        let mut ln_fact = 0.0;
        let mut i = 2.0;
        while i <= k {
            ln_fact += libm::log(i);
            i += 1.0;
        }
        let kp1 = k + 1.0;
        ln_fact - ((k + 0.5) * libm::log(kp1) - kp1 + HALF_LN_2PI)
    } else {
        let kp1 = k + 1.0;
        let r = 1.0 / kp1;
        let r2 = r * r;
        (1.0 / 12.0 - (1.0 / 360.0 - r2 / 1260.0) * r2) * r
    }
}

/// Hörmann (1993), "The generation of binomial random variates", algorithm
/// BTRS. Exact up to floating-point rounding; requires `s <= 0.5` and
/// `n·s >= 10`. (The log-ratios below lose about `n · 1e-16` in absolute
/// terms at very large `n`; a `log1p` form would be tighter but is a
/// value-breaking change, left for a release that can take one.)
#[cold]
#[inline(never)]
fn btrs(n: u64, s: f64, draw: u64) -> u64 {
    let mut g = substream(draw);
    let nf = n as f64;
    let spq = libm::sqrt(nf * s * (1.0 - s));
    let b = 1.15 + 2.53 * spq;
    let a = -0.0873 + 0.0248 * b + 0.01 * s;
    let c = nf * s + 0.5;
    let v_r = 0.92 - 4.2 / b;
    let r = s / (1.0 - s);
    let alpha = (2.83 + 5.1 / b) * spq;
    let m = libm::floor((nf + 1.0) * s);
    let lr = libm::log(r);
    let tail_m = stirling_tail(m) + stirling_tail(nf - m);
    loop {
        let u = unit(g.next_u64()) - 0.5;
        let v = unit_open0(g.next_u64());
        let us = 0.5 - u.abs();
        let kf = libm::floor((2.0 * a / us + b) * u + c);
        if kf < 0.0 || kf > nf {
            continue;
        }
        if us >= 0.07 && v <= v_r {
            return kf as u64;
        }
        let lhs = libm::log(v * alpha / (a / (us * us) + b));
        // log of f(k)/f(m) via Stirling, written to avoid cancellation.
        let rhs = (m + 0.5) * libm::log((m + 1.0) / (r * (nf - m + 1.0)))
            + (nf + 1.0) * libm::log((nf - m + 1.0) / (nf - kf + 1.0))
            + (kf + 0.5) * (lr + libm::log((nf - kf + 1.0) / (kf + 1.0)))
            + tail_m
            - stirling_tail(kf)
            - stirling_tail(nf - kf);
        if lhs <= rhs {
            return kf as u64;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moments(n: u64, p: f64, reps: u64) -> (f64, f64) {
        let a = Accept { p, q: 1.0 - p };
        let mut g = crate::rng::stream(7, 0, 0, crate::rng::Lane::Deposition);
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..reps {
            let k = sample(n, a, || g.next_u64()) as f64;
            s1 += k;
            s2 += k * k;
        }
        let m = s1 / reps as f64;
        (m, s2 / reps as f64 - m * m)
    }

    /// Mean within 5 standard errors and variance within 5 % for both
    /// branches (inversion and BTRS) and both sides of p = 1/2.
    #[test]
    fn binomial_moments_match_theory_on_both_branches() {
        for &(n, p) in
            &[(5, 0.3), (40, 0.1), (1000, 0.4), (1000, 0.93), (1_000_000_000_000, 1e-6), (1_000_000_000_000, 0.3)]
        {
            let reps = 40_000;
            let (m, v) = moments(n, p, reps);
            let mu = n as f64 * p;
            let var = mu * (1.0 - p);
            let se = (var / reps as f64).sqrt();
            assert!((m - mu).abs() < 5.0 * se, "n={n} p={p}: mean {m} vs {mu}");
            assert!((v / var - 1.0).abs() < 0.05, "n={n} p={p}: var {v} vs {var}");
        }
    }

    /// The shortcut never changes an outcome: over random trials and over
    /// draws placed within a few ulps of its bound and of `P(X = 0)` itself.
    #[test]
    fn the_inversion_shortcut_gives_the_searchs_outcome() {
        let mut g = crate::rng::stream(11, 0, 0, crate::rng::Lane::Deposition);
        let mut decided = 0;
        for _ in 0..200_000 {
            let n = 1 + g.next_u64() % 200;
            let s = 0.5 * unit(g.next_u64()).powi(1 + (g.next_u64() % 12) as i32);
            if n as f64 * s >= INVERSION_MEAN {
                continue;
            }
            let p0 = libm::exp(n as f64 * libm::log1p(-s));
            let bound = (1.0 - n as f64 * s) * (1.0 - SHORTCUT_MARGIN);
            let mut us = vec![unit(g.next_u64()), p0, bound];
            for base in [p0, bound] {
                let mut up = base;
                let mut down = base;
                for _ in 0..4 {
                    up = f64::from_bits(up.to_bits() + 1);
                    down = f64::from_bits(down.to_bits().saturating_sub(1));
                    us.extend([up, down]);
                }
            }
            for u in us.into_iter().filter(|u| (0.0..1.0).contains(u)) {
                let k = inversion(n, s, u, || None);
                assert_eq!(k, inversion_search(n, s, u), "n {n} s {s} u {u}");
                decided += (k == 0 && n as f64 * s <= 0.5 && u < bound) as u32;
            }
        }
        assert!(decided > 100_000, "the shortcut must be exercised: {decided}");
        // The bound itself, over n up to 2^50 and s down to 1e-300, up to
        // n·s = 1/2 where the shortcut stops: never above the computed P(X = 0).
        for _ in 0..1_000_000 {
            let n = 1 + (g.next_u64() >> (14 + g.next_u64() % 50));
            let s = (0.5 / n as f64).min(0.5) * unit_open0(g.next_u64()).powf(1.0 + (g.next_u64() % 600) as f64);
            let p0 = libm::exp(n as f64 * libm::log1p(-s));
            let bound = (1.0 - n as f64 * s) * (1.0 - SHORTCUT_MARGIN);
            assert!(bound < p0, "n {n} s {s}: bound {bound} above P(X = 0) {p0}");
        }
    }

    /// Sampling with the tabulated search rows gives `binomial::sample`'s
    /// outcome for every draw: over random numerators (inside and past the
    /// rows), trial counts inside and past the tabulated ones, and draws
    /// spread over `[0, 1)` and packed at its top end, where the search runs
    /// longest; for both parities and several `β/R`.
    #[test]
    fn sampling_with_the_rows_is_the_plain_sampler() {
        let mut g = crate::rng::stream(17, 0, 0, crate::rng::Lane::Deposition);
        let mut searched = 0u64;
        assert_eq!(SearchRows::build(1.0 / 32.0, 0).consts.len(), 710, "p >= 2^-64 up to k = 1418");
        for (b, window, parity) in [(1.0 / 32.0, 32, 0), (1.0 / 33.0, 33, 1), (0.3 / 1024.0, 1024, 0), (2.0, 2, 0)] {
            let t = crate::metropolis::AcceptTable::for_window(b, window, parity);
            let rows = SearchRows::build(b, parity);
            let top = rows.consts.len() as i64 + 200;
            for _ in 0..750_000 {
                let k = 2 * (g.next_u64() % top as u64) as i64 + parity - 4;
                let n = 1 + g.next_u64() % (ROW_TRIALS as u64 + 40);
                let d = g.next_u64();
                let d = if d & 1 == 0 { d } else { d | (0xffff_f000 << 32) };
                let a = t.get(k);
                assert_eq!(
                    sample_with(n, a, || rows.get(k), || d),
                    sample(n, a, || d),
                    "k {k} n {n} draw {d} beta/R {b}"
                );
                searched += (a.q != 0.0 && a.p != 0.0 && n as f64 * a.p.min(a.q) > 0.5) as u64;
            }
        }
        assert!(searched > 100_000, "the search must run: {searched}");
    }

    #[test]
    fn certain_and_impossible_outcomes_are_exact() {
        assert_eq!(sample(1 << 40, Accept::CERTAIN, || unreachable!()), 1 << 40);
        assert_eq!(sample(1 << 40, Accept { p: 0.0, q: 1.0 }, || unreachable!()), 0);
        assert_eq!(sample(0, Accept { p: 0.5, q: 0.5 }, || unreachable!()), 0);
    }
}
