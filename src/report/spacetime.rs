//! `spacetime.png`: the bed height over site (x, wind blowing toward
//! increasing site index, i.e. to the right) and step (y, time running
//! downward), on a viridis-like colour scale from the lowest to the highest
//! value shown, with axes, a colour bar in grains, the scene's parameter
//! line (`report::caption`) and a note of how sites and steps are binned.
//!
//! Binning is by **maximum**: a lattice wider than [`MAX_COLUMNS`] sites is
//! recorded as the highest site of each group of `bin` neighbours, and a
//! run with more records than [`MAX_IMAGE_ROWS`] is drawn with each pixel
//! row the highest of `k` consecutive records. The mean would smear a crest
//! one or two sites wide (and the slip faces the model is about) into its
//! troughs until it faded from the picture; the maximum keeps every crest
//! visible at its full height, at the cost of making troughs look narrower.
//!
//! The figure is a function of the scene and the recorded heights only (no
//! times, thread counts or paths), so an interrupted and resumed run draws
//! the same bytes as an uninterrupted one.

use super::Error;
use super::plot::{self, Heatmap, HeatmapLayout};
use crate::engine::Probe;
use crate::lattice::State;
use std::path::Path;

/// At most this many columns are recorded: wider lattices are binned by
/// maximum when recorded, so a record holds at most this many values.
pub const MAX_COLUMNS: usize = 1024;
/// At most this many rows are recorded (the scene loader refuses more).
pub use crate::engine::MAX_SPACETIME_ROWS as MAX_ROWS;
/// At most this many pixel rows are drawn: more records are binned by
/// maximum when the picture is drawn.
pub const MAX_IMAGE_ROWS: usize = 1024;
/// Small rasters are magnified by whole pixels toward this size.
const TARGET: (usize, usize) = (640, 480);
/// The height in pixels of the strip of a single record.
const SINGLE_ROW: usize = 64;
/// An upper bound of the memory drawing the figure takes at once (the
/// supersampled canvas of a [`MAX_COLUMNS`] × [`MAX_IMAGE_ROWS`] raster
/// with its margins, the final pixels and the encoded PNG).
pub const DRAW_BYTES: u64 = 48 << 20;

/// The heights of one record, binned into columns of `bin` sites by
/// maximum (the last column holds the `N mod bin` remaining sites when
/// `bin` does not divide `N`).
pub fn bin_sites(h: &[u64], bin: usize) -> Vec<f64> {
    h.chunks(bin.max(1)).map(|c| c.iter().copied().max().unwrap_or(0) as f64).collect()
}

/// Groups of `k` consecutive records merged column by column by maximum
/// (the last group may hold fewer records). Records shorter than `cols`
/// (none are, unless a checkpoint was damaged) count as missing values.
pub fn bin_rows(rows: &[Vec<f64>], k: usize, cols: usize) -> Vec<Vec<f64>> {
    rows.chunks(k.max(1))
        .map(|g| {
            (0..cols).map(|j| g.iter().filter_map(|r| r.get(j).copied()).fold(f64::NEG_INFINITY, f64::max)).collect()
        })
        .collect()
}

/// How many records each pixel row merges for `rows` records.
pub fn row_bin(rows: usize) -> usize {
    rows.div_ceil(MAX_IMAGE_ROWS).max(1)
}

/// The note under the x axis: what one cell of the picture (a pixel, or a
/// block of pixels when a small raster is magnified) shows.
pub fn binning_note(sites_per_column: usize, records_per_row: usize, every: u64, magnified: (usize, usize)) -> String {
    let cell = match magnified {
        (1, 1) => "each pixel".to_string(),
        (x, y) => format!("each {x}×{y}-pixel cell"),
    };
    let sites = if sites_per_column == 1 { "1 site".to_string() } else { format!("{sites_per_column} sites") };
    let records = match records_per_row {
        1 => "1 record".to_string(),
        k => format!("{k} records ({} steps)", k as u64 * every),
    };
    let what = if sites_per_column == 1 && records_per_row == 1 {
        format!("{cell}: the height at {sites} in {records} (no binning)")
    } else {
        format!("{cell}: max height over {sites} × {records}")
    };
    let schedule = if every == 1 { "a record every step".to_string() } else { format!("a record every {every} steps") };
    format!("{what}; {schedule}")
}

/// The picture's raster before magnification: `rows` × `cols` values.
#[derive(Clone, Debug, PartialEq)]
pub struct Binned {
    pub cols: usize,
    pub values: Vec<Vec<f64>>,
    /// Records per pixel row.
    pub records_per_row: usize,
}

pub struct Recorder {
    every: u64,
    bin: usize,
    cols: usize,
    /// The figure's parameter line (see `report::caption`).
    subtitle: String,
    rows: Vec<Vec<f64>>,
}

impl Recorder {
    /// A recorder of the heights every `every` steps for a lattice of
    /// `sites`; `subtitle` is the figure's parameter line.
    pub fn new(every: u64, sites: usize, subtitle: String) -> Self {
        let bin = sites.div_ceil(MAX_COLUMNS).max(1);
        Recorder { every, bin, cols: sites.div_ceil(bin), subtitle, rows: Vec::new() }
    }

    /// Continue with rows saved in a checkpoint.
    pub fn resume(every: u64, sites: usize, subtitle: String, rows: Vec<Vec<f64>>) -> Self {
        Recorder { rows, ..Recorder::new(every, sites, subtitle) }
    }

    pub fn rows(&self) -> &[Vec<f64>] {
        &self.rows
    }

    /// Sites per recorded column.
    pub fn sites_per_column(&self) -> usize {
        self.bin
    }

    /// The records binned for drawing.
    pub fn binned(&self) -> Binned {
        let k = row_bin(self.rows.len());
        Binned { cols: self.cols, values: bin_rows(&self.rows, k, self.cols), records_per_row: k }
    }

    /// The figure: raster, axes, colour bar and text.
    pub fn heatmap(&self) -> Heatmap {
        let b = self.binned();
        let finite = || b.values.iter().flatten().copied().filter(|v| v.is_finite());
        let lo = finite().fold(f64::INFINITY, f64::min);
        let hi = finite().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (0.0, 1.0) };
        let span = if hi > lo { hi - lo } else { 1.0 };
        let n_rows = b.values.len().max(1);
        // One record (a run of no steps) is a profile, not a history: a
        // strip at its one step, not one row stretched over the picture.
        let single = b.values.len() == 1;
        let sx = (TARGET.0 / b.cols.max(1)).max(1);
        let sy = if single { SINGLE_ROW } else { (TARGET.1 / n_rows).max(1) };
        let (w, h) = (b.cols.max(1) * sx, n_rows * sy);
        let mut raster = Vec::with_capacity(w * h * 3);
        for row in &b.values {
            let mut line = Vec::with_capacity(w * 3);
            for j in 0..b.cols {
                let x = row.get(j).copied().unwrap_or(f64::NAN);
                // A missing value (a damaged checkpoint only) is black.
                let c = if x.is_finite() { viridis((x - lo) / span) } else { [0, 0, 0] };
                for _ in 0..sx {
                    line.extend_from_slice(&c);
                }
            }
            for _ in 0..sy {
                raster.extend_from_slice(&line);
            }
        }
        raster.resize(w * h * 3, 0);
        // Record i's pixel row spans steps [i·every, (i+1)·every): a step
        // tick marks the top of its record's row (the final record of a run
        // whose length is not a multiple of `every` sits in the next slot).
        let steps_per_row = b.records_per_row as u64 * self.every;
        let (title, y_label, note, y) = if single {
            (
                "Bed height h(site) at step 0, the only record".into(),
                "step".into(),
                format!(
                    "{}; one record: the run made no step",
                    binning_note(self.bin, 1, self.every, (sx, sy)).split("; ").next().unwrap_or_default()
                ),
                (0.0, 0.0),
            )
        } else {
            (
                "Bed height h(site, step)".into(),
                "step (time runs downward)".into(),
                binning_note(self.bin, b.records_per_row, self.every, (sx, sy)),
                (0.0, (n_rows as u64 * steps_per_row) as f64),
            )
        };
        Heatmap {
            title,
            subtitle: self.subtitle.clone(),
            x_label: "site (wind →)".into(),
            y_label,
            note,
            x: (0.0, (b.cols * self.bin) as f64),
            y,
            bar_label: if self.bin > 1 || b.records_per_row > 1 {
                "max height h (grains)".into()
            } else {
                "height h (grains)".into()
            },
            bar: (lo, lo + span),
            colours: viridis,
            width: w as u32,
            height: h as u32,
            raster,
        }
    }

    pub fn write_png(&self, path: &Path) -> Result<HeatmapLayout, Error> {
        plot::heatmap(path, &self.heatmap())
    }
}

impl Probe for Recorder {
    fn every(&self) -> u64 {
        self.every
    }
    fn record(&mut self, s: &State) {
        self.rows.push(bin_sites(&s.h, self.bin));
    }
}

/// Piecewise-linear through five points of matplotlib's viridis.
pub fn viridis(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] =
        [[68.0, 1.0, 84.0], [59.0, 82.0, 139.0], [33.0, 145.0, 140.0], [94.0, 201.0, 98.0], [253.0, 231.0, 37.0]];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 } * 4.0;
    let i = (t as usize).min(3);
    let f = t - i as f64;
    let mut c = [0u8; 3];
    for k in 0..3 {
        c[k] = (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(h: Vec<u64>) -> State {
        let n = vec![0; h.len()];
        State { step: 0, h, n }
    }

    #[test]
    fn spacetime_sites_bin_by_maximum() {
        assert_eq!(bin_sites(&[1, 5, 2, 2, 0, 9, 3], 2), [5.0, 2.0, 9.0, 3.0]);
        assert_eq!(bin_sites(&[1, 5, 2], 1), [1.0, 5.0, 2.0]);
        assert_eq!(bin_sites(&[4, 0, 0, 0, 0, 0, 0, 0, 0, 1], 4), [4.0, 0.0, 1.0]);
        // A recorder of a lattice wider than MAX_COLUMNS bins as it records.
        let n = 2 * MAX_COLUMNS + 2;
        let mut r = Recorder::new(1, n, String::new());
        assert_eq!(r.sites_per_column(), 3);
        let mut h = vec![10; n];
        h[4] = 13; // a one-site crest in the second column
        h[n - 1] = 2; // the last column is that one site
        r.record(&state(h));
        let row = &r.rows()[0];
        assert_eq!(row.len(), n.div_ceil(3));
        assert_eq!((row[0], row[1], row[2], row[row.len() - 1]), (10.0, 13.0, 10.0, 2.0));
    }

    #[test]
    fn spacetime_rows_bin_by_maximum() {
        let rows = vec![vec![1.0, 7.0], vec![3.0, 2.0], vec![0.0, 0.0], vec![5.0, 4.0], vec![6.0, 1.0]];
        assert_eq!(bin_rows(&rows, 2, 2), [vec![3.0, 7.0], vec![5.0, 4.0], vec![6.0, 1.0]]);
        assert_eq!(bin_rows(&rows, 1, 2), rows);
        assert_eq!(row_bin(1), 1);
        assert_eq!(row_bin(MAX_IMAGE_ROWS), 1);
        assert_eq!(row_bin(MAX_IMAGE_ROWS + 1), 2);
        assert_eq!(row_bin(MAX_ROWS as usize + 1), 5);
    }

    /// Known heights to known pixels: 4 sites, 2 × MAX_IMAGE_ROWS + 1
    /// records binned 3 to a pixel row, colours at the ends and a quarter
    /// of the scale.
    #[test]
    fn spacetime_binned_raster_has_known_pixels() {
        let mut r = Recorder::new(5, 4, "p".into());
        for i in 0..2 * MAX_IMAGE_ROWS + 1 {
            // Site 0 cycles 0, 1, 2 (every pixel row's max is 2); site 3
            // has one crest, in record 3.
            r.record(&state(vec![(i % 3) as u64, 0, 0, if i == 3 { 8 } else { 0 }]));
        }
        let b = r.binned();
        assert_eq!(b.records_per_row, 3);
        assert_eq!(b.values.len(), (2 * MAX_IMAGE_ROWS + 1).div_ceil(3));
        assert_eq!(b.values[0], [2.0, 0.0, 0.0, 0.0]);
        assert_eq!(b.values[1], [2.0, 0.0, 0.0, 8.0], "record 3 is in the second row");
        assert_eq!(b.values[2], [2.0, 0.0, 0.0, 0.0]);
        let m = r.heatmap();
        let (w, h) = (m.width as usize, m.height as usize);
        assert_eq!((w, h), (4 * (TARGET.0 / 4), b.values.len()));
        let px = |x: usize, y: usize| -> [u8; 3] { m.raster[(y * w + x) * 3..][..3].try_into().unwrap() };
        // 0 (the lowest value shown) is the bottom of the scale, 8 the top.
        assert_eq!(m.bar, (0.0, 8.0));
        assert_eq!(px(0, 0), viridis(0.25));
        assert_eq!(px(w / 4 - 1, 1), viridis(0.25));
        assert_eq!(px(w / 4, 1), viridis(0.0));
        assert_eq!(px(w - 1, 0), viridis(0.0));
        assert_eq!(px(w - 1, 1), viridis(1.0));
        assert_eq!(px(w - w / 4, 1), viridis(1.0));
        assert_eq!(px(w - 1, 2), viridis(0.0));
        assert_eq!(m.y, (0.0, (b.values.len() * 15) as f64));
        assert_eq!(m.x, (0.0, 4.0));
        assert_eq!(
            m.note,
            "each 160×1-pixel cell: max height over 1 site × 3 records (15 steps); a record every 5 steps"
        );
    }

    #[test]
    fn spacetime_binning_note_says_what_a_pixel_is() {
        assert_eq!(
            binning_note(4, 10, 50, (1, 1)),
            "each pixel: max height over 4 sites × 10 records (500 steps); a record every 50 steps"
        );
        assert_eq!(
            binning_note(1, 1, 6, (1, 1)),
            "each pixel: the height at 1 site in 1 record (no binning); a record every 6 steps"
        );
        assert_eq!(
            binning_note(1, 2, 1, (2, 1)),
            "each 2×1-pixel cell: max height over 1 site × 2 records (2 steps); a record every step"
        );
    }

    #[test]
    fn spacetime_flat_or_empty_records_still_draw() {
        let mut r = Recorder::new(1, 3, String::new());
        let m = r.heatmap();
        assert_eq!(m.raster.len(), (m.width * m.height * 3) as usize);
        r.record(&state(vec![5, 5, 5]));
        let m = r.heatmap();
        assert_eq!(m.bar, (5.0, 6.0));
        assert!(m.raster.chunks(3).all(|p| p == viridis(0.0)));
    }
}
