//! `ripples bench`: a quick self-timed table of the benchmark cases
//! (`ripples::bench`), machine-readable for trend tracking, and the
//! fixed-work mode `ci/perf-check` counts instructions of.

use super::InputError;
use clap::Args;
use ripples::bench::{self, CASES, Case};
use ripples::stats::Estimate;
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
    targets: Vec<Target>,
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
    /// Every sample, in the order taken (sample `i` of every case comes
    /// from round `i`, so cases can be compared round by round).
    samples_ns_per_site_update: Vec<f64>,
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
    let targets = targets(&timings);
    print_targets(&targets);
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
            targets,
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
        .map(|(c, (steps, taken))| {
            let mut per = taken.clone();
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
                samples_ns_per_site_update: taken.iter().map(|t| t * 1e9 / n).collect(),
            }
        })
        .collect())
}

/// One issue-4 target as this run measured it.
#[derive(Serialize)]
struct Target {
    name: &'static str,
    /// From the best sample of each case: on a shared machine the fastest
    /// of several interleaved samples is the least disturbed estimate.
    best: f64,
    /// The median over rounds of the per-round value (cases of one round
    /// ran back to back, so they shared the machine's state), with its
    /// order-statistic interval: what the verdict rests on.
    paired: Option<Estimate>,
    /// Why there is no interval (too few samples).
    #[serde(skip_serializing_if = "Option::is_none")]
    no_interval: Option<String>,
    limit: f64,
    /// `value ≤ limit` (else `value ≥ limit`).
    at_most: bool,
    /// `met` or `not met` when the interval lies on one side of the limit,
    /// `undetermined` when it holds the limit (or there is no interval).
    verdict: &'static str,
}

/// The targets whose cases this run timed. Each is a function of one
/// round's samples: a time, a ratio of two cases, or the spread of three.
fn targets(t: &[Timing]) -> Vec<Target> {
    let get = |name: &str| t.iter().find(|x| x.case == name);
    let ratio = |name: &'static str, over: &str, under: &str, limit: f64, at_most: bool| {
        let (a, b) = (get(over)?, get(under)?);
        let per: Vec<f64> =
            a.samples_ns_per_site_update.iter().zip(&b.samples_ns_per_site_update).map(|(x, y)| x / y).collect();
        Some(target(name, a.ns_per_site_update_min / b.ns_per_site_update_min, &per, limit, at_most))
    };
    let mut out = Vec::new();
    if let Some(s) = get("synchronous") {
        let name = "synchronous, 1 thread: ns per site-update";
        out.push(target(name, s.ns_per_site_update_min, &s.samples_ns_per_site_update, 3.0, true));
    }
    out.extend(ratio("ascending / synchronous", "ascending", "synchronous", 1.5, true));
    out.extend(ratio("descending / synchronous", "descending", "synchronous", 1.5, true));
    out.extend(ratio("random / synchronous", "random", "synchronous", 1.5, true));
    let rs: Vec<&Timing> =
        ["synchronous/R=2", "synchronous", "synchronous/R=1024"].iter().filter_map(|n| get(n)).collect();
    if rs.len() == 3 {
        let spread = |xs: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = xs.fold((f64::MAX, 0f64), |(lo, hi), x| (lo.min(x), hi.max(x)));
            hi / lo
        };
        let best = spread(&mut rs.iter().map(|x| x.ns_per_site_update_min));
        let rounds = rs[0].samples_ns_per_site_update.len();
        let per: Vec<f64> =
            (0..rounds).map(|i| spread(&mut rs.iter().map(|x| x.samples_ns_per_site_update[i]))).collect();
        out.push(target("R = 2 … 1024: largest / smallest", best, &per, 1.15, true));
    }
    let one_two = "synchronous/N=2^20/1-thread";
    out.extend(ratio("N = 2^20, 2 threads / 1 thread throughput", one_two, "synchronous/N=2^20/2-threads", 1.8, false));
    out.extend(ratio(
        "64 replicas, 2 threads / 1 thread throughput",
        "ensemble/64/1-thread",
        "ensemble/64/2-threads",
        1.9,
        false,
    ));
    out.extend(ratio(
        "scene with only the three processes / bare kernel",
        "scene/effects-only",
        "synchronous",
        1.03,
        true,
    ));
    out
}

fn target(name: &'static str, best: f64, per_round: &[f64], limit: f64, at_most: bool) -> Target {
    let (paired, no_interval) = match ripples::stats::median_ci(per_round, ripples::stats::DEFAULT_LEVEL) {
        Ok(e) => (Some(e), None),
        Err(u) => (None, Some(u.reason)),
    };
    let verdict = match &paired {
        Some(e) if (at_most && e.hi <= limit) || (!at_most && e.lo >= limit) => "met",
        Some(e) if (at_most && e.lo > limit) || (!at_most && e.hi < limit) => "not met",
        _ => "undetermined",
    };
    Target { name, best, paired, no_interval, limit, at_most, verdict }
}

fn print_targets(targets: &[Target]) {
    if targets.is_empty() {
        return;
    }
    println!();
    println!(
        "issue-4 targets: the best samples, and the median over rounds with its 95 % interval (the verdict's basis)"
    );
    for t in targets {
        let paired = match (&t.paired, &t.no_interval) {
            (Some(e), _) => format!("{:.2} [{:.2}, {:.2}]", e.value, e.lo, e.hi),
            (None, why) => format!("no interval ({})", why.as_deref().unwrap_or("")),
        };
        let op = if t.at_most { "≤" } else { "≥" };
        println!("{:<50} best {:>6.2}  median {paired}  target {op} {}: {}", t.name, t.best, t.limit, t.verdict);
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

#[cfg(test)]
mod tests {
    use super::target;

    /// The verdict is the side of the limit the whole interval lies on, for
    /// both kinds of target; an interval holding the limit, or none at all,
    /// is undetermined.
    #[test]
    fn a_verdict_needs_the_whole_interval_on_one_side() {
        let rounds = |lo: f64| -> Vec<f64> { (0..7).map(|i| lo + 0.1 * i as f64).collect() }; // [lo, lo + 0.6]
        let v = |r: &[f64], limit: f64, at_most: bool| target("t", r[0], r, limit, at_most).verdict;
        assert_eq!(v(&rounds(1.0), 2.0, true), "met");
        assert_eq!(v(&rounds(2.1), 2.0, true), "not met");
        assert_eq!(v(&rounds(1.5), 2.0, true), "undetermined");
        assert_eq!(v(&rounds(2.0), 1.9, false), "met");
        assert_eq!(v(&rounds(1.0), 1.9, false), "not met");
        assert_eq!(v(&rounds(1.5), 1.9, false), "undetermined");
        // Five rounds give no 95 % interval, however clear they look.
        assert_eq!(v(&rounds(1.0)[..5], 9.0, true), "undetermined");
        let t = target("t", 1.0, &rounds(1.0), 2.0, true);
        let e = t.paired.unwrap();
        assert_eq!((e.lo, e.value, e.hi), (1.0, 1.3, 1.6));
    }
}
