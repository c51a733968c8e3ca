//! A check: every selected case's replicas from the implementation under
//! test — this engine, files already written, or an outside program run now —
//! judged against the reference, and the kit's one decision.

use super::exec::{self, Template};
use super::{Error, KitCase, folder, protocol, reference};
use crate::conformance::Tier;
use crate::conformance::judge::{CaseResult, Judge, decide};
use crate::conformance::subject::{self, Defect};
use crate::lattice::State;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The implementation under test.
pub enum Subject<'a> {
    /// This engine, with a planted defect or none.
    Engine(Option<Defect>),
    /// Replica files already written: `RESULTS/<case>/<seed>.csv`.
    Results(&'a Path),
    /// An outside program, run now; its files go into `results`.
    Exec { template: &'a Template, kit: &'a Path, results: &'a Path, jobs: usize, timeout: Duration },
    /// Files found another way (the task folders of a conformance plan,
    /// read through their manifests by `sweep merge`).
    Files(&'a dyn Replicas),
}

/// Where a check finds each replica's file, read and checked through the
/// protocol.
pub trait Replicas: Sync {
    /// The profiles of `case`'s replica `seed` at `steps`, or why not.
    fn read(&self, case: &KitCase, seed: u64, steps: &[u64]) -> Result<Vec<State>, String>;
}

/// How a check runs.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Replicas of each statistical case.
    pub statistical: usize,
    /// Replica `r` gets seed `seed_base + r`.
    pub seed_base: u64,
    /// Threads for this engine's replicas and for reading files.
    pub threads: usize,
}

/// A finished check.
pub struct Outcome {
    pub results: Vec<CaseResult>,
    pub passed: bool,
    pub seconds: f64,
}

/// The seeds of a case's replicas.
pub fn seeds(c: &KitCase, opt: &Options) -> Vec<u64> {
    let n = super::replicas(c.case.tier, opt.statistical);
    (0..n as u64).map(|r| opt.seed_base + r).collect()
}

/// The file of one replica in a results folder.
pub fn replica_file(results: &Path, case: &str, seed: u64) -> PathBuf {
    results.join(case).join(format!("{seed}.csv"))
}

/// Judge `cases` (in order). `progress` is told of every case as it is
/// judged, with the seconds it took.
pub fn check(
    cases: &[KitCase],
    subject: &Subject,
    opt: &Options,
    progress: &mut dyn FnMut(&CaseResult, f64),
) -> Result<Outcome, Error> {
    let start = Instant::now();
    let ran = match subject {
        Subject::Exec { template, kit, results, jobs, timeout } => {
            run_outside(cases, template, kit, results, *jobs, *timeout, opt)?
        }
        _ => vec![None; cases.len()],
    };
    let mut results = Vec::with_capacity(cases.len());
    for (c, failed_runs) in cases.iter().zip(ran) {
        let t0 = Instant::now();
        let r = match failed_runs {
            Some(why) => CaseResult::failed(&c.case, super::replicas(c.case.tier, opt.statistical), why),
            None => judge(c, subject, opt)?,
        };
        progress(&r, t0.elapsed().as_secs_f64());
        results.push(r);
    }
    let passed = decide(&mut results);
    Ok(Outcome { results, passed, seconds: start.elapsed().as_secs_f64() })
}

/// One case: its replicas' records, then the judgement.
fn judge(c: &KitCase, subject: &Subject, opt: &Options) -> Result<CaseResult, Error> {
    let seeds = seeds(c, opt);
    let steps = c.case.record_steps();
    let expected = (c.case.tier == Tier::Exact).then(|| subject::run(&c.case, c.case.spec.kernel.seed, None));
    let reference = match c.case.tier {
        Tier::Statistical => Some(reference::bundled(c)?),
        _ => None,
    };
    let mut j = Judge::new(&c.case, expected, reference).map_err(|e| Error::Cases(format!("{}: {e}", c.name())))?;
    let pool = crate::engine::pool(opt.threads).map_err(|e| Error::Input(format!("--threads: {e}")))?;
    // Chunks keep memory bounded while the replicas of a chunk are produced
    // (or read) in parallel; they are added in replica order.
    for chunk in seeds.chunks(256) {
        let records: Vec<Result<Vec<State>, String>> = pool.install(|| {
            chunk
                .par_iter()
                .map(|&seed| match subject {
                    Subject::Engine(defect) => Ok(subject::run(&c.case, seed, *defect)),
                    Subject::Results(dir) => read_replica(dir, c, seed, &steps),
                    Subject::Exec { results, .. } => read_replica(results, c, seed, &steps),
                    Subject::Files(f) => f.read(c, seed, &steps),
                })
                .collect()
        });
        for (k, rec) in records.into_iter().enumerate() {
            match rec {
                Ok(r) => j.add(&r),
                Err(why) => {
                    let r = (chunk[0] - opt.seed_base) as usize + k;
                    return Ok(CaseResult::failed(
                        &c.case,
                        seeds.len(),
                        format!("replica {r} (seed {}): {why}", chunk[k]),
                    ));
                }
            }
        }
    }
    Ok(j.finish())
}

fn read_replica(dir: &Path, c: &KitCase, seed: u64, steps: &[u64]) -> Result<Vec<State>, String> {
    let path = replica_file(dir, c.name(), seed);
    protocol::read(&path, steps, &c.initial).map_err(|b| format!("{}: {b}", path.display()))
}

/// Run the outside program for every case, all invocations in parallel.
/// Returns per case the first failed run (the case fails with it), if any.
fn run_outside(
    cases: &[KitCase],
    template: &Template,
    kit: &Path,
    results: &Path,
    jobs: usize,
    timeout: Duration,
    opt: &Options,
) -> Result<Vec<Option<String>>, Error> {
    let kit = std::fs::canonicalize(kit).map_err(super::io(kit))?;
    std::fs::create_dir_all(results).map_err(super::io(results))?;
    let results = std::fs::canonicalize(results).map_err(super::io(results))?;
    let mut all = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        let out = results.join(c.name());
        // Files of an earlier check must not pass for this one's.
        if out.exists() {
            std::fs::remove_dir_all(&out).map_err(super::io(&out))?;
        }
        std::fs::create_dir_all(&out).map_err(super::io(&out))?;
        all.extend(exec::plan(template, i, &folder::case_dir(&kit, c.name()), &seeds(c, opt), &out, jobs));
    }
    let pool = crate::engine::pool(jobs).map_err(|e| Error::Input(format!("--jobs: {e}")))?;
    let outcomes: Vec<Result<(), String>> =
        pool.install(|| all.par_iter().map(|inv| exec::run(inv, timeout)).collect());
    let mut failed = vec![None; cases.len()];
    for (inv, o) in all.iter().zip(outcomes) {
        if let Err(why) = o
            && failed[inv.case].is_none()
        {
            let r = inv.seeds[0] - opt.seed_base;
            let which = match inv.seeds.len() {
                1 => format!("replica {r} (seed {})", inv.seeds[0]),
                n => format!("replicas {r}–{} (seeds {}–{})", r + n as u64 - 1, inv.seeds[0], inv.seeds[n - 1]),
            };
            failed[inv.case] = Some(format!("{which}: the program failed: {why}"));
        }
    }
    Ok(failed)
}
