//! Scene files: reading, `--set` overrides, validation, and conversion to
//! core types. Scene types (`schema`) exist only here and in `report`; the
//! engine sees [`RunSpec`](crate::engine::RunSpec).

mod error;
pub mod locate;
mod messages;
mod profile;
pub mod schema;
mod validate;

pub use crate::model::bfs::{mass_excess, mass_limit};

pub use error::SceneError;
pub use validate::file_hash;

use crate::engine::OutputSpec;
use crate::engine::RunSpec;
use schema::Scene;
use std::path::{Path, PathBuf};

/// Scene files larger than this are refused before parsing.
pub const MAX_SCENE_BYTES: u64 = 4 << 20;

/// The text of a scene and where it came from.
#[derive(Clone, Debug)]
pub struct Source {
    /// Shown in errors: the path as given, or `bundled:<name>`.
    pub origin: String,
    pub text: String,
    /// Folder that relative paths in the scene are resolved against.
    pub dir: Option<PathBuf>,
}

impl Source {
    pub fn from_text(origin: impl Into<String>, text: impl Into<String>) -> Source {
        Source { origin: origin.into(), text: text.into(), dir: None }
    }

    /// Read a scene file, refusing oversized and non-UTF-8 files with the
    /// position of the first bad byte.
    pub fn read(path: &Path) -> Result<Source, SceneError> {
        let origin = path.display().to_string();
        let meta = std::fs::metadata(path)
            .map_err(|e| SceneError::new(&origin, None, format!("cannot read the scene file: {e}")))?;
        if meta.is_dir() {
            return Err(SceneError::new(&origin, None, "is a folder, not a scene file"));
        }
        let bytes = read_at_most(path, MAX_SCENE_BYTES)
            .map_err(|e| SceneError::new(&origin, None, format!("cannot read the scene file: {e}")))?
            .map_err(|len| {
                SceneError::new(
                    &origin,
                    None,
                    format!(
                        "the scene file is {len} bytes or more; scene files are limited to {MAX_SCENE_BYTES} bytes"
                    ),
                )
            })?;
        Source::from_bytes(path, bytes)
    }

    /// A scene file's bytes, read already (and checked, as a result
    /// folder's scene is against its manifest), refusing non-UTF-8 text.
    pub fn from_bytes(path: &Path, bytes: Vec<u8>) -> Result<Source, SceneError> {
        let origin = path.display().to_string();
        let text = String::from_utf8(bytes)
            .map_err(|e| SceneError::new(&origin, Some(first_bad_byte(&e)), "the scene file is not valid UTF-8"))?;
        Ok(Source { origin, text: without_bom(text), dir: path.parent().map(Path::to_path_buf) })
    }
}

/// Line and column (1-based, in bytes) of the first byte that is not UTF-8.
pub(crate) fn first_bad_byte(e: &std::string::FromUtf8Error) -> (usize, usize) {
    let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
    let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
    (line, good.len() - good.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1) + 1)
}

/// The first item of `items` that an earlier item equals: lists of choices
/// (orders, cases, model kinds, sweep values) take each choice once.
pub fn first_repeat<T: PartialEq>(items: &[T]) -> Option<&T> {
    items.iter().enumerate().find_map(|(i, x)| items[..i].contains(x).then_some(x))
}

/// The file's bytes if it holds at most `limit` of them, else `Err(n)` with
/// the `n > limit` bytes read. The limit is applied while reading, not from
/// the file's metadata, which says 0 bytes for pipes and devices
/// (`/dev/zero` would otherwise be read until memory runs out).
pub(crate) fn read_at_most(path: &Path, limit: u64) -> std::io::Result<Result<Vec<u8>, u64>> {
    use std::io::Read;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?.take(limit + 1).read_to_end(&mut bytes)?;
    let n = bytes.len() as u64;
    Ok(if n > limit { Err(n) } else { Ok(bytes) })
}

/// A text file's content without a leading UTF-8 byte-order mark, which
/// some editors write and which is no part of YAML or CSV content (it used
/// to hide the first key: "missing required key").
pub(crate) fn without_bom(mut text: String) -> String {
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    text
}

/// A scene ready to run: the resolved scene (defaults and overrides
/// applied, as written next to the outputs) and its core form.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub scene: Scene,
    pub run: RunSpec,
    pub output: OutputSpec,
    /// Folder of the scene file (relative paths in the scene refer to it).
    pub source_dir: Option<String>,
}

impl Loaded {
    /// The resolved scene as YAML, stamped with the crate version.
    pub fn resolved_yaml(&self) -> String {
        let mut s = self.scene.clone();
        s.ripples_version = Some(crate::VERSION.to_owned());
        serde_yaml::to_string(&s).expect("scenes always serialize")
    }
}

/// Parse, override, validate and convert.
pub fn load(src: &Source, sets: &[String]) -> Result<Loaded, SceneError> {
    let mut scene = parse(src)?;
    if !sets.is_empty() {
        scene = apply_sets(src, sets)?;
    }
    let validate::Converted { run, output, on, profile_xxh3 } = validate::convert(&scene, src, !sets.is_empty())?;
    // The resolved scene lists the effects that are on, defaults included.
    scene.effects = Some(on.list());
    if scene.model.kind.facts().flowing {
        scene.transport.get_or_insert_default();
        scene.update.deposition.get_or_insert_default();
    }
    // The resolved scene names a profile file by its absolute path, so that
    // `ripples run OUT/scene.yaml` and `ripples resume` find it from
    // anywhere (the file was just read, so it exists), and by the hash of
    // its content, so that they refuse it if it has changed since.
    if profile_xxh3.is_some() {
        scene.initial.xxh3 = profile_xxh3;
    }
    if let Some(path) = scene.initial.path.as_mut() {
        let full = src.dir.as_ref().map_or_else(|| PathBuf::from(&*path), |d| d.join(&*path));
        if let Ok(abs) = std::fs::canonicalize(&full) {
            // A path that is not UTF-8 cannot be written into the resolved
            // scene exactly: it would name another file.
            *path = abs.to_str().map(str::to_owned).ok_or_else(|| {
                SceneError::new(
                    &src.origin,
                    None,
                    format!(
                        "initial.path: {} is not UTF-8 text, which the resolved scene (scene.yaml) cannot name \
                         exactly; move or rename the profile file",
                        abs.display()
                    ),
                )
            })?;
        }
    }
    let source_dir =
        src.dir.as_ref().map(|d| std::fs::canonicalize(d).unwrap_or_else(|_| d.clone()).display().to_string());
    Ok(Loaded { scene, run, output, source_dir })
}

/// Flow collections (`[`, `{`) nested deeper than this are refused before
/// the YAML parser sees them: its scanner is quadratic in the nesting depth.
pub const MAX_FLOW_DEPTH: usize = 64;

/// Longest `--set` key path (scene keys are at most four levels deep).
pub const MAX_SET_DEPTH: usize = 8;

fn parse(src: &Source) -> Result<Scene, SceneError> {
    if src.text.lines().all(|l| l.trim().is_empty() || l.trim_start().starts_with('#')) {
        return Err(SceneError::new(
            &src.origin,
            None,
            "the scene file is empty; a scene needs at least name, seed, steps, lattice, model and initial",
        ));
    }
    check_flow_depth(&src.origin, &src.text)?;
    serde_yaml::from_str::<Scene>(&src.text).map_err(|e| from_yaml(src, &e))
}

pub(crate) fn check_flow_depth(origin: &str, text: &str) -> Result<(), SceneError> {
    let (mut depth, mut quote) = (0usize, None);
    for (ln, line) in text.lines().enumerate() {
        for (col, c) in line.chars().enumerate() {
            match (quote, c) {
                (None, '"' | '\'') => quote = Some(c),
                (Some(q), c) if c == q => quote = None,
                (None, '#') => break,
                (None, '[' | '{') => {
                    depth += 1;
                    if depth > MAX_FLOW_DEPTH {
                        return Err(SceneError::new(
                            origin,
                            Some((ln + 1, col + 1)),
                            format!("collections nested more than {MAX_FLOW_DEPTH} deep; scenes need at most 4 levels"),
                        ));
                    }
                }
                (None, ']' | '}') => depth = depth.saturating_sub(1),
                _ => {}
            }
        }
    }
    Ok(())
}

/// A YAML error with its position moved into the prefix, and duplicate keys
/// (which serde reports without a position) located in the text.
pub(crate) fn from_yaml(src: &Source, e: &serde_yaml::Error) -> SceneError {
    let mut msg = e.to_string();
    let mut at = e.location().map(|l| (l.line(), l.column()));
    if let Some((l, c)) = at {
        let suffix = format!(" at line {l} column {c}");
        if let Some(p) = msg.find(&suffix) {
            msg.replace_range(p..p + suffix.len(), "");
        }
    }
    if msg.contains("duplicate field")
        && let Some((path, l, c)) = locate::duplicate(&src.text)
    {
        msg = format!("{path}: duplicate key; each key may appear once");
        at = Some((l, c));
    }
    // serde names nested fields with a path prefix; a bare one is top-level.
    if let Some(field) = msg.strip_prefix("missing field `").and_then(|m| m.strip_suffix('`')) {
        msg = format!("missing required key `{field}` at the top level");
        at = None;
    }
    if msg.starts_with("found a tab character")
        && let Some((l, _)) = at
    {
        msg = tab_message(&src.text, l);
    }
    SceneError::new(&src.origin, at, messages::refine(&msg, None))
}

/// "model.shift: indented with a tab", with the key's path found in the
/// text with its tabs made spaces.
fn tab_message(text: &str, line: usize) -> String {
    let spaced = text.replace('\t', "  ");
    let key = locate::keys(&spaced).into_iter().find(|(_, l, _)| *l == line).map(|(p, ..)| p);
    let what = key.unwrap_or_else(|| format!("line {line}"));
    format!("{what}: indented with a tab; YAML indentation must use spaces")
}

/// Apply `--set path=value` overrides one at a time, so an error names the
/// override that caused it.
fn apply_sets(src: &Source, sets: &[String]) -> Result<Scene, SceneError> {
    let mut value: serde_yaml::Value = serde_yaml::from_str(&src.text).map_err(|e| from_yaml(src, &e))?;
    let mut scene = None;
    for set in sets {
        // A long argument is named by its beginning, not echoed whole.
        let origin = if set.chars().count() > 80 {
            format!("--set {}…", set.chars().take(60).collect::<String>())
        } else {
            format!("--set {set}")
        };
        let (path, raw) = set
            .split_once('=')
            .ok_or_else(|| SceneError::new(&origin, None, "expected key.path=value, e.g. --set model.shift=4"))?;
        let keys: Vec<&str> = path.split('.').take(MAX_SET_DEPTH + 1).collect();
        if keys.len() > MAX_SET_DEPTH {
            let short: String = path.chars().take(40).collect();
            return Err(SceneError::new(
                format!("--set {short}…"),
                None,
                format!("the key path is longer than {MAX_SET_DEPTH} keys; scene keys are at most 4 deep"),
            ));
        }
        if keys.iter().any(|k| k.is_empty()) {
            return Err(SceneError::new(&origin, None, "the key path is empty or has an empty segment"));
        }
        check_flow_depth(&origin, raw)?;
        let new: serde_yaml::Value =
            serde_yaml::from_str(raw).unwrap_or_else(|_| serde_yaml::Value::String(raw.to_owned()));
        set_path(&mut value, &keys, new).map_err(|m| SceneError::new(&origin, None, m))?;
        // Another profile file: the hash recorded of the old one goes (a
        // later `--set initial.xxh3=…` can give the new one's).
        if keys == ["initial", "path"]
            && let Some(initial) = value.get_mut("initial").and_then(|v| v.as_mapping_mut())
        {
            initial.remove("xxh3");
        }
        scene = Some(
            serde_yaml::from_value::<Scene>(value.clone())
                .map_err(|e| SceneError::new(&origin, None, messages::refine(&e.to_string(), Some(&keys))))?,
        );
    }
    Ok(scene.expect("at least one override"))
}

fn set_path(root: &mut serde_yaml::Value, keys: &[&str], new: serde_yaml::Value) -> Result<(), String> {
    let mut cur = root;
    for (i, k) in keys.iter().enumerate() {
        let map = cur
            .as_mapping_mut()
            .ok_or_else(|| format!("`{}` is not a mapping, so it has no key `{k}`", keys[..i].join(".")))?;
        let key = serde_yaml::Value::String((*k).to_owned());
        if i + 1 == keys.len() {
            map.insert(key, new);
            return Ok(());
        }
        cur = map.entry(key).or_insert_with(|| serde_yaml::Value::Mapping(Default::default()));
    }
    unreachable!("keys is not empty")
}
