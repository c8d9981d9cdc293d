//! One row's share of the fused step's pass, vectorised: its forces from each slot in
//! order, its load, its kicks and drift.

use super::layout::{Consts, PAD};
use crate::engine::cpu::simd_dispatch;
use crate::engine::fcc::drive::damped;
use crate::lattice::fcc::{FCC_NEIGHBOURS, FORWARD_SLOTS};
use crate::model::bond_law::{force_coefficient, strain_measure3};
use crate::real::Real;

/// One row's work in a pass.
pub(super) struct Row<'a, T> {
    pub(super) r: usize,
    pub(super) kind: usize,
    pub(super) u: &'a [T],
    pub(super) limit: &'a [T],
    /// The row's forces, velocities and next displacements (`3 w` each).
    pub(super) f: &'a mut [T],
    pub(super) v: &'a mut [T],
    pub(super) u_next: &'a mut [T],
    /// The row's load, if it has one this step.
    pub(super) load: Option<RowLoad<'a, T>>,
    /// The sphere's contact forces on the row, `(row, i, force)` by `i`.
    pub(super) contact: &'a [(usize, usize, [T; 3])],
    /// `damping dt` and the affine velocities of the row (`3 w`), where damped.
    pub(super) damping: Option<(T, &'a [T])>,
    pub(super) drift: bool,
    /// Whether the whole row is on a fixed face, and its first and its last particle.
    pub(super) held: [bool; 3],
    /// Limits of the bonds found broken.
    pub(super) broke: Vec<u32>,
}

/// The force on each loaded particle, its axis (0 x, 2 z) and the row's loaded `(row, i)`.
pub(super) type RowLoad<'a, T> = (T, usize, &'a [(usize, usize)]);

simd_dispatch! {
    /// [`step_row`] on the widest vector instructions `width` names.
    pub(super) fn step_row_dispatch<T: Real>(c: &Consts<T>, row: &mut Row<'_, T>) = step_row;
}

/// A row's forces over the slots in order, its load, and its kicks and drift.
#[inline(always)]
fn step_row<T: Real>(c: &Consts<T>, row: &mut Row<'_, T>) {
    let (w, n) = (c.shape.w, c.shape.nx);
    let base = row.r * 3 * w + PAD;
    let lim_base = row.r * 6 * w + PAD;
    let (fx, rest) = row.f.split_at_mut(w);
    let (fy, fz) = rest.split_at_mut(w);
    let f = [
        &mut fx[PAD..PAD + n],
        &mut fy[PAD..PAD + n],
        &mut fz[PAD..PAD + n],
    ];
    let [fx, fy, fz] = f;
    fx.fill(T::ZERO);
    fy.fill(T::ZERO);
    fz.fill(T::ZERO);
    let comp = |at: usize| -> [&[T]; 3] { std::array::from_fn(|k| &row.u[at + k * w..][..n]) };
    let p = comp(base);
    let o = &c.offsets[row.kind];
    for s in 0..FCC_NEIGHBOURS {
        let q = comp((base as isize + o.u[s]) as usize);
        let at = (lim_base as isize + o.limit[s]) as usize;
        let lim = &row.limit[at..][..n];
        let any = slot_forces(c, c.vectors[s], p, q, lim, [&mut *fx, &mut *fy, &mut *fz]);
        if any && FORWARD_SLOTS.contains(&s) {
            // Rare: find which (the same numbers as above, without the vector registers).
            for i in 0..n {
                let d = [q[0][i] - p[0][i], q[1][i] - p[1][i], q[2][i] - p[2][i]];
                let eps = strain_measure3(c.vectors[s], d, c.eps0, c.inv_r0sq);
                if eps > lim[i] && lim[i] > T::ZERO {
                    row.broke.push((at + i) as u32);
                }
            }
        }
    }
    if let Some((load, axis, loaded)) = row.load {
        let f = if axis == 0 { &mut *fx } else { &mut *fz };
        for &(_, i) in loaded {
            f[i] += load;
        }
    }
    for &(_, i, fc) in row.contact {
        fx[i] += fc[0];
        fy[i] += fc[1];
        fz[i] += fc[2];
    }
    // A particle of a fixed face feels no force: at rest from the start, it never moves.
    let [whole, first, last] = row.held;
    for f in [&mut *fx, &mut *fy, &mut *fz] {
        if whole {
            f.fill(T::ZERO);
        }
        if first {
            f[0] = T::ZERO;
        }
        if last {
            f[n - 1] = T::ZERO;
        }
    }
    let (h, dt) = (c.h, c.dt);
    for (k, f) in [&*fx, &*fy, &*fz].into_iter().enumerate() {
        let v = &mut row.v[k * w + PAD..][..n];
        let u = &row.u[base + k * w..][..n];
        let un = &mut row.u_next[k * w + PAD..][..n];
        match (row.drift, row.damping) {
            (true, None) => {
                for i in 0..n {
                    let vi = v[i] + h * f[i];
                    let vi = vi + h * f[i];
                    v[i] = vi;
                    un[i] = u[i] + dt * vi;
                }
            }
            (false, None) => {
                for i in 0..n {
                    v[i] += h * f[i];
                }
            }
            // Damping between the closing half kick and the next opening one.
            (true, Some((cd, a))) => {
                let a = &a[k * w + PAD..][..n];
                for i in 0..n {
                    let vi = damped(v[i] + h * f[i], cd, a[i]);
                    let vi = vi + h * f[i];
                    v[i] = vi;
                    un[i] = u[i] + dt * vi;
                }
            }
            (false, Some((cd, a))) => {
                let a = &a[k * w + PAD..][..n];
                for i in 0..n {
                    v[i] = damped(v[i] + h * f[i], cd, a[i]);
                }
            }
        }
    }
}

/// Adds one slot's bond forces to a row; whether any intact bond went past its limit.
#[inline(always)]
fn slot_forces<T: Real>(
    c: &Consts<T>,
    r: [T; 3],
    p: [&[T]; 3],
    q: [&[T]; 3],
    lim: &[T],
    f: [&mut [T]; 3],
) -> bool {
    let n = lim.len();
    let ([px, py, pz], [qx, qy, qz]) = (p.map(|x| &x[..n]), q.map(|x| &x[..n]));
    let [fx, fy, fz] = f.map(|x| &mut x[..n]);
    let mut any = false;
    for i in 0..n {
        let d = [qx[i] - px[i], qy[i] - py[i], qz[i] - pz[i]];
        let eps = strain_measure3(r, d, c.eps0, c.inv_r0sq);
        let l = lim[i];
        let coef = force_coefficient(eps, c.k12);
        let k = if eps > l { T::ZERO } else { coef };
        // Where the block ends nothing is added (not even a zero: the reference step
        // skips the slot, and -0 + 0 would not be -0).
        let present = l >= T::ZERO;
        let (tx, ty, tz) = (
            fx[i] + k * (r[0] + d[0]),
            fy[i] + k * (r[1] + d[1]),
            fz[i] + k * (r[2] + d[2]),
        );
        fx[i] = if present { tx } else { fx[i] };
        fy[i] = if present { ty } else { fy[i] };
        fz[i] = if present { tz } else { fz[i] };
        any |= eps > l && l > T::ZERO;
    }
    any
}
