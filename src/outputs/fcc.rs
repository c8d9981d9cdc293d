//! Outputs of a run on the FCC lattice: `summary.json` (the lattice kind and its derived
//! constants, counts, energies, speed) and `timeseries.csv`; the particle exports are in
//! [`crate::outputs::fcc_export`].

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::engine::{EngineInfo, Observation, PREBROKEN};
use crate::error::Result;
use crate::lattice::fcc::ORIENTATION_LABELS;
use crate::model::fcc::{self, FccElastic};
use crate::model::fcc_stages::stage_of;
use crate::model::{BrokenCounts, Material};
use crate::observers::Cell;
use crate::outputs::files::{write_atomic, CRACK_ADVANCE_COLUMN};
use crate::outputs::summary::StageSummary;
use crate::sample_fcc::FccSample;

/// What an FCC run wrote into its `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct FccSummary {
    /// brittle version that produced it.
    pub version: &'static str,
    /// A tension test's strength: the peak stress observed, Pa (absent without one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strength_pa: Option<f64>,
    /// The strain at the peak stress (absent without a tension test).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure_strain: Option<f64>,
    /// With stages: the peak stress of the last tension stage, Pa.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub residual_strength_pa: Option<f64>,
    /// With stages: each stage's steps, breaks and peak stress.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stages: Option<Vec<StageSummary>>,
    /// `"fcc"`.
    pub lattice_kind: &'static str,
    /// Sites per row, rows per layer, layers.
    pub nx: usize,
    /// See `nx`.
    pub ny: usize,
    /// See `nx`.
    pub nz: usize,
    /// Particles.
    pub n_particles: usize,
    /// Bonds.
    pub n_bonds: usize,
    /// Resolved constants (the 3D derivation).
    pub material: Material,
    /// The lattice's elastic constants and wave speeds (MODEL.md section 9).
    pub lattice_constants: FccConstants,
    /// Loaded particles (the disc of layer 0), and its radius in r0.
    pub n_loaded: usize,
    /// Peak force per loaded particle, N.
    pub f_max: f64,
    /// `engine` (`"cpu"` or `"gpu"`), `precision`, `adapter` and `threads`, as keys of
    /// their own (as in the 2D summary).
    #[serde(flatten)]
    pub engine: EngineInfo,
    /// Steps and time step, s.
    pub steps: u32,
    /// See `steps`.
    pub dt: f64,
    /// Bonds broken during the run (N_d), and of those the matrix and GB bonds.
    pub n_broken: u32,
    /// See `n_broken`.
    pub n_broken_matrix: u32,
    /// See `n_broken`.
    pub n_broken_gb: u32,
    /// N_d by bond direction: `0`, `p60`, `m60` within a layer, `layer` between layers.
    pub n_broken_by_orientation: BTreeMap<String, u32>,
    /// N_d by class name.
    pub n_broken_by_class: BTreeMap<String, u32>,
    /// Grains (0 without), their mean radius (r0) and the grain-boundary bonds.
    pub n_grains: usize,
    /// See `n_grains`.
    pub grain_radius: Option<f64>,
    /// See `n_grains`.
    pub n_gb_bonds: usize,
    /// The grains' phases (names, grains and volume fraction per phase), with
    /// `microstructure.phases`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phases: Option<crate::sample_fcc::FccPhases>,
    /// Bonds broken before it.
    pub n_prebroken: usize,
    /// `n_broken + n_prebroken` (N_t).
    pub n_broken_total: usize,
    /// Fragments at the end of the run: sets of particles joined by intact bonds.
    pub n_fragments: usize,
    /// Particles in the largest fragment.
    pub largest_fragment: usize,
    /// Cracks at the end (connected sets of bonds broken during the run) and the fastest
    /// fitted advance of a crack's extent, m/s (null when none ran 5 r0 over three
    /// observations), as in 2D with distances in 3D.
    pub n_cracks: usize,
    /// See `n_cracks`.
    pub max_crack_speed_m_s: Option<f64>,
    /// Step of the first break, if any.
    pub first_break_step: Option<u32>,
    /// Kinetic, potential energy and external work at the last step, J.
    pub final_kinetic_j: f64,
    /// See `final_kinetic_j`.
    pub final_potential_j: f64,
    /// See `final_kinetic_j`.
    pub final_external_work_j: f64,
    /// Wall time of the stepping, s, and particle-steps per second.
    pub wall_seconds: f64,
    /// See `wall_seconds`.
    pub particle_steps_per_second: f64,
    /// The run config with every default filled in.
    pub config: serde_json::Value,
}

/// The derived constants `summary.json` states.
#[derive(Clone, Debug, Serialize)]
pub struct FccConstants {
    /// C11, C12, C44, K, Pa.
    pub c11_pa: f64,
    /// See `c11_pa`.
    pub c12_pa: f64,
    /// See `c11_pa`.
    pub c44_pa: f64,
    /// See `c11_pa`.
    pub bulk_modulus_pa: f64,
    /// Longitudinal speeds along [110] (rows) and [111] (stacking), m/s.
    pub c_110_m_s: f64,
    /// See `c_110_m_s`.
    pub c_111_m_s: f64,
    /// Stability limit of the time step, s.
    pub dt_critical_s: f64,
    /// Fracture energy of a (111) cleavage, `3 Phi(rc) / (sqrt(3)/2 r0^2)`, J/m^2.
    pub g_c_111_j_m2: f64,
}

impl FccConstants {
    /// The constants of `s`.
    pub fn of(s: &FccSample) -> Self {
        let m = &s.material;
        let e = FccElastic::of(m);
        FccConstants {
            c11_pa: e.c11,
            c12_pa: e.c12,
            c44_pa: e.c44,
            bulk_modulus_pa: e.bulk,
            c_110_m_s: e.c_110,
            c_111_m_s: e.c_111,
            dt_critical_s: fcc::critical_time_step(&s.classes, m.mass),
            g_c_111_j_m2: 2.0 * 3f64.sqrt() * m.break_energy() / (m.r0 * m.r0),
        }
    }
}

/// The columns of `timeseries.csv` every run has: those of the 2D runs (the counts by
/// class kind and by orientation, with `n_broken_layer` for the bonds between layers; the
/// energies and their balance K + V - W), without the crack-tip advance.
pub const TIMESERIES_COLUMNS: [&str; 13] = [
    "step",
    "time_ns",
    "n_broken",
    "n_broken_matrix",
    "n_broken_gb",
    "n_broken_0",
    "n_broken_p60",
    "n_broken_m60",
    "n_broken_layer",
    "kinetic_j",
    "potential_j",
    "external_work_j",
    "energy_balance_j",
];

/// The columns of `timeseries.csv` of a run of `s`: [`TIMESERIES_COLUMNS`], then with
/// stages `stage`, with a tension test `strain` and `stress_pa`, with a projectile
/// [`SPHERE_COLUMNS`].
pub fn timeseries_columns(s: &FccSample) -> Vec<&'static str> {
    let mut c = TIMESERIES_COLUMNS.to_vec();
    if s.staged {
        c.push("stage");
    }
    if s.any_tension() {
        c.extend(["strain", "stress_pa"]);
    }
    if s.any_projectile() {
        c.extend(SPHERE_COLUMNS);
    }
    c
}

/// A projectile's columns, as the 2D ones with z: its centre (um, the sites' frame),
/// velocity (m/s) and the contact force on it (N).
pub const SPHERE_COLUMNS: [&str; 9] = [
    "projectile_x_um",
    "projectile_y_um",
    "projectile_z_um",
    "projectile_vx_m_s",
    "projectile_vy_m_s",
    "projectile_vz_m_s",
    "contact_force_x_n",
    "contact_force_y_n",
    "contact_force_z_n",
];

/// One observation's row of `timeseries.csv` ([`timeseries_columns`]), full precision.
pub fn timeseries_row(s: &FccSample, o: &Observation) -> Vec<Cell> {
    let t = o.step as f64 * s.dt;
    let b = &o.broken;
    let mut row = vec![
        Cell::Count(o.step),
        Cell::Time(t * 1e9),
        Cell::Count(b.total),
        Cell::Count(b.matrix),
        Cell::Count(b.gb),
    ];
    row.extend(by_orientation(b).map(Cell::Count));
    row.extend([
        Cell::Energy(o.kinetic),
        Cell::Energy(o.potential),
        Cell::Energy(o.external_work),
        Cell::Energy(o.kinetic + o.potential - o.external_work),
    ]);
    let k = stage_of(&s.stages, o.step);
    if s.staged {
        row.push(Cell::Count(k as u32));
    }
    if s.any_tension() {
        row.extend([
            Cell::Energy(stage_strain(s, k, o.step)),
            Cell::Energy(o.stress),
        ]);
    }
    if s.any_projectile() {
        let p = o.sphere.unwrap_or([0.0; 9]);
        let scale = [1e6, 1e6, 1e6, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0];
        row.extend(p.iter().zip(scale).map(|(x, k)| Cell::Energy(x * k)));
    }
    row
}

/// [`by_orientation`] by label, for `summary.json`.
pub fn orientation_counts(b: &BrokenCounts) -> BTreeMap<String, u32> {
    ORIENTATION_LABELS
        .iter()
        .zip(by_orientation(b))
        .map(|(l, n)| (l.to_string(), n))
        .collect()
}

/// Broken bonds by [`ORIENTATION_LABELS`]: the three in-plane directions as counted, the
/// bonds between layers the rest of the total.
pub fn by_orientation(b: &BrokenCounts) -> [u32; 4] {
    let [a, p, m] = b.by_orientation;
    [a, p, m, b.total - a - p - m]
}

/// The strain of stage `k`'s tension test at step `n` (0 without one).
fn stage_strain(s: &FccSample, k: usize, n: u32) -> f64 {
    let st = &s.stages[k];
    let tau = n.saturating_sub(st.first) as f64 * s.dt;
    st.tension.as_ref().map_or(0.0, |t| t.strain(tau))
}

/// The peak stress of the observations in `steps` (Pa) and the strain at it, in a run of
/// `s` with a tension test.
fn peak(
    s: &FccSample,
    obs: &[Observation],
    steps: std::ops::RangeInclusive<u32>,
) -> Option<(f64, f64)> {
    let p = obs
        .iter()
        .filter(|o| steps.contains(&o.step))
        .max_by(|a, b| a.stress.total_cmp(&b.stress))?;
    Some((
        p.stress,
        stage_strain(s, stage_of(&s.stages, p.step), p.step),
    ))
}

/// A run's strength (the peak stress observed, Pa) and the strain at it, with a tension
/// test.
pub fn strength(s: &FccSample, obs: &[Observation]) -> Option<(f64, f64)> {
    s.any_tension()
        .then(|| peak(s, obs, 0..=u32::MAX))
        .flatten()
}

/// With stages: the peak stress of the last tension stage, Pa (the strength left after
/// what came before).
pub fn residual_strength(s: &FccSample, obs: &[Observation]) -> Option<f64> {
    let st = s.stages.iter().rev().find(|st| st.tension.is_some())?;
    s.staged
        .then(|| peak(s, obs, st.first + 1..=st.last()).map(|p| p.0))
        .flatten()
}

/// With stages: each stage's steps, breaks and (tension) peak stress.
pub fn stage_summaries(
    s: &FccSample,
    obs: &[Observation],
    states: &[u32],
) -> Option<Vec<StageSummary>> {
    if !s.staged {
        return None;
    }
    let list = s
        .stages
        .iter()
        .map(|st| {
            let n_broken = states
                .iter()
                .filter(|&&b| b > st.first && b <= st.last() && b != crate::engine::INTACT)
                .count() as u32;
            let p = st
                .tension
                .as_ref()
                .and_then(|_| peak(s, obs, st.first + 1..=st.last()));
            StageSummary {
                name: st.name.clone(),
                first_step: st.first,
                last_step: st.last(),
                n_broken,
                peak_stress_pa: p.map(|p| p.0),
                failure_strain: p.map(|p| p.1),
                projectile_exit_velocity: None,
            }
        })
        .collect();
    Some(list)
}

/// `timeseries.csv` of the observations (times and energies in their shortest exact
/// form), the largest crack's extent at each (`advance_um`, [`crack_advance_um`]) last.
pub fn timeseries_csv(s: &FccSample, obs: &[Observation], advance_um: &[f64]) -> String {
    let mut t = timeseries_columns(s).join(",");
    t.push(',');
    t.push_str(CRACK_ADVANCE_COLUMN);
    t.push('\n');
    for (o, a) in obs.iter().zip(advance_um) {
        let cells: Vec<String> = timeseries_row(s, o)
            .iter()
            .map(|c| match *c {
                Cell::Count(n) => n.to_string(),
                Cell::Time(x) => x.to_string(),
                Cell::Energy(x) => format!("{x:e}"),
            })
            .collect();
        let _ = writeln!(t, "{},{a:.4}", cells.join(","));
    }
    t
}

/// The largest crack's extent at each observation, um, as in 2D
/// ([`crate::observers::cracks::fcc_cracks`]: distances in 3D).
pub fn crack_advance_um(s: &FccSample, obs: &[Observation], break_steps: &[u32]) -> Vec<f64> {
    let steps: Vec<u32> = obs.iter().map(|o| o.step).collect();
    crate::observers::cracks::fcc_cracks(&s.lattice, break_steps, &steps, s.dt)
        .advance
        .iter()
        .map(|a| a * 1e6)
        .collect()
}

/// Writes `summary.json` last, so a directory with one holds a finished run.
pub fn write_summary(dir: &Path, summary: &FccSummary) -> Result<()> {
    let text = serde_json::to_string_pretty(summary).expect("summary serialises");
    write_atomic(&dir.join("summary.json"), text.as_bytes())
}

/// Pre-broken bonds of a break-state list.
pub fn count_prebroken(states: &[u32]) -> usize {
    states.iter().filter(|&&s| s == PREBROKEN).count()
}
