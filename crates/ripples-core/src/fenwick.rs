//! A Fenwick (binary indexed) tree with wrapping range sums: the window
//! sums of the `random` order, where sites are visited out of order and a
//! sliding sum cannot be kept. It holds the state's own cells: every range
//! sum is at most the mass, which the cells hold, so sums taken modulo the
//! cells' width are exact.

use crate::lattice::Cell;

pub struct Fenwick<C> {
    t: Vec<C>,
}

impl<C: Cell> Fenwick<C> {
    pub fn with_len(n: usize) -> Fenwick<C> {
        Fenwick { t: vec![C::default(); n + 1] }
    }

    /// Rebuild from `values` in O(N) (no allocation: the length is fixed).
    pub fn rebuild(&mut self, values: &[C]) {
        debug_assert_eq!(values.len() + 1, self.t.len());
        self.t[0] = C::default();
        self.t[1..].copy_from_slice(values);
        let n = values.len();
        for i in 1..=n {
            let j = i + (i & i.wrapping_neg());
            if j <= n {
                self.t[j] = self.t[j].add_wrapping(self.t[i]);
            }
        }
    }

    /// Add a signed change to element `i` (modulo the cells' width).
    #[inline]
    pub fn add(&mut self, i: usize, delta: i64) {
        let d = C::of_wrapping(delta as u64);
        let mut k = i + 1;
        while k < self.t.len() {
            self.t[k] = self.t[k].add_wrapping(d);
            k += k & k.wrapping_neg();
        }
    }

    /// Sum of elements `[0, end)`, modulo the cells' width.
    #[inline]
    fn prefix(&self, end: usize) -> C {
        let mut s = C::default();
        let mut k = end;
        while k > 0 {
            s = s.add_wrapping(self.t[k]);
            k &= k - 1;
        }
        s
    }

    /// Sum of `len` elements starting at `start`, wrapping at the end.
    /// `len` must not exceed the number of elements.
    #[inline]
    pub fn wrapping_sum(&self, start: usize, len: usize) -> u64 {
        let n = self.t.len() - 1;
        let end = start + len;
        let sum = if end <= n {
            self.prefix(end).sub_wrapping(self.prefix(start))
        } else {
            let all = self.prefix(n);
            all.sub_wrapping(self.prefix(start)).add_wrapping(self.prefix(end - n))
        };
        sum.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Range sums after changes of both signs, in both cells, with counts
    /// near zero and with counts whose total is near the cells' width (in
    /// `u32` cells just below `u32::MAX`); a negative change is added
    /// modulo the width.
    #[test]
    fn wrapping_sums_match_a_direct_loop() {
        fn check<C: Cell>(base: u64) {
            let v: Vec<u64> = (0..37).map(|i| base + (i * 7919 % 101) as u64).collect();
            let mut f = Fenwick::<C>::with_len(v.len());
            f.rebuild(&v.iter().map(|&x| C::of(x)).collect::<Vec<_>>());
            f.add(5, 3);
            f.add(30, -2);
            let mut w = v.clone();
            w[5] += 3;
            w[30] -= 2;
            for start in 0..w.len() {
                for len in 0..=w.len() {
                    let direct: u64 = (0..len).map(|k| w[(start + k) % w.len()]).sum();
                    assert_eq!(f.wrapping_sum(start, len), direct, "start {start} len {len}");
                }
            }
        }
        check::<u64>(0);
        check::<u64>(1 << 56);
        check::<u32>(0);
        check::<u32>(u32::MAX as u64 / 37 - 200);
    }
}
