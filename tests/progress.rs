//! Progress in plain logs: without a terminal, one line per finished law,
//! task or case on stderr, with its count and its time; none with
//! `--quiet`; the summary line counts findings.

use crate::common::process::{SMALL, err, ok, plan, ripples};

/// The `[k/n] …` lines of stderr.
fn progress_lines(stderr: &str) -> Vec<String> {
    stderr.lines().filter(|l| l.starts_with('[') && l.contains("] ")).map(str::to_owned).collect()
}

#[test]
fn a_sweep_run_without_a_terminal_logs_one_line_per_task() {
    let root = tempfile::tempdir().unwrap();
    let sweep = root.path().join("small.yaml");
    std::fs::write(&sweep, SMALL).unwrap();
    let dir = plan(root.path(), &sweep, "s", &[]);
    let d = dir.to_str().unwrap();
    let o = ripples(&["sweep", "run", d]);
    ok(&o);
    let lines = progress_lines(&err(&o));
    assert_eq!(lines.len(), 12, "{lines:?}");
    for id in 0..12 {
        let line = lines.iter().find(|l| l.contains(&format!("] t{id:06}: "))).unwrap_or_else(|| panic!("{lines:?}"));
        assert!(
            line.starts_with("[") && line.contains("/12] ") && line.contains(": ran (") && line.ends_with(" s)"),
            "{line}"
        );
    }
    let o = ripples(&["sweep", "run", d]);
    assert!(progress_lines(&err(&o)).iter().all(|l| l.contains(": already done (")), "{}", err(&o));
    let o = ripples(&["sweep", "run", d, "--quiet"]);
    assert!(progress_lines(&err(&o)).is_empty(), "{}", err(&o));
}

#[test]
fn verify_logs_each_law_and_its_summary_counts_findings() {
    let o = ripples(&["verify", "--law", "deposition,collisions"]);
    let out = ok(&o);
    let lines = progress_lines(&err(&o));
    assert_eq!(lines.len(), 2, "{}", err(&o));
    assert!(lines[0].starts_with("[1/2] deposition-length: 5 rows: "), "{lines:?}");
    assert!(lines[1].starts_with("[2/2] collisions: ") && lines[1].ends_with(" s)"), "{lines:?}");
    let summary = out.lines().last().unwrap();
    let findings = out.lines().filter(|l| l.starts_with("finding ")).count();
    assert!(summary.contains(&format!(" {findings} findings, ")), "{summary}");
    assert!(
        summary.contains(" failed, ") && summary.contains(" undetermined, ") && summary.contains(" findings, "),
        "{summary}"
    );
    let o = ripples(&["verify", "--law", "deposition", "--quiet"]);
    assert!(progress_lines(&err(&o)).is_empty(), "{}", err(&o));
}

#[test]
fn a_conformance_check_logs_one_line_per_case() {
    let root = tempfile::tempdir().unwrap();
    let kit = root.path().join("kit");
    ok(&ripples(&["conform", "kit", "--out", kit.to_str().unwrap()]));
    let k = kit.to_str().unwrap();
    let o = ripples(&["conform", "check", k, "--engine", "--tiers", "exact"]);
    ok(&o);
    let lines = progress_lines(&err(&o));
    assert_eq!(lines.len(), 19, "{}", err(&o));
    assert!(lines.iter().all(|l| l.contains("/19] exact-") && l.contains(": exact, 1 replica: equal (")), "{lines:?}");
    let o = ripples(&["conform", "check", k, "--engine", "--tiers", "exact", "--quiet"]);
    assert!(progress_lines(&err(&o)).is_empty(), "{}", err(&o));
}
