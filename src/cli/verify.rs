//! `ripples verify`: the acceptance suite as a table (and JUnit XML).

use super::InputError;
use clap::Args;
use indicatif::ProgressBar;
use ripples::verify::{self, Config, Mode, Row};
use std::path::PathBuf;

#[derive(Args)]
pub struct VerifyArgs {
    /// The CI suite (the default): a few replicas per law.
    #[arg(long, conflicts_with = "full")]
    quick: bool,
    /// Four times the replicas of --quick.
    #[arg(long)]
    full: bool,
    /// Also write the results as JUnit XML.
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Also write the results as JSON (docs/json.md): every row's
    /// parameters with intervals, checks, verdict, seeds and time.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["calibrate", "plan_only"])]
    json: Option<PathBuf>,
    /// Worker threads (replicas run in parallel) [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Run only the laws whose name contains one of these
    /// (comma-separated, e.g. `sigma,hmax`).
    #[arg(long, value_name = "NAMES")]
    law: Option<String>,
    /// Judge every law under these readings of the paper (comma-separated,
    /// or `all`): update orders (synchronous, ascending, descending,
    /// random) and per_grain (the synchronous order with the per-grain
    /// sampler). The same seeds in every reading; with more than one, a
    /// matrix of verdicts follows the table. The thresholds were calibrated
    /// on synchronous.
    #[arg(long, value_name = "NAMES", value_delimiter = ',', default_value = "synchronous")]
    variants: Vec<String>,
    /// Also draw, per law and regime, its key figure with its interval
    /// under each variant, coloured by verdict, into this PNG file.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["calibrate", "plan_only"])]
    plot: Option<PathBuf>,
    /// Calibrate instead: failure rates of every law over independent seeds,
    /// for the correct model and each planted defect (slow).
    #[arg(long)]
    calibrate: bool,
    /// Seeds of the correct model in --calibrate.
    #[arg(long, default_value_t = 100, requires = "calibrate")]
    seeds: u64,
    /// Seeds per planted defect in --calibrate.
    #[arg(long, default_value_t = 20, requires = "calibrate")]
    defect_seeds: u64,
    /// In --calibrate, also write every failed row (variant, seed offset,
    /// law, regime, measured) as tab-separated lines, for diagnosis.
    #[arg(long, value_name = "FILE", requires = "calibrate")]
    failures: Option<PathBuf>,
    /// Write the work as a sweep into DIR (one task per law) to run
    /// elsewhere: ripples sweep run|merge DIR, GNU parallel or Slurm.
    #[arg(long, value_name = "DIR", conflicts_with = "calibrate")]
    plan_only: Option<PathBuf>,
    /// With --plan-only: replace a different plan in DIR.
    #[arg(long, requires = "plan_only")]
    force: bool,
    /// Also write the rows (and this invocation) as YAML to FILE, as a
    /// sweep task does.
    #[arg(long, value_name = "FILE")]
    rows: Option<PathBuf>,
    /// Also write a report folder: DIR/index.html (open it in a browser)
    /// with every row's verdict and the figure behind it, verify.json and
    /// verify.xml.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["calibrate", "plan_only"])]
    report: Option<PathBuf>,
    /// No progress on stderr (a bar on a terminal, else a line per law).
    #[arg(long)]
    quiet: bool,
    /// With --rows, as a sweep task: do nothing when FILE already holds
    /// this task's rows, written by this build.
    #[arg(long, requires = "rows")]
    skip_if_done: bool,
}

pub fn verify(a: VerifyArgs) -> anyhow::Result<()> {
    if a.skip_if_done && a.rows.as_deref().is_some_and(|r| super::suite_task_done(r, "--rows")) {
        return Ok(());
    }
    let threads = super::run::threads(a.threads)?;
    let mode = if a.full { Mode::Full } else { Mode::Quick };
    let variants = parse_variants(&a.variants)?;
    let several = variants.len() > 1 || variants[0] != verify::Variant::REFERENCE;
    if let Some(f) = &a.law {
        // Every listed part must name a law: a typo must not silently
        // shrink the suite.
        for part in f.split(',').map(str::trim) {
            if part.is_empty() || law_names(Some(part)).is_empty() {
                let names: Vec<&str> = verify::LAWS.iter().map(|l| l.0).collect();
                return Err(InputError(format!(
                    "--law {f}: {part:?} names no law; allowed: {} (or parts of them, comma-separated)",
                    names.join(", ")
                ))
                .into());
            }
        }
    }
    // Output files are checked before the suite runs, not after.
    for path in [&a.rows, &a.junit, &a.json, &a.failures, &a.plot].into_iter().flatten() {
        ripples::report::check_output_file(path)?;
    }
    if let Some(dir) = &a.report {
        ripples::report::check_report_dir(dir)?;
    }
    // A sweep task's rows have one writer (a second runner is refused).
    let _lock = match &a.rows {
        // A file, not a device or a pipe (`--rows /dev/stdout`).
        Some(p) if !p.exists() || p.is_file() => {
            Some(ripples::report::lock::Lock::acquire(&ripples::report::lock::beside(p), p)?)
        }
        _ => None,
    };
    if a.calibrate {
        return calibrate(mode, threads, &variants, a.seeds, a.defect_seeds, a.law.as_deref(), a.failures.as_deref());
    }
    if let Some(dir) = &a.plan_only {
        let mode_flag = if a.full { "--full" } else { "--quick" };
        // One task per law and reading.
        let mut tasks = Vec::new();
        for &v in &variants {
            for law in law_names(a.law.as_deref()) {
                let mut args = vec!["verify", mode_flag];
                if several {
                    args.extend(["--variants", v.name()]);
                }
                args.extend(["--law", law, "--threads", "1", "--rows"]);
                let label = if several { format!("{law}.{}", v.name()) } else { law.to_string() };
                tasks.push((label, args.iter().map(|s| s.to_string()).collect()));
            }
        }
        let name = if a.full { "verify-full" } else { "verify-quick" };
        return super::plan_suite(name, ripples::sweep::Suite::Verify, tasks, dir, a.force);
    }
    let laws = law_names(a.law.as_deref()).len() as u64;
    let progress = super::progress::Progress::new(laws * variants.len() as u64, a.quiet);
    let start = std::time::Instant::now();
    let mut last = start;
    if several {
        let names: Vec<&str> = variants.iter().map(|v| v.name()).collect();
        say!(
            "every law under {} with the same seeds (the thresholds were calibrated on synchronous)",
            names.join(", ")
        );
    }
    let rows =
        verify::run_readings(&Config::new(mode, threads), &variants, a.law.as_deref(), &mut |variant, name, rows| {
            let name = if several { format!("{name} ({})", variant.name()) } else { name.to_owned() };
            progress.item(&name, &tally(rows), last.elapsed().as_secs_f64());
            last = std::time::Instant::now();
        });
    progress.finish();
    print_table(&rows)?;
    if variants.len() > 1 {
        print_matrix(&rows, &variants)?;
    }
    if let Some(path) = &a.plot {
        let names: Vec<&str> = variants.iter().map(|v| v.name()).collect();
        ripples::report::verify_report::forest(path, &rows, &names)?;
    }
    let secs = start.elapsed().as_secs_f64();
    let provenance = ripples::report::provenance::Provenance::capture(threads);
    if let Some(path) = &a.rows {
        let record = ripples::sweep::SuiteRecord {
            version: ripples::VERSION.to_owned(),
            args: super::args_without_value_of("--rows"),
            rows: rows.iter().map(Into::into).collect(),
            provenance: Some(provenance.clone()),
        };
        // Sealed with its hash: a merge takes only rows as they were written.
        let text = ripples::report::manifest::seal(&serde_yaml::to_string(&record)?);
        ripples::report::write_atomic(path, text.as_bytes())?;
    }
    let mode_name = if a.full { "full" } else { "quick" };
    if let Some(path) = &a.junit {
        ripples::report::write_atomic(path, ripples::report::verdicts::junit(&rows, secs, &provenance).as_bytes())?;
    }
    if let Some(path) = &a.json {
        let doc = ripples::report::verdicts::json(&rows, mode_name, secs, &provenance);
        ripples::report::write_atomic(path, serde_json::to_string_pretty(&doc)?.as_bytes())?;
    }
    if let Some(dir) = &a.report {
        let index = ripples::report::verify_report::write(dir, &rows, mode_name, secs, &provenance)?;
        say!("report: {}", index.display());
    }
    let count = |v: verify::Verdict| rows.iter().filter(|r| r.verdict == v).count();
    say!(
        "{} rows, {} failed, {} undetermined, {} findings, {:.0} s, {}",
        rows.len(),
        count(verify::Verdict::Fail),
        count(verify::Verdict::Undetermined),
        count(verify::Verdict::Finding),
        secs,
        super::threads_word(threads)
    );
    if verify::passed(&rows) { Ok(()) } else { Err(Failed.into()) }
}

/// The readings `--variants` names (`all`: every one), each once.
fn parse_variants(names: &[String]) -> Result<Vec<verify::Variant>, InputError> {
    let mut out: Vec<verify::Variant> = Vec::new();
    for n in names.iter().map(|n| n.trim()) {
        if n == "all" {
            out.extend(verify::Variant::ALL.into_iter().filter(|v| !out.contains(v)).collect::<Vec<_>>());
            continue;
        }
        let Some(v) = verify::Variant::from_name(n) else {
            return Err(InputError(format!(
                "--variants {}: {n:?} is not a reading of the suite; allowed: {}, or all",
                names.join(","),
                verify::Variant::names().join(", ")
            )));
        };
        if out.contains(&v) {
            return Err(InputError(format!("--variants: {n} is listed twice")));
        }
        out.push(v);
    }
    if out.is_empty() {
        return Err(InputError(
            "--variants: no reading named; allowed: synchronous, ascending, descending, random, per_grain, or all"
                .into(),
        ));
    }
    Ok(out)
}

/// Law by law and regime, each reading's verdict and key figure (the
/// row's first parameter with its interval).
fn print_matrix(rows: &[Row], variants: &[verify::Variant]) -> anyhow::Result<()> {
    say!("\nverdict and key figure per reading (the same seeds in each):");
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for r in rows {
        if !seen.contains(&(r.law, r.regime.as_str())) {
            seen.push((r.law, r.regime.as_str()));
        }
    }
    for (law, regime) in seen {
        say!("{law}: {regime}");
        for v in variants {
            let Some(r) = rows.iter().find(|r| r.law == law && r.regime == regime && r.variant == v.name()) else {
                say!("  {:<12} (no row)", v.name());
                continue;
            };
            let figure = r.params.first().map_or_else(|| r.reason.clone(), |p| p.text());
            say!("  {:<12} {:<12} {figure}", v.name(), r.verdict.name());
        }
    }
    Ok(())
}

/// `3 rows: 2 pass, 1 finding`: a law's rows by verdict, for progress lines.
fn tally(rows: &[Row]) -> String {
    let mut parts = Vec::new();
    for v in [verify::Verdict::Pass, verify::Verdict::Finding, verify::Verdict::Fail, verify::Verdict::Undetermined] {
        let n = rows.iter().filter(|r| r.verdict == v).count();
        if n > 0 {
            parts.push(format!("{n} {}", v.name()));
        }
    }
    format!("{} {}: {}", rows.len(), if rows.len() == 1 { "row" } else { "rows" }, parts.join(", "))
}

pub fn print_table(rows: &[Row]) -> anyhow::Result<()> {
    for r in rows {
        say!("{:<8} {:<18} {}", r.verdict.name(), r.law, r.regime);
        say!("{:<8} {:<18}   measured: {}", "", "", r.measured);
        say!("{:<8} {:<18}   expected: {}", "", "", r.expected);
    }
    Ok(())
}

/// The suite ran and a law failed (exit code 1).
#[derive(Debug, thiserror::Error)]
#[error("the acceptance suite failed")]
pub struct Failed;

fn calibrate(
    mode: Mode,
    threads: usize,
    readings: &[verify::Variant],
    seeds: u64,
    defect_seeds: u64,
    law: Option<&str>,
    failures: Option<&std::path::Path>,
) -> anyhow::Result<()> {
    use ripples::verify::Planted;
    use std::io::Write;
    let mut log = match failures {
        Some(p) => {
            let mut f = std::fs::File::create(p).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
            writeln!(f, "reading\tvariant\tseed_offset\tlaw\tregime\tmeasured")?;
            Some(f)
        }
        None => None,
    };
    // Under each reading: the correct model, then each planted defect.
    say!("| reading | variant | seeds | {} | suite fails |", law_names(law).join(" | "));
    say!("|---|---|---|{}---|", "---|".repeat(law_names(law).len()));
    for &reading in readings {
        let variants =
            std::iter::once((Planted::None, seeds)).chain(Planted::DEFECTS.iter().map(|&d| (d, defect_seeds)));
        for (variant, n) in variants.filter(|v| v.1 > 0) {
            let bar = ProgressBar::new(n);
            bar.set_message(format!("{} {}", reading.name(), variant.name()));
            let c = verify::calibrate(mode, threads, reading, variant, n, law, &mut |k| bar.set_position(k));
            bar.finish_and_clear();
            let cells: Vec<String> = c.laws.iter().map(|(_, f, r)| format!("{f}/{r}")).collect();
            let (r, v) = (reading.name(), variant.name());
            say!("| {r} | {v} | {n} | {} | {}/{} |", cells.join(" | "), c.suite_failures, c.runs);
            if let Some(f) = log.as_mut() {
                for (offset, row) in &c.failed_rows {
                    writeln!(f, "{r}\t{v}\t{offset}\t{}\t{}\t{}", row.law, row.regime, row.measured)?;
                }
                f.flush()?;
            }
        }
    }
    Ok(())
}

fn law_names(filter: Option<&str>) -> Vec<&'static str> {
    verify::LAWS.iter().map(|l| l.0).filter(|n| verify::selects(filter, n)).collect()
}
