//! [`Lanes`] in AVX2 registers: 8 f32 or 4 f64 lanes, masks as vectors whose lanes are
//! all ones or all zeros.

use std::arch::x86_64::*;

use super::lanes::{Lanes, Ymm};

/// `impl Lanes for Ymm<_>` for one precision, from its intrinsics' names; `$lane` is a
/// lane's bytes (for the lane shifts) and `$mask` makes the lanes of a bit mask.
macro_rules! ymm {
    ($t:ty, $v:ty, $n:expr, $lane:expr, $mask:expr,
     [$set1:ident, $loadu:ident, $maskload:ident, $storeu:ident, $maskstore:ident,
      $add:ident, $sub:ident, $mul:ident, $div:ident, $and:ident, $or:ident, $andnot:ident,
      $blendv:ident, $cmp:ident, $movemask:ident, $perm2:ident, $to_int:ident,
      $from_int:ident]) => {
        impl Lanes for Ymm<$t> {
            type T = $t;
            type V = $v;
            type M = $v;
            const N: usize = $n;
            const MASKED_TAILS: bool = false;
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn all() -> $v {
                $from_int(_mm256_set1_epi32(-1))
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn none() -> $v {
                $from_int(_mm256_setzero_si256())
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn mask(bits: u32) -> $v {
                $mask(bits)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn bits(m: $v) -> u32 {
                $movemask(m) as u32
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn and(a: $v, b: $v) -> $v {
                $and(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn or(a: $v, b: $v) -> $v {
                $or(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn andnot(a: $v, b: $v) -> $v {
                $andnot(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn splat(x: $t) -> $v {
                $set1(x)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn loadu(p: *const $t) -> $v {
                $loadu(p)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn load(p: *const $t, m: $v) -> $v {
                $maskload(p, $to_int(m))
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn storeu(p: *mut $t, v: $v) {
                $storeu(p, v)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn store(p: *mut $t, m: $v, v: $v) {
                $maskstore(p, $to_int(m), v)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn vadd(a: $v, b: $v) -> $v {
                $add(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn vsub(a: $v, b: $v) -> $v {
                $sub(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn vmul(a: $v, b: $v) -> $v {
                $mul(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn div_or_zero(m: $v, a: $v, b: $v) -> $v {
                // All-zero bits (+0) outside `m`, as AVX-512's zero-masking.
                $and(m, $div(a, b))
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn add_in(m: $v, a: $v, b: $v) -> $v {
                $blendv(a, $add(a, b), m)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn sub_in(m: $v, a: $v, b: $v) -> $v {
                $blendv(a, $sub(a, b), m)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn or_zero(m: $v, v: $v) -> $v {
                $and(m, v)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn vlt(a: $v, b: $v) -> $v {
                $cmp::<_CMP_LT_OQ>(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn vle(a: $v, b: $v) -> $v {
                $cmp::<_CMP_LE_OQ>(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn from_left(prev: $v, cur: $v) -> $v {
                // [prev's upper half, cur's lower half], then each 128-bit half shifted
                // by a lane against cur's.
                let t = $perm2::<0x21>(prev, cur);
                $from_int(_mm256_alignr_epi8::<{ 16 - $lane }>(
                    $to_int(cur),
                    $to_int(t),
                ))
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn from_right(cur: $v, next: $v) -> $v {
                let t = $perm2::<0x21>(cur, next);
                $from_int(_mm256_alignr_epi8::<$lane>($to_int(t), $to_int(cur)))
            }
            #[inline]
            #[target_feature(enable = "avx2,fma")]
            unsafe fn ordered_sum(x: &[$t]) -> f64 {
                super::sums::ordered_sum_ymm(x)
            }
        }
    };
}

/// The f32 lanes of `bits`, all ones or all zeros.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn ymm_mask_f32(bits: u32) -> __m256 {
    let lane = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    let b = _mm256_and_si256(_mm256_set1_epi32(bits as i32), lane);
    _mm256_castsi256_ps(_mm256_cmpeq_epi32(b, lane))
}

/// The f64 lanes of `bits`, all ones or all zeros.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn ymm_mask_f64(bits: u32) -> __m256d {
    let lane = _mm256_setr_epi64x(1, 2, 4, 8);
    let b = _mm256_and_si256(_mm256_set1_epi64x(bits as i64), lane);
    _mm256_castsi256_pd(_mm256_cmpeq_epi64(b, lane))
}

ymm!(
    f32,
    __m256,
    8,
    4,
    ymm_mask_f32,
    [
        _mm256_set1_ps,
        _mm256_loadu_ps,
        _mm256_maskload_ps,
        _mm256_storeu_ps,
        _mm256_maskstore_ps,
        _mm256_add_ps,
        _mm256_sub_ps,
        _mm256_mul_ps,
        _mm256_div_ps,
        _mm256_and_ps,
        _mm256_or_ps,
        _mm256_andnot_ps,
        _mm256_blendv_ps,
        _mm256_cmp_ps,
        _mm256_movemask_ps,
        _mm256_permute2f128_ps,
        _mm256_castps_si256,
        _mm256_castsi256_ps
    ]
);
ymm!(
    f64,
    __m256d,
    4,
    8,
    ymm_mask_f64,
    [
        _mm256_set1_pd,
        _mm256_loadu_pd,
        _mm256_maskload_pd,
        _mm256_storeu_pd,
        _mm256_maskstore_pd,
        _mm256_add_pd,
        _mm256_sub_pd,
        _mm256_mul_pd,
        _mm256_div_pd,
        _mm256_and_pd,
        _mm256_or_pd,
        _mm256_andnot_pd,
        _mm256_blendv_pd,
        _mm256_cmp_pd,
        _mm256_movemask_pd,
        _mm256_permute2f128_pd,
        _mm256_castpd_si256,
        _mm256_castsi256_pd
    ]
);
