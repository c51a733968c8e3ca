//! The scene layer: bundled scenes, defaults, overrides, initial profiles.

use crate::common;

use ripples::init::Profile;
use ripples::scene::{self, Source};

#[test]
fn every_scene_file_is_bundled_and_loads() {
    let mut files: Vec<String> = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut bundled: Vec<String> = ripples::bundled::ALL.iter().map(|b| b.name.to_string()).collect();
    bundled.sort();
    assert_eq!(files, bundled, "scenes/ and the bundled list differ");
    for b in ripples::bundled::ALL {
        let l = common::bundled(b.name, &[]);
        assert_eq!(l.scene.name.0, b.name, "a bundled scene's name is its file name");
        assert!(!b.description().is_empty(), "{} has no description", b.name);
    }
    assert!(ripples::bundled::find(ripples::bundled::DEFAULT).is_some());
}

#[test]
fn a_resolved_scene_reloads_to_the_same_run() {
    for b in ripples::bundled::ALL {
        let l = common::bundled(b.name, &["seed=9", "update.order=random"]);
        let again = scene::load(&Source::from_text("resolved.yaml", l.resolved_yaml()), &[]).unwrap();
        assert_eq!(again.run, l.run, "{}", b.name);
        assert_eq!(again.output, l.output, "{}", b.name);
    }
}

/// Every bundled scene, under every update order, gives the same final
/// state with 1 and 2 threads (runs cut to 300 steps to stay quick; the full
/// scenes run in the golden and acceptance tests).
#[test]
fn every_bundled_scene_is_thread_independent_under_every_order() {
    for b in ripples::bundled::ALL {
        for order in ["synchronous", "ascending", "descending", "random"] {
            let l = common::bundled(b.name, &["steps=300", &format!("update.order={order}")]);
            let one = common::run(&l.run, 1);
            let two = common::run(&l.run, 2);
            assert_eq!(one.digest(), two.digest(), "{} {order}", b.name);
            assert_eq!(
                one.mass(),
                common::run(&common::bundled(b.name, &["steps=0"]).run, 1).mass(),
                "{} mass",
                b.name
            );
        }
    }
}

#[test]
fn defaults_are_the_documented_conventions() {
    let l = common::from_text(
        "name: d\nseed: 1\nsteps: 5\nlattice: { sites: 8 }\n\
         model: { window: 3, shift: 1, beta_erosion: 1, beta_deposition: 2 }\ninitial: { kind: flat, height: 4 }\n",
    );
    let k = l.run.kernel;
    assert_eq!(k.order, ripples::update::Order::Synchronous);
    assert_eq!(k.sampler, ripples::update::Sampler::Binomial);
    assert_eq!(k.effects, ripples::update::Effects::ALL);
    assert_eq!(k.hop, 1);
    assert_eq!(l.run.profile, Profile::Flat { height: 4, noise: 2 });
    assert_eq!(l.run.flowing, 0);
    assert_eq!(l.output.observe_every, 100);
    assert_eq!(l.output.spacetime_every, None);
}

/// In YAML a blank value and `~` are the same null; a section given either
/// way is the section left out (`update: ~` used to be refused while a
/// blank `update:` was accepted).
#[test]
fn a_null_section_is_the_section_left_out() {
    let base = "name: d\nseed: 1\nsteps: 5\nlattice: { sites: 8 }\n\
                model: { window: 3, shift: 1, beta_erosion: 1, beta_deposition: 2 }\ninitial: { kind: flat, height: 4 }\n";
    let absent = common::from_text(base);
    for section in ["update", "observe", "output"] {
        for null in ["", " ~", " null"] {
            let l = common::from_text(&format!("{base}{section}:{null}\n"));
            assert_eq!((&l.run, &l.output), (&absent.run, &absent.output), "{section}:{null}");
        }
    }
    // A null field inside a section is still refused: it has no default to
    // stand for.
    let err = scene::load(&Source::from_text("s.yaml", format!("{base}observe: {{ every: ~ }}\n")), &[]).unwrap_err();
    assert!(err.to_string().contains("observe.every"), "{err}");
}

#[test]
fn set_overrides_change_the_run_and_are_recorded() {
    let l = common::bundled("ripple-evolution", &["model.shift=4", "seed=7", "effects=[deposition, transport]"]);
    let ripples::model::ModelParams::Bfs(p) = l.run.kernel.model else { panic!("a BFS scene") };
    assert_eq!((p.shift, l.run.kernel.seed), (4, 7));
    assert!(!l.run.kernel.effects.erosion);
    assert!(l.resolved_yaml().contains("shift: 4"));
}

#[test]
fn set_errors_name_the_override_and_the_field() {
    let b = ripples::bundled::find("ripple-evolution").unwrap();
    for (set, needle) in [
        ("model.shfit=4", "shfit"),
        ("seed=abc", "seed"),
        ("model.window=0", "model.window"),
        ("lattice.sites.x=3", "lattice.sites"),
        ("steps", "key.path=value"),
    ] {
        let e = scene::load(&b.source(), &[set.to_string()]).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with(&format!("--set {set}")), "{msg}");
        assert!(msg.contains(needle), "{set}: {msg}");
    }
}

#[test]
fn flat_noise_is_clamped_at_bedrock_and_uniform_stays_in_range() {
    let s = ripples::init::build(&Profile::Flat { height: 1, noise: 3 }, 0, 5000, 3);
    assert!(s.h.iter().all(|&h| h <= 4));
    assert!(s.h.iter().filter(|&&h| h == 0).count() > 5000 * 2 / 7 - 200, "heights -2..0 clamp to 0");
    let u = ripples::init::build(&Profile::Uniform { lo: 5, hi: 9 }, 2, 5000, 3);
    assert!(u.h.iter().all(|h| (5..=9).contains(h)) && u.n.iter().all(|&n| n == 2));
    assert_eq!(u.h.iter().collect::<std::collections::BTreeSet<_>>().len(), 5);
}

#[test]
fn bumps_are_placed_with_periodic_distance() {
    let p = Profile::Bumps {
        base: 2,
        bumps: vec![ripples::init::Bump {
            shape: ripples::init::BumpShape::Triangle,
            position: 1.0,
            height: 10,
            width: 8.0,
        }],
    };
    let s = ripples::init::build(&p, 0, 20, 0);
    assert_eq!(s.h[1], 12);
    assert_eq!(s.h[0], s.h[2]);
    assert_eq!(s.h[19], s.h[3], "the bump wraps around the periodic boundary");
    assert_eq!(s.h[10], 2);
}

#[test]
fn file_profiles_are_read_relative_to_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bed.csv"), "site,height\n0,3\n1,4\n2,5\n").unwrap();
    let scene = "name: f\nseed: 1\nsteps: 1\nlattice: { sites: 3 }\n\
                 model: { window: 1, shift: 0, beta_erosion: 1, beta_deposition: 1 }\ninitial: { kind: file, path: bed.csv }\n";
    std::fs::write(dir.path().join("s.yaml"), scene).unwrap();
    let l = scene::load(&Source::read(&dir.path().join("s.yaml")).unwrap(), &[]).unwrap();
    assert_eq!(l.run.profile, Profile::Heights(vec![3, 4, 5]));
    // The resolved scene names the profile absolutely: it reloads from anywhere.
    let again = scene::load(&Source::from_text("elsewhere.yaml", l.resolved_yaml()), &[]).unwrap();
    assert_eq!(again.run, l.run);
    std::fs::write(dir.path().join("bed.csv"), "height\n3\n4\n").unwrap();
    let e = scene::load(&Source::read(&dir.path().join("s.yaml")).unwrap(), &[]).unwrap_err();
    assert!(e.to_string().contains("has 2 heights but lattice.sites is 3"), "{e}");
}

/// A scene that starts from the profile file `path` (absolute) on `sites` sites.
fn scene_from_file(path: &std::path::Path, sites: usize) -> scene::Loaded {
    let text = format!(
        "name: f\nseed: 1\nsteps: 10\nlattice: {{ sites: {sites} }}\n\
         model: {{ window: 4, shift: 1, beta_erosion: 1, beta_deposition: 1 }}\n\
         initial: {{ kind: file, path: {:?} }}\n",
        path.display().to_string()
    );
    scene::load(&Source::from_text("from-file.yaml", text), &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// Profile files as other tools write them (committed fixtures made with R's
/// `write.csv`, which quotes its header and adds row names, and pandas'
/// `to_csv` of a float column, with its index, and with CRLF and a
/// byte-order mark) load to the same heights.
#[test]
fn profiles_written_by_r_and_pandas_load() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/profiles");
    for file in ["r_write_csv.csv", "pandas_to_csv.csv", "pandas_to_csv_crlf.csv"] {
        let l = scene_from_file(&dir.join(file), 8);
        assert_eq!(l.run.profile, Profile::Heights(vec![3, 5, 8, 5, 3, 2, 2, 3]), "{file}");
    }
}

/// `initial: { kind: file, path: RUN/final.csv }` starts where that run
/// ended: heights and flowing grains at step 0 are that final state's.
#[test]
fn a_run_started_from_a_final_csv_has_exactly_that_state_at_step_0() {
    let first = common::bundled("shallow-bed", &["steps=300"]);
    let end = common::run(&first.run, 1);
    assert!(end.n.iter().any(|&n| n > 0), "the final state has flowing grains to carry over");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("final.csv");
    ripples::report::write_final(&path, &end).unwrap();
    let next = scene_from_file(&path, end.h.len());
    let start = ripples::init::build(&next.run.profile, next.run.flowing, end.h.len(), 1);
    assert_eq!(start.h, end.h);
    assert_eq!(start.n, end.n);
}

/// A flowing column and `initial.flowing` would both set the flowing layer.
#[test]
fn a_flowing_column_and_initial_flowing_together_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bed.csv"), "site,height,flowing\n0,3,1\n1,4,0\n").unwrap();
    let scene = "name: f\nseed: 1\nsteps: 1\nlattice: { sites: 2 }\n\
                 model: { window: 1, shift: 0, beta_erosion: 1, beta_deposition: 1 }\n\
                 initial: { kind: file, path: bed.csv, flowing: 2 }\n";
    std::fs::write(dir.path().join("s.yaml"), scene).unwrap();
    let e = scene::load(&Source::read(&dir.path().join("s.yaml")).unwrap(), &[]).unwrap_err();
    assert!(e.to_string().contains("initial.flowing") && e.to_string().contains("`flowing` column"), "{e}");
}
