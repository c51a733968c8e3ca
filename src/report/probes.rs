//! Probes that record a run: the observables table and profile snapshots.

use super::{Error, io};
use crate::engine::Probe;
use crate::lattice::State;
use crate::observe::{Quantity, Value, measure};
use std::fmt::Write as _;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// `observables.csv`, kept as its text (it is small, and a checkpoint
/// stores it as is).
pub struct Observables {
    every: u64,
    quantities: Vec<Quantity>,
    csv: String,
}

impl Observables {
    pub fn new(every: u64, quantities: Vec<Quantity>) -> Self {
        let mut csv = String::from("step");
        for q in &quantities {
            csv.push(',');
            csv.push_str(q.name());
        }
        csv.push('\n');
        Observables { every, quantities, csv }
    }

    /// Continue from the text saved in a checkpoint.
    pub fn resume(every: u64, quantities: Vec<Quantity>, csv: String) -> Self {
        Observables { every, quantities, csv }
    }

    pub fn csv(&self) -> &str {
        &self.csv
    }
}

fn push_row(csv: &mut String, step: u64, vals: &[Value]) {
    let _ = write!(csv, "{step}");
    for v in vals {
        let _ = write!(csv, ",{v}");
    }
    csv.push('\n');
}

impl Probe for Observables {
    fn every(&self) -> u64 {
        self.every
    }
    fn record(&mut self, state: &State) {
        let vals = measure(state, &self.quantities);
        push_row(&mut self.csv, state.step, &vals);
    }
}

/// `profiles.csv`: `step,site,height,flowing`, one row per site per snapshot,
/// streamed to disk. The first write error is kept and reported at the end.
pub struct Profiles {
    every: u64,
    path: PathBuf,
    out: BufWriter<std::fs::File>,
    error: Option<std::io::Error>,
}

impl Profiles {
    pub fn create(path: &Path, every: u64) -> Result<Self, Error> {
        let f = std::fs::File::create(path).map_err(io(path))?;
        let mut out = BufWriter::new(f);
        out.write_all(b"step,site,height,flowing\n").map_err(io(path))?;
        Ok(Profiles { every, path: path.to_path_buf(), out, error: None })
    }

    /// Reopen after a checkpoint, dropping anything written after it.
    pub fn resume(path: &Path, every: u64, len: u64) -> Result<Self, Error> {
        let f = std::fs::OpenOptions::new().write(true).open(path).map_err(io(path))?;
        // Rows past the checkpoint are cut off; a file shorter than at the
        // checkpoint lost rows the run cannot write again (`set_len` would
        // pad it with zero bytes).
        let found = f.metadata().map_err(io(path))?.len();
        if found < len {
            return Err(Error::Checkpoint {
                path: path.to_path_buf(),
                reason: format!("it is {found} bytes, shorter than the {len} it had at the checkpoint"),
            });
        }
        f.set_len(len).map_err(io(path))?;
        let mut out = BufWriter::new(f);
        std::io::Seek::seek(&mut out, std::io::SeekFrom::End(0)).map_err(io(path))?;
        Ok(Profiles { every, path: path.to_path_buf(), out, error: None })
    }

    /// Flush to disk and return the file's length (for a checkpoint).
    pub fn sync(&mut self) -> Result<u64, Error> {
        if let Some(e) = self.error.take() {
            return Err(Error::Io { path: self.path.clone(), source: e });
        }
        self.out.flush().map_err(io(&self.path))?;
        self.out.get_ref().sync_all().map_err(io(&self.path))?;
        self.out.get_ref().metadata().map(|m| m.len()).map_err(io(&self.path))
    }
}

impl Probe for Profiles {
    fn every(&self) -> u64 {
        self.every
    }
    fn record(&mut self, s: &State) {
        if self.error.is_some() {
            return;
        }
        for (i, (h, n)) in s.h.iter().zip(&s.n).enumerate() {
            if let Err(e) = writeln!(self.out, "{},{i},{h},{n}", s.step) {
                self.error = Some(e);
                return;
            }
        }
    }
}
