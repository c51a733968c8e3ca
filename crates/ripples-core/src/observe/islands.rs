//! Sand islands on bedrock: maximal runs of sites holding sand (resting or
//! flowing), for classifying ripple collisions on a bed with no sand between
//! the ripples.

use crate::lattice::State;

/// A cyclic run of sites with `h + n > 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Island {
    /// First site (upwind end).
    pub start: usize,
    pub len: usize,
    /// Resting plus flowing grains.
    pub mass: u64,
}

impl Island {
    /// Centre of the run, in sites (may exceed N for a wrapping run).
    pub fn centre(&self, sites: usize) -> f64 {
        (self.start as f64 + (self.len as f64 - 1.0) / 2.0) % sites as f64
    }
}

/// Islands of `s`, with runs closer than `min_gap` empty sites joined and
/// islands below `min_share` of the total mass dropped, in site order of
/// their start.
pub fn islands(s: &State, min_gap: usize, min_share: f64) -> Vec<Island> {
    let n = s.sites();
    let occupied = |i: usize| s.h[i] + s.n[i] > 0;
    let Some(empty) = (0..n).find(|&i| !occupied(i)) else {
        return if n > 0 { vec![Island { start: 0, len: n, mass: s.mass() }] } else { Vec::new() };
    };
    // Walk once from an empty site, so no run is cut by the wrap.
    let mut runs: Vec<Island> = Vec::new();
    let mut gap = 0usize;
    for k in 1..=n {
        let i = (empty + k) % n;
        if occupied(i) {
            let m = s.h[i] + s.n[i];
            match runs.last_mut() {
                Some(r) if gap < min_gap => {
                    r.len += gap + 1;
                    r.mass += m;
                }
                _ => runs.push(Island { start: i, len: 1, mass: m }),
            }
            gap = 0;
        } else if !runs.is_empty() {
            gap += 1;
        }
    }
    // The last and first runs may be closer than min_gap across the start.
    if runs.len() > 1 {
        let last = runs[runs.len() - 1];
        let end = (last.start + last.len) % n;
        let across = (runs[0].start + n - end) % n;
        if across < min_gap {
            let first = runs.remove(0);
            let l = runs.last_mut().expect("two runs");
            l.len += across + first.len;
            l.mass += first.mass;
        }
    }
    let total = s.mass().max(1) as f64;
    runs.retain(|r| r.mass as f64 >= min_share * total);
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_gaps_and_the_wrap_are_handled() {
        let h = vec![0, 3, 4, 0, 0, 0, 5, 0, 6, 0, 0, 2];
        let s = State::new(h, vec![0; 12]);
        let is = islands(&s, 2, 0.0);
        // {1,2}; {6,7,8} joined over a 1-site gap; {11} and {1,2} are 1 apart
        // across the wrap only through site 0: gap 1 < 2 joins them.
        assert_eq!(is.len(), 2, "{is:?}");
        assert_eq!(is.iter().map(|i| i.mass).sum::<u64>(), 20);
        assert_eq!(islands(&s, 1, 0.0).len(), 4);
        assert_eq!(islands(&s, 2, 0.5).len(), 1, "the small island is dropped");
        assert!(islands(&State::new(vec![0; 5], vec![0; 5]), 2, 0.0).is_empty());
        assert_eq!(islands(&State::new(vec![1; 5], vec![0; 5]), 2, 0.0).len(), 1);
    }
}
