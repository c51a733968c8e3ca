//! Heat maps: a raster copied pixel for pixel at the place
//! [`heatmap_layout`] gives, with axes, a colour bar and a note.

use super::Error;
use super::canvas::*;
use super::chart::*;
use super::ticks::*;
use std::path::{Path, PathBuf};

/// A raster of data with axes, a colour bar, a header and a note. The
/// raster is copied into the figure pixel for pixel (never resampled or
/// smoothed), so a test can find each of its pixels where the layout says.
#[derive(Clone, Debug)]
pub struct Heatmap {
    pub title: String,
    /// Under the title, like a [`Chart`]'s.
    pub subtitle: String,
    pub x_label: String,
    pub y_label: String,
    /// Under the x label, smaller (e.g. how the raster bins its data).
    pub note: String,
    /// The x values of the raster's left and right edges (x grows to the right).
    pub x: (f64, f64),
    /// The y values of the raster's top and bottom edges (y grows downward);
    /// equal ends mean the raster shows that one y value (a single tick).
    pub y: (f64, f64),
    /// What the colour bar shows, and the values of its bottom and top ends.
    pub bar_label: String,
    pub bar: (f64, f64),
    /// The colour of a fraction in [0, 1] of the bar's range.
    pub colours: fn(f64) -> [u8; 3],
    /// The raster: its size in pixels and its RGB pixels, row by row.
    pub width: u32,
    pub height: u32,
    pub raster: Vec<u8>,
}

/// Where a heat map's parts are, in pixels of the figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeatmapLayout {
    /// The figure's size.
    pub width: u32,
    pub height: u32,
    /// The raster's top-left corner; its size is the [`Heatmap`]'s. A
    /// 1-pixel frame surrounds it.
    pub raster: (u32, u32),
    /// The colour bar's top-left corner and size (as high as the raster,
    /// framed like it).
    pub bar: (u32, u32, u32, u32),
}

/// The text and tick sizes of heat maps: fixed, whatever the raster's size.
pub(super) const HEAT_UNIT: f64 = 1.0;

/// Everything a heat map's layout measures, computed once for drawing and
/// for [`heatmap_layout`].
pub(super) struct HeatPlan {
    layout: HeatmapLayout,
    xa: Axis,
    ya: Axis,
    ba: Axis,
    xtk: Ticks,
    ytk: Ticks,
    btk: Ticks,
    note: Vec<String>,
}

pub(super) fn heat_plan(f: &Fonts, m: &Heatmap) -> HeatPlan {
    let s = sizes(HEAT_UNIT);
    let (tick_len, tick_gap) = (0.4 * s.tick, 0.35 * s.tick);
    let (w, h) = (f64::from(m.width.max(1)), f64::from(m.height.max(1)));
    let axis = |(lo, hi): (f64, f64)| {
        let (lo, hi) = if lo.is_finite() && hi.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        Axis { lo, hi: if hi > lo { hi } else { lo + 1.0 }, log: false }
    };
    // A raster of one y value (one record) has one y tick, at its middle.
    let one_y = m.y.0 == m.y.1 && m.y.0.is_finite();
    let (xa, ba) = (axis(m.x), axis(m.bar));
    let ya = if one_y { Axis { lo: m.y.0 - 0.5, hi: m.y.0 + 0.5, log: false } } else { axis(m.y) };
    let xw = |l: &str| f.text_width(l, s.tick, false);
    let cap = CAP * s.tick;
    let xtk = ticks(&xa, w, 5.0 * s.tick, 1.2 * s.tick, &xw, true);
    let ytk = if one_y {
        Ticks { major: vec![(m.y.0, format!("{}", m.y.0))], minor: Vec::new() }
    } else {
        ticks(&ya, h, 3.2 * s.tick, 1.0 * s.tick, &|_| cap, true)
    };
    let btk = ticks(&ba, h, 3.2 * s.tick, 1.0 * s.tick, &|_| cap, true);
    let widest = |t: &Ticks| t.major.iter().map(|(_, l)| xw(l)).fold(0.0, f64::max);
    let label_h = (CAP + DESC) * s.label;
    // Half of an x tick label may stick out beside the raster.
    let overhang = |at: f64| {
        xtk.major.iter().filter(|(v, _)| (xa.frac(*v) - at).abs() < 1e-9).map(|(_, l)| xw(l) / 2.0).fold(0.0, f64::max)
    };
    let left =
        (s.pad + label_h + 0.5 * s.label + widest(&ytk) + tick_gap + tick_len + 1.0).max(s.pad + overhang(0.0)).ceil();
    let bar_gap = (1.2 * s.tick).ceil();
    let bar_w = (1.1 * s.tick).ceil();
    let right = (1.0 + bar_gap + bar_w + 1.0 + tick_len + tick_gap + widest(&btk) + 0.5 * s.label + label_h + s.pad)
        .max(s.pad + overhang(1.0))
        .ceil();
    // Wide enough for the longest piece of text that cannot wrap.
    let ns = subtitle_size(&s);
    let pieces = m.note.split("; ").map(|p| f.text_width(p, ns, false));
    let pieces = pieces.chain(m.subtitle.split(crate::report::caption::SEP).map(|p| f.text_width(p, ns, false)));
    let pieces = pieces.chain(m.title.split(' ').map(|p| f.text_width(p, s.title, true)));
    let need = pieces.fold(f.text_width(&m.x_label, s.label, false), f64::max) + 2.0 * s.pad;
    let widen = ((need - (left + w + right)) / 2.0).max(0.0).ceil();
    let (left, right) = (left + widen, right + widen);
    let width = left + w + right;
    let full = Rect { x0: 0.0, y0: 0.0, x1: width, y1: 1.0 };
    let top = header_bottom(f, &m.title, &m.subtitle, full, &s).ceil() + 1.0;
    let note = wrap(f, &m.note, "; ", subtitle_size(&s), false, width - 2.0 * s.pad);
    let note_h = if note.is_empty() { 0.0 } else { 0.4 * s.label + note.len() as f64 * 1.3 * subtitle_size(&s) };
    let bottom = (1.0 + tick_len + tick_gap + (CAP + DESC) * s.tick + 0.45 * s.label + label_h + note_h + s.pad).ceil();
    let layout = HeatmapLayout {
        width: width as u32,
        height: (top + h + bottom) as u32,
        raster: (left as u32, top as u32),
        bar: ((left + w + 1.0 + bar_gap) as u32, top as u32, bar_w as u32, h as u32),
    };
    HeatPlan { layout, xa, ya, ba, xtk, ytk, btk, note }
}

/// The layout [`heatmap`] draws `m` with.
pub fn heatmap_layout(m: &Heatmap) -> Result<HeatmapLayout, Error> {
    let f = fonts().map_err(|Fail(msg)| Error::Io { path: PathBuf::new(), source: std::io::Error::other(msg) })?;
    Ok(heat_plan(f, m).layout)
}

/// Render `m` as a PNG at `path`, sized to fit it (see [`heatmap_layout`]).
pub fn heatmap(path: &Path, m: &Heatmap) -> Result<HeatmapLayout, Error> {
    let bad = |msg: &str| Error::Io {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidInput, msg.to_string()),
    };
    if m.width == 0 || m.height == 0 || m.raster.len() != m.width as usize * m.height as usize * 3 {
        return Err(bad("a heat map needs a non-empty raster of width × height RGB pixels"));
    }
    let f = fonts().map_err(|Fail(msg)| Error::Io { path: path.to_path_buf(), source: std::io::Error::other(msg) })?;
    let p = heat_plan(f, m);
    let l = p.layout;
    let s = sizes(HEAT_UNIT);
    let (tick_len, tick_gap) = (0.4 * s.tick, 0.35 * s.tick);
    let (x0, y0) = (f64::from(l.raster.0), f64::from(l.raster.1));
    let (w, h) = (f64::from(m.width), f64::from(m.height));
    let (x1, y1) = (x0 + w, y0 + h);
    let (bx0, bw) = (f64::from(l.bar.0), f64::from(l.bar.2));
    let bx1 = bx0 + bw;
    let mut px = rasterize(path, l.width, l.height, |c| {
        let full = Rect { x0: 0.0, y0: 0.0, x1: f64::from(l.width), y1: f64::from(l.height) };
        header(c, &m.title, &m.subtitle, full, (x0 + x1) / 2.0, &s)?;
        // Frames just outside the raster and the bar (their insides are
        // overwritten below).
        c.stroke_rect(Rect { x0: x0 - 0.5, y0: y0 - 0.5, x1: x1 + 0.5, y1: y1 + 0.5 }, FRAME)?;
        c.stroke_rect(Rect { x0: bx0 - 0.5, y0: y0 - 0.5, x1: bx1 + 0.5, y1: y1 + 0.5 }, FRAME)?;
        for (v, lab) in &p.xtk.major {
            let x = x0 + p.xa.frac(*v) * w;
            c.rule(&[(x, y1 + 1.0), (x, y1 + 1.0 + tick_len)], FRAME)?;
            let ty = y1 + 1.0 + tick_len + tick_gap;
            c.text(lab, x, ty, s.tick, HPos::Center, VAlign::CapTop, false, false, INK)?;
        }
        for (v, lab) in &p.ytk.major {
            let y = y0 + p.ya.frac(*v) * h;
            c.rule(&[(x0 - 1.0 - tick_len, y), (x0 - 1.0, y)], FRAME)?;
            let tx = x0 - 1.0 - tick_len - tick_gap;
            c.text(lab, tx, y, s.tick, HPos::Right, VAlign::Middle, false, false, INK)?;
        }
        let mut bar_right = bx1 + 1.0 + tick_len + tick_gap;
        for (v, lab) in &p.btk.major {
            let y = y1 - p.ba.frac(*v) * h;
            c.rule(&[(bx1 + 1.0, y), (bx1 + 1.0 + tick_len, y)], FRAME)?;
            let tx = bx1 + 1.0 + tick_len + tick_gap;
            c.text(lab, tx, y, s.tick, HPos::Left, VAlign::Middle, false, false, INK)?;
            bar_right = bar_right.max(tx + c.text_width(lab, s.tick, false));
        }
        let xl_y = y1 + 1.0 + tick_len + tick_gap + (CAP + DESC) * s.tick + 0.45 * s.label;
        c.text(&m.x_label, (x0 + x1) / 2.0, xl_y, s.label, HPos::Center, VAlign::CapTop, false, false, INK)?;
        let mut ny = xl_y + (CAP + DESC) * s.label + 0.4 * s.label;
        let ns = subtitle_size(&s);
        for line in &p.note {
            let half = c.text_width(line, ns, false) / 2.0;
            let cx = ((x0 + x1) / 2.0).min(full.x1 - s.pad - half).max(s.pad + half);
            c.text(line, cx, ny, ns, HPos::Center, VAlign::CapTop, false, false, SUBTITLE)?;
            ny += 1.3 * ns;
        }
        let mid = (y0 + y1) / 2.0;
        c.text(&m.y_label, s.pad, mid, s.label, HPos::Center, VAlign::CapTop, false, true, INK)?;
        c.text(&m.bar_label, bar_right + 0.5 * s.label, mid, s.label, HPos::Center, VAlign::CapTop, false, true, INK)?;
        Ok(())
    })?;
    // The raster and the bar, pixel for pixel.
    let fw = l.width as usize;
    let (rx, ry) = (l.raster.0 as usize, l.raster.1 as usize);
    let rw = m.width as usize;
    for (r, row) in m.raster.chunks(rw * 3).enumerate() {
        let at = ((ry + r) * fw + rx) * 3;
        px[at..at + rw * 3].copy_from_slice(row);
    }
    let (bx, bw) = (l.bar.0 as usize, l.bar.2 as usize);
    let bh = l.bar.3 as usize;
    for r in 0..bh {
        let c = (m.colours)(1.0 - (r as f64 + 0.5) / bh as f64);
        for k in 0..bw {
            let at = ((ry + r) * fw + bx + k) * 3;
            px[at..at + 3].copy_from_slice(&c);
        }
    }
    write_png(path, l.width, l.height, &px)?;
    Ok(l)
}
