//! `execute` and `resume`: a loaded scene wired to a run, its probes and
//! its run folder.

use super::files::{final_csv, tracer_fit, tracers_csv, write_file};
use super::{
    DIGEST_FILE, Digests, Error, OutDir, caption, checkpoint, io, observables_hash, probes, provenance, spacetime,
};
use crate::engine::{self, Probe, Simulation};
use crate::lattice::State;
use crate::scene::Loaded;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// How to run a loaded scene.
pub struct RunOptions<'a> {
    pub out: &'a Path,
    pub threads: usize,
    pub force: bool,
    /// Write a checkpoint every this many steps.
    pub checkpoint_every: Option<u64>,
    /// Called after every step with the step number.
    pub progress: &'a mut dyn FnMut(u64),
    /// Set (e.g. by a SIGINT handler) to stop at the next step boundary with
    /// a final checkpoint.
    pub stop: &'a AtomicBool,
}

/// A completed run (its folder is in place).
pub struct Summary {
    pub state: State,
    pub digest: u64,
    pub out: PathBuf,
}

pub enum Outcome {
    Finished(Summary),
    /// Stopped on request; `ripples resume <out>` continues from `step`.
    Interrupted {
        step: u64,
        out: PathBuf,
    },
}

/// Run `scene` and write its folder. Everything goes into `OUT.partial/`,
/// renamed to `OUT` only when complete.
pub fn execute(scene: &Loaded, opt: RunOptions) -> Result<Outcome, Error> {
    let dir = OutDir::create(opt.out, opt.force)?;
    let target = dir.target().to_path_buf();
    let pool = engine::pool(opt.threads).map_err(|source| Error::Threads { threads: opt.threads, source })?;
    let sim = Simulation::new(&scene.run, pool);
    let spec = &scene.output;
    let scene_yaml = scene.resolved_yaml();
    write_file(&dir.path().join("scene.yaml"), scene_yaml.as_bytes())?;
    let profiles = match spec.profiles_every {
        Some(every) => Some(probes::Profiles::create(&dir.path().join("profiles.csv"), every)?),
        None => None,
    };
    Recording {
        obs: probes::Observables::new(spec.observe_every, spec.quantities.clone()),
        profiles,
        spacetime: spec
            .spacetime_every
            .map(|every| spacetime::Recorder::new(every, scene.run.kernel.sites, spacetime_caption(scene))),
        scene_yaml,
        scene_dir: scene.source_dir.clone(),
        checkpoint_every: opt.checkpoint_every,
        steps: scene.run.steps,
        kernel: scene.run.kernel,
        sim,
        dir,
        target,
        threads: opt.threads,
        resumed: None,
    }
    .drive(opt.progress, opt.stop)
}

/// The parameter line of a run's `spacetime.png`.
fn spacetime_caption(scene: &Loaded) -> String {
    caption::param_line(&caption::Params::run(&scene.scene.name.0, &scene.run.kernel))
}

/// Continue the interrupted run whose output folder is `out` (or whose
/// partial folder is `out`). The finished folder's `provenance.yaml` is this
/// process's, with the step it resumed at and the processes that ran the
/// earlier steps (from the checkpoint). A checkpoint of another build is
/// refused unless `other` accepts it; then `on_other_build` is told why.
pub fn resume(
    out: &Path,
    force: bool,
    threads: usize,
    other: provenance::OtherBuilds,
    on_other_build: &mut dyn FnMut(&str),
    progress: &mut dyn FnMut(u64),
    stop: &AtomicBool,
) -> Result<Outcome, Error> {
    let target = match out.file_name().and_then(|n| n.to_str()).and_then(|n| n.strip_suffix(".partial")) {
        Some(stem) => out.with_file_name(stem),
        None => out.to_path_buf(),
    };
    let dir = OutDir::reopen(&target, force)?;
    let target = dir.target().to_path_buf();
    let path = dir.path().join(checkpoint::FILE);
    let bytes = match std::fs::read(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(Error::PartialStale { path: target }),
        r => r.map_err(|e| Error::Checkpoint { path: path.clone(), reason: e.to_string() })?,
    };
    let ck = checkpoint::Checkpoint::decode(&bytes)
        .map_err(|e| Error::Checkpoint { path: path.clone(), reason: e.to_string() })?;
    // Before the scene is read: another build may read it differently.
    if let Some(why) = ck.provenance.other_build() {
        match other {
            provenance::OtherBuilds::Refuse => return Err(Error::OtherBuild { path, why }),
            provenance::OtherBuilds::Accept => on_other_build(&why),
        }
    }
    // The folder's files were written by the run the checkpoint continues
    // only if its scene is the checkpoint's: a checkpoint copied from
    // another run would finish a folder whose scene.yaml describes a
    // different run.
    let scene_file = dir.path().join("scene.yaml");
    match std::fs::read(&scene_file) {
        Ok(text) if text == ck.scene_yaml.as_bytes() => {}
        Ok(_) => {
            return Err(Error::Checkpoint {
                path,
                reason: format!("it belongs to another run: its scene differs from {}", scene_file.display()),
            });
        }
        Err(e) => return Err(Error::Checkpoint { path, reason: format!("{}: {e}", scene_file.display()) }),
    }
    let src = crate::scene::Source {
        origin: format!("{} (its scene)", path.display()),
        text: ck.scene_yaml.clone(),
        dir: ck.scene_dir.as_ref().map(PathBuf::from),
    };
    let scene = crate::scene::load(&src, &[])?;
    if ck.state.sites() != scene.run.kernel.sites
        || ck.state.step > scene.run.steps
        || ck.tracers.is_some() != scene.run.tracers.is_some()
    {
        return Err(Error::Checkpoint { path, reason: "its state does not fit its scene".into() });
    }
    let pool = engine::pool(threads).map_err(|source| Error::Threads { threads, source })?;
    let spec = &scene.output;
    let profiles = match (spec.profiles_every, ck.profiles_len) {
        (Some(every), Some(len)) => Some(probes::Profiles::resume(&dir.path().join("profiles.csv"), every, len)?),
        (None, None) => None,
        _ => return Err(Error::Checkpoint { path, reason: "its profile records do not fit its scene".into() }),
    };
    let sites = scene.run.kernel.sites;
    Recording {
        obs: probes::Observables::resume(spec.observe_every, spec.quantities.clone(), ck.observables),
        profiles,
        spacetime: spec
            .spacetime_every
            .map(|every| spacetime::Recorder::resume(every, sites, spacetime_caption(&scene), ck.spacetime)),
        scene_yaml: ck.scene_yaml,
        scene_dir: ck.scene_dir,
        checkpoint_every: ck.checkpoint_every,
        steps: scene.run.steps,
        kernel: scene.run.kernel,
        resumed: Some(Resumed { at_step: ck.state.step, run: ck.provenance }),
        sim: Simulation::from_state(ck.state, &scene.run.kernel, pool)
            .with_final_step(scene.run.steps)
            .with_tracers(ck.tracers),
        dir,
        target,
        threads,
    }
    .drive(progress, stop)
}

/// A run in progress with everything it records.
struct Recording {
    dir: OutDir,
    target: PathBuf,
    sim: Simulation,
    obs: probes::Observables,
    profiles: Option<probes::Profiles>,
    spacetime: Option<spacetime::Recorder>,
    scene_yaml: String,
    scene_dir: Option<String>,
    checkpoint_every: Option<u64>,
    steps: u64,
    kernel: crate::model::KernelSpec,
    threads: usize,
    /// Set when this process continues an interrupted run.
    resumed: Option<Resumed>,
}

/// Where a resumed run was taken over: the step, and the run's provenance
/// in its checkpoint.
struct Resumed {
    at_step: u64,
    run: provenance::Provenance,
}

impl Recording {
    /// The provenance of the run as it is now, this process last.
    fn provenance(&self) -> provenance::Provenance {
        match &self.resumed {
            None => provenance::Provenance::capture(self.threads),
            Some(r) => provenance::Provenance::capture_resumed(self.threads, r.at_step, &r.run),
        }
    }

    fn drive(mut self, progress: &mut dyn FnMut(u64), stop: &AtomicBool) -> Result<Outcome, Error> {
        loop {
            let t = self.sim.state.step;
            let next = self.checkpoint_every.map_or(u64::MAX, |k| (t / k + 1).saturating_mul(k)).min(self.steps);
            let reached = {
                let mut list: Vec<&mut dyn Probe> = vec![&mut self.obs];
                if let Some(p) = self.profiles.as_mut() {
                    list.push(p);
                }
                if let Some(s) = self.spacetime.as_mut() {
                    list.push(s);
                }
                self.sim.run_to(next, &mut list, &mut |t| {
                    progress(t);
                    !stop.load(Ordering::Relaxed)
                })
            };
            if self.sim.state.step == self.steps {
                return self.finish();
            }
            self.checkpoint()?;
            if !reached || stop.load(Ordering::Relaxed) {
                return Ok(Outcome::Interrupted { step: self.sim.state.step, out: self.target.clone() });
            }
        }
    }

    fn checkpoint(&mut self) -> Result<(), Error> {
        let profiles_len = match self.profiles.as_mut() {
            Some(p) => Some(p.sync()?),
            None => None,
        };
        checkpoint::Checkpoint {
            provenance: self.provenance(),
            scene_yaml: self.scene_yaml.clone(),
            scene_dir: self.scene_dir.clone(),
            checkpoint_every: self.checkpoint_every,
            state: self.sim.state.clone(),
            observables: self.obs.csv().to_owned(),
            spacetime: self.spacetime.as_ref().map(|s| s.rows().to_vec()).unwrap_or_default(),
            profiles_len,
            tracers: self.sim.tracers.clone(),
        }
        .save(self.dir.path())?;
        self.dir.keep = true;
        Ok(())
    }

    fn finish(mut self) -> Result<Outcome, Error> {
        let dir = self.dir.path().to_path_buf();
        let observables = self.obs.csv();
        write_file(&dir.join("observables.csv"), observables.as_bytes())?;
        if let Some(p) = self.profiles.as_mut() {
            p.sync()?;
        }
        if let Some(s) = &self.spacetime {
            s.write_png(&dir.join("spacetime.png"))?;
        }
        write_file(&dir.join("final.csv"), final_csv(&self.sim.state).as_bytes())?;
        // The digest beside the state it hashes, so a copied or merged
        // result can be checked against its own data.
        let digests = Digests {
            state: crate::lattice::digest_hex(self.sim.state.digest()),
            observables: observables_hash(observables.as_bytes()),
        };
        write_file(&dir.join(DIGEST_FILE), digests.render().as_bytes())?;
        if let Some(t) = &self.sim.tracers {
            write_file(&dir.join("tracers.csv"), tracers_csv(t).as_bytes())?;
            let hop = crate::engine::tracer_hop(&self.kernel) as u64;
            write_file(&dir.join("tracers_fit.txt"), tracer_fit(t, hop).as_bytes())?;
        }
        // Last, so that its wall time covers the whole result.
        provenance::write(&dir, &self.provenance())?;
        // The checkpoint goes only after the rename: a crash before it leaves
        // a resumable partial folder, a crash after it a complete one.
        let out = self.dir.commit()?;
        let ck = out.join(checkpoint::FILE);
        if ck.exists() {
            std::fs::remove_file(&ck).map_err(io(&ck))?;
        }
        let digest = self.sim.state.digest();
        Ok(Outcome::Finished(Summary { state: self.sim.state, digest, out }))
    }
}
