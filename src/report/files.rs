//! The run folder's files: atomic writes, output paths checked before the
//! work, `digest.txt`, `final.csv` and the tracer files.

use super::{Error, io};
use crate::lattice::State;
use std::io::Write;
use std::path::Path;

/// The run folder's digest file: see [`Digests`].
pub const DIGEST_FILE: &str = "digest.txt";

/// What `digest.txt` holds: the final state's digest in hex, then the line
/// `observables.csv <xxh3 of that file, hex>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Digests {
    pub state: String,
    pub observables: String,
}

impl Digests {
    pub fn render(&self) -> String {
        format!("{}\nobservables.csv {}\n", self.state, self.observables)
    }

    /// `None` unless `text` has both lines.
    pub fn parse(text: &str) -> Option<Digests> {
        let mut lines = text.lines();
        let state = lines.next()?.trim().to_owned();
        let observables = lines.next()?.strip_prefix("observables.csv ")?.trim().to_owned();
        Some(Digests { state, observables })
    }
}

/// The hash `digest.txt` records for `observables.csv`.
pub fn observables_hash(bytes: &[u8]) -> String {
    crate::lattice::digest_hex(xxhash_rust::xxh3::xxh3_64(bytes))
}

const FINAL_HEADER: &str = "site,height,flowing";

/// The final state from `final.csv` (`site,height,flowing`), at `step`,
/// of at most `max_sites` sites: the file is read only up to the size such
/// a state can have (a row is at most 53 bytes), so a device or a huge
/// file is refused rather than read into memory.
pub fn read_final(path: &Path, step: u64, max_sites: usize) -> Result<State, String> {
    let limit = 53 * max_sites as u64 + FINAL_HEADER.len() as u64 + 2;
    let bytes = crate::scene::read_at_most(path, limit)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .map_err(|n| format!("{}: {n} bytes or more, too large for {max_sites} sites", path.display()))?;
    parse_final(path, bytes, step)
}

/// `final.csv`'s bytes (read from `path`) as the state at `step`.
pub fn parse_final(path: &Path, bytes: Vec<u8>, step: u64) -> Result<State, String> {
    let text = String::from_utf8(bytes).map_err(|e| format!("{}: not UTF-8: {e}", path.display()))?;
    let header = text.lines().next().unwrap_or_default();
    if header.trim_end() != FINAL_HEADER {
        return Err(format!("{}:1: expected the header `{FINAL_HEADER}`, found {header:?}", path.display()));
    }
    let (mut h, mut n) = (Vec::new(), Vec::new());
    for (k, line) in text.lines().enumerate().skip(1) {
        let mut f = line.split(',');
        let (Some(i), Some(a), Some(b), None) = (f.next(), f.next(), f.next(), f.next()) else {
            return Err(format!("{}:{}: expected site,height,flowing", path.display(), k + 1));
        };
        let bad = || format!("{}:{}: not a row of integers", path.display(), k + 1);
        if i.parse::<usize>().map_err(|_| bad())? != h.len() {
            return Err(format!("{}:{}: sites out of order", path.display(), k + 1));
        }
        h.push(a.parse::<u64>().map_err(|_| bad())?);
        n.push(b.parse::<u64>().map_err(|_| bad())?);
    }
    let mut s = State::new(h, n);
    s.step = step;
    Ok(s)
}

/// Write `s` as `final.csv` is written (read back by [`read_final`]).
pub fn write_final(path: &Path, s: &State) -> Result<(), Error> {
    write_atomic(path, final_csv(s).as_bytes())
}

pub(crate) fn final_csv(s: &State) -> String {
    let mut out = String::with_capacity(16 * s.sites() + 32);
    out.push_str(FINAL_HEADER);
    out.push('\n');
    for (i, (h, n)) in s.h.iter().zip(&s.n).enumerate() {
        use std::fmt::Write;
        let _ = writeln!(out, "{i},{h},{n}");
    }
    out
}

/// `distance,count`: deposits per travelled distance (sites); the last row
/// counts every distance at or beyond it.
pub(super) fn tracers_csv(t: &crate::tracers::Tracers) -> String {
    use std::fmt::Write;
    let mut out = String::from("distance,count\n");
    for (l, c) in t.hist.iter().enumerate() {
        let _ = writeln!(out, "{l},{c}");
    }
    out
}

/// The fitted decay length of the tracer distances, or why it could not be
/// fitted.
pub(super) fn tracer_fit(t: &crate::tracers::Tracers, hop: u64) -> String {
    match t.fit(hop, 0.95) {
        Ok(f) => {
            let (m, l) = (f.fit.length, f.decay_length());
            format!(
                "deposits fitted: {}\nhop: {hop} sites\nmean distance (hops): {:.6} [{:.6}, {:.6}] (95%)\n\
                 decay length lambda = -hop/ln(1-p) (sites): {:.6} [{:.6}, {:.6}] (95%)\n\
                 deposits in the censored last bin (not fitted): {}\n",
                f.fit.n, m.value, m.lo, m.hi, l.value, l.lo, l.hi, f.censored
            )
        }
        Err(u) => format!("deposits: {}\ndecay length: undetermined: {}\n", t.deposited(), u.reason),
    }
}

/// Write a file whole or not at all: into a temporary file beside it,
/// synced, then renamed over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    // Through symbolic links to the file they name (which may not exist
    // yet), and into a device or a pipe (`/dev/null`, `/dev/stdout`)
    // directly: a rename would replace the link or the device.
    let mut target = path.to_path_buf();
    for _ in 0..16 {
        match std::fs::symlink_metadata(&target) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&target).map_err(io(path))?;
                target = target.parent().unwrap_or(Path::new("")).join(link);
            }
            _ => break,
        }
    }
    if std::fs::metadata(&target).is_ok_and(|m| !m.is_file() && !m.is_dir()) {
        let mut f = std::fs::OpenOptions::new().write(true).open(&target).map_err(io(path))?;
        return f.write_all(bytes).map_err(io(path));
    }
    let tmp = target.with_extension(format!("tmp-{}", std::process::id()));
    let written = write_file(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, &target).map_err(io(path)));
    // A failed write (a full disk) leaves neither the file nor its temporary,
    // and the error names the file asked for.
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        match e {
            Error::Io { source, .. } => Error::Io { path: path.to_path_buf(), source },
            e => e,
        }
    })
}

/// Fails early, before any work, when an output file cannot be written
/// (as [`write_atomic`] writes it): a path that exists must open for
/// writing (it is not truncated) and not be a folder; for a new file its
/// folder must exist and take a new file, tried with a probe file that is
/// created only if absent and removed at once — so a read-only folder is
/// found before a long run rather than after it.
pub fn check_output_file(path: &Path) -> Result<(), Error> {
    let unusable = |reason: String| Error::OutputFile { path: path.to_path_buf(), reason };
    if path.is_dir() {
        return Err(unusable("it is a folder".into()));
    }
    if path.exists() {
        return std::fs::OpenOptions::new().write(true).open(path).map(drop).map_err(|e| unusable(e.to_string()));
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !parent.is_dir() {
        let why = if parent.exists() { "is not a folder" } else { "does not exist" };
        return Err(unusable(format!("{} {why}", parent.display())));
    }
    let probe = parent.join(format!(".ripples-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(unusable(format!("no new file can be made in {}: {e}", parent.display()))),
    }
}

/// Check, before any work, that a report folder can be written: an
/// existing folder whose `index.html` can be written, or a new one that
/// can be made.
pub fn check_report_dir(dir: &Path) -> Result<(), Error> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(Error::OutputFile { path: dir.to_path_buf(), reason: "it is not a folder".into() });
        }
        return check_output_file(&dir.join("index.html"));
    }
    check_output_file(dir)
}

pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let mut f = std::fs::File::create(path).map_err(io(path))?;
    f.write_all(bytes).map_err(io(path))?;
    f.sync_all().map_err(io(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A write that fails (here the rename, over a non-empty folder) leaves
    /// no temporary file, and the error names the file asked for.
    #[test]
    fn a_failed_atomic_write_leaves_no_temporary_and_names_its_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::create_dir(&path).unwrap();
        std::fs::write(path.join("inside"), "x").unwrap();
        let e = write_atomic(&path, b"rows").unwrap_err();
        assert!(matches!(&e, Error::Io { path: p, .. } if *p == path), "{e:?}");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, ["out.csv"], "the temporary file was left behind");
    }

    /// A symbolic link is written through (to a file that does not exist
    /// yet), not replaced by the rename.
    #[test]
    fn an_atomic_write_goes_through_a_symbolic_link() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("real")).unwrap();
        let link = dir.path().join("link.xml");
        std::os::unix::fs::symlink("real/j.xml", &link).unwrap();
        write_atomic(&link, b"rows").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced");
        assert_eq!(std::fs::read(dir.path().join("real/j.xml")).unwrap(), b"rows");
    }

    /// The check neither truncates an existing file nor leaves its probe,
    /// and takes a device as it is.
    #[test]
    fn checking_an_output_file_changes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let old = dir.path().join("old.txt");
        std::fs::write(&old, "keep").unwrap();
        check_output_file(&old).unwrap();
        check_output_file(&dir.path().join("new.txt")).unwrap();
        check_output_file(Path::new("/dev/null")).unwrap();
        assert_eq!(std::fs::read_to_string(&old).unwrap(), "keep");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, ["old.txt"], "the probe was left behind");
        let e = check_output_file(&old.join("x")).unwrap_err().to_string();
        assert!(e.contains("is not a folder"), "{e}");
    }
}
