//! `ripples compare`: update-order variants side by side, with CIs.

use super::{InputError, source};
use clap::Args;
use ripples::compare;
use ripples::scene;
use ripples::stats::Summary;
use ripples::update::Order;

#[derive(Args)]
pub struct CompareArgs {
    /// A scene file, or the name of a bundled scene.
    scene: String,
    /// Orders to compare; the first is the reference.
    #[arg(long, value_delimiter = ',', default_value = "synchronous,ascending,descending,random")]
    orders: Vec<String>,
    /// Compare model kinds instead (bfs, nishimori_ouchi, sca): sigma(t)
    /// and h_max(t) side by side, under the scene's order. A kind other
    /// than the scene's uses its bundled scene's parameters.
    #[arg(long, value_delimiter = ',', value_name = "KINDS", conflicts_with = "orders")]
    models: Vec<String>,
    /// Observe every this many steps and compare sigma(t) and h_max(t) of
    /// every model or order over time [default with --models: steps / 10].
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    every: Option<u64>,
    /// Also draw sigma(t) and h_max(t) of every model or order (mean, and
    /// its 95% percentile-bootstrap band from 3 replicas on) into this PNG
    /// file; for orders, implies the comparison over time.
    #[arg(long, value_name = "FILE")]
    plot: Option<std::path::PathBuf>,
    /// Replicas per order (the same seeds in every order).
    #[arg(long, default_value_t = 16, value_parser = clap::value_parser!(u64).range(2..=1_000_000))]
    replicas: u64,
    /// Worker threads (replicas run in parallel) [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Override a scene value, e.g. --set steps=1000 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Also write the table as JSON (docs/json.md), with the scene, seeds
    /// and provenance.
    #[arg(long, value_name = "FILE")]
    json: Option<std::path::PathBuf>,
    /// Also write the table as CSV (docs/json.md).
    #[arg(long, value_name = "FILE")]
    csv: Option<std::path::PathBuf>,
    /// Also write a report folder: DIR/index.html (open it in a browser)
    /// with every row's verdict against the reference, the figures and
    /// compare.json.
    #[arg(long, value_name = "DIR")]
    report: Option<std::path::PathBuf>,
}

/// A statistic as the table prints it: `mean [lo, hi] n=K` (`n/a n=0`
/// when no replica determined it, no interval for one), `p` decimals.
fn show(s: &Summary, p: usize, signed: bool) -> String {
    let f = |x: f64| if signed { format!("{x:+.p$}") } else { format!("{x:.p$}") };
    match (s.mean, s.lo, s.hi) {
        (Some(m), Some(lo), Some(hi)) => format!("{} [{}, {}] n={}", f(m), f(lo), f(hi), s.n),
        (Some(m), ..) => format!("{} n={}", f(m), s.n),
        (None, ..) => format!("n/a n={}", s.n),
    }
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v}"))
}

fn write_outputs(a: &CompareArgs, json: &serde_json::Value, csv: impl FnOnce() -> String) -> anyhow::Result<()> {
    if let Some(path) = &a.json {
        ripples::report::write_atomic(path, serde_json::to_string_pretty(json)?.as_bytes())?;
    }
    if let Some(path) = &a.csv {
        ripples::report::write_atomic(path, csv().as_bytes())?;
    }
    Ok(())
}

fn replica_seeds(base: u64, replicas: u64) -> Vec<u64> {
    (0..replicas as usize).map(|r| ripples::ensemble::replica_seed(base, r)).collect()
}

fn order(name: &str) -> anyhow::Result<Order> {
    Order::ALL.into_iter().find(|o| o.name() == name).ok_or_else(|| {
        InputError(format!("--orders: unknown order {name:?}; allowed: synchronous, ascending, descending, random"))
            .into()
    })
}

pub fn compare(a: CompareArgs) -> anyhow::Result<()> {
    let loaded = scene::load(&source(&a.scene)?, &a.set)?;
    // Output files are checked before the work, not after.
    for path in [&a.json, &a.csv].into_iter().flatten() {
        ripples::report::check_output_file(path)?;
    }
    if let Some(dir) = &a.report {
        ripples::report::check_report_dir(dir)?;
    }
    if !a.models.is_empty() {
        return over_time(&a, &loaded, Variants::Models);
    }
    let orders = a.orders.iter().map(|o| order(o)).collect::<anyhow::Result<Vec<_>>>()?;
    if let Some(twice) = scene::first_repeat(&orders) {
        return Err(InputError(format!("--orders: {} is listed twice", twice.name())).into());
    }
    if a.every.is_some() || a.plot.is_some() {
        return over_time(&a, &loaded, Variants::Orders(orders));
    }
    let threads = super::run::threads(a.threads)?;
    // compare keeps each replica's last observation only.
    guard(&loaded, &orders, loaded.run.steps.max(1), a.replicas, threads)?;
    let c = compare::compare(&loaded.run, &loaded.output.quantities, &orders, a.replicas as usize, threads);
    say!(
        "{} at step {}, {} replicas per order, common random numbers (replica r has the same seed in every order)",
        loaded.scene.name.0,
        loaded.run.steps,
        c.replicas
    );
    for (q, name) in c.observables.iter().enumerate() {
        say!("\n{name}");
        for (o, order) in c.orders.iter().enumerate() {
            let cell = &c.cells[o][q];
            let mean = show(&cell.mean, 4, false);
            let diff = match &cell.versus_reference {
                None => "reference".to_string(),
                Some(v) => format!(
                    "diff {} p={}{}; pairing removed {}",
                    show(&v.difference, 4, true),
                    v.p_value.map_or("n/a".to_string(), |p| format!("{p:.3}")),
                    match (v.p_value, &v.note) {
                        (Some(p), _) if p < 0.05 => " *".to_string(),
                        (None, Some(why)) => format!(" ({why})"),
                        _ => String::new(),
                    },
                    v.variance_removed.map_or("n/a".to_string(), |x| format!("{:.0}% of the variance", 100.0 * x))
                ),
            };
            say!("  {:<12} {mean:<40} {diff}", order.name());
        }
    }
    say!("\ncost per site-update (this machine, {}):", super::threads_word(threads));
    for (o, ns) in c.orders.iter().zip(&c.ns_per_site_update) {
        say!("  {:<12} {ns:.1} ns", o.name());
    }
    let rows = || {
        let mut out = Vec::new();
        for (q, name) in c.observables.iter().enumerate() {
            for (o, order) in c.orders.iter().enumerate() {
                out.push((name.as_str(), order.name(), &c.cells[o][q], c.ns_per_site_update[o]));
            }
        }
        out
    };
    let provenance = ripples::report::provenance::Provenance::capture(threads);
    let verdicts = ripples::report::compare_report::order_verdicts(&c);
    let doc = {
        use serde_json::json;
        let rows: Vec<serde_json::Value> = rows()
            .into_iter()
            .map(|(name, order, cell, ns)| {
                json!({
                    "observable": name,
                    "order": order,
                    "mean": cell.mean,
                    "versus_reference": cell.versus_reference.as_ref().map(|v| json!({
                        "n": v.n,
                        "difference": v.difference,
                        "p_value": v.p_value,
                        "variance_removed": v.variance_removed,
                        "note": v.note,
                    })),
                    "ns_per_site_update": ns,
                })
            })
            .collect();
        json!({
            "kind": "ripples-compare",
            "format_version": 1,
            "scene": loaded.scene.name.0,
            "sites": loaded.run.kernel.sites,
            "step": loaded.run.steps,
            "replicas": c.replicas,
            "seeds": replica_seeds(loaded.run.kernel.seed, a.replicas),
            "reference": c.orders[0].name(),
            "orders": c.orders.iter().map(|o| o.name()).collect::<Vec<_>>(),
            "observables": c.observables,
            "level": 0.95,
            "rows": rows,
            "report_rows": ripples::report::html::report_rows(&verdicts),
            "provenance": provenance,
        })
    };
    write_outputs(&a, &doc, || {
        let mut csv = String::from(
            "observable,order,mean_n,mean,mean_lo,mean_hi,diff_n,diff_mean,diff_lo,diff_hi,p_value,variance_removed,ns_per_site_update\n",
        );
        for (name, order, cell, ns) in rows() {
            let m = &cell.mean;
            csv += &format!("{name},{order},{},{},{},{}", m.n, opt(m.mean), opt(m.lo), opt(m.hi));
            match &cell.versus_reference {
                Some(v) => {
                    let d = &v.difference;
                    csv += &format!(
                        ",{},{},{},{},{},{}",
                        d.n,
                        opt(d.mean),
                        opt(d.lo),
                        opt(d.hi),
                        opt(v.p_value),
                        opt(v.variance_removed)
                    )
                }
                None => csv += ",,,,,,",
            }
            csv += &format!(",{ns}\n");
        }
        csv
    })?;
    if let Some(dir) = &a.report {
        let index = ripples::report::compare_report::write_orders(dir, &c, &loaded.scene.name.0, &doc, &provenance)?;
        say!("report: {}", index.display());
    }
    Ok(())
}

/// The resource guard of `run --replicas`, for the scene under each order
/// compared, observed every `every` steps: refuse before allocating
/// anything.
fn guard(loaded: &scene::Loaded, orders: &[Order], every: u64, replicas: u64, threads: usize) -> anyhow::Result<()> {
    let at_once = replicas.min(threads as u64);
    for &o in orders {
        let mut variant = loaded.clone();
        variant.run.kernel.order = o;
        variant.output.observe_every = every;
        let need = ripples::report::ensemble_memory(&variant, replicas, at_once);
        ripples::report::guard(need, 1, None, "lower --replicas or --threads, or the lattice")?;
    }
    Ok(())
}

/// What a comparison over time runs: model kinds, or the scene's orders.
enum Variants {
    Models,
    Orders(Vec<Order>),
}

/// sigma(t) and h_max(t) of every model kind or order, as a table, JSON,
/// CSV and a figure.
fn over_time(a: &CompareArgs, loaded: &scene::Loaded, variants: Variants) -> anyhow::Result<()> {
    use ripples::compare::models::{self, HMAX, SIGMA};
    use ripples::model::Kind;
    use ripples::report::reproduce::Compared;
    let mut kinds = Vec::new();
    if let Variants::Models = variants {
        if let Some(m) = scene::first_repeat(&a.models) {
            return Err(InputError(format!("--models: {m} is listed twice")).into());
        }
        for m in &a.models {
            let Some(k) = Kind::from_name(m) else {
                let allowed = Kind::names().join(", ");
                return Err(InputError(format!("--models: unknown model {m:?}; allowed: {allowed}")).into());
            };
            kinds.push(k.name());
        }
    }
    let threads = super::run::threads(a.threads)?;
    if let Some(p) = &a.plot {
        ripples::report::check_output_file(p)?;
    }
    let steps = loaded.run.steps;
    let every = a.every.unwrap_or_else(|| steps.max(1).div_ceil(10));
    let (runs, what) = match &variants {
        Variants::Models => {
            // The other kinds run on the same lattice; their buffers are of
            // the same order as this scene's.
            guard(loaded, &[loaded.run.kernel.order], every, a.replicas, threads)?;
            let runs = models::compare(&loaded.run, &kinds, a.replicas as usize, every, threads)
                .map_err(|e| InputError(format!("--models: {e}")))?;
            (runs, Compared::Models)
        }
        Variants::Orders(orders) => {
            guard(loaded, orders, every, a.replicas, threads)?;
            (models::orders(&loaded.run, orders, a.replicas as usize, every, threads), Compared::Orders)
        }
    };
    let noun = what.noun();
    let order_text = match what {
        Compared::Models => format!(", order {}", loaded.run.kernel.order.name()),
        Compared::Orders => String::new(),
    };
    say!(
        "{} ({} sites, {steps} steps{order_text}), {} replicas per {noun} with the same seeds; mean [95% CI]",
        loaded.scene.name.0,
        loaded.run.kernel.sites,
        a.replicas
    );
    if what == Compared::Models {
        for r in &runs {
            say!("  {:<16} {}", r.name, r.params);
        }
    }
    let columns = [(SIGMA, "sigma", "sigma (median x_s/x_l over ripples)"), (HMAX, "h_max", "h_max (grains)")];
    for (col, _, title) in columns {
        say!("\n{title}");
        say_part!("  {:>8}", "step");
        for r in &runs {
            say_part!("  {:<34}", r.name);
        }
        say!();
        for (k, t) in runs[0].steps().iter().enumerate() {
            say_part!("  {t:>8}");
            for r in &runs {
                say_part!("  {:<34}", show(&r.at(k, col), 3, false));
            }
            say!();
        }
    }
    let scene = &loaded.scene.name.0;
    if let Some(p) = &a.plot {
        ripples::report::reproduce::compare_figure(p, scene, &loaded.run, &runs, a.replicas as usize, what)?;
    }
    let rows = || {
        let mut out = Vec::new();
        for (col, name, _) in columns {
            for r in &runs {
                for (k, t) in r.steps().iter().enumerate() {
                    out.push((name, r.name, *t, r.at(k, col)));
                }
            }
        }
        out
    };
    let provenance = ripples::report::provenance::Provenance::capture(threads);
    let report_columns: Vec<(usize, &str)> = columns.iter().map(|c| (c.0, c.1)).collect();
    let verdicts = ripples::report::compare_report::over_time_verdicts(&runs, &report_columns);
    let doc = {
        use serde_json::json;
        let mut doc = json!({
            "kind": format!("ripples-compare-{noun}s"),
            "format_version": 1,
            "scene": loaded.scene.name.0,
            "sites": loaded.run.kernel.sites,
            "steps": steps,
            "every": every,
            "replicas": a.replicas,
            "seeds": replica_seeds(loaded.run.kernel.seed, a.replicas),
            "observables": columns.iter().map(|c| c.1).collect::<Vec<_>>(),
            "level": 0.95,
            "rows": rows().into_iter().map(|(name, variant, step, s)| json!({
                "observable": name, noun: variant, "step": step, "mean": s,
            })).collect::<Vec<_>>(),
            "report_rows": ripples::report::html::report_rows(&verdicts),
            "provenance": provenance,
        });
        match what {
            Compared::Models => {
                doc["order"] = json!(loaded.run.kernel.order.name());
                doc["models"] =
                    json!(runs.iter().map(|r| json!({"model": r.name, "params": r.params})).collect::<Vec<_>>());
            }
            Compared::Orders => {
                doc["params"] = json!(runs[0].params);
                doc["orders"] = json!(runs.iter().map(|r| r.name).collect::<Vec<_>>());
            }
        }
        doc
    };
    write_outputs(a, &doc, || {
        let mut csv = format!("observable,{noun},step,mean_n,mean,mean_lo,mean_hi\n");
        for (name, variant, step, s) in rows() {
            csv += &format!("{name},{variant},{step},{},{},{},{}\n", s.n, opt(s.mean), opt(s.lo), opt(s.hi));
        }
        csv
    })?;
    if let Some(dir) = &a.report {
        use ripples::report::compare_report;
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
        let figure = "over-time.png";
        let replicas = a.replicas as usize;
        ripples::report::reproduce::compare_figure(&dir.join(figure), scene, &loaded.run, &runs, replicas, what)?;
        let index =
            compare_report::write_over_time(dir, &runs, &report_columns, noun, scene, figure, &doc, &provenance)?;
        say!("report: {}", index.display());
    }
    Ok(())
}
