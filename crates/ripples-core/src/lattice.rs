//! The state of a run: resting and flowing grains per site, and the step.

use xxhash_rust::xxh3::Xxh3;

/// The integer a site's counts are held in: `u64` always fits (the loader
/// bounds the mass far below 2^63); `u32` fits a run whose total mass is at
/// most `u32::MAX`, since every count of a mass-conserving model is at most
/// the mass. Values are the same either way: kernels compute in `u64` and
/// store back, and the digest hashes every count as `u64`.
pub trait Cell:
    Copy + Default + Eq + Ord + std::hash::Hash + std::fmt::Debug + Send + Sync + 'static + Into<u64>
{
    /// Bytes per count.
    const BYTES: u64;
    /// The largest mass a state of these cells may hold.
    const MAX_MASS: u64;
    /// `v`, which the mass bound keeps in range (checked in debug builds).
    fn of(v: u64) -> Self;
    /// `v` if the cells hold it (where the bound is not yet proven).
    fn checked(v: u64) -> Option<Self> {
        (v <= Self::MAX_MASS).then(|| Self::of(v))
    }
    /// `Σ` of a run of counts: at most the mass, so it fits the cells
    /// themselves (summed in them, eight `u32` lanes to a vector).
    fn run_sum(run: &[Self]) -> u64;
    /// `v` modulo the cells' width (a signed change as two's complement).
    fn of_wrapping(v: u64) -> Self;
    fn add_wrapping(self, other: Self) -> Self;
    fn sub_wrapping(self, other: Self) -> Self;
}

macro_rules! wrapping {
    ($t:ty) => {
        #[inline(always)]
        fn of_wrapping(v: u64) -> $t {
            v as $t
        }
        #[inline(always)]
        fn add_wrapping(self, other: $t) -> $t {
            self.wrapping_add(other)
        }
        #[inline(always)]
        fn sub_wrapping(self, other: $t) -> $t {
            self.wrapping_sub(other)
        }
    };
}

impl Cell for u64 {
    const BYTES: u64 = 8;
    const MAX_MASS: u64 = u64::MAX;
    #[inline(always)]
    fn of(v: u64) -> u64 {
        v
    }
    #[inline]
    fn run_sum(run: &[u64]) -> u64 {
        run.iter().sum()
    }
    wrapping!(u64);
}

impl Cell for u32 {
    const BYTES: u64 = 4;
    const MAX_MASS: u64 = u32::MAX as u64;
    #[inline(always)]
    fn of(v: u64) -> u32 {
        debug_assert!(v <= Self::MAX_MASS, "a count of {v} in a u32 cell");
        v as u32
    }
    #[inline]
    fn run_sum(run: &[u32]) -> u64 {
        run.iter().fold(0u32, |a, &v| a.wrapping_add(v)) as u64
    }
    wrapping!(u32);
}

/// Two unsigned integers per site: `h` resting grains (0 is bedrock) and
/// `n` flowing grains. The wind blows toward increasing index. `State` is
/// the form every model, observable and output reads (16 bytes per site);
/// `State<u32>` (8 bytes) is the form the engine steps a BFS run in when
/// its mass allows ([`State::into_narrow`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct State<C: Cell = u64> {
    pub step: u64,
    pub h: Vec<C>,
    pub n: Vec<C>,
}

impl<C: Cell> State<C> {
    pub fn new(h: Vec<C>, n: Vec<C>) -> State<C> {
        assert_eq!(h.len(), n.len(), "height and flowing profiles differ in length");
        State { step: 0, h, n }
    }

    pub fn sites(&self) -> usize {
        self.h.len()
    }

    /// `Σh + Σn`, exact. Conserved by every process of every model. The
    /// loader bounds the initial mass far below `u64::MAX`.
    pub fn mass(&self) -> u64 {
        self.resting() + self.flowing()
    }

    pub fn resting(&self) -> u64 {
        self.h.iter().map(|&v| v.into()).sum()
    }

    pub fn flowing(&self) -> u64 {
        self.n.iter().map(|&v| v.into()).sum()
    }

    /// xxh3-64 of the step, `N`, then every `(h_i, n_i)` as little-endian
    /// u64 in site order. Portable: it depends on the values only, not on
    /// the cells that hold them.
    pub fn digest(&self) -> u64 {
        let mut x = Xxh3::new();
        x.update(&self.step.to_le_bytes());
        x.update(&(self.sites() as u64).to_le_bytes());
        for (&h, &n) in self.h.iter().zip(&self.n) {
            x.update(&Into::<u64>::into(h).to_le_bytes());
            x.update(&Into::<u64>::into(n).to_le_bytes());
        }
        x.digest()
    }
}

impl State {
    /// The same state in `u32` cells when its mass allows, else itself.
    /// Each half is freed as soon as it is copied, so the conversion holds
    /// at most 20 bytes per site.
    pub fn into_narrow(self) -> Result<State<u32>, State> {
        // Summed in u128: a state handed in whole (a checkpoint) need not
        // have passed the loader's bound.
        let mass: u128 = self.h.iter().chain(&self.n).map(|&v| v as u128).sum();
        if mass > <u32 as Cell>::MAX_MASS as u128 {
            return Err(self);
        }
        let narrow = |v: Vec<u64>| -> Vec<u32> { v.into_iter().map(|x| x as u32).collect() };
        let step = self.step;
        let h = narrow(self.h);
        Ok(State { step, h, n: narrow(self.n) })
    }
}

impl State<u32> {
    /// The same state in `u64` cells.
    pub fn widen(&self) -> State {
        State {
            step: self.step,
            h: self.h.iter().map(|&v| v as u64).collect(),
            n: self.n.iter().map(|&v| v as u64).collect(),
        }
    }
}

/// The digest as printed by `ripples run`: 16 lowercase hex digits.
pub fn digest_hex(d: u64) -> String {
    format!("{d:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state narrowed and widened again is the same state, with the same
    /// digest in both cells.
    #[test]
    fn narrowing_keeps_values_and_digest() {
        let s = State { step: 7, h: vec![0, 3, u32::MAX as u64 - 20], n: vec![4, 0, 6] };
        let narrow = s.clone().into_narrow().expect("the mass fits u32 cells");
        assert_eq!(narrow.h, [0, 3, u32::MAX - 20]);
        assert_eq!((narrow.step, narrow.digest(), narrow.mass()), (7, s.digest(), s.mass()));
        assert_eq!(narrow.widen(), s);
    }

    /// A mass of `u32::MAX` fits, one grain more does not, even when every
    /// count alone would fit (a later step could gather them on one site).
    #[test]
    fn a_mass_above_u32_max_stays_in_u64_cells() {
        let at = State::new(vec![u32::MAX as u64 - 1, 0], vec![0, 1]);
        assert!(at.into_narrow().is_ok());
        let above = State::new(vec![u32::MAX as u64 - 1, 1], vec![0, 1]);
        assert_eq!(above.clone().into_narrow(), Err(above));
        let huge = State::new(vec![u64::MAX, u64::MAX], vec![0, 0]);
        assert_eq!(huge.clone().into_narrow(), Err(huge));
    }
}
