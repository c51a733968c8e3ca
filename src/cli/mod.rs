//! Argument parsing, dispatch and exit codes: 0 success, 2 bad input
//! (scene, `--set`, arguments, output folder), 1 any other failure.

/// `println!` that returns a failed write (a full disk) instead of
/// panicking. The enclosing function returns `anyhow::Result`.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*).map_err($crate::cli::Stdout)?;
    }};
}

/// `print!` in the manner of [`say!`].
macro_rules! say_part {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*).map_err($crate::cli::Stdout)?;
    }};
}

mod bench;
mod check_folder;
mod compare;
mod conform;
mod cost;
mod progress;
mod reproduce;
mod run;
mod sweep;
mod verify;

use clap::{Parser, Subcommand};
use ripples::scene::{self, SceneError, Source};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "ripples", version = ripples::report::provenance::BUILD_LINE, about = "Seed-deterministic aeolian ripple model (Bagnoli-Fanelli-Sguanci) and its verification suite", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene and write its outputs into a folder.
    Run(run::RunArgs),
    /// Continue an interrupted run from its last checkpoint.
    Resume(run::ResumeArgs),
    /// Validate a scene (with overrides) without running it; or, given a
    /// folder, verify a result or a whole sweep against its manifests.
    Check {
        /// A scene file, or the name of a bundled scene; or a result folder
        /// (run, resume, replicas, reproduce, cost), an interrupted run's
        /// DIR.partial, or a sweep folder.
        scene: String,
        /// Override a scene value, e.g. --set model.shift=4 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Apply `run`'s memory guard with this limit (e.g. 512M, 8G)
        /// [default: the smallest of the cgroup limit and half the available memory].
        #[arg(long, value_name = "BYTES", value_parser = run::parse_bytes)]
        memory_limit: Option<u64>,
    },
    /// List the bundled scenes, or print one to start a new scene from.
    Scenes {
        /// Print this bundled scene's YAML (e.g. `ripples scenes --show
        /// shallow-bed > my-bed.yaml`).
        #[arg(long, value_name = "NAME")]
        show: Option<String>,
    },
    /// Compare update orders on one scene, with CIs and paired differences.
    Compare(compare::CompareArgs),
    /// Regenerate the paper's figures (PNG and the CSV behind each).
    Reproduce(reproduce::ReproduceArgs),
    /// Run the statistical acceptance suite (the paper's laws).
    Verify(verify::VerifyArgs),
    /// Parameter sweeps as independent tasks: plan, run here, merge.
    Sweep(sweep::SweepArgs),
    /// Time the kernels on the benchmark fixture (ns per site-update).
    Bench(bench::BenchArgs),
    /// What accuracy costs in time: CI width vs run size, update-order cost vs effect.
    Cost(cost::CostArgs),
    /// The conformance kit: hold another implementation of the models
    /// (Python, C++, GPU …) against this reference.
    Conform(conform::ConformArgs),
}

/// `1 thread`, `2 threads`.
pub(crate) fn threads_word(n: usize) -> String {
    if n == 1 { "1 thread".to_owned() } else { format!("{n} threads") }
}

/// A write to stdout failed (exit code 1). A closed pipe never gets here:
/// `main` restores SIGPIPE's default action, which ends the process quietly.
#[derive(Debug, thiserror::Error)]
#[error("cannot write to stdout")]
pub struct Stdout(#[source] pub std::io::Error);

/// An error the user can fix by changing what they asked for (exit 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

pub fn main() -> ExitCode {
    ripples::report::provenance::start_clock();
    // Every argument is recorded as text (provenance.yaml, lock files, the
    // commands of a sweep): one that is not UTF-8 cannot be kept exactly,
    // and would name another file there.
    if let Some((i, a)) = std::env::args_os().enumerate().skip(1).find(|(_, a)| a.to_str().is_none()) {
        eprintln!(
            "error: argument {i}, {a:?}, is not UTF-8 text; ripples records its arguments as text \
             (provenance.yaml, the commands of a sweep), which cannot name it exactly: rename it"
        );
        return ExitCode::from(2);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        None => run::default_scene(),
        Some(Command::Run(args)) => run::run(args),
        Some(Command::Resume(args)) => run::resume(args),
        Some(Command::Check { scene, set, memory_limit }) if std::path::Path::new(&scene).is_dir() => {
            check_folder::check(std::path::Path::new(&scene), &set, memory_limit)
        }
        Some(Command::Check { scene, set, memory_limit }) => check(&scene, &set, memory_limit),
        Some(Command::Verify(args)) => verify::verify(args),
        Some(Command::Compare(args)) => compare::compare(args),
        Some(Command::Reproduce(args)) => reproduce::reproduce(args),
        Some(Command::Sweep(args)) => sweep::sweep(args),
        Some(Command::Bench(args)) => bench::bench(args),
        Some(Command::Cost(args)) => cost::cost(args),
        Some(Command::Conform(args)) => conform::conform(args),
        Some(Command::Scenes { show }) => match show {
            Some(name) => show_scene(&name),
            None => list_scenes(),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<run::Interrupted>().is_some() => ExitCode::from(130),
        Err(e) => {
            eprintln!("error: {e:#}");
            if is_input(&e) { ExitCode::from(2) } else { ExitCode::from(1) }
        }
    }
}

fn is_input(e: &anyhow::Error) -> bool {
    e.downcast_ref::<SceneError>().is_some()
        || e.downcast_ref::<InputError>().is_some()
        || e.downcast_ref::<ripples::report::Error>().is_some_and(|r| r.is_input())
        || e.downcast_ref::<ripples::kit::Error>().is_some_and(|k| k.is_input())
}

/// A scene argument: an existing file, else a bundled scene's name;
/// `bundled:NAME` is always the bundled scene. A result folder's scene
/// must still be the scene its run recorded (see [`scene_source`]).
pub fn source(arg: &str) -> anyhow::Result<Source> {
    scene_source(arg, None)
}

/// [`source`]; a scene file in a result folder (`DIR/scene.yaml`, beside
/// its manifest) that is no longer the scene its run recorded would not
/// repeat that run: refused, or with `force` (`Some(true)`: `run --force`)
/// read as a new scene, saying so. `None`: the command has no `--force`.
pub fn scene_source(arg: &str, force: Option<bool>) -> anyhow::Result<Source> {
    let named = arg.strip_prefix(ripples::bundled::PREFIX);
    let path = PathBuf::from(arg);
    if named.is_none() && path.exists() {
        // The checks of a scene file (a folder, its size, UTF-8) first; what
        // is run is the bytes checked against the manifest.
        Source::read(&path)?;
        let bytes = std::fs::read(&path).map_err(|e| InputError(format!("{arg}: {e}")))?;
        if let Err(m) = ripples::report::scene_of_result(&path, &bytes) {
            let dir = path.parent().map(|d| d.display().to_string()).unwrap_or_default();
            if force != Some(true) {
                let or_force = if force.is_some() { ", or pass --force" } else { "" };
                return Err(InputError(format!(
                    "{m}; it no longer repeats the run of {dir}: to run it as a new scene, copy it out of \
                     the folder{or_force}"
                ))
                .into());
            }
            eprintln!("note: {m}; running it as a new scene, not as a repeat of the run of {dir}");
        }
        return Ok(Source::from_bytes(&path, bytes)?);
    }
    if let Some(b) = ripples::bundled::find(named.unwrap_or(arg)) {
        return Ok(b.source());
    }
    let names: Vec<&str> = ripples::bundled::ALL.iter().map(|b| b.name).collect();
    if named.is_some() {
        let name = named.unwrap_or(arg);
        return Err(InputError(format!(
            "{arg}: no bundled scene of that name{}; allowed: {}",
            ripples::bundled::did_you_mean(name),
            names.join(", ")
        ))
        .into());
    }
    Err(InputError(format!(
        "{arg}: no such scene file, and no bundled scene of that name{} (bundled: {})",
        ripples::bundled::did_you_mean(arg),
        names.join(", ")
    ))
    .into())
}

fn check(arg: &str, sets: &[String], memory_limit: Option<u64>) -> anyhow::Result<()> {
    let src = source(arg)?;
    let loaded = scene::load(&src, sets)?;
    // The same guard as `run`, so that `check` passes only what `run` starts.
    let limit = ripples::report::guard_memory(&loaded, false, memory_limit)?;
    let s = &loaded.scene;
    say!(
        "ok: {} ({} sites, {} steps, order {}, seed {})",
        s.name.0,
        s.lattice.sites.0,
        s.steps,
        loaded.run.kernel.order.name(),
        s.seed
    );
    say!(
        "memory: about {}, within the limit of {:.1} MiB ({})",
        ripples::report::memory(&loaded, false),
        limit.bytes as f64 / (1u64 << 20) as f64,
        limit.what
    );
    Ok(())
}

fn show_scene(name: &str) -> anyhow::Result<()> {
    let name = name.strip_prefix(ripples::bundled::PREFIX).unwrap_or(name);
    let Some(b) = ripples::bundled::find(name) else {
        let names: Vec<&str> = ripples::bundled::ALL.iter().map(|b| b.name).collect();
        return Err(InputError(format!(
            "--show: no bundled scene {name:?}{}; allowed: {}",
            ripples::bundled::did_you_mean(name),
            names.join(", ")
        ))
        .into());
    };
    say_part!("{}", b.text);
    Ok(())
}

fn list_scenes() -> anyhow::Result<()> {
    let width = ripples::bundled::ALL.iter().map(|b| b.name.len()).max().unwrap_or(0);
    for b in ripples::bundled::ALL {
        let mark = if b.name == ripples::bundled::DEFAULT { " (default)" } else { "" };
        say!("{:width$}  {}{mark}", b.name, b.description());
    }
    Ok(())
}

/// Write a suite's work (`verify --plan-only`, `reproduce --plan-only`)
/// as a sweep: one process per task, one Slurm array element per task.
pub fn plan_suite(
    name: &str,
    suite: ripples::sweep::Suite,
    tasks: Vec<(String, Vec<String>)>,
    dir: &std::path::Path,
    force: bool,
) -> anyhow::Result<()> {
    let plan = ripples::sweep::suite_plan(name, suite, tasks);
    let bin = sweep::this_executable()?;
    let dir = ripples::sweep::write(&plan, dir, &bin, ripples::sweep::Slurm { per_element: 1, max_running: 64 }, force)
        .map_err(sweep_error)?;
    say!("planned {} tasks of {name} in {}", plan.tasks.len(), dir.display());
    print_hints(&dir)?;
    Ok(())
}

/// How to run a planned folder, as commands to paste.
fn print_hints(dir: &std::path::Path) -> anyhow::Result<()> {
    let q = |p: std::path::PathBuf| ripples::sweep::shell_quote(&p.display().to_string());
    let d = q(dir.to_path_buf());
    say!("  here:          ripples sweep run {d}");
    say!(
        "  GNU parallel:  parallel -j 2 --joblog {} < {}",
        q(dir.join("logs/parallel.log")),
        q(dir.join("commands.txt"))
    );
    say!("  Slurm:         sbatch {}", q(dir.join("slurm.sh")));
    say!("  then:          ripples sweep merge {d}");
    Ok(())
}

/// Sweep errors keep their exit code: bad input is 2.
pub fn sweep_error(e: ripples::sweep::Error) -> anyhow::Error {
    if e.is_input() { InputError(ripples::report::error_chain(&e)).into() } else { e.into() }
}

/// `--skip-if-done` of a suite task whose result goes to `result` (given
/// as the value of `flag`): true, after saying so, when that result is
/// there and done, so the task need not run again.
pub fn suite_task_done(result: &std::path::Path, flag: &str) -> bool {
    let done = ripples::sweep::suite::task_done(result, &args_without_value_of(flag));
    if done {
        eprintln!("kept {}: it holds this task's result already (--skip-if-done)", result.display());
    }
    done
}

/// The arguments of this process, without the value of `flag` (the output
/// path), as a suite task's record names them.
pub fn args_without_value_of(flag: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut skip = false;
    for a in std::env::args().skip(1) {
        if std::mem::take(&mut skip) {
            continue;
        }
        // How a task is run is not what it is.
        if a == ripples::sweep::SKIP_IF_DONE {
            continue;
        }
        if a == flag {
            skip = true;
        } else if a.starts_with(&format!("{flag}=")) {
            out.push(flag.to_owned());
            continue;
        }
        out.push(a);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    /// Every subcommand, positional argument and option says what it is in
    /// `--help` (an argument without a doc comment shows an empty line).
    #[test]
    fn every_argument_and_subcommand_has_help_text() {
        fn walk(cmd: &clap::Command, path: &str, missing: &mut Vec<String>) {
            for arg in cmd.get_arguments() {
                let id = arg.get_id().as_str();
                if id == "help" || id == "version" {
                    continue;
                }
                if arg.get_help().is_none_or(|h| h.to_string().trim().is_empty()) {
                    missing.push(format!("{path} {id}"));
                }
            }
            for sub in cmd.get_subcommands() {
                let here = format!("{path} {}", sub.get_name());
                if sub.get_about().is_none_or(|h| h.to_string().trim().is_empty()) && sub.get_name() != "help" {
                    missing.push(here.clone());
                }
                walk(sub, &here, missing);
            }
        }
        let mut missing = Vec::new();
        walk(&Cli::command(), "ripples", &mut missing);
        assert!(missing.is_empty(), "without help text: {missing:?}");
    }
}
