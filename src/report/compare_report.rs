//! The report folder of `ripples compare`: `index.html` with a row per
//! observable and variant (its verdict against the reference), the figures
//! behind them and `compare.json` (the `--json` document) beside it.
//!
//! Verdicts: `reference` for the first variant; for update orders at the
//! last step, `differs` when the paired difference with the reference has
//! p < 0.05 and `agrees` otherwise (`undetermined` without a test); over
//! time, `differs` when the last observation's 95 % intervals of the
//! variant and the reference do not overlap, else `overlaps` (a picture's
//! reading, not a test).

use super::Error;
use super::html::{Figure, Page, Row, Section, Table};
use super::plot::{Chart, Estimated, Series, line_chart};
use super::provenance::Provenance;
use crate::compare::Comparison;
use crate::compare::models::ModelRun;
use crate::stats::Summary;
use std::path::{Path, PathBuf};

pub const JSON_FILE: &str = "compare.json";

/// `mean [lo, hi] n=K`, as the table prints it.
fn show(s: &Summary) -> String {
    match (s.mean, s.lo, s.hi) {
        (Some(m), Some(lo), Some(hi)) => format!("{m:.4} [{lo:.4}, {hi:.4}] n={}", s.n),
        (Some(m), ..) => format!("{m:.4} n={}", s.n),
        (None, ..) => format!("n/a n={}", s.n),
    }
}

/// The rows of an order comparison at the last step: `(key, verdict)`, in
/// the order of the JSON's rows (observable by observable, order by order).
pub fn order_verdicts(c: &Comparison) -> Vec<(String, &'static str)> {
    let mut out = Vec::new();
    for (q, name) in c.observables.iter().enumerate() {
        for (o, order) in c.orders.iter().enumerate() {
            let verdict = match &c.cells[o][q].versus_reference {
                None => "reference",
                Some(v) => match v.p_value {
                    Some(p) if p < 0.05 => "differs",
                    Some(_) => "agrees",
                    None => "undetermined",
                },
            };
            out.push((format!("{name} / {}", order.name()), verdict));
        }
    }
    out
}

/// The rows of a comparison over time: `(key, verdict)` per observable
/// column and variant, in the order of `columns` then `runs`.
pub fn over_time_verdicts(runs: &[ModelRun], columns: &[(usize, &str)]) -> Vec<(String, &'static str)> {
    let mut out = Vec::new();
    for &(col, name) in columns {
        let last = runs[0].steps().len().saturating_sub(1);
        let reference = runs[0].at(last, col);
        for (i, r) in runs.iter().enumerate() {
            let s = r.at(last, col);
            let verdict = if i == 0 {
                "reference"
            } else {
                match (s.lo, s.hi, reference.lo, reference.hi) {
                    (Some(lo), Some(hi), Some(rlo), Some(rhi)) if hi < rlo || lo > rhi => "differs",
                    (Some(_), Some(_), Some(_), Some(_)) => "overlaps",
                    _ => "undetermined",
                }
            };
            out.push((format!("{name} / {}", r.name), verdict));
        }
    }
    out
}

/// Each order's mean with its interval at the last step, an observable a
/// panel, and the cost per site-update of each order.
fn order_figures(dir: &Path, c: &Comparison, scene: &str) -> Result<Vec<Figure>, Error> {
    let ticks: Vec<(f64, String)> =
        c.orders.iter().enumerate().map(|(i, o)| (i as f64 + 1.0, o.name().into())).collect();
    let mut figures = Vec::new();
    for (q, name) in c.observables.iter().enumerate() {
        let values: Vec<Estimated> = (0..c.orders.len())
            .map(|o| {
                let m = &c.cells[o][q].mean;
                (o as f64 + 1.0, m.mean.unwrap_or(f64::NAN), m.lo.zip(m.hi))
            })
            .collect();
        let file = format!("observable-{:02}.png", q + 1);
        let chart = Chart {
            title: format!("{name} at the last step by order ({scene}, {} replicas)", c.replicas),
            y_label: name.clone(),
            series: vec![Series::intervals("mean, 95 % t interval", &values)],
            x_ticks: Some(ticks.clone()),
            ..Chart::default()
        };
        line_chart(&dir.join(&file), &chart, 800, 420)?;
        figures.push(Figure { file, caption: format!("{name}: each order's mean and 95 % interval at the last step") });
    }
    let cost: Vec<Estimated> =
        c.ns_per_site_update.iter().enumerate().map(|(o, &ns)| (o as f64 + 1.0, ns, None)).collect();
    let chart = Chart {
        title: format!("Cost per site-update by order ({scene}, this machine)"),
        y_label: "ns per site-update".into(),
        series: vec![Series::intervals("wall time per site-update", &cost)],
        x_ticks: Some(ticks),
        ..Chart::default()
    };
    line_chart(&dir.join("cost.png"), &chart, 800, 420)?;
    figures.push(Figure { file: "cost.png".into(), caption: "what each order costs per site-update".into() });
    Ok(figures)
}

/// The folder of an order comparison at the last step.
pub fn write_orders(
    dir: &Path,
    c: &Comparison,
    scene: &str,
    doc: &serde_json::Value,
    provenance: &Provenance,
) -> Result<PathBuf, Error> {
    super::html::start(dir, JSON_FILE, doc)?;
    let figures = order_figures(dir, c, scene)?;
    let verdicts = order_verdicts(c);
    let mut rows = Vec::new();
    let mut k = 0;
    for (q, name) in c.observables.iter().enumerate() {
        for (o, order) in c.orders.iter().enumerate() {
            let cell = &c.cells[o][q];
            let (diff, p) = match &cell.versus_reference {
                None => (String::new(), String::new()),
                Some(v) => (show(&v.difference), v.p_value.map_or_else(|| "n/a".into(), |p| format!("{p:.3}"))),
            };
            let (key, verdict) = &verdicts[k];
            k += 1;
            rows.push(Row {
                key: key.clone(),
                verdict: (*verdict).into(),
                cells: vec![
                    name.clone(),
                    order.name().into(),
                    verdict.to_string(),
                    show(&cell.mean),
                    diff,
                    p,
                    format!("{:.1}", c.ns_per_site_update[o]),
                ],
                figures: Vec::new(),
            });
        }
    }
    let differs = verdicts.iter().filter(|v| v.1 == "differs").count();
    let page = Page {
        title: format!("Update orders compared: {scene}"),
        summary: format!(
            "{} observables × {} orders, {} replicas with common random numbers; {differs} of {} differ from {} (paired, p < 0.05)",
            c.observables.len(),
            c.orders.len(),
            c.replicas,
            verdicts.len() - c.observables.len(),
            c.orders[0].name()
        ),
        passed: None,
        sections: vec![Section {
            title: "At the last step".into(),
            intro: "Replica r has the same seed under every order, so each order is compared with the reference on \
                    paired differences (t interval and p). A difference is a property of the model's reading, not \
                    a failure."
                .into(),
            table: Some(Table::new(
                &["observable", "order", "verdict", "mean [95% CI]", "diff [95% CI]", "p", "ns/site-update"],
                rows,
            )),
            figures,
        }],
        files: vec![("JSON".into(), JSON_FILE.into())],
    };
    super::html::write(dir, &page, provenance)
}

/// The folder of a comparison over time; `figure` is the σ(t), h_max(t)
/// figure already drawn into `dir`.
#[allow(clippy::too_many_arguments)]
pub fn write_over_time(
    dir: &Path,
    runs: &[ModelRun],
    columns: &[(usize, &str)],
    noun: &str,
    scene: &str,
    figure: &str,
    doc: &serde_json::Value,
    provenance: &Provenance,
) -> Result<PathBuf, Error> {
    super::html::start(dir, JSON_FILE, doc)?;
    let verdicts = over_time_verdicts(runs, columns);
    let mut rows = Vec::new();
    let last = runs[0].steps().len().saturating_sub(1);
    let step = runs[0].steps().get(last).copied().unwrap_or(0);
    let mut k = 0;
    for &(col, name) in columns {
        for r in runs {
            let (key, verdict) = &verdicts[k];
            k += 1;
            rows.push(Row {
                key: key.clone(),
                verdict: (*verdict).into(),
                cells: vec![name.into(), r.name.into(), verdict.to_string(), show(&r.at(last, col)), r.params.clone()],
                figures: Vec::new(),
            });
        }
    }
    let page = Page {
        title: format!("{}s compared over time: {scene}", capitalise(noun)),
        summary: format!(
            "{} {noun}s, {} replicas each with the same seeds, observed to step {step}",
            runs.len(),
            runs[0].replicas.len()
        ),
        passed: None,
        sections: vec![Section {
            title: format!("sigma(t) and h_max(t) by {noun}"),
            intro: format!(
                "The table: each {noun}'s mean with its 95 % t interval at step {step}; a {noun} differs when its \
                 interval and the reference's do not overlap (a reading of the picture, not a test). The figure's \
                 bands are 95 % percentile-bootstrap intervals of the mean (inside the quantity's support; none \
                 below 3 replicas)."
            ),
            table: Some(Table::new(
                &["observable", noun, "verdict", &format!("mean [95% CI] at step {step}"), "parameters"],
                rows,
            )),
            figures: vec![Figure { file: figure.into(), caption: format!("sigma(t) and h_max(t) by {noun}") }],
        }],
        files: vec![("JSON".into(), JSON_FILE.into())],
    };
    super::html::write(dir, &page, provenance)
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next().map_or_else(String::new, |f| f.to_uppercase().collect::<String>() + c.as_str())
}
