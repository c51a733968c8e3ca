//! Manifests: the SHA-256 of every file a result is made of, so that a
//! result is taken for one only while every file is as it was written.
//!
//! `manifest-sha256.txt` is a BagIt payload manifest in the format
//! `sha256sum` writes: a comment line that says what it covers, then one
//! `<64 lowercase hex digits>  <path>` line per file, sorted by path, with
//! paths relative to the folder (`/` between components). `sha256sum -c
//! manifest-sha256.txt`, run inside the folder, checks it as `ripples check`
//! does (it skips the comment). It is written last, atomically: a folder
//! whose manifest is missing or does not verify is not a result.
//!
//! A manifest covers either every file of its folder ([`Scope::Folder`]: a
//! run folder; a file it does not list is a mismatch) or the files it lists
//! ([`Scope::Listed`]: a sweep folder's own files, beside the task folders
//! that carry manifests of their own and the runners' logs). [`commit`]
//! replaces several files and the manifest together, all or nothing; a file
//! of its own (a verify task's rows) carries its hash in its last line
//! ([`seal`]).

use super::{Error, io, write_atomic, write_file};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The manifest's name in its folder.
pub const FILE: &str = "manifest-sha256.txt";

/// What a manifest covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// Every file of the folder and its subfolders but the manifest.
    Folder,
    /// The files it lists; other files of the folder are not looked at.
    Listed,
}

impl Scope {
    fn header(self) -> &'static str {
        match self {
            Scope::Folder => {
                "# ripples manifest: the SHA-256 of every file in this folder but this one; \
                 check it with `sha256sum -c manifest-sha256.txt` here, or `ripples check`"
            }
            Scope::Listed => {
                "# ripples manifest: the SHA-256 of the files listed; \
                 check it with `sha256sum -c manifest-sha256.txt` here, or `ripples check`"
            }
        }
    }
}

/// A SHA-256 digest.
pub type Hash = [u8; 32];

/// The SHA-256 of `bytes`.
pub fn hash(bytes: &[u8]) -> Hash {
    Sha256::digest(bytes).into()
}

/// The SHA-256 of a file, read in pieces (a profile table may be large).
fn hash_file(path: &Path) -> std::io::Result<Hash> {
    use std::io::Read;
    let mut f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        match f.read(&mut buf)? {
            0 => return Ok(h.finalize().into()),
            n => h.update(&buf[..n]),
        }
    }
}

fn hex(h: &Hash) -> String {
    h.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Option<Hash> {
    // Lowercase only, as written: another spelling is another file.
    if s.len() != 64 || !s.bytes().all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b)) {
        return None;
    }
    let mut h = [0u8; 32];
    for (i, byte) in h.iter_mut().enumerate() {
        *byte = u8::from_str_radix(&s[2 * i..2 * i + 2], 16).ok()?;
    }
    Some(h)
}

/// Why a folder or file is not what its manifest says.
#[derive(Debug, thiserror::Error)]
pub enum Mismatch {
    #[error("{} has no {FILE}: it is not a finished result", dir.display())]
    NoManifest { dir: PathBuf },
    #[error("{}:{line}: not a manifest: {reason}", path.display())]
    Malformed { path: PathBuf, line: usize, reason: String },
    #[error("{} does not match its hash in {}: it changed after it was written", path.display(), manifest.display())]
    Changed { path: PathBuf, manifest: PathBuf },
    #[error("{} is listed in {} but is not there", path.display(), manifest.display())]
    Missing { path: PathBuf, manifest: PathBuf },
    #[error("{} is not in {}: it is no part of the result", path.display(), manifest.display())]
    Unlisted { path: PathBuf, manifest: PathBuf },
    #[error("{} is not covered by {}", path.display(), manifest.display())]
    NotCovered { path: PathBuf, manifest: PathBuf },
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: {reason}", path.display())]
    Seal { path: PathBuf, reason: String },
}

/// The files of a result and their hashes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Manifest {
    pub scope: Scope,
    entries: BTreeMap<String, Hash>,
}

/// The bytes of the files a verification was asked to keep.
#[derive(Debug, Default)]
pub struct Verified {
    kept: BTreeMap<String, Vec<u8>>,
    /// How many files verified.
    pub files: usize,
}

impl Verified {
    /// A kept file's verified bytes (`None` if it was not asked for or is
    /// not listed).
    pub fn take(&mut self, name: &str) -> Option<Vec<u8>> {
        self.kept.remove(name)
    }
}

/// Whether `name` can be a manifest line's path: UTF-8 text without line
/// breaks or backslashes (which `sha256sum` would escape), relative, and
/// without `.` or `..` components.
fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && !name.contains(['\n', '\r', '\\'])
        && name.split('/').all(|c| !c.is_empty() && c != "." && c != "..")
}

impl Manifest {
    pub fn new(scope: Scope) -> Manifest {
        Manifest { scope, entries: BTreeMap::new() }
    }

    /// Every file of `dir` and its subfolders but the manifest and the
    /// top-level names in `except` (a run's checkpoint), hashed as they are
    /// now.
    pub fn of_folder(dir: &Path, except: &[&str]) -> Result<Manifest, Error> {
        let mut m = Manifest::new(Scope::Folder);
        for (name, path, utf8) in walk(dir).map_err(|(p, e)| Error::Io { path: p, source: e })? {
            if name == FILE || except.contains(&name.as_str()) {
                continue;
            }
            if !utf8 {
                return Err(Error::OutputFile {
                    path,
                    reason: "its name is not UTF-8, which a manifest cannot hold".into(),
                });
            }
            let h = hash_file(&path).map_err(io(&path))?;
            m.insert(&name, h).map_err(|reason| Error::OutputFile { path, reason })?;
        }
        Ok(m)
    }

    /// The files `names` of `dir`, hashed as they are now.
    pub fn of_files(dir: &Path, names: &[&str], scope: Scope) -> Result<Manifest, Error> {
        let mut m = Manifest::new(scope);
        for name in names {
            let path = dir.join(name);
            let h = hash_file(&path).map_err(io(&path))?;
            m.insert(name, h).map_err(|reason| Error::OutputFile { path, reason })?;
        }
        Ok(m)
    }

    /// List `name` with `hash`; refused for a name a manifest cannot hold.
    pub fn insert(&mut self, name: &str, hash: Hash) -> Result<(), String> {
        if !valid_name(name) {
            return Err(format!("{name:?} cannot be named in a manifest (a line break, a backslash or a . component)"));
        }
        self.entries.insert(name.to_owned(), hash);
        Ok(())
    }

    pub fn remove(&mut self, name: &str) {
        self.entries.remove(name);
    }

    pub fn contains(&self, name: &str) -> bool {
        self.entries.contains_key(name)
    }

    /// The hash listed for `name`.
    pub fn hash_of(&self, name: &str) -> Option<Hash> {
        self.entries.get(name).copied()
    }

    /// The listed paths, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.keys().map(String::as_str)
    }

    pub fn render(&self) -> String {
        let mut out = String::from(self.scope.header());
        out.push('\n');
        for (name, h) in &self.entries {
            out.push_str(&hex(h));
            out.push_str("  ");
            out.push_str(name);
            out.push('\n');
        }
        out
    }

    /// Read a manifest as [`Manifest::render`] writes it, and nothing else:
    /// any other text (another header, uppercase digits, paths out of order
    /// or twice) is refused, so no change to the file goes unnoticed.
    pub fn parse(text: &str, path: &Path) -> Result<Manifest, Mismatch> {
        let bad =
            |line: usize, reason: &str| Mismatch::Malformed { path: path.to_path_buf(), line, reason: reason.into() };
        if !text.ends_with('\n') {
            return Err(bad(text.lines().count().max(1), "the last line does not end"));
        }
        let mut lines = text.split_terminator('\n');
        let scope = match lines.next() {
            Some(h) if h == Scope::Folder.header() => Scope::Folder,
            Some(h) if h == Scope::Listed.header() => Scope::Listed,
            _ => return Err(bad(1, "the first line is not a ripples manifest's")),
        };
        let mut m = Manifest::new(scope);
        let mut last: Option<&str> = None;
        for (i, line) in lines.enumerate() {
            let n = i + 2;
            let (h, name) = line.split_at_checked(64).ok_or_else(|| bad(n, "expected `<hash>  <path>`"))?;
            let h = unhex(h).ok_or_else(|| bad(n, "the hash is not 64 lowercase hex digits"))?;
            let name = name.strip_prefix("  ").ok_or_else(|| bad(n, "expected two spaces after the hash"))?;
            if !valid_name(name) {
                return Err(bad(n, "the path is not one a ripples manifest holds"));
            }
            if last.is_some_and(|l| l >= name) {
                return Err(bad(n, "paths are out of order or listed twice"));
            }
            last = Some(name);
            m.entries.insert(name.to_owned(), h);
        }
        Ok(m)
    }

    /// The manifest of `dir`.
    pub fn read(dir: &Path) -> Result<Manifest, Mismatch> {
        let path = dir.join(FILE);
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(Mismatch::NoManifest { dir: dir.to_path_buf() });
            }
            Err(source) => return Err(Mismatch::Io { path, source }),
        };
        let text = String::from_utf8(bytes).map_err(|e| Mismatch::Malformed {
            path: path.clone(),
            line: first_line(&e),
            reason: "not UTF-8".into(),
        })?;
        Manifest::parse(&text, &path)
    }

    /// Write the manifest into `dir` (atomically).
    pub fn write(&self, dir: &Path) -> Result<(), Error> {
        write_atomic(&dir.join(FILE), self.render().as_bytes())?;
        sync_folder(dir);
        Ok(())
    }

    /// The verified bytes of the listed file `name`.
    pub fn read_file(&self, dir: &Path, name: &str) -> Result<Vec<u8>, Mismatch> {
        let path = dir.join(name);
        let manifest = dir.join(FILE);
        let Some(want) = self.entries.get(name) else {
            return Err(Mismatch::NotCovered { path, manifest });
        };
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Err(Mismatch::Missing { path, manifest }),
            Err(source) => return Err(Mismatch::Io { path, source }),
        };
        if hash(&bytes) != *want {
            return Err(Mismatch::Changed { path, manifest });
        }
        Ok(bytes)
    }

    /// Check every listed file of `dir` (and, for [`Scope::Folder`], that
    /// no other file is there), keeping the bytes of the files in `keep`:
    /// what the caller reads next is what was verified.
    pub fn verify(&self, dir: &Path, keep: &[&str]) -> Result<Verified, Mismatch> {
        let manifest = dir.join(FILE);
        let mut out = Verified::default();
        for (name, want) in &self.entries {
            let path = dir.join(name);
            let missing = |e: std::io::Error| match e.kind() {
                std::io::ErrorKind::NotFound => Mismatch::Missing { path: path.clone(), manifest: manifest.clone() },
                _ => Mismatch::Io { path: path.clone(), source: e },
            };
            if std::fs::symlink_metadata(&path).is_ok_and(|m| !m.is_file()) {
                return Err(Mismatch::Changed { path, manifest });
            }
            let found = if keep.contains(&name.as_str()) {
                let bytes = std::fs::read(&path).map_err(missing)?;
                let h = hash(&bytes);
                out.kept.insert(name.clone(), bytes);
                h
            } else {
                hash_file(&path).map_err(missing)?
            };
            if found != *want {
                return Err(Mismatch::Changed { path, manifest });
            }
            out.files += 1;
        }
        if self.scope == Scope::Folder {
            let found = walk(dir).map_err(|(path, source)| Mismatch::Io { path, source })?;
            let unlisted =
                |(n, _, utf8): &(String, PathBuf, bool)| !utf8 || (n != FILE && !self.entries.contains_key(n));
            if let Some((_, path, _)) = found.into_iter().find(unlisted) {
                return Err(Mismatch::Unlisted { path, manifest });
            }
        }
        Ok(out)
    }
}

fn first_line(e: &std::string::FromUtf8Error) -> usize {
    crate::scene::first_bad_byte(e).0
}

/// Every entry under `dir` that is not a folder, by its path relative to
/// `dir` (`/`-separated), its full path and whether its name is UTF-8
/// (given lossily if not: a manifest cannot list it), folders walked into.
type Walked = Vec<(String, PathBuf, bool)>;

fn walk(dir: &Path) -> Result<Walked, (PathBuf, std::io::Error)> {
    let mut out = Vec::new();
    let mut stack = vec![(String::new(), dir.to_path_buf(), true)];
    while let Some((prefix, at, utf8)) = stack.pop() {
        for e in std::fs::read_dir(&at).map_err(|e| (at.clone(), e))? {
            let e = e.map_err(|e| (at.clone(), e))?;
            let utf8 = utf8 && e.file_name().to_str().is_some();
            let name = format!("{prefix}{}", e.file_name().to_string_lossy());
            let path = e.path();
            match e.file_type() {
                Ok(t) if t.is_dir() => stack.push((format!("{name}/"), path, utf8)),
                _ => out.push((name, path, utf8)),
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Sync a folder, so that renames into it survive a crash. Best effort:
/// some file systems cannot sync a folder.
pub(crate) fn sync_folder(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// The temporary name [`commit`] writes `name` under.
fn temporary(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.tmp-{}", std::process::id()))
}

/// Write `files` into `dir` and list them in `manifest`, which then
/// replaces the folder's manifest: all or nothing. Every file and the
/// manifest are first written in full as temporaries (a full disk fails
/// here, leaving the folder as it was); then they are renamed into place,
/// the manifest last. A process killed among the renames leaves files that
/// do not match the manifest, which is how a reader tells.
pub fn commit(dir: &Path, mut manifest: Manifest, files: &[(&str, &[u8])]) -> Result<(), Error> {
    for (name, bytes) in files {
        manifest.insert(name, hash(bytes)).map_err(|reason| Error::OutputFile { path: dir.join(name), reason })?;
    }
    let text = manifest.render();
    let all: Vec<(&str, &[u8])> = files.iter().copied().chain([(FILE, text.as_bytes())]).collect();
    let mut staged = Vec::new();
    for (name, bytes) in &all {
        let tmp = temporary(dir, name);
        staged.push(tmp.clone());
        if let Err(e) = write_file(&tmp, bytes) {
            for t in &staged {
                let _ = std::fs::remove_file(t);
            }
            return Err(match e {
                Error::Io { source, .. } => Error::Io { path: dir.join(name), source },
                e => e,
            });
        }
    }
    for (name, _) in &all {
        let to = dir.join(name);
        std::fs::rename(temporary(dir, name), &to).map_err(io(&to))?;
    }
    sync_folder(dir);
    Ok(())
}

/// Remove what killed writers left in `dir`: temporary files
/// (`<name>.tmp-<pid>`, as [`commit`] and [`write_atomic`] name them). Only
/// the holder of the folder's lock may call this: no other writer is alive.
pub fn remove_temporaries(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let mut removed = Vec::new();
    for e in std::fs::read_dir(dir).map_err(io(dir))? {
        let e = e.map_err(io(dir))?;
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let stale = name
            .rsplit_once(".tmp-")
            .is_some_and(|(stem, pid)| !stem.is_empty() && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()));
        if stale && e.file_type().is_ok_and(|t| t.is_file()) {
            std::fs::remove_file(e.path()).map_err(io(&e.path()))?;
            removed.push(e.path());
        }
    }
    Ok(removed)
}

const SEAL: &str = "# sha256 of the lines above: ";

/// `text` with a last line holding the SHA-256 of everything before it:
/// a YAML comment, so the file still reads as it did.
pub fn seal(text: &str) -> String {
    let mut out = text.to_owned();
    if !out.is_empty() && !out.ends_with('\n') {
        out.push('\n');
    }
    let h = hex(&hash(out.as_bytes()));
    out.push_str(SEAL);
    out.push_str(&h);
    out.push('\n');
    out
}

/// Whether `text` ends in a seal's line (which then must verify).
pub fn sealed(text: &str) -> bool {
    text.trim_end_matches('\n').rsplit('\n').next().is_some_and(|l| l.starts_with(SEAL))
}

/// The text a [`seal`]ed file was written with, if its seal verifies.
pub fn unseal<'a>(text: &'a str, path: &Path) -> Result<&'a str, Mismatch> {
    let bad = |reason: &str| Mismatch::Seal { path: path.to_path_buf(), reason: reason.into() };
    let body_end = text.strip_suffix('\n').and_then(|t| t.rfind('\n').map(|i| i + 1)).unwrap_or(0);
    let (body, last) = text.split_at(body_end);
    let h = last
        .strip_prefix(SEAL)
        .and_then(|l| l.strip_suffix('\n'))
        .ok_or_else(|| bad("its last line is not its hash (written by an older ripples, or cut short)"))?;
    if unhex(h) != Some(hash(body.as_bytes())) {
        return Err(bad("it does not match the hash in its last line: it changed after it was written"));
    }
    Ok(body)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a.csv"), "x,y\n1,2\n").unwrap();
        std::fs::create_dir(dir.path().join("sub")).unwrap();
        std::fs::write(dir.path().join("sub/b.txt"), "b").unwrap();
        dir
    }

    /// What `sha256sum a.csv sub/b.txt` prints, after the header.
    #[test]
    fn a_manifest_lists_every_file_as_sha256sum_writes_it() {
        let dir = folder();
        let m = Manifest::of_folder(dir.path(), &[]).unwrap();
        let text = m.render();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3, "{text}");
        assert!(lines[0].starts_with("# ripples manifest"), "{text}");
        assert_eq!(lines[1], format!("{}  a.csv", hex(&hash(b"x,y\n1,2\n"))));
        assert_eq!(lines[2], "3e23e8160039594a33894f6564e1b1348bbd7a0088d42c4acb73eeaed59c009d  sub/b.txt");
        assert_eq!(Manifest::parse(&text, Path::new("m")).unwrap(), m);
        m.write(dir.path()).unwrap();
        let mut v = Manifest::read(dir.path()).unwrap().verify(dir.path(), &["a.csv"]).unwrap();
        assert_eq!((v.files, v.take("a.csv").unwrap()), (2, b"x,y\n1,2\n".to_vec()));
    }

    #[test]
    fn a_changed_missing_or_unlisted_file_is_named() {
        let dir = folder();
        let d = dir.path();
        Manifest::of_folder(d, &[]).unwrap().write(d).unwrap();
        let verify = || Manifest::read(d).and_then(|m| m.verify(d, &[]).map(drop));
        std::fs::write(d.join("sub/b.txt"), "c").unwrap();
        assert!(matches!(verify(), Err(Mismatch::Changed { path, .. }) if path == d.join("sub/b.txt")));
        std::fs::remove_file(d.join("sub/b.txt")).unwrap();
        assert!(matches!(verify(), Err(Mismatch::Missing { path, .. }) if path == d.join("sub/b.txt")));
        std::fs::write(d.join("sub/b.txt"), "b").unwrap();
        verify().unwrap();
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        assert!(matches!(verify(), Err(Mismatch::Unlisted { path, .. }) if path == d.join("notes.txt")));
        let mut listed = Manifest::read(d).unwrap();
        listed.scope = Scope::Listed;
        listed.verify(d, &[]).unwrap();
    }

    /// Every single-bit change of a manifest is refused, or (a flip of the
    /// hash of a file) names that file.
    #[test]
    fn every_bit_flip_of_a_manifest_is_refused() {
        let dir = folder();
        let d = dir.path();
        let m = Manifest::of_folder(d, &[]).unwrap();
        let text = m.render().into_bytes();
        for bit in 0..text.len() * 8 {
            let mut t = text.clone();
            t[bit / 8] ^= 1 << (bit % 8);
            let r = String::from_utf8(t)
                .map_err(|_| ())
                .and_then(|s| Manifest::parse(&s, Path::new("m")).map_err(|_| ()))
                .and_then(|m| m.verify(d, &[]).map_err(|_| ()));
            assert!(r.is_err(), "bit {bit} was accepted");
        }
    }

    #[test]
    fn a_commit_replaces_its_files_and_the_manifest_together() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::write(d.join("plan.yaml"), "p").unwrap();
        let mut m = Manifest::new(Scope::Listed);
        m.insert("plan.yaml", hash(b"p")).unwrap();
        commit(d, m.clone(), &[("merged.csv", b"1"), ("summary.csv", b"2")]).unwrap();
        let v = Manifest::read(d).unwrap();
        assert_eq!(v.names().collect::<Vec<_>>(), ["merged.csv", "plan.yaml", "summary.csv"]);
        v.verify(d, &[]).unwrap();
        // A commit that cannot write (a folder in a temporary's place, as a
        // full disk would fail it) leaves the folder as it was.
        std::fs::create_dir(temporary(d, "summary.csv")).unwrap();
        std::fs::write(temporary(d, "summary.csv").join("x"), "").unwrap();
        let e = commit(d, m, &[("merged.csv", b"3"), ("summary.csv", b"4")]).unwrap_err();
        assert!(matches!(&e, Error::Io { path, .. } if *path == d.join("summary.csv")), "{e:?}");
        assert_eq!(std::fs::read(d.join("merged.csv")).unwrap(), b"1");
        assert!(!temporary(d, "merged.csv").exists());
        Manifest::read(d).unwrap().verify(d, &[]).unwrap();
        std::fs::remove_dir_all(temporary(d, "summary.csv")).unwrap();
        std::fs::write(d.join("merged.tmp-12345"), "left by a killed merge").unwrap();
        std::fs::write(d.join("merged.csv.tmp-7"), "").unwrap();
        assert_eq!(remove_temporaries(d).unwrap().len(), 2);
        let left: Vec<_> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left.len(), 4, "{left:?}");
    }

    #[test]
    fn a_sealed_text_reads_back_and_every_bit_flip_is_refused() {
        let text = seal("rows:\n- law: x\n");
        assert_eq!(unseal(&text, Path::new("r")).unwrap(), "rows:\n- law: x\n");
        let bytes = text.as_bytes();
        for bit in 0..bytes.len() * 8 {
            let mut t = bytes.to_vec();
            t[bit / 8] ^= 1 << (bit % 8);
            if let Ok(s) = String::from_utf8(t) {
                assert!(unseal(&s, Path::new("r")).is_err(), "bit {bit} was accepted");
            }
        }
        assert!(unseal("rows: []\n", Path::new("r")).is_err());
    }
}
