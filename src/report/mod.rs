//! Outputs of a run, written at the boundary: the run folder, its CSV files
//! and the space–time image. The step loop sees only [`Probe`]s.

pub mod caption;
pub mod checkpoint;
mod ensemble;
pub mod memory_limit;
mod outdir;
pub mod plot;
pub(crate) mod probes;
pub mod provenance;
pub mod reproduce;
pub mod spacetime;
pub mod verdicts;

pub use ensemble::{EnsembleSummary, execute_ensemble};
pub use outdir::{OutDir, partial_path};

use crate::engine::{self, Probe, Simulation};
use crate::lattice::State;
use crate::scene::Loaded;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

pub use crate::engine::OutputSpec;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Displayed without its source: callers print the chain (`{:#}`).
    #[error("{path}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path} exists and is not empty; choose another --out or pass --force to replace it")]
    OutputExists { path: PathBuf },
    #[error("{path} exists and is not a folder")]
    OutputNotDir { path: PathBuf },
    #[error("{path} names no folder of its own (it ends in `..`, is `.` or a root); give the run folder a name")]
    OutputNoName { path: PathBuf },
    #[error(
        "{path} exists and is not empty, and finishing the interrupted run would replace it; move it away, or \
         pass --force to replace it"
    )]
    ResumeTargetExists { path: PathBuf },
    #[error(
        "there is no interrupted run to resume: {path}.partial does not exist{}",
        if *finished { format!(" ({} is a finished run)", path.display()) } else { String::new() }
    )]
    NothingToResume { path: PathBuf, finished: bool },
    #[error("{path}: names ending in .partial are reserved for interrupted runs; choose another --out")]
    OutputNamedPartial { path: PathBuf },
    #[error("cannot create {path}")]
    OutputUnusable { path: PathBuf, source: std::io::Error },
    #[error("cannot write {path}: {reason}")]
    OutputFile { path: PathBuf, reason: String },
    #[error(
        "{path}.partial holds an interrupted run; continue it with `ripples resume {path}`, or pass --force to start over"
    )]
    PartialExists { path: PathBuf },
    /// A partial folder without a checkpoint (a run killed before its first
    /// one, or a command that keeps none, such as `reproduce`).
    #[error(
        "{path}.partial is left from an interrupted run with nothing to resume (it holds no checkpoint); \
         start the run again with --force"
    )]
    PartialStale { path: PathBuf },
    #[error("cannot resume from {path}: {reason}")]
    Checkpoint { path: PathBuf, reason: String },
    /// A checkpoint of another build (version or commit), which `resume`
    /// continues only when told to.
    #[error(
        "cannot resume from {path}: the run was {why}; finish it with the build that wrote it, or pass \
         --accept-other-build to continue it with this one (provenance.yaml then records both)"
    )]
    OtherBuild { path: PathBuf, why: String },
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    #[error("cannot start {threads} worker threads")]
    Threads { threads: usize, source: rayon::ThreadPoolBuildError },
    /// The resource guard refused the scene.
    #[error("{0}")]
    TooLarge(String),
    /// An ensemble stopped by SIGINT: nothing was written.
    #[error("interrupted; nothing was written (an ensemble keeps no checkpoints: run it again)")]
    Stopped,
}

impl Error {
    /// Whether the user asked for something impossible (exit code 2)
    /// rather than the machine failing (exit code 1).
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Error::OutputExists { .. }
                | Error::OutputNotDir { .. }
                | Error::OutputNoName { .. }
                | Error::ResumeTargetExists { .. }
                | Error::NothingToResume { .. }
                | Error::OutputNamedPartial { .. }
                | Error::OutputUnusable { .. }
                | Error::OutputFile { .. }
                | Error::PartialExists { .. }
                | Error::PartialStale { .. }
                | Error::Checkpoint { .. }
                | Error::OtherBuild { .. }
                | Error::Scene(_)
                | Error::TooLarge(_)
        )
    }
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io { path: path.to_path_buf(), source }
}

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

/// The run folder's digest file: see [`Digests`].
pub const DIGEST_FILE: &str = "digest.txt";

/// What `digest.txt` holds: the final state's digest in hex, then the line
/// `observables.csv <xxh3 of that file, hex>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Digests {
    pub state: String,
    pub observables: String,
}

impl Digests {
    pub fn render(&self) -> String {
        format!("{}\nobservables.csv {}\n", self.state, self.observables)
    }

    /// `None` unless `text` has both lines.
    pub fn parse(text: &str) -> Option<Digests> {
        let mut lines = text.lines();
        let state = lines.next()?.trim().to_owned();
        let observables = lines.next()?.strip_prefix("observables.csv ")?.trim().to_owned();
        Some(Digests { state, observables })
    }
}

/// The hash `digest.txt` records for `observables.csv`.
pub fn observables_hash(bytes: &[u8]) -> String {
    crate::lattice::digest_hex(xxhash_rust::xxh3::xxh3_64(bytes))
}

const FINAL_HEADER: &str = "site,height,flowing";

/// The final state from `final.csv` (`site,height,flowing`), at `step`,
/// of at most `max_sites` sites: the file is read only up to the size such
/// a state can have (a row is at most 53 bytes), so a device or a huge
/// file is refused rather than read into memory.
pub fn read_final(path: &Path, step: u64, max_sites: usize) -> Result<State, String> {
    let limit = 53 * max_sites as u64 + FINAL_HEADER.len() as u64 + 2;
    let bytes = crate::scene::read_at_most(path, limit)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .map_err(|n| format!("{}: {n} bytes or more, too large for {max_sites} sites", path.display()))?;
    let text = String::from_utf8(bytes).map_err(|e| format!("{}: not UTF-8: {e}", path.display()))?;
    let header = text.lines().next().unwrap_or_default();
    if header.trim_end() != FINAL_HEADER {
        return Err(format!("{}:1: expected the header `{FINAL_HEADER}`, found {header:?}", path.display()));
    }
    let (mut h, mut n) = (Vec::new(), Vec::new());
    for (k, line) in text.lines().enumerate().skip(1) {
        let mut f = line.split(',');
        let (Some(i), Some(a), Some(b), None) = (f.next(), f.next(), f.next(), f.next()) else {
            return Err(format!("{}:{}: expected site,height,flowing", path.display(), k + 1));
        };
        let bad = || format!("{}:{}: not a row of integers", path.display(), k + 1);
        if i.parse::<usize>().map_err(|_| bad())? != h.len() {
            return Err(format!("{}:{}: sites out of order", path.display(), k + 1));
        }
        h.push(a.parse::<u64>().map_err(|_| bad())?);
        n.push(b.parse::<u64>().map_err(|_| bad())?);
    }
    let mut s = State::new(h, n);
    s.step = step;
    Ok(s)
}

/// Write `s` as `final.csv` is written (read back by [`read_final`]).
pub fn write_final(path: &Path, s: &State) -> Result<(), Error> {
    write_atomic(path, final_csv(s).as_bytes())
}

fn final_csv(s: &State) -> String {
    let mut out = String::with_capacity(16 * s.sites() + 32);
    out.push_str(FINAL_HEADER);
    out.push('\n');
    for (i, (h, n)) in s.h.iter().zip(&s.n).enumerate() {
        use std::fmt::Write;
        let _ = writeln!(out, "{i},{h},{n}");
    }
    out
}

/// `distance,count`: deposits per travelled distance (sites); the last row
/// counts every distance at or beyond it.
fn tracers_csv(t: &crate::tracers::Tracers) -> String {
    use std::fmt::Write;
    let mut out = String::from("distance,count\n");
    for (l, c) in t.hist.iter().enumerate() {
        let _ = writeln!(out, "{l},{c}");
    }
    out
}

/// The fitted decay length of the tracer distances, or why it could not be
/// fitted.
fn tracer_fit(t: &crate::tracers::Tracers, hop: u64) -> String {
    match t.fit(hop, 0.95) {
        Ok(f) => {
            let (m, l) = (f.fit.length, f.decay_length());
            format!(
                "deposits fitted: {}\nhop: {hop} sites\nmean distance (hops): {:.6} [{:.6}, {:.6}] (95%)\n\
                 decay length lambda = -hop/ln(1-p) (sites): {:.6} [{:.6}, {:.6}] (95%)\n\
                 deposits in the censored last bin (not fitted): {}\n",
                f.fit.n, m.value, m.lo, m.hi, l.value, l.lo, l.hi, f.censored
            )
        }
        Err(u) => format!("deposits: {}\ndecay length: undetermined: {}\n", t.deposited(), u.reason),
    }
}

/// Write a file whole or not at all: into a temporary file beside it,
/// synced, then renamed over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    // Through symbolic links to the file they name (which may not exist
    // yet), and into a device or a pipe (`/dev/null`, `/dev/stdout`)
    // directly: a rename would replace the link or the device.
    let mut target = path.to_path_buf();
    for _ in 0..16 {
        match std::fs::symlink_metadata(&target) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&target).map_err(io(path))?;
                target = target.parent().unwrap_or(Path::new("")).join(link);
            }
            _ => break,
        }
    }
    if std::fs::metadata(&target).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        let mut f = std::fs::OpenOptions::new().write(true).open(&target).map_err(io(path))?;
        return f.write_all(bytes).map_err(io(path));
    }
    let tmp = target.with_extension(format!("tmp-{}", std::process::id()));
    let written = write_file(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, &target).map_err(io(path)));
    // A failed write (a full disk) leaves neither the file nor its temporary,
    // and the error names the file asked for.
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        match e {
            Error::Io { source, .. } => Error::Io { path: path.to_path_buf(), source },
            e => e,
        }
    })
}

/// Fails early, before any work, when an output file cannot be written
/// (as [`write_atomic`] writes it): a path that exists must open for
/// writing (it is not truncated) and not be a folder; for a new file its
/// folder must exist and take a new file, tried with a probe file that is
/// created only if absent and removed at once — so a read-only folder is
/// found before a long run rather than after it.
pub fn check_output_file(path: &Path) -> Result<(), Error> {
    let unusable = |reason: String| Error::OutputFile { path: path.to_path_buf(), reason };
    if path.is_dir() {
        return Err(unusable("it is a folder".into()));
    }
    if path.exists() {
        return std::fs::OpenOptions::new().write(true).open(path).map(drop).map_err(|e| unusable(e.to_string()));
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !parent.is_dir() {
        let why = if parent.exists() { "is not a folder" } else { "does not exist" };
        return Err(unusable(format!("{} {why}", parent.display())));
    }
    let probe = parent.join(format!(".ripples-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(unusable(format!("no new file can be made in {}: {e}", parent.display()))),
    }
}

pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let mut f = std::fs::File::create(path).map_err(io(path))?;
    f.write_all(bytes).map_err(io(path))?;
    f.sync_all().map_err(io(path))
}

/// The resource guard: refuse (as bad input) a scene whose estimate exceeds
/// the memory limit ([`memory_limit::limit`]).
pub fn guard_memory(scene: &Loaded, checkpoints: bool, limit: Option<u64>) -> Result<memory_limit::Limit, Error> {
    guard(memory(scene, checkpoints), 1, limit, "")
}

/// The guard for `copies` runs of `need` at once (a sweep's `--jobs`);
/// `hint` says what else the user can change (or is empty). Raising
/// `--memory-limit` is suggested only when it is the limit that applied:
/// the flag can lower the cgroup's or the machine's limit, never raise it.
/// Returns the limit that applied.
pub fn guard(need: Memory, copies: u64, limit: Option<u64>, hint: &str) -> Result<memory_limit::Limit, Error> {
    let limit = memory_limit::limit(limit);
    if need.total().saturating_mul(copies) > limit.bytes {
        let runs = if copies > 1 { format!(" per run, {copies} runs at once") } else { String::new() };
        let raise = (limit.what == memory_limit::FLAG).then_some("raise --memory-limit");
        let hints: Vec<&str> = [(!hint.is_empty()).then_some(hint), raise].into_iter().flatten().collect();
        let more = if hints.is_empty() { String::new() } else { format!("; {}", hints.join(", or ")) };
        return Err(Error::TooLarge(format!(
            "the scene needs about {need}{runs}, above the limit of {:.1} MiB ({}{more})",
            limit.bytes as f64 / (1u64 << 20) as f64,
            limit.what
        )));
    }
    Ok(limit)
}

/// What a run will hold in memory, by part, in bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Memory {
    pub state: u64,
    pub kernel: u64,
    pub records: u64,
    pub checkpoint: u64,
}

impl Memory {
    pub fn total(&self) -> u64 {
        self.state.saturating_add(self.kernel).saturating_add(self.records).saturating_add(self.checkpoint)
    }
}

impl std::fmt::Display for Memory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
        write!(
            f,
            "{:.1} MiB (state {:.1}, kernel buffers {:.1}, records {:.1}, checkpoint {:.1})",
            mib(self.total()),
            mib(self.state),
            mib(self.kernel),
            mib(self.records),
            mib(self.checkpoint)
        )
    }
}

/// An upper estimate of the memory `scene` needs, computed before anything
/// is allocated (the resource guard compares it with a limit). Saturating
/// arithmetic: an absurd scene gets an absurd estimate, never a wrapped one.
pub fn memory(scene: &Loaded, checkpoints: bool) -> Memory {
    let n = scene.run.kernel.sites as u64;
    let state = 16 * n;
    let kernel = kernel_bytes(scene);
    let steps = scene.run.steps;
    let rows = |every: u64| (steps / every).saturating_add(2);
    let spec = &scene.output;
    let observables = rows(spec.observe_every).saturating_mul(8 + 24 * spec.quantities.len() as u64);
    let columns = n.min(spacetime::MAX_COLUMNS as u64);
    let spacetime = spec.spacetime_every.map_or(0, |e| rows(e).saturating_mul(8 * columns));
    // Drawing the picture at the end: its binned copy and the canvas.
    let drawing = spec.spacetime_every.map_or(0, |e| {
        rows(e).min(spacetime::MAX_IMAGE_ROWS as u64).saturating_mul(8 * columns) + spacetime::DRAW_BYTES
    });
    let tracers = scene.run.tracers.map_or(0, |t| 12 * t.count as u64 + 8 * (t.max_distance + 1));
    // final.csv is built in memory (up to about 40 bytes a site).
    let records = observables
        .saturating_add(spacetime)
        .saturating_add(drawing)
        .saturating_add(tracers)
        .saturating_add(observation_scratch(scene) + 40 * n + (64 << 10));
    // A checkpoint clones the state and records, then encodes them.
    let checkpoint = if checkpoints {
        (state + tracers).saturating_add(observables).saturating_add(spacetime).saturating_mul(3)
    } else {
        0
    };
    Memory { state, kernel, records, checkpoint }
}

/// What `run --replicas K` holds at its peak: `at_once` replicas running
/// (state, kernel buffers, observation scratch), and every replica's
/// series until the last one finishes, then the two CSV files.
pub fn ensemble_memory(scene: &Loaded, replicas: u64, at_once: u64) -> Memory {
    let n = scene.run.kernel.sites as u64;
    let q = scene.output.quantities.len() as u64;
    let rows = (scene.run.steps / scene.output.observe_every).saturating_add(2);
    let series = replicas.saturating_mul(rows.saturating_mul(8 + 8 * q + 24));
    let csv = rows.saturating_mul(8 + 72 * q).saturating_add(replicas.saturating_mul(64 + 24 * q));
    Memory {
        state: at_once.saturating_mul(16 * n),
        kernel: at_once.saturating_mul(kernel_bytes(scene) + observation_scratch(scene)),
        records: series.saturating_add(csv).saturating_add(64 << 10),
        checkpoint: 0,
    }
}

/// The stepper's buffers and tables, as the model layer states them.
fn kernel_bytes(scene: &Loaded) -> u64 {
    crate::model::buffer_bytes(&scene.run.kernel)
}

/// Scratch of one observation: the smoothed profile of the segmentation,
/// and the FFT buffers of the structure factor (Bluestein: up to 4N
/// complex values, twice).
fn observation_scratch(scene: &Loaded) -> u64 {
    use crate::observe::Quantity;
    let n = scene.run.kernel.sites as u64;
    let quantities = &scene.output.quantities;
    let segmented = quantities.iter().any(|q| {
        !matches!(
            q,
            Quantity::HMax
                | Quantity::Crest
                | Quantity::Trough
                | Quantity::Mean
                | Quantity::Roughness
                | Quantity::Flowing
                | Quantity::Mass
        )
    });
    let spectral = quantities.contains(&Quantity::WavelengthSpectral);
    (if segmented { 16 * n } else { 0 }) + if spectral { 160 * n } else { 0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A write that fails (here the rename, over a non-empty folder) leaves
    /// no temporary file, and the error names the file asked for.
    #[test]
    fn a_failed_atomic_write_leaves_no_temporary_and_names_its_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("inside"), "x").unwrap();
        let e = write_atomic(&path, b"rows").unwrap_err();
        assert!(matches!(&e, Error::Io { path: p, .. } if *p == path), "{e:?}");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, ["out.csv"], "the temporary file was left behind");
    }

    /// A symbolic link is written through (to a file that does not exist
    /// yet), not replaced by the rename.
    #[test]
    fn an_atomic_write_goes_through_a_symbolic_link() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("real")).unwrap();
        let link = dir.path().join("link.xml");
        std::os::unix::fs::symlink("real/j.xml", &link).unwrap();
        write_atomic(&link, b"rows").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced");
        assert_eq!(std::fs::read(dir.path().join("real/j.xml")).unwrap(), b"rows");
    }

    /// The check neither truncates an existing file nor leaves its probe,
    /// and takes a device as it is.
    #[test]
    fn checking_an_output_file_changes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let old = dir.path().join("old.txt");
        std::fs::write(&old, "keep").unwrap();
        check_output_file(&old).unwrap();
        check_output_file(&dir.path().join("new.txt")).unwrap();
        check_output_file(Path::new("/dev/null")).unwrap();
        assert_eq!(std::fs::read_to_string(&old).unwrap(), "keep");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, ["old.txt"], "the probe was left behind");
        let e = check_output_file(&old.join("x")).unwrap_err().to_string();
        assert!(e.contains("is not a folder"), "{e}");
    }
}
