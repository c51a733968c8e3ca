//! `ripples run`, `ripples resume` and the no-argument default run.

use super::InputError;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ripples::lattice::digest_hex;
use ripples::report::{self, Outcome, RunOptions};
use ripples::scene;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Args)]
pub struct RunArgs {
    /// A scene file, or the name of a bundled scene (see `ripples scenes`).
    scene: String,
    /// Output folder [default: out/<scene name>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads; the results do not depend on it [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Override a scene value, e.g. --set model.shift=4 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Replace the output folder (or an interrupted run's OUT.partial);
    /// also run a run folder's scene.yaml that no longer matches its
    /// manifest, as a new scene.
    #[arg(long)]
    force: bool,
    /// Leave OUT as it is (exit 0) when it already holds this run's
    /// finished result, written by this build (its manifest verifies and
    /// its scene is this scene); the commands of a sweep pass it, so that
    /// no runner repeats a task another has finished.
    #[arg(long, conflicts_with = "replicas")]
    skip_if_done: bool,
    /// Write a checkpoint into OUT.partial every K steps (see `ripples resume`).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    checkpoint_every: Option<u64>,
    /// Run the scene as an ensemble of K replicas (replica-parallel, seeds
    /// derived from the scene's seed): writes replicas.csv (final digest and
    /// quantities per replica) and ensemble.csv (means with 95 % intervals).
    /// Tracers, profiles and the space–time image are single-run outputs
    /// and are not computed.
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..=1_000_000),
          conflicts_with = "checkpoint_every")]
    replicas: Option<u64>,
    /// Refuse scenes whose estimated memory exceeds this (e.g. 512M, 8G);
    /// the cgroup limit and half the available memory still apply when smaller
    /// [default: the smaller of those two].
    #[arg(long, value_name = "BYTES", value_parser = parse_bytes)]
    memory_limit: Option<u64>,
}

#[derive(Args)]
pub struct ResumeArgs {
    /// The interrupted run's output folder (or its OUT.partial folder).
    out: PathBuf,
    /// Worker threads; the results do not depend on it [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Replace a non-empty OUT when the run finishes (as the interrupted
    /// `run --force` would have); without it such an OUT is refused.
    #[arg(long)]
    force: bool,
    /// Continue a checkpoint written by another build (another version or
    /// commit) of ripples; without it such a checkpoint is refused. The
    /// finished folder's provenance.yaml records every build that ran it.
    #[arg(long)]
    accept_other_build: bool,
}

pub fn run(a: RunArgs) -> anyhow::Result<()> {
    let src = super::scene_source(&a.scene, Some(a.force))?;
    let loaded = scene::load(&src, &a.set)?;
    let out = a.out.unwrap_or_else(|| Path::new("out").join(&loaded.scene.name.0));
    let threads = threads(a.threads)?;
    if let Some(k) = a.replicas {
        let at_once = (k as usize).min(threads) as u64;
        let need = report::ensemble_memory(&loaded, k, at_once);
        report::guard(need, 1, a.memory_limit, "lower --replicas or --threads, or the lattice")?;
        return ensemble(&loaded, &out, k as usize, threads, a.force);
    }
    let lock = if a.skip_if_done {
        let lock = report::OutDir::lock(&out)?;
        if report::holds_run(&out, &loaded) {
            say!("kept {}: it holds this run's result already (--skip-if-done)", out.display());
            return Ok(());
        }
        Some(lock)
    } else {
        None
    };
    // The resource guard: refuse before allocating anything.
    report::guard_memory(&loaded, a.checkpoint_every.is_some(), a.memory_limit)?;
    execute(&loaded, &out, threads, a.force, a.checkpoint_every, lock)
}

fn ensemble(loaded: &scene::Loaded, out: &Path, replicas: usize, threads: usize, force: bool) -> anyhow::Result<()> {
    report::OutDir::check_target(out, force)?;
    let stop = interrupt_flag()?;
    let bar = progress_bar(replicas as u64, &loaded.scene.name.0, "replicas");
    let s = match report::execute_ensemble(loaded, out, replicas, threads, force, &stop, &|| bar.inc(1)) {
        Err(report::Error::Stopped) => {
            bar.finish_and_clear();
            eprintln!("{}", report::Error::Stopped);
            return Err(Interrupted.into());
        }
        r => r?,
    };
    bar.finish_and_clear();
    say!("wrote {} (ensemble.csv, manifest-sha256.txt, provenance.yaml, replicas.csv, scene.yaml)", s.out.display());
    say!(
        "{} replicas of {} steps on {} sites, {threads} thread(s)",
        s.replicas,
        loaded.run.steps,
        loaded.run.kernel.sites
    );
    say!("ensemble digest: {}", digest_hex(s.digest()));
    Ok(())
}

/// `ripples` with no arguments: the default bundled scene into
/// `out/<name>`, replacing the previous default run.
pub fn default_scene() -> anyhow::Result<()> {
    let b = ripples::bundled::find(ripples::bundled::DEFAULT).expect("the default scene is bundled");
    let loaded = scene::load(&b.source(), &[])?;
    let out = Path::new("out").join(&loaded.scene.name.0);
    eprintln!("running the default scene `{}` (see `ripples --help` for more)", b.name);
    execute(&loaded, &out, threads(None)?, true, None, None)
}

pub fn resume(a: ResumeArgs) -> anyhow::Result<()> {
    let threads = threads(a.threads)?;
    let stop = interrupt_flag()?;
    let bar = progress_bar(0, "resume", "steps");
    let other = report::provenance::OtherBuilds::accept(a.accept_other_build);
    let outcome = report::resume(
        &a.out,
        a.force,
        threads,
        other,
        &mut |why| bar.suspend(|| eprintln!("note: continuing a run of another build: it was {why}")),
        &mut |t| bar.set_position(t),
        &stop,
    )?;
    bar.finish_and_clear();
    report_outcome(outcome)
}

/// More worker threads than this is a typo, not a machine.
const MAX_THREADS: usize = 1024;

pub fn threads(arg: Option<usize>) -> anyhow::Result<usize> {
    workers(arg, "--threads")
}

/// Like [`threads`], for an option of another name (`--jobs`).
pub fn workers(arg: Option<usize>, flag: &str) -> anyhow::Result<usize> {
    match arg {
        Some(t) if t == 0 || t > MAX_THREADS => {
            Err(InputError(format!("{flag} {t}: allowed: 1..={MAX_THREADS}")).into())
        }
        Some(t) => Ok(t),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

pub(super) fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (num, mult) = match t.chars().last() {
        Some('K' | 'k') => (&t[..t.len() - 1], 1u64 << 10),
        Some('M' | 'm') => (&t[..t.len() - 1], 1 << 20),
        Some('G' | 'g') => (&t[..t.len() - 1], 1 << 30),
        Some('T' | 't') => (&t[..t.len() - 1], 1 << 40),
        _ => (t, 1),
    };
    num.parse::<u64>()
        .ok()
        .and_then(|n| n.checked_mul(mult))
        .ok_or_else(|| format!("{s:?}: allowed: a byte count with an optional K, M, G or T suffix, e.g. 512M"))
}

/// A flag set by SIGINT: the run stops at the next step boundary.
fn interrupt_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    ctrlc::set_handler(move || s.store(true, Ordering::Relaxed))?;
    Ok(stop)
}

fn progress_bar(len: u64, name: &str, unit: &str) -> ProgressBar {
    let bar = ProgressBar::new(len).with_style(
        ProgressStyle::with_template(&format!("{{spinner}} {{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{eta}})"))
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(name.to_owned());
    bar
}

fn execute(
    loaded: &scene::Loaded,
    out: &Path,
    threads: usize,
    force: bool,
    every: Option<u64>,
    lock: Option<report::lock::Lock>,
) -> anyhow::Result<()> {
    if lock.is_none() {
        report::OutDir::check_target(out, force)?;
    }
    let stop = interrupt_flag()?;
    let bar = progress_bar(loaded.run.steps, &loaded.scene.name.0, "steps");
    let outcome = report::execute(
        loaded,
        RunOptions {
            out,
            threads,
            force,
            checkpoint_every: every,
            progress: &mut |t| bar.set_position(t),
            stop: &stop,
            lock,
        },
    )?;
    bar.finish_and_clear();
    report_outcome(outcome)
}

fn report_outcome(outcome: Outcome) -> anyhow::Result<()> {
    match outcome {
        Outcome::Finished(summary) => {
            let files: std::collections::BTreeSet<String> = std::fs::read_dir(&summary.out)?
                .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
                .collect();
            say!("wrote {} ({})", summary.out.display(), files.into_iter().collect::<Vec<_>>().join(", "));
            let s = &summary.state;
            say!("{} steps on {} sites, mass {}, flowing {}", s.step, s.sites(), s.mass(), s.flowing());
            say!("digest: {}", digest_hex(summary.digest));
            Ok(())
        }
        Outcome::Interrupted { step, out } => {
            // A run with --force into a non-empty OUT replaces it at the end;
            // its resume must say so too.
            let replaces = std::fs::read_dir(&out).is_ok_and(|mut d| d.next().is_some());
            eprintln!(
                "interrupted at step {step}; checkpoint in {}; continue with: ripples resume {}{}",
                report::partial_path(&out).display(),
                out.display(),
                if replaces { " --force (it replaces the folder there when it finishes)" } else { "" }
            );
            Err(Interrupted.into())
        }
    }
}

/// A run stopped by SIGINT (exit code 130, as shells report SIGINT).
#[derive(Debug, thiserror::Error)]
#[error("interrupted")]
pub struct Interrupted;
