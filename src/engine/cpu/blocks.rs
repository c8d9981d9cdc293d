//! The pieces of a step on several threads: each block's mutable view of the arrays, and
//! the halo a block's first row takes from the row above (see [`super::rows`]).

use std::ops::Range;

use super::lines::Lines;
use super::rows::{bond_run, per_bond, sub_from, Block, Consts, Forces, Halo, Shared};
use crate::lattice::Orientation;
use crate::real::Real;

/// The halo of the block starting at row `e` (>= 1), from the state at the start of the
/// step (read only): rows `e - 1` and `e` drifted as [`super::row_kicks::kick_drift_row`]
/// drifts them (or as they are, with [`Shared::drifted`]), and row `e - 1`'s bond forces
/// on row `e` as [`super::rows::row_bonds`] adds them to the cleared row. Limits are read, not written: a bond that breaks now
/// acts as broken either way.
pub(super) fn halo<T: Real>(
    sh: &Shared<T>,
    e: usize,
    [u, v, f]: [[&[T]; 2]; 3],
    limit: &[T],
    scratch: &mut [Vec<T>; 3],
) -> Halo<T> {
    let nx = sh.l.nx;
    let ny = sh.l.ny;
    let drifted = |row: usize, c: usize| -> Vec<T> {
        (row * nx..(row + 1) * nx)
            .map(|p| {
                if sh.drifted {
                    return u[c][p]; // drifted at the end of the last step
                }
                if sh.held.site(p - row * nx, row, nx, ny) {
                    return T::ZERO;
                }
                if let Some(g) = sh.grip.as_ref().filter(|g| g.axis == c) {
                    let i = p - row * nx;
                    if let Some((_, which)) = g.in_row(row).find(|&(k, _)| k == i) {
                        return g.u_at(row, i, which);
                    }
                }
                let v = v[c][p] + sh.h * f[c][p];
                u[c][p] + sh.dt * v
            })
            .collect()
    };
    let (below_x, below_y) = (drifted(e - 1, 0), drifted(e - 1, 1));
    let mut h = Halo {
        fx: vec![T::ZERO; nx],
        fy: vec![T::ZERO; nx],
        ux: drifted(e, 0),
        uy: drifted(e, 1),
    };
    let l = sh.l;
    for run in &l.runs[sh.row_runs[e - 1].clone()] {
        if run.orientation == Orientation::Deg0 {
            continue; // within row e - 1
        }
        let (b0, len) = (run.first_bond as usize, run.len as usize);
        let p = run.p0 as usize - (e - 1) * nx;
        let q = run.q0() - e * nx;
        let r = l.reference_vector(run.orientation);
        let r = [T::from_f64(r[0]), T::from_f64(r[1])];
        let bonds = b0..b0 + len;
        let [sx, sy, se] = scratch;
        let (sx, sy, se) = (&mut sx[..len], &mut sy[..len], &mut se[..len]);
        let u = [&below_x[p..], &below_y[p..], &h.ux[q..], &h.uy[q..]];
        let limit = &limit[bonds.clone()];
        match &sh.bonds.consts {
            Consts::Uniform(k) => bond_run::<T, false>(r, u, k, limit, sx, sy, se),
            c @ Consts::PerBond { .. } => {
                bond_run::<T, false>(r, u, &per_bond(c, bonds), limit, sx, sy, se)
            }
        };
        sub_from(&mut h.fx[q..q + len], sx);
        sub_from(&mut h.fy[q..q + len], sy);
    }
    h
}

/// The blocks' mutable views of the particle arrays (`u`, `v`, `f`, x and y) and break
/// states, and with `rings` (one per block) each block's ring of forces ([`Forces`]).
pub(super) fn split_blocks<'a, T: Real>(
    blocks: &[Range<usize>],
    sh: &Shared<T>,
    arrays: [&'a mut [T]; 6],
    limit: &'a mut [T],
    break_step: &'a mut [u32],
    rings: Option<&'a mut [[Lines<T>; 2]]>,
) -> Vec<Block<'a, T>> {
    let mut rings = rings.map(|r| r.iter_mut());
    let nx = sh.l.nx;
    let first_bond = |j: usize| {
        sh.row_runs
            .get(j)
            .map_or(sh.l.n_bonds(), |r| sh.l.runs[r.start].first_bond as usize)
    };
    let mut rest = arrays;
    let mut bonds_rest = break_step;
    let mut limits_rest = limit;
    let mut out = Vec::with_capacity(blocks.len());
    for rows in blocks {
        let n = rows.len() * nx;
        let mut mine: [&mut [T]; 6] = Default::default();
        for (m, r) in mine.iter_mut().zip(rest.iter_mut()) {
            let (a, b) = std::mem::take(r).split_at_mut(n);
            *m = a;
            *r = b;
        }
        let nb = first_bond(rows.end) - first_bond(rows.start);
        let (bs, more) = std::mem::take(&mut bonds_rest).split_at_mut(nb);
        bonds_rest = more;
        let (lim, more) = std::mem::take(&mut limits_rest).split_at_mut(nb);
        limits_rest = more;
        let [ux, uy, vx, vy, fx, fy] = mine;
        let ring = rings.as_mut().map(|r| {
            let [x, y] = r.next().expect("a ring for each block");
            [&mut x[..], &mut y[..]]
        });
        out.push(Block {
            rows: rows.clone(),
            base: rows.start * nx,
            first_bond: first_bond(rows.start),
            ux,
            uy,
            vx,
            vy,
            f: Forces {
                fx,
                fy,
                base: rows.start * nx,
                ring,
            },
            limit: lim,
            break_step: bs,
        });
    }
    out
}
