//! Where a result came from: the build (version, commit, compiler, target)
//! and the run (machine, start time, wall time, threads, command line).
//!
//! Provenance is written beside a result (`provenance.yaml` in a folder, a
//! `provenance` object in a JSON file), never into `scene.yaml` or the
//! digest: `ripples run DIR/scene.yaml` stays a clean repeat, and a result's
//! values do not depend on when or where it was made.

use serde::{Deserialize, Serialize};
use std::sync::OnceLock;
use std::time::{Instant, SystemTime};

/// The git commit this binary was built from (`unknown` outside git).
pub const COMMIT: &str = env!("RIPPLES_GIT_COMMIT");
/// `true` when tracked files differed from the commit at build time.
const DIRTY: &str = env!("RIPPLES_GIT_DIRTY");
const RUSTC: &str = env!("RIPPLES_RUSTC");
const TARGET: &str = env!("RIPPLES_TARGET");

/// The name of the provenance file in a result folder.
pub const FILE: &str = "provenance.yaml";

/// Whether the build's tree had uncommitted changes; `None` outside git.
pub fn dirty() -> Option<bool> {
    match DIRTY {
        "true" => Some(true),
        "false" => Some(false),
        _ => None,
    }
}

/// `0.2.0 (commit <hash>)`, with `, with uncommitted changes` for a dirty
/// tree: what `ripples --version` prints.
pub const BUILD_LINE: &str = env!("RIPPLES_BUILD_LINE");

struct Start {
    wall: SystemTime,
    clock: Instant,
}

static START: OnceLock<Start> = OnceLock::new();

/// Mark the start of the process's work; the binary calls this first. Later
/// calls change nothing. Without it the first [`Provenance::capture`] marks it.
pub fn start_clock() {
    START.get_or_init(|| Start { wall: SystemTime::now(), clock: Instant::now() });
}

/// What to do with results (or checkpoints) of another build: a command
/// that would mix them with this build's refuses them unless told to
/// accept them (`--accept-other-build`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OtherBuilds {
    Refuse,
    Accept,
}

impl OtherBuilds {
    pub fn accept(yes: bool) -> OtherBuilds {
        if yes { OtherBuilds::Accept } else { OtherBuilds::Refuse }
    }
}

/// The build and run a result came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    pub ripples_version: String,
    /// Full hash, or `unknown` for a build outside git.
    pub git_commit: String,
    /// Uncommitted changes in the build's tree; `null` when unknown.
    pub git_dirty: Option<bool>,
    pub rustc: String,
    pub target: String,
    /// `model name` of the first processor in `/proc/cpuinfo`.
    pub cpu: String,
    pub host: String,
    /// When the process started its work, UTC, RFC 3339.
    pub started_utc: String,
    /// Seconds from the start to the moment the result was written.
    pub wall_seconds: f64,
    pub threads: usize,
    /// The process's arguments, the program's own name first.
    pub command_line: Vec<String>,
    /// The step this process continued an interrupted run from (`ripples
    /// resume`); absent for a process that started its work from scratch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resumed_at_step: Option<u64>,
    /// The processes that ran a resumed run's earlier steps, the one that
    /// started it first, each as it was at its last checkpoint (so its
    /// `wall_seconds` end there). Empty unless resumed.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub earlier: Vec<Provenance>,
    /// Results of other builds this process merged because it was told to
    /// accept them (`sweep merge --accept-other-build`), one line each: the
    /// task and the build that wrote it. Empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub accepted_other_builds: Vec<String>,
}

impl Provenance {
    /// Provenance of a result written now by this process, which ran its
    /// work on `threads` threads.
    pub fn capture(threads: usize) -> Provenance {
        start_clock();
        let start = START.get().expect("set above");
        Provenance {
            ripples_version: crate::VERSION.to_owned(),
            git_commit: COMMIT.to_owned(),
            git_dirty: dirty(),
            rustc: RUSTC.to_owned(),
            target: TARGET.to_owned(),
            cpu: cpu_model(),
            host: host_name(),
            started_utc: humantime::format_rfc3339_seconds(start.wall).to_string(),
            wall_seconds: (start.clock.elapsed().as_secs_f64() * 1e3).round() / 1e3,
            threads,
            // Lossy: a library caller's arguments need not be UTF-8 (the
            // binary refuses such arguments before it gets here).
            command_line: std::env::args_os().map(|a| a.to_string_lossy().into_owned()).collect(),
            resumed_at_step: None,
            earlier: Vec::new(),
            accepted_other_builds: Vec::new(),
        }
    }

    /// Provenance of this process continuing, from step `at_step`, the run
    /// whose provenance so far (its checkpoint's) is `run`.
    pub fn capture_resumed(threads: usize, at_step: u64, run: &Provenance) -> Provenance {
        Provenance { resumed_at_step: Some(at_step), earlier: run.history(), ..Provenance::capture(threads) }
    }

    /// Every process of the run, the one that started it first, this one
    /// last; none of them with an `earlier` list of its own.
    pub fn history(&self) -> Vec<Provenance> {
        let mut all = self.earlier.clone();
        all.push(Provenance { earlier: Vec::new(), ..self.clone() });
        all
    }

    /// `ripples 0.2.0 (commit 0123456789ab)`, with `, with uncommitted
    /// changes` for a dirty tree: the build, named in messages.
    pub fn build(&self) -> String {
        build_name(&self.ripples_version, &self.git_commit, self.git_dirty)
    }

    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(self).expect("plain fields serialise")
    }

    /// Whether this process's build is this one's (same version and
    /// commit); the processes in `earlier` are not looked at.
    fn is_this_build(&self) -> bool {
        self.ripples_version == crate::VERSION && self.git_commit == COMMIT
    }

    /// Why a result of this provenance is not one of this build's, if it is
    /// not: another version or another commit, naming both builds. A
    /// resumed run is this build's only if every process that ran part of
    /// it was. A dirty build cannot be told from its commit, so two dirty
    /// builds of one commit are taken as one.
    pub fn other_build(&self) -> Option<String> {
        let this = this_build();
        if !self.is_this_build() {
            return Some(format!("written by {}, this is {this}", self.build()));
        }
        let other = self.earlier.iter().find(|p| !p.is_this_build())?;
        Some(format!(
            "partly written by {} (its steps from {}), this is {this}",
            other.build(),
            other.resumed_at_step.unwrap_or(0)
        ))
    }
}

/// The name of this build, as [`Provenance::build`] names a result's.
pub fn this_build() -> String {
    build_name(crate::VERSION, COMMIT, dirty())
}

fn build_name(version: &str, commit: &str, dirty: Option<bool>) -> String {
    let short = commit.get(..12).unwrap_or(commit);
    let changes = if dirty == Some(true) { ", with uncommitted changes" } else { "" };
    format!("ripples {version} (commit {short}{changes})")
}

/// Read a result folder's `provenance.yaml`.
pub fn read(dir: &std::path::Path) -> Result<Provenance, String> {
    let path = dir.join(FILE);
    let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse(&bytes, &path)
}

/// A `provenance.yaml`'s bytes (read from `path`) as its record.
pub fn parse(bytes: &[u8], path: &std::path::Path) -> Result<Provenance, String> {
    let text = std::str::from_utf8(bytes).map_err(|e| format!("{}: not UTF-8: {e}", path.display()))?;
    serde_yaml::from_str(text).map_err(|e| format!("{}: not a provenance record: {e}", path.display()))
}

/// Write `provenance` as `provenance.yaml` into `dir` (a partial folder,
/// so that it appears with the rest of the result).
pub fn write(dir: &std::path::Path, provenance: &Provenance) -> Result<(), super::Error> {
    super::write_file(&dir.join(FILE), provenance.to_yaml().as_bytes())
}

/// `model name` of the first processor in `/proc/cpuinfo`, or `unknown`.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown".into())
}

pub(crate) fn host_name() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname writes at most
    // that many bytes.
    let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) };
    if rc != 0 {
        return "unknown".into();
    }
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    String::from_utf8_lossy(&buf[..end]).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn provenance_round_trips_through_yaml() {
        let p = Provenance::capture(3);
        let back: Provenance = serde_yaml::from_str(&p.to_yaml()).unwrap();
        assert_eq!(back, p);
        assert_eq!(p.threads, 3);
        assert_eq!(p.ripples_version, crate::VERSION);
        assert!(p.started_utc.ends_with('Z') && p.started_utc.len() == 20, "{}", p.started_utc);
    }

    #[test]
    fn a_resumed_run_keeps_every_process_and_is_another_build_if_one_was() {
        let mut first = Provenance::capture(2);
        let second = Provenance::capture_resumed(1, 300, &first);
        let third = Provenance::capture_resumed(4, 700, &second);
        assert_eq!((third.resumed_at_step, third.threads), (Some(700), 4));
        let steps: Vec<Option<u64>> = third.earlier.iter().map(|p| p.resumed_at_step).collect();
        assert_eq!(steps, [None, Some(300)]);
        assert!(third.earlier.iter().all(|p| p.earlier.is_empty()));
        let back: Provenance = serde_yaml::from_str(&third.to_yaml()).unwrap();
        assert_eq!(back, third);
        assert_eq!(third.other_build(), None);
        first.git_commit = "f".repeat(40);
        let mixed = Provenance::capture_resumed(1, 300, &first);
        let why = mixed.other_build().unwrap();
        assert!(why.starts_with("partly written by") && why.contains("steps from 0"), "{why}");
        assert!(why.contains("commit ffffffffffff"), "{why}");
        assert!(why.contains(&this_build()), "{why}");
    }

    #[test]
    fn a_result_of_another_commit_or_version_is_another_build() {
        let mut p = Provenance::capture(1);
        assert_eq!(p.other_build(), None);
        p.git_commit = "0".repeat(40);
        assert!(p.other_build().unwrap().contains("commit 000000000000"), "{:?}", p.other_build());
        let mut q = Provenance::capture(1);
        q.ripples_version = "0.0.1".into();
        assert!(q.other_build().unwrap().contains("ripples 0.0.1"));
    }
}
