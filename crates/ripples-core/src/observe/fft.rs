//! A small deterministic FFT for the structure factor: radix 2, and
//! Bluestein's chirp-z for other lengths. Hand-written rather than taken
//! from an FFT crate so that the values are bitwise platform-independent:
//! twiddles and chirps come from `libm`, and the butterflies are a fixed
//! sequence of IEEE operations (no runtime SIMD dispatch).

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct C {
    pub re: f64,
    pub im: f64,
}

impl C {
    const ZERO: C = C { re: 0.0, im: 0.0 };

    #[inline]
    fn mul(self, o: C) -> C {
        C { re: self.re * o.re - self.im * o.im, im: self.re * o.im + self.im * o.re }
    }
    #[inline]
    fn add(self, o: C) -> C {
        C { re: self.re + o.re, im: self.im + o.im }
    }
    #[inline]
    fn sub(self, o: C) -> C {
        C { re: self.re - o.re, im: self.im - o.im }
    }
    #[inline]
    fn conj(self) -> C {
        C { re: self.re, im: -self.im }
    }
    #[inline]
    pub fn norm2(self) -> f64 {
        self.re * self.re + self.im * self.im
    }
    /// `e^{iθ}` with libm.
    #[inline]
    fn cis(theta: f64) -> C {
        let (s, c) = libm::sincos(theta);
        C { re: c, im: s }
    }
}

/// In-place forward FFT (`e^{−2πi jk/n}`), `n` a power of two.
fn fft_pow2(a: &mut [C]) {
    let n = a.len();
    if n <= 1 {
        return;
    }
    let bits = n.trailing_zeros();
    for i in 0..n {
        let j = i.reverse_bits() >> (usize::BITS - bits);
        if i < j {
            a.swap(i, j);
        }
    }
    let tw: Vec<C> = (0..n / 2).map(|j| C::cis(-std::f64::consts::TAU * j as f64 / n as f64)).collect();
    let mut len = 2;
    while len <= n {
        let half = len / 2;
        let stride = n / len;
        for start in (0..n).step_by(len) {
            for j in 0..half {
                let u = a[start + j];
                let v = a[start + j + half].mul(tw[j * stride]);
                a[start + j] = u.add(v);
                a[start + j + half] = u.sub(v);
            }
        }
        len *= 2;
    }
}

/// Forward DFT of any length (radix-2 or Bluestein).
pub(super) fn dft(mut x: Vec<C>) -> Vec<C> {
    let n = x.len();
    if n.is_power_of_two() {
        fft_pow2(&mut x);
        return x;
    }
    // Bluestein: jk = (j² + k² − (k − j)²) / 2, so with the chirp
    // c_j = e^{−iπ j²/N}, X_k = c_k Σ_j (x_j c_j) conj(c_{k−j}).
    // j² is reduced mod 2N first so the angle stays in [0, 2π).
    let chirp: Vec<C> = (0..n)
        .map(|j| {
            let r = ((j as u128 * j as u128) % (2 * n as u128)) as f64;
            C::cis(-std::f64::consts::PI * r / n as f64)
        })
        .collect();
    let m = (2 * n - 1).next_power_of_two();
    let mut a = vec![C::ZERO; m];
    for j in 0..n {
        a[j] = x[j].mul(chirp[j]);
    }
    let mut b = vec![C::ZERO; m];
    b[0] = chirp[0].conj();
    for j in 1..n {
        b[j] = chirp[j].conj();
        b[m - j] = chirp[j].conj();
    }
    fft_pow2(&mut a);
    fft_pow2(&mut b);
    // Inverse FFT of a·b through conjugation: ifft(z) = conj(fft(conj z)) / m.
    for (u, v) in a.iter_mut().zip(&b) {
        *u = u.mul(*v).conj();
    }
    fft_pow2(&mut a);
    let scale = 1.0 / m as f64;
    x.iter_mut().enumerate().for_each(|(k, out)| {
        let conv = a[k].conj();
        *out = chirp[k].mul(C { re: conv.re * scale, im: conv.im * scale });
    });
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-noise in `−50..=50`.
    fn noise(i: usize, salt: u64) -> f64 {
        (crate::rng::mix64(i as u64 ^ salt.wrapping_mul(0x9e37_79b9_7f4a_7c15)) % 101) as f64 - 50.0
    }

    fn naive_dft(x: &[C]) -> Vec<C> {
        let n = x.len();
        (0..n)
            .map(|k| {
                x.iter().enumerate().fold(C::ZERO, |acc, (j, &v)| {
                    let r = ((j * k) % n) as f64;
                    acc.add(v.mul(C::cis(-std::f64::consts::TAU * r / n as f64)))
                })
            })
            .collect()
    }

    /// The bits of the transform, folded: the structure factor's values are
    /// portable to the last bit, so the transform is pinned, not only
    /// compared within a tolerance (a chirp angle that is not reduced
    /// mod 2N stays within the tolerance and changes the last bits).
    fn digest(x: &[C]) -> u64 {
        x.iter().fold(0, |acc, c| crate::rng::mix64(crate::rng::mix64(acc ^ c.re.to_bits()) ^ c.im.to_bits()))
    }

    #[test]
    fn transform_values_are_pinned_for_radix_2_and_bluestein_lengths() {
        let digests: Vec<(usize, u64)> = [64usize, 100, 127, 1000]
            .into_iter()
            .map(|n| {
                let x: Vec<C> = (0..n).map(|i| C { re: noise(i, 3), im: noise(i, 4) }).collect();
                (n, digest(&dft(x)))
            })
            .collect();
        assert_eq!(
            digests,
            [
                (64, 13014401732741514548),
                (100, 10455734225304995713),
                (127, 7055796055070846141),
                (1000, 1116211792721720728)
            ]
        );
    }

    #[test]
    fn fft_matches_naive_dft() {
        for n in [1usize, 2, 3, 5, 8, 12, 64, 100, 127, 160] {
            let x: Vec<C> = (0..n).map(|i| C { re: noise(i, 1), im: noise(i, 2) }).collect();
            let fast = dft(x.clone());
            let slow = naive_dft(&x);
            for (k, (a, b)) in fast.iter().zip(&slow).enumerate() {
                let err = a.sub(*b).norm2().sqrt();
                assert!(err < 1e-8 * (n as f64).max(1.0) * 50.0, "n={n} k={k}: {a:?} vs {b:?}");
            }
        }
    }
}
