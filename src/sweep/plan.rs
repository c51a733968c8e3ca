//! The plan folder: `plan.yaml`, `manifest.tsv`, `commands.txt` for GNU
//! parallel and `slurm.sh` for a job array, and where each task's result
//! goes.

use super::{Error, MAX_TASKS, Plan, Suite, Task, file, folder, status};
use crate::report::lock::{self, Lock};
use crate::report::manifest::{self, Manifest, Scope};
use crate::scene::{self, Loaded, SceneError, Source};
use std::path::{Path, PathBuf};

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
            // A result that is done is kept (another runner finished it).
            args.push(SKIP_IF_DONE.into());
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
        // A result that verifies is kept (another runner finished it); one
        // that does not is replaced.
        args.push("--force".into());
        args.push(SKIP_IF_DONE.into());
        args.iter().map(|a| shell_quote(a)).collect::<Vec<_>>().join(" ")
    }
}

/// The flag of every task's command: keep a result that is done.
pub const SKIP_IF_DONE: &str = "--skip-if-done";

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
/// The files `sweep plan` writes (`plan.yaml` last); the sweep folder's
/// manifest lists them, and every command that reads the plan checks them.
pub const PLAN_FILES: [&str; 4] = ["manifest.tsv", "commands.txt", "slurm.sh", PLAN_FILE];
/// What merges write beside the plan (listed in the manifest with it).
pub const MERGE_FILES: [&str; 8] = [
    "merged.csv",
    "summary.csv",
    crate::report::provenance::FILE,
    "verify.tsv",
    "junit.xml",
    "verify.json",
    "conform.json",
    "conform.xml",
];
/// The folder of the sweep folder's lock files.
pub const LOCKS: &str = "locks";

/// Take the lock of a planned sweep folder's own files (the plan, the
/// merge outputs), which `sweep merge` holds, and remove what a killed
/// holder left (temporary files). A folder without a plan is refused as
/// [`open`] refuses it, touching nothing.
pub fn lock_folder(dir: &Path) -> Result<Lock, Error> {
    no_plan(dir)?;
    lock_planned(dir)
}

/// Refuse a folder without a plan.
fn no_plan(dir: &Path) -> Result<(), Error> {
    let p = dir.join(PLAN_FILE);
    match std::fs::metadata(&p) {
        Ok(_) => Ok(()),
        Err(e) => Err(folder(&p, format!("{e}; plan the sweep first (ripples sweep plan SWEEP --out DIR)"))),
    }
}

/// [`lock_folder`] for a folder being planned.
fn lock_planned(dir: &Path) -> Result<Lock, Error> {
    let locks = dir.join(LOCKS);
    std::fs::create_dir_all(&locks).map_err(|e| folder(&locks, e.to_string()))?;
    let l = Lock::acquire(&locks.join("folder.lock"), dir)?;
    manifest::remove_temporaries(dir)?;
    Ok(l)
}

/// Take the lock of the runner of `shard` (`sweep run`): one runner per
/// shard, while runners of other shards may run beside it.
pub fn lock_runner(dir: &Path, shard: super::Shard) -> Result<Lock, Error> {
    no_plan(dir)?;
    let locks = dir.join(LOCKS);
    std::fs::create_dir_all(&locks).map_err(|e| folder(&locks, e.to_string()))?;
    Ok(Lock::acquire(&locks.join(format!("run-{}-of-{}.lock", shard.k, shard.m)), dir)?)
}

/// The lock a task's writer holds (`runs/<id>.lock`, beside its result).
pub fn task_lock(plan: &Plan, dir: &Path, t: &Task) -> PathBuf {
    lock::beside(&plan.result_path(dir, t))
}

/// Who runs something in `dir` now (a runner, or a task's process).
fn live_writers(dir: &Path) -> Vec<String> {
    let locks = [dir.join(LOCKS), dir.join("runs")];
    let files = locks.iter().filter_map(|d| std::fs::read_dir(d).ok()).flatten().flatten().map(|e| e.path());
    files
        .filter(|p| p.extension().is_some_and(|x| x == "lock") && !p.ends_with("folder.lock"))
        .filter_map(|p| Lock::held_by(&p))
        .collect()
}

/// Write a merge's outputs beside the plan, listed with it in the folder's
/// manifest: together or not at all ([`manifest::commit`]). The caller
/// holds the folder's lock ([`lock_folder`]) and has read the plan.
pub fn write_outputs(dir: &Path, files: &[(&str, &[u8])]) -> Result<(), Error> {
    let mut m = Manifest::read(dir).map_err(Error::Plan)?;
    for name in MERGE_FILES {
        m.remove(name);
    }
    Ok(manifest::commit(dir, m, files)?)
}

/// The merge outputs in `dir`, each matching the folder's manifest (none
/// there: an empty list); a mismatch names the file (a merge killed while
/// it renamed its files into place, or a file changed since).
pub fn check_outputs(dir: &Path) -> Result<Vec<&'static str>, manifest::Mismatch> {
    let m = Manifest::read(dir)?;
    let mut found = Vec::new();
    for name in MERGE_FILES {
        if m.contains(name) {
            m.read_file(dir, name)?;
            found.push(name);
        } else if dir.join(name).exists() {
            return Err(manifest::Mismatch::Unlisted { path: dir.join(name), manifest: dir.join(manifest::FILE) });
        }
    }
    Ok(found)
}

/// `p` as UTF-8 text, which the commands and `slurm.sh` name it by.
fn utf8(p: &Path) -> Result<&str, Error> {
    p.to_str().ok_or_else(|| {
        folder(p, "is not UTF-8 text, which commands.txt and slurm.sh cannot name exactly; choose another --out")
    })
}

/// Write the plan into `dir`: `plan.yaml`, `manifest.tsv` (id, cell, seed,
/// command), `commands.txt` (one command per line, for GNU parallel),
/// `slurm.sh` (a job array), and the folder's manifest, together. An
/// existing folder is reused only for the same plan (so re-planning is
/// harmless: merge outputs that still verify are kept), unless `force`,
/// and never while a runner or task runs there.
pub fn write(plan: &Plan, dir: &Path, bin: &str, slurm: Slurm, force: bool) -> Result<PathBuf, Error> {
    // Before creating it (as given) and after (through links).
    let no_percent = |p: &Path| match utf8(p)?.contains('%') {
        true => Err(folder(p, "contains '%', which Slurm reads as a filename pattern; choose another --out")),
        false => Ok(()),
    };
    no_percent(&std::path::absolute(dir).map_err(|e| folder(dir, e.to_string()))?)?;
    std::fs::create_dir_all(dir).map_err(|e| folder(dir, e.to_string()))?;
    let dir = std::fs::canonicalize(dir).map_err(|e| folder(dir, e.to_string()))?;
    no_percent(&dir)?;
    let empty =
        std::fs::read_dir(&dir).map_err(|e| folder(&dir, e.to_string()))?.flatten().all(|e| e.file_name() == LOCKS);
    let _lock = lock_planned(&dir)?;
    if let Some(who) = live_writers(&dir).first() {
        return Err(folder(&dir, format!("is being run ({who}); plan here again once it has finished")));
    }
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
    let same_plan = std::fs::read_to_string(&plan_path).is_ok_and(|old| old == text);
    if !has_plan && !force && !empty {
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
    // More tasks per element than there are tasks is one element of them all.
    let per = slurm.per_element.clamp(1, n.max(1));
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
    // Merge outputs stay only where they are this plan's and verify.
    let old = Manifest::read(&dir).ok();
    let mut listed = Manifest::new(Scope::Listed);
    for name in MERGE_FILES {
        let kept = old.as_ref().filter(|_| same_plan).and_then(|m| m.read_file(&dir, name).ok());
        match kept {
            Some(bytes) => listed.insert(name, manifest::hash(&bytes)).expect("a plain name"),
            None if dir.join(name).is_file() => {
                std::fs::remove_file(dir.join(name)).map_err(|e| folder(&dir.join(name), e.to_string()))?
            }
            None => {}
        }
    }
    // The plan files and the manifest are written together, `plan.yaml`
    // and the manifest last, so a folder with a plan has every file of it:
    // the old plan goes first (even the same one: `--bin` and the Slurm
    // settings are not in it), and a plan that fails part-way (a full disk)
    // leaves none, so the next plan there needs `--force`.
    for old in [manifest::FILE, PLAN_FILE] {
        if std::fs::symlink_metadata(dir.join(old)).is_ok() {
            std::fs::remove_file(dir.join(old)).map_err(|e| folder(&dir.join(old), e.to_string()))?;
        }
    }
    std::fs::create_dir_all(dir.join("runs")).map_err(|e| folder(&dir, e.to_string()))?;
    std::fs::create_dir_all(dir.join("logs")).map_err(|e| folder(&dir, e.to_string()))?;
    let bodies = [&manifest, &commands, &slurm_sh, &text];
    let files: Vec<(&str, &[u8])> = PLAN_FILES.iter().zip(bodies).map(|(n, b)| (*n, b.as_bytes())).collect();
    manifest::commit(&dir, listed, &files)?;
    Ok(dir)
}

/// Read a planned sweep folder: its plan files must be those `sweep plan`
/// wrote (the folder's manifest), and the plan must hold together.
pub fn open(dir: &Path) -> Result<Plan, Error> {
    no_plan(dir)?;
    let p = dir.join(PLAN_FILE);
    let m = Manifest::read(dir).map_err(Error::Plan)?;
    let mut plan_bytes = Vec::new();
    for name in PLAN_FILES {
        let bytes = m.read_file(dir, name).map_err(Error::Plan)?;
        if name == PLAN_FILE {
            plan_bytes = bytes;
        }
    }
    let text = String::from_utf8(plan_bytes).map_err(|e| folder(&p, format!("not a sweep plan: {e}")))?;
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
                self.label_disagrees(t, i.checked_sub(1).map(|p| &self.tasks[p]))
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

    /// Why a task's labels (its axis values, its seed, its cell) are not
    /// what its overrides run, if they are not: the merged table labels a
    /// result by them, and its result is checked against its overrides.
    fn label_disagrees(&self, t: &Task, before: Option<&Task>) -> Option<String> {
        if self.suite.is_some() {
            return (!t.args.contains(&t.values[0]))
                .then(|| format!("label {:?} is not in its arguments", t.values[0]));
        }
        if let Some((axis, v)) = self.axes.iter().zip(&t.values).find(|(a, v)| !t.sets.contains(&format!("{a}={v}"))) {
            return Some(format!("axis value {axis} = {v} is not among its overrides"));
        }
        if t.sets.last() != Some(&format!("seed={}", t.seed)) {
            return Some(format!("seed {} is not its last override", t.seed));
        }
        if !t.sets.contains(&format!("observe.quantities=[{}]", self.quantities.join(", "))) {
            return Some("it does not observe the plan's quantities".into());
        }
        let (prev, rest) = (before?, t.sets.len() - 1);
        let same_cell = prev.sets.len() == t.sets.len() && prev.sets[..rest] == t.sets[..rest];
        match (t.cell == prev.cell, same_cell) {
            (true, false) => Some(format!("cell {} with other overrides than the task before", t.cell)),
            (false, true) => Some(format!("cell {} with the overrides of cell {}", t.cell, prev.cell)),
            _ => None,
        }
    }
}
