//! Sliding window sums along a run: the window of each next site drops
//! `leave[i]` and gains `enter[i]`. Integers, so every path gives the same
//! sums: AVX2 where the CPU has it (checked at run time), else scalar.

/// `out[i]` is `sum + Σ_{i' ≤ i} (enter[i'] − leave[i'])`, the sum after
/// `i + 1` slides; returns the last (or `sum` for an empty run). The three
/// slices are as long as `out`. Every partial sum is a window sum, so the
/// wrapping arithmetic of the lanes is exact.
#[inline]
pub fn slide(sum: u64, leave: &[u64], enter: &[u64], out: &mut [u64]) -> u64 {
    let (leave, enter) = (&leave[..out.len()], &enter[..out.len()]);
    #[cfg(target_arch = "x86_64")]
    if out.len() >= 8 && std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2 (just checked).
        return unsafe { avx2::slide(sum, leave, enter, out) };
    }
    scalar(sum, leave, enter, out)
}

/// The plain loop (the difference first, so that each sum waits on one
/// addition, not two).
#[inline]
pub fn scalar(mut sum: u64, leave: &[u64], enter: &[u64], out: &mut [u64]) -> u64 {
    for ((o, &a), &b) in out.iter_mut().zip(leave).zip(enter) {
        sum = sum.wrapping_add(b.wrapping_sub(a));
        *o = sum;
    }
    sum
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    /// Eight sites per step, as two vectors of four: each one's differences,
    /// their inclusive prefix sum within the vector ([`prefix`]), plus the
    /// sum so far in every lane; the last lane carries on. Two vectors a
    /// step halve the loop's own instructions.
    #[target_feature(enable = "avx2")]
    pub unsafe fn slide(sum: u64, leave: &[u64], enter: &[u64], out: &mut [u64]) -> u64 {
        let len = out.len();
        let mut carry = _mm256_set1_epi64x(sum as i64);
        let zero = _mm256_setzero_si256();
        let mut i = 0;
        while i + 8 <= len {
            // SAFETY: `i + 8 ≤ len`, the length of the three slices.
            let (a0, b0, a1, b1) = unsafe {
                (
                    _mm256_loadu_si256(leave.as_ptr().add(i) as *const __m256i),
                    _mm256_loadu_si256(enter.as_ptr().add(i) as *const __m256i),
                    _mm256_loadu_si256(leave.as_ptr().add(i + 4) as *const __m256i),
                    _mm256_loadu_si256(enter.as_ptr().add(i + 4) as *const __m256i),
                )
            };
            let (x0, x1) = (prefix(_mm256_sub_epi64(b0, a0), zero), prefix(_mm256_sub_epi64(b1, a1), zero));
            let v0 = _mm256_add_epi64(x0, carry);
            let v1 = _mm256_add_epi64(x1, _mm256_permute4x64_epi64(v0, 0b11_11_11_11));
            // SAFETY: as the loads.
            unsafe {
                _mm256_storeu_si256(out.as_mut_ptr().add(i) as *mut __m256i, v0);
                _mm256_storeu_si256(out.as_mut_ptr().add(i + 4) as *mut __m256i, v1);
            }
            carry = _mm256_permute4x64_epi64(v1, 0b11_11_11_11);
            i += 8;
        }
        if i + 4 <= len {
            // SAFETY: `i + 4 ≤ len`.
            let (a, b) = unsafe {
                (
                    _mm256_loadu_si256(leave.as_ptr().add(i) as *const __m256i),
                    _mm256_loadu_si256(enter.as_ptr().add(i) as *const __m256i),
                )
            };
            let v = _mm256_add_epi64(prefix(_mm256_sub_epi64(b, a), zero), carry);
            // SAFETY: as the loads.
            unsafe { _mm256_storeu_si256(out.as_mut_ptr().add(i) as *mut __m256i, v) };
            carry = _mm256_permute4x64_epi64(v, 0b11_11_11_11);
            i += 4;
        }
        let sum = _mm256_extract_epi64(carry, 0) as u64;
        super::scalar(sum, &leave[i..], &enter[i..], &mut out[i..])
    }

    /// The inclusive prefix sum of four lanes: `x` plus `[0, x0, x1, x2]`,
    /// then plus `[0, 0, x0 + …, x1 + …]`.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn prefix(x: __m256i, zero: __m256i) -> __m256i {
        let x = _mm256_add_epi64(x, _mm256_blend_epi32(_mm256_permute4x64_epi64(x, 0b10_01_00_00), zero, 0b11));
        _mm256_add_epi64(x, _mm256_permute2x128_si256(x, x, 0x08))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every path gives the scalar loop's sums, for runs of every length
    /// up to 40 and any start, with leaving heights above the entering
    /// ones (the differences wrap) and heights near 2^63.
    #[test]
    fn every_path_gives_the_scalar_sums() {
        let mut g = crate::rng::stream(13, 0, 0, crate::rng::Lane::Initial);
        use rand::Rng;
        for len in 0..40 {
            for big in [false, true] {
                let base = if big { 1u64 << 62 } else { 0 };
                let enter: Vec<u64> = (0..len).map(|_| base + g.next_u64() % 1000).collect();
                let leave: Vec<u64> = (0..len).map(|_| base + g.next_u64() % 1000).collect();
                let start = base + 50_000;
                let (mut want, mut got) = (vec![0; len], vec![0; len]);
                let w = scalar(start, &leave, &enter, &mut want);
                let s = slide(start, &leave, &enter, &mut got);
                assert_eq!((s, &got), (w, &want), "len {len}");
                // The definition, one site at a time.
                let mut sum = start;
                for i in 0..len {
                    sum = sum - leave[i] + enter[i];
                    assert_eq!(want[i], sum, "len {len} site {i}");
                }
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    let mut v = vec![0; len];
                    // SAFETY: the CPU has AVX2.
                    let s = unsafe { avx2::slide(start, &leave, &enter, &mut v) };
                    assert_eq!((s, &v), (w, &want), "avx2, len {len}");
                }
            }
        }
    }
}
