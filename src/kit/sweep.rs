//! A check as a sweep, for replica counts too large for one machine: one
//! task per case and batch of replicas, each a `ripples conform exec` that
//! runs the outside program and keeps its files — validated through the
//! protocol — in the task's folder (complete or not at all, with its
//! manifest); `ripples sweep run`, GNU parallel or a Slurm array run the
//! tasks, and `ripples sweep merge` judges every file as one check would.

use super::check::Options;
use super::exec::{self, Template};
use super::{Error, KitCase, folder, protocol};
use crate::sweep::{Plan, SuiteRecord, Task};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// `A-B`: the seeds `A` to `B`.
pub fn parse_seeds(s: &str) -> Option<Vec<u64>> {
    let (a, b) = s.split_once('-')?;
    let (a, b): (u64, u64) = (a.parse().ok()?, b.parse().ok()?);
    (a <= b && b - a < 1_000_000).then(|| (a..=b).collect())
}

/// Where a task's arguments name the kit folder (`conform exec KIT …`).
const KIT_ARG: usize = 2;

/// The tasks of a check of `cases` by `command`: `(label, arguments)`, one
/// per case and batch of at most [`exec::BATCH`] replicas.
pub fn tasks(kit: &Path, cases: &[KitCase], opt: &Options, command: &str, timeout: u64) -> Vec<(String, Vec<String>)> {
    let kit = kit.display().to_string();
    let mut out = Vec::new();
    for c in cases {
        for chunk in super::check::seeds(c, opt).chunks(exec::BATCH) {
            let seeds = format!("{}-{}", chunk[0], chunk[chunk.len() - 1]);
            let args = [
                "conform",
                "exec",
                &kit, // KIT_ARG
                "--case",
                c.name(),
                "--seeds",
                &seeds,
                "--exec",
                command,
                "--timeout",
                &timeout.to_string(),
                "--out",
            ];
            out.push((c.name().to_owned(), args.iter().map(|s| s.to_string()).collect()));
        }
    }
    out
}

/// The file of a task folder that says why the outside program failed.
pub const FAILURE_FILE: &str = "failure.txt";

/// One task: run `template` for `seeds` of `case` into the folder `out`,
/// validate every file, and keep them with the task's `record` (complete or
/// not at all). A failed run or a file that breaks the protocol is a
/// result too — the outside program's failure — and is kept as
/// [`FAILURE_FILE`], naming the replica and the line, so the merge fails
/// that case and still judges the others. Returns the folder and the
/// failure, if any.
#[allow(clippy::too_many_arguments)]
pub fn exec_task(
    kit: &Path,
    all: &[KitCase],
    case: &KitCase,
    seeds: &[u64],
    template: &Template,
    timeout: Duration,
    out: &Path,
    record: &SuiteRecord,
) -> Result<(PathBuf, Option<String>), Error> {
    folder::verify_case(kit, all, case)?;
    let kit = std::fs::canonicalize(kit).map_err(super::io(kit))?;
    let mut dir = crate::report::OutDir::create(out, true, None)?;
    let part = dir.path().to_path_buf();
    let failure = run_batch(&kit, case, seeds, template, timeout, &part).err();
    if let Some(why) = &failure {
        crate::report::write_atomic(&part.join(FAILURE_FILE), format!("{why}\n").as_bytes())?;
    }
    let text = serde_yaml::to_string(record).map_err(|e| Error::Cases(e.to_string()))?;
    crate::report::write_atomic(&part.join(crate::sweep::SUITE_RECORD), text.as_bytes())?;
    crate::report::provenance::write(&part, &crate::report::provenance::Provenance::capture(1))?;
    Ok((dir.commit()?, failure))
}

/// Run the program for `seeds` into `part` and check every file it wrote.
fn run_batch(
    kit: &Path,
    case: &KitCase,
    seeds: &[u64],
    template: &Template,
    timeout: Duration,
    part: &Path,
) -> Result<(), String> {
    let steps = case.case.record_steps();
    for inv in exec::plan(template, 0, &folder::case_dir(kit, case.name()), seeds, part, 1) {
        exec::run(&inv, timeout).map_err(|why| format!("seeds {:?}: the program failed: {why}", inv.seeds))?;
        // The logs were for diagnosis; the result is the files.
        let _ = std::fs::remove_file(&inv.log);
    }
    for &seed in seeds {
        protocol::read(&part.join(format!("{seed}.csv")), &steps, &case.initial)
            .map_err(|b| format!("{seed}.csv: {b}"))?;
    }
    Ok(())
}

/// What a merge of a conformance plan judges: the cases, the options they
/// were run with, and the kit folder, from the plan's tasks.
pub struct Merged {
    pub kit: PathBuf,
    pub cases: Vec<KitCase>,
    pub options: Options,
    /// `(case, seed)` → the task folder holding its file.
    pub located: std::collections::HashMap<(String, u64), PathBuf>,
}

/// Each replica's file from its task's folder, read through the folder's
/// manifest: a file changed after its task wrote it is refused, not judged.
impl super::check::Replicas for Merged {
    fn read(&self, c: &KitCase, seed: u64, steps: &[u64]) -> Result<Vec<crate::lattice::State>, String> {
        let dir =
            self.located.get(&(c.name().to_owned(), seed)).ok_or_else(|| "no task of the plan holds it".to_owned())?;
        let name = format!("{seed}.csv");
        let manifest = crate::report::manifest::Manifest::read(dir).map_err(|e| e.to_string())?;
        if manifest.contains(FAILURE_FILE) {
            let why = manifest.read_file(dir, FAILURE_FILE).map_err(|e| e.to_string())?;
            return Err(format!("its task's run failed: {}", String::from_utf8_lossy(&why).trim_end()));
        }
        let bytes = manifest.read_file(dir, &name).map_err(|e| e.to_string())?;
        let text = String::from_utf8(bytes).map_err(|_| format!("{}: not UTF-8", dir.join(&name).display()))?;
        protocol::parse(&text, steps, &c.initial).map_err(|b| format!("{}: {b}", dir.join(&name).display()))
    }
}

/// Read a conformance plan's tasks back into a check.
pub fn merged(plan: &Plan, dir: &Path, all: &[KitCase], threads: usize) -> Result<Merged, Error> {
    let arg = |t: &Task, flag: &str| -> Result<String, Error> {
        let i = t.args.iter().position(|a| a == flag).filter(|i| i + 1 < t.args.len());
        i.map(|i| t.args[i + 1].clone()).ok_or_else(|| Error::Input(format!("task {}: no {flag}", t.id)))
    };
    let mut kit = None;
    let mut cases: Vec<KitCase> = Vec::new();
    let mut located = std::collections::HashMap::new();
    let (mut statistical, mut seed_base) = (None, u64::MAX);
    for t in &plan.tasks {
        let k = PathBuf::from(t.args.get(KIT_ARG).cloned().unwrap_or_default());
        if kit.get_or_insert_with(|| k.clone()) != &k {
            return Err(Error::Input(format!("task {} names another kit folder, {}", t.id, k.display())));
        }
        let name = arg(t, "--case")?;
        let c = all
            .iter()
            .find(|c| c.name() == name)
            .ok_or_else(|| Error::Input(format!("task {}: no case {name}", t.id)))?;
        let seeds =
            parse_seeds(&arg(t, "--seeds")?).ok_or_else(|| Error::Input(format!("task {}: bad --seeds", t.id)))?;
        seed_base = seed_base.min(seeds[0]);
        if !cases.iter().any(|x| x.name() == name) {
            cases.push(c.clone());
        }
        for s in seeds {
            located.insert((name.clone(), s), plan.result_path(dir, t));
        }
    }
    for c in &cases {
        let n = located.keys().filter(|(name, _)| name == c.name()).count();
        if c.case.tier == crate::conformance::Tier::Statistical && statistical.replace(n).is_some_and(|m| m != n) {
            return Err(Error::Input("the statistical cases of the plan have different replica counts".into()));
        }
    }
    let options = Options { statistical: statistical.unwrap_or(super::STATISTICAL_REPLICAS), seed_base, threads };
    Ok(Merged { kit: kit.unwrap_or_default(), cases, options, located })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_ranges_read_back() {
        assert_eq!(parse_seeds("3-5"), Some(vec![3, 4, 5]));
        assert_eq!(parse_seeds("7-7"), Some(vec![7]));
        assert_eq!(parse_seeds("5-3"), None);
        assert_eq!(parse_seeds("x-3"), None);
        assert_eq!(parse_seeds("1-99999999"), None, "a range is at most 10^6 seeds");
    }
}
