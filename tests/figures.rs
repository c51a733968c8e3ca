//! Figures through the binary: `spacetime.png` is a deterministic function
//! of the scene (the same bytes whatever the thread count), drawn with the
//! layout the library promises (a run of no steps as a strip at step 0),
//! and `compare --models --plot` and `compare --every --plot` over orders
//! write their figures (or refuse before the work), with bands inside the
//! support of the quantity.

use crate::common;

use common::process::{ok, ripples};
use ripples::engine::{Simulation, pool};
use ripples::report::{caption, plot, spacetime};
use std::path::Path;

/// Decode `path`: (width, height, RGB pixels).
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// A lattice wider than the image (2 sites a column) and more records than
/// image rows (2 records a row).
const BINNED: [&str; 6] = ["--set", "lattice.sites=2048", "--set", "steps=1200", "--set", "output.spacetime_every=1"];

#[test]
fn spacetime_png_is_the_same_for_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let mut pngs = vec![];
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}"));
        let mut args = vec!["run", "ripple-evolution", "--threads", threads, "--out", out.to_str().unwrap()];
        args.extend(BINNED);
        ok(&ripples(&args));
        pngs.push(std::fs::read(out.join("spacetime.png")).unwrap());
    }
    assert!(pngs[0] == pngs[1], "spacetime.png differs between --threads 1 and --threads 2");
}

/// The binary's picture is the library's: same size as the layout says,
/// and the binned raster pixel for pixel where the layout puts it.
#[test]
fn spacetime_png_has_the_promised_layout_and_binned_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let mut args = vec!["run", "ripple-evolution", "--threads", "2", "--out", out.to_str().unwrap()];
    args.extend(BINNED);
    ok(&ripples(&args));

    let sets: Vec<String> = BINNED.iter().skip(1).step_by(2).map(|s| s.to_string()).collect();
    let b = ripples::bundled::find("ripple-evolution").unwrap();
    let l = ripples::scene::load(&b.source(), &sets).unwrap();
    let line = caption::param_line(&caption::Params::run(&l.scene.name.0, &l.run.kernel));
    let mut rec = spacetime::Recorder::new(l.output.spacetime_every.unwrap(), l.run.kernel.sites, line);
    let mut sim = Simulation::new(&l.run, pool(1).unwrap());
    sim.run_to(l.run.steps, &mut [&mut rec as &mut dyn ripples::engine::Probe], &mut |_| true);
    assert_eq!(rec.sites_per_column(), 2);
    let binned = rec.binned();
    assert_eq!(binned.records_per_row, 2);
    assert_eq!(binned.values.len(), 601);
    let m = rec.heatmap();
    assert!(m.note.starts_with("each pixel: max height over 2 sites × 2 records (2 steps)"), "{}", m.note);
    let layout = plot::heatmap_layout(&m).unwrap();

    let (w, h, px) = decode(&out.join("spacetime.png"));
    assert_eq!((w, h), (layout.width, layout.height));
    assert_eq!((m.width, m.height), (1024, 601));
    let (rx, ry) = layout.raster;
    for y in 0..m.height {
        let row = ((ry + y) * w + rx) as usize * 3;
        let want = (y * m.width) as usize * 3;
        assert!(px[row..row + m.width as usize * 3] == m.raster[want..want + m.width as usize * 3], "pixel row {y}");
    }
    // The colour bar runs from the lowest to the highest value shown.
    let lo = binned.values.iter().flatten().copied().fold(f64::INFINITY, f64::min);
    let hi = binned.values.iter().flatten().copied().fold(0.0, f64::max);
    assert_eq!(m.bar, (lo, hi));
    assert_eq!(hi, sim.state().h.iter().max().map(|&v| v as f64).unwrap().max(hi), "a crest was lost");
}

#[test]
fn compare_models_plot_writes_its_figure() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("models.png");
    let o = ripples(&[
        "compare",
        "ripple-evolution",
        "--models",
        "bfs,sca",
        "--replicas",
        "2",
        "--threads",
        "2",
        "--set",
        "steps=300",
        "--set",
        "lattice.sites=256",
        "--plot",
        p.to_str().unwrap(),
    ]);
    ok(&o);
    let (w, h, px) = decode(&p);
    assert_eq!((w, h), (1000, 1100));
    assert!(px.chunks(3).filter(|c| c.iter().any(|&v| v < 200)).count() > 5000, "nearly blank");
    // An unwritable file is refused before the work.
    let bad = dir.path().join("missing").join("x.png");
    let o = ripples(&["compare", "ripple-evolution", "--models", "bfs", "--plot", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.is_empty(), "the work ran before the check");
}

#[test]
fn a_run_of_no_steps_draws_its_one_record_as_a_strip_at_step_0() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    ok(&ripples(&["run", "ripple-evolution", "--set", "steps=0", "--out", out.to_str().unwrap()]));
    let (w, h, _) = decode(&out.join("spacetime.png"));
    // 64 pixel rows of raster with the header, axis and note: not a record
    // stretched over 480 rows.
    assert!(w > 1000 && h < 260, "{w}×{h}");
    use ripples::engine::Probe;
    let mut rec = spacetime::Recorder::new(1, 1024, String::new());
    rec.record(&ripples::lattice::State { step: 0, h: vec![5; 1024], n: vec![0; 1024] });
    let m = rec.heatmap();
    assert_eq!((m.y, m.height), ((0.0, 0.0), 64));
    assert!(m.title.contains("at step 0") && m.note.ends_with("one record: the run made no step"), "{m:?}");
}

/// `compare --every` over update orders: a row per order, observable and
/// step in the JSON; the figure's bands are percentile-bootstrap intervals
/// of the mean (none from 2 replicas), inside the values' range where the
/// t interval of the table reaches below zero.
#[test]
fn compare_orders_over_time_has_bands_inside_the_support() {
    use ripples::compare::models::{self, HMAX, SIGMA};
    let dir = tempfile::tempdir().unwrap();
    let (p, j) = (dir.path().join("o.png"), dir.path().join("o.json"));
    let small = ["--set", "steps=300", "--set", "lattice.sites=256"];
    let mut args = vec!["compare", "ripple-evolution", "--orders", "synchronous,ascending", "--replicas", "3"];
    args.extend(["--every", "150", "--plot", p.to_str().unwrap(), "--json", j.to_str().unwrap()]);
    args.extend(small);
    ok(&ripples(&args));
    let (w, h, px) = decode(&p);
    assert_eq!((w, h), (1000, 1100));
    assert!(px.chunks(3).filter(|c| c.iter().any(|&v| v < 200)).count() > 5000, "nearly blank");
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&j).unwrap()).unwrap();
    assert_eq!(doc["kind"], "ripples-compare-orders");
    assert_eq!(doc["orders"], serde_json::json!(["synchronous", "ascending"]));
    assert_eq!(doc["rows"].as_array().unwrap().len(), 2 * 2 * 3, "observables × orders × steps 0, 150, 300");

    // The figure's bands, from the same runs.
    let l = ripples::scene::load(
        &ripples::bundled::find("ripple-evolution").unwrap().source(),
        &["steps=300".into(), "lattice.sites=256".into()],
    )
    .unwrap();
    let order = |n: &str| ripples::update::Order::ALL.into_iter().find(|o| o.name() == n).unwrap();
    for replicas in [2, 5] {
        let runs = models::orders(&l.run, &[order("synchronous"), order("random")], replicas, 100, 2);
        for r in &runs {
            for col in [SIGMA, HMAX] {
                let s = ripples::report::reproduce::mean_band(r.name.into(), &r.replicas, col);
                let Some(band) = &s.band else {
                    assert!(replicas < 3, "no band from {replicas} replicas");
                    continue;
                };
                assert!(replicas >= 3, "a band from {replicas} replicas");
                for &(t, lo, hi) in band {
                    let k = r.steps().iter().position(|&x| x as f64 == t).unwrap();
                    let xs: Vec<f64> = r.replicas.iter().map(|rep| rep.series[k][col]).collect();
                    let (min, max) =
                        xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
                    assert!(
                        min <= lo && lo <= hi && hi <= max,
                        "{} col {col} at {t}: [{lo}, {hi}] outside {xs:?}",
                        r.name
                    );
                }
            }
        }
    }
}
