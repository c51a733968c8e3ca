//! The comparison models: what the paper says of Nishimori–Ouchi (nearly
//! symmetric ripples, heights that grow without bound) and of SCA-style
//! models (asymmetry and saturation only through a repose angle), checked
//! under our rules (docs/models.md), and the avalanche bound as an
//! invariant. A literature claim that our rules do not reproduce is a
//! finding; a slope above the threshold is a failure of the implementation.

use super::laws::{
    E2, EQUIVALENCE_LEVEL, F3, INT, LEVEL, judge, late_means, mean_or_exact, seeds_of, slopes, undetermined,
};
use super::row::{Check, Measured, Op, Rows};
use super::{Config, Row, bfs, nishimori_ouchi};
use crate::engine::RunSpec;
use crate::ensemble::{self, Replica};
use crate::lattice::State;
use crate::model::avalanche::{steepest, steepest_lee};
use crate::observe::ripples::{Segmentation, stats};
use crate::stats;

const HMAX: usize = 0;
const SIGMA: usize = 1;
const STEEPEST: usize = 2;

/// h_max, median σ (NaN when undetermined), steepest slope (both faces)
/// and steepest lee face.
fn measure(s: &State) -> Vec<f64> {
    let st = stats(&s.h, &Segmentation::default());
    let hmax = s.h.iter().max().unwrap_or(&0) - s.h.iter().min().unwrap_or(&0);
    vec![hmax as f64, st.sigma_median.unwrap_or(f64::NAN), steepest(&s.h) as f64, steepest_lee(&s.h) as f64]
}

fn run(cfg: &Config, mut spec: RunSpec, base: u64, replicas: usize, every: u64) -> Vec<Replica> {
    cfg.prepare(&mut spec);
    ensemble::run(&spec, base + cfg.seed_offset, cfg.mode.replicas(replicas), every, cfg.threads, measure)
}

const STEPS: u64 = 20_000;
const EVERY: u64 = 500;
const LATE: usize = (10_000 / EVERY) as usize;
const SLOPE: u64 = 3;

pub fn models(cfg: &Config) -> Vec<Row> {
    const LAW: &str = "models";
    let mut rows = Rows::new();
    let params = "N=1024, bed 100±2, q=1 l0=20 b=1 D=0.1, to t=20000";

    // Nishimori–Ouchi.
    let reps = run(cfg, nishimori_ouchi(1024, 100, STEPS, None), 8_000, 8, EVERY);
    let regime = format!("nishimori_ouchi {params}: each replica's median sigma averaged over t >= 10000");
    let expected = "nearly symmetric (paper): sigma CI inside [0.8, 1.25]";
    let checks = vec![Check::finding("sigma", Op::CiWithin { lo: 0.8, hi: 1.25 })];
    rows.push(match stats::mean_ci(&late_means(&reps, SIGMA, LATE), LEVEL) {
        Ok(e) => judge(LAW, regime, expected, Measured::new().est("sigma", &e, F3).seeds(&reps), checks),
        Err(u) => undetermined(LAW, regime, u, expected, checks, seeds_of(&reps)),
    });
    let regime = format!("nishimori_ouchi {params}: per-replica slope of h_max over t >= 10000");
    let expected = "no plateau (paper: heights grow without bound): slope CI above 0";
    rows.push(hmax_slope(LAW, regime, expected, &reps, LEVEL, Op::LoAbove { bound: 0.0 }));

    // SCA-style: the same plus avalanches beyond tan θ_r = 3.
    let reps = run(cfg, nishimori_ouchi(1024, 100, STEPS, Some(SLOPE)), 8_100, 8, EVERY);
    let regime = format!("sca {params}, tan theta_r={SLOPE}: sigma(t), plateau over t >= 10000");
    let expected =
        "sigma grows then relaxes to a plateau (paper): late slope 99.9% CI contains 0, early peak above the plateau";
    let plateau = mean_or_exact(&late_means(&reps, SIGMA, LATE), LEVEL);
    let drift = mean_or_exact(&slopes(&reps, SIGMA, LATE), EQUIVALENCE_LEVEL);
    // The early peak: the largest ensemble-mean σ before the late window.
    let peak = (1..LATE)
        .filter_map(|k| stats::mean(&stats::finite(&reps.iter().map(|r| r.series[k][SIGMA]).collect::<Vec<_>>())).ok())
        .fold(f64::NAN, f64::max);
    let slope_check = Check::finding("late slope", Op::CiContains { value: 0.0 });
    rows.push(match (plateau, drift) {
        (Ok(p), Ok(d)) => {
            let m = Measured::new()
                .est("plateau", &p, F3)
                .words("; ")
                .est("late slope", &d, E2)
                .words("; ")
                .val("early peak of the mean", peak, F3)
                .seeds(&reps);
            // The peak's bound is the plateau's upper end.
            let peak_check = Check::finding("early peak of the mean", Op::ValueAbove { bound: p.hi });
            judge(LAW, regime, expected, m, vec![slope_check, peak_check])
        }
        (Err(u), _) | (_, Err(u)) => undetermined(LAW, regime, u, expected, vec![slope_check], seeds_of(&reps)),
    });
    let regime = format!("sca {params}, tan theta_r={SLOPE}: per-replica slope of h_max over t >= 10000");
    let expected = "h_max saturates: slope 99.9% CI contains 0";
    rows.push(hmax_slope(LAW, regime, expected, &reps, EQUIVALENCE_LEVEL, Op::CiContains { value: 0.0 }));
    rows.push(slope_bound(LAW, format!("sca {params}: steepest slope at every observation"), &reps, STEEPEST));

    // BFS with the avalanche effect (the bundled bfs-avalanche regime),
    // lee faces only: the bound holds for the faces that topple.
    let mut spec = bfs(2048, 20, 8, 1.0, 1.0, 4000);
    spec.kernel.avalanche = Some(crate::model::Avalanche { slope: 2, lee_only: true });
    let mut spec_planted = spec.clone();
    cfg.variant.apply(&mut spec_planted);
    // Only the avalanche defect is meant for this row: a BFS defect does
    // not change what the avalanche bound guarantees.
    if cfg.planted == super::Planted::LooseAvalanche {
        cfg.planted.apply(&mut spec_planted);
    }
    let reps = ensemble::run(&spec_planted, 8_200 + cfg.seed_offset, cfg.mode.replicas(4), 200, cfg.threads, measure);
    rows.push(slope_bound_at(
        LAW,
        "bfs N=2048 R=32 S=8, bed 20±2, avalanche lee faces tan theta_r=2, to t=4000: steepest lee face".into(),
        &reps,
        3,
        2,
    ));
    rows.done()
}

/// The late slope of h_max at `level` with the late mean beside it; the
/// claim (`op` on the slope) is a literature claim (a finding when it does
/// not hold).
fn hmax_slope(law: &'static str, regime: String, expected: &str, reps: &[Replica], level: f64, op: Op) -> Row {
    let checks = vec![Check::finding("h_max slope", op)];
    match mean_or_exact(&slopes(reps, HMAX, LATE), level) {
        Ok(e) => {
            let m = Measured::new().est("h_max slope", &e, E2).unit("per step").words("; ");
            let m = match mean_or_exact(&late_means(reps, HMAX, LATE), LEVEL) {
                Ok(l) => m.est("late h_max", &l, F3),
                Err(_) => m.words("late h_max undetermined"),
            };
            judge(law, regime, expected, m.seeds(reps), checks)
        }
        Err(u) => undetermined(law, regime, u, expected, checks, seeds_of(reps)),
    }
}

fn slope_bound(law: &'static str, regime: String, reps: &[Replica], col: usize) -> Row {
    slope_bound_at(law, regime, reps, col, SLOPE)
}

/// The invariant: the steepest slope (column `col`) never exceeds `t`.
fn slope_bound_at(law: &'static str, regime: String, reps: &[Replica], col: usize, t: u64) -> Row {
    let worst = reps.iter().flat_map(|r| r.series.iter().skip(1).map(|v| v[col])).fold(0.0, f64::max);
    let seen = reps.iter().map(|r| r.series.len() - 1).sum::<usize>();
    let m = Measured::new()
        .val("steepest", worst, INT)
        .unit("grains/site")
        .words("; ")
        .val("observations", seen as f64, INT)
        .seeds(reps);
    let checks = vec![Check::fail("steepest", Op::ValueAtMost { bound: t as f64 })];
    judge(law, regime, format!("never above tan theta_r = {t}"), m, checks)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::laws::tests::replica;

    #[test]
    fn late_means_average_each_replica_from_an_observation_on() {
        let nan = f64::NAN;
        let row = |sigma: f64| vec![0.0, sigma, 0.0, 0.0];
        let steps = [0, 500, 1000, 1500];
        let reps = [
            // (1 + 2 + 3) / 3; the 9 before `from` is not used.
            replica(1, &steps, vec![row(9.0), row(1.0), row(2.0), row(3.0)]),
            // No value from `from` on: left out.
            replica(2, &steps, vec![row(9.0), row(nan), row(nan), row(nan)]),
            // The NaN is skipped: (4 + 6) / 2.
            replica(3, &steps, vec![row(0.0), row(4.0), row(nan), row(6.0)]),
        ];
        assert_eq!(late_means(&reps, SIGMA, 1), [2.0, 5.0]);
    }
}
