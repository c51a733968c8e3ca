//! Gathering task results into one table, in task order: the bytes depend
//! only on the results, not on the runner or the order tasks finished.

use super::plan::result_dir;
use super::{Plan, Task};
use crate::report::manifest::{self, Manifest, Mismatch, Scope};
use crate::report::provenance::{self, OtherBuilds};
use crate::report::{DIGEST_FILE, Digests, observables_hash, parse_final};
use crate::scene::{self, Source};
use crate::stats;
use std::fmt::Write as _;
use std::path::Path;

/// Why a task's result cannot be used.
#[derive(Debug, PartialEq)]
pub enum Problem {
    /// No complete run folder.
    Missing,
    /// A folder that is not this task's result, or whose data does not
    /// match its digest.
    Bad(String),
    /// A result of another build (or of one that recorded none), refused
    /// unless other builds are accepted: it names the folder and both builds.
    OtherBuild(String),
}

/// A verified result: the digest and the kept values (None: undetermined).
#[derive(Debug, PartialEq)]
pub struct TaskResult {
    pub digest: String,
    pub values: Vec<Option<f64>>,
    /// Why the result is another build's, when other builds were accepted.
    pub other_build: Option<String>,
}

/// Why a result whose provenance record reads `record` (from its folder
/// `out`) is not this build's, if it is not: it names another version or
/// commit, or there is none that reads (a result of a ripples before
/// provenance records).
fn other_build_of(out: &Path, record: Result<provenance::Provenance, String>) -> Option<String> {
    match record {
        Ok(p) => p.other_build().map(|why| format!("{}: {why}", out.display())),
        Err(e) => Some(format!("{}: its build is unknown ({e}), this is {}", out.display(), provenance::this_build())),
    }
}

/// Why the result folder `out` is not this build's, if it is not.
pub fn other_build(out: &Path) -> Option<String> {
    other_build_of(out, provenance::read(out))
}

/// Refuse a result of another build unless `other` accepts it; the reason
/// of an accepted one is returned.
fn check_build(why: Option<String>, other: OtherBuilds) -> Result<Option<String>, Problem> {
    match (why, other) {
        (Some(why), OtherBuilds::Refuse) => Err(Problem::OtherBuild(why)),
        (why, _) => Ok(why),
    }
}

/// The files of a run folder that merge reads (and its provenance).
const READ: [&str; 4] = ["scene.yaml", DIGEST_FILE, "final.csv", "observables.csv"];

/// A run folder's files as merge reads them: verified against its manifest,
/// or, for a result of another build written before results carried one
/// (accepted only with `--accept-other-build`), as they are.
enum Files {
    Verified(manifest::Verified),
    Unverified(std::path::PathBuf),
}

impl Files {
    fn read(&mut self, name: &str) -> Result<Vec<u8>, String> {
        match self {
            Files::Verified(v) => v.take(name).ok_or_else(|| format!("{name}: not in the result's manifest")),
            Files::Unverified(out) => std::fs::read(out.join(name)).map_err(|e| format!("{name}: {e}")),
        }
    }
}

/// Open a task's result folder to `read` those files: every file must
/// match its manifest (and no other file be there).
fn open_result(out: &Path, read: &[&str], other: OtherBuilds) -> Result<(Files, Option<String>), Problem> {
    let bad = |m: String| Problem::Bad(m);
    let read: Vec<&str> = read.iter().copied().chain([provenance::FILE]).collect();
    let mut files = match Manifest::read(out) {
        Ok(m) if m.scope == Scope::Folder => Files::Verified(m.verify(out, &read).map_err(|e| bad(e.to_string()))?),
        Ok(_) => {
            return Err(bad(format!("{}: it does not cover the whole folder", out.join(manifest::FILE).display())));
        }
        Err(Mismatch::NoManifest { .. }) => {
            // A folder without a manifest is no result of this build: only
            // another build's, accepted as such, is read without one.
            let why = other_build(out);
            return match (why, other) {
                (Some(why), OtherBuilds::Accept) => {
                    let why = format!("{why} (it has no {}: written before results carried one)", manifest::FILE);
                    Ok((Files::Unverified(out.to_path_buf()), Some(why)))
                }
                (Some(why), OtherBuilds::Refuse) => Err(Problem::OtherBuild(why)),
                (None, _) => {
                    Err(bad(format!("{}: it is not a complete result", Mismatch::NoManifest { dir: out.into() })))
                }
            };
        }
        Err(e) => return Err(bad(e.to_string())),
    };
    let record = files.read(provenance::FILE).and_then(|b| provenance::parse(&b, &out.join(provenance::FILE)));
    let why = check_build(other_build_of(out, record), other)?;
    Ok((files, why))
}

/// Verify the result of `t` and read its kept values.
pub fn check(plan: &Plan, dir: &Path, t: &Task, other: OtherBuilds) -> Result<TaskResult, Problem> {
    let out = result_dir(dir, t);
    let scene_file = out.join("scene.yaml");
    if !out.join(manifest::FILE).is_file() && !scene_file.is_file() {
        return Err(Problem::Missing);
    }
    // Results of another build may differ in value: never mixed unless
    // asked. Checked before the scene is read: another build may read its
    // scene differently.
    let (mut files, other_build) = open_result(&out, &READ, other)?;
    let bad = |m: String| Problem::Bad(m);
    let recorded = files.read("scene.yaml").map_err(bad).and_then(|b| {
        Source::from_bytes(&scene_file, b).and_then(|s| scene::load(&s, &[])).map_err(|e| bad(e.to_string()))
    })?;
    let version = recorded.scene.ripples_version.as_deref().unwrap_or("unknown");
    if version != crate::VERSION && other == OtherBuilds::Refuse {
        return Err(Problem::OtherBuild(format!(
            "{}: its scene.yaml was written by ripples {version}, this is {}",
            out.display(),
            provenance::this_build()
        )));
    }
    let expected = plan.load_task(t).map_err(|e| bad(format!("the task's scene no longer loads: {e}")))?;
    if recorded.run != expected.run || recorded.output != expected.output {
        return Err(bad("scene.yaml is not the task's scene (another seed, override or scene file)".into()));
    }
    // The label merged.csv gives it (the plan checks its other labels
    // against its overrides).
    if recorded.scene.seed != t.seed {
        return Err(bad(format!(
            "plan.yaml labels it seed {}, its scene.yaml runs seed {}",
            t.seed, recorded.scene.seed
        )));
    }
    let text =
        String::from_utf8(files.read(DIGEST_FILE).map_err(bad)?).map_err(|e| bad(format!("{DIGEST_FILE}: {e}")))?;
    let recorded_digests = Digests::parse(&text)
        .ok_or_else(|| bad(format!("{DIGEST_FILE}: not a state digest and an observables hash")))?;
    let digest = recorded_digests.state;
    let state =
        parse_final(&out.join("final.csv"), files.read("final.csv").map_err(bad)?, expected.run.steps).map_err(bad)?;
    if state.sites() != expected.run.kernel.sites {
        return Err(bad(format!("final.csv has {} sites, the scene {}", state.sites(), expected.run.kernel.sites)));
    }
    let actual = crate::lattice::digest_hex(state.digest());
    if digest != actual {
        return Err(bad(format!("{DIGEST_FILE} says {digest} but final.csv hashes to {actual}")));
    }
    let obs = files.read("observables.csv").map_err(bad)?;
    if observables_hash(&obs) != recorded_digests.observables {
        return Err(bad(format!("observables.csv does not match the hash in {DIGEST_FILE}")));
    }
    let values = kept(plan, &String::from_utf8_lossy(&obs), expected.run.steps).map_err(bad)?;
    Ok(TaskResult { digest, values, other_build })
}

/// Each kept quantity averaged over the observations at `from_step` or
/// later (the last observation only without `from_step`).
fn kept(plan: &Plan, text: &str, steps: u64) -> Result<Vec<Option<f64>>, String> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let last = rows.last().ok_or("observables.csv has no rows")?;
    if rows.iter().any(|r| r.len() != header.len()) || last.first().and_then(|s| s.parse::<u64>().ok()) != Some(steps) {
        return Err(format!("observables.csv is not a complete record of {steps} steps"));
    }
    let step_of = |r: &[&str]| r.first().and_then(|s| s.parse::<u64>().ok());
    let chosen: Vec<&Vec<&str>> = match plan.from_step {
        Some(from) => rows.iter().filter(|r| step_of(r).is_some_and(|s| s >= from)).collect(),
        None => vec![last],
    };
    plan.quantities
        .iter()
        .map(|q| {
            let c = header.iter().position(|h| h == q).ok_or_else(|| format!("observables.csv has no column {q}"))?;
            let xs: Vec<f64> = chosen.iter().filter_map(|r| r.get(c).and_then(|v| v.parse::<f64>().ok())).collect();
            Ok(stats::mean(&xs).ok())
        })
        .collect()
}

/// The merged tables and what kept the merge from being complete.
#[derive(Debug, Default)]
pub struct Merged {
    /// One row per task: `task,cell,<axes>,seed,digest,<quantities>`.
    pub tasks_csv: String,
    /// One row per cell: `cell,<axes>,tasks,<q>_n,<q>_mean,<q>_lo,<q>_hi…`
    /// (over the cell's tasks that determined `q`, 95 % t intervals, under
    /// the rule of [`stats::summarize`]).
    pub summary_csv: String,
    pub missing: Vec<String>,
    pub bad: Vec<(String, String)>,
    /// Results of other builds, refused.
    pub other_builds: Vec<(String, String)>,
    /// Results of other builds, accepted (and merged).
    pub accepted: Vec<(String, String)>,
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_owned() }
}

fn num(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v}"))
}

pub fn merge(plan: &Plan, dir: &Path, other: OtherBuilds) -> Merged {
    use rayon::prelude::*;
    // Verification is independent per task; the tables are built in task order.
    let results: Vec<Result<TaskResult, Problem>> = plan.tasks.par_iter().map(|t| check(plan, dir, t, other)).collect();
    let mut m = Merged::default();
    let axes: Vec<String> = plan.axes.iter().map(|a| csv_field(a)).collect();
    let qs = &plan.quantities;
    m.tasks_csv =
        format!("task,cell,{}seed,digest,{}\n", axes.iter().map(|a| format!("{a},")).collect::<String>(), qs.join(","));
    let cells = plan.tasks.last().map_or(0, |t| t.cell + 1);
    let mut per_cell: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); qs.len()]; cells];
    let mut count = vec![0usize; cells];
    for (t, r) in plan.tasks.iter().zip(results) {
        match r {
            Ok(r) => {
                if let Some(why) = &r.other_build {
                    m.accepted.push((t.id.clone(), why.clone()));
                }
                let vals: Vec<String> = t.values.iter().map(|v| csv_field(v)).collect();
                let _ = writeln!(
                    m.tasks_csv,
                    "{},{},{}{},{},{}",
                    t.id,
                    t.cell,
                    vals.iter().map(|v| format!("{v},")).collect::<String>(),
                    t.seed,
                    r.digest,
                    r.values.iter().map(|v| num(*v)).collect::<Vec<_>>().join(",")
                );
                count[t.cell] += 1;
                for (q, v) in r.values.iter().enumerate() {
                    if let Some(v) = v {
                        per_cell[t.cell][q].push(*v);
                    }
                }
            }
            Err(Problem::Missing) => m.missing.push(t.id.clone()),
            Err(Problem::Bad(why)) => m.bad.push((t.id.clone(), why)),
            Err(Problem::OtherBuild(why)) => m.other_builds.push((t.id.clone(), why)),
        }
    }
    let q_cols: String = qs.iter().map(|q| format!(",{q}_n,{q}_mean,{q}_lo,{q}_hi")).collect();
    m.summary_csv = format!("cell,{}tasks{q_cols}\n", axes.iter().map(|a| format!("{a},")).collect::<String>());
    let mut seen = vec![false; cells];
    for t in &plan.tasks {
        if std::mem::replace(&mut seen[t.cell], true) {
            continue;
        }
        let vals: String = t.values.iter().map(|v| format!("{},", csv_field(v))).collect();
        let mut row = format!("{},{vals}{}", t.cell, count[t.cell]);
        for xs in &per_cell[t.cell] {
            // The rule of `stats::summarize` (docs/json.md).
            let s = stats::summarize(xs, 0.95);
            let _ = write!(row, ",{},{},{},{}", s.n, num(s.mean), num(s.lo), num(s.hi));
        }
        m.summary_csv.push_str(&row);
        m.summary_csv.push('\n');
    }
    m
}

/// Why a suite task's accepted result `r` is another build's, if it is.
pub fn suite_other_build(plan: &Plan, dir: &Path, t: &Task, r: &super::SuiteRecord) -> Option<String> {
    let path = plan.result_path(dir, t);
    match plan.suite {
        Some(s) if s.folder_results() => other_build(&path),
        _ => match &r.provenance {
            Some(p) => p.other_build().map(|why| format!("{}: {why}", path.display())),
            None => Some(format!("{}: its build is unknown (no provenance)", path.display())),
        },
    }
}

/// The record of a suite task's result, checked against the task (and a
/// figure folder's build against this one, unless `other` accepts others):
/// a figure folder's files must match its manifest, a verify task's rows
/// their seal.
pub fn suite_record(plan: &Plan, dir: &Path, t: &Task, other: OtherBuilds) -> Result<super::SuiteRecord, Problem> {
    let result = plan.result_path(dir, t);
    let path = match plan.suite {
        Some(super::Suite::Verify) => result.clone(),
        _ => result.join(super::SUITE_RECORD),
    };
    let bad = |m: String| Problem::Bad(m);
    let mut unsealed = None;
    let text = if plan.suite.is_some_and(super::Suite::folder_results) {
        if !result.join(manifest::FILE).is_file() && !path.is_file() {
            return Err(Problem::Missing);
        }
        let (mut files, _) = open_result(&result, &[super::SUITE_RECORD], other)?;
        String::from_utf8(files.read(super::SUITE_RECORD).map_err(bad)?)
            .map_err(|e| bad(format!("{}: {e}", path.display())))?
    } else {
        let Ok(text) = std::fs::read_to_string(&path) else { return Err(Problem::Missing) };
        match manifest::unseal(&text, &path) {
            Ok(body) => body.to_owned(),
            // Rows written before rows carried their hash are another build's.
            Err(e) if !manifest::sealed(&text) && other == OtherBuilds::Accept => {
                unsealed = Some(e);
                text
            }
            Err(e) => return Err(bad(e.to_string())),
        }
    };
    let r: super::SuiteRecord = serde_yaml::from_str(&text).map_err(|e| bad(format!("{}: {e}", path.display())))?;
    if r.args != t.args {
        return Err(bad(format!("{} was written by `ripples {}`, not by this task", path.display(), r.args.join(" "))));
    }
    if !plan.suite.is_some_and(super::Suite::folder_results) {
        // A verify task's rows carry the provenance of the build that wrote them.
        let why = match &r.provenance {
            Some(p) => p.other_build(),
            None => Some(format!("its build is unknown (no provenance), this is {}", provenance::this_build())),
        };
        match (why, other, unsealed) {
            (Some(why), OtherBuilds::Refuse, _) => {
                return Err(Problem::OtherBuild(format!("{}: {why}", path.display())));
            }
            (None, _, Some(e)) => return Err(bad(e.to_string())),
            _ => {}
        }
    }
    if r.version != crate::VERSION && other == OtherBuilds::Refuse {
        return Err(Problem::OtherBuild(format!(
            "{}: written by ripples {}, this is {}",
            path.display(),
            r.version,
            provenance::this_build()
        )));
    }
    Ok(r)
}

impl Plan {
    /// Whether a task's result is there and is this task's (and this
    /// build's, unless `other` accepts results of other builds): the checks
    /// of `merge`.
    pub fn verify(&self, dir: &Path, t: &Task, other: OtherBuilds) -> Result<(), Problem> {
        match self.suite {
            None => check(self, dir, t, other).map(|_| ()),
            Some(_) => suite_record(self, dir, t, other).map(|_| ()),
        }
    }

    pub fn done(&self, dir: &Path, t: &Task, other: OtherBuilds) -> bool {
        self.verify(dir, t, other).is_ok()
    }
}
