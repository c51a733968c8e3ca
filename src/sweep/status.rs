//! Where a sweep stands: each task done (its result verifies, by the checks
//! `merge` makes), failed (a result that does not verify, or a log of an
//! attempt that failed) or missing (no result and no failed attempt).
//!
//! The runners leave the evidence of failed attempts: `slurm.sh` writes each
//! task's output to `logs/<id>.log` and ends it with the task's exit status;
//! `sweep run` writes that log for a task that failed; GNU parallel's
//! `--joblog logs/parallel.log` (as `sweep plan` suggests) records each
//! command's exit value.

use super::{OtherBuilds, Plan, Problem, Task};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Task logs: `logs/<id>.log`, whose last line is the task's end.
pub mod log {
    use super::super::Task;
    use std::path::{Path, PathBuf};

    /// The end of a task run as a process (`slurm.sh`, the suite runner of
    /// `sweep run`): `== exit status N`.
    pub const EXIT: &str = "== exit status ";
    /// The end of a scene task that failed inside `sweep run` (the lines
    /// before say why).
    pub const FAILED: &str = "== failed in ripples sweep run";

    pub fn path(dir: &Path, t: &Task) -> PathBuf {
        dir.join("logs").join(format!("{}.log", t.id))
    }

    /// Write a task's log: `body`, then its end line. Best effort: a log
    /// that cannot be written does not change the task's outcome.
    pub fn write(dir: &Path, t: &Task, body: &str, end: &str) {
        let p = path(dir, t);
        let mut text = body.trim_end().to_owned();
        if !text.is_empty() {
            text.push('\n');
        }
        text.push_str(end);
        text.push('\n');
        let _ = std::fs::create_dir_all(dir.join("logs"));
        let _ = std::fs::write(p, text);
    }

    /// How a task's logged attempt ended.
    #[derive(Debug, PartialEq)]
    pub enum End {
        Exit(i32),
        Failed,
        /// No end line: still running, or killed.
        Unfinished,
    }

    /// The end of the log at `p`, None when there is no log, with the
    /// line before the end (where `ripples` writes its error).
    pub fn end(p: &Path) -> Option<(End, String)> {
        let text = std::fs::read(p).ok()?;
        let text = String::from_utf8_lossy(&text);
        let mut lines = text.lines().rev();
        let last = lines.next().unwrap_or("");
        let before = lines.next().unwrap_or("").trim().to_owned();
        let end = if let Some(rest) = last.strip_prefix(EXIT) {
            rest.split_whitespace().next().and_then(|c| c.parse().ok()).map_or(End::Unfinished, End::Exit)
        } else if last == FAILED {
            End::Failed
        } else {
            End::Unfinished
        };
        Some((end, before))
    }
}

/// GNU parallel's job log, where `sweep plan` suggests it.
pub const JOBLOG: &str = "logs/parallel.log";

/// Where a task stands.
#[derive(Debug, PartialEq)]
pub enum State {
    Done,
    Failed {
        why: String,
        /// The log that records the failure, if any.
        log: Option<PathBuf>,
        /// A result is there but does not verify: merge refuses it.
        result: bool,
    },
    /// No result and no failed attempt; `started`: a log without an end
    /// (the task is running, or its runner was killed); `running`: the
    /// process that holds the task's lock now.
    Missing {
        started: Option<PathBuf>,
        running: Option<String>,
    },
}

/// Each task's state, in task order.
/// `other` says whether results of another build count as done, as it
/// does for `merge`.
pub fn status(plan: &Plan, dir: &Path, other: OtherBuilds) -> Vec<State> {
    use rayon::prelude::*;
    let parallel = joblog_failures(dir);
    plan.tasks.par_iter().enumerate().map(|(i, t)| state(plan, dir, t, parallel.get(&i), other)).collect()
}

fn state(plan: &Plan, dir: &Path, t: &Task, parallel: Option<&String>, other: OtherBuilds) -> State {
    let log = log::path(dir, t);
    let ended = log::end(&log);
    let why = match plan.verify(dir, t, other) {
        Ok(()) => return State::Done,
        Err(Problem::OtherBuild(why)) => {
            let why = format!("merge refuses it without --accept-other-build: {why}");
            return State::Failed { why, log: ended.map(|_| log), result: true };
        }
        Err(Problem::Bad(why)) => {
            let log = ended.map(|_| log);
            return State::Failed { why: format!("its result does not verify: {why}"), log, result: true };
        }
        Err(Problem::Missing) => match ended {
            Some((log::End::Exit(0), _)) => "exit status 0, but no result".to_owned(),
            Some((log::End::Exit(code), before)) if before.is_empty() => format!("exit status {code}"),
            Some((log::End::Exit(code), before)) => format!("exit status {code}: {before}"),
            Some((log::End::Failed, before)) => format!("failed in ripples sweep run: {before}"),
            Some((log::End::Unfinished, _)) | None => {
                let running = crate::report::lock::Lock::held_by(&super::task_lock(plan, dir, t));
                return match parallel {
                    Some(why) if running.is_none() => {
                        State::Failed { why: why.clone(), log: Some(dir.join(JOBLOG)), result: false }
                    }
                    _ => State::Missing { started: ended.map(|_| log), running },
                };
            }
        },
    };
    State::Failed { why, log: Some(log), result: false }
}

/// The tasks whose last entry in GNU parallel's job log failed (by index),
/// with the exit value or signal. A command is matched to its task by its
/// line in `commands.txt`.
fn joblog_failures(dir: &Path) -> HashMap<usize, String> {
    let mut out = HashMap::new();
    let (Ok(log), Ok(commands)) =
        (std::fs::read_to_string(dir.join(JOBLOG)), std::fs::read_to_string(dir.join("commands.txt")))
    else {
        return out;
    };
    let index: HashMap<&str, usize> = commands.lines().enumerate().map(|(i, c)| (c, i)).collect();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split('\t').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (Some(exit), Some(signal), Some(command)) = (col("Exitval"), col("Signal"), col("Command")) else {
        return out;
    };
    for line in lines {
        // The command is the last column and may hold tabs of its own.
        let fields: Vec<&str> = line.splitn(command + 1, '\t').collect();
        let Some(&i) = fields.get(command).and_then(|c| index.get(c)) else { continue };
        let (code, sig) = (fields[exit], fields[signal]);
        if code == "0" && sig == "0" {
            out.remove(&i);
        } else if sig != "0" {
            out.insert(i, format!("killed by signal {sig} under GNU parallel"));
        } else {
            out.insert(i, format!("exit status {code} under GNU parallel"));
        }
    }
    out
}
