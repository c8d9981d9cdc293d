//! The observation's f64 sums of a row in vector registers: [`super::super::runs`]'
//! `ordered_sum` and `squares_sum`, whose sixteen lanes are two AVX-512 registers of
//! eight f64 (or four AVX2 registers of four), added in the same order (term `i` into
//! lane `i % 16`, then strides 8, 4, 2, 1), so the same numbers bit for bit. The scalar
//! loops took a tenth of a run's time on the steps before an observation.

use std::any::TypeId;
use std::arch::x86_64::*;

use crate::real::Real;

/// `sum(x)` in f64, in `ordered_sum`'s order.
///
/// # Safety
/// The CPU must have AVX-512 F, and `T` must be `f32` or `f64`.
#[inline]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
pub(in crate::engine::cpu) unsafe fn ordered_sum<T: Real>(x: &[T]) -> f64 {
    let p = x.as_ptr();
    lanes_sum(x.len(), |i, m| eight::<T>(p.add(i), m))
}

/// `sum(a^2 + b^2)` in f64, in `squares_sum`'s order.
///
/// # Safety
/// As [`ordered_sum`].
#[inline]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
pub(in crate::engine::cpu) unsafe fn squares_sum<T: Real>(a: &[T], b: &[T]) -> f64 {
    let b = &b[..a.len()];
    let (pa, pb) = (a.as_ptr(), b.as_ptr());
    lanes_sum(a.len(), |i, m| {
        let (x, y) = (eight::<T>(pa.add(i), m), eight::<T>(pb.add(i), m));
        _mm512_add_pd(_mm512_mul_pd(x, x), _mm512_mul_pd(y, y))
    })
}

/// The values at `p` of the lanes in `m` (of eight) as f64, zero elsewhere (not read).
#[inline(always)]
unsafe fn eight<T: 'static>(p: *const T, m: u8) -> __m512d {
    if TypeId::of::<T>() == TypeId::of::<f32>() {
        _mm512_cvtps_pd(_mm256_maskz_loadu_ps(m, p as *const f32))
    } else {
        assert!(TypeId::of::<T>() == TypeId::of::<f64>());
        _mm512_maskz_loadu_pd(m, p as *const f64)
    }
}

/// `sum(term)` over `0..n` in `runs::lanes_sum`'s order; `term(i, m)` gives terms
/// `i..i + 8` in the lanes of `m`.
#[inline(always)]
unsafe fn lanes_sum(n: usize, term: impl Fn(usize, u8) -> __m512d) -> f64 {
    // Lanes 0-7 and 8-15 of the scalar sum's sixteen.
    let (mut lo, mut hi) = (_mm512_setzero_pd(), _mm512_setzero_pd());
    let full = n - n % 16;
    let mut i = 0;
    while i < full {
        lo = _mm512_add_pd(lo, term(i, 0xff));
        hi = _mm512_add_pd(hi, term(i + 8, 0xff));
        i += 16;
    }
    // The rest into the first lanes; lanes past the end keep their sums as they are.
    let rest = n - full;
    let m = |k: usize| (((1u32 << k.min(8)) - 1) & 0xff) as u8;
    if rest > 0 {
        lo = _mm512_mask_add_pd(lo, m(rest), lo, term(i, m(rest)));
    }
    if rest > 8 {
        hi = _mm512_mask_add_pd(hi, m(rest - 8), hi, term(i + 8, m(rest - 8)));
    }
    let s8 = _mm512_add_pd(lo, hi);
    let s4 = _mm256_add_pd(_mm512_castpd512_pd256(s8), _mm512_extractf64x4_pd::<1>(s8));
    let s2 = _mm_add_pd(_mm256_castpd256_pd128(s4), _mm256_extractf128_pd::<1>(s4));
    _mm_cvtsd_f64(s2) + _mm_cvtsd_f64(_mm_unpackhi_pd(s2, s2))
}

/// [`ordered_sum`] in AVX2 registers: the sixteen lanes are four registers of four f64.
///
/// # Safety
/// The CPU must have AVX2, and `T` must be `f32` or `f64`.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(in crate::engine::cpu) unsafe fn ordered_sum_ymm<T: Real>(x: &[T]) -> f64 {
    let p = x.as_ptr();
    lanes_sum_ymm(x.len(), |i, m| four::<T>(p.add(i), m))
}

/// [`squares_sum`] in AVX2 registers.
///
/// # Safety
/// As [`ordered_sum_ymm`].
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(in crate::engine::cpu) unsafe fn squares_sum_ymm<T: Real>(a: &[T], b: &[T]) -> f64 {
    let b = &b[..a.len()];
    let (pa, pb) = (a.as_ptr(), b.as_ptr());
    lanes_sum_ymm(a.len(), |i, m| {
        let (x, y) = (four::<T>(pa.add(i), m), four::<T>(pb.add(i), m));
        _mm256_add_pd(_mm256_mul_pd(x, x), _mm256_mul_pd(y, y))
    })
}

/// The values at `p` of the lanes in `m` (of four, all-ones lanes) as f64, zero elsewhere
/// (not read).
#[inline(always)]
unsafe fn four<T: 'static>(p: *const T, m: __m256i) -> __m256d {
    if TypeId::of::<T>() == TypeId::of::<f32>() {
        // The four f32 lanes' masks are the low halves of the f64 lanes' (all ones).
        let m32 = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(
            m,
            _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6),
        ));
        _mm256_cvtps_pd(_mm_maskload_ps(p as *const f32, m32))
    } else {
        assert!(TypeId::of::<T>() == TypeId::of::<f64>());
        _mm256_maskload_pd(p as *const f64, m)
    }
}

/// [`lanes_sum`] in AVX2 registers; `term(i, m)` gives terms `i..i + 4` in the lanes of
/// `m`.
#[inline(always)]
unsafe fn lanes_sum_ymm(n: usize, term: impl Fn(usize, __m256i) -> __m256d) -> f64 {
    // Lanes 0-3, 4-7, 8-11 and 12-15 of the scalar sum's sixteen.
    let mut acc = [_mm256_setzero_pd(); 4];
    let all = _mm256_set1_epi64x(-1);
    let full = n - n % 16;
    let mut i = 0;
    while i < full {
        for (k, a) in acc.iter_mut().enumerate() {
            *a = _mm256_add_pd(*a, term(i + 4 * k, all));
        }
        i += 16;
    }
    // The rest into the first lanes; lanes past the end keep their sums as they are.
    let rest = n - full;
    let lane = _mm256_setr_epi64x(0, 1, 2, 3);
    for (k, a) in acc.iter_mut().enumerate() {
        if rest > 4 * k {
            let m = _mm256_cmpgt_epi64(_mm256_set1_epi64x((rest - 4 * k) as i64), lane);
            *a = _mm256_blendv_pd(
                *a,
                _mm256_add_pd(*a, term(i + 4 * k, m)),
                _mm256_castsi256_pd(m),
            );
        }
    }
    let s8 = [_mm256_add_pd(acc[0], acc[2]), _mm256_add_pd(acc[1], acc[3])];
    let s4 = _mm256_add_pd(s8[0], s8[1]);
    let s2 = _mm_add_pd(_mm256_castpd256_pd128(s4), _mm256_extractf128_pd::<1>(s4));
    _mm_cvtsd_f64(s2) + _mm_cvtsd_f64(_mm_unpackhi_pd(s2, s2))
}
