//! `ripples check DIR`: a result folder, an interrupted run or a whole
//! sweep checked against what it records of itself (manifests, the
//! checkpoint), as `git fsck` checks a repository or a BagIt validator a
//! bag. Exit code 0 when everything verifies, 2 when something does not.

use super::InputError;
use ripples::report::lock::{self, Lock};
use ripples::report::manifest::{self, Manifest};
use ripples::report::{self, provenance::OtherBuilds};
use ripples::sweep::{self, Problem};
use std::path::Path;

pub fn check(dir: &Path, sets: &[String], memory_limit: Option<u64>) -> anyhow::Result<()> {
    if !sets.is_empty() || memory_limit.is_some() {
        return Err(InputError(format!(
            "{} is a folder: --set and --memory-limit apply to a scene, not to a result",
            dir.display()
        ))
        .into());
    }
    if let Some(who) = Lock::held_by(&lock::beside(dir)).or_else(|| Lock::held_by(&lock::beside(&target_of(dir)))) {
        eprintln!("note: {} is being written ({who}): what is checked may change meanwhile", dir.display());
    }
    if dir.join(sweep::PLAN_FILE).exists() {
        return sweep_folder(dir);
    }
    let target = target_of(dir);
    if target != dir {
        return interrupted(dir, &target);
    }
    result(dir)
}

/// The run folder whose partial folder `dir` is, or `dir`.
fn target_of(dir: &Path) -> std::path::PathBuf {
    match dir.file_name().and_then(|n| n.to_str()).and_then(|n| n.strip_suffix(".partial")) {
        Some(stem) if !stem.is_empty() => dir.with_file_name(stem),
        _ => dir.to_path_buf(),
    }
}

fn result(dir: &Path) -> anyhow::Result<()> {
    let verified = Manifest::read(dir).and_then(|m| m.verify(dir, &[]).map(|v| (m.scope, v.files)));
    match verified {
        Ok((scope, n)) => {
            let what = match scope {
                manifest::Scope::Folder => "every file of the folder",
                manifest::Scope::Listed => "the files it lists",
            };
            say!("ok: {}: {n} files match {} ({what})", dir.display(), manifest::FILE);
            Ok(())
        }
        Err(manifest::Mismatch::NoManifest { .. }) if report::partial_path(dir).is_dir() => Err(InputError(format!(
            "{} has no {}: it is not a finished result; its run was interrupted (ripples check {})",
            dir.display(),
            manifest::FILE,
            report::partial_path(dir).display()
        ))
        .into()),
        Err(m) => Err(report::Error::Manifest(m).into()),
    }
}

fn interrupted(partial: &Path, target: &Path) -> anyhow::Result<()> {
    let r = report::check_interrupted(target)?;
    say!(
        "ok: {}: an interrupted run at step {} of {}; its checkpoint, scene and the profile rows before it \
         verify; continue it with: ripples resume {}",
        partial.display(),
        r.step,
        r.steps,
        target.display()
    );
    if let Some(why) = r.other_build {
        say!("note: its checkpoint was {why}: resume needs --accept-other-build");
    }
    Ok(())
}

fn sweep_folder(dir: &Path) -> anyhow::Result<()> {
    use rayon::prelude::*;
    let plan = sweep::open(dir).map_err(super::sweep_error)?;
    say!("plan:    {} match the folder's manifest", sweep::PLAN_FILES.join(", "));
    let results: Vec<Result<(), Problem>> =
        plan.tasks.par_iter().map(|t| plan.verify(dir, t, OtherBuilds::Refuse)).collect();
    let (mut ok, mut absent, mut bad, mut other) = (0, 0, Vec::new(), Vec::new());
    for (t, r) in plan.tasks.iter().zip(results) {
        match r {
            Ok(()) => ok += 1,
            Err(Problem::Missing) => absent += 1,
            Err(Problem::Bad(why)) => bad.push((&t.id, why)),
            Err(Problem::OtherBuild(why)) => other.push((&t.id, why)),
        }
    }
    say!(
        "results: {} tasks: {ok} verify, {} do not, {} of another build, {absent} have none yet",
        plan.tasks.len(),
        bad.len(),
        other.len()
    );
    for (id, why) in bad.iter().take(20) {
        say!("  bad    {id}: {why}");
    }
    for (id, why) in other.iter().take(20) {
        say!("  other  {id}: {why}");
    }
    let mut problems = bad.len();
    match sweep::check_outputs(dir) {
        Ok(names) if names.is_empty() => say!("merged:  nothing merged yet"),
        Ok(names) => say!("merged:  {} match the folder's manifest", names.join(", ")),
        Err(e) => {
            say!("merged:  {e}");
            problems += 1;
        }
    }
    let figures = dir.join("figures");
    if figures.is_dir() {
        match Manifest::read(&figures).and_then(|m| m.verify(&figures, &[])) {
            Ok(v) => say!("figures: {} files match figures/{}", v.files, manifest::FILE),
            Err(e) => {
                say!("figures: {e}");
                problems += 1;
            }
        }
    }
    if problems > 0 {
        return Err(
            InputError(format!("{}: {problems} of its results do not verify (listed above)", dir.display())).into()
        );
    }
    say!("ok: {}", dir.display());
    Ok(())
}
