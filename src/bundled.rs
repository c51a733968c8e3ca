//! The scenes shipped in `scenes/`, compiled into the binary so that
//! `ripples run NAME` works from any folder.

/// A bundled scene: its name (the file stem) and its text.
#[derive(Clone, Copy, Debug)]
pub struct Bundled {
    pub name: &'static str,
    pub text: &'static str,
}

/// What `ripples` runs with no arguments.
pub const DEFAULT: &str = "ripple-evolution";

macro_rules! scenes {
    ($($name:literal),* $(,)?) => {
        pub const ALL: &[Bundled] = &[$(Bundled { name: $name, text: include_str!(concat!("../scenes/", $name, ".yaml")) }),*];
    };
}

scenes![
    "ripple-evolution",
    "shallow-bed",
    "deep-bed",
    "symmetric-window",
    "collision-exchange",
    "collision-merge",
    "sigma-evolution",
    "deposition-length",
    "hmax-growth",
    "nishimori-ouchi",
    "sca",
    "bfs-avalanche",
];

pub fn find(name: &str) -> Option<Bundled> {
    ALL.iter().copied().find(|b| b.name == name)
}

/// The bundled scene whose name is closest to `name` (a typo of it), if any
/// is close: `; did you mean `NAME`?`, or nothing.
pub fn did_you_mean(name: &str) -> String {
    ALL.iter()
        .map(|b| (strsim::damerau_levenshtein(name, b.name), b.name))
        .filter(|(d, n)| *d <= 2.max(n.len() / 4))
        .min_by_key(|(d, _)| *d)
        .map_or(String::new(), |(_, n)| format!("; did you mean `{n}`?"))
}

/// The prefix that names a bundled scene even where a file of that name
/// exists (sweep commands use it, so a runner's working folder cannot
/// change which scene runs).
pub const PREFIX: &str = "bundled:";

impl Bundled {
    pub fn source(&self) -> crate::scene::Source {
        crate::scene::Source::from_text(format!("scenes/{}.yaml", self.name), self.text)
    }

    /// The scene's `description` line.
    pub fn description(&self) -> String {
        serde_yaml::from_str::<crate::scene::schema::Scene>(self.text).map(|s| s.description).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use crate::model::Kind;

    /// `compare --models` runs a scene under another kind with the
    /// parameters that kind's module states; they must be its bundled
    /// scene's, which the documentation and the figures name.
    #[test]
    fn each_kinds_comparison_parameters_are_its_bundled_scenes() {
        for kind in Kind::ALL {
            let facts = kind.facts();
            let b = super::find(facts.scene).expect("the kind's scene is bundled");
            let k = crate::scene::load(&b.source(), &[]).expect("bundled scenes load").run.kernel;
            let c = facts.comparison;
            assert_eq!(k.model.model_kind(), kind, "{}", facts.scene);
            assert_eq!(
                (k.model, k.effects, k.sampler, k.hop, k.avalanche),
                (c.model, c.effects, c.sampler, c.hop, c.avalanche),
                "{}",
                facts.scene
            );
        }
    }
}
