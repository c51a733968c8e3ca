//! Stacked height-profile panels.

use super::canvas::*;
use super::chart::*;
use super::ticks::*;
use plotters::style::Color;

pub(super) fn draw_profiles(
    c: &Canvas,
    (title, subtitle): (&str, &str),
    panels: &[(String, Vec<u64>)],
    w: f64,
    h: f64,
    u: f64,
) -> Drawn {
    let s = sizes(u);
    let caption = 1.05 * s.tick;
    let tick_len = 0.4 * s.tick;
    let tick_gap = 0.35 * s.tick;
    let full = Rect { x0: 0.0, y0: 0.0, x1: w, y1: h };
    let top_y = header_bottom(c.fonts, title, subtitle, full, &s) - 0.5 * s.tick;
    let bottom_y = h - s.pad - (CAP + DESC) * s.label - 0.45 * s.label - (CAP + DESC) * s.tick - tick_gap - tick_len;
    let x_label = "site (wind →)";
    let y_label = "height h (grains)";

    let n_sites = panels.iter().map(|(_, p)| p.len()).max().unwrap_or(0);
    let x =
        Axis::fit([0.0, n_sites.saturating_sub(1) as f64].into_iter().take(if n_sites == 0 { 0 } else { 2 }), false)
            .map(|a| if n_sites > 1 { Axis { lo: 0.0, hi: (n_sites - 1) as f64, log: false } } else { a })
            .unwrap_or(Axis::empty(false));

    // Per-panel boxes: a caption strip above each plot.
    let n = panels.len().max(1);
    let gap = 0.5 * s.tick;
    let strip = (CAP + DESC) * caption + 0.35 * s.tick;
    let total = (bottom_y - top_y).max(1.0);
    let plot_h = ((total - (n - 1) as f64 * gap) / n as f64 - strip).max(1.0);

    let y_axes: Vec<Option<Axis>> = panels
        .iter()
        .map(|(_, p)| {
            let (lo, hi) = p.iter().fold((u64::MAX, 0), |(lo, hi), &v| (lo.min(v), hi.max(v)));
            (!p.is_empty()).then(|| {
                let (lo, hi) = (lo as f64, hi as f64);
                let pad = (0.12 * (hi - lo)).max((3.2 - (hi - lo)) / 2.0).max(0.5);
                Axis { lo: lo - pad, hi: hi + pad, log: false }
            })
        })
        .collect();
    let tick_h = CAP * s.tick;
    let y_ticks: Vec<Ticks> = y_axes
        .iter()
        .map(|a| a.map(|a| ticks(&a, plot_h, 2.2 * s.tick, 0.6 * s.tick, &|_| tick_h, true)).unwrap_or_default())
        .collect();
    let ytick_w =
        y_ticks.iter().flat_map(|t| &t.major).map(|(_, l)| c.text_width(l, s.tick, false)).fold(0.0, f64::max);
    let left_x = s.pad + (CAP + DESC) * s.label + 0.5 * s.label + ytick_w + tick_gap + tick_len;
    let xtick_ext = |l: &str| c.text_width(l, s.tick, false);
    let mut right_x = w - s.pad;
    let mut xtk = ticks(&x, (right_x - left_x).max(1.0), 5.0 * s.tick, 1.2 * s.tick, &xtick_ext, true);
    if let Some((v, l)) = xtk.major.last() {
        let overhang = left_x + x.frac(*v) * (right_x - left_x) + xtick_ext(l) / 2.0 - (w - s.pad * 0.5);
        if overhang > 0.0 {
            right_x -= overhang;
            xtk = ticks(&x, (right_x - left_x).max(1.0), 5.0 * s.tick, 1.2 * s.tick, &xtick_ext, true);
        }
    }
    let right_x = right_x.max(left_x + 1.0);

    header(c, title, subtitle, full, (left_x + right_x) / 2.0, &s)?;
    if panels.is_empty() {
        let plot = Rect { x0: left_x, y0: top_y, x1: right_x, y1: bottom_y.max(top_y + 1.0) };
        c.stroke_rect(plot, FRAME)?;
        let (cx, cy) = ((plot.x0 + plot.x1) / 2.0, (plot.y0 + plot.y1) / 2.0);
        c.text("no data", cx, cy, s.label, HPos::Center, VAlign::Middle, false, false, MUTED)?;
    }

    let mut last_plot = None;
    for (i, ((cap, prof), (ya, ytk))) in panels.iter().zip(y_axes.iter().zip(&y_ticks)).enumerate() {
        let y0 = top_y + i as f64 * (strip + plot_h + gap) + strip;
        let plot = Rect { x0: left_x, y0, x1: right_x, y1: y0 + plot_h };
        let y = ya.unwrap_or(Axis::empty(false));
        let fr = Frame { plot, x, y };
        grid(c, &fr, &xtk, ytk)?;
        if prof.is_empty() {
            let (cx, cy) = ((plot.x0 + plot.x1) / 2.0, (plot.y0 + plot.y1) / 2.0);
            c.text("no data", cx, cy, s.tick, HPos::Center, VAlign::Middle, false, false, MUTED)?;
        } else {
            let pts: Vec<(f64, f64)> = prof.iter().enumerate().map(|(k, &v)| fr.px((k as f64, v as f64))).collect();
            let mut fill = pts.clone();
            fill.push((pts[pts.len() - 1].0, plot.y1));
            fill.push((pts[0].0, plot.y1));
            if pts.len() > 1 {
                c.polygon(&fill, SAND.mix(0.75))?;
            }
            c.polyline(&pts, SAND_EDGE, (0.75 * s.line).max(1.0))?;
            if pts.len() == 1 {
                c.marker(0, pts[0].0, pts[0].1, s.marker, SAND_EDGE)?;
            }
        }
        c.stroke_rect(plot, FRAME)?;
        for (v, l) in &ytk.major {
            let py = fr.px((x.lo, *v)).1;
            c.rule(&[(plot.x0 - tick_len, py), (plot.x0, py)], FRAME)?;
            c.text(l, plot.x0 - tick_len - tick_gap, py, s.tick, HPos::Right, VAlign::Middle, false, false, INK)?;
        }
        // Tick marks on the bottom panel only: elsewhere they would run into
        // the next caption; the grid carries the shared x positions.
        if i + 1 == panels.len() {
            for (v, _) in &xtk.major {
                let px = fr.px((*v, y.lo)).0;
                c.rule(&[(px, plot.y1), (px, plot.y1 + tick_len)], FRAME)?;
            }
        }
        c.text(cap, plot.x0, y0 - 0.3 * s.tick, caption, HPos::Left, VAlign::Bottom, true, false, INK)?;
        last_plot = Some(plot);
    }

    if let Some(plot) = last_plot.or(panels.is_empty().then_some(Rect {
        x0: left_x,
        y0: top_y,
        x1: right_x,
        y1: bottom_y.max(top_y + 1.0),
    })) {
        let fr = Frame { plot, x, y: Axis::empty(false) };
        for (v, l) in &xtk.major {
            let px = fr.px((*v, 0.0)).0;
            c.text(l, px, plot.y1 + tick_len + tick_gap, s.tick, HPos::Center, VAlign::CapTop, false, false, INK)?;
        }
        let mid_x = (plot.x0 + plot.x1) / 2.0;
        c.text(x_label, mid_x, h - s.pad, s.label, HPos::Center, VAlign::Bottom, false, false, INK)?;
    }
    let first_top = top_y + if panels.is_empty() { 0.0 } else { strip };
    let last_bottom = last_plot.map_or(bottom_y, |p| p.y1);
    c.text(y_label, s.pad, (first_top + last_bottom) / 2.0, s.label, HPos::Center, VAlign::CapTop, false, true, INK)?;
    Ok(())
}
