//! Merging a suite plan (`verify --plan-only`, `reproduce --plan-only`):
//! each task's record checked against its task and its build, then the
//! verify rows written as one table or the figure groups gathered into
//! one folder that appears complete or not at all.

use super::{Error, Plan, Problem, RowRecord, SUITE_RECORD, SuiteRecord, Task, suite_other_build, suite_record};
use crate::report::provenance::{self, OtherBuilds, Provenance};
use crate::report::{OutDir, verdicts, write_atomic};
use crate::verify::{self, Row};
use std::path::{Path, PathBuf};

/// What the tasks of a suite plan left.
#[derive(Default)]
pub struct Collected<'p> {
    pub records: Vec<(&'p Task, SuiteRecord)>,
    pub missing: Vec<String>,
    /// `(task id, why)` of results that do not match their task.
    pub bad: Vec<(String, String)>,
    /// `(task id, why)` of another build's results, refused.
    pub other_builds: Vec<(String, String)>,
    /// `(task id, why)` of another build's results, accepted.
    pub accepted: Vec<(String, String)>,
}

/// Whether `result` is the result of a task of the plan two folders up
/// (`DIR/runs/ID…`), run with `args`, and is done as `merge` checks it
/// (this build's): what a suite task given `--skip-if-done` asks before
/// working, so that a Slurm array and a local runner never run one task
/// twice. `false` for anything else.
pub fn task_done(result: &Path, args: &[String]) -> bool {
    let (Some(runs), Some(stem)) = (result.parent(), result.file_stem().and_then(|s| s.to_str())) else {
        return false;
    };
    let Some(dir) = runs.parent().filter(|_| runs.file_name().is_some_and(|n| n == "runs")) else { return false };
    let Ok(plan) = super::open(dir) else { return false };
    plan.tasks.iter().find(|t| t.id == stem && t.args == args).is_some_and(|t| plan.done(dir, t, OtherBuilds::Refuse))
}

pub fn collect<'p>(plan: &'p Plan, dir: &Path, other: OtherBuilds) -> Collected<'p> {
    let mut c = Collected::default();
    for t in &plan.tasks {
        match suite_record(plan, dir, t, other) {
            Ok(r) => {
                if let Some(why) = suite_other_build(plan, dir, t, &r) {
                    c.accepted.push((t.id.clone(), why));
                }
                c.records.push((t, r))
            }
            Err(Problem::Missing) => c.missing.push(t.id.clone()),
            Err(Problem::Bad(why)) => c.bad.push((t.id.clone(), why)),
            Err(Problem::OtherBuild(why)) => c.other_builds.push((t.id.clone(), why)),
        }
    }
    c
}

/// The provenance of a merge's output, naming the results of other builds
/// it accepted.
pub fn merge_provenance(accepted: &[(String, String)], threads: usize) -> Provenance {
    let mut p = Provenance::capture(threads);
    p.accepted_other_builds = accepted.iter().map(|(id, why)| format!("{id}: {why}")).collect();
    p
}

/// A record's row names a law or verdict this build does not know.
#[derive(Debug, thiserror::Error)]
#[error("a task's row names an unknown {what} {value:?}")]
pub struct UnknownRow {
    pub what: &'static str,
    pub value: String,
}

impl RowRecord {
    /// The row as `verify` made it.
    pub fn to_row(&self) -> Result<Row, UnknownRow> {
        let law = verify::LAWS
            .iter()
            .map(|l| l.0)
            .find(|n| *n == self.law)
            .ok_or_else(|| UnknownRow { what: "law", value: self.law.clone() })?;
        let verdict = verify::Verdict::parse(&self.verdict)
            .ok_or_else(|| UnknownRow { what: "verdict", value: self.verdict.clone() })?;
        let variant = verify::Variant::from_name(&self.variant)
            .ok_or_else(|| UnknownRow { what: "variant", value: self.variant.clone() })?;
        Ok(Row {
            law,
            regime: self.regime.clone(),
            measured: self.measured.clone(),
            expected: self.expected.clone(),
            verdict,
            reason: self.reason.clone(),
            params: self.params.clone(),
            checks: self.checks.clone(),
            seeds: self.seeds.clone(),
            seconds: self.seconds,
            // A task's record keeps the verdict's numbers, not its figure's data.
            data: Vec::new(),
            variant: variant.name(),
        })
    }
}

/// The rows of a verify plan's records, in task order.
pub fn rows(c: &Collected) -> Result<Vec<Row>, UnknownRow> {
    c.records.iter().flat_map(|(_, r)| r.rows.iter()).map(RowRecord::to_row).collect()
}

/// `verify.tsv`, `junit.xml`, `verify.json` and the provenance in `dir`
/// (together, listed in its manifest), the bytes `verify` writes for the
/// same rows. The suite's time is the
/// sum of its rows' (the tasks ran elsewhere).
pub fn write_verify(plan: &Plan, dir: &Path, rows: &[Row], accepted: &[(String, String)]) -> Result<(), Error> {
    let secs: f64 = rows.iter().map(|r| r.seconds).sum();
    let provenance = merge_provenance(accepted, 1);
    let mode = if plan.name.ends_with("full") { "full" } else { "quick" };
    let doc = verdicts::json(rows, mode, secs, &provenance);
    let json = serde_json::to_string_pretty(&doc).expect("a JSON value serialises");
    let (tsv, junit, yaml) = (verdicts::tsv(rows), verdicts::junit(rows, secs, &provenance), provenance.to_yaml());
    super::write_outputs(
        dir,
        &[
            ("verify.tsv", tsv.as_bytes()),
            ("junit.xml", junit.as_bytes()),
            ("verify.json", json.as_bytes()),
            (provenance::FILE, yaml.as_bytes()),
        ],
    )
}

/// Every figure group's files in `dir/figures` (replacing an earlier
/// merge's), with the merge's provenance; the number of files copied.
pub fn gather_figures(plan: &Plan, dir: &Path, c: &Collected) -> Result<(PathBuf, usize), Error> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| Error::Report(crate::report::Error::Io { path, source })
    };
    let mut out = OutDir::create(&dir.join("figures"), true, None)?;
    let mut n = 0;
    for (t, _) in &c.records {
        let from = plan.result_path(dir, t);
        for e in std::fs::read_dir(&from).map_err(io(&from))? {
            let e = e.map_err(io(&from))?;
            let name = e.file_name();
            // Each group's provenance is its own; the folder gets the merge's.
            if name != SUITE_RECORD && name != provenance::FILE {
                std::fs::copy(e.path(), out.path().join(&name)).map_err(io(&e.path()))?;
                n += 1;
            }
        }
    }
    write_atomic(&out.path().join(provenance::FILE), merge_provenance(&c.accepted, 1).to_yaml().as_bytes())?;
    Ok((out.commit()?, n))
}
