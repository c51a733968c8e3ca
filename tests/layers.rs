//! The module graph as ARCHITECTURE.md draws it: every module's imports
//! (`use` lines and paths in code, test modules included) point to its own
//! layer or a lower one, and no modules import each other in a circle —
//! neither the top-level modules of a crate nor the files of one folder.
//!
//! Run alone with `cargo test --release --test tests layers`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers of each crate, lowest first; a module may import from its
/// own layer and the ones before it. `cli` stands for the binary
/// (`src/main.rs` and `src/cli/`), which sees the library as `ripples`.
const CORE: &[&[&str]] = &[
    &["lattice", "rng", "fenwick", "update", "threads", "junit"],
    &["metropolis", "binomial", "init", "observe", "stats"],
    &["model"],
    &["tracers"],
    &["engine"],
    &["ensemble"],
    &["verify", "compare"],
    &["cost", "conformance"],
];
const BOUNDARY: &[&[&str]] =
    &[&["core"], &["scene"], &["bundled"], &["report"], &["bench", "sweep"], &["kit"], &["cli"]];

/// `prefix::` followed by a path tree (`a::b`, `{a, b::{c, d}}`): the first
/// segment of every path in it.
fn first_segments(text: &str, prefix: &str) -> Vec<String> {
    let mut out = Vec::new();
    let bytes = text.as_bytes();
    let mut at = 0;
    while let Some(i) = text[at..].find(prefix) {
        let start = at + i;
        at = start + prefix.len();
        let ident_before = start > 0 && (bytes[start - 1].is_ascii_alphanumeric() || bytes[start - 1] == b'_');
        if ident_before || !text[at..].starts_with("::") {
            continue;
        }
        tree(&text[at + 2..], &mut out);
    }
    out
}

/// The first segments of the tree at the start of `s`.
fn tree(s: &str, out: &mut Vec<String>) {
    let s = s.trim_start();
    if let Some(inner) = s.strip_prefix('{') {
        let mut depth = 0;
        let mut item = String::new();
        for c in inner.chars() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => break,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    tree(&item, out);
                    item.clear();
                    continue;
                }
                _ => {}
            }
            item.push(c);
        }
        tree(&item, out);
    } else {
        let ident: String = s.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        if !ident.is_empty() && ident != "self" {
            out.push(ident);
        }
    }
}

/// The text without comments (doc links are not imports) and without the
/// contents of string literals.
fn code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    let mut in_str = false;
    while let Some(c) = chars.next() {
        if in_str {
            match c {
                '\\' => {
                    chars.next();
                }
                '"' => {
                    in_str = false;
                    out.push('"');
                }
                '\n' => out.push('\n'),
                _ => {}
            }
            continue;
        }
        match (c, chars.peek()) {
            ('/', Some('/')) => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        out.push('\n');
                        break;
                    }
                }
            }
            ('"', _) => {
                in_str = true;
                out.push('"');
            }
            // A char literal '"' must not open a string.
            ('\'', Some('"')) => {
                chars.next();
                out.push_str("'\"");
            }
            _ => out.push(c),
        }
    }
    out
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(files(&p));
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// `a -> b` edges between the top-level modules of the crate at `src`,
/// and between the files of each folder (siblings, not parent and child).
struct Graph {
    top: BTreeMap<String, BTreeSet<String>>,
    siblings: BTreeMap<PathBuf, BTreeMap<String, BTreeSet<String>>>,
}

fn graph(src: &Path, binary: bool) -> Graph {
    let mut g = Graph { top: BTreeMap::new(), siblings: BTreeMap::new() };
    for f in files(src) {
        let rel = f.strip_prefix(src).unwrap();
        let parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().trim_end_matches(".rs").to_owned()).collect();
        let top = match parts[0].as_str() {
            "main" | "cli" if binary => "cli".to_owned(),
            "lib" => continue,
            t => t.to_owned(),
        };
        let text = code(&std::fs::read_to_string(&f).unwrap());
        let mut targets = first_segments(&text, "crate");
        if top == "cli" {
            targets.extend(first_segments(&text, "ripples"));
        }
        if binary && top != "cli" {
            targets.extend(first_segments(&text, "ripples_core").into_iter().map(|_| "core".to_owned()));
        }
        for t in targets {
            // The root crate sees the core's modules through its re-exports.
            let t = if binary && CORE.iter().any(|l| l.contains(&t.as_str())) { "core".to_owned() } else { t };
            // Items of the crate root (`crate::VERSION`) are not modules.
            let module = t == "core" || src.join(format!("{t}.rs")).exists() || src.join(&t).join("mod.rs").exists();
            let t = if binary && t == "main" { "cli".to_owned() } else { t };
            if module && t != top {
                g.top.entry(top.clone()).or_default().insert(t);
            }
        }
        // Siblings: `super::x` from `dir/y.rs` (or `dir/y/mod.rs`) to `dir/x`.
        let (folder, me) = match parts.as_slice() {
            [.., _, last] if last == "mod" => (rel.parent().unwrap().parent().unwrap(), &parts[parts.len() - 2]),
            [.., last] => (rel.parent().unwrap(), last),
            [] => unreachable!(),
        };
        if me == "mod" || me == "lib" || me == "main" {
            continue;
        }
        let dir = src.join(folder);
        for t in first_segments(&text, "super") {
            let sibling = dir.join(format!("{t}.rs")).exists() || dir.join(&t).join("mod.rs").exists();
            if sibling && &t != me {
                g.siblings.entry(folder.to_owned()).or_default().entry(me.clone()).or_default().insert(t);
            }
        }
    }
    g
}

/// A circle in `edges`, as the list of its modules, if there is one.
fn circle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == n) {
            let mut c = path[i..].to_vec();
            c.push(n.to_owned());
            return Some(c);
        }
        if done.contains(n) {
            return None;
        }
        path.push(n.to_owned());
        for m in edges.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, edges, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(n.to_owned());
        None
    }
    let mut done = BTreeSet::new();
    edges.keys().find_map(|n| visit(n, edges, &mut Vec::new(), &mut done))
}

fn check(name: &str, src: &Path, layers: &[&[&str]], binary: bool) -> Vec<String> {
    let layer = |m: &str| layers.iter().position(|l| l.contains(&m));
    let g = graph(src, binary);
    let mut problems = Vec::new();
    for (from, tos) in &g.top {
        let Some(lf) = layer(from) else {
            problems.push(format!("{name}: module `{from}` has no layer in tests/layers.rs"));
            continue;
        };
        for to in tos {
            match layer(to) {
                None => problems.push(format!("{name}: `{from}` imports `{to}`, which has no layer")),
                Some(lt) if lt > lf => {
                    problems.push(format!("{name}: `{from}` (layer {lf}) imports `{to}` (layer {lt}), a higher layer"))
                }
                Some(_) => {}
            }
        }
    }
    if let Some(c) = circle(&g.top) {
        problems.push(format!("{name}: import circle {}", c.join(" → ")));
    }
    for (folder, edges) in &g.siblings {
        if let Some(c) = circle(edges) {
            problems.push(format!("{name}: import circle in {}: {}", folder.display(), c.join(" → ")));
        }
    }
    problems
}

#[test]
fn layers_point_down_and_no_modules_import_each_other_in_a_circle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut problems = check("ripples-core", &root.join("crates/ripples-core/src"), CORE, false);
    problems.extend(check("ripples", &root.join("src"), BOUNDARY, true));
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// The checker sees what it must: braces, `self`, paths in code, and not
/// comments or strings; and it finds a planted circle.
#[test]
fn the_layer_checker_reads_use_trees_and_finds_a_circle() {
    let text = code("use crate::{a::{self, X}, b};\n// crate::c\nlet s = \"crate::d\"; crate::e::f();\nuse super::g;");
    assert_eq!(first_segments(&text, "crate"), ["a", "b", "e"]);
    assert_eq!(first_segments(&text, "super"), ["g"]);
    let edges: BTreeMap<String, BTreeSet<String>> = [("x", "y"), ("y", "z"), ("z", "x")]
        .into_iter()
        .map(|(a, b)| (a.to_owned(), BTreeSet::from([b.to_owned()])))
        .collect();
    assert_eq!(circle(&edges).unwrap(), ["x", "y", "z", "x"]);
}
