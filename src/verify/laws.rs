//! The seven laws. Every regime, seed and threshold is stated here and in
//! docs/acceptance.md; seeds are `BASE + cfg.seed_offset`.

use super::{Config, Row, Verdict, bfs};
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

/// `spec` as the ensemble runs it (with the planted defect).
fn planted(cfg: &Config, mut spec: RunSpec) -> RunSpec {
    cfg.planted.apply(&mut spec);
    spec
}

pub(super) fn ensemble(cfg: &Config, mut spec: RunSpec, base: u64, replicas: usize, every: u64) -> Vec<Replica> {
    cfg.planted.apply(&mut spec);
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

pub(super) fn row(
    law: &'static str,
    regime: impl Into<String>,
    measured: String,
    expected: impl Into<String>,
    ok: bool,
) -> Row {
    Row {
        law,
        regime: regime.into(),
        measured,
        expected: expected.into(),
        verdict: if ok { Verdict::Pass } else { Verdict::Fail },
    }
}

pub(super) fn undetermined(
    law: &'static str,
    regime: impl Into<String>,
    why: impl std::fmt::Display,
    expected: impl Into<String>,
) -> Row {
    row(law, regime, format!("undetermined: {why}"), expected, false)
}

pub(super) fn est(e: &Estimate) -> String {
    format!("{:.3} [{:.3}, {:.3}]", e.value, e.lo, e.hi)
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

// ---------------------------------------------------------------- 1

pub fn instability(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "instability";
    let regime = "N=1024 R=32 S=8 beta=1, flat bed 30±2; roughness at t=1000 over t=0";
    let reps = ensemble(cfg, bfs(1024, 30, 8, 1.0, 1.0, 1000), 1_000, 8, 1000);
    let ratios: Vec<f64> = reps.iter().map(|r| r.series[1][ROUGH] / r.series[0][ROUGH]).collect();
    let mut rows = vec![match stats::mean_ci(&ratios, LEVEL) {
        Ok(e) => row(LAW, regime, format!("growth {}", est(&e)), "CI above 10", e.lo >= 10.0),
        Err(u) => undetermined(LAW, regime, u, "CI above 10"),
    }];
    // An odd window is exactly centred at S = 0; with R even the window
    // i-R/2 .. i+R/2-1 reaches one site further upwind (docs/findings.md).
    let regime = "same, S=0 with R=33 (an exactly centred window), t=3000: median sigma of the ripples that form";
    let mut spec = bfs(1024, 30, 0, 1.0, 1.0, 3000);
    set_window(&mut spec, 33);
    let reps = ensemble(cfg, spec, 1_100, 8, 3000);
    let sig = column(&reps, 1, SIGMA);
    let expected = "no ripples, or symmetric: sigma CI inside [0.8, 1.25]";
    rows.push(if sig.len() < 3 {
        row(LAW, regime, format!("no ripples in {} of {} replicas", reps.len() - sig.len(), reps.len()), expected, true)
    } else {
        match stats::mean_ci(&sig, LEVEL) {
            Ok(e) => row(LAW, regime, format!("sigma {}", est(&e)), expected, e.lo >= 0.8 && e.hi <= 1.25),
            Err(u) => undetermined(LAW, regime, u, expected),
        }
    });
    rows
}

// ---------------------------------------------------------------- 2

pub fn coarsening(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "coarsening";
    let regime = "N=4096 S=8 beta=1, bed 45±2: change from t=1000 to t=5000, mean over replicas";
    // 16 replicas: with 8 the count's fall was a few standard errors from 0
    // and the trend row raised false alarms (docs/acceptance.md).
    let reps = ensemble(cfg, bfs(4096, 45, 8, 1.0, 1.0, 5000), 2_000, 16, 500);
    let from = index_of(&reps, 1000);
    let mut rows = Vec::new();
    // The trend test on the ensemble: the mean count's change from t=1000
    // to t=5000 (t interval over replicas), and the change of the mean
    // wavelength N / mean count (bootstrap over replicas; the mean of N/count
    // itself is dominated by the rare replica with few ripples).
    let end = reps[0].steps.len() - 1;
    let (c0, c1): (Vec<f64>, Vec<f64>) = reps.iter().map(|r| (r.series[from][COUNT], r.series[end][COUNT])).unzip();
    let change: Vec<f64> = c0.iter().zip(&c1).map(|(a, b)| b - a).collect();
    let expected = "mean change CI below 0 (count falls)";
    rows.push(match stats::mean_ci(&change, LEVEL) {
        Ok(e) => row(LAW, regime, format!("ripple count change {}", est(&e)), expected, e.hi < 0.0),
        Err(u) => undetermined(LAW, regime, u, expected),
    });
    let sites = reps[0].last.sites() as f64;
    let index: Vec<f64> = (0..reps.len()).map(|i| i as f64).collect();
    let grow = |idx: &[f64]| {
        let m = |c: &[f64]| idx.iter().map(|&i| c[i as usize]).sum::<f64>() / idx.len() as f64;
        sites / m(&c1) - sites / m(&c0)
    };
    let expected = "CI above 0 (wavelength grows)";
    rows.push(match stats::bootstrap_ci(&index, grow, 1000, LEVEL, 21) {
        Ok(e) => row(LAW, regime, format!("mean wavelength N/<count> change {} sites", est(&e)), expected, e.lo > 0.0),
        Err(u) => undetermined(LAW, regime, u, expected),
    });
    let t = times(&reps)[from..].to_vec();
    let wl = mean_series(&reps, WAVE)[from..].to_vec();
    let expected = "a growth law is measured (power law or logarithmic)";
    rows.push(match stats::compare_coarsening(&t, &wl, LEVEL) {
        Ok(c) => row(
            LAW,
            "mean wavelength vs t, t=1000..5000",
            format!(
                "power exponent {} (R2 {:.3}); log slope {:.1} (R2 {:.3}); preferred {:?}",
                est(&c.power.exponent),
                c.power.r_squared,
                c.log.slope.value,
                c.log.r_squared,
                c.preferred
            ),
            expected,
            c.power.exponent.lo > 0.0,
        ),
        Err(u) => undetermined(LAW, "mean wavelength vs t", u, expected),
    });
    let regime = "N=2048 S=8, shallow bed 15±2, t=2000..6000: arrested";
    let reps = ensemble(cfg, bfs(2048, 15, 8, 1.0, 1.0, 6000), 2_100, 6, 500);
    let expected = "count slope 99.9% CI contains 0 (coarsening stops)";
    rows.push(match mean_or_exact(&slopes(&reps, COUNT, index_of(&reps, 2000)), EQUIVALENCE_LEVEL) {
        Ok(e) => row(
            LAW,
            regime,
            format!("count slope {:.2e} [{:.2e}, {:.2e}]", e.value, e.lo, e.hi),
            expected,
            e.lo <= 0.0 && e.hi >= 0.0,
        ),
        Err(u) => undetermined(LAW, regime, u, expected),
    });
    rows
}

// ---------------------------------------------------------------- 3

pub fn sigma_saturation(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "sigma-saturation";
    let mut rows = Vec::new();
    let mut plateaus = Vec::new();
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
        let count = mean_series(&reps, COUNT);
        let last = *count.last().unwrap_or(&0.0);
        let start = count.iter().position(|&c| c >= 0.75 * last).unwrap_or(count.len());
        let (t, s) =
            stats::finite_pairs(&times(&reps)[start..], &mean_series(&reps, SIGMA)[start..]).unwrap_or_default();
        let opts = SaturationOptions { offset: Offset::Zero, seed: 3 + k as u64, ..Default::default() };
        // The ansatz is monotone: it holds for small S/R; larger shifts
        // overshoot and relax (a finding, see docs/findings.md).
        let small = shift <= 4;
        let expected = if small {
            "plateau CI above 1; fits sigma_as(1-exp(-alpha t)) with R2 >= 0.9"
        } else {
            "plateau CI above 1 (the monotone ansatz is a finding at this S/R)"
        };
        // The plateau, model-free: each replica's mean sigma over t >= 2000.
        let late = index_of(&reps, 2000);
        let per_replica: Vec<f64> = reps
            .iter()
            .filter_map(|r| {
                stats::mean(&stats::finite(&r.series[late..].iter().map(|v| v[SIGMA]).collect::<Vec<_>>())).ok()
            })
            .collect();
        let plateau = match stats::mean_ci(&per_replica, LEVEL) {
            Ok(e) => e,
            Err(u) => {
                rows.push(undetermined(LAW, regime, u, expected));
                continue;
            }
        };
        plateaus.push((shift as f64 / 32.0, plateau));
        let fit = stats::saturation_fit(&t, &s, &opts);
        let fits = fit.as_ref().is_ok_and(|f| f.r_squared >= 0.9);
        let verdict = match (plateau.lo > 1.0, fits, small) {
            (false, ..) => Verdict::Fail,
            (true, true, _) => Verdict::Pass,
            (true, false, true) => Verdict::Fail,
            (true, false, false) => Verdict::Finding,
        };
        let fitted = match &fit {
            Ok(f) => format!("ansatz sigma_as {} alpha {:.2e} R2 {:.3}", est(&f.amplitude), f.rate.value, f.r_squared),
            Err(u) => format!("ansatz {}", u.reason),
        };
        rows.push(Row {
            law: LAW,
            regime,
            measured: format!("plateau (t>=2000) {}; {fitted}", est(&plateau)),
            expected: expected.into(),
            verdict,
        });
    }
    // The paper: sigma_as increases with S/R. Spearman over the shifts.
    let regime = "sigma_as over S/R = 1/16 .. 1/2";
    let expected = "increases with S/R (paper, fig. 8 inset)";
    if plateaus.len() >= 4 {
        let x: Vec<f64> = plateaus.iter().map(|p| p.0).collect();
        let y: Vec<f64> = plateaus.iter().map(|p| p.1.value).collect();
        let rho = stats::spearman_rho(&x, &y).unwrap_or(f64::NAN);
        let list: Vec<String> = plateaus.iter().map(|(x, e)| format!("{x:.3}:{:.2}", e.value)).collect();
        rows.push(Row {
            law: LAW,
            regime: regime.into(),
            measured: format!("Spearman {rho:.2}; sigma_as by S/R {}", list.join(" ")),
            expected: expected.into(),
            verdict: if rho > 0.8 { Verdict::Pass } else { Verdict::Finding },
        });
    } else {
        rows.push(undetermined(LAW, regime, "fewer than four sigma_as values", expected));
    }
    rows
}

// ---------------------------------------------------------------- 4

pub fn hmax_saturation(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "hmax-saturation";
    let mut rows = Vec::new();
    let mut plateaus = Vec::new();
    // Beds of depth ≤ 20 approach their plateau monotonically. At depth 30
    // h_max overshoots (a transient peak near t = 1000, up to 1.5× the
    // plateau in single replicas) and relaxes, which the monotone ansatz
    // does not describe (docs/findings.md).
    for (k, depth) in [10u64, 15, 20].into_iter().enumerate() {
        let regime = format!(
            "N=2048 S=8 beta=1, bed {depth}±2, h_max every 20 to t=4000, fitted from when the mean reaches half its late (t >= 2500) mean"
        );
        // 16 replicas: the fit's R² is of the ensemble mean.
        let reps = ensemble(cfg, bfs(2048, depth, 8, 1.0, 1.0, 4000), 4_000 + 100 * k as u64, 16, 20);
        let late = index_of(&reps, 2500);
        let mean = mean_series(&reps, HMAX);
        let late_mean = stats::mean(&mean[late..]).unwrap_or(f64::NAN);
        // The ansatz describes the approach to the plateau, not the
        // exponential instability before it (a sigmoid in h_max): the fit
        // starts when the mean is halfway up, with t counted from there.
        let start = mean.iter().position(|&m| m >= 0.5 * late_mean).unwrap_or(0);
        let t0 = reps[0].steps[start] as f64;
        let t: Vec<f64> = times(&reps)[start..].iter().map(|&t| t - t0).collect();
        let series: Vec<Vec<f64>> = reps.iter().map(|r| r.series[start..].iter().map(|v| v[HMAX]).collect()).collect();
        let opts = SaturationOptions { offset: Offset::Free, seed: 40 + k as u64, ..Default::default() };
        let expected = "fits h_sat(1-exp(-t/tau)) + offset, R2 >= 0.9; late slope (t >= 2500) 99.9% CI contains 0";
        let slope = slopes(&reps, HMAX, late);
        match (stats::saturation_fit_ensemble(&t, &series, &opts), mean_or_exact(&slope, EQUIVALENCE_LEVEL)) {
            (Ok(f), Ok(s)) => {
                plateaus.push((depth, f.plateau));
                rows.push(row(
                    LAW,
                    regime,
                    format!(
                        "from t={t0:.0}: plateau c+h_sat {} (h_sat {}) tau {:.0} R2 {:.3}; late slope {:.2e} [{:.2e}, {:.2e}]",
                        est(&f.plateau),
                        est(&f.amplitude),
                        f.tau.value,
                        f.r_squared,
                        s.value,
                        s.lo,
                        s.hi
                    ),
                    expected,
                    f.r_squared >= 0.9 && s.lo <= 0.0 && s.hi >= 0.0,
                ));
            }
            (Err(u), _) => rows.push(undetermined(LAW, regime, u, expected)),
            (_, Err(u)) => rows.push(undetermined(LAW, regime, u, expected)),
        }
    }
    let expected = "the plateau increases with the bed depth (CIs of successive depths apart)";
    let ok = plateaus.len() == 3 && plateaus.windows(2).all(|w| w[0].1.hi < w[1].1.lo);
    let list: Vec<String> = plateaus.iter().map(|(d, e)| format!("{d}:{}", est(e))).collect();
    rows.push(row(
        LAW,
        "plateau over bed depth 10, 15, 20",
        format!("plateau by depth {}", list.join(" ")),
        expected,
        ok,
    ));
    rows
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
    let mut rows = Vec::new();
    for (k, bd) in [0.5, 1.0, 2.0, 3.0].into_iter().enumerate() {
        let mut spec = bfs(512, 20, 8, 1.0, bd, 2000);
        spec.profile = crate::init::Profile::Flat { height: 20, noise: 0 };
        spec.kernel.effects = crate::update::Effects { deposition: false, erosion: false, transport: true };
        spec.tracers = Some(crate::tracers::TracerSpec { count: 1000, max_distance: 1 << 20 });
        let regime = format!("flat frozen bed N=512, beta_e=1, beta_d={bd}, 1000 tracers x 2000 steps");
        let theory = -1.0 / (1.0 - (-bd).exp()).ln();
        let expected = format!("lambda = -1/ln(1-exp(-beta_d)) = {theory:.4} within 2 %");
        let reps = ensemble(cfg, spec.clone(), 5_000 + 100 * k as u64, 2, 2000);
        rows.push(match decay_length(&reps, &planted(cfg, spec)) {
            Ok((e, n)) => row(
                LAW,
                regime,
                format!("lambda {} from {n} deposits", est(&e)),
                expected,
                (e.value / theory - 1.0).abs() <= 0.02,
            ),
            Err(why) => undetermined(LAW, regime, why, expected),
        });
    }
    let mut lengths = Vec::new();
    for (k, bd) in [0.5, 1.0, 2.0].into_iter().enumerate() {
        let mut spec = bfs(1024, 20, 8, 1.0, bd, 3000);
        spec.tracers = Some(crate::tracers::TracerSpec { count: 1000, max_distance: 1 << 20 });
        let reps = ensemble(cfg, spec.clone(), 5_500 + 100 * k as u64, 2, 3000);
        if let Ok((e, _)) = decay_length(&reps, &planted(cfg, spec)) {
            lengths.push((bd, e));
        }
    }
    let ok = lengths.len() == 3 && lengths.windows(2).all(|w| w[0].1.hi < w[1].1.lo);
    let list: Vec<String> = lengths.iter().map(|(b, e)| format!("{b}:{}", est(e))).collect();
    rows.push(row(
        LAW,
        "developing bed N=1024, bed 20±2, S=8, tracers from t=0 to 3000",
        format!("lambda by beta_d {}", list.join(" ")),
        "lambda increases with beta_d (disjoint CIs)",
        ok,
    ));
    rows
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
    let mut rows = Vec::new();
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
        cfg.planted.apply(&mut spec);
        let dt = 100;
        let reps = ensemble::run(&spec, base + cfg.seed_offset, cfg.mode.replicas(8), t0, cfg.threads, |s| {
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
        let result = stats::spearman(&hs, &vs, LEVEL, 1000, base);
        rows.push(match result {
            Ok(e) => Row {
                law: LAW,
                regime: regime.into(),
                measured: format!("Spearman {} over {} tracked crests", est(&e), hs.len()),
                expected: expected.into(),
                verdict: match (e.hi < 0.0, is_law) {
                    (true, _) => Verdict::Pass,
                    (false, true) => Verdict::Fail,
                    (false, false) => Verdict::Finding,
                },
            },
            Err(u) => undetermined(LAW, regime, u, expected),
        });
    }
    rows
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
    let mut rows = Vec::new();
    for (what, regime, bumps, want, base) in cases {
        let mut spec = bumps_on_bedrock(512, 3, 2000, &bumps);
        cfg.planted.apply(&mut spec);
        let reps = ensemble::run(&spec, base + cfg.seed_offset, cfg.mode.replicas(20), 5, cfg.threads, island_record);
        let outcomes: Vec<Outcome> = reps.iter().map(classify).collect();
        let count = |o: Outcome| outcomes.iter().filter(|&&x| x == o).count();
        let hits = count(want) as u64;
        let expected = format!("{what} in most replicas (Wilson 95% CI above 1/2)");
        rows.push(match stats::wilson(hits, outcomes.len() as u64, LEVEL) {
            Ok(e) => row(
                LAW,
                regime,
                format!(
                    "{what} fraction {} (merge {}, exchange {}, other {} of {})",
                    est(&e),
                    count(Outcome::Merge),
                    count(Outcome::Exchange),
                    count(Outcome::Other),
                    outcomes.len()
                ),
                expected,
                e.lo > 0.5,
            ),
            Err(u) => undetermined(LAW, regime, u, expected),
        });
    }
    rows
}
