//! Sequential steps: sites visited one at a time, each depositing then
//! eroding against the current heights; transport after the sweep.
//!
//! Every site uses the same two draws as in the synchronous variant (its
//! chunk's deposition and erosion lanes, at its position), so variants can
//! be compared with common random numbers. The sweep is inherently serial:
//! the thread count cannot change it.

use super::{Deposit, Kernel, Slider};
use crate::fenwick::Fenwick;
use crate::lattice::State;
use crate::model::Stepper;
use crate::rng::{CHUNK, Lane, fill, stream};
use crate::update::Order;
use rand::seq::SliceRandom;
use std::marker::PhantomData;

/// Widest window (sites beyond whole turns of the lattice) the random order
/// sums directly; wider ones use a Fenwick tree (O(log N) per visit).
/// On the bench fixture (`R = 32`) the direct sums took the random order
/// from 351 to 302 instructions per site-update (callgrind).
const DIRECT_SUM_MAX: usize = 64;

/// Whether the random order keeps a Fenwick tree for this window (for
/// memory estimates too).
pub fn random_order_uses_tree(geo: &super::Geometry) -> bool {
    geo.rem > DIRECT_SUM_MAX
}

pub struct Sequential<D, const DEP: bool, const ERO: bool> {
    k: Kernel,
    order: Order,
    /// Draws of the chunk being swept (the whole lattice for `random`).
    dep: Vec<u64>,
    ero: Vec<u64>,
    perm: Vec<u32>,
    tree: Option<Fenwick>,
    _d: PhantomData<D>,
}

pub fn boxed<D: Deposit>(k: Kernel, order: Order) -> Box<dyn Stepper> {
    match (k.effects.deposition, k.effects.erosion) {
        (true, true) => Box::new(Sequential::<D, true, true>::new(k, order)),
        (true, false) => Box::new(Sequential::<D, true, false>::new(k, order)),
        (false, true) => Box::new(Sequential::<D, false, true>::new(k, order)),
        (false, false) => Box::new(Sequential::<D, false, false>::new(k, order)),
    }
}

impl<D: Deposit, const DEP: bool, const ERO: bool> Sequential<D, DEP, ERO> {
    fn new(k: Kernel, order: Order) -> Self {
        let n = k.geo.sites;
        let random = order == Order::Random;
        let buf = if random { n } else { CHUNK.min(n) };
        let tree = random && random_order_uses_tree(&k.geo);
        Sequential {
            k,
            order,
            dep: vec![0; buf],
            ero: vec![0; buf],
            perm: if random { vec![0; n] } else { Vec::new() },
            tree: tree.then(|| Fenwick::with_len(n)),
            _d: PhantomData,
        }
    }

    /// Deposit then erode at site `i`; returns the change of `h_i`. `sum` is
    /// the site's current window sum and is kept current through the visit.
    #[inline]
    fn visit(k: &Kernel, s: &mut State, i: usize, sum: &mut u64, dd: u64, de: u64) -> i64 {
        let mut delta = 0i64;
        if DEP {
            let d = D::deposits(&k.rule, s.n[i], s.h[i], *sum, dd);
            s.h[i] += d;
            s.n[i] -= d;
            *sum += k.rule.self_count * d;
            delta += d as i64;
        }
        if ERO && k.rule.erodes(s.h[i], *sum, de) {
            s.h[i] -= 1;
            s.n[i] += 1;
            *sum -= k.rule.self_count;
            delta -= 1;
        }
        delta
    }

    fn chunk_draws(&mut self, t: u64, c: usize, len: usize) {
        fill(self.k.seed, t, c as u64, Lane::Deposition, &mut self.dep[..len]);
        fill(self.k.seed, t, c as u64, Lane::Erosion, &mut self.ero[..len]);
    }

    fn ascending(&mut self, s: &mut State) {
        let (n, t) = (self.k.geo.sites, s.step);
        let total = if self.k.geo.cycles > 0 { s.resting() } else { 0 };
        let mut w = Slider::at(&self.k.geo, &s.h, 0, total);
        for c in 0..n.div_ceil(CHUNK) {
            let first = c * CHUNK;
            let len = CHUNK.min(n - first);
            self.chunk_draws(t, c, len);
            for j in 0..len {
                Self::visit(&self.k, s, first + j, &mut w.sum, self.dep[j], self.ero[j]);
                w.forward(&s.h);
            }
        }
    }

    fn descending(&mut self, s: &mut State) {
        let (n, t) = (self.k.geo.sites, s.step);
        let total = if self.k.geo.cycles > 0 { s.resting() } else { 0 };
        let mut w = Slider::at(&self.k.geo, &s.h, n - 1, total);
        for c in (0..n.div_ceil(CHUNK)).rev() {
            let first = c * CHUNK;
            let len = CHUNK.min(n - first);
            self.chunk_draws(t, c, len);
            for j in (0..len).rev() {
                Self::visit(&self.k, s, first + j, &mut w.sum, self.dep[j], self.ero[j]);
                w.backward(&s.h);
            }
        }
    }

    fn random(&mut self, s: &mut State) {
        let (n, t) = (self.k.geo.sites, s.step);
        for c in 0..n.div_ceil(CHUNK) {
            let first = c * CHUNK;
            let len = CHUNK.min(n - first);
            fill(self.k.seed, t, c as u64, Lane::Deposition, &mut self.dep[first..first + len]);
            fill(self.k.seed, t, c as u64, Lane::Erosion, &mut self.ero[first..first + len]);
        }
        for (i, p) in self.perm.iter_mut().enumerate() {
            *p = i as u32;
        }
        self.perm.shuffle(&mut stream(self.k.seed, t, 0, Lane::Permutation));
        let mut total = s.resting();
        let geo = self.k.geo;
        match self.tree.as_mut() {
            // Short windows: summing `rem` neighbours directly is cheaper
            // than two tree descents plus an update (the sums are the same
            // integers either way).
            None => {
                for &i in &self.perm {
                    let i = i as usize;
                    let mut sum = geo.sum_at(&s.h, geo.start(i), total);
                    let delta = Self::visit(&self.k, s, i, &mut sum, self.dep[i], self.ero[i]);
                    total = total.wrapping_add(delta as u64);
                }
            }
            Some(tree) => {
                tree.rebuild(&s.h);
                for &i in &self.perm {
                    let i = i as usize;
                    let mut sum = geo.cycles * total + tree.wrapping_sum(geo.start(i), geo.rem);
                    let delta = Self::visit(&self.k, s, i, &mut sum, self.dep[i], self.ero[i]);
                    if delta != 0 {
                        tree.add(i, delta);
                        total = total.wrapping_add(delta as u64);
                    }
                }
            }
        }
    }
}

impl<D: Deposit, const DEP: bool, const ERO: bool> Stepper for Sequential<D, DEP, ERO> {
    fn step(&mut self, s: &mut State) {
        if DEP || ERO {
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
