//! The acceptance suite's results as files for other programs: JUnit XML
//! (with the provenance as properties), the JSON document of docs/json.md
//! and the tab-separated table. `verify` and the merge of a verify plan
//! write the same bytes through these.

use super::provenance::Provenance;
use crate::verify::Row;

/// The suite as JUnit XML with the provenance as properties.
pub fn junit(rows: &[Row], secs: f64, p: &Provenance) -> String {
    let props: Vec<(String, String)> = match serde_json::to_value(p) {
        Ok(serde_json::Value::Object(m)) => m
            .into_iter()
            .map(|(k, v)| {
                let text = match v {
                    serde_json::Value::String(s) => s,
                    serde_json::Value::Array(a) => {
                        a.iter().map(|x| x.as_str().map_or(x.to_string(), str::to_owned)).collect::<Vec<_>>().join(" ")
                    }
                    other => other.to_string(),
                };
                (format!("provenance.{k}"), text)
            })
            .collect(),
        _ => Vec::new(),
    };
    crate::verify::junit(rows, secs, &p.started_utc, &props)
}

/// The suite as the JSON document of docs/json.md.
pub fn json(rows: &[Row], mode: &str, secs: f64, provenance: &Provenance) -> serde_json::Value {
    use serde_json::json;
    let count = |v: crate::verify::Verdict| rows.iter().filter(|r| r.verdict == v).count();
    let mut laws: Vec<&str> = rows.iter().map(|r| r.law).collect();
    laws.dedup();
    let keys = crate::verify::keys(rows);
    let rows: Vec<serde_json::Value> = rows
        .iter()
        .zip(keys)
        .map(|(r, key)| {
            json!({
                "key": key,
                "law": r.law,
                "variant": r.variant,
                "model": r.model(),
                "regime": r.regime,
                "params": r.params,
                "checks": r.checks,
                "verdict": r.verdict.key(),
                "reason": r.reason,
                "measured": r.measured,
                "expected": r.expected,
                "seeds": r.seeds,
                "seconds": r.seconds,
            })
        })
        .collect();
    json!({
        "kind": "ripples-verify",
        "format_version": 1,
        "mode": mode,
        "laws": laws,
        "result": if count(crate::verify::Verdict::Fail) + count(crate::verify::Verdict::Undetermined) == 0 { "pass" } else { "fail" },
        "counts": {
            "rows": rows.len(),
            "pass": count(crate::verify::Verdict::Pass),
            "fail": count(crate::verify::Verdict::Fail),
            "finding": count(crate::verify::Verdict::Finding),
            "undetermined": count(crate::verify::Verdict::Undetermined),
        },
        "seconds": secs,
        "rows": rows,
        "provenance": provenance,
    })
}

/// One line per row: verdict, law, regime, measured, expected.
pub fn tsv(rows: &[Row]) -> String {
    rows.iter()
        .map(|r| format!("{}\t{}\t{}\t{}\t{}\n", r.verdict.name(), r.law, r.regime, r.measured, r.expected))
        .collect()
}
