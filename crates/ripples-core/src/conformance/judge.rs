//! Judging one case from the replicas of the implementation under test,
//! and the kit's one decision over every case.

use super::decision::{ALPHA, holm};
use super::exact::{Mismatch, first_difference};
use super::first_step::{FirstStep, Fit};
use super::moments::{Moments, test};
use super::{Case, Tier};
use crate::lattice::State;
use crate::observe::{Quantity, measure};

/// The reference of a statistical case at one record step.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    pub quantity: Quantity,
    pub step: u64,
    pub moments: Moments,
}

/// What a test measured and decided.
#[derive(Clone, Debug, PartialEq)]
pub struct TestRow {
    /// `mean` (`Z`), `variance` (`Y`), or for the first step `chi2` (over
    /// the classes) and `total` (`Z` of the grains moved in all).
    pub stat: &'static str,
    /// The observable and step (statistical tier).
    pub quantity: Option<Quantity>,
    pub step: u64,
    /// The statistic: `Z`, `Y` or χ².
    pub value: f64,
    /// DSMTS's own `Y`, beside ours (variance rows).
    pub dsmts: Option<f64>,
    pub p: f64,
    /// The Holm-adjusted p-value over the whole kit run (filled by [`decide`]).
    pub adjusted: f64,
    /// The outside sample and the reference (statistical tier).
    pub sample: Option<Moments>,
    pub reference: Option<Moments>,
    /// χ² details (first-step tier).
    pub fit: Option<Fit>,
}

impl TestRow {
    pub fn rejected(&self) -> bool {
        self.adjusted <= ALPHA
    }
}

/// A case's result.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseResult {
    pub case: String,
    pub tier: Tier,
    /// Replicas judged.
    pub replicas: usize,
    /// A failure that needs no statistics: an exact profile that differs,
    /// an impossible outcome, output that breaks the protocol.
    pub failure: Option<String>,
    pub tests: Vec<TestRow>,
}

impl CaseResult {
    /// A case that failed before (or instead of) being judged.
    pub fn failed(case: &Case, replicas: usize, why: String) -> CaseResult {
        CaseResult { case: case.name.clone(), tier: case.tier, replicas, failure: Some(why), tests: Vec::new() }
    }

    pub fn passed(&self) -> bool {
        self.failure.is_none() && !self.tests.iter().any(TestRow::rejected)
    }

    /// The test with the smallest p-value.
    pub fn weakest(&self) -> Option<&TestRow> {
        self.tests.iter().min_by(|a, b| a.p.total_cmp(&b.p))
    }
}

/// The per-tier state of a case being judged.
enum Tally {
    Exact {
        expected: Vec<State>,
        mismatch: Option<(usize, Mismatch)>,
    },
    FirstStep {
        fs: Box<FirstStep>,
        impossible: Option<String>,
    },
    /// `values[k]` holds the replicas' values at `points[k]`.
    Statistical {
        points: Vec<Point>,
        values: Vec<Vec<f64>>,
    },
}

/// A case being judged: replicas are added one at a time (in replica order,
/// so the result does not depend on how they were produced).
pub struct Judge {
    case: Case,
    replicas: usize,
    tally: Tally,
}

/// What a statistical case's reference must hold: every compared quantity
/// at every record step after the first.
pub fn reference_points(case: &Case) -> Vec<(Quantity, u64)> {
    let steps = case.record_steps();
    steps.iter().skip(1).flat_map(|&t| case.quantities.iter().map(move |&q| (q, t))).collect()
}

impl Judge {
    /// `expected`: the reference profiles of an exact case; `reference`: the
    /// points of a statistical case (see [`reference_points`]).
    pub fn new(case: &Case, expected: Option<Vec<State>>, reference: Option<Vec<Point>>) -> Result<Judge, String> {
        let tally = match case.tier {
            Tier::Exact => {
                Tally::Exact { expected: expected.ok_or("an exact case needs its profiles")?, mismatch: None }
            }
            Tier::FirstStep => {
                let initial = crate::init::build(&case.spec.profile, case.spec.flowing, case.spec.kernel.sites, 0);
                Tally::FirstStep { fs: Box::new(FirstStep::new(&case.spec.kernel, &initial)?), impossible: None }
            }
            Tier::Statistical => {
                let points = reference.ok_or("a statistical case needs its reference")?;
                let want = reference_points(case);
                let have: Vec<(Quantity, u64)> = points.iter().map(|p| (p.quantity, p.step)).collect();
                if have != want {
                    return Err(format!(
                        "its reference has {} points, not the {} its record steps need",
                        have.len(),
                        want.len()
                    ));
                }
                Tally::Statistical { values: vec![Vec::new(); points.len()], points }
            }
        };
        Ok(Judge { case: case.clone(), replicas: 0, tally })
    }

    /// Add one replica's records (at the case's record steps, checked by
    /// the reader).
    pub fn add(&mut self, records: &[State]) {
        let r = self.replicas;
        self.replicas += 1;
        match &mut self.tally {
            Tally::Exact { expected, mismatch } => {
                if mismatch.is_none()
                    && let Some(m) = first_difference(expected, records)
                {
                    *mismatch = Some((r, m));
                }
            }
            Tally::FirstStep { fs, impossible } => {
                if impossible.is_none()
                    && let Err(e) = fs.add(&records[records.len() - 1])
                {
                    *impossible = Some(format!("replica {r}: site {}: {}", e.site, e.what));
                }
            }
            Tally::Statistical { values, .. } => {
                for (column, v) in values.iter_mut().zip(point_values(&self.case, records)) {
                    column.push(v);
                }
            }
        }
    }

    /// The case's tests (adjusted p-values are filled by [`decide`]).
    pub fn finish(self) -> CaseResult {
        let mut out = CaseResult {
            case: self.case.name.clone(),
            tier: self.case.tier,
            replicas: self.replicas,
            failure: None,
            tests: Vec::new(),
        };
        if self.replicas == 0 {
            out.failure = Some("no replicas".into());
            return out;
        }
        match self.tally {
            Tally::Exact { mismatch, .. } => {
                out.failure = mismatch.map(|(r, m)| format!("replica {r}: {}", m.text()));
            }
            Tally::FirstStep { fs, impossible } => {
                if impossible.is_some() {
                    out.failure = impossible;
                } else {
                    let fit = fs.fit();
                    let step = self.case.spec.steps;
                    let row = |stat, value, p| TestRow {
                        stat,
                        quantity: None,
                        step,
                        value,
                        dsmts: None,
                        p,
                        adjusted: p,
                        sample: None,
                        reference: None,
                        fit: Some(fit.clone()),
                    };
                    out.tests.push(row("chi2", fit.chi2, fit.p));
                    out.tests.push(row("total", fit.z_total, fit.p_total));
                }
            }
            Tally::Statistical { points, values } => {
                for (p, xs) in points.iter().zip(&values) {
                    if let Some(bad) = xs.iter().position(|x| x.is_nan()) {
                        out.failure =
                            Some(format!("replica {bad}: {} at step {} is undetermined", p.quantity.name(), p.step));
                        return out;
                    }
                    let sample = Moments::of(xs);
                    let t = test(&p.moments, &sample);
                    for (stat, value, dsmts, pv) in
                        [("mean", t.z, None, t.p_mean), ("variance", t.y, Some(t.y_dsmts), t.p_var)]
                    {
                        out.tests.push(TestRow {
                            stat,
                            quantity: Some(p.quantity),
                            step: p.step,
                            value,
                            dsmts,
                            p: pv,
                            adjusted: pv,
                            sample: Some(sample),
                            reference: Some(p.moments),
                            fit: None,
                        });
                    }
                }
            }
        }
        out
    }
}

/// The kit's decision: Holm over every test of every case. Returns whether
/// the implementation passes (every case passed).
pub fn decide(results: &mut [CaseResult]) -> bool {
    let p: Vec<f64> = results.iter().flat_map(|r| r.tests.iter().map(|t| t.p)).collect();
    let adjusted = holm(&p);
    let mut k = 0;
    for r in results.iter_mut() {
        for t in r.tests.iter_mut() {
            t.adjusted = adjusted[k];
            k += 1;
        }
    }
    results.iter().all(CaseResult::passed)
}

/// One replica's values at the reference points of `case` (in the order of
/// [`reference_points`]), from its records; an undetermined value is NaN.
pub fn point_values(case: &Case, records: &[State]) -> Vec<f64> {
    records
        .iter()
        .skip(1)
        .flat_map(|rec| measure(rec, &case.quantities).into_iter().map(|v| v.as_f64().unwrap_or(f64::NAN)))
        .collect()
}

/// The reference points from every replica's [`point_values`] (in replica
/// order).
pub fn reference_from(case: &Case, replicas: &[Vec<f64>]) -> Vec<Point> {
    reference_points(case)
        .into_iter()
        .enumerate()
        .map(|(k, (quantity, step))| {
            let xs: Vec<f64> = replicas.iter().map(|v| v[k]).collect();
            Point { quantity, step, moments: Moments::of(&xs) }
        })
        .collect()
}
