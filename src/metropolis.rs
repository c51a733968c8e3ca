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

/// [`Accept::of`] for a fixed `β/R`, tabulated for small `k`. Every entry is
/// computed by `Accept::of` itself, so the table changes the speed of the
/// kernel, never its values; larger `k` fall back to the direct formula.
#[derive(Clone, Debug)]
pub struct AcceptTable {
    beta_over_r: f64,
    table: std::sync::Arc<[Accept]>,
}

impl AcceptTable {
    /// The shortest table (128 KiB).
    pub const LEN: usize = 8192;
    /// The longest (4 MiB).
    pub const MAX_LEN: usize = 1 << 18;

    pub fn new(beta_over_r: f64) -> AcceptTable {
        Self::with_len(beta_over_r, Self::LEN)
    }

    /// Entries for `k < len`. BFS numerators are `k ≈ 2R·Δh + R`, so a
    /// table of `256·R` entries covers height differences up to 128 grains
    /// whatever the window: [`AcceptTable::for_window`].
    pub fn with_len(beta_over_r: f64, len: usize) -> AcceptTable {
        let table = (0..len as i64).map(|k| Accept::of(k, beta_over_r)).collect();
        AcceptTable { beta_over_r, table }
    }

    /// The table for window `R`: `256·R` entries, within `LEN ..= MAX_LEN`
    /// (without it, wide windows fell back to `exp` for any height
    /// difference above 4 grains at `R = 1024`).
    pub fn for_window(beta_over_r: f64, window: u64) -> AcceptTable {
        Self::with_len(beta_over_r, Self::len_for_window(window))
    }

    fn len_for_window(window: u64) -> usize {
        window.saturating_mul(256).clamp(Self::LEN as u64, Self::MAX_LEN as u64) as usize
    }

    /// Bytes of [`AcceptTable::for_window`]'s table (for memory estimates,
    /// without building it).
    pub fn bytes_for_window(window: u64) -> u64 {
        (Self::len_for_window(window) * std::mem::size_of::<Accept>()) as u64
    }

    #[inline]
    pub fn get(&self, k: i64) -> Accept {
        if k <= 0 {
            Accept::CERTAIN
        } else if (k as u64) < self.table.len() as u64 {
            self.table[k as usize]
        } else {
            Accept::of(k, self.beta_over_r)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_the_formula() {
        for b in [0.0, 1e-300, 0.03125, 1.0, 7.5, 1e300] {
            let t = AcceptTable::new(b);
            for k in (-5..20_000).chain([i64::MAX / 4, i64::MIN]) {
                assert_eq!(t.get(k), Accept::of(k, b), "k {k} b {b}");
            }
            let wide = AcceptTable::for_window(b, 1024);
            assert_eq!(wide.table.len(), AcceptTable::MAX_LEN);
            assert_eq!(AcceptTable::bytes_for_window(1024), 16 << 18);
            assert_eq!(AcceptTable::for_window(b, 32).table.len(), AcceptTable::LEN);
            for k in (-5..300_000).step_by(7).chain([i64::MAX / 4, i64::MIN]) {
                assert_eq!(wide.get(k), Accept::of(k, b), "k {k} b {b}");
            }
        }
    }
}
