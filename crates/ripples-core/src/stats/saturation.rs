//! Exponential saturation: `y = c + A (1 - exp(-t/τ))`.
//!
//! For fixed τ the model is linear in `(c, A)`, so the fit profiles the
//! residual sum of squares over τ: a log-spaced grid locates the minimum,
//! golden-section search on `ln τ` refines it inside the neighbouring grid
//! cells, and `(c, A)` come from linear least squares at each τ. A minimum
//! on the first or last grid point means τ is not resolved by the data.
//!
//! Cost: about `(resamples + 1) · (grid + 60) · n` evaluations of `expm1`
//! for `n` time points.

use super::interval::{check_failures, check_resamples};
use super::resample::{Purpose, below, generator};
use super::{
    Estimate, Outcome, Undetermined, check_finite, check_level, is_constant, mean_unchecked, percentile_estimate,
    same_len,
};

/// Whether the offset `c` is fitted or fixed at 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Offset {
    /// `c` is a free parameter.
    Free,
    /// `c = 0`: the law `y = A (1 - exp(-t/τ))`, e.g. σ(t) = σ_as (1 - e^(-α t))
    /// with `A = σ_as`, `α = 1/τ`; `t` counts from the start of growth.
    Zero,
}

/// How the intervals of a [`SaturationFit`] were obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum SaturationCi {
    /// Residuals of the one series resampled (assumes independent errors).
    ResidualBootstrap,
    /// Replicas resampled and their mean series refitted.
    ReplicaBootstrap,
}

/// Settings of [`saturation_fit`] and [`saturation_fit_ensemble`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SaturationOptions {
    /// Fit `c` or fix it at 0.
    pub offset: Offset,
    /// Confidence level of the intervals.
    pub level: f64,
    /// Bootstrap resamples (at least [`super::min_resamples`]).
    pub resamples: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
    /// Points of the log-spaced τ grid (at least 8).
    pub grid: usize,
    /// The grid's largest τ, as a multiple of the time span (`max t - min t`;
    /// `max t` with [`Offset::Zero`]). A best τ at this edge means the series
    /// does not saturate within the data. The smallest τ is a tenth of the
    /// smallest time step.
    pub max_tau_factor: f64,
}

impl Default for SaturationOptions {
    /// Free offset, 95 %, 400 resamples, seed 0, a 200-point grid, τ at
    /// most the time span.
    fn default() -> Self {
        SaturationOptions { offset: Offset::Free, level: 0.95, resamples: 400, seed: 0, grid: 200, max_tau_factor: 1.0 }
    }
}

/// A fitted saturation law `y = c + A (1 - exp(-t/τ))`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SaturationFit {
    /// The amplitude `A > 0` (the rise from `c` to the plateau).
    pub amplitude: Estimate,
    /// The time constant `τ > 0`.
    pub tau: Estimate,
    /// The rate `α = 1/τ`.
    pub rate: Estimate,
    /// The offset `c` (exactly 0, with a zero-width interval, under
    /// [`Offset::Zero`]).
    pub offset: Estimate,
    /// Whether `c` was fixed at 0.
    pub offset_fixed: bool,
    /// The plateau `c + A` (its interval from the same refits, so the
    /// correlation of `c` and `A` is accounted for).
    pub plateau: Estimate,
    /// `1 - SSE / Σ(y - ȳ)²` of the fitted series (the mean series for an
    /// ensemble).
    pub r_squared: f64,
    /// Number of time points.
    pub n: usize,
    /// Bootstrap resamples whose refit succeeded (the intervals use these).
    pub resamples_used: usize,
    /// Bootstrap resamples whose refit was Undetermined.
    pub resamples_failed: usize,
    /// How the intervals were obtained.
    pub ci: SaturationCi,
}

impl SaturationFit {
    /// The fitted value at `t`.
    pub fn predict(&self, t: f64) -> f64 {
        self.offset.value + self.amplitude.value * -libm::expm1(-t / self.tau.value)
    }
}

/// The saturation law fitted to one series `y(t)`, with residual-bootstrap
/// intervals (percentile, `options.resamples` refits of fitted values plus
/// resampled residuals, seeded by `options.seed`).
///
/// The residual bootstrap assumes independent errors; successive values of
/// one simulated series are usually correlated, so prefer
/// [`saturation_fit_ensemble`] when replicas exist. `t` need not be sorted.
/// Undetermined for unequal lengths, fewer than 4 distinct times, a
/// non-finite value, a constant `y`, a best τ on an edge of the grid (the
/// series does not saturate within the data, or jumps faster than the
/// sampling), `A <= 0` (no rise), or more than
/// [`super::MAX_FAILED_FRACTION`] of the refits Undetermined.
pub fn saturation_fit(t: &[f64], y: &[f64], options: &SaturationOptions) -> Outcome<SaturationFit> {
    same_len("t", t, "y", y)?;
    check_finite("y", y)?;
    let problem = Problem::new(t, options)?;
    let best = problem.fit(y)?;
    let fitted: Vec<f64> = problem.t.iter().map(|&ti| best.value_at(ti)).collect();
    let residuals: Vec<f64> = y.iter().zip(&fitted).map(|(yi, fi)| yi - fi).collect();
    let mut g = generator(options.seed, Purpose::ResidualBootstrap);
    let mut ys = vec![0.0; y.len()];
    let mut draws = Vec::with_capacity(options.resamples);
    let mut first_failure = None;
    for _ in 0..options.resamples {
        for (slot, f) in ys.iter_mut().zip(&fitted) {
            *slot = f + residuals[below(&mut g, residuals.len())];
        }
        match problem.fit(&ys) {
            Ok(p) => draws.push(p),
            Err(e) => {
                first_failure.get_or_insert(e);
            }
        }
    }
    problem.finish(best, draws, first_failure, SaturationCi::ResidualBootstrap)
}

/// The saturation law fitted to the mean of `replicas` (each a series on
/// the times `t`), with intervals from a bootstrap over replicas: each of
/// `options.resamples` resamples draws the replicas with replacement
/// (seeded by `options.seed`), averages them and refits.
///
/// Assumes the replicas are independent (different seeds); correlation in
/// time within a replica is then accounted for. Undetermined as
/// [`saturation_fit`] (applied to the mean series), for fewer than 2
/// replicas, a replica whose length differs from `t`'s, or identical
/// replicas (no ensemble spread).
pub fn saturation_fit_ensemble<S: AsRef<[f64]>>(
    t: &[f64],
    replicas: &[S],
    options: &SaturationOptions,
) -> Outcome<SaturationFit> {
    if replicas.len() < 2 {
        return Err(Undetermined::new(format!("{} replica(s): an ensemble needs at least 2", replicas.len())));
    }
    for (i, r) in replicas.iter().enumerate() {
        let r = r.as_ref();
        same_len("t", t, &format!("replica {i}"), r)?;
        check_finite(&format!("replica {i}"), r)?;
    }
    let first = replicas[0].as_ref();
    if replicas.iter().all(|r| r.as_ref() == first) {
        return Err(Undetermined::new(format!(
            "all {} replicas are identical: no ensemble spread to bootstrap",
            replicas.len()
        )));
    }
    let problem = Problem::new(t, options)?;
    let mut ybar = vec![0.0; t.len()];
    mean_series(replicas, 0..replicas.len(), &mut ybar);
    let best = problem.fit(&ybar).map_err(|e| Undetermined::new(format!("ensemble mean: {}", e.reason)))?;
    let mut g = generator(options.seed, Purpose::ReplicaBootstrap);
    let mut ys = vec![0.0; t.len()];
    let mut draws = Vec::with_capacity(options.resamples);
    let mut first_failure = None;
    let mut picks = vec![0; replicas.len()];
    for _ in 0..options.resamples {
        for p in picks.iter_mut() {
            *p = below(&mut g, replicas.len());
        }
        mean_series(replicas, picks.iter().copied(), &mut ys);
        match problem.fit(&ys) {
            Ok(p) => draws.push(p),
            Err(e) => {
                first_failure.get_or_insert(e);
            }
        }
    }
    problem.finish(best, draws, first_failure, SaturationCi::ReplicaBootstrap)
}

/// `out` = the mean of the replicas `picks` (summed in the order given).
fn mean_series<S: AsRef<[f64]>>(replicas: &[S], picks: impl ExactSizeIterator<Item = usize>, out: &mut [f64]) {
    out.fill(0.0);
    let count = picks.len() as f64;
    for i in picks {
        for (o, v) in out.iter_mut().zip(replicas[i].as_ref()) {
            *o += v;
        }
    }
    out.iter_mut().for_each(|v| *v /= count);
}

/// One fitted parameter set.
#[derive(Clone, Copy, Debug)]
struct Params {
    c: f64,
    a: f64,
    tau: f64,
    sse: f64,
    syy: f64,
}

impl Params {
    fn value_at(&self, t: f64) -> f64 {
        self.c + self.a * -libm::expm1(-t / self.tau)
    }
}

/// The times, the τ grid and the settings shared by all refits.
struct Problem<'a> {
    t: &'a [f64],
    offset: Offset,
    level: f64,
    resamples: usize,
    /// ln τ of the grid points, increasing.
    grid: Vec<f64>,
    /// Scratch for the basis `1 - exp(-t/τ)`.
    basis: std::cell::RefCell<Vec<f64>>,
}

impl<'a> Problem<'a> {
    fn new(t: &'a [f64], o: &SaturationOptions) -> Outcome<Problem<'a>> {
        check_level(o.level)?;
        check_resamples(o.resamples, o.level)?;
        check_finite("t", t)?;
        if o.grid < 8 {
            return Err(Undetermined::new(format!("a τ grid of {} points is too coarse (at least 8)", o.grid)));
        }
        if !(o.max_tau_factor > 0.0 && o.max_tau_factor.is_finite()) {
            return Err(Undetermined::new(format!("max_tau_factor = {} must be positive", o.max_tau_factor)));
        }
        let mut sorted = t.to_vec();
        sorted.sort_by(f64::total_cmp);
        sorted.dedup();
        if sorted.len() < 4 {
            return Err(Undetermined::new(format!(
                "{} distinct time(s) among {} points: a saturation fit needs at least 4",
                sorted.len(),
                t.len()
            )));
        }
        let span = match o.offset {
            Offset::Free => sorted[sorted.len() - 1] - sorted[0],
            Offset::Zero => {
                if sorted[0] < 0.0 {
                    return Err(Undetermined::new(format!(
                        "time {} < 0: with the offset fixed at 0, t counts from the start of growth",
                        sorted[0]
                    )));
                }
                sorted[sorted.len() - 1]
            }
        };
        let min_step = sorted.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
        let (lo, hi) = (libm::log(0.1 * min_step), libm::log(o.max_tau_factor * span));
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(Undetermined::new(format!(
                "no τ range: smallest time step {min_step}, largest τ {}",
                o.max_tau_factor * span
            )));
        }
        let m = o.grid - 1;
        let grid = (0..o.grid).map(|i| lo + (hi - lo) * i as f64 / m as f64).collect();
        Ok(Problem {
            t,
            offset: o.offset,
            level: o.level,
            resamples: o.resamples,
            grid,
            basis: std::cell::RefCell::new(vec![0.0; t.len()]),
        })
    }

    /// Linear least squares in `(c, A)` at fixed τ.
    fn at_tau(&self, y: &[f64], my: f64, syy: f64, ln_tau: f64) -> Params {
        let tau = libm::exp(ln_tau);
        let mut f = self.basis.borrow_mut();
        for (fi, &ti) in f.iter_mut().zip(self.t) {
            *fi = -libm::expm1(-ti / tau);
        }
        let (c, a) = match self.offset {
            Offset::Free => {
                let mf = mean_unchecked(&f);
                let (mut sff, mut sfy) = (0.0, 0.0);
                for (&fi, &yi) in f.iter().zip(y) {
                    sff += (fi - mf) * (fi - mf);
                    sfy += (fi - mf) * (yi - my);
                }
                if sff > 0.0 {
                    let a = sfy / sff;
                    (my - a * mf, a)
                } else {
                    (my, 0.0)
                }
            }
            Offset::Zero => {
                let (mut sff, mut sfy) = (0.0, 0.0);
                for (&fi, &yi) in f.iter().zip(y) {
                    sff += fi * fi;
                    sfy += fi * yi;
                }
                (0.0, if sff > 0.0 { sfy / sff } else { 0.0 })
            }
        };
        let mut sse = 0.0;
        for (&fi, &yi) in f.iter().zip(y) {
            let r = yi - c - a * fi;
            sse += r * r;
        }
        Params { c, a, tau, sse, syy }
    }

    /// The least-squares fit of one series.
    fn fit(&self, y: &[f64]) -> Outcome<Params> {
        if is_constant(y) {
            return Err(Undetermined::new(format!("all {} values equal {}: nothing saturates", y.len(), y[0])));
        }
        let my = mean_unchecked(y);
        let syy: f64 = y.iter().map(|v| (v - my) * (v - my)).sum();
        let mut best_i = 0;
        let mut best = self.at_tau(y, my, syy, self.grid[0]);
        for (i, &u) in self.grid.iter().enumerate().skip(1) {
            let p = self.at_tau(y, my, syy, u);
            if p.sse < best.sse {
                best = p;
                best_i = i;
            }
        }
        let last = self.grid.len() - 1;
        if best_i == last {
            return Err(Undetermined::new(format!(
                "best τ at the upper grid edge ({:.4e}): the series does not saturate within the data",
                libm::exp(self.grid[last])
            )));
        }
        if best_i == 0 {
            return Err(Undetermined::new(format!(
                "best τ at the lower grid edge ({:.4e}): the series reaches its plateau faster than the sampling \
                 resolves, so τ is not determined (does not saturate gradually)",
                libm::exp(self.grid[0])
            )));
        }
        // Golden-section search on ln τ between the neighbouring grid points.
        const INV_PHI: f64 = 0.618_033_988_749_894_9;
        let (mut a, mut b) = (self.grid[best_i - 1], self.grid[best_i + 1]);
        let mut x1 = b - INV_PHI * (b - a);
        let mut x2 = a + INV_PHI * (b - a);
        let mut f1 = self.at_tau(y, my, syy, x1);
        let mut f2 = self.at_tau(y, my, syy, x2);
        for _ in 0..60 {
            if f1.sse <= f2.sse {
                b = x2;
                x2 = x1;
                f2 = f1;
                x1 = b - INV_PHI * (b - a);
                f1 = self.at_tau(y, my, syy, x1);
            } else {
                a = x1;
                x1 = x2;
                f1 = f2;
                x2 = a + INV_PHI * (b - a);
                f2 = self.at_tau(y, my, syy, x2);
            }
            if b - a < 1e-12 {
                break;
            }
        }
        for p in [f1, f2] {
            if p.sse < best.sse {
                best = p;
            }
        }
        if best.a.is_nan() || best.a <= 0.0 {
            return Err(Undetermined::new(format!(
                "fitted amplitude A = {} is not positive: the series does not rise to a plateau",
                best.a
            )));
        }
        Ok(best)
    }

    fn finish(
        &self,
        best: Params,
        draws: Vec<Params>,
        first_failure: Option<Undetermined>,
        ci: SaturationCi,
    ) -> Outcome<SaturationFit> {
        let failed = self.resamples - draws.len();
        check_failures(self.resamples, failed, "the refit was undetermined").map_err(|e| {
            let why = first_failure.map(|f| format!("; first: {}", f.reason)).unwrap_or_default();
            Undetermined::new(format!("τ is not identifiable: {}{why}", e.reason))
        })?;
        let level = self.level;
        let pick = |value: f64, get: fn(&Params) -> f64| {
            let mut v: Vec<f64> = draws.iter().map(get).collect();
            percentile_estimate(value, &mut v, level)
        };
        let offset_fixed = self.offset == Offset::Zero;
        Ok(SaturationFit {
            amplitude: pick(best.a, |p| p.a),
            tau: pick(best.tau, |p| p.tau),
            rate: pick(1.0 / best.tau, |p| 1.0 / p.tau),
            offset: if offset_fixed { Estimate { value: 0.0, lo: 0.0, hi: 0.0, level } } else { pick(best.c, |p| p.c) },
            offset_fixed,
            plateau: pick(best.c + best.a, |p| p.c + p.a),
            r_squared: 1.0 - best.sse / best.syy,
            n: self.t.len(),
            resamples_used: draws.len(),
            resamples_failed: failed,
            ci,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{assert_undetermined, normal, seeded};
    use super::*;

    fn times() -> Vec<f64> {
        (0..=100).map(|i| i as f64 * 2.0).collect()
    }

    /// `y = 1 + 4 (1 − e^(−t/20))` plus normal noise of sd 0.05 on `times()`.
    fn noisy_saturation(seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut g = seeded(seed);
        let t = times();
        let y = t.iter().map(|&t| 1.0 + 4.0 * (1.0 - libm::exp(-t / 20.0)) + 0.05 * normal(&mut g)).collect();
        (t, y)
    }

    #[test]
    fn recovers_tau_of_one_series() {
        let (t, y) = noisy_saturation(61);
        let o = SaturationOptions { seed: 1, resamples: 200, ..Default::default() };
        let f = saturation_fit(&t, &y, &o).unwrap();
        assert!((f.tau.value / 20.0 - 1.0).abs() < 0.03, "{}", f.tau);
        assert!(f.tau.contains(20.0) && f.amplitude.contains(4.0) && f.offset.contains(1.0), "{f:?}");
        assert!(f.rate.contains(0.05) && (f.rate.value * f.tau.value - 1.0).abs() < 1e-12);
        assert!(f.tau.half_width() < 0.05 * 20.0 && f.tau.half_width() > 0.001, "{}", f.tau);
        assert!(f.r_squared > 0.99 && !f.offset_fixed && f.ci == SaturationCi::ResidualBootstrap);
        assert_eq!((f.n, f.resamples_used + f.resamples_failed), (101, 200));
        assert!(
            (f.plateau.value - 5.0).abs() < 0.05
                && f.plateau.contains(5.0)
                && (f.predict(20.0) - (1.0 + 4.0 * (1.0 - (-1f64).exp()))).abs() < 0.05
        );
        let again = saturation_fit(&t, &y, &o).unwrap();
        assert_eq!(f, again);
    }

    #[test]
    fn sigma_law_with_zero_offset() {
        // σ(t) = σ_as (1 - exp(-α t)), σ_as = 2.5, α = 0.05.
        let mut g = seeded(62);
        let t: Vec<f64> = (1..=80).map(|i| i as f64).collect();
        let y: Vec<f64> = t.iter().map(|&t| 2.5 * (1.0 - libm::exp(-0.05 * t)) + 0.02 * normal(&mut g)).collect();
        let o = SaturationOptions { offset: Offset::Zero, seed: 2, resamples: 200, ..Default::default() };
        let f = saturation_fit(&t, &y, &o).unwrap();
        assert!(f.offset_fixed && f.offset.value == 0.0 && f.offset.half_width() == 0.0);
        assert!(f.rate.contains(0.05) && f.amplitude.contains(2.5), "{f:?}");
        assert!((f.rate.value / 0.05 - 1.0).abs() < 0.03 && f.rate.half_width() < 0.003, "{}", f.rate);
    }

    #[test]
    fn ensemble_fit_bootstraps_over_replicas() {
        let mut g = seeded(63);
        let t = times();
        // Each replica has its own plateau and correlated (random-walk) noise.
        let replicas: Vec<Vec<f64>> = (0..20)
            .map(|_| {
                let a = 4.0 + 0.2 * normal(&mut g);
                let mut walk = 0.0;
                t.iter()
                    .map(|&t| {
                        walk = 0.9 * walk + 0.05 * normal(&mut g);
                        a * (1.0 - libm::exp(-t / 25.0)) + walk
                    })
                    .collect()
            })
            .collect();
        let o = SaturationOptions { seed: 3, resamples: 200, ..Default::default() };
        let f = saturation_fit_ensemble(&t, &replicas, &o).unwrap();
        assert_eq!(f.ci, SaturationCi::ReplicaBootstrap);
        assert!(f.tau.contains(25.0) && f.amplitude.contains(4.0) && f.offset.contains(0.0), "{f:?}");
        assert!((f.tau.value / 25.0 - 1.0).abs() < 0.04, "{}", f.tau);
        // The plateau spread across replicas (0.2/√20 = 0.045) dominates A's interval.
        assert!((0.05..0.15).contains(&f.amplitude.half_width()), "{}", f.amplitude);
        assert_eq!(f, saturation_fit_ensemble(&t, &replicas, &o).unwrap());
        let slices: Vec<&[f64]> = replicas.iter().map(|r| r.as_slice()).collect();
        assert_eq!(f, saturation_fit_ensemble(&t, &slices, &o).unwrap());
    }

    #[test]
    fn saturation_degenerate_inputs() {
        let t = times();
        let o = SaturationOptions { resamples: 100, ..Default::default() };
        // A straight ramp never saturates; a step saturates instantly.
        let ramp: Vec<f64> = t.iter().map(|&t| 0.5 * t).collect();
        assert_undetermined(saturation_fit(&t, &ramp, &o), "does not saturate");
        let step: Vec<f64> = t.iter().map(|&t| if t > 0.0 { 3.0 } else { 0.0 }).collect();
        assert_undetermined(saturation_fit(&t, &step, &o), "lower grid edge");
        let fall: Vec<f64> = t.iter().map(|&t| libm::exp(-t / 20.0)).collect();
        assert_undetermined(saturation_fit(&t, &fall, &o), "not positive");
        assert_undetermined(saturation_fit(&t, &vec![2.0; t.len()], &o), "equal");
        assert_undetermined(saturation_fit(&[0.0, 1.0, 2.0], &[0.0, 1.0, 1.5], &o), "at least 4");
        assert_undetermined(saturation_fit(&[], &[], &o), "at least 4");
        assert_undetermined(saturation_fit(&[1.0, 1.0, 2.0, 2.0, 3.0], &[0.0, 0.1, 1.0, 1.1, 1.5], &o), "distinct");
        let mut nan = ramp.clone();
        nan[3] = f64::NAN;
        assert_undetermined(saturation_fit(&t, &nan, &o), "non-finite");
        assert_undetermined(saturation_fit(&t, &ramp[1..], &o), "values");
        let few = SaturationOptions { resamples: 10, ..o };
        assert_undetermined(saturation_fit(&t, &ramp, &few), "too few");
        let neg: Vec<f64> = t.iter().map(|&t| t - 10.0).collect();
        let zero = SaturationOptions { offset: Offset::Zero, ..o };
        assert_undetermined(saturation_fit(&neg, &ramp, &zero), "t counts from the start");
        // Pure noise: τ is not identifiable across refits (or at an edge).
        let mut g = seeded(64);
        let noise: Vec<f64> = t.iter().map(|_| normal(&mut g)).collect();
        assert!(saturation_fit(&t, &noise, &o).is_err());
        // Ensembles.
        let one = vec![ramp.clone()];
        assert_undetermined(saturation_fit_ensemble(&t, &one, &o), "at least 2");
        let same = vec![ramp.clone(), ramp.clone()];
        assert_undetermined(saturation_fit_ensemble(&t, &same, &o), "identical");
        let short = vec![ramp.clone(), ramp[1..].to_vec()];
        assert_undetermined(saturation_fit_ensemble(&t, &short, &o), "replica 1");
        let ramps = vec![ramp.clone(), ramp.iter().map(|v| v * 1.1).collect()];
        assert_undetermined(saturation_fit_ensemble(&t, &ramps, &o), "ensemble mean");
    }

    #[test]
    fn residual_bootstrap_intervals_are_pinned() {
        // The refits are of the fitted values plus residuals drawn with
        // replacement. Resampling the residuals with the opposite sign gives
        // intervals of the same width on noise this symmetric, which the
        // coverage tests above cannot tell apart; the values pin the rule
        // (a change to them is value-breaking). The point estimates pin the
        // fit itself: the grid search, its golden-section refinement and the
        // linear least squares at each τ.
        let (t, y) = noisy_saturation(64);
        let o = SaturationOptions { seed: 3, resamples: 100, ..Default::default() };
        let f = saturation_fit(&t, &y, &o).unwrap();
        let points: Vec<u64> = [f.tau.value, f.amplitude.value, f.offset.value, f.r_squared].map(f64::to_bits).to_vec();
        assert_eq!(
            points,
            [4626305312387428725, 4616241693196776119, 4606748361270998468, 4607149173023864971],
            "{f:?}"
        );
        let bits: Vec<u64> =
            [f.tau.lo, f.tau.hi, f.amplitude.lo, f.amplitude.hi, f.offset.lo, f.offset.hi].map(f64::to_bits).to_vec();
        assert_eq!(
            bits,
            [
                4626173375216910228,
                4626447697257090603,
                4616173468701691724,
                4616304799144130174,
                4606255750784766624,
                4607186046627964021
            ],
            "{f:?}"
        );
    }

    #[test]
    fn a_series_observed_only_late_is_fitted() {
        // Observed from t = 20 with steps of 2: the grid starts at τ = 0.2,
        // where every basis value 1 − e^(−t/τ) rounds to 1. The basis is then
        // constant, which the least squares must treat as "no amplitude"
        // (not 0/0) so that the grid search goes on to the real minimum.
        let mut g = seeded(65);
        let t: Vec<f64> = (10..=110).map(|i| i as f64 * 2.0).collect();
        let y: Vec<f64> = t.iter().map(|&t| 1.0 + 4.0 * (1.0 - libm::exp(-t / 20.0)) + 0.01 * normal(&mut g)).collect();
        let o = SaturationOptions { seed: 4, resamples: 100, ..Default::default() };
        let f = saturation_fit(&t, &y, &o).unwrap();
        assert!((f.tau.value / 20.0 - 1.0).abs() < 0.05, "{}", f.tau);
    }
}
