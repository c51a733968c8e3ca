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

    /// `spec` under this reading: its order, and its sampler where the
    /// model deposits flowing grains (BFS).
    pub fn apply(self, spec: &mut RunSpec) {
        spec.kernel.order = self.order;
        if spec.kernel.model.bfs_mut().is_some() {
            spec.kernel.sampler = self.sampler;
        }
    }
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
