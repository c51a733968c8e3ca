//! Sweeps through the binary: the merged table is byte-identical whichever
//! runner ran the tasks (here, GNU parallel, a Slurm array script run by
//! hand, two halves run separately), an interrupted sweep finishes only
//! what is missing, and bad sweep files and bad results are refused.
//!
//! GNU parallel must be installed for the runner comparison; `.ci/run`
//! installs it. Without it the comparison fails with
//! `CI=true` or `RIPPLES_REQUIRE_RUNNERS=1` and is skipped (with a message)
//! otherwise, or with `RIPPLES_REQUIRE_RUNNERS=0`.

use crate::common;
use common::process::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn sweep_file(root: &Path, text: &str) -> PathBuf {
    let p = root.join("sweep.yaml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Start `sweep run DIR --jobs 1`, kill it once `at_least` tasks have
/// finished (or after a minute), and return how many had.
fn kill_runner_after(dir: &Path, at_least: usize) -> usize {
    let runs = dir.join("runs");
    // Finished run folders only: a run writes into `<id>.partial…` and
    // renames it when complete.
    let done = || {
        std::fs::read_dir(&runs)
            .unwrap()
            .map(|e| e.unwrap())
            .filter(|e| !e.file_name().to_string_lossy().contains('.') && e.path().join("digest.txt").exists())
            .count()
    };
    let mut child = Command::new(BIN)
        .args(["sweep", "run", dir.to_str().unwrap(), "--jobs", "1"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while done() < at_least && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    done()
}

fn have_parallel() -> bool {
    Command::new("parallel").arg("--version").output().is_ok_and(|o| o.status.success())
}

#[test]
fn every_runner_gives_the_same_merged_bytes() {
    let root = tempfile::tempdir().unwrap();
    let sweep = sweep_file(root.path(), SMALL);

    let local = plan(root.path(), &sweep, "local", &[]);
    let out = ok(&ripples(&["sweep", "run", local.to_str().unwrap(), "--jobs", "2"]));
    assert!(out.contains("ran 12, skipped 0"), "{out}");
    let reference = merge(&local);
    let rows = String::from_utf8_lossy(&reference.0).lines().count();
    assert_eq!(rows, 13, "a header and 12 tasks");

    // Two halves, run separately (two processes) into one folder.
    let halves = plan(root.path(), &sweep, "halves", &[]);
    for shard in ["1/2", "2/2"] {
        let out = ok(&ripples(&["sweep", "run", halves.to_str().unwrap(), "--shard", shard]));
        assert!(out.contains("ran 6, skipped 0"), "{shard}: {out}");
    }
    assert_eq!(merge(&halves), reference, "two halves");

    // The Slurm array script, each element run by hand (no Slurm needed):
    // 5 tasks per element is 3 elements for 12 tasks.
    let slurm = plan(root.path(), &sweep, "slurm", &["--per-element", "5", "--max-running", "2"]);
    let script = std::fs::read_to_string(slurm.join("slurm.sh")).unwrap();
    assert!(script.contains("#SBATCH --array=0-2%2"), "{script}");
    for element in 0..3 {
        let o = Command::new("bash")
            .arg(slurm.join("slurm.sh"))
            .env("SLURM_ARRAY_TASK_ID", element.to_string())
            .output()
            .unwrap();
        ok(&o);
    }
    assert_eq!(merge(&slurm), reference, "the Slurm script");

    // GNU parallel on the generated command file.
    if !have_parallel() {
        assert!(
            !runners_required(),
            "GNU parallel is required with CI=true or RIPPLES_REQUIRE_RUNNERS=1 (.ci/run installs it)"
        );
        eprintln!("SKIPPED the GNU parallel runner: `parallel` is not installed");
        return;
    }
    let par = plan(root.path(), &sweep, "parallel", &[]);
    let commands = std::fs::File::open(par.join("commands.txt")).unwrap();
    let o = Command::new("parallel").args(["-j", "2", "--halt", "now,fail=1"]).stdin(commands).output().unwrap();
    ok(&o);
    assert_eq!(merge(&par), reference, "GNU parallel");
}

#[test]
fn the_slurm_array_covers_every_task_exactly_once() {
    let root = tempfile::tempdir().unwrap();
    let sweep = sweep_file(root.path(), SMALL);
    for (per, elements) in [(1usize, 12usize), (5, 3), (12, 1), (100, 1)] {
        let dir = plan(root.path(), &sweep, &format!("s{per}"), &["--per-element", &per.to_string()]);
        let script = std::fs::read_to_string(dir.join("slurm.sh")).unwrap();
        assert!(script.contains(&format!("#SBATCH --array=0-{}%64", elements - 1)), "{per}: {script}");
        // More per element than there are tasks is one element of them all.
        let per = per.min(12);
        assert!(script.contains(&format!("PER={per}\n")) && script.contains("TOTAL=12\n"), "{script}");
        // The element → line mapping of the script, evaluated here.
        let mut covered = Vec::new();
        for e in 0..elements {
            let first = e * per + 1;
            covered.extend(first..=(first + per - 1).min(12));
        }
        assert_eq!(covered, (1..=12).collect::<Vec<_>>(), "per {per}");
        let commands = std::fs::read_to_string(dir.join("commands.txt")).unwrap();
        assert_eq!(commands.lines().count(), 12);
        // `bundled:`: a file named like the scene in the runner's folder
        // cannot replace it.
        assert!(commands.lines().all(|l| l.contains(" run bundled:sigma-evolution ") && l.contains("--force")));
    }
}

#[test]
fn a_killed_sweep_finishes_only_the_missing_tasks() {
    let root = tempfile::tempdir().unwrap();
    // 16 tasks of about 40 ms each, one at a time.
    let text = SMALL
        .replace("steps: 300, lattice.sites: 256", "steps: 2000, lattice.sites: 1024")
        .replace("count: 3", "count: 8");
    let text = text.replace("  update.order: [synchronous, ascending]\n", "");
    let sweep = sweep_file(root.path(), &text);
    let dir = plan(root.path(), &sweep, "killed", &[]);
    let before = kill_runner_after(&dir, 4);
    assert!((4..16).contains(&before), "killed after {before} of 16 tasks");
    let out = ok(&ripples(&["sweep", "run", dir.to_str().unwrap()]));
    assert!(out.contains(&format!("ran {}, skipped {before}", 16 - before)), "{out}");
    let resumed = merge(&dir);
    let whole = plan(root.path(), &sweep, "whole", &[]);
    ok(&ripples(&["sweep", "run", whole.to_str().unwrap()]));
    assert_eq!(merge(&whole), resumed);
}

#[test]
fn merge_refuses_results_that_are_not_their_tasks_and_names_missing_ones() {
    let root = tempfile::tempdir().unwrap();
    let sweep = sweep_file(root.path(), SMALL);
    let dir = plan(root.path(), &sweep, "m", &[]);
    ok(&ripples(&["sweep", "run", dir.to_str().unwrap()]));
    let d = dir.to_str().unwrap();
    let runs = dir.join("runs");

    // Missing: named by id; --partial merges the rest.
    std::fs::remove_dir_all(runs.join("t000003")).unwrap();
    let o = ripples(&["sweep", "merge", d]);
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("missing: t000003") && err(&o).contains("--partial"), "{}", err(&o));
    assert!(!dir.join("merged.csv").exists(), "nothing is written for an incomplete merge");
    ok(&ripples(&["sweep", "merge", d, "--partial"]));
    ok(&ripples(&["sweep", "run", d]));

    // Another task's result in this task's place: the scene differs (seed).
    std::fs::remove_dir_all(runs.join("t000000")).unwrap();
    copy_dir(&runs.join("t000001"), &runs.join("t000000"));
    let o = ripples(&["sweep", "merge", d]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("t000000: scene.yaml is not the task's scene"), "{}", err(&o));
    // `sweep run` replaces it, as it does not verify.
    assert!(ok(&ripples(&["sweep", "run", d])).contains("ran 1, skipped 11"));

    // Data changed after the run: it does not match its manifest (the file
    // is named); with a manifest written anew over it, not its digest.
    let f = runs.join("t000005/final.csv");
    let text = std::fs::read_to_string(&f).unwrap().replacen("\n0,", "\n0,1", 1);
    std::fs::write(&f, text).unwrap();
    let o = ripples(&["sweep", "merge", d]);
    assert_eq!(o.status.code(), Some(2));
    let named = format!("t000005: {} does not match its hash in", f.display());
    assert!(err(&o).contains(&named), "{}", err(&o));
    common::reseal(&runs.join("t000005"));
    let o = ripples(&["sweep", "merge", d]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("t000005: digest.txt says"), "{}", err(&o));

    // Observables edited after the run (and the manifest written anew).
    let f = runs.join("t000006/observables.csv");
    let text = std::fs::read_to_string(&f).unwrap();
    std::fs::write(&f, text.replacen(",", ",9", 2)).unwrap();
    common::reseal(&runs.join("t000006"));
    let o = ripples(&["sweep", "merge", d]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("t000006: observables.csv does not match the hash in digest.txt"), "{}", err(&o));
}

/// A task result whose `provenance.yaml` names another build (another
/// commit or version), or that has none, is refused by `merge` (exit code
/// 2, naming the result folder and both builds) and run again by `sweep
/// run`; `--accept-other-build` merges it (with a note) and lets `sweep
/// run` keep it. The merged tables get their own `provenance.yaml`.
#[test]
fn merge_refuses_results_of_another_build_unless_accepted() {
    let root = tempfile::tempdir().unwrap();
    let text = SMALL.replace("model.shift: [2, 8]", "model.shift: [2]").replace("count: 3", "count: 1");
    let sweep = sweep_file(root.path(), &text);
    let dir = plan(root.path(), &sweep, "b", &[]);
    let d = dir.to_str().unwrap();
    assert!(ok(&ripples(&["sweep", "run", d])).contains("ran 2, skipped 0"));
    let reference = merge(&dir);
    let merged = ripples::report::provenance::read(&dir).unwrap();
    assert!(merged.command_line.iter().any(|a| a == "merge"), "{merged:?}");

    let result = std::fs::canonicalize(dir.join("runs/t000001")).unwrap();
    let file = result.join("provenance.yaml");
    let mut p = ripples::report::provenance::read(&result).unwrap();
    let this = ripples::report::provenance::this_build();
    for (i, theirs) in ["commit 0123456789ab", "ripples 0.0.1"].into_iter().enumerate() {
        match i {
            0 => p.git_commit = "0123456789abcdef0123456789abcdef01234567".into(),
            _ => p.ripples_version = "0.0.1".into(),
        }
        std::fs::write(&file, p.to_yaml()).unwrap();
        common::reseal(&result);
        let o = ripples(&["sweep", "merge", d]);
        assert_eq!(o.status.code(), Some(2), "{}", err(&o));
        let e = err(&o);
        let named = e.contains(&format!("t000001: {}", result.display()));
        assert!(named && e.contains(theirs) && e.contains(&this) && e.contains("--accept-other-build"), "{e}");
        assert!(!e.contains("t000000"), "{e}");
    }
    std::fs::remove_file(dir.join("merged.csv")).unwrap();
    let o = ripples(&["sweep", "merge", d, "--accept-other-build"]);
    assert!(err(&o).contains("note: t000001") && err(&o).contains("ripples 0.0.1"), "{}", err(&o));
    assert_eq!(merge_bytes(&dir, &o), reference, "an accepted result merges as it is");
    let merged = ripples::report::provenance::read(&dir).unwrap();
    assert_eq!(merged.accepted_other_builds.len(), 1, "{merged:?}");
    let line = &merged.accepted_other_builds[0];
    assert!(line.starts_with("t000001: ") && line.contains("0.0.1"), "{line}");
    assert!(ok(&ripples(&["sweep", "run", d, "--accept-other-build"])).contains("ran 0, skipped 2"));

    // Without a provenance record the build is unknown: refused too.
    std::fs::remove_file(&file).unwrap();
    common::reseal(&result);
    let o = ripples(&["sweep", "merge", d]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("its build is unknown") && err(&o).contains(&this), "{}", err(&o));
    // `sweep run` runs the task again with this build.
    assert!(ok(&ripples(&["sweep", "run", d])).contains("ran 1, skipped 1"));
    let again = ripples::report::provenance::read(&result).expect("the task was run again");
    assert_eq!(again.other_build(), None);
    assert_eq!(merge(&dir), reference);
}

/// `merged.csv` and `summary.csv` after a successful merge `o`.
fn merge_bytes(dir: &Path, o: &Output) -> (Vec<u8>, Vec<u8>) {
    ok(o);
    (std::fs::read(dir.join("merged.csv")).unwrap(), std::fs::read(dir.join("summary.csv")).unwrap())
}

#[test]
fn sweep_run_refuses_tasks_too_large_for_memory_before_running() {
    let root = tempfile::tempdir().unwrap();
    // 2^31 sites (the largest lattice): over 100 GiB per task, refused
    // unless a machine has over 400 GiB available.
    let text = SMALL.replace("steps: 300, lattice.sites: 256", "steps: 300, lattice.sites: 2147483648");
    let dir = plan(root.path(), &sweep_file(root.path(), &text), "big", &[]);
    let o = ripples(&["sweep", "run", dir.to_str().unwrap(), "--jobs", "2"]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("per run, 2 runs at once") && err(&o).contains("lower --jobs"), "{}", err(&o));
    assert_eq!(std::fs::read_dir(dir.join("runs")).unwrap().count(), 0, "nothing ran");
}

#[test]
fn a_sweep_folder_with_a_percent_sign_is_refused_before_it_exists() {
    let root = tempfile::tempdir().unwrap();
    let sweep = sweep_file(root.path(), SMALL);
    let out = root.path().join("run%A");
    let o = ripples(&["sweep", "plan", sweep.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("contains '%'"), "{}", err(&o));
    assert!(!out.exists());
}

#[test]
fn a_failing_task_does_not_stop_the_rest_of_its_slurm_element() {
    let root = tempfile::tempdir().unwrap();
    // A string override with quotes and a newline stays on one command line.
    let text = SMALL.replace("steps: 300,", "description: \"it's \\\"one\\\"\\nline\", steps: 300,");
    let sweep = sweep_file(root.path(), &text);
    let dir = plan(root.path(), &sweep, "fail", &["--per-element", "12"]);
    let commands = std::fs::read_to_string(dir.join("commands.txt")).unwrap();
    assert_eq!(commands.lines().count(), 12, "{commands}");
    let broken = commands.replacen("--set", "--no-such-flag", 1);
    std::fs::write(dir.join("commands.txt"), broken).unwrap();
    common::reseal(&dir);
    let o = Command::new("bash").arg(dir.join("slurm.sh")).env("SLURM_ARRAY_TASK_ID", "0").output().unwrap();
    assert_eq!(o.status.code(), Some(1), "the element reports the failure");
    let done: Vec<bool> = (0..12).map(|i| dir.join(format!("runs/t{i:06}/digest.txt")).exists()).collect();
    assert_eq!(done, (0..12).map(|i| i != 0).collect::<Vec<_>>());
    let scene = std::fs::read_to_string(dir.join("runs/t000001/scene.yaml")).unwrap();
    let v: serde_yaml::Value = serde_yaml::from_str(&scene).unwrap();
    assert_eq!(v["description"].as_str(), Some("it's \"one\"\nline"), "{scene}");
    // Each task's output is in its own log, ending with its exit status.
    let log = dir.join("logs/t000000.log");
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.contains("--no-such-flag") && text.ends_with("_0 on ?)\n"), "{text}");
    assert!(text.lines().last().unwrap().starts_with("== exit status 2 (Slurm job ?_0"), "{text}");
    let o = ripples(&["sweep", "status", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("11 done, 1 failed, 0 missing"), "{out}");
    assert!(out.contains("t000000: exit status 2: ") && out.contains(&format!("(log: {})", log.display())), "{out}");
}

/// `sweep status` after a runner was killed part-way and one task failed:
/// the finished tasks are done, the failed one is named with its log, the
/// rest are missing, and the merge it would give is said; exit code 1
/// until every task is done (2 while a result does not verify), then 0.
#[test]
fn sweep_status_reports_done_failed_and_missing_tasks() {
    let root = tempfile::tempdir().unwrap();
    // 16 tasks of about 40 ms each, one at a time.
    let text = SMALL
        .replace("steps: 300, lattice.sites: 256", "steps: 2000, lattice.sites: 1024")
        .replace("count: 3", "count: 8")
        .replace("  update.order: [synchronous, ascending]\n", "");
    let sweep = sweep_file(root.path(), &text);
    let dir = plan(root.path(), &sweep, "status", &[]);
    let d = dir.to_str().unwrap();
    let status = |code: i32| -> String {
        let o = ripples(&["sweep", "status", d]);
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert_eq!(o.status.code(), Some(code), "{out}{}", err(&o));
        out
    };
    let out = status(1);
    assert!(out.contains("16 tasks: 0 done, 0 failed, 16 missing"), "{out}");
    assert!(out.contains("merge: would write 0 of 16 rows with --partial; 16 tasks have no result"), "{out}");
    // Task t000001 cannot write its run folder.
    let blocked = dir.join("runs/t000001");
    std::fs::write(&blocked, "not a folder").unwrap();
    let finished = kill_runner_after(&dir, 4);
    assert!((4..15).contains(&finished), "killed after {finished} of 15 tasks");
    let log = dir.join("logs/t000001.log");
    let out = status(1);
    let missing = 15 - finished;
    assert!(out.contains(&format!("16 tasks: {finished} done, 1 failed, {missing} missing")), "{out}");
    assert!(
        out.contains(&format!(
            "failed   t000001: failed in ripples sweep run: {} exists and is not a folder (log: {})",
            blocked.display(),
            log.display()
        )),
        "{out}"
    );
    assert!(
        out.contains(&format!("missing  t{finished:06} ")) || out.contains(&format!("missing  t{:06} ", finished + 1)),
        "{out}"
    );
    assert!(
        out.contains(&format!(
            "merge: would write {finished} of 16 rows with --partial; {} tasks have no result",
            missing + 1
        )),
        "{out}"
    );
    // A result that is another task's: merge would refuse it.
    let runs = dir.join("runs");
    copy_dir(&runs.join("t000002"), &runs.join("t000000"));
    let out = status(2);
    assert!(out.contains("failed   t000000: its result does not verify: scene.yaml is not the task's scene"), "{out}");
    assert!(out.contains("merge: would refuse: 1 result does not match its task"), "{out}");
    // Fixed and finished: complete.
    std::fs::remove_file(&blocked).unwrap();
    ok(&ripples(&["sweep", "run", d]));
    let out = status(0);
    assert!(
        out.contains("16 tasks: 16 done, 0 failed, 0 missing") && out.contains("merge: would write all 16 rows"),
        "{out}"
    );
    // Bad input: no plan.
    let o = ripples(&["sweep", "status", root.path().to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
}

/// A sweep file may name its scene `bundled:NAME`, which is the bundled
/// scene even beside a file of that name; an unknown name is refused at
/// its line.
#[test]
fn a_sweep_file_accepts_a_bundled_scene_by_prefix() {
    let root = tempfile::tempdir().unwrap();
    let by_name = plan(root.path(), &sweep_file(root.path(), SMALL), "by-name", &[]);
    std::fs::write(root.path().join("sigma-evolution"), "not a scene").unwrap();
    let text = SMALL.replace("scene: sigma-evolution", "scene: bundled:sigma-evolution");
    let by_prefix = plan(root.path(), &sweep_file(root.path(), &text), "by-prefix", &[]);
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert_eq!(read(&by_name, "plan.yaml"), read(&by_prefix, "plan.yaml"));
    let commands = read(&by_prefix, "commands.txt");
    assert_eq!(commands.replace("/by-prefix/", "/by-name/"), read(&by_name, "commands.txt"));
    let text = SMALL.replace("scene: sigma-evolution", "scene: bundled:no-such-scene");
    let f = sweep_file(root.path(), &text);
    let out = root.path().join("never");
    let o = ripples(&["sweep", "plan", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("sweep.yaml:2:") && err(&o).contains("no bundled scene of that name"), "{}", err(&o));
    assert!(!out.exists());
}

#[test]
fn a_damaged_plan_is_refused_before_anything_runs() {
    let root = tempfile::tempdir().unwrap();
    let sweep = sweep_file(root.path(), SMALL);
    let dir = plan(root.path(), &sweep, "d", &[]);
    let text = std::fs::read_to_string(dir.join("plan.yaml")).unwrap();
    let cases = [
        (text.replacen("id: t000002", "id: ../../escape", 1), "id \"../../escape\", expected t000002"),
        (text.replacen("id: t000002", "id: t000001", 1), "expected t000002"),
        (text.replacen("cell: 1\n", "cell: 3\n", 1), "cell 3 after cell 0"),
        (text.replacen("name: small", "name: ../x", 1), "name: \"../x\" is not allowed"),
    ];
    for (bad, why) in cases {
        assert_ne!(bad, text);
        std::fs::write(dir.join("plan.yaml"), &bad).unwrap();
        // Edited alone, the plan does not match the folder's manifest.
        let o = ripples(&["sweep", "run", dir.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{}", err(&o));
        assert!(err(&o).contains("plan.yaml does not match its hash in"), "{}", err(&o));
        // With the manifest written anew over it, the plan's own checks.
        common::reseal(&dir);
        for cmd in ["run", "merge"] {
            let o = ripples(&["sweep", cmd, dir.to_str().unwrap()]);
            assert_eq!(o.status.code(), Some(2), "{cmd}: {}", err(&o));
            assert!(err(&o).contains("not a sweep plan") && err(&o).contains(why), "{why}: {}", err(&o));
        }
    }
    assert_eq!(std::fs::read_dir(dir.join("runs")).unwrap().count(), 0, "nothing ran");
    assert!(!root.path().join("escape").exists());
}

/// `plan.yaml` is written last: a plan that fails part-way (here a folder
/// where `slurm.sh` goes, as a full disk would fail it) leaves no folder
/// that looks planned, and the next plan there must be forced (the folder
/// is not empty), which the message says. A replaced plan, even the same
/// one, is removed first, so its successor's failure leaves no plan beside
/// other commands.
#[test]
fn an_interrupted_plan_leaves_no_plan_behind() {
    let root = tempfile::tempdir().unwrap();
    let sweep = sweep_file(root.path(), SMALL);
    let dir = root.path().join("p");
    std::fs::create_dir_all(dir.join("slurm.sh")).unwrap();
    let (d, s) = (dir.to_str().unwrap(), sweep.to_str().unwrap());
    let o = ripples(&["sweep", "plan", s, "--out", d, "--force"]);
    assert!(!o.status.success(), "planned over a folder named slurm.sh");
    assert!(dir.join("commands.txt").exists(), "the files before slurm.sh were written");
    assert!(!dir.join("plan.yaml").exists(), "a plan without its slurm.sh");
    std::fs::remove_dir(dir.join("slurm.sh")).unwrap();
    let o = ripples(&["sweep", "plan", s, "--out", d]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("holds no plan") && err(&o).contains("failed part-way"), "{}", err(&o));
    ok(&ripples(&["sweep", "plan", s, "--out", d, "--force"]));
    assert!(dir.join("plan.yaml").exists() && dir.join("slurm.sh").is_file());

    // The same plan again, failing before its last file: the plan is gone.
    std::fs::remove_file(dir.join("slurm.sh")).unwrap();
    std::fs::create_dir_all(dir.join("slurm.sh")).unwrap();
    let o = ripples(&["sweep", "plan", s, "--out", d, "--bin", "/elsewhere/ripples"]);
    assert!(!o.status.success());
    assert!(!dir.join("plan.yaml").exists(), "the plan stayed beside commands for another --bin");

    // A plan that cannot be read is not taken for no plan (it was replaced
    // without --force).
    std::fs::remove_dir(dir.join("slurm.sh")).unwrap();
    std::fs::write(dir.join("plan.yaml"), b"name: \xff\n").unwrap();
    let o = ripples(&["sweep", "plan", s, "--out", d]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("plan.yaml") && err(&o).contains("cannot be read"), "{}", err(&o));
    assert_eq!(std::fs::read(dir.join("plan.yaml")).unwrap(), b"name: \xff\n");
}

fn seal(text: &str) -> String {
    ripples::report::manifest::seal(text)
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
fn bad_sweep_files_are_refused_with_file_line_and_field() {
    let root = tempfile::tempdir().unwrap();
    let base = SMALL;
    let edits: Vec<(String, &str, Vec<&str>)> = vec![
        (format!("{base}colour: red\n"), ":9:1:", vec!["colour"]),
        (base.replace("[2, 8]", "2"), ":5:", vec!["axes.model.shift", "non-empty list"]),
        (base.replace("[2, 8]", "[2, x]"), ":5:", vec!["axes.model.shift", "model.shift", "x"]),
        (base.replace("[2, 8]", "[2, 2]"), ":5:", vec!["axes.model.shift", "the value 2 is listed twice"]),
        // Two spellings of one value give the same scene (a float field),
        // as do two integers one f64 cannot tell apart.
        (
            base.replace("  update.order", "  model.beta_erosion: [1, 2, 1.0]\n  update.order"),
            ":6:",
            vec!["axes.model.beta_erosion", "the values 1 and 1.0 give the same scene"],
        ),
        (
            base.replace(
                "  update.order",
                "  model.beta_erosion: [9007199254740993, 9007199254740992]\n  update.order",
            ),
            ":6:",
            vec!["axes.model.beta_erosion", "9007199254740993 and 9007199254740992 give the same scene"],
        ),
        (
            base.replace("  update.order", "  model.beta_erosion: [0.5, 1, 5e-1]\n  update.order"),
            ":6:",
            vec!["axes.model.beta_erosion", "the value 0.5 is listed twice"],
        ),
        (base.replace("sigma-evolution", "no-such-scene"), ":2:", vec!["scene", "no-such-scene", "bundled"]),
        (base.replace("count: 3", "count: 0"), ":7:", vec!["seeds.count", "1..="]),
        (base.replace("[sigma, h_max]", "[sigma, hmax]"), ":8:", vec!["keep.quantities", "hmax"]),
        (base.replace("steps: 300", "stepz: 300"), ":3:", vec!["set", "stepz"]),
        // What the sweep sets itself, and keys given twice.
        (base.replace("steps: 300,", "seed: 4, steps: 300,"), ":3:", vec!["set.seed", "`seeds` block"]),
        (
            base.replace("  update.order", "  observe.every: [10]\n  update.order"),
            ":6:",
            vec!["observe.every", "`keep`"],
        ),
        (
            base.replace("  update.order", "  steps: [100]\n  update.order"),
            ":6:",
            vec!["axes.steps", "overlaps `set` key steps"],
        ),
        (
            base.replace("  update.order", "  model: [{shift: 3}]\n  update.order"),
            ":6:",
            vec!["axes.model", "model.shift"],
        ),
        (base.replace("from_step: 200", "from_step: 301"), ":8:", vec!["keep.from_step", "301", "0 to 300"]),
    ];
    for (text, at, names) in edits {
        let f = sweep_file(root.path(), &text);
        let out = root.path().join("never");
        let o = ripples(&["sweep", "plan", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let e = err(&o);
        assert_eq!(o.status.code(), Some(2), "{text}\n{e}");
        assert!(e.contains(&format!("sweep.yaml{at}")), "position {at}: {e}");
        for n in names {
            assert!(e.contains(n), "{n:?} not in: {e}");
        }
        assert_eq!(e.lines().count(), 1, "one line: {e}");
        assert!(!out.exists(), "nothing is created for a bad sweep");
    }
}

#[test]
fn verify_plan_only_runs_as_a_sweep_and_merges_to_the_direct_table() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("v");
    let d = dir.to_str().unwrap();
    ok(&ripples(&["verify", "--quick", "--law", "instability,collisions", "--plan-only", d]));
    let commands = std::fs::read_to_string(dir.join("commands.txt")).unwrap();
    assert_eq!(commands.lines().count(), 2, "one task per law: {commands}");
    let o = ripples(&["sweep", "status", d]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("2 tasks: 0 done, 0 failed, 2 missing"), "{out}");
    assert!(out.contains("merge: would refuse: 2 tasks have no result (a suite merges only whole)"), "{out}");
    assert!(ok(&ripples(&["sweep", "run", d])).contains("ran 2, skipped 0"));
    let out = ok(&ripples(&["sweep", "status", d]));
    assert!(
        out.contains("2 tasks: 2 done, 0 failed, 0 missing") && out.contains("merge: would merge all 2 tasks"),
        "{out}"
    );
    let merged = ok(&ripples(&["sweep", "merge", d]));
    let direct = ok(&ripples(&["verify", "--quick", "--law", "instability,collisions"]));
    // Everything but the last line (which times the direct run).
    let table = |s: &str| s.lines().filter(|l| !l.contains(" rows")).map(String::from).collect::<Vec<_>>();
    assert_eq!(table(&merged), table(&direct));
    assert!(std::fs::read_to_string(dir.join("junit.xml")).unwrap().contains("ripples.collisions"));
    // A result written by another task is refused.
    let runs = dir.join("runs");
    std::fs::copy(runs.join("t000001.yaml"), runs.join("t000000.yaml")).unwrap();
    let o = ripples(&["sweep", "merge", d]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("not by this task"), "{}", err(&o));
}

/// A verify task's rows record the build that wrote them: merge refuses
/// rows of another commit (or of no known build) unless accepted, and
/// `sweep run` runs such a task again, as for run folders.
#[test]
fn a_verify_plan_refuses_rows_of_another_build_unless_accepted() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("v");
    let d = dir.to_str().unwrap();
    ok(&ripples(&["verify", "--quick", "--law", "deposition-length", "--plan-only", d]));
    assert!(ok(&ripples(&["sweep", "run", d])).contains("ran 1, skipped 0"));
    let rows = dir.join("runs/t000000.yaml");
    let text = std::fs::read_to_string(&rows).unwrap();
    let commit = ripples::report::provenance::COMMIT;
    assert!(text.contains(&format!("git_commit: {commit}")), "{text}");
    let theirs = "0123456789abcdef0123456789abcdef01234567";
    // Rows of another build are sealed by it; rows edited here are not.
    std::fs::write(&rows, text.replace(commit, theirs)).unwrap();
    let o = ripples(&["sweep", "merge", d]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("t000000.yaml: it does not match the hash in its last line"), "{}", err(&o));
    let body = |t: &str| ripples::report::manifest::unseal(t, &rows).unwrap().to_owned();
    let text = body(&text);
    std::fs::write(&rows, seal(&text.replace(commit, theirs))).unwrap();
    let o = ripples(&["sweep", "merge", d]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("commit 0123456789ab") && err(&o).contains("--accept-other-build"), "{}", err(&o));
    assert!(!dir.join("verify.json").exists(), "a refused merge wrote its outputs");
    let o = ripples(&["sweep", "status", d]);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stdout));
    ok(&ripples(&["sweep", "merge", d, "--accept-other-build"]));
    let merged = ripples::report::provenance::read(&dir).unwrap();
    assert!(merged.accepted_other_builds.iter().any(|l| l.contains("commit 0123456789ab")), "{merged:?}");
    let json = std::fs::read_to_string(dir.join("verify.json")).unwrap();
    assert!(json.contains("accepted_other_builds") && json.contains("t000000: "), "{json}");
    // Rows without a provenance record are of an unknown build.
    let cut = text.find("provenance:").expect("the rows record their provenance");
    std::fs::write(&rows, seal(&text[..cut])).unwrap();
    let o = ripples(&["sweep", "merge", d]);
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    assert!(err(&o).contains("its build is unknown"), "{}", err(&o));
    assert!(ok(&ripples(&["sweep", "run", d])).contains("ran 1, skipped 0"), "the task is run again");
    ok(&ripples(&["sweep", "merge", d]));
}

#[test]
fn reproduce_plan_only_gathers_the_same_figures() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("r");
    let d = dir.to_str().unwrap();
    ok(&ripples(&["reproduce", "--only", "fig4,fig5", "--plan-only", d]));
    assert!(ok(&ripples(&["sweep", "run", d])).contains("ran 2, skipped 0"));
    ok(&ripples(&["sweep", "merge", d]));
    let direct = root.path().join("direct");
    ok(&ripples(&["reproduce", "--only", "fig4,fig5", "--out", direct.to_str().unwrap()]));
    for f in ["fig4.png", "fig4.csv", "fig5.png", "fig5.csv"] {
        assert_eq!(std::fs::read(dir.join("figures").join(f)).unwrap(), std::fs::read(direct.join(f)).unwrap(), "{f}");
    }
    // The gathered folder's provenance is the merge's, not one group's.
    let p = ripples::report::provenance::read(&dir.join("figures")).unwrap();
    assert!(p.command_line.iter().any(|a| a == "merge"), "{p:?}");
    assert!(ripples::report::provenance::read(&direct).is_ok());
}

/// GNU parallel over ssh, two logins (`ci/sshd up` starts an sshd on
/// loopback with generated keys; `.ci/run` does): the merged bytes are the
/// local runner's, and a task that failed under parallel is named by
/// `sweep status` from the job log. Required when `runners_required()`;
/// skipped with the reason otherwise.
#[test]
fn gnu_parallel_over_ssh_gives_the_same_merged_bytes() {
    let ssh_dir = PathBuf::from(std::env::var("SSHD_CI_DIR").unwrap_or_else(|_| "/var/tmp/ripples-sshd".into()));
    let config = ssh_dir.join("ssh_config");
    let login = |host: &str| {
        Command::new("ssh").arg("-F").arg(&config).args([host, "true"]).output().is_ok_and(|o| o.status.success())
    };
    let reason = if !have_parallel() {
        Some("`parallel` is not installed".to_owned())
    } else if !config.is_file() || !login("ripples-a") || !login("ripples-b") {
        Some(format!("no ssh login with {} (ci/sshd up starts one on loopback)", config.display()))
    } else {
        None
    };
    if let Some(r) = reason {
        assert!(
            !runners_required(),
            "GNU parallel over ssh is required with CI=true or RIPPLES_REQUIRE_RUNNERS=1 (.ci/run runs ci/sshd up): {r}"
        );
        eprintln!("SKIPPED GNU parallel over ssh: {r}");
        return;
    }
    let root = tempfile::tempdir().unwrap();
    let sweep = sweep_file(root.path(), SMALL);
    let local = plan(root.path(), &sweep, "local", &[]);
    ok(&ripples(&["sweep", "run", local.to_str().unwrap(), "--jobs", "2"]));
    let reference = merge(&local);

    let dir = plan(root.path(), &sweep, "ssh", &[]);
    let blocked = dir.join("runs/t000003");
    std::fs::write(&blocked, "not a folder").unwrap();
    let joblog = dir.join("logs/parallel.log");
    let parallel = |extra: &[&str]| {
        Command::new("parallel")
            .arg("--ssh")
            .arg(format!("ssh -F {}", config.display()))
            .arg("--sshloginfile")
            .arg(ssh_dir.join("sshloginfile"))
            .arg("--joblog")
            .arg(&joblog)
            .args(extra)
            .stdin(std::fs::File::open(dir.join("commands.txt")).unwrap())
            .output()
            .unwrap()
    };
    let o = parallel(&[]);
    assert_eq!(o.status.code(), Some(1), "one task failed: {}", err(&o));
    let log = std::fs::read_to_string(&joblog).unwrap();
    for host in ["ripples-a", "ripples-b"] {
        assert!(log.lines().any(|l| l.split('\t').nth(1) == Some(host)), "no task ran on {host}: {log}");
    }
    let o = ripples(&["sweep", "status", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("11 done, 1 failed, 0 missing"), "{out}");
    assert!(out.contains(&format!("t000003: exit status 2 under GNU parallel (log: {})", joblog.display())), "{out}");
    // Fixed, parallel --resume-failed reruns only the failed task.
    std::fs::remove_file(&blocked).unwrap();
    ok(&parallel(&["--resume-failed"]));
    assert!(ok(&ripples(&["sweep", "status", dir.to_str().unwrap()])).contains("12 done, 0 failed, 0 missing"));
    assert_eq!(merge(&dir), reference, "GNU parallel over ssh");
}
