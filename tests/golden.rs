//! Golden outputs: bundled scenes × update orders, pinned in `golden/`.
//!
//! A mismatch means the values of existing scenes changed. That is allowed
//! only with a reason in the commit and a value-breaking CHANGELOG entry.
//! Regenerate with `INSTA_UPDATE=always cargo test --release --test tests golden::`
//! (or `cargo insta review`). With `CI=true` a mismatch fails and nothing
//! is written.

use crate::common;

use ripples::observe::{Quantity, measure};
use serde::Serialize;

#[derive(Serialize)]
struct Golden {
    scene: serde_yaml::Value,
    digest: String,
    step: u64,
    mass: u64,
    flowing: u64,
    max_height: u64,
    min_height: u64,
    first_heights: Vec<u64>,
    /// Float observables, rounded by redaction.
    roughness: f64,
    mean: f64,
}

fn golden(scene: &str, sets: &[&str]) -> Golden {
    let loaded = common::bundled(scene, sets);
    let s = common::run(&loaded.run, 2);
    let v = measure(&s, &[Quantity::Roughness, Quantity::Mean]);
    let mut resolved = loaded.scene.clone();
    resolved.ripples_version = None; // the version is not part of the values
    Golden {
        scene: serde_yaml::to_value(&resolved).unwrap(),
        digest: ripples::lattice::digest_hex(s.digest()),
        step: s.step,
        mass: s.mass(),
        flowing: s.flowing(),
        max_height: *s.h.iter().max().unwrap(),
        min_height: *s.h.iter().min().unwrap(),
        first_heights: s.h.iter().take(64).copied().collect(),
        roughness: v[0].as_f64().unwrap(),
        mean: v[1].as_f64().unwrap(),
    }
}

fn check(name: &str, scene: &str, sets: &[&str]) {
    let g = golden(scene, sets);
    insta::with_settings!({ snapshot_path => "../golden", prepend_module_to_snapshot => false, omit_expression => true }, {
        insta::assert_yaml_snapshot!(name, g, { ".roughness" => insta::rounded_redaction(9), ".mean" => insta::rounded_redaction(9) });
    });
}

macro_rules! goldens {
    ($($test:ident: $scene:literal, [$($set:literal),*];)*) => {
        $(#[test] fn $test() { check(stringify!($test), $scene, &[$($set),*]); })*
    };
}

goldens! {
    evolution_synchronous: "ripple-evolution", ["steps=400", "update.order=synchronous"];
    evolution_ascending: "ripple-evolution", ["steps=400", "update.order=ascending"];
    evolution_descending: "ripple-evolution", ["steps=400", "update.order=descending"];
    evolution_random: "ripple-evolution", ["steps=400", "update.order=random"];
    merge_synchronous: "collision-merge", ["steps=600", "update.order=synchronous"];
    merge_ascending: "collision-merge", ["steps=600", "update.order=ascending"];
    merge_descending: "collision-merge", ["steps=600", "update.order=descending"];
    merge_random: "collision-merge", ["steps=600", "update.order=random"];
    shallow_per_grain_synchronous: "shallow-bed", ["steps=400", "update.deposition=per_grain"];
    shallow_per_grain_random: "shallow-bed", ["steps=400", "update.deposition=per_grain", "update.order=random"];
    deep_multichunk_synchronous: "deep-bed", ["steps=200", "lattice.sites=3000"];
    nishimori_ouchi_synchronous: "nishimori-ouchi", ["steps=2000", "lattice.sites=1500"];
    nishimori_ouchi_ascending: "nishimori-ouchi", ["steps=2000", "update.order=ascending"];
    nishimori_ouchi_random: "nishimori-ouchi", ["steps=1000", "update.order=random", "model.q=1.5"];
    sca_synchronous: "sca", ["steps=2000", "lattice.sites=1500"];
    sca_descending: "sca", ["steps=2000", "update.order=descending"];
    sca_lee_faces_ascending: "sca", ["steps=1000", "update.order=ascending", "avalanche.faces=lee"];
    bfs_avalanche_synchronous: "bfs-avalanche", ["steps=400"];
}
