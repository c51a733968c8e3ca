//! The acceptance suite's report folder: `index.html` with a row per law
//! and regime (verdict, measured, expected, why) and under each row the
//! figure behind its verdict, `verify.json` and `verify.xml` beside it.
//!
//! A row's figure shows the data its statistic was computed from, where the
//! law keeps it (a series with its fitted curve, or each replica's value),
//! then a panel per check of its expectation: the statistic the check reads
//! with its interval, against the threshold that decided the verdict. A row whose statistic was undetermined has no figure (its
//! reason says why).

use super::Error;
use super::html::{Figure, Page, Row as PageRow, Section, Table};
use super::plot::{Chart, Estimated, Series, chart_stack};
use super::provenance::Provenance;
use crate::verify::row::{Check, OnFailure, Op, Panel, Param};
use crate::verify::{self, Row, Verdict};
use std::path::{Path, PathBuf};

/// The JSON and JUnit files of the folder.
pub const JSON_FILE: &str = "verify.json";
pub const JUNIT_FILE: &str = "verify.xml";

/// Write the folder `dir` (created when missing): the figures, the JSON
/// and JUnit files of [`super::verdicts`], then `index.html`.
pub fn write(dir: &Path, rows: &[Row], mode: &str, secs: f64, provenance: &Provenance) -> Result<PathBuf, Error> {
    super::html::start(dir, JSON_FILE, &super::verdicts::json(rows, mode, secs, provenance))?;
    // A folder written again keeps no figure of an earlier, longer run.
    for e in std::fs::read_dir(dir).map_err(super::io(dir))?.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with("row-") && name.ends_with(".png") {
            std::fs::remove_file(e.path()).map_err(super::io(&e.path()))?;
        }
    }
    super::write_atomic(&dir.join(JUNIT_FILE), super::verdicts::junit(rows, secs, provenance).as_bytes())?;
    let keys = verify::keys(rows);
    let mut table = Vec::new();
    for (i, (r, key)) in rows.iter().zip(&keys).enumerate() {
        let mut figures = Vec::new();
        if let Some(charts) = charts(r) {
            let file = format!("row-{:02}.png", i + 1);
            let height = 300 * charts.len() as u32 + 110;
            let title = format!("{}: {}", r.law, r.regime);
            let subtitle = format!("verdict {}; {}", r.verdict.key(), r.reason);
            chart_stack(&dir.join(&file), &title, &subtitle, &charts, 900, height)?;
            let caption = if r.data.is_empty() {
                format!("{key}: each check's statistic with its interval against its threshold")
            } else {
                format!("{key}: the data, then each check's statistic with its interval against its threshold")
            };
            figures.push(Figure { file, caption });
        }
        table.push(PageRow {
            key: key.clone(),
            verdict: r.verdict.key().into(),
            cells: vec![
                r.law.into(),
                r.regime.clone(),
                r.verdict.key().into(),
                r.measured.clone(),
                r.expected.clone(),
                r.reason.clone(),
                format!("{:.1}", r.seconds),
            ],
            figures,
        });
    }
    let count = |v: Verdict| rows.iter().filter(|r| r.verdict == v).count();
    let passed = verify::passed(rows);
    let page = Page {
        title: format!("Acceptance suite ({mode})"),
        summary: format!(
            "{}: {} rows, {} pass, {} findings, {} failed, {} undetermined, {secs:.0} s",
            if passed { "pass" } else { "FAIL" },
            rows.len(),
            count(Verdict::Pass),
            count(Verdict::Finding),
            count(Verdict::Fail),
            count(Verdict::Undetermined),
        ),
        passed: Some(passed),
        sections: vec![Section {
            title: "Laws".into(),
            intro: "One row per law and regime of the paper. A check that fails fails the suite; a finding is a \
                    claim of the paper that does not hold here, documented in docs/findings.md, and does not fail \
                    it. Under each row: a panel per check, the statistic it reads (marker) with its interval (bar) \
                    against the threshold (lines) that decided it; above them, the data the statistic was computed \
                    from where the law keeps it (a series and its fit, or each replica's value)."
                .into(),
            table: Some(Table::new(&["law", "regime", "verdict", "measured", "expected", "why", "seconds"], table)),
            figures: Vec::new(),
        }],
        files: vec![("JSON".into(), JSON_FILE.into()), ("JUnit".into(), JUNIT_FILE.into())],
    };
    super::html::write(dir, &page, provenance)
}

/// The panels of a row's figure, one per check whose statistic is there
/// (`None` when none is, as for an undetermined row).
pub fn charts(r: &Row) -> Option<Vec<Chart>> {
    let checks: Vec<Chart> = r.checks.iter().filter_map(|c| check_chart(c, &r.params)).collect();
    if checks.is_empty() {
        return None;
    }
    Some(r.data.iter().map(data_chart).chain(checks).collect())
}

/// The data a row's statistic was computed from: a series (with its fit)
/// or a replica's value per point.
fn data_chart(p: &Panel) -> Chart {
    let series = p
        .curves
        .iter()
        .map(|c| {
            if c.scatter {
                let items: Vec<_> = c.points.iter().map(|&(x, y)| (x, y, None)).collect();
                Series::intervals(&c.label, &items)
            } else {
                Series { label: c.label.clone(), points: c.points.clone(), ..Series::default() }
            }
        })
        .collect();
    Chart {
        title: format!("data: {}", p.title),
        x_label: p.x_label.clone(),
        y_label: p.y_label.clone(),
        series,
        ..Chart::default()
    }
}

/// The check's parameters as markers with interval bars, at their setting
/// (`at`) when every one has one, else at 1, 2, …; and the threshold as
/// horizontal lines across them.
fn check_chart(c: &Check, params: &[Param]) -> Option<Chart> {
    let ps: Vec<&Param> = c.params.iter().filter_map(|n| params.iter().find(|p| &p.name == n)).collect();
    if ps.is_empty() {
        return None;
    }
    let at: Option<Vec<f64>> = ps.iter().map(|p| p.at.as_ref().map(|a| a.value)).collect();
    let name = |p: &Param| p.name.trim_end_matches(':').to_owned();
    let (xs, x_label, x_ticks) = match &at {
        Some(v) => (v.clone(), ps[0].at.as_ref().map_or(String::new(), |a| a.name.clone()), None),
        None => {
            let xs: Vec<f64> = (1..=ps.len()).map(|i| i as f64).collect();
            let ticks = xs.iter().zip(&ps).map(|(&x, p)| (x, name(p))).collect();
            (xs, String::new(), Some(ticks))
        }
    };
    let items: Vec<Estimated> = ps.iter().zip(&xs).map(|(p, &x)| (x, p.value, p.lo.zip(p.hi))).collect();
    let label = match ps.iter().find_map(|p| p.level).filter(|l| *l > 0.0 && *l < 1.0) {
        _ if items.iter().all(|i| i.2.is_none()) => "estimate (no interval)".to_owned(),
        Some(l) => format!("estimate, {} % interval", l * 100.0),
        None => "estimate and interval".into(),
    };
    let estimate = Series::intervals(&label, &items);
    let (lo_x, hi_x) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let pad = if hi_x > lo_x { 0.08 * (hi_x - lo_x) } else { 0.5 };
    let line = |y: f64| vec![(lo_x - pad, y), (hi_x + pad, y)];
    let lines = |ys: &[f64]| {
        let mut pts = Vec::new();
        for (i, &y) in ys.iter().enumerate() {
            if i > 0 {
                pts.push((f64::NAN, f64::NAN));
            }
            pts.extend(line(y));
        }
        pts
    };
    let n = short;
    let threshold: Option<(String, Vec<(f64, f64)>)> = match c.op {
        Op::LoAtLeast { bound } => Some((format!("lower end of the interval >= {}", n(bound)), line(bound))),
        Op::LoAbove { bound } => Some((format!("lower end of the interval > {}", n(bound)), line(bound))),
        Op::HiBelow { bound } => Some((format!("upper end of the interval < {}", n(bound)), line(bound))),
        Op::CiWithin { lo, hi } => Some((format!("interval inside [{}, {}]", n(lo), n(hi)), lines(&[lo, hi]))),
        Op::CiContains { value } => Some((format!("interval contains {}", n(value)), line(value))),
        Op::ValueAtLeast { bound } => Some((format!("estimate >= {}", n(bound)), line(bound))),
        Op::ValueAbove { bound } => Some((format!("estimate > {}", n(bound)), line(bound))),
        Op::ValueAtMost { bound } => Some((format!("estimate <= {}", n(bound)), line(bound))),
        Op::ValueBelow { bound } => Some((format!("estimate < {}", n(bound)), line(bound))),
        Op::RelativeWithin { target, tolerance } => Some((
            format!("estimate within {}% of {}", n(tolerance * 100.0), n(target)),
            lines(&[target * (1.0 - tolerance), target * (1.0 + tolerance)]),
        )),
        Op::IncreasingDisjoint { .. } => None,
    };
    let names: Vec<String> = ps.iter().map(|p| name(p)).collect();
    let rule = match &threshold {
        Some((label, _)) => label.clone(),
        None => format!("{} intervals increasing and disjoint", ps.len()),
    };
    let mut series = vec![estimate];
    if let Some((label, points)) = threshold {
        series.push(Series { label: format!("threshold: {label}"), points, ..Series::default() });
    }
    let outcome = match (c.holds, c.on_failure) {
        (true, _) => "holds",
        (false, OnFailure::Fail) => "does not hold: fails the row",
        (false, OnFailure::Finding) => "does not hold: a finding",
    };
    Some(Chart {
        title: format!("{}: {rule}: {outcome}", names.join(", ")),
        x_label,
        y_label: ps[0].unit.clone().unwrap_or_else(|| names[0].clone()),
        series,
        x_ticks,
        ..Chart::default()
    })
}

/// The forest figure of a run under several readings: per law and regime,
/// a panel with the row's key figure (its first parameter) and interval
/// under each reading, one series per verdict so the colour says it.
pub fn forest(path: &Path, rows: &[Row], variants: &[&str]) -> Result<(), Error> {
    let mut groups: Vec<(&str, &str)> = Vec::new();
    for r in rows {
        if !groups.contains(&(r.law, r.regime.as_str())) {
            groups.push((r.law, r.regime.as_str()));
        }
    }
    let ticks: Vec<(f64, String)> = variants.iter().enumerate().map(|(i, v)| (i as f64 + 1.0, v.to_string())).collect();
    let charts: Vec<Chart> = groups
        .iter()
        .map(|&(law, regime)| {
            let mut series: Vec<Series> = Vec::new();
            let mut name = String::new();
            for verdict in [Verdict::Pass, Verdict::Finding, Verdict::Undetermined, Verdict::Fail] {
                let mut items = Vec::new();
                for (i, v) in variants.iter().enumerate() {
                    let Some(r) = rows.iter().find(|r| r.law == law && r.regime == regime && r.variant == *v) else {
                        continue;
                    };
                    let Some(p) = r.params.first().filter(|_| r.verdict == verdict) else { continue };
                    name = p.name.trim_end_matches(':').to_owned();
                    items.push((i as f64 + 1.0, p.value, p.lo.zip(p.hi)));
                }
                // Every verdict keeps its place, hence its colour, in every panel.
                series.push(Series::intervals(verdict.key(), &items));
            }
            Chart {
                title: format!("{law}: {regime}"),
                y_label: if name.is_empty() { "key figure".into() } else { name },
                series,
                x_ticks: Some(ticks.clone()),
                ..Chart::default()
            }
        })
        .collect();
    let height = 260 * charts.len().max(1) as u32 + 110;
    chart_stack(
        path,
        "The laws under each reading: key figure and interval, coloured by verdict",
        &format!("readings {} · the same seeds in each · thresholds calibrated on synchronous", variants.join(", ")),
        &charts,
        1000,
        height,
    )
}

/// A threshold in a few digits (the table and JSON keep every digit).
fn short(x: f64) -> String {
    if x == 0.0 || (1e-3..1e5).contains(&x.abs()) {
        let s = format!("{x:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_owned()
    } else {
        format!("{x:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::verify::row::{Fmt, Measured, judge};

    fn est(value: f64, lo: f64, hi: f64) -> crate::stats::Estimate {
        crate::stats::Estimate { value, lo, hi, level: 0.95 }
    }

    #[test]
    fn thresholds_are_shown_in_a_few_digits() {
        assert_eq!(short(1.130272050357646), "1.1303");
        assert_eq!((short(0.0), short(2.0), short(-0.25)), ("0".into(), "2".into(), "-0.25".into()));
        assert_eq!(short(5e-6), "5.000e-6");
    }

    #[test]
    fn a_panel_per_check_with_its_threshold_and_none_without_a_statistic() {
        let m = Measured::new().est("z:", &est(0.4, 0.3, 0.5), Fmt::Fixed(2));
        let r = judge(
            "coarsening",
            "R=32",
            "z in [0.2, 0.6]",
            m,
            vec![
                Check::fail("z:", Op::CiWithin { lo: 0.2, hi: 0.6 }),
                Check::finding("z:", Op::LoAbove { bound: 0.45 }),
            ],
        );
        let c = charts(&r).expect("two panels");
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].title, "z: interval inside [0.2, 0.6]: holds");
        assert_eq!(c[0].x_ticks, Some(vec![(1.0, "z".to_string())]));
        assert!(c[1].title.ends_with("does not hold: a finding"), "{}", c[1].title);
        // The interval as a band at the estimate; the range's two ends as a broken line.
        assert_eq!(c[0].series[0].band.as_deref(), Some(&[(1.0, 0.3, 0.5)][..]));
        let ys: Vec<f64> = c[0].series[1].points.iter().map(|p| p.1).filter(|y| y.is_finite()).collect();
        assert_eq!(ys, [0.2, 0.2, 0.6, 0.6]);
        // Data first: a replica per marker, a series as a line.
        let m = Measured::new()
            .est("z:", &est(0.4, 0.3, 0.5), Fmt::Fixed(2))
            .panel(Panel::replicas("z", &[0.3, 0.5]))
            .panel(Panel::series("z(t)", "z", "mean", &[0.0, 1.0], &[0.2, 0.4]).with("fit", vec![(0.0, 0.1)]));
        let r = judge("coarsening", "R=32", "z", m, vec![Check::fail("z:", Op::CiWithin { lo: 0.2, hi: 0.6 })]);
        let c = charts(&r).unwrap();
        assert_eq!(c.len(), 3);
        // Replicas' points are markers with a break between them, not a line.
        let dots = &c[0].series[0];
        assert!(dots.markers && dots.points.len() == 3 && dots.points[1].1.is_nan(), "{dots:?}");
        assert_eq!((c[1].series.len(), c[1].series[0].points.len()), (2, 2));
        assert!(c[2].title.starts_with("z: interval inside"));
        let u = crate::verify::row::undetermined("coarsening", "R=32", "no ripples", "z", vec![], vec![1]);
        assert!(charts(&u).is_none());
    }
}
