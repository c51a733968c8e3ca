//! Ripple velocities from two successive observations, for the size–speed
//! law (smaller ripples move faster).
//!
//! **Matching rule.** Ripples move downwind (toward increasing index,
//! periodic). For crest positions `before` (step `t1`) and `after` (step
//! `t2 > t1`), the displacement from a crest `b` to a crest `a` is the
//! downwind cyclic distance `d = (a − b) mod N`. Each `after` crest proposes
//! the `before` crest nearest *upwind or at the same site* (smallest `d`),
//! and each `before` crest proposes the `after` crest nearest downwind or at
//! the same site, both only if `d ≤ max_displacement`. A pair is kept when
//! the proposals are mutual. This is one-to-one by construction and does not
//! depend on the input order; everything else is dropped (births, merges,
//! crests that vanished or were measured upwind of their old position).
//!
//! **Limits.** The rule is exact when every crest moved downwind by at most
//! `max_displacement` and `max_displacement` is smaller than the spacing of
//! any two consecutive crests at `t1`; choose the observation interval so
//! that displacements are well below half the wavelength. The default
//! ([`default_max_displacement`]) is the largest integer strictly below half
//! the smallest crest spacing at `t1`. Crest positions jitter by a site or
//! two on a rough profile (see [`super::ripples::Ripple`]): a crest that did
//! not move but is measured one site upwind is dropped, so use an interval
//! over which ripples move several sites. The velocity is `d / (t2 − t1)`
//! sites per step and the height is the mean of the two observations.

use super::ripples::{Ripple, Segmentation, segment};
use crate::lattice::State;

/// One matched crest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track {
    /// Crest site at `t1`.
    pub crest_before: usize,
    /// Crest site at `t2`.
    pub crest_after: usize,
    /// Downwind displacement `(crest_after − crest_before) mod N`, sites.
    pub displacement: usize,
    /// Mean of the ripple's heights at `t1` and `t2`, grains.
    pub height: f64,
    /// `displacement / (t2 − t1)`, sites per step.
    pub velocity: f64,
}

/// Nearest element of `sorted` (ascending positions, with their indices) at
/// or before `x` cyclically (`downwind == false`), or at or after it.
fn nearest(sorted: &[(usize, usize)], x: usize, downwind: bool) -> Option<(usize, usize)> {
    let last = *sorted.last()?;
    Some(if downwind {
        // Smallest position ≥ x, else wrap to the smallest.
        let j = sorted.partition_point(|&(p, _)| p < x);
        if j == sorted.len() { sorted[0] } else { sorted[j] }
    } else {
        // Largest position ≤ x, else wrap to the largest.
        let k = sorted.partition_point(|&(p, _)| p <= x);
        if k == 0 { last } else { sorted[k - 1] }
    })
}

/// Mutual-nearest matching of crest positions (see the module docs): pairs
/// `(index into before, index into after)`, in increasing `after` index.
/// Positions are sites `< sites`; others, and duplicates after the first,
/// are ignored.
pub fn match_crests(sites: usize, before: &[usize], after: &[usize], max_displacement: usize) -> Vec<(usize, usize)> {
    let n = sites;
    let sorted = |xs: &[usize]| {
        let mut v: Vec<(usize, usize)> =
            xs.iter().copied().enumerate().filter(|&(_, p)| p < n).map(|(i, p)| (p, i)).collect();
        v.sort_unstable();
        v.dedup_by_key(|e| e.0);
        v
    };
    let (sb, sa) = (sorted(before), sorted(after));
    let d = |from: usize, to: usize| (to + n - from) % n;
    let mut pairs = Vec::new();
    for &(pa, ia) in &sa {
        let Some((pb, ib)) = nearest(&sb, pa, false) else { continue };
        if d(pb, pa) > max_displacement {
            continue;
        }
        if let Some((pa2, _)) = nearest(&sa, pb, true)
            && pa2 == pa
        {
            pairs.push((ib, ia));
        }
    }
    pairs.sort_unstable_by_key(|&(_, ia)| ia);
    pairs
}

/// The largest integer strictly below half the smallest cyclic spacing
/// between consecutive `crests` (`(N − 1) / 2` for a single crest, 0 for
/// none).
pub fn default_max_displacement(sites: usize, crests: &[usize]) -> usize {
    let mut c: Vec<usize> = crests.iter().copied().filter(|&p| p < sites).collect();
    c.sort_unstable();
    c.dedup();
    let spacing = match c.len() {
        0 => return 0,
        1 => sites,
        m => (0..m).map(|k| (c[(k + 1) % m] + sites - c[k]) % sites).min().unwrap_or(sites),
    };
    spacing.saturating_sub(1) / 2
}

/// Match the ripples of two observations `dt = t2 − t1 > 0` steps apart on
/// a lattice of `sites` sites; `max_displacement: None` uses
/// [`default_max_displacement`] of the `before` crests. Empty if `dt == 0`.
pub fn track(
    sites: usize,
    before: &[Ripple],
    after: &[Ripple],
    dt: u64,
    max_displacement: Option<usize>,
) -> Vec<Track> {
    if dt == 0 || sites == 0 {
        return Vec::new();
    }
    let cb: Vec<usize> = before.iter().map(|r| r.crest).collect();
    let ca: Vec<usize> = after.iter().map(|r| r.crest).collect();
    let max = max_displacement.unwrap_or_else(|| default_max_displacement(sites, &cb));
    match_crests(sites, &cb, &ca, max)
        .into_iter()
        .map(|(ib, ia)| {
            let (b, a) = (&before[ib], &after[ia]);
            let displacement = (a.crest + sites - b.crest) % sites;
            Track {
                crest_before: b.crest,
                crest_after: a.crest,
                displacement,
                height: (b.height + a.height) / 2.0,
                velocity: displacement as f64 / dt as f64,
            }
        })
        .collect()
}

/// `(height, velocity)` pairs (grains, sites per step) of the ripples of the
/// profiles `before` and `after`, `dt` steps apart, segmented with
/// `params`. Empty if `dt == 0` or the lengths differ.
pub fn size_speed(
    before: &[u64],
    after: &[u64],
    dt: u64,
    params: &Segmentation,
    max_displacement: Option<usize>,
) -> Vec<(f64, f64)> {
    if before.len() != after.len() || dt == 0 {
        return Vec::new();
    }
    let (rb, ra) = (segment(before, params), segment(after, params));
    track(before.len(), &rb, &ra, dt, max_displacement).into_iter().map(|t| (t.height, t.velocity)).collect()
}

/// [`size_speed`] between two states, `dt = after.step − before.step`
/// (empty unless `after.step > before.step`).
pub fn size_speed_states(
    before: &State,
    after: &State,
    params: &Segmentation,
    max_displacement: Option<usize>,
) -> Vec<(f64, f64)> {
    let dt = after.step.saturating_sub(before.step);
    size_speed(&before.h, &after.h, dt, params, max_displacement)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::ripples::tests::{noise, sawtooth};

    /// Shift a periodic profile downwind by `s` sites.
    fn shifted(h: &[u64], s: usize) -> Vec<u64> {
        let n = h.len();
        (0..n).map(|i| h[(i + n - s % n) % n]).collect()
    }

    /// A flat bed of `base` grains with triangular ripples `(crest, stoss,
    /// lee, height)` (stoss and lee divide height).
    fn ripples_on_flat(n: usize, base: u64, specs: &[(usize, usize, usize, u64)]) -> Vec<u64> {
        let mut h = vec![base; n];
        for &(crest, stoss, lee, height) in specs {
            for j in 0..=stoss {
                h[(crest + n - j) % n] = base + height - (height / stoss as u64) * j as u64;
            }
            for j in 1..=lee {
                h[(crest + j) % n] = base + height - (height / lee as u64) * j as u64;
            }
        }
        h
    }

    #[test]
    fn uniform_shift_gives_uniform_velocity() {
        let p = Segmentation::default();
        let mut h1 = sawtooth(4, 30, 10, 1, 20, 17);
        // Different heights per ripple, so the pairs are distinguishable.
        for (i, x) in h1.iter_mut().enumerate() {
            *x += (noise(i, 4, 1) + 1) as u64;
        }
        for shift in [3usize, 0, 13] {
            let h2 = shifted(&h1, shift);
            let dt = 6;
            let before = segment(&h1, &p);
            let t = track(h1.len(), &before, &segment(&h2, &p), dt, None);
            assert_eq!(t.len(), 4, "shift {shift}: {t:?}");
            for tr in &t {
                assert_eq!(tr.displacement, shift);
                assert_eq!(tr.velocity, shift as f64 / 6.0);
                let b = before.iter().find(|r| r.crest == tr.crest_before).unwrap();
                assert_eq!(tr.height, b.height);
            }
            let ss = size_speed(&h1, &h2, dt, &p, Some(19));
            assert_eq!(ss.len(), 4);
            assert!(ss.iter().all(|&(_, v)| v == shift as f64 / 6.0));
            // No time between the observations: no velocity.
            assert!(track(h1.len(), &before, &segment(&h2, &p), 0, None).is_empty());
        }
    }

    #[test]
    fn two_sizes_moving_at_different_speeds() {
        let p = Segmentation::default();
        let n = 256;
        // Small ripple (crest 40, 16 grains) and large one (crest 150, 60
        // grains); the small one moves 7 sites, the large one 2, in 10 steps.
        let h1 = ripples_on_flat(n, 5, &[(40, 16, 8, 16), (150, 60, 20, 60)]);
        let h2 = ripples_on_flat(n, 5, &[(47, 16, 8, 16), (152, 60, 20, 60)]);
        let s1 = State { step: 100, h: h1.clone(), n: vec![0; n] };
        let s2 = State { step: 110, h: h2.clone(), n: vec![0; n] };
        for max in [None, Some(10), Some(60)] {
            let ss = size_speed_states(&s1, &s2, &p, max);
            assert_eq!(ss, vec![(16.0, 0.7), (60.0, 0.2)], "max {max:?}");
        }
        // The fast one overtakes the tolerance: dropped, the other kept.
        assert_eq!(size_speed(&h1, &h2, 10, &p, Some(5)), vec![(60.0, 0.2)]);
        // Across the periodic boundary: shifted by 212 the small crest moves
        // from 252 over index 0 to 3, the large one from 106 to 108.
        let (w1, w2) = (shifted(&h1, 212), shifted(&h2, 212));
        assert_eq!(segment(&w2, &p).iter().map(|r| r.crest).collect::<Vec<_>>(), vec![3, 108]);
        assert_eq!(size_speed(&w1, &w2, 10, &p, None), vec![(16.0, 0.7), (60.0, 0.2)]);
        // Shifted by 200 the order of the output (increasing crest at t2) is
        // large first.
        let (w1, w2) = (shifted(&h1, 200), shifted(&h2, 200));
        assert_eq!(size_speed(&w1, &w2, 10, &p, None), vec![(60.0, 0.2), (16.0, 0.7)]);
        // No time elapsed, or reversed: nothing.
        assert!(size_speed_states(&s2, &s1, &p, None).is_empty());
        assert!(size_speed(&h1, &h2, 0, &p, None).is_empty());
    }

    #[test]
    fn matching_prefers_upwind_and_is_one_to_one() {
        // A crest at 112 is nearer to the old crest at 120 (downwind of it)
        // than to the one at 100: only upwind candidates count.
        assert_eq!(match_crests(200, &[100, 120], &[112, 121], 15), vec![(0, 0), (1, 1)]);
        // Two new crests downwind of one old crest: only the nearer one is
        // its continuation; the other (a birth) is dropped.
        assert_eq!(match_crests(200, &[50], &[53, 58], 10), vec![(0, 0)]);
        // Merge: two old crests, one new: the nearest upwind one wins.
        assert_eq!(match_crests(200, &[40, 50], &[55], 10), vec![(1, 0)]);
        // Wrap-around, unsorted input, index order of the output.
        assert_eq!(match_crests(100, &[10, 97], &[12, 2], 6), vec![(0, 0), (1, 1)]);
        // Beyond the maximum displacement, or upwind of the old crest.
        assert!(match_crests(100, &[10], &[21], 10).is_empty());
        assert!(match_crests(100, &[10], &[9], 10).is_empty());
        // Out-of-range sites are ignored; degenerate sizes do not panic.
        assert!(match_crests(0, &[0], &[0], 3).is_empty());
        assert_eq!(match_crests(1, &[0], &[0, 5], 0), vec![(0, 0)]);
        assert!(match_crests(10, &[], &[3], 9).is_empty());
    }

    #[test]
    fn default_max_displacement_is_below_half_the_spacing() {
        assert_eq!(default_max_displacement(160, &[30, 70, 110, 150]), 19);
        assert_eq!(default_max_displacement(160, &[150, 30, 70, 100]), 14);
        assert_eq!(default_max_displacement(64, &[5]), 31);
        assert_eq!(default_max_displacement(64, &[]), 0);
        assert_eq!(default_max_displacement(0, &[0]), 0);
        assert_eq!(default_max_displacement(1, &[0]), 0);
        // Positions outside the lattice are ignored: one crest on 10 sites
        // leaves (10 − 1)/2 = 4; counting site 10 as a second crest 2 sites
        // from 2 (across the wrap) would leave 0.
        assert_eq!(default_max_displacement(10, &[2, 10]), 4);
    }

    #[test]
    fn degenerate_lattices_do_not_panic() {
        let p = Segmentation::default();
        for (a, b) in [(vec![], vec![]), (vec![3], vec![4]), (vec![0, 9], vec![9, 0]), (vec![1, 2], vec![1])] {
            for max in [None, Some(0), Some(usize::MAX)] {
                let ss = size_speed(&a, &b, 1, &p, max);
                assert!(ss.iter().all(|&(h, v)| h.is_finite() && v.is_finite()));
            }
        }
        // Two sites: the crest moves from 1 to 0 = one site downwind. The
        // default tolerance for one crest on two sites is (2 − 1) / 2 = 0.
        assert_eq!(size_speed(&[0, 9], &[9, 0], 2, &p, Some(1)), vec![(9.0, 0.5)]);
        assert!(size_speed(&[0, 9], &[9, 0], 2, &p, None).is_empty());
        assert!(track(0, &[], &[], 1, None).is_empty());
    }

    #[test]
    fn profiles_of_different_lengths_or_no_time_apart_give_no_pairs() {
        let p = Segmentation::default();
        let h = sawtooth(4, 30, 10, 1, 20, 17);
        let moved = shifted(&h, 3);
        assert_eq!(size_speed(&h, &moved, 3, &p, None).len(), 4);
        // The same ripples on a lattice one site longer: not one lattice.
        let mut longer = moved.clone();
        longer.push(moved[0]);
        assert!(size_speed(&h, &longer, 3, &p, None).is_empty());
        assert!(size_speed(&longer, &h, 3, &p, None).is_empty());
        assert!(size_speed(&h, &moved, 0, &p, None).is_empty());
    }
}
