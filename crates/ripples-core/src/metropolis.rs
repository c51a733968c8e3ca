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

/// [`Accept::of`] for a fixed `β/R`, tabulated (16 bytes per entry). Every
/// entry is computed by the formula itself, so the table changes the speed
/// of the kernel, never its values; other `k` fall back to the formula.
#[derive(Clone, Debug)]
pub struct AcceptTable {
    beta_over_r: f64,
    table: Parity<Accept>,
}

impl AcceptTable {
    /// The table for window `R`, for numerators `k ≡ parity (mod 2)`.
    pub fn for_window(beta_over_r: f64, window: u64, parity: i64) -> AcceptTable {
        AcceptTable {
            beta_over_r,
            table: Parity::build(len_for_window(window), parity, |k| Accept::of(k, beta_over_r)),
        }
    }

    /// Bytes of [`AcceptTable::for_window`]'s table (for memory estimates,
    /// without building it).
    pub fn bytes_for_window(window: u64) -> u64 {
        Parity::<Accept>::bytes(len_for_window(window))
    }

    #[inline]
    pub fn get(&self, k: i64) -> Accept {
        if k <= 0 { Accept::CERTAIN } else { self.table.get(k).unwrap_or_else(|| Accept::of(k, self.beta_over_r)) }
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
        assert_eq!(AcceptTable::bytes_for_window(1024), 16 << 17);
        assert_eq!(ThresholdTable::bytes_for_window(2), 8 * 4096);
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
