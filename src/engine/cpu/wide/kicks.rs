//! The half kicks and the drift of a row in AVX-512 or AVX2 registers, the row's end in
//! masked lanes: the operations of [`super::super::runs::kick`] and `kick_drift`.

use std::any::TypeId;

use super::super::simd::Width;
use super::for_precision;
use super::lanes::{lanes_in, ld, st, Lanes, Ymm, Zmm};
use crate::real::Real;

/// `v += h f; u += dt v`, then with `CLEAR` `f = 0`, over a row's slices (the half kick
/// with `f(t_n)`, the drift, and the force cleared for the new positions):
/// [`super::super::runs::kick_drift`]'s operations, in the registers of `w`, with the
/// row's end in masked lanes. With `TWICE`, `v += h f` twice (a step's second half kick
/// and the next step's first): [`super::super::runs::kicks_drift`]'s.
///
/// # Safety
/// The CPU must have `w`'s instructions, and `T` must be `f32` or `f64`.
#[inline(always)]
pub(in crate::engine::cpu) unsafe fn kick_drift_clear<
    T: Real,
    const TWICE: bool,
    const CLEAR: bool,
>(
    w: Width,
    v: &mut [T],
    u: &mut [T],
    f: &mut [T],
    h: T,
    dt: T,
) {
    match w {
        Width::Zmm => kick_drift_zmm::<T, TWICE, CLEAR>(v, u, f, h, dt),
        Width::Ymm => kick_drift_ymm::<T, TWICE, CLEAR>(v, u, f, h, dt),
    }
}

/// `kick_drift_lanes` for `T`'s registers `$w`.
macro_rules! kick_drift_in {
    ($w:ident, $v:ident, $u:ident, $f:ident, $h:ident, $dt:ident) => {
        for_precision!(T, $w, |L| {
            let (h, dt) = (
                <L as Lanes>::T::from_f64($h.to_f64()),
                <L as Lanes>::T::from_f64($dt.to_f64()),
            );
            kick_drift_lanes::<L, TWICE, CLEAR>(cast($v), cast($u), cast($f), h, dt)
        })
    };
}

/// [`kick_drift_clear`] in AVX-512 registers.
#[inline]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
unsafe fn kick_drift_zmm<T: Real, const TWICE: bool, const CLEAR: bool>(
    v: &mut [T],
    u: &mut [T],
    f: &mut [T],
    h: T,
    dt: T,
) {
    kick_drift_in!(Zmm, v, u, f, h, dt)
}

/// [`kick_drift_clear`] in AVX2 registers.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn kick_drift_ymm<T: Real, const TWICE: bool, const CLEAR: bool>(
    v: &mut [T],
    u: &mut [T],
    f: &mut [T],
    h: T,
    dt: T,
) {
    kick_drift_in!(Ymm, v, u, f, h, dt)
}

/// `v += h f` over a row's slices: [`super::super::runs::kick`]'s operations, in the
/// registers of `w`, with the row's end in masked lanes.
///
/// # Safety
/// As [`kick_drift_clear`].
#[inline(always)]
pub(in crate::engine::cpu) unsafe fn kick<T: Real>(w: Width, v: &mut [T], f: &[T], h: T) {
    match w {
        Width::Zmm => kick_zmm(v, f, h),
        Width::Ymm => kick_ymm(v, f, h),
    }
}

/// [`kick`] in AVX-512 registers.
#[inline]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
unsafe fn kick_zmm<T: Real>(v: &mut [T], f: &[T], h: T) {
    for_precision!(T, Zmm, |L| kick_lanes::<L>(
        cast(v),
        cast_ref(f),
        <L as Lanes>::T::from_f64(h.to_f64())
    ))
}

/// [`kick`] in AVX2 registers.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn kick_ymm<T: Real>(v: &mut [T], f: &[T], h: T) {
    for_precision!(T, Ymm, |L| kick_lanes::<L>(
        cast(v),
        cast_ref(f),
        <L as Lanes>::T::from_f64(h.to_f64())
    ))
}

/// `x` as a slice of `U`, which is `T` (engines compute in f32 or f64).
#[inline(always)]
unsafe fn cast<T: 'static, U: 'static>(x: &mut [T]) -> &mut [U] {
    assert!(TypeId::of::<T>() == TypeId::of::<U>());
    // SAFETY: the same type.
    &mut *(x as *mut [T] as *mut [U])
}

/// [`cast`] of a shared slice.
#[inline(always)]
unsafe fn cast_ref<T: 'static, U: 'static>(x: &[T]) -> &[U] {
    assert!(TypeId::of::<T>() == TypeId::of::<U>());
    // SAFETY: the same type.
    &*(x as *const [T] as *const [U])
}

/// [`kick_drift_clear`] in lanes of `L`, inlined into its copy for `L`'s instructions.
#[inline(always)]
unsafe fn kick_drift_lanes<L: Lanes, const TWICE: bool, const CLEAR: bool>(
    v: &mut [L::T],
    u: &mut [L::T],
    f: &mut [L::T],
    h: L::T,
    dt: L::T,
) {
    let len = v.len();
    assert!(u.len() == len && f.len() == len);
    let (hv, dtv, zero) = (L::splat(h), L::splat(dt), L::splat(<L::T as Real>::ZERO));
    let (pv, pu, pf) = (v.as_mut_ptr(), u.as_mut_ptr(), f.as_mut_ptr());
    #[inline(always)]
    unsafe fn at<L: Lanes, const M: bool, const TWICE: bool, const CLEAR: bool>(
        p: [*mut L::T; 3],
        m: L::M,
        [h, dt, zero]: [L::V; 3],
    ) {
        let hf = L::vmul(h, ld::<L, M>(p[2], m));
        let mut nv = L::vadd(ld::<L, M>(p[0], m), hf);
        if TWICE {
            nv = L::vadd(nv, hf);
        }
        st::<L, M>(p[0], m, nv);
        st::<L, M>(p[1], m, L::vadd(ld::<L, M>(p[1], m), L::vmul(dt, nv)));
        if CLEAR {
            st::<L, M>(p[2], m, zero);
        }
    }
    let mut i = 0;
    while i + L::N <= len {
        at::<L, false, TWICE, CLEAR>([pv.add(i), pu.add(i), pf.add(i)], L::all(), [hv, dtv, zero]);
        i += L::N;
    }
    if i < len && L::MASKED_TAILS {
        let m = L::mask(lanes_in(L::N, i, 0, len));
        at::<L, true, TWICE, CLEAR>([pv.add(i), pu.add(i), pf.add(i)], m, [hv, dtv, zero]);
    } else {
        // The same operations, lane by lane.
        for k in i..len {
            let hf = h * f[k];
            let mut nv = v[k] + hf;
            if TWICE {
                nv += hf;
            }
            v[k] = nv;
            u[k] += dt * nv;
            if CLEAR {
                f[k] = <L::T as Real>::ZERO;
            }
        }
    }
}

/// [`kick`] in lanes of `L`, inlined into its copy for `L`'s instructions.
#[inline(always)]
unsafe fn kick_lanes<L: Lanes>(v: &mut [L::T], f: &[L::T], h: L::T) {
    let len = v.len();
    assert!(f.len() == len);
    let hv = L::splat(h);
    let (pv, pf) = (v.as_mut_ptr(), f.as_ptr());
    #[inline(always)]
    unsafe fn at<L: Lanes, const M: bool>(pv: *mut L::T, pf: *const L::T, m: L::M, h: L::V) {
        st::<L, M>(
            pv,
            m,
            L::vadd(ld::<L, M>(pv, m), L::vmul(h, ld::<L, M>(pf, m))),
        );
    }
    let mut i = 0;
    while i + L::N <= len {
        at::<L, false>(pv.add(i), pf.add(i), L::all(), hv);
        i += L::N;
    }
    if i < len && L::MASKED_TAILS {
        at::<L, true>(pv.add(i), pf.add(i), L::mask(lanes_in(L::N, i, 0, len)), hv);
    } else {
        for k in i..len {
            v[k] += h * f[k];
        }
    }
}
