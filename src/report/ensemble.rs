//! `ripples run --replicas K`: one scene as an ensemble of `K` replicas,
//! replica-parallel (each replica on one thread), into one run folder:
//!
//! - `scene.yaml`, the resolved scene (replica `r` runs it with the seed
//!   `ensemble::replica_seed(seed, r)`);
//! - `replicas.csv`: `replica,seed,digest,<quantity>…`, the final state's
//!   digest and the scene's quantities at the last step, one row per replica;
//! - `ensemble.csv`: `step,<quantity>_n,<quantity>_mean,<quantity>_lo,<quantity>_hi…`,
//!   at every observation step the mean over the replicas that determined
//!   the quantity (`_n` of them) with its 95 % t interval, under the rule
//!   of [`crate::stats::summarize`] (docs/json.md, "Undetermined values").
//! - `provenance.yaml`: the build and process that wrote the folder.
//!
//! The ensemble records only the scene's observables: tracers, profiles and
//! the space–time image belong to single runs, and are not computed here.

use super::{Error, OutDir, write_file};
use crate::ensemble;
use crate::lattice::digest_hex;
use crate::observe::{Quantity, measure_one};
use crate::scene::Loaded;
use std::fmt::Write;
use std::path::{Path, PathBuf};

pub struct EnsembleSummary {
    pub out: PathBuf,
    pub replicas: usize,
    /// Final-state digests in replica order.
    pub digests: Vec<u64>,
}

impl EnsembleSummary {
    /// [`ensemble::combined_digest`] of the replicas' digests.
    pub fn digest(&self) -> u64 {
        ensemble::combined_digest(&self.digests)
    }
}

/// Run `scene` as `replicas` replicas on `threads` threads into `out`
/// (complete or not at all); `done` is called as each replica finishes.
/// When `stop` is set (SIGINT) the replicas stop and nothing is written:
/// [`Error::Stopped`].
pub fn execute_ensemble(
    scene: &Loaded,
    out: &Path,
    replicas: usize,
    threads: usize,
    force: bool,
    stop: &std::sync::atomic::AtomicBool,
    done: &(dyn Fn() + Sync),
) -> Result<EnsembleSummary, Error> {
    let mut dir = OutDir::create(out, force, None)?;
    write_file(&dir.path().join("scene.yaml"), scene.resolved_yaml().as_bytes())?;
    let mut spec = scene.run.clone();
    spec.tracers = None;
    let quantities = &scene.output.quantities;
    let measure = |s: &crate::lattice::State| -> Vec<f64> {
        quantities.iter().map(|&q| measure_one(s, q).as_f64().unwrap_or(f64::NAN)).collect()
    };
    let every = scene.output.observe_every;
    let runs = ensemble::run_with(&spec, scene.run.kernel.seed, replicas, every, threads, stop, measure, |sim| {
        done();
        sim.digest()
    });
    if stop.load(std::sync::atomic::Ordering::Relaxed) {
        // The partial folder goes with `dir`.
        return Err(Error::Stopped);
    }
    let digests: Vec<u64> = runs.iter().map(|r| r.end).collect();
    write_file(&dir.path().join("replicas.csv"), replicas_csv(quantities, &runs).as_bytes())?;
    write_file(&dir.path().join("ensemble.csv"), ensemble_csv(quantities, &runs).as_bytes())?;
    super::provenance::write(dir.path(), &super::provenance::Provenance::capture(threads))?;
    Ok(EnsembleSummary { out: dir.commit()?, replicas, digests })
}

fn cell(x: f64) -> String {
    if x.is_finite() { format!("{x}") } else { String::new() }
}

fn replicas_csv(quantities: &[Quantity], runs: &[ensemble::Recorded<u64>]) -> String {
    let mut csv = String::from("replica,seed,digest");
    for q in quantities {
        let _ = write!(csv, ",{}", q.name());
    }
    csv.push('\n');
    for (r, run) in runs.iter().enumerate() {
        let _ = write!(csv, "{r},{},{}", run.seed, digest_hex(run.end));
        for x in run.series.last().into_iter().flatten() {
            let _ = write!(csv, ",{}", cell(*x));
        }
        csv.push('\n');
    }
    csv
}

fn ensemble_csv(quantities: &[Quantity], runs: &[ensemble::Recorded<u64>]) -> String {
    let mut csv = String::from("step");
    for q in quantities {
        let _ = write!(csv, ",{0}_n,{0}_mean,{0}_lo,{0}_hi", q.name());
    }
    csv.push('\n');
    // Every replica has the same observation steps.
    for (k, step) in runs.first().map_or(&[][..], |r| &r.steps).iter().enumerate() {
        let _ = write!(csv, "{step}");
        for q in 0..quantities.len() {
            let xs: Vec<f64> = runs.iter().map(|r| r.series[k][q]).collect();
            let s = crate::stats::summarize(&xs, 0.95);
            let c = |x: Option<f64>| x.map_or(String::new(), cell);
            let _ = write!(csv, ",{},{},{},{}", s.n, c(s.mean), c(s.lo), c(s.hi));
        }
        csv.push('\n');
    }
    csv
}
