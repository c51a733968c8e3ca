//! `spacetime.png`: x = site (wind to the right), y = time (downward),
//! colour = height on a viridis-like scale from the run's lowest to its
//! highest recorded height. Written with the `png` crate: no fonts, no
//! system libraries.

use super::Error;
use crate::engine::Probe;
use crate::lattice::State;
use std::path::Path;

/// At most this many columns: wider lattices are averaged into bins.
const MAX_COLUMNS: usize = 1024;
/// At most this many rows; the scene loader refuses schedules that would
/// record more (its default gives about 500).
pub const MAX_ROWS: u64 = 4096;

pub struct Recorder {
    every: u64,
    bin: usize,
    cols: usize,
    rows: Vec<Vec<f64>>,
}

impl Recorder {
    pub fn new(every: u64, sites: usize) -> Self {
        let bin = sites.div_ceil(MAX_COLUMNS);
        Recorder { every, bin, cols: sites.div_ceil(bin), rows: Vec::new() }
    }

    /// Continue with rows saved in a checkpoint.
    pub fn resume(every: u64, sites: usize, rows: Vec<Vec<f64>>) -> Self {
        Recorder { rows, ..Recorder::new(every, sites) }
    }

    pub fn rows(&self) -> &[Vec<f64>] {
        &self.rows
    }

    pub fn write_png(&self, path: &Path) -> Result<(), Error> {
        let (lo, hi) =
            self.rows.iter().flatten().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        let span = if hi > lo { hi - lo } else { 1.0 };
        // Integer upscaling so small lattices and short runs stay visible.
        let sx = (512 / self.cols.max(1)).max(1);
        let sy = (256 / self.rows.len().max(1)).max(1);
        let (w, h) = (self.cols * sx, self.rows.len().max(1) * sy);
        let mut pixels = Vec::with_capacity(w * h * 3);
        for row in &self.rows {
            let mut line = Vec::with_capacity(w * 3);
            for &x in row {
                let c = viridis((x - lo) / span);
                for _ in 0..sx {
                    line.extend_from_slice(&c);
                }
            }
            for _ in 0..sy {
                pixels.extend_from_slice(&line);
            }
        }
        if self.rows.is_empty() {
            pixels.resize(w * h * 3, 0);
        }
        super::plot::write_png(path, w as u32, h as u32, &pixels)
    }
}

impl Probe for Recorder {
    fn every(&self) -> u64 {
        self.every
    }
    fn record(&mut self, s: &State) {
        let row = s.h.chunks(self.bin).map(|c| c.iter().sum::<u64>() as f64 / c.len() as f64).collect();
        self.rows.push(row);
    }
}

/// Piecewise-linear through five points of matplotlib's viridis.
fn viridis(t: f64) -> [u8; 3] {
    const STOPS: [[f64; 3]; 5] =
        [[68.0, 1.0, 84.0], [59.0, 82.0, 139.0], [33.0, 145.0, 140.0], [94.0, 201.0, 98.0], [253.0, 231.0, 37.0]];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t as usize).min(3);
    let f = t - i as f64;
    let mut c = [0u8; 3];
    for k in 0..3 {
        c[k] = (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    }
    c
}
