//! `ripples bench`: a quick self-timed table of the benchmark cases
//! (`ripples::bench`), machine-readable for trend tracking, and the
//! fixed-work mode `ci/perf-check` counts instructions of.

use super::InputError;
use clap::Args;
use ripples::bench::targets::{self, Reference, RegimeFigures, Target, Timing};
use ripples::bench::{self, CASES, Case, Fixtures, Kind, Regime};
use serde::Serialize;
use std::path::PathBuf;

#[derive(Args)]
pub struct BenchArgs {
    /// Also write the table as JSON (with the version, commit and CPU, and
    /// the provenance of the run).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Only these cases (comma-separated; `ripples bench --list` names them).
    #[arg(long, value_name = "NAMES", value_delimiter = ',')]
    cases: Vec<String>,
    /// List the cases and exit.
    #[arg(long)]
    list: bool,
    /// Start the shallow bed's cases from this fixture (a `final.csv`)
    /// instead of building it.
    #[arg(long, value_name = "FILE")]
    fixture: Option<PathBuf>,
    /// Start each regime's cases from DIR/REGIME.csv (`shallow`, `growing`,
    /// `deep`) where DIR holds it, instead of building the fixture.
    #[arg(long, value_name = "DIR")]
    fixtures: Option<PathBuf>,
    /// Build the shallow fixture, write it to FILE (as `final.csv`) and exit.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["fixture", "fixtures", "json", "count_steps", "write_fixtures"])]
    write_fixture: Option<PathBuf>,
    /// Build every regime's fixture, write them to DIR/REGIME.csv and exit.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["fixture", "fixtures", "json", "count_steps"])]
    write_fixtures: Option<PathBuf>,
    /// Instead of timing, run exactly K steps of each case (inside
    /// `ripples::bench::measured_steps`, for an instruction counter).
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    count_steps: Option<u64>,
    /// Print, per regime, what the rules must decide per site-update in
    /// one step from its fixture (the rates the floor is derived from) and
    /// exit.
    #[arg(long, conflicts_with_all = ["json", "count_steps", "cases"])]
    rates: bool,
    /// Append this run (each case's median and the machine reference's,
    /// keyed by commit) to the history FILE, one JSON line per run.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["count_steps", "rates", "write_fixture", "write_fixtures"])]
    history: Option<PathBuf>,
    /// Also write a report folder: DIR/index.html with the targets, the
    /// cases against the history's previous run, the history figure and
    /// bench.json.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["count_steps", "rates", "write_fixture", "write_fixtures"])]
    report: Option<PathBuf>,
    /// Timed samples per case; the table shows their median (the targets'
    /// intervals need at least 6).
    #[arg(long, default_value_t = 7, value_parser = clap::value_parser!(u64).range(3..=1000))]
    samples: u64,
    /// Draw a performance history (the `history.tsv` that
    /// `ci/perf-check --history` writes) as a PNG at `--out` and exit.
    #[arg(
        long,
        value_name = "TSV",
        requires = "out",
        conflicts_with_all = ["json", "cases", "list", "fixture", "fixtures", "write_fixture", "write_fixtures", "count_steps", "rates", "history", "report"]
    )]
    plot_history: Option<PathBuf>,
    /// The PNG `--plot-history` writes.
    #[arg(long, value_name = "PNG", requires = "plot_history")]
    out: Option<PathBuf>,
}

#[derive(Serialize)]
struct Report {
    ripples_version: &'static str,
    /// The commit the binary was built from (as in `provenance`).
    commit: &'static str,
    cpu: String,
    cores: usize,
    /// The reference (shallow) fixture.
    fixture: String,
    /// Every fixture the timed cases ran on.
    fixtures: Vec<String>,
    cases: Vec<Timing>,
    /// Per regime: the kernel and the straightforward implementations (the
    /// literal baseline and the sliding one), and each ratio round by round.
    regimes: Vec<RegimeFigures>,
    targets: Vec<Target>,
    /// When the `machine/*` cases ran: the machine's own 2 / 1-thread ratio
    /// on execution-bound code, and the ensemble's ratio divided by it round
    /// by round (what share of the machine's gain it got). Not targets (the
    /// `N = 2^20` quotients are, per regime).
    machine_reference: Vec<Reference>,
    /// When a case ran in both cells ([`bench::CELL_PAIRS`]): its time in
    /// `u64` cells over its time in the engine's `u32` cells, round by
    /// round. Not targets.
    cells: Vec<Reference>,
    /// The build and the process that timed the cases (its `threads`: the
    /// most any case used).
    provenance: ripples::report::provenance::Provenance,
    /// The rows of `--report`'s page: `{key, verdict}`.
    report_rows: serde_json::Value,
}

pub fn bench(a: BenchArgs) -> anyhow::Result<()> {
    if a.list {
        for c in CASES {
            match c.kind {
                Kind::Machine => say!("{:<36} reference loop (not the model), {} thread(s)", c.name, c.threads),
                _ => say!(
                    "{:<36} N = {:>7}, {} thread(s), {} bed{}",
                    c.name,
                    c.sites(),
                    c.threads,
                    c.regime.name(),
                    if c.wide { ", u64 cells" } else { "" }
                ),
            }
        }
        return Ok(());
    }
    if let (Some(tsv), Some(png)) = (&a.plot_history, &a.out) {
        return plot_history(tsv, png);
    }
    let cases = select(&a.cases)?;
    // Output files are checked before the work (the fixtures take seconds,
    // the timings minutes).
    for path in [&a.write_fixture, &a.json, &a.history].into_iter().flatten() {
        ripples::report::check_output_file(path)?;
    }
    if let Some(dir) = &a.report {
        ripples::report::check_report_dir(dir)?;
    }
    // The history is read before the timing: a bad file costs nothing.
    let mut history = match &a.history {
        Some(p) if p.exists() => {
            let text = std::fs::read_to_string(p).map_err(|e| InputError(format!("--history {}: {e}", p.display())))?;
            bench::report::parse_history(&text).map_err(|e| InputError(format!("--history {}: {e}", p.display())))?
        }
        _ => Vec::new(),
    };
    if let Some(path) = &a.write_fixture {
        ripples::report::write_final(path, &bench::fixture())?;
        say!("wrote the fixture ({} sites, {} steps) to {}", bench::SITES, bench::FIXTURE_STEPS, path.display());
        return Ok(());
    }
    if let Some(dir) = &a.write_fixtures {
        std::fs::create_dir_all(dir).map_err(|e| InputError(format!("{}: {e}", dir.display())))?;
        for r in Regime::ALL {
            let path = dir.join(format!("{}.csv", r.name()));
            ripples::report::write_final(&path, &r.fixture())?;
            say!("wrote the {} fixture to {}", r.name(), path.display());
        }
        return Ok(());
    }
    // A given fixture file per regime: `--fixture` for the shallow bed,
    // `--fixtures DIR` for each regime whose file DIR holds.
    let given = |r: Regime| -> Option<PathBuf> {
        let from_dir = a.fixtures.as_ref().map(|d| d.join(format!("{}.csv", r.name())));
        if r == Regime::Shallow { a.fixture.clone().or(from_dir) } else { from_dir }
    };
    let mut failure = None;
    let fixtures = Fixtures::for_cases(&cases, |r| {
        let path = given(r)?;
        match read_fixture(&path, r) {
            Ok(s) => Some(s),
            Err(e) => {
                failure.get_or_insert(e);
                None
            }
        }
    });
    if let Some(e) = failure {
        return Err(e.into());
    }
    if a.rates {
        return print_rates(&fixtures);
    }
    if let Some(k) = a.count_steps {
        for c in &cases {
            let mut work = c.work(fixtures.of(c.regime))?;
            bench::measured_steps(&mut work, k);
            say!("{}\t{}\t{}", c.name, c.site_updates_per_step(), ripples::lattice::digest_hex(work.digest()));
        }
        return Ok(());
    }
    let timings = bench::timing::time(&cases, &fixtures, a.samples)?;
    say!("{:<36} {:>8} {:>7} {:>10} {:>10} {:>10}", "case", "updates", "threads", "ns median", "ns best", "ms/step");
    for t in &timings {
        say!(
            "{:<36} {:>8} {:>7} {:>10.2} {:>10.2} {:>10.3}",
            t.case,
            t.site_updates_per_step,
            t.threads,
            t.ns_per_site_update,
            t.ns_per_site_update_min,
            t.ms_per_step
        );
    }
    let regimes = targets::regimes(&timings);
    if !regimes.is_empty() {
        say!();
        say!("per regime, 1 thread: ns per site-update (medians) and baseline / kernel round by round;");
        say!("the literal baseline sums every window with % indexing, the sliding one keeps sliding sums");
        say!(
            "{:<10} {:>10} {:<8} {:>10} {:>8}  {}",
            "regime",
            "kernel",
            "baseline",
            "ns",
            "ratio",
            "ratio's interval, best"
        );
        for r in &regimes {
            for (i, b) in r.baselines.iter().enumerate() {
                let e = &b.speedup;
                let (regime, kernel) = if i == 0 {
                    (r.regime, format!("{:.2}", r.kernel_ns_per_site_update))
                } else {
                    ("", String::new())
                };
                say!(
                    "{regime:<10} {kernel:>10} {:<8} {:>10.2} {:>7.2}×  {}, best {:.2}",
                    b.form,
                    b.ns_per_site_update,
                    e.median,
                    e.interval_text(),
                    e.best
                );
            }
        }
    }
    let targets = targets::targets(&timings);
    print_targets(&targets)?;
    let machine_reference = targets::machine_reference(&timings);
    for m in &machine_reference {
        let e = &m.estimate;
        say!("{:<50} median {:.3} {}  best {:.3}  (not a target)", m.name, e.median, e.interval_text(), e.best);
    }
    let cells = targets::cells(&timings);
    for m in &cells {
        let e = &m.estimate;
        say!("{:<50} median {:.3} {}  best {:.3}  (not a target)", m.name, e.median, e.interval_text(), e.best);
    }
    let provenance =
        ripples::report::provenance::Provenance::capture(cases.iter().map(|c| c.threads).max().unwrap_or(1));
    let entry = bench::report::Entry::new(
        &timings,
        ripples::report::provenance::COMMIT,
        &provenance.started_utc,
        &ripples::report::provenance::cpu_model(),
    );
    history.push(entry.clone());
    let verdicts = bench::report::verdicts(&timings, &targets, &history);
    if a.json.is_some() || a.report.is_some() {
        let used: Vec<Regime> = Regime::ALL.into_iter().filter(|r| cases.iter().any(|c| c.regime == *r)).collect();
        let r = Report {
            ripples_version: ripples::VERSION,
            commit: ripples::report::provenance::COMMIT,
            cpu: ripples::report::provenance::cpu_model(),
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            fixture: Regime::Shallow.describe(),
            fixtures: used.iter().map(|r| r.describe()).collect(),
            cases: timings.clone(),
            regimes,
            targets: targets.clone(),
            machine_reference,
            cells,
            provenance: provenance.clone(),
            report_rows: ripples::report::html::report_rows(&verdicts),
        };
        let doc = serde_json::to_value(&r)?;
        if let Some(path) = &a.json {
            ripples::report::write_atomic(path, serde_json::to_string_pretty(&doc)?.as_bytes())?;
        }
        if let Some(dir) = &a.report {
            let index = bench::report::write(dir, &doc, &timings, &targets, &history, &provenance)?;
            say!("report: {}", index.display());
        }
    }
    if let Some(p) = &a.history {
        use std::io::Write;
        let line = bench::report::history_line(&entry);
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(p)
            .map_err(|e| anyhow::anyhow!("--history {}: {e}", p.display()))?;
        // One write of one line: runs appending at once do not interleave.
        f.write_all(line.as_bytes()).map_err(|e| anyhow::anyhow!("--history {}: {e}", p.display()))?;
        say!("history: {} ({} runs)", p.display(), history.len());
    }
    Ok(())
}

/// `--plot-history`: a bad table is the caller's to fix (exit 2).
fn plot_history(tsv: &std::path::Path, png: &std::path::Path) -> anyhow::Result<()> {
    ripples::report::check_output_file(png)?;
    let rows = bench::history::read(tsv).map_err(|e| InputError(e.to_string()))?;
    bench::history::draw(&rows, png)?;
    say!("wrote {}", png.display());
    Ok(())
}

/// A fixture file of `regime`: a `final.csv` of the fixtures' size, within
/// the mass the largest case allows.
fn read_fixture(p: &std::path::Path, regime: Regime) -> Result<ripples::lattice::State, InputError> {
    let s = ripples::report::read_final(p, regime.recipe().steps, bench::SITES).map_err(InputError)?;
    bench::check_fixture(&s).map_err(|e| InputError(format!("{}: {e}", p.display())))?;
    Ok(s)
}

fn select(names: &[String]) -> anyhow::Result<Vec<Case>> {
    if names.is_empty() {
        return Ok(CASES.to_vec());
    }
    if let Some(n) = ripples::scene::first_repeat(names) {
        return Err(InputError(format!("--cases: {n} is listed twice")).into());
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

fn print_targets(targets: &[Target]) -> anyhow::Result<()> {
    let Some(first) = targets.first() else { return Ok(()) };
    say!();
    say!(
        "performance targets: the median over rounds with its {} % interval (the verdict's basis), and the best samples",
        first.estimate.level * 100.0
    );
    for t in targets {
        let op = if t.at_most { "≤" } else { "≥" };
        say!(
            "{:<50} median {:.3} {}  best {:.3}  target {op} {}: {}",
            t.name,
            t.estimate.median,
            t.estimate.interval_text(),
            t.estimate.best,
            t.limit,
            t.verdict
        );
    }
    Ok(())
}

/// Each regime's rates, one column per regime.
fn print_rates(fixtures: &Fixtures) -> anyhow::Result<()> {
    use bench::rates::Rates;
    let rows: Vec<Rates> = Regime::ALL.map(|r| bench::rates::of(r, fixtures.of(r))).into();
    type Line = (&'static str, fn(&Rates) -> f64);
    let lines: [Line; 12] = [
        ("sites with flowing grains", |r| r.flowing),
        ("  flowing grains there (mean)", |r| r.flowing_per_flowing_site),
        ("  deposition certain", |r| r.deposition_certain),
        ("  deposition impossible", |r| r.deposition_impossible),
        ("  deposition draws", |r| r.deposition_draws),
        ("    rarer outcome >= 1 (inversion search)", |r| r.deposition_outcomes_at_least_1),
        ("    search terms", |r| r.search_terms),
        ("    rejection sampling (mean >= 10)", |r| r.deposition_rejection),
        ("sites with grains after deposition", |r| r.grains),
        ("  erosion certain", |r| r.erosion_certain),
        ("  erosion impossible", |r| r.erosion_impossible),
        ("  erosion draws", |r| r.erosion_draws),
    ];
    say!("per site-update, one synchronous step from each regime's fixture:");
    say!("{:<44} {:>9} {:>9} {:>9}", "", "shallow", "growing", "deep");
    for (name, f) in lines {
        say!("{name:<44} {:>9.4} {:>9.4} {:>9.4}", f(&rows[0]), f(&rows[1]), f(&rows[2]));
    }
    Ok(())
}
