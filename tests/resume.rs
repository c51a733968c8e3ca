//! Checkpoint and resume through the binary: runs killed with SIGKILL at
//! several points, or stopped with SIGINT, and resumed, end bitwise
//! identical to an uninterrupted run; bad checkpoints are refused.

use ripples::report::provenance;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_ripples");
const FILES: [&str; 5] = ["scene.yaml", "observables.csv", "final.csv", "profiles.csv", "spacetime.png"];
const PROVENANCE: &str = provenance::FILE;
const MANIFEST: &str = ripples::report::manifest::FILE;

fn args(out: &Path) -> Vec<String> {
    ["run", "ripple-evolution", "--threads", "1", "--set", "steps=40000", "--set", "output.profiles_every=2500"]
        .iter()
        .map(|s| s.to_string())
        .chain(["--checkpoint-every".into(), "333".into(), "--out".into(), out.display().to_string()])
        .collect()
}

fn run(a: &[&str]) -> Output {
    Command::new(BIN).args(a).output().expect("run ripples")
}

fn digest(o: &Output) -> String {
    let s = String::from_utf8_lossy(&o.stdout);
    s.lines().last().and_then(|l| l.strip_prefix("digest: ")).unwrap_or_else(|| panic!("no digest in {s}")).to_owned()
}

/// The resumed folder `a` holds the files of the uninterrupted run `b`,
/// byte for byte, except `provenance.yaml`, which differs by right (times,
/// threads, command line): there, it must be present and record the resume.
fn same_files(a: &Path, b: &Path) {
    for f in FILES {
        assert_eq!(std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap(), "{f} differs");
    }
    let names = |d: &Path| {
        let mut v: Vec<String> =
            std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    };
    assert_eq!(names(a), names(b), "the resumed and the uninterrupted folder hold different files");
    let mut all: Vec<&str> = FILES.iter().copied().chain(["digest.txt", PROVENANCE, MANIFEST]).collect();
    all.sort();
    assert_eq!(names(a), all, "a file is not compared");
    // The manifests differ in the provenance line alone.
    let without_provenance = |d: &Path| {
        let m = std::fs::read_to_string(d.join(MANIFEST)).unwrap();
        m.lines().filter(|l| !l.ends_with(&format!("  {PROVENANCE}"))).map(String::from).collect::<Vec<_>>()
    };
    assert_eq!(without_provenance(a), without_provenance(b));
    let (resumed, whole) = (provenance::read(a).unwrap(), provenance::read(b).unwrap());
    assert_eq!((whole.resumed_at_step, whole.earlier.len()), (None, 0), "{whole:?}");
    let at = resumed.resumed_at_step.expect("the resumed run records the step it resumed at");
    assert!(at > 0 && at < 40000, "resumed at step {at}");
    assert_eq!(resumed.earlier[0].resumed_at_step, None, "the first process started the run: {resumed:?}");
    assert!(resumed.earlier[0].command_line.iter().any(|a| a == "run"), "{resumed:?}");
    assert!(resumed.command_line.iter().any(|a| a == "resume"), "{resumed:?}");
    assert_eq!(resumed.other_build(), None);
}

/// Start `ripples ARGS`, stop it with SIGINT once its first checkpoint is
/// in `partial`, and return its stderr (it must end with exit code 130).
fn stop_at_the_first_checkpoint(args: &[String], partial: &Path) -> String {
    let child = Command::new(BIN).args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let t = Instant::now();
    while !partial.join("checkpoint.bin").exists() && t.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let o = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(130), "{e}");
    e
}

/// The uninterrupted reference run, and how long it took.
fn reference(dir: &Path) -> (String, Duration) {
    let out = dir.join("reference");
    let t = Instant::now();
    let o = Command::new(BIN).args(args(&out)).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (digest(&o), t.elapsed())
}

#[test]
fn runs_killed_at_several_points_resume_to_the_uninterrupted_result() {
    let dir = tempfile::tempdir().unwrap();
    let (want, took) = reference(dir.path());
    let out = dir.path().join("killed");
    let partial = dir.path().join("killed.partial");
    let mut kills = 0;
    // Kill points as fractions of the uninterrupted run time (fixed, so the
    // test is repeatable up to the machine's speed).
    for (i, frac) in [0.2, 0.35, 0.3].into_iter().enumerate() {
        let mut cmd = Command::new(BIN);
        if i == 0 {
            cmd.args(args(&out));
        } else {
            cmd.args(["resume", &out.display().to_string(), "--threads", "2"]);
        }
        let mut child = cmd.stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
        std::thread::sleep(took.mul_f64(frac));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        child.wait().unwrap();
        if kills > 0 && !out.exists() {
            assert!(partial.join("checkpoint.bin").exists(), "a killed run keeps its last checkpoint");
        }
        if !partial.join("checkpoint.bin").exists() {
            break;
        }
    }
    assert!(kills >= 1, "no run was killed mid-way; the scene is too short for this machine");
    if partial.exists() {
        let o = run(&["resume", &out.display().to_string()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(digest(&o), want);
    }
    same_files(&out, &dir.path().join("reference"));
    assert!(!partial.exists(), "the partial folder is gone after completion");
    assert!(!out.join("checkpoint.bin").exists());
}

#[test]
fn sigint_stops_with_a_checkpoint_and_says_how_to_resume() {
    let dir = tempfile::tempdir().unwrap();
    let (want, took) = reference(dir.path());
    let out = dir.path().join("stopped");
    let child = Command::new(BIN).args(args(&out)).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    std::thread::sleep(took.mul_f64(0.3));
    let pid = child.id().to_string();
    Command::new("kill").args(["-INT", &pid]).status().unwrap();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("ripples resume"), "{err}");
    let ck = dir.path().join("stopped.partial/checkpoint.bin");
    let good = std::fs::read(&ck).unwrap();

    // A new run into the same folder is refused while the partial run exists.
    let again = Command::new(BIN).args(args(&out)).output().unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("ripples resume"));

    // Corrupted and truncated checkpoints are refused and left in place.
    let mut bad = good.clone();
    bad[good.len() / 2] ^= 0x40;
    for (bytes, why) in [(bad, "checksum"), (good[..good.len() - 10].to_vec(), "truncated")] {
        std::fs::write(&ck, &bytes).unwrap();
        let o = run(&["resume", &out.display().to_string()]);
        assert_eq!(o.status.code(), Some(2));
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(why) && !e.contains("panicked"), "{e}");
        assert_eq!(std::fs::read(&ck).unwrap(), bytes, "a refused checkpoint is not overwritten");
    }
    std::fs::write(&ck, &good).unwrap();
    let o = run(&["resume", &out.display().to_string()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(digest(&o), want);
    same_files(&out, &dir.path().join("reference"));
}

/// An ensemble has no checkpoints: SIGINT stops it with exit code 130 and
/// leaves neither the folder nor a partial one (which would otherwise be
/// taken for a resumable run).
#[test]
fn sigint_stops_an_ensemble_without_leaving_a_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ensemble");
    let a = ["run", "ripple-evolution", "--out", out.to_str().unwrap(), "--replicas", "400", "--set", "steps=20000"];
    let child = Command::new(BIN).args(a).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("nothing was written"), "{err}");
    assert!(!out.exists() && !dir.path().join("ensemble.partial").exists(), "a folder was left behind");
}

/// `resume` finishes a folder only when everything in it belongs to the
/// run its checkpoint continues, and never replaces a folder it was not
/// asked to: a checkpoint whose scene differs from the folder's
/// `scene.yaml` (one copied from another run), a missing `scene.yaml`, a
/// `profiles.csv` cut shorter than at the checkpoint (it would be padded
/// with zero bytes), and a non-empty `DIR` (finishing would replace it) are
/// all refused with exit code 2, leaving the files as they were.
#[test]
fn resume_refuses_a_folder_that_is_not_its_checkpoints_run() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("stopped");
    let partial = dir.path().join("stopped.partial");
    // Long enough never to finish before the SIGINT; a checkpoint every
    // 50 steps is written within the first second.
    let mut a = args(&out);
    a[5] = "steps=100000000".into();
    a[7] = "output.profiles_every=25".into();
    a[9] = "50".into();
    stop_at_the_first_checkpoint(&a, &partial);

    // A resume that is wrongly accepted would run for hours: it is stopped
    // after 20 s and fails the test.
    let refused = |why: &str| {
        let mut child = Command::new(BIN)
            .args(["resume", &out.display().to_string()])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let t = Instant::now();
        while child.try_wait().unwrap().is_none() && t.elapsed() < Duration::from_secs(20) {
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = child.kill();
        let o = child.wait_with_output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "expected a refusal ({why}), got {:?}: {e}", o.status);
        assert!(e.contains(why) && !e.contains("panicked"), "expected {why:?} in {e}");
    };
    let scene = partial.join("scene.yaml");
    let text = std::fs::read(&scene).unwrap();
    std::fs::write(&scene, String::from_utf8_lossy(&text).replace("seed: ", "seed: 9")).unwrap();
    refused("belongs to another run");
    std::fs::remove_file(&scene).unwrap();
    refused("scene.yaml: No such file");
    std::fs::write(&scene, &text).unwrap();

    let profiles = partial.join("profiles.csv");
    let rows = std::fs::read(&profiles).unwrap();
    assert!(rows.len() > 10, "the run wrote no profile row before its checkpoint");
    std::fs::write(&profiles, &rows[..10]).unwrap();
    refused("shorter than");
    assert_eq!(std::fs::read(&profiles).unwrap(), &rows[..10], "a refused resume does not touch profiles.csv");
    std::fs::write(&profiles, &rows).unwrap();

    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "keep me").unwrap();
    refused("move it away");
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "keep me");
    assert!(partial.join("checkpoint.bin").exists());
}

/// A `run --force` into a non-empty folder that is interrupted says to
/// resume with `--force`, and `resume --force` finishes by replacing the
/// folder, as the run would have; without `--force` the resume is refused.
#[test]
fn an_interrupted_run_with_force_resumes_with_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("old");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "an earlier run").unwrap();
    let partial = dir.path().join("old.partial");
    let mut a = args(&out);
    a[9] = "50".into();
    a.push("--force".into());
    let e = stop_at_the_first_checkpoint(&a, &partial);
    assert!(e.contains("ripples resume") && e.contains("--force"), "{e}");

    let o = run(&["resume", &out.display().to_string()]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("notes.txt").exists(), "a refused resume replaced the folder");
    let o = run(&["resume", &out.display().to_string(), "--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("notes.txt").exists() && out.join("final.csv").is_file());
    assert!(!partial.exists());
}

/// An interrupted run of a small scene, made in this process: its folder
/// `DIR.partial` holds the checkpoint of step 200 of 400.
fn interrupted(out: &Path) {
    crate::common::interrupted(out, "ripple-evolution", &["steps=400", "lattice.sites=256"]);
}

/// `resume` refuses a checkpoint written by another build (here: another
/// commit, then another version) with exit code 2, a message naming both
/// builds, and the checkpoint left in place; `--accept-other-build`
/// continues it, and the finished folder's provenance records the other
/// build for the steps it ran (so it counts as another build's result).
#[test]
fn resume_refuses_a_checkpoint_of_another_build_unless_accepted() {
    use ripples::report::checkpoint::{Checkpoint, FILE};
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("other");
    interrupted(&out);
    let ck = dir.path().join("other.partial").join(FILE);
    let mut c = Checkpoint::decode(&std::fs::read(&ck).unwrap()).unwrap();
    assert_eq!(c.provenance.other_build(), None, "the checkpoint is this build's");
    let this = provenance::this_build();
    c.provenance.git_commit = "0123456789abcdef0123456789abcdef01234567".into();
    for (edit, theirs) in [(None, "commit 0123456789ab"), (Some("0.0.1"), "ripples 0.0.1")] {
        if let Some(v) = edit {
            c.provenance.ripples_version = v.into();
        }
        let bytes = c.encode();
        std::fs::write(&ck, &bytes).unwrap();
        let o = run(&["resume", out.to_str().unwrap()]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(theirs) && e.contains(&this) && e.contains("--accept-other-build"), "{e}");
        assert!(!out.exists(), "a refused resume finished the folder");
        assert_eq!(std::fs::read(&ck).unwrap(), bytes, "a refused checkpoint is not overwritten");
    }
    let o = run(&["resume", out.to_str().unwrap(), "--accept-other-build"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("another build") && e.contains("ripples 0.0.1"), "the acceptance is not reported: {e}");
    let p = provenance::read(&out).unwrap();
    assert_eq!(p.resumed_at_step, Some(200));
    assert_eq!(p.earlier.len(), 1);
    assert_eq!(p.earlier[0].git_commit, c.provenance.git_commit);
    let why = p.other_build().expect("a result partly run by another build is another build's");
    assert!(why.contains("ripples 0.0.1"), "{why}");

    // The same run, resumed by this build, ends in the same files.
    let same = dir.path().join("same");
    interrupted(&same);
    let o = run(&["resume", same.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["scene.yaml", "observables.csv", "final.csv", "digest.txt"] {
        assert_eq!(std::fs::read(out.join(f)).unwrap(), std::fs::read(same.join(f)).unwrap(), "{f}");
    }
    assert_eq!(provenance::read(&same).unwrap().other_build(), None);
}

/// A checkpoint of the format before checkpoints recorded their build is
/// refused with exit code 2, saying so and how to go on.
#[test]
fn resume_refuses_a_checkpoint_of_the_old_format() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("old");
    interrupted(&out);
    let ck = dir.path().join("old.partial").join(ripples::report::checkpoint::FILE);
    let mut bytes = std::fs::read(&ck).unwrap();
    bytes[15] = 1;
    std::fs::write(&ck, &bytes).unwrap();
    let o = run(&["resume", out.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("checkpoint format 1") && e.contains("--force") && !e.contains("panicked"), "{e}");
}
