//! One vector register of an engine's precision and the operations the row kernel uses,
//! each one IEEE operation per lane, as the scalar code's: AVX-512's (`super::zmm`) or
//! AVX2's (`super::ymm`).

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
    /// `runs::ordered_sum(x)`, the same sum in registers of this width (`super::sums`).
    unsafe fn ordered_sum(x: &[Self::T]) -> f64;
}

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
