//! One decision for the whole kit: Holm's step-down procedure over every
//! p-value of the first-step and statistical tiers.
//!
//! A kit run tests hundreds of hypotheses (each case × observable × step,
//! mean and variance; each first-step case), strongly dependent along time.
//! Holm's procedure keeps the probability of rejecting any true hypothesis
//! at or below `α` under any dependence, so a correct implementation fails
//! the kit in at most `α` of runs when the p-values are valid; the kit's
//! calibration measures the rate actually reached.

/// The kit's family-wise false-alarm level: half the rate the kit
/// promises (1 % of runs of a correct implementation), because the
/// p-values that decide lie far in the tails (Holm looks at `p ≈ α/m`,
/// `m ≈ 300`), where the normal approximations behind them (the mean of
/// 10^3 skewed `h_max` values, say) are least exact; the margin absorbs
/// that error, and the calibration measures the rate reached.
pub const ALPHA: f64 = 0.005;

/// Holm-adjusted p-values, in the order of `p`: the smallest `α` at which
/// each hypothesis is rejected. `p_(i)·(m − i)` (0-based rank `i`), made
/// monotone and capped at 1.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    // A NaN counts as 0: it is no evidence of conformance (see `two_sided`).
    let key = |i: usize| if p[i].is_nan() { 0.0 } else { p[i] };
    order.sort_by(|&a, &b| key(a).total_cmp(&key(b)).then(a.cmp(&b)));
    let mut adjusted = vec![0.0; m];
    let mut running: f64 = 0.0;
    for (rank, &i) in order.iter().enumerate() {
        let q = (key(i) * (m - rank) as f64).min(1.0);
        running = running.max(q);
        adjusted[i] = running;
    }
    adjusted
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holm_adjusts_by_rank_and_stays_monotone() {
        let close = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-15);
        // Sorted: 0.001 (×4), 0.01 (×3), 0.02 (×2), 0.5 (×1).
        let adj = holm(&[0.02, 0.001, 0.5, 0.01]);
        assert!(close(&adj, &[0.04, 0.004, 0.5, 0.03]), "{adj:?}");
        // 0.02·1 would fall below the 0.015·2 before it: monotone.
        let adj = holm(&[0.015, 0.02, 0.001]);
        assert!(close(&adj, &[0.03, 0.03, 0.003]), "{adj:?}");
        assert_eq!(holm(&[0.9, 0.8]), [1.0, 1.0]);
        assert!(holm(&[]).is_empty());
    }

    #[test]
    fn a_nan_p_value_is_rejected() {
        let adj = holm(&[0.5, f64::NAN]);
        assert_eq!(adj[1], 0.0);
        assert_eq!(adj[0], 0.5, "the other p-value is the second of two");
    }

    /// With `m` independent uniform p-values, Holm rejects any in at most
    /// `α` of families (here 2000 families of 50, α = 0.05: at most about
    /// 5 % plus sampling error).
    #[test]
    fn holm_controls_the_family_wise_rate_on_uniform_p_values() {
        use rand::Rng;
        let mut g = crate::stats::testutil::seeded(11);
        let families = 2000;
        let rejected = (0..families)
            .filter(|_| {
                let p: Vec<f64> = (0..50).map(|_| crate::rng::unit(g.next_u64())).collect();
                holm(&p).iter().any(|&a| a <= 0.05)
            })
            .count();
        let rate = rejected as f64 / families as f64;
        assert!(rate < 0.065 && rate > 0.03, "family-wise rate {rate}");
    }
}
