//! Nothing wrong is taken for a result: every file a result rests on is
//! checked against its manifest (bit flips of a plan, of a task's files
//! and of a run folder's scene are all refused), a folder has one writer
//! (a second run, resume or sweep runner is refused naming the first),
//! multi-file outputs appear together or not at all (a merge that runs out
//! of space, or is killed, leaves the last merge whole or is told apart),
//! a checkpoint covers the rows of `profiles.csv` it continues, and paths
//! that cannot be kept exactly are refused. No case ends in a panic.
//!
//! The exhaustive flips go through the library (thousands of cases in
//! milliseconds); a few go through the binary. The full-disk test mounts a
//! small tmpfs (root can); where that is impossible it is skipped with the
//! reason, unless `runners_required()` (`.ci/run`), where it fails.

use crate::common::{self, process::*};
use ripples::report::manifest;
use ripples::report::provenance::OtherBuilds;
use ripples::sweep::{self, Shard, Slurm};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// One task of a tiny scene (32 sites, 20 steps): its files are small
/// enough to flip every bit of.
const TINY: &str = "name: tiny
scene: sigma-evolution
set: { steps: 20, lattice.sites: 32 }
axes:
  model.shift: [2]
seeds: { from: 5, count: 1 }
keep: { quantities: [h_max], every: 10, from_step: 10 }
";

/// A refusal: exit code 2, no panic.
fn refused(o: &Output) -> String {
    let e = err(o);
    assert_eq!(o.status.code(), Some(2), "expected a refusal (exit 2), got {:?}: {e}", o.status.code());
    assert!(!e.contains("panicked"), "{e}");
    e
}

/// A sweep planned (and, with `run`, run) in-process into `root/name`.
fn planned(root: &Path, text: &str, name: &str, run: bool) -> (sweep::Plan, PathBuf) {
    let file = root.join(format!("{name}.yaml"));
    std::fs::write(&file, text).unwrap();
    let plan = sweep::load(&file).unwrap_or_else(|e| panic!("{e}"));
    let slurm = Slurm { per_element: 10, max_running: 64 };
    let dir = sweep::write(&plan, &root.join(name), BIN, slurm, false).unwrap_or_else(|e| panic!("{e}"));
    if run {
        let r = sweep::run_local(&plan, &dir, 2, Shard { k: 1, m: 1 }, OtherBuilds::Refuse, &|_, _, _| {});
        assert!(r.failed.is_empty() && r.busy.is_empty(), "{r:?}");
    }
    (plan, dir)
}

/// Every single-bit flip of `file`, each handed to `judge` (which returns
/// whether the damaged file was refused) and undone; the number of flips.
fn flip_every_bit(file: &Path, mut judge: impl FnMut() -> bool) -> usize {
    use std::io::{Seek, Write};
    let good = std::fs::read(file).unwrap();
    let mut accepted = Vec::new();
    // Rewritten in place, not truncated (a truncating rewrite makes some
    // file systems flush at every close).
    let mut f = std::fs::OpenOptions::new().write(true).open(file).unwrap();
    let mut put = |bytes: &[u8]| {
        f.rewind().unwrap();
        f.write_all(bytes).unwrap();
    };
    for bit in 0..good.len() * 8 {
        let mut bad = good.clone();
        bad[bit / 8] ^= 1 << (bit % 8);
        put(&bad);
        if !judge() {
            accepted.push(bit);
        }
    }
    put(&good);
    assert!(accepted.is_empty(), "{}: {} flips accepted, bits {accepted:?}", file.display(), accepted.len());
    eprintln!("  {}: {} single-bit flips refused", file.display(), good.len() * 8);
    good.len() * 8
}

/// Every single-bit flip of a plan's files (and of the folder's manifest)
/// is refused by every command that reads the plan.
#[test]
fn every_bit_flip_of_a_plan_is_refused() {
    let root = tempfile::tempdir().unwrap();
    let (_, dir) = planned(root.path(), TINY, "p", false);
    let mut n = 0;
    for name in sweep::PLAN_FILES.iter().copied().chain([manifest::FILE]) {
        n += flip_every_bit(&dir.join(name), || sweep::open(&dir).is_err());
    }
    eprintln!("plan: {n} single-bit flips, all refused");
    assert!(sweep::open(&dir).is_ok(), "the plan restored opens again");
    // Through the binary, a few: a seed label, an axis value, from_step.
    let text = std::fs::read_to_string(dir.join(sweep::PLAN_FILE)).unwrap();
    for (from, to) in [("seed: 5", "seed: 7"), ("- '2'", "- '3'"), ("from_step: 10", "from_step: 00")] {
        assert!(text.contains(from), "{from}: {text}");
        std::fs::write(dir.join(sweep::PLAN_FILE), text.replacen(from, to, 1)).unwrap();
        for cmd in ["run", "status", "merge"] {
            let e = refused(&ripples(&["sweep", cmd, dir.to_str().unwrap()]));
            assert!(e.contains("plan.yaml does not match its hash in"), "{cmd}: {e}");
        }
    }
    std::fs::write(dir.join(sweep::PLAN_FILE), &text).unwrap();
    // A label that disagrees with its task's overrides is refused even with
    // the manifest written anew over it.
    std::fs::write(dir.join(sweep::PLAN_FILE), text.replacen("seed: 5", "seed: 7", 1)).unwrap();
    common::reseal(&dir);
    let e = refused(&ripples(&["sweep", "merge", dir.to_str().unwrap()]));
    assert!(e.contains("not a sweep plan") && e.contains("seed 7 is not its last override"), "{e}");
}

/// Every single-bit flip of a task's files (its manifest too) is refused
/// by merge, or leaves the merged table byte for byte as it was.
#[test]
fn every_bit_flip_of_a_task_result_is_refused() {
    let root = tempfile::tempdir().unwrap();
    let (plan, dir) = planned(root.path(), TINY, "t", true);
    let clean = sweep::merge(&plan, &dir, OtherBuilds::Refuse);
    assert!(clean.bad.is_empty() && clean.missing.is_empty(), "{clean:?}");
    let result = dir.join("runs/t000000");
    let mut names: Vec<String> =
        std::fs::read_dir(&result).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    names.sort();
    assert_eq!(names.len(), 6, "{names:?}");
    let (mut n, mut harmless) = (0, 0);
    for name in &names {
        n += flip_every_bit(&result.join(name), || {
            let m = sweep::merge(&plan, &dir, OtherBuilds::Refuse);
            let same = m.bad.is_empty() && m.other_builds.is_empty() && m.tasks_csv == clean.tasks_csv;
            harmless += same as usize;
            !m.bad.is_empty() || !m.other_builds.is_empty() || same
        });
    }
    eprintln!("a task's {} files: {n} single-bit flips, {} refused, {harmless} harmless", names.len(), n - harmless);
    assert_eq!(harmless, 0, "every flip is refused outright");
    let e = {
        let f = result.join("final.csv");
        let good = std::fs::read(&f).unwrap();
        let mut bad = good.clone();
        bad[20] ^= 4;
        std::fs::write(&f, &bad).unwrap();
        let o = ripples(&["sweep", "merge", dir.to_str().unwrap()]);
        std::fs::write(&f, &good).unwrap();
        err(&o)
    };
    assert!(e.contains("t000000: ") && e.contains("final.csv does not match its hash in"), "{e}");
}

/// Every single-bit flip of a run folder's `scene.yaml` makes it no
/// longer the scene of its run: `run DIR/scene.yaml` refuses it (exit 2,
/// naming the file), and runs it as a new scene only with `--force`,
/// saying so; the scene as written repeats the run.
#[test]
fn every_bit_flip_of_a_run_folders_scene_is_refused() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("r");
    let set = ["--set", "steps=20", "--set", "lattice.sites=32"];
    let first = ok(&ripples(&[&["run", "shallow-bed", "--out", out.to_str().unwrap()][..], &set].concat()));
    let scene = out.join("scene.yaml");
    let good = std::fs::read(&scene).unwrap();
    assert_eq!(ripples::report::scene_of_result(&scene, &good).ok(), Some(true));
    let mut n = 0;
    for bit in 0..good.len() * 8 {
        let mut bad = good.clone();
        bad[bit / 8] ^= 1 << (bit % 8);
        assert!(ripples::report::scene_of_result(&scene, &bad).is_err(), "bit {bit} was accepted");
        n += 1;
    }
    eprintln!("scene.yaml: {n} single-bit flips, all refused");
    let again = ok(&ripples(&["run", scene.to_str().unwrap(), "--out", root.path().join("a").to_str().unwrap()]));
    assert_eq!(first.lines().last(), again.lines().last(), "the scene as written repeats the run");
    let text = String::from_utf8(good).unwrap();
    std::fs::write(&scene, text.replacen("steps: 20", "steps: 21", 1)).unwrap();
    let b = root.path().join("b");
    let e = refused(&ripples(&["run", scene.to_str().unwrap(), "--out", b.to_str().unwrap()]));
    assert!(e.contains("scene.yaml does not match its hash in") && e.contains("--force"), "{e}");
    assert!(!b.exists(), "a refused run made its folder");
    let o = ripples(&["run", scene.to_str().unwrap(), "--out", b.to_str().unwrap(), "--force"]);
    ok(&o);
    assert!(err(&o).contains("running it as a new scene, not as a repeat"), "{}", err(&o));
    let e = refused(&ripples(&["check", scene.to_str().unwrap()]));
    assert!(e.contains("copy it out of the folder") && !e.contains("--force"), "{e}");
}

/// Start `ripples ARGS` and wait until the lock file `lock` names it.
fn live(args: &[&str], lock: &Path) -> Child {
    let child = Command::new(BIN).args(args).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let me = format!("pid: {}\n", child.id());
    let t = Instant::now();
    while !std::fs::read_to_string(lock).is_ok_and(|s| s.contains(&me)) {
        assert!(t.elapsed() < Duration::from_secs(20), "{} never held {}", child.id(), lock.display());
        std::thread::sleep(Duration::from_millis(5));
    }
    child
}

fn kill(mut c: Child) {
    c.kill().unwrap();
    c.wait().unwrap();
}

/// The holder as a refusal names it.
fn holder(c: &Child) -> String {
    format!("pid {} on {}", c.id(), ripples::report::provenance::Provenance::capture(1).host)
}

/// A second writer of a run folder — `run --force`, `run`, `resume` — is
/// refused at once naming the first, and never told that the live run's
/// partial folder is a leftover; once the first is killed, its lock file is
/// taken over and the folder is written.
#[test]
fn a_second_writer_of_a_run_folder_is_refused_naming_the_first() {
    let root = tempfile::tempdir().unwrap();
    let r = root.path().join("r");
    let d = r.to_str().unwrap();
    let long = ["run", "ripple-evolution", "--out", d, "--set", "steps=100000000", "--set", "lattice.sites=64"];
    let first = live(&long, &root.path().join("r.lock"));
    let quick = ["run", "ripple-evolution", "--out", d, "--set", "steps=20", "--set", "lattice.sites=64"];
    for extra in [&["--force", "--set", "seed=43"][..], &[], &["--skip-if-done", "--force"]] {
        let e = refused(&ripples(&[&quick[..], extra].concat()));
        assert!(e.contains(&holder(&first)) && e.contains("in use by another ripples process"), "{e}");
        assert!(!e.contains("interrupted") && !e.contains("start the run again"), "{e}");
    }
    let e = refused(&ripples(&["resume", d]));
    assert!(e.contains(&holder(&first)), "{e}");
    assert!(!r.exists(), "the second writer wrote the folder");
    kill(first);
    // Its lock file is left, holding nothing.
    assert!(root.path().join("r.lock").exists());
    let e = refused(&ripples(&quick));
    assert!(e.contains("left from an interrupted run"), "{e}");
    let o = ripples(&[&quick[..], &["--force"]].concat());
    ok(&o);
    assert!(err(&o).is_empty(), "{}", err(&o));
    let left: Vec<_> = std::fs::read_dir(root.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["r"], "the lock file goes with its holder");
    ok(&ripples(&["check", d]));
}

/// Two `sweep run`s of one shard: the second is refused naming the first;
/// shards run side by side, each task claimed by one process; a task's
/// command from commands.txt (as a Slurm array or GNU parallel runs it) is
/// refused while a runner holds the task, and keeps a result a runner
/// finished instead of running it again.
#[test]
fn two_sweep_runners_never_run_one_task_twice() {
    let root = tempfile::tempdir().unwrap();
    let text = TINY.replace("steps: 20", "steps: 100000000").replace("count: 1", "count: 2");
    let (_, dir) = planned(root.path(), &text, "s", false);
    let d = dir.to_str().unwrap();
    let locks = dir.join("locks");
    let one = live(&["sweep", "run", d, "--jobs", "1", "--shard", "1/2"], &locks.join("run-1-of-2.lock"));
    let two = live(&["sweep", "run", d, "--jobs", "1", "--shard", "2/2"], &locks.join("run-2-of-2.lock"));
    for (t, runner) in [("t000000", &one), ("t000001", &two)] {
        let lock = dir.join(format!("runs/{t}.lock"));
        let t0 = Instant::now();
        while !std::fs::read_to_string(&lock).is_ok_and(|s| s.contains(&format!("pid: {}\n", runner.id()))) {
            assert!(t0.elapsed() < Duration::from_secs(20), "{t} was not claimed by its shard");
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    let e = refused(&ripples(&["sweep", "run", d, "--shard", "1/2"]));
    assert!(e.contains(&holder(&one)), "{e}");
    // A runner of every task leaves both to the processes running them.
    let o = ripples(&["sweep", "run", d]);
    let out = ok(&o);
    assert!(out.contains("ran 0, skipped 0 (already done), left 2 to the processes running them"), "{out}");
    assert!(err(&o).contains(&holder(&two)), "{}", err(&o));
    let status = String::from_utf8_lossy(&ripples(&["sweep", "status", d]).stdout).into_owned();
    assert!(status.contains(&format!("running  t000000: {}", holder(&one))), "{status}");
    let command = std::fs::read_to_string(dir.join("commands.txt")).unwrap().lines().next().unwrap().to_owned();
    let o = Command::new("bash").args(["-c", &command]).output().unwrap();
    assert!(refused(&o).contains(&holder(&one)), "{}", err(&o));
    // Neither plan nor merge while they run.
    let e = refused(&ripples(&["sweep", "plan", root.path().join("s.yaml").to_str().unwrap(), "--out", d]));
    assert!(e.contains("is being run"), "{e}");
    kill(one);
    kill(two);
    assert_eq!(std::fs::read_dir(dir.join("runs")).unwrap().flatten().filter(|e| e.path().is_dir()).count(), 2);

    // A finished task: its command keeps the result (byte for byte).
    let (_, small) = planned(root.path(), TINY, "f", true);
    let result = small.join("runs/t000000");
    let before = std::fs::read(result.join("provenance.yaml")).unwrap();
    let command = std::fs::read_to_string(small.join("commands.txt")).unwrap().lines().next().unwrap().to_owned();
    let o = Command::new("bash").args(["-c", &command]).output().unwrap();
    assert!(ok(&o).contains("holds this run's result already"), "{}", ok(&o));
    assert_eq!(std::fs::read(result.join("provenance.yaml")).unwrap(), before, "the task ran again");
}

/// A suite plan's task (a verify law, a conformance batch) finished by one
/// runner is kept by another that runs its command line (a Slurm array
/// after a local runner): nothing runs twice, the result is untouched.
#[test]
fn a_finished_suite_task_is_not_run_again_by_its_command() {
    let root = tempfile::tempdir().unwrap();
    let kit = root.path().join("kit");
    ok(&ripples(&["conform", "kit", "--out", kit.to_str().unwrap()]));
    let program = format!("{BIN} conform run {{case}} {{seed}} {{out}}");
    let conform = root.path().join("c");
    let (k, c) = (kit.to_str().unwrap(), conform.to_str().unwrap());
    ok(&ripples(&["conform", "check", k, "--exec", &program, "--cases", "exact-hop", "--plan-only", c]));
    let verify = root.path().join("v");
    ok(&ripples(&["verify", "--law", "deposition", "--plan-only", verify.to_str().unwrap()]));
    for (dir, result) in
        [(&conform, conform.join("runs/t000000/provenance.yaml")), (&verify, verify.join("runs/t000000.yaml"))]
    {
        ok(&ripples(&["sweep", "run", dir.to_str().unwrap()]));
        let before = std::fs::read(&result).unwrap();
        let command = std::fs::read_to_string(dir.join("commands.txt")).unwrap().lines().next().unwrap().to_owned();
        let o = Command::new("bash").args(["-c", &command]).output().unwrap();
        assert!(o.status.success() && err(&o).contains("holds this task's result already"), "{}", err(&o));
        assert_eq!(std::fs::read(&result).unwrap(), before, "{}: the task ran again", dir.display());
        ok(&ripples(&["sweep", "merge", dir.to_str().unwrap()]));
    }
}

/// A checkpoint holds the hash of `profiles.csv` as far as it was written:
/// a byte changed before that point is refused (and `check DIR.partial`
/// says so), one after it is cut off and harmless: the resumed run ends
/// byte for byte as the uninterrupted one.
#[test]
fn resume_refuses_changed_rows_of_profiles_before_the_checkpoint() {
    let root = tempfile::tempdir().unwrap();
    let sets = ["--set", "steps=400", "--set", "lattice.sites=64", "--set", "output.profiles_every=20"];
    let whole = root.path().join("whole");
    ok(&ripples(&[&["run", "ripple-evolution", "--out", whole.to_str().unwrap()][..], &sets].concat()));
    let out = root.path().join("cut");
    let owned: Vec<&str> = sets.iter().skip(1).step_by(2).copied().collect();
    common::interrupted(&out, "ripple-evolution", &owned);
    let partial = root.path().join("cut.partial");
    let profiles = partial.join("profiles.csv");
    let good = std::fs::read(&profiles).unwrap();
    ok(&ripples(&["check", partial.to_str().unwrap()]));
    let mut bad = good.clone();
    bad[good.len() / 2] ^= 1;
    std::fs::write(&profiles, &bad).unwrap();
    for cmd in ["resume", "check"] {
        let target = if cmd == "resume" { &out } else { &partial };
        let e = refused(&ripples(&[cmd, target.to_str().unwrap()]));
        assert!(e.contains("profiles.csv") && e.contains("rows written before the checkpoint changed"), "{e}");
    }
    assert_eq!(std::fs::read(&profiles).unwrap(), bad, "a refused resume changed profiles.csv");
    // Rows past the checkpoint (a run killed after it) are cut off.
    let mut longer = good.clone();
    longer.extend_from_slice(b"400,0,9,9\n");
    std::fs::write(&profiles, &longer).unwrap();
    ok(&ripples(&["resume", out.to_str().unwrap()]));
    for f in ["profiles.csv", "final.csv", "observables.csv", "digest.txt", "scene.yaml"] {
        assert_eq!(std::fs::read(out.join(f)).unwrap(), std::fs::read(whole.join(f)).unwrap(), "{f}");
    }
    ok(&ripples(&["check", out.to_str().unwrap()]));
}

/// A checkpoint of format 2 (before the profile hash) is still read: a
/// run without profiles resumes; one with profiles is refused, saying why.
#[test]
fn a_format_2_checkpoint_resumes_unless_it_has_profiles() {
    use ripples::report::checkpoint::FILE;
    let root = tempfile::tempdir().unwrap();
    for (profiles, resumes) in [(false, true), (true, false)] {
        let out = root.path().join(format!("p{profiles}"));
        let mut sets = vec!["steps=400", "lattice.sites=64"];
        if profiles {
            sets.push("output.profiles_every=20");
        }
        // sigma-evolution records no profiles unless told to.
        assert_eq!(common::bundled("sigma-evolution", &sets).output.profiles_every.is_some(), profiles);
        common::interrupted(&out, "sigma-evolution", &sets);
        let ck = root.path().join(format!("p{profiles}.partial")).join(FILE);
        let three = std::fs::read(&ck).unwrap();
        // Format 2: the same payload without the hash after the profile
        // length (the last field but the tracer tag).
        let mut payload = three[24..three.len() - 8].to_vec();
        if profiles {
            let at = payload.len() - 16;
            payload.drain(at..at + 8);
        }
        let mut two = b"RIPPLES-CKPT\0\0\0\x02".to_vec();
        two.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        two.extend_from_slice(&payload);
        two.extend_from_slice(&xxhash_rust::xxh3::xxh3_64(&payload).to_le_bytes());
        std::fs::write(&ck, &two).unwrap();
        let o = ripples(&["resume", out.to_str().unwrap()]);
        if resumes {
            ok(&o);
        } else {
            let e = refused(&o);
            assert!(e.contains("checkpoint format 2") && e.contains("profiles.csv"), "{e}");
        }
    }
}

/// A small tmpfs at a folder, unmounted on drop.
struct Tmpfs(PathBuf);

impl Tmpfs {
    /// Mounted, or why it cannot be (not root, no mount in a container).
    fn mount(at: &Path, size: &str) -> Result<Tmpfs, String> {
        std::fs::create_dir_all(at).unwrap();
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(at)
            .output()
            .map_err(|e| format!("mount: {e}"))?;
        if !o.status.success() {
            return Err(format!("mount -t tmpfs: {}", String::from_utf8_lossy(&o.stderr).trim()));
        }
        Ok(Tmpfs(at.to_path_buf()))
    }

    /// Fill the file system but `pages` pages of 4 KiB.
    fn fill_but(&self, pages: u64) {
        use std::io::Write;
        let filler = self.0.join("filler");
        let mut f = std::fs::File::create(&filler).unwrap();
        let block = vec![0u8; 4096];
        while f.write_all(&block).is_ok() {}
        let _ = f.flush();
        let len = f.metadata().unwrap().len();
        f.set_len(len.saturating_sub(4096 * pages) / 4096 * 4096).unwrap();
    }

    fn free(&self) {
        let _ = std::fs::remove_file(self.0.join("filler"));
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

/// The files a merge writes and their manifest, by name.
fn merged_set(dir: &Path) -> Vec<(String, Vec<u8>)> {
    ["merged.csv", "summary.csv", "provenance.yaml", manifest::FILE]
        .iter()
        .map(|n| (n.to_string(), std::fs::read(dir.join(n)).unwrap_or_default()))
        .collect()
}

/// No temporary file of a writer is left in `dir`.
fn no_temporaries(dir: &Path) {
    let left: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(left.is_empty(), "temporaries left: {left:?}");
}

/// A merge on a disk with 0 to 7 free pages either writes its new tables
/// with their manifest, or fails with the cause ("No space left on
/// device") and leaves the last merge as it was, whole: never a new
/// `merged.csv` beside an old `summary.csv`. A task that cannot write its
/// folder fails with the cause in its log and in `sweep status`.
#[test]
fn a_merge_that_runs_out_of_space_leaves_the_last_merge_whole() {
    let root = tempfile::tempdir().unwrap();
    let fs = match Tmpfs::mount(&root.path().join("disk"), "1m") {
        Ok(fs) => fs,
        Err(why) => {
            assert!(!runners_required(), "a tmpfs is required with RIPPLES_REQUIRE_RUNNERS=1 or CI=true: {why}");
            eprintln!("SKIPPED the full-disk merge: {why}");
            return;
        }
    };
    let text = TINY.replace("count: 1", "count: 12");
    let (plan, dir) = planned(&fs.0, &text, "s", true);
    let d = dir.to_str().unwrap();
    // The last merge: of 11 tasks; the next would be of all 12.
    let kept = dir.join("t11");
    std::fs::rename(dir.join("runs/t000011"), &kept).unwrap();
    ok(&ripples(&["sweep", "merge", d, "--partial"]));
    let last = merged_set(&dir);
    std::fs::rename(&kept, dir.join("runs/t000011")).unwrap();
    let (mut failed, mut merged) = (0, 0);
    for pages in 0..8 {
        fs.fill_but(pages);
        let o = ripples(&["sweep", "merge", d]);
        fs.free();
        assert_ne!(o.status.code(), Some(101), "{}", err(&o));
        if o.status.success() {
            merged += 1;
            let full = sweep::merge(&plan, &dir, OtherBuilds::Refuse);
            assert_eq!(std::fs::read(dir.join("merged.csv")).unwrap(), full.tasks_csv.as_bytes());
            break;
        }
        failed += 1;
        assert!(err(&o).contains("No space left on device"), "{pages} pages: {}", err(&o));
        assert_eq!(merged_set(&dir), last, "{pages} pages: the last merge changed");
        ok(&ripples(&["check", d]));
        no_temporaries(&dir);
    }
    eprintln!("full disk: {failed} merges failed and left the last merge whole, {merged} merged");
    assert!(failed >= 2 && merged == 1, "{failed} failed, {merged} merged");
    ok(&ripples(&["check", d]));

    // A task on a full disk: the cause is in its log and in the status
    // (with room for the locks and the log, none for the task's files).
    std::fs::remove_dir_all(dir.join("runs/t000003")).unwrap();
    let log = dir.join("logs/t000003.log");
    let mut failed_task = false;
    for pages in 0..8 {
        fs.fill_but(pages);
        let o = ripples(&["sweep", "run", d]);
        fs.free();
        assert!(matches!(o.status.code(), Some(0..=2)), "{}", err(&o));
        assert!(err(&o).contains("No space left on device") || o.status.success(), "{}", err(&o));
        // Too little room for the log itself.
        if std::fs::metadata(&log).map_or(0, |m| m.len()) == 0 {
            let _ = std::fs::remove_file(&log);
            continue;
        }
        assert_eq!(o.status.code(), Some(1), "{}", err(&o));
        assert!(err(&o).contains("t000003: ") && err(&o).contains("No space left on device"), "{}", err(&o));
        let text = std::fs::read_to_string(&log).unwrap();
        assert!(text.contains("No space left on device"), "{text}");
        let status = String::from_utf8_lossy(&ripples(&["sweep", "status", d]).stdout).into_owned();
        assert!(status.contains("failed   t000003: ") && status.contains("No space left on device"), "{status}");
        failed_task = true;
        break;
    }
    assert!(failed_task, "no free space made the task fail with its log written");
    ok(&ripples(&["sweep", "run", d]));
    ok(&ripples(&["check", d]));
}

/// Temporaries of killed merges (theirs or the older `merged.tmp-<pid>`)
/// go with the next merge; a merge killed among its renames leaves tables
/// that do not match the manifest, which `check` and `status` name and the
/// next merge mends; real kills of `sweep merge` at several moments leave
/// either a whole merge or one told apart, never a wrong one taken as
/// right.
#[test]
fn a_killed_merge_is_told_apart_and_its_temporaries_go() {
    let root = tempfile::tempdir().unwrap();
    let (_, dir) = planned(root.path(), &TINY.replace("count: 1", "count: 40"), "s", true);
    let d = dir.to_str().unwrap();
    ok(&ripples(&["sweep", "merge", d]));
    let whole = merged_set(&dir);
    for stale in ["merged.csv.tmp-999999", "summary.csv.tmp-4", "manifest-sha256.txt.tmp-77", "merged.tmp-999999"] {
        std::fs::write(dir.join(stale), "left by a killed merge").unwrap();
    }
    ok(&ripples(&["check", d]));
    ok(&ripples(&["sweep", "merge", d]));
    no_temporaries(&dir);
    // Killed after renaming merged.csv, before the manifest.
    let merged = dir.join("merged.csv");
    std::fs::write(&merged, "task,cell\n").unwrap();
    let e = refused(&ripples(&["check", d]));
    assert!(e.contains("do not verify"), "{e}");
    let status = String::from_utf8_lossy(&ripples(&["sweep", "status", d]).stdout).into_owned();
    assert!(status.contains("merged.csv does not match its hash in") && status.contains("merge again"), "{status}");
    ok(&ripples(&["sweep", "merge", d]));
    ok(&ripples(&["check", d]));
    let mut told_apart = 0;
    // A merge takes some 50 ms here, most of it syncing its files.
    let delays = [0, 4, 8, 15, 25, 40];
    for delay in delays {
        let child = Command::new(BIN).args(["sweep", "merge", d]).stdout(Stdio::null()).stderr(Stdio::null()).spawn();
        let mut child = child.unwrap();
        std::thread::sleep(Duration::from_millis(delay));
        let _ = child.kill();
        child.wait().unwrap();
        let c = ripples(&["check", d]);
        assert!(matches!(c.status.code(), Some(0 | 2)), "{}", err(&c));
        if c.status.code() == Some(2) {
            told_apart += 1;
            assert!(String::from_utf8_lossy(&c.stdout).contains("merged:  "), "{}", text(&c));
        }
        ok(&ripples(&["sweep", "merge", d]));
        no_temporaries(&dir);
        assert_eq!(merged_set(&dir)[..2], whole[..2], "a merge after a kill gives other tables");
    }
    eprintln!(
        "kill -9 of sweep merge: {} kills, {told_apart} left outputs told apart by check, none taken as right",
        delays.len()
    );
    // A folder that holds no plan is no sweep's: nothing in it is touched.
    let other = root.path().join("mine");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.tmp-1"), "mine").unwrap();
    for cmd in ["merge", "run"] {
        refused(&ripples(&["sweep", cmd, other.to_str().unwrap()]));
    }
    let left: Vec<_> = std::fs::read_dir(&other).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["notes.tmp-1"], "a folder without a plan was changed");
}

/// Paths that are not UTF-8 cannot be kept exactly in what ripples writes
/// (provenance, commands, slurm.sh): refused with exit code 2, creating
/// nothing; a sweep planned from such a folder is refused too.
#[test]
fn paths_that_are_not_utf8_are_refused() {
    use std::os::unix::ffi::OsStrExt;
    let root = tempfile::tempdir().unwrap();
    let bad = root.path().join(std::ffi::OsStr::from_bytes(b"bad\xff\xfe"));
    let sweep_file = root.path().join("tiny.yaml");
    std::fs::write(&sweep_file, TINY).unwrap();
    let cases: [Vec<std::ffi::OsString>; 3] = [
        vec!["run".into(), "shallow-bed".into(), "--out".into(), bad.clone().into()],
        vec!["sweep".into(), "plan".into(), sweep_file.clone().into(), "--out".into(), bad.clone().into()],
        vec!["sweep".into(), "run".into(), bad.clone().into()],
    ];
    for args in cases {
        let o = Command::new(BIN).args(&args).output().unwrap();
        let e = refused(&o);
        assert!(e.contains("is not UTF-8 text") && e.contains(r"bad\xFF\xFE"), "{args:?}: {e}");
        assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 1, "{args:?} created something");
    }
    // From a folder whose name is not UTF-8, a relative --out: the commands
    // would name it with replacement characters.
    std::fs::create_dir(&bad).unwrap();
    let o = Command::new(BIN)
        .current_dir(&bad)
        .args(["sweep", "plan", sweep_file.to_str().unwrap(), "--out", "s"])
        .output()
        .unwrap();
    assert!(refused(&o).contains("is not UTF-8 text"), "{}", err(&o));
    assert!(!bad.join("s/plan.yaml").exists());
    // A profile file there cannot be named by the resolved scene.
    std::fs::write(bad.join("bed.csv"), "height\n3\n4\n5\n6\n").unwrap();
    let scene = "name: f\nseed: 1\nsteps: 5\nlattice: { sites: 4 }\n\
                 model: { window: 1, shift: 0, beta_erosion: 1, beta_deposition: 1 }\n\
                 initial: { kind: file, path: bed.csv }\n";
    std::fs::write(bad.join("s.yaml"), scene).unwrap();
    let o = Command::new(BIN).current_dir(&bad).args(["run", "s.yaml", "--out", "r"]).output().unwrap();
    assert!(refused(&o).contains("initial.path") && err(&o).contains("not UTF-8"), "{}", err(&o));
    assert!(!bad.join("r").exists());
}

/// `--per-element` above the task count is one element of every task (the
/// largest u64 too: slurm.sh's arithmetic stays in range, and its element
/// runs every task); above u64 it is refused.
#[test]
fn a_huge_per_element_is_one_element_of_every_task() {
    let root = tempfile::tempdir().unwrap();
    let sweep_file = root.path().join("s.yaml");
    std::fs::write(&sweep_file, TINY.replace("count: 1", "count: 3")).unwrap();
    let dir = root.path().join("s");
    let (s, d) = (sweep_file.to_str().unwrap(), dir.to_str().unwrap());
    let o = ripples(&["sweep", "plan", s, "--out", d, "--per-element", "18446744073709551615"]);
    ok(&o);
    assert!(err(&o).contains("more than the 3 tasks: one array element runs them all"), "{}", err(&o));
    let script = std::fs::read_to_string(dir.join("slurm.sh")).unwrap();
    assert!(script.contains("#SBATCH --array=0-0%64") && script.contains("PER=3\n"), "{script}");
    let o = Command::new("bash").arg(dir.join("slurm.sh")).env("SLURM_ARRAY_TASK_ID", "0").output().unwrap();
    ok(&o);
    assert!(ok(&ripples(&["sweep", "status", d])).contains("3 tasks: 3 done"));
    for (flag, value) in [("--per-element", "18446744073709551616"), ("--max-running", "1000001")] {
        let o = ripples(&["sweep", "plan", s, "--out", d, flag, value]);
        refused(&o);
    }
}
