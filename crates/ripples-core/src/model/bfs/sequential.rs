//! Sequential steps: sites visited one at a time, each depositing then
//! eroding against the current heights; transport after the sweep.
//!
//! Every site uses the same two draws as in the synchronous variant (its
//! chunk's deposition and erosion lanes, at its position), so variants can
//! be compared with common random numbers. The sweep is inherently serial:
//! the thread count cannot change it.

use super::{Deposit, Kernel, Slider};
use crate::fenwick::Fenwick;
use crate::lattice::{Cell, State};
use crate::model::Stepper;
use crate::rng::{Draws, Lane, stream};
use crate::update::Order;
use rand::seq::SliceRandom;
use std::marker::PhantomData;

/// Widest window (sites beyond whole turns of the lattice) the random order
/// sums directly (cheaper than the tree's O(log N) per visit for windows
/// this narrow); wider ones use a Fenwick tree.
const DIRECT_SUM_MAX: usize = 64;

/// Whether the random order keeps a Fenwick tree for this window (for
/// memory estimates too).
pub fn random_order_uses_tree(geo: &super::Geometry) -> bool {
    geo.rem > DIRECT_SUM_MAX
}

pub struct Sequential<D, C, const DEP: bool, const ERO: bool> {
    k: Kernel,
    order: Order,
    /// Every site's draws, taken only where a process can act.
    draws: Draws,
    /// The random order's visit order (its active sites, shuffled).
    perm: Vec<u32>,
    tree: Option<Fenwick<C>>,
    _d: PhantomData<(D, C)>,
}

pub fn boxed<D: Deposit, C: Cell>(k: Kernel, order: Order) -> Box<dyn Stepper<C>> {
    match (k.effects.deposition, k.effects.erosion) {
        (true, true) => Box::new(Sequential::<D, C, true, true>::new(k, order)),
        (true, false) => Box::new(Sequential::<D, C, true, false>::new(k, order)),
        (false, true) => Box::new(Sequential::<D, C, false, true>::new(k, order)),
        (false, false) => Box::new(Sequential::<D, C, false, false>::new(k, order)),
    }
}

impl<D: Deposit, C: Cell, const DEP: bool, const ERO: bool> Sequential<D, C, DEP, ERO> {
    fn new(k: Kernel, order: Order) -> Self {
        let n = k.geo.sites;
        let random = order == Order::Random;
        let tree = random && random_order_uses_tree(&k.geo);
        Sequential {
            k,
            order,
            draws: Draws::new(n),
            perm: if random { vec![0; n] } else { Vec::new() },
            tree: tree.then(|| Fenwick::with_len(n)),
            _d: PhantomData,
        }
    }

    /// Deposit then erode at site `i`; returns the change of `h_i`. `sum` is
    /// the site's current window sum and is kept current through the visit.
    /// Draws are taken only where a process can act (see [`Deposit`]).
    #[inline(always)]
    fn visit(
        k: &Kernel,
        s: &mut State<C>,
        i: usize,
        sum: &mut u64,
        dep: impl FnOnce() -> u64,
        ero: impl FnOnce() -> u64,
    ) -> i64 {
        let mut delta = 0i64;
        let get = |c: C| -> u64 { c.into() };
        if DEP {
            let d = D::deposits(&k.rule, get(s.n[i]), get(s.h[i]), *sum, dep);
            s.h[i] = C::of(get(s.h[i]) + d);
            s.n[i] = C::of(get(s.n[i]) - d);
            *sum += k.rule.self_count * d;
            delta += d as i64;
        }
        if ERO && k.rule.erodes(get(s.h[i]), *sum, ero) {
            s.h[i] = C::of(get(s.h[i]) - 1);
            s.n[i] = C::of(get(s.n[i]) + 1);
            *sum -= k.rule.self_count;
            delta -= 1;
        }
        delta
    }

    fn ascending(&mut self, s: &mut State<C>) {
        let total = if self.k.geo.cycles > 0 { s.resting() } else { 0 };
        let (k, d) = (&self.k, &self.draws);
        let mut w = Slider::at(&k.geo, &s.h, 0, total);
        for i in 0..k.geo.sites {
            Self::visit(k, s, i, &mut w.sum, || d.deposition(i), || d.erosion(i));
            w.forward(&s.h);
        }
    }

    fn descending(&mut self, s: &mut State<C>) {
        let total = if self.k.geo.cycles > 0 { s.resting() } else { 0 };
        let (k, d) = (&self.k, &self.draws);
        let mut w = Slider::at(&k.geo, &s.h, k.geo.sites - 1, total);
        for i in (0..k.geo.sites).rev() {
            Self::visit(k, s, i, &mut w.sum, || d.deposition(i), || d.erosion(i));
            w.backward(&s.h);
        }
    }

    fn random(&mut self, s: &mut State<C>) {
        let draws = &self.draws;
        let order = active_sites(&mut self.perm, s);
        order.shuffle(&mut stream(self.k.seed, s.step, 0, Lane::Permutation));
        let order = &*order;
        let mut total = s.resting();
        let geo = self.k.geo;
        match self.tree.as_mut() {
            // Short windows: summing `rem` neighbours directly is cheaper
            // than two tree descents plus an update (the sums are the same
            // integers either way).
            None => {
                for &i in order {
                    let i = i as usize;
                    let mut sum = geo.sum_at(&s.h, geo.start(i), total);
                    let delta = Self::visit(&self.k, s, i, &mut sum, || draws.deposition(i), || draws.erosion(i));
                    total = total.wrapping_add(delta as u64);
                }
            }
            Some(tree) => {
                tree.rebuild(&s.h);
                for &i in order {
                    let i = i as usize;
                    let mut sum = geo.cycles * total + tree.wrapping_sum(geo.start(i), geo.rem);
                    let delta = Self::visit(&self.k, s, i, &mut sum, || draws.deposition(i), || draws.erosion(i));
                    if delta != 0 {
                        tree.add(i, delta);
                        total = total.wrapping_add(delta as u64);
                    }
                }
            }
        }
    }
}

/// The random order's sites: those where a process can act (with resting or
/// flowing grains), in site order, at the front of `perm` (the tail keeps
/// stale entries; `perm` is refilled every step); the caller shuffles them.
///
/// Why only these: a visit changes only its own site, so a site that is
/// idle (bare, no flowing grains) at the start of the sweep is idle at its
/// visit, and its visit does nothing. A uniformly random order of all sites,
/// with the idle ones left out, is a uniformly random order of the others;
/// shuffling only the others draws that order directly, and on a
/// developed bed most sites are idle, so the shuffle is much shorter than
/// the lattice. The selection is one sequential pass without a branch per
/// site (dropping idle sites after a full shuffle would read `h` and `n` at
/// random).
fn active_sites<'a, C: Cell>(perm: &'a mut [u32], s: &State<C>) -> &'a mut [u32] {
    let mut m = 0;
    for (i, (&h, &n)) in s.h.iter().zip(&s.n).enumerate() {
        perm[m] = i as u32;
        m += ((h.into() | n.into()) != 0) as usize;
    }
    &mut perm[..m]
}

impl<D: Deposit, C: Cell, const DEP: bool, const ERO: bool> Stepper<C> for Sequential<D, C, DEP, ERO> {
    fn step(&mut self, s: &mut State<C>) {
        if DEP || ERO {
            self.draws.at_step(self.k.seed, s.step);
            match self.order {
                Order::Ascending => self.ascending(s),
                Order::Descending => self.descending(s),
                Order::Random => self.random(s),
                Order::Synchronous => unreachable!("the synchronous order has its own stepper"),
            }
        }
        self.k.transport(&mut s.n);
        s.step += 1;
    }

    fn deposition_acceptance(&self, h: &[u64], site: usize) -> f64 {
        self.k.deposition_acceptance(h, site)
    }
}
