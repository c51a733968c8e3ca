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
