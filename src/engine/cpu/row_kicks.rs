//! A row's kicks and drift in the one-pass step ([`super::rows`]): the first half kick and
//! drift before its bonds, the second half kick after, and both at once where the step
//! drifts ahead.

use super::forces::KickWith;
use super::rows::{wide_row, Block, Shared};
use super::runs::{kick, kick_drift, kicks_drift};
use super::simd::Width;
use crate::real::Real;

/// Row `j`'s second half kick, then the next step's first half kick and drift
/// ([`kick_drift_row`]): the values of the two in one pass where nothing acts between
/// the kicks but stopping held particles, whose values the drift's end sets to 0 anyway.
/// Nothing else reads row `j` in between: rows `j - 1` and `j` have made their bonds.
/// Its forces are cleared unless the row kernel writes the slot whole next.
#[inline(always)]
pub(super) fn drift_ahead<T: Real>(sh: &Shared<T>, blk: &mut Block<T>, j: usize) {
    let nx = sh.l.nx;
    let r = (j * nx - blk.base)..((j + 1) * nx - blk.base);
    // The engine never drifts ahead into a step with other grips, or before an observation.
    debug_assert!(sh.grip.is_none() && !sh.energy);
    // Row j's slot of the ring holds row j + 2's forces next, whose first values the row
    // kernel of row j + 1 writes whole (wide::below): then it is not cleared, one store
    // in three fewer (1.03x on the reference case, bench/RESULTS.md).
    let clear = !wide_row(sh, blk, j + 1);
    let [fx, fy] = blk.f.now(j, nx);
    if sh.damping.is_some() {
        kick_row(sh.wide, &mut blk.vx[r.clone()], fx, sh.h);
        kick_row(sh.wide, &mut blk.vy[r.clone()], fy, sh.h);
        after_kick(sh, j, &mut blk.vx[r.clone()], &mut blk.vy[r]);
        return kick_drift_row(sh, blk, j, KickWith::Now);
    }
    let (vx, ux) = (&mut blk.vx[r.clone()], &mut blk.ux[r.clone()]);
    let (vy, uy) = (&mut blk.vy[r.clone()], &mut blk.uy[r.clone()]);
    if clear {
        kick_drift_clear::<T, true, true>(sh.wide, [&mut *vx, &mut *ux, fx], sh.h, sh.dt);
        kick_drift_clear::<T, true, true>(sh.wide, [&mut *vy, &mut *uy, fy], sh.h, sh.dt);
    } else {
        kick_drift_clear::<T, true, false>(sh.wide, [&mut *vx, &mut *ux, fx], sh.h, sh.dt);
        kick_drift_clear::<T, true, false>(sh.wide, [&mut *vy, &mut *uy, fy], sh.h, sh.dt);
    }
    hold_row(sh, j, [ux, uy, vx, vy]);
}

/// What follows the second half kick of row `j` (its velocities): held particles stopped,
/// damping, the grips' velocity.
#[inline(always)]
pub(super) fn after_kick<T: Real>(sh: &Shared<T>, j: usize, vx: &mut [T], vy: &mut [T]) {
    if sh.held.any() {
        let held = sh.held.in_row(j, sh.l.ny);
        held.zero(vx, T::ZERO);
        held.zero(vy, T::ZERO);
    }
    if let Some(d) = sh.damping {
        d.damp(j, vx, vy);
    }
    if let Some(g) = &sh.grip {
        g.hold_velocity(j, if g.axis == 0 { vx } else { vy });
    }
}

/// Stages 1-2 for row `j`: half kick with its `f(t_n)` (`with`) and drift (held particles
/// stay at rest); then that force is cleared (with a ring and [`KickWith::Start`], the
/// arrays', whose row the ring's zero slot replaces for the new positions' bonds).
#[inline(always)]
pub(super) fn kick_drift_row<T: Real>(
    sh: &Shared<T>,
    blk: &mut Block<T>,
    j: usize,
    with: KickWith,
) {
    let nx = sh.l.nx;
    let r = (j * nx - blk.base)..((j + 1) * nx - blk.base);
    let [fx, fy] = match with {
        KickWith::Start => blk.f.arrays(j, nx),
        KickWith::Now => blk.f.now(j, nx),
    };
    let (vx, ux) = (&mut blk.vx[r.clone()], &mut blk.ux[r.clone()]);
    let (vy, uy) = (&mut blk.vy[r.clone()], &mut blk.uy[r.clone()]);
    kick_drift_clear::<T, false, true>(sh.wide, [&mut *vx, &mut *ux, fx], sh.h, sh.dt);
    kick_drift_clear::<T, false, true>(sh.wide, [&mut *vy, &mut *uy, fy], sh.h, sh.dt);
    hold_row(sh, j, [ux, uy, vx, vy]);
}

/// Row `j`'s held particles and grips where they must be after a drift: the held at
/// rest at 0, the grips at their displacement and velocity.
#[inline(always)]
pub(super) fn hold_row<T: Real>(sh: &Shared<T>, j: usize, [ux, uy, vx, vy]: [&mut [T]; 4]) {
    if sh.held.any() {
        let held = sh.held.in_row(j, sh.l.ny);
        for a in [&mut *ux, &mut *uy, &mut *vx, &mut *vy] {
            held.zero(a, T::ZERO);
        }
    }
    if let Some(g) = &sh.grip {
        let (u, v) = if g.axis == 0 { (ux, vx) } else { (uy, vy) };
        g.hold(j, u, v);
    }
}

/// `v += h f; u += dt v`, then with `CLEAR` `f = 0`, over a row (with `TWICE`, `v += h f`
/// twice: a step's second half kick and the next one's first, [`kicks_drift`]): the
/// vector kernel in the registers of `wide` (where the CPU has AVX-512 or AVX2), else
/// [`kick_drift`].
#[inline(always)]
fn kick_drift_clear<T: Real, const TWICE: bool, const CLEAR: bool>(
    wide: Option<Width>,
    [v, u, f]: [&mut [T]; 3],
    h: T,
    dt: T,
) {
    #[cfg(target_arch = "x86_64")]
    if let Some(w) = wide {
        // SAFETY: `wide` says the CPU has `w`'s instructions; engines compute in f32 or
        // f64.
        return unsafe { super::wide::kick_drift_clear::<T, TWICE, CLEAR>(w, v, u, f, h, dt) };
    }
    let _ = wide;
    if TWICE {
        kicks_drift(v, u, f, h, dt);
    } else {
        kick_drift(v, u, f, h, dt);
    }
    if CLEAR {
        f.fill(T::ZERO);
    }
}

/// `v += h f` over a row: the vector kernel in the registers of `wide`, else [`kick`].
#[inline(always)]
pub(super) fn kick_row<T: Real>(wide: Option<Width>, v: &mut [T], f: &[T], h: T) {
    #[cfg(target_arch = "x86_64")]
    if let Some(w) = wide {
        // SAFETY: as in kick_drift_clear.
        return unsafe { super::wide::kick(w, v, f, h) };
    }
    let _ = wide;
    kick(v, f, h)
}
