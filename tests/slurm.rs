//! Sweeps submitted to a real Slurm cluster with `sbatch --wait`: the
//! merged tables are byte-identical to the local runner's, a suite plan
//! merges to the direct verification table, and a failing task fails its
//! array element, after which `ripples sweep run` finishes it.
//!
//! `ci/slurm up` starts a single-node cluster on this machine (`.ci/run`
//! does, as root). With `CI=true` (as `.ci/run` runs) or
//! `RIPPLES_REQUIRE_RUNNERS=1` these tests require it (`RIPPLES_REQUIRE_RUNNERS=0`
//! skips them in a pipeline without Slurm); otherwise they are skipped, with the reason,
//! when `sbatch`/`sinfo` are missing or the controller does not answer.
//! The sweep folders are temporary folders of this machine: the jobs run
//! here, as the submitting user.

use crate::common;
use common::process::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Whether a Slurm cluster answers; with `runners_required()` it must.
fn cluster() -> bool {
    let have = |c: &str| Command::new(c).arg("--version").output().is_ok_and(|o| o.status.success());
    let reason = if !have("sbatch") || !have("sinfo") {
        Some("sbatch or sinfo is not installed")
    } else if !Command::new("scontrol").arg("ping").output().is_ok_and(|o| text(&o).contains("is UP")) {
        Some("the Slurm controller does not answer (ci/slurm up starts a single-node cluster)")
    } else {
        None
    };
    match reason {
        None => true,
        Some(r) => {
            assert!(
                !runners_required(),
                "Slurm is required with CI=true or RIPPLES_REQUIRE_RUNNERS=1 (.ci/run starts ci/slurm up): {r}"
            );
            eprintln!("SKIPPED (Slurm): {r}");
            false
        }
    }
}

/// Submit a plan's `slurm.sh` and wait for the whole array: the job id and
/// `sbatch --wait`'s exit code (the highest of the elements').
fn submit(dir: &Path) -> (String, Option<i32>) {
    let start = Instant::now();
    let o = Command::new("sbatch").args(["--wait", "--parsable"]).arg(dir.join("slurm.sh")).output().unwrap();
    let id = String::from_utf8_lossy(&o.stdout).trim().split(';').next().unwrap_or("").to_owned();
    assert!(!id.is_empty(), "sbatch printed no job id: {}", text(&o));
    eprintln!("Slurm job {id}: {:.1} s from submission to the end of the array", start.elapsed().as_secs_f64());
    (id, o.status.code())
}

/// The final state of each element of array job `id` (index → state):
/// from `scontrol` while the controller still holds the job, else from the
/// job completion file (`JobCompType=jobcomp/filetxt`, as `ci/slurm`
/// configures).
fn element_states(id: &str, elements: usize) -> BTreeMap<usize, String> {
    let field = |line: &str, key: &str| -> Option<String> {
        line.split_whitespace().find_map(|w| w.strip_prefix(key)).map(str::to_owned)
    };
    let parse = |text: &str| -> BTreeMap<usize, String> {
        text.lines()
            .filter(|l| field(l, "ArrayJobId=").as_deref() == Some(id))
            .filter_map(|l| Some((field(l, "ArrayTaskId=")?.parse().ok()?, field(l, "JobState=")?)))
            .collect()
    };
    let o = Command::new("scontrol").args(["-o", "show", "job", id]).output().unwrap();
    let states = parse(&String::from_utf8_lossy(&o.stdout));
    if states.len() == elements {
        return states;
    }
    let config = String::from_utf8_lossy(&Command::new("scontrol").args(["show", "config"]).output().unwrap().stdout)
        .into_owned();
    let value = |key: &str| {
        config
            .lines()
            .find(|l| l.split('=').next().map(str::trim) == Some(key))
            .and_then(|l| l.split_once('=').map(|(_, v)| v.trim().to_owned()))
    };
    assert_eq!(
        value("JobCompType").as_deref(),
        Some("jobcomp/filetxt"),
        "job {id} has left the controller and the cluster keeps no job completion file"
    );
    let file = value("JobCompLoc").unwrap();
    parse(&std::fs::read_to_string(&file).unwrap_or_default())
}

/// The small sweep planned into `root/name`.
fn plan_small(root: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let sweep = root.join("sweep.yaml");
    std::fs::write(&sweep, SMALL).unwrap();
    plan(root, &sweep, name, extra)
}

/// The local runner's merged tables of `SMALL`.
fn local_reference(root: &Path) -> (Vec<u8>, Vec<u8>) {
    let local = plan_small(root, "local", &[]);
    ok(&ripples(&["sweep", "run", local.to_str().unwrap(), "--jobs", "2"]));
    merge(&local)
}

#[test]
fn a_slurm_array_merges_to_the_local_runners_bytes() {
    if !cluster() {
        return;
    }
    let start = Instant::now();
    let root = tempfile::tempdir().unwrap();
    let reference = local_reference(root.path());
    // 4 tasks per element: 3 elements, 2 at a time.
    let dir = plan_small(root.path(), "slurm", &["--per-element", "4", "--max-running", "2"]);
    let (id, code) = submit(&dir);
    assert_eq!(code, Some(0), "job {id}");
    let states = element_states(&id, 3);
    assert_eq!(states.values().collect::<Vec<_>>(), ["COMPLETED"; 3], "job {id}: {states:?}");
    assert_eq!(merge(&dir), reference, "merged.csv and summary.csv");
    let status = ripples(&["sweep", "status", dir.to_str().unwrap()]);
    assert!(ok(&status).contains("12 done, 0 failed, 0 missing"), "{}", text(&status));
    eprintln!("{:.1} s in all", start.elapsed().as_secs_f64());
}

#[test]
fn a_verify_plan_on_slurm_merges_to_the_direct_table() {
    if !cluster() {
        return;
    }
    let start = Instant::now();
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("v");
    let d = dir.to_str().unwrap();
    let laws = "instability,collisions";
    ok(&ripples(&["verify", "--quick", "--law", laws, "--plan-only", d]));
    let commands = std::fs::read_to_string(dir.join("commands.txt")).unwrap();
    assert_eq!(commands.lines().count(), 2, "one task per law: {commands}");
    assert!(commands.lines().all(|c| c.contains(" --law ")), "{commands}");
    let (id, code) = submit(&dir);
    assert_eq!(code, Some(0), "job {id}");
    let merged = ok(&ripples(&["sweep", "merge", d]));
    let direct = ok(&ripples(&["verify", "--quick", "--law", laws]));
    // Everything but the last line (which times the direct run).
    let table = |s: &str| s.lines().filter(|l| !l.contains(" rows")).map(String::from).collect::<Vec<_>>();
    assert_eq!(table(&merged), table(&direct));
    assert!(table(&merged).len() > 2, "{merged}");
    eprintln!("{:.1} s in all", start.elapsed().as_secs_f64());
}

#[test]
fn a_failing_task_fails_its_slurm_element_and_sweep_run_finishes_it() {
    if !cluster() {
        return;
    }
    let start = Instant::now();
    let root = tempfile::tempdir().unwrap();
    let reference = local_reference(root.path());
    let dir = plan_small(root.path(), "fail", &["--per-element", "4"]);
    let d = dir.to_str().unwrap();
    // Task t000000 (element 0) cannot write its run folder: a file is in its place.
    let blocked = dir.join("runs/t000000");
    std::fs::write(&blocked, "not a folder").unwrap();
    let (id, code) = submit(&dir);
    assert_eq!(code, Some(1), "job {id}: sbatch --wait gives the highest exit code of the elements");
    let states = element_states(&id, 3);
    let expected: BTreeMap<usize, String> =
        [(0, "FAILED"), (1, "COMPLETED"), (2, "COMPLETED")].into_iter().map(|(i, s)| (i, s.to_owned())).collect();
    assert_eq!(states, expected, "job {id}");
    // The element's other tasks ran; status names the failure and its log.
    let o = ripples(&["sweep", "status", d]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = text(&o);
    let log = dir.join("logs/t000000.log");
    assert!(out.contains("11 done, 1 failed, 0 missing"), "{out}");
    assert!(out.contains(&format!("t000000: exit status 2: error: {}", blocked.display())), "{out}");
    assert!(out.contains(&format!("log: {}", log.display())), "{out}");
    assert!(out.contains("merge: would write 11 of 12 rows with --partial"), "{out}");
    let element_log = std::fs::read_to_string(dir.join(format!("logs/slurm-{id}_0.out"))).unwrap();
    assert!(element_log.contains("t000000: exit status 2") && element_log.contains("t000001: exit status 0"));
    // Fixed, the rest runs here.
    std::fs::remove_file(&blocked).unwrap();
    let out = ok(&ripples(&["sweep", "run", d]));
    assert!(out.contains("ran 1, skipped 11"), "{out}");
    assert_eq!(merge(&dir), reference);
    eprintln!("{:.1} s in all", start.elapsed().as_secs_f64());
}
