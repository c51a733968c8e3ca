//! Timing the cases: the only part of `bench` that reads the clock (as
//! `cost` and `compare` do, to report what runs cost).

use super::targets::{Timing, row};
use super::{BuildError, Case, Fixtures, measured_steps};
use std::time::{Duration, Instant};

/// Median and minimum over `samples` runs of enough steps to take about
/// 0.1 s each (counted in a first run). Every sample starts again from its
/// regime's fixture, so each one times the same steps: a case whose bed
/// keeps changing (a window other than the fixture's) is not timed on a bed
/// that drifts from sample to sample. The cases' samples are taken in turn
/// (case 1, case 2, …, case 1, …), so a busy spell of a shared machine
/// slows every case alike and the ratios between cases stay meaningful.
pub fn time(cases: &[Case], fixtures: &Fixtures, samples: u64) -> Result<Vec<Timing>, BuildError> {
    let mut works = Vec::new();
    for c in cases {
        let mut work = c.work(fixtures.of(c.regime))?;
        let start = Instant::now();
        let mut steps = 0u64;
        while start.elapsed() < Duration::from_millis(100) {
            measured_steps(&mut work, 1);
            steps += 1;
        }
        works.push((steps, Vec::new()));
    }
    for _ in 0..samples {
        for (c, (steps, per)) in cases.iter().zip(works.iter_mut()) {
            let mut work = c.work(fixtures.of(c.regime))?;
            let t = Instant::now();
            measured_steps(&mut work, *steps);
            per.push(t.elapsed().as_secs_f64() / *steps as f64);
        }
    }
    Ok(cases.iter().zip(works).map(|(c, (steps, taken))| row(c, steps, &taken)).collect())
}
