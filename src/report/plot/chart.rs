//! Line charts: frames, grids, bands, markers, legends placed where
//! they hide the least, headers with wrapped subtitles.

use super::canvas::*;
use super::ticks::*;
use super::*;
use plotters::style::{Color, RGBColor};

/// Text sizes (pixels) and line widths for a scale `u`.
#[derive(Clone, Copy)]
pub(super) struct Sizes {
    pub(super) title: f64,
    pub(super) label: f64,
    pub(super) tick: f64,
    pub(super) legend: f64,
    pub(super) line: f64,
    pub(super) marker: f64,
    pub(super) pad: f64,
}

pub(super) fn sizes(u: f64) -> Sizes {
    Sizes {
        title: 19.0 * u,
        label: 16.0 * u,
        tick: 14.0 * u,
        legend: 14.0 * u,
        line: 2.0 * u,
        marker: 3.6 * u,
        pad: 10.0 * u,
    }
}

/// The plotting frame of a chart: pixel box and axes.
pub(super) struct Frame {
    pub(super) plot: Rect,
    pub(super) x: Axis,
    pub(super) y: Axis,
}

impl Frame {
    pub(super) fn px(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (self.plot.x0 + self.x.frac(x) * self.plot.w(), self.plot.y1 - self.y.frac(y) * self.plot.h())
    }
}

/// Grid lines at the major ticks of both axes.
pub(super) fn grid(c: &Canvas, fr: &Frame, xtk: &Ticks, ytk: &Ticks) -> Drawn {
    for (v, _) in &xtk.major {
        let px = fr.px((*v, fr.y.lo)).0;
        c.rule(&[(px, fr.plot.y0), (px, fr.plot.y1)], GRID)?;
    }
    for (v, _) in &ytk.major {
        let py = fr.px((fr.x.lo, *v)).1;
        c.rule(&[(fr.plot.x0, py), (fr.plot.x1, py)], GRID)?;
    }
    Ok(())
}

/// Contiguous drawable runs of a series' points.
pub(super) fn runs(points: &[(f64, f64)], lx: bool, ly: bool) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![];
    let mut cur = vec![];
    for &(x, y) in points {
        if Axis::usable(lx, x) && Axis::usable(ly, y) {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Contiguous drawable runs of a band, sorted by x.
pub(super) fn band_runs(band: &[(f64, f64, f64)], lx: bool, ly: bool) -> Vec<Vec<(f64, f64, f64)>> {
    let mut sorted: Vec<(f64, f64, f64)> = band.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![];
    let mut cur = vec![];
    for &(x, lo, hi) in &sorted {
        if Axis::usable(lx, x) && Axis::usable(ly, lo) && Axis::usable(ly, hi) {
            cur.push((x, lo.min(hi), lo.max(hi)));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

pub(super) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Where a box sits inside the plot area: a corner or the middle of an edge.
#[derive(Clone, Copy, PartialEq, Debug)]
pub(super) enum Spot {
    TopRight,
    TopLeft,
    BottomRight,
    BottomLeft,
    Top,
    Bottom,
    Right,
    Left,
}

/// Insets go in corners, in this order of preference.
pub(super) const CORNERS: [Spot; 4] = [Spot::TopRight, Spot::TopLeft, Spot::BottomRight, Spot::BottomLeft];
/// The legend may also sit at the middle of an edge.
pub(super) const SPOTS: [Spot; 8] = [
    Spot::TopRight,
    Spot::TopLeft,
    Spot::BottomRight,
    Spot::BottomLeft,
    Spot::Top,
    Spot::Bottom,
    Spot::Right,
    Spot::Left,
];

pub(super) fn spot_rect(plot: Rect, spot: Spot, w: f64, h: f64, inset: f64) -> Rect {
    let (left, right, cx) = (plot.x0 + inset, plot.x1 - inset - w, (plot.x0 + plot.x1 - w) / 2.0);
    let (top, bottom, cy) = (plot.y0 + inset, plot.y1 - inset - h, (plot.y0 + plot.y1 - h) / 2.0);
    let (x0, y0) = match spot {
        Spot::TopRight => (right, top),
        Spot::TopLeft => (left, top),
        Spot::BottomRight => (right, bottom),
        Spot::BottomLeft => (left, bottom),
        Spot::Top => (cx, top),
        Spot::Bottom => (cx, bottom),
        Spot::Right => (right, cy),
        Spot::Left => (left, cy),
    };
    Rect { x0, y0, x1: x0 + w, y1: y0 + h }
}

/// The free spot among `spots` whose box covers the fewest data samples
/// (ties go to the earlier spot); boxes meeting `taken` are avoided.
pub(super) fn best_spot(
    plot: Rect,
    (w, h): (f64, f64),
    inset: f64,
    spots: &[Spot],
    samples: &[(f64, f64)],
    taken: &[(Spot, Rect)],
) -> (Spot, Rect) {
    let mut best: Option<(f64, Spot, Rect)> = None;
    for &spot in spots {
        if taken.iter().any(|(t, _)| *t == spot) {
            continue;
        }
        let r = spot_rect(plot, spot, w, h, inset);
        let mut score = samples.iter().filter(|&&p| r.contains(p)).count() as f64;
        if taken.iter().any(|(_, t)| t.intersects(&r)) {
            score += 1e12;
        }
        if best.is_none_or(|(s, _, _)| score < s) {
            best = Some((score, spot, r));
        }
    }
    best.map(|(_, c, r)| (c, r)).unwrap_or((Spot::TopRight, spot_rect(plot, Spot::TopRight, w, h, inset)))
}

/// `text` broken into lines at most `max_w` wide, at `sep` (kept at the end
/// of a line, trimmed); a piece wider than `max_w` gets a line of its own.
pub(super) fn wrap(c: &Fonts, text: &str, sep: &str, size: f64, bold: bool, max_w: f64) -> Vec<String> {
    if text.is_empty() {
        return vec![];
    }
    let mut lines: Vec<String> = vec![];
    let mut cur = String::new();
    let pieces: Vec<&str> = text.split(sep).collect();
    for (i, piece) in pieces.iter().enumerate() {
        let piece = if i + 1 < pieces.len() { format!("{piece}{sep}") } else { piece.to_string() };
        let joined = format!("{cur}{piece}");
        if cur.is_empty() || c.text_width(joined.trim_end(), size, bold) <= max_w {
            cur = joined;
        } else {
            lines.push(cur.trim_end().to_string());
            cur = piece;
        }
    }
    lines.push(cur.trim_end().to_string());
    lines
}

/// Subtitle text: a little smaller than tick labels' neighbours, dark grey.
pub(super) const SUBTITLE: RGBColor = RGBColor(70, 70, 70);

pub(super) fn subtitle_size(s: &Sizes) -> f64 {
    0.95 * s.legend
}

/// The title (wrapped at spaces) and subtitle (wrapped at the parameter
/// line's separators) of a figure `area` wide, as lines.
pub(super) fn header_lines(
    c: &Fonts,
    title: &str,
    subtitle: &str,
    area: Rect,
    s: &Sizes,
) -> (Vec<String>, Vec<String>) {
    let max_w = (area.w() - 2.0 * s.pad).max(1.0);
    (
        wrap(c, title, " ", s.title, true, max_w),
        wrap(c, subtitle, crate::report::caption::SEP, subtitle_size(s), false, max_w),
    )
}

/// Where a figure's content may start below its header.
pub(super) fn header_bottom(c: &Fonts, title: &str, subtitle: &str, area: Rect, s: &Sizes) -> f64 {
    let (t, sub) = header_lines(c, title, subtitle, area, s);
    let (ts, ss) = (s.title, subtitle_size(s));
    let mut y = area.y0 + s.pad;
    let mut bottom = None;
    for (n, size, step) in [(t.len(), ts, 1.2 * ts), (sub.len(), ss, 1.3 * ss)] {
        for _ in 0..n {
            bottom = Some(y + (CAP + DESC) * size);
            y += step;
        }
    }
    match bottom {
        Some(b) => b + 0.8 * s.tick,
        None => area.y0 + s.pad + 0.5 * s.tick,
    }
}

/// Draw the header centred on `cx` (moved in so that no line leaves `area`);
/// returns where content may start.
pub(super) fn header(c: &Canvas, title: &str, subtitle: &str, area: Rect, cx: f64, s: &Sizes) -> Result<f64, Fail> {
    let (t, sub) = header_lines(c.fonts, title, subtitle, area, s);
    let mut y = area.y0 + s.pad;
    for (lines, size, bold, colour, step) in
        [(&t, s.title, true, INK, 1.2 * s.title), (&sub, subtitle_size(s), false, SUBTITLE, 1.3 * subtitle_size(s))]
    {
        for l in lines {
            let half = c.text_width(l, size, bold) / 2.0;
            let x = cx.min(area.x1 - s.pad - half).max(area.x0 + s.pad + half);
            c.text(l, x, y, size, HPos::Center, VAlign::CapTop, bold, false, colour)?;
            y += step;
        }
    }
    Ok(header_bottom(c.fonts, title, subtitle, area, s))
}

/// Draw `chart` inside `area`. `top` charts draw their insets.
pub(super) fn draw_chart(c: &Canvas, chart: &Chart, area: Rect, u: f64, top: bool) -> Drawn {
    let s = sizes(u);
    let (lx, ly) = (chart.log_x, chart.log_y);

    // Data ranges from every drawable point and band edge.
    let series_runs: Vec<Vec<Vec<(f64, f64)>>> = chart.series.iter().map(|se| runs(&se.points, lx, ly)).collect();
    let band_runs: Vec<Vec<Vec<(f64, f64, f64)>>> =
        chart.series.iter().map(|se| se.band.as_deref().map(|b| band_runs(b, lx, ly)).unwrap_or_default()).collect();
    let xs =
        series_runs.iter().flatten().flatten().map(|p| p.0).chain(band_runs.iter().flatten().flatten().map(|b| b.0));
    let ys = series_runs
        .iter()
        .flatten()
        .flatten()
        .map(|p| p.1)
        .chain(band_runs.iter().flatten().flatten().flat_map(|b| [b.1, b.2]));
    let (xa, ya) = (Axis::fit(xs, lx), Axis::fit(ys, ly));
    let has_data = xa.is_some() && ya.is_some();
    let x = xa.unwrap_or(Axis::empty(lx));
    let y = ya.unwrap_or(Axis::empty(ly));

    // Vertical layout.
    let tick_len = 0.4 * s.tick;
    let tick_gap = 0.35 * s.tick;
    let top_y = header_bottom(c.fonts, &chart.title, &chart.subtitle, area, &s);
    let x_label_h = if chart.x_label.is_empty() { 0.0 } else { (CAP + DESC) * s.label + 0.45 * s.label };
    let bottom_y = area.y1 - s.pad - x_label_h - (CAP + DESC) * s.tick - tick_gap - tick_len;
    let plot_h = (bottom_y - top_y).max(1.0);

    let tick_h = CAP * s.tick;
    let ytk = ticks(&y, plot_h, 3.2 * s.tick, 1.0 * s.tick, &|_| tick_h, false);
    let ytick_w = ytk.major.iter().map(|(_, l)| c.text_width(l, s.tick, false)).fold(0.0, f64::max);
    let y_label_w = if chart.y_label.is_empty() { 0.0 } else { (CAP + DESC) * s.label + 0.5 * s.label };
    let left_x = area.x0 + s.pad + y_label_w + ytick_w + tick_gap + tick_len;

    // Horizontal layout; shrink once if the last x label sticks out.
    let xtick_ext = |l: &str| c.text_width(l, s.tick, false);
    let mut right_x = area.x1 - s.pad;
    // A chart's own x ticks (categories) replace the computed ones.
    let x_ticks = |len: f64| match &chart.x_ticks {
        Some(t) => Ticks { major: t.clone(), minor: Vec::new() },
        None => ticks(&x, len, 5.0 * s.tick, 1.2 * s.tick, &xtick_ext, false),
    };
    let mut xtk = x_ticks((right_x - left_x).max(1.0));
    if let Some((v, l)) = xtk.major.last() {
        let overhang = left_x + x.frac(*v) * (right_x - left_x) + xtick_ext(l) / 2.0 - (area.x1 - s.pad * 0.5);
        if overhang > 0.0 {
            right_x -= overhang;
            xtk = x_ticks((right_x - left_x).max(1.0));
        }
    }
    let plot = Rect { x0: left_x, y0: top_y, x1: right_x.max(left_x + 1.0), y1: top_y + plot_h };
    let fr = Frame { plot, x, y };

    grid(c, &fr, &xtk, &ytk)?;

    // Bands under lines, then lines, then markers; collect samples of where
    // ink is for placing insets and the legend.
    let mut samples: Vec<(f64, f64)> = vec![];
    for (i, runs) in band_runs.iter().enumerate() {
        for run in runs {
            let mut poly: Vec<(f64, f64)> = run.iter().map(|b| fr.px((b.0, b.2))).collect();
            poly.extend(run.iter().rev().map(|b| fr.px((b.0, b.1))));
            if run.len() == 1 {
                // A lone band point: a short vertical bar.
                let (px, top) = fr.px((run[0].0, run[0].2));
                let (_, bot) = fr.px((run[0].0, run[0].1));
                let w = s.marker;
                poly = vec![(px - w, top), (px + w, top), (px + w, bot), (px - w, bot)];
            }
            c.polygon(&poly, colour(i).mix(0.22))?;
            sample_path(&poly, &mut samples);
        }
    }
    for (i, runs) in series_runs.iter().enumerate() {
        for run in runs {
            let pts: Vec<(f64, f64)> = run.iter().map(|&p| fr.px(p)).collect();
            c.polyline(&pts, colour(i), s.line)?;
            sample_path(&pts, &mut samples);
        }
    }
    for (i, runs) in series_runs.iter().enumerate() {
        // A lone point is invisible as a line: give it a marker anyway.
        let single = runs.iter().map(Vec::len).sum::<usize>() == 1;
        if chart.series[i].markers || single || runs.iter().any(|r| r.len() == 1) {
            for run in runs {
                if chart.series[i].markers || run.len() == 1 {
                    for &p in run {
                        let (px, py) = fr.px(p);
                        c.marker(i, px, py, s.marker, colour(i))?;
                    }
                }
            }
        }
    }

    // Frame, ticks and labels.
    c.stroke_rect(plot, FRAME)?;
    for (v, l) in &xtk.major {
        let px = fr.px((*v, y.lo)).0;
        c.rule(&[(px, plot.y1), (px, plot.y1 + tick_len)], FRAME)?;
        c.text(l, px, plot.y1 + tick_len + tick_gap, s.tick, HPos::Center, VAlign::CapTop, false, false, INK)?;
    }
    for v in &xtk.minor {
        let px = fr.px((*v, y.lo)).0;
        c.rule(&[(px, plot.y1), (px, plot.y1 + tick_len * 0.55)], FRAME)?;
    }
    for (v, l) in &ytk.major {
        let py = fr.px((x.lo, *v)).1;
        c.rule(&[(plot.x0 - tick_len, py), (plot.x0, py)], FRAME)?;
        c.text(l, plot.x0 - tick_len - tick_gap, py, s.tick, HPos::Right, VAlign::Middle, false, false, INK)?;
    }
    for v in &ytk.minor {
        let py = fr.px((x.lo, *v)).1;
        c.rule(&[(plot.x0 - tick_len * 0.55, py), (plot.x0, py)], FRAME)?;
    }
    let mid_x = (plot.x0 + plot.x1) / 2.0;
    c.text(&chart.x_label, mid_x, area.y1 - s.pad, s.label, HPos::Center, VAlign::Bottom, false, false, INK)?;
    let mid_y = (plot.y0 + plot.y1) / 2.0;
    c.text(&chart.y_label, area.x0 + s.pad, mid_y, s.label, HPos::Center, VAlign::CapTop, false, true, INK)?;
    header(c, &chart.title, &chart.subtitle, area, mid_x, &s)?;
    if !has_data {
        let (cx, cy) = ((plot.x0 + plot.x1) / 2.0, (plot.y0 + plot.y1) / 2.0);
        c.text("no data", cx, cy, s.label, HPos::Center, VAlign::Middle, false, false, MUTED)?;
    }

    // Insets (in corners), then the legend (in a corner or at an edge's
    // middle), each where it hides the least data.
    let mut taken: Vec<(Spot, Rect)> = vec![];
    let margin = 0.6 * s.tick;
    if top {
        for inset in [&chart.inset, &chart.inset2].into_iter().flatten() {
            let (w, h) = (0.42 * plot.w(), 0.45 * plot.h());
            let (spot, r) = best_spot(plot, (w, h), margin, &CORNERS, &samples, &taken);
            c.fill_rect(r, WHITE.to_rgba())?;
            c.stroke_rect(r, MUTED)?;
            draw_chart(c, inset, r, (u * 0.8).max(0.8), false)?;
            taken.push((spot, r));
        }
    }
    // A single labelled series still says what it is.
    if chart.series.len() > 1 || chart.series.iter().any(|se| !se.label.is_empty()) {
        draw_legend(c, chart, plot, &s, &samples, &taken, margin)?;
    }
    Ok(())
}

/// Points every few pixels along a polyline.
pub(super) fn sample_path(pts: &[(f64, f64)], out: &mut Vec<(f64, f64)>) {
    if let Some(&p) = pts.first() {
        out.push(p);
    }
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let n = (((b.0 - a.0).hypot(b.1 - a.1)) / 4.0).ceil().clamp(1.0, 500.0) as usize;
        for k in 1..=n {
            let t = k as f64 / n as f64;
            out.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
        }
    }
}

pub(super) fn draw_legend(
    c: &Canvas,
    chart: &Chart,
    plot: Rect,
    s: &Sizes,
    samples: &[(f64, f64)],
    taken: &[(Spot, Rect)],
    margin: f64,
) -> Drawn {
    let n = chart.series.len();
    let row = 1.45 * s.legend;
    let sample_w = 2.4 * s.legend;
    let pad = 0.55 * s.legend;
    let label_w = chart.series.iter().map(|se| c.text_width(&se.label, s.legend, false)).fold(0.0, f64::max);
    let col_w = sample_w + 0.5 * s.legend + label_w + pad;
    let rows_fit = (((plot.h() * 0.9 - 2.0 * pad) / row).floor() as usize).max(1);
    let cols = n.div_ceil(rows_fit);
    let rows = n.div_ceil(cols);
    let w = pad + cols as f64 * col_w;
    let h = 2.0 * pad + rows as f64 * row - (row - s.legend);
    let (_, r) = best_spot(plot, (w, h), margin, &SPOTS, samples, taken);
    c.fill_rect(r, WHITE.mix(0.88))?;
    c.stroke_rect(r, RGBColor(190, 190, 190))?;
    for (i, se) in chart.series.iter().enumerate() {
        let (col, rw) = (i / rows, i % rows);
        let x0 = r.x0 + pad + col as f64 * col_w;
        let yc = r.y0 + pad + s.legend / 2.0 + rw as f64 * row;
        if se.band.is_some() {
            let b = Rect { x0, y0: yc - 0.45 * s.legend, x1: x0 + sample_w, y1: yc + 0.45 * s.legend };
            c.fill_rect(b, colour(i).mix(0.22))?;
        }
        c.polyline(&[(x0, yc), (x0 + sample_w, yc)], colour(i), s.line)?;
        if se.markers {
            c.marker(i, x0 + sample_w / 2.0, yc, s.marker, colour(i))?;
        }
        c.text(&se.label, x0 + sample_w + 0.5 * s.legend, yc, s.legend, HPos::Left, VAlign::Middle, false, false, INK)?;
    }
    Ok(())
}
