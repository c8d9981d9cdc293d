//! The CPU engine's per-bond arrays and per-stage damping, from a sample (the start of
//! [`super::CpuEngine::new`]).

use super::grips::Damping;
use super::rows::{BondArrays, Consts};
use crate::engine::{initial_break_steps, INTACT};
use crate::model::bond_law::BondConstants;
use crate::real::Real;
use crate::sample::Sample;

/// The bonds' constants (one set when every bond has one class), each bond's limit (its
/// break strain if intact, 0 if pre-broken) and break state.
pub(super) fn bond_arrays<T: Real>(sample: &Sample) -> (BondArrays<T>, Vec<T>, Vec<u32>) {
    let l = &sample.lattice;
    let micro = &sample.microstructure;
    let class_constants: Vec<BondConstants<T>> = micro
        .classes
        .iter()
        .map(|c| c.constants(l.spacing, sample.breaking))
        .collect();
    let each = |f: fn(&BondConstants<T>) -> T| -> Vec<T> {
        micro
            .bond_class
            .iter()
            .map(|&c| f(&class_constants[c as usize]))
            .collect()
    };
    let first = micro.bond_class.first().copied().unwrap_or(0);
    let consts = if micro.bond_class.iter().all(|&c| c == first) {
        let c = &class_constants[first as usize];
        Consts::Uniform([c.k12, c.inv_r0sq, c.eps0, c.a])
    } else {
        Consts::PerBond {
            k12: each(|c| c.k12),
            inv_r0sq: each(|c| c.inv_r0sq),
            eps0: each(|c| c.eps0),
            a: each(|c| c.a),
        }
    };
    let break_step = initial_break_steps(sample);
    // The break strain of intact bonds, 0 for pre-broken ones (see `BondArrays`); the
    // encoding needs every break strain positive, which rc > r0 guarantees.
    let limit: Vec<T> = break_step
        .iter()
        .zip(&micro.bond_class)
        .map(|(&s, &c)| {
            let eps_c = class_constants[c as usize].eps_c;
            assert!(eps_c > T::ZERO, "break strain must be positive (rc > r0)");
            if s == INTACT {
                eps_c
            } else {
                T::ZERO
            }
        })
        .collect();
    (BondArrays { consts }, limit, break_step)
}

/// Each stage's damping (none where it has none).
pub(super) fn dampings<T: Real>(sample: &Sample) -> Vec<Option<Damping<T>>> {
    let l = &sample.lattice;
    sample
        .stages
        .list
        .iter()
        .map(|st| {
            (st.damping > 0.0).then(|| {
                Damping::new(
                    st.damping,
                    sample.dt,
                    st.tension.as_ref(),
                    l.nx,
                    l.ny,
                    l.spacing,
                )
            })
        })
        .collect()
}
