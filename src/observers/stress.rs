//! Per-particle virial stress, in f64 from an engine's [`State`].

use crate::engine::{State, INTACT};
use crate::model::bond_law::{force_coefficient, strain_measure};
use crate::model::breaks::acts;
use crate::sample::Sample;

/// Virial stress `[sxx, syy, sxy]` of every particle, Pa, tension positive:
/// `sigma_i = (1 / Omega) sum_bonds 1/2 F_i (x) d_ij`, with `Omega = (sqrt 3 / 2) r0^2 * r0`
/// the volume a particle stands for (the sample is `r0` thick). Each bond gives half to
/// each end; broken bonds count only in compression, as in the engines.
pub fn particle_virial(sample: &Sample, state: &State, break_steps: &[u32]) -> Vec<[f64; 3]> {
    let l = &sample.lattice;
    let micro = &sample.microstructure;
    let omega = 3f64.sqrt() / 2.0 * l.spacing.powi(3);
    let consts: Vec<_> = micro
        .classes
        .iter()
        .map(|c| c.constants::<f64>(l.spacing, sample.breaking))
        .collect();
    let mut s = vec![[0.0; 3]; l.n_particles()];
    for (b, bond) in l.bonds.iter().enumerate() {
        let c = &consts[micro.bond_class[b] as usize];
        let (p, q) = (bond.p as usize, bond.q as usize);
        let r = l.reference_vector(bond.orientation);
        let (dx, dy) = (state.ux[q] - state.ux[p], state.uy[q] - state.uy[p]);
        let eps = strain_measure(r[0], r[1], dx, dy, c.eps0, c.inv_r0sq);
        if !acts(break_steps[b] != INTACT, eps) {
            continue;
        }
        let k = force_coefficient(eps, c.k12);
        let d = [r[0] + dx, r[1] + dy];
        // Force on p is k d; on q it is -k d with d_qp = -d: both give k d (x) d.
        let w = 0.5 * k / omega;
        for i in [p, q] {
            s[i][0] += w * d[0] * d[0];
            s[i][1] += w * d[1] * d[1];
            s[i][2] += w * d[0] * d[1];
        }
    }
    s
}
