//! Bonds that break in a step: the break test, and recording a run's new breaks (rare:
//! the streaming loops only count them).

use std::ops::Range;

use super::rows::{per_bond, Consts, RunConsts, Shared};
use crate::lattice::BondRun;
use crate::model::bond_law::strain_measure;
use crate::model::BrokenCounts;
use crate::real::Real;

/// Records the bonds of `run` that broke in [`super::runs::bond_run`] ([`record_breaks`]), given its
/// ends' displacements `u` and its limits and break states.
pub(super) fn record_run_breaks<T: Real>(
    sh: &Shared<T>,
    run: &BondRun,
    u: [&[T]; 4],
    limit: &mut [T],
    states: &mut [u32],
    broken: &mut BrokenCounts,
) {
    let r = sh.l.reference_vector(run.orientation);
    let r = [T::from_f64(r[0]), T::from_f64(r[1])];
    let bonds = run.first_bond as usize..(run.first_bond + run.len) as usize;
    match &sh.bonds.consts {
        Consts::Uniform(k) => record_breaks(sh, r, u, k, limit, states, bonds, broken),
        c @ Consts::PerBond { .. } => {
            let k = per_bond(c, bonds.clone());
            record_breaks(sh, r, u, &k, limit, states, bonds, broken)
        }
    }
}

/// Records the bonds of a run that broke in [`super::runs::bond_run`] (the same strains, computed
/// again): their break step, a limit of 0, and the counts. Rare: a run with new breaks.
#[cold]
#[allow(clippy::too_many_arguments)]
fn record_breaks<T: Real>(
    sh: &Shared<T>,
    r: [T; 2],
    u: [&[T]; 4],
    k: &impl RunConsts<T>,
    limit: &mut [T],
    states: &mut [u32],
    bonds: Range<usize>,
    broken: &mut BrokenCounts,
) {
    for (t, b) in bonds.enumerate() {
        let [_, inv_r0sq, eps0, _] = k.at(t);
        let eps = strain_measure(
            r[0],
            r[1],
            u[2][t] - u[0][t],
            u[3][t] - u[1][t],
            eps0,
            inv_r0sq,
        );
        if breaks_now(eps, limit[t]) {
            limit[t] = T::ZERO;
            states[t] = sh.step;
            let kind = sh.class_kinds[sh.bond_class[b] as usize];
            broken.add(kind, sh.l.bonds[b].orientation as usize);
        }
    }
}

/// Whether an intact bond (limit > 0) breaks at strain `eps`: past its limit.
#[inline(always)]
pub(super) fn breaks_now<T: Real>(eps: T, limit: T) -> bool {
    eps > limit && limit > T::ZERO
}
