//! `ripples conform`: the conformance kit for other implementations.

use super::InputError;
use clap::{Args, Subcommand};
use ripples::conformance::Tier;
use ripples::conformance::subject::Defect;
use ripples::kit::check::{Options, Subject};
use ripples::kit::{self, KitCase};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args)]
pub struct ConformArgs {
    #[command(subcommand)]
    command: ConformCommand,
}

#[derive(Subcommand)]
enum ConformCommand {
    /// Write the kit: every case's scene, initial profile and reference.
    Kit {
        /// The kit folder to write.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Replace an existing folder.
        #[arg(long)]
        force: bool,
    },
    /// List the cases: tier, model, replicas and what each pins.
    Cases,
    /// Hold an implementation against the kit: results already written
    /// (RESULTS/<case>/<seed>.csv), an outside program (--exec), or this
    /// engine (--engine).
    Check(Box<CheckArgs>),
    /// Run one case with this engine as an outside program would: read
    /// CASE/scene.yaml, write the profiles of seed SEED to OUT.
    Run {
        /// A case folder of a kit (KIT/cases/<case>).
        case: PathBuf,
        /// The replica's seed.
        seed: u64,
        /// The CSV file to write (step,site,height,flowing).
        out: PathBuf,
        /// Plant a defect (for showing that the kit catches it).
        #[arg(long, value_name = "NAME", value_parser = parse_defect)]
        defect: Option<Defect>,
    },
    /// One task of a conformance plan (`check --exec … --plan-only`): run
    /// the program for a batch of one case's replicas and keep its validated
    /// files in the folder OUT.
    Exec {
        /// The kit folder.
        kit: PathBuf,
        /// The case.
        #[arg(long)]
        case: String,
        /// The replicas' seeds, FIRST-LAST.
        #[arg(long, value_name = "FIRST-LAST")]
        seeds: String,
        /// The program, as for `check --exec`.
        #[arg(long, value_name = "CMD")]
        exec: String,
        /// Stop a run of the program after this many seconds.
        #[arg(long, value_name = "SECS", default_value_t = 600)]
        timeout: u64,
        /// The task's folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Do nothing when DIR already holds this task's result, written
        /// by this build.
        #[arg(long)]
        skip_if_done: bool,
    },
    /// Measure the kit's false-alarm rate and power: kit runs of this
    /// engine over independent seeds, correct and with each planted defect.
    Calibrate {
        /// Kit runs per variant.
        #[arg(long, default_value_t = 100)]
        runs: u64,
        /// Kit runs per planted defect [default: --runs].
        #[arg(long)]
        defect_runs: Option<u64>,
        /// Replicas of each statistical case.
        #[arg(long, default_value_t = kit::STATISTICAL_REPLICAS)]
        replicas: usize,
        /// Only these variants (comma-separated: `correct` and defect names).
        #[arg(long, value_name = "NAMES")]
        variants: Option<String>,
        /// Only cases of these model kinds (comma-separated).
        #[arg(long, value_name = "KINDS")]
        models: Option<String>,
        /// Worker threads [default: all cores].
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Regenerate the statistical reference tables (10^4 replicas per case).
    Reference {
        /// Where to write reference.csv and blocks.csv (the repository keeps
        /// them in golden/conformance).
        #[arg(long, value_name = "DIR", required_unless_present = "check")]
        out: Option<PathBuf>,
        /// Instead, regenerate them in memory and compare with this build's.
        #[arg(long)]
        check: bool,
        /// Worker threads [default: all cores].
        #[arg(long)]
        threads: Option<usize>,
    },
}

#[derive(Args)]
pub struct CheckArgs {
    /// The kit folder (from `ripples conform kit`).
    kit: PathBuf,
    /// A folder of results already written: RESULTS/<case>/<seed>.csv.
    #[arg(conflicts_with_all = ["exec", "engine"])]
    results: Option<PathBuf>,
    /// Run this command for every case and replica: {case} (the case
    /// folder), {seed}, {out} (the file to write); or per batch of
    /// replicas: {case}, {seeds} (comma-separated), {outdir} (write
    /// {outdir}/<seed>.csv). Run with `sh -c`.
    #[arg(long, value_name = "CMD", conflicts_with = "engine")]
    exec: Option<String>,
    /// Check this engine itself (with --defect, a planted defect).
    #[arg(long)]
    engine: bool,
    /// With --engine: plant this defect.
    #[arg(long, value_name = "NAME", value_parser = parse_defect, requires = "engine")]
    defect: Option<Defect>,
    /// With --exec: keep the program's files and logs in DIR (to check them
    /// again later as RESULTS) [default: a temporary folder, removed].
    #[arg(long, value_name = "DIR", requires = "exec")]
    keep: Option<PathBuf>,
    /// With --exec: programs run at once [default: all cores].
    #[arg(long, requires = "exec")]
    jobs: Option<usize>,
    /// With --exec: stop a run of the program after this many seconds.
    #[arg(long, value_name = "SECS", default_value_t = 600, requires = "exec")]
    timeout: u64,
    /// With --exec: write the work as a sweep into DIR instead (one task per
    /// case and batch of up to 100 replicas), to run with `ripples sweep
    /// run DIR`, GNU parallel or Slurm; `ripples sweep merge DIR` judges it.
    #[arg(long, value_name = "DIR", requires = "exec", conflicts_with_all = ["keep", "json", "junit", "plots", "report"])]
    plan_only: Option<PathBuf>,
    /// With --plan-only: replace a different plan in DIR.
    #[arg(long, requires = "plan_only")]
    force: bool,
    /// Replicas of each statistical case (exact cases take 1, first-step
    /// cases 16).
    #[arg(long, default_value_t = kit::STATISTICAL_REPLICAS)]
    replicas: usize,
    /// Replica r gets seed SEED_BASE + r.
    #[arg(long, default_value_t = kit::SEED_BASE)]
    seed_base: u64,
    /// Only these cases (comma-separated names).
    #[arg(long, value_name = "NAMES")]
    cases: Option<String>,
    /// Only cases of these model kinds (comma-separated: bfs,
    /// nishimori_ouchi, sca).
    #[arg(long, value_name = "KINDS")]
    models: Option<String>,
    /// Only these tiers (comma-separated: exact, first-step, statistical).
    #[arg(long, value_name = "TIERS")]
    tiers: Option<String>,
    /// Also write the results as JSON (docs/conformance.md).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Also write the results as JUnit XML.
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Write a figure for every failing statistical case into DIR.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// Write a report folder: DIR/index.html (open it in a browser) with
    /// every case's verdict and evidence, a figure per statistical case,
    /// and the JSON and JUnit files.
    #[arg(long, value_name = "DIR")]
    report: Option<PathBuf>,
    /// Worker threads for this engine's replicas and for reading files
    /// [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// No progress lines on stderr.
    #[arg(long)]
    quiet: bool,
}

fn parse_defect(s: &str) -> Result<Defect, String> {
    Defect::from_key(s).ok_or_else(|| {
        let keys: Vec<&str> = Defect::all().iter().map(|d| d.key()).collect();
        format!("no planted defect {s:?}; allowed: {}", keys.join(", "))
    })
}

pub fn conform(a: ConformArgs) -> anyhow::Result<()> {
    match a.command {
        ConformCommand::Kit { out, force } => {
            let cases = kit::cases::all()?;
            let dir = kit::folder::write(&out, &cases, force)?;
            say!("wrote the conformance kit: {} cases in {}", cases.len(), dir.display());
            say!("next: ripples conform check {} --exec 'YOUR-PROGRAM {{case}} {{seed}} {{out}}'", dir.display());
            Ok(())
        }
        ConformCommand::Cases => list(),
        ConformCommand::Check(c) => check(*c),
        ConformCommand::Run { case, seed, out, defect } => run_case(&case, seed, &out, defect),
        ConformCommand::Exec { kit, case, seeds, exec, timeout, out, skip_if_done } => {
            if skip_if_done && super::suite_task_done(&out, "--out") {
                return Ok(());
            }
            exec_task(&kit, &case, &seeds, &exec, timeout, &out)
        }
        ConformCommand::Calibrate { runs, defect_runs, replicas, variants, models, threads } => {
            calibrate(runs, defect_runs.unwrap_or(runs), replicas, variants.as_deref(), models.as_deref(), threads)
        }
        ConformCommand::Reference { out, check, threads } => reference(out.as_deref(), check, threads),
    }
}

fn list() -> anyhow::Result<()> {
    for c in kit::cases::all()? {
        let n = kit::replicas(c.case.tier, kit::STATISTICAL_REPLICAS);
        say!("{:<12} {:<44} {:<16} {:>5}  {}", c.case.tier.name(), c.name(), c.model(), n, c.pins);
    }
    Ok(())
}

/// The cases a check selects, and the others.
fn select<'a>(
    all: &'a [KitCase],
    names: Option<&str>,
    models: Option<&str>,
    tiers: Option<&str>,
) -> anyhow::Result<(Vec<KitCase>, Vec<&'a KitCase>)> {
    let split = |s: &str| s.split(',').map(str::trim).filter(|x| !x.is_empty()).map(str::to_owned).collect::<Vec<_>>();
    let names = names.map(split);
    let models = models.map(split);
    let tiers = tiers.map(split);
    // Every listed name must exist: a typo must not silently shrink the kit.
    let known = |what: &str, list: &Option<Vec<String>>, allowed: Vec<String>| -> anyhow::Result<()> {
        if let Some(bad) = list.iter().flatten().find(|x| !allowed.contains(x)) {
            return Err(InputError(format!("--{what}: {bad:?} is not one; allowed: {}", allowed.join(", "))).into());
        }
        Ok(())
    };
    known("cases", &names, all.iter().map(|c| c.name().to_owned()).collect())?;
    known("models", &models, ripples::model::Kind::names().iter().map(|s| s.to_string()).collect())?;
    known("tiers", &tiers, Tier::ALL.iter().map(|t| t.name().to_owned()).collect())?;
    let picked = |c: &KitCase| {
        names.as_ref().is_none_or(|n| n.iter().any(|x| x == c.name()))
            && models.as_ref().is_none_or(|m| m.iter().any(|x| x == c.model()))
            && tiers.as_ref().is_none_or(|t| t.iter().any(|x| x == c.case.tier.name()))
    };
    let chosen: Vec<KitCase> = all.iter().filter(|c| picked(c)).cloned().collect();
    if chosen.is_empty() {
        return Err(InputError("the selection (--cases, --models, --tiers) leaves no case".into()).into());
    }
    Ok((chosen, all.iter().filter(|c| !picked(c)).collect()))
}

fn check(a: CheckArgs) -> anyhow::Result<()> {
    let threads = super::run::threads(a.threads)?;
    if a.replicas < 2 {
        return Err(
            InputError(format!("--replicas {}: a variance needs at least 2; allowed: 2 or more", a.replicas)).into()
        );
    }
    for path in [&a.json, &a.junit].into_iter().flatten() {
        ripples::report::check_output_file(path)?;
    }
    if let Some(dir) = &a.report {
        ripples::report::check_report_dir(dir)?;
    }
    let all = kit::cases::all()?;
    let (cases, not_run) = select(&all, a.cases.as_deref(), a.models.as_deref(), a.tiers.as_deref())?;
    kit::folder::verify(&a.kit, &all)?;
    let opt = Options { statistical: a.replicas, seed_base: a.seed_base, threads };
    let template = a.exec.as_deref().map(kit::exec::Template::parse).transpose()?;
    if let (Some(dir), Some(cmd)) = (&a.plan_only, &a.exec) {
        let kit_abs = std::fs::canonicalize(&a.kit)?;
        let tasks = kit::sweep::tasks(&kit_abs, &cases, &opt, cmd, a.timeout);
        return super::plan_suite("conform", ripples::sweep::Suite::Conform, tasks, dir, a.force);
    }
    let temp;
    let results_dir: Option<PathBuf> = match (&template, &a.keep) {
        (Some(_), Some(k)) => Some(k.clone()),
        (Some(_), None) => {
            temp = tempfile::Builder::new().prefix("ripples-conform-").tempdir()?;
            Some(temp.path().to_path_buf())
        }
        _ => None,
    };
    let (subject, name) = match (&template, &a.results, a.engine) {
        (Some(t), _, _) => (
            Subject::Exec {
                template: t,
                kit: &a.kit,
                results: results_dir.as_deref().expect("set with --exec"),
                jobs: a.jobs.unwrap_or(threads).max(1),
                timeout: std::time::Duration::from_secs(a.timeout),
            },
            a.exec.clone().unwrap_or_default(),
        ),
        (None, Some(r), _) => {
            if !r.is_dir() {
                return Err(InputError(format!("{}: no such results folder", r.display())).into());
            }
            (Subject::Results(r), format!("results in {}", r.display()))
        }
        (None, None, true) => (
            Subject::Engine(a.defect),
            a.defect.map_or("this engine".to_owned(), |d| format!("this engine ({})", d.name())),
        ),
        (None, None, false) => {
            return Err(InputError("say what to check: a RESULTS folder, --exec CMD or --engine".into()).into());
        }
    };
    if !a.quiet {
        eprintln!("checking {} of {} cases: {name}", cases.len(), all.len());
    }
    let progress = super::progress::Progress::new(cases.len() as u64, a.quiet);
    let outcome = kit::check::check(&cases, &subject, &opt, &mut |r, secs| {
        // The verdict of a test needs the whole kit's p-values (Holm);
        // only a failure that needs no statistics is known here.
        let state = match (&r.failure, r.weakest()) {
            (Some(_), _) => "FAIL".to_owned(),
            (None, Some(t)) => format!("{} tests, smallest p {:.2e}", r.tests.len(), t.p),
            (None, None) => "equal".to_owned(),
        };
        let reps = if r.replicas == 1 { "1 replica".to_owned() } else { format!("{} replicas", r.replicas) };
        progress.item(&r.case, &format!("{}, {reps}: {state}", r.tier.name()), secs);
    })?;
    progress.finish();
    print_rows(&cases, &outcome)?;
    let provenance = ripples::report::provenance::Provenance::capture(threads);
    let checked =
        kit::report::Checked { cases: &cases, outcome: &outcome, not_run: &not_run, subject: &name, options: &opt };
    if let Some(path) = &a.json {
        let doc = kit::report::json(&checked, &provenance);
        ripples::report::write_atomic(path, (serde_json::to_string_pretty(&doc)? + "\n").as_bytes())?;
    }
    if let Some(path) = &a.junit {
        ripples::report::write_atomic(path, kit::report::junit(&checked, &provenance).as_bytes())?;
    }
    if let Some(dir) = &a.plots {
        for p in kit::report::figures(dir, &checked)? {
            say!("figure: {}", p.display());
        }
    }
    if let Some(dir) = &a.report {
        say!("report: {}", kit::report::write_report(dir, &checked, &provenance)?.display());
    }
    if let Some(k) = &a.keep {
        say!(
            "the program's files and logs: {} (check again: ripples conform check {} {})",
            k.display(),
            a.kit.display(),
            k.display()
        );
    }
    say!("{} ({:.1} s)", kit::report::summary(&outcome.results, not_run.len(), outcome.passed), outcome.seconds);
    if outcome.passed { Ok(()) } else { Err(Failed.into()) }
}

/// The implementation failed the kit (exit code 1).
#[derive(Debug, thiserror::Error)]
#[error("the implementation does not conform")]
pub struct Failed;

fn run_case(case: &Path, seed: u64, out: &Path, defect: Option<Defect>) -> anyhow::Result<()> {
    let src = ripples::scene::Source::read(&case.join("scene.yaml"))?;
    let loaded = ripples::scene::load(&src, &[format!("seed={seed}")])?;
    let every = loaded.output.profiles_every.ok_or_else(|| {
        InputError(format!(
            "{}: the scene records no profiles (output.profiles_every)",
            case.join("scene.yaml").display()
        ))
    })?;
    ripples::report::check_output_file(out)?;
    let c = ripples::conformance::Case {
        name: loaded.scene.name.0.clone(),
        tier: Tier::Statistical,
        spec: loaded.run.clone(),
        every,
        quantities: Vec::new(),
    };
    let records = ripples::conformance::subject::run(&c, seed, defect);
    ripples::report::write_atomic(out, kit::protocol::render(&records).as_bytes())?;
    Ok(())
}

fn calibrate(
    runs: u64,
    defect_runs: u64,
    replicas: usize,
    variants: Option<&str>,
    models: Option<&str>,
    threads: Option<usize>,
) -> anyhow::Result<()> {
    let threads = super::run::threads(threads)?;
    let all = kit::cases::all()?;
    let (cases, _) = select(&all, None, models, None)?;
    let mut list: Vec<(String, Option<Defect>, u64)> = vec![("correct".into(), None, runs)];
    list.extend(Defect::all().into_iter().map(|d| (d.key().to_owned(), Some(d), defect_runs)));
    if let Some(v) = variants {
        let want: Vec<&str> = v.split(',').map(str::trim).collect();
        if let Some(bad) = want.iter().find(|w| !list.iter().any(|(k, _, _)| k == *w)) {
            let keys: Vec<&str> = list.iter().map(|(k, _, _)| k.as_str()).collect();
            return Err(InputError(format!("--variants: {bad:?} is not one; allowed: {}", keys.join(", "))).into());
        }
        list.retain(|(k, _, _)| want.contains(&k.as_str()));
    }
    say!("| variant | runs | exact | first-step | statistical | kit fails | s per run |");
    say!("|---|---|---|---|---|---|---|");
    for (key, defect, n) in list {
        let start = Instant::now();
        let mut fails = [0u64; 3];
        let mut kit_fails = 0;
        for k in 0..n {
            // Seed ranges of runs never meet each other or the defaults.
            let opt = Options { statistical: replicas, seed_base: (k + 1) * 10_000_000, threads };
            let o = kit::check::check(&cases, &Subject::Engine(defect), &opt, &mut |_, _| {})?;
            for (t, f) in Tier::ALL.iter().zip(fails.iter_mut()) {
                if o.results.iter().any(|r| r.tier == *t && !r.passed()) {
                    *f += 1;
                }
            }
            kit_fails += u64::from(!o.passed);
            // The smallest Holm-adjusted p-value says at which α this run
            // would have failed: the rate at any other α is read off the log.
            let smallest = o.results.iter().flat_map(|r| &r.tests).map(|t| t.adjusted).fold(f64::INFINITY, f64::min);
            let why = o.results.iter().find(|r| !r.passed()).map_or(String::new(), |r| format!(" ({})", r.case));
            eprintln!(
                "{key}: run {} of {n}: {}{why}; smallest Holm-adjusted p {smallest:.3e}",
                k + 1,
                if o.passed { "pass" } else { "FAIL" }
            );
        }
        let per = start.elapsed().as_secs_f64() / n.max(1) as f64;
        let name = defect.map_or("correct implementation", |d| d.name());
        say!("| {name} | {n} | {}/{n} | {}/{n} | {}/{n} | {kit_fails}/{n} | {per:.1} |", fails[0], fails[1], fails[2]);
    }
    Ok(())
}

fn reference(out: Option<&Path>, check: bool, threads: Option<usize>) -> anyhow::Result<()> {
    let threads = super::run::threads(threads)?;
    let cases = kit::cases::all()?;
    let (table, blocks) = kit::reference::render(&cases, threads, &mut |name| eprintln!("reference: {name}"));
    if check {
        let (t, b) = kit::reference::bundled_text();
        if table == t && blocks == b {
            say!("the reference tables of this build are reproduced byte for byte");
            return Ok(());
        }
        anyhow::bail!("the regenerated reference tables differ from this build's");
    }
    let dir = out.expect("clap requires --out without --check");
    std::fs::create_dir_all(dir)?;
    ripples::report::write_atomic(&dir.join(kit::reference::REFERENCE_FILE), table.as_bytes())?;
    ripples::report::write_atomic(&dir.join(kit::reference::BLOCKS_FILE), blocks.as_bytes())?;
    say!("wrote {} and {} in {}", kit::reference::REFERENCE_FILE, kit::reference::BLOCKS_FILE, dir.display());
    Ok(())
}

fn exec_task(kit_dir: &Path, case: &str, seeds: &str, exec: &str, timeout: u64, out: &Path) -> anyhow::Result<()> {
    let all = kit::cases::all()?;
    let c = all.iter().find(|c| c.name() == case).ok_or_else(|| InputError(format!("--case {case}: no such case")))?;
    let seeds = kit::sweep::parse_seeds(seeds)
        .ok_or_else(|| InputError(format!("--seeds {seeds}: expected FIRST-LAST, e.g. 1-100")))?;
    let template = kit::exec::Template::parse(exec)?;
    let record = ripples::sweep::SuiteRecord {
        version: ripples::VERSION.to_owned(),
        args: super::args_without_value_of("--out"),
        rows: Vec::new(),
        provenance: None,
    };
    let timeout = std::time::Duration::from_secs(timeout);
    let (dir, failure) = kit::sweep::exec_task(kit_dir, &all, c, &seeds, &template, timeout, out, &record)?;
    match failure {
        // The program's failure is this task's result: the merge fails the case with it.
        Some(why) => say!("{case}: {why}; recorded in {}", dir.join(kit::sweep::FAILURE_FILE).display()),
        None => say!("wrote {} replicas of {case} into {}", seeds.len(), dir.display()),
    }
    Ok(())
}

/// `sweep merge` of a conformance plan: every task's files judged as one
/// check, `conform.json` and `conform.xml` written into the plan's folder
/// with its manifest.
pub fn merge_plan(plan: &ripples::sweep::Plan, dir: &Path, c: &ripples::sweep::suite::Collected) -> anyhow::Result<()> {
    let threads = super::run::threads(None)?;
    let all = kit::cases::all()?;
    let m = kit::sweep::merged(plan, dir, &all, threads)?;
    kit::folder::verify(&m.kit, &all)?;
    let not_run: Vec<&KitCase> = all.iter().filter(|k| !m.cases.iter().any(|x| x.name() == k.name())).collect();
    let outcome = kit::check::check(&m.cases, &Subject::Files(&m), &m.options, &mut |_, _| {})?;
    print_rows(&m.cases, &outcome)?;
    let name = format!("the conformance plan in {}", dir.display());
    let provenance = ripples::sweep::suite::merge_provenance(&c.accepted, threads);
    let checked = kit::report::Checked {
        cases: &m.cases,
        outcome: &outcome,
        not_run: &not_run,
        subject: &name,
        options: &m.options,
    };
    let json = serde_json::to_string_pretty(&kit::report::json(&checked, &provenance))? + "\n";
    let xml = kit::report::junit(&checked, &provenance);
    ripples::sweep::write_outputs(
        dir,
        &[
            ("conform.json", json.as_bytes()),
            ("conform.xml", xml.as_bytes()),
            (ripples::report::provenance::FILE, provenance.to_yaml().as_bytes()),
        ],
    )
    .map_err(super::sweep_error)?;
    say!(
        "{} ({} tasks); wrote {}/conform.json and conform.xml",
        kit::report::summary(&outcome.results, not_run.len(), outcome.passed),
        c.records.len(),
        dir.display()
    );
    if outcome.passed { Ok(()) } else { Err(Failed.into()) }
}

/// The table of a check.
fn print_rows(cases: &[KitCase], outcome: &kit::check::Outcome) -> anyhow::Result<()> {
    say!("{:<11} {:<40} {:>5}  {:<7} evidence", "tier", "case", "reps", "verdict");
    for (c, r) in cases.iter().zip(&outcome.results) {
        say!(
            "{:<11} {:<40} {:>5}  {:<7} {}",
            r.tier.name(),
            r.case,
            r.replicas,
            kit::report::verdict(r),
            kit::report::evidence(c, r)
        );
    }
    Ok(())
}
