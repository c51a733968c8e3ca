//! A sweep file expanded into tasks: axes crossed in the file's order,
//! every cell checked as a scene, stable task ids and seeds.

use super::file::SweepFile;
use super::{Error, MAX_TASKS, Plan, Task};
use crate::scene::{self, Loaded, SceneError, Source};
use std::path::Path;

/// One axis of a sweep: a scene key path and its values (YAML, inline).
struct Axis {
    key: String,
    values: Vec<String>,
}

/// Sweep files are small; larger ones are refused before parsing.
const MAX_FILE_BYTES: u64 = 1 << 20;

/// A YAML value inline (flow style), as a `--set` value.
fn flow(v: &serde_yaml::Value) -> String {
    use serde_yaml::Value;
    match v {
        Value::Sequence(s) => format!("[{}]", s.iter().map(flow).collect::<Vec<_>>().join(", ")),
        Value::Mapping(m) => {
            format!("{{{}}}", m.iter().map(|(k, v)| format!("{}: {}", flow(k), flow(v))).collect::<Vec<_>>().join(", "))
        }
        Value::Tagged(t) => flow(&t.value),
        Value::String(s) => flow_string(s),
        other => serde_yaml::to_string(other).map(|s| s.trim_end().to_owned()).unwrap_or_default(),
    }
}

/// A string plain when it reads back as the same string, else
/// double-quoted with escapes: never a block scalar, never a newline (one
/// command per line in `commands.txt`).
fn flow_string(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars().all(|c| c.is_ascii_alphanumeric() || "_-./".contains(c))
        && serde_yaml::from_str::<serde_yaml::Value>(s).ok() == Some(serde_yaml::Value::String(s.to_owned()));
    if plain {
        return s.to_owned();
    }
    let mut q = String::from('"');
    for c in s.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            '\t' => q.push_str("\\t"),
            c if c.is_control() => q.push_str(&format!("\\u{:04x}", c as u32)),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

/// Read, check and expand a sweep file.
pub fn load(path: &Path) -> Result<Plan, Error> {
    let origin = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|e| SceneError::new(&origin, None, format!("cannot read: {e}")))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(
            SceneError::new(&origin, None, format!("{} bytes; a sweep file is at most 1 MiB", meta.len())).into()
        );
    }
    let src = Source::read(path)?;
    scene::check_flow_depth(&src.origin, &src.text)?;
    let f: SweepFile = serde_yaml::from_str(&src.text).map_err(|e| scene::from_yaml(&src, &e))?;
    expand(&f, &src)
}

fn key_of<'a>(src: &Source, section: &str, k: &'a serde_yaml::Value) -> Result<&'a str, SceneError> {
    k.as_str().filter(|s| !s.is_empty()).ok_or_else(|| {
        SceneError::new(
            &src.origin,
            at(src, section),
            format!("{section}: keys must be scene key paths such as model.shift"),
        )
    })
}

fn at(src: &Source, path: &str) -> Option<(usize, usize)> {
    scene::locate::find(&src.text, path)
        .or_else(|| scene::locate::find(&src.text, path.split('.').next().unwrap_or("")))
}

fn expand(f: &SweepFile, src: &Source) -> Result<Plan, Error> {
    let err = |path: &str, msg: String| -> Error { SceneError::new(&src.origin, at(src, path), msg).into() };
    // The base scene: `bundled:NAME`, a file next to the sweep file, or a
    // bundled scene's name.
    let dir = src.dir.clone().unwrap_or_default();
    let file = dir.join(&f.scene);
    let named = f.scene.strip_prefix(crate::bundled::PREFIX);
    let (scene_ref, base) = if let Some(name) = named {
        match crate::bundled::find(name) {
            Some(b) => (b.name.to_owned(), b.source()),
            None => {
                let names: Vec<&str> = crate::bundled::ALL.iter().map(|b| b.name).collect();
                return Err(err(
                    "scene",
                    format!("scene: {:?}: no bundled scene of that name; allowed: {}", f.scene, names.join(", ")),
                ));
            }
        }
    } else if file.is_file() {
        let abs = std::fs::canonicalize(&file).unwrap_or(file);
        let base = Source::read(&abs).map_err(|e| err("scene", format!("scene: {e}")))?;
        // The commands name it: a path that is not UTF-8 would name another file.
        let name = abs.to_str().map(str::to_owned).ok_or_else(|| {
            err("scene", format!("scene: {} is not UTF-8 text, which the commands cannot name exactly", abs.display()))
        })?;
        (name, base)
    } else if let Some(b) = crate::bundled::find(&f.scene) {
        (b.name.to_owned(), b.source())
    } else {
        let names: Vec<&str> = crate::bundled::ALL.iter().map(|b| b.name).collect();
        return Err(err(
            "scene",
            format!(
                "scene: {:?} is neither a file (relative to the sweep file) nor a bundled scene; bundled: {}",
                f.scene,
                names.join(", ")
            ),
        ));
    };
    let mut fixed = Vec::new();
    for (k, v) in &f.set {
        let k = key_of(src, "set", k)?;
        reserved(src, "set", k)?;
        fixed.push((k.to_owned(), format!("{k}={}", flow(v))));
    }
    let mut axes: Vec<Axis> = Vec::new();
    for (k, v) in &f.axes {
        let k = key_of(src, "axes", k)?;
        let values: Vec<String> = match v.as_sequence() {
            Some(s) if !s.is_empty() => s.iter().map(flow).collect(),
            _ => return Err(err(&format!("axes.{k}"), format!("axes.{k}: must be a non-empty list of values"))),
        };
        reserved(src, "axes", k)?;
        // A repeated value would plan the same cells twice, under two ids.
        // (Two spellings of one value, `2.0` and `2`, are found below, where
        // the cells are loaded.)
        if let Some(twice) = scene::first_repeat(&values) {
            return Err(err(&format!("axes.{k}"), format!("axes.{k}: the value {twice} is listed twice")));
        }
        // One key inside another (`model` and `model.shift`) would let one
        // override the other silently.
        let overlaps = |a: &str| a == k || a.starts_with(&format!("{k}.")) || k.starts_with(&format!("{a}."));
        if let Some(f) = fixed.iter().find(|f| overlaps(&f.0)) {
            return Err(err(
                &format!("axes.{k}"),
                format!("axes.{k}: overlaps `set` key {}; give it in one place", f.0),
            ));
        }
        if let Some(a) = axes.iter().find(|a| overlaps(&a.key)) {
            return Err(err(&format!("axes.{k}"), format!("axes.{k}: overlaps axis {}; give it in one place", a.key)));
        }
        axes.push(Axis { key: k.to_owned(), values });
    }
    let cells = axes.iter().try_fold(1u64, |n, a| n.checked_mul(a.values.len() as u64)).unwrap_or(u64::MAX);
    let total = cells.saturating_mul(f.seeds.count.0);
    if total > MAX_TASKS {
        return Err(err(
            "seeds",
            format!("{cells} cells × {} seeds = {total} tasks; allowed: at most {MAX_TASKS}", f.seeds.count.0),
        ));
    }
    if f.seeds.from.checked_add(f.seeds.count.0 - 1).is_none() {
        return Err(err("seeds.from", format!("seeds.from: {} + count overflows u64", f.seeds.from)));
    }
    let quantities: Vec<String> =
        f.keep.quantities.iter().map(|q| flow(&serde_yaml::to_value(q).expect("a name"))).collect();
    if quantities.is_empty() {
        return Err(err("keep.quantities", "keep.quantities: name at least one observable".into()));
    }
    let mut observe = vec![format!("observe.quantities=[{}]", quantities.join(", "))];
    if let Some(e) = f.keep.every {
        observe.push(format!("observe.every={}", e.0));
    }
    // Row-major: the first axis varies slowest.
    let values_of = |cell: usize| -> Vec<String> {
        let mut rest = cell;
        let mut values = vec![String::new(); axes.len()];
        for (i, a) in axes.iter().enumerate().rev() {
            values[i] = a.values[rest % a.values.len()].clone();
            rest /= a.values.len();
        }
        values
    };
    let sets_of = |values: &[String]| -> Vec<String> {
        let mut sets: Vec<String> = fixed.iter().map(|f| f.1.clone()).collect();
        sets.extend(axes.iter().zip(values).map(|(a, v)| format!("{}={v}", a.key)));
        sets.extend(observe.iter().cloned());
        sets
    };
    // Every cell is checked once, with its first seed (a seed cannot make a
    // scene invalid), and its resolved scene must be no other cell's.
    let first_of = |values: &[String], sets: &[String]| -> Result<Loaded, Error> {
        let mut first = sets.to_vec();
        first.push(format!("seed={}", f.seeds.from));
        check_cell(src, &base, &first, &fixed, &axes, values)
    };
    let mut scenes: std::collections::HashMap<u64, usize> = std::collections::HashMap::new();
    let mut tasks = Vec::with_capacity(total as usize);
    for cell in 0..cells as usize {
        let values = values_of(cell);
        let sets = sets_of(&values);
        let loaded = first_of(&values, &sets)?;
        let resolved = loaded.resolved_yaml();
        match scenes.entry(xxhash_rust::xxh3::xxh3_64(resolved.as_bytes())) {
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(cell);
            }
            std::collections::hash_map::Entry::Occupied(e) => {
                let earlier = values_of(*e.get());
                if first_of(&earlier, &sets_of(&earlier))?.resolved_yaml() == resolved {
                    return Err(same_scene(src, &axes, &earlier, &values));
                }
            }
        }
        if let Some(from) = f.keep.from_step.filter(|&from| from > loaded.run.steps) {
            let cell: Vec<String> = axes.iter().zip(&values).map(|(a, v)| format!("{}={v}", a.key)).collect();
            return Err(err(
                "keep.from_step",
                format!(
                    "keep.from_step: {from} is after the last step {} of the tasks{}; allowed: 0 to {}",
                    loaded.run.steps,
                    if cell.is_empty() { String::new() } else { format!(" (cell {})", cell.join(", ")) },
                    loaded.run.steps
                ),
            ));
        }
        for s in 0..f.seeds.count.0 {
            let seed = f.seeds.from + s;
            let mut sets = sets.clone();
            sets.push(format!("seed={seed}"));
            tasks.push(Task {
                id: format!("t{:06}", tasks.len()),
                cell,
                values: values.clone(),
                seed,
                sets,
                args: Vec::new(),
            });
        }
    }
    Ok(Plan {
        name: f.name.0.clone(),
        scene: scene_ref,
        axes: axes.into_iter().map(|a| a.key).collect(),
        quantities,
        from_step: f.keep.from_step,
        tasks,
        suite: None,
    })
}

/// Two cells that resolve to the same scene (one value in two spellings,
/// `2.0` and `2`, or two values the scene cannot tell apart) would plan the
/// same runs twice under two ids: the error names the first axis whose
/// values differ.
fn same_scene(src: &Source, axes: &[Axis], a: &[String], b: &[String]) -> Error {
    let i = (0..axes.len()).find(|&i| a[i] != b[i]).unwrap_or(0);
    let k = &axes[i].key;
    SceneError::new(
        &src.origin,
        at(src, &format!("axes.{k}")),
        format!("axes.{k}: the values {} and {} give the same scene; list each value once", a[i], b[i]),
    )
    .into()
}

/// Keys the sweep itself sets in every task: the seed (the `seeds` block)
/// and what is observed (the `keep` block).
fn reserved(src: &Source, section: &str, k: &str) -> Result<(), SceneError> {
    let owner = match k.split('.').next() {
        Some("seed") => "seeds",
        Some("observe") => "keep",
        _ => return Ok(()),
    };
    Err(SceneError::new(
        &src.origin,
        at(src, &format!("{section}.{k}")),
        format!("{section}.{k}: the sweep sets {k} in every task; give it in the `{owner}` block"),
    ))
}

/// Load one cell; an error caused by an override is reported at that
/// override's key in the sweep file.
fn check_cell(
    src: &Source,
    base: &Source,
    sets: &[String],
    fixed: &[(String, String)],
    axes: &[Axis],
    values: &[String],
) -> Result<Loaded, Error> {
    let e = match scene::load(base, sets) {
        Ok(l) => return Ok(l),
        Err(e) => e,
    };
    let culprit = |origin: &str| -> Option<String> {
        let set = origin.strip_prefix("--set ")?;
        let key = set.split_once('=')?.0;
        if fixed.iter().any(|f| f.0 == key) {
            return Some(format!("set.{key}"));
        }
        axes.iter().any(|a| a.key == key).then(|| format!("axes.{key}"))
    };
    let path = culprit(&e.origin).unwrap_or_else(|| "scene".into());
    let cell: Vec<String> = axes.iter().zip(values).map(|(a, v)| format!("{}={v}", a.key)).collect();
    let what = if cell.is_empty() { String::new() } else { format!(" (cell {})", cell.join(", ")) };
    Err(SceneError::new(&src.origin, at(src, &path), format!("{path}{what}: {e}")).into())
}
