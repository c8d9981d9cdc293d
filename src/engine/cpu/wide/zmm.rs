//! [`Lanes`] in AVX-512 registers: 16 f32 or 8 f64 lanes, masks in mask registers.

use std::arch::x86_64::*;

use super::lanes::{Lanes, Zmm};

/// `impl Lanes` for one precision, from its intrinsics' names.
macro_rules! lanes {
    ($t:ty, $v:ty, $n:expr, $mask:ty, $to_int:ident, $from_int:ident,
     [$set1:ident, $loadu:ident, $maskz_loadu:ident, $storeu:ident, $mask_storeu:ident,
      $add:ident, $sub:ident, $mul:ident, $maskz_div:ident, $mask_add:ident, $mask_sub:ident,
      $maskz_mov:ident, $cmp:ident, $alignr:ident]) => {
        impl Lanes for Zmm<$t> {
            type T = $t;
            type V = $v;
            type M = u32;
            const N: usize = $n;
            const MASKED_TAILS: bool = true;
            #[inline(always)]
            unsafe fn all() -> u32 {
                (1u32 << $n) - 1
            }
            #[inline(always)]
            unsafe fn none() -> u32 {
                0
            }
            #[inline(always)]
            unsafe fn mask(bits: u32) -> u32 {
                bits
            }
            #[inline(always)]
            unsafe fn bits(m: u32) -> u32 {
                m
            }
            #[inline(always)]
            unsafe fn and(a: u32, b: u32) -> u32 {
                a & b
            }
            #[inline(always)]
            unsafe fn or(a: u32, b: u32) -> u32 {
                a | b
            }
            #[inline(always)]
            unsafe fn andnot(a: u32, b: u32) -> u32 {
                !a & b
            }
            #[inline]
            #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
            unsafe fn ordered_sum(x: &[$t]) -> f64 {
                super::sums::ordered_sum(x)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn splat(x: $t) -> $v {
                $set1(x)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn loadu(p: *const $t) -> $v {
                $loadu(p)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn load(p: *const $t, m: u32) -> $v {
                $maskz_loadu(m as $mask, p)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn storeu(p: *mut $t, v: $v) {
                $storeu(p, v)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn store(p: *mut $t, m: u32, v: $v) {
                $mask_storeu(p, m as $mask, v)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn vadd(a: $v, b: $v) -> $v {
                $add(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn vsub(a: $v, b: $v) -> $v {
                $sub(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn vmul(a: $v, b: $v) -> $v {
                $mul(a, b)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn div_or_zero(m: u32, a: $v, b: $v) -> $v {
                $maskz_div(m as $mask, a, b)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn add_in(m: u32, a: $v, b: $v) -> $v {
                $mask_add(a, m as $mask, a, b)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn sub_in(m: u32, a: $v, b: $v) -> $v {
                $mask_sub(a, m as $mask, a, b)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn or_zero(m: u32, v: $v) -> $v {
                $maskz_mov(m as $mask, v)
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn vlt(a: $v, b: $v) -> u32 {
                $cmp::<_CMP_LT_OQ>(a, b) as u32
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn vle(a: $v, b: $v) -> u32 {
                $cmp::<_CMP_LE_OQ>(a, b) as u32
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn from_left(prev: $v, cur: $v) -> $v {
                $from_int($alignr::<{ $n - 1 }>($to_int(cur), $to_int(prev)))
            }
            #[inline]
            #[target_feature(enable = "avx512f")]
            unsafe fn from_right(cur: $v, next: $v) -> $v {
                $from_int($alignr::<1>($to_int(next), $to_int(cur)))
            }
        }
    };
}

lanes!(
    f32,
    __m512,
    16,
    u16,
    _mm512_castps_si512,
    _mm512_castsi512_ps,
    [
        _mm512_set1_ps,
        _mm512_loadu_ps,
        _mm512_maskz_loadu_ps,
        _mm512_storeu_ps,
        _mm512_mask_storeu_ps,
        _mm512_add_ps,
        _mm512_sub_ps,
        _mm512_mul_ps,
        _mm512_maskz_div_ps,
        _mm512_mask_add_ps,
        _mm512_mask_sub_ps,
        _mm512_maskz_mov_ps,
        _mm512_cmp_ps_mask,
        _mm512_alignr_epi32
    ]
);
lanes!(
    f64,
    __m512d,
    8,
    u8,
    _mm512_castpd_si512,
    _mm512_castsi512_pd,
    [
        _mm512_set1_pd,
        _mm512_loadu_pd,
        _mm512_maskz_loadu_pd,
        _mm512_storeu_pd,
        _mm512_mask_storeu_pd,
        _mm512_add_pd,
        _mm512_sub_pd,
        _mm512_mul_pd,
        _mm512_maskz_div_pd,
        _mm512_mask_add_pd,
        _mm512_mask_sub_pd,
        _mm512_maskz_mov_pd,
        _mm512_cmp_pd_mask,
        _mm512_alignr_epi64
    ]
);
