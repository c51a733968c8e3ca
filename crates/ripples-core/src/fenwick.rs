//! A Fenwick (binary indexed) tree of u64 with wrapping range sums: the
//! window sums of the `random` order, where sites are visited out of order
//! and a sliding sum cannot be kept.

pub struct Fenwick {
    t: Vec<u64>,
}

impl Fenwick {
    pub fn with_len(n: usize) -> Fenwick {
        Fenwick { t: vec![0; n + 1] }
    }

    /// Rebuild from `values` in O(N) (no allocation: the length is fixed).
    pub fn rebuild<C: crate::lattice::Cell>(&mut self, values: &[C]) {
        debug_assert_eq!(values.len() + 1, self.t.len());
        self.t[0] = 0;
        for (t, &v) in self.t[1..].iter_mut().zip(values) {
            *t = v.into();
        }
        let n = values.len();
        for i in 1..=n {
            let j = i + (i & i.wrapping_neg());
            if j <= n {
                self.t[j] = self.t[j].wrapping_add(self.t[i]);
            }
        }
    }

    /// Add a signed change to element `i`. Wrapping arithmetic: sums are
    /// bounded by the total mass, which the loader keeps far below 2^63.
    #[inline]
    pub fn add(&mut self, i: usize, delta: i64) {
        let mut k = i + 1;
        while k < self.t.len() {
            self.t[k] = self.t[k].wrapping_add(delta as u64);
            k += k & k.wrapping_neg();
        }
    }

    /// Sum of elements `[0, end)`.
    #[inline]
    fn prefix(&self, end: usize) -> u64 {
        let mut s = 0u64;
        let mut k = end;
        while k > 0 {
            s = s.wrapping_add(self.t[k]);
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
        if end <= n {
            self.prefix(end).wrapping_sub(self.prefix(start))
        } else {
            let all = self.prefix(n);
            all.wrapping_sub(self.prefix(start)).wrapping_add(self.prefix(end - n))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_sums_match_a_direct_loop() {
        let v: Vec<u64> = (0..37).map(|i| (i * 7919 % 101) as u64).collect();
        let mut f = Fenwick::with_len(v.len());
        f.rebuild(&v);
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
}
