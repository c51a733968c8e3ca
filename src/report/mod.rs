//! Outputs of a run, written at the boundary: the run folder, its CSV files
//! and the space–time image. The step loop sees only [`Probe`]s.

mod outdir;
mod probes;
pub mod spacetime;

pub use outdir::OutDir;

use crate::engine::{self, Probe, Simulation};
use crate::lattice::State;
use crate::observe::Quantity;
use crate::scene::Loaded;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a scene asks to record, in core form.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputSpec {
    pub observe_every: u64,
    pub quantities: Vec<Quantity>,
    pub profiles_every: Option<u64>,
    pub spacetime_every: Option<u64>,
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path} exists and is not empty; choose another --out or pass --force to replace it")]
    OutputExists { path: PathBuf },
    #[error("{path} exists and is not a folder")]
    OutputNotDir { path: PathBuf },
    #[error("cannot start {threads} worker threads: {source}")]
    Threads { threads: usize, source: rayon::ThreadPoolBuildError },
}

impl Error {
    /// Whether the user asked for something impossible (exit code 2)
    /// rather than the machine failing (exit code 1).
    pub fn is_input(&self) -> bool {
        matches!(self, Error::OutputExists { .. } | Error::OutputNotDir { .. })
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
    /// Called after every step with the step number.
    pub progress: &'a mut dyn FnMut(u64),
}

/// The result of a completed run (its folder is in place).
pub struct Summary {
    pub state: State,
    pub digest: u64,
    pub out: PathBuf,
}

/// Run `scene` and write its folder: everything goes into a temporary
/// sibling folder that is renamed into place only when complete.
pub fn execute(scene: &Loaded, opt: RunOptions) -> Result<Summary, Error> {
    let dir = OutDir::create(opt.out, opt.force)?;
    let pool = engine::pool(opt.threads).map_err(|source| Error::Threads { threads: opt.threads, source })?;
    let mut sim = Simulation::new(&scene.run, pool);
    let spec = &scene.output;

    write_file(&dir.path().join("scene.yaml"), scene.resolved_yaml().as_bytes())?;
    let mut obs = probes::Observables::new(spec.observe_every, spec.quantities.clone());
    let mut profiles = match spec.profiles_every {
        Some(every) => Some(probes::Profiles::create(&dir.path().join("profiles.csv"), every)?),
        None => None,
    };
    let mut st = spec.spacetime_every.map(|every| spacetime::Recorder::new(every, scene.run.kernel.sites));
    {
        let mut list: Vec<&mut dyn Probe> = vec![&mut obs];
        if let Some(p) = profiles.as_mut() {
            list.push(p);
        }
        if let Some(s) = st.as_mut() {
            list.push(s);
        }
        sim.run_to(scene.run.steps, &mut list, opt.progress);
    }
    write_file(&dir.path().join("observables.csv"), obs.to_csv().as_bytes())?;
    if let Some(p) = profiles {
        p.finish()?;
    }
    if let Some(s) = st {
        s.write_png(&dir.path().join("spacetime.png"))?;
    }
    write_file(&dir.path().join("final.csv"), final_csv(&sim.state).as_bytes())?;
    let out = dir.commit()?;
    let digest = sim.state.digest();
    Ok(Summary { state: sim.state, digest, out })
}

fn final_csv(s: &State) -> String {
    let mut out = String::with_capacity(16 * s.sites() + 32);
    out.push_str("site,height,flowing\n");
    for (i, (h, n)) in s.h.iter().zip(&s.n).enumerate() {
        use std::fmt::Write;
        let _ = writeln!(out, "{i},{h},{n}");
    }
    out
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let mut f = std::fs::File::create(path).map_err(io(path))?;
    f.write_all(bytes).map_err(io(path))?;
    f.sync_all().map_err(io(path))
}
