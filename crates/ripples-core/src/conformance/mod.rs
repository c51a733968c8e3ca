//! The conformance kit's judgement: another implementation's profiles held
//! against this reference. Three tiers, each exact in its own sense:
//!
//! - **exact**: cases whose dynamics use no randomness (every move certain
//!   or impossible), so any correct implementation produces the reference's
//!   profiles bit for bit ([`exact`]);
//! - **first step**: one step of one process from a given profile, whose
//!   outcome distribution per site is known in closed form — a
//!   goodness-of-fit test over classes of sites ([`first_step`]);
//! - **statistical**: observables over time against reference moments from
//!   large ensembles of this engine ([`moments`]).
//!
//! One kit-level decision over every p-value of the last two tiers controls
//! the family-wise false-alarm rate ([`decision`]). The implementation under
//! test may be this engine itself, with planted defects, for calibration
//! ([`subject`]). No I/O: the kit folder, outside programs and their files
//! are the boundary's.

pub mod decision;
pub mod exact;
pub mod first_step;
pub mod judge;
pub mod moments;
pub mod subject;

use crate::engine::RunSpec;
use crate::observe::Quantity;

/// How a case is judged.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Tier {
    Exact,
    FirstStep,
    Statistical,
}

impl Tier {
    pub const ALL: [Tier; 3] = [Tier::Exact, Tier::FirstStep, Tier::Statistical];

    pub fn name(self) -> &'static str {
        match self {
            Tier::Exact => "exact",
            Tier::FirstStep => "first-step",
            Tier::Statistical => "statistical",
        }
    }

    pub fn from_name(s: &str) -> Option<Tier> {
        Tier::ALL.into_iter().find(|t| t.name() == s)
    }
}

/// A conformance case in core form: a run from a fixed initial profile
/// (`spec.profile` is explicit heights and flowing grains, the same for
/// every replica), recorded at [`record_steps`].
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    pub name: String,
    pub tier: Tier,
    pub spec: RunSpec,
    /// Profiles are recorded at step 0, every `every` steps and the last.
    pub every: u64,
    /// What the statistical tier compares (computed from the profiles).
    pub quantities: Vec<Quantity>,
}

impl Case {
    pub fn record_steps(&self) -> Vec<u64> {
        record_steps(self.spec.steps, self.every)
    }
}

/// The steps at which a run of `steps` steps records every `every` steps:
/// 0, `every`, 2·`every`, …, and `steps` (once), as `profiles.csv` does.
pub fn record_steps(steps: u64, every: u64) -> Vec<u64> {
    let every = every.max(1);
    let mut out: Vec<u64> = (0..=steps / every).map(|k| k * every).collect();
    if out.last() != Some(&steps) {
        out.push(steps);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn record_steps_include_zero_the_multiples_and_the_last_step_once() {
        assert_eq!(record_steps(10, 4), [0, 4, 8, 10]);
        assert_eq!(record_steps(8, 4), [0, 4, 8]);
        assert_eq!(record_steps(0, 4), [0]);
        assert_eq!(record_steps(3, 1), [0, 1, 2, 3]);
    }

    #[test]
    fn tier_names_read_back() {
        for t in Tier::ALL {
            assert_eq!(Tier::from_name(t.name()), Some(t));
        }
        assert_eq!(Tier::from_name("Exact"), None);
    }
}
