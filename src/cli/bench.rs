//! `ripples bench`: a quick self-timed table of the benchmark cases
//! (`ripples::bench`), machine-readable for trend tracking, and the
//! fixed-work mode `ci/perf-check` counts instructions of.

use super::InputError;
use clap::Args;
use ripples::bench::{self, CASES, Case};
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct BenchArgs {
    /// Also write the table as JSON (with the version, commit and CPU).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Only these cases (comma-separated; `ripples bench --list` names them).
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    cases: Vec<String>,
    /// List the cases and exit.
    #[arg(long)]
    list: bool,
    /// Start from this fixture (a `final.csv`) instead of building it.
    #[arg(long, value_name = "FILE")]
    fixture: Option<PathBuf>,
    /// Build the fixture, write it to FILE (as `final.csv`) and exit.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["fixture", "json", "count_steps"])]
    write_fixture: Option<PathBuf>,
    /// Instead of timing, run exactly K steps of each case (inside
    /// `ripples::bench::measured_steps`, for an instruction counter).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    count_steps: Option<u64>,
    /// Timed samples per case; the table shows their median.
    #[arg(long, default_value_t = 7, value_parser = clap::value_parser!(u64).range(3..=1000))]
    samples: u64,
}

#[derive(Serialize)]
struct Report {
    ripples_version: &'static str,
    commit: String,
    cpu: String,
    cores: usize,
    fixture: String,
    cases: Vec<Timing>,
}

#[derive(Serialize)]
pub struct Timing {
    case: &'static str,
    /// Site-updates per step (all replicas of an ensemble case).
    site_updates_per_step: usize,
    threads: usize,
    steps_per_sample: u64,
    samples: u64,
    /// Median over samples.
    pub ns_per_site_update: f64,
    pub ns_per_site_update_min: f64,
    ms_per_step: f64,
}

pub fn bench(a: BenchArgs) -> anyhow::Result<()> {
    if a.list {
        for c in CASES {
            println!("{:<30} N = {:>7}, {} thread(s)", c.name, c.sites(), c.threads);
        }
        return Ok(());
    }
    let cases = select(&a.cases)?;
    if let Some(path) = &a.write_fixture {
        ripples::report::write_final(path, &bench::fixture())?;
        println!("wrote the fixture ({} sites, {} steps) to {}", bench::SITES, bench::FIXTURE_STEPS, path.display());
        return Ok(());
    }
    let fixture = match &a.fixture {
        Some(p) => {
            let s = ripples::report::read_final(p, bench::FIXTURE_STEPS).map_err(InputError)?;
            if s.sites() != bench::SITES {
                return Err(InputError(format!(
                    "{}: {} sites; the fixture has {}",
                    p.display(),
                    s.sites(),
                    bench::SITES
                ))
                .into());
            }
            s
        }
        None => bench::fixture(),
    };
    if let Some(k) = a.count_steps {
        for c in &cases {
            let mut work = c.work(&fixture)?;
            bench::measured_steps(&mut work, k);
            println!("{}\t{}\t{}", c.name, c.site_updates_per_step(), ripples::lattice::digest_hex(work.digest()));
        }
        return Ok(());
    }
    let timings = time(&cases, &fixture, a.samples)?;
    println!(
        "{:<30} {:>8} {:>7} {:>10} {:>10} {:>10}",
        "case", "updates", "threads", "ns median", "ns best", "ms/step"
    );
    for t in &timings {
        println!(
            "{:<30} {:>8} {:>7} {:>10.2} {:>10.2} {:>10.3}",
            t.case, t.site_updates_per_step, t.threads, t.ns_per_site_update, t.ns_per_site_update_min, t.ms_per_step
        );
    }
    print_ratios(&timings);
    if let Some(path) = &a.json {
        let r = Report {
            ripples_version: ripples::VERSION,
            commit: commit(),
            cpu: cpu_model(),
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            fixture: format!(
                "N = {}, R = 32, S = 8, beta_e = beta_d = 1, flat 20 +- 2 after {} synchronous steps, seed {}",
                bench::SITES,
                bench::FIXTURE_STEPS,
                bench::FIXTURE_SEED
            ),
            cases: timings,
        };
        ripples::report::write_atomic(path, serde_json::to_string_pretty(&r)?.as_bytes())?;
    }
    Ok(())
}

fn select(names: &[String]) -> anyhow::Result<Vec<Case>> {
    if names.is_empty() {
        return Ok(CASES.to_vec());
    }
    names
        .iter()
        .map(|n| {
            bench::find(n).ok_or_else(|| {
                let all: Vec<&str> = CASES.iter().map(|c| c.name).collect();
                InputError(format!("--cases: unknown case {n:?}; allowed: {}", all.join(", "))).into()
            })
        })
        .collect()
}

/// Median and minimum over `samples` runs of enough steps to take about
/// 0.1 s each (counted in a first run). Every sample starts again from the
/// fixture, so each one times the same steps: a case whose bed keeps
/// changing (a window other than the fixture's) is not timed on a bed that
/// drifts from sample to sample. The cases' samples are taken in turn
/// (case 1, case 2, …, case 1, …), so a busy spell of a shared machine
/// slows every case alike and the ratios between cases stay meaningful.
pub fn time(cases: &[Case], fixture: &ripples::lattice::State, samples: u64) -> anyhow::Result<Vec<Timing>> {
    let mut works = Vec::new();
    for c in cases {
        let mut work = c.work(fixture)?;
        let start = Instant::now();
        let mut steps = 0u64;
        while start.elapsed() < Duration::from_millis(100) {
            bench::measured_steps(&mut work, 1);
            steps += 1;
        }
        works.push((steps, Vec::new()));
    }
    for _ in 0..samples {
        for (c, (steps, per)) in cases.iter().zip(works.iter_mut()) {
            let mut work = c.work(fixture)?;
            let t = Instant::now();
            bench::measured_steps(&mut work, *steps);
            per.push(t.elapsed().as_secs_f64() / *steps as f64);
        }
    }
    Ok(cases
        .iter()
        .zip(works)
        .map(|(c, (steps, mut per))| {
            per.sort_by(f64::total_cmp);
            let median = per[per.len() / 2];
            let n = c.site_updates_per_step() as f64;
            Timing {
                case: c.name,
                site_updates_per_step: c.site_updates_per_step(),
                threads: c.threads,
                steps_per_sample: steps,
                samples,
                ns_per_site_update: median * 1e9 / n,
                ns_per_site_update_min: per[0] * 1e9 / n,
                ms_per_step: median * 1e3,
            }
        })
        .collect())
}

/// The issue-4 targets as ratios measured in this one run.
/// From the best samples: on a shared machine the fastest of several
/// interleaved samples is the least disturbed estimate of each case's cost
/// (the medians are in the table and the JSON).
fn print_ratios(t: &[Timing]) {
    let get = |name: &str| t.iter().find(|x| x.case == name).map(|x| x.ns_per_site_update_min);
    let Some(sync) = get("synchronous") else { return };
    println!();
    println!("ratios from the best sample of each case (ns per site-update):");
    println!("synchronous, 1 thread: {sync:.2} ns per site-update (target ≤ 3)");
    for o in ["ascending", "descending", "random"] {
        if let Some(x) = get(o) {
            println!("{o:<11} / synchronous: {:.2}× (target ≤ 1.5×)", x / sync);
        }
    }
    let rs: Vec<f64> = ["synchronous/R=2", "synchronous", "synchronous/R=1024"].iter().filter_map(|n| get(n)).collect();
    if rs.len() == 3 {
        let (lo, hi) = rs.iter().fold((f64::MAX, 0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        println!("R = 2 … 1024: largest / smallest {:.2} (target ≤ 1.15)", hi / lo);
    }
    if let (Some(one), Some(two)) = (get("synchronous/N=2^20/1-thread"), get("synchronous/N=2^20/2-threads")) {
        println!("N = 2^20, 2 threads / 1 thread throughput: {:.2}× (target ≥ 1.8×)", one / two);
    }
    if let (Some(one), Some(two)) = (get("ensemble/64/1-thread"), get("ensemble/64/2-threads")) {
        println!("64 replicas, 2 threads / 1 thread throughput: {:.2}× (target ≥ 1.9×)", one / two);
    }
    if let Some(x) = get("scene/effects-only") {
        println!("scene with only the three processes / bare kernel: {:.3}× (target ≤ 1.03×)", x / sync);
    }
}

fn commit() -> String {
    if let Ok(c) = std::env::var("RIPPLES_COMMIT") {
        return c;
    }
    std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_else(|| "unknown".into())
}

/// The CPU model from `/proc/cpuinfo` (Linux).
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|x| x.1.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown".into())
}
