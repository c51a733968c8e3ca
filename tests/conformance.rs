//! The conformance kit: it passes this engine, catches every planted
//! defect in the tier documented for it, reproduces its reference tables,
//! and reads outside programs' files strictly, failing the case — not the
//! kit — on bad output.

use crate::common::process::{BIN, err, ok, ripples, text};
use ripples::conformance::Tier;
use ripples::conformance::subject::Defect;
use ripples::kit::check::{Options, Subject, check};
use ripples::kit::{self, KitCase};
use std::path::Path;

fn cases() -> Vec<KitCase> {
    kit::cases::all().unwrap()
}

fn of_tiers(tiers: &[Tier]) -> Vec<KitCase> {
    cases().into_iter().filter(|c| tiers.contains(&c.case.tier)).collect()
}

const OPT: Options = Options { statistical: 200, seed_base: 1, threads: 2 };

/// The whole kit against this engine at 200 replicas per statistical case.
#[test]
fn the_kit_passes_this_engine() {
    let all = cases();
    let o = check(&all, &Subject::Engine(None), &OPT, &mut |_, _| {}).unwrap();
    let failed: Vec<String> =
        o.results.iter().filter(|r| !r.passed()).map(|r| format!("{}: {:?}", r.case, r.failure)).collect();
    assert!(o.passed, "{failed:?}");
    assert_eq!(o.results.len(), all.len());
}

/// Every planted defect fails the deterministic tiers, except `β` not
/// divided by `R`, which no deterministic case can see (every probability
/// there is 0 or 1) and which the first-step tier catches.
#[test]
fn every_planted_defect_fails_the_exact_or_first_step_tier() {
    let quick = of_tiers(&[Tier::Exact, Tier::FirstStep]);
    for d in Defect::all() {
        let o = check(&quick, &Subject::Engine(Some(d)), &OPT, &mut |_, _| {}).unwrap();
        assert!(!o.passed, "{} passed the exact and first-step tiers", d.name());
        let exact_failed = o.results.iter().any(|r| r.tier == Tier::Exact && !r.passed());
        assert_eq!(exact_failed, d != Defect::UnscaledBeta, "{}: the exact tier", d.name());
    }
}

/// The statistical tier on its own catches a wrong order and a wrong
/// exponent at 200 replicas.
#[test]
fn the_statistical_tier_catches_a_wrong_order_and_a_wrong_exponent() {
    let one: Vec<KitCase> = cases().into_iter().filter(|c| c.name() == "statistical-synchronous").collect();
    for d in [Defect::SweepForSynchronous, Defect::UnscaledBeta] {
        let o = check(&one, &Subject::Engine(Some(d)), &OPT, &mut |_, _| {}).unwrap();
        assert!(!o.passed, "{}", d.name());
        assert!(o.results[0].failure.is_none(), "a statistical failure, not a deterministic one");
    }
}

/// Two blocks of every statistical reference (the first and the last 100
/// replicas) regenerated now give the digests the reference was made with.
#[test]
fn regenerated_reference_blocks_reproduce_their_digests() {
    use ripples::kit::reference::{BLOCK, REPLICAS, block_digest, bundled_block, replica_values};
    let last = REPLICAS / BLOCK - 1;
    for c in of_tiers(&[Tier::Statistical]) {
        for b in [0, last] {
            let values: Vec<Vec<f64>> = (b * BLOCK..(b + 1) * BLOCK).map(|r| replica_values(&c, r)).collect();
            assert_eq!(Some(block_digest(&values)), bundled_block(c.name(), b), "{} block {b}", c.name());
        }
        // And the bundled moments are those of a reference of REPLICAS.
        let points = ripples::kit::reference::bundled(&c).unwrap();
        assert!(points.iter().all(|p| p.moments.n == REPLICAS as u64), "{}", c.name());
    }
}

/// A kit folder with a few cases' results written by this engine through
/// the protocol (`conform run`).
fn kit_with_results(root: &Path, names: &[&str], replicas: usize) -> (String, String) {
    let kit_dir = root.join("kit");
    ok(&ripples(&["conform", "kit", "--out", kit_dir.to_str().unwrap()]));
    let results = root.join("results");
    for c in cases().iter().filter(|c| names.contains(&c.name())) {
        let n = kit::replicas(c.case.tier, replicas);
        std::fs::create_dir_all(results.join(c.name())).unwrap();
        for seed in 1..=n as u64 {
            let case = kit_dir.join("cases").join(c.name());
            let out = results.join(c.name()).join(format!("{seed}.csv"));
            ok(&ripples(&["conform", "run", case.to_str().unwrap(), &seed.to_string(), out.to_str().unwrap()]));
        }
    }
    (kit_dir.display().to_string(), results.display().to_string())
}

const FEW: [&str; 3] = ["exact-odd-window", "first-step-erosion", "statistical-sca"];

fn check_results(kit_dir: &str, results: &str, extra: &[&str]) -> std::process::Output {
    let mut args =
        vec!["conform", "check", kit_dir, results, "--cases", "exact-odd-window,first-step-erosion,statistical-sca"];
    args.extend_from_slice(&["--replicas", "20"]);
    args.extend_from_slice(extra);
    ripples(&args)
}

#[test]
fn results_written_through_the_protocol_pass_and_broken_files_fail_their_case() {
    let root = tempfile::tempdir().unwrap();
    let (kit_dir, results) = kit_with_results(root.path(), &FEW, 20);
    let out = ok(&check_results(&kit_dir, &results, &[]));
    assert!(
        out.contains("conformance: pass: 3 of 3 cases passed (1 exact, 1 first-step, 1 statistical; 31 not run)"),
        "{out}"
    );
    let file = |case: &str, seed: u64| Path::new(&results).join(case).join(format!("{seed}.csv"));
    let damage = |case: &str, seed: u64, f: &dyn Fn(&str) -> String| {
        let p = file(case, seed);
        let old = std::fs::read_to_string(&p).unwrap();
        std::fs::write(&p, f(&old)).unwrap();
        old
    };
    // Each damage fails its case with the replica, the file and the line.
    type Damage = Box<dyn Fn(&str) -> String>;
    let wrong: Vec<(&str, u64, Damage, &str)> = vec![
        (
            "statistical-sca",
            7,
            Box::new(|t: &str| t.replacen("step,site,height,flowing", "step,site,h,n", 1)),
            "line 1: expected the header",
        ),
        (
            "statistical-sca",
            3,
            Box::new(|t: &str| t.lines().filter(|l| !l.starts_with("400,")).map(|l| format!("{l}\n")).collect()),
            "no record of step 400",
        ),
        ("exact-odd-window", 1, Box::new(|t: &str| t.replacen("\n5,3,", "\n5,3,-", 1)), "negative height -"),
        ("first-step-erosion", 2, Box::new(|t: &str| t.replacen("\n1,0,", "\n1,0,9", 1)), "mass not conserved"),
        ("first-step-erosion", 4, Box::new(|t: &str| t.replacen("\n1,5,", "\n1,5,0,", 1)), "5 fields, expected 4"),
    ];
    for (case, seed, f, want) in wrong {
        let old = damage(case, seed, &*f);
        let o = check_results(&kit_dir, &results, &[]);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        let row = String::from_utf8_lossy(&o.stdout).lines().find(|l| l.contains(case)).unwrap_or_default().to_owned();
        let r = seed - 1;
        assert!(row.contains("FAIL") && row.contains(&format!("replica {r} (seed {seed})")), "{row}");
        assert!(row.contains(&format!("{seed}.csv")) && row.contains(want), "{want}: {row}");
        std::fs::write(file(case, seed), old).unwrap();
    }
    std::fs::remove_file(file("statistical-sca", 20)).unwrap();
    let o = check_results(&kit_dir, &results, &[]);
    assert!(text(&o).contains("replica 19 (seed 20)") && text(&o).contains("the file is missing"), "{}", text(&o));
}

#[test]
fn an_outside_program_runs_per_replica_or_per_batch_and_a_defect_is_named() {
    let root = tempfile::tempdir().unwrap();
    let kit_dir = root.path().join("kit");
    ok(&ripples(&["conform", "kit", "--out", kit_dir.to_str().unwrap()]));
    let k = kit_dir.to_str().unwrap();
    let single = format!("{BIN} conform run {{case}} {{seed}} {{out}}");
    let few = "exact-hop,first-step-deposition,statistical-random";
    let out = ok(&ripples(&["conform", "check", k, "--exec", &single, "--cases", few, "--replicas", "30"]));
    assert!(out.contains("conformance: pass: 3 of 3 cases passed"), "{out}");
    // A batch per run: a script that writes every seed's file.
    let script = root.path().join("batch.sh");
    std::fs::write(
        &script,
        format!("#!/bin/sh\ncase=$1; dir=$3\nfor s in $(echo $2 | tr , ' '); do {BIN} conform run \"$case\" $s \"$dir/$s.csv\" || exit 1; done\n"),
    )
    .unwrap();
    let batch = format!("sh {} {{case}} {{seeds}} {{outdir}}", script.display());
    let out =
        ok(&ripples(&["conform", "check", k, "--exec", &batch, "--cases", few, "--replicas", "30", "--jobs", "2"]));
    assert!(out.contains("conformance: pass: 3 of 3 cases passed"), "{out}");
    // A planted defect: the exact case names the first differing step.
    let wrong = format!("{BIN} conform run {{case}} {{seed}} {{out}} --defect double-hop");
    let o = ripples(&["conform", "check", k, "--exec", &wrong, "--cases", "exact-hop"]);
    assert_eq!(o.status.code(), Some(1));
    // No grain flows before the first erosion, so the hops differ from step 2.
    assert!(text(&o).contains("replica 0: step 2: ") && text(&o).contains("sites differ"), "{}", text(&o));
    // A crash of the program fails its case, with the end of its output.
    let crash = "echo 'segmentation fault (simulated)' >&2; exit 139 # {case} {seed} {out}";
    let o = ripples(&["conform", "check", k, "--exec", crash, "--cases", "exact-hop"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("exited with status 139: segmentation fault (simulated)"), "{}", text(&o));
}

#[test]
fn the_reports_carry_every_case_once_and_skip_those_not_run() {
    let root = tempfile::tempdir().unwrap();
    let kit_dir = root.path().join("kit");
    ok(&ripples(&["conform", "kit", "--out", kit_dir.to_str().unwrap()]));
    let (json, junit) = (root.path().join("c.json"), root.path().join("c.xml"));
    let o = ripples(&[
        "conform",
        "check",
        kit_dir.to_str().unwrap(),
        "--engine",
        "--defect",
        "double-hop",
        "--tiers",
        "exact",
        "--json",
        json.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(doc["kind"], "ripples-conform");
    assert_eq!(doc["result"], "fail");
    let rows = doc["cases"].as_array().unwrap();
    assert_eq!(rows.len() + doc["not_run"].as_array().unwrap().len(), cases().len());
    assert!(rows.iter().all(|r| r["tier"] == "exact"));
    assert!(rows.iter().any(|r| r["verdict"] == "fail" && r["failure"].as_str().unwrap().contains("sites differ")));
    crate::common::process::junit_consumer_agrees(&junit, &json);
    let x = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(x.matches("<testcase ").count(), cases().len());
    assert_eq!(x.matches("<skipped ").count(), doc["not_run"].as_array().unwrap().len());
    let mut names: Vec<&str> = x
        .lines()
        .filter(|l| l.starts_with("<testcase "))
        .filter_map(|l| l.split(" name=\"").nth(1).and_then(|r| r.split('"').next()))
        .collect();
    assert_eq!(names.len(), cases().len());
    let n = names.len();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), n, "test case names repeat");
}

#[test]
fn a_changed_or_foreign_kit_is_refused_before_anything_runs() {
    let root = tempfile::tempdir().unwrap();
    let kit_dir = root.path().join("kit");
    ok(&ripples(&["conform", "kit", "--out", kit_dir.to_str().unwrap()]));
    let scene = kit_dir.join("cases/exact-hop/scene.yaml");
    let text0 = std::fs::read_to_string(&scene).unwrap();
    std::fs::write(&scene, text0.replace("hop: 3", "hop: 2")).unwrap();
    let o = ripples(&["conform", "check", kit_dir.to_str().unwrap(), "--engine", "--cases", "exact-hop"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err(&o).contains("cases/exact-hop/scene.yaml") && err(&o).contains("differs from this build's kit"),
        "{}",
        err(&o)
    );
    let o = ripples(&["conform", "check", root.path().to_str().unwrap(), "--engine"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("holds no kit.json"), "{}", err(&o));
}

#[test]
fn bad_arguments_name_what_is_allowed() {
    let root = tempfile::tempdir().unwrap();
    let kit_dir = root.path().join("kit");
    ok(&ripples(&["conform", "kit", "--out", kit_dir.to_str().unwrap()]));
    let k = kit_dir.to_str().unwrap();
    for (args, want) in [
        (vec!["--engine", "--cases", "exact-hopp"], "--cases: \"exact-hopp\" is not one; allowed: exact-synchronous"),
        (vec!["--engine", "--models", "bfss"], "allowed: bfs, nishimori_ouchi, sca"),
        (vec!["--engine", "--tiers", "exakt"], "allowed: exact, first-step, statistical"),
        (vec!["--exec", "prog {case} {sead} {out}"], "unknown placeholder {sead}"),
        (vec!["--engine", "--replicas", "1"], "at least 2"),
        (vec![], "say what to check"),
    ] {
        let mut a = vec!["conform", "check", k];
        a.extend(args);
        let o = ripples(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", text(&o));
        assert!(err(&o).contains(want), "{a:?}: {}", err(&o));
    }
    let o = ripples(&["conform", "check", k, "--engine", "--defect", "nope"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("allowed: flip-shift"), "{}", err(&o));
}

/// docs/conformance.md describes every case by its name.
#[test]
fn the_docs_name_every_case() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/conformance.md")).unwrap();
    let missing: Vec<String> = cases().iter().map(|c| format!("`{}`", c.name())).filter(|n| !doc.contains(n)).collect();
    assert!(missing.is_empty(), "docs/conformance.md does not name {missing:?}");
}

/// `--plots` draws every failing statistical case, and no other.
#[test]
fn a_failing_statistical_case_gets_a_figure() {
    let root = tempfile::tempdir().unwrap();
    let kit_dir = root.path().join("kit");
    ok(&ripples(&["conform", "kit", "--out", kit_dir.to_str().unwrap()]));
    let plots = root.path().join("plots");
    let o = ripples(&[
        "conform",
        "check",
        kit_dir.to_str().unwrap(),
        "--engine",
        "--defect",
        "unscaled-beta",
        "--cases",
        "statistical-synchronous,statistical-sca,exact-hop",
        "--replicas",
        "50",
        "--plots",
        plots.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let mut drawn: Vec<String> =
        std::fs::read_dir(&plots).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    drawn.sort();
    assert_eq!(drawn, ["statistical-synchronous.png"], "{}", text(&o));
    let png = std::fs::read(plots.join("statistical-synchronous.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);
}

/// `--plan-only` makes the check a sweep: `sweep run` runs its tasks,
/// `sweep merge` judges their files as one check would — and refuses a file
/// changed after its task wrote it.
#[test]
fn a_check_runs_as_a_sweep_and_its_merge_verifies_every_file() {
    let root = tempfile::tempdir().unwrap();
    let kit_dir = root.path().join("kit");
    ok(&ripples(&["conform", "kit", "--out", kit_dir.to_str().unwrap()]));
    let plan = root.path().join("plan");
    let cmd = format!("{BIN} conform run {{case}} {{seed}} {{out}}");
    let k = kit_dir.to_str().unwrap();
    let p = plan.to_str().unwrap();
    let cases = "exact-wide-window,first-step-deposition-ascending,statistical-nishimori-ouchi";
    let out =
        ok(&ripples(&["conform", "check", k, "--exec", &cmd, "--cases", cases, "--replicas", "120", "--plan-only", p]));
    assert!(out.contains("planned 4 tasks of conform"), "{out}");
    ok(&ripples(&["sweep", "run", p]));
    let out = ok(&ripples(&["sweep", "merge", p]));
    assert!(out.contains("conformance: pass: 3 of 3 cases passed"), "{out}");
    let doc: serde_json::Value = serde_json::from_slice(&std::fs::read(plan.join("conform.json")).unwrap()).unwrap();
    assert_eq!(doc["replicas"]["statistical"], 120);
    assert_eq!(doc["result"], "pass");
    // One height changed in a task's file after the task sealed it.
    let f = plan.join("runs/t000003/101.csv");
    let csv = std::fs::read_to_string(&f).unwrap();
    std::fs::write(&f, csv.replacen("\n0,0,", "\n0,0,1", 1)).unwrap();
    let o = ripples(&["sweep", "merge", p]);
    assert_ne!(o.status.code(), Some(0));
    assert!(text(&o).contains("101.csv"), "{}", text(&o));

    // A program that writes garbage for one case: its task records the
    // failure, and the merge fails that case alone.
    let broken = root.path().join("broken");
    let b = broken.to_str().unwrap();
    let cmd =
        format!("case {{case}} in *wide*) echo bad > {{out}};; *) {BIN} conform run {{case}} {{seed}} {{out}};; esac");
    ok(&ripples(&["conform", "check", k, "--exec", &cmd, "--cases", "exact-wide-window,exact-hop", "--plan-only", b]));
    ok(&ripples(&["sweep", "run", b]));
    let o = ripples(&["sweep", "merge", b]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let out = text(&o);
    let row = |name: &str| out.lines().find(|l| l.contains(name)).unwrap_or_default().to_owned();
    assert!(row("exact-wide-window").contains("FAIL") && row("exact-wide-window").contains("found \"bad\""), "{out}");
    assert!(row("exact-hop ").contains("pass"), "{out}");
}
