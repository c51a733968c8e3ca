//! Where keys are in a scene's text, for errors that serde cannot place
//! (duplicate keys, cross-field checks). A tolerant scanner for the subset
//! of YAML that scenes use: block mappings and flow mappings `{ a: 1 }`,
//! plain or quoted keys. Keys inside sequences are not indexed; callers
//! fall back to the parent. The text of block scalars (`|`, `>`) and of
//! quoted scalars spanning lines is skipped: a line such as `seed: 5` in a
//! description is not a key.

/// Every key with its dotted path and 1-based line and column, in order.
pub fn keys(src: &str) -> Vec<(String, usize, usize)> {
    let mut out = Vec::new();
    let mut stack: Vec<(usize, String)> = Vec::new();
    // Inside a block scalar: the indentation of its key (its text is
    // indented deeper). Inside a quoted scalar: its quote character.
    let mut block_above: Option<usize> = None;
    let mut open_quote: Option<char> = None;
    for (ln, raw) in src.lines().enumerate() {
        if let Some(q) = open_quote {
            open_quote = if closes(raw, q) { None } else { Some(q) };
            continue;
        }
        let indent = raw.len() - raw.trim_start_matches(' ').len();
        if let Some(above) = block_above {
            if raw.trim().is_empty() || indent > above {
                continue;
            }
            block_above = None;
        }
        let line = strip_comment(raw);
        let rest = line[indent..].trim_end();
        if rest.is_empty() || rest.starts_with("---") {
            continue;
        }
        while stack.last().is_some_and(|(i, _)| *i >= indent) {
            stack.pop();
        }
        let parent = stack.last().map(|(_, p)| p.clone()).unwrap_or_default();
        if rest.starts_with('-') || parent.ends_with("[]") {
            // A sequence item: its contents are not indexed.
            stack.push((indent, format!("{parent}[]")));
            continue;
        }
        let Some((key, value, value_col)) = split_key(rest) else { continue };
        let path = join(&parent, key);
        out.push((path.clone(), ln + 1, indent + 1));
        if value.starts_with(['|', '>']) {
            block_above = Some(indent);
        } else if let Some(q) = value.chars().next().filter(|c| matches!(c, '"' | '\'')) {
            if !closes(&value[1..], q) {
                open_quote = Some(q);
            }
        } else if value.starts_with('{') {
            flow(value, &path, ln + 1, indent + value_col + 1, &mut out);
        } else if value.is_empty() {
            stack.push((indent, path));
        }
    }
    out
}

/// The position of the last occurrence of `path` (the last is the one that
/// a duplicate-key error is about; otherwise there is only one).
pub fn find(src: &str, path: &str) -> Option<(usize, usize)> {
    keys(src).into_iter().rev().find(|(p, ..)| p == path).map(|(_, l, c)| (l, c))
}

/// The first key path that occurs twice.
pub fn duplicate(src: &str) -> Option<(String, usize, usize)> {
    let all = keys(src);
    all.iter().enumerate().find_map(|(i, (p, l, c))| all[..i].iter().any(|(q, ..)| q == p).then(|| (p.clone(), *l, *c)))
}

fn join(parent: &str, key: &str) -> String {
    if parent.is_empty() { key.to_owned() } else { format!("{parent}.{key}") }
}

fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    let mut escaped = false;
    for (i, c) in line.char_indices() {
        if std::mem::take(&mut escaped) {
            continue;
        }
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            // `\"` does not end a double-quoted scalar.
            (Some('"'), '\\') => escaped = true,
            (Some(q), c) if c == q => quote = None,
            (None, '#') if i == 0 || line[..i].ends_with([' ', '\t']) => return &line[..i],
            _ => {}
        }
    }
    line
}

/// Whether `s` (the text after an opening quote `q`) closes the quoted
/// scalar: an unescaped `"`, or a `'` not doubled.
fn closes(s: &str, q: char) -> bool {
    let mut chars = s.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if q == '"' => {
                chars.next();
            }
            '\'' if q == '\'' && chars.peek() == Some(&'\'') => {
                chars.next();
            }
            c if c == q => return true,
            _ => {}
        }
    }
    false
}

/// A key without the quotes around it (`"seed"` → `seed`).
fn unquote(key: &str) -> &str {
    ['"', '\''].iter().find_map(|&q| key.strip_prefix(q).and_then(|k| k.strip_suffix(q))).unwrap_or(key)
}

/// `key: value` → (key, value, byte offset of value). Plain keys, and keys
/// in quotes without escapes (`"seed": 1`).
fn split_key(s: &str) -> Option<(&str, &str, usize)> {
    let colon = s.find(": ").or_else(|| s.ends_with(':').then(|| s.len() - 1))?;
    let key = unquote(s[..colon].trim());
    if key.is_empty() || key.contains(['{', '[', '"', '\'', ',', '\\']) {
        return None;
    }
    let after = &s[colon + 1..];
    let value = after.trim_start();
    Some((key, value, colon + 1 + (after.len() - value.len())))
}

/// Keys of a flow mapping starting at `s` (which begins with `{`).
fn flow(s: &str, base: &str, line: usize, col0: usize, out: &mut Vec<(String, usize, usize)>) {
    let mut paths = vec![base.to_owned()];
    let mut token_start: Option<usize> = None;
    let mut last_key = String::new();
    let mut seq_depth = 0usize;
    let bytes = s.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i] as char;
        match c {
            '[' => seq_depth += 1,
            ']' => seq_depth = seq_depth.saturating_sub(1),
            '{' if seq_depth == 0 => {
                if i > 0 {
                    let parent = paths.last().cloned().unwrap_or_default();
                    paths.push(join(&parent, &last_key));
                }
                token_start = None;
            }
            '}' if seq_depth == 0 => {
                paths.pop();
                if paths.is_empty() {
                    return;
                }
            }
            ',' if seq_depth == 0 => token_start = None,
            ':' if seq_depth == 0 => {
                if let Some(st) = token_start {
                    let key = unquote(s[st..i].trim());
                    last_key = key.to_owned();
                    let parent = paths.last().cloned().unwrap_or_default();
                    out.push((join(&parent, key), line, col0 + st));
                }
                token_start = None;
            }
            ' ' => {}
            _ if seq_depth == 0 && token_start.is_none() => token_start = Some(i),
            _ => {}
        }
        i += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_and_flow_keys_are_found_with_their_positions() {
        let src = "name: a\nmodel: { window: 32, shift: 8 }\ninitial:\n  kind: flat # c\n  height: 5\n";
        let k = keys(src);
        let names: Vec<&str> = k.iter().map(|(p, ..)| p.as_str()).collect();
        assert_eq!(
            names,
            ["name", "model", "model.window", "model.shift", "initial", "initial.kind", "initial.height"]
        );
        assert_eq!(find(src, "model.shift"), Some((2, 22)));
        assert_eq!(find(src, "initial.height"), Some((5, 3)));
    }

    /// The text of block scalars and of quoted scalars spanning lines holds
    /// no keys, and quoted keys are keys.
    #[test]
    fn scalar_text_is_not_taken_for_keys_and_quoted_keys_are() {
        let src = "description: |\n  seed: 5\n\n  model: x\nseed: 1\n\
                   note: \"a\\\" b\n  model: y\"\nmodel:\n  window: 3\n  text: >-\n    window: 4\n  'shift': 2\n\
                   \"steps\": 9\nname: 'it''s'\n";
        let k = keys(src);
        let names: Vec<&str> = k.iter().map(|(p, ..)| p.as_str()).collect();
        assert_eq!(
            names,
            ["description", "seed", "note", "model", "model.window", "model.text", "model.shift", "steps", "name"]
        );
        assert_eq!(duplicate(src), None);
        assert_eq!(find(src, "seed"), Some((5, 1)));
        assert_eq!(find(src, "model.shift"), Some((12, 3)));
        assert_eq!(find(src, "steps"), Some((13, 1)));
        // An escaped quote before a ` #` inside a quoted value, and quoted
        // keys in a flow mapping.
        let src = "description: \"say \\\"hi # there\"\nseed: 1\nmodel: {\"window\": 8, window: 9}\n";
        assert_eq!(duplicate(src), Some(("model.window".into(), 3, 22)));
        assert_eq!(find(src, "seed"), Some((2, 1)));
    }

    #[test]
    fn the_second_occurrence_of_a_duplicate_key_is_reported() {
        let src = "seed: 1\nmodel:\n  window: 3\n  window: 4\nseed: 2\n";
        assert_eq!(duplicate(src), Some(("model.window".into(), 4, 3)));
    }
}
