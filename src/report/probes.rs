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
/// The xxh3 of what has reached the file is kept as it is written, so a
/// checkpoint records the hash of the rows a resume will continue after.
pub struct Profiles {
    every: u64,
    path: PathBuf,
    out: BufWriter<Hashed>,
    error: Option<std::io::Error>,
}

/// A file and the xxh3 of everything written to it.
struct Hashed {
    file: std::fs::File,
    hash: xxhash_rust::xxh3::Xxh3,
}

impl Write for Hashed {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.file.write(buf)?;
        self.hash.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// How far `profiles.csv` was written at a checkpoint: its length and the
/// xxh3 of those bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Written {
    pub len: u64,
    pub xxh3: u64,
}

impl Profiles {
    pub fn create(path: &Path, every: u64) -> Result<Self, Error> {
        let file = std::fs::File::create(path).map_err(io(path))?;
        let mut out = BufWriter::new(Hashed { file, hash: xxhash_rust::xxh3::Xxh3::new() });
        out.write_all(b"step,site,height,flowing\n").map_err(io(path))?;
        Ok(Profiles { every, path: path.to_path_buf(), out, error: None })
    }

    /// Reopen after a checkpoint, dropping anything written after it. The
    /// rows before it must be those the checkpoint recorded (`at`): a
    /// changed byte would otherwise end up in the finished table.
    pub fn resume(path: &Path, every: u64, at: Written) -> Result<Self, Error> {
        let mut file = std::fs::OpenOptions::new().read(true).write(true).open(path).map_err(io(path))?;
        let hash = prefix_hash(&mut file, path, at)?;
        // Rows past the checkpoint are cut off.
        file.set_len(at.len).map_err(io(path))?;
        std::io::Seek::seek(&mut file, std::io::SeekFrom::End(0)).map_err(io(path))?;
        let out = BufWriter::new(Hashed { file, hash });
        Ok(Profiles { every, path: path.to_path_buf(), out, error: None })
    }

    /// Flush to disk and return how far the file is written (for a
    /// checkpoint).
    pub fn sync(&mut self) -> Result<Written, Error> {
        if let Some(e) = self.error.take() {
            return Err(Error::Io { path: self.path.clone(), source: e });
        }
        self.out.flush().map_err(io(&self.path))?;
        let h = self.out.get_ref();
        h.file.sync_all().map_err(io(&self.path))?;
        let len = h.file.metadata().map(|m| m.len()).map_err(io(&self.path))?;
        Ok(Written { len, xxh3: h.hash.digest() })
    }
}

/// The xxh3 of the first `at.len` bytes of `file` (at `path`), refused
/// unless it is `at.xxh3`. A file shorter than at the checkpoint lost rows
/// the run cannot write again (`set_len` would pad it with zero bytes).
fn prefix_hash(file: &mut std::fs::File, path: &Path, at: Written) -> Result<xxhash_rust::xxh3::Xxh3, Error> {
    use std::io::Read;
    let found = file.metadata().map_err(io(path))?.len();
    if found < at.len {
        return Err(Error::Checkpoint {
            path: path.to_path_buf(),
            reason: format!("it is {found} bytes, shorter than the {} it had at the checkpoint", at.len),
        });
    }
    let mut hash = xxhash_rust::xxh3::Xxh3::new();
    let mut prefix = file.take(at.len);
    let mut buf = vec![0u8; 1 << 16];
    let mut read = 0u64;
    loop {
        match prefix.read(&mut buf).map_err(io(path))? {
            0 => break,
            n => {
                hash.update(&buf[..n]);
                read += n as u64;
            }
        }
    }
    if read != at.len || hash.digest() != at.xxh3 {
        return Err(Error::Checkpoint {
            path: path.to_path_buf(),
            reason: format!(
                "its first {} bytes are not those it had at the checkpoint (their hash differs): rows written \
                 before the checkpoint changed",
                at.len
            ),
        });
    }
    Ok(hash)
}

/// Check, reading only, that `profiles.csv` at `path` begins with the rows
/// a checkpoint recorded (as [`Profiles::resume`] does).
pub fn check_profiles(path: &Path, at: Written) -> Result<(), Error> {
    let mut file = std::fs::File::open(path).map_err(io(path))?;
    prefix_hash(&mut file, path, at).map(drop)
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
