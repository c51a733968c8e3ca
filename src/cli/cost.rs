//! `ripples cost`: what accuracy costs in time, as tables (and CSV and a
//! plot with `--out`).

use super::InputError;
use clap::Args;
use indicatif::ProgressBar;
use ripples::cost::{self, PrecisionRow};
use ripples::report::plot::{Chart, Series, line_chart};
use ripples::stats::Estimate;
use ripples::update::Order;
use std::fmt::Write;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct CostArgs {
    /// Also write precision.csv, fidelity.csv, orders.csv, precision.png and
    /// provenance.yaml into DIR.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Worker threads (replicas run in parallel) [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Replace the files of an earlier `ripples cost --out DIR`.
    #[arg(long, requires = "out")]
    force: bool,
    /// Replicas per order in the update-order table.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u64).range(2..=1000))]
    order_replicas: u64,
}

/// What `--out` writes, and their manifest (written last).
const FILES: [&str; 5] = ["precision.csv", "fidelity.csv", "orders.csv", "precision.png", "provenance.yaml"];
const MANIFEST: &str = ripples::report::manifest::FILE;

/// The scene of the update-order table, and its length.
const ORDER_SCENE: &str = "sigma-evolution";
const ORDER_STEPS: &str = "steps=2000";

pub fn cost(a: CostArgs) -> anyhow::Result<()> {
    let threads = super::run::threads(a.threads)?;
    if let Some(dir) = &a.out {
        // Refuse before the work, not after it.
        let existing: Vec<&str> = FILES.into_iter().chain([MANIFEST]).filter(|f| dir.join(f).exists()).collect();
        if !existing.is_empty() && !a.force {
            return Err(InputError(format!(
                "--out {}: holds {} from an earlier run; use --force to replace them, or another --out",
                dir.display(),
                existing.join(", ")
            ))
            .into());
        }
        if dir.exists() && !dir.is_dir() {
            return Err(InputError(format!("--out {}: exists and is not a folder", dir.display())).into());
        }
        // Made (to find a folder that cannot be) and taken away again, so an
        // interrupted run leaves no empty folder; made for good before the
        // files are written.
        for made in make_dir(dir)?.iter().rev() {
            let _ = std::fs::remove_dir(made);
        }
    }
    let runs = cost::OBSERVABLES.len() * (2 * cost::REPLICAS.len() + cost::APPROXIMATIONS.len());
    let bar = ProgressBar::new(runs as u64 + 2);
    let rows = cost::precision(threads, &mut |_| bar.inc(1));
    let fidelity = cost::fidelity(threads, &mut |_| bar.inc(1));
    let kernels = kernel_speeds()?;
    bar.inc(1);
    let src = ripples::bundled::find(ORDER_SCENE).expect("bundled").source();
    let loaded = ripples::scene::load(&src, &[ORDER_STEPS.into()])?;
    let quantities = [ripples::observe::Quantity::HMax];
    let c = ripples::compare::compare(&loaded.run, &quantities, &Order::ALL, a.order_replicas as usize, threads);
    bar.finish_and_clear();

    let cpu = ripples::report::provenance::cpu_model();
    say!(
        "What accuracy costs, on this machine ({cpu}, {}); 95 % intervals over replicas",
        super::threads_word(threads)
    );
    say!("\n1. Statistical precision vs time");
    say!(
        "{:<13} {:>8} {:>6} {:>13} {:<28} {:>10} {:>8} {:>8}",
        "observable",
        "replicas",
        "steps",
        "site-updates",
        "estimate [95% CI]",
        "half-width",
        "relative",
        "wall s"
    );
    for r in &rows {
        let (e, hw, rel) = match &r.estimate {
            Ok(e) => (
                interval(e),
                format!("{:.4}", e.half_width()),
                // Relative to an estimate whose interval contains 0 says nothing.
                if e.excludes_zero() {
                    format!("{:.1}%", 100.0 * e.half_width() / e.value.abs())
                } else {
                    "(CI ∋ 0)".into()
                },
            ),
            Err(why) => (undetermined(why), String::new(), String::new()),
        };
        say!(
            "{:<13} {:>8} {:>6} {:>13.2e} {:<28} {:>10} {:>8} {:>8.2}",
            r.observable,
            r.replicas,
            r.steps,
            r.site_updates,
            e,
            hw,
            rel,
            r.seconds
        );
    }
    for o in cost::OBSERVABLES {
        say!("  {}: {}", o.name, o.regime);
    }
    say!("\n2. Kernel fidelity vs speed (opt-in approximations, scene key update.precision; default exact)");
    let exact_ns = kernels[0].1;
    say!("  kernel alone, bench fixture (N=2^16 R=32 S=8, developed bed), 1 thread, ns per site-update:");
    say!("  {:<10} {:>8.2}", "exact", exact_ns);
    for (name, ns) in &kernels[1..] {
        say!("  {name:<10} {ns:>8.2}   speed-up {:.2}×", exact_ns / ns);
    }
    say!(
        "{:<10} {:<13} {:<28} {:<30} {:>9}",
        "precision",
        "observable",
        "exact [95% CI]",
        "approx − exact [95% CI]",
        "speed-up"
    );
    let show = |e: &Result<Estimate, String>, signed: bool| match e {
        Ok(e) if signed => signed_interval(e),
        Ok(e) => interval(e),
        Err(why) => undetermined(why),
    };
    for r in &fidelity {
        say!(
            "{:<10} {:<13} {:<28} {:<30} {:>8.2}×",
            r.approximation,
            r.observable,
            show(&r.exact, false),
            show(&r.bias, true),
            r.speedup
        );
    }
    say!(
        "  {} replicas per variant on the long runs of table 1, paired by seed; speed-up: the ensembles' wall time\n  \
         (faster of two runs each). An interval containing 0 is no detectable bias at that precision.",
        cost::FIDELITY_REPLICAS
    );
    for a in cost::APPROXIMATIONS {
        say!("  {}: {}", a.name, a.what);
    }
    say!("\n3. Update order: cost per step beside the size of its effect");
    say!(
        "  {} (steps 2000), {} replicas per order with common random numbers; differences to synchronous",
        ORDER_SCENE,
        c.replicas
    );
    say!("{:<12} {:>16}   {:<34} {:<34}", "order", "ns/site-update", "sigma diff [95% CI]", "h_max diff [95% CI]");
    let sigma = c.observables.iter().position(|n| n == "sigma").expect("compared");
    let hmax = c.observables.iter().position(|n| n == "h_max").expect("compared");
    let diff = |o: usize, q: usize| -> String {
        match &c.cells[o][q].versus_reference {
            None => "reference".into(),
            // The paired t test where it is defined; otherwise why not.
            Some(v) => match (v.p_value, v.difference.estimate(0.95)) {
                (Some(p), Some(d)) => format!("{}{}", signed_interval(&d), if p < 0.05 { " *" } else { "" }),
                _ => undetermined(v.note.as_deref().unwrap_or("no paired difference")),
            },
        }
    };
    for (o, order) in c.orders.iter().enumerate() {
        say!("{:<12} {:>16.1}   {:<34} {:<34}", order.name(), c.ns_per_site_update[o], diff(o, sigma), diff(o, hmax));
    }
    say!("  * the interval excludes 0 (p < 0.05)");

    if let Some(dir) = &a.out {
        let mut csv = String::from("observable,replicas,steps,site_updates,estimate,lo,hi,seconds\n");
        for r in &rows {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{}",
                r.observable,
                r.replicas,
                r.steps,
                r.site_updates,
                csv_cells(r.estimate.as_ref().ok()),
                r.seconds
            );
        }
        let mut orders =
            String::from("order,ns_per_site_update,sigma_diff,sigma_lo,sigma_hi,h_max_diff,h_max_lo,h_max_hi\n");
        for (o, order) in c.orders.iter().enumerate() {
            let cell = |q: usize| match &c.cells[o][q].versus_reference {
                Some(v) if v.p_value.is_some() => csv_cells(v.difference.estimate(0.95).as_ref()),
                _ => csv_cells(None),
            };
            let _ = writeln!(orders, "{},{},{},{}", order.name(), c.ns_per_site_update[o], cell(sigma), cell(hmax));
        }
        let mut fid = String::from("precision,observable,exact,exact_lo,exact_hi,bias,bias_lo,bias_hi,speedup\n");
        let cells = |e: &Result<Estimate, String>| csv_cells(e.as_ref().ok());
        for r in &fidelity {
            let _ = writeln!(
                fid,
                "{},{},{},{},{}",
                r.approximation,
                r.observable,
                cells(&r.exact),
                cells(&r.bias),
                r.speedup
            );
        }
        make_dir(dir)?;
        // The old manifest goes first: files replaced part-way (a full disk)
        // are then beside none, which says they are no result.
        if dir.join(MANIFEST).exists() {
            std::fs::remove_file(dir.join(MANIFEST))?;
        }
        ripples::report::write_atomic(&dir.join("precision.csv"), csv.as_bytes())?;
        ripples::report::write_atomic(&dir.join("fidelity.csv"), fid.as_bytes())?;
        ripples::report::write_atomic(&dir.join("orders.csv"), orders.as_bytes())?;
        line_chart(&dir.join("precision.png"), &chart(&rows), 900, 600)?;
        let provenance = ripples::report::provenance::Provenance::capture(threads);
        ripples::report::write_atomic(&dir.join(ripples::report::provenance::FILE), provenance.to_yaml().as_bytes())?;
        use ripples::report::manifest::{Manifest, Scope};
        Manifest::of_files(dir, &FILES, Scope::Listed)?.write(dir)?;
        say!("\nwrote {}, {MANIFEST} into {}", FILES.join(", "), dir.display());
    }
    Ok(())
}

/// `create_dir_all(dir)`, returning the folders it made, outermost first.
fn make_dir(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let missing: Vec<PathBuf> =
        dir.ancestors().take_while(|a| !a.as_os_str().is_empty() && !a.exists()).map(Path::to_path_buf).collect();
    std::fs::create_dir_all(dir).map_err(|e| InputError(format!("--out {}: {e}", dir.display())))?;
    Ok(missing.into_iter().rev().collect())
}

/// `value [lo, hi]` to four decimals.
fn interval(e: &Estimate) -> String {
    format!("{:.4} [{:.4}, {:.4}]", e.value, e.lo, e.hi)
}

/// The same with signs, for differences.
fn signed_interval(e: &Estimate) -> String {
    format!("{:+.4} [{:+.4}, {:+.4}]", e.value, e.lo, e.hi)
}

fn undetermined(why: &str) -> String {
    format!("undetermined ({why})")
}

/// `value,lo,hi` as CSV cells, empty when there is no estimate.
fn csv_cells(e: Option<&Estimate>) -> String {
    e.map_or(",,".into(), |e| format!("{},{},{}", e.value, e.lo, e.hi))
}

/// Relative half-width against wall time, one line per observable and
/// run length (the points are its replica counts).
fn chart(rows: &[PrecisionRow]) -> Chart {
    let mut series = Vec::new();
    for o in cost::OBSERVABLES {
        for &steps in &o.steps {
            let points = rows
                .iter()
                .filter(|r| r.observable == o.name && r.steps == steps)
                .filter_map(|r| {
                    let e = r.estimate.as_ref().ok().filter(|e| e.excludes_zero())?;
                    Some((r.seconds, e.half_width() / e.value.abs()))
                })
                .collect();
            series.push(Series { label: format!("{} ({steps} steps)", o.name), points, band: None, markers: true });
        }
    }
    Chart {
        title: "CI half-width / estimate vs wall time (4 and 16 replicas)".into(),
        x_label: "wall time (s, this machine)".into(),
        y_label: "relative CI half-width (1)".into(),
        series,
        log_x: true,
        log_y: true,
        ..Chart::default()
    }
}

/// The exact kernel and each approximation on the bench fixture, timed in
/// this run (best of 5 interleaved samples, as `ripples bench` compares them).
fn kernel_speeds() -> anyhow::Result<Vec<(&'static str, f64)>> {
    let names: Vec<(&'static str, &str)> = std::iter::once(("exact", "synchronous"))
        .chain(cost::APPROXIMATIONS.iter().map(|a| (a.name, a.bench_case)))
        .collect();
    let cases: Vec<_> =
        names.iter().map(|(_, c)| ripples::bench::find(c).expect("a bench case per approximation")).collect();
    let fixtures = ripples::bench::Fixtures::for_cases(&cases, |_| None);
    let t = ripples::bench::timing::time(&cases, &fixtures, 5)?;
    Ok(names.iter().zip(t).map(|((name, _), t)| (*name, t.ns_per_site_update_min)).collect())
}
