//! The seven laws. Every regime, seed and threshold is stated here and in
//! docs/acceptance.md; seeds are `BASE + cfg.seed_offset`.

use super::row::{Check, Curve, Fmt, Measured, Op, Panel, Rows};
use super::{Config, Row, bfs};
use crate::engine::RunSpec;
use crate::ensemble::{self, Replica};
use crate::lattice::State;
use crate::observe::ripples::{Segmentation, stats};
use crate::observe::{Quantity, measure_one};
use crate::stats::{self, Estimate, Offset, SaturationOptions};

pub(super) const LEVEL: f64 = 0.95;

/// The level of the "CI contains 0" checks (a late slope, an arrested
/// count). Such a check fails at rate `1 − level` when the truth is exactly
/// 0, so at 95 % three depths alone gave 1 − 0.95³ ≈ 14 % false alarms.
/// The suite has four of them; at 99.9 % their share of false alarms is at
/// most 0.4 % (Bonferroni).
pub(super) const EQUIVALENCE_LEVEL: f64 = 0.999;

/// Columns of [`profile`].
const HMAX: usize = 0;
const ROUGH: usize = 1;
const COUNT: usize = 2;
const SIGMA: usize = 3;
const WAVE: usize = 4;

/// h_max, roughness, ripple count, median σ, wavelength N/count (NaN when
/// undetermined).
fn profile(s: &State) -> Vec<f64> {
    let st = stats(&s.h, &Segmentation::default());
    vec![
        measure_one(s, Quantity::HMax).as_f64().unwrap_or(f64::NAN),
        measure_one(s, Quantity::Roughness).as_f64().unwrap_or(f64::NAN),
        st.count as f64,
        st.sigma_median.unwrap_or(f64::NAN),
        st.wavelength_count.unwrap_or(f64::NAN),
    ]
}

fn set_window(spec: &mut RunSpec, window: u64) {
    let p = spec.kernel.model.bfs_mut().expect("a BFS scene");
    p.window = window;
}

/// `spec` as the ensemble runs it (under the variant, with the planted defect).
fn planted(cfg: &Config, mut spec: RunSpec) -> RunSpec {
    cfg.prepare(&mut spec);
    spec
}

pub(super) fn ensemble(cfg: &Config, mut spec: RunSpec, base: u64, replicas: usize, every: u64) -> Vec<Replica> {
    cfg.prepare(&mut spec);
    ensemble::run(&spec, base + cfg.seed_offset, cfg.mode.replicas(replicas), every, cfg.threads, profile)
}

/// Column `col` at observation `k` of every replica, undetermined dropped.
pub(super) fn column(reps: &[Replica], k: usize, col: usize) -> Vec<f64> {
    reps.iter().map(|r| r.series[k][col]).filter(|x| x.is_finite()).collect()
}

/// The ensemble mean of column `col` at every observation (NaN where no
/// replica has a value).
pub(super) fn mean_series(reps: &[Replica], col: usize) -> Vec<f64> {
    (0..reps[0].steps.len()).map(|k| stats::mean(&column(reps, k, col)).unwrap_or(f64::NAN)).collect()
}

pub(super) fn times(reps: &[Replica]) -> Vec<f64> {
    reps[0].steps.iter().map(|&t| t as f64).collect()
}

pub(super) fn index_of(reps: &[Replica], t: u64) -> usize {
    reps[0].steps.iter().position(|&s| s == t).expect("an observation at t")
}

pub(super) use super::row::{judge, undetermined};

/// Three decimals, as the table prints most estimates.
pub(super) const F3: Fmt = Fmt::Fixed(3);
/// Slopes and rates.
pub(super) const E2: Fmt = Fmt::Sci(2);
/// Counts.
pub(super) const INT: Fmt = Fmt::Fixed(0);

pub(super) fn seeds_of(reps: &[Replica]) -> Vec<u64> {
    reps.iter().map(|r| r.seed).collect()
}

/// Per-replica OLS slopes of column `col` over observations `from..`.
pub(super) fn slopes(reps: &[Replica], col: usize, from: usize) -> Vec<f64> {
    reps.iter()
        .filter_map(|r| {
            let t: Vec<f64> = r.steps[from..].iter().map(|&t| t as f64).collect();
            let y: Vec<f64> = r.series[from..].iter().map(|v| v[col]).collect();
            let (t, y) = stats::finite_pairs(&t, &y).ok()?;
            slope(&t, &y)
        })
        .collect()
}

/// The least-squares slope; 0 for a constant series (a constant is a
/// perfectly measured zero trend, not an undetermined one).
fn slope(t: &[f64], y: &[f64]) -> Option<f64> {
    if t.len() < 2 {
        return None;
    }
    let (mt, my) = (t.iter().sum::<f64>() / t.len() as f64, y.iter().sum::<f64>() / y.len() as f64);
    let sxx: f64 = t.iter().map(|x| (x - mt) * (x - mt)).sum();
    let sxy: f64 = t.iter().zip(y).map(|(x, v)| (x - mt) * (v - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// A mean with its CI at `level`, where identical values are an exact
/// result.
pub(super) fn mean_or_exact(xs: &[f64], level: f64) -> Result<Estimate, String> {
    if !xs.is_empty() && xs.iter().all(|&x| x == xs[0]) {
        return Ok(Estimate { value: xs[0], lo: xs[0], hi: xs[0], level });
    }
    stats::mean_ci(xs, level).map_err(|u| u.reason)
}

/// The level of the overshoot test: a series that approaches its plateau
/// from below is called overshooting at most this often. A call only
/// turns the monotone ansatz's R² from a failure into a finding, so power
/// matters more than at the other checks: the sequential orders' peak on
/// the bed of 10 (about 1.5 grains over a tenth of the approach, 16
/// replicas) has t ≈ 4.5, above 3.7 here and below 4.9 at 0.001.
const OVERSHOOT_ALPHA: f64 = 0.01;
/// Blocks of the overshoot test: a tenth of the approach each.
const OVERSHOOT_BLOCKS: usize = 10;

/// Each replica's mean of column `col` over observations `from..` (NaN
/// values skipped; replicas without any value dropped).
pub(super) fn late_means(reps: &[Replica], col: usize, from: usize) -> Vec<f64> {
    reps.iter()
        .filter_map(|r| stats::mean(&stats::finite(&r.series[from..].iter().map(|v| v[col]).collect::<Vec<_>>())).ok())
        .collect()
}

/// Each replica's column `col` from observation `from` on.
fn series_from(reps: &[Replica], col: usize, from: usize) -> Vec<Vec<f64>> {
    reps.iter().map(|r| r.series[from..].iter().map(|v| v[col]).collect()).collect()
}

/// Whether `series` (each replica's, as [`series_from`]) peaks
/// significantly above its late level, from observation `late` on.
fn overshoot_in(series: &[Vec<f64>], late: usize) -> Option<stats::Overshoot> {
    stats::overshoot(series, late, OVERSHOOT_BLOCKS, OVERSHOOT_ALPHA).ok().flatten()
}

/// `m` with the overshoot's size and time, where there is one.
fn with_peak(m: Measured, reps: &[Replica], peak: Option<stats::Overshoot>, start: usize) -> Measured {
    match peak {
        Some(p) => m.words("; ").val("overshoot", p.excess, F3).words(" at ").val(
            "peak t",
            reps[0].steps[start + (p.from + p.to) / 2] as f64,
            INT,
        ),
        None => m,
    }
}

// ---------------------------------------------------------------- 1

pub fn instability(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "instability";
    let mut rows = Rows::new();
    let regime = "N=1024 R=32 S=8 beta=1, flat bed 30±2; roughness at t=1000 over t=0";
    let reps = ensemble(cfg, bfs(1024, 30, 8, 1.0, 1.0, 1000), 1_000, 8, 1000);
    let ratios: Vec<f64> = reps.iter().map(|r| r.series[1][ROUGH] / r.series[0][ROUGH]).collect();
    let checks = vec![Check::fail("growth", Op::LoAtLeast { bound: 10.0 })];
    rows.push(match stats::mean_ci(&ratios, LEVEL) {
        Ok(e) => {
            let m = Measured::new().est("growth", &e, F3).seeds(&reps).panel(Panel::replicas("growth", &ratios));
            judge(LAW, regime, "CI above 10", m, checks)
        }
        Err(u) => undetermined(LAW, regime, u, "CI above 10", checks, seeds_of(&reps)),
    });
    // An odd window is exactly centred at S = 0; with R even the window
    // i-R/2 .. i+R/2-1 reaches one site further upwind (docs/findings.md),
    // so R = 32 beside it is a finding where ripples form and lean.
    for (window, base, centred) in [(33, 1_100, true), (32, 1_200, false)] {
        rows.push(symmetric_at_zero_shift(cfg, window, base, centred));
    }
    rows.done()
}

/// At S = 0: no ripples form by t = 3000, or those that form are symmetric;
/// a failure for a centred window, a finding for an even one.
fn symmetric_at_zero_shift(cfg: &Config, window: u64, base: u64, centred: bool) -> Row {
    const LAW: &str = "instability";
    let what = if centred { "an exactly centred window" } else { "an even window, one site more upwind" };
    let regime = format!("same, S=0 with R={window} ({what}), t=3000: median sigma of the ripples that form");
    let mut spec = bfs(1024, 30, 0, 1.0, 1.0, 3000);
    set_window(&mut spec, window);
    let reps = ensemble(cfg, spec, base, 8, 3000);
    let sig = column(&reps, 1, SIGMA);
    let expected = if centred {
        "no ripples, or symmetric: sigma CI inside [0.8, 1.25]"
    } else {
        "no ripples, or symmetric: sigma CI inside [0.8, 1.25] (a finding: the even window is not centred)"
    };
    let check = |name: &str, op| if centred { Check::fail(name, op) } else { Check::finding(name, op) };
    if sig.len() < 3 {
        let m = Measured::new()
            .val("replicas without ripples", (reps.len() - sig.len()) as f64, INT)
            .words("; ")
            .val("replicas", reps.len() as f64, INT)
            .seeds(&reps);
        let bound = reps.len() as f64 - 3.0;
        return judge(LAW, regime, expected, m, vec![check("replicas without ripples", Op::ValueAbove { bound })]);
    }
    let checks = vec![check("sigma", Op::CiWithin { lo: 0.8, hi: 1.25 })];
    match stats::mean_ci(&sig, LEVEL) {
        Ok(e) => {
            let m = Measured::new().est("sigma", &e, F3).seeds(&reps).panel(Panel::replicas("sigma", &sig));
            judge(LAW, regime, expected, m, checks)
        }
        Err(u) => undetermined(LAW, regime, u, expected, checks, seeds_of(&reps)),
    }
}

// ---------------------------------------------------------------- 2

pub fn coarsening(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "coarsening";
    let regime = "N=4096 S=8 beta=1, bed 45±2: change from t=1000 to t=5000, mean over replicas";
    // 16 replicas: with 8 the count's fall was a few standard errors from 0
    // and the trend row raised false alarms (docs/acceptance.md).
    let reps = ensemble(cfg, bfs(4096, 45, 8, 1.0, 1.0, 5000), 2_000, 16, 500);
    let from = index_of(&reps, 1000);
    let mut rows = Rows::new();
    // The trend test on the ensemble: the mean count's change from t=1000
    // to t=5000 (t interval over replicas), and the change of the mean
    // wavelength N / mean count (bootstrap over replicas; the mean of N/count
    // itself is dominated by the rare replica with few ripples).
    let end = reps[0].steps.len() - 1;
    let (c0, c1): (Vec<f64>, Vec<f64>) = reps.iter().map(|r| (r.series[from][COUNT], r.series[end][COUNT])).unzip();
    let change: Vec<f64> = c0.iter().zip(&c1).map(|(a, b)| b - a).collect();
    let expected = "mean change CI below 0 (count falls)";
    let name = "ripple count change";
    let checks = vec![Check::fail(name, Op::HiBelow { bound: 0.0 })];
    let counts = Panel::series(
        "mean ripple count over the replicas",
        "ripples",
        "mean count",
        &times(&reps),
        &mean_series(&reps, COUNT),
    );
    rows.push(match stats::mean_ci(&change, LEVEL) {
        Ok(e) => {
            let m = Measured::new().est(name, &e, F3).seeds(&reps).panel(counts).panel(Panel::replicas(name, &change));
            judge(LAW, regime, expected, m, checks)
        }
        Err(u) => undetermined(LAW, regime, u, expected, checks, seeds_of(&reps)),
    });
    let sites = reps[0].last.sites() as f64;
    let index: Vec<f64> = (0..reps.len()).map(|i| i as f64).collect();
    let grow = |idx: &[f64]| {
        let m = |c: &[f64]| idx.iter().map(|&i| c[i as usize]).sum::<f64>() / idx.len() as f64;
        sites / m(&c1) - sites / m(&c0)
    };
    let expected = "CI above 0 (wavelength grows)";
    let name = "mean wavelength N/<count> change";
    let checks = vec![Check::fail(name, Op::LoAbove { bound: 0.0 })];
    rows.push(match stats::bootstrap_ci(&index, grow, 1000, LEVEL, 21) {
        Ok(e) => judge(LAW, regime, expected, Measured::new().est(name, &e, F3).unit("sites").seeds(&reps), checks),
        Err(u) => undetermined(LAW, regime, u, expected, checks, seeds_of(&reps)),
    });
    let t = times(&reps)[from..].to_vec();
    let wl = mean_series(&reps, WAVE)[from..].to_vec();
    let expected = "a growth law is measured (power law or logarithmic)";
    let checks = vec![Check::fail("power exponent", Op::LoAbove { bound: 0.0 })];
    rows.push(match stats::compare_coarsening(&t, &wl, LEVEL) {
        Ok(c) => {
            let m = Measured::new()
                .est("power exponent", &c.power.exponent, F3)
                .words(" (")
                .val("power R2", c.power.r_squared, F3)
                .words("); ")
                .val("log slope", c.log.slope.value, Fmt::Fixed(1))
                .words(" (")
                .val("log R2", c.log.r_squared, F3)
                .words(&format!("); preferred {:?}", c.preferred))
                .seeds(&reps);
            judge(LAW, "mean wavelength vs t, t=1000..5000", expected, m, checks)
        }
        Err(u) => undetermined(LAW, "mean wavelength vs t", u, expected, checks, seeds_of(&reps)),
    });
    let regime = "N=2048 S=8, shallow bed 15±2, t=2000..6000: arrested";
    let reps = ensemble(cfg, bfs(2048, 15, 8, 1.0, 1.0, 6000), 2_100, 6, 500);
    let expected = "count slope 99.9% CI contains 0 (coarsening stops)";
    let checks = vec![Check::fail("count slope", Op::CiContains { value: 0.0 })];
    rows.push(match mean_or_exact(&slopes(&reps, COUNT, index_of(&reps, 2000)), EQUIVALENCE_LEVEL) {
        Ok(e) => judge(LAW, regime, expected, Measured::new().est("count slope", &e, E2).seeds(&reps), checks),
        Err(u) => undetermined(LAW, regime, u, expected, checks, seeds_of(&reps)),
    });
    rows.done()
}

// ---------------------------------------------------------------- 3

pub fn sigma_saturation(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "sigma-saturation";
    let mut rows = Rows::new();
    let mut plateaus = Vec::new();
    let mut all_seeds = Vec::new();
    for (k, shift) in [2i64, 4, 8, 12, 16].into_iter().enumerate() {
        // The ansatz rows (small S/R, slow growth) need the larger lattice.
        let sites = if shift <= 4 { 4096 } else { 2048 };
        let regime = format!(
            "N={sites} R=32 S={shift} beta=1, bed 20±2, sigma(t) every 100 to t=3000, from when the ripple count reaches 3/4 of its final value"
        );
        // The ansatz rows fit the ensemble mean and need R² ≥ 0.9: with 6
        // replicas the mean's noise alone held R² near 0.92, so 16.
        let replicas = if shift <= 4 { 16 } else { 6 };
        let reps = ensemble(cfg, bfs(sites, 20, shift, 1.0, 1.0, 3000), 3_000 + 100 * k as u64, replicas, 100);
        all_seeds.extend(seeds_of(&reps));
        let count = mean_series(&reps, COUNT);
        let last = *count.last().unwrap_or(&0.0);
        let start = count.iter().position(|&c| c >= 0.75 * last).unwrap_or(count.len());
        let (t, s) =
            stats::finite_pairs(&times(&reps)[start..], &mean_series(&reps, SIGMA)[start..]).unwrap_or_default();
        let opts = SaturationOptions { offset: Offset::Zero, seed: 3 + k as u64, ..Default::default() };
        let late = index_of(&reps, 2000);
        // The ansatz is monotone: it holds for small S/R; larger shifts
        // overshoot and relax (a finding, see docs/findings.md), and so
        // does any series that peaks above its late level.
        let peak = overshoot_in(&series_from(&reps, SIGMA, start), late.saturating_sub(start));
        let small = shift <= 4 && peak.is_none();
        let expected = if small {
            "plateau CI above 1; fits sigma_as(1-exp(-alpha t)) with R2 >= 0.9 (a finding where sigma overshoots its late level)"
        } else if shift <= 4 {
            "plateau CI above 1 (the monotone ansatz is a finding: sigma overshoots its late level)"
        } else {
            "plateau CI above 1 (the monotone ansatz is a finding at this S/R)"
        };
        let plateau_name = "plateau (t>=2000)";
        let fit_check = Op::ValueAtLeast { bound: 0.9 };
        let checks = vec![
            Check::fail(plateau_name, Op::LoAbove { bound: 1.0 }),
            if small { Check::fail("R2", fit_check) } else { Check::finding("R2", fit_check) },
        ];
        // The plateau, model-free: each replica's mean sigma over t >= 2000.
        let per_replica = late_means(&reps, SIGMA, late);
        let plateau = match stats::mean_ci(&per_replica, LEVEL) {
            Ok(e) => e,
            Err(u) => {
                rows.push(undetermined(LAW, regime, u, expected, checks, seeds_of(&reps)));
                continue;
            }
        };
        plateaus.push((shift as f64 / 32.0, plateau));
        let fit = stats::saturation_fit(&t, &s, &opts);
        let mut data = Panel::series("mean sigma(t) over the replicas", "sigma", "mean sigma", &t, &s);
        if let Ok(f) = &fit {
            data = data.with("fit sigma_as(1-exp(-alpha t))", t.iter().map(|&x| (x, f.predict(x))).collect());
        }
        let m = Measured::new().est(plateau_name, &plateau, F3).panel(data).words("; ");
        let m = match &fit {
            Ok(f) => m
                .words("ansatz ")
                .est("sigma_as", &f.amplitude, F3)
                .words(" ")
                .val("alpha", f.rate.value, E2)
                .words(" ")
                .val("R2", f.r_squared, F3),
            Err(u) => m.words(&format!("ansatz {}", u.reason)),
        };
        let m = with_peak(m, &reps, peak, start);
        rows.push(judge(LAW, regime, expected, m.seeds(&reps), checks));
    }
    // The paper: sigma_as increases with S/R. Spearman over the shifts.
    let regime = "sigma_as over S/R = 1/16 .. 1/2";
    let expected = "increases with S/R (paper, fig. 8 inset)";
    let checks = vec![Check::finding("Spearman", Op::ValueAbove { bound: 0.8 })];
    if plateaus.len() >= 4 {
        let x: Vec<f64> = plateaus.iter().map(|p| p.0).collect();
        let y: Vec<f64> = plateaus.iter().map(|p| p.1.value).collect();
        let rho = stats::spearman_rho(&x, &y).unwrap_or(f64::NAN);
        let mut m = Measured::new().val("Spearman", rho, Fmt::Fixed(2)).words("; sigma_as by S/R");
        for (x, e) in &plateaus {
            m = m.words(" ").val(&format!("S/R={x:.3}:"), e.value, Fmt::Fixed(2)).at("S/R", *x);
        }
        rows.push(judge(LAW, regime, expected, m.seed_list(&all_seeds), checks));
    } else {
        rows.push(undetermined(LAW, regime, "fewer than four sigma_as values", expected, checks, all_seeds));
    }
    rows.done()
}

// ---------------------------------------------------------------- 4

pub fn hmax_saturation(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "hmax-saturation";
    let mut rows = Rows::new();
    let mut plateaus = Vec::new();
    let mut all_seeds = Vec::new();
    // Beds of depth ≤ 20 approach their plateau monotonically. At depth 30
    // h_max overshoots (a transient peak near t = 1000, up to 1.5× the
    // plateau in single replicas) and relaxes, which the monotone ansatz
    // does not describe (docs/findings.md).
    let depths = [10u64, 15, 20];
    for (k, depth) in depths.into_iter().enumerate() {
        let regime = format!(
            "N=2048 S=8 beta=1, bed {depth}±2, h_max every 20 to t=4000, fitted from when the mean reaches half its late (t >= 2500) mean"
        );
        // 16 replicas: the fit's R² is of the ensemble mean.
        let reps = ensemble(cfg, bfs(2048, depth, 8, 1.0, 1.0, 4000), 4_000 + 100 * k as u64, 16, 20);
        all_seeds.extend(seeds_of(&reps));
        let late = index_of(&reps, 2500);
        let mean = mean_series(&reps, HMAX);
        let late_mean = stats::mean(&mean[late..]).unwrap_or(f64::NAN);
        // The ansatz describes the approach to the plateau, not the
        // exponential instability before it (a sigmoid in h_max): the fit
        // starts when the mean is halfway up, with t counted from there.
        let start = mean.iter().position(|&m| m >= 0.5 * late_mean).unwrap_or(0);
        let t0 = reps[0].steps[start] as f64;
        let t: Vec<f64> = times(&reps)[start..].iter().map(|&t| t - t0).collect();
        let series = series_from(&reps, HMAX, start);
        let opts = SaturationOptions { offset: Offset::Free, seed: 40 + k as u64, ..Default::default() };
        // The monotone ansatz cannot follow a peak above the plateau: where
        // h_max overshoots, its fit is a finding (as at depth 30 above).
        let peak = overshoot_in(&series, late.saturating_sub(start));
        let expected = if peak.is_none() {
            "late slope (t >= 2500) 99.9% CI contains 0; fits h_sat(1-exp(-t/tau)) + offset, R2 >= 0.9 (a finding where h_max overshoots its late level)"
        } else {
            "late slope (t >= 2500) 99.9% CI contains 0 (the monotone ansatz is a finding: h_max overshoots its late level)"
        };
        let fit_check = Op::ValueAtLeast { bound: 0.9 };
        let checks = vec![
            Check::fail("late slope", Op::CiContains { value: 0.0 }),
            if peak.is_none() { Check::fail("R2", fit_check) } else { Check::finding("R2", fit_check) },
        ];
        // The plateau, model-free: each replica's mean h_max over t >= 2500.
        let per_replica = late_means(&reps, HMAX, late);
        let slope = slopes(&reps, HMAX, late);
        let (plateau, s) = match (stats::mean_ci(&per_replica, LEVEL), mean_or_exact(&slope, EQUIVALENCE_LEVEL)) {
            (Ok(p), Ok(s)) => (p, s),
            (Err(u), _) => {
                rows.push(undetermined(LAW, regime, u.reason, expected, checks, seeds_of(&reps)));
                continue;
            }
            (_, Err(u)) => {
                rows.push(undetermined(LAW, regime, u, expected, checks, seeds_of(&reps)));
                continue;
            }
        };
        plateaus.push((depth, plateau));
        let fit = stats::saturation_fit_ensemble(&t, &series, &opts);
        let tt: Vec<f64> = t.iter().map(|&x| x + t0).collect();
        let mut data =
            Panel::series("mean h_max(t) over the replicas", "h_max (grains)", "mean h_max", &tt, &mean[start..]);
        if let Ok(f) = &fit {
            data = data.with("fit h_sat(1-exp(-t/tau)) + offset", t.iter().map(|&x| (x + t0, f.predict(x))).collect());
        }
        let m = Measured::new()
            .panel(data)
            .est("plateau (t>=2500)", &plateau, F3)
            .words("; ")
            .est("late slope", &s, E2)
            .words("; ansatz ")
            .val("fit from t", t0, INT)
            .words(": ");
        let m = match &fit {
            Ok(f) => m
                .est("c+h_sat", &f.plateau, F3)
                .words(" (")
                .est("h_sat", &f.amplitude, F3)
                .words(") ")
                .val("tau", f.tau.value, INT)
                .words(" ")
                .val("R2", f.r_squared, F3),
            Err(u) => m.words(&u.reason),
        };
        rows.push(judge(LAW, regime, expected, with_peak(m, &reps, peak, start).seeds(&reps), checks));
    }
    let expected = "the plateau increases with the bed depth (CIs of successive depths apart)";
    let name = |d: u64| format!("depth {d}:");
    let check = Check::increasing(depths.iter().map(|&d| name(d)).collect(), depths.len());
    let mut m = Measured::new().words("plateau by depth");
    for (d, e) in &plateaus {
        m = m.words(" ").est(&name(*d), e, F3).at("depth", *d as f64);
    }
    rows.push(judge(LAW, "plateau over bed depth 10, 15, 20", expected, m.seed_list(&all_seeds), vec![check]));
    rows.done()
}

// ---------------------------------------------------------------- 5

/// The decay length (sites) of the tracer distances pooled over replicas.
fn decay_length(reps: &[Replica], spec: &RunSpec) -> Result<(Estimate, usize), String> {
    let mut pooled: Option<crate::tracers::Tracers> = None;
    for r in reps {
        let t = r.tracers.as_ref().ok_or("no tracers")?;
        match pooled.as_mut() {
            None => pooled = Some(t.clone()),
            Some(p) => p.hist.iter_mut().zip(&t.hist).for_each(|(a, b)| *a += b),
        }
    }
    let hop = crate::engine::tracer_hop(&spec.kernel) as u64;
    let f = pooled.ok_or("no replicas")?.fit(hop, LEVEL).map_err(|u| u.reason)?;
    Ok((f.decay_length(), f.fit.n))
}

pub fn deposition_length(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "deposition-length";
    let mut rows = Rows::new();
    for (k, bd) in [0.5, 1.0, 2.0, 3.0].into_iter().enumerate() {
        let mut spec = bfs(512, 20, 8, 1.0, bd, 2000);
        spec.profile = crate::init::Profile::Flat { height: 20, noise: 0 };
        spec.kernel.effects = crate::update::Effects { deposition: false, erosion: false, transport: true };
        spec.tracers = Some(crate::tracers::TracerSpec { count: 1000, max_distance: 1 << 20 });
        let regime = format!("flat frozen bed N=512, beta_e=1, beta_d={bd}, 1000 tracers x 2000 steps");
        let theory = -1.0 / (1.0 - (-bd).exp()).ln();
        let expected = format!("lambda = -1/ln(1-exp(-beta_d)) = {theory:.4} within 2 %");
        let checks = vec![Check::fail("lambda", Op::RelativeWithin { target: theory, tolerance: 0.02 })];
        let reps = ensemble(cfg, spec.clone(), 5_000 + 100 * k as u64, 2, 2000);
        rows.push(match decay_length(&reps, &planted(cfg, spec)) {
            Ok((e, n)) => {
                let m = Measured::new().est("lambda", &e, F3).words("; ").val("deposits", n as f64, INT);
                judge(LAW, regime, expected, m.seeds(&reps), checks)
            }
            Err(why) => undetermined(LAW, regime, why, expected, checks, seeds_of(&reps)),
        });
    }
    let mut lengths = Vec::new();
    let mut all_seeds = Vec::new();
    let betas = [0.5, 1.0, 2.0];
    for (k, bd) in betas.into_iter().enumerate() {
        let mut spec = bfs(1024, 20, 8, 1.0, bd, 3000);
        spec.tracers = Some(crate::tracers::TracerSpec { count: 1000, max_distance: 1 << 20 });
        let reps = ensemble(cfg, spec.clone(), 5_500 + 100 * k as u64, 2, 3000);
        all_seeds.extend(seeds_of(&reps));
        if let Ok((e, _)) = decay_length(&reps, &planted(cfg, spec)) {
            lengths.push((bd, e));
        }
    }
    let name = |b: f64| format!("beta_d {b}:");
    let check = Check::increasing(betas.iter().map(|&b| name(b)).collect(), betas.len());
    let mut m = Measured::new().words("lambda by");
    for (b, e) in &lengths {
        m = m.words(" ").est(&name(*b), e, F3).at("beta_d", *b);
    }
    rows.push(judge(
        LAW,
        "developing bed N=1024, bed 20±2, S=8, tracers from t=0 to 3000",
        "lambda increases with beta_d (disjoint CIs)",
        m.seed_list(&all_seeds),
        vec![check],
    ));
    rows.done()
}

// ---------------------------------------------------------------- 6

/// Triangular bumps on bedrock (base 0).
fn bumps_on_bedrock(sites: usize, shift: i64, steps: u64, bumps: &[(f64, u64, f64)]) -> RunSpec {
    let mut spec = bfs(sites, 0, shift, 1.0, 1.0, steps);
    spec.profile = crate::init::Profile::Bumps {
        base: 0,
        bumps: bumps
            .iter()
            .map(|&(position, height, width)| crate::init::Bump {
                shape: crate::init::BumpShape::Triangle,
                position,
                height,
                width,
            })
            .collect(),
    };
    spec
}

pub fn size_speed(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "size-speed";
    let seg = Segmentation::default();
    let mut rows = Rows::new();
    let cases: [(&str, RunSpec, u64, u64, bool); 2] = [
        (
            "six triangles on bedrock N=2048 R=32 S=3 (heights 80..12), crests tracked t=300..400",
            bumps_on_bedrock(
                2048,
                3,
                400,
                &[
                    (200.0, 80, 160.0),
                    (600.0, 60, 120.0),
                    (950.0, 45, 90.0),
                    (1250.0, 30, 60.0),
                    (1500.0, 20, 40.0),
                    (1750.0, 12, 24.0),
                ],
            ),
            300,
            6_000,
            true,
        ),
        (
            "developed field N=2048 R=32 S=8, bed 30±2, crests tracked t=1000..1100",
            bfs(2048, 30, 8, 1.0, 1.0, 1100),
            1000,
            6_100,
            false,
        ),
    ];
    for (regime, mut spec, t0, base, is_law) in cases {
        cfg.prepare(&mut spec);
        let dt = 100;
        let replicas = if is_law { cfg.variant.settings().size_speed_replicas } else { 8 };
        let reps = ensemble::run(&spec, base + cfg.seed_offset, cfg.mode.replicas(replicas), t0, cfg.threads, |s| {
            s.h.iter().map(|&h| h as f64).collect()
        });
        let (mut hs, mut vs) = (Vec::new(), Vec::new());
        for r in &reps {
            let at = |t: u64| -> Option<Vec<u64>> {
                let k = r.steps.iter().position(|&s| s == t)?;
                Some(r.series[k].iter().map(|&x| x as u64).collect())
            };
            if let (Some(a), Some(b)) = (at(t0), at(t0 + dt)) {
                for (h, v) in crate::observe::velocity::size_speed(&a, &b, dt, &seg, Some(dt as usize)) {
                    hs.push(h);
                    vs.push(v);
                }
            }
        }
        let expected = "smaller ripples move faster: Spearman(height, velocity) CI below 0";
        let op = Op::HiBelow { bound: 0.0 };
        let checks = vec![if is_law { Check::fail("Spearman", op) } else { Check::finding("Spearman", op) }];
        let result = stats::spearman(&hs, &vs, LEVEL, 1000, base);
        rows.push(match result {
            Ok(e) => {
                let data = Panel {
                    title: "each tracked crest's height and speed".into(),
                    x_label: "crest height h (grains)".into(),
                    y_label: "speed (sites per step)".into(),
                    curves: vec![Curve {
                        label: format!("{} crests", hs.len()),
                        points: hs.iter().copied().zip(vs.iter().copied()).collect(),
                        scatter: true,
                    }],
                };
                let m = Measured::new().est("Spearman", &e, F3).words("; ").val("tracked crests", hs.len() as f64, INT);
                judge(LAW, regime, expected, m.seeds(&reps).panel(data), checks)
            }
            Err(u) => undetermined(LAW, regime, u, expected, checks, seeds_of(&reps)),
        });
    }
    rows.done()
}

// ---------------------------------------------------------------- 7

/// How a two-ripple collision on bedrock ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Outcome {
    Merge,
    Exchange,
    /// Two islands at the end, but the mass order did not flip, or they
    /// never touched.
    Other,
}

/// Islands every 5 steps: the count, and for two islands the front one's
/// centre and both masses (front = downwind of the shorter gap).
fn island_record(s: &State) -> Vec<f64> {
    let is = crate::observe::islands::islands(s, 3, 0.05);
    if is.len() != 2 {
        return vec![is.len() as f64, f64::NAN, f64::NAN, f64::NAN];
    }
    let n = s.sites();
    // Gap after island 0 (to island 1) and after island 1 (to island 0).
    let gap01 = (is[1].start + n - (is[0].start + is[0].len) % n) % n;
    let gap10 = (is[0].start + n - (is[1].start + is[1].len) % n) % n;
    let (rear, front) = if gap01 <= gap10 { (is[0], is[1]) } else { (is[1], is[0]) };
    vec![2.0, front.centre(n), front.mass as f64, rear.mass as f64]
}

/// Merge: one island in at least 90 % of the last 200 steps. Exchange: two
/// islands in at least 90 % of them after having touched (one island at
/// some time), with the front island the lighter at the end though it was
/// the heavier at the start (the ripples exchanged their roles).
fn classify(r: &Replica) -> Outcome {
    let k: Vec<f64> = r.series.iter().map(|v| v[0]).collect();
    let window = r.series.len().saturating_sub(40);
    let tail = &k[window..];
    let share = |c: f64| tail.iter().filter(|&&x| x == c).count() as f64 / tail.len().max(1) as f64;
    if share(1.0) >= 0.9 {
        return Outcome::Merge;
    }
    let touched = k[..window].contains(&1.0);
    let phi = |v: &Vec<f64>| v[2] / (v[2] + v[3]);
    let first = &r.series[0];
    let last = r.series.iter().rev().find(|v| v[0] == 2.0);
    match last {
        Some(l) if share(2.0) >= 0.9 && touched && phi(first) > 0.5 && phi(l) < 0.5 => Outcome::Exchange,
        _ => Outcome::Other,
    }
}

pub fn collisions(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "collisions";
    let cases = [
        (
            "merge",
            "small (20) behind large (60) on bedrock, N=512 S=3, t=2000",
            [(100.0, 20, 40.0), (220.0, 60, 120.0)],
            Outcome::Merge,
            7_000,
        ),
        (
            "exchange",
            "similar sizes (20 behind 25) on bedrock, N=512 S=3, t=2000",
            [(100.0, 20, 40.0), (185.0, 25, 50.0)],
            Outcome::Exchange,
            7_100,
        ),
    ];
    let mut rows = Rows::new();
    for (what, regime, bumps, want, base) in cases {
        let mut spec = bumps_on_bedrock(512, 3, 2000, &bumps);
        cfg.prepare(&mut spec);
        let reps = ensemble::run(
            &spec,
            base + cfg.seed_offset,
            cfg.mode.replicas(cfg.variant.settings().collision_replicas),
            5,
            cfg.threads,
            island_record,
        );
        let outcomes: Vec<Outcome> = reps.iter().map(classify).collect();
        let count = |o: Outcome| outcomes.iter().filter(|&&x| x == o).count();
        let hits = count(want) as u64;
        let expected = format!("{what} in most replicas (Wilson 95% CI above 1/2)");
        let name = format!("{what} fraction");
        let checks = vec![Check::fail(&name, Op::LoAbove { bound: 0.5 })];
        rows.push(match stats::wilson(hits, outcomes.len() as u64, LEVEL) {
            Ok(e) => {
                let m = Measured::new()
                    .est(&name, &e, F3)
                    .words(" (")
                    .val("merges", count(Outcome::Merge) as f64, INT)
                    .words(", ")
                    .val("exchanges", count(Outcome::Exchange) as f64, INT)
                    .words(", ")
                    .val("other outcomes", count(Outcome::Other) as f64, INT)
                    .words(", ")
                    .val("replicas", outcomes.len() as f64, INT)
                    .words(")")
                    .seeds(&reps);
                judge(LAW, regime, expected, m, checks)
            }
            Err(u) => undetermined(LAW, regime, u, expected, checks, seeds_of(&reps)),
        });
    }
    rows.done()
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// A replica with the given observation steps and rows, on an empty bed.
    pub(in crate::verify) fn replica(seed: u64, steps: &[u64], series: Vec<Vec<f64>>) -> Replica {
        assert_eq!(steps.len(), series.len());
        Replica { seed, steps: steps.to_vec(), series, last: State::new(vec![0; 4], vec![0; 4]), tracers: None }
    }

    const NAN: f64 = f64::NAN;

    #[test]
    fn columns_and_means_over_replicas_leave_undetermined_values_out() {
        let steps = [0, 10, 20];
        let reps = [
            replica(1, &steps, vec![vec![1.0, 5.0], vec![NAN, 6.0], vec![2.0, 7.0]]),
            replica(2, &steps, vec![vec![3.0, NAN], vec![NAN, 8.0], vec![4.0, 9.0]]),
        ];
        assert_eq!(column(&reps, 0, 0), [1.0, 3.0]);
        assert_eq!(column(&reps, 0, 1), [5.0]);
        assert!(column(&reps, 1, 0).is_empty());
        // Means per observation: (1 + 3)/2, none, (2 + 4)/2.
        let m = mean_series(&reps, 0);
        assert_eq!(m.len(), 3);
        assert_eq!((m[0], m[2]), (2.0, 3.0));
        assert!(m[1].is_nan(), "no replica has a value at t = 10: {m:?}");
        assert_eq!(mean_series(&reps, 1), [5.0, 7.0, 8.0]);
        assert_eq!(times(&reps), [0.0, 10.0, 20.0]);
        assert_eq!(index_of(&reps, 20), 2);
        assert_eq!(index_of(&reps, 10), 1);
        assert_eq!(seeds_of(&reps), [1, 2]);
    }

    #[test]
    fn the_least_squares_slope_of_known_series() {
        // t = 0, 1, 2 around 1 and y = 1, 3, 2 around 2: Sxx = 1 + 0 + 1 = 2,
        // Sxy = (−1)(−1) + 0·1 + 1·0 = 1, slope 1/2.
        assert_eq!(slope(&[0.0, 1.0, 2.0], &[1.0, 3.0, 2.0]), Some(0.5));
        // Two points are enough: (5 − 1)/(2 − 0).
        assert_eq!(slope(&[0.0, 2.0], &[1.0, 5.0]), Some(2.0));
        // A constant series is a measured zero trend.
        assert_eq!(slope(&[0.0, 1.0, 2.0], &[7.0, 7.0, 7.0]), Some(0.0));
        // One point, or all at the same time: no slope.
        assert_eq!(slope(&[3.0], &[1.0]), None);
        assert_eq!(slope(&[1.0, 1.0], &[1.0, 2.0]), None);
        assert_eq!(slope(&[], &[]), None);
    }

    #[test]
    fn the_slope_far_from_zero_keeps_its_digits() {
        // y = 1e10 + 2t at t = 0, 1, 3. Both series are centred before the
        // products are formed, so the result is 2 up to a few ulps; a
        // centring on anything but the mean of y leaves products near 1e10
        // whose rounding (about 1e-6 each) shows in the seventh digit.
        let t = [0.0, 1.0, 3.0];
        let y: Vec<f64> = t.iter().map(|&t| 1e10 + 2.0 * t).collect();
        let s = slope(&t, &y).unwrap();
        assert!((s - 2.0).abs() < 1e-12, "{s}");
    }

    #[test]
    fn the_slope_at_late_times_keeps_its_digits() {
        // t = 10^8 + 0, 1, 3 (late steps), y = 2t + 5. Centred times are
        // small and exact, so Σ (t − t̄)² keeps its digits; the algebraically
        // equal Σ (t + t̄)(t − t̄) sums products near 3·10^8 and loses about
        // nine of them.
        let t: Vec<f64> = [0.0, 1.0, 3.0].iter().map(|&d| 1e8 + d).collect();
        let y: Vec<f64> = t.iter().map(|&t| 2.0 * t + 5.0).collect();
        let s = slope(&t, &y).unwrap();
        assert!((s - 2.0).abs() < 1e-12, "{s}");
    }

    #[test]
    fn per_replica_slopes_from_an_observation_on() {
        let steps = [0, 10, 20, 30];
        let reps = [
            // y = 2t + 1 from t = 10 on (the value at t = 0 is not used).
            replica(1, &steps, vec![vec![100.0], vec![21.0], vec![41.0], vec![61.0]]),
            // Constant where determined: slope 0 (the NaN is dropped).
            replica(2, &steps, vec![vec![0.0], vec![5.0], vec![NAN], vec![5.0]]),
            // One determined value from t = 10 on: no slope, left out.
            replica(3, &steps, vec![vec![1.0], vec![NAN], vec![NAN], vec![3.0]]),
        ];
        assert_eq!(slopes(&reps, 0, 1), [2.0, 0.0]);
    }

    #[test]
    fn identical_values_are_an_exact_estimate_and_others_a_t_interval() {
        let e = mean_or_exact(&[4.0, 4.0, 4.0], 0.999).unwrap();
        assert_eq!(e, Estimate { value: 4.0, lo: 4.0, hi: 4.0, level: 0.999 });
        let xs = [1.0, 2.0, 4.0];
        assert_eq!(mean_or_exact(&xs, 0.95), stats::mean_ci(&xs, 0.95).map_err(|u| u.reason));
        assert!(mean_or_exact(&[], 0.95).is_err());
        // One value is all equal to itself: exact.
        assert_eq!(mean_or_exact(&[4.0], 0.95).map(|e| (e.lo, e.hi)), Ok((4.0, 4.0)));
    }

    #[test]
    fn the_decay_length_pools_the_replicas_histograms() {
        let spec = bfs(64, 20, 8, 1.0, 1.0, 10);
        let with = |seed, hist: Vec<u64>| Replica {
            tracers: Some(crate::tracers::Tracers { pos: vec![], dist: vec![], hist }),
            ..replica(seed, &[0], vec![vec![0.0]])
        };
        let reps = [with(1, vec![0, 50, 20, 9, 4]), with(2, vec![0, 30, 10, 6, 2])];
        let pooled = crate::tracers::Tracers { pos: vec![], dist: vec![], hist: vec![0, 80, 30, 15, 6] };
        let f = pooled.fit(1, LEVEL).unwrap();
        // The last bin is censored: 80 + 30 + 15 deposits are fitted.
        assert_eq!(decay_length(&reps, &spec), Ok((f.decay_length(), 125)));
        assert_eq!(f.fit.n, 125);
        assert_eq!(decay_length(&[], &spec).unwrap_err(), "no replicas");
        assert_eq!(decay_length(&[replica(3, &[0], vec![vec![0.0]])], &spec).unwrap_err(), "no tracers");
    }

    /// A collision record of 100 observations: `rows(k)` gives the island
    /// count and the front and rear masses of observation `k`.
    fn collision(rows: impl Fn(usize) -> (f64, f64, f64)) -> Replica {
        let steps: Vec<u64> = (0..100).map(|k| 5 * k as u64).collect();
        let series = (0..100)
            .map(|k| {
                let (count, front, rear) = rows(k);
                if count == 2.0 { vec![2.0, 0.0, front, rear] } else { vec![count, NAN, NAN, NAN] }
            })
            .collect();
        replica(1, &steps, series)
    }

    #[test]
    fn collision_outcomes_at_their_thresholds() {
        // The last 40 observations (60..100) decide; before them the islands
        // touch (one island at 30..40) or not.
        // Merge: one island in at least 90 % of the last 40, 36 of them.
        let merge = |ones: usize| collision(move |k| if k >= 100 - ones { (1.0, 0.0, 0.0) } else { (3.0, 0.0, 0.0) });
        assert_eq!(classify(&merge(36)), Outcome::Merge);
        assert_eq!(classify(&merge(35)), Outcome::Other);
        // Exchange: two islands in at least 36 of the last 40 (the others
        // three), touched before, front mass share above 1/2 at the start
        // and below 1/2 at the end.
        let exchange = |twos: usize, touch: bool, start: (f64, f64), end: (f64, f64)| {
            collision(move |k| match k {
                0 => (2.0, start.0, start.1),
                30..40 if touch => (1.0, 0.0, 0.0),
                60..100 if k < 60 + 40 - twos => (3.0, 0.0, 0.0),
                99 => (2.0, end.0, end.1),
                _ => (2.0, 50.0, 50.0),
            })
        };
        let (heavy_front, light_front) = ((60.0, 40.0), (40.0, 60.0));
        assert_eq!(classify(&exchange(36, true, heavy_front, light_front)), Outcome::Exchange);
        // Each condition alone fails it.
        assert_eq!(classify(&exchange(35, true, heavy_front, light_front)), Outcome::Other);
        assert_eq!(classify(&exchange(40, false, heavy_front, light_front)), Outcome::Other);
        assert_eq!(classify(&exchange(40, true, (50.0, 50.0), light_front)), Outcome::Other);
        assert_eq!(classify(&exchange(40, true, light_front, light_front)), Outcome::Other);
        assert_eq!(classify(&exchange(40, true, heavy_front, (50.0, 50.0))), Outcome::Other);
        assert_eq!(classify(&exchange(40, true, heavy_front, heavy_front)), Outcome::Other);
        // The end is the last observation with two islands, not the last one.
        let ended_in_three = collision(|k| match k {
            0 => (2.0, 60.0, 40.0),
            30..40 => (1.0, 0.0, 0.0),
            98 => (2.0, 40.0, 60.0),
            99 => (3.0, 0.0, 0.0),
            _ => (2.0, 50.0, 50.0),
        });
        assert_eq!(classify(&ended_in_three), Outcome::Exchange);
    }
}
