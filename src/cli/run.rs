//! `ripples run` and the no-argument default run.

use super::{InputError, source};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use ripples::lattice::digest_hex;
use ripples::report::{self, RunOptions};
use ripples::scene;
use std::path::{Path, PathBuf};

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
    /// Replace the output folder if it exists and is not empty.
    #[arg(long)]
    force: bool,
}

pub fn run(a: RunArgs) -> anyhow::Result<()> {
    let src = source(&a.scene)?;
    let loaded = scene::load(&src, &a.set)?;
    let out = a.out.unwrap_or_else(|| Path::new("out").join(&loaded.scene.name.0));
    let threads = match a.threads {
        Some(0) => return Err(InputError("--threads 0: allowed: 1 or more".into()).into()),
        Some(t) => t,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    execute(&loaded, &out, threads, a.force)
}

/// `ripples` with no arguments: the default bundled scene into
/// `out/<name>`, replacing the previous default run.
pub fn default_scene() -> anyhow::Result<()> {
    let b = ripples::bundled::find(ripples::bundled::DEFAULT).expect("the default scene is bundled");
    let loaded = scene::load(&b.source(), &[])?;
    let out = Path::new("out").join(&loaded.scene.name.0);
    eprintln!("running the default scene `{}` (see `ripples --help` for more)", b.name);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    execute(&loaded, &out, threads, true)
}

fn execute(loaded: &scene::Loaded, out: &Path, threads: usize, force: bool) -> anyhow::Result<()> {
    report::OutDir::check_target(out, force)?;
    let steps = loaded.run.steps;
    let bar = ProgressBar::new(steps).with_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {pos}/{len} steps ({eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(loaded.scene.name.0.clone());
    let summary = report::execute(loaded, RunOptions { out, threads, force, progress: &mut |t| bar.set_position(t) })?;
    bar.finish_and_clear();
    let files: Vec<String> = std::fs::read_dir(&summary.out)?
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    println!("wrote {} ({})", summary.out.display(), files.join(", "));
    println!(
        "{} steps on {} sites, mass {}, flowing {}",
        summary.state.step,
        summary.state.sites(),
        summary.state.mass(),
        summary.state.flowing()
    );
    println!("digest: {}", digest_hex(summary.digest));
    Ok(())
}
