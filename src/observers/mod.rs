//! Observers: what is measured during a run (MODEL.md section 6).

pub mod stress;

pub use crate::engine::Observation;
use crate::lattice::{Lattice, Orientation};
use crate::microstructure::Microstructure;
use crate::model::breaks::broke_by;
pub use crate::model::BrokenCounts;

/// Counts the bonds of `break_steps` that broke during the run at a step up to `up_to`
/// (all of them with `u32::MAX - 1`).
pub fn broken_counts(
    lattice: &Lattice,
    micro: &Microstructure,
    break_steps: &[u32],
    up_to: u32,
) -> BrokenCounts {
    let kinds = micro.class_kinds();
    let mut c = BrokenCounts::default();
    for (b, &s) in break_steps.iter().enumerate() {
        if broke_by(s, up_to) {
            let kind = kinds[micro.bond_class[b] as usize];
            c.add(kind, lattice.bonds[b].orientation as usize);
        }
    }
    c
}

/// Column names of the time series, in the order of [`Observation::row`].
pub fn timeseries_header() -> Vec<String> {
    let mut h: Vec<String> = [
        "step",
        "time_ns",
        "n_broken",
        "n_broken_matrix",
        "n_broken_gb",
    ]
    .map(String::from)
    .into();
    for o in Orientation::ALL {
        h.push(format!("n_broken_{}", o.label()));
    }
    h.extend(
        [
            "kinetic_j",
            "potential_j",
            "external_work_j",
            "energy_balance_j",
        ]
        .map(String::from),
    );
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
        for e in [
            self.kinetic,
            self.potential,
            self.external_work,
            self.kinetic + self.potential - self.external_work,
        ] {
            r.push(format!("{e:.9e}"));
        }
        r
    }
}
