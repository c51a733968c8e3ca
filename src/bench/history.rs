//! The performance history `ci/perf-check --history` writes: a TSV of
//! instructions per site-update of each case at each commit of a range
//! (`history.tsv`), read back here and drawn as `history.png` by
//! `ripples bench --plot-history`.
//!
//! The script measures and the binary draws, so the figure comes from the
//! same plot module as every other figure and the table stays the record:
//! a figure can always be drawn again from it.

use crate::report::plot::{Chart, Series, chart_stack};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The header line's columns. `note` (why a value is `NA`, or where a
/// build came from) may be left out.
pub const COLUMNS: [&str; 7] = ["index", "commit", "date", "subject", "case", "instructions_per_site_update", "note"];

/// One case measured (or not) at one commit.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Position of the commit in the range (0 is its start).
    pub index: usize,
    /// Short hash.
    pub commit: String,
    pub date: String,
    pub subject: String,
    pub case: String,
    /// `None` for `NA`: the commit could not be built, or had no such case.
    pub cost: Option<f64>,
    pub note: String,
}

/// A history file that cannot be read or drawn, naming the file and, for a
/// bad line, the line (1-based) and what is wrong with it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("{}: line {line}: {what}", path.display())]
    Line { path: PathBuf, line: usize, what: String },
    #[error("{}: {what}", path.display())]
    Table { path: PathBuf, what: String },
}

/// What is wrong with a history text: at a line (1-based), or with the
/// whole (`line` 0).
#[derive(Debug, PartialEq)]
pub struct Bad {
    pub line: usize,
    pub what: String,
}

/// Read the history file at `path`.
pub fn read(path: &Path) -> Result<Vec<Row>, Error> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Read { path: path.into(), source })?;
    parse(&text).map_err(|b| match b.line {
        0 => Error::Table { path: path.into(), what: b.what },
        line => Error::Line { path: path.into(), line, what: b.what },
    })
}

/// Parse a history text: `#` lines and blank lines are skipped, the first
/// other line must be the header, every row must have a value or `NA` and
/// name each commit index by one hash, and some row must have a value
/// (there is nothing to draw otherwise).
pub fn parse(text: &str) -> Result<Vec<Row>, Bad> {
    let bad = |line: usize, what: String| Bad { line, what };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)))
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let header_text = COLUMNS.join("\t");
    match lines.next() {
        None => return Err(bad(0, "no header line (the file is empty)".into())),
        Some((n, l)) if l != header_text && l != COLUMNS[..6].join("\t") => {
            return Err(bad(n, format!("expected the header {header_text:?}, found {l:?}")));
        }
        Some(_) => {}
    }
    let mut rows: Vec<Row> = Vec::new();
    // index -> (commit, line); (index, case) -> line
    let mut commits: BTreeMap<usize, (String, usize)> = BTreeMap::new();
    let mut seen: BTreeMap<(usize, String), usize> = BTreeMap::new();
    for (n, l) in lines {
        let f: Vec<&str> = l.split('\t').collect();
        if f.len() != 6 && f.len() != 7 {
            return Err(bad(n, format!("{} tab-separated fields, expected 6 or 7 ({})", f.len(), COLUMNS.join(", "))));
        }
        let index: usize = f[0].parse().map_err(|_| bad(n, format!("index {:?} is not a whole number ≥ 0", f[0])))?;
        let commit = f[1];
        if !(4..=40).contains(&commit.len()) || !commit.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(bad(n, format!("commit {commit:?} is not a hexadecimal hash of 4 to 40 digits")));
        }
        if f[2].is_empty() {
            return Err(bad(n, "the date is empty".into()));
        }
        let case = f[4];
        if case.is_empty() {
            return Err(bad(n, "the case is empty".into()));
        }
        let cost = match f[5] {
            "NA" => None,
            v => match v.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => Some(x),
                _ => {
                    return Err(bad(
                        n,
                        format!("instructions_per_site_update {v:?} is neither a positive number nor NA"),
                    ));
                }
            },
        };
        match commits.get(&index) {
            Some((c, first)) if c != commit => {
                return Err(bad(n, format!("index {index} is commit {commit} here but {c} on line {first}")));
            }
            Some(_) => {}
            None => {
                commits.insert(index, (commit.to_owned(), n));
            }
        }
        if let Some(first) = seen.insert((index, case.to_owned()), n) {
            return Err(bad(n, format!("case {case} at index {index} is also on line {first}")));
        }
        rows.push(Row {
            index,
            commit: commit.to_owned(),
            date: f[2].to_owned(),
            subject: f[3].to_owned(),
            case: case.to_owned(),
            cost,
            note: f.get(6).copied().unwrap_or_default().to_owned(),
        });
    }
    if rows.is_empty() {
        return Err(bad(0, "no rows under the header".into()));
    }
    if rows.iter().all(|r| r.cost.is_none()) {
        return Err(bad(0, "every value is NA: nothing was measured, so there is nothing to draw".into()));
    }
    Ok(rows)
}

/// The figure's title, subtitle and panels: instructions per site-update
/// over the commit index, and each case's change from its first measured
/// commit in percent (cases of very different cost share the first panel
/// only on a log axis, where a regression's size still shows in the
/// second). One series per case, in the order the table first names them;
/// an `NA` breaks its line.
pub fn charts(rows: &[Row]) -> (String, String, Vec<Chart>) {
    let mut cases: Vec<&str> = Vec::new();
    for r in rows {
        if !cases.contains(&r.case.as_str()) {
            cases.push(&r.case);
        }
    }
    let commits: BTreeMap<usize, &str> = rows.iter().map(|r| (r.index, r.commit.as_str())).collect();
    let mut absolute = Vec::new();
    let mut relative = Vec::new();
    for case in &cases {
        let mut own: Vec<&Row> = rows.iter().filter(|r| r.case == *case).collect();
        own.sort_by_key(|r| r.index);
        let first = own.iter().find_map(|r| r.cost);
        let cost = |r: &Row| r.cost.unwrap_or(f64::NAN);
        absolute.push(Series {
            label: (*case).to_owned(),
            points: own.iter().map(|r| (r.index as f64, cost(r))).collect(),
            markers: true,
            ..Series::default()
        });
        relative.push(Series {
            label: (*case).to_owned(),
            points: own
                .iter()
                .map(|r| (r.index as f64, first.map_or(f64::NAN, |f| (cost(r) / f - 1.0) * 100.0)))
                .collect(),
            markers: true,
            ..Series::default()
        });
    }
    let measured = rows.iter().filter_map(|r| r.cost);
    let (lo, hi) = measured.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (first, last) = (commits.keys().next().copied().unwrap_or(0), commits.keys().last().copied().unwrap_or(0));
    let x_label = format!("commit index ({first} = {}, {last} = {}; hashes above)", commits[&first], commits[&last]);
    let top = Chart {
        title: "instructions per site-update (callgrind)".into(),
        x_label: x_label.clone(),
        y_label: "instructions per site-update".into(),
        series: absolute,
        log_y: hi / lo > 4.0,
        ..Chart::default()
    };
    let bottom = Chart {
        title: "change from each case's first measured commit".into(),
        x_label,
        y_label: "change (%)".into(),
        series: relative,
        ..Chart::default()
    };
    // Every commit's hash when they fit in a few lines of subtitle, else
    // every k-th (the table has them all).
    let every = commits.len().div_ceil(40).max(1);
    let mut names: Vec<String> =
        commits.iter().enumerate().filter(|(i, _)| i % every == 0).map(|(_, (x, c))| format!("{x} = {c}")).collect();
    if every > 1 {
        names.push(format!("every {every}th commit named; all in the table"));
    }
    if rows.iter().any(|r| r.cost.is_none()) {
        names.push("a gap: not measured (NA, see the table's note)".into());
    }
    // A lone series has no legend: the title names the cases when few.
    let named = if cases.len() <= 3 { cases.join(", ") } else { format!("{} cases", cases.len()) };
    let title = format!("Performance history of {named} over {} commits", commits.len());
    (title, names.join(" · "), vec![top, bottom])
}

/// Draw `rows` as a PNG at `path` (see [`charts`]).
pub fn draw(rows: &[Row], path: &Path) -> Result<(), crate::report::Error> {
    let (title, subtitle, panels) = charts(rows);
    chart_stack(path, &title, &subtitle, &panels, 1100, 900)
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "\
# a comment
index\tcommit\tdate\tsubject\tcase\tinstructions_per_site_update\tnote
0\t59b5bc4\t2026-12-20T10:00:00+00:00\tFirst\tsynchronous\t51.0\t
0\t59b5bc4\t2026-12-20T10:00:00+00:00\tFirst\tgrowing/synchronous\t92.7\t
1\td3f5297\t2026-12-21T10:00:00+00:00\tSecond, with spaces\tsynchronous\t63.8\tsame build as 59b5bc4
1\td3f5297\t2026-12-21T10:00:00+00:00\tSecond, with spaces\tgrowing/synchronous\tNA\tno such case in this build
";

    #[test]
    fn parses_a_history() {
        let rows = parse(GOOD).unwrap();
        assert_eq!(rows.len(), 4);
        assert_eq!(rows[2].index, 1);
        assert_eq!(rows[2].commit, "d3f5297");
        assert_eq!(rows[2].subject, "Second, with spaces");
        assert_eq!(rows[2].cost, Some(63.8));
        assert_eq!(rows[2].note, "same build as 59b5bc4");
        assert_eq!(rows[3].cost, None);
        // The note column is optional, and CRLF line ends are read too.
        let six = "index\tcommit\tdate\tsubject\tcase\tinstructions_per_site_update\r\n0\tabcd\td\ts\tc\t1.5\r\n";
        assert_eq!(parse(six).unwrap()[0].cost, Some(1.5));
    }

    #[test]
    fn refuses_a_malformed_line() {
        let with = |row: &str| format!("{}\n0\t59b5bc4\td\ts\tsynchronous\t51.0\t\n{row}\n", COLUMNS.join("\t"));
        let line3 = |row: &str| {
            let b = parse(&with(row)).unwrap_err();
            assert_eq!(b.line, 3, "{row:?}: {b:?}");
            b.what
        };
        assert!(line3("1\tzz12345\td\ts\tsynchronous\t51.0\t").contains("not a hexadecimal hash"));
        assert!(line3("1\td3f5297\td\ts\tsynchronous\tfast\t").contains("neither a positive number nor NA"));
        assert!(line3("1\td3f5297\td\ts\tsynchronous\t-3\t").contains("neither a positive number nor NA"));
        assert!(line3("x\td3f5297\td\ts\tsynchronous\t51.0\t").contains("not a whole number"));
        assert!(line3("1\td3f5297\td\tsynchronous\t51.0").contains("5 tab-separated fields"));
        assert!(
            line3("0\td3f5297\td\ts\tdeep\t51.0\t").contains("index 0 is commit d3f5297 here but 59b5bc4 on line 2")
        );
        assert!(line3("0\t59b5bc4\td\ts\tsynchronous\t52.0\t").contains("also on line 2"));
        let b = parse("case\tinstructions_per_site_update\nsynchronous\t51.0\n").unwrap_err();
        assert_eq!(b.line, 1);
        assert!(b.what.contains("expected the header"));
        assert_eq!(parse("# only a comment\n").unwrap_err().line, 0);
        let all_na = format!("{}\n0\tabcd\td\ts\tc\tNA\tbuild failed\n", COLUMNS.join("\t"));
        assert!(parse(&all_na).unwrap_err().what.contains("every value is NA"));
    }

    #[test]
    fn read_names_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("history.tsv");
        std::fs::write(&p, format!("{}\n0\tabcd\td\ts\tc\tslow\t\n", COLUMNS.join("\t"))).unwrap();
        let e = read(&p).unwrap_err().to_string();
        assert!(e.starts_with(&format!("{}: line 2: ", p.display())), "{e}");
        let e = read(&dir.path().join("missing.tsv")).unwrap_err().to_string();
        assert!(e.contains("missing.tsv"), "{e}");
    }

    #[test]
    fn charts_one_series_per_case() {
        let rows = parse(GOOD).unwrap();
        let (title, subtitle, panels) = charts(&rows);
        assert_eq!(title, "Performance history of synchronous, growing/synchronous over 2 commits");
        assert!(subtitle.contains("0 = 59b5bc4") && subtitle.contains("1 = d3f5297"), "{subtitle}");
        assert_eq!(panels.len(), 2);
        let labels: Vec<&str> = panels[0].series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["synchronous", "growing/synchronous"]);
        assert_eq!(panels[0].series[0].points, [(0.0, 51.0), (1.0, 63.8)]);
        // An NA is a gap; the change is from the case's first value.
        assert!(panels[0].series[1].points[1].1.is_nan());
        let change = panels[1].series[0].points[1].1;
        assert!((change - 25.098).abs() < 1e-3, "{change}");
        let dir = tempfile::tempdir().unwrap();
        let png = dir.path().join("history.png");
        draw(&rows, &png).unwrap();
        assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    }
}
