//! A report folder a browser opens as it is: `index.html` with its style
//! inline, no script, nothing fetched from elsewhere, its figures as PNG
//! files beside it and links to the JSON and JUnit files of the same run.
//!
//! Rows carry their verdict as data (`data-key`, `data-verdict`), so a
//! test reading the page in a browser can compare it with the JSON.

use super::Error;
use super::provenance::Provenance;
use std::path::{Path, PathBuf};

/// A report page.
#[derive(Clone, Debug, Default)]
pub struct Page {
    pub title: String,
    /// The one-line result, shown under the title.
    pub summary: String,
    /// `Some(true)` pass, `Some(false)` fail: colours the summary.
    pub passed: Option<bool>,
    pub sections: Vec<Section>,
    /// `(label, file in the folder)`: the machine-readable files of the run.
    pub files: Vec<(String, String)>,
}

#[derive(Clone, Debug, Default)]
pub struct Section {
    pub title: String,
    /// A paragraph under the title (plain text).
    pub intro: String,
    pub table: Option<Table>,
    pub figures: Vec<Figure>,
}

#[derive(Clone, Debug, Default)]
pub struct Table {
    pub headers: Vec<String>,
    pub rows: Vec<Row>,
}

#[derive(Clone, Debug, Default)]
pub struct Row {
    /// Unique within the page: what the browser test matches with the JSON.
    pub key: String,
    /// `pass`, `fail`, `finding`, `undetermined`, `skipped`; comparisons'
    /// `reference`, `agrees`, `overlaps`, `differs`; a benchmark's `within`,
    /// `slower` (colours the row).
    pub verdict: String,
    pub cells: Vec<String>,
    /// Figures behind the row's verdict, shown under it.
    pub figures: Vec<Figure>,
}

impl Table {
    pub fn new(headers: &[&str], rows: Vec<Row>) -> Table {
        Table { headers: headers.iter().map(|h| h.to_string()).collect(), rows }
    }
}

/// `report_rows` of a JSON document whose page is keyed by it (compare,
/// bench): `[{key, verdict}]`, in the page's order.
pub fn report_rows(verdicts: &[(String, &'static str)]) -> serde_json::Value {
    serde_json::Value::Array(verdicts.iter().map(|(k, v)| serde_json::json!({"key": k, "verdict": v})).collect())
}

/// Make the report folder `dir` and write `doc` into it as `file`
/// (pretty JSON, atomically), before the page that links it.
pub fn start(dir: &Path, file: &str, doc: &serde_json::Value) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(super::io(dir))?;
    let text = serde_json::to_string_pretty(doc).expect("JSON values serialize") + "\n";
    super::write_atomic(&dir.join(file), text.as_bytes())
}

/// A PNG file in the report folder and what it shows.
#[derive(Clone, Debug, Default)]
pub struct Figure {
    pub file: String,
    pub caption: String,
}

/// `s` safe in HTML text and attribute values.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&#39;")
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1200px;padding:0 1em;color:#222}\
h1{margin-bottom:.2em}.summary{font-size:1.1em;padding:.5em .8em;border-radius:4px;background:#eee}\
.summary.pass{background:#dff0d8}.summary.fail{background:#f2dede}\
table{border-collapse:collapse;width:100%;margin:1em 0;font-size:.9em}\
th,td{border:1px solid #ccc;padding:.3em .5em;text-align:left;vertical-align:top}th{background:#f4f4f4}\
tr.pass td.verdict{background:#dff0d8}tr.fail td.verdict{background:#f2dede;font-weight:bold}\
tr.finding td.verdict{background:#fcf8e3}tr.undetermined td.verdict{background:#f2dede}\
tr.skipped td.verdict{background:#eee;color:#777}tr.reference td.verdict{background:#eee}\
tr.agrees td.verdict,tr.overlaps td.verdict,tr.within td.verdict{background:#dff0d8}\
tr.differs td.verdict,tr.slower td.verdict{background:#fcf8e3}\
figure{margin:.5em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.85em;color:#555}\
details{margin:.2em 0}dl{display:grid;grid-template-columns:max-content auto;gap:.2em 1em;font-size:.85em}\
dt{font-weight:bold}dd{margin:0;word-break:break-all}";

/// The page as HTML.
pub fn render(page: &Page, provenance: &Provenance) -> String {
    let mut h = String::with_capacity(16 << 10);
    h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
    h += &format!("<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n", escape(&page.title));
    h += &format!("<h1>{}</h1>\n", escape(&page.title));
    let class = match page.passed {
        Some(true) => " pass",
        Some(false) => " fail",
        None => "",
    };
    h += &format!("<p class=\"summary{class}\" id=\"summary\">{}</p>\n", escape(&page.summary));
    if !page.files.is_empty() {
        let links: Vec<String> =
            page.files.iter().map(|(label, f)| format!("<a href=\"{}\">{}</a>", escape(f), escape(label))).collect();
        h += &format!("<p>Files: {}</p>\n", links.join(" · "));
    }
    for s in &page.sections {
        h += &format!("<h2>{}</h2>\n", escape(&s.title));
        if !s.intro.is_empty() {
            h += &format!("<p>{}</p>\n", escape(&s.intro));
        }
        if let Some(t) = &s.table {
            h += "<table>\n<tr>";
            for c in &t.headers {
                h += &format!("<th>{}</th>", escape(c));
            }
            h += "</tr>\n";
            for r in &t.rows {
                h += &format!(
                    "<tr class=\"{v}\" data-key=\"{k}\" data-verdict=\"{v}\">",
                    v = escape(&r.verdict),
                    k = escape(&r.key)
                );
                for (i, c) in r.cells.iter().enumerate() {
                    let cls = if t.headers.get(i).is_some_and(|x| x == "verdict") { " class=\"verdict\"" } else { "" };
                    h += &format!("<td{cls}>{}</td>", escape(c));
                }
                h += "</tr>\n";
                if !r.figures.is_empty() {
                    h += &format!("<tr class=\"figures\"><td colspan=\"{}\">", t.headers.len().max(1));
                    for f in &r.figures {
                        h += &figure(f);
                    }
                    h += "</td></tr>\n";
                }
            }
            h += "</table>\n";
        }
        for f in &s.figures {
            h += &figure(f);
        }
    }
    h += "<h2>Provenance</h2>\n<dl>\n";
    let v = serde_json::to_value(provenance).unwrap_or_default();
    if let Some(m) = v.as_object() {
        for (k, x) in m {
            let text = match x {
                serde_json::Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            h += &format!("<dt>{}</dt><dd>{}</dd>\n", escape(k), escape(&text));
        }
    }
    h += "</dl>\n</body>\n</html>\n";
    h
}

fn figure(f: &Figure) -> String {
    format!(
        "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
        escape(&f.file),
        escape(&f.caption),
        escape(&f.caption)
    )
}

/// Write `DIR/index.html` (atomically); the figures and files it names must
/// already be in `dir`.
pub fn write(dir: &Path, page: &Page, provenance: &Provenance) -> Result<PathBuf, Error> {
    let path = dir.join("index.html");
    super::write_atomic(&path, render(page, provenance).as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_carry_their_key_and_verdict_and_text_is_escaped() {
        let page = Page {
            title: "t <1>".into(),
            summary: "s & more".into(),
            passed: Some(false),
            sections: vec![Section {
                title: "cases".into(),
                table: Some(Table {
                    headers: vec!["case".into(), "verdict".into()],
                    rows: vec![Row {
                        key: "a\"b".into(),
                        verdict: "fail".into(),
                        cells: vec!["<x>".into(), "FAIL".into()],
                        figures: vec![Figure { file: "a.png".into(), caption: "c".into() }],
                    }],
                }),
                ..Section::default()
            }],
            files: vec![("JSON".into(), "r.json".into())],
        };
        let p = crate::report::provenance::Provenance::capture(1);
        let h = render(&page, &p);
        assert!(h.contains("<title>t &lt;1&gt;</title>"));
        assert!(h.contains("class=\"summary fail\""));
        assert!(h.contains("data-key=\"a&quot;b\" data-verdict=\"fail\""));
        assert!(h.contains("<td>&lt;x&gt;</td><td class=\"verdict\">FAIL</td>"));
        assert!(h.contains("<img src=\"a.png\""));
        assert!(h.contains("<a href=\"r.json\">JSON</a>"));
        assert!(!h.contains("http"), "nothing is fetched from elsewhere");
    }
}
