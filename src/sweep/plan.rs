//! The plan folder: `plan.yaml`, `manifest.tsv`, `commands.txt` for GNU
//! parallel and `slurm.sh` for a job array, and where each task's result
//! goes.

use super::{Error, MAX_TASKS, Plan, Suite, Task, file, folder, status};
use crate::report;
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
