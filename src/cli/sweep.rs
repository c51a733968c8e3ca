//! `ripples sweep`: plan a sweep into tasks, run them here, merge results.

use super::InputError;
use super::progress::Progress;
use super::sweep_error as wrap;
use clap::{Args, Subcommand};
use ripples::report::provenance::{self, OtherBuilds};
use ripples::sweep::{self, Shard, Slurm};
use std::path::PathBuf;

#[derive(Args)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: SweepCommand,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Expand a sweep file into DIR: plan.yaml, manifest.tsv, commands.txt
    /// (for GNU parallel) and slurm.sh (a job array).
    Plan {
        /// The sweep file.
        sweep: PathBuf,
        /// The sweep folder.
        #[arg(long)]
        out: PathBuf,
        /// The `ripples` the commands call [default: this executable].
        #[arg(long, value_name = "PATH")]
        bin: Option<String>,
        /// Tasks per Slurm array element [default: 10] (above the sweep's
        /// task count: one element of all tasks).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        per_element: Option<u64>,
        /// Slurm array elements running at once (at most 10^6).
        #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
        max_running: u64,
        /// Replace a different plan in DIR.
        #[arg(long)]
        force: bool,
    },
    /// Run the planned tasks on this machine, skipping those whose results
    /// already verify (so an interrupted sweep resumes).
    Run {
        /// The sweep folder: planned by `ripples sweep plan`, or by
        /// `verify`/`reproduce --plan-only`.
        dir: PathBuf,
        /// Tasks at once, one thread each [default: all cores].
        #[arg(long)]
        jobs: Option<usize>,
        /// Only shard K of M (tasks whose index is K−1 modulo M), e.g. 1/2.
        #[arg(long, value_name = "K/M")]
        shard: Option<String>,
        /// Count results of another build (version or commit) as done
        /// instead of running their tasks again.
        #[arg(long)]
        accept_other_build: bool,
        /// No progress on stderr (a bar on a terminal, else a line per task).
        #[arg(long)]
        quiet: bool,
    },
    /// Verify every task's result and write merged.csv (one row per task)
    /// and summary.csv (per cell: means and 95% CIs).
    Merge {
        /// The sweep folder: planned by `ripples sweep plan`, or by
        /// `verify`/`reproduce --plan-only`.
        dir: PathBuf,
        /// Merge the results that exist even if some tasks are missing.
        #[arg(long)]
        partial: bool,
        /// Merge results written by another build (version or commit) of
        /// ripples; without it they are refused.
        #[arg(long)]
        accept_other_build: bool,
    },
    /// Report which tasks are done (their results verify, as merge checks
    /// them), failed (with the log that says so) or missing, and what merge
    /// would give. Exit code 0 when every task is done, 1 when some are
    /// missing or failed, 2 when DIR holds no usable plan.
    Status {
        /// The sweep folder: planned by `ripples sweep plan`, or by
        /// `verify`/`reproduce --plan-only`.
        dir: PathBuf,
        /// Count results written by another build (version or commit) of
        /// ripples as done, as `merge --accept-other-build` would merge them.
        #[arg(long)]
        accept_other_build: bool,
    },
}

pub fn sweep(a: SweepArgs) -> anyhow::Result<()> {
    match a.command {
        SweepCommand::Plan { sweep, out, bin, per_element, max_running, force } => {
            let plan = sweep::load(&sweep).map_err(wrap)?;
            let bin = match bin {
                Some(b) => b,
                None => this_executable()?,
            };
            let n = plan.tasks.len();
            let asked = per_element.map(|p| usize::try_from(p).unwrap_or(usize::MAX));
            if let Some(p) = asked.filter(|&p| p > n) {
                eprintln!("note: --per-element {p} is more than the {n} tasks: one array element runs them all");
            }
            let per_element = asked.unwrap_or(10);
            let slurm = Slurm { per_element, max_running: max_running as usize };
            let dir = sweep::write(&plan, &out, &bin, slurm, force).map_err(wrap)?;
            let cells = plan.tasks.last().map_or(0, |t| t.cell + 1);
            say!("planned {n} tasks ({cells} cells) of sweep {} in {}", plan.name, dir.display());
            super::print_hints(&dir)?;
            Ok(())
        }
        SweepCommand::Run { dir, jobs, shard, accept_other_build, quiet } => {
            let other = OtherBuilds::accept(accept_other_build);
            let plan = sweep::open(&dir).map_err(wrap)?;
            let jobs = super::run::workers(jobs, "--jobs")?;
            sweep::guard_memory(&plan, jobs).map_err(wrap)?;
            let shard = match shard {
                None => Shard { k: 1, m: 1 },
                Some(s) => parse_shard(&s)?,
            };
            // One runner per shard; the tasks are claimed one by one.
            let lock = sweep::lock_runner(&dir, shard).map_err(wrap)?;
            note_taken_over(&lock);
            let progress = Progress::new(shard.tasks(&plan).len() as u64, quiet);
            if plan.suite.is_some() {
                return run_suite(&plan, &dir, jobs, shard, other, &progress);
            }
            let r = sweep::run_local(&plan, &dir, jobs, shard, other, &|id, r, secs| {
                progress.item(id, &task_outcome(r), secs)
            });
            progress.finish();
            report_run(&r, jobs)
        }
        SweepCommand::Status { dir, accept_other_build } => status(&dir, OtherBuilds::accept(accept_other_build)),
        SweepCommand::Merge { dir, partial, accept_other_build } => {
            // One merge at a time (and no plan meanwhile); what a killed one
            // left goes.
            let _lock = sweep::lock_folder(&dir).map_err(wrap)?;
            let plan = sweep::open(&dir).map_err(wrap)?;
            let other = OtherBuilds::accept(accept_other_build);
            if plan.suite.is_some() {
                return merge_suite(&plan, &dir, other);
            }
            let m = sweep::merge(&plan, &dir, other);
            refuse_bad(&m.bad, &m.other_builds, &dir)?;
            for (id, why) in &m.accepted {
                eprintln!("note: {id}: {why} (accepted: --accept-other-build)");
            }
            if !m.missing.is_empty() {
                let shown: Vec<&str> = m.missing.iter().take(20).map(String::as_str).collect();
                let more =
                    if m.missing.len() > 20 { format!(" and {} more", m.missing.len() - 20) } else { String::new() };
                eprintln!("missing: {}{more}", shown.join(" "));
                if !partial {
                    anyhow::bail!(
                        "{} of {} tasks have no result; run them, or merge with --partial",
                        m.missing.len(),
                        plan.tasks.len()
                    );
                }
            }
            let dir = std::fs::canonicalize(&dir)?;
            let provenance = sweep::suite::merge_provenance(&m.accepted, rayon::current_num_threads()).to_yaml();
            let files = [
                ("merged.csv", m.tasks_csv.as_bytes()),
                ("summary.csv", m.summary_csv.as_bytes()),
                (provenance::FILE, provenance.as_bytes()),
            ];
            sweep::write_outputs(&dir, &files).map_err(wrap)?;
            say!(
                "merged {} of {} tasks into {}/merged.csv and summary.csv (with provenance.yaml)",
                plan.tasks.len() - m.missing.len(),
                plan.tasks.len(),
                dir.display()
            );
            Ok(())
        }
    }
}

/// Run a suite plan's tasks as processes of this executable, `jobs` at a
/// time, skipping tasks whose result is there and is theirs.
fn run_suite(
    plan: &sweep::Plan,
    dir: &std::path::Path,
    jobs: usize,
    shard: Shard,
    other: OtherBuilds,
    progress: &Progress,
) -> anyhow::Result<()> {
    use rayon::prelude::*;
    use sweep::Outcome;
    let bin = std::env::current_exe()?;
    let mine = shard.tasks(plan);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build()?;
    let results: Vec<(String, Result<Outcome, String>)> = pool.install(|| {
        mine.par_iter()
            .map(|t| {
                let start = std::time::Instant::now();
                // The task's process takes its lock (a figure folder's, a
                // rows file's); one that another process holds is left to it.
                let r = if let Some(who) = ripples::report::lock::Lock::held_by(&sweep::task_lock(plan, dir, t)) {
                    Ok(Outcome::Busy(who))
                } else if plan.done(dir, t, other) {
                    Ok(Outcome::Done)
                } else {
                    let out = std::process::Command::new(&bin)
                        .args(&t.args)
                        .arg(plan.result_path(dir, t))
                        .stdout(std::process::Stdio::null())
                        .output();
                    match out {
                        Ok(_) if plan.done(dir, t, other) => Ok(Outcome::Ran),
                        Ok(o) => {
                            let stderr = String::from_utf8_lossy(&o.stderr);
                            let end = match o.status.code() {
                                Some(c) => format!("{}{c}", sweep::status::log::EXIT),
                                None => format!("{}none (killed by a signal)", sweep::status::log::EXIT),
                            };
                            sweep::status::log::write(dir, t, &stderr, &end);
                            Err(format!("exit {:?}: {}", o.status.code(), stderr.trim()))
                        }
                        Err(e) => Err(e.to_string()),
                    }
                };
                progress.item(&t.id, &task_outcome(&r), start.elapsed().as_secs_f64());
                (t.id.clone(), r)
            })
            .collect()
    });
    progress.finish();
    report_run(&sweep::LocalRun::of(results), jobs)
}

/// A task's outcome in a progress line.
fn task_outcome(r: &Result<sweep::Outcome, String>) -> String {
    match r {
        Ok(sweep::Outcome::Ran) => "ran".into(),
        Ok(sweep::Outcome::Done) => "already done".into(),
        Ok(sweep::Outcome::Busy(who)) => format!("left to {who}, which runs it"),
        Err(why) => format!("FAILED: {}", why.lines().next().unwrap_or_default()),
    }
}

/// What a runner did, as `sweep run` prints it; failed tasks fail it
/// (exit code 1), tasks another process runs do not.
fn report_run(r: &sweep::LocalRun, jobs: usize) -> anyhow::Result<()> {
    say!(
        "ran {}, skipped {} (already done), {}failed {}, {jobs} at a time",
        r.ran,
        r.skipped,
        if r.busy.is_empty() {
            String::new()
        } else {
            format!("left {} to the processes running them, ", r.busy.len())
        },
        r.failed.len()
    );
    for (id, who) in &r.busy {
        eprintln!("  {id}: running in another process ({who})");
    }
    for (id, why) in &r.failed {
        eprintln!("  {id}: {why}");
    }
    if r.failed.is_empty() { Ok(()) } else { anyhow::bail!("{} tasks failed", r.failed.len()) }
}

/// A lock taken over from a process that ended without releasing it.
fn note_taken_over(lock: &ripples::report::lock::Lock) {
    if let Some(who) = &lock.taken_over {
        eprintln!("note: {} was left by {who}, which has ended; taken over", lock.path().display());
    }
}

/// This executable's path, which the commands name.
pub fn this_executable() -> anyhow::Result<String> {
    let exe = std::env::current_exe()?;
    match exe.to_str() {
        Some(s) => Ok(s.to_owned()),
        None => Err(InputError(format!(
            "this executable's path, {}, is not UTF-8 text, which the commands cannot name exactly; give --bin",
            exe.display()
        ))
        .into()),
    }
}

/// Refuse a merge with results that do not verify or, when they all do
/// but some are another build's, with those (exit code 2 for both: a
/// mismatch is refused, and the user decides whether to rerun or accept).
fn refuse_bad(
    bad: &[(String, String)],
    other_builds: &[(String, String)],
    dir: &std::path::Path,
) -> anyhow::Result<()> {
    for (id, why) in bad.iter().chain(other_builds) {
        eprintln!("  {id}: {why}");
    }
    if !bad.is_empty() {
        let more = match other_builds.len() {
            0 => String::new(),
            n => format!(", and {n} were written by another build"),
        };
        return Err(InputError(format!(
            "{} results do not match their tasks{more} (listed above); rerun them with ripples sweep run",
            bad.len()
        ))
        .into());
    }
    if !other_builds.is_empty() {
        return Err(InputError(format!(
            "{} results were written by another build (listed above); run their tasks again with this one \
             (ripples sweep run {}), or merge them as they are with --accept-other-build",
            other_builds.len(),
            sweep::shell_quote(&dir.display().to_string())
        ))
        .into());
    }
    Ok(())
}

/// Merge a suite plan: verify prints and writes the whole table (and
/// JUnit), reproduce gathers every figure into `figures/`.
fn merge_suite(plan: &sweep::Plan, dir: &std::path::Path, other: OtherBuilds) -> anyhow::Result<()> {
    let c = sweep::suite::collect(plan, dir, other);
    for (id, why) in &c.accepted {
        eprintln!("note: {id}: {why} (accepted: --accept-other-build)");
    }
    refuse_bad(&c.bad, &c.other_builds, dir)?;
    if !c.missing.is_empty() {
        anyhow::bail!("missing: {}; run them first (ripples sweep run)", c.missing.join(" "));
    }
    let dir = std::fs::canonicalize(dir)?;
    match plan.suite {
        Some(sweep::Suite::Verify) => {
            let rows = sweep::suite::rows(&c)?;
            super::verify::print_table(&rows)?;
            sweep::suite::write_verify(plan, &dir, &rows, &c.accepted).map_err(wrap)?;
            let failed = rows.iter().filter(|r| r.verdict.fails()).count();
            say!(
                "{} rows from {} tasks, {failed} failed or undetermined; wrote {}/verify.tsv, junit.xml and verify.json",
                rows.len(),
                c.records.len(),
                dir.display()
            );
            if failed == 0 { Ok(()) } else { Err(super::verify::Failed.into()) }
        }
        Some(sweep::Suite::Conform) => super::conform::merge_plan(plan, &dir, &c),
        _ => {
            let (figures, n) = sweep::suite::gather_figures(plan, &dir, &c).map_err(wrap)?;
            say!("gathered {n} files of {} figure groups into {}", c.records.len(), figures.display());
            Ok(())
        }
    }
}

fn parse_shard(s: &str) -> anyhow::Result<Shard> {
    let bad = || InputError(format!("--shard {s}: expected K/M with 1 ≤ K ≤ M, e.g. 1/2"));
    let (k, m) = s.split_once('/').ok_or_else(bad)?;
    let (k, m): (usize, usize) = (k.parse().map_err(|_| bad())?, m.parse().map_err(|_| bad())?);
    if k == 0 || m == 0 || k > m {
        return Err(bad().into());
    }
    Ok(Shard { k, m })
}

/// Not every task of the sweep is done (exit code 1).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Incomplete(String);

/// `ripples sweep status DIR`.
fn status(dir: &std::path::Path, other: OtherBuilds) -> anyhow::Result<()> {
    use sweep::status::State;
    let plan = sweep::open(dir).map_err(wrap)?;
    let dir = std::fs::canonicalize(dir)?;
    let states = sweep::status::status(&plan, &dir, other);
    let n = plan.tasks.len();
    let done = states.iter().filter(|s| **s == State::Done).count();
    let failed: Vec<(&sweep::Task, &State)> =
        plan.tasks.iter().zip(&states).filter(|(_, s)| matches!(s, State::Failed { .. })).collect();
    let missing: Vec<(&sweep::Task, &State)> =
        plan.tasks.iter().zip(&states).filter(|(_, s)| matches!(s, State::Missing { .. })).collect();
    let kind = match plan.suite {
        None => "sweep",
        Some(sweep::Suite::Verify) => "verify plan",
        Some(sweep::Suite::Reproduce) => "reproduce plan",
        Some(sweep::Suite::Conform) => "conformance plan",
    };
    say!(
        "{kind} {} in {}: {n} tasks: {done} done, {} failed, {} missing",
        plan.name,
        dir.display(),
        failed.len(),
        missing.len()
    );
    const SHOWN: usize = 20;
    for (t, s) in failed.iter().take(SHOWN) {
        if let State::Failed { why, log, result } = s {
            let mut place = Vec::new();
            if *result {
                place.push(format!("result: {}", plan.result_path(&dir, t).display()));
            }
            if let Some(l) = log {
                place.push(format!("log: {}", l.display()));
            }
            let place = if place.is_empty() { String::new() } else { format!(" ({})", place.join("; ")) };
            say!("  failed   {}: {why}{place}", t.id);
        }
    }
    if failed.len() > SHOWN {
        say!("  failed   … and {} more", failed.len() - SHOWN);
    }
    if !missing.is_empty() {
        let ids: Vec<&str> = missing.iter().take(SHOWN).map(|(t, _)| t.id.as_str()).collect();
        let more = if missing.len() > SHOWN { format!(" and {} more", missing.len() - SHOWN) } else { String::new() };
        say!("  missing  {}{more}", ids.join(" "));
        for (t, s) in missing.iter().take(SHOWN) {
            match s {
                State::Missing { running: Some(who), .. } => say!("  running  {}: {who}", t.id),
                State::Missing { started: Some(log), .. } => say!(
                    "  started  {}: its log has no exit status (running, or its runner was killed): {}",
                    t.id,
                    log.display()
                ),
                _ => {}
            }
        }
    }
    match sweep::check_outputs(&dir) {
        Ok(names) if names.is_empty() => {}
        Ok(names) => say!("merged:  {} match the folder's manifest", names.join(", ")),
        Err(e) => say!("merged:  {e} (a merge killed part-way, or a file changed since): merge again"),
    }
    let refused = states.iter().filter(|s| matches!(s, State::Failed { result: true, .. })).count();
    let absent = n - done - refused;
    let d = sweep::shell_quote(&dir.display().to_string());
    if refused > 0 {
        say!(
            "merge: would refuse: {refused} {} not match {}; rerun with ripples sweep run {d}",
            if refused == 1 { "result does" } else { "results do" },
            if refused == 1 { "its task" } else { "their tasks" }
        );
    } else if absent == 0 {
        match plan.suite {
            None => say!("merge: would write all {n} rows"),
            Some(_) => say!("merge: would merge all {n} tasks"),
        }
    } else {
        match plan.suite {
            None => say!(
                "merge: would write {done} of {n} rows with --partial; {absent} {} no result: run them with ripples sweep run {d}",
                if absent == 1 { "task has" } else { "tasks have" }
            ),
            Some(_) => say!(
                "merge: would refuse: {absent} {} no result (a suite merges only whole); run them with ripples sweep run {d}",
                if absent == 1 { "task has" } else { "tasks have" }
            ),
        }
    }
    let not_done = format!("{} of {n} tasks are not done", n - done);
    if refused > 0 {
        // A result that does not verify is a mismatch, not work still to do.
        Err(InputError(format!("{not_done}; {refused} of their results do not verify")).into())
    } else if done == n {
        Ok(())
    } else {
        Err(Incomplete(not_done).into())
    }
}
