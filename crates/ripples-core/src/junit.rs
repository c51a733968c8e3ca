//! JUnit XML, the one writer of it: the acceptance suite, the conformance
//! kit and sweep merges all report through it, so every dashboard reads
//! one convention.
//!
//! - A finding (a claim of the paper this reading does not reproduce) is
//!   `<skipped message="finding: …">`: dashboards show skipped tests apart
//!   from passes and failures, and a finding must neither pass silently nor
//!   break the build. A case not run is `<skipped message="not run: …">`.
//! - Names are ASCII: non-ASCII letters and signs are spelled out
//!   (`σ` → `sigma`, `±` → `+-`), because several dashboards mangle them
//!   in names; messages and `<system-out>` keep the original text.
//! - Names are unique within their class: a repeated name gets ` #2`,
//!   ` #3`, … in order, so no dashboard merges two rows into one.

use std::collections::HashMap;

/// How a test case ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    Pass,
    /// `<failure message=…>`.
    Failure(String),
    /// `<error message=…>`: the test could not decide.
    Error(String),
    /// `<skipped message=…>`: a finding, or not run.
    Skipped(String),
}

/// One `<testcase>`.
#[derive(Clone, Debug)]
pub struct Case {
    pub class: String,
    pub name: String,
    pub seconds: Option<f64>,
    pub outcome: Outcome,
    /// `<system-out>`: what was measured, for the reader.
    pub out: String,
}

/// One `<testsuite>` in a `<testsuites>` document.
#[derive(Clone, Debug)]
pub struct Suite {
    pub name: String,
    pub timestamp: String,
    pub seconds: f64,
    pub properties: Vec<(String, String)>,
    pub cases: Vec<Case>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `s` in ASCII: the signs and letters the suite's texts use spelled out,
/// any other non-ASCII character as `U+XXXX`.
pub fn ascii(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_ascii() {
            out.push(c);
            continue;
        }
        let spelled = match c {
            '±' => "+-",
            '−' | '–' | '—' => "-",
            '×' => "x",
            '·' => "*",
            '≤' => "<=",
            '≥' => ">=",
            '≈' => "~",
            '→' => "->",
            '…' => "...",
            '½' => "1/2",
            '²' => "^2",
            '³' => "^3",
            '√' => "sqrt",
            '\u{0304}' | '\u{0305}' => "bar",
            'α' => "alpha",
            'β' => "beta",
            'γ' => "gamma",
            'δ' => "delta",
            'Δ' => "Delta",
            'θ' => "theta",
            'λ' => "lambda",
            'μ' => "mu",
            'ρ' => "rho",
            'σ' => "sigma",
            'Σ' => "Sum",
            'τ' => "tau",
            'χ' => "chi",
            _ => {
                out.push_str(&format!("U+{:04X}", c as u32));
                continue;
            }
        };
        out.push_str(spelled);
    }
    out
}

/// The document. Counts in the `<testsuite>` attributes are those of the
/// cases; names are made ASCII and unique within their class.
/// The names the cases are written with: ASCII ([`ascii`]), a repeat
/// within its class numbered ` #2`, ` #3`, … in order. Reports key their
/// rows by these, so a row of a page and its test case share a name.
pub fn names(cases: &[Case]) -> Vec<String> {
    let mut seen: HashMap<(String, String), usize> = HashMap::new();
    cases
        .iter()
        .map(|c| {
            let base = ascii(&c.name);
            let k = seen.entry((ascii(&c.class), base.clone())).or_insert(0);
            *k += 1;
            if *k == 1 { base } else { format!("{base} #{k}") }
        })
        .collect()
}

pub fn render(suite: &Suite) -> String {
    let count = |f: fn(&Outcome) -> bool| suite.cases.iter().filter(|c| f(&c.outcome)).count();
    let failures = count(|o| matches!(o, Outcome::Failure(_)));
    let errors = count(|o| matches!(o, Outcome::Error(_)));
    let skipped = count(|o| matches!(o, Outcome::Skipped(_)));
    let mut x = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites>\n<testsuite name=\"{}\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\" skipped=\"{skipped}\" time=\"{:.3}\" timestamp=\"{}\">\n",
        esc(&suite.name),
        suite.cases.len(),
        suite.seconds,
        esc(&suite.timestamp)
    );
    x.push_str("<properties>\n");
    for (name, value) in &suite.properties {
        x.push_str(&format!("<property name=\"{}\" value=\"{}\"/>\n", esc(name), esc(value)));
    }
    x.push_str("</properties>\n");
    for (c, name) in suite.cases.iter().zip(names(&suite.cases)) {
        let class = ascii(&c.class);
        let time = c.seconds.map_or(String::new(), |s| format!(" time=\"{s:.3}\""));
        x.push_str(&format!("<testcase classname=\"{}\" name=\"{}\"{time}>\n", esc(&class), esc(&name)));
        match &c.outcome {
            Outcome::Pass => {}
            Outcome::Failure(m) => x.push_str(&format!("<failure message=\"{}\"/>\n", esc(m))),
            Outcome::Error(m) => x.push_str(&format!("<error message=\"{}\"/>\n", esc(m))),
            Outcome::Skipped(m) => x.push_str(&format!("<skipped message=\"{}\"/>\n", esc(m))),
        }
        x.push_str(&format!("<system-out>{}</system-out>\n</testcase>\n", esc(&c.out)));
    }
    x.push_str("</testsuite>\n</testsuites>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(name: &str, outcome: Outcome) -> Case {
        Case { class: "ripples.law".into(), name: name.into(), seconds: Some(1.0), outcome, out: "x < y".into() }
    }

    #[test]
    fn names_are_ascii_and_unique_within_their_class() {
        let suite = Suite {
            name: "s".into(),
            timestamp: "t".into(),
            seconds: 2.0,
            properties: vec![],
            cases: vec![
                case("σ over S/R, 30±2", Outcome::Pass),
                case("σ over S/R, 30±2", Outcome::Skipped("finding: no rise".into())),
                case("β ≥ 1", Outcome::Failure("β too small".into())),
                case("✓", Outcome::Error("undetermined".into())),
            ],
        };
        let x = render(&suite);
        assert!(x.contains("name=\"sigma over S/R, 30+-2\""), "{x}");
        assert!(x.contains("name=\"sigma over S/R, 30+-2 #2\""), "{x}");
        assert!(x.contains("name=\"beta &gt;= 1\""), "{x}");
        assert!(x.contains("name=\"U+2713\""), "{x}");
        assert!(x.contains("<failure message=\"β too small\"/>"), "messages keep their text: {x}");
        assert!(x.contains("tests=\"4\" failures=\"1\" errors=\"1\" skipped=\"1\""), "{x}");
        assert!(x.contains("<skipped message=\"finding: no rise\"/>"), "{x}");
        assert!(x.contains("<system-out>x &lt; y</system-out>"), "{x}");
    }

    #[test]
    fn ascii_spells_out_what_it_knows_and_codes_the_rest() {
        assert_eq!(ascii("x̄ − μ ≈ ½·σ²"), "xbar - mu ~ 1/2*sigma^2");
        assert_eq!(ascii("plain"), "plain");
        assert_eq!(ascii("é"), "U+00E9");
    }
}
