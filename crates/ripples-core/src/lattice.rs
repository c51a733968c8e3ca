//! The state of a run: resting and flowing grains per site, and the step.

use xxhash_rust::xxh3::Xxh3;

/// Two unsigned integers per site (16 bytes): `h` resting grains (0 is
/// bedrock) and `n` flowing grains. The wind blows toward increasing index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct State {
    pub step: u64,
    pub h: Vec<u64>,
    pub n: Vec<u64>,
}

impl State {
    pub fn new(h: Vec<u64>, n: Vec<u64>) -> State {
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
        self.h.iter().sum()
    }

    pub fn flowing(&self) -> u64 {
        self.n.iter().sum()
    }

    /// xxh3-64 of the step, `N`, then every `(h_i, n_i)` as little-endian
    /// u64 in site order. Portable: it depends on the values only.
    pub fn digest(&self) -> u64 {
        let mut x = Xxh3::new();
        x.update(&self.step.to_le_bytes());
        x.update(&(self.sites() as u64).to_le_bytes());
        for (h, n) in self.h.iter().zip(&self.n) {
            x.update(&h.to_le_bytes());
            x.update(&n.to_le_bytes());
        }
        x.digest()
    }
}

/// The digest as printed by `ripples run`: 16 lowercase hex digits.
pub fn digest_hex(d: u64) -> String {
    format!("{d:016x}")
}
