//! Metropolis acceptance from an exact integer energy change.
//!
//! The BFS energy changes are `ΔE = k / R` with an integer `k` (see
//! `model::bfs`), so the sign test `k <= 0` is exact and only the tail
//! `exp(-β k / R)` is a float. It is evaluated with the pure-Rust `libm` so
//! that results do not depend on the platform's math library.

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

/// Entries of a function of `k`, for `k ≤ 0` (one value, the certain move)
/// and for `k > 0` of one parity only. BFS numerators are `k = 2m + c` with
/// a constant `c` (`R`, or a planted defect's constant), so half the
/// entries of a dense table would never be read; storing one parity halves
/// the bytes the kernel's random lookups touch. Every `k ≤ 0` reads entry
/// 0, so a lookup needs no branch for the certain moves. A `k > 0` of the
/// other parity, or beyond the table, is `None`.
#[derive(Clone, Debug)]
struct Parity<T> {
    parity: i64,
    /// `f(0)` (the value of every `k ≤ 0`), then `f(2m + parity)` at `m + 1`.
    entries: std::sync::Arc<[T]>,
}

impl<T: Copy> Parity<T> {
    /// Entries for `k ≤ 0` and for `0 < k < 2·len` of the given parity.
    fn build(len: usize, parity: i64, f: impl Fn(i64) -> T) -> Parity<T> {
        let parity = parity & 1;
        Parity { parity, entries: std::iter::once(0).chain((0..len as i64).map(|m| 2 * m + parity)).map(f).collect() }
    }

    /// Where `k`'s entry is (for `k > 0`, if it has the table's parity).
    #[inline]
    fn index(k: i64) -> usize {
        if k <= 0 { 0 } else { (k >> 1) as usize + 1 }
    }

    #[inline]
    fn get(&self, k: i64) -> Option<T> {
        if k > 0 && (k ^ self.parity) & 1 != 0 { None } else { self.get_of_parity(k) }
    }

    /// [`Parity::get`] for a `k ≤ 0` or of the table's parity (a BFS rule's
    /// numerators, whose `h` and `Σ` coefficients are even), without the
    /// parity test.
    #[inline]
    fn get_of_parity(&self, k: i64) -> Option<T> {
        debug_assert!(k <= 0 || (k ^ self.parity) & 1 == 0, "numerator {k} of the other parity");
        self.entries.get(Self::index(k)).copied()
    }

    fn bytes(len: usize) -> u64 {
        ((len + 1) * std::mem::size_of::<T>()) as u64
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

/// [`Accept::of`] for a fixed `β/R`, tabulated (16 bytes per entry), and
/// beside it the binomial kernel's test of its common outcome (its rarer
/// side in integers, [`NoRarer`], 8 bytes more). Every entry is computed by
/// the formula itself, so the table changes the speed of the kernel, never
/// its values; other `k` fall back to the formula.
#[derive(Clone, Debug)]
pub struct AcceptTable {
    beta_over_r: f64,
    table: Parity<Accept>,
    no_rarer: Parity<NoRarer>,
}

/// The rarer outcome of an acceptance as the binomial sampler takes it
/// (`binomial::sample_with`): its probability `s` (`p` when `p ≤ ½`, else
/// `q`) and whether it is the failure (`flip`, all ones, or 0), so that a
/// kernel counting `r` rarer outcomes deposits `r + (flip & (n − 2r))`.
/// A certain move is `s = 0` with `flip`: no rare failure, every grain
/// deposits; an impossible one `s = 0` without.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rarer {
    pub s: f64,
    pub flip: u64,
}

impl Rarer {
    #[inline]
    pub fn of(a: Accept) -> Rarer {
        if a.p <= 0.5 { Rarer { s: a.p, flip: 0 } } else { Rarer { s: a.q, flip: u64::MAX } }
    }

    /// The deposits of `n` grains with `r` rarer outcomes.
    #[inline]
    pub fn deposits(&self, n: u64, r: u64) -> u64 {
        r.wrapping_add(self.flip & n.wrapping_sub(2 * r))
    }
}

/// Outcome 0 of the rarer side (probability `s ≤ ½`) tested in integers, for
/// a kernel that takes the same `s` often: `scaled = ⌈s·2^32⌉ + 1` (exact:
/// the scaling is by a power of two) and the side's `flip` (see [`Rarer`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NoRarer {
    scaled: u32,
    /// `flip`'s low half (the whole, sign-extended): 8 bytes an entry, which
    /// a kernel indexes without a shift.
    flip: i32,
}

impl NoRarer {
    pub fn of(r: Rarer) -> NoRarer {
        // `s ≤ ½`, so at most 2^31 + 1.
        NoRarer { scaled: libm::ceil(r.s * 4_294_967_296.0) as u32 + 1, flip: r.flip as i32 }
    }

    /// The deposits of `1 ≤ n < 2^63` trials when the draw gives no rarer
    /// outcome by this test, `None` when it leaves the outcome open (or
    /// `n·scaled` overflows): with `top = draw >> 32`, `top + n·scaled <
    /// 2^32` gives `top + 1 + n·⌈s·2^32⌉ ≤ 2^32 − n`, so `unit(draw) <
    /// (top + 1)·2^-32 ≤ 1 − 2^-32 − n·s`. So `n·s < 1`, below the
    /// rejection's mean, and the binomial's inversion search stops at 0
    /// when `unit(draw)` is below its computed `P(X = 0)`, which is within
    /// `30·2^-52` of `(1 − s)^n ≥ 1 − n·s` (Bernoulli; see the margin of
    /// `binomial`'s shortcut): far inside the test's `2^-32`. It decides the
    /// draws the float shortcut decides but for a sliver of about
    /// `(2n + 1)·2^-32` below its bound, and those with `½ < n·s < 1` too.
    #[inline]
    pub fn deposits(&self, n: u64, draw: u64) -> Option<u64> {
        debug_assert!((1..1 << 63).contains(&n), "trials {n}");
        let t = (n as i64).checked_mul(self.scaled as i64)? as u64;
        ((draw >> 32) + t < 1 << 32).then_some(self.flip as i64 as u64 & n)
    }
}

impl AcceptTable {
    /// The table for window `R`, for numerators `k ≡ parity (mod 2)`.
    pub fn for_window(beta_over_r: f64, window: u64, parity: i64) -> AcceptTable {
        let len = len_for_window(window);
        AcceptTable {
            beta_over_r,
            table: Parity::build(len, parity, |k| Accept::of(k, beta_over_r)),
            no_rarer: Parity::build(len, parity, |k| NoRarer::of(Rarer::of(Accept::of(k, beta_over_r)))),
        }
    }

    /// Bytes of [`AcceptTable::for_window`]'s tables (for memory estimates,
    /// without building them).
    pub fn bytes_for_window(window: u64) -> u64 {
        Parity::<Accept>::bytes(len_for_window(window)) + Parity::<NoRarer>::bytes(len_for_window(window))
    }

    #[inline]
    pub fn get(&self, k: i64) -> Accept {
        self.table.get(k).unwrap_or_else(|| Accept::of(k, self.beta_over_r))
    }

    /// The [`NoRarer`] entries, numerator `k` (of the table's parity, or
    /// `k ≤ 0`) at [`AcceptTable::index_of_parity`]`(k)`, for a kernel's
    /// loop.
    #[inline]
    pub fn no_rarer_entries(&self) -> &[NoRarer] {
        &self.no_rarer.entries
    }

    /// Where numerator `k` (of the table's parity, or `k ≤ 0`) is in
    /// [`AcceptTable::no_rarer_entries`] (past its end when beyond it).
    #[inline]
    pub fn index_of_parity(k: i64) -> usize {
        Parity::<NoRarer>::index(k)
    }
}

/// `unit(draw) < p` without floats: `unit(draw) = m·2^-53` with
/// `m = draw >> 11`, and `p·2^53` is exact (a power-of-two scaling of a
/// number in `[0, 1]`), so the test is `m < ⌈p·2^53⌉`.
#[inline]
pub fn threshold(p: f64) -> u64 {
    libm::ceil(p * (1u64 << 53) as f64) as u64
}

/// `m < t` for the draw's 53 bits `m`, taking the draw only when `t`
/// leaves the outcome open (`0 < t < 2^53`).
#[inline]
fn decide(t: u64, draw: impl FnOnce() -> u64) -> bool {
    if t.wrapping_sub(1) < (1 << 53) - 1 { draw() >> 11 < t } else { t != 0 }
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
    /// (`k ≤ 0`, or a threshold of `2^53`: every draw is below it) or an
    /// impossible one (threshold 0) takes no draw.
    #[inline]
    pub fn accepts(&self, k: i64, draw: impl FnOnce() -> u64) -> bool {
        let t = self.table.get(k).unwrap_or_else(|| threshold(Accept::of(k, self.beta_over_r).p));
        decide(t, draw)
    }

    /// [`ThresholdTable::accepts`] for a numerator of the table's parity
    /// (or `k ≤ 0`): a BFS rule's.
    #[inline]
    pub fn accepts_of_parity(&self, k: i64, draw: impl FnOnce() -> u64) -> bool {
        // The certain moves first: on a developed bed they are most moves.
        k <= 0 || self.accepts_at(k, Parity::<u64>::index(k), draw)
    }

    /// [`ThresholdTable::accepts_of_parity`] for a numerator `k > 0` whose
    /// index (`(k >> 1) + 1`) the caller has at hand.
    #[inline]
    pub fn accepts_at(&self, k: i64, index: usize, draw: impl FnOnce() -> u64) -> bool {
        debug_assert!(k > 0 && (k ^ self.table.parity) & 1 == 0 && index == Parity::<u64>::index(k), "numerator {k}");
        match self.table.entries.get(index) {
            // The impossible moves (0) and those of threshold 2^53 compare
            // right with any draw; they are too rare to skip it for.
            Some(&t) => draw() >> 11 < t,
            None => decide(threshold(Accept::of(k, self.beta_over_r).p), draw),
        }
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
                    let of_parity = k <= 0 || (k - parity) % 2 == 0;
                    if of_parity {
                        // Held up to the table's end, and then the formula's.
                        let held = t.no_rarer_entries().get(AcceptTable::index_of_parity(k)).copied();
                        assert_eq!(held.is_some(), k < 2 * len, "k {k} R {window}");
                        let want = NoRarer::of(Rarer::of(a));
                        assert_eq!(held.unwrap_or(want), want, "rarer k {k} b {b} R {window}");
                    }
                    for draw in
                        [0, 1 << 11, u64::MAX, 0x8000_0000_0000_0000, (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)]
                    {
                        assert_eq!(e.accepts(k, || draw), unit(draw) < a.p, "threshold k {k} b {b} draw {draw}");
                        if of_parity {
                            assert_eq!(e.accepts_of_parity(k, || draw), unit(draw) < a.p, "k {k} b {b} draw {draw}");
                        }
                    }
                }
            }
        }
        // One entry for every k ≤ 0, then one per numerator of the parity.
        assert_eq!(AcceptTable::bytes_for_window(1024), (16 + 8) * ((1 << 17) + 1));
        assert_eq!(ThresholdTable::bytes_for_window(2), 8 * 4097);
    }

    /// A certain move (threshold `2^53` and above) and an impossible one
    /// (0) are decided without the draw; the rarer outcome is the failure
    /// exactly when `p > ½`, and counts back to deposits on either side.
    #[test]
    fn decided_moves_take_no_draw_and_the_rarer_side_counts_back() {
        let never = || -> u64 { panic!("a draw was taken") };
        assert!(decide(1 << 53, never) && decide(u64::MAX, never) && !decide(0, never));
        assert!(decide((1 << 53) - 1, || u64::MAX - (1 << 11)) && !decide((1 << 53) - 1, || u64::MAX));
        assert_eq!(Rarer::of(Accept::CERTAIN), Rarer { s: 0.0, flip: u64::MAX });
        assert_eq!(Rarer::of(Accept { p: 0.0, q: 1.0 }), Rarer { s: 0.0, flip: 0 });
        let half = Accept { p: 0.5, q: 0.5 };
        assert_eq!(Rarer::of(half).flip, 0, "p = ½ samples the successes");
        let (hi, lo) = (Rarer::of(Accept { p: 0.75, q: 0.25 }), Rarer::of(Accept { p: 0.25, q: 0.75 }));
        assert_eq!((hi.s, lo.s), (0.25, 0.25));
        for (n, r) in [(0, 0), (7, 0), (7, 3), (7, 7), (u64::MAX / 2, 5)] {
            assert_eq!((hi.deposits(n, r), lo.deposits(n, r)), (n - r, r), "n {n} r {r}");
        }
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
