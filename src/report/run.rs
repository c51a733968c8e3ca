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
    /// The lock of `out`, when the caller took it already (to look at the
    /// folder first); taken here otherwise.
    pub lock: Option<super::lock::Lock>,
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
    let dir = OutDir::create(opt.out, opt.force, opt.lock)?;
    let target = dir.target().to_path_buf();
    let pool = engine::pool(opt.threads).map_err(|source| Error::Threads { threads: opt.threads, source })?;
    let sim = Simulation::new(&scene.run, pool);
    let spec = &scene.output;
    let scene_yaml = scene.resolved_yaml();
    write_file(&dir.path().join("scene.yaml"), scene_yaml.as_bytes())?;
    let profiles = match spec.profiles_every {
        Some(every) => Some(probes::Profiles::create(&dir.path().join(PROFILES), every)?),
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
    let ck = read_checkpoint(dir.path(), &target)?;
    // Before the scene is read: another build may read it differently.
    if let Some(why) = ck.provenance.other_build() {
        match other {
            provenance::OtherBuilds::Refuse => {
                return Err(Error::OtherBuild { path: dir.path().join(checkpoint::FILE), why });
            }
            provenance::OtherBuilds::Accept => on_other_build(&why),
        }
    }
    let (scene, written) = check_checkpoint(dir.path(), &ck)?;
    let pool = engine::pool(threads).map_err(|source| Error::Threads { threads, source })?;
    let spec = &scene.output;
    let profiles = match (spec.profiles_every, written) {
        (Some(every), Some(w)) => Some(probes::Profiles::resume(&dir.path().join(PROFILES), every, w)?),
        _ => None,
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

const PROFILES: &str = "profiles.csv";

/// The checkpoint of the interrupted run whose partial folder is
/// `partial` (of the run folder `target`).
fn read_checkpoint(partial: &Path, target: &Path) -> Result<checkpoint::Checkpoint, Error> {
    let path = partial.join(checkpoint::FILE);
    let bytes = match std::fs::read(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Error::PartialStale { path: target.to_path_buf() });
        }
        r => r.map_err(|e| Error::Checkpoint { path: path.clone(), reason: e.to_string() })?,
    };
    checkpoint::Checkpoint::decode(&bytes).map_err(|e| Error::Checkpoint { path, reason: e.to_string() })
}

/// Whether the partial folder's files belong to the run its checkpoint
/// continues: its `scene.yaml` is the checkpoint's (a checkpoint copied
/// from another run would finish a folder whose scene.yaml describes a
/// different run), the state fits the scene, and the profile table is
/// recorded as the scene writes it. The scene, and how far `profiles.csv`
/// was written (which [`probes::Profiles::resume`] checks).
fn check_checkpoint(partial: &Path, ck: &checkpoint::Checkpoint) -> Result<(Loaded, Option<probes::Written>), Error> {
    let path = partial.join(checkpoint::FILE);
    let refused = |reason: String| Error::Checkpoint { path: path.clone(), reason };
    let scene_file = partial.join("scene.yaml");
    match std::fs::read(&scene_file) {
        Ok(text) if text == ck.scene_yaml.as_bytes() => {}
        Ok(_) => {
            return Err(refused(format!("it belongs to another run: its scene differs from {}", scene_file.display())));
        }
        Err(e) => return Err(refused(format!("{}: {e}", scene_file.display()))),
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
        return Err(refused("its state does not fit its scene".into()));
    }
    let written = match (scene.output.profiles_every, ck.profiles) {
        (Some(_), Some(checkpoint::ProfilesAt { len, xxh3: Some(xxh3) })) => Some(probes::Written { len, xxh3 }),
        (Some(_), Some(checkpoint::ProfilesAt { xxh3: None, .. })) => {
            return Err(refused(
                "it is of checkpoint format 2, which does not record the hash of profiles.csv, so the rows \
                 before it cannot be checked; finish the run with the build that wrote it, or start it again \
                 with --force"
                    .into(),
            ));
        }
        (None, None) => None,
        _ => return Err(refused("its profile records do not fit its scene".into())),
    };
    Ok((scene, written))
}

/// An interrupted run that `resume` would continue.
pub struct Resumable {
    pub step: u64,
    pub steps: u64,
    /// Why its checkpoint is another build's, if it is.
    pub other_build: Option<String>,
}

/// Check the interrupted run of the run folder `target` as `resume` would
/// before continuing it (the checkpoint, the scene, the rows of
/// `profiles.csv` before the checkpoint), changing nothing.
pub fn check_interrupted(target: &Path) -> Result<Resumable, Error> {
    let partial = super::partial_path(target);
    let ck = read_checkpoint(&partial, target)?;
    let (scene, written) = check_checkpoint(&partial, &ck)?;
    if let Some(w) = written {
        probes::check_profiles(&partial.join(PROFILES), w)?;
    }
    Ok(Resumable { step: ck.state.step, steps: scene.run.steps, other_build: ck.provenance.other_build() })
}

/// Whether `out` holds the finished result of `scene`, written by this
/// build: its manifest verifies, its `scene.yaml` is `scene`'s resolved
/// scene and its provenance names this build (`run --skip-if-done`).
pub fn holds_run(out: &Path, scene: &Loaded) -> bool {
    let Ok(m) = super::manifest::Manifest::read(out) else { return false };
    let Ok(mut v) = m.verify(out, &["scene.yaml", provenance::FILE]) else { return false };
    let this_build = v
        .take(provenance::FILE)
        .and_then(|b| provenance::parse(&b, &out.join(provenance::FILE)).ok())
        .is_some_and(|p| p.other_build().is_none());
    m.scope == super::manifest::Scope::Folder
        && this_build
        && v.take("scene.yaml").is_some_and(|b| b == scene.resolved_yaml().as_bytes())
}

/// Whether a scene file's bytes are those of a result folder's scene:
/// `Ok(false)` for a file beside no manifest (no result folder),
/// `Ok(true)` for the scene its folder's manifest records, else why not
/// (the file changed after its run wrote it: it would run another run).
pub fn scene_of_result(path: &Path, bytes: &[u8]) -> Result<bool, super::manifest::Mismatch> {
    use super::manifest::{self, Manifest, Mismatch};
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if std::fs::symlink_metadata(dir.join(manifest::FILE)).is_err() {
        return Ok(false);
    }
    let m = Manifest::read(dir)?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    let (path, manifest) = (dir.join(name), dir.join(manifest::FILE));
    // The bytes read, not the file again: what runs is what was checked.
    match m.hash_of(name) {
        None => Err(Mismatch::NotCovered { path, manifest }),
        Some(h) if h != manifest::hash(bytes) => Err(Mismatch::Changed { path, manifest }),
        Some(_) => Ok(true),
    }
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
            let t = self.sim.step_index();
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
            if self.sim.step_index() == self.steps {
                return self.finish();
            }
            self.checkpoint()?;
            if !reached || stop.load(Ordering::Relaxed) {
                return Ok(Outcome::Interrupted { step: self.sim.step_index(), out: self.target.clone() });
            }
        }
    }

    fn checkpoint(&mut self) -> Result<(), Error> {
        let profiles = match self.profiles.as_mut() {
            Some(p) => {
                let w = p.sync()?;
                Some(checkpoint::ProfilesAt { len: w.len, xxh3: Some(w.xxh3) })
            }
            None => None,
        };
        checkpoint::Checkpoint {
            provenance: self.provenance(),
            scene_yaml: self.scene_yaml.clone(),
            scene_dir: self.scene_dir.clone(),
            checkpoint_every: self.checkpoint_every,
            state: self.sim.state().into_owned(),
            observables: self.obs.csv().to_owned(),
            spacetime: self.spacetime.as_ref().map(|s| s.rows().to_vec()).unwrap_or_default(),
            profiles,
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
        write_file(&dir.join("final.csv"), final_csv(&self.sim.state()).as_bytes())?;
        // The digest beside the state it hashes, so a copied or merged
        // result can be checked against its own data.
        let digests = Digests {
            state: crate::lattice::digest_hex(self.sim.digest()),
            observables: observables_hash(observables.as_bytes()),
        };
        write_file(&dir.join(DIGEST_FILE), digests.render().as_bytes())?;
        if let Some(t) = &self.sim.tracers {
            write_file(&dir.join("tracers.csv"), tracers_csv(t).as_bytes())?;
            let hop = crate::engine::tracer_hop(&self.kernel) as u64;
            write_file(&dir.join("tracers_fit.txt"), tracer_fit(t, hop).as_bytes())?;
        }
        // Last but the manifest (which the commit writes), so that its wall
        // time covers the whole result.
        provenance::write(&dir, &self.provenance())?;
        // The checkpoint goes only after the rename (the manifest leaves it
        // out): a crash before it leaves a resumable partial folder, a crash
        // after it a complete one.
        let out = self.dir.commit()?;
        let ck = out.join(checkpoint::FILE);
        if ck.exists() {
            std::fs::remove_file(&ck).map_err(io(&ck))?;
        }
        let digest = self.sim.digest();
        Ok(Outcome::Finished(Summary { state: self.sim.into_state(), digest, out }))
    }
}
