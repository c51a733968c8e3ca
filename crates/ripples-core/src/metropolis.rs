//! Metropolis acceptance from an exact integer energy change.
//!
//! The BFS energy changes are `ΔE = k / R` with an integer `k` (see
//! `model::bfs`), so the sign test `k <= 0` is exact and only the tail
//! `exp(-β k / R)` is a float. It is evaluated with the pure-Rust `libm` so
//! that results do not depend on the platform's math library.

use crate::binomial;

/// Acceptance probability `p` and its complement `q = 1 - p`, both computed
/// to full relative precision (`q` through `expm1`, which matters when `p`
/// is within rounding of 1 and a binomial samples the failures).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accept {
    pub p: f64,
    pub q: f64,
}

impl Accept {
    pub const CERTAIN: Accept = Accept { p: 1.0, q: 0.0 };

    /// `β/R` is precomputed per scene, so the exponent is `k · (β/R)`.
    /// `β` is finite and `>= 0` (checked at load), so the exponent is a
    /// non-negative number or `+inf`, never NaN: `exp(-inf) = 0`.
    #[inline]
    pub fn of(k: i64, beta_over_r: f64) -> Accept {
        if k <= 0 {
            return Accept::CERTAIN;
        }
        let x = k as f64 * beta_over_r;
        Accept { p: libm::exp(-x), q: -libm::expm1(-x) }
    }
}

/// Entries of a function of `k > 0`, for `k` of one parity only. BFS
/// numerators are `k = 2m + c` with a constant `c` (`R`, or a planted
/// defect's constant), so half the entries of a dense table would never be
/// read; storing one parity halves the bytes the kernel's random lookups
/// touch. A `k` of the other parity, or beyond the table, is `None`.
#[derive(Clone, Debug)]
struct Parity<T> {
    parity: i64,
    entries: std::sync::Arc<[T]>,
}

impl<T: Copy> Parity<T> {
    /// Entries for `0 < k < 2·len` of the given parity.
    fn build(len: usize, parity: i64, f: impl Fn(i64) -> T) -> Parity<T> {
        let parity = parity & 1;
        Parity { parity, entries: (0..len as i64).map(|m| f(2 * m + parity)).collect() }
    }

    #[inline]
    fn get(&self, k: i64) -> Option<T> {
        if (k ^ self.parity) & 1 == 0 { self.entries.get((k >> 1) as usize).copied() } else { None }
    }

    fn bytes(len: usize) -> u64 {
        (len * std::mem::size_of::<T>()) as u64
    }
}

/// Entries per table: BFS numerators are `k ≈ 2R·Δh + R`, so `128·R`
/// entries of one parity cover height differences up to 128 grains
/// whatever the window (without it, wide windows fell back to `exp` for
/// any height difference above 4 grains at `R = 1024`).
fn len_for_window(window: u64) -> usize {
    window.saturating_mul(128).clamp(MIN_LEN as u64, MAX_LEN as u64) as usize
}

/// The shortest table (4096 entries), and the longest (2^17).
const MIN_LEN: usize = 4096;
const MAX_LEN: usize = 1 << 17;

/// Most numerators with a binomial search row ([`AcceptTable::sample`]),
/// and the trials each row tabulates `P(X = 0)` for: at most
/// `ROWS · ROW_TRIALS` values (1 MiB).
const ROWS: usize = 1024;
const ROW_TRIALS: usize = 128;

/// Rows stop where `p < 2^-64`: below it `n·p < 2^-57` for every tabulated
/// `n`, so the sampler's shortcut decides all but about one draw in 10^13
/// without the search.
const ROW_MIN_P: f64 = 1.0 / 18_446_744_073_709_551_616.0;

/// [`Accept::of`] for a fixed `β/R`, tabulated (16 bytes per entry). Every
/// entry is computed by the formula itself, so the table changes the speed
/// of the kernel, never its values; other `k` fall back to the formula.
/// For the first numerators (while `p ≥ 2^-64`, at most [`ROWS`]) it also
/// holds the binomial inversion search's constants
/// ([`binomial::SearchRow`]), so the search runs without its `log1p` and
/// `exp` for up to [`ROW_TRIALS`] trials.
#[derive(Clone, Debug)]
pub struct AcceptTable {
    beta_over_r: f64,
    table: Parity<Accept>,
    rows: SearchRows,
}

/// [`binomial::SearchRow`]s of the first numerators of one parity, flat.
#[derive(Clone, Debug)]
struct SearchRows {
    parity: i64,
    /// `(ln(1 − s), s / (1 − s))` per numerator.
    consts: std::sync::Arc<[(f64, f64)]>,
    /// `P(X = 0)` for `n < ROW_TRIALS`, `ROW_TRIALS` per numerator.
    f0: std::sync::Arc<[f64]>,
}

impl SearchRows {
    fn build(beta_over_r: f64, parity: i64) -> SearchRows {
        let parity = parity & 1;
        let k = |m: usize| 2 * m as i64 + parity;
        let len = (0..ROWS).take_while(|&m| Accept::of(k(m), beta_over_r).p >= ROW_MIN_P).count();
        let mut f0 = vec![0.0; len * ROW_TRIALS];
        let consts = f0
            .chunks_mut(ROW_TRIALS)
            .enumerate()
            .map(|(m, row)| {
                let a = Accept::of(k(m), beta_over_r);
                // The rarer outcome's probability, as the sampler takes it
                // (rows of certain or impossible moves are never read).
                let s = if a.p <= 0.5 { a.p } else { a.q };
                binomial::SearchRow::fill(s, row)
            })
            .collect();
        SearchRows { parity, consts, f0: f0.into() }
    }

    #[inline]
    fn get(&self, k: i64) -> Option<binomial::SearchRow<'_>> {
        if k <= 0 || (k ^ self.parity) & 1 != 0 {
            return None;
        }
        let m = (k >> 1) as usize;
        let &(log_q, ratio) = self.consts.get(m)?;
        Some(binomial::SearchRow { log_q, ratio, f0: &self.f0[m * ROW_TRIALS..(m + 1) * ROW_TRIALS] })
    }
}

impl AcceptTable {
    /// The table for window `R`, for numerators `k ≡ parity (mod 2)`.
    pub fn for_window(beta_over_r: f64, window: u64, parity: i64) -> AcceptTable {
        let table = Parity::build(len_for_window(window), parity, |k| Accept::of(k, beta_over_r));
        AcceptTable { beta_over_r, table, rows: SearchRows::build(beta_over_r, parity) }
    }

    /// Bytes of [`AcceptTable::for_window`]'s table and rows at most (for
    /// memory estimates, without building it).
    pub fn bytes_for_window(window: u64) -> u64 {
        Parity::<Accept>::bytes(len_for_window(window)) + (ROWS * (16 + 8 * ROW_TRIALS)) as u64
    }

    #[inline]
    pub fn get(&self, k: i64) -> Accept {
        if k <= 0 { Accept::CERTAIN } else { self.table.get(k).unwrap_or_else(|| Accept::of(k, self.beta_over_r)) }
    }

    /// Successes of `n` trials at the acceptance of numerator `k`, from one
    /// draw: [`binomial::sample`] of [`AcceptTable::get`], with the search's
    /// constants from the rows (the same outcome for every draw).
    #[inline]
    pub fn sample(&self, n: u64, k: i64, draw: impl FnOnce() -> u64) -> u64 {
        binomial::sample_with(n, self.get(k), || self.rows.get(k), draw)
    }
}

/// `unit(draw) < p` without floats: `unit(draw) = m·2^-53` with
/// `m = draw >> 11`, and `p·2^53` is exact (a power-of-two scaling of a
/// number in `[0, 1]`), so the test is `m < ⌈p·2^53⌉`.
#[inline]
pub fn threshold(p: f64) -> u64 {
    libm::ceil(p * (1u64 << 53) as f64) as u64
}

/// The erosion test `unit(draw) < p(k)` for a fixed `β/R`, as tabulated
/// integer thresholds (8 bytes per entry: erosion never needs `q`).
#[derive(Clone, Debug)]
pub struct ThresholdTable {
    beta_over_r: f64,
    table: Parity<u64>,
}

impl ThresholdTable {
    pub fn for_window(beta_over_r: f64, window: u64, parity: i64) -> ThresholdTable {
        let table = Parity::build(len_for_window(window), parity, |k| threshold(Accept::of(k, beta_over_r).p));
        ThresholdTable { beta_over_r, table }
    }

    pub fn bytes_for_window(window: u64) -> u64 {
        Parity::<u64>::bytes(len_for_window(window))
    }

    /// Whether a draw accepts the move of numerator `k`. A certain move
    /// (`k ≤ 0`) or an impossible one (threshold 0) takes no draw.
    #[inline]
    pub fn accepts(&self, k: i64, draw: impl FnOnce() -> u64) -> bool {
        if k <= 0 {
            return true;
        }
        let t = self.table.get(k).unwrap_or_else(|| threshold(Accept::of(k, self.beta_over_r).p));
        t != 0 && draw() >> 11 < t
    }

    /// The acceptance itself (diagnostics).
    pub fn accept(&self, k: i64) -> Accept {
        Accept::of(k, self.beta_over_r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::unit;
    use rand::Rng;

    #[test]
    fn the_tables_are_the_formulas() {
        for b in [0.0, 1e-300, 0.03125, 1.0, 7.5, 1e300] {
            for (window, parity) in [(32, 0), (33, 1), (1024, 0), (1, 1)] {
                let t = AcceptTable::for_window(b, window, parity);
                let e = ThresholdTable::for_window(b, window, parity);
                let len = len_for_window(window) as i64;
                for k in (-5..4 * len).step_by(3).chain([i64::MAX / 4, i64::MIN]) {
                    let a = Accept::of(k, b);
                    assert_eq!(t.get(k), a, "k {k} b {b} R {window}");
                    for draw in
                        [0, 1 << 11, u64::MAX, 0x8000_0000_0000_0000, (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)]
                    {
                        assert_eq!(e.accepts(k, || draw), unit(draw) < a.p, "threshold k {k} b {b} draw {draw}");
                    }
                }
            }
        }
        assert_eq!(AcceptTable::bytes_for_window(1024), (16 << 17) + ROWS as u64 * (16 + 8 * ROW_TRIALS as u64));
        assert_eq!(ThresholdTable::bytes_for_window(2), 8 * 4096);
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
        for (b, window, parity) in [(1.0 / 32.0, 32, 0), (1.0 / 33.0, 33, 1), (0.3 / 1024.0, 1024, 0), (2.0, 2, 0)] {
            let t = AcceptTable::for_window(b, window, parity);
            let top = 2 * t.rows.consts.len() as i64 + 200;
            for _ in 0..750_000 {
                let k = 2 * (g.next_u64() % top as u64) as i64 + parity - 4;
                let n = 1 + g.next_u64() % (ROW_TRIALS as u64 + 40);
                let d = g.next_u64();
                let d = if d & 1 == 0 { d } else { d | (0xffff_f000 << 32) };
                let a = t.get(k);
                assert_eq!(t.sample(n, k, || d), binomial::sample(n, a, || d), "k {k} n {n} draw {d} beta/R {b}");
                searched += (a.q != 0.0 && a.p != 0.0 && n as f64 * a.p.min(a.q) > 0.5) as u64;
            }
        }
        assert!(searched > 100_000, "the search must run: {searched}");
    }

    /// The integer test is `unit(draw) < p` at the edges of the draw's grid.
    #[test]
    fn thresholds_match_the_float_test_at_grid_points() {
        for p in [0.0, 1.0, 0.5, f64::MIN_POSITIVE, 1e-320, 1.0 - f64::EPSILON / 2.0, 0.3, 2f64.powi(-53)] {
            let t = threshold(p);
            for m in [t.saturating_sub(1), t, t + 1, 0, (1 << 53) - 1] {
                let m = m.min((1 << 53) - 1);
                assert_eq!(m < t, unit(m << 11) < p, "p {p} m {m}");
            }
        }
    }
}
