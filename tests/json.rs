//! Machine-readable outputs through the binary: `verify --json` and
//! `--junit`, `compare --json` and `--csv` (orders and `--models`) say the
//! same numbers as the printed tables (parsed here, to the digits printed),
//! and every table of means follows the one rule for undetermined values
//! (docs/json.md): a statistic over the determined replicas with `_n`
//! beside it, an interval only for n ≥ 2, never a mean of none.

use serde_json::Value;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_ripples");

struct Out {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Run `ripples ARGS` in `cwd`, killed after `limit`.
fn ripples_in(cwd: &Path, args: &[&str], limit: Duration) -> Out {
    let logs = tempfile::tempdir().unwrap();
    let (o, e) = (logs.path().join("out"), logs.path().join("err"));
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&o).unwrap())
        .stderr(std::fs::File::create(&e).unwrap())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
    Out { code: status.code(), stdout: read(&o), stderr: read(&e) }
}

fn ok(cwd: &Path, args: &[&str], limit: Duration) -> String {
    let o = ripples_in(cwd, args, limit);
    assert_eq!(o.code, Some(0), "ripples {args:?}\nstdout: {}\nstderr: {}", o.stdout, o.stderr);
    o.stdout
}

fn json_file(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A printed number and half a unit of its last digit (`NaN` reads as NaN).
fn printed(tok: &str) -> (f64, f64) {
    let t = tok.trim_end_matches([',', ']', ';', ')', ':', '%']).trim_start_matches(['[', '(', '+']);
    let x: f64 = t.parse().unwrap_or_else(|_| panic!("not a number: {tok:?}"));
    let (mantissa, exp) = match t.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap()),
        None => (t, 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    (x, 0.5 * 10f64.powi(exp - decimals))
}

/// `json` is what `tok` prints, to its digits.
fn same(json: &Value, tok: &str) -> bool {
    let (x, tol) = printed(tok);
    match json.as_f64() {
        None => json.is_null() && x.is_nan(),
        Some(v) => (v - x).abs() <= tol * (1.0 + 1e-9) + 1e-300,
    }
}

// ---------------------------------------------------------------------------
// verify

struct TableRow {
    verdict: String,
    law: String,
    regime: String,
    measured: String,
    expected: String,
}

fn verify_table(stdout: &str) -> Vec<TableRow> {
    let mut rows: Vec<TableRow> = Vec::new();
    for line in stdout.lines() {
        let t = line.trim_start();
        if let Some(m) = t.strip_prefix("measured: ") {
            rows.last_mut().unwrap().measured = m.to_owned();
        } else if let Some(e) = t.strip_prefix("expected: ") {
            rows.last_mut().unwrap().expected = e.to_owned();
        } else if !line.starts_with(' ')
            && !line.starts_with("report: ")
            && !line.split(' ').nth(1).is_some_and(|w| w.starts_with("rows"))
            && !line.is_empty()
        {
            let mut parts = line.splitn(2, ' ');
            let verdict = parts.next().unwrap().to_owned();
            let rest = parts.next().unwrap().trim_start();
            let (law, regime) = rest.split_once(' ').unwrap();
            rows.push(TableRow {
                verdict,
                law: law.to_owned(),
                regime: regime.trim_start().to_owned(),
                measured: String::new(),
                expected: String::new(),
            });
        }
    }
    rows
}

/// Every parameter of a JSON row is printed in its measured text, as
/// `name value [lo, hi]`, to the digits printed.
fn check_params(row: &Value, measured: &str) {
    for p in row["params"].as_array().unwrap() {
        let name = p["name"].as_str().unwrap();
        let needle = format!("{name} ");
        let found = measured.match_indices(&needle).any(|(i, _)| {
            let before = measured[..i].chars().last();
            if !matches!(before, None | Some(' ' | '(' | ';')) {
                return false;
            }
            let toks: Vec<&str> = measured[i + needle.len()..].split_whitespace().collect();
            let Some(v) = toks.first() else { return false };
            if printed_ok(v).is_none() || !same(&p["value"], v) {
                return false;
            }
            match toks.get(1).filter(|t| t.starts_with('[')) {
                Some(lo) => toks.get(2).is_some_and(|hi| same(&p["lo"], lo) && same(&p["hi"], hi)),
                None => p["lo"].is_null() && p["hi"].is_null(),
            }
        });
        assert!(found, "parameter {p} is not printed as such in {measured:?}");
    }
}

fn printed_ok(tok: &str) -> Option<()> {
    let t = tok.trim_end_matches([',', ']', ';', ')', ':', '%']).trim_start_matches(['[', '(', '+']);
    t.parse::<f64>().ok().map(|_| ())
}

/// The verdict is what the checks say (fail before finding), and every
/// check reads parameters the row has.
fn check_verdict(row: &Value) {
    let verdict = row["verdict"].as_str().unwrap();
    let checks = row["checks"].as_array().unwrap();
    assert!(!checks.is_empty(), "a row without checks: {row}");
    if verdict == "undetermined" {
        assert!(!row["reason"].as_str().unwrap().is_empty());
        return;
    }
    let names: Vec<&str> = row["params"].as_array().unwrap().iter().map(|p| p["name"].as_str().unwrap()).collect();
    let broken = |on: &str| checks.iter().any(|c| c["on_failure"] == on && c["holds"] == false);
    let want = if broken("fail") {
        "fail"
    } else if broken("finding") {
        "finding"
    } else {
        "pass"
    };
    assert_eq!(verdict, want, "{row}");
    for c in checks {
        if c["holds"] == true {
            for p in c["params"].as_array().unwrap() {
                assert!(names.contains(&p.as_str().unwrap()), "check {c} reads a parameter the row lacks: {row}");
            }
        }
    }
}

fn check_verify_outputs(stdout: &str, json: &Value, junit: &str, threads: u64) {
    let table = verify_table(stdout);
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), table.len(), "{stdout}");
    assert!(!rows.is_empty());
    for (r, t) in rows.iter().zip(&table) {
        let key = match t.verdict.as_str() {
            "FAIL" => "fail",
            "UNDETERMINED" => "undetermined",
            v => v,
        };
        assert_eq!(r["verdict"], key);
        assert_eq!(r["law"], t.law.as_str());
        assert_eq!(r["regime"], t.regime.as_str());
        assert_eq!(r["measured"], t.measured.as_str());
        assert_eq!(r["expected"], t.expected.as_str());
        assert!(["bfs", "nishimori_ouchi", "sca"].contains(&r["model"].as_str().unwrap()));
        assert!(r["seconds"].as_f64().unwrap() >= 0.0);
        assert!(!r["seeds"].as_array().unwrap().is_empty(), "{r}");
        check_params(r, &t.measured);
        check_verdict(r);
    }
    let fails = rows.iter().filter(|r| r["verdict"] == "fail" || r["verdict"] == "undetermined").count();
    assert_eq!(json["result"], if fails == 0 { "pass" } else { "fail" });
    assert_eq!(json["counts"]["rows"], rows.len());
    assert!(
        json["provenance"]["git_commit"].is_string() && json["provenance"]["threads"] == threads,
        "{}",
        json["provenance"]
    );
    // JUnit: a time on every case, a timestamp on the suite, the measured
    // row in each case's output, provenance as properties.
    let cases: Vec<&str> = junit.lines().filter(|l| l.starts_with("<testcase ")).collect();
    assert_eq!(cases.len(), rows.len());
    assert!(cases.iter().all(|c| c.contains(" time=\"")), "{junit}");
    let suite = junit.lines().find(|l| l.starts_with("<testsuite ")).unwrap();
    assert!(suite.contains(" timestamp=\"") && suite.contains(" time=\""), "{suite}");
    assert!(junit.contains("<property name=\"provenance.git_commit\""), "{junit}");
    assert_eq!(junit.matches("<system-out>").count(), rows.len());
    assert!(junit.contains(&format!("measured {}", table[0].measured.replace('<', "&lt;").replace('>', "&gt;"))));
}

/// The CI suite itself (`--quick`, every law), with `--json` and `--junit`.
#[test]
fn verify_quick_json_and_junit_say_what_the_table_prints() {
    let dir = tempfile::tempdir().unwrap();
    let (v, j) = (dir.path().join("v.json"), dir.path().join("j.xml"));
    let o = ripples_in(
        dir.path(),
        &[
            "verify",
            "--quick",
            "--threads",
            "2",
            "--json",
            v.to_str().unwrap(),
            "--junit",
            j.to_str().unwrap(),
            "--report",
            dir.path().join("report").to_str().unwrap(),
        ],
        Duration::from_secs(600),
    );
    assert!(o.code == Some(0) || o.code == Some(1), "{}\n{}", o.stdout, o.stderr);
    let json = json_file(&v);
    assert_eq!(json["mode"], "quick");
    assert_eq!(json["laws"].as_array().unwrap().len(), 8, "every law");
    check_verify_outputs(&o.stdout, &json, &std::fs::read_to_string(&j).unwrap(), 2);
    crate::common::process::junit_consumer_agrees(&j, &v);
    // The report folder holds the same files, and a row per JSON row, by
    // its key (the JUnit name), with the figures it names.
    let report = dir.path().join("report");
    assert_eq!(json_file(&report.join("verify.json")), json);
    assert_eq!(std::fs::read(report.join("verify.xml")).unwrap(), std::fs::read(&j).unwrap());
    let html = std::fs::read_to_string(report.join("index.html")).unwrap();
    let xml = std::fs::read_to_string(&j).unwrap();
    let rows = json["rows"].as_array().unwrap();
    let mut keys = std::collections::HashSet::new();
    for r in rows {
        let key = r["key"].as_str().unwrap();
        assert!(keys.insert(key), "key {key:?} twice");
        // JUnit escapes no apostrophe; the page escapes as html::escape does.
        let attr = key.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;");
        assert!(xml.contains(&format!("name=\"{attr}\"")), "no test case named {key:?}");
        let verdict = r["verdict"].as_str().unwrap();
        let html_attr = ripples::report::html::escape(key);
        assert!(html.contains(&format!("data-key=\"{html_attr}\" data-verdict=\"{verdict}\"")), "row {key:?}");
    }
    let images: Vec<&str> = html.split("<img src=\"").skip(1).map(|x| &x[..x.find('"').unwrap()]).collect();
    let determined = rows.iter().filter(|r| r["verdict"] != "undetermined").count();
    assert_eq!(images.len(), determined, "a figure for every row with a statistic");
    for f in images {
        assert!(report.join(f).is_file(), "{f}");
    }
}

/// A verify plan merged from its tasks writes the same JSON fields.
#[test]
fn a_merged_verify_plan_writes_verify_json() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan");
    let p = plan.to_str().unwrap();
    let long = Duration::from_secs(120);
    ok(dir.path(), &["verify", "--law", "deposition,collisions", "--plan-only", p], long);
    ok(dir.path(), &["sweep", "run", p, "--jobs", "2"], long);
    let stdout = ok(dir.path(), &["sweep", "merge", p], long);
    let json = json_file(&plan.join("verify.json"));
    assert_eq!(json["rows"].as_array().unwrap().len(), 7, "{json}");
    // The merge itself ran on one thread.
    check_verify_outputs(&stdout, &json, &std::fs::read_to_string(plan.join("junit.xml")).unwrap(), 1);
    crate::common::process::junit_consumer_agrees(&plan.join("junit.xml"), &plan.join("verify.json"));
}

#[test]
fn verify_json_is_refused_with_plan_only_and_checked_before_the_work() {
    let dir = tempfile::tempdir().unwrap();
    let o = ripples_in(
        dir.path(),
        &["verify", "--law", "collisions", "--plan-only", "p", "--json", "v.json"],
        Duration::from_secs(20),
    );
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    let o =
        ripples_in(dir.path(), &["verify", "--law", "collisions", "--json", "no/such/v.json"], Duration::from_secs(20));
    assert_eq!(o.code, Some(2), "{}", o.stderr);
    assert!(o.stdout.is_empty(), "the suite ran: {}", o.stdout);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

// ---------------------------------------------------------------------------
// compare

/// A scene where sigma is undetermined in some replicas: ripples have only
/// begun to form on a small lattice at step 120 (none before step 100).
const PARTIAL: &[&str] = &[
    "--set",
    "lattice.sites=256",
    "--set",
    "steps=120",
    "--set",
    "observe.every=20",
    "--set",
    "observe.quantities=[h_max,sigma,ripples]",
];

/// A printed statistic `mean [lo, hi] n=K` (`n/a n=K`, or no interval),
/// from the front of `toks`; returns it and the tokens after it.
/// A printed statistic: the mean's text, the interval's, and `n`.
type Printed<'a> = (Option<&'a str>, Option<(&'a str, &'a str)>, usize);

fn stat<'a>(toks: &'a [&'a str]) -> (Printed<'a>, &'a [&'a str]) {
    let end = toks.iter().position(|t| t.starts_with("n=")).expect("an n=");
    let n = toks[end][2..].parse().unwrap();
    let mean = (toks[0] != "n/a").then_some(toks[0]);
    let ci = (end == 3).then(|| (toks[1], toks[2]));
    ((mean, ci, n), &toks[end + 1..])
}

/// A JSON summary `{n, mean, lo, hi}` is what the table printed.
fn same_stat(j: &Value, s: Printed, what: &str) {
    assert_eq!(j["n"], s.2, "{what}: {j}");
    match s.0 {
        Some(m) => assert!(same(&j["mean"], m), "{what}: {j} vs {m}"),
        None => assert!(j["mean"].is_null(), "{what}: {j}"),
    }
    match s.1 {
        Some((lo, hi)) => assert!(same(&j["lo"], lo) && same(&j["hi"], hi), "{what}: {j} vs [{lo} {hi}]"),
        None => assert!(j["lo"].is_null() && j["hi"].is_null(), "{what}: {j}"),
    }
}

fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_owned).collect();
    (header, lines.map(|l| l.split(',').map(str::to_owned).collect()).collect())
}

/// A CSV cell is the JSON number exactly (both print the shortest
/// round-trip text); an empty cell is null.
fn same_cell(cell: &str, j: &Value) {
    if cell.is_empty() {
        assert!(j.is_null(), "empty cell, JSON {j}");
    } else {
        assert_eq!(cell.parse::<f64>().unwrap(), j.as_f64().unwrap_or_else(|| panic!("{cell} vs {j}")));
    }
}

/// The one rule, checked on a statistic given the values it summarises.
fn follows_the_rule(values: &[Option<f64>], n: usize, mean: Option<f64>, lo: Option<f64>, hi: Option<f64>) {
    let det: Vec<f64> = values.iter().flatten().copied().collect();
    assert_eq!(n, det.len(), "n counts the determined values {values:?}");
    match det.len() {
        0 => assert!(mean.is_none() && lo.is_none() && hi.is_none(), "a statistic of none: {mean:?}"),
        k => {
            let m = det.iter().sum::<f64>() / k as f64;
            assert!((mean.unwrap() - m).abs() <= 1e-9 * m.abs().max(1.0), "{mean:?} vs {m}");
            assert_eq!(lo.is_some() && hi.is_some(), k >= 2, "an interval exactly for n >= 2: {values:?}");
        }
    }
}

fn parse_opt(s: &str) -> Option<f64> {
    (!s.is_empty()).then(|| s.parse().unwrap())
}

/// `compare` with `--json` and `--csv`: the same numbers as the table. The
/// scene observes ripples and sigma itself; each is compared once (they
/// used to be printed twice).
#[test]
fn compare_prints_the_ripples_and_sigma_blocks_once_and_its_json_and_csv_match_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let (j, c) = (dir.path().join("c.json"), dir.path().join("c.csv"));
    let mut args = vec!["compare", "ripple-evolution", "--replicas", "6", "--orders", "synchronous,random"];
    args.extend(PARTIAL);
    args.extend(["--threads", "2", "--json", j.to_str().unwrap(), "--csv", c.to_str().unwrap()]);
    let stdout = ok(dir.path(), &args, Duration::from_secs(60));
    let names: Vec<&str> = stdout.lines().filter(|l| !l.is_empty() && !l.starts_with(' ')).skip(1).collect();
    assert_eq!(names, ["h_max", "sigma", "ripples", "wavelength", "cost per site-update (this machine, 2 threads):"]);
    let json = json_file(&j);
    assert_eq!(json["observables"], serde_json::json!(["h_max", "sigma", "ripples", "wavelength"]));
    assert_eq!(json["scene"], "ripple-evolution");
    assert_eq!(json["replicas"], 6);
    assert_eq!(json["seeds"].as_array().unwrap().len(), 6);
    assert!(json["provenance"]["git_commit"].is_string());
    let rows = json["rows"].as_array().unwrap();
    let row = |q: &str, o: &str| rows.iter().find(|r| r["observable"] == q && r["order"] == o).unwrap();
    // The text table.
    let mut block = "";
    let mut seen = 0;
    for line in stdout.lines().skip(1) {
        if line.is_empty() {
            continue;
        }
        if !line.starts_with(' ') {
            block = line;
            continue;
        }
        let toks: Vec<&str> = line.split_whitespace().collect();
        if block.starts_with("cost per site-update") {
            let (x, _) = printed(toks[1]);
            assert!((row("h_max", toks[0])["ns_per_site_update"].as_f64().unwrap() - x).abs() <= 0.05 + 1e-9);
            continue;
        }
        let r = row(block, toks[0]);
        let (mean, rest) = stat(&toks[1..]);
        same_stat(&r["mean"], mean, line);
        if rest == ["reference"] {
            assert!(r["versus_reference"].is_null());
        } else {
            assert_eq!(rest[0], "diff", "{line}");
            let v = &r["versus_reference"];
            let (d, rest) = stat(&rest[1..]);
            same_stat(&v["difference"], d, line);
            assert_eq!(v["n"], d.2);
            let p = rest[0].strip_prefix("p=").unwrap().trim_end_matches(';');
            if p == "n/a" {
                assert!(v["p_value"].is_null() && v["note"].is_string(), "{line}");
            } else {
                assert!(same(&v["p_value"], p), "{line}");
            }
            let removed = rest[rest.iter().position(|t| *t == "removed").unwrap() + 1];
            match removed {
                "n/a" => assert!(v["variance_removed"].is_null()),
                pct => {
                    let (x, tol) = printed(pct);
                    assert!((100.0 * v["variance_removed"].as_f64().unwrap() - x).abs() <= tol + 1e-9, "{line}");
                }
            }
        }
        seen += 1;
    }
    assert_eq!(seen, 8, "4 observables x 2 orders: {stdout}");
    // The CSV: the same rows and numbers as the JSON.
    let (header, cells) = csv(&c);
    assert_eq!(
        header.join(","),
        "observable,order,mean_n,mean,mean_lo,mean_hi,diff_n,diff_mean,diff_lo,diff_hi,p_value,variance_removed,ns_per_site_update"
    );
    assert_eq!(cells.len(), 8);
    for cell in &cells {
        let r = row(&cell[0], &cell[1]);
        assert_eq!(cell[2], r["mean"]["n"].to_string());
        for (i, k) in [(3, "mean"), (4, "lo"), (5, "hi")] {
            same_cell(&cell[i], &r["mean"][k]);
        }
        let v = &r["versus_reference"];
        if v.is_null() {
            assert!(cell[6..12].iter().all(String::is_empty), "{cell:?}");
        } else {
            assert_eq!(cell[6], v["difference"]["n"].to_string());
            for (i, k) in [(7, "mean"), (8, "lo"), (9, "hi")] {
                same_cell(&cell[i], &v["difference"][k]);
            }
            same_cell(&cell[10], &v["p_value"]);
            same_cell(&cell[11], &v["variance_removed"]);
        }
        same_cell(&cell[12], &r["ns_per_site_update"]);
    }
}

#[test]
fn compare_models_json_and_csv_match_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let (j, c) = (dir.path().join("m.json"), dir.path().join("m.csv"));
    let mut args = vec!["compare", "ripple-evolution", "--models", "bfs,sca", "--replicas", "6", "--every", "20"];
    args.extend(PARTIAL);
    args.extend(["--threads", "2", "--json", j.to_str().unwrap(), "--csv", c.to_str().unwrap()]);
    let stdout = ok(dir.path(), &args, Duration::from_secs(60));
    let json = json_file(&j);
    assert_eq!(json["replicas"], 6);
    assert_eq!(json["seeds"].as_array().unwrap().len(), 6);
    assert!(json["provenance"]["git_commit"].is_string());
    let rows = json["rows"].as_array().unwrap();
    let row = |q: &str, m: &str, t: u64| {
        rows.iter().find(|r| r["observable"] == q && r["model"] == m && r["step"] == t).unwrap()
    };
    let mut block = "";
    let mut kinds: Vec<String> = Vec::new();
    let mut seen = 0;
    for line in stdout.lines().skip(3) {
        if line.starts_with("sigma") || line.starts_with("h_max") {
            block = if line.starts_with("sigma") { "sigma" } else { "h_max" };
            continue;
        }
        let toks: Vec<&str> = line.split_whitespace().collect();
        if toks.is_empty() {
            continue;
        }
        if toks[0] == "step" {
            kinds = toks[1..].iter().map(|s| s.to_string()).collect();
            continue;
        }
        let t: u64 = toks[0].parse().unwrap();
        let mut rest = &toks[1..];
        for k in &kinds {
            let (s, after) = stat(rest);
            same_stat(&row(block, k, t)["mean"], s, line);
            rest = after;
            seen += 1;
        }
    }
    assert_eq!(seen, 2 * 2 * 7, "2 observables x 2 models x 7 steps: {stdout}");
    let (header, cells) = csv(&c);
    assert_eq!(header.join(","), "observable,model,step,mean_n,mean,mean_lo,mean_hi");
    assert_eq!(cells.len(), rows.len());
    for cell in &cells {
        let r = row(&cell[0], &cell[1], cell[2].parse().unwrap());
        assert_eq!(cell[3], r["mean"]["n"].to_string());
        for (i, k) in [(4, "mean"), (5, "lo"), (6, "hi")] {
            same_cell(&cell[i], &r["mean"][k]);
        }
    }
}

/// The one rule in all four tables, on a scene where sigma is undetermined
/// in some replicas: `ensemble.csv` against its replicas, `summary.csv`
/// against its tasks, and `compare` and `compare --models` (the same
/// replica seeds) against `ensemble.csv`, value for value.
#[test]
fn undetermined_replicas_follow_one_rule_in_ensemble_summary_and_compare() {
    let dir = tempfile::tempdir().unwrap();
    let long = Duration::from_secs(120);
    let out = dir.path().join("ens");
    let mut args = vec!["run", "ripple-evolution", "--out", out.to_str().unwrap(), "--replicas", "6", "--threads", "2"];
    args.extend(PARTIAL);
    ok(dir.path(), &args, long);
    let (eh, erows) = csv(&out.join("ensemble.csv"));
    assert_eq!(eh[..5], ["step", "h_max_n", "h_max_mean", "h_max_lo", "h_max_hi"]);
    let col = |name: &str| eh.iter().position(|h| h == name).unwrap();
    let sig = |r: &Vec<String>| -> (usize, Option<f64>, Option<f64>, Option<f64>) {
        (
            r[col("sigma_n")].parse().unwrap(),
            parse_opt(&r[col("sigma_mean")]),
            parse_opt(&r[col("sigma_lo")]),
            parse_opt(&r[col("sigma_hi")]),
        )
    };
    // Every case of the rule occurs: none, one, some and all replicas.
    let ns: Vec<usize> = erows.iter().map(|r| sig(r).0).collect();
    assert!(ns.contains(&0) && ns.contains(&1) && ns.iter().any(|&n| n > 1 && n < 6), "sigma_n over steps {ns:?}");
    for r in &erows {
        let (n, mean, lo, hi) = sig(r);
        assert_eq!(mean.is_some(), n >= 1, "{r:?}");
        assert_eq!(lo.is_some() && hi.is_some(), n >= 2, "{r:?}");
        assert_eq!(r[col("h_max_n")], "6");
    }
    // The last step against the replicas' own values.
    let (rh, reps) = csv(&out.join("replicas.csv"));
    let sc = rh.iter().position(|h| h == "sigma").unwrap();
    let values: Vec<Option<f64>> = reps.iter().map(|r| parse_opt(&r[sc])).collect();
    let (n, mean, lo, hi) = sig(erows.last().unwrap());
    assert!(values.iter().any(Option::is_none) && n > 1, "the last step is partial: {values:?}");
    follows_the_rule(&values, n, mean, lo, hi);

    // compare (orders): the reference order is the ensemble's.
    let cj = dir.path().join("c.json");
    let mut args = vec!["compare", "ripple-evolution", "--replicas", "6", "--orders", "synchronous,random"];
    args.extend(PARTIAL);
    args.extend(["--threads", "2", "--json", cj.to_str().unwrap()]);
    ok(dir.path(), &args, long);
    let c = json_file(&cj);
    let cell = c["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["observable"] == "sigma" && r["order"] == "synchronous")
        .unwrap();
    assert_eq!(cell["mean"]["n"], n);
    assert_eq!(cell["mean"]["mean"].as_f64(), mean);
    assert_eq!((cell["mean"]["lo"].as_f64(), cell["mean"]["hi"].as_f64()), (lo, hi));

    // compare --models: the scene's own kind at every observation.
    let mj = dir.path().join("m.json");
    let mut args = vec!["compare", "ripple-evolution", "--models", "bfs", "--replicas", "6", "--every", "20"];
    args.extend(PARTIAL);
    args.extend(["--threads", "2", "--json", mj.to_str().unwrap()]);
    ok(dir.path(), &args, long);
    let m = json_file(&mj);
    for r in &erows {
        let step: u64 = r[0].parse().unwrap();
        let cell =
            m["rows"].as_array().unwrap().iter().find(|x| x["observable"] == "sigma" && x["step"] == step).unwrap();
        let (n, mean, lo, hi) = sig(r);
        assert_eq!(cell["mean"]["n"], n, "step {step}");
        assert_eq!(cell["mean"]["mean"].as_f64(), mean, "step {step}");
        assert_eq!((cell["mean"]["lo"].as_f64(), cell["mean"]["hi"].as_f64()), (lo, hi), "step {step}");
    }

    // sweep merge: each cell's summary against its tasks in merged.csv.
    let sweep = dir.path().join("sweep.yaml");
    std::fs::write(
        &sweep,
        "name: partial
scene: ripple-evolution
set: { lattice.sites: 256 }
axes:
  steps: [100, 120]
seeds: { from: 1, count: 6 }
keep: { quantities: [sigma, h_max], every: 20 }
",
    )
    .unwrap();
    let plan = dir.path().join("plan");
    let p = plan.to_str().unwrap();
    ok(dir.path(), &["sweep", "plan", sweep.to_str().unwrap(), "--out", p], long);
    ok(dir.path(), &["sweep", "run", p, "--jobs", "2"], long);
    ok(dir.path(), &["sweep", "merge", p], long);
    let (mh, merged) = csv(&plan.join("merged.csv"));
    let (sh, summary) = csv(&plan.join("summary.csv"));
    let (mc, steps_col) =
        (mh.iter().position(|h| h == "sigma").unwrap(), mh.iter().position(|h| h == "steps").unwrap());
    let s = |name: &str| sh.iter().position(|h| h == name).unwrap();
    let mut partial = false;
    for row in &summary {
        let steps = &row[s("steps")];
        let values: Vec<Option<f64>> =
            merged.iter().filter(|m| &m[steps_col] == steps).map(|m| parse_opt(&m[mc])).collect();
        assert_eq!(values.len(), 6);
        partial |= values.iter().any(Option::is_none);
        follows_the_rule(
            &values,
            row[s("sigma_n")].parse().unwrap(),
            parse_opt(&row[s("sigma_mean")]),
            parse_opt(&row[s("sigma_lo")]),
            parse_opt(&row[s("sigma_hi")]),
        );
    }
    assert!(partial, "no task left sigma undetermined: {summary:?}");
}

/// A report folder's page has a row per `report_rows` entry of its JSON,
/// by key and verdict, and every figure it names.
fn page_shows_report_rows(dir: &Path, json: &Value) {
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let rows = json["report_rows"].as_array().unwrap();
    assert!(!rows.is_empty());
    for r in rows {
        let key = ripples::report::html::escape(r["key"].as_str().unwrap());
        let needle = format!("data-key=\"{key}\" data-verdict=\"{}\"", r["verdict"].as_str().unwrap());
        assert_eq!(html.matches(&needle).count(), 1, "{needle}");
    }
    // No row on the page that the JSON lacks.
    assert_eq!(html.matches(" data-key=\"").count(), rows.len());
    for f in html.split("<img src=\"").skip(1).map(|x| &x[..x.find('"').unwrap()]) {
        assert!(dir.join(f).is_file(), "{f}");
    }
}

#[test]
fn compare_and_bench_reports_show_the_rows_of_their_json() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).to_str().unwrap().to_owned();
    let long = Duration::from_secs(300);
    let small = ["--set", "steps=200", "--set", "lattice.sites=256", "--replicas", "3", "--threads", "2"];
    // Orders at the last step: the page's JSON is the --json file.
    let mut args = vec!["compare", "ripple-evolution", "--orders", "synchronous,random"];
    let (r1, j1) = (d("orders"), d("orders.json"));
    args.extend(small);
    args.extend(["--report", &r1, "--json", &j1]);
    ok(dir.path(), &args, long);
    let doc = json_file(Path::new(&j1));
    assert_eq!(json_file(&Path::new(&r1).join("compare.json")), doc);
    let verdicts: Vec<&str> =
        doc["report_rows"].as_array().unwrap().iter().map(|r| r["verdict"].as_str().unwrap()).collect();
    assert_eq!(verdicts.len(), 2 * doc["observables"].as_array().unwrap().len());
    assert!(verdicts.iter().step_by(2).all(|v| *v == "reference"), "{verdicts:?}");
    page_shows_report_rows(Path::new(&r1), &doc);
    // Over time.
    let r2 = d("time");
    let mut args = vec!["compare", "ripple-evolution", "--orders", "synchronous,ascending", "--every", "100"];
    args.extend(small);
    args.extend(["--report", &r2]);
    ok(dir.path(), &args, long);
    let doc = json_file(&Path::new(&r2).join("compare.json"));
    assert_eq!(doc["kind"], "ripples-compare-orders");
    assert_eq!(doc["report_rows"].as_array().unwrap().len(), 4);
    page_shows_report_rows(Path::new(&r2), &doc);
    assert!(Path::new(&r2).join("over-time.png").is_file());
    // bench with a history of two runs.
    let (r3, h) = (d("bench"), d("history.jsonl"));
    for _ in 0..2 {
        let args =
            ["bench", "--cases", "synchronous,machine/1-thread", "--samples", "3", "--history", &h, "--report", &r3];
        ok(dir.path(), &args, long);
    }
    let lines: Vec<Value> =
        std::fs::read_to_string(&h).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 2);
    assert!(lines.iter().all(|l| l["cases"]["synchronous"].as_f64().unwrap() > 0.0 && l["reference_ns"].is_number()));
    let doc = json_file(&Path::new(&r3).join("bench.json"));
    let keys: Vec<&str> = doc["report_rows"].as_array().unwrap().iter().map(|r| r["key"].as_str().unwrap()).collect();
    assert!(keys.contains(&"case: synchronous") && keys.contains(&"target: synchronous, 1 thread: ns per site-update"));
    page_shows_report_rows(Path::new(&r3), &doc);
    assert!(Path::new(&r3).join("history.png").is_file());
    // A damaged history is refused before the timing, naming its line.
    let bad = d("bad.jsonl");
    std::fs::write(&bad, "{\"commit\": \"x\"}\n").unwrap();
    let o = crate::common::process::ripples(&["bench", "--cases", "synchronous", "--history", &bad]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("line 1: not a history entry") && o.stdout.is_empty(), "{err}");
}

/// `verify --variants`: every row, in the JSON and the JUnit classes, says
/// the reading it was judged under, with the same seeds in each; with two
/// readings a matrix follows the table and `--plot` draws the forest
/// figure; an unknown or repeated reading is refused before any work,
/// naming the allowed ones.
#[test]
fn verify_variants_are_carried_by_every_row_and_shown_as_a_matrix() {
    let dir = tempfile::tempdir().unwrap();
    let (v, j, p) = (dir.path().join("v.json"), dir.path().join("j.xml"), dir.path().join("forest.png"));
    let mut args = vec!["verify", "--variants", "synchronous,descending", "--law", "instability", "--threads", "2"];
    args.extend([
        "--quiet",
        "--json",
        v.to_str().unwrap(),
        "--junit",
        j.to_str().unwrap(),
        "--plot",
        p.to_str().unwrap(),
    ]);
    let o = ripples_in(dir.path(), &args, Duration::from_secs(120));
    assert!(o.code == Some(0) || o.code == Some(1), "{}", o.stderr);
    let json = json_file(&v);
    let rows = json["rows"].as_array().unwrap();
    // The instability law has three rows: the growth and the two S = 0 controls.
    assert_eq!(rows.len(), 6);
    let variants: Vec<&str> = rows.iter().map(|r| r["variant"].as_str().unwrap()).collect();
    assert_eq!(variants, ["synchronous", "synchronous", "synchronous", "descending", "descending", "descending"]);
    assert_eq!(rows[0]["seeds"], rows[3]["seeds"], "common random numbers");
    let keys: std::collections::HashSet<&str> = rows.iter().map(|r| r["key"].as_str().unwrap()).collect();
    assert_eq!(keys.len(), 6);
    let xml = std::fs::read_to_string(&j).unwrap();
    assert_eq!(xml.matches("classname=\"ripples.descending.instability\"").count(), 3, "{xml}");
    assert_eq!(xml.matches("classname=\"ripples.instability\"").count(), 3, "{xml}");
    let matrix = o.stdout.split("verdict and key figure per reading").nth(1).expect("a matrix");
    assert_eq!(matrix.lines().filter(|l| l.starts_with("  synchronous ") || l.starts_with("  descending ")).count(), 6);
    assert!(std::fs::metadata(&p).unwrap().len() > 10_000, "the forest figure");
    for bad in ["grain16", "random,random"] {
        let o = ripples_in(dir.path(), &["verify", "--variants", bad], Duration::from_secs(20));
        assert_eq!(o.code, Some(2), "{bad}");
        assert!(o.stdout.is_empty(), "{bad}: the work ran");
    }
    let o = ripples_in(dir.path(), &["verify", "--variants", "grain16"], Duration::from_secs(20));
    assert!(
        o.stderr.contains("allowed: synchronous, ascending, descending, random, per_grain, or all"),
        "{}",
        o.stderr
    );
}
