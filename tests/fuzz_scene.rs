//! Fuzzing the scene loader: arbitrary bytes, and valid scenes mutated at
//! random, must give `Ok` or a located `SceneError`, never a panic.
//! `cargo fuzz` needs a nightly toolchain, which this project does not
//! assume; this proptest is the fuzzer. `ci/fuzz` runs it with many cases
//! in a bounded time; `cargo test` runs a short pass.

use proptest::prelude::*;
use ripples::scene::{self, Source};

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(300)
}

/// Loading must not panic; a loaded scene must also survive the memory
/// estimate and a resolved-scene round trip.
fn load_is_total(text: String) -> Result<(), TestCaseError> {
    match scene::load(&Source::from_text("fuzz.yaml", text), &[]) {
        Ok(l) => {
            let _ = ripples::report::memory(&l, true);
            let again = scene::load(&Source::from_text("resolved.yaml", l.resolved_yaml()), &[]);
            prop_assert!(again.is_ok(), "a resolved scene must reload: {:?}", again.err());
        }
        Err(e) => prop_assert!(!e.message.is_empty()),
    }
    Ok(())
}

/// Tokens that YAML and our schema care about.
fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(":".to_string()),
        Just("\n".to_string()),
        Just("\t".to_string()),
        Just("  ".to_string()),
        Just("- ".to_string()),
        Just("{".to_string()),
        Just("}".to_string()),
        Just("[".to_string()),
        Just("]".to_string()),
        Just(",".to_string()),
        Just("&a ".to_string()),
        Just("*a".to_string()),
        Just("!!binary ".to_string()),
        Just("<<: ".to_string()),
        Just("---\n".to_string()),
        Just("\"".to_string()),
        Just(".inf".to_string()),
        Just(".nan".to_string()),
        Just("-1".to_string()),
        Just("18446744073709551616".to_string()),
        Just("99999999999999999999999".to_string()),
        Just("0".to_string()),
        Just("window".to_string()),
        Just("sites".to_string()),
        Just("kind".to_string()),
        "[a-z_]{1,8}",
        any::<char>().prop_map(String::from),
    ]
}

fn mutate(base: &str, edits: Vec<(usize, usize, String)>) -> String {
    let mut s: Vec<char> = base.chars().collect();
    for (at, del, ins) in edits {
        let at = at % (s.len() + 1);
        let end = (at + del % 8).min(s.len());
        s.splice(at..end, ins.chars());
    }
    s.into_iter().collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn arbitrary_bytes_never_panic_the_loader(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        load_is_total(String::from_utf8_lossy(&bytes).into_owned())?;
    }

    #[test]
    fn mutated_bundled_scenes_never_panic_the_loader(
        which in 0..ripples::bundled::ALL.len(),
        edits in proptest::collection::vec((any::<usize>(), any::<usize>(), token()), 1..6),
    ) {
        load_is_total(mutate(ripples::bundled::ALL[which].text, edits))?;
    }
}

/// Raw bytes through the file reader (UTF-8 check, size check).
#[test]
fn invalid_utf8_files_are_located() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.yaml");
    std::fs::write(&p, b"name: a\nseed: 1\nsteps: \xff\xfe\n").unwrap();
    let e = Source::read(&p).unwrap_err();
    assert_eq!(e.at, Some((3, 8)), "{e}");
    assert!(e.message.contains("UTF-8"));
}
