//! Observers: what is measured during a run (MODEL.md section 6).

use serde::Serialize;

use crate::engine::{INTACT, PREBROKEN};
use crate::lattice::{Lattice, Orientation};
use crate::microstructure::Microstructure;
use crate::model::ClassKind;

/// Bonds broken during the run (pre-broken ones excluded), split by class kind and
/// orientation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BrokenCounts {
    /// All bonds broken during the run so far (N_d).
    pub total: u32,
    /// Of those, bonds of matrix classes.
    pub matrix: u32,
    /// Of those, bonds of boundary classes (grain or phase boundaries).
    pub gb: u32,
    /// Of those, by orientation (0, +60, -60).
    pub by_orientation: [u32; 3],
}

impl BrokenCounts {
    /// Counts the bonds with a break step in `1..=up_to` (all of them with `u32::MAX - 1`).
    pub fn from_break_steps(lattice: &Lattice, micro: &Microstructure, break_steps: &[u32], up_to: u32) -> Self {
        let kinds = micro.class_kinds();
        let mut c = BrokenCounts::default();
        for (b, &s) in break_steps.iter().enumerate() {
            if s != INTACT && s != PREBROKEN && s <= up_to {
                c.total += 1;
                match kinds[micro.bond_class[b] as usize] {
                    ClassKind::Matrix => c.matrix += 1,
                    ClassKind::Boundary => c.gb += 1,
                }
                c.by_orientation[lattice.bonds[b].orientation as usize] += 1;
            }
        }
        c
    }
}

/// One observation of a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Observation {
    /// Step index (time = step * dt).
    pub step: u32,
    /// Bonds broken during the run so far.
    pub broken: BrokenCounts,
    /// Kinetic energy, J.
    pub kinetic: f64,
    /// Potential energy of all bonds, J.
    pub potential: f64,
    /// Work done by the external force so far, J.
    pub external_work: f64,
}

/// Column names of the time series, in the order of [`Observation::row`].
pub fn timeseries_header() -> Vec<String> {
    let mut h: Vec<String> = ["step", "time_ns", "n_broken", "n_broken_matrix", "n_broken_gb"].map(String::from).into();
    for o in Orientation::ALL {
        h.push(format!("n_broken_{}", o.label()));
    }
    h.extend(["kinetic_j", "potential_j", "external_work_j", "energy_balance_j"].map(String::from));
    h
}

impl Observation {
    /// One CSV row (see [`timeseries_header`]); `energy_balance = K + V - W`.
    pub fn row(&self, dt: f64) -> Vec<String> {
        let b = &self.broken;
        let mut r = vec![
            self.step.to_string(),
            format!("{:.4}", self.step as f64 * dt * 1e9),
            b.total.to_string(),
            b.matrix.to_string(),
            b.gb.to_string(),
        ];
        r.extend(b.by_orientation.iter().map(|n| n.to_string()));
        for e in [self.kinetic, self.potential, self.external_work, self.kinetic + self.potential - self.external_work] {
            r.push(format!("{e:.9e}"));
        }
        r
    }
}
