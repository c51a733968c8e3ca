//! Running the `ripples` binary from a test, and whether the external
//! runners (Slurm, GNU parallel, the loopback sshd) must be there.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const BIN: &str = env!("CARGO_BIN_EXE_ripples");

pub fn ripples(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run ripples")
}

/// stdout of a run that must have succeeded.
pub fn ok(o: &Output) -> String {
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "exit {:?}\nstdout: {out}\nstderr: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

pub fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// stdout then stderr.
pub fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// Whether tests of the external runners must run rather than skip: with
/// `CI=true` (as `.ci/run` runs, after starting them), the slow tier
/// (`RIPPLES_SLOW_TESTS=1`: everything runs) or
/// `RIPPLES_REQUIRE_RUNNERS=1`. A hosted pipeline that sets `CI=true`
/// without providing them sets `RIPPLES_REQUIRE_RUNNERS=0`.
pub fn runners_required() -> bool {
    match std::env::var("RIPPLES_REQUIRE_RUNNERS").as_deref() {
        Ok("1") => true,
        Ok("0") => false,
        _ => std::env::var("CI").is_ok_and(|v| v == "true") || slow_tier_on(),
    }
}

/// The switch of the slow tier: `RIPPLES_SLOW_TESTS=1`.
pub const SLOW_TIER: &str = "RIPPLES_SLOW_TESTS";

fn slow_tier_on() -> bool {
    std::env::var(SLOW_TIER).is_ok_and(|v| v == "1")
}

/// Whether a test of the slow tier runs (`RIPPLES_SLOW_TESTS=1`, as
/// `.ci/run` sets). Without it the test says on stderr that it was skipped
/// and how to run it (`--nocapture` shows it), and returns: the README's
/// test command stays within minutes, and CI still runs everything.
pub fn slow_tier(what: &str) -> bool {
    let on = slow_tier_on();
    if !on {
        eprintln!("skipped (slow tier, {what}): run with {SLOW_TIER}=1");
    }
    on
}

/// `ripples sweep plan SWEEP --out ROOT/NAME EXTRA…`: the sweep folder.
pub fn plan(root: &Path, sweep: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let dir = root.join(name);
    let mut args = vec!["sweep", "plan", sweep.to_str().unwrap(), "--out", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    ok(&ripples(&args));
    dir
}

/// `ripples sweep merge DIR`: the bytes of `merged.csv` and `summary.csv`.
pub fn merge(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    ok(&ripples(&["sweep", "merge", dir.to_str().unwrap()]));
    (std::fs::read(dir.join("merged.csv")).unwrap(), std::fs::read(dir.join("summary.csv")).unwrap())
}

/// 2 shifts × 2 orders × 3 seeds = 12 small tasks (milliseconds each).
pub const SMALL: &str = "name: small
scene: sigma-evolution
set: { steps: 300, lattice.sites: 256 }
axes:
  model.shift: [2, 8]
  update.order: [synchronous, ascending]
seeds: { from: 5, count: 3 }
keep: { quantities: [sigma, h_max], every: 50, from_step: 200 }
";

/// Hold a JUnit file against its JSON document with a real JUnit consumer
/// (`ci/junit_check.py`, junitparser in the environment of
/// `ci/python-env`, or the python in `RIPPLES_CI_PYTHON`): the counts a
/// dashboard shows, findings skipped, names ASCII and unique. Skips with a
/// note where that environment is missing, unless the runners are required.
pub fn junit_consumer_agrees(xml: &Path, json: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let python = std::env::var_os("RIPPLES_CI_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/ci-venv/bin/python"));
    let has = Command::new(&python).args(["-c", "import junitparser"]).output().is_ok_and(|o| o.status.success());
    if !has {
        assert!(!runners_required(), "{}: no junitparser; make it with ci/python-env", python.display());
        eprintln!("skipped the JUnit consumer: {} has no junitparser (ci/python-env makes it)", python.display());
        return;
    }
    let o = Command::new(&python).arg(root.join("ci/junit_check.py")).arg(xml).arg(json).output().unwrap();
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
}
