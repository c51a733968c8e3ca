//! A check's results for people and programs: the table, the JSON document,
//! JUnit XML, and a figure for every failing statistical case.

use super::KitCase;
use crate::conformance::Tier;
use crate::conformance::decision::ALPHA;
use crate::conformance::judge::{CaseResult, TestRow};
use crate::report::provenance::Provenance;
use serde_json::json;
use std::path::{Path, PathBuf};

/// The evidence column of a case's row.
pub fn evidence(c: &KitCase, r: &CaseResult) -> String {
    if let Some(f) = &r.failure {
        return f.clone();
    }
    match r.tier {
        Tier::Exact => format!("profiles equal at all {} record steps", c.case.record_steps().len()),
        Tier::FirstStep => {
            let (Some(chi), Some(total)) =
                (r.tests.iter().find(|t| t.stat == "chi2"), r.tests.iter().find(|t| t.stat == "total"))
            else {
                return "no tests".to_owned();
            };
            let Some(f) = &chi.fit else { return "no fit".to_owned() };
            let mut s = format!(
                "chi2 = {:.1} on {} dof ({} classes), p = {} (Holm {}); grains moved over {} sites: Z = {:.2}, p = {} (Holm {})",
                f.chi2,
                f.dof,
                f.classes,
                p_text(chi.p),
                p_text(chi.adjusted),
                f.samples,
                total.value,
                p_text(total.p),
                p_text(total.adjusted)
            );
            if chi.rejected()
                && let Some((class, obs, exp)) = &f.worst
            {
                let e: Vec<String> = exp.iter().map(|x| format!("{x:.1}")).collect();
                s += &format!(
                    "; worst class {} grains, k = {}: observed {:?}, expected [{}]",
                    class.grains,
                    class.k,
                    obs,
                    e.join(", ")
                );
            }
            s
        }
        Tier::Statistical => {
            let rejected: Vec<&TestRow> = r.tests.iter().filter(|t| t.rejected()).collect();
            match (rejected.len(), r.weakest()) {
                (0, Some(w)) => format!("{} tests; weakest: {}", r.tests.len(), test_text(w)),
                (0, None) => "no tests".to_owned(),
                (n, _) => {
                    let shown: Vec<String> = rejected.iter().take(3).map(|t| test_text(t)).collect();
                    let more = if n > 3 { format!("; {} more", n - 3) } else { String::new() };
                    format!("{n} of {} tests rejected: {}{more}", r.tests.len(), shown.join("; "))
                }
            }
        }
    }
}

/// `h_max @ 150 mean: Z = 1.83, p = 0.067 (Holm 1); outside 12.1 ± 0.3, reference 11.9`
fn test_text(t: &TestRow) -> String {
    let q = t.quantity.map_or("", |q| q.name());
    let (name, sym) = if t.stat == "mean" { ("mean", "Z") } else { ("variance", "Y") };
    let mut s =
        format!("{q} @ {} {name}: {sym} = {:.2}, p = {} (Holm {})", t.step, t.value, p_text(t.p), p_text(t.adjusted));
    if let (Some(a), Some(b)) = (t.sample, t.reference) {
        s += &match t.stat {
            "mean" => format!("; mean {:.4} vs reference {:.4}", a.mean, b.mean),
            _ => format!("; sd {:.4} vs reference {:.4}", a.sd(), b.sd()),
        };
    }
    s
}

fn p_text(p: f64) -> String {
    if p >= 0.001 || p == 0.0 { format!("{}", (p * 1000.0).round() / 1000.0) } else { format!("{p:.1e}") }
}

/// The verdict word of a case.
pub fn verdict(r: &CaseResult) -> &'static str {
    if r.passed() { "pass" } else { "FAIL" }
}

/// The summary line.
pub fn summary(results: &[CaseResult], not_run: usize, passed: bool) -> String {
    let failed: Vec<&str> = results.iter().filter(|r| !r.passed()).map(|r| r.case.as_str()).collect();
    let tests: usize = results.iter().map(|r| r.tests.len()).sum();
    let count = |t: Tier| results.iter().filter(|r| r.tier == t).count();
    let tiers = format!(
        "{} exact, {} first-step, {} statistical{}",
        count(Tier::Exact),
        count(Tier::FirstStep),
        count(Tier::Statistical),
        if not_run > 0 { format!("; {not_run} not run") } else { String::new() }
    );
    let stats = format!("{tests} tests, Holm at alpha = {ALPHA}");
    let n = results.len();
    if passed {
        format!("conformance: pass: {n} of {n} cases passed ({tiers}); {stats}")
    } else {
        format!("conformance: FAIL: {} of {n} cases failed: {} ({tiers}); {stats}", failed.len(), failed.join(", "))
    }
}

/// A finished check as the reports see it.
pub struct Checked<'a> {
    /// The cases judged, in the order of `outcome.results`.
    pub cases: &'a [KitCase],
    pub outcome: &'a super::check::Outcome,
    pub not_run: &'a [&'a KitCase],
    /// What was checked, in words (the command, a folder, this engine).
    pub subject: &'a str,
    pub options: &'a super::check::Options,
}

/// The JSON document (docs/conformance.md).
pub fn json(c: &Checked, provenance: &Provenance) -> serde_json::Value {
    let (cases, results, not_run, opt) = (c.cases, &c.outcome.results, c.not_run, c.options);
    let (subject, passed, seconds) = (c.subject, c.outcome.passed, c.outcome.seconds);
    let num = |x: f64| if x.is_finite() { json!(x) } else { json!(null) };
    let moments = |m: &crate::conformance::moments::Moments| json!({"n": m.n, "mean": num(m.mean), "sd": num(m.sd()), "se_mean": num(m.se_mean()), "se_sd": num(m.se_sd())});
    let rows: Vec<serde_json::Value> = cases
        .iter()
        .zip(results)
        .map(|(c, r)| {
            let tests: Vec<serde_json::Value> = r
                .tests
                .iter()
                .map(|t| {
                    json!({
                        "stat": t.stat,
                        "quantity": t.quantity.map(|q| q.name()),
                        "step": t.step,
                        "value": num(t.value),
                        "y_dsmts": t.dsmts.map(num),
                        "p": num(t.p),
                        "p_holm": num(t.adjusted),
                        "rejected": t.rejected(),
                        "sample": t.sample.as_ref().map(moments),
                        "reference": t.reference.as_ref().map(moments),
                        "chi2": t.fit.as_ref().map(|f| json!({"chi2": num(f.chi2), "dof": f.dof, "samples": f.samples, "classes": f.classes})),
                    })
                })
                .collect();
            json!({
                "case": r.case,
                "tier": r.tier.name(),
                "model": c.model(),
                "pins": c.pins,
                "replicas": r.replicas,
                "seed_base": opt.seed_base,
                "verdict": if r.passed() { "pass" } else { "fail" },
                "failure": r.failure,
                "evidence": evidence(c, r),
                "tests": tests,
            })
        })
        .collect();
    json!({
        "kind": "ripples-conform",
        "format_version": 1,
        "subject": subject,
        "result": if passed { "pass" } else { "fail" },
        "alpha": ALPHA,
        "counts": {
            "cases": results.len(),
            "passed": results.iter().filter(|r| r.passed()).count(),
            "failed": results.iter().filter(|r| !r.passed()).count(),
            "not_run": not_run.len(),
            "tests": results.iter().map(|r| r.tests.len()).sum::<usize>(),
        },
        "replicas": {"exact": 1, "first_step": super::FIRST_STEP_REPLICAS, "statistical": opt.statistical},
        "seconds": seconds,
        "cases": rows,
        "not_run": not_run.iter().map(|c| c.name()).collect::<Vec<_>>(),
        "provenance": provenance,
    })
}

/// JUnit XML: one test case per kit case (named by the case, unique; class
/// `ripples.conform.<tier>`); a case not run is `<skipped>`.
pub fn junit(c: &Checked, p: &Provenance) -> String {
    use crate::junit::{Case, Outcome, Suite};
    let mut cases: Vec<Case> = c
        .cases
        .iter()
        .zip(&c.outcome.results)
        .map(|(k, r)| {
            let ev = evidence(k, r);
            Case {
                class: format!("ripples.conform.{}", r.tier.name()),
                name: r.case.clone(),
                seconds: None,
                outcome: if r.passed() { Outcome::Pass } else { Outcome::Failure(ev.clone()) },
                out: ev,
            }
        })
        .collect();
    cases.extend(c.not_run.iter().map(|k| Case {
        class: format!("ripples.conform.{}", k.case.tier.name()),
        name: k.name().to_owned(),
        seconds: None,
        outcome: Outcome::Skipped("not run: not selected".into()),
        out: String::new(),
    }));
    let properties = vec![
        ("provenance.ripples_version".to_owned(), p.ripples_version.clone()),
        ("provenance.git_commit".to_owned(), p.git_commit.clone()),
        ("provenance.host".to_owned(), p.host.clone()),
    ];
    let suite = Suite {
        name: "ripples conform".into(),
        timestamp: p.started_utc.clone(),
        seconds: c.outcome.seconds,
        properties,
        cases,
    };
    crate::junit::render(&suite)
}

/// A figure per failing statistical case in `dir` (see [`figure`]).
/// Returns the files written.
pub fn figures(dir: &Path, checked: &Checked) -> Result<Vec<PathBuf>, super::Error> {
    std::fs::create_dir_all(dir).map_err(super::io(dir))?;
    let mut out = Vec::new();
    for (c, r) in checked.cases.iter().zip(&checked.outcome.results) {
        if !r.passed() && r.tier == Tier::Statistical && !r.tests.is_empty() {
            let path = dir.join(format!("{}.png", c.name()));
            figure(&path, c, r, checked.subject)?;
            out.push(path);
        }
    }
    Ok(out)
}

/// The figure of a statistical case: for every compared quantity over
/// time, the outside mean with its 95 % interval against the reference mean
/// with the band a correct implementation's mean falls in 95 % of the time
/// at this replica count.
pub fn figure(path: &Path, c: &KitCase, r: &CaseResult, subject: &str) -> Result<(), super::Error> {
    use crate::report::plot::{Chart, Series, chart_stack};
    // A command line is too long for a title: this engine names itself.
    let subject = if subject.starts_with("this engine") { subject } else { "the implementation" };
    let z = crate::stats::dist::normal_critical(0.95);
    let charts: Vec<Chart> = c
        .case
        .quantities
        .iter()
        .map(|&q| {
            let (mut reference, mut outside) = (Series::default(), Series::default());
            reference.label = "reference mean, band of a correct mean (95 %)".into();
            outside.label = format!("{subject}, mean and 95 % interval");
            outside.markers = true;
            let (mut rb, mut ob) = (Vec::new(), Vec::new());
            for t in r.tests.iter().filter(|t| t.stat == "mean" && t.quantity == Some(q)) {
                let (Some(s), Some(m)) = (t.sample, t.reference) else { continue };
                let x = t.step as f64;
                let half = z * m.sd() * (1.0 / s.n as f64 + 1.0 / m.n as f64).sqrt();
                reference.points.push((x, m.mean));
                rb.push((x, m.mean - half, m.mean + half));
                let h = z * s.se_mean();
                outside.points.push((x, s.mean));
                ob.push((x, s.mean - h, s.mean + h));
            }
            reference.band = Some(rb);
            outside.band = Some(ob);
            Chart {
                title: q.name().into(),
                x_label: "step".into(),
                y_label: q.name().into(),
                series: vec![reference, outside],
                ..Chart::default()
            }
        })
        .collect();
    let subtitle = crate::report::caption::param_line(&crate::report::caption::Params {
        replicas: Some(r.replicas),
        ..crate::report::caption::Params::run(c.name(), &c.case.spec.kernel)
    });
    let height = 300 * charts.len() as u32 + 120;
    chart_stack(path, &format!("{}: {subject} against the reference", c.name()), &subtitle, &charts, 1000, height)?;
    Ok(())
}

/// The report folder of a check: `index.html`, `conform.json`,
/// `conform.xml` and a figure per statistical case.
pub fn write_report(dir: &Path, checked: &Checked, provenance: &Provenance) -> Result<PathBuf, super::Error> {
    use crate::report::html::{Figure, Page, Row, Section, Table};
    crate::report::html::start(dir, "conform.json", &json(checked, provenance))?;
    crate::report::write_atomic(&dir.join("conform.xml"), junit(checked, provenance).as_bytes())?;
    let mut rows = Vec::new();
    for (c, r) in checked.cases.iter().zip(&checked.outcome.results) {
        let mut figures = Vec::new();
        if r.tier == Tier::Statistical && !r.tests.is_empty() {
            let file = format!("{}.png", c.name());
            figure(&dir.join(&file), c, r, checked.subject)?;
            figures.push(Figure { file, caption: format!("{}: means over time against the reference", c.name()) });
        }
        rows.push(Row {
            key: c.name().to_owned(),
            verdict: if r.passed() { "pass" } else { "fail" }.into(),
            cells: vec![
                r.tier.name().into(),
                c.name().into(),
                c.model().into(),
                r.replicas.to_string(),
                verdict(r).into(),
                evidence(c, r),
                c.pins.clone(),
            ],
            figures,
        });
    }
    for c in checked.not_run {
        rows.push(Row {
            key: c.name().to_owned(),
            verdict: "skipped".into(),
            cells: vec![
                c.case.tier.name().into(),
                c.name().into(),
                c.model().into(),
                "0".into(),
                "not run".into(),
                "not selected".into(),
                c.pins.clone(),
            ],
            figures: Vec::new(),
        });
    }
    let headers = ["tier", "case", "model", "replicas", "verdict", "evidence", "what it pins"];
    let page = Page {
        title: format!("Conformance of {}", checked.subject),
        summary: summary(&checked.outcome.results, checked.not_run.len(), checked.outcome.passed),
        passed: Some(checked.outcome.passed),
        sections: vec![Section {
            title: "Cases".into(),
            intro: format!(
                "Exact cases must equal the reference bit for bit; first-step cases are tested against their \
                 closed-form distributions (chi2 and a total Z); statistical cases compare means (Z) and variances \
                 (Y) of each observable at each record step with 10^4 reference replicas. One decision: Holm over \
                 every p-value at alpha = {ALPHA}. Figures: the mean with its 95 % interval against the band a \
                 correct implementation's mean falls in 95 % of the time."
            ),
            table: Some(Table::new(&headers, rows)),
            figures: Vec::new(),
        }],
        files: vec![("JSON".into(), "conform.json".into()), ("JUnit".into(), "conform.xml".into())],
    };
    Ok(crate::report::html::write(dir, &page, provenance)?)
}
