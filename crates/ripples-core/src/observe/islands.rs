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

    #[test]
    fn island_extents_masses_and_the_join_across_the_wrap() {
        // 14 sites: sand on 1..=3, on 8, flowing grains only on 10, sand on
        // 11; empty runs of 4 (4..=7), 1 (9) and 3 across the wrap (12, 13, 0).
        let mut h = vec![0u64; 14];
        let mut n = vec![0u64; 14];
        (h[1], h[2], h[3], h[8], h[11]) = (3, 4, 1, 5, 6);
        n[10] = 2;
        let s = State::new(h, n);
        let island = |start, len, mass| Island { start, len, mass };
        // Gaps under 3 are joined: 8..=11 is one island (mass 5 + 2 + 6), the
        // gap of 3 across the wrap is not.
        assert_eq!(islands(&s, 3, 0.0), [island(1, 3, 8), island(8, 4, 13)]);
        // Gaps under 4 are joined, the one across the wrap too: the island
        // starts at 8 and runs over 8..=13, 0..=3 (4 + 3 + 3 sites).
        assert_eq!(islands(&s, 4, 0.0), [island(8, 10, 21)]);
        // Gaps under 5: everything joins into one run before the wrap.
        assert_eq!(islands(&s, 5, 0.0), [island(1, 11, 21)]);
        // Joining no gap, three islands (the flowing grains on 10 are sand).
        assert_eq!(islands(&s, 1, 0.0), [island(1, 3, 8), island(8, 1, 5), island(10, 2, 8)]);
    }

    #[test]
    fn one_island_with_a_short_gap_and_an_empty_lattice() {
        // One run and a gap of 1 < min_gap across the wrap: still one island.
        let s = State::new(vec![1, 1, 1, 0], vec![0; 4]);
        assert_eq!(islands(&s, 2, 0.0), [Island { start: 0, len: 3, mass: 3 }]);
        assert!(islands(&State::new(vec![], vec![]), 2, 0.0).is_empty());
    }

    #[test]
    fn island_centres_wrap_around_the_lattice() {
        let centre = |start, len| Island { start, len, mass: 1 }.centre(14);
        assert_eq!(centre(1, 3), 2.0);
        assert_eq!(centre(8, 4), 9.5);
        // 8 + (10 − 1)/2 = 12.5 and 12 + 2 = 14 ≡ 0.
        assert_eq!(centre(8, 10), 12.5);
        assert_eq!(centre(12, 5), 0.0);
    }
}
