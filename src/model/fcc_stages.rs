//! Stages on the FCC lattice (MODEL.md section 8 on section 9's block): loads one after
//! another on the same block, one step counter throughout, as in 2D
//! ([`crate::model::stages`]). Stage `k` makes the steps `first + 1 ..= first + steps`.
//! Every stage's pulse is timed from its stage's start, cut at its end and loads the same
//! disc; together they are one table of the force at every step (the engines' one pulse).
//! A stage's tension test starts from where the block is; its sphere arrives at it.

use crate::config::{ImpactConfig, RunConfig};
use crate::error::{Error, Result};
use crate::lattice::fcc::FccLattice;
use crate::model::fcc_projectile::Sphere;
use crate::model::fcc_tension::FccTension;
use crate::model::impact::{check_pulse, resolve_profile, Profile};
use crate::sample_fcc::DiscPulse;

/// One resolved stage of an FCC run.
#[derive(Clone, Debug, PartialEq)]
pub struct FccStage {
    /// Label for outputs.
    pub name: String,
    /// The step it starts from.
    pub first: u32,
    /// Steps it makes.
    pub steps: u32,
    /// Its tension test, if any.
    pub tension: Option<FccTension>,
    /// Its viscous damping rate, 1/s.
    pub damping: f64,
    /// Its projectile, a sphere, if any (the sample adds it: [`spheres`]).
    pub projectile: Option<Sphere>,
}

impl FccStage {
    /// The last step it makes.
    pub fn last(&self) -> u32 {
        self.first + self.steps
    }
}

/// The index of the stage of `stages` that makes step `n` (step 0: the first).
pub fn stage_of(stages: &[FccStage], n: u32) -> usize {
    stages
        .iter()
        .position(|s| n <= s.last())
        .unwrap_or(stages.len() - 1)
}

/// Each stage's sphere on block `l` whose bond law has `A = a` (the top-level `projectile`
/// is the first stage's when the config lists no `stages`); an error names its key.
pub fn spheres(config: &RunConfig, l: &FccLattice, a: f64) -> Result<Vec<Option<Sphere>>> {
    if config.stages.is_empty() {
        let p = config.projectile.as_ref();
        return Ok(vec![p.map(|p| Sphere::new(p, l, a)).transpose()?]);
    }
    config
        .stages
        .iter()
        .enumerate()
        .map(|(k, sc)| {
            let under = |e| crate::config::loads::prefix(e, &format!("stages.{k}."));
            let p = sc.projectile.as_ref();
            p.map(|p| Sphere::new(p, l, a)).transpose().map_err(under)
        })
        .collect()
}

/// The pulse `ic` describes with time step `dt`.
pub fn pulse_of(ic: &ImpactConfig, dt: f64) -> Result<DiscPulse> {
    let profile = resolve_profile(&ic.profile, dt)?;
    check_pulse(ic.f_max, &profile, ic.rise_steps, ic.fall_steps)?;
    Ok(DiscPulse {
        f_max: ic.f_max,
        rise_steps: ic.rise_steps,
        fall_steps: ic.fall_steps,
        profile,
    })
}

/// The run's stages, its one pulse and the `impact` whose disc (radius, centre) it loads.
pub type Resolved<'c> = (Vec<FccStage>, DiscPulse, &'c ImpactConfig);

/// The stages of `config` on block `l` and the run's one pulse: from the top-level loads,
/// or from `stages` (their pulses on one table, each on the first one's disc).
pub fn resolve<'c>(config: &'c RunConfig, l: &FccLattice) -> Result<Resolved<'c>> {
    let dt = config.run.dt;
    let tension_of = |t| FccTension::new(t, &config.boundaries, l);
    if config.stages.is_empty() {
        let stage = FccStage {
            name: "stage0".into(),
            first: 0,
            steps: config.run.steps,
            tension: config.tension.as_ref().map(tension_of).transpose()?,
            damping: config.run.damping,
            projectile: None,
        };
        return Ok((vec![stage], pulse_of(&config.impact, dt)?, &config.impact));
    }
    let mut list = Vec::with_capacity(config.stages.len());
    let mut first = 0u32;
    let mut forces: Vec<f64> = Vec::new();
    let mut disc: Option<&ImpactConfig> = None;
    for (k, sc) in config.stages.iter().enumerate() {
        let under = |e| crate::config::loads::prefix(e, &format!("stages.{k}."));
        let tension = sc
            .tension
            .as_ref()
            .map(tension_of)
            .transpose()
            .map_err(under)?;
        if let Some(ic) = &sc.impact {
            let normal = crate::lattice::fcc_faces::face_axes(ic.edge).0;
            if tension.as_ref().is_some_and(|t| t.axis == normal) {
                return Err(Error::config(
                    format!("stages.{k}.impact.edge"),
                    "loads a grip face of the stage's tension test: pull along another axis beside a pulse, load another face, or give them stages of their own",
                ));
            }
            let d = *disc.get_or_insert(ic);
            if (ic.radius, ic.center, ic.edge) != (d.radius, d.center, d.edge) {
                return Err(Error::config(
                    format!("stages.{k}.impact"),
                    "loads another disc than an earlier stage's pulse: on the fcc lattice every stage's pulse loads the same impact.edge, impact.radius and impact.center",
                ));
            }
            let p = pulse_of(ic, dt).map_err(under)?;
            forces.resize((first + sc.steps) as usize + 1, 0.0);
            for n in 1..=sc.steps {
                forces[(first + n) as usize] += p.force_at(n);
            }
        }
        list.push(FccStage {
            name: sc.name.clone().unwrap_or_else(|| format!("stage{k}")),
            first,
            steps: sc.steps,
            tension,
            damping: sc.damping,
            projectile: None,
        });
        first += sc.steps;
    }
    let f_max = forces.iter().fold(0.0, |m: f64, f| m.max(f.abs()));
    let pulse = DiscPulse {
        f_max,
        rise_steps: 0,
        fall_steps: 0,
        profile: Profile::Table(forces),
    };
    Ok((list, pulse, disc.unwrap_or(&config.impact)))
}
