//! `ripples reproduce`: the paper's figures.

use clap::Args;
use indicatif::ProgressBar;
use std::path::PathBuf;

#[derive(Args)]
pub struct ReproduceArgs {
    /// Output folder.
    #[arg(long, default_value = "out/reproduce")]
    out: PathBuf,
    /// Replace the output folder if it exists.
    #[arg(long)]
    force: bool,
    /// Replicas per curve of figs. 8 and 10.
    #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u64).range(2..))]
    replicas: u64,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
}

pub fn reproduce(a: ReproduceArgs) -> anyhow::Result<()> {
    let threads = super::run::threads(a.threads)?;
    ripples::report::OutDir::check_target(&a.out, a.force)?;
    let bar = ProgressBar::new_spinner();
    let (out, figs) = ripples::report::reproduce::reproduce(&a.out, a.force, threads, a.replicas as usize, &mut |m| {
        bar.set_message(format!("computing {m}"));
        bar.tick()
    })?;
    bar.finish_and_clear();
    println!("wrote {}", out.display());
    for f in figs {
        let files: Vec<String> =
            f.files.iter().map(|p| p.file_name().unwrap_or_default().to_string_lossy().into_owned()).collect();
        println!("  {:<6} {} ({})", f.name, f.caption, files.join(", "));
    }
    Ok(())
}
