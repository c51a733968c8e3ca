//! The figures drawn and decoded back: known pixels, layouts, labels.

use super::canvas::*;
use super::chart::*;
use super::heatmap::*;
use super::ticks::*;
use super::*;
use plotters::style::RGBColor;

/// Decode `path`: (width, height, RGB pixels).
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The share of pixels that are not white.
fn ink(px: &[u8]) -> f64 {
    let n = px.chunks(3).filter(|p| p.iter().any(|&c| c < 250)).count();
    n as f64 / (px.len() / 3) as f64
}

/// Count pixels close to `rgb`.
fn count_colour(px: &[u8], rgb: RGBColor) -> usize {
    px.chunks(3)
        .filter(|p| {
            (i32::from(p[0]) - i32::from(rgb.0)).abs() < 12
                && (i32::from(p[1]) - i32::from(rgb.1)).abs() < 12
                && (i32::from(p[2]) - i32::from(rgb.2)).abs() < 12
        })
        .count()
}

fn check(path: &Path, w: u32, h: u32) -> Vec<u8> {
    let (pw, ph, px) = decode(path);
    assert_eq!((pw, ph), (w, h));
    let share = ink(&px);
    assert!(share > 0.005, "{}: only {share} of the pixels are drawn", path.display());
    px
}

/// Draw `c` as a `w × h` line chart in a fresh folder and decode it,
/// checked as [`check`] does.
fn draw_line_chart(c: &Chart, w: u32, h: u32) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("chart.png");
    line_chart(&p, c, w, h).unwrap();
    check(&p, w, h)
}

fn series(label: &str, points: Vec<(f64, f64)>) -> Series {
    Series { label: label.into(), points, band: None, markers: false }
}

fn chart(series: Vec<Series>) -> Chart {
    Chart {
        title: "Test chart".into(),
        x_label: "time t (sweeps)".into(),
        y_label: "width w (grains)".into(),
        series,
        ..Chart::default()
    }
}

fn growth() -> Vec<(f64, f64)> {
    (1..=200)
        .map(|i| (f64::from(i) * 10.0, (f64::from(i) * 10.0).powf(0.33) + (f64::from(i) * 0.7).sin() * 0.2))
        .collect()
}

fn full_chart() -> Chart {
    let pts = growth();
    let band: Vec<(f64, f64, f64)> = pts.iter().map(|&(x, y)| (x, y - 0.4, y + 0.4)).collect();
    let fit: Vec<(f64, f64)> = pts.iter().step_by(20).map(|&(x, _)| (x, x.powf(0.33))).collect();
    let mut c = chart(vec![
        Series { label: "simulation (mean of 16 runs)".into(), points: pts, band: Some(band), markers: false },
        Series { label: "fit w ∝ t^0.33".into(), points: fit, band: None, markers: true },
    ]);
    let spectrum: Vec<(f64, f64)> =
        (1..100).map(|k| (f64::from(k), 1.0 / (1.0 + (f64::from(k) - 30.0).powi(2)))).collect();
    c.inset = Some(Box::new(Chart {
        title: "spectrum".into(),
        x_label: "wave number k".into(),
        y_label: "S(k)".into(),
        series: vec![series("S", spectrum)],
        log_y: true,
        ..Chart::default()
    }));
    c
}

#[test]
fn plot_line_chart_full_is_png_of_requested_size() {
    let px = draw_line_chart(&full_chart(), 900, 600);
    assert!(count_colour(&px, PALETTE[0]) > 200, "series 1 colour missing");
    assert!(count_colour(&px, PALETTE[1]) > 50, "series 2 colour missing");
}

#[test]
fn plot_line_chart_two_insets() {
    let mut c = full_chart();
    c.inset2 = Some(Box::new(chart(vec![series("a", vec![(0.0, 1.0), (1.0, 0.0)])])));
    draw_line_chart(&c, 1000, 700);
}

#[test]
fn plot_line_chart_without_series_says_no_data() {
    let px = draw_line_chart(&chart(vec![]), 640, 480);
    assert!(count_colour(&px, MUTED) > 20, "no 'no data' note");
}

#[test]
fn plot_line_chart_empty_series() {
    let c = Chart {
        series: vec![
            series("a", vec![]),
            Series { label: "b".into(), points: vec![], band: Some(vec![]), markers: true },
        ],
        log_x: true,
        ..chart(vec![])
    };
    let px = draw_line_chart(&c, 640, 480);
    assert!(count_colour(&px, MUTED) > 20, "no 'no data' note");
}

#[test]
fn plot_line_chart_single_point_and_constant_y() {
    for (name, pts) in [
        ("single", vec![(3.0, 7.0)]),
        ("origin", vec![(0.0, 0.0)]),
        ("constant", vec![(0.0, 5.0), (1.0, 5.0), (2.0, 5.0)]),
        ("vertical", vec![(2.0, 1.0), (2.0, 3.0)]),
        ("tiny", vec![(1e-9, 1.0), (1.0000001e-9, 1.0 + 1e-12)]),
        ("huge", vec![(-1e300, -1e300), (1e300, 1e300)]),
    ] {
        let px = draw_line_chart(&chart(vec![series(name, pts.clone())]), 500, 400);
        assert!(count_colour(&px, PALETTE[0]) > 10, "{name}: the data is not drawn");
        // The same points on log axes, where those not positive are left out.
        for (log_x, log_y) in [(true, false), (false, true), (true, true)] {
            draw_line_chart(&Chart { log_x, log_y, ..chart(vec![series(name, pts.clone())]) }, 500, 400);
        }
    }
}

#[test]
fn plot_line_chart_skips_nan_and_inf() {
    let pts = vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (f64::INFINITY, 2.0), (3.0, 2.0), (4.0, f64::NEG_INFINITY)];
    let band = vec![(0.0, 0.5, 1.5), (1.0, f64::NAN, 2.0), (2.0, 2.0, 4.0), (3.0, 1.0, 3.0)];
    let c = chart(vec![Series { label: "x".into(), points: pts, band: Some(band), markers: true }]);
    let px = draw_line_chart(&c, 500, 400);
    assert!(count_colour(&px, PALETTE[0]) > 10);
    // All NaN: no data.
    let c = chart(vec![series("nan", vec![(f64::NAN, f64::NAN), (1.0, f64::INFINITY)])]);
    let px = draw_line_chart(&c, 500, 400);
    assert!(count_colour(&px, MUTED) > 20);
}

#[test]
fn plot_line_chart_log_axes_ignore_non_positive() {
    let pts: Vec<(f64, f64)> = (0..50).map(|i| (f64::from(i), f64::from(i * i) - 4.0)).collect();
    let c = Chart { log_x: true, log_y: true, ..chart(vec![series("a", pts.clone()), series("b", vec![(0.0, 0.0)])]) };
    let px = draw_line_chart(&c, 600, 450);
    assert!(count_colour(&px, PALETTE[0]) > 10);
    // Only zeros and negatives: no data.
    let c = Chart { log_y: true, ..chart(vec![series("z", vec![(1.0, 0.0), (2.0, -1.0)])]) };
    let px = draw_line_chart(&c, 600, 450);
    assert!(count_colour(&px, MUTED) > 20);
}

#[test]
fn plot_line_chart_many_series_and_small_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let many: Vec<Series> = (0..12)
        .map(|k| Series {
            markers: k % 2 == 0,
            ..series(&format!("L = {}", 64 << k), vec![(0.0, f64::from(k)), (1.0, f64::from(k) + 1.0)])
        })
        .collect();
    for (w, h) in [(1, 1), (7, 5), (60, 40), (200, 150), (2400, 1600)] {
        let p = dir.path().join(format!("s{w}x{h}.png"));
        let mut c = full_chart();
        c.series.extend(many.iter().cloned());
        line_chart(&p, &c, w, h).unwrap();
        let (pw, ph, _) = decode(&p);
        assert_eq!((pw, ph), (w, h));
    }
}

#[test]
fn plot_zero_size_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("zero.png");
    assert!(matches!(line_chart(&p, &chart(vec![]), 0, 10), Err(Error::Io { .. })));
    assert!(matches!(profile_panels(&p, "t", "", &[], 10, 0), Err(Error::Io { .. })));
}

#[test]
fn plot_unwritable_path_is_an_io_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("missing-dir").join("x.png");
    let err = line_chart(&p, &chart(vec![]), 100, 100).unwrap_err();
    assert!(matches!(&err, Error::Io { path, .. } if *path == p), "{err}");
}

#[test]
fn plot_output_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.png"), dir.path().join("b.png"));
    line_chart(&a, &full_chart(), 700, 500).unwrap();
    line_chart(&b, &full_chart(), 700, 500).unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

fn ripple(t: u64, n: usize) -> Vec<u64> {
    (0..n)
        .map(|i| {
            let x = i as f64 / n as f64 * std::f64::consts::TAU * 5.0;
            (20.0 + (t as f64 / 300.0) * (x.sin() + 0.3 * (2.0 * x).sin())).round() as u64
        })
        .collect()
}

#[test]
fn plot_profile_panels_png() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("profiles.png");
    let panels: Vec<(String, Vec<u64>)> =
        [0, 300, 825, 2000].iter().map(|&t| (format!("t = {t}"), ripple(t, 400))).collect();
    profile_panels(&p, "Ripple growth", "scene · N = 400 · seed 1", &panels, 800, 900).unwrap();
    let px = check(&p, 800, 900);
    assert!(count_colour(&px, SAND_EDGE) > 100, "profiles not drawn");
}

#[test]
fn plot_profile_panels_degenerate() {
    let dir = tempfile::tempdir().unwrap();
    type Panels = Vec<(String, Vec<u64>)>;
    let cases: Vec<(&str, Panels)> = vec![
        ("none", vec![]),
        ("empty", vec![("t = 0".into(), vec![])]),
        ("single", vec![("t = 0".into(), vec![5])]),
        (
            "flat-and-empty",
            vec![("t = 0".into(), vec![0; 100]), ("t = 1".into(), vec![]), ("t = 2".into(), vec![u64::MAX / 2; 3])],
        ),
        ("many", (0..30).map(|t| (format!("t = {t}"), ripple(t * 100, 50))).collect()),
    ];
    for (name, panels) in cases {
        for (w, h) in [(600, 500), (30, 20)] {
            let p = dir.path().join(format!("{name}-{w}.png"));
            profile_panels(&p, name, "a · b", &panels, w, h).unwrap();
            let (pw, ph, px) = decode(&p);
            assert_eq!((pw, ph), (w, h));
            assert!(ink(&px) > 0.005, "{name}: nothing drawn");
        }
    }
}

#[test]
fn plot_ticks_are_nice() {
    let ext = |l: &str| l.len() as f64 * 8.0;
    let t = ticks(&Axis { lo: -0.1, hi: 10.3, log: false }, 500.0, 80.0, 10.0, &ext, false);
    let labels: Vec<&str> = t.major.iter().map(|(_, l)| l.as_str()).collect();
    assert_eq!(labels, ["0", "2", "4", "6", "8", "10"]);
    let t = ticks(&Axis { lo: 0.0, hi: 0.3, log: false }, 500.0, 80.0, 10.0, &ext, false);
    assert_eq!(t.major[1].1, "0.05");
    let t = ticks(&Axis { lo: -2e6, hi: 2e6, log: false }, 500.0, 80.0, 10.0, &ext, false);
    assert!(t.major.iter().any(|(_, l)| l == "−1×10⁶"), "{:?}", t.major);
    let t = ticks(&Axis { lo: 0.5, hi: 2e4, log: true }, 500.0, 80.0, 10.0, &ext, false);
    let labels: Vec<&str> = t.major.iter().map(|(_, l)| l.as_str()).collect();
    assert_eq!(labels, ["1", "10", "100", "1000", "10000"]);
    let t = ticks(&Axis { lo: 1e-8, hi: 1.0, log: true }, 500.0, 80.0, 10.0, &ext, false);
    assert_eq!(t.major.first().unwrap().1, "10⁻⁸");
    // Narrow log range: still at least two ticks.
    let t = ticks(&Axis { lo: 2.1, hi: 4.7, log: true }, 300.0, 80.0, 10.0, &ext, false);
    assert!(t.major.len() >= 2, "{t:?}");
    let t = ticks(&Axis { lo: 0.4, hi: 3.6, log: false }, 300.0, 20.0, 5.0, &ext, true);
    assert!(t.major.iter().all(|(v, _)| v.fract() == 0.0), "{t:?}");
}

fn heat(w: u32, h: u32, subtitle: &str) -> Heatmap {
    let raster: Vec<u8> = (0..w * h).flat_map(|i| [(i % 251) as u8, (i / 7 % 253) as u8, 99]).collect();
    Heatmap {
        title: "Bed height h(site, step)".into(),
        subtitle: subtitle.into(),
        x_label: "site (wind →)".into(),
        y_label: "step (time runs downward)".into(),
        note: "each pixel: max height over 4 sites × 3 records (150 steps); a record every 50 steps".into(),
        x: (0.0, f64::from(w) * 4.0),
        y: (0.0, f64::from(h) * 150.0),
        bar_label: "max height h (grains)".into(),
        bar: (37.0, 61.0),
        colours: |t| [(t * 255.0) as u8, 0, 255 - (t * 255.0) as u8],
        width: w,
        height: h,
        raster,
    }
}

/// The raster is in the figure pixel for pixel where the layout says,
/// framed, with the bar beside it and margins for the text around.
#[test]
fn plot_heatmap_has_the_promised_layout() {
    let dir = tempfile::tempdir().unwrap();
    let line = "ripple-evolution · N = 4096 · R = 32 · S = 8 · β_e = 1 · β_d = 1 · order synchronous · seed 42";
    for (w, h) in [(1024, 1024), (512, 300), (40, 30)] {
        let m = heat(w, h, line);
        let p = dir.path().join(format!("heat-{w}.png"));
        let l = heatmap(&p, &m).unwrap();
        assert_eq!(heatmap_layout(&m).unwrap(), l);
        let (pw, ph, px) = decode(&p);
        assert_eq!((pw, ph), (l.width, l.height));
        let (rx, ry) = l.raster;
        // Margins: room for the y label and ticks on the left, the bar and
        // its labels on the right, the header above and two lines of
        // axis text and the note below.
        assert!(rx >= 50 && ry >= 50, "{l:?}");
        assert!(l.width >= rx + w + 90 && l.height >= ry + h + 60, "{l:?}");
        let (bx, by, bw, bh) = l.bar;
        assert!(bx > rx + w && bx + bw < l.width && by == ry && bh == h && bw >= 10, "{l:?}");
        let at = |x: u32, y: u32| -> &[u8] { &px[((y * pw + x) * 3) as usize..][..3] };
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 3) as usize;
                assert_eq!(at(rx + x, ry + y), &m.raster[i..i + 3], "raster pixel ({x}, {y})");
            }
        }
        // The frame just outside the raster, white beyond it at the top.
        assert_eq!(at(rx - 1, ry + h / 2), [60, 60, 60]);
        assert_eq!(at(rx + w, ry + h / 2), [60, 60, 60]);
        assert_eq!(at(rx + w / 2, ry - 1), [60, 60, 60]);
        assert_eq!(at(rx + w / 2 + 1, ry - 3), [255, 255, 255]);
        // The bar runs from the top colour to the bottom colour.
        assert_eq!(at(bx + bw / 2, by), (m.colours)(1.0 - 0.5 / f64::from(bh)));
        assert_eq!(at(bx, by + bh - 1), (m.colours)(0.5 / f64::from(bh)));
        // Text in every margin: header, y axis, bar labels, x axis and note.
        let inked =
            |x0: u32, x1: u32, y0: u32, y1: u32| (y0..y1).any(|y| (x0..x1).any(|x| at(x, y).iter().any(|&c| c < 200)));
        assert!(inked(0, pw, 0, ry - 2), "no header");
        assert!(inked(0, rx - 2, ry, ry + h), "no y axis text");
        assert!(inked(bx + bw + 2, pw, ry, ry + h), "no bar labels");
        assert!(inked(0, pw, ry + h + 2, ph), "no x axis text");
        assert!(!inked(0, pw, ph - 4, ph), "text cut at the bottom");
        assert!(!inked(pw - 4, pw, 0, ph), "text cut at the right");
        assert!(!inked(0, 4, 0, ph), "text cut at the left");
    }
    // A narrow figure wraps the parameter line instead of cutting it.
    let (narrow, wide) = (heatmap_layout(&heat(40, 30, line)).unwrap(), heatmap_layout(&heat(40, 30, "")).unwrap());
    assert!(narrow.raster.1 > wide.raster.1 + 30, "{narrow:?} {wide:?}");
    assert_eq!(narrow.width, wide.width);
}

#[test]
fn plot_heatmap_refuses_a_raster_of_the_wrong_size() {
    let dir = tempfile::tempdir().unwrap();
    let mut m = heat(10, 10, "");
    m.raster.pop();
    assert!(matches!(heatmap(&dir.path().join("x.png"), &m), Err(Error::Io { .. })));
}

#[test]
fn plot_subtitles_wrap_at_separators() {
    let f = fonts().ok().unwrap();
    let line = "a-scene · N = 1024 · R = 32 · S = 8 · order synchronous";
    let one = wrap(f, line, " · ", 14.0, false, 1e9);
    assert_eq!(one, [line]);
    let w = f.text_width("a-scene · N = 1024 ·", 14.0, false) + 1.0;
    let lines = wrap(f, line, " · ", 14.0, false, w);
    assert_eq!(lines, ["a-scene · N = 1024 ·", "R = 32 · S = 8 ·", "order synchronous"]);
    assert!(lines.iter().all(|l| f.text_width(l, 14.0, false) <= w));
    assert!(wrap(f, "", " · ", 14.0, false, 10.0).is_empty());
}

#[test]
fn plot_chart_subtitle_and_stack() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("sub.png");
    let line = "scene · N = 1024 · R = 32 · S = 8 · β_e = 1 · β_d = 1 · order synchronous · seed 42 · 8 replicas";
    let c = Chart { subtitle: line.into(), ..full_chart() };
    line_chart(&p, &c, 500, 400).unwrap();
    check(&p, 500, 400);
    let p = dir.path().join("stack.png");
    chart_stack(&p, "Models", line, &[full_chart(), chart(vec![])], 900, 1000).unwrap();
    check(&p, 900, 1000);
}
