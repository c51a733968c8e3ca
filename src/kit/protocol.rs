//! The file an outside implementation writes for one replica:
//! `step,site,height,flowing`, one row per site for every record step, in
//! step and site order — the format of a run's `profiles.csv`. The reader
//! is strict and says where a file breaks the protocol; it also checks
//! what every implementation of these models must keep: the initial profile
//! at step 0 and the mass at every step.

use crate::lattice::State;
use std::path::Path;

pub const HEADER: &str = "step,site,height,flowing";

/// Why a file breaks the protocol, with its 1-based line where there is one.
#[derive(Clone, Debug, PartialEq)]
pub struct Broken {
    pub line: Option<usize>,
    pub message: String,
}

impl std::fmt::Display for Broken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.line {
            Some(l) => write!(f, "line {l}: {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

fn at(line: usize, message: impl Into<String>) -> Broken {
    Broken { line: Some(line), message: message.into() }
}

/// The records of `text` at `steps`, each of `initial.sites()` sites; the
/// first must be `initial` and the mass of every one its mass.
pub fn parse(text: &str, steps: &[u64], initial: &State) -> Result<Vec<State>, Broken> {
    let sites = initial.sites();
    if text.is_empty() {
        return Err(Broken { line: None, message: "the file is empty".into() });
    }
    let mut lines = text.split('\n').enumerate().map(|(k, l)| (k + 1, l.strip_suffix('\r').unwrap_or(l)));
    let (_, header) = lines.next().unwrap_or((1, ""));
    if header.trim() != HEADER {
        return Err(at(1, format!("expected the header `{HEADER}`, found {:?}", cut(header))));
    }
    let mut out: Vec<State> = Vec::with_capacity(steps.len());
    let mut cur: Option<State> = None;
    let mut last_line = 1;
    for (k, line) in lines {
        if line.is_empty() {
            last_line = k;
            continue;
        }
        if out.len() == steps.len() {
            return Err(at(k, format!("a row after the last record step {}", steps[steps.len() - 1])));
        }
        let field: Vec<&str> = line.split(',').collect();
        if field.len() != 4 {
            return Err(at(k, format!("{} fields, expected 4 ({HEADER})", field.len())));
        }
        let int = |i: usize, name: &str| -> Result<u64, Broken> {
            let s = field[i].trim();
            s.parse::<u64>().map_err(|_| match s.parse::<i128>() {
                Ok(v) if v < 0 => at(k, format!("negative {name} {s}")),
                _ => at(k, format!("{name} {:?} is not a non-negative integer", cut(s))),
            })
        };
        let (step, site, h, n) = (int(0, "step")?, int(1, "site")?, int(2, "height")?, int(3, "flowing")?);
        let s = cur.get_or_insert_with(|| {
            let mut s = State::new(Vec::with_capacity(sites), Vec::with_capacity(sites));
            s.step = step;
            s
        });
        let want = steps[out.len()];
        if step != want {
            let why = if s.h.is_empty() {
                format!("step {step}, expected record step {want}")
            } else {
                format!("step {step} after {} of the {sites} sites of step {want}", s.h.len())
            };
            return Err(at(k, why));
        }
        if site as usize != s.h.len() {
            return Err(at(k, format!("site {site}, expected site {} of step {want}", s.h.len())));
        }
        s.h.push(h);
        s.n.push(n);
        if s.h.len() == sites {
            let done = cur.take().expect("a record in progress");
            check_record(&done, initial, out.is_empty(), k)?;
            out.push(done);
        }
        last_line = k;
    }
    if let Some(s) = cur {
        return Err(at(
            last_line,
            format!("the file ends after {} of the {sites} sites of step {}", s.h.len(), s.step),
        ));
    }
    if out.len() < steps.len() {
        return Err(Broken {
            line: None,
            message: format!(
                "no record of step {} ({} of {} record steps present)",
                steps[out.len()],
                out.len(),
                steps.len()
            ),
        });
    }
    Ok(out)
}

fn check_record(s: &State, initial: &State, first: bool, line: usize) -> Result<(), Broken> {
    if first && (s.h != initial.h || s.n != initial.n) {
        let i = (0..s.sites()).find(|&i| s.h[i] != initial.h[i] || s.n[i] != initial.n[i]).unwrap_or(0);
        return Err(at(
            line,
            format!(
                "step 0 is not the initial profile: site {i} has h={} n={}, initial.csv h={} n={}",
                s.h[i], s.n[i], initial.h[i], initial.n[i]
            ),
        ));
    }
    let (mass, want) = (s.h.iter().chain(&s.n).map(|&x| x as u128).sum::<u128>(), initial.mass() as u128);
    if mass != want {
        return Err(at(
            line,
            format!("mass not conserved: step {} holds {mass} grains, the initial profile {want}", s.step),
        ));
    }
    Ok(())
}

/// A field shown in a message, cut if long.
fn cut(s: &str) -> String {
    if s.chars().count() > 40 { format!("{}…", s.chars().take(40).collect::<String>()) } else { s.to_owned() }
}

/// The most bytes a protocol file of `sites` sites and `records` records can
/// reasonably hold (digits of u64 values, generous): larger files are
/// refused before reading.
pub fn byte_limit(sites: usize, records: usize) -> u64 {
    (sites as u64 * records as u64) * 84 + 4096
}

/// Read and parse one replica's file.
pub fn read(path: &Path, steps: &[u64], initial: &State) -> Result<Vec<State>, Broken> {
    let limit = byte_limit(initial.sites(), steps.len());
    let bytes = match crate::scene::read_at_most(path, limit) {
        Ok(Ok(b)) => b,
        Ok(Err(n)) => {
            return Err(Broken {
                line: None,
                message: format!("{n} bytes or more, more than a file of these records can hold"),
            });
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(Broken { line: None, message: "the file is missing".into() });
        }
        Err(e) => return Err(Broken { line: None, message: format!("cannot be read: {e}") }),
    };
    let text = String::from_utf8(bytes).map_err(|e| {
        let (line, col) = crate::scene::first_bad_byte(&e);
        Broken { line: Some(line), message: format!("column {col}: not UTF-8") }
    })?;
    parse(&text, steps, initial)
}

/// `records` in the protocol's format.
pub fn render(records: &[State]) -> String {
    use std::fmt::Write;
    let mut out = String::with_capacity(records.iter().map(|s| 16 * s.sites()).sum::<usize>() + 32);
    out.push_str(HEADER);
    out.push('\n');
    for s in records {
        for (i, (h, n)) in s.h.iter().zip(&s.n).enumerate() {
            let _ = writeln!(out, "{},{i},{h},{n}", s.step);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn initial() -> State {
        State::new(vec![2, 0, 1], vec![0, 1, 0])
    }

    fn at_step(step: u64, h: &[u64], n: &[u64]) -> State {
        let mut s = State::new(h.to_vec(), n.to_vec());
        s.step = step;
        s
    }

    #[test]
    fn a_rendered_file_reads_back() {
        let recs = vec![initial(), at_step(5, &[1, 1, 1], &[1, 0, 0])];
        let text = render(&recs);
        assert_eq!(parse(&text, &[0, 5], &initial()).unwrap(), recs);
        let crlf = text.replace('\n', "\r\n");
        assert_eq!(parse(&crlf, &[0, 5], &initial()).unwrap(), recs, "CRLF line ends are read");
    }

    #[test]
    fn every_break_of_the_protocol_names_its_line() {
        let steps = [0u64, 5];
        let good = render(&[initial(), at_step(5, &[1, 1, 1], &[1, 0, 0])]);
        let cases: Vec<(String, &str)> = vec![
            (good.replacen(HEADER, "step,site,h,n", 1), "line 1: expected the header"),
            (good.replace("5,2,1,0\n", ""), "line 7: the file ends after 2 of the 3 sites of step 5"),
            (good.replace("5,1,1,0", "5,1,-1,0"), "line 6: negative height -1"),
            (good.replace("5,1,1,0", "5,1,1.0,0"), "line 6: height \"1.0\" is not a non-negative integer"),
            (good.replace("5,1,1,0", "5,1,1"), "line 6: 3 fields, expected 4"),
            (good.replace("5,1,1,0", "5,2,1,0"), "line 6: site 2, expected site 1 of step 5"),
            (good.replace("5,", "6,"), "line 5: step 6, expected record step 5"),
            (
                good.replace("5,0,1,1", "5,0,1,2"),
                "line 7: mass not conserved: step 5 holds 5 grains, the initial profile 4",
            ),
            (good.replace("0,0,2,0", "0,0,1,1"), "line 4: step 0 is not the initial profile: site 0 has h=1 n=1"),
            (good.clone() + "5,0,1,1\n", "line 8: a row after the last record step 5"),
            (render(&[initial()]), "no record of step 5 (1 of 2 record steps present)"),
            (String::new(), "the file is empty"),
        ];
        for (text, want) in cases {
            let e = parse(&text, &steps, &initial()).unwrap_err().to_string();
            assert!(e.starts_with(want), "{e:?} does not start with {want:?}");
        }
    }
}
