//! The pieces of a step on several threads: each block's mutable view of the arrays, and
//! the halo a block's first row takes from the row above (see [`super::rows`]).

use std::ops::Range;

use super::lines::Lines;
use super::rows::{bond_run, per_bond, sub_from, Block, Consts, Forces, Halo, Shared};
use super::wavefront::step_block_pass_simd;
use crate::lattice::Orientation;
use crate::real::Real;

/// The halo of the block starting at row `e` (>= 1), from the state at the start of the
/// step (read only): rows `e - 1` and `e` drifted as [`super::row_kicks::kick_drift_row`]
/// drifts them (or as they are, with [`Shared::drifted`]), and row `e - 1`'s bond forces
/// on row `e` as [`super::rows::row_bonds`] adds them to the cleared row. Limits are read,
/// not written: a bond that breaks now acts as broken either way. The arrays start at
/// particle `base` and `limit` at bond `bond_base` (both 0 for the engine's arrays).
pub(super) fn halo<T: Real>(
    sh: &Shared<T>,
    e: usize,
    [u, v, f]: [[&[T]; 2]; 3],
    limit: &[T],
    (base, bond_base): (usize, usize),
    scratch: &mut [Vec<T>; 3],
) -> Halo<T> {
    let nx = sh.l.nx;
    let ny = sh.l.ny;
    let drifted = |row: usize, c: usize| -> Vec<T> {
        (row * nx..(row + 1) * nx)
            .map(|q| {
                let p = q - base;
                if sh.drifted {
                    return u[c][p]; // drifted at the end of the last step
                }
                if sh.held.site(q - row * nx, row, nx, ny) {
                    return T::ZERO;
                }
                if let Some(g) = sh.grip.as_ref().filter(|g| g.axis == c) {
                    let i = q - row * nx;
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
        let limit = &limit[b0 - bond_base..b0 - bond_base + len];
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

/// The engine's state as a step starts, read only: `u`, `v` and `f` (x and y), the bonds'
/// limits and break steps.
pub(super) type StepState<'a, T> = ([[&'a [T]; 2]; 3], &'a [T], &'a [u32]);

/// The halo of the block starting at row `e` (>= 1) for the last of the steps `sh` of a
/// pass (`cpu/wavefront.rs`), from the state at the start of the first (read only): the
/// steps before it made on copies of rows `e - s - 1` to `e + s - 1` (`s` of them), which
/// leave rows `e - 1` and `e` as they leave them in the engine's arrays, then [`halo`] of
/// those. The copies' first row lacks the forces of the row above, and their last row's
/// bonds see the row after it as it starts; each step spreads those errors by a row,
/// which keeps them off rows `e - 1` and `e`.
pub(super) fn halo_after<T: Real>(
    sh: &[&Shared<T>],
    e: usize,
    (uvf, limit, break_step): StepState<'_, T>,
    scratch: &mut [Vec<T>; 3],
) -> Halo<T> {
    let (s, l) = (sh.len() - 1, sh[0].l);
    let nx = l.nx;
    let rows = e.saturating_sub(s + 1)..(e + s).min(l.ny);
    let first_bond = |j| first_bond(sh[0], j);
    let (p, b) = (
        rows.start * nx..rows.end * nx,
        first_bond(rows.start)..first_bond(rows.end),
    );
    let [[ux, uy], [vx, vy], [fx, fy]] = uvf.map(|c| c.map(|a| a[p.clone()].to_vec()));
    let (mut ux, mut uy, mut vx, mut vy, mut fx, mut fy) = (ux, uy, vx, vy, fx, fy);
    let (mut lim, mut bs) = (limit[b.clone()].to_vec(), break_step[b.clone()].to_vec());
    let mut rings = super::forces::rings::<T>(nx, s);
    let (first_ring, later) = rings.split_first_mut().expect("a ring per step");
    let mut later: Vec<_> = later
        .iter_mut()
        .map(|[x, y]| Some([&mut x[..], &mut y[..]]))
        .collect();
    let above = (rows.end < l.ny).then(|| halo(sh[0], rows.end, uvf, limit, (0, 0), scratch));
    let [rx, ry] = first_ring;
    let mut blk = Block {
        rows: rows.clone(),
        base: p.start,
        first_bond: b.start,
        ux: &mut ux,
        uy: &mut uy,
        vx: &mut vx,
        vy: &mut vy,
        f: Forces {
            fx: &mut fx,
            fy: &mut fy,
            base: p.start,
            ring: Some([&mut rx[..], &mut ry[..]]),
        },
        limit: &mut lim,
        break_step: &mut bs,
    };
    let none = vec![None; s];
    let next = vec![above.as_ref(); s];
    step_block_pass_simd(&sh[..s], &mut blk, &none, &next, &mut later, scratch);
    let copies = [[&ux[..], &uy[..]], [&vx[..], &vy[..]], [&fx[..], &fy[..]]];
    halo(sh[s], e, copies, &lim, (p.start, b.start), scratch)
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
    let first_bond = |j| first_bond(sh, j);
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

/// The first bond of row `j`'s runs (all bonds for `j` past the last row).
fn first_bond<T>(sh: &Shared<T>, j: usize) -> usize {
    sh.row_runs
        .get(j)
        .map_or(sh.l.n_bonds(), |r| sh.l.runs[r.start].first_bond as usize)
}
