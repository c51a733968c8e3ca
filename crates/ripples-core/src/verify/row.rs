//! What a row of the suite is made of: the measured parameters (numbers
//! with their intervals), the checks that decide the verdict (thresholds as
//! numbers), and the text of the table, rendered from the same numbers.
//!
//! A law builds its measured text with [`Measured`], which renders every
//! parameter it records, so the table and `verify --json` cannot disagree;
//! and the verdict is what the row's [`Check`]s say, so the thresholds in
//! the JSON are the ones that were applied.

use super::{Row, Verdict};
use crate::ensemble::Replica;
use crate::stats::Estimate;
use serde::{Deserialize, Serialize};

/// How a parameter's numbers are printed in the table.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fmt {
    /// `{:.N}`.
    Fixed(usize),
    /// `{:.Ne}`.
    Sci(usize),
    /// The shortest text that reads back as the same `f64` (`{}`).
    #[default]
    Exact,
}

impl Fmt {
    pub fn show(self, x: f64) -> String {
        match self {
            Fmt::Fixed(p) => format!("{x:.p$}"),
            Fmt::Sci(p) => format!("{x:.p$e}"),
            Fmt::Exact => format!("{x}"),
        }
    }
}

/// A measured parameter: its value and, for an estimate, its confidence
/// interval `[lo, hi]` at `level`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Param {
    /// The name the table prints in front of the number (unique in a row).
    pub name: String,
    /// `null` in JSON when the statistic gave no number (NaN).
    pub value: f64,
    pub lo: Option<f64>,
    pub hi: Option<f64>,
    pub level: Option<f64>,
    /// The unit, where the number has one (`sites`, `per step`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// The setting the number was measured at, when a row measures one
    /// quantity at several (λ at each `β_d`, a plateau at each depth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<At>,
    #[serde(skip)]
    pub fmt: Fmt,
}

/// A setting as a number: `{"name": "beta_d", "value": 0.5}`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct At {
    pub name: String,
    pub value: f64,
}

impl Param {
    /// `name value [lo, hi] unit`, as the table prints it.
    pub fn text(&self) -> String {
        let mut s = format!("{} {}", self.name, self.fmt.show(self.value));
        if let (Some(lo), Some(hi)) = (self.lo, self.hi) {
            s += &format!(" [{}, {}]", self.fmt.show(lo), self.fmt.show(hi));
        }
        if let Some(u) = &self.unit {
            s += &format!(" {u}");
        }
        s
    }
}

/// The measured text of a row and the parameters it shows.
#[derive(Clone, Debug, Default)]
pub struct Measured {
    pub text: String,
    pub params: Vec<Param>,
    pub seeds: Vec<u64>,
    pub data: Vec<Panel>,
}

/// Data behind a row's verdict, for its report figure (not in the table,
/// the JSON or a sweep task's rows): the series or the per-replica values
/// a statistic was computed from, and a fitted curve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Points on their own (values of replicas), not a line.
    pub scatter: bool,
}

impl Panel {
    /// A statistic's per-replica values, one point per replica.
    pub fn replicas(name: &str, values: &[f64]) -> Panel {
        Panel {
            title: format!("{name}: the value of each replica"),
            x_label: "replica".into(),
            y_label: name.trim_end_matches(':').into(),
            curves: vec![Curve {
                label: format!("{} replicas", values.len()),
                points: values.iter().enumerate().map(|(i, &v)| (i as f64 + 1.0, v)).collect(),
                scatter: true,
            }],
        }
    }

    /// A series over time `t` (and, optionally, a fitted curve on it).
    pub fn series(title: &str, y_label: &str, label: &str, t: &[f64], y: &[f64]) -> Panel {
        Panel {
            title: title.into(),
            x_label: "time t (steps)".into(),
            y_label: y_label.into(),
            curves: vec![Curve {
                label: label.into(),
                points: t.iter().copied().zip(y.iter().copied()).collect(),
                scatter: false,
            }],
        }
    }

    pub fn with(mut self, label: &str, points: Vec<(f64, f64)>) -> Panel {
        self.curves.push(Curve { label: label.into(), points, scatter: false });
        self
    }
}

impl Measured {
    pub fn new() -> Measured {
        Measured::default()
    }

    fn push(mut self, p: Param) -> Measured {
        debug_assert!(self.params.iter().all(|q| q.name != p.name), "parameter {} twice in a row", p.name);
        self.text += &p.text();
        self.params.push(p);
        self
    }

    /// An estimate with its interval.
    pub fn est(self, name: &str, e: &Estimate, fmt: Fmt) -> Measured {
        self.push(Param {
            name: name.into(),
            value: e.value,
            lo: Some(e.lo),
            hi: Some(e.hi),
            level: Some(e.level),
            unit: None,
            at: None,
            fmt,
        })
    }

    /// A number without an interval.
    pub fn val(self, name: &str, value: f64, fmt: Fmt) -> Measured {
        self.push(Param { name: name.into(), value, lo: None, hi: None, level: None, unit: None, at: None, fmt })
    }

    /// The unit of the last parameter (printed after it).
    pub fn unit(mut self, unit: &str) -> Measured {
        let p = self.params.last_mut().expect("a parameter to give a unit");
        let before = p.text();
        p.unit = Some(unit.into());
        let after = p.text();
        self.text.truncate(self.text.len() - before.len());
        self.text += &after;
        self
    }

    /// The setting the last parameter was measured at (not printed: its
    /// name says it in the table).
    pub fn at(mut self, name: &str, value: f64) -> Measured {
        let p = self.params.last_mut().expect("a parameter to set");
        p.at = Some(At { name: name.into(), value });
        self
    }

    /// Words between the parameters (no numbers of their own).
    pub fn words(mut self, s: &str) -> Measured {
        self.text += s;
        self
    }

    /// The seeds of the replicas the row rests on.
    /// Attach data for the row's figure.
    pub fn panel(mut self, p: Panel) -> Measured {
        self.data.push(p);
        self
    }

    pub fn seeds(mut self, reps: &[Replica]) -> Measured {
        self.seeds.extend(reps.iter().map(|r| r.seed));
        self
    }

    pub fn seed_list(mut self, seeds: &[u64]) -> Measured {
        self.seeds.extend_from_slice(seeds);
        self
    }

    pub fn param(&self, name: &str) -> Option<&Param> {
        self.params.iter().find(|p| p.name == name)
    }
}

/// What a check's failure means for the row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OnFailure {
    /// The implementation is wrong: the row fails.
    Fail,
    /// A claim of the literature is not reproduced: a finding.
    Finding,
}

/// A comparison of a parameter with numbers (its fields are the numbers).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case")]
pub enum Op {
    /// `lo >= bound`.
    LoAtLeast { bound: f64 },
    /// `lo > bound`.
    LoAbove { bound: f64 },
    /// `hi < bound`.
    HiBelow { bound: f64 },
    /// `lo >= lo_bound` and `hi <= hi_bound`: the interval inside the range.
    CiWithin { lo: f64, hi: f64 },
    /// `lo <= value <= hi`: the interval contains the value.
    CiContains { value: f64 },
    /// `value >= bound`.
    ValueAtLeast { bound: f64 },
    /// `value > bound`.
    ValueAbove { bound: f64 },
    /// `value <= bound`.
    ValueAtMost { bound: f64 },
    /// `value < bound`.
    ValueBelow { bound: f64 },
    /// `|value / target − 1| <= tolerance`.
    RelativeWithin { target: f64, tolerance: f64 },
    /// All `count` parameters are there, and each interval lies below the
    /// next one (`hi` of one < `lo` of the next).
    IncreasingDisjoint { count: usize },
}

/// One condition of a row's expectation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// The parameters it reads (one, except for `increasing_disjoint`).
    pub params: Vec<String>,
    #[serde(flatten)]
    pub op: Op,
    pub on_failure: OnFailure,
    /// Whether it held (`false` when a parameter is missing).
    pub holds: bool,
}

impl Check {
    /// A check whose failure fails the row.
    pub fn fail(param: &str, op: Op) -> Check {
        Check { params: vec![param.into()], op, on_failure: OnFailure::Fail, holds: false }
    }

    /// A check whose failure is a finding.
    pub fn finding(param: &str, op: Op) -> Check {
        Check { params: vec![param.into()], op, on_failure: OnFailure::Finding, holds: false }
    }

    pub fn increasing(params: Vec<String>, count: usize) -> Check {
        Check { params, op: Op::IncreasingDisjoint { count }, on_failure: OnFailure::Fail, holds: false }
    }

    fn evaluate(&self, m: &Measured) -> bool {
        let ps: Option<Vec<&Param>> = self.params.iter().map(|n| m.param(n)).collect();
        let Some(ps) = ps else { return false };
        if let Op::IncreasingDisjoint { count } = self.op {
            return ps.len() == count
                && ps.windows(2).all(|w| matches!((w[0].hi, w[1].lo), (Some(hi), Some(lo)) if hi < lo));
        }
        let Some(p) = ps.first() else { return false };
        let (v, ci) = (p.value, p.lo.zip(p.hi));
        match self.op {
            Op::LoAtLeast { bound } => ci.is_some_and(|(lo, _)| lo >= bound),
            Op::LoAbove { bound } => ci.is_some_and(|(lo, _)| lo > bound),
            Op::HiBelow { bound } => ci.is_some_and(|(_, hi)| hi < bound),
            Op::CiWithin { lo: a, hi: b } => ci.is_some_and(|(lo, hi)| lo >= a && hi <= b),
            Op::CiContains { value } => ci.is_some_and(|(lo, hi)| lo <= value && hi >= value),
            Op::ValueAtLeast { bound } => v >= bound,
            Op::ValueAbove { bound } => v > bound,
            Op::ValueAtMost { bound } => v <= bound,
            Op::ValueBelow { bound } => v < bound,
            Op::RelativeWithin { target, tolerance } => (v / target - 1.0).abs() <= tolerance,
            Op::IncreasingDisjoint { .. } => unreachable!("handled above"),
        }
    }

    /// The check in words, for a verdict's reason.
    pub fn describe(&self) -> String {
        let p = self.params.join(", ");
        match &self.op {
            Op::LoAtLeast { bound } => format!("{p}: CI lower end >= {bound}"),
            Op::LoAbove { bound } => format!("{p}: CI lower end > {bound}"),
            Op::HiBelow { bound } => format!("{p}: CI upper end < {bound}"),
            Op::CiWithin { lo, hi } => format!("{p}: CI inside [{lo}, {hi}]"),
            Op::CiContains { value } => format!("{p}: CI contains {value}"),
            Op::ValueAtLeast { bound } => format!("{p} >= {bound}"),
            Op::ValueAbove { bound } => format!("{p} > {bound}"),
            Op::ValueAtMost { bound } => format!("{p} <= {bound}"),
            Op::ValueBelow { bound } => format!("{p} < {bound}"),
            Op::RelativeWithin { target, tolerance } => format!("{p} within {}% of {target}", tolerance * 100.0),
            Op::IncreasingDisjoint { count } => format!("{count} intervals increasing and disjoint ({p})"),
        }
    }
}

/// The row of `measured` judged by `checks`: fail if a fail-check does not
/// hold, else a finding if a finding-check does not, else pass.
pub fn judge(
    law: &'static str,
    regime: impl Into<String>,
    expected: impl Into<String>,
    m: Measured,
    checks: Vec<Check>,
) -> Row {
    let checks: Vec<Check> = checks.into_iter().map(|c| Check { holds: c.evaluate(&m), ..c }).collect();
    let broken = |on: OnFailure| -> Vec<String> {
        checks.iter().filter(|c| c.on_failure == on && !c.holds).map(Check::describe).collect()
    };
    let (fails, findings) = (broken(OnFailure::Fail), broken(OnFailure::Finding));
    let (verdict, reason) = if !fails.is_empty() {
        (Verdict::Fail, format!("does not hold: {}", fails.join("; ")))
    } else if !findings.is_empty() {
        (Verdict::Finding, format!("the claim does not hold: {}", findings.join("; ")))
    } else {
        (Verdict::Pass, "every check holds".into())
    };
    Row {
        law,
        regime: regime.into(),
        measured: m.text,
        expected: expected.into(),
        verdict,
        reason,
        params: m.params,
        checks,
        seeds: m.seeds,
        seconds: 0.0,
        data: m.data,
        variant: super::Variant::REFERENCE.name(),
    }
}

/// A row whose statistic could not be determined (it fails the suite).
pub fn undetermined(
    law: &'static str,
    regime: impl Into<String>,
    why: impl std::fmt::Display,
    expected: impl Into<String>,
    checks: Vec<Check>,
    seeds: Vec<u64>,
) -> Row {
    let reason = why.to_string();
    Row {
        law,
        regime: regime.into(),
        measured: format!("undetermined: {reason}"),
        expected: expected.into(),
        verdict: Verdict::Undetermined,
        reason,
        params: Vec::new(),
        checks,
        seeds,
        seconds: 0.0,
        data: Vec::new(),
        variant: super::Variant::REFERENCE.name(),
    }
}

/// A law's rows as they are made: each row's `seconds` is the wall time
/// since the law started or since its previous row (the work done for it;
/// a row that only combines earlier rows' ensembles takes about none).
pub struct Rows {
    rows: Vec<Row>,
    last: std::time::Instant,
}

impl Default for Rows {
    fn default() -> Rows {
        Rows::new()
    }
}

impl Rows {
    pub fn new() -> Rows {
        Rows { rows: Vec::new(), last: std::time::Instant::now() }
    }

    pub fn push(&mut self, mut r: Row) {
        let now = std::time::Instant::now();
        r.seconds = (now - self.last).as_secs_f64();
        self.last = now;
        self.rows.push(r);
    }

    pub fn done(self) -> Vec<Row> {
        self.rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(value: f64, lo: f64, hi: f64) -> Estimate {
        Estimate { value, lo, hi, level: 0.95 }
    }

    #[test]
    fn the_text_is_rendered_from_the_parameters() {
        let m = Measured::new()
            .est("growth", &e(16.5781, 16.0779, 17.0782), Fmt::Fixed(3))
            .unit("sites")
            .words("; ")
            .val("slope", 1.33e-5, Fmt::Sci(2));
        assert_eq!(m.text, "growth 16.578 [16.078, 17.078] sites; slope 1.33e-5");
        assert_eq!(m.params.len(), 2);
        assert_eq!(m.params[0].unit.as_deref(), Some("sites"));
    }

    #[test]
    fn a_setting_is_a_number_beside_the_parameter_and_not_in_the_text() {
        let m = Measured::new().est("beta_d 0.5:", &e(1.07, 1.06, 1.08), Fmt::Fixed(2)).at("beta_d", 0.5);
        assert_eq!(m.text, "beta_d 0.5: 1.07 [1.06, 1.08]");
        let json = serde_json::to_value(&m.params[0]).unwrap();
        assert_eq!(json["at"], serde_json::json!({"name": "beta_d", "value": 0.5}));
        let plain = serde_json::to_value(&Measured::new().val("r2", 0.9, Fmt::Exact).params[0]).unwrap();
        assert!(plain.get("at").is_none(), "{plain}");
    }

    /// Whether `op` holds for the parameter `p`, an estimate 2 [1, 3].
    fn holds(op: Op) -> bool {
        Check::fail("p", op).evaluate(&Measured::new().est("p", &e(2.0, 1.0, 3.0), Fmt::Exact))
    }

    #[test]
    fn each_comparison_at_its_bound_and_on_either_side() {
        assert!(holds(Op::LoAtLeast { bound: 1.0 }) && !holds(Op::LoAtLeast { bound: 1.5 }));
        assert!(!holds(Op::LoAbove { bound: 1.0 }) && holds(Op::LoAbove { bound: 0.5 }));
        assert!(!holds(Op::HiBelow { bound: 3.0 }) && holds(Op::HiBelow { bound: 3.5 }));
        assert!(holds(Op::CiWithin { lo: 1.0, hi: 3.0 }) && holds(Op::CiWithin { lo: 0.5, hi: 3.5 }));
        assert!(!holds(Op::CiWithin { lo: 1.5, hi: 3.0 }) && !holds(Op::CiWithin { lo: 1.0, hi: 2.5 }));
        assert!(holds(Op::CiContains { value: 1.0 }) && holds(Op::CiContains { value: 3.0 }));
        assert!(!holds(Op::CiContains { value: 0.5 }) && !holds(Op::CiContains { value: 3.5 }));
        assert!(holds(Op::ValueAtLeast { bound: 2.0 }) && !holds(Op::ValueAtLeast { bound: 2.5 }));
        assert!(!holds(Op::ValueAbove { bound: 2.0 }) && holds(Op::ValueAbove { bound: 1.5 }));
        assert!(holds(Op::ValueAtMost { bound: 2.0 }) && !holds(Op::ValueAtMost { bound: 1.5 }));
        assert!(!holds(Op::ValueBelow { bound: 2.0 }) && holds(Op::ValueBelow { bound: 2.5 }));
        // |2 / t − 1| = 1/2 exactly at t = 4 (2/4 = 0.5) and t = 4/3 (4/3 is
        // rounded, but 2 divided by it rounds to exactly 1.5): both hold.
        assert!(holds(Op::RelativeWithin { target: 4.0, tolerance: 0.5 }));
        assert!(holds(Op::RelativeWithin { target: 4.0 / 3.0, tolerance: 0.5 }));
        // t = 5: |0.4 − 1| = 0.6; t = 1: |2 − 1| = 1.
        assert!(!holds(Op::RelativeWithin { target: 5.0, tolerance: 0.5 }));
        assert!(!holds(Op::RelativeWithin { target: 1.0, tolerance: 0.5 }));
        // A number without an interval fails every interval check.
        let plain = Measured::new().val("p", 2.0, Fmt::Exact);
        for op in [
            Op::LoAtLeast { bound: 0.0 },
            Op::LoAbove { bound: 0.0 },
            Op::HiBelow { bound: 10.0 },
            Op::CiWithin { lo: 0.0, hi: 10.0 },
            Op::CiContains { value: 2.0 },
        ] {
            assert!(!Check::fail("p", op.clone()).evaluate(&plain), "{op:?}");
        }
        assert!(Check::fail("p", Op::ValueAtLeast { bound: 2.0 }).evaluate(&plain));
    }

    #[test]
    fn increasing_intervals_need_every_parameter_in_order_and_apart() {
        let m = Measured::new().est("x", &e(1.0, 0.9, 1.1), Fmt::Exact).est("y", &e(2.0, 1.2, 2.1), Fmt::Exact).est(
            "z",
            &e(1.5, 1.0, 2.0),
            Fmt::Exact,
        );
        let inc =
            |names: &[&str], count| Check::increasing(names.iter().map(|&n| n.into()).collect(), count).evaluate(&m);
        assert!(inc(&["x", "y"], 2));
        assert!(!inc(&["y", "x"], 2), "decreasing");
        assert!(!inc(&["x", "z"], 2), "overlapping");
        assert!(!inc(&["x", "y"], 3), "a parameter short of the count");
        assert!(!inc(&["x", "w"], 2), "a missing parameter");
        let only_value = Measured::new().val("x", 1.0, Fmt::Exact).val("y", 2.0, Fmt::Exact);
        assert!(!Check::increasing(vec!["x".into(), "y".into()], 2).evaluate(&only_value), "no intervals");
    }

    #[test]
    fn checks_describe_themselves_with_their_numbers() {
        let d = |op| Check::fail("p", op).describe();
        assert_eq!(d(Op::LoAtLeast { bound: 10.0 }), "p: CI lower end >= 10");
        assert_eq!(d(Op::CiWithin { lo: 0.8, hi: 1.25 }), "p: CI inside [0.8, 1.25]");
        assert_eq!(d(Op::RelativeWithin { target: 1.5, tolerance: 0.02 }), "p within 2% of 1.5");
        let inc = Check::increasing(vec!["a".into(), "b".into()], 2);
        assert_eq!(inc.describe(), "2 intervals increasing and disjoint (a, b)");
    }

    #[test]
    fn the_seeds_of_a_row_are_those_it_was_given_in_order() {
        use crate::verify::laws::tests::replica;
        let reps = [replica(7, &[0], vec![vec![0.0]]), replica(3, &[0], vec![vec![0.0]])];
        let m = Measured::new().val("x", 1.0, Fmt::Exact).seeds(&reps).seed_list(&[11, 5]);
        assert_eq!(m.seeds, [7, 3, 11, 5]);
        assert_eq!((m.text.as_str(), m.params.len()), ("x 1", 1), "the parameters are kept");
    }

    #[test]
    fn each_row_records_the_time_since_the_previous_one() {
        let row = || undetermined("instability", "r", "why", "x", vec![], vec![]);
        let mut rows = Rows::new();
        std::thread::sleep(std::time::Duration::from_millis(30));
        rows.push(row());
        rows.push(row());
        std::thread::sleep(std::time::Duration::from_millis(30));
        rows.push(row());
        let rows = rows.done();
        assert_eq!(rows.len(), 3);
        assert!(
            rows[0].seconds >= 0.03 && rows[2].seconds >= 0.03,
            "{:?}",
            rows.iter().map(|r| r.seconds).collect::<Vec<_>>()
        );
    }

    #[test]
    fn the_verdict_is_what_the_checks_say() {
        let m = || Measured::new().est("a", &e(1.0, 0.5, 1.5), Fmt::Exact).val("r2", 0.8, Fmt::Exact);
        let row = |checks| judge("instability", "r", "x", m(), checks);
        let pass =
            row(vec![Check::fail("a", Op::LoAtLeast { bound: 0.5 }), Check::fail("a", Op::CiContains { value: 1.0 })]);
        assert_eq!(pass.verdict, Verdict::Pass);
        assert!(pass.checks.iter().all(|c| c.holds));
        let finding = row(vec![
            Check::fail("a", Op::LoAtLeast { bound: 0.5 }),
            Check::finding("r2", Op::ValueAtLeast { bound: 0.9 }),
        ]);
        assert_eq!(finding.verdict, Verdict::Finding);
        assert!(finding.reason.contains("r2 >= 0.9"), "{}", finding.reason);
        // A failure outranks a finding; a missing parameter does not hold.
        let fail = row(vec![
            Check::fail("missing", Op::ValueAbove { bound: 0.0 }),
            Check::finding("r2", Op::ValueAtLeast { bound: 0.9 }),
        ]);
        assert_eq!(fail.verdict, Verdict::Fail);
        // Strict and non-strict bounds are what they say.
        assert_eq!(row(vec![Check::fail("a", Op::LoAbove { bound: 0.5 })]).verdict, Verdict::Fail);
        assert_eq!(row(vec![Check::fail("a", Op::HiBelow { bound: 1.5 })]).verdict, Verdict::Fail);
        assert_eq!(
            row(vec![Check::fail("a", Op::RelativeWithin { target: 1.02, tolerance: 0.02 })]).verdict,
            Verdict::Pass
        );
        let inc = Measured::new().est("x", &e(1.0, 0.9, 1.1), Fmt::Exact).est("y", &e(2.0, 1.1, 2.1), Fmt::Exact);
        let r = judge("instability", "r", "x", inc, vec![Check::increasing(vec!["x".into(), "y".into()], 2)]);
        assert_eq!(r.verdict, Verdict::Fail, "touching intervals are not disjoint");
        let u = undetermined("instability", "r", "too few", "x", vec![], vec![1]);
        assert!(u.verdict.fails() && u.reason == "too few" && u.measured == "undetermined: too few");
    }
}
