//! The kit's cases: `scenes/conformance/cases.yaml` (base scenes and
//! `--set` overrides), loaded through the scene layer into core cases with
//! their initial profiles made explicit.

use super::Error;
use crate::conformance::{Case, Tier};
use crate::init::Profile;
use crate::lattice::State;
use crate::scene::{self, Loaded, Source};
use serde::Deserialize;
use std::collections::BTreeMap;

/// The cases file, compiled into the binary.
pub const CASES_FILE: &str = "scenes/conformance/cases.yaml";
const CASES_TEXT: &str = include_str!("../../scenes/conformance/cases.yaml");

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CasesFile {
    bases: BTreeMap<String, serde_yaml::Value>,
    cases: Vec<CaseDef>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseDef {
    name: String,
    tier: String,
    base: String,
    #[serde(default)]
    set: Vec<String>,
    pins: String,
}

/// A case of the kit: its core form, the scene it was loaded from (with
/// the generated initial profile still in its original form) and what it
/// pins.
#[derive(Clone, Debug)]
pub struct KitCase {
    pub case: Case,
    pub loaded: Loaded,
    pub initial: State,
    pub pins: String,
    pub base: String,
}

impl KitCase {
    pub fn name(&self) -> &str {
        &self.case.name
    }

    pub fn model(&self) -> &'static str {
        self.case.spec.kernel.model.kind()
    }
}

/// Every case, in the file's order. The bundled file is part of this
/// build; an error here is a defect of the build, reported as such.
pub fn all() -> Result<Vec<KitCase>, Error> {
    let file: CasesFile = serde_yaml::from_str(CASES_TEXT).map_err(|e| Error::Cases(e.to_string()))?;
    let mut out: Vec<KitCase> = Vec::with_capacity(file.cases.len());
    for def in &file.cases {
        if out.iter().any(|c| c.name() == def.name) {
            return Err(Error::Cases(format!("case {} twice", def.name)));
        }
        let base =
            file.bases.get(&def.base).ok_or_else(|| Error::Cases(format!("{}: no base {}", def.name, def.base)))?;
        let tier =
            Tier::from_name(&def.tier).ok_or_else(|| Error::Cases(format!("{}: tier {}", def.name, def.tier)))?;
        let text = serde_yaml::to_string(base).map_err(|e| Error::Cases(e.to_string()))?;
        let src = Source::from_text(format!("{CASES_FILE} (case {})", def.name), text);
        let mut sets = def.set.clone();
        sets.push(format!("name={}", def.name));
        let loaded = scene::load(&src, &sets).map_err(|e| Error::Cases(e.to_string()))?;
        let run = &loaded.run;
        let initial = crate::init::build(&run.profile, run.flowing, run.kernel.sites, run.kernel.seed);
        let mut spec = run.clone();
        spec.profile = Profile::State { heights: initial.h.clone(), flowing: initial.n.clone() };
        spec.flowing = 0;
        let every =
            loaded.output.profiles_every.ok_or_else(|| Error::Cases(format!("{}: no profiles_every", def.name)))?;
        let case = Case { name: def.name.clone(), tier, spec, every, quantities: loaded.output.quantities.clone() };
        out.push(KitCase { case, loaded, initial, pins: def.pins.clone(), base: def.base.clone() });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_loads_and_has_a_unique_name() {
        let cases = all().unwrap();
        assert!(cases.len() > 20);
        for t in Tier::ALL {
            assert!(cases.iter().any(|c| c.case.tier == t), "no {} case", t.name());
        }
    }
}
