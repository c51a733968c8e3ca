//! Sweeps: a base scene, axes of overrides and a range of seeds, expanded
//! into independent tasks that any runner can execute — this machine
//! (`ripples sweep run`), GNU parallel (`commands.txt`) or a Slurm job array
//! (`slurm.sh`) — and merged back into one table that does not depend on
//! which runner ran which task, or in which order they finished.
//!
//! A task is one `ripples run` of the base scene with its `--set`
//! overrides; its id (`t000042`) and seed depend only on the sweep file.
//! Its result is its run folder, `runs/<id>/`: the resolved scene, the
//! observables, the final state and its digest, and its provenance. A
//! result is accepted only when its resolved scene is the task's, its
//! digest is that of its final state, and its provenance names this build
//! (unless results of other builds are accepted).

pub mod file;
mod merge;
pub mod status;
pub mod suite;

pub use merge::{Merged, Problem, merge, suite_other_build, suite_record};

use crate::report::provenance::OtherBuilds;
use crate::report::{self, RunOptions};
use crate::scene::{self, Loaded, SceneError, Source};
use file::SweepFile;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Sweep files are small; larger ones are refused before parsing.
const MAX_FILE_BYTES: u64 = 1 << 20;
/// Tasks per sweep.
pub const MAX_TASKS: u64 = 1_000_000;

/// An expanded sweep, as `plan.yaml` stores it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub name: String,
    /// A bundled scene's name, or the base scene file's absolute path.
    pub scene: String,
    /// Axis key paths, in the file's order.
    pub axes: Vec<String>,
    pub quantities: Vec<String>,
    pub from_step: Option<u64>,
    pub tasks: Vec<Task>,
    /// A suite's work (`verify --plan-only`, `reproduce --plan-only`)
    /// instead of scene runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub suite: Option<Suite>,
}

/// Suites that can emit their work as a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Suite {
    /// One task per law; each writes its rows to `runs/<id>.yaml`.
    Verify,
    /// One task per figure group; each writes a figure folder `runs/<id>/`.
    Reproduce,
}

/// What a suite task records beside its output, to be matched to its task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuiteRecord {
    pub version: String,
    /// The task's arguments (without the output path).
    pub args: Vec<String>,
    /// The verification rows (verify tasks).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rows: Vec<RowRecord>,
    /// The build and run that wrote the rows (verify tasks; a figure
    /// group's folder has its own `provenance.yaml`). A record without it
    /// is of an unknown build, refused by merge unless other builds are
    /// accepted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provenance: Option<crate::report::provenance::Provenance>,
}

/// A verification row in a file: everything `verify --json` writes of it,
/// so a merged suite plan writes the same JSON as one process.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RowRecord {
    pub law: String,
    pub regime: String,
    pub measured: String,
    pub expected: String,
    pub verdict: String,
    #[serde(default)]
    pub reason: String,
    #[serde(default)]
    pub params: Vec<crate::verify::Param>,
    #[serde(default)]
    pub checks: Vec<crate::verify::Check>,
    #[serde(default)]
    pub seeds: Vec<u64>,
    #[serde(default)]
    pub seconds: f64,
}

impl From<&crate::verify::Row> for RowRecord {
    fn from(r: &crate::verify::Row) -> Self {
        RowRecord {
            law: r.law.into(),
            regime: r.regime.clone(),
            measured: r.measured.clone(),
            expected: r.expected.clone(),
            verdict: r.verdict.name().into(),
            reason: r.reason.clone(),
            params: r.params.clone(),
            checks: r.checks.clone(),
            seeds: r.seeds.clone(),
            seconds: r.seconds,
        }
    }
}

/// The record file of a reproduce task's folder.
pub const SUITE_RECORD: &str = "task.yaml";

/// A suite's work as a plan: one task per `(label, args)`; each task's
/// command is `ripples <args> <result path>`.
pub fn suite_plan(name: &str, suite: Suite, tasks: Vec<(String, Vec<String>)>) -> Plan {
    Plan {
        name: name.into(),
        scene: String::new(),
        axes: vec!["task".into()],
        quantities: Vec::new(),
        from_step: None,
        tasks: tasks
            .into_iter()
            .enumerate()
            .map(|(i, (label, args))| Task {
                id: format!("t{i:06}"),
                cell: i,
                values: vec![label],
                seed: 0,
                sets: Vec::new(),
                args,
            })
            .collect(),
        suite: Some(suite),
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Task {
    pub id: String,
    /// Index of the task's cell (its combination of axis values).
    pub cell: usize,
    /// The cell's axis values, as YAML.
    pub values: Vec<String>,
    pub seed: u64,
    /// `--set` overrides, in order: fixed, axes, observation, seed.
    pub sets: Vec<String>,
    /// A suite task's arguments (the command is `ripples <args> <result>`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub args: Vec<String>,
}

/// Errors of the sweep layer.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad sweep file (exit code 2).
    #[error("{0}")]
    Input(#[from] SceneError),
    #[error("{path}: {message}")]
    Folder { path: PathBuf, message: String },
    #[error(transparent)]
    Report(#[from] report::Error),
}

impl Error {
    pub fn is_input(&self) -> bool {
        match self {
            Error::Input(_) | Error::Folder { .. } => true,
            Error::Report(e) => e.is_input(),
        }
    }
}

fn folder(path: &Path, message: impl Into<String>) -> Error {
    Error::Folder { path: path.to_path_buf(), message: message.into() }
}

/// A YAML value inline (flow style), as a `--set` value.
fn flow(v: &serde_yaml::Value) -> String {
    use serde_yaml::Value;
    match v {
        Value::Sequence(s) => format!("[{}]", s.iter().map(flow).collect::<Vec<_>>().join(", ")),
        Value::Mapping(m) => {
            format!("{{{}}}", m.iter().map(|(k, v)| format!("{}: {}", flow(k), flow(v))).collect::<Vec<_>>().join(", "))
        }
        Value::Tagged(t) => flow(&t.value),
        Value::String(s) => flow_string(s),
        other => serde_yaml::to_string(other).map(|s| s.trim_end().to_owned()).unwrap_or_default(),
    }
}

/// A string plain when it reads back as the same string, else
/// double-quoted with escapes: never a block scalar, never a newline (one
/// command per line in `commands.txt`).
fn flow_string(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars().all(|c| c.is_ascii_alphanumeric() || "_-./".contains(c))
        && serde_yaml::from_str::<serde_yaml::Value>(s).ok() == Some(serde_yaml::Value::String(s.to_owned()));
    if plain {
        return s.to_owned();
    }
    let mut q = String::from('"');
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            '\t' => q.push_str("\\t"),
            c if c.is_control() => q.push_str(&format!("\\u{:04x}", c as u32)),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

/// Read, check and expand a sweep file.
pub fn load(path: &Path) -> Result<Plan, Error> {
    let origin = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|e| SceneError::new(&origin, None, format!("cannot read: {e}")))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(
            SceneError::new(&origin, None, format!("{} bytes; a sweep file is at most 1 MiB", meta.len())).into()
        );
    }
    let src = Source::read(path)?;
    scene::check_flow_depth(&src.origin, &src.text)?;
    let f: SweepFile = serde_yaml::from_str(&src.text).map_err(|e| scene::from_yaml(&src, &e))?;
    expand(&f, &src)
}

fn key_of<'a>(src: &Source, section: &str, k: &'a serde_yaml::Value) -> Result<&'a str, SceneError> {
    k.as_str().filter(|s| !s.is_empty()).ok_or_else(|| {
        SceneError::new(
            &src.origin,
            at(src, section),
            format!("{section}: keys must be scene key paths such as model.shift"),
        )
    })
}

fn at(src: &Source, path: &str) -> Option<(usize, usize)> {
    scene::locate::find(&src.text, path)
        .or_else(|| scene::locate::find(&src.text, path.split('.').next().unwrap_or("")))
}

fn expand(f: &SweepFile, src: &Source) -> Result<Plan, Error> {
    let err = |path: &str, msg: String| -> Error { SceneError::new(&src.origin, at(src, path), msg).into() };
    // The base scene: `bundled:NAME`, a file next to the sweep file, or a
    // bundled scene's name.
    let dir = src.dir.clone().unwrap_or_default();
    let file = dir.join(&f.scene);
    let named = f.scene.strip_prefix(crate::bundled::PREFIX);
    let (scene_ref, base) = if let Some(name) = named {
        match crate::bundled::find(name) {
            Some(b) => (b.name.to_owned(), b.source()),
            None => {
                let names: Vec<&str> = crate::bundled::ALL.iter().map(|b| b.name).collect();
                return Err(err(
                    "scene",
                    format!("scene: {:?}: no bundled scene of that name; allowed: {}", f.scene, names.join(", ")),
                ));
            }
        }
    } else if file.is_file() {
        let abs = std::fs::canonicalize(&file).unwrap_or(file);
        let base = Source::read(&abs).map_err(|e| err("scene", format!("scene: {e}")))?;
        (abs.display().to_string(), base)
    } else if let Some(b) = crate::bundled::find(&f.scene) {
        (b.name.to_owned(), b.source())
    } else {
        let names: Vec<&str> = crate::bundled::ALL.iter().map(|b| b.name).collect();
        return Err(err(
            "scene",
            format!(
                "scene: {:?} is neither a file (relative to the sweep file) nor a bundled scene; bundled: {}",
                f.scene,
                names.join(", ")
            ),
        ));
    };
    let mut fixed = Vec::new();
    for (k, v) in &f.set {
        let k = key_of(src, "set", k)?;
        reserved(src, "set", k)?;
        fixed.push((k.to_owned(), format!("{k}={}", flow(v))));
    }
    let mut axes: Vec<(String, Vec<String>)> = Vec::new();
    for (k, v) in &f.axes {
        let k = key_of(src, "axes", k)?;
        let values: Vec<String> = match v.as_sequence() {
            Some(s) if !s.is_empty() => s.iter().map(flow).collect(),
            _ => return Err(err(&format!("axes.{k}"), format!("axes.{k}: must be a non-empty list of values"))),
        };
        reserved(src, "axes", k)?;
        // A repeated value would plan the same cells twice, under two ids.
        // (Two spellings of one value, `2.0` and `2`, are found below, where
        // the cells are loaded.)
        if let Some(twice) = scene::first_repeat(&values) {
            return Err(err(&format!("axes.{k}"), format!("axes.{k}: the value {twice} is listed twice")));
        }
        // One key inside another (`model` and `model.shift`) would let one
        // override the other silently.
        let overlaps = |a: &str| a == k || a.starts_with(&format!("{k}.")) || k.starts_with(&format!("{a}."));
        if let Some(f) = fixed.iter().find(|f| overlaps(&f.0)) {
            return Err(err(
                &format!("axes.{k}"),
                format!("axes.{k}: overlaps `set` key {}; give it in one place", f.0),
            ));
        }
        if let Some(a) = axes.iter().find(|a| overlaps(&a.0)) {
            return Err(err(&format!("axes.{k}"), format!("axes.{k}: overlaps axis {}; give it in one place", a.0)));
        }
        axes.push((k.to_owned(), values));
    }
    let cells = axes.iter().try_fold(1u64, |n, a| n.checked_mul(a.1.len() as u64)).unwrap_or(u64::MAX);
    let total = cells.saturating_mul(f.seeds.count.0);
    if total > MAX_TASKS {
        return Err(err(
            "seeds",
            format!("{cells} cells × {} seeds = {total} tasks; allowed: at most {MAX_TASKS}", f.seeds.count.0),
        ));
    }
    if f.seeds.from.checked_add(f.seeds.count.0 - 1).is_none() {
        return Err(err("seeds.from", format!("seeds.from: {} + count overflows u64", f.seeds.from)));
    }
    let quantities: Vec<String> =
        f.keep.quantities.iter().map(|q| flow(&serde_yaml::to_value(q).expect("a name"))).collect();
    if quantities.is_empty() {
        return Err(err("keep.quantities", "keep.quantities: name at least one observable".into()));
    }
    let mut observe = vec![format!("observe.quantities=[{}]", quantities.join(", "))];
    if let Some(e) = f.keep.every {
        observe.push(format!("observe.every={}", e.0));
    }
    // Row-major: the first axis varies slowest.
    let values_of = |cell: usize| -> Vec<String> {
        let mut rest = cell;
        let mut values = vec![String::new(); axes.len()];
        for (i, a) in axes.iter().enumerate().rev() {
            values[i] = a.1[rest % a.1.len()].clone();
            rest /= a.1.len();
        }
        values
    };
    let sets_of = |values: &[String]| -> Vec<String> {
        let mut sets: Vec<String> = fixed.iter().map(|f| f.1.clone()).collect();
        sets.extend(axes.iter().zip(values).map(|(a, v)| format!("{}={v}", a.0)));
        sets.extend(observe.iter().cloned());
        sets
    };
    // Every cell is checked once, with its first seed (a seed cannot make a
    // scene invalid), and its resolved scene must be no other cell's.
    let first_of = |values: &[String], sets: &[String]| -> Result<Loaded, Error> {
        let mut first = sets.to_vec();
        first.push(format!("seed={}", f.seeds.from));
        check_cell(src, &base, &first, &fixed, &axes, values)
    };
    let mut scenes: std::collections::HashMap<u64, usize> = std::collections::HashMap::new();
    let mut tasks = Vec::with_capacity(total as usize);
    for cell in 0..cells as usize {
        let values = values_of(cell);
        let sets = sets_of(&values);
        let loaded = first_of(&values, &sets)?;
        let resolved = loaded.resolved_yaml();
        match scenes.entry(xxhash_rust::xxh3::xxh3_64(resolved.as_bytes())) {
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(cell);
            }
            std::collections::hash_map::Entry::Occupied(e) => {
                let earlier = values_of(*e.get());
                if first_of(&earlier, &sets_of(&earlier))?.resolved_yaml() == resolved {
                    return Err(same_scene(src, &axes, &earlier, &values));
                }
            }
        }
        if let Some(from) = f.keep.from_step.filter(|&from| from > loaded.run.steps) {
            let cell: Vec<String> = axes.iter().zip(&values).map(|(a, v)| format!("{}={v}", a.0)).collect();
            return Err(err(
                "keep.from_step",
                format!(
                    "keep.from_step: {from} is after the last step {} of the tasks{}; allowed: 0 to {}",
                    loaded.run.steps,
                    if cell.is_empty() { String::new() } else { format!(" (cell {})", cell.join(", ")) },
                    loaded.run.steps
                ),
            ));
        }
        for s in 0..f.seeds.count.0 {
            let seed = f.seeds.from + s;
            let mut sets = sets.clone();
            sets.push(format!("seed={seed}"));
            tasks.push(Task {
                id: format!("t{:06}", tasks.len()),
                cell,
                values: values.clone(),
                seed,
                sets,
                args: Vec::new(),
            });
        }
    }
    Ok(Plan {
        name: f.name.0.clone(),
        scene: scene_ref,
        axes: axes.into_iter().map(|a| a.0).collect(),
        quantities,
        from_step: f.keep.from_step,
        tasks,
        suite: None,
    })
}

/// Two cells that resolve to the same scene (one value in two spellings,
/// `2.0` and `2`, or two values the scene cannot tell apart) would plan the
/// same runs twice under two ids: the error names the first axis whose
/// values differ.
fn same_scene(src: &Source, axes: &[(String, Vec<String>)], a: &[String], b: &[String]) -> Error {
    let i = (0..axes.len()).find(|&i| a[i] != b[i]).unwrap_or(0);
    let k = &axes[i].0;
    SceneError::new(
        &src.origin,
        at(src, &format!("axes.{k}")),
        format!("axes.{k}: the values {} and {} give the same scene; list each value once", a[i], b[i]),
    )
    .into()
}

/// Keys the sweep itself sets in every task: the seed (the `seeds` block)
/// and what is observed (the `keep` block).
fn reserved(src: &Source, section: &str, k: &str) -> Result<(), SceneError> {
    let owner = match k.split('.').next() {
        Some("seed") => "seeds",
        Some("observe") => "keep",
        _ => return Ok(()),
    };
    Err(SceneError::new(
        &src.origin,
        at(src, &format!("{section}.{k}")),
        format!("{section}.{k}: the sweep sets {k} in every task; give it in the `{owner}` block"),
    ))
}

/// Load one cell; an error caused by an override is reported at that
/// override's key in the sweep file.
fn check_cell(
    src: &Source,
    base: &Source,
    sets: &[String],
    fixed: &[(String, String)],
    axes: &[(String, Vec<String>)],
    values: &[String],
) -> Result<Loaded, Error> {
    let e = match scene::load(base, sets) {
        Ok(l) => return Ok(l),
        Err(e) => e,
    };
    let culprit = |origin: &str| -> Option<String> {
        let set = origin.strip_prefix("--set ")?;
        let key = set.split_once('=')?.0;
        if fixed.iter().any(|f| f.0 == key) {
            return Some(format!("set.{key}"));
        }
        axes.iter().any(|a| a.0 == key).then(|| format!("axes.{key}"))
    };
    let path = culprit(&e.origin).unwrap_or_else(|| "scene".into());
    let cell: Vec<String> = axes.iter().zip(values).map(|(a, v)| format!("{}={v}", a.0)).collect();
    let what = if cell.is_empty() { String::new() } else { format!(" (cell {})", cell.join(", ")) };
    Err(SceneError::new(&src.origin, at(src, &path), format!("{path}{what}: {e}")).into())
}

impl Plan {
    /// The base scene with a task's overrides.
    pub fn load_task(&self, t: &Task) -> Result<Loaded, SceneError> {
        let src = match self.bundled() {
            Some(b) => b.source(),
            None => Source::read(Path::new(&self.scene))?,
        };
        scene::load(&src, &t.sets)
    }

    /// The base scene when it is bundled (a plan names a file by its
    /// absolute path).
    fn bundled(&self) -> Option<crate::bundled::Bundled> {
        crate::bundled::find(&self.scene).filter(|_| !Path::new(&self.scene).is_absolute())
    }

    /// The exact `ripples run` invocation of a task, quoted for a POSIX
    /// shell.
    pub fn command(&self, bin: &str, dir: &Path, t: &Task) -> String {
        if self.suite.is_some() {
            let mut args = vec![bin.to_owned()];
            args.extend(t.args.iter().cloned());
            args.push(self.result_path(dir, t).display().to_string());
            return args.iter().map(|a| shell_quote(a)).collect::<Vec<_>>().join(" ");
        }
        let scene = match self.bundled() {
            Some(b) => format!("{}{}", crate::bundled::PREFIX, b.name),
            None => self.scene.clone(),
        };
        let mut args = vec![bin.to_owned(), "run".into(), scene];
        for s in &t.sets {
            args.push("--set".into());
            args.push(s.clone());
        }
        args.push("--out".into());
        args.push(result_dir(dir, t).display().to_string());
        args.push("--force".into());
        args.iter().map(|a| shell_quote(a)).collect::<Vec<_>>().join(" ")
    }
}

pub fn result_dir(dir: &Path, t: &Task) -> PathBuf {
    dir.join("runs").join(&t.id)
}

impl Plan {
    /// Where a task's result goes: its run folder, or for a verify task
    /// its rows file.
    pub fn result_path(&self, dir: &Path, t: &Task) -> PathBuf {
        match self.suite {
            Some(Suite::Verify) => dir.join("runs").join(format!("{}.yaml", t.id)),
            _ => result_dir(dir, t),
        }
    }

    /// Whether a task's result is there and is this task's (and this
    /// build's, unless `other` accepts results of other builds): the checks
    /// of `merge`.
    pub fn verify(&self, dir: &Path, t: &Task, other: OtherBuilds) -> Result<(), Problem> {
        match self.suite {
            None => merge::check(self, dir, t, other).map(|_| ()),
            Some(_) => merge::suite_record(self, dir, t, other).map(|_| ()),
        }
    }

    pub fn done(&self, dir: &Path, t: &Task, other: OtherBuilds) -> bool {
        self.verify(dir, t, other).is_ok()
    }
}

/// `s` as one word for a POSIX shell.
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,".contains(c)) {
        s.to_owned()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// How the Slurm job array groups tasks.
#[derive(Clone, Copy, Debug)]
pub struct Slurm {
    /// Tasks per array element.
    pub per_element: usize,
    /// Array elements running at once (`%M`).
    pub max_running: usize,
}

pub const PLAN_FILE: &str = "plan.yaml";

/// Write the plan into `dir`: `plan.yaml`, `manifest.tsv` (id, cell, seed,
/// command), `commands.txt` (one command per line, for GNU parallel),
/// `slurm.sh` (a job array). An existing folder is reused only for the
/// same plan (so re-planning is harmless), unless `force`.
pub fn write(plan: &Plan, dir: &Path, bin: &str, slurm: Slurm, force: bool) -> Result<PathBuf, Error> {
    // Before creating it (as given) and after (through links).
    let no_percent = |p: &Path| match p.to_string_lossy().contains('%') {
        true => Err(folder(p, "contains '%', which Slurm reads as a filename pattern; choose another --out")),
        false => Ok(()),
    };
    no_percent(&std::path::absolute(dir).map_err(|e| folder(dir, e.to_string()))?)?;
    std::fs::create_dir_all(dir).map_err(|e| folder(dir, e.to_string()))?;
    let dir = std::fs::canonicalize(dir).map_err(|e| folder(dir, e.to_string()))?;
    no_percent(&dir)?;
    let text = serde_yaml::to_string(plan).expect("plans serialize");
    let plan_path = dir.join(PLAN_FILE);
    match std::fs::read_to_string(&plan_path) {
        Ok(old) if old != text && !force => {
            return Err(folder(
                &plan_path,
                "holds a different plan; use another --out or --force (results in runs/ are kept only where they still verify)",
            ));
        }
        Err(e) if e.kind() != std::io::ErrorKind::NotFound && !force => {
            return Err(folder(&plan_path, format!("cannot be read ({e}); use another --out or --force")));
        }
        _ => {}
    }
    let has_plan = std::fs::symlink_metadata(&plan_path).is_ok();
    if !has_plan && !force && std::fs::read_dir(&dir).map_err(|e| folder(&dir, e.to_string()))?.next().is_some() {
        return Err(folder(
            &dir,
            "is not empty and holds no plan (a plan that failed part-way leaves its other files); \
             use another --out or --force",
        ));
    }
    let mut manifest = String::from("task\tcell\tseed\tcommand\n");
    let mut commands = String::new();
    for t in &plan.tasks {
        let c = plan.command(bin, &dir, t);
        manifest.push_str(&format!("{}\t{}\t{}\t{c}\n", t.id, t.cell, t.seed));
        commands.push_str(&c);
        commands.push('\n');
    }
    let n = plan.tasks.len();
    let per = slurm.per_element.max(1);
    let elements = n.div_ceil(per).max(1);
    let slurm_sh = format!(
        "#!/bin/bash\n\
         # Generated by `ripples sweep plan`: {n} tasks of sweep {name}, {per} per array element.\n\
         # Submit from any folder: sbatch {dir}/slurm.sh   (the sweep folder must be on shared storage)\n\
         # Then: ripples sweep merge {dir}\n\
         #SBATCH --job-name={name}\n\
         #SBATCH --array=0-{last}%{max}\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={dir}/logs/slurm-%A_%a.out\n\
         set -uo pipefail\n\
         PER={per}\n\
         TOTAL={n}\n\
         first=$(( SLURM_ARRAY_TASK_ID * PER + 1 ))\n\
         last=$(( first + PER - 1 ))\n\
         if (( last > TOTAL )); then last=$TOTAL; fi\n\
         # A failing task does not stop the element's other tasks; the element fails if any did.\n\
         # Each task's output goes to {logs}/<task>.log, ending with its exit status.\n\
         [ -r {commands} ] || {{ echo \"cannot read {commands}\" >&2; exit 1; }}\n\
         rc=0\n\
         ran=0\n\
         while IFS= read -r cmd; do\n\
         \x20   id=$(printf 't%06d' $((first + ran - 1))); ran=$((ran + 1)); log={logs}/$id.log\n\
         \x20   bash -c \"$cmd\" </dev/null >\"$log\" 2>&1; code=$?\n\
         \x20   echo \"{end}$code (Slurm job ${{SLURM_ARRAY_JOB_ID:-?}}_${{SLURM_ARRAY_TASK_ID}} on ${{SLURMD_NODENAME:-?}})\" >>\"$log\"\n\
         \x20   echo \"$id: exit status $code (log: $log)\"\n\
         \x20   (( code == 0 )) || rc=1\n\
         done < <(sed -n \"${{first}},${{last}}p\" {commands})\n\
         if (( ran != last - first + 1 )); then echo \"read $ran commands, expected $((last - first + 1))\" >&2; exit 1; fi\n\
         exit $rc\n",
        name = plan.name,
        dir = shell_quote(&dir.display().to_string()),
        last = elements - 1,
        max = slurm.max_running.max(1),
        commands = shell_quote(&dir.join("commands.txt").display().to_string()),
        logs = shell_quote(&dir.join("logs").display().to_string()),
        end = status::log::EXIT,
    );
    // `plan.yaml` is written last, so a folder with a plan has every file of
    // it: the old plan goes first (even the same one: `--bin` and the Slurm
    // settings are not in it), and a plan that fails part-way (a full disk)
    // leaves none, so the next plan there needs `--force`.
    if has_plan {
        std::fs::remove_file(&plan_path).map_err(|e| folder(&plan_path, e.to_string()))?;
    }
    std::fs::create_dir_all(dir.join("runs")).map_err(|e| folder(&dir, e.to_string()))?;
    std::fs::create_dir_all(dir.join("logs")).map_err(|e| folder(&dir, e.to_string()))?;
    for (name, body) in
        [("manifest.tsv", &manifest), ("commands.txt", &commands), ("slurm.sh", &slurm_sh), (PLAN_FILE, &text)]
    {
        report::write_atomic(&dir.join(name), body.as_bytes())?;
    }
    Ok(dir)
}

/// Read a planned sweep folder.
pub fn open(dir: &Path) -> Result<Plan, Error> {
    let p = dir.join(PLAN_FILE);
    let text = std::fs::read_to_string(&p)
        .map_err(|e| folder(&p, format!("{e}; plan the sweep first (ripples sweep plan SWEEP --out DIR)")))?;
    let plan: Plan = serde_yaml::from_str(&text).map_err(|e| folder(&p, format!("not a sweep plan: {e}")))?;
    plan.check().map_err(|m| folder(&p, format!("not a sweep plan: {m}; plan the sweep again")))?;
    Ok(plan)
}

impl Plan {
    /// What `write` guarantees, checked again on reading: an edited or
    /// damaged plan cannot send results outside `runs/` or confuse merge.
    fn check(&self) -> Result<(), String> {
        file::check_name(&self.name)?;
        if self.tasks.is_empty() || self.tasks.len() as u64 > MAX_TASKS {
            return Err(format!("{} tasks; allowed: 1 to {MAX_TASKS}", self.tasks.len()));
        }
        let mut cell = 0;
        for (i, t) in self.tasks.iter().enumerate() {
            let why = if t.id != format!("t{i:06}") {
                Some(format!("id {:?}, expected t{i:06}", t.id))
            } else if !(t.cell == cell || (i > 0 && t.cell == cell + 1)) {
                Some(format!("cell {} after cell {cell}", t.cell))
            } else if t.values.len() != self.axes.len() {
                Some(format!("{} axis values for {} axes", t.values.len(), self.axes.len()))
            } else if self.suite.is_some() == t.args.is_empty() || self.suite.is_some() != t.sets.is_empty() {
                // Suite tasks have arguments and no overrides; scene tasks the reverse.
                Some("arguments that do not fit the plan's kind".into())
            } else {
                None
            };
            if let Some(why) = why {
                return Err(format!("task {i}: {why}"));
            }
            cell = t.cell;
        }
        if self.suite.is_none() {
            if self.quantities.is_empty() {
                return Err("no quantities".into());
            }
            if self.bundled().is_none() && !Path::new(&self.scene).is_absolute() {
                return Err(format!("scene {:?} is neither bundled nor an absolute path", self.scene));
            }
        }
        Ok(())
    }
}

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
