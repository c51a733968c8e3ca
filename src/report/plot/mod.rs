//! PNG figures: line charts (confidence bands, markers, log axes, insets,
//! a subtitle for the parameter line), charts stacked under one header,
//! stacked height-profile panels, and heat maps (a raster copied pixel for
//! pixel, with axes, a colour bar and a note; `spacetime.png`).
//!
//! Everything is drawn with `plotters` primitives into an in-memory RGB
//! buffer at twice the requested resolution, box-filtered down (cheap
//! anti-aliasing) and encoded with `png`. Text is DejaVu Sans compiled into
//! the binary (the `dejavu` crate) and rasterised here with `ab_glyph`, so no
//! system font or library is needed and the image depends only on the inputs.
//! (plotters' own `ab_glyph` text drops each glyph's left side bearing, which
//! visibly unevens letter spacing, hence the direct use.) Axes, ticks and
//! legends are laid out here rather than by plotters' chart builder, which
//! has no usable ticks for narrow log ranges and little control over spacing.

use super::Error;
use std::path::Path;

mod canvas;
mod chart;
mod heatmap;
mod profiles;
#[cfg(test)]
mod tests;
mod ticks;

use canvas::*;
use chart::*;
pub use heatmap::{Heatmap, HeatmapLayout, heatmap, heatmap_layout};
use profiles::*;

/// One curve of a [`Chart`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Legend text (a legend is drawn when a chart has more than one series
    /// or a labelled one).
    pub label: String,
    /// `(x, y)` points joined in order; non-finite points (and non-positive
    /// ones on a log axis) are skipped and break the line.
    pub points: Vec<(f64, f64)>,
    /// `(x, lo, hi)`: a shaded confidence band in the series' colour.
    pub band: Option<Vec<(f64, f64, f64)>>,
    /// Draw a marker at every point (shape varies with the series index).
    pub markers: bool,
}

/// An estimate at `x`: `(x, value, Some((lo, hi)))` with its interval.
pub type Estimated = (f64, f64, Option<(f64, f64)>);

impl Series {
    /// Separate estimates as markers, each with its interval as a bar when
    /// it has one: `(x, value, Some((lo, hi)))`. A NaN between two points
    /// breaks the line and the band, so nothing joins them.
    pub fn intervals(label: &str, items: &[Estimated]) -> Series {
        let mut s = Series { label: label.into(), markers: true, ..Series::default() };
        let mut band = Vec::new();
        for (k, &(x, v, ci)) in items.iter().enumerate() {
            if k > 0 {
                let gap = (x + items[k - 1].0) / 2.0;
                s.points.push((gap, f64::NAN));
                band.push((gap, f64::NAN, f64::NAN));
            }
            s.points.push((x, v));
            if let Some((lo, hi)) = ci {
                band.push((x, lo, hi));
            }
        }
        s.band = band.iter().any(|b| b.1.is_finite()).then_some(band);
        s
    }
}

/// A line chart, possibly with up to two small insets drawn inside its plot
/// area (each in the corner where it hides the least data).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Chart {
    pub title: String,
    /// Under the title, smaller: the figure's parameters (see
    /// `report::caption`), wrapped at its ` · ` separators when too wide.
    pub subtitle: String,
    /// Axis labels should carry their units, e.g. "time t (sweeps)".
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub log_x: bool,
    pub log_y: bool,
    /// Labelled x ticks in place of the computed ones (categories on a
    /// linear x axis); `None` computes them.
    pub x_ticks: Option<Vec<(f64, String)>>,
    /// Drawn small in a corner of the plot area. Insets of insets are ignored.
    pub inset: Option<Box<Chart>>,
    /// A second inset, in another corner.
    pub inset2: Option<Box<Chart>>,
}

/// Render `chart` as a `width` × `height` PNG at `path`.
pub fn line_chart(path: &Path, chart: &Chart, width: u32, height: u32) -> Result<(), Error> {
    render(path, width, height, |c| {
        let u = unit(width, height);
        draw_chart(c, chart, Rect { x0: 0.0, y0: 0.0, x1: width as f64, y1: height as f64 }, u, true)
    })
}

/// Render height profiles h(site) as a vertical stack of panels sharing the
/// x axis (site), one per `(caption, heights)` entry, e.g. `("t = 825", h)`;
/// `subtitle` goes under the title like a [`Chart`]'s.
pub fn profile_panels(
    path: &Path,
    title: &str,
    subtitle: &str,
    panels: &[(String, Vec<u64>)],
    width: u32,
    height: u32,
) -> Result<(), Error> {
    render(path, width, height, |c| {
        draw_profiles(c, (title, subtitle), panels, width as f64, height as f64, unit(width, height))
    })
}

/// Render `charts` stacked top to bottom under one title and subtitle (the
/// charts' own titles head their panels).
pub fn chart_stack(
    path: &Path,
    title: &str,
    subtitle: &str,
    charts: &[Chart],
    width: u32,
    height: u32,
) -> Result<(), Error> {
    render(path, width, height, |c| {
        let u = unit(width, height);
        let s = sizes(u);
        let area = Rect { x0: 0.0, y0: 0.0, x1: f64::from(width), y1: f64::from(height) };
        let top = header(c, title, subtitle, area, (area.x0 + area.x1) / 2.0, &s)?;
        let n = charts.len().max(1) as f64;
        let each = (area.y1 - top) / n;
        for (i, chart) in charts.iter().enumerate() {
            let y0 = top + i as f64 * each;
            draw_chart(c, chart, Rect { y0, y1: y0 + each, ..area }, u, true)?;
        }
        Ok(())
    })
}
