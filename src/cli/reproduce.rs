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
    #[arg(long, default_value_t = 6, value_parser = clap::value_parser!(u64).range(2..=1_000_000))]
    replicas: u64,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Only these figures (fig4, fig5, fig6, fig8, fig9, fig10, models;
    /// fig8 and fig10 share their runs, as the group fig8-10), or
    /// `readings`: the quick suite under every update order and the
    /// per-grain sampler as a forest figure (about two minutes on 2 cores;
    /// made only when asked for).
    #[arg(long, value_delimiter = ',', value_name = "GROUPS")]
    only: Vec<String>,
    /// Write the work as a sweep into DIR (one task per figure group) to
    /// run elsewhere: ripples sweep run|merge DIR, GNU parallel or Slurm.
    #[arg(long, value_name = "DIR")]
    plan_only: Option<PathBuf>,
    /// As a sweep task: do nothing when the output folder already holds
    /// this task's figures, written by this build.
    #[arg(long, conflicts_with = "plan_only")]
    skip_if_done: bool,
}

pub fn reproduce(a: ReproduceArgs) -> anyhow::Result<()> {
    if a.skip_if_done && super::suite_task_done(&a.out, "--out") {
        return Ok(());
    }
    use ripples::report::reproduce::{DEFAULT_GROUPS, group_of};
    let mut only: Vec<&str> = Vec::new();
    for g in &a.only {
        let Some(group) = group_of(g) else {
            return Err(super::InputError(format!(
                "--only: unknown figure {g:?}; allowed: fig4, fig5, fig6, fig8, fig9, fig10, models, readings (fig8-10 is fig8 and fig10)"
            ))
            .into());
        };
        if !only.contains(&group) {
            only.push(group);
        }
    }
    if let Some(dir) = &a.plan_only {
        let groups: Vec<&str> = if only.is_empty() { DEFAULT_GROUPS.to_vec() } else { only.clone() };
        let tasks = groups
            .iter()
            .map(|g| {
                let args = [
                    "reproduce",
                    "--only",
                    g,
                    "--replicas",
                    &a.replicas.to_string(),
                    "--threads",
                    "1",
                    "--force",
                    "--out",
                ];
                (g.to_string(), args.iter().map(|s| s.to_string()).collect())
            })
            .collect();
        return super::plan_suite("reproduce", ripples::sweep::Suite::Reproduce, tasks, dir, a.force);
    }
    let threads = super::run::threads(a.threads)?;
    ripples::report::OutDir::check_target(&a.out, a.force)?;
    let bar = ProgressBar::new_spinner();
    // What wrote the folder, so a sweep can match it to its task.
    let record = ripples::sweep::SuiteRecord {
        version: ripples::VERSION.to_owned(),
        args: super::args_without_value_of("--out"),
        rows: Vec::new(),
        provenance: None,
    };
    let (out, figs) = ripples::report::reproduce::reproduce(
        &a.out,
        a.force,
        threads,
        a.replicas as usize,
        (!only.is_empty()).then_some(&only[..]),
        &[(ripples::sweep::SUITE_RECORD, serde_yaml::to_string(&record)?.into_bytes())],
        &mut |m| {
            bar.set_message(format!("computing {m}"));
            bar.tick()
        },
    )?;
    bar.finish_and_clear();
    say!("wrote {}", out.display());
    for f in figs {
        let files: Vec<String> =
            f.files.iter().map(|p| p.file_name().unwrap_or_default().to_string_lossy().into_owned()).collect();
        say!("  {:<6} {} ({})", f.name, f.caption, files.join(", "));
    }
    Ok(())
}
