//! A sample ready to run: lattice, material, microstructure, load and time integration,
//! resolved and checked from a [`RunConfig`]. Both engines run a `Sample`.

use crate::config::RunConfig;
use crate::engine::stability;
use crate::error::{Error, Result};
use crate::lattice::Lattice;
use crate::microstructure::{microcracks, Microstructure};
use crate::model::{Impact, Material};

/// Everything an engine needs, in SI units.
#[derive(Clone, Debug)]
pub struct Sample {
    /// The config it was built from, defaults filled in.
    pub config: RunConfig,
    /// Resolved material constants.
    pub material: Material,
    /// Lattice topology.
    pub lattice: Lattice,
    /// Bond classes, pre-broken bonds and grains.
    pub microstructure: Microstructure,
    /// The load.
    pub impact: Impact,
    /// Time step, s.
    pub dt: f64,
    /// Stability limit of the time step for this sample, s.
    pub dt_critical: f64,
    /// Number of steps.
    pub steps: u32,
    /// Steps between observations.
    pub observe_every: u32,
    /// Whether bonds break.
    pub breaking: bool,
}

impl Sample {
    /// Builds and checks the sample a config describes.
    pub fn build(config: &RunConfig) -> Result<Self> {
        let (material, lattice, impact) = Self::basics(config)?;
        let mut microstructure = Microstructure::homogeneous(&material, lattice.n_bonds());
        let mc = &config.microstructure.microcracks;
        let n_pre = match (mc.fraction, mc.count) {
            (Some(p), _) => microcracks::count_for_fraction(p, lattice.n_bonds()),
            (None, Some(c)) => {
                if c >= lattice.n_bonds() {
                    return Err(Error::config(
                        "microstructure.microcracks.count",
                        format!(
                            "must be below the number of bonds {}, got {c}",
                            lattice.n_bonds()
                        ),
                    ));
                }
                c
            }
            (None, None) => 0,
        };
        if n_pre > 0 {
            microstructure.prebroken = microcracks::choose(lattice.n_bonds(), n_pre, config.seed);
        }
        microstructure.add_grains(&lattice, &material, &config.microstructure, config.seed)?;
        let dt_critical = stability::critical_time_step(&microstructure.classes, material.mass);
        let dt = config.run.dt;
        if dt >= dt_critical {
            return Err(dt_error(dt_critical, dt));
        }
        Ok(Sample {
            config: config.clone(),
            material,
            lattice,
            microstructure,
            impact,
            dt,
            dt_critical,
            steps: config.run.steps,
            observe_every: config.run.observe_every,
            breaking: config.run.breaking,
        })
    }

    /// Checks everything about a config that needs no microstructure generated (material,
    /// lattice size, load, time step against the matrix), cheaply.
    pub fn check(config: &RunConfig) -> Result<()> {
        Self::basics(config).map(|_| ())
    }

    fn basics(config: &RunConfig) -> Result<(Material, Lattice, Impact)> {
        config.validate()?;
        let material = config.material.resolve()?;
        let lattice = Lattice::new(config.lattice.nx, config.lattice.ny, material.r0)?;
        let ic = &config.impact;
        let impact = Impact::new(
            lattice.nx,
            ic.f_max,
            ic.width,
            ic.center,
            ic.rise_steps,
            ic.fall_steps,
        )?;
        let matrix = crate::microstructure::matrix_class(&material);
        let dt_critical =
            stability::critical_time_step(std::slice::from_ref(&matrix), material.mass);
        if config.run.dt >= dt_critical {
            return Err(dt_error(dt_critical, config.run.dt));
        }
        Ok((material, lattice, impact))
    }

    /// The reference case of MODEL.md.
    pub fn reference() -> Self {
        Sample::build(&RunConfig::default()).expect("the reference config is valid")
    }
}

fn dt_error(dt_critical: f64, dt: f64) -> Error {
    Error::config(
        "run.dt",
        format!("must be below the stability limit of velocity Verlet for this lattice, {dt_critical:.4e} s (2 / omega_max), got {dt:e} s"),
    )
}
