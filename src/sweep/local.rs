//! The local runner: a plan's tasks (or a shard of them) run here, a few
//! at a time, each verified as merge verifies it. A task is claimed by its
//! lock (`runs/<id>.lock`) before it is looked at, so a task that another
//! process runs (another shard, a Slurm array, GNU parallel) is left to it,
//! and one that has finished meanwhile is not run again.

use super::plan::result_dir;
use super::{Error, Plan, Task, status, task_lock};
use crate::report::lock::Lock;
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

impl Shard {
    /// This shard's tasks, in task order.
    pub fn tasks<'p>(&self, plan: &'p Plan) -> Vec<&'p Task> {
        plan.tasks.iter().enumerate().filter(|(i, _)| i % self.m == self.k - 1).map(|(_, t)| t).collect()
    }
}

/// What `run_local` did.
#[derive(Debug, Default)]
pub struct LocalRun {
    pub ran: usize,
    pub skipped: usize,
    /// `(task id, holder)` of tasks another process was running.
    pub busy: Vec<(String, String)>,
    pub failed: Vec<(String, String)>,
}

/// What became of one task.
pub enum Outcome {
    Ran,
    /// Its result verified already.
    Done,
    /// Another process holds it (named).
    Busy(String),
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

/// Told of each finished task: its id, its outcome, its seconds.
pub type TaskDone<'a> = dyn Fn(&str, &Result<Outcome, String>, f64) + Sync + 'a;

/// Run the sweep's tasks on this machine, `jobs` at a time (one thread
/// each), skipping tasks whose result already verifies (a result of another
/// build only when `other` accepts it) and tasks another process runs.
pub fn run_local(
    plan: &Plan,
    dir: &Path,
    jobs: usize,
    shard: Shard,
    other: OtherBuilds,
    progress: &TaskDone<'_>,
) -> LocalRun {
    use rayon::prelude::*;
    let mine = shard.tasks(plan);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build().expect("thread pool");
    let outcomes: Vec<(String, Result<Outcome, String>)> = pool.install(|| {
        mine.par_iter()
            .map(|t| {
                let start = std::time::Instant::now();
                let r = run_task(plan, dir, t, other);
                if let Err(why) = &r {
                    status::log::write(dir, t, why, status::log::FAILED);
                }
                progress(&t.id, &r, start.elapsed().as_secs_f64());
                (t.id.clone(), r)
            })
            .collect()
    });
    LocalRun::of(outcomes)
}

impl LocalRun {
    /// The tally of each task's outcome (or why it failed).
    pub fn of(outcomes: Vec<(String, Result<Outcome, String>)>) -> LocalRun {
        let mut out = LocalRun::default();
        for (id, r) in outcomes {
            match r {
                Ok(Outcome::Ran) => out.ran += 1,
                Ok(Outcome::Done) => out.skipped += 1,
                Ok(Outcome::Busy(who)) => out.busy.push((id, who)),
                Err(e) => out.failed.push((id, e)),
            }
        }
        out
    }
}

/// Claim a task: its lock, unless another process holds it.
pub fn claim(plan: &Plan, dir: &Path, t: &Task) -> Result<Result<Lock, String>, String> {
    match Lock::acquire(&task_lock(plan, dir, t), &plan.result_path(dir, t)) {
        Ok(l) => Ok(Ok(l)),
        Err(report::Error::Locked { holder, .. }) => Ok(Err(holder)),
        Err(e) => Err(report::error_chain(&e)),
    }
}

/// Run one task unless its result verifies or another process runs it.
fn run_task(plan: &Plan, dir: &Path, t: &Task, other: OtherBuilds) -> Result<Outcome, String> {
    if plan.suite.is_some() {
        return Err("a suite task runs the ripples binary: use `ripples sweep run`".into());
    }
    let lock = match claim(plan, dir, t)? {
        Ok(l) => l,
        Err(holder) => return Ok(Outcome::Busy(holder)),
    };
    if plan.done(dir, t, other) {
        return Ok(Outcome::Done);
    }
    let loaded = plan.load_task(t).map_err(|e| e.to_string())?;
    let stop = std::sync::atomic::AtomicBool::new(false);
    let out = result_dir(dir, t);
    report::execute(
        &loaded,
        RunOptions {
            out: &out,
            threads: 1,
            force: true,
            checkpoint_every: None,
            progress: &mut |_| {},
            stop: &stop,
            lock: Some(lock),
        },
    )
    .map_err(|e| report::error_chain(&e))?;
    Ok(Outcome::Ran)
}
