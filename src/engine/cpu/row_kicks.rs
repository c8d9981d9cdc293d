//! A row's kicks and drift in the one-pass step ([`super::rows`]): the first half kick and
//! drift before its bonds, the second half kick after, and both at once where the step
//! drifts ahead.

use super::forces::KickWith;
use super::rows::{Block, Shared};
use super::runs::{kick, kick_drift, kicks_drift};
use crate::real::Real;

/// Row `j`'s second half kick, then the next step's first half kick and drift
/// ([`kick_drift_row`]): the values of the two in one pass where nothing acts between
/// the kicks but stopping held particles, whose values the drift's end sets to 0 anyway.
/// Nothing else reads row `j` in between: rows `j - 1` and `j` have made their bonds.
#[inline(always)]
pub(super) fn drift_ahead<T: Real>(sh: &Shared<T>, blk: &mut Block<T>, j: usize) {
    let nx = sh.l.nx;
    let r = (j * nx - blk.base)..((j + 1) * nx - blk.base);
    // The engine never drifts ahead into a step with other grips, or before an observation.
    debug_assert!(sh.grip.is_none() && !sh.energy);
    let [fx, fy] = blk.f.now(j, nx);
    if sh.damping.is_some() {
        kick_row(sh.wide, &mut blk.vx[r.clone()], fx, sh.h);
        kick_row(sh.wide, &mut blk.vy[r.clone()], fy, sh.h);
        after_kick(sh, j, &mut blk.vx[r.clone()], &mut blk.vy[r]);
        return kick_drift_row(sh, blk, j, KickWith::Now);
    }
    for (v, u, f) in [
        (&mut blk.vx, &mut blk.ux, fx),
        (&mut blk.vy, &mut blk.uy, fy),
    ] {
        let (v, u) = (&mut v[r.clone()], &mut u[r.clone()]);
        kicks_drift_row(sh.wide, [v, u, f], sh.h, sh.dt);
    }
    if sh.held.any() {
        let held = sh.held.in_row(j, sh.l.ny);
        for a in [&mut blk.ux, &mut blk.uy, &mut blk.vx, &mut blk.vy] {
            held.zero(&mut a[r.clone()], T::ZERO);
        }
    }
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
    // The AVX-512 kernel clears the forces as it goes; held particles and grips below
    // read no force.
    let cleared = wide_kick_drift(sh.wide, [vx, ux, &mut *fx], sh.h, sh.dt)
        && wide_kick_drift(sh.wide, [vy, uy, &mut *fy], sh.h, sh.dt);
    if !cleared {
        kick_drift(vx, ux, fx, sh.h, sh.dt);
        kick_drift(vy, uy, fy, sh.h, sh.dt);
        fx.fill(T::ZERO);
        fy.fill(T::ZERO);
    }
    if sh.held.any() {
        let held = sh.held.in_row(j, sh.l.ny);
        for a in [&mut blk.ux, &mut blk.uy, &mut blk.vx, &mut blk.vy] {
            held.zero(&mut a[r.clone()], T::ZERO);
        }
    }
    if let Some(g) = &sh.grip {
        let (u, v) = if g.axis == 0 {
            (&mut blk.ux, &mut blk.vx)
        } else {
            (&mut blk.uy, &mut blk.vy)
        };
        g.hold(j, &mut u[r.clone()], &mut v[r.clone()]);
    }
}

/// [`kick_drift`] of `[v, u, f]` by the AVX-512 kernel, which also clears `f`, where
/// `wide` (the CPU has it); false, untouched, elsewhere.
#[inline(always)]
fn wide_kick_drift<T: Real>(wide: bool, [v, u, f]: [&mut [T]; 3], h: T, dt: T) -> bool {
    #[cfg(target_arch = "x86_64")]
    if wide {
        // SAFETY: `wide` says the CPU has AVX-512; engines compute in f32 or f64.
        unsafe { super::wide::kick_drift_clear(v, u, f, h, dt) };
        return true;
    }
    let _ = (wide, v, u, f, h, dt);
    false
}

/// [`kicks_drift`] of `[v, u, f]` (and `f` cleared): the AVX-512 kernel where `wide`.
#[inline(always)]
fn kicks_drift_row<T: Real>(wide: bool, [v, u, f]: [&mut [T]; 3], h: T, dt: T) {
    #[cfg(target_arch = "x86_64")]
    if wide {
        // SAFETY: as in wide_kick_drift.
        return unsafe { super::wide::kicks_drift_clear(v, u, f, h, dt) };
    }
    let _ = wide;
    kicks_drift(v, u, f, h, dt);
    f.fill(T::ZERO);
}

/// `v += h f` over a row: the AVX-512 kernel where `wide`, else [`kick`].
#[inline(always)]
pub(super) fn kick_row<T: Real>(wide: bool, v: &mut [T], f: &[T], h: T) {
    #[cfg(target_arch = "x86_64")]
    if wide {
        // SAFETY: as in wide_kick_drift.
        return unsafe { super::wide::kick(v, f, h) };
    }
    let _ = wide;
    kick(v, f, h)
}
