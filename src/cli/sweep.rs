//! `ripples sweep`: plan a sweep into tasks, run them here, merge results.

use super::InputError;
use clap::{Args, Subcommand};
use indicatif::ProgressBar;
use ripples::sweep::{self, Shard, Slurm};
use std::path::PathBuf;

#[derive(Args)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: SweepCommand,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Expand a sweep file into DIR: plan.yaml, manifest.tsv, commands.txt
    /// (for GNU parallel) and slurm.sh (a job array).
    Plan {
        /// The sweep file.
        sweep: PathBuf,
        /// The sweep folder.
        #[arg(long)]
        out: PathBuf,
        /// The `ripples` the commands call [default: this executable].
        #[arg(long, value_name = "PATH")]
        bin: Option<String>,
        /// Tasks per Slurm array element.
        #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..))]
        per_element: u64,
        /// Slurm array elements running at once.
        #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u64).range(1..))]
        max_running: u64,
        /// Replace a different plan in DIR.
        #[arg(long)]
        force: bool,
    },
    /// Run the planned tasks on this machine, skipping those whose results
    /// already verify (so an interrupted sweep resumes).
    Run {
        dir: PathBuf,
        /// Tasks at once, one thread each [default: all cores].
        #[arg(long)]
        jobs: Option<usize>,
        /// Only shard K of M (tasks whose index is K−1 modulo M), e.g. 1/2.
        #[arg(long, value_name = "K/M")]
        shard: Option<String>,
    },
    /// Verify every task's result and write merged.csv (one row per task)
    /// and summary.csv (per cell: means and 95% CIs).
    Merge {
        dir: PathBuf,
        /// Merge the results that exist even if some tasks are missing.
        #[arg(long)]
        partial: bool,
    },
}

pub fn sweep(a: SweepArgs) -> anyhow::Result<()> {
    match a.command {
        SweepCommand::Plan { sweep, out, bin, per_element, max_running, force } => {
            let plan = sweep::load(&sweep).map_err(wrap)?;
            let bin = match bin {
                Some(b) => b,
                None => std::env::current_exe()?.display().to_string(),
            };
            let slurm = Slurm { per_element: per_element as usize, max_running: max_running as usize };
            let dir = sweep::write(&plan, &out, &bin, slurm, force).map_err(wrap)?;
            let cells = plan.tasks.last().map_or(0, |t| t.cell + 1);
            println!("planned {} tasks ({cells} cells) of sweep {} in {}", plan.tasks.len(), plan.name, dir.display());
            println!("  here:          ripples sweep run {}", dir.display());
            println!("  GNU parallel:  parallel -j 2 --joblog {0}/logs/parallel.log < {0}/commands.txt", dir.display());
            println!("  Slurm:         sbatch {}/slurm.sh", dir.display());
            println!("  then:          ripples sweep merge {}", dir.display());
            Ok(())
        }
        SweepCommand::Run { dir, jobs, shard } => {
            let plan = sweep::open(&dir).map_err(wrap)?;
            let jobs = super::run::threads(jobs)?;
            let shard = match shard {
                None => Shard { k: 1, m: 1 },
                Some(s) => parse_shard(&s)?,
            };
            let bar = ProgressBar::new(plan.tasks.len().div_ceil(shard.m) as u64);
            let r = sweep::run_local(&plan, &dir, jobs, shard, &|| bar.inc(1));
            bar.finish_and_clear();
            println!(
                "ran {}, skipped {} (already done), failed {}, {jobs} at a time",
                r.ran,
                r.skipped,
                r.failed.len()
            );
            for (id, why) in &r.failed {
                eprintln!("  {id}: {why}");
            }
            if r.failed.is_empty() { Ok(()) } else { anyhow::bail!("{} tasks failed", r.failed.len()) }
        }
        SweepCommand::Merge { dir, partial } => {
            let plan = sweep::open(&dir).map_err(wrap)?;
            let m = sweep::merge(&plan, &dir);
            for (id, why) in &m.bad {
                eprintln!("  {id}: {why}");
            }
            if !m.bad.is_empty() {
                anyhow::bail!(
                    "{} results do not match their tasks (listed above); rerun them with ripples sweep run",
                    m.bad.len()
                );
            }
            if !m.missing.is_empty() {
                let shown: Vec<&str> = m.missing.iter().take(20).map(String::as_str).collect();
                let more =
                    if m.missing.len() > 20 { format!(" and {} more", m.missing.len() - 20) } else { String::new() };
                eprintln!("missing: {}{more}", shown.join(" "));
                if !partial {
                    anyhow::bail!(
                        "{} of {} tasks have no result; run them, or merge with --partial",
                        m.missing.len(),
                        plan.tasks.len()
                    );
                }
            }
            let dir = std::fs::canonicalize(&dir)?;
            for (name, body) in [("merged.csv", &m.tasks_csv), ("summary.csv", &m.summary_csv)] {
                ripples::report::write_atomic(&dir.join(name), body.as_bytes())?;
            }
            println!(
                "merged {} of {} tasks into {}/merged.csv and summary.csv",
                plan.tasks.len() - m.missing.len(),
                plan.tasks.len(),
                dir.display()
            );
            Ok(())
        }
    }
}

/// Sweep errors keep their exit code: bad input is 2.
fn wrap(e: sweep::Error) -> anyhow::Error {
    if e.is_input() { InputError(e.to_string()).into() } else { e.into() }
}

fn parse_shard(s: &str) -> anyhow::Result<Shard> {
    let bad = || InputError(format!("--shard {s}: expected K/M with 1 ≤ K ≤ M, e.g. 1/2"));
    let (k, m) = s.split_once('/').ok_or_else(bad)?;
    let (k, m): (usize, usize) = (k.parse().map_err(|_| bad())?, m.parse().map_err(|_| bad())?);
    if k == 0 || m == 0 || k > m {
        return Err(bad().into());
    }
    Ok(Shard { k, m })
}
