//! `ripples reproduce`: the paper's figures as PNG, each with the CSV behind
//! it, from the bundled scene of each figure.

use super::caption::{self, Params, Varied};
use super::plot::{self, Chart, Series};
use super::{Error, OutDir, io};
use crate::compare::models::ModelRun;
use crate::engine::{RunSpec, Simulation, pool};
use crate::ensemble;
use crate::observe::ripples::{Segmentation, stats as ripple_stats};
use crate::observe::{Quantity, measure_one};
use crate::scene::{self, Loaded};
use crate::stats;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A written figure.
pub struct Figure {
    pub name: &'static str,
    pub caption: String,
    pub files: Vec<PathBuf>,
}

fn bundled(name: &str) -> Loaded {
    let b = crate::bundled::find(name).expect("figure scenes are bundled");
    scene::load(&b.source(), &[]).expect("bundled scenes are valid")
}

fn write(path: &Path, text: &str) -> Result<(), Error> {
    std::fs::write(path, text).map_err(io(path))
}

fn with_shift(spec: &RunSpec, shift: i64) -> RunSpec {
    let mut s = spec.clone();
    let p = s.kernel.model.bfs_mut().expect("a BFS scene");
    p.shift = shift;
    s
}

fn with_beta_d(spec: &RunSpec, bd: f64) -> RunSpec {
    let mut s = spec.clone();
    let p = s.kernel.model.bfs_mut().expect("a BFS scene");
    p.beta_deposition = bd;
    s
}

/// Snapshots of one run at `count` evenly spaced steps (figs. 4–6).
fn snapshots(dir: &Path, name: &'static str, scene: &str, caption: &str, count: u64) -> Result<Figure, Error> {
    let l = bundled(scene);
    let mut sim = Simulation::new(&l.run, pool(1).expect("thread pool"));
    let mut panels = Vec::new();
    let mut csv = String::from("step,site,height\n");
    for k in 0..count {
        let t = l.run.steps * k / (count - 1);
        sim.run_to(t, &mut [], &mut |_| true);
        let h = sim.state().into_owned().h;
        for (i, v) in h.iter().enumerate() {
            let _ = writeln!(csv, "{t},{i},{v}");
        }
        panels.push((format!("t = {t}"), h));
    }
    let (png, data) = (dir.join(format!("{name}.png")), dir.join(format!("{name}.csv")));
    let line = caption::param_line(&Params::run(&l.scene.name.0, &l.run.kernel));
    plot::profile_panels(&png, caption, &line, &panels, 1000, 180 * count as u32 + 100)?;
    write(&data, &csv)?;
    Ok(Figure { name, caption: caption.into(), files: vec![png, data] })
}

/// Mean over replicas at every observation with a band: the 95 %
/// percentile-bootstrap interval of the mean
/// ([`stats::summarize_bootstrap`]: inside the quantity's support, none
/// below 3 replicas). Observations where a replica's value is undetermined
/// (e.g. sigma before every replica has ripples) are left out.
pub fn mean_band(label: String, reps: &[ensemble::Replica], col: usize) -> Series {
    let mut points = Vec::new();
    let mut band = Vec::new();
    for (k, &t) in reps[0].steps.iter().enumerate() {
        let xs = stats::finite(&reps.iter().map(|r| r.series[k][col]).collect::<Vec<_>>());
        if xs.len() < reps.len() {
            continue;
        }
        let s = stats::summarize_bootstrap(&xs, 0.95, crate::compare::models::band_seed(t, col));
        if let Some(m) = s.mean {
            points.push((t as f64, m));
        }
        if let (Some(lo), Some(hi)) = (s.lo, s.hi) {
            band.push((t as f64, lo, hi));
        }
    }
    Series { label, points, band: (!band.is_empty()).then_some(band), markers: false }
}

const SHIFTS: [i64; 4] = [2, 4, 8, 16];

fn sigma_and_repose(s: &crate::lattice::State) -> Vec<f64> {
    let st = ripple_stats(&s.h, &Segmentation::default());
    vec![
        st.sigma_median.unwrap_or(f64::NAN),
        st.repose_mean.map_or(f64::NAN, f64::to_degrees),
        measure_one(s, Quantity::HMax).as_f64().unwrap_or(f64::NAN),
    ]
}

/// Figs. 8 and 10 share their runs: sigma(t), the repose angle and h_max(t)
/// for each shift.
fn shift_sweep(dir: &Path, threads: usize, replicas: usize) -> Result<Vec<Figure>, Error> {
    let sig = bundled("sigma-evolution");
    let hm = bundled("hmax-growth");
    let (mut s_series, mut h_series) = (Vec::new(), Vec::new());
    let (mut s_as, mut theta) = (Vec::new(), Vec::new());
    let mut csv8 = String::from("shift,s_over_r,step,replica,sigma,repose_deg\n");
    let mut csv10 = String::from("shift,s_over_r,step,replica,h_max\n");
    for shift in SHIFTS {
        let x = shift as f64 / 32.0;
        let reps =
            ensemble::run(&with_shift(&sig.run, shift), sig.run.kernel.seed, replicas, 100, threads, sigma_and_repose);
        for (r, rep) in reps.iter().enumerate() {
            for (k, v) in rep.series.iter().enumerate() {
                let _ = writeln!(csv8, "{shift},{x},{},{r},{},{}", rep.steps[k], v[0], v[1]);
            }
        }
        s_series.push(mean_band(format!("S/R = {x}"), &reps, 0));
        let late = reps[0].steps.len() * 2 / 3;
        for (col, out) in [(0, &mut s_as), (1, &mut theta)] {
            let per: Vec<f64> = reps
                .iter()
                .filter_map(|r| {
                    stats::mean(&stats::finite(&r.series[late..].iter().map(|v| v[col]).collect::<Vec<_>>())).ok()
                })
                .collect();
            if let Ok(e) = stats::mean_ci(&per, 0.95) {
                out.push((x, e));
            }
        }
        let reps =
            ensemble::run(&with_shift(&hm.run, shift), hm.run.kernel.seed, replicas, 100, threads, sigma_and_repose);
        for (r, rep) in reps.iter().enumerate() {
            for (k, v) in rep.series.iter().enumerate() {
                let _ = writeln!(csv10, "{shift},{x},{},{r},{}", rep.steps[k], v[2]);
            }
        }
        h_series.push(mean_band(format!("S/R = {x}"), &reps, 2));
    }
    let inset = |title: &str, y: &str, pts: &[(f64, stats::Estimate)]| Chart {
        title: title.into(),
        x_label: "S/R".into(),
        y_label: y.into(),
        series: vec![Series {
            label: title.into(),
            points: pts.iter().map(|(x, e)| (*x, e.value)).collect(),
            band: Some(pts.iter().map(|(x, e)| (*x, e.lo, e.hi)).collect()),
            markers: true,
        }],
        ..Chart::default()
    };
    let mut insets = String::from("s_over_r,sigma_as,sigma_lo,sigma_hi,repose_deg,repose_lo,repose_hi\n");
    for ((x, a), (_, b)) in s_as.iter().zip(&theta) {
        let _ = writeln!(insets, "{x},{},{},{},{},{},{}", a.value, a.lo, a.hi, b.value, b.lo, b.hi);
    }
    let swept = |l: &Loaded| {
        caption::param_line(&Params {
            replicas: Some(replicas),
            varied: Varied::Shift(&SHIFTS),
            ..Params::run(&l.scene.name.0, &l.run.kernel)
        })
    };
    let chart8 = Chart {
        title: "Fig. 8: ripple asymmetry sigma(t), 95% bootstrap bands".into(),
        subtitle: swept(&sig),
        x_label: "time t (steps)".into(),
        y_label: "aspect ratio sigma = x_s / x_l".into(),
        series: s_series,
        inset: Some(Box::new(inset("sigma_as (late mean)", "sigma_as", &s_as))),
        inset2: Some(Box::new(inset("repose angle", "theta_r (degrees)", &theta))),
        ..Chart::default()
    };
    let chart10 = Chart {
        title: "Fig. 10: maximum ripple height h_max(t), 95% bootstrap bands".into(),
        subtitle: swept(&hm),
        x_label: "time t (steps)".into(),
        y_label: "h_max = max h - min h (grains)".into(),
        series: h_series,
        ..Chart::default()
    };
    let names = ["fig8_sigma.png", "fig8_sigma.csv", "fig8_insets.csv", "fig10_hmax.png", "fig10_hmax.csv"];
    let p: Vec<PathBuf> = names.iter().map(|n| dir.join(n)).collect();
    plot::line_chart(&p[0], &chart8, 1000, 650)?;
    write(&p[1], &csv8)?;
    write(&p[2], &insets)?;
    plot::line_chart(&p[3], &chart10, 1000, 650)?;
    write(&p[4], &csv10)?;
    Ok(vec![
        Figure {
            name: "fig8",
            caption: "sigma(t) for several S/R; insets: sigma_as(S/R) and theta_r(S/R)".into(),
            files: p[..3].to_vec(),
        },
        Figure { name: "fig10", caption: "h_max(t) for several S/R".into(), files: p[3..].to_vec() },
    ])
}

const BETA_D: [f64; 6] = [0.1, 0.25, 0.5, 1.0, 2.0, 3.0];
/// Fig. 9 pools the tracers of this many runs per β_d.
const FIG9_REPLICAS: usize = 2;

/// Fig. 9: ρ(l) for β_d = 0.1 and 1 with the flat-bed theory, inset λ(β_d).
fn deposition(dir: &Path, threads: usize) -> Result<Figure, Error> {
    let l = bundled("deposition-length");
    let mut series = Vec::new();
    let mut csv = String::from("beta_d,distance,count,rho,rho_theory\n");
    let mut lambda = Vec::new();
    let mut theory = Vec::new();
    for bd in BETA_D {
        let reps =
            ensemble::run(&with_beta_d(&l.run, bd), l.run.kernel.seed, FIG9_REPLICAS, l.run.steps, threads, |_| {
                Vec::new()
            });
        let mut pooled: Option<crate::tracers::Tracers> = None;
        for r in &reps {
            let t = r.tracers.as_ref().expect("the scene has tracers");
            match pooled.as_mut() {
                None => pooled = Some(t.clone()),
                Some(acc) => acc.hist.iter_mut().zip(&t.hist).for_each(|(a, b)| *a += b),
            }
        }
        let pooled = pooled.expect("two replicas");
        let hist = pooled.hist.clone();
        let total: u64 = hist.iter().sum();
        let p = (-bd).exp();
        let hop = crate::engine::tracer_hop(&l.run.kernel) as u64;
        if let Ok(f) = pooled.fit(hop, 0.95) {
            lambda.push((bd, f.decay_length()));
        }
        theory.push((bd, -1.0 / (1.0 - p).ln()));
        let last = hist.iter().rposition(|&c| c > 0).unwrap_or(0);
        let mut pts = Vec::new();
        let mut th = Vec::new();
        for (d, &c) in hist.iter().enumerate().take(last + 1).skip(1) {
            let rho = c as f64 / total.max(1) as f64;
            let rt = (1.0 - p).powi(d as i32 - 1) * p;
            let _ = writeln!(csv, "{bd},{d},{c},{rho},{rt}");
            pts.push((d as f64, rho));
            th.push((d as f64, rt));
        }
        if bd == 0.1 || bd == 1.0 {
            series.push(Series { label: format!("β_d = {bd}"), points: pts, band: None, markers: true });
            series.push(Series { label: format!("theory, β_d = {bd}"), points: th, band: None, markers: false });
        }
    }
    let inset = Chart {
        title: "decay length".into(),
        x_label: "β_d".into(),
        y_label: "λ (sites)".into(),
        series: vec![
            Series {
                label: "measured".into(),
                points: lambda.iter().map(|(b, e)| (*b, e.value)).collect(),
                band: Some(lambda.iter().map(|(b, e)| (*b, e.lo, e.hi)).collect()),
                markers: true,
            },
            Series { label: "−1/ln(1 − exp(−β_d))".into(), points: theory, band: None, markers: false },
        ],
        log_y: true,
        ..Chart::default()
    };
    let chart = Chart {
        title: "Fig. 9: density of tracers by deposition distance (flat frozen bed)".into(),
        subtitle: caption::param_line(&Params {
            replicas: Some(FIG9_REPLICAS),
            varied: Varied::BetaDeposition(&BETA_D),
            ..Params::run(&l.scene.name.0, &l.run.kernel)
        }),
        x_label: "deposition distance l (sites)".into(),
        y_label: "rho(l) (fraction of deposits)".into(),
        series,
        log_y: true,
        inset: Some(Box::new(inset)),
        ..Chart::default()
    };
    let (png, data) = (dir.join("fig9_deposition.png"), dir.join("fig9_deposition.csv"));
    plot::line_chart(&png, &chart, 1000, 650)?;
    write(&data, &csv)?;
    Ok(Figure {
        name: "fig9",
        caption: "rho(l) for beta_d = 0.1 and 1; inset lambda(beta_d)".into(),
        files: vec![png, data],
    })
}

/// The comparison models (the paper's discussion of fig. 8): σ(t) and
/// h_max(t) of BFS, Nishimori–Ouchi and SCA on the `nishimori-ouchi`
/// scene's bed, each model with its bundled parameters.
fn models(dir: &Path, threads: usize, replicas: usize) -> Result<Vec<Figure>, Error> {
    use crate::compare::models::{self, HMAX, SIGMA};
    let base = bundled("nishimori-ouchi");
    let runs = models::compare(&base.run, &crate::model::Kind::names(), replicas, 250, threads)
        .expect("the bundled scene suits every kind");
    let mut csv = String::from("model,step,replica,sigma,h_max\n");
    for r in &runs {
        for (i, rep) in r.replicas.iter().enumerate() {
            for (k, v) in rep.series.iter().enumerate() {
                let _ = writeln!(csv, "{},{},{i},{},{}", r.name, rep.steps[k], v[SIGMA], v[HMAX]);
            }
        }
    }
    let names = ["models_sigma.png", "models_hmax.png", "models.csv"];
    let p: Vec<PathBuf> = names.iter().map(|n| dir.join(n)).collect();
    let (line, [sigma, hmax]) =
        model_charts(&base.scene.name.0, &base.run, &runs, replicas, ", bed 100±2", Compared::Models);
    plot::line_chart(&p[0], &Chart { subtitle: line.clone(), ..sigma }, 1000, 650)?;
    plot::line_chart(&p[1], &Chart { subtitle: line, ..hmax }, 1000, 650)?;
    write(&p[2], &csv)?;
    Ok(vec![
        Figure {
            name: "models_sigma",
            caption: "sigma(t) for BFS, Nishimori-Ouchi and SCA (paper, discussion of fig. 8)".into(),
            files: vec![p[0].clone(), p[2].clone()],
        },
        Figure {
            name: "models_hmax",
            caption: "h_max(t) for BFS, Nishimori-Ouchi and SCA".into(),
            files: vec![p[1].clone(), p[2].clone()],
        },
    ])
}

/// The model comparison's parameter line and its two charts, σ(t) and
/// h_max(t), each model's curve labelled with its parameters; `bed` ends
/// the charts' titles (e.g. ", bed 100±2").
/// What a comparison over time varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Compared {
    Models,
    Orders,
}

impl Compared {
    /// The variant's noun: `model`, `order`.
    pub fn noun(self) -> &'static str {
        match self {
            Compared::Models => "model",
            Compared::Orders => "order",
        }
    }
}

fn model_charts(
    scene: &str,
    base: &RunSpec,
    runs: &[ModelRun],
    replicas: usize,
    bed: &str,
    what: Compared,
) -> (String, [Chart; 2]) {
    use crate::compare::models::{HMAX, SIGMA, variant};
    let names: Vec<&str> = runs.iter().map(|r| r.name).collect();
    let varied = match what {
        Compared::Models => Varied::Models(&names),
        Compared::Orders => Varied::Orders(&names),
    };
    let line = caption::param_line(&Params { replicas: Some(replicas), varied, ..Params::run(scene, &base.kernel) });
    let label = |r: &ModelRun| match (what, variant(base, r.name)) {
        (Compared::Models, Ok(v)) => {
            format!("{}: {}", r.name, caption::model_items(&v.kernel, Varied::Nothing).join(", "))
        }
        _ => r.name.to_string(),
    };
    let noun = what.noun();
    let chart = |col: usize, title: String, y: &str| Chart {
        title,
        x_label: "time t (steps)".into(),
        y_label: y.into(),
        series: runs.iter().map(|r| mean_band(label(r), &r.replicas, col)).collect(),
        ..Chart::default()
    };
    let bands =
        if replicas >= stats::BOOTSTRAP_MIN_VALUES { "95% bootstrap bands" } else { "no bands below 3 replicas" };
    (
        line,
        [
            chart(SIGMA, format!("sigma(t) by {noun}{bed}, {bands}"), "sigma = x_s / x_l (median)"),
            chart(HMAX, format!("h_max(t) by {noun}{bed}, {bands}"), "h_max = max h - min h (grains)"),
        ],
    )
}

/// The figure of `ripples compare SCENE --models` or `--every` over
/// orders: σ(t) above h_max(t).
pub fn compare_figure(
    path: &Path,
    scene: &str,
    base: &RunSpec,
    runs: &[ModelRun],
    replicas: usize,
    what: Compared,
) -> Result<(), Error> {
    let (line, charts) = model_charts(scene, base, runs, replicas, "", what);
    let title = match what {
        Compared::Models => "Model kinds side by side (common random numbers)",
        Compared::Orders => "Update orders side by side (common random numbers)",
    };
    plot::chart_stack(path, title, &line, &charts, 1000, 1100)
}

/// The quick suite under every reading (`verify --quick --variants all`):
/// the forest figure and the key figure of every row under each reading.
fn readings(dir: &Path, threads: usize, progress: &mut dyn FnMut(&str)) -> Result<Figure, Error> {
    use crate::verify::{self, Config, Mode, Variant};
    let rows = verify::run_readings(&Config::new(Mode::Quick, threads), &Variant::ALL, None, &mut |v, law, _| {
        progress(&format!("readings: {law} ({})", v.name()))
    });
    let mut csv = csv::Writer::from_writer(Vec::new());
    let field = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
    let mut record = |r: [String; 8]| csv.write_record(&r).expect("CSV into memory");
    record(["law", "regime", "variant", "verdict", "figure", "value", "lo", "hi"].map(String::from));
    for r in &rows {
        let p = r.params.first();
        record([
            r.law.to_owned(),
            r.regime.clone(),
            r.variant.to_owned(),
            r.verdict.key().to_owned(),
            p.map_or(String::new(), |p| p.name.trim_end_matches(':').to_owned()),
            field(p.map(|p| p.value)),
            field(p.and_then(|p| p.lo)),
            field(p.and_then(|p| p.hi)),
        ]);
    }
    let csv = String::from_utf8(csv.into_inner().expect("CSV into memory")).expect("UTF-8 fields");
    let (png, data) = (dir.join("readings.png"), dir.join("readings.csv"));
    super::verify_report::forest(&png, &rows, &Variant::names())?;
    write(&data, &csv)?;
    Ok(Figure {
        name: "readings",
        caption:
            "The laws under every reading: the quick suite's key figures with their intervals, coloured by verdict"
                .into(),
        files: vec![png, data],
    })
}

/// The figure groups, in the order they are computed; a group is the unit
/// `--only` selects and a sweep task runs (figs. 8 and 10 share their runs).
pub const GROUPS: [&str; 7] = ["fig4", "fig5", "fig6", "fig8-10", "fig9", "models", "readings"];

/// The groups made when `--only` does not choose: the paper's figures.
/// `readings` (the quick suite under every reading, about two minutes on 2
/// cores) is made only when asked for.
pub const DEFAULT_GROUPS: [&str; 6] = ["fig4", "fig5", "fig6", "fig8-10", "fig9", "models"];

/// The group that makes `name`: a group's own name, or one figure by its
/// number (`fig8` and `fig10` are made by `fig8-10`).
pub fn group_of(name: &str) -> Option<&'static str> {
    match name {
        "fig8" | "fig10" => Some("fig8-10"),
        _ => GROUPS.iter().copied().find(|g| *g == name),
    }
}

/// Write the figures of `only` (every group when `None`) into `out`
/// (atomically, like a run folder, with its manifest), and beside them the
/// `extra` files (a sweep task's record).
pub fn reproduce(
    out: &Path,
    force: bool,
    threads: usize,
    replicas: usize,
    only: Option<&[&str]>,
    extra: &[(&str, Vec<u8>)],
    progress: &mut dyn FnMut(&str),
) -> Result<(PathBuf, Vec<Figure>), Error> {
    let mut dir = OutDir::create(out, force, None)?;
    let d = dir.path().to_path_buf();
    let mut figs = Vec::new();
    for group in GROUPS {
        if !only.map_or(DEFAULT_GROUPS.contains(&group), |o| o.contains(&group)) {
            continue;
        }
        progress(group);
        match group {
            "fig4" => figs.push(snapshots(&d, "fig4", "ripple-evolution", "Fig. 4: ripples form and coarsen", 6)?),
            "fig5" => figs.push(snapshots(
                &d,
                "fig5",
                "collision-exchange",
                "Fig. 5: two ripples of similar size meet and exchange",
                5,
            )?),
            "fig6" => figs.push(snapshots(
                &d,
                "fig6",
                "collision-merge",
                "Fig. 6: a small ripple runs into a large one and they merge",
                5,
            )?),
            "fig8-10" => figs.extend(shift_sweep(&d, threads, replicas)?),
            "fig9" => figs.push(deposition(&d, threads)?),
            "models" => figs.extend(models(&d, threads, replicas)?),
            _ => figs.push(readings(&d, threads, progress)?),
        }
    }
    for (name, bytes) in extra {
        super::write_file(&d.join(name), bytes)?;
    }
    super::provenance::write(&d, &super::provenance::Provenance::capture(threads))?;
    let out = dir.commit()?;
    for f in &mut figs {
        for p in &mut f.files {
            *p = out.join(p.file_name().expect("a file name"));
        }
    }
    Ok((out, figs))
}
