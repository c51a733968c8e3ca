//! The command-line contract, driven through the real binary.
//!
//! Bad input (a malformed scene, a bad `--set`) must exit with code 2 and a
//! one- or two-line message on stderr that names `file:line:column` (when the
//! problem is in the file) and the field, must never panic, and must leave no
//! output folder behind, not even a partial or hidden temporary one.
//!
//! Malformed scenes live in `tests/bad_scenes/`, one case per file, each
//! opening with a comment that says what is wrong and where. Inputs that
//! cannot sensibly be committed (empty, non-UTF-8, huge) are written at run
//! time. Every case is a row of the `bad_input!` table below.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_ripples");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Upper bound on any single invocation; a run that takes longer is killed
/// and counts as a failure.
const DEFAULT_LIMIT: Duration = Duration::from_secs(20);

fn bad_scenes_dir() -> PathBuf {
    Path::new(ROOT).join("tests/bad_scenes")
}

fn scenes_dir() -> PathBuf {
    Path::new(ROOT).join("scenes")
}

/// A valid scene file, for the `--set` cases.
fn good_scene() -> PathBuf {
    scenes_dir().join("ripple-evolution.yaml")
}

/// Small sizes for runs whose results do not matter, only their files.
const QUICK: &[&str] = &["--set", "steps=20", "--set", "lattice.sites=128"];

// ---------------------------------------------------------------------------
// Running the binary
// ---------------------------------------------------------------------------

struct Outcome {
    /// `None` when the process was killed by a signal (e.g. a stack overflow).
    code: Option<i32>,
    stdout: String,
    stderr: String,
    elapsed: Duration,
    timed_out: bool,
    shown: String,
}

impl Outcome {
    fn describe(&self) -> String {
        format!(
            "`{}`\n  exit code: {:?}{}\n  took: {:?}\n  stdout: {}\n  stderr: {}",
            self.shown,
            self.code,
            if self.timed_out { " (killed: time limit)" } else { "" },
            self.elapsed,
            clip(&self.stdout),
            clip(&self.stderr),
        )
    }

    fn digest(&self) -> String {
        let last = self.stdout.lines().last().unwrap_or_default();
        let hex = last.strip_prefix("digest: ").unwrap_or_else(|| {
            panic!("the last stdout line should be `digest: <16 hex digits>`:\n{}", self.describe())
        });
        assert!(
            hex.len() == 16 && hex.bytes().all(|b| b.is_ascii_hexdigit()),
            "digest should be 16 hex digits, got {hex:?}:\n{}",
            self.describe()
        );
        hex.to_owned()
    }

    fn assert_success(&self) -> &Self {
        assert!(!self.timed_out && self.code == Some(0), "expected success:\n{}", self.describe());
        self
    }
}

/// Long outputs (a 120 KB `--set` argument echoed back) are shortened for
/// failure messages.
fn clip(s: &str) -> String {
    const MAX: usize = 600;
    if s.len() <= MAX {
        return format!("{s:?}");
    }
    let mut head = MAX / 2;
    while !s.is_char_boundary(head) {
        head -= 1;
    }
    let mut tail = s.len() - MAX / 2;
    while !s.is_char_boundary(tail) {
        tail += 1;
    }
    format!("{:?} …[{} bytes]… {:?}", &s[..head], s.len(), &s[tail..])
}

/// Run `ripples ARGS` in `cwd` (a temp dir, so a stray default `out/` can
/// never land in the repository), killing it after `limit`. Output goes to
/// files rather than pipes so that a large message cannot block the child.
fn ripples_in(cwd: &Path, args: &[&str], limit: Duration) -> Outcome {
    let logs = tempfile::tempdir().unwrap();
    let (out_path, err_path) = (logs.path().join("stdout"), logs.path().join("stderr"));
    let started = Instant::now();
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(File::create(&out_path).unwrap())
        .stderr(File::create(&err_path).unwrap())
        .spawn()
        .expect("start the ripples binary");
    let mut timed_out = false;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > limit {
            timed_out = true;
            let _ = child.kill();
            break child.wait().unwrap();
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let elapsed = started.elapsed();
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
    let shown = std::iter::once("ripples".to_owned())
        .chain(
            args.iter().map(|a| if a.len() > 80 { format!("{}…({} chars)", &a[..60], a.len()) } else { a.to_string() }),
        )
        .collect::<Vec<_>>()
        .join(" ");
    Outcome { code: status.code(), stdout: read(&out_path), stderr: read(&err_path), elapsed, timed_out, shown }
}

fn ripples(args: &[&str]) -> Outcome {
    let cwd = tempfile::tempdir().unwrap();
    ripples_in(cwd.path(), args, DEFAULT_LIMIT)
}

/// The names in folder `dir` (in the order the file system lists them).
fn names_in(dir: &Path) -> Vec<std::ffi::OsString> {
    std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name()).collect()
}

fn s(p: &Path) -> &str {
    p.to_str().expect("temp paths are UTF-8")
}

// ---------------------------------------------------------------------------
// The bad-input table
// ---------------------------------------------------------------------------

/// Where the scene comes from.
#[derive(Clone, Copy)]
enum Input {
    /// A file in `tests/bad_scenes/`.
    Corpus(&'static str),
    /// A file written at run time into a temp dir under this name.
    Generated(&'static str, fn(&Path)),
    /// The valid `scenes/ripple-evolution.yaml`; the problem is in `--set`.
    GoodScene,
}

/// Where the message must say the problem is.
#[derive(Clone, Copy, Debug)]
enum At {
    /// `FILE:LINE:COL: `
    LineCol(usize, usize),
    /// `FILE:LINE:` (any column)
    Line(usize),
    /// `FILE: ` — the file as a whole, no position (empty, too large).
    WholeFile,
    /// `FILE:` with or without a position (a missing key has no line).
    File,
    /// `--set ARG: ` — the override is to blame, not the file.
    SetArg(&'static str),
}

#[derive(Clone, Copy)]
struct Case {
    input: Input,
    sets: &'static [&'static str],
    at: At,
    /// Substrings stderr must contain: the field, and where sensible the
    /// offending value and the allowed values.
    names: &'static [&'static str],
    /// The refusal must come within this time.
    within: Duration,
}

const fn corpus(file: &'static str, at: At, names: &'static [&'static str]) -> Case {
    Case { input: Input::Corpus(file), sets: &[], at, names, within: DEFAULT_LIMIT }
}

const fn generated(file: &'static str, make: fn(&Path), at: At, names: &'static [&'static str]) -> Case {
    Case { input: Input::Generated(file, make), sets: &[], at, names, within: DEFAULT_LIMIT }
}

const fn set(sets: &'static [&'static str], at: At, names: &'static [&'static str]) -> Case {
    Case { input: Input::GoodScene, sets, at, names, within: DEFAULT_LIMIT }
}

impl Case {
    const fn within_secs(mut self, secs: u64) -> Case {
        self.within = Duration::from_secs(secs);
        self
    }

    /// `ripples run` (into a fresh, not-yet-existing `--out`) and `ripples
    /// check` must both refuse the input the same way.
    fn assert_refused(&self) {
        let work = tempfile::tempdir().unwrap();
        let scene = match self.input {
            Input::Corpus(f) => bad_scenes_dir().join(f),
            Input::Generated(f, make) => {
                let p = work.path().join(f);
                make(&p);
                p
            }
            Input::GoodScene => good_scene(),
        };
        let scene = s(&scene).to_owned();
        let set_args: Vec<&str> = self.sets.iter().flat_map(|a| ["--set", *a]).collect();

        let out_root = tempfile::tempdir().unwrap();
        let out = out_root.path().join("out");
        let mut run_args = vec!["run", scene.as_str(), "--out", s(&out)];
        run_args.extend(&set_args);
        let run = ripples_in(work.path(), &run_args, self.within);
        self.assert_message(&scene, &run);

        assert!(!out.exists(), "the --out folder was created:\n{}", run.describe());
        let left: Vec<String> = std::fs::read_dir(out_root.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(
            left.is_empty(),
            "left next to --out (e.g. out.partial or a .out.tmp-* folder): {left:?}\n{}",
            run.describe()
        );
        assert!(!work.path().join("out").exists(), "a default out/ folder was created");

        let mut check_args = vec!["check", scene.as_str()];
        check_args.extend(&set_args);
        let check = ripples_in(work.path(), &check_args, self.within);
        self.assert_message(&scene, &check);
        assert_eq!(run.stderr, check.stderr, "`run` and `check` should refuse the same way");
    }

    fn assert_message(&self, scene: &str, o: &Outcome) {
        let d = o.describe();
        assert!(!o.timed_out, "not refused within {:?}:\n{d}", self.within);
        assert!(!o.stderr.contains("panicked"), "panicked:\n{d}");
        assert!(!o.stderr.contains("overflowed its stack"), "stack overflow:\n{d}");
        assert_eq!(o.code, Some(2), "bad input must exit with code 2:\n{d}");
        let lines = o.stderr.lines().filter(|l| !l.trim().is_empty()).count();
        assert!((1..=2).contains(&lines), "expected a one- or two-line message, got {lines} lines:\n{d}");
        assert!(o.stdout.is_empty(), "nothing should be printed on stdout:\n{d}");
        let (want, how) = match self.at {
            At::LineCol(l, c) => (format!("{scene}:{l}:{c}: "), "file:line:column"),
            At::Line(l) => (format!("{scene}:{l}:"), "file:line"),
            At::WholeFile => (format!("{scene}: "), "file (no position)"),
            At::File => (format!("{scene}:"), "file"),
            At::SetArg(a) => (format!("--set {a}: "), "the --set argument"),
        };
        assert!(o.stderr.contains(&want), "stderr should name {how} as {want:?}:\n{d}");
        for name in self.names {
            assert!(o.stderr.contains(name), "stderr should mention {name:?}:\n{d}");
        }
    }
}

macro_rules! bad_input {
    ($($test:ident: $case:expr;)*) => {
        /// Every row, for the corpus bookkeeping test.
        const CASES: &[Case] = &[$($case),*];
        $(
            #[test]
            fn $test() {
                $case.assert_refused();
            }
        )*
    };
}

bad_input! {
    // --- keys -------------------------------------------------------------
    unknown_top_level_key_names_the_key_and_line:
        corpus("unknown_top_level_key.yaml", At::LineCol(5, 1), &["colour", "initial"]);
    unknown_nested_key_names_the_field_and_line:
        corpus("unknown_nested_key.yaml", At::LineCol(8, 3), &["model", "windw", "did you mean `model.window`?"]);
    missing_required_key_names_the_key:
        corpus("missing_initial.yaml", At::File, &["initial", "missing"]);
    missing_nested_key_names_the_key:
        corpus("missing_nested_key.yaml", At::File, &["model", "missing `shift`"]);
    duplicate_top_level_key_names_the_second_occurrence:
        corpus("duplicate_top_level_key.yaml", At::LineCol(5, 1), &["seed", "duplicate"]);
    duplicate_nested_key_names_the_second_occurrence:
        corpus("duplicate_nested_key.yaml", At::LineCol(9, 3), &["model.window", "duplicate"]);
    duplicate_key_in_flow_mapping_names_its_column:
        corpus("duplicate_key_in_flow_mapping.yaml", At::LineCol(6, 21), &["model.window", "duplicate"]);
    duplicate_key_in_a_sequence_item_names_the_line:
        corpus("duplicate_key_in_sequence_item.yaml", At::Line(11), &["position", "duplicate"]);

    // --- model kinds and effects -------------------------------------------
    a_parameter_of_another_model_kind_names_it_and_the_allowed_fields:
        corpus("model_parameter_of_another_kind.yaml", At::LineCol(12, 3), &["model.q", "kind bfs", "window, shift"]);
    sca_without_the_avalanche_effect_is_refused:
        corpus("sca_without_avalanche.yaml", At::LineCol(8, 1), &["effects", "avalanche", "nishimori_ouchi"]);
    avalanche_slope_zero_names_the_allowed_range:
        corpus("avalanche_slope_zero.yaml", At::LineCol(9, 21), &["avalanche.slope", "1..="]);
    creep_above_one_names_the_allowed_interval:
        corpus("creep_above_one.yaml", At::LineCol(11, 6), &["model.d", "1.5", "[0, 1]"]);
    an_effect_of_another_model_kind_names_the_allowed_effects:
        corpus("effect_of_another_kind.yaml", At::LineCol(8, 1), &["deposition", "nishimori_ouchi", "saltation, creep, avalanche"]);
    transport_for_a_model_without_flowing_grains_is_refused:
        corpus("transport_for_nishimori_ouchi.yaml", At::LineCol(8, 1), &["transport", "BFS setting"]);
    an_avalanche_block_without_the_effect_is_refused:
        corpus("avalanche_block_without_effect.yaml", At::LineCol(8, 1), &["avalanche", "not in effects"]);
    an_unknown_model_kind_lists_the_kinds:
        corpus("unknown_model_kind.yaml", At::LineCol(7, 16), &["model.kind", "nishimori", "bfs", "sca"]);

    // --- types and ranges ---------------------------------------------------
    string_for_an_integer_names_the_field_and_value:
        corpus("wrong_type_string_for_integer.yaml", At::LineCol(4, 8), &["steps", "\"many\""]);
    window_zero_names_the_field_and_allowed_range:
        corpus("window_zero.yaml", At::LineCol(8, 11), &["model.window", "1..=16777216"]);
    sites_zero_names_the_field_and_allowed_range:
        corpus("sites_zero.yaml", At::LineCol(6, 10), &["lattice.sites", "1..=2147483648"]);
    negative_beta_erosion_names_the_field_and_allowed_values:
        corpus("beta_erosion_negative.yaml", At::LineCol(10, 17), &["model.beta_erosion", "-1", "finite numbers ≥ 0"]);
    precision_without_the_binomial_sampler_is_refused:
        corpus("precision_with_per_grain.yaml", At::LineCol(8, 34), &["update.precision", "binomial only"]);
    unknown_precision_names_the_allowed_values:
        corpus("precision_unknown.yaml", At::LineCol(8, 22), &["update.precision", "fast", "`exact` or `grain16`"]);
    infinite_beta_deposition_is_refused:
        corpus("beta_deposition_inf.yaml", At::LineCol(11, 20), &["model.beta_deposition", "inf", "finite numbers ≥ 0"]);
    nan_beta_is_refused:
        corpus("beta_erosion_nan.yaml", At::LineCol(10, 17), &["model.beta_erosion", "NaN", "finite numbers ≥ 0"]);
    unknown_enum_variant_lists_the_variants:
        corpus("unknown_enum_variant.yaml", At::LineCol(16, 10),
               &["update.order", "sideways", "synchronous", "ascending", "descending", "random"]);
    name_that_escapes_the_out_folder_is_refused:
        corpus("name_with_path_separator.yaml", At::LineCol(2, 7), &["name", "../escape", "allowed"]);
    name_that_is_another_runs_partial_folder_is_refused:
        corpus("name_ending_in_partial.yaml", At::LineCol(2, 7), &["name", "ripples.partial", "reserved"]);

    // --- cross-field checks -------------------------------------------------
    field_the_initial_kind_does_not_take_is_named:
        corpus("flat_with_lo.yaml", At::LineCol(15, 3), &["initial.lo", "kind flat", "height", "noise"]);
    initial_kind_missing_a_required_field_names_it:
        corpus("uniform_missing_hi.yaml", At::LineCol(12, 1), &["initial", "uniform", "`hi`"]);
    uniform_lo_above_hi_names_hi:
        corpus("uniform_lo_above_hi.yaml", At::LineCol(15, 3), &["initial.hi", "lo = 9"]);
    uniform_lo_above_hi_in_flow_style_names_the_column:
        corpus("flow_style_lo_above_hi.yaml", At::LineCol(7, 34), &["initial.hi", "lo = 9"]);
    duplicate_effect_is_named:
        corpus("duplicate_effects.yaml", At::LineCol(15, 1), &["effects", "erosion", "twice"]);
    sine_that_vanishes_at_every_site_is_refused:
        corpus("sine_that_vanishes_at_every_site.yaml", At::LineCol(17, 3), &["initial.periods", "flat bed", "amplitude 3"]);
    duplicate_key_after_a_block_scalar_is_placed_on_its_line:
        corpus("duplicate_key_after_block_scalar.yaml", At::LineCol(11, 1), &["model", "duplicate key"]);
    duplicate_of_a_quoted_key_is_placed_on_its_line:
        corpus("duplicate_quoted_key.yaml", At::LineCol(8, 1), &["seed", "duplicate key"]);
    cross_field_check_is_not_placed_on_a_decoy_in_a_block_scalar:
        corpus("cross_field_check_with_a_decoy_in_a_block_scalar.yaml", At::LineCol(10, 3), &["initial.hi", "lo = 5"]);
    mass_overflow_is_refused_before_running:
        corpus("mass_overflow.yaml", At::LineCol(12, 1), &["initial", "mass", "limit"]);

    // --- syntax and encoding ------------------------------------------------
    tab_indentation_names_the_line_and_the_key:
        corpus("tab_indentation.yaml", At::LineCol(9, 1), &["tab", "shift"]);
    deeply_nested_yaml_is_refused_without_overflowing:
        corpus("deeply_nested.yaml", At::LineCol(2, 71), &["nested more than 64 deep"]);
    deeply_nested_yaml_under_the_size_limit_is_refused_quickly:
        generated("deep_1mib.yaml", write_deep_1mib, At::LineCol(2, 71), &["nested more than 64 deep"]).within_secs(5);
    comment_only_file_is_refused:
        corpus("comment_only.yaml", At::File, &["name"]);
    empty_file_is_refused_and_lists_the_required_keys:
        generated("empty.yaml", write_empty, At::WholeFile, &["empty", "name", "initial"]);
    whitespace_only_file_is_refused:
        generated("blank.yaml", write_blank, At::WholeFile, &["empty", "name", "initial"]);
    non_utf8_file_names_the_first_bad_byte:
        generated("latin1.yaml", write_latin1, At::LineCol(3, 18), &["UTF-8"]);
    hundred_megabyte_file_is_refused_quickly:
        generated("huge.yaml", write_100mb, At::WholeFile, &["bytes", "limited"]).within_secs(10);

    // --- --set ----------------------------------------------------------------
    set_with_unknown_path_names_the_key:
        set(&["model.shfit=4"], At::SetArg("model.shfit=4"), &["shfit", "shift", "did you mean `model.shift`?"]);
    set_with_a_misspelt_top_level_key_suggests_it:
        set(&["stesp=5"], At::SetArg("stesp=5"), &["unknown field `stesp`", "did you mean `steps`?"]);
    set_with_a_misspelt_value_suggests_it:
        set(&["update.order=ascendng"], At::SetArg("update.order=ascendng"), &["did you mean `ascending`?"]);
    set_with_an_integer_beyond_any_range_says_out_of_range:
        set(&["model.window=99999999999999999999"], At::SetArg("model.window=99999999999999999999"),
            &["99999999999999999999 is out of range; allowed: integers 1..=16777216"]);
    set_with_a_5000_digit_integer_is_cut_when_echoed:
        set(&[DIGITS_5000], At::SetArg("model.window=99999999999999999999999999999999999999999999999…"),
            &["…(5000 characters) is out of range; allowed: integers 1..=16777216"]);
    set_with_wrong_type_names_the_value:
        set(&["seed=abc"], At::SetArg("seed=abc"), &["\"abc\""]);
    set_without_equals_shows_the_expected_form:
        set(&["seed"], At::SetArg("seed"), &["key.path=value"]);
    set_with_an_empty_path_segment_is_refused:
        set(&["model..shift=4"], At::SetArg("model..shift=4"), &["empty segment"]);
    set_out_of_range_names_the_allowed_range:
        set(&["lattice.sites=0"], At::SetArg("lattice.sites=0"), &["1..=2147483648"]);
    set_names_the_override_that_failed:
        set(&["seed=7", "steps=-1", "lattice.sites=8"], At::SetArg("steps=-1"),
            &["-1 is out of range; allowed: integers 0..=18446744073709551615"]);
    set_that_breaks_a_cross_field_check_says_so:
        set(&["initial.lo=1"], At::LineCol(12, 1), &["initial.lo", "kind flat", "after --set"]);
    set_with_a_very_deep_key_path_is_refused:
        set(&[DEEP_SET_PATH], At::SetArg("a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.a.…"), &["longer than 8 keys"]);
}

/// `model.window=` and 5000 nines: echoed whole, it would fill a screen.
const DIGITS_5000: &str = {
    const PREFIX: &[u8] = b"model.window=";
    const N: usize = PREFIX.len() + 5000;
    const BYTES: [u8; N] = {
        let mut b = [b'9'; N];
        let mut i = 0;
        while i < PREFIX.len() {
            b[i] = PREFIX[i];
            i += 1;
        }
        b
    };
    match std::str::from_utf8(&BYTES) {
        Ok(s) => s,
        Err(_) => panic!("ASCII"),
    }
};

/// A value thousands of characters long is not echoed whole.
#[test]
fn a_5000_digit_set_value_gives_a_short_message() {
    let o = ripples(&["check", "ripple-evolution", "--set", DIGITS_5000]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.len() < 200, "{} bytes: {}", o.stderr.len(), o.describe());
}

/// `a.a.a.…=1` with 60000 segments (just under the 128 KiB limit on one
/// command-line argument).
const DEEP_SET_PATH: &str = {
    const N: usize = 60_000;
    #[allow(clippy::large_const_arrays)] // evaluated once, at compile time
    const BYTES: [u8; 2 * N + 1] = {
        let mut b = [b'.'; 2 * N + 1];
        let mut i = 0;
        while i < N {
            b[2 * i] = b'a';
            i += 1;
        }
        b[2 * N - 1] = b'=';
        b[2 * N] = b'1';
        b
    };
    match std::str::from_utf8(&BYTES) {
        Ok(s) => s,
        Err(_) => panic!("ASCII"),
    }
};

fn write_empty(p: &Path) {
    std::fs::write(p, b"").unwrap();
}

fn write_blank(p: &Path) {
    std::fs::write(p, b"  \n\n \t \n\n").unwrap();
}

/// A Latin-1 `é` at line 3, column 18.
fn write_latin1(p: &Path) {
    let mut b = b"# description is Latin-1, not UTF-8\nname: bad\ndescription: \"caf".to_vec();
    b.push(0xE9);
    b.extend_from_slice(b" au lait\"\nseed: 1\nsteps: 10\nlattice: { sites: 64 }\n");
    b.extend_from_slice(b"model: { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0 }\n");
    b.extend_from_slice(b"initial: { kind: flat, height: 5 }\n");
    std::fs::write(p, b).unwrap();
}

/// A syntactically plausible scene of 100 MiB (a huge description).
fn write_100mb(p: &Path) {
    let mut f = std::io::BufWriter::new(File::create(p).unwrap());
    f.write_all(b"# a 100 MiB scene\nname: huge\ndescription: \"").unwrap();
    let chunk = vec![b'x'; 1 << 20];
    for _ in 0..100 {
        f.write_all(&chunk).unwrap();
    }
    f.write_all(b"\"\nseed: 1\nsteps: 10\nlattice: { sites: 64 }\n").unwrap();
    f.write_all(b"model: { window: 4, shift: 1, beta_erosion: 1.0, beta_deposition: 1.0 }\n").unwrap();
    f.write_all(b"initial: { kind: flat, height: 5 }\n").unwrap();
    f.flush().unwrap();
}

/// 1 MiB of `[` — a quarter of the scene size limit.
fn write_deep_1mib(p: &Path) {
    let mut b = b"# one MiB of nested flow sequences\nname: ".to_vec();
    b.resize(b.len() + (1 << 20), b'[');
    b.push(b'\n');
    std::fs::write(p, b).unwrap();
}

#[test]
fn every_bad_scene_file_has_a_case_and_a_leading_comment() {
    let covered: Vec<&str> = CASES
        .iter()
        .filter_map(|c| match c.input {
            Input::Corpus(f) => Some(f),
            _ => None,
        })
        .collect();
    let mut files = Vec::new();
    for e in std::fs::read_dir(bad_scenes_dir()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(bad_scenes_dir().join(&name)).unwrap();
        assert!(text.starts_with("# "), "{name} should open with a comment saying what is wrong");
        assert!(covered.contains(&name.as_str()), "{name} has no row in the bad_input! table");
        files.push(name);
    }
    for f in covered {
        assert!(files.iter().any(|n| n == f), "the table names {f}, which is not in tests/bad_scenes/");
    }
}

// ---------------------------------------------------------------------------
// Other refusals
// ---------------------------------------------------------------------------

#[test]
fn threads_zero_is_refused_without_creating_the_out_folder() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    let o = ripples(&["run", s(&good_scene()), "--threads", "0", "--out", s(&out)]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("--threads"), "{}", o.describe());
    assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 0, "nothing may be created next to --out");
}

#[test]
fn the_resource_guard_refuses_before_allocating_with_the_estimate() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    // 2^31 sites need about 48 GiB: above the default (half the available
    // memory on any machine this runs on) and above an explicit limit.
    for extra in [&[][..], &["--memory-limit", "64M"][..]] {
        let mut args = vec!["run", "ripple-evolution", "--set", "lattice.sites=2147483648", "--out", s(&out)];
        args.extend_from_slice(extra);
        let o = ripples(&args);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(o.stderr.contains("MiB (state") && o.stderr.contains("limit"), "{}", o.describe());
        assert!(o.elapsed < Duration::from_secs(5), "refused before allocating: {}", o.describe());
        assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 0, "nothing may be created next to --out");
    }
    let o = ripples(&["run", "ripple-evolution", "--memory-limit", "lots", "--out", s(&out)]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("512M"), "the allowed form is named: {}", o.describe());
}

/// Inside a job or container the limit that kills the process is its
/// cgroup's: a scene above it is refused naming that limit, by `run` and by
/// `check` alike (fake cgroup files through the loader's test-only root).
#[test]
fn a_scene_above_the_cgroup_limit_is_refused_naming_it_by_run_and_check() {
    let root = tempfile::tempdir().unwrap();
    let sys = root.path().join("sys");
    for (path, text) in [
        ("proc/meminfo", "MemAvailable: 16777216 kB\n"),
        ("proc/self/cgroup", "0::/job_1/step_0\n"),
        ("proc/self/mountinfo", "30 25 0:26 / /sys/fs/cgroup rw - cgroup2 cgroup2 rw\n"),
        ("sys/fs/cgroup/job_1/memory.max", "67108864\n"),
        ("sys/fs/cgroup/job_1/step_0/memory.max", "max\n"),
    ] {
        let p = sys.join(path);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    let out = root.path().join("out");
    // 2^23 sites: 64 MiB of state in u32 cells and its 128 MiB u64 view,
    // above the 64 MiB cgroup limit.
    let big = ["--set", "lattice.sites=8388608", "--set", "steps=1"];
    for cmd in [
        vec!["run", "ripple-evolution", "--out", s(&out)],
        vec!["run", "ripple-evolution", "--replicas", "2", "--out", s(&out)],
        vec!["check", "ripple-evolution"],
        vec!["check", "ripple-evolution", "--memory-limit", "1G"],
    ] {
        let args: Vec<&str> = cmd.iter().copied().chain(big).collect();
        let o = Command::new(BIN).args(&args).env("RIPPLES_TEST_SYSROOT", &sys).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("the cgroup limit of 64.0 MiB") && stderr.contains("job_1/memory.max"),
            "{args:?}: {stderr}"
        );
        // The flag can only lower the limit: raising it would not help here.
        assert!(!stderr.contains("--memory-limit"), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} left an output folder");
        // Without the fake cgroup the same scene fits: only the cgroup refused it.
        let o = Command::new(BIN).args(["check", "ripple-evolution"]).args(big).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // Where the flag is the limit that applied, raising it is the way out.
    let o = Command::new(BIN)
        .args(["check", "ripple-evolution", "--memory-limit", "1M"])
        .env("RIPPLES_TEST_SYSROOT", &sys)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("(--memory-limit; raise --memory-limit)"), "{stderr}");
}

/// `check` passes only what `run` would start: a scene whose recorded
/// observables outgrow the memory limit is refused by both.
#[test]
fn check_refuses_what_run_refuses() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    let huge = ["--set", "steps=1000000000", "--set", "observe.every=1"];
    let run = ripples(&[&["run", "shallow-bed", "--out", s(&out)][..], &huge[..]].concat());
    let check = ripples(&[&["check", "shallow-bed"][..], &huge[..]].concat());
    for o in [&run, &check] {
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(o.stderr.contains("above the limit") && o.stderr.contains("records"), "{}", o.describe());
    }
    let fine = ripples(&["check", "shallow-bed"]);
    fine.assert_success();
    assert!(fine.stdout.contains("memory: about") && fine.stdout.contains("within the limit"), "{}", fine.describe());
}

/// Output files are checked before the work (`verify`'s used to fail with
/// exit code 1 after the suite, `bench --json` after the timings): a
/// missing folder, a folder given as the file, for `verify --rows`,
/// `--junit`, `--calibrate --failures` and `bench --json`. Exit code 2,
/// nothing printed on stdout, nothing created.
#[test]
fn output_files_are_checked_before_the_work() {
    let root = tempfile::tempdir().unwrap();
    let missing = root.path().join("no/such/j.xml");
    for (flag, path, why) in [
        ("--junit", s(&missing), "does not exist"),
        ("--rows", s(root.path()), "is a folder"),
        ("--failures", s(&missing), "does not exist"),
    ] {
        let mut args = vec!["verify", "--law", "deposition-length", flag, path];
        if flag == "--failures" {
            args.push("--calibrate");
        }
        if flag == "--rows" {
            // The same check serves bench.
            let o = ripples_in(root.path(), &["bench", "--cases", "synchronous", "--json", path], DEFAULT_LIMIT);
            assert_eq!(o.code, Some(2), "{}", o.describe());
            assert!(o.stderr.contains(why) && o.stdout.is_empty(), "{}", o.describe());
        }
        let o = ripples_in(root.path(), &args, DEFAULT_LIMIT);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(o.stderr.contains(why) && o.stderr.contains(path), "{}", o.describe());
        assert!(o.stdout.is_empty(), "the suite ran before the refusal:\n{}", o.describe());
    }
    assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 0, "a refused verify left a file behind");
}

#[test]
fn verify_law_list_with_a_part_naming_no_law_is_refused() {
    // A typo in one part of the list must not silently shrink the suite.
    for list in ["hmax,sigmaa", "nosuch", "hmax,,sigma"] {
        let o = ripples(&["verify", "--law", list]);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(o.stderr.contains("names no law") && o.stderr.contains("hmax-saturation"), "{}", o.describe());
    }
}

#[test]
fn out_pointing_at_a_file_is_refused() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    std::fs::write(&out, "keep me").unwrap();
    let mut args = vec!["run", "ripple-evolution", "--out", s(&out), "--force"];
    args.extend(QUICK);
    let o = ripples(&args);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains(s(&out)), "{}", o.describe());
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "keep me");
    assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 1, "nothing else may be created next to --out");
}

#[test]
fn existing_non_empty_out_is_refused_unless_force() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("precious.txt"), "old run").unwrap();
    let mut args = vec!["run", "ripple-evolution", "--out", s(&out)];
    args.extend(QUICK);

    let refused = ripples(&args);
    assert_eq!(refused.code, Some(2), "{}", refused.describe());
    assert!(!refused.stderr.contains("panicked"), "{}", refused.describe());
    assert!(refused.stderr.contains(s(&out)) && refused.stderr.contains("--force"), "{}", refused.describe());
    assert_eq!(std::fs::read_to_string(out.join("precious.txt")).unwrap(), "old run", "refusal must not touch it");
    assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 1, "no temp folder may be left next to --out");

    args.push("--force");
    ripples(&args).assert_success().digest();
    assert!(!out.join("precious.txt").exists(), "--force replaces the folder");
    assert!(out.join("final.csv").is_file());
    assert_eq!(names_in(root.path()), ["out"], "no out.partial, .out.tmp-* or .old folder may be left next to --out");
}

/// `--out DIR/.` is the folder `DIR`: the run finishes there (it used to
/// run to the end and then fail to rename `DIR.partial`, stranding the
/// result). `--out .` and `--out DIR/..` name no folder a run could create:
/// refused before any work, with exit code 2 and nothing created.
#[test]
fn out_ending_in_dot_components_names_its_folder_or_is_refused() {
    let root = tempfile::tempdir().unwrap();
    let mut args = vec!["run", "ripple-evolution", "--out", "r1/."];
    args.extend(QUICK);
    ripples_in(root.path(), &args, DEFAULT_LIMIT).assert_success();
    assert!(root.path().join("r1/final.csv").is_file());
    assert_eq!(names_in(root.path()), ["r1"], "no r1.partial may be left");

    for out in [".", "r1/..", "./"] {
        let mut args = vec!["run", "ripple-evolution", "--out", out];
        args.extend(QUICK);
        let o = ripples_in(root.path(), &args, DEFAULT_LIMIT);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(o.stderr.contains("names no folder"), "{}", o.describe());
        assert_eq!(names_in(root.path()), ["r1"], "a refused --out {out} created something");
    }
}

/// `resume` of a finished run or of a folder that never ran says there is
/// nothing to resume (it used to report a missing `DIR.partial/checkpoint.bin`,
/// and now would otherwise refuse the finished folder as in the way).
#[test]
fn resume_of_a_finished_or_absent_run_says_there_is_nothing_to_resume() {
    let root = tempfile::tempdir().unwrap();
    let mut args = vec!["run", "ripple-evolution", "--out", "done"];
    args.extend(QUICK);
    ripples_in(root.path(), &args, DEFAULT_LIMIT).assert_success();
    for (out, finished) in [("done", true), ("never", false)] {
        let o = ripples_in(root.path(), &["resume", out], DEFAULT_LIMIT);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(o.stderr.contains("no interrupted run to resume"), "{}", o.describe());
        assert_eq!(o.stderr.contains("is a finished run"), finished, "{}", o.describe());
    }
    assert!(root.path().join("done/final.csv").is_file(), "the finished run was touched");
}

/// A `DIR.partial` without a checkpoint (a run killed before its first one,
/// or a killed `reproduce`, which keeps none) blocks a new run, but the
/// message no longer offers `ripples resume`, which could only fail.
#[test]
fn a_partial_folder_without_a_checkpoint_is_not_offered_for_resume() {
    let root = tempfile::tempdir().unwrap();
    std::fs::create_dir(root.path().join("r.partial")).unwrap();
    let mut args = vec!["run", "ripple-evolution", "--out", "r"];
    args.extend(QUICK);
    let o = ripples_in(root.path(), &args, DEFAULT_LIMIT);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("nothing to resume") && o.stderr.contains("--force"), "{}", o.describe());
    assert!(!o.stderr.contains("ripples resume"), "{}", o.describe());
    let o = ripples_in(root.path(), &["resume", "r"], DEFAULT_LIMIT);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("nothing to resume"), "{}", o.describe());
    args.push("--force");
    ripples_in(root.path(), &args, DEFAULT_LIMIT).assert_success();
    assert!(!root.path().join("r.partial").exists());
}

#[test]
fn existing_empty_out_is_used_without_force() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let mut args = vec!["run", "ripple-evolution", "--out", s(&out)];
    args.extend(QUICK);
    ripples(&args).assert_success();
    assert!(out.join("final.csv").is_file());
}

// ---------------------------------------------------------------------------
// Bundled scenes
// ---------------------------------------------------------------------------

fn scene_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "scenes/ has no .yaml files");
    v
}

/// A UTF-8 byte-order mark at the start of a scene or profile file is not
/// content (it used to hide the first key: "missing required key `seed`",
/// and the `height` header), and a device or pipe is read only up to the
/// size limit (its metadata says 0 bytes: `/dev/zero` was read until memory
/// ran out).
#[test]
fn byte_order_marks_are_skipped_and_devices_are_read_only_up_to_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let scene = "name: bom\nseed: 1\nsteps: 5\nlattice: { sites: 4 }\n\
                 model: { window: 1, shift: 0, beta_erosion: 1, beta_deposition: 1 }\n\
                 initial: { kind: file, path: bed.csv }\n";
    std::fs::write(dir.path().join("bom.yaml"), format!("\u{feff}{scene}")).unwrap();
    std::fs::write(dir.path().join("bed.csv"), "\u{feff}height\n1\n2\n3\n4\n").unwrap();
    let o = ripples(&["check", s(&dir.path().join("bom.yaml"))]);
    o.assert_success();

    let o = ripples(&["check", "/dev/zero"]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("limited to"), "{}", o.describe());
    std::fs::write(dir.path().join("dev.yaml"), scene.replace("bed.csv", "/dev/zero")).unwrap();
    let o = ripples(&["check", s(&dir.path().join("dev.yaml"))]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("too large for 4 sites"), "{}", o.describe());
}

/// stdout that cannot be written is not a panic (a full disk was: exit code
/// 101 and a backtrace): a full disk is an error (exit code 1), and a pipe
/// whose reader has gone (`ripples bench | head`) ends the process by
/// SIGPIPE, quietly, as other command-line tools end.
#[test]
fn a_full_or_closed_stdout_is_not_a_panic() {
    let o = Command::new(BIN).arg("scenes").stdout(File::create("/dev/full").unwrap()).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("cannot write to stdout") && !e.contains("panicked"), "{e}");

    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = Command::new(BIN).arg("scenes").stdout(writer).stderr(Stdio::piped()).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(o.status.signal(), Some(13), "{e}");
    assert!(e.is_empty(), "{e}");
}

#[test]
fn check_accepts_every_scene_file() {
    for p in scene_files() {
        let o = ripples(&["check", s(&p)]);
        o.assert_success();
        assert!(o.stdout.starts_with("ok: "), "{}", o.describe());
        assert!(o.stderr.is_empty(), "{}", o.describe());
    }
}

#[test]
fn scenes_lists_every_bundled_scene() {
    let o = ripples(&["scenes"]);
    o.assert_success();
    let listed: Vec<&str> = o.stdout.lines().filter_map(|l| l.split_whitespace().next()).collect();
    for p in scene_files() {
        let stem = p.file_stem().unwrap().to_str().unwrap();
        assert!(listed.contains(&stem), "`ripples scenes` does not list {stem}:\n{}", o.stdout);
        // …and each listed name can be checked by name, from any folder.
        ripples(&["check", stem]).assert_success();
    }
    assert_eq!(listed.len(), scene_files().len(), "`ripples scenes` lists something not in scenes/:\n{}", o.stdout);
}

// ---------------------------------------------------------------------------
// Runs
// ---------------------------------------------------------------------------

fn run_into(out: &Path, scene: &str, extra: &[&str]) -> Outcome {
    let mut args = vec!["run", scene, "--out", s(out)];
    args.extend(extra);
    ripples(&args)
}

#[test]
fn run_writes_scene_observables_and_final_csv() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("nested").join("out");
    let o = run_into(&out, "ripple-evolution", QUICK);
    o.assert_success().digest();
    let read = |f: &str| std::fs::read_to_string(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}\n{}", o.describe()));

    let scene = read("scene.yaml");
    assert!(scene.contains("name: ripple-evolution"), "scene.yaml:\n{scene}");
    assert!(scene.contains("steps: 20"), "scene.yaml should hold the resolved overrides:\n{scene}");
    // The resolved scene is itself a valid scene.
    ripples(&["check", s(&out.join("scene.yaml"))]).assert_success();

    let obs = read("observables.csv");
    assert!(obs.lines().next().unwrap_or_default().starts_with("step,"), "observables.csv:\n{obs}");
    assert!(obs.lines().count() >= 2, "observables.csv has no rows:\n{obs}");

    let fin = read("final.csv");
    let mut lines = fin.lines();
    assert_eq!(lines.next(), Some("site,height,flowing"));
    assert_eq!(lines.count(), 128, "one row per site");

    let left: Vec<_> = std::fs::read_dir(out.parent().unwrap()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["out"], "no temp folder may be left next to --out");
}

#[test]
fn set_seed_changes_the_digest_and_is_recorded() {
    let root = tempfile::tempdir().unwrap();
    let (a, b, c) = (root.path().join("a"), root.path().join("b"), root.path().join("c"));
    let default = run_into(&a, "ripple-evolution", QUICK).assert_success().digest();
    let again = run_into(&b, "ripple-evolution", QUICK).assert_success().digest();
    assert_eq!(default, again, "the same scene must give the same digest");
    let mut seven = QUICK.to_vec();
    seven.extend(["--set", "seed=7"]);
    let seeded = run_into(&c, "ripple-evolution", &seven).assert_success().digest();
    assert_ne!(default, seeded, "--set seed=7 should change the digest");
    let scene = std::fs::read_to_string(c.join("scene.yaml")).unwrap();
    assert!(scene.contains("seed: 7"), "scene.yaml should record the override:\n{scene}");
}

/// `ripples --version` names the crate version and the commit of the
/// build (a full hash, or `unknown` outside git).
#[test]
fn version_shows_the_crate_version_and_the_commit() {
    let o = ripples(&["--version"]);
    o.assert_success();
    let line = o.stdout.trim_end();
    let rest = line
        .strip_prefix(&format!("ripples {} (commit ", env!("CARGO_PKG_VERSION")))
        .unwrap_or_else(|| panic!("no version and commit in {line:?}"));
    let commit = rest.split([',', ')', ':']).next().unwrap();
    let hex = commit.len() == 40 && commit.bytes().all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase());
    assert!(hex || commit == "unknown", "{commit:?} in {line:?}");
    assert_eq!(commit, ripples::report::provenance::COMMIT, "{line}");
    assert!(line.ends_with(')'), "{line:?}");
}

/// A run folder records its provenance beside `scene.yaml` (this build,
/// its threads and command line), and keeps it out of `scene.yaml` and
/// `digest.txt`: running `OUT/scene.yaml` again repeats the run exactly.
#[test]
fn run_records_provenance_beside_the_scene_and_its_scene_repeats_the_run() {
    let root = tempfile::tempdir().unwrap();
    let (a, b) = (root.path().join("a"), root.path().join("b"));
    let mut args = QUICK.to_vec();
    args.extend(["--threads", "2"]);
    let first = run_into(&a, "ripple-evolution", &args).assert_success().digest();
    let p = provenance_of(&a);
    assert_eq!(p.ripples_version, env!("CARGO_PKG_VERSION"));
    assert_eq!((p.other_build(), p.threads, p.resumed_at_step), (None, 2, None), "{p:?}");
    assert!(p.command_line.ends_with(&["--threads".into(), "2".into()]), "{p:?}");
    assert!(p.wall_seconds >= 0.0 && p.started_utc.ends_with('Z'), "{p:?}");
    let scene = std::fs::read_to_string(a.join("scene.yaml")).unwrap();
    assert!(!scene.contains("git_commit") && !scene.contains("started_utc"), "{scene}");
    let again = run_into(&b, s(&a.join("scene.yaml")), &[]).assert_success().digest();
    assert_eq!(first, again);
    assert_eq!(results(&a), results(&b), "the scene of a run folder does not repeat it");
}

/// A `file` profile is recorded in the resolved scene with the hash of its
/// content: the resolved scene runs again while the file is unchanged, and
/// is refused (exit code 2, naming the file) once its content changed. A
/// scene without the hash loads whatever the file holds.
#[test]
fn a_resolved_file_profile_repeats_and_is_refused_once_the_file_changes() {
    let root = tempfile::tempdir().unwrap();
    let bed = root.path().join("bed.csv");
    std::fs::write(&bed, "height\n3\n4\n5\n6\n").unwrap();
    let scene = root.path().join("s.yaml");
    std::fs::write(
        &scene,
        "name: f\nseed: 1\nsteps: 5\nlattice: { sites: 4 }\n\
         model: { window: 1, shift: 0, beta_erosion: 1, beta_deposition: 1 }\n\
         initial: { kind: file, path: bed.csv }\n",
    )
    .unwrap();
    let (a, b, c) = (root.path().join("a"), root.path().join("b"), root.path().join("c"));
    let first = run_into(&a, s(&scene), &[]).assert_success().digest();
    let resolved = a.join("scene.yaml");
    let text = std::fs::read_to_string(&resolved).unwrap();
    let hash = format!("{:016x}", xxhash_rust::xxh3::xxh3_64(&std::fs::read(&bed).unwrap()));
    assert!(text.contains(&format!("xxh3: {hash}")), "{text}");
    assert!(text.contains(&std::fs::canonicalize(&bed).unwrap().display().to_string()), "{text}");
    assert_eq!(run_into(&b, s(&resolved), &[]).assert_success().digest(), first);

    std::fs::write(&bed, "height\n3\n4\n5\n7\n").unwrap();
    let o = run_into(&c, s(&resolved), &[]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    let name = std::fs::canonicalize(&bed).unwrap().display().to_string();
    assert!(o.stderr.contains(&name) && o.stderr.contains("content differs"), "{}", o.describe());
    assert!(o.stderr.contains("initial.xxh3"), "{}", o.describe());
    assert!(!c.exists() && !root.path().join("c.partial").exists(), "a refused run left a folder");
    // The hand-written scene, without the hash, takes the new content.
    let o = run_into(&c, s(&scene), &[]);
    assert_ne!(o.assert_success().digest(), first);
    // Another file named by --set drops the old file's hash.
    let other = root.path().join("other.csv");
    std::fs::write(&other, "height\n1\n1\n1\n1\n").unwrap();
    let set = format!("initial.path={}", s(&other));
    ripples(&["check", s(&resolved), "--set", &set]).assert_success();
}

/// The provenance record of a result folder, which must be there and parse.
fn provenance_of(dir: &Path) -> ripples::report::provenance::Provenance {
    ripples::report::provenance::read(dir).unwrap_or_else(|e| panic!("{e}"))
}

/// Every file of a result folder but `provenance.yaml`, by name, and its
/// manifest without the line of `provenance.yaml`: what depends only on
/// what was computed.
fn results(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let manifest = ripples::report::manifest::FILE;
    let without_provenance = |bytes: Vec<u8>| {
        let text = String::from_utf8(bytes).unwrap();
        text.lines().filter(|l| !l.ends_with("  provenance.yaml")).collect::<Vec<_>>().join("\n").into_bytes()
    };
    folder(dir)
        .into_iter()
        .filter(|(n, _)| n != "provenance.yaml")
        .map(|(n, b)| if n == manifest { (n, without_provenance(b)) } else { (n, b) })
        .collect()
}

/// Every file of a run folder, by name.
fn folder(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap())
        })
        .collect();
    v.sort();
    v
}

#[test]
fn thread_count_does_not_change_the_results() {
    // 3000 sites are three random-number chunks (rng::CHUNK = 1024).
    let rows: &[(&str, &[&str])] = &[("ripple-evolution", &[]), ("collision-merge", &["--set", "update.order=random"])];
    let root = tempfile::tempdir().unwrap();
    for (scene, extra) in rows {
        let mut args = vec!["--set", "steps=300", "--set", "lattice.sites=3000"];
        args.extend(*extra);
        let runs: Vec<(PathBuf, Outcome)> = std::thread::scope(|sc| {
            let handles: Vec<_> = ["1", "2"]
                .iter()
                .map(|t| {
                    let out = root.path().join(format!("{scene}-{}-t{t}", extra.len()));
                    let mut a = args.clone();
                    a.extend(["--threads", t]);
                    sc.spawn(move || {
                        let o = run_into(&out, scene, &a);
                        (out, o)
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let (d1, d2) = (runs[0].1.assert_success().digest(), runs[1].1.assert_success().digest());
        assert_eq!(d1, d2, "{scene} {extra:?}: --threads 1 and --threads 2 give different digests");
        for (t, (out, _)) in [1, 2].into_iter().zip(&runs) {
            let p = provenance_of(out);
            assert_eq!(p.threads, t, "{scene}: provenance.yaml of the --threads {t} run");
        }
        // Provenance differs between the runs (threads, times, command line);
        // everything else is the same.
        let (f1, f2) = (results(&runs[0].0), results(&runs[1].0));
        for name in ["scene.yaml", "observables.csv", "final.csv"] {
            assert!(f1.iter().any(|(n, _)| n == name), "{scene}: no {name}");
        }
        let names = |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
        assert_eq!(names(&f1), names(&f2), "{scene}: different files written");
        for ((name, a), (_, b)) in f1.iter().zip(&f2) {
            assert!(a == b, "{scene} {extra:?}: {name} differs between --threads 1 and --threads 2");
        }
    }
}

/// `run --replicas`: the same files on 1 and 2 threads, and replica `r` is
/// exactly the plain run of the scene with the seed `replicas.csv` lists.
#[test]
fn run_replicas_is_thread_independent_and_each_replica_is_the_plain_run_of_its_seed() {
    let root = tempfile::tempdir().unwrap();
    let mut args =
        vec!["--set", "steps=120", "--set", "lattice.sites=1500", "--set", "observe.every=40", "--replicas", "3"];
    let (a, b) = (root.path().join("t1"), root.path().join("t2"));
    let mut one = args.clone();
    one.extend(["--threads", "1"]);
    let o1 = run_into(&a, "ripple-evolution", &one);
    o1.assert_success();
    args.extend(["--threads", "2"]);
    let o2 = run_into(&b, "ripple-evolution", &args);
    o2.assert_success();
    let ensemble_line = |o: &Outcome| o.stdout.lines().find(|l| l.starts_with("ensemble digest: ")).map(str::to_owned);
    assert!(
        ensemble_line(&o1).is_some() && ensemble_line(&o1) == ensemble_line(&o2),
        "{}\n{}",
        o1.describe(),
        o2.describe()
    );
    assert_eq!(results(&a), results(&b), "--threads 1 and 2 wrote different files");
    let names: Vec<String> = folder(&a).into_iter().map(|(n, _)| n).collect();
    assert_eq!(names, ["ensemble.csv", "manifest-sha256.txt", "provenance.yaml", "replicas.csv", "scene.yaml"]);
    assert_eq!((provenance_of(&a).threads, provenance_of(&b).threads), (1, 2));
    let replicas = std::fs::read_to_string(a.join("replicas.csv")).unwrap();
    let rows: Vec<Vec<&str>> = replicas.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3, "{replicas}");
    assert_ne!(rows[0][1], rows[1][1], "replicas share a seed");
    let plain = root.path().join("plain");
    let seed = format!("seed={}", rows[1][1]);
    let o =
        run_into(&plain, "ripple-evolution", &["--set", "steps=120", "--set", "lattice.sites=1500", "--set", &seed]);
    assert_eq!(o.assert_success().digest(), rows[1][2], "replica 1 is not the plain run of its seed");
    let ensemble = std::fs::read_to_string(a.join("ensemble.csv")).unwrap();
    assert_eq!(ensemble.lines().count(), 1 + 4, "steps 0, 40, 80, 120: {ensemble}");
    assert!(ensemble.lines().next().unwrap().contains(",h_max_mean,h_max_lo,h_max_hi"), "{ensemble}");
}

#[test]
fn run_replicas_refuses_zero_and_checkpoints_without_output() {
    let cases: [(&[&str], &[&str]); 2] = [
        (&["--replicas", "0"], &["--replicas", "0"]),
        (&["--replicas", "2", "--checkpoint-every", "5"], &["--replicas", "--checkpoint-every", "cannot be used with"]),
    ];
    for (extra, words) in cases {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("out");
        let o = run_into(&out, "ripple-evolution", extra);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(words.iter().all(|w| o.stderr.contains(w)), "{words:?}: {}", o.describe());
        assert!(!out.exists(), "{extra:?} left an output folder");
    }
    // The guard counts every replica's series, kept until the last replica
    // ends (5000 replicas × 2001 rows here), not one run's.
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    let many = ["--replicas", "5000", "--set", "steps=2000", "--set", "observe.every=1", "--set", "lattice.sites=16"];
    let mut args = many.to_vec();
    args.extend(["--memory-limit", "100M"]);
    let o = run_into(&out, "ripple-evolution", &args);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("records") && o.stderr.contains("lower --replicas"), "{}", o.describe());
    assert!(!out.exists());
}

// ---------------------------------------------------------------------------
// compare and reproduce
// ---------------------------------------------------------------------------

/// `compare` and `reproduce` refuse what would exhaust memory before
/// allocating it (they used to abort with SIGABRT, and `reproduce` left an
/// empty `OUT.partial` that blocked the next run): `run`'s resource guard
/// for each order compared, and the replica bound of `run --replicas`.
#[test]
fn compare_and_reproduce_refuse_runs_too_large_for_memory() {
    let root = tempfile::tempdir().unwrap();
    let huge = ["--set", "lattice.sites=2147483648", "--set", "steps=1", "--replicas", "2", "--threads", "1"];
    for orders in [&["--orders", "synchronous"][..], &["--models", "bfs"]] {
        let mut args = vec!["compare", "ripple-evolution"];
        args.extend(orders);
        args.extend(huge);
        let o = ripples_in(root.path(), &args, DEFAULT_LIMIT);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(
            o.stderr.contains("the scene needs about") && o.stderr.contains("lower --replicas"),
            "{}",
            o.describe()
        );
    }
    for args in [
        &["compare", "ripple-evolution", "--replicas", "1000000000000"][..],
        &["reproduce", "--only", "fig8-10", "--replicas", "1000000000000", "--out", "rep"],
    ] {
        let o = ripples_in(root.path(), args, DEFAULT_LIMIT);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(o.stderr.contains("1000000000000 is not in 2..=1000000"), "{}", o.describe());
    }
    assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 0, "a refused command left something behind");
}

#[test]
fn compare_models_prints_sigma_and_hmax_for_every_model() {
    let small = ["--set", "steps=300", "--set", "lattice.sites=256", "--replicas", "2", "--every", "100"];
    let mut args = vec!["compare", "nishimori-ouchi", "--models", "bfs,nishimori_ouchi,sca"];
    args.extend(small);
    let o = ripples(&args);
    assert_eq!(o.code, Some(0), "{}", o.describe());
    for want in ["sigma", "h_max", "bfs", "nishimori_ouchi", "sca", "window 32, shift 8", "avalanche slope 3"] {
        assert!(o.stdout.contains(want), "missing {want:?}: {}", o.describe());
    }
    // The parameters in the scene's words, not Rust's debug output.
    assert!(!o.stdout.contains("Params {") && !o.stdout.contains("defect"), "{}", o.describe());
    // One row per observation (0, 100, 200, 300) in each of the two tables.
    assert_eq!(o.stdout.lines().filter(|l| l.trim_start().starts_with("300 ")).count(), 2, "{}", o.describe());
}

#[test]
fn compare_models_refuses_an_unknown_or_repeated_kind() {
    for list in ["bfs,nishimori", "sca,sca"] {
        let o = ripples(&["compare", "nishimori-ouchi", "--models", list]);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(o.stderr.contains("--models"), "{}", o.describe());
    }
}

#[test]
fn compare_models_refuses_a_bed_too_massive_for_bfs_before_running() {
    // Valid for Nishimori–Ouchi (no window sums), beyond BFS's integer range.
    let o = ripples(&[
        "compare",
        "nishimori-ouchi",
        "--set",
        "initial.height=1000000000000000",
        "--models",
        "nishimori_ouchi,bfs",
    ]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("--models: bfs: the total mass could reach"), "{}", o.describe());
    assert!(o.stdout.is_empty(), "nothing ran: {}", o.describe());
}

#[test]
fn compare_orders_reports_paired_differences_and_cost() {
    let o = ripples(
        &["compare", "ripple-evolution", "--replicas", "3", "--orders", "synchronous,random"]
            .into_iter()
            .chain(QUICK.iter().copied())
            .collect::<Vec<_>>(),
    );
    assert_eq!(o.code, Some(0), "{}", o.describe());
    for want in ["reference", "pairing removed", "cost per site-update", "random"] {
        assert!(o.stdout.contains(want), "missing {want:?}: {}", o.describe());
    }
}

#[test]
fn reproduce_writes_every_figure_with_its_data() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("figs");
    let o = ripples_in(root.path(), &["reproduce", "--out", s(&out), "--replicas", "2"], Duration::from_secs(120));
    assert_eq!(o.code, Some(0), "{}", o.describe());
    for f in [
        "fig4.png",
        "fig5.png",
        "fig6.png",
        "fig8_sigma.png",
        "fig8_insets.csv",
        "fig9_deposition.png",
        "fig10_hmax.png",
        "models_sigma.png",
        "models_hmax.png",
        "models.csv",
    ] {
        let len = std::fs::metadata(out.join(f)).map(|m| m.len()).unwrap_or(0);
        // A 1000-pixel-wide chart is tens of kilobytes; a CSV has rows.
        let least = if f.ends_with(".png") { 10_000 } else { 200 };
        assert!(len > least, "{f}: {len} bytes\n{}", o.describe());
    }
    let p = provenance_of(&out);
    assert_eq!(p.other_build(), None, "{p:?}");
    assert!(p.command_line.iter().any(|a| a == "reproduce"), "{p:?}");
    let models = std::fs::read_to_string(out.join("models.csv")).unwrap();
    for kind in ["bfs,", "nishimori_ouchi,", "sca,"] {
        assert!(models.lines().any(|l| l.starts_with(kind)), "models.csv has no {kind} rows");
    }
}

/// `reproduce --only readings`: the quick suite under every reading as the
/// forest figure, and a CSV row per law, regime and reading (the same rows
/// under each, in the same order).
#[test]
fn reproduce_readings_draws_every_law_under_every_reading() {
    if !crate::common::process::slow_tier("the quick suite under every reading") {
        return;
    }
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("readings");
    let o = ripples_in(root.path(), &["reproduce", "--only", "readings", "--out", s(&out)], Duration::from_secs(1500));
    assert_eq!(o.code, Some(0), "{}", o.describe());
    assert!(std::fs::metadata(out.join("readings.png")).unwrap().len() > 100_000, "the forest figure");
    let mut csv = csv::Reader::from_path(out.join("readings.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    let readings = ["synchronous", "ascending", "descending", "random", "per_grain"];
    assert_eq!(rows.len() % readings.len(), 0);
    let per = rows.len() / readings.len();
    assert!(per >= 30, "{per} rows per reading");
    for (k, chunk) in rows.chunks(per).enumerate() {
        assert!(chunk.iter().all(|r| &r[2] == readings[k]), "reading {k}");
        for (a, b) in chunk.iter().zip(&rows[..per]) {
            assert_eq!((&a[0], &a[1]), (&b[0], &b[1]), "the same law and regime in the same place");
        }
    }
    assert!(rows.iter().all(|r| ["pass", "fail", "finding", "undetermined"].contains(&&r[3])), "verdict keys");
}

// ---------------------------------------------------------------------------
// bench
// ---------------------------------------------------------------------------

/// The benchmark's 2-thread case is the 1-thread case's state, bit for bit,
/// and the fixed-work mode that ci/perf-check counts runs exactly the steps
/// asked (one step more changes the state).
#[test]
fn bench_count_steps_is_thread_independent_and_counts_its_steps() {
    let digests = |cases: &str, steps: &str| -> Vec<String> {
        let o = ripples(&["bench", "--cases", cases, "--count-steps", steps]);
        assert_eq!(o.code, Some(0), "{}", o.describe());
        o.stdout.lines().map(|l| l.rsplit('\t').next().unwrap().to_owned()).collect()
    };
    let two = digests("synchronous/N=2^20/1-thread,synchronous/N=2^20/2-threads", "2");
    assert_eq!(two.len(), 2);
    assert_eq!(two[0], two[1], "1 and 2 threads differ");
    let one = digests("synchronous/N=2^20/1-thread", "1");
    assert_ne!(one[0], two[0], "one step and two steps give the same state");
}

/// The scene case runs the bare kernel's steps through the scene layer (so
/// comparing their costs compares like with like), and the ensemble case
/// is thread-independent.
#[test]
fn bench_scene_case_does_the_bare_kernels_work_and_the_ensemble_is_thread_independent() {
    let o = ripples(&[
        "bench",
        "--cases",
        "synchronous,scene/effects-only,ensemble/64/1-thread,ensemble/64/2-threads",
        "--count-steps",
        "1",
    ]);
    assert_eq!(o.code, Some(0), "{}", o.describe());
    let d: Vec<&str> = o.stdout.lines().map(|l| l.rsplit('\t').next().unwrap()).collect();
    assert_eq!(d.len(), 4, "{}", o.describe());
    assert_eq!(d[0], d[1], "the scene case reached another state than the bare kernel");
    assert_eq!(d[2], d[3], "the ensemble differs between 1 and 2 threads");
    assert!(o.stdout.lines().nth(2).unwrap().contains(&format!("\t{}\t", 64 * 65536)), "{}", o.describe());
}

/// The machine reference does the same work on 1 and 2 threads (so its
/// ratio is a throughput ratio), is reported beside the targets and not as
/// one, and goes into the JSON.
#[test]
fn bench_machine_reference_is_the_same_work_on_both_thread_counts() {
    let o = ripples(&["bench", "--cases", "machine/1-thread,machine/2-threads", "--count-steps", "2"]);
    assert_eq!(o.code, Some(0), "{}", o.describe());
    let d: Vec<&str> = o.stdout.lines().map(|l| l.rsplit('\t').next().unwrap()).collect();
    assert_eq!((d.len(), d[0]), (2, d[1]), "{}", o.describe());
    let one = ripples(&["bench", "--cases", "machine/1-thread", "--count-steps", "1"]);
    assert_ne!(one.stdout.trim_end().rsplit('\t').next(), Some(d[0]), "one step and two steps gave the same state");

    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("m.json");
    let o = ripples(&[
        "bench",
        "--cases",
        "machine/1-thread,machine/2-threads",
        "--samples",
        "6",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(o.code, Some(0), "{}", o.describe());
    assert!(o.stdout.contains("machine reference, 2 threads / 1 thread") && o.stdout.contains("not a target"));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["targets"].as_array().map(Vec::len), Some(0), "{v}");
    let refs = v["machine_reference"].as_array().unwrap();
    assert_eq!(refs.len(), 1, "no thread target's cases ran: {v}");
    let m = &refs[0];
    assert_eq!(m["name"], "machine reference, 2 threads / 1 thread");
    // The provenance object, as provenance.yaml records it in folders.
    let p: ripples::report::provenance::Provenance = serde_json::from_value(v["provenance"].clone()).unwrap();
    assert_eq!((p.other_build(), p.threads), (None, 2), "{p:?}");
    assert_eq!(v["commit"], ripples::report::provenance::COMMIT, "{v}");
    let (median, lo, hi) =
        (m["median"].as_f64().unwrap(), m["interval"][0].as_f64().unwrap(), m["interval"][1].as_f64().unwrap());
    assert!(median > 0.0 && lo <= median && median <= hi, "{m}");
}

/// A target's verdict rests on the rounds, not on one lucky sample: the
/// JSON keeps every sample in the order taken, a ratio's median is the
/// median of its round-by-round ratios and lies in its interval, the
/// verdict is the interval's side of the limit, and with too few samples
/// for an interval the verdict is "undetermined", not a guess.
#[test]
fn bench_targets_rest_on_round_by_round_ratios_with_an_interval() {
    let dir = tempfile::tempdir().unwrap();
    for (samples, interval) in [(6usize, true), (3, false)] {
        let json = dir.path().join(format!("bench-{samples}.json"));
        let n = samples.to_string();
        let o =
            ripples(&["bench", "--cases", "synchronous,ascending", "--samples", &n, "--json", json.to_str().unwrap()]);
        assert_eq!(o.code, Some(0), "{}", o.describe());
        assert!(o.stdout.contains("ascending / synchronous"), "{}", o.describe());
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let per = |case: usize| -> Vec<f64> {
            v["cases"][case]["samples_ns_per_site_update"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let (sync, asc) = (per(0), per(1));
        assert_eq!((sync.len(), asc.len()), (samples, samples));
        let targets = v["targets"].as_array().unwrap();
        assert_eq!(targets.len(), 2, "{v}");
        let t = &targets[1];
        assert_eq!(t["name"], "ascending / synchronous");
        if !interval {
            assert!(t["interval"].is_null() && t["why_no_interval"].as_str().unwrap().contains("cannot give"), "{t}");
            assert!(t["median"].as_f64().unwrap() > 0.0, "the median is reported without an interval: {t}");
            assert_eq!(t["verdict"], "undetermined");
            continue;
        }
        let mut ratios: Vec<f64> = asc.iter().zip(&sync).map(|(a, s)| a / s).collect();
        ratios.sort_by(f64::total_cmp);
        let median = 0.5 * (ratios[2] + ratios[3]);
        let (value, lo, hi) =
            (t["median"].as_f64().unwrap(), t["interval"][0].as_f64().unwrap(), t["interval"][1].as_f64().unwrap());
        // Within rounding: serde_json's default parser may miss the last bit.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b;
        assert!(close(value, median), "median {value}, from the rounds {median}");
        // Six values at 95 %: the interval is [min, max].
        assert!(close(lo, ratios[0]) && close(hi, ratios[5]), "{t}: rounds {ratios:?}");
        let want = if hi <= 1.5 {
            "met"
        } else if lo > 1.5 {
            "not met"
        } else {
            "undetermined"
        };
        assert_eq!(t["verdict"], want, "{t}");
    }
}

#[test]
fn bench_refuses_an_unknown_case_and_a_wrong_fixture() {
    let o = ripples(&["bench", "--cases", "synchronous,warp", "--count-steps", "1"]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("\"warp\"") && o.stderr.contains("allowed: synchronous"), "{}", o.describe());
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("small.csv");
    std::fs::write(&f, "site,height,flowing\n0,1,0\n1,2,0\n").unwrap();
    let o = ripples(&["bench", "--fixture", f.to_str().unwrap(), "--count-steps", "1"]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("2 sites; the fixture has 65536"), "{}", o.describe());
}

/// The regimes' fixtures written by `--write-fixtures` are the ones the
/// bench builds (the same states after a counted step), and a timed run of
/// a regime's kernel and both baselines prints their ratios, named, and
/// carries them in the JSON.
#[test]
fn bench_regimes_round_trip_and_print_the_baseline_ratios() {
    let dir = tempfile::tempdir().unwrap();
    let fx = dir.path().join("fixtures");
    ripples(&["bench", "--write-fixtures", s(&fx)]).assert_success();
    for r in ["shallow", "growing", "deep"] {
        assert!(fx.join(format!("{r}.csv")).is_file(), "{r}");
    }
    let cases = "growing/synchronous,deep/synchronous";
    let built = ripples(&["bench", "--cases", cases, "--count-steps", "1"]);
    let read = ripples(&["bench", "--fixtures", s(&fx), "--cases", cases, "--count-steps", "1"]);
    built.assert_success();
    assert_eq!(built.stdout, read.stdout, "{}", read.describe());
    let json = dir.path().join("b.json");
    let o = ripples(&[
        "bench",
        "--fixtures",
        s(&fx),
        "--cases",
        "growing/synchronous,growing/baseline/literal,growing/baseline/sliding",
        "--samples",
        "3",
        "--json",
        s(&json),
    ]);
    o.assert_success();
    let row = o.stdout.lines().find(|l| l.starts_with("growing ")).unwrap_or_else(|| panic!("{}", o.describe()));
    assert!(row.contains('×') && row.contains("literal"), "{row}");
    assert!(o.stdout.lines().any(|l| l.contains("sliding") && l.contains('×')), "{}", o.describe());
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let g = &v["regimes"][0];
    assert_eq!(g["regime"].as_str(), Some("growing"), "{v}");
    let k = g["kernel_ns_per_site_update"].as_f64().unwrap();
    let forms: Vec<(&str, &str)> = g["baselines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| (b["form"].as_str().unwrap(), b["case"].as_str().unwrap()))
        .collect();
    assert_eq!(forms, [("literal", "growing/baseline/literal"), ("sliding", "growing/baseline/sliding")], "{v}");
    for b in g["baselines"].as_array().unwrap() {
        let ns = b["ns_per_site_update"].as_f64().unwrap();
        assert!(
            k > 0.0 && ns > k && b["speedup"]["median"].as_f64().unwrap() > 1.0,
            "the baseline is the slower one: {b}"
        );
    }
    assert!(
        v["targets"].as_array().unwrap().iter().any(|t| t["name"] == "growing: sliding baseline / kernel, 1 thread"),
        "{v}"
    );
}

/// An order or a bench case listed twice is refused, as a model kind
/// listed twice is (it used to run the variant twice, as its own reference).
#[test]
fn an_order_or_a_case_listed_twice_is_refused() {
    for (args, why) in [
        (&["compare", "ripple-evolution", "--orders", "synchronous,random,synchronous"][..], "--orders: synchronous"),
        (&["bench", "--cases", "random,random", "--count-steps", "1"], "--cases: random"),
    ] {
        let o = ripples(args);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(o.stderr.contains(why) && o.stderr.contains("listed twice"), "{}", o.describe());
    }
}

/// A fixture too massive for the kernels' integers (heights of u64::MAX
/// used to wrap to an all-zero bed and run with exit code 0), and a file
/// without `final.csv`'s header, are refused like a scene would be.
#[test]
fn bench_refuses_a_fixture_over_the_mass_limit_or_without_its_header() {
    let dir = tempfile::tempdir().unwrap();
    let rows = |h: u64| (0..65536).map(|i| format!("{i},{h},1\n")).collect::<String>();
    let heavy = dir.path().join("heavy.csv");
    std::fs::write(&heavy, format!("site,height,flowing\n{}", rows(u64::MAX))).unwrap();
    let headless = dir.path().join("headless.csv");
    std::fs::write(&headless, format!("whatever,header\n{}", rows(3))).unwrap();
    let zero = std::path::PathBuf::from("/dev/zero");
    for (f, why) in [
        (&heavy, "above the limit"),
        (&headless, "expected the header `site,height,flowing`"),
        // Read only up to the size of a 2^16-site state.
        (&zero, "too large for 65536 sites"),
    ] {
        let o = ripples(&["bench", "--fixture", s(f), "--cases", "nishimori-ouchi", "--count-steps", "1"]);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(o.stderr.contains(why), "{}", o.describe());
    }
    // The same rows under the right header run.
    let fine = dir.path().join("fine.csv");
    std::fs::write(&fine, format!("site,height,flowing\n{}", rows(3))).unwrap();
    ripples(&["bench", "--fixture", s(&fine), "--cases", "synchronous", "--count-steps", "1"]).assert_success();
}

// ---------------------------------------------------------------------------
// cost
// ---------------------------------------------------------------------------

/// `cost --out` naming a file is refused up front with what is wrong
/// (it said only "File exists").
#[test]
fn cost_out_naming_a_file_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("afile");
    std::fs::write(&f, "keep").unwrap();
    let o = ripples(&["cost", "--out", s(&f)]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("exists and is not a folder") && o.stdout.is_empty(), "{}", o.describe());
    assert_eq!(std::fs::read_to_string(&f).unwrap(), "keep");
}

/// `cost --out` finds a folder that cannot be made before the work, but
/// makes it only to write its files: killed during the work (Ctrl-C), it
/// left an empty folder behind.
#[test]
fn cost_killed_during_its_work_leaves_no_out_folder() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a").join("b");
    let mut child = Command::new(BIN)
        .args(["cost", "--out", s(&out), "--order-replicas", "2"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "cost finished (or failed) within 1.5 s");
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!dir.path().join("a").exists(), "left {:?}", names_in(dir.path()));
    // A folder that cannot be made is still refused before the work.
    let o = ripples(&["cost", "--out", "/proc/ripples-cannot-be-made/x"]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("--out /proc/ripples-cannot-be-made/x") && o.stdout.is_empty(), "{}", o.describe());
}

#[test]
fn cost_prints_the_three_tables_and_writes_its_files() {
    if !crate::common::process::slow_tier("the three tables of ripples cost") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cost");
    // About 15 s alone on 2 cores; the limit only guards against a hang.
    let args = ["cost", "--out", out.to_str().unwrap(), "--order-replicas", "2"];
    let o = ripples_in(dir.path(), &args, Duration::from_secs(300));
    assert_eq!(o.code, Some(0), "{}", o.describe());
    for want in ["1. Statistical precision vs time", "2. Kernel fidelity vs speed", "3. Update order"] {
        assert!(o.stdout.contains(want), "missing {want:?}: {}", o.describe());
    }
    // Table 2: the kernel timing, and the bias of every approximation on
    // every observable (an interval, or why there is none).
    assert!(
        o.stdout.lines().any(|l| l.trim_start().starts_with("grain16") && l.contains("speed-up")),
        "{}",
        o.describe()
    );
    for name in ["sigma_as", "h_sat", "lambda", "coarsening_z"] {
        let row = o
            .stdout
            .lines()
            .find(|l| l.starts_with(&format!("grain16    {name} ")))
            .unwrap_or_else(|| panic!("{name}: {}", o.describe()));
        assert!(row.contains('[') && row.ends_with('×'), "{row}");
    }
    let fid = std::fs::read_to_string(out.join("fidelity.csv")).unwrap();
    assert_eq!(fid.lines().count(), 5, "{fid}");
    // Every observable at 2 lengths × 2 replica counts, each with a wall time.
    for name in ["sigma_as", "h_sat", "lambda", "coarsening_z"] {
        let rows = o.stdout.lines().filter(|l| l.starts_with(&format!("{name} "))).count();
        assert_eq!(rows, 4, "{name}: {}", o.describe());
    }
    for order in ["synchronous", "ascending", "descending", "random"] {
        assert!(o.stdout.lines().any(|l| l.starts_with(order)), "{order}: {}", o.describe());
    }
    let csv = std::fs::read_to_string(out.join("precision.csv")).unwrap();
    assert_eq!(csv.lines().count(), 17, "{csv}");
    assert!(std::fs::read_to_string(out.join("orders.csv")).unwrap().lines().count() == 5);
    assert!(std::fs::metadata(out.join("precision.png")).unwrap().len() > 10_000);
    assert!(provenance_of(&out).command_line.iter().any(|a| a == "cost"));
    // A second run does not overwrite them without --force.
    let o = ripples(&["cost", "--out", out.to_str().unwrap()]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("--force") && o.stderr.contains("precision.csv, fidelity.csv"), "{}", o.describe());
}

// ---------------------------------------------------------------------------
// The README's first screen stays true
// ---------------------------------------------------------------------------

/// The README's fenced blocks, in order, without their fences.
fn readme_blocks() -> Vec<String> {
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in readme.lines() {
        if line.starts_with("```") {
            match current.take() {
                Some(body) => blocks.push(body),
                None => current = Some(String::new()),
            }
        } else if let Some(body) = &mut current {
            body.push_str(line);
            body.push('\n');
        }
    }
    blocks
}

/// The block that follows the first block containing `marker`.
fn readme_block_after(marker: &str) -> String {
    let blocks = readme_blocks();
    let i = blocks.iter().position(|b| b.contains(marker)).unwrap_or_else(|| panic!("no README block has `{marker}`"));
    blocks[i + 1].clone()
}

/// `cargo run --release` (no arguments) prints what the README shows, and
/// the pandas and R outputs it shows are the last rows of that run's
/// `observables.csv`.
#[test]
fn the_readme_first_run_output_is_what_the_default_run_prints() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(BIN).current_dir(dir.path()).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let printed = format!("{}{}", String::from_utf8_lossy(&o.stderr), String::from_utf8_lossy(&o.stdout));
    assert_eq!(printed, readme_block_after("cargo test --release --locked"));
    let csv = std::fs::read_to_string(dir.path().join("out/ripple-evolution/observables.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    for code in ["import pandas", "obs <- read.csv"] {
        let shown = readme_block_after(code);
        let table: Vec<Vec<&str>> = shown.lines().skip(1).take(3).map(|l| l.split_whitespace().collect()).collect();
        assert_eq!(table.len(), 3, "{code}: three rows shown");
        for (shown_row, row) in table.iter().zip(&rows[rows.len() - 3..]) {
            assert_eq!(shown_row[1], row[col("step")], "{code}: step");
            assert_eq!(shown_row[2], row[col("h_max")], "{code}: h_max");
            let r: f64 = row[col("roughness")].parse().unwrap();
            let s: f64 = shown_row[3].parse().unwrap();
            assert!((r - s).abs() < 1e-5 * r.abs().max(1.0), "{code}: roughness {s} against {r}");
        }
    }
}

/// The README's picture is what its documented command makes today.
#[test]
fn the_readme_picture_is_the_default_scenes_spacetime_png() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("readme");
    let o = Command::new(BIN)
        .args(["run", "ripple-evolution", "--out", out.to_str().unwrap(), "--force"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let made = std::fs::read(out.join("spacetime.png")).unwrap();
    let committed = std::fs::read(Path::new(ROOT).join("docs/images/spacetime.png")).unwrap();
    assert!(
        made == committed,
        "docs/images/spacetime.png is stale: regenerate it with the command under the README's picture"
    );
}

/// `ripples scenes --show NAME` prints the bundled file itself, to start a
/// new scene from; an unknown name lists the allowed ones.
#[test]
fn scenes_show_prints_a_bundled_scene_to_start_from() {
    let o = ripples(&["scenes", "--show", "shallow-bed"]);
    o.assert_success();
    assert_eq!(o.stdout, std::fs::read_to_string(scenes_dir().join("shallow-bed.yaml")).unwrap());
    let o = ripples(&["scenes", "--show", "shallow-bedd"]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("shallow-bedd") && o.stderr.contains("allowed: ripple-evolution"), "{}", o.describe());
    assert!(o.stderr.contains("did you mean `shallow-bed`?"), "{}", o.describe());
}

/// A misspelt scene name names the bundled scene it is closest to; a name
/// close to none suggests nothing.
#[test]
fn a_misspelt_scene_name_suggests_the_bundled_scene() {
    for cmd in ["run", "check"] {
        let o = ripples(&[cmd, "shalow-bed"]);
        assert_eq!(o.code, Some(2), "{}", o.describe());
        assert!(
            o.stderr.contains("no such scene file") && o.stderr.contains("did you mean `shallow-bed`?"),
            "{}",
            o.describe()
        );
        let o = ripples(&[cmd, "bundled:deep-bd"]);
        assert!(o.stderr.contains("did you mean `deep-bed`?"), "{}", o.describe());
    }
    let o = ripples(&["check", "zzzzzzzzzzzz"]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(!o.stderr.contains("did you mean"), "{}", o.describe());
}

/// `reproduce --only` takes every figure by its number: figs. 8 and 10
/// share their runs, so asking for both plans their one group once.
#[test]
fn reproduce_only_accepts_every_figure_by_its_number() {
    let root = tempfile::tempdir().unwrap();
    for (only, tasks) in [("fig8", 1), ("fig8,fig10", 1), ("fig10,fig4", 2), ("fig8-10", 1)] {
        let dir = root.path().join(only.replace(',', "_"));
        let o = ripples(&["reproduce", "--only", only, "--plan-only", s(&dir)]);
        o.assert_success();
        let commands = std::fs::read_to_string(dir.join("commands.txt")).unwrap();
        assert_eq!(commands.lines().count(), tasks, "{only}: {commands}");
        assert!(only.contains("fig4") || commands.contains("--only fig8-10"), "{only}: {commands}");
    }
    let o = ripples(&["reproduce", "--only", "fig7", "--plan-only", s(&root.path().join("x"))]);
    assert_eq!(o.code, Some(2), "{}", o.describe());
    assert!(o.stderr.contains("fig7") && o.stderr.contains("fig10"), "{}", o.describe());
}
