//! A sample ready to run: lattice, material, microstructure, load and time integration,
//! resolved and checked from a [`RunConfig`]. Both engines run a `Sample`.

use crate::config::RunConfig;
use crate::error::{num, Error, Result};
use crate::lattice::Lattice;
use crate::microstructure::grains::GrainMap;
use crate::microstructure::{microcracks, phases, Microstructure};
use crate::model::stability;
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
        let plan = Plan::of(config)?;
        let material = plan.material;
        let lattice = Lattice::new(config.lattice.nx, config.lattice.ny, material.r0)?;
        let mut microstructure = Microstructure::homogeneous(&material, lattice.n_bonds());
        if plan.n_prebroken > 0 {
            microstructure.prebroken =
                microcracks::choose(lattice.n_bonds(), plan.n_prebroken, config.seed);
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
            impact: plan.impact,
            dt,
            dt_critical,
            steps: config.run.steps,
            observe_every: config.run.observe_every,
            breaking: config.run.breaking,
        })
    }

    /// Checks everything [`Sample::build`] checks, without building the sample:
    /// [`Sample::check_plan`] and [`Sample::check_map`].
    pub fn check(config: &RunConfig) -> Result<()> {
        Self::check_plan(config)?;
        Self::check_map(config)
    }

    /// Checks all but the input files, cheaply (nothing of the lattice's size is built, no
    /// grains grown): the memory a run needs, the load, the microcrack count, the grain
    /// radius, the time step against every bond class the phases can form.
    pub fn check_plan(config: &RunConfig) -> Result<()> {
        Plan::of(config).map(|_| ())
    }

    /// The checked [`Plan`] of `config` (material, load, pre-broken count), cheaply, as in
    /// [`Sample::check_plan`].
    pub fn plan(config: &RunConfig) -> Result<Plan> {
        Plan::of(config)
    }

    /// Reads the grain-map file of `config`, if it names one, and checks it against the
    /// lattice.
    pub fn check_map(config: &RunConfig) -> Result<()> {
        let Some(path) = &config.microstructure.grains.map else {
            return Ok(());
        };
        let material = config.material.resolve()?;
        let lattice = Lattice::new(config.lattice.nx, config.lattice.ny, material.r0)?;
        GrainMap::read(
            &lattice,
            std::path::Path::new(path),
            "microstructure.grains.map",
        )
        .map(|_| ())
    }

    /// Memory a run of `config` needs at its peak, bytes: the lattice, microstructure and
    /// grain growth, the engine's per-particle and per-bond arrays, the record, and the
    /// outputs written from memory (`bonds.csv`, the crack map at 8 pixels per r0).
    pub fn memory_estimate(config: &RunConfig) -> u64 {
        let (nx, ny) = (config.lattice.nx as u64, config.lattice.ny as u64);
        let n = nx * ny;
        let b = (Lattice::bond_count(config.lattice.nx, config.lattice.ny)) as u64;
        let real = match config.precision {
            crate::config::Precision::F32 => 4,
            crate::config::Precision::F64 => 8,
        };
        // Bond: topology 12, class and pre-broken flag 2, engine constants 5 reals and a
        // break step 4, the record's break step 4, its bonds.csv line about 40.
        let per_bond = 12 + 2 + 5 * real + 4 + 4 + 40;
        // Particle: neighbour slots 24, grain id 4, grain growth about 40, state, forces and
        // scratch 8 reals, crack-map pixels (8 x 7 px of RGB, and the PNG's copy) 340.
        let per_particle = 24 + 4 + 40 + 8 * real + 340;
        n * per_particle + b * per_bond + (16 << 20)
    }

    /// The reference case of MODEL.md.
    pub fn reference() -> Self {
        Sample::build(&RunConfig::default()).expect("the reference config is valid")
    }
}

/// What a config asks for, checked without building anything of the lattice's size.
pub struct Plan {
    /// Resolved material constants.
    pub material: Material,
    /// The load.
    pub impact: Impact,
    /// Bonds to break before the run.
    pub n_prebroken: usize,
}

impl Plan {
    fn of(config: &RunConfig) -> Result<Self> {
        config.validate()?;
        let material = config.material.resolve()?;
        let (nx, ny) = (config.lattice.nx, config.lattice.ny);
        Lattice::check_size(nx, ny)?;
        crate::resources::check_memory(
            Sample::memory_estimate(config),
            "lattice",
            &format!("a {nx} x {ny} run"),
            "use a smaller lattice.nx x lattice.ny",
        )?;
        let ic = &config.impact;
        let impact = Impact::new(
            nx,
            ic.f_max,
            ic.width,
            ic.center,
            ic.rise_steps,
            ic.fall_steps,
        )?;
        let n_bonds = Lattice::bond_count(nx, ny);
        let n_prebroken =
            microcracks::prebroken_count(&config.microstructure.microcracks, n_bonds)?;
        if let Some(r) = config.microstructure.grains.radius {
            crate::microstructure::grains::check_radius(nx, ny, r)?;
        }
        let classes = if config.microstructure.grains.enabled() {
            phases::possible_classes(&config.microstructure, &material)?
        } else {
            vec![crate::microstructure::matrix_class(&material)]
        };
        let dt_critical = stability::critical_time_step(&classes, material.mass);
        if config.run.dt >= dt_critical {
            return Err(dt_error(dt_critical, config.run.dt));
        }
        Ok(Plan {
            material,
            impact,
            n_prebroken,
        })
    }
}

fn dt_error(dt_critical: f64, dt: f64) -> Error {
    Error::config(
        "run.dt",
        format!("must be below the stability limit of velocity Verlet for this lattice, {dt_critical:.4e} s (2 / omega_max), got {} s", num(dt)),
    )
}
