//! The kit folder an outside implementation reads:
//!
//! ```text
//! KIT/kit.json                  the index: cases, tiers, replicas, the protocol
//! KIT/README.txt                how to run a check
//! KIT/provenance.yaml           the build that wrote the kit
//! KIT/manifest-sha256.txt       the SHA-256 of every file (`sha256sum -c` reads it)
//! KIT/cases/<case>/scene.yaml   the scene (initial profile: initial.csv)
//! KIT/cases/<case>/scene.json   the same scene as JSON
//! KIT/cases/<case>/initial.csv  site,height,flowing
//! KIT/cases/<case>/case.json    tier, what it pins, replicas, record steps
//! KIT/cases/<case>/expected.csv the reference profiles (exact tier)
//! KIT/cases/<case>/reference.csv reference moments (statistical tier)
//! ```
//!
//! Every file but `provenance.yaml` (which build wrote it, when) is a
//! function of the cases, their references and the engine; a check compares
//! the folder it is given with the files this build would write, so an
//! edited, damaged or foreign kit is refused before anything runs.

use super::{Error, KitCase, io, protocol, reference};
use crate::conformance::{Tier, subject};
use crate::scene::schema::InitialKind;
use serde_json::json;
use std::path::{Path, PathBuf};

pub const KIT_FILE: &str = "kit.json";
pub const CASES_DIR: &str = "cases";

/// The folder of `case` in a kit.
pub fn case_dir(kit: &Path, case: &str) -> PathBuf {
    kit.join(CASES_DIR).join(case)
}

/// The kit's files as `(relative path, bytes)`, in a fixed order.
pub fn files(cases: &[KitCase]) -> Result<Vec<(PathBuf, Vec<u8>)>, Error> {
    let mut out = index_files(cases);
    for c in cases {
        out.extend(case_files(c)?);
    }
    Ok(out)
}

/// `kit.json` and `README.txt`.
fn index_files(cases: &[KitCase]) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let index: Vec<serde_json::Value> = cases
        .iter()
        .map(|c| json!({"name": c.name(), "tier": c.case.tier.name(), "model": c.model(), "dir": format!("{CASES_DIR}/{}", c.name())}))
        .collect();
    let kit = json!({
        "kind": "ripples-conformance-kit",
        "format_version": 1,
        "ripples_version": crate::VERSION,
        "alpha": crate::conformance::decision::ALPHA,
        "replicas": {"exact": 1, "first_step": super::FIRST_STEP_REPLICAS, "statistical": super::STATISTICAL_REPLICAS},
        "seed_base": super::SEED_BASE,
        "protocol": {
            "invocation": "CMD {case} {seed} {out}  or  CMD {case} {seeds} {outdir}",
            "output": protocol::HEADER,
            "records": "step 0, every output.profiles_every steps, and the last step",
            "replica_file": "<outdir>/<seed>.csv",
        },
        "cases": index,
    });
    out.push((PathBuf::from(KIT_FILE), pretty(&kit)));
    out.push((PathBuf::from("README.txt"), readme(cases.len()).into_bytes()));
    out
}

/// The files of one case's folder.
fn case_files(c: &KitCase) -> Result<Vec<(PathBuf, Vec<u8>)>, Error> {
    let mut out = Vec::new();
    let dir = PathBuf::from(CASES_DIR).join(c.name());
    let initial_csv = crate::report::final_csv(&c.initial);
    let mut scene = c.loaded.scene.clone();
    scene.ripples_version = Some(crate::VERSION.to_owned());
    scene.initial = crate::scene::schema::Initial {
        kind: InitialKind::File,
        flowing: 0,
        height: None,
        noise: None,
        lo: None,
        hi: None,
        mean: None,
        amplitude: None,
        periods: None,
        base: None,
        bumps: None,
        path: Some("initial.csv".into()),
        xxh3: Some(crate::scene::file_hash(initial_csv.as_bytes())),
    };
    let yaml = serde_yaml::to_string(&scene).map_err(|e| Error::Cases(e.to_string()))?;
    let scene_json = serde_json::to_string_pretty(&scene).map_err(|e| Error::Cases(e.to_string()))? + "\n";
    let replicas = super::replicas(c.case.tier, super::STATISTICAL_REPLICAS);
    let mut meta = json!({
        "name": c.name(),
        "tier": c.case.tier.name(),
        "model": c.model(),
        "pins": c.pins,
        "replicas": replicas,
        "record_steps": c.case.record_steps(),
        "sites": c.case.spec.kernel.sites,
        "mass": c.initial.mass(),
    });
    out.push((dir.join("scene.yaml"), yaml.into_bytes()));
    out.push((dir.join("scene.json"), scene_json.into_bytes()));
    out.push((dir.join("initial.csv"), initial_csv.into_bytes()));
    match c.case.tier {
        Tier::Exact => {
            let expected = subject::run(&c.case, c.case.spec.kernel.seed, None);
            out.push((dir.join("expected.csv"), protocol::render(&expected).into_bytes()));
        }
        Tier::Statistical => {
            meta["quantities"] = json!(c.case.quantities.iter().map(|q| q.name()).collect::<Vec<_>>());
            let mut t = String::from("quantity,step,n,mean,sd,se_mean,se_sd,var,m4\n");
            for p in reference::bundled(c)? {
                let m = &p.moments;
                t += &format!(
                    "{},{},{},{},{},{},{},{},{}\n",
                    p.quantity.name(),
                    p.step,
                    m.n,
                    m.mean,
                    m.sd(),
                    m.se_mean(),
                    m.se_sd(),
                    m.var,
                    m.m4
                );
            }
            out.push((dir.join("reference.csv"), t.into_bytes()));
        }
        Tier::FirstStep => {}
    }
    out.push((dir.join("case.json"), pretty(&meta)));
    Ok(out)
}

fn pretty(v: &serde_json::Value) -> Vec<u8> {
    let mut s = serde_json::to_string_pretty(v).expect("JSON values serialize");
    s.push('\n');
    s.into_bytes()
}

fn readme(cases: usize) -> String {
    format!(
        "ripples {version} conformance kit: {cases} cases (see kit.json and docs/conformance.md).\n\
         \n\
         Your program reads cases/<case>/scene.json (or scene.yaml) and the initial profile it\n\
         names, runs the model with the seed it is given, and writes\n\
         `{header}` rows for every site at step 0, every output.profiles_every steps and the last step.\n\
         \n\
         Check it, one run per replica or one per batch of replicas:\n\
         \x20 ripples conform check KIT --exec 'python3 mine.py {{case}} {{seed}} {{out}}'\n\
         \x20 ripples conform check KIT --exec 'python3 mine.py {{case}} {{seeds}} {{outdir}}'\n\
         or check results already written as RESULTS/<case>/<seed>.csv:\n\
         \x20 ripples conform check KIT RESULTS\n",
        version = crate::VERSION,
        header = protocol::HEADER,
    )
}

/// Write the kit into `target` (complete or not at all).
pub fn write(target: &Path, cases: &[KitCase], force: bool) -> Result<PathBuf, Error> {
    let files = files(cases)?;
    let mut dir = crate::report::OutDir::create(target, force, None)?;
    for (rel, bytes) in &files {
        let path = dir.path().join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(io(parent))?;
        }
        crate::report::write_file(&path, bytes)?;
    }
    crate::report::provenance::write(dir.path(), &crate::report::provenance::Provenance::capture(1))?;
    Ok(dir.commit()?)
}

/// Check that `kit` holds this build's kit for `cases`: every file present
/// and equal to what [`files`] gives.
pub fn verify(kit: &Path, cases: &[KitCase]) -> Result<(), Error> {
    compare(kit, files(cases)?)
}

/// [`verify`] for the index and one case's folder (a sweep task's).
pub fn verify_case(kit: &Path, all: &[KitCase], case: &KitCase) -> Result<(), Error> {
    let mut want = index_files(all);
    want.extend(case_files(case)?);
    compare(kit, want)
}

fn compare(kit: &Path, want: Vec<(PathBuf, Vec<u8>)>) -> Result<(), Error> {
    let index = kit.join(KIT_FILE);
    if !index.is_file() {
        return Err(Error::Folder {
            path: kit.to_path_buf(),
            message: format!("holds no {KIT_FILE}; write a kit with `ripples conform kit --out {}`", kit.display()),
        });
    }
    for (rel, bytes) in want {
        let path = kit.join(&rel);
        let found = std::fs::read(&path).map_err(|e| Error::Folder {
            path: path.clone(),
            message: format!(
                "{e}; the kit is incomplete: write it again with `ripples conform kit --out {} --force`",
                kit.display()
            ),
        })?;
        if found != bytes {
            return Err(Error::Folder {
                path,
                message: format!(
                    "differs from this build's kit (edited, damaged, or written by another version); write it again with \
                     `ripples conform kit --out {} --force`",
                    kit.display()
                ),
            });
        }
    }
    Ok(())
}
