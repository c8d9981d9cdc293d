//! Observers: what is measured during a run (MODEL.md section 6).

pub mod cracks;
pub mod fragments;
pub mod stress;

pub use crate::engine::Observation;
use crate::lattice::{Lattice, Orientation};
use crate::microstructure::Microstructure;
use crate::model::breaks::broke_by;
pub use crate::model::BrokenCounts;
use crate::sample::Sample;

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

/// Column names of the time series of `sample`, in the order of [`Observation::row`]: a
/// tension test adds `strain` and `stress_pa`.
pub fn timeseries_header(sample: &Sample) -> Vec<String> {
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
    if sample.stages.staged {
        h.push("stage".into());
    }
    if sample.stages.any_tension() {
        h.extend(["strain", "stress_pa"].map(String::from));
    }
    if sample.stages.any_projectile() {
        h.extend(PROJECTILE_COLUMNS.map(String::from));
    }
    h
}

/// A projectile's columns: its centre (um), velocity (m/s) and the contact force on it (N).
pub const PROJECTILE_COLUMNS: [&str; 6] = [
    "projectile_x_um",
    "projectile_y_um",
    "projectile_vx_m_s",
    "projectile_vy_m_s",
    "contact_force_x_n",
    "contact_force_y_n",
];

/// One value of a time-series row, before it is written as CSV text.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// A step or a bond count.
    Count(u32),
    /// A time, ns (written with [`time_decimals`] decimals).
    Time(f64),
    /// An energy, J (written with 10 significant digits).
    Energy(f64),
}

impl Cell {
    /// The CSV text of the value, times with `decimals` decimals.
    pub fn text(&self, decimals: usize) -> String {
        match *self {
            Cell::Count(n) => n.to_string(),
            Cell::Time(t) => format!("{t:.decimals$}"),
            Cell::Energy(e) => format!("{e:.9e}"),
        }
    }
}

/// Decimals of a time in ns for steps of `dt` s: 4, or as many more as give a step
/// three significant digits, so that no two steps' times read the same.
pub fn time_decimals(dt: f64) -> usize {
    let ns = dt * 1e9;
    if !(ns.is_finite() && ns > 0.0) {
        return 4;
    }
    (2.0 - ns.log10().floor()).clamp(4.0, 17.0) as usize
}

/// The time of `step`, ns, as written in the CSV files ([`time_decimals`]).
pub fn time_ns_text(step: u32, dt: f64) -> String {
    let decimals = time_decimals(dt);
    format!("{:.decimals$}", step as f64 * dt * 1e9)
}

impl Observation {
    /// One CSV row (see [`timeseries_header`]); `energy_balance = K + V - W`.
    pub fn row(&self, sample: &Sample) -> Vec<String> {
        let decimals = time_decimals(sample.dt);
        self.cells(sample)
            .iter()
            .map(|c| c.text(decimals))
            .collect()
    }

    /// The values of [`Observation::row`], unformatted: one per [`timeseries_header`]
    /// column.
    pub fn cells(&self, sample: &Sample) -> Vec<Cell> {
        let dt = sample.dt;
        let b = &self.broken;
        let mut r = vec![
            Cell::Count(self.step),
            Cell::Time(self.step as f64 * dt * 1e9),
            Cell::Count(b.total),
            Cell::Count(b.matrix),
            Cell::Count(b.gb),
        ];
        r.extend(b.by_orientation.iter().map(|&n| Cell::Count(n)));
        for e in [
            self.kinetic,
            self.potential,
            self.external_work,
            self.kinetic + self.potential - self.external_work,
        ] {
            r.push(Cell::Energy(e));
        }
        let (k, stage) = sample.stages.of_step(self.step);
        if sample.stages.staged {
            r.push(Cell::Count(k as u32));
        }
        if sample.stages.any_tension() {
            let tau = (self.step - stage.first.min(self.step)) as f64 * dt;
            let strain = stage.tension.as_ref().map_or(0.0, |t| t.strain(tau));
            r.push(Cell::Energy(strain));
            r.push(Cell::Energy(self.stress));
        }
        if sample.stages.any_projectile() {
            let p = self.projectile.unwrap_or([0.0; 6]);
            let scale = [1e6, 1e6, 1.0, 1.0, 1.0, 1.0];
            r.extend(p.iter().zip(scale).map(|(x, k)| Cell::Energy(x * k)));
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_keep_each_step_apart_at_any_dt() {
        // The reference case's steps keep today's 4 decimals.
        assert_eq!(time_ns_text(3, 1e-10), "0.3000");
        assert_eq!(time_decimals(7.31e-11), 4);
        for dt in [1e-12, 1e-14, 3.3e-15, 1e-17] {
            let (a, b) = (time_ns_text(1, dt), time_ns_text(2, dt));
            assert_ne!(a, b, "dt {dt}");
            assert_ne!(time_ns_text(0, dt), a, "dt {dt}");
            let back: f64 = a.parse().unwrap();
            assert!((back - dt * 1e9).abs() <= 0.01 * dt * 1e9, "dt {dt}: {a}");
        }
        assert_eq!(time_ns_text(1, 1e-14), "0.0000100");
    }
}
