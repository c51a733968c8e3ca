//! The local runner: a plan's tasks (or a shard of them) run here, a few
//! at a time, each verified as merge verifies it.

use super::plan::result_dir;
use super::{Error, Plan, Task, status};
use crate::report::provenance::OtherBuilds;
use crate::report::{self, RunOptions};
use std::path::Path;

/// Which tasks a runner takes: shard `k` of `m` takes the tasks whose index
/// is `k − 1` modulo `m`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub m: usize,
}

/// What `run_local` did.
#[derive(Debug, Default)]
pub struct LocalRun {
    pub ran: usize,
    pub skipped: usize,
    pub failed: Vec<(String, String)>,
}

/// Refuse (as bad input) a sweep whose largest task, `jobs` at a time,
/// would not fit in half the available memory. Checked once per cell.
pub fn guard_memory(plan: &Plan, jobs: usize) -> Result<(), Error> {
    if plan.suite.is_some() {
        return Ok(());
    }
    // A cell's tasks are contiguous (`Plan::check`): take each cell's first.
    let mut largest: Option<report::Memory> = None;
    for cell in plan.tasks.chunk_by(|a, b| a.cell == b.cell) {
        let need = report::memory(&plan.load_task(&cell[0])?, false);
        largest = largest.filter(|l| l.total() >= need.total()).or(Some(need));
    }
    largest.map_or(Ok(()), |need| {
        report::guard(need, jobs as u64, None, "lower --jobs or the scene's size").map(|_| ()).map_err(Into::into)
    })
}

/// Run the sweep's tasks on this machine, `jobs` at a time (one thread
/// each), skipping tasks whose result already verifies (a result of another
/// build only when `other` accepts it).
pub fn run_local(
    plan: &Plan,
    dir: &Path,
    jobs: usize,
    shard: Shard,
    other: OtherBuilds,
    progress: &(dyn Fn() + Sync),
) -> LocalRun {
    use rayon::prelude::*;
    let mine: Vec<&Task> =
        plan.tasks.iter().enumerate().filter(|(i, _)| i % shard.m == shard.k - 1).map(|(_, t)| t).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build().expect("thread pool");
    let outcomes: Vec<(String, Result<bool, String>)> = pool.install(|| {
        mine.par_iter()
            .map(|t| {
                let r = run_task(plan, dir, t, other);
                if let Err(why) = &r {
                    status::log::write(dir, t, why, status::log::FAILED);
                }
                progress();
                (t.id.clone(), r)
            })
            .collect()
    });
    let mut out = LocalRun::default();
    for (id, r) in outcomes {
        match r {
            Ok(true) => out.ran += 1,
            Ok(false) => out.skipped += 1,
            Err(e) => out.failed.push((id, e)),
        }
    }
    out
}

/// Run one task unless its result verifies; `Ok(true)` if it ran.
fn run_task(plan: &Plan, dir: &Path, t: &Task, other: OtherBuilds) -> Result<bool, String> {
    if plan.done(dir, t, other) {
        return Ok(false);
    }
    if plan.suite.is_some() {
        return Err("a suite task runs the ripples binary: use `ripples sweep run`".into());
    }
    let loaded = plan.load_task(t).map_err(|e| e.to_string())?;
    let stop = std::sync::atomic::AtomicBool::new(false);
    let out = result_dir(dir, t);
    report::execute(
        &loaded,
        RunOptions { out: &out, threads: 1, force: true, checkpoint_every: None, progress: &mut |_| {}, stop: &stop },
    )
    .map_err(|e| e.to_string())?;
    Ok(true)
}
