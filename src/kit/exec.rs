//! Running the outside implementation: a command template with
//! placeholders, run through `sh -c` once per case and replica
//! (`{case} {seed} {out}`) or once per case and batch of replicas
//! (`{case} {seeds} {outdir}`), in parallel, each with a time limit and a
//! log of its output.

use super::Error;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The placeholders a template may use.
pub const PLACEHOLDERS: [&str; 5] = ["case", "seed", "out", "seeds", "outdir"];

/// Seeds per invocation in batch mode, at most.
pub const BATCH: usize = 100;

/// A checked command template.
#[derive(Clone, Debug)]
pub struct Template {
    text: String,
    /// `{seeds}`/`{outdir}`: one invocation per batch of replicas.
    pub batch: bool,
}

impl Template {
    /// Check the placeholders: `{case}` and either `{seed}` with `{out}` or
    /// `{seeds}` with `{outdir}`; any other `{name}` (not `${name}`, a shell
    /// variable) is refused, so a typo cannot reach the program as text.
    pub fn parse(text: &str) -> Result<Template, Error> {
        let used = placeholders(text);
        if let Some(bad) = used.iter().find(|u| !PLACEHOLDERS.contains(&u.as_str())) {
            return Err(Error::Input(format!(
                "--exec: unknown placeholder {{{bad}}}; allowed: {{case}} with {{seed}} {{out}} (one replica per run) \
                 or {{seeds}} {{outdir}} (a batch per run)"
            )));
        }
        let has = |p: &str| used.iter().any(|u| u == p);
        let (single, batch) = (has("seed") || has("out"), has("seeds") || has("outdir"));
        let why = if !has("case") {
            Some("it must name the case folder with {case}")
        } else if single && batch {
            Some("use {seed} {out} (one replica per run) or {seeds} {outdir} (a batch per run), not both")
        } else if single && !(has("seed") && has("out")) {
            Some("one replica per run needs both {seed} and {out}")
        } else if batch && !(has("seeds") && has("outdir")) {
            Some("a batch per run needs both {seeds} and {outdir}")
        } else if !single && !batch {
            Some("it must say where to write: {seed} {out}, or {seeds} {outdir}")
        } else {
            None
        };
        match why {
            Some(w) => Err(Error::Input(format!("--exec {text:?}: {w}"))),
            None => Ok(Template { text: text.to_owned(), batch }),
        }
    }

    /// The shell line for `case` and `seeds`, writing into `out_dir` (the
    /// replica files are `out_dir/<seed>.csv`). Values are shell-quoted.
    pub fn line(&self, case: &Path, seeds: &[u64], out_dir: &Path) -> String {
        let q = |p: &Path| crate::sweep::shell_quote(&p.display().to_string());
        let seeds_text = seeds.iter().map(u64::to_string).collect::<Vec<_>>().join(",");
        let out = out_dir.join(format!("{}.csv", seeds[0]));
        let mut line = String::new();
        let mut rest = self.text.as_str();
        while let Some(i) = rest.find('{') {
            let (before, after) = rest.split_at(i);
            line.push_str(before);
            let name = after[1..].find('}').map(|j| &after[1..1 + j]);
            let value = match name {
                Some(n) if !before.ends_with('$') && PLACEHOLDERS.contains(&n) => Some(match n {
                    "case" => q(case),
                    "seed" => seeds[0].to_string(),
                    "out" => q(&out),
                    "seeds" => seeds_text.clone(),
                    _ => q(out_dir),
                }),
                _ => None,
            };
            match (value, name) {
                (Some(v), Some(n)) => {
                    line.push_str(&v);
                    rest = &after[n.len() + 2..];
                }
                _ => {
                    line.push('{');
                    rest = &after[1..];
                }
            }
        }
        line.push_str(rest);
        line
    }
}

/// `{name}` placeholders of `text`, not counting `${name}`.
fn placeholders(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let b = text.as_bytes();
    for (i, _) in text.match_indices('{') {
        if i > 0 && b[i - 1] == b'$' {
            continue;
        }
        if let Some(j) = text[i + 1..].find('}') {
            let name = &text[i + 1..i + 1 + j];
            if !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                out.push(name.to_owned());
            }
        }
    }
    out
}

/// One run of the outside program.
#[derive(Clone, Debug)]
pub struct Invocation {
    /// Index of the case in the check's list.
    pub case: usize,
    pub seeds: Vec<u64>,
    pub line: String,
    pub log: PathBuf,
}

/// Run `inv` with `sh -c`, output to its log, killed (with its process
/// group) after `timeout`. `Err` says why it failed, with the end of its log.
pub fn run(inv: &Invocation, timeout: Duration) -> Result<(), String> {
    use std::os::unix::process::CommandExt;
    use wait_timeout::ChildExt;
    let log =
        std::fs::File::create(&inv.log).map_err(|e| format!("cannot create its log {}: {e}", inv.log.display()))?;
    let err = log.try_clone().map_err(|e| format!("{}: {e}", inv.log.display()))?;
    let mut child = std::process::Command::new("sh")
        .arg("-c")
        .arg(&inv.line)
        .stdin(std::process::Stdio::null())
        .stdout(log)
        .stderr(err)
        .process_group(0)
        .spawn()
        .map_err(|e| format!("cannot start sh: {e}"))?;
    let status = match child.wait_timeout(timeout).map_err(|e| format!("cannot wait for it: {e}"))? {
        Some(s) => s,
        None => {
            // The whole group: `sh -c` may have started the program as a child.
            // SAFETY: kill(2) with a negative process-group id has no memory effects.
            unsafe {
                libc::kill(-(child.id() as i32), libc::SIGKILL);
            }
            let _ = child.wait();
            return Err(format!("it ran longer than {} s and was stopped{}", timeout.as_secs_f64(), tail(&inv.log)));
        }
    };
    if status.success() {
        return Ok(());
    }
    let how = match (status.code(), std::os::unix::process::ExitStatusExt::signal(&status)) {
        (Some(c), _) => format!("it exited with status {c}"),
        (None, Some(s)) => format!("it was killed by signal {s}"),
        _ => "it failed".to_owned(),
    };
    Err(format!("{how}{}", tail(&inv.log)))
}

/// `: <last lines of the log>` (or nothing when it is empty).
fn tail(log: &Path) -> String {
    let text = std::fs::read(log).map(|b| String::from_utf8_lossy(&b).into_owned()).unwrap_or_default();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    if lines.is_empty() {
        return String::new();
    }
    let last: Vec<String> = lines[lines.len().saturating_sub(3)..]
        .iter()
        .map(|l| {
            if l.chars().count() > 200 {
                format!("{}…", l.chars().take(200).collect::<String>())
            } else {
                (*l).to_owned()
            }
        })
        .collect();
    format!(": {} (log: {})", last.join(" | "), log.display())
}

/// The invocations for `seeds` of one case: one per seed, or batches of at
/// most [`BATCH`] spread over `jobs`.
pub fn plan(t: &Template, case: usize, case_dir: &Path, seeds: &[u64], out_dir: &Path, jobs: usize) -> Vec<Invocation> {
    let per = if t.batch { seeds.len().div_ceil(jobs.max(1)).clamp(1, BATCH) } else { 1 };
    seeds
        .chunks(per)
        .map(|chunk| Invocation {
            case,
            seeds: chunk.to_vec(),
            line: t.line(case_dir, chunk, out_dir),
            log: out_dir.join(format!("{}.log", chunk[0])),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn templates_need_their_placeholders_and_refuse_unknown_ones() {
        assert!(!Template::parse("prog {case} {seed} {out}").unwrap().batch);
        assert!(Template::parse("prog {case} --seeds {seeds} -o {outdir}").unwrap().batch);
        for (t, why) in [
            ("prog {case} {sead} {out}", "unknown placeholder {sead}"),
            ("prog {seed} {out}", "{case}"),
            ("prog {case} {seed}", "both {seed} and {out}"),
            ("prog {case} {seeds}", "both {seeds} and {outdir}"),
            ("prog {case} {seed} {out} {seeds}", "not both"),
            ("prog {case}", "where to write"),
        ] {
            let e = Template::parse(t).unwrap_err().to_string();
            assert!(e.contains(why), "{t}: {e}");
        }
        // A shell variable is not a placeholder.
        Template::parse("prog ${HOME}/x {case} {seed} {out}").unwrap();
    }

    #[test]
    fn lines_substitute_quoted_values() {
        let t = Template::parse("python3 m.py {case} {seed} {out} ${X} {a,b}").unwrap();
        let line = t.line(Path::new("/k/cases/c 1"), &[7], Path::new("/r/c 1"));
        assert_eq!(line, "python3 m.py '/k/cases/c 1' 7 '/r/c 1/7.csv' ${X} {a,b}");
        let b = Template::parse("p {case} --seeds {seeds} {outdir}").unwrap();
        assert_eq!(b.line(Path::new("/k"), &[1, 2, 3], Path::new("/r")), "p /k --seeds 1,2,3 /r");
    }

    #[test]
    fn batches_spread_over_the_jobs() {
        let b = Template::parse("p {case} {seeds} {outdir}").unwrap();
        let seeds: Vec<u64> = (1..=250).collect();
        let inv = plan(&b, 0, Path::new("/k"), &seeds, Path::new("/r"), 2);
        assert_eq!(inv.iter().map(|i| i.seeds.len()).collect::<Vec<_>>(), [100, 100, 50]);
        let one = plan(
            &Template::parse("p {case} {seed} {out}").unwrap(),
            0,
            Path::new("/k"),
            &seeds[..3],
            Path::new("/r"),
            2,
        );
        assert_eq!(one.len(), 3);
    }

    #[test]
    fn a_failing_or_hanging_program_is_reported_with_its_output() {
        let dir = tempfile::tempdir().unwrap();
        let inv = |line: &str| Invocation { case: 0, seeds: vec![1], line: line.into(), log: dir.path().join("1.log") };
        run(&inv("true"), Duration::from_secs(5)).unwrap();
        let e = run(&inv("echo oops >&2; exit 3"), Duration::from_secs(5)).unwrap_err();
        assert!(e.starts_with("it exited with status 3: oops"), "{e}");
        let start = std::time::Instant::now();
        let e = run(&inv("sleep 30"), Duration::from_millis(300)).unwrap_err();
        assert!(e.contains("longer than 0.3 s"), "{e}");
        assert!(start.elapsed() < Duration::from_secs(10));
    }
}
