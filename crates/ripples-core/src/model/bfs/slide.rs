//! Sliding window sums along a run: the window of each next site drops
//! `leave[i]` and gains `enter[i]`. Integers, so every path gives the same
//! sums: AVX2 where the CPU has it (checked at run time), else scalar; the
//! counts in `u64` or `u32` cells, the sums in `u64`.

use crate::lattice::Cell;

/// Counts that [`slide`] reads: each cell type has its own vector loads.
pub trait Lanes: Cell {
    /// [`slide`] for these cells.
    fn slide(sum: u64, leave: &[Self], enter: &[Self], out: &mut [u64]) -> u64;
}

/// `out[i]` is `sum + Σ_{i' ≤ i} (enter[i'] − leave[i'])`, the sum after
/// `i + 1` slides; returns the last (or `sum` for an empty run). The three
/// slices are as long as `out`. Every partial sum is a window sum, so the
/// wrapping arithmetic of the lanes is exact.
#[inline]
pub fn slide<C: Lanes>(sum: u64, leave: &[C], enter: &[C], out: &mut [u64]) -> u64 {
    C::slide(sum, &leave[..out.len()], &enter[..out.len()], out)
}

macro_rules! lanes {
    ($cell:ty, $avx2:ident) => {
        impl Lanes for $cell {
            #[inline]
            fn slide(sum: u64, leave: &[$cell], enter: &[$cell], out: &mut [u64]) -> u64 {
                #[cfg(target_arch = "x86_64")]
                if out.len() >= 8 && std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2 (just checked).
                    return unsafe { avx2::$avx2(sum, leave, enter, out) };
                }
                scalar(sum, leave, enter, out)
            }
        }
    };
}

lanes!(u64, slide64);
lanes!(u32, slide32);

/// The plain loop (the difference first, so that each sum waits on one
/// addition, not two).
#[inline]
pub fn scalar<C: Cell>(mut sum: u64, leave: &[C], enter: &[C], out: &mut [u64]) -> u64 {
    for ((o, &a), &b) in out.iter_mut().zip(leave).zip(enter) {
        sum = sum.wrapping_add(b.into().wrapping_sub(a.into()));
        *o = sum;
    }
    sum
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    /// Four `u64` counts from `p` as four lanes.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn load64(p: *const u64) -> __m256i {
        // SAFETY: the caller's four counts from `p` are in bounds.
        unsafe { _mm256_loadu_si256(p as *const __m256i) }
    }

    /// Four `u32` counts from `p`, zero-extended to four lanes.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn load32(p: *const u32) -> __m256i {
        // SAFETY: as `load64`.
        unsafe { _mm256_cvtepu32_epi64(_mm_loadu_si128(p as *const __m128i)) }
    }

    /// Eight sites per step, as two vectors of four: each one's differences,
    /// their inclusive prefix sum within the vector ([`prefix`]), plus the
    /// sum so far in every lane; the last lane carries on. Two vectors a
    /// step halve the loop's own instructions.
    macro_rules! body {
        ($name:ident, $cell:ty, $load:ident) => {
            #[target_feature(enable = "avx2")]
            pub unsafe fn $name(sum: u64, leave: &[$cell], enter: &[$cell], out: &mut [u64]) -> u64 {
                let len = out.len();
                let (l, e) = (leave.as_ptr(), enter.as_ptr());
                let mut carry = _mm256_set1_epi64x(sum as i64);
                let zero = _mm256_setzero_si256();
                let mut i = 0;
                while i + 8 <= len {
                    // SAFETY: `i + 8 ≤ len`, the length of the three slices.
                    let (a0, b0, a1, b1) =
                        unsafe { ($load(l.add(i)), $load(e.add(i)), $load(l.add(i + 4)), $load(e.add(i + 4))) };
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
                    let (a, b) = unsafe { ($load(l.add(i)), $load(e.add(i))) };
                    let v = _mm256_add_epi64(prefix(_mm256_sub_epi64(b, a), zero), carry);
                    // SAFETY: as the loads.
                    unsafe { _mm256_storeu_si256(out.as_mut_ptr().add(i) as *mut __m256i, v) };
                    carry = _mm256_permute4x64_epi64(v, 0b11_11_11_11);
                    i += 4;
                }
                let sum = _mm256_extract_epi64(carry, 0) as u64;
                super::scalar(sum, &leave[i..], &enter[i..], &mut out[i..])
            }
        };
    }

    body!(slide64, u64, load64);
    body!(slide32, u32, load32);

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
    /// ones (the differences wrap), heights near 2^63 in `u64` cells and
    /// near 2^32 in `u32` cells, and the same sums from both cells.
    #[test]
    fn every_path_gives_the_scalar_sums() {
        let mut g = crate::rng::stream(13, 0, 0, crate::rng::Lane::Initial);
        use rand::Rng;
        for len in 0..40 {
            for big in [false, true] {
                let (base, base32) = if big { (1u64 << 62, u32::MAX - 1000) } else { (0, 0) };
                let draws: Vec<(u64, u64)> = (0..len).map(|_| (g.next_u64() % 1000, g.next_u64() % 1000)).collect();
                let enter: Vec<u64> = draws.iter().map(|d| base + d.0).collect();
                let leave: Vec<u64> = draws.iter().map(|d| base + d.1).collect();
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
                    let s = unsafe { avx2::slide64(start, &leave, &enter, &mut v) };
                    assert_eq!((s, &v), (w, &want), "avx2, len {len}");
                }
                // The same differences in u32 cells give the same sums less
                // the bases' difference.
                let enter32: Vec<u32> = draws.iter().map(|d| base32 + d.0 as u32).collect();
                let leave32: Vec<u32> = draws.iter().map(|d| base32 + d.1 as u32).collect();
                let (mut want32, mut got32) = (vec![0; len], vec![0; len]);
                let w32 = scalar(50_000, &leave32, &enter32, &mut want32);
                let s32 = slide(50_000, &leave32, &enter32, &mut got32);
                assert_eq!((s32, &got32), (w32, &want32), "u32, len {len}");
                assert_eq!(want32.iter().map(|&v| v + base).collect::<Vec<_>>(), want, "u32 against u64, len {len}");
                #[cfg(target_arch = "x86_64")]
                if std::arch::is_x86_feature_detected!("avx2") {
                    let mut v = vec![0; len];
                    // SAFETY: the CPU has AVX2.
                    let s = unsafe { avx2::slide32(50_000, &leave32, &enter32, &mut v) };
                    assert_eq!((s, &v), (w32, &want32), "avx2 u32, len {len}");
                }
            }
        }
    }
}
