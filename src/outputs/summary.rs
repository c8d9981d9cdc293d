//! `summary.json`: the counts, timing and the fully resolved config of a run.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::engine::{first_break_step, RunRecord};
use crate::lattice::Orientation;
use crate::model::breaks::broke_by;
use crate::model::material::LatticeProperties;
use crate::model::{BondClass, Material};
use crate::observers::broken_counts;
use crate::observers::fragments::{fragments, Fragments};
use crate::sample::Sample;

/// Bonds broken during a run by class name (every class listed, 0 where none broke):
/// bond `b` is of class `classes[class_of(b)]` and ended in state `break_steps[b]`.
pub fn broken_by_class(
    classes: &[BondClass],
    class_of: impl Fn(usize) -> usize,
    break_steps: &[u32],
) -> BTreeMap<String, u32> {
    let mut by_class: BTreeMap<String, u32> = classes.iter().map(|c| (c.name.clone(), 0)).collect();
    for (b, &s) in break_steps.iter().enumerate() {
        if broke_by(s, u32::MAX - 1) {
            *by_class
                .get_mut(&classes[class_of(b)].name)
                .expect("class listed") += 1;
        }
    }
    by_class
}

/// Final numbers of one run.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// brittle version that produced it.
    pub version: String,
    /// `"cpu"` or `"gpu"`.
    pub engine: String,
    /// `"f32"` or `"f64"`.
    pub precision: String,
    /// GPU adapter, when the GPU engine ran.
    pub adapter: Option<String>,
    /// CPU threads that stepped the run (1 on the GPU engine); results do not depend on it.
    pub threads: usize,
    /// Particles.
    pub n_particles: usize,
    /// Bonds.
    pub n_bonds: usize,
    /// Bonds broken before the run.
    pub n_prebroken: usize,
    /// Bonds broken during the run (N_d).
    pub n_broken: u32,
    /// `n_broken + n_prebroken` (N_t).
    pub n_broken_total: u32,
    /// Bonds of matrix classes broken during the run.
    pub n_broken_matrix: u32,
    /// Bonds of boundary classes broken during the run.
    pub n_broken_gb: u32,
    /// Bonds broken during the run by orientation (`0`, `p60`, `m60`).
    pub n_broken_by_orientation: BTreeMap<String, u32>,
    /// Bonds broken during the run by class name.
    pub n_broken_by_class: BTreeMap<String, u32>,
    /// Step of the first break during the run, or null.
    pub first_break_step: Option<u32>,
    /// Rows (depth below the impacted surface) of the bonds that broke first.
    pub first_break_rows: Vec<usize>,
    /// Energies at the last step, J.
    pub final_kinetic_j: f64,
    /// Potential energy at the last step, J.
    pub final_potential_j: f64,
    /// External work at the last step, J.
    pub final_external_work_j: f64,
    /// Wall time of the stepping, s.
    pub wall_seconds: f64,
    /// `n_particles * steps / wall_seconds`.
    pub particle_steps_per_second: f64,
    /// Stability limit of the time step, s.
    pub dt_critical: f64,
    /// Mean grain radius reached, units of r0; null without grains.
    pub grain_radius: Option<f64>,
    /// Number of grains; null without grains.
    pub n_grains: Option<usize>,
    /// Bonds joining two grains; null without grains.
    pub n_gb_bonds: Option<usize>,
    /// Fragments at the end of the run: sets of particles joined by intact bonds.
    pub n_fragments: usize,
    /// Particles in the largest fragment.
    pub largest_fragment: usize,
    /// Cracks (connected sets of bonds broken during the run) at the end.
    pub n_cracks: usize,
    /// The fastest crack-tip advance fitted over at least 5 r0, m/s; null when no crack
    /// ran that far ([`crate::observers::cracks`]).
    pub max_crack_speed_m_s: Option<f64>,
    /// A projectile's speed at the last step, m/s (absent without one); with stages, the
    /// last projectile's at the last observation of its stage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub projectile_exit_speed: Option<f64>,
    /// Its velocity then, m/s (y into the sample: negative when it rebounds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub projectile_exit_velocity: Option<[f64; 2]>,
    /// A tension test's strength: the peak stress observed, Pa (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strength_pa: Option<f64>,
    /// The strain at the peak stress (absent without a tension test).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure_strain: Option<f64>,
    /// With `stages`: the peak stress of the last tension stage, Pa (the strength left
    /// after what came before).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual_strength_pa: Option<f64>,
    /// With `stages`: each stage's steps, breaks and peak stress.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stages: Option<Vec<StageSummary>>,
    /// Resolved material constants.
    pub material: Material,
    /// What the lattice of the material is, from the resolved constants: the Griffith
    /// rule, the fracture energy `G_c = 2 Phi(rc) / r0^2` and the elastic constants.
    pub material_lattice: LatticeProperties,
    /// The run config with every default filled in.
    pub config: serde_json::Value,
}

/// One stage of a staged run, in `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct StageSummary {
    /// Its name.
    pub name: String,
    /// The step it starts from.
    pub first_step: u32,
    /// Its last step.
    pub last_step: u32,
    /// Bonds broken during it.
    pub n_broken: u32,
    /// Peak stress of its tension test, Pa (null without one).
    pub peak_stress_pa: Option<f64>,
    /// The strain of its tension test at that peak.
    pub failure_strain: Option<f64>,
    /// Its projectile's velocity at its last observation in the stage, m/s (null
    /// without one); the projectile is taken away when the stage ends.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub projectile_exit_velocity: Option<[f64; 2]>,
}

/// The stages of a run with their breaks and (tension) peak stress over the observations.
pub fn stage_summaries(sample: &Sample, record: &RunRecord) -> Vec<StageSummary> {
    sample
        .stages
        .list
        .iter()
        .map(|st| {
            let n_broken = record
                .break_steps
                .iter()
                .filter(|&&s| s > st.first && s <= st.last() && s != crate::engine::INTACT)
                .count() as u32;
            let peak = st.tension.as_ref().and_then(|t| {
                record
                    .observations
                    .iter()
                    .filter(|o| o.step > st.first && o.step <= st.last())
                    .fold(None, |a: Option<&crate::engine::Observation>, o| match a {
                        Some(a) if a.stress >= o.stress => Some(a),
                        _ => Some(o),
                    })
                    .map(|o| (o.stress, t.strain((o.step - st.first) as f64 * sample.dt)))
            });
            let exit = st.projectile.as_ref().and_then(|_| {
                record
                    .observations
                    .iter()
                    .filter(|o| o.step > st.first && o.step <= st.last())
                    .rev()
                    .find_map(|o| o.projectile)
                    .map(|p| [p[2], p[3]])
            });
            StageSummary {
                name: st.name.clone(),
                first_step: st.first,
                last_step: st.last(),
                n_broken,
                peak_stress_pa: peak.map(|p| p.0),
                failure_strain: peak.map(|p| p.1),
                projectile_exit_velocity: exit,
            }
        })
        .collect()
}

impl Summary {
    /// Summarises a finished run.
    pub fn new(sample: &Sample, record: &RunRecord) -> Self {
        let f = fragments(&sample.lattice, &record.break_steps, u32::MAX - 1);
        Self::with_fragments(sample, record, &f)
    }

    /// [`Summary::new`] with the run's final fragments already found.
    pub fn with_fragments(
        sample: &Sample,
        record: &RunRecord,
        final_fragments: &Fragments,
    ) -> Self {
        let l = &sample.lattice;
        let micro = &sample.microstructure;
        let counts = broken_counts(l, micro, &record.break_steps, u32::MAX - 1);
        let n_prebroken = micro.n_prebroken();
        let first = first_break_step(&record.break_steps);
        let mut first_break_rows: Vec<usize> = match first {
            Some(f) => record
                .break_steps
                .iter()
                .enumerate()
                .filter(|&(_, &s)| s == f)
                .map(|(b, _)| l.bonds[b].p as usize / l.nx)
                .collect(),
            None => vec![],
        };
        first_break_rows.sort_unstable();
        first_break_rows.dedup();
        let by_class = broken_by_class(
            &micro.classes,
            |b| micro.bond_class[b] as usize,
            &record.break_steps,
        );
        let last = record.observations.last().expect("a run has observations");
        let stages = stage_summaries(sample, record);
        let obs_steps: Vec<u32> = record.observations.iter().map(|o| o.step).collect();
        let cracks =
            crate::observers::cracks::cracks(l, &record.break_steps, &obs_steps, sample.dt);
        // The strength: the peak over every tension stage.
        let peak = stages
            .iter()
            .filter_map(|s| s.peak_stress_pa.zip(s.failure_strain))
            .fold(None, |a: Option<(f64, f64)>, p| match a {
                Some(a) if a.0 >= p.0 => Some(a),
                _ => Some(p),
            });
        // The last projectile's velocity when its stage ended.
        let exit = if sample.stages.staged {
            stages.iter().rev().find_map(|s| s.projectile_exit_velocity)
        } else {
            last.projectile.map(|p| [p[2], p[3]])
        };
        let residual = if sample.stages.staged {
            stages.iter().rev().find_map(|s| s.peak_stress_pa)
        } else {
            None
        };
        Summary {
            version: env!("CARGO_PKG_VERSION").into(),
            engine: record.info.engine.clone(),
            precision: record.info.precision.clone(),
            adapter: record.info.adapter.clone(),
            threads: record.info.threads,
            n_particles: l.n_present(),
            n_bonds: l.n_bonds(),
            n_prebroken,
            n_broken: counts.total,
            n_broken_total: counts.total + n_prebroken as u32,
            n_broken_matrix: counts.matrix,
            n_broken_gb: counts.gb,
            n_broken_by_orientation: Orientation::ALL
                .iter()
                .map(|o| (o.label().to_string(), counts.by_orientation[*o as usize]))
                .collect(),
            n_broken_by_class: by_class,
            first_break_step: first,
            first_break_rows,
            final_kinetic_j: last.kinetic,
            final_potential_j: last.potential,
            final_external_work_j: last.external_work,
            wall_seconds: record.wall_seconds,
            particle_steps_per_second: l.n_particles() as f64 * sample.steps as f64
                / record.wall_seconds.max(1e-12),
            dt_critical: sample.dt_critical,
            grain_radius: micro.grains.as_ref().map(|g| g.radius),
            n_grains: micro.grains.as_ref().map(|g| g.n_grains),
            n_gb_bonds: micro.grains.as_ref().map(|g| g.n_gb_bonds),
            n_fragments: final_fragments.n_fragments,
            largest_fragment: final_fragments.largest,
            projectile_exit_speed: exit.map(|v| v[0].hypot(v[1])),
            projectile_exit_velocity: exit,
            n_cracks: cracks.n_cracks,
            max_crack_speed_m_s: cracks.max_speed,
            strength_pa: peak.map(|p| p.0),
            failure_strain: peak.map(|p| p.1),
            residual_strength_pa: residual,
            stages: sample.stages.staged.then_some(stages),
            material: sample.material.clone(),
            material_lattice: sample.material.lattice_properties(),
            config: sample.config.to_value(),
        }
    }
}
