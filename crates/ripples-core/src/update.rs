//! How a step is applied: the visit order, the deposition sampler and which
//! processes run. These are core types; the scene layer converts into them.

/// The order in which sites are updated within one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Order {
    /// The paper's rule: every site deposits from the start-of-step heights,
    /// then every site erodes from the post-deposition heights.
    Synchronous,
    /// Sites `0, 1, …, N−1` (with the wind), each depositing then eroding
    /// against the current heights.
    Ascending,
    /// Sites `N−1, …, 0` (against the wind).
    Descending,
    /// A fresh seeded, uniformly random order of the sites every step. BFS
    /// shuffles only the sites with resting or flowing grains (listed in
    /// site order): a visit to any other site does nothing, so the
    /// distribution of runs is the same.
    Random,
}

impl Order {
    pub const ALL: [Order; 4] = [Order::Synchronous, Order::Ascending, Order::Descending, Order::Random];

    pub fn name(self) -> &'static str {
        match self {
            Order::Synchronous => "synchronous",
            Order::Ascending => "ascending",
            Order::Descending => "descending",
            Order::Random => "random",
        }
    }
}

/// How the flowing grains of one site deposit within one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Sampler {
    /// `d ~ Binomial(n, P_dep)` with the probability frozen for the site's step.
    Binomial,
    /// Grain by grain, the probability recomputed after every deposit (the
    /// site's own height, and its window sum if it lies in its own window,
    /// include the grains deposited so far).
    PerGrain,
    /// An approximation of `Binomial` (scene `update.precision: grain16`):
    /// a site with `1 ≤ n ≤ 4` flowing grains tries each grain against a
    /// 16-bit slice of its one draw, so `P_dep` is rounded up to a multiple
    /// of 2^-16 and no `exp` is evaluated; larger `n` are sampled exactly.
    Grain16,
}

/// The processes a scene switches on. A process that is off is not a branch
/// in the kernel: the stepper is specialised at construction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Effects {
    pub deposition: bool,
    pub erosion: bool,
    pub transport: bool,
}

impl Effects {
    pub const ALL: Effects = Effects { deposition: true, erosion: true, transport: true };
}
