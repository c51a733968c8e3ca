//! Checkpoints: everything needed to continue a run bitwise identically.
//!
//! The random-number position is the step itself (draws are positional, see
//! `rng`), so a checkpoint is the state, the records made so far and the
//! resolved scene, with the provenance of the run so far (which build and
//! processes ran it: `resume` refuses another build's checkpoint unless
//! told to accept it). Layout (little-endian): 16-byte magic ending in the
//! format number, the payload length (u64), the payload, and the xxh3-64 of
//! the payload. Format 2 added the provenance; a change of the
//! [`Provenance`] fields is a change of format. Format 3 added the hash of
//! `profiles.csv` as far as it was written, so that resume refuses rows
//! changed before the checkpoint; format 2 is still read (a resume of its
//! profiles is refused: they cannot be checked). Written to a temporary file, fsynced, then renamed over the
//! previous checkpoint, so the last good checkpoint survives any crash.

use super::provenance::Provenance;
use super::{Error, io};
use crate::lattice::State;
use std::io::Write;
use std::path::Path;

/// The format this build writes.
pub const FORMAT: u8 = 3;
/// The oldest format this build reads.
pub const OLDEST: u8 = 2;
const MAGIC: &[u8; 16] = b"RIPPLES-CKPT\0\0\0\x03";
pub const FILE: &str = "checkpoint.bin";
/// The checkpoint being written, renamed to [`FILE`] when complete.
pub const TEMPORARY: &str = "checkpoint.bin.tmp";

/// The contents of a checkpoint.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The run so far: the process that wrote this checkpoint, as it was
    /// then, with the processes before it in `earlier`.
    pub provenance: Provenance,
    /// The resolved scene, as in `scene.yaml`.
    pub scene_yaml: String,
    /// Folder of the original scene file (for relative paths), if any.
    pub scene_dir: Option<String>,
    pub checkpoint_every: Option<u64>,
    pub state: State,
    /// `observables.csv` so far.
    pub observables: String,
    /// Space–time rows so far (each `cols` long).
    pub spacetime: Vec<Vec<f64>>,
    /// How far `profiles.csv` was written at the checkpoint, if it is
    /// being written.
    pub profiles: Option<ProfilesAt>,
    pub tracers: Option<crate::tracers::Tracers>,
}

/// How far `profiles.csv` was written at a checkpoint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProfilesAt {
    pub len: u64,
    /// The xxh3 of those bytes; `None` in a format-2 checkpoint.
    pub xxh3: Option<u64>,
}

/// Why a checkpoint cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum Invalid {
    #[error("not a ripples checkpoint (bad magic bytes)")]
    Magic,
    #[error("truncated or extended: expected {expected} bytes, found {found}")]
    Length { expected: u64, found: u64 },
    #[error("corrupted: checksum mismatch")]
    Checksum,
    #[error("malformed payload: {0}")]
    Payload(&'static str),
    #[error(
        "written in checkpoint format {found}{}, this build reads formats {OLDEST} to {FORMAT}; finish the run \
         with the build that wrote it, or start it again with --force",
        if *found < OLDEST { " by an older ripples (format 1 did not record its build)" } else { " by a newer ripples" }
    )]
    Format { found: u8 },
}

struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn opt(&mut self, v: Option<u64>) {
        self.u64(v.map_or(0, |_| 1));
        self.u64(v.unwrap_or(0));
    }
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn u64(&mut self) -> Result<u64, Invalid> {
        let (a, b) = self.0.split_at_checked(8).ok_or(Invalid::Payload("ends early"))?;
        self.0 = b;
        Ok(u64::from_le_bytes(a.try_into().expect("8 bytes")))
    }
    fn len(&mut self, item: usize) -> Result<usize, Invalid> {
        let n = self.u64()?;
        if n.saturating_mul(item as u64) > self.0.len() as u64 {
            return Err(Invalid::Payload("a length exceeds the file"));
        }
        Ok(n as usize)
    }
    fn str(&mut self) -> Result<String, Invalid> {
        let n = self.len(1)?;
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        String::from_utf8(a.to_vec()).map_err(|_| Invalid::Payload("text is not UTF-8"))
    }
    fn opt(&mut self) -> Result<Option<u64>, Invalid> {
        let some = self.u64()?;
        let v = self.u64()?;
        match some {
            0 => Ok(None),
            1 => Ok(Some(v)),
            _ => Err(Invalid::Payload("bad option tag")),
        }
    }
    fn vec(&mut self) -> Result<Vec<u64>, Invalid> {
        let n = self.len(8)?;
        (0..n).map(|_| self.u64()).collect()
    }
}

impl Checkpoint {
    pub fn encode(&self) -> Vec<u8> {
        let mut w = Writer(Vec::new());
        w.str(&self.provenance.to_yaml());
        w.str(&self.scene_yaml);
        w.str(self.scene_dir.as_deref().unwrap_or(""));
        w.opt(self.checkpoint_every);
        w.u64(self.state.step);
        for v in [&self.state.h, &self.state.n] {
            w.u64(v.len() as u64);
            v.iter().for_each(|&x| w.u64(x));
        }
        w.str(&self.observables);
        w.u64(self.spacetime.len() as u64);
        for row in &self.spacetime {
            w.u64(row.len() as u64);
            row.iter().for_each(|x| w.u64(x.to_bits()));
        }
        w.opt(self.profiles.map(|p| p.len));
        if let Some(p) = self.profiles {
            // Format 3 always records it.
            w.u64(p.xxh3.unwrap_or_default());
        }
        w.u64(self.tracers.is_some() as u64);
        if let Some(t) = &self.tracers {
            w.u64(t.pos.len() as u64);
            t.pos.iter().for_each(|&p| w.u64(p as u64));
            for v in [&t.dist, &t.hist] {
                w.u64(v.len() as u64);
                v.iter().for_each(|&x| w.u64(x));
            }
        }
        let payload = w.0;
        let mut out = Vec::with_capacity(payload.len() + 32);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        out.extend_from_slice(&xxhash_rust::xxh3::xxh3_64(&payload).to_le_bytes());
        out
    }

    pub fn decode(bytes: &[u8]) -> Result<Checkpoint, Invalid> {
        if bytes.len() < 24 || bytes[..15] != MAGIC[..15] {
            return Err(Invalid::Magic);
        }
        let format = bytes[15];
        if !(OLDEST..=FORMAT).contains(&format) {
            return Err(Invalid::Format { found: format });
        }
        let len = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
        let expected = len.saturating_add(32);
        if bytes.len() as u64 != expected {
            return Err(Invalid::Length { expected, found: bytes.len() as u64 });
        }
        let payload = &bytes[24..24 + len as usize];
        let sum = u64::from_le_bytes(bytes[24 + len as usize..].try_into().expect("8 bytes"));
        if xxhash_rust::xxh3::xxh3_64(payload) != sum {
            return Err(Invalid::Checksum);
        }
        let mut r = Reader(payload);
        let provenance: Provenance =
            serde_yaml::from_str(&r.str()?).map_err(|_| Invalid::Payload("its provenance record does not parse"))?;
        let scene_yaml = r.str()?;
        let scene_dir = Some(r.str()?).filter(|d| !d.is_empty());
        let checkpoint_every = r.opt()?;
        let step = r.u64()?;
        let h = r.vec()?;
        let n = r.vec()?;
        if h.len() != n.len() {
            return Err(Invalid::Payload("height and flowing profiles differ in length"));
        }
        let observables = r.str()?;
        let rows = r.len(8)?;
        let mut spacetime = Vec::with_capacity(rows);
        for _ in 0..rows {
            spacetime.push(r.vec()?.into_iter().map(f64::from_bits).collect());
        }
        let profiles = match r.opt()? {
            None => None,
            Some(len) => Some(ProfilesAt { len, xxh3: if format >= 3 { Some(r.u64()?) } else { None } }),
        };
        let tracers = match r.u64()? {
            0 => None,
            1 => {
                let pos = r
                    .vec()?
                    .into_iter()
                    .map(|p| u32::try_from(p).map_err(|_| Invalid::Payload("tracer position")))
                    .collect::<Result<Vec<_>, _>>()?;
                let dist = r.vec()?;
                let hist = r.vec()?;
                if pos.len() != dist.len() || hist.is_empty() || pos.iter().any(|&p| p as usize >= h.len()) {
                    return Err(Invalid::Payload("tracers do not fit the lattice"));
                }
                Some(crate::tracers::Tracers { pos, dist, hist })
            }
            _ => return Err(Invalid::Payload("bad tracer tag")),
        };
        if !r.0.is_empty() {
            return Err(Invalid::Payload("trailing bytes"));
        }
        let state = State { step, h, n };
        Ok(Checkpoint {
            provenance,
            scene_yaml,
            scene_dir,
            checkpoint_every,
            state,
            observables,
            spacetime,
            profiles,
            tracers,
        })
    }

    /// Write atomically into `dir`: temporary file, fsync, rename, fsync of
    /// the folder.
    pub fn save(&self, dir: &Path) -> Result<(), Error> {
        let tmp = dir.join(TEMPORARY);
        let dst = dir.join(FILE);
        let mut f = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        f.write_all(&self.encode()).map_err(io(&tmp))?;
        f.sync_all().map_err(io(&tmp))?;
        drop(f);
        std::fs::rename(&tmp, &dst).map_err(io(&dst))?;
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        Checkpoint {
            provenance: Provenance::capture(2),
            scene_yaml: "name: x\n".into(),
            scene_dir: Some("scenes".into()),
            checkpoint_every: Some(10),
            state: State { step: 7, h: vec![1, 2, 3], n: vec![0, 5, 0] },
            observables: "step,h_max\n0,2\n".into(),
            spacetime: vec![vec![1.5, 2.0], vec![0.25, 3.0]],
            profiles: Some(ProfilesAt { len: 40, xxh3: Some(0x1234) }),
            tracers: Some(crate::tracers::Tracers { pos: vec![0, 2], dist: vec![1, 4], hist: vec![0, 3, 1] }),
        }
    }

    /// A format-2 checkpoint (written before the profile hash) decodes,
    /// with its profile length and no hash; a newer format is refused.
    #[test]
    fn a_format_2_checkpoint_decodes_without_its_profile_hash() {
        let mut c = sample();
        let with = c.encode();
        c.profiles = Some(ProfilesAt { len: 40, xxh3: None });
        let mut payload = with[24..with.len() - 8].to_vec();
        // The hash is the last u64 before the tracer tag and tracers.
        let tracers = 8 + (8 + 2 * 8) + (8 + 2 * 8) + (8 + 3 * 8);
        let at = payload.len() - tracers - 8;
        payload.drain(at..at + 8);
        let mut old = b"RIPPLES-CKPT\0\0\0\x02".to_vec();
        old.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        old.extend_from_slice(&payload);
        old.extend_from_slice(&xxhash_rust::xxh3::xxh3_64(&payload).to_le_bytes());
        assert_eq!(Checkpoint::decode(&old).unwrap(), c);
        let mut newer = with.clone();
        newer[15] = 4;
        assert!(matches!(Checkpoint::decode(&newer), Err(Invalid::Format { found: 4 })));
    }

    #[test]
    fn a_checkpoint_round_trips() {
        let c = sample();
        assert_eq!(Checkpoint::decode(&c.encode()).unwrap(), c);
    }

    #[test]
    fn corrupted_truncated_and_foreign_checkpoints_are_refused() {
        let bytes = sample().encode();
        let mut flipped = bytes.clone();
        flipped[40] ^= 1;
        assert!(matches!(Checkpoint::decode(&flipped), Err(Invalid::Checksum)));
        assert!(matches!(Checkpoint::decode(&bytes[..bytes.len() - 3]), Err(Invalid::Length { .. })));
        assert!(matches!(Checkpoint::decode(b"hello"), Err(Invalid::Magic)));
    }

    /// A checkpoint of format 1 (before checkpoints recorded their build)
    /// is refused with its format and what to do, not as a foreign file;
    /// one of another build decodes (resume decides what to do with it).
    #[test]
    fn an_old_format_checkpoint_is_refused_and_another_builds_decodes() {
        let mut old = sample().encode();
        old[15] = 1;
        let e = Checkpoint::decode(&old).unwrap_err();
        assert!(matches!(e, Invalid::Format { found: 1 }), "{e:?}");
        let e = e.to_string();
        assert!(e.contains("format 1") && e.contains("reads formats 2 to 3") && e.contains("--force"), "{e}");
        let mut other = sample();
        other.provenance.git_commit = "a".repeat(40);
        other.provenance.ripples_version = "0.0.1".into();
        let back = Checkpoint::decode(&other.encode()).unwrap();
        assert_eq!(back, other);
        assert!(back.provenance.other_build().is_some());
    }
}
