//! The readings of the paper the suite can be judged under: the paper says
//! neither in which order its sites are updated nor how a grain's
//! deposition is sampled, so each law can run under every update order and
//! under the per-grain sampler, with the same seeds (common random
//! numbers, as `compare` uses).

use crate::engine::RunSpec;
use crate::update::{Order, Sampler};

/// An update order and a deposition sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variant {
    pub order: Order,
    pub sampler: Sampler,
}

impl Variant {
    /// The reading the suite's thresholds were calibrated on.
    pub const REFERENCE: Variant = Variant { order: Order::Synchronous, sampler: Sampler::Binomial };

    /// The four orders with the binomial sampler, then the synchronous
    /// order with the per-grain sampler.
    pub const ALL: [Variant; 5] = [
        Variant::REFERENCE,
        Variant { order: Order::Ascending, sampler: Sampler::Binomial },
        Variant { order: Order::Descending, sampler: Sampler::Binomial },
        Variant { order: Order::Random, sampler: Sampler::Binomial },
        Variant { order: Order::Synchronous, sampler: Sampler::PerGrain },
    ];

    /// `synchronous`, `ascending`, `descending`, `random`, `per_grain`.
    pub fn name(self) -> &'static str {
        match (self.order, self.sampler) {
            (Order::Synchronous, Sampler::PerGrain) => "per_grain",
            (o, _) => o.name(),
        }
    }

    pub fn from_name(name: &str) -> Option<Variant> {
        Variant::ALL.into_iter().find(|v| v.name() == name)
    }

    /// The names, for error messages.
    pub fn names() -> Vec<&'static str> {
        Variant::ALL.iter().map(|v| v.name()).collect()
    }

    /// What the laws need under this reading that the reference's
    /// settings do not give them (docs/acceptance.md, "Under other
    /// readings"). The checks and their thresholds are the same under
    /// every reading; only how much data a row gathers may differ.
    pub fn settings(self) -> Settings {
        match self.sampler {
            // Per grain, about a third of similar-size collisions end
            // otherwise than in an exchange, so a majority needs more
            // replicas to be told from a coin; and the triangles on bedrock
            // keep fewer crests (32 against 50 in 8 replicas) with a much
            // weaker ordering (Spearman about -0.2 against -0.78), so the
            // size-speed law needs six times the replicas to see it.
            Sampler::PerGrain => Settings {
                collision_replicas: PER_GRAIN_COLLISION_REPLICAS,
                size_speed_replicas: PER_GRAIN_SIZE_SPEED_REPLICAS,
            },
            _ => Settings::REFERENCE,
        }
    }

    /// `spec` under this reading: its order, and its sampler where the
    /// model deposits flowing grains (BFS).
    pub fn apply(self, spec: &mut RunSpec) {
        spec.kernel.order = self.order;
        if spec.kernel.model.bfs_mut().is_some() {
            spec.kernel.sampler = self.sampler;
        }
    }
}

/// See [`Variant::settings`].
const PER_GRAIN_COLLISION_REPLICAS: usize = 60;
const PER_GRAIN_SIZE_SPEED_REPLICAS: usize = 48;

/// How much data some rows gather under a reading: replicas of the quick
/// suite (the full suite gathers four times as many).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Settings {
    /// Replicas of each collision case.
    pub collision_replicas: usize,
    /// Replicas of the size-speed law on bedrock.
    pub size_speed_replicas: usize,
}

impl Settings {
    pub const REFERENCE: Settings = Settings { collision_replicas: 20, size_speed_replicas: 8 };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_the_reference_comes_first() {
        assert_eq!(Variant::names(), ["synchronous", "ascending", "descending", "random", "per_grain"]);
        for v in Variant::ALL {
            assert_eq!(Variant::from_name(v.name()), Some(v));
        }
        assert_eq!(Variant::ALL[0], Variant::REFERENCE);
        assert_eq!(Variant::from_name("grain16"), None);
    }

    #[test]
    fn only_the_per_grain_reading_gathers_more_replicas() {
        for v in Variant::ALL {
            let want = if v.sampler == Sampler::PerGrain { (60, 48) } else { (20, 8) };
            let s = v.settings();
            assert_eq!((s.collision_replicas, s.size_speed_replicas), want, "{}", v.name());
        }
    }

    #[test]
    fn the_sampler_changes_only_models_that_deposit_grains() {
        let mut bfs = crate::verify::bfs(64, 5, 8, 1.0, 1.0, 10);
        let mut no = crate::verify::nishimori_ouchi(64, 5, 10, None);
        let v = Variant::from_name("per_grain").unwrap();
        v.apply(&mut bfs);
        v.apply(&mut no);
        assert_eq!((bfs.kernel.order, bfs.kernel.sampler), (Order::Synchronous, Sampler::PerGrain));
        assert_eq!(no.kernel.sampler, Sampler::Binomial);
        Variant::from_name("random").unwrap().apply(&mut no);
        assert_eq!(no.kernel.order, Order::Random);
    }
}
