//! One AVX-512 register of an engine's precision (16 f32 or 8 f64 lanes) and the
//! operations the row kernel uses, each one IEEE operation per lane, as the scalar code's.

use std::arch::x86_64::*;

use crate::real::Real;

/// An engine precision's AVX-512 register; masks as `u32` (bit `k`: lane `k`).
pub(super) trait Lanes: Real {
    /// The register.
    type V: Copy;
    /// Lanes in a register.
    const N: usize;
    /// Every lane.
    const ALL: u32;
    /// `x` in every lane.
    unsafe fn splat(x: Self) -> Self::V;
    /// `N` values from `p`.
    unsafe fn loadu(p: *const Self) -> Self::V;
    /// Lanes in `m` from `p`, zero elsewhere (lanes outside `m` are not read).
    unsafe fn load(p: *const Self, m: u32) -> Self::V;
    /// `N` values to `p`.
    unsafe fn storeu(p: *mut Self, v: Self::V);
    /// Lanes in `m` to `p` (lanes outside `m` are not written).
    unsafe fn store(p: *mut Self, m: u32, v: Self::V);
    /// `a + b`.
    unsafe fn vadd(a: Self::V, b: Self::V) -> Self::V;
    /// `a - b`.
    unsafe fn vsub(a: Self::V, b: Self::V) -> Self::V;
    /// `a * b`.
    unsafe fn vmul(a: Self::V, b: Self::V) -> Self::V;
    /// `a / b` in the lanes of `m`, zero elsewhere.
    unsafe fn div_or_zero(m: u32, a: Self::V, b: Self::V) -> Self::V;
    /// `a + b` in the lanes of `m`, `a` elsewhere.
    unsafe fn add_in(m: u32, a: Self::V, b: Self::V) -> Self::V;
    /// `a - b` in the lanes of `m`, `a` elsewhere.
    unsafe fn sub_in(m: u32, a: Self::V, b: Self::V) -> Self::V;
    /// `v` in the lanes of `m`, zero elsewhere.
    unsafe fn or_zero(m: u32, v: Self::V) -> Self::V;
    /// Lanes where `a < b` (false where either is NaN).
    unsafe fn vlt(a: Self::V, b: Self::V) -> u32;
    /// Lanes where `a <= b` (false where either is NaN).
    unsafe fn vle(a: Self::V, b: Self::V) -> u32;
    /// `[prev[N - 1], cur[0], .., cur[N - 2]]`: each lane gets its left neighbour's value.
    unsafe fn from_left(prev: Self::V, cur: Self::V) -> Self::V;
    /// `[cur[1], .., cur[N - 1], next[0]]`: each lane gets its right neighbour's value.
    unsafe fn from_right(cur: Self::V, next: Self::V) -> Self::V;
}

/// `impl Lanes` for one precision, from its intrinsics' names.
macro_rules! lanes {
    ($t:ty, $v:ty, $n:expr, $mask:ty, $to_int:ident, $from_int:ident,
     [$set1:ident, $loadu:ident, $maskz_loadu:ident, $storeu:ident, $mask_storeu:ident,
      $add:ident, $sub:ident, $mul:ident, $maskz_div:ident, $mask_add:ident, $mask_sub:ident,
      $maskz_mov:ident, $cmp:ident, $alignr:ident]) => {
        impl Lanes for $t {
            type V = $v;
            const N: usize = $n;
            const ALL: u32 = (1u32 << $n) - 1;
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

/// The lanes `k` of the chunk at column `c0` with `lo <= c0 + k < hi`, of `n` lanes.
#[inline(always)]
pub(super) fn lanes_in(n: usize, c0: usize, lo: usize, hi: usize) -> u32 {
    let start = lo.saturating_sub(c0).min(n);
    let end = hi.saturating_sub(c0).min(n);
    if end <= start {
        0
    } else {
        ((1u32 << (end - start)) - 1) << start
    }
}

/// A load, masked where `M` (the row's ends), plain elsewhere.
#[inline(always)]
pub(super) unsafe fn ld<L: Lanes, const M: bool>(p: *const L, m: u32) -> L::V {
    if M {
        L::load(p, m)
    } else {
        L::loadu(p)
    }
}

/// A store, masked where `M`, plain elsewhere.
#[inline(always)]
pub(super) unsafe fn st<L: Lanes, const M: bool>(p: *mut L, m: u32, v: L::V) {
    if M {
        L::store(p, m, v)
    } else {
        L::storeu(p, v)
    }
}

/// `a + b` in the lanes of `m` where `M`, in every lane elsewhere.
#[inline(always)]
pub(super) unsafe fn add_in<L: Lanes, const M: bool>(m: u32, a: L::V, b: L::V) -> L::V {
    if M {
        L::add_in(m, a, b)
    } else {
        L::vadd(a, b)
    }
}

/// `a - b` in the lanes of `m` where `M`, in every lane elsewhere.
#[inline(always)]
pub(super) unsafe fn sub_in<L: Lanes, const M: bool>(m: u32, a: L::V, b: L::V) -> L::V {
    if M {
        L::sub_in(m, a, b)
    } else {
        L::vsub(a, b)
    }
}
