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

use crate::metropolis::{Accept, Rarer};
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
/// row tabulates `P(X = 0)` for: at most `ROWS · ROW_TRIALS` values
/// (1 MiB), and as many pairs of thresholds ([`Firsts`], 1 MiB).
const ROWS: usize = 1024;
const ROW_TRIALS: usize = 128;

/// Rows stop where `p < 2^-64`: below it `n·p < 2^-57` for every tabulated
/// `n`, so the shortcut decides all but about one draw in 10^13 without
/// the search.
const ROW_MIN_P: f64 = 1.0 / 18_446_744_073_709_551_616.0;

/// [`SearchRow`]s of the acceptances `Accept::of(k, β/R)` of the first
/// numerators `k` of one parity (from `k = parity`, while `p ≥ 2^-64`, at
/// most [`ROWS`]), flat; other numerators have none and the search computes
/// its constants itself. Beside them, per numerator and number of trials,
/// the thresholds of the first two outcomes ([`Firsts`]), which let a
/// kernel decide the common outcomes in a comparison or two.
#[derive(Clone, Debug)]
pub struct SearchRows {
    parity: i64,
    /// `(ln(1 − s), s / (1 − s))` per numerator.
    consts: std::sync::Arc<[(f64, f64)]>,
    /// `P(X = 0)` for `n < ROW_TRIALS`, `ROW_TRIALS` per numerator.
    f0: std::sync::Arc<[f64]>,
    firsts: std::sync::Arc<Firsts>,
}

/// For numerator `k > 0` at row `(k >> 1) + 1` (the layout of the
/// acceptance tables, `metropolis::AcceptTable::index_of_parity`) and
/// `1 ≤ n < ROW_TRIALS` trials at column `n`: the thresholds of the first
/// two outcomes for the draw's top 32 bits, decided by [`first_deposits`].
/// Every other entry is `[0, 0]`, which decides nothing: row 0 (the certain
/// moves are settled before any row), the rows past the search rows, the
/// columns 0 and `ROW_TRIALS` (counts from `ROW_TRIALS` on), and means of
/// 10 or more (rejection sampling). Fixed in size, so that a kernel clamps
/// its indices into it instead of testing them.
pub type Firsts = [[[u16; 2]; FIRSTS_LAST + 1]; FIRSTS_ROWS];

/// Rows of [`Firsts`] (the last one all `[0, 0]`), and its last column.
pub const FIRSTS_ROWS: usize = ROWS + 2;
pub const FIRSTS_LAST: usize = ROW_TRIALS;

/// The inversion search's state at outcome `k`: its term `f = P(X = k)`
/// and `cdf = P(X ≤ k)`, as [`search_from`] computes them.
struct Search {
    n: u64,
    nf: f64,
    mean: f64,
    ratio: f64,
    k: u64,
    f: f64,
    cdf: f64,
}

impl Search {
    fn new(n: u64, s: f64, f: f64, ratio: f64) -> Search {
        let nf = n as f64;
        Search { n, nf, mean: nf * s, ratio, k: 0, f, cdf: f }
    }

    /// Whether the search goes past `k` for the uniform `u`.
    #[inline]
    fn goes_on(&self, u: f64) -> bool {
        u >= self.cdf && self.k < self.n
    }

    /// On to `k + 1`; whether the terms left are negligible (the search
    /// stops there whatever `u`).
    #[inline]
    fn advance(&mut self) -> bool {
        self.f *= (self.nf - self.k as f64) / (self.k as f64 + 1.0) * self.ratio;
        self.k += 1;
        self.cdf += self.f;
        // Past the mean the terms fall faster than geometrically; once they
        // are below the draw's 2^-53 resolution the remaining mass cannot
        // change the outcome except through rounding of `cdf` itself.
        self.k as f64 > self.mean && self.f < 1e-17
    }
}

/// The integer thresholds `[t0, t1]` of [`rarer`] from a row (`s`,
/// `P(X = 0) = f0`, `s / (1 − s)`), `1 ≤ n`, `n·s < 10`: the outcome is 0
/// exactly when `draw >> 11 < t0`, 1 when `t0 ≤ draw >> 11 < t1`
/// (`metropolis::threshold` of the probabilities the sampler compares
/// `unit(draw)` with). 0 is the shortcut's outcome below its bound (where
/// it applies) and the search's below `P(X = 0)`; 1 the search's below
/// `P(X ≤ 1)`, or wherever it stops at 1 (one trial, or negligible terms
/// past 1).
fn first_thresholds(n: u64, s: f64, f0: f64, ratio: f64) -> [u64; 2] {
    let ns = n as f64 * s;
    let bound = if ns <= 0.5 { (1.0 - ns) * (1.0 - SHORTCUT_MARGIN) } else { 0.0 };
    let mut search = Search::new(n, s, f0, ratio);
    let t0 = crate::metropolis::threshold(search.cdf.max(bound));
    let stops = search.advance() || search.k >= n;
    let t1 = if stops { 1 << 53 } else { crate::metropolis::threshold(search.cdf) };
    [t0, t1.max(t0)]
}

/// The deposits of `n` trials decided from the top 32 bits of the draw by
/// their entry `[t0, t1]` of [`Firsts`], if it decides them: none of the
/// rarer outcome when `top < t0`, one when `t0 < top < t1'` (`t1'` is `t1`
/// with its lowest bit cleared, and that bit is the row's `flip`: set when
/// the rarer outcome is the failure, see `metropolis::Rarer`). `t0` and
/// `t1'` are the sampler's integer thresholds ([`first_thresholds`]) shifted
/// right by 21 bits, rounded down, so a `top` equal to `t0` could fall
/// either side and is left open; clearing a bit of `t1` only leaves more
/// draws open. An entry with `t1 ≤ 1` decides nothing (and its sites need
/// not take a draw).
#[inline]
pub fn first_deposits([t0, t1]: [u16; 2], n: u64, top: u16) -> Option<u64> {
    let flip = (t1 & 1).wrapping_neg() as i16 as u64;
    if top < t0 {
        Some(flip & n)
    } else if top > t0 && top < t1 & !1 {
        Some(Rarer { s: 0.0, flip }.deposits(n, 1))
    } else {
        None
    }
}

/// A threshold's top 32 of its 53 bits (`t >> 21`; `2^53` itself, every
/// draw, as the largest: the top equal to it is left open).
fn top_bits(t: u64) -> u16 {
    (t >> 37).min(u16::MAX as u64) as u16
}

impl SearchRows {
    pub fn build(beta_over_r: f64, parity: i64) -> SearchRows {
        let parity = parity & 1;
        let k = |m: usize| 2 * m as i64 + parity;
        let len = (0..ROWS).take_while(|&m| Accept::of(k(m), beta_over_r).p >= ROW_MIN_P).count();
        // The rarer outcome as `sample` takes it (the rows of certain or
        // impossible moves are never read).
        let rarer = |m: usize| Rarer::of(Accept::of(k(m), beta_over_r));
        let mut f0 = vec![0.0; len * ROW_TRIALS];
        let consts: std::sync::Arc<[(f64, f64)]> =
            f0.chunks_mut(ROW_TRIALS).enumerate().map(|(m, row)| SearchRow::fill(rarer(m).s, row)).collect();
        let firsts: Box<[[[u16; 2]; FIRSTS_LAST + 1]]> = vec![[[0; 2]; FIRSTS_LAST + 1]; FIRSTS_ROWS].into();
        let mut firsts: Box<Firsts> = firsts.try_into().expect("FIRSTS_ROWS rows");
        for (m, row) in firsts[1..=len].iter_mut().enumerate() {
            let (r, (_, ratio)) = (rarer(m), consts[m]);
            for n in 1..ROW_TRIALS {
                if (n as f64) * r.s < INVERSION_MEAN {
                    let [t0, t1] = first_thresholds(n as u64, r.s, f0[m * ROW_TRIALS + n], ratio).map(top_bits);
                    row[n] = [t0, (t1 & !1) | (r.flip & 1) as u16];
                }
            }
        }
        SearchRows { parity, consts, f0: f0.into(), firsts: firsts.into() }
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

    /// The thresholds of the first two outcomes (see [`Firsts`]).
    #[inline]
    pub fn firsts(&self) -> &Firsts {
        &self.firsts
    }

    /// Bytes held at most (for memory estimates, without building them).
    pub fn bytes_max() -> u64 {
        (ROWS * (16 + 8 * ROW_TRIALS) + std::mem::size_of::<Firsts>()) as u64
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
    // Sample the rarer outcome; both p and q are accurate (see Accept).
    let r = Rarer::of(a);
    r.deposits(n, rarer(n, r.s, draw(), row))
}

/// Number of rarer outcomes (of probability `s ≤ ½`) in `n` trials, from
/// the draw: the part of [`sample_with`] after it has settled `n = 0`, `p = 0`
/// and `q = 0` and chosen the side.
/// For `s = 0` (a certain or impossible move) it is 0.
#[inline]
pub fn rarer<'a>(n: u64, s: f64, draw: u64, row: impl FnOnce() -> Option<SearchRow<'a>>) -> u64 {
    if (n as f64) * s < INVERSION_MEAN { inversion(n, s, unit(draw), row) } else { btrs(n, s, draw) }
}

/// The inversion's shortcut: whether the draw whose 53 bits are `bits`
/// (`draw >> 11`, as `f64`, exact) gives no rarer outcome in trials whose
/// mean is `ns = n·s` (rounded as `n as f64 * s`), decided without the
/// search (see [`inversion`]). `unit(draw) < (1 − ns)(1 − margin)` is
/// `bits < (1 − ns)·((1 − margin)·2^53)`: scaling by a power of two is
/// exact, before or after the rounding of the product.
#[inline]
pub fn shortcut(ns: f64, bits: f64) -> bool {
    ns <= 0.5 && bits < (1.0 - ns) * SHORTCUT_SCALED
}

/// `(1 − margin)·2^53`, exact.
const SHORTCUT_SCALED: f64 = (1.0 - SHORTCUT_MARGIN) * 9_007_199_254_740_992.0;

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
    if shortcut(n as f64 * s, u * 9_007_199_254_740_992.0) {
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
fn search_from(n: u64, s: f64, u: f64, f: f64, ratio: f64) -> u64 {
    let mut search = Search::new(n, s, f, ratio);
    while search.goes_on(u) {
        if search.advance() {
            break;
        }
    }
    search.k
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

    /// The thresholds of the first two outcomes are the sampler's own
    /// decisions: over every row and count of several tables, the draw just
    /// below `t0` gives no rarer outcome and the one at `t0` some, the one
    /// just below `t1` exactly one and the one at `t1` more (where `t1` is
    /// not every draw); and the decision from the top bits agrees with the
    /// sampler wherever it decides, for draws at and around both.
    #[test]
    fn the_first_thresholds_are_the_samplers_decisions() {
        let (mut ones, mut twos) = (0u64, 0u64);
        for (b, parity) in [(1.0 / 32.0, 0), (1.0 / 33.0, 1), (0.3 / 1024.0, 0), (2.0, 0)] {
            let rows = SearchRows::build(b, parity);
            for m in 0..rows.consts.len() {
                let k = 2 * m as i64 + parity;
                let a = Accept::of(k, b);
                let r = Rarer::of(a);
                let (_, ratio) = rows.consts[m];
                for n in 1..ROW_TRIALS as u64 {
                    let entry = rows.firsts[m + 1][n as usize];
                    if (n as f64) * r.s >= INVERSION_MEAN {
                        assert_eq!(entry, [0, 0], "rejection sampling decides nothing: k {k} n {n}");
                        continue;
                    }
                    let [t0, t1] = first_thresholds(n, r.s, rows.f0[m * ROW_TRIALS + n as usize], ratio);
                    // The rarer outcomes of the draw whose 53 bits are `bits`.
                    let rarer_at = |bits: u64| {
                        let d = bits << 11 | 0x7ff;
                        let deposits = sample(n, a, || d);
                        if r.flip == 0 { deposits } else { n - deposits }
                    };
                    assert!(t0 <= t1 && t1 <= 1 << 53, "k {k} n {n}");
                    if t0 > 0 {
                        assert_eq!(rarer_at(t0 - 1), 0, "below t0: k {k} n {n}");
                    }
                    if t0 < 1 << 53 {
                        assert!(rarer_at(t0) >= 1, "at t0: k {k} n {n}");
                    }
                    if t1 > t0 {
                        assert_eq!(rarer_at(t1 - 1), 1, "below t1: k {k} n {n}");
                        ones += 1;
                    }
                    if t1 < 1 << 53 {
                        assert!(rarer_at(t1) >= 2, "at t1: k {k} n {n}");
                        twos += 1;
                    }
                    for t in [t0, t1] {
                        for top in [(t >> 37).saturating_sub(1), t >> 37, (t >> 37) + 1] {
                            for low in [0, 0x5555_5555_5555, (1 << 48) - 1] {
                                let d = (top.min(0xffff) << 48) | low;
                                if let Some(dep) = first_deposits(entry, n, (d >> 48) as u16) {
                                    assert_eq!(dep, sample(n, a, || d), "k {k} n {n} draw {d:#x}");
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(ones > 10_000 && twos > 10_000, "both thresholds must be exercised: {ones} {twos}");
    }

    /// Where the integer no-rarer test decides, the sampler gives no rarer
    /// outcome: over the rarer sides of several tables and trial counts up
    /// to `n·s` past 1, for random draws and for draws at the last top the
    /// test decides and either side of it (the one past it left open).
    #[test]
    fn the_no_rarer_test_is_the_samplers_outcome() {
        use crate::metropolis::{AcceptTable, NoRarer};
        let mut g = crate::rng::stream(29, 0, 0, crate::rng::Lane::Deposition);
        let (mut decided, mut past_half) = (0u64, 0u64);
        for (b, window, parity) in [(1.0 / 32.0, 32, 0), (1.0 / 33.0, 33, 1), (0.3 / 1024.0, 1024, 0), (2.0, 2, 0)] {
            let table = AcceptTable::for_window(b, window, parity);
            for m in 0..3000 {
                let k = 2 * m + parity;
                let a = Accept::of(k, b);
                let (r, z) = (Rarer::of(a), NoRarer::of(Rarer::of(a)));
                if k > 0 {
                    let held = table.no_rarer_entries().get(AcceptTable::index_of_parity(k)).copied();
                    assert_eq!(held.unwrap_or(z), z, "k {k} b {b}");
                }
                for n in [1u64, 2, 3, 7, 40, 127, 128, 1000, 1 << 20] {
                    if n as f64 * r.s > 1.2 {
                        continue;
                    }
                    let mut tops = vec![g.next_u64() >> 32, g.next_u64() >> 32];
                    // The last top decided: top + n·(⌈s·2^32⌉ + 1) < 2^32.
                    let scaled = libm::ceil(r.s * 4_294_967_296.0) as u64 + 1;
                    if let Some(last) = (1u64 << 32).checked_sub(n * scaled + 1) {
                        assert!(z.deposits(n, last << 32 | 0xffff_ffff).is_some(), "k {k} n {n}: the last top");
                        assert!(z.deposits(n, (last + 1) << 32).is_none(), "k {k} n {n}: past the last top");
                        tops.extend([last.saturating_sub(1), last, last + 1]);
                    }
                    for top in tops {
                        for low in [0, 0xffff_ffff, g.next_u64() & 0xffff_ffff] {
                            let d = top << 32 | low;
                            if let Some(dep) = z.deposits(n, d) {
                                assert_eq!(dep, sample(n, a, || d), "k {k} b {b} n {n} draw {d:#x}");
                                decided += 1;
                                past_half += (n as f64 * r.s > 0.5) as u64;
                            }
                        }
                    }
                }
            }
        }
        assert!(decided > 100_000 && past_half > 1000, "the test must decide: {decided}, {past_half} with n·s > ½");
    }

    #[test]
    fn certain_and_impossible_outcomes_are_exact() {
        assert_eq!(sample(1 << 40, Accept::CERTAIN, || unreachable!()), 1 << 40);
        assert_eq!(sample(1 << 40, Accept { p: 0.0, q: 1.0 }, || unreachable!()), 0);
        assert_eq!(sample(0, Accept { p: 0.5, q: 0.5 }, || unreachable!()), 0);
    }
}
