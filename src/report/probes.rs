//! Probes that record a run: the observables table and profile snapshots.

use super::{Error, io};
use crate::engine::Probe;
use crate::lattice::State;
use crate::observe::{Quantity, Value, measure};
use std::fmt::Write as _;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub struct Observables {
    every: u64,
    quantities: Vec<Quantity>,
    rows: Vec<(u64, Vec<Value>)>,
}

impl Observables {
    pub fn new(every: u64, quantities: Vec<Quantity>) -> Self {
        Observables { every, quantities, rows: Vec::new() }
    }

    pub fn to_csv(&self) -> String {
        let mut s = String::from("step");
        for q in &self.quantities {
            s.push(',');
            s.push_str(q.name());
        }
        s.push('\n');
        for (t, vals) in &self.rows {
            let _ = write!(s, "{t}");
            for v in vals {
                let _ = write!(s, ",{v}");
            }
            s.push('\n');
        }
        s
    }
}

impl Probe for Observables {
    fn every(&self) -> u64 {
        self.every
    }
    fn record(&mut self, state: &State) {
        self.rows.push((state.step, measure(state, &self.quantities)));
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

    pub fn finish(mut self) -> Result<(), Error> {
        if let Some(e) = self.error.take() {
            return Err(Error::Io { path: self.path, source: e });
        }
        self.out.flush().map_err(io(&self.path))?;
        self.out.get_ref().sync_all().map_err(io(&self.path))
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
