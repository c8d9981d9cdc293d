//! One vector register of an engine's precision and the operations the row kernel uses,
//! each one IEEE operation per lane, as the scalar code's: AVX-512's (16 f32 or 8 f64
//! lanes, masks in mask registers) and AVX2's (8 f32 or 4 f64, masks as vectors of
//! all-ones and all-zeros lanes).

use std::arch::x86_64::*;
use std::marker::PhantomData;

use crate::real::Real;

/// An AVX-512 register of `T`.
pub(in crate::engine::cpu) struct Zmm<T>(PhantomData<T>);

/// An AVX2 register of `T`.
pub(in crate::engine::cpu) struct Ymm<T>(PhantomData<T>);

/// A vector register of an engine precision `T`, its lane masks `M`, and its operations.
/// A mask made from bits has bit `k` for lane `k`.
pub(in crate::engine::cpu) trait Lanes {
    /// The precision.
    type T: Real;
    /// The register.
    type V: Copy;
    /// A lane mask.
    type M: Copy;
    /// Lanes in a register.
    const N: usize;
    /// Whether the kicks take a row's last lanes in masked loads and stores (cheap with
    /// AVX-512's mask registers) rather than lane by lane (AVX2's masked stores take
    /// many cycles on Zen).
    const MASKED_TAILS: bool;
    /// Every lane.
    unsafe fn all() -> Self::M;
    /// No lane.
    unsafe fn none() -> Self::M;
    /// The lanes of `bits` (bit `k`: lane `k`).
    unsafe fn mask(bits: u32) -> Self::M;
    /// A mask's lanes as bits.
    unsafe fn bits(m: Self::M) -> u32;
    /// Lanes in both.
    unsafe fn and(a: Self::M, b: Self::M) -> Self::M;
    /// Lanes in either.
    unsafe fn or(a: Self::M, b: Self::M) -> Self::M;
    /// Lanes in `b` but not in `a`.
    unsafe fn andnot(a: Self::M, b: Self::M) -> Self::M;
    /// `x` in every lane.
    unsafe fn splat(x: Self::T) -> Self::V;
    /// `N` values from `p`.
    unsafe fn loadu(p: *const Self::T) -> Self::V;
    /// Lanes in `m` from `p`, zero elsewhere (lanes outside `m` are not read).
    unsafe fn load(p: *const Self::T, m: Self::M) -> Self::V;
    /// `N` values to `p`.
    unsafe fn storeu(p: *mut Self::T, v: Self::V);
    /// Lanes in `m` to `p` (lanes outside `m` are not written).
    unsafe fn store(p: *mut Self::T, m: Self::M, v: Self::V);
    /// `a + b`.
    unsafe fn vadd(a: Self::V, b: Self::V) -> Self::V;
    /// `a - b`.
    unsafe fn vsub(a: Self::V, b: Self::V) -> Self::V;
    /// `a * b`.
    unsafe fn vmul(a: Self::V, b: Self::V) -> Self::V;
    /// `a / b` in the lanes of `m`, zero elsewhere.
    unsafe fn div_or_zero(m: Self::M, a: Self::V, b: Self::V) -> Self::V;
    /// `a + b` in the lanes of `m`, `a` elsewhere.
    unsafe fn add_in(m: Self::M, a: Self::V, b: Self::V) -> Self::V;
    /// `a - b` in the lanes of `m`, `a` elsewhere.
    unsafe fn sub_in(m: Self::M, a: Self::V, b: Self::V) -> Self::V;
    /// `v` in the lanes of `m`, zero elsewhere.
    unsafe fn or_zero(m: Self::M, v: Self::V) -> Self::V;
    /// Lanes where `a < b` (false where either is NaN).
    unsafe fn vlt(a: Self::V, b: Self::V) -> Self::M;
    /// Lanes where `a <= b` (false where either is NaN).
    unsafe fn vle(a: Self::V, b: Self::V) -> Self::M;
    /// `[prev[N - 1], cur[0], .., cur[N - 2]]`: each lane gets its left neighbour's value.
    unsafe fn from_left(prev: Self::V, cur: Self::V) -> Self::V;
    /// `[cur[1], .., cur[N - 1], next[0]]`: each lane gets its right neighbour's value.
    unsafe fn from_right(cur: Self::V, next: Self::V) -> Self::V;
    /// `runs::ordered_sum(x)`, in registers of this width where that is written.
    unsafe fn ordered_sum(x: &[Self::T]) -> f64;
}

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

/// A load, masked where `M` (the row's ends), plain elsewhere.
#[inline(always)]
pub(super) unsafe fn ld<L: Lanes, const M: bool>(p: *const L::T, m: L::M) -> L::V {
    if M {
        L::load(p, m)
    } else {
        L::loadu(p)
    }
}

/// A store, masked where `M`, plain elsewhere.
#[inline(always)]
pub(super) unsafe fn st<L: Lanes, const M: bool>(p: *mut L::T, m: L::M, v: L::V) {
    if M {
        L::store(p, m, v)
    } else {
        L::storeu(p, v)
    }
}

/// `a + b` in the lanes of `m` where `M`, in every lane elsewhere.
#[inline(always)]
pub(super) unsafe fn add_in<L: Lanes, const M: bool>(m: L::M, a: L::V, b: L::V) -> L::V {
    if M {
        L::add_in(m, a, b)
    } else {
        L::vadd(a, b)
    }
}

/// `a - b` in the lanes of `m` where `M`, in every lane elsewhere.
#[inline(always)]
pub(super) unsafe fn sub_in<L: Lanes, const M: bool>(m: L::M, a: L::V, b: L::V) -> L::V {
    if M {
        L::sub_in(m, a, b)
    } else {
        L::vsub(a, b)
    }
}
