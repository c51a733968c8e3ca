//! The memory guard: what a run will hold, estimated before anything is
//! allocated, against the limit `memory_limit` finds.

use super::{Error, memory_limit, spacetime};
use crate::scene::Loaded;

/// The resource guard: refuse (as bad input) a scene whose estimate exceeds
/// the memory limit ([`memory_limit::limit`]).
pub fn guard_memory(scene: &Loaded, checkpoints: bool, limit: Option<u64>) -> Result<memory_limit::Limit, Error> {
    guard(memory(scene, checkpoints), 1, limit, "")
}

/// The guard for `copies` runs of `need` at once (a sweep's `--jobs`);
/// `hint` says what else the user can change (or is empty). Raising
/// `--memory-limit` is suggested only when it is the limit that applied:
/// the flag can lower the cgroup's or the machine's limit, never raise it.
/// Returns the limit that applied.
pub fn guard(need: Memory, copies: u64, limit: Option<u64>, hint: &str) -> Result<memory_limit::Limit, Error> {
    let limit = memory_limit::limit(limit);
    if need.total().saturating_mul(copies) > limit.bytes {
        let runs = if copies > 1 { format!(" per run, {copies} runs at once") } else { String::new() };
        let raise = (limit.what == memory_limit::FLAG).then_some("raise --memory-limit");
        let hints: Vec<&str> = [(!hint.is_empty()).then_some(hint), raise].into_iter().flatten().collect();
        let more = if hints.is_empty() { String::new() } else { format!("; {}", hints.join(", or ")) };
        return Err(Error::TooLarge(format!(
            "the scene needs about {need}{runs}, above the limit of {:.1} MiB ({}{more})",
            limit.bytes as f64 / (1u64 << 20) as f64,
            limit.what
        )));
    }
    Ok(limit)
}

/// What a run will hold in memory, by part, in bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Memory {
    pub state: u64,
    pub kernel: u64,
    pub records: u64,
    pub checkpoint: u64,
}

impl Memory {
    pub fn total(&self) -> u64 {
        self.state.saturating_add(self.kernel).saturating_add(self.records).saturating_add(self.checkpoint)
    }
}

impl std::fmt::Display for Memory {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
        write!(
            f,
            "{:.1} MiB (state {:.1}, kernel buffers {:.1}, records {:.1}, checkpoint {:.1})",
            mib(self.total()),
            mib(self.state),
            mib(self.kernel),
            mib(self.records),
            mib(self.checkpoint)
        )
    }
}

/// An upper estimate of the memory `scene` needs, computed before anything
/// is allocated (the resource guard compares it with a limit). Saturating
/// arithmetic: an absurd scene gets an absurd estimate, never a wrapped one.
pub fn memory(scene: &Loaded, checkpoints: bool) -> Memory {
    let n = scene.run.kernel.sites as u64;
    let (state, view) = state_bytes(scene);
    let kernel = kernel_bytes(scene);
    let steps = scene.run.steps;
    let rows = |every: u64| (steps / every).saturating_add(2);
    let spec = &scene.output;
    let observables = rows(spec.observe_every).saturating_mul(8 + 24 * spec.quantities.len() as u64);
    let columns = n.min(spacetime::MAX_COLUMNS as u64);
    let spacetime = spec.spacetime_every.map_or(0, |e| rows(e).saturating_mul(8 * columns));
    // Drawing the picture at the end: its binned copy and the canvas.
    let drawing = spec.spacetime_every.map_or(0, |e| {
        rows(e).min(spacetime::MAX_IMAGE_ROWS as u64).saturating_mul(8 * columns) + spacetime::DRAW_BYTES
    });
    let tracers = scene.run.tracers.map_or(0, |t| 12 * t.count as u64 + 8 * (t.max_distance + 1));
    // final.csv is built in memory (up to about 40 bytes a site).
    let records = observables
        .saturating_add(spacetime)
        .saturating_add(drawing)
        .saturating_add(tracers)
        .saturating_add(observation_scratch(scene) + view + 40 * n + (64 << 10));
    // A checkpoint clones the state (in u64 cells) and records, then
    // encodes them.
    let checkpoint = if checkpoints {
        (16 * n + tracers).saturating_add(observables).saturating_add(spacetime).saturating_mul(3)
    } else {
        0
    };
    Memory { state, kernel, records, checkpoint }
}

/// What `run --replicas K` holds at its peak: `at_once` replicas running
/// (state, kernel buffers, observation scratch), and every replica's
/// series until the last one finishes, then the two CSV files.
pub fn ensemble_memory(scene: &Loaded, replicas: u64, at_once: u64) -> Memory {
    let (state, view) = state_bytes(scene);
    let q = scene.output.quantities.len() as u64;
    let rows = (scene.run.steps / scene.output.observe_every).saturating_add(2);
    let series = replicas.saturating_mul(rows.saturating_mul(8 + 8 * q + 24));
    let csv = rows.saturating_mul(8 + 72 * q).saturating_add(replicas.saturating_mul(64 + 24 * q));
    Memory {
        state: at_once.saturating_mul(state),
        kernel: at_once.saturating_mul(kernel_bytes(scene) + observation_scratch(scene) + view),
        records: series.saturating_add(csv).saturating_add(64 << 10),
        checkpoint: 0,
    }
}

/// `h` and `n` in the cells the engine will hold them in, and the `u64`
/// copy of a state held in `u32` cells that a recorded step hands its
/// probes, the checkpoint and `final.csv` (`Simulation::state`; none for a
/// run held in `u64` cells, which they borrow).
fn state_bytes(scene: &Loaded) -> (u64, u64) {
    let (n, cell) = (scene.run.kernel.sites as u64, crate::engine::cell_bytes(&scene.run));
    let held = 2 * cell * n;
    (held, if cell < 8 { 16 * n } else { 0 })
}

/// The stepper's buffers and tables, as the model layer states them.
fn kernel_bytes(scene: &Loaded) -> u64 {
    crate::model::buffer_bytes(&scene.run.kernel)
}

/// Scratch of one observation: the smoothed profile of the segmentation,
/// and the FFT buffers of the structure factor (Bluestein: up to 4N
/// complex values, twice).
fn observation_scratch(scene: &Loaded) -> u64 {
    use crate::observe::Quantity;
    let n = scene.run.kernel.sites as u64;
    let quantities = &scene.output.quantities;
    let segmented = quantities.iter().any(|q| q.segmented());
    let spectral = quantities.contains(&Quantity::WavelengthSpectral);
    (if segmented { 16 * n } else { 0 }) + if spectral { 160 * n } else { 0 }
}
