//! The exact tier: profiles that must equal the reference's bit for bit.

use crate::lattice::State;

/// One differing site: `(site, expected (h, n), found (h, n))`.
pub type Difference = (usize, (u64, u64), (u64, u64));

/// Where a profile first differs from the expected one.
#[derive(Clone, Debug, PartialEq)]
pub struct Mismatch {
    /// The first recorded step at which the profiles differ.
    pub step: u64,
    /// How many sites differ there.
    pub sites: usize,
    /// The first few differing sites.
    pub first: Vec<Difference>,
}

/// Sites listed in a [`Mismatch`].
pub const LISTED: usize = 8;

impl Mismatch {
    /// `step 30: 3 sites differ: site 17 expected h=51 n=0, found h=50 n=1; …`
    pub fn text(&self) -> String {
        let shown: Vec<String> = self
            .first
            .iter()
            .map(|(i, (eh, en), (gh, gn))| format!("site {i} expected h={eh} n={en}, found h={gh} n={gn}"))
            .collect();
        let more = if self.sites > self.first.len() { "; …" } else { "" };
        let word = if self.sites == 1 { "site differs" } else { "sites differ" };
        format!("step {}: {} {word}: {}{more}", self.step, self.sites, shown.join("; "))
    }
}

/// The first recorded step where `found` differs from `expected` (both in
/// record order, with the same steps and sites: the protocol reader has
/// checked that), or `None` when every profile is equal.
pub fn first_difference(expected: &[State], found: &[State]) -> Option<Mismatch> {
    for (e, f) in expected.iter().zip(found) {
        if e.h == f.h && e.n == f.n {
            continue;
        }
        let differ: Vec<usize> = (0..e.sites()).filter(|&i| e.h[i] != f.h[i] || e.n[i] != f.n[i]).collect();
        let first = differ.iter().take(LISTED).map(|&i| (i, (e.h[i], e.n[i]), (f.h[i], f.n[i]))).collect();
        return Some(Mismatch { step: e.step, sites: differ.len(), first });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(step: u64, h: &[u64], n: &[u64]) -> State {
        let mut s = State::new(h.to_vec(), n.to_vec());
        s.step = step;
        s
    }

    #[test]
    fn the_first_differing_step_and_its_sites_are_named() {
        let e = [at(0, &[1, 2, 3], &[0, 0, 0]), at(5, &[1, 2, 3], &[0, 0, 1]), at(10, &[0, 0, 0], &[0, 0, 0])];
        let f = [at(0, &[1, 2, 3], &[0, 0, 0]), at(5, &[1, 3, 3], &[1, 0, 1]), at(10, &[9, 9, 9], &[0, 0, 0])];
        let m = first_difference(&e, &f).unwrap();
        assert_eq!(m.step, 5);
        assert_eq!(m.sites, 2);
        assert_eq!(m.first, [(0, (1, 0), (1, 1)), (1, (2, 0), (3, 0))]);
        assert_eq!(
            m.text(),
            "step 5: 2 sites differ: site 0 expected h=1 n=0, found h=1 n=1; site 1 expected h=2 n=0, found h=3 n=0"
        );
        assert_eq!(first_difference(&e, &e), None);
    }

    #[test]
    fn only_the_first_sites_are_listed() {
        let e = [at(0, &[0; 20], &[0; 20])];
        let f = [at(0, &[1; 20], &[0; 20])];
        let m = first_difference(&e, &f).unwrap();
        assert_eq!((m.sites, m.first.len()), (20, LISTED));
        assert!(m.text().ends_with("; …"), "{}", m.text());
    }
}
