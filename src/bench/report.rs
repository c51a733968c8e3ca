//! The benchmark's history file and report folder.
//!
//! `bench --history FILE` appends one JSON line per run, keyed by commit:
//! each case's median ns per site-update and the machine reference's
//! (`machine/1-thread`, execution-bound work of fixed size), so runs on
//! machines or days of different speed compare as cost over the reference.
//! `bench --report DIR` writes `index.html`, `bench.json` and, with a
//! history, `history.png`: each kernel case's normalised cost over the
//! runs. A case's verdict is `slower` when its normalised cost exceeds the
//! previous run's by more than [`SLOWER`], `within` otherwise, `timed` with
//! no earlier run to compare with; a target's is `pass`, `fail` or
//! `undetermined` as the table says.

use super::targets::{Target, Timing};
use crate::report::html::{Figure, Page, Row, Section, Table};
use crate::report::plot::{Chart, Series, line_chart};
use crate::report::provenance::Provenance;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The case the history normalises by.
pub const REFERENCE_CASE: &str = "machine/1-thread";
/// A normalised cost this much over the previous run's is `slower`.
pub const SLOWER: f64 = 0.10;
pub const JSON_FILE: &str = "bench.json";

/// One run in the history file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    pub commit: String,
    pub date: String,
    pub cpu: String,
    /// ns per unit of the machine reference in this run, when it ran.
    pub reference_ns: Option<f64>,
    /// Case → median ns per site-update.
    pub cases: BTreeMap<String, f64>,
}

impl Entry {
    pub fn new(timings: &[Timing], commit: &str, date: &str, cpu: &str) -> Entry {
        Entry {
            commit: commit.into(),
            date: date.into(),
            cpu: cpu.into(),
            reference_ns: timings.iter().find(|t| t.case == REFERENCE_CASE).map(|t| t.ns_per_site_update),
            cases: timings.iter().map(|t| (t.case.to_string(), t.ns_per_site_update)).collect(),
        }
    }

    /// A case's cost over the machine reference (raw ns without one).
    pub fn normalised(&self, case: &str) -> Option<f64> {
        let ns = *self.cases.get(case)?;
        Some(self.reference_ns.map_or(ns, |r| ns / r))
    }
}

/// The history in `text` (one JSON object a line; blank lines skipped).
/// A bad line is named by its number.
pub fn parse_history(text: &str) -> Result<Vec<Entry>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).map_err(|e| format!("line {}: not a history entry: {e}", i + 1)))
        .collect()
}

/// The line `entry` adds to a history file.
pub fn history_line(entry: &Entry) -> String {
    serde_json::to_string(entry).expect("entries serialize") + "\n"
}

/// `(key, verdict)` of every row: the targets, then the cases; `history`
/// ends with this run's entry.
pub fn verdicts(timings: &[Timing], targets: &[Target], history: &[Entry]) -> Vec<(String, &'static str)> {
    let mut out: Vec<(String, &'static str)> = targets
        .iter()
        .map(|t| {
            let v = match t.verdict {
                "met" => "pass",
                "not met" => "fail",
                _ => "undetermined",
            };
            (format!("target: {}", t.name), v)
        })
        .collect();
    let (now, before) = match history.split_last() {
        Some((n, b)) => (Some(n), b),
        None => (None, &[][..]),
    };
    for t in timings {
        let previous = before.iter().rev().find_map(|e| e.normalised(t.case));
        let verdict = match (now.and_then(|n| n.normalised(t.case)), previous) {
            (Some(x), Some(p)) if x > p * (1.0 + SLOWER) => "slower",
            (Some(_), Some(_)) => "within",
            _ => "timed",
        };
        out.push((format!("case: {}", t.case), verdict));
    }
    out
}

/// The kernel cases' normalised cost over the runs of `history`.
fn history_chart(history: &[Entry], cases: &[&str]) -> Chart {
    let normalised = history.iter().all(|e| e.reference_ns.is_some());
    let series = cases
        .iter()
        .map(|&c| Series {
            label: c.into(),
            points: history
                .iter()
                .enumerate()
                .map(|(i, e)| (i as f64 + 1.0, e.normalised(c).unwrap_or(f64::NAN)))
                .collect(),
            markers: true,
            ..Series::default()
        })
        .collect();
    let ticks = history.iter().enumerate().map(|(i, e)| (i as f64 + 1.0, e.commit.chars().take(7).collect())).collect();
    Chart {
        title: "Cost per site-update over the runs of the history".into(),
        subtitle: if normalised {
            format!("ns per site-update / ns of {REFERENCE_CASE} in the same run")
        } else {
            format!("ns per site-update (not normalised: a run without {REFERENCE_CASE})")
        },
        x_label: "run (commit)".into(),
        y_label: if normalised { "cost / machine reference".into() } else { "ns per site-update".into() },
        series,
        x_ticks: Some(ticks),
        ..Chart::default()
    }
}

/// Write the folder: `bench.json` (`doc`, the `--json` document), a
/// history figure when there is a history, `index.html`.
pub fn write(
    dir: &Path,
    doc: &serde_json::Value,
    timings: &[Timing],
    targets: &[Target],
    history: &[Entry],
    provenance: &Provenance,
) -> Result<PathBuf, crate::report::Error> {
    crate::report::html::start(dir, JSON_FILE, doc)?;
    let verdicts = verdicts(timings, targets, history);
    let row = |(key, verdict): &(String, &'static str), measured: String, against: String| Row {
        key: key.clone(),
        verdict: (*verdict).into(),
        cells: vec![key.clone(), (*verdict).into(), measured, against],
        figures: Vec::new(),
    };
    let mut rows = Vec::new();
    for (t, v) in targets.iter().zip(&verdicts) {
        let e = &t.estimate;
        let limit = format!("{} {}", if t.at_most { "<=" } else { ">=" }, t.limit);
        rows.push(row(v, format!("median {:.3} {}", e.median, e.interval_text()), limit));
    }
    let previous = |case: &str| history.split_last().and_then(|(_, b)| b.iter().rev().find_map(|e| e.normalised(case)));
    let now = history.last();
    for (t, v) in timings.iter().zip(&verdicts[targets.len()..]) {
        let cost = now.and_then(|n| n.normalised(t.case)).map_or_else(String::new, |x| format!("{x:.4}"));
        let before = previous(t.case).map_or_else(|| "no earlier run".into(), |p| format!("{p:.4}"));
        rows.push(row(v, format!("{:.2} ns median", t.ns_per_site_update), format!("{cost} (before: {before})")));
    }
    let mut figures = Vec::new();
    if !history.is_empty() {
        let cases: Vec<&str> = timings
            .iter()
            .map(|t| t.case)
            .filter(|c| !c.starts_with("machine/") && !c.starts_with("ensemble/"))
            .take(8)
            .collect();
        line_chart(&dir.join("history.png"), &history_chart(history, &cases), 1000, 600)?;
        figures.push(Figure {
            file: "history.png".into(),
            caption: format!("{} runs of the history, by commit; up to 8 kernel cases", history.len()),
        });
    }
    let failed = verdicts.iter().filter(|v| v.1 == "fail").count();
    let slower = verdicts.iter().filter(|v| v.1 == "slower").count();
    let page = Page {
        title: "Benchmark".into(),
        summary: format!(
            "{} cases timed, {} targets ({failed} not met), {slower} cases slower than the previous run by more than {:.0} %",
            timings.len(),
            targets.len(),
            SLOWER * 100.0
        ),
        passed: Some(failed == 0 && slower == 0),
        sections: vec![Section {
            title: "Targets and cases".into(),
            intro: format!(
                "Targets: the median with its interval over rounds against the limit (met when the interval lies on \
                 its side). Cases: median ns per site-update on this machine, and the cost over the machine \
                 reference ({REFERENCE_CASE}, run in the same process) against the history's previous run."
            ),
            table: Some(Table::new(&["row", "verdict", "measured", "limit / cost over the reference"], rows)),
            figures,
        }],
        files: vec![("JSON".into(), JSON_FILE.into())],
    };
    crate::report::html::write(dir, &page, provenance)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timing(case: &'static str, ns: f64) -> Timing {
        Timing {
            case,
            site_updates_per_step: 1,
            threads: 1,
            steps_per_sample: 1,
            samples: 1,
            ns_per_site_update: ns,
            ns_per_site_update_min: ns,
            ms_per_step: 0.0,
            samples_ns_per_site_update: vec![ns],
        }
    }

    #[test]
    fn history_lines_round_trip_and_a_bad_line_is_named() {
        let e = Entry::new(&[timing("synchronous", 10.0), timing(REFERENCE_CASE, 2.0)], "abc", "2026-01-01", "cpu");
        let text = history_line(&e) + "\n" + &history_line(&e);
        assert_eq!(parse_history(&text).unwrap(), vec![e.clone(), e.clone()]);
        assert_eq!(e.normalised("synchronous"), Some(5.0));
        let err = parse_history(&(history_line(&e) + "{\"commit\": 1}\n")).unwrap_err();
        assert!(err.starts_with("line 2: not a history entry"), "{err}");
    }

    #[test]
    fn a_case_is_slower_only_beyond_the_tolerance_over_the_reference() {
        let run = |ns: f64, r: f64| Entry::new(&[timing("a", ns), timing(REFERENCE_CASE, r)], "c", "d", "cpu");
        let v = |history: &[Entry]| verdicts(&[timing("a", 0.0)], &[], history)[0].1;
        // Cost over the reference: 10 before; 11.5 now is slower, 10.5 is not.
        assert_eq!(v(&[run(20.0, 2.0), run(23.0, 2.0)]), "slower");
        assert_eq!(v(&[run(20.0, 2.0), run(21.0, 2.0)]), "within");
        // A machine twice as slow doubles both: not slower.
        assert_eq!(v(&[run(20.0, 2.0), run(42.0, 4.0)]), "within");
        assert_eq!(v(&[run(20.0, 2.0)]), "timed");
    }
}
