//! The CPU step's inner loops over a run of particles or of bonds, written for the
//! compiler to vectorise: kicks, drift, force sums, and one run of bonds' forces.

use super::rows::{breaks_now, RunConsts};
use crate::model::bond_law::{bond_energy, force_coefficient, strain_measure};
use crate::real::Real;

/// `v += h f; u += dt v` over a run.
#[inline(always)]
pub(super) fn kick_drift<T: Real>(v: &mut [T], u: &mut [T], f: &[T], h: T, dt: T) {
    let n = v.len();
    let (u, f) = (&mut u[..n], &f[..n]);
    for i in 0..n {
        v[i] += h * f[i];
        u[i] += dt * v[i];
    }
}

/// `v += h f` over a run.
#[inline(always)]
pub(super) fn kick<T: Real>(v: &mut [T], f: &[T], h: T) {
    for (v, f) in v.iter_mut().zip(f) {
        *v += h * *f;
    }
}

/// `acc += x` over a run.
#[inline(always)]
pub(super) fn add_to<T: Real>(acc: &mut [T], x: &[T]) {
    for (a, x) in acc.iter_mut().zip(x) {
        *a += *x;
    }
}

/// `acc -= x` over a run.
#[inline(always)]
pub(super) fn sub_from<T: Real>(acc: &mut [T], x: &[T]) {
    for (a, x) in acc.iter_mut().zip(x) {
        *a -= *x;
    }
}

/// Force of one run of bonds at the new positions: `out = c d` is the force on each bond's
/// first particle, zero where the bond does not act (`eps > limit`: broken and stretched,
/// or breaking now). Returns how many break now; [`record_breaks`] records them. With
/// `ENERGY`, also each bond's potential energy where it acts (`out_e`).
#[inline(always)]
pub(super) fn bond_run<T: Real, const ENERGY: bool>(
    r: [T; 2],
    u: [&[T]; 4],
    k: &impl RunConsts<T>,
    limit: &[T],
    out_x: &mut [T],
    out_y: &mut [T],
    out_e: &mut [T],
) -> u32 {
    let n = out_x.len();
    let mut newly = 0u32;
    let (uxp, uyp, uxq, uyq) = (&u[0][..n], &u[1][..n], &u[2][..n], &u[3][..n]);
    let (limit, out_y, out_e) = (&limit[..n], &mut out_y[..n], &mut out_e[..n]);
    for t in 0..n {
        let [k12, inv_r0sq, eps0, a] = k.at(t);
        let dx = uxq[t] - uxp[t];
        let dy = uyq[t] - uyp[t];
        let eps = strain_measure(r[0], r[1], dx, dy, eps0, inv_r0sq);
        newly += breaks_now(eps, limit[t]) as u32;
        let c = force_coefficient(eps, k12);
        let c = if eps <= limit[t] { c } else { T::ZERO };
        out_x[t] = c * (r[0] + dx);
        out_y[t] = c * (r[1] + dy);
        if ENERGY {
            let phi = bond_energy(eps, a);
            out_e[t] = if eps <= limit[t] { phi } else { T::ZERO };
        }
    }
    newly
}
