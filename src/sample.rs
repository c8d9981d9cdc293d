//! A sample ready to run: lattice, material, microstructure, load and time integration,
//! resolved and checked from a [`RunConfig`]. Both engines run a `Sample`.

use crate::config::RunConfig;
use crate::config::{Boundary, Edge};
use crate::error::{num, Error, Result};
use crate::lattice::{shape, Lattice};
use crate::microstructure::grains::GrainMap;
use crate::microstructure::{microcracks, phases, Microstructure};
use crate::model::impact::Profile;
use crate::model::stability;
use crate::model::stages::Stages;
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
    /// The loads in time: tension tests and damping per stage (the pulse is `impact`).
    pub stages: Stages,
}

impl Sample {
    /// Builds and checks the sample a config describes.
    pub fn build(config: &RunConfig) -> Result<Self> {
        let plan = Plan::of(config)?;
        let material = plan.material;
        let lattice = shaped_lattice(config, material.r0)?;
        let mut microstructure = Microstructure::homogeneous(&material, lattice.n_bonds());
        let cut = shape::crack_bonds(&lattice, &config.geometry.cracks);
        if plan.n_prebroken > 0 {
            // Microcracks among the bonds no crack cuts, so their count is exact.
            let mut free = vec![true; lattice.n_bonds()];
            for &b in &cut {
                free[b] = false;
            }
            let candidates: Vec<usize> = (0..lattice.n_bonds()).filter(|&b| free[b]).collect();
            let chosen = microcracks::choose(candidates.len(), plan.n_prebroken, config.seed);
            for (k, &b) in candidates.iter().enumerate() {
                microstructure.prebroken[b] = chosen[k];
            }
        }
        for &b in &cut {
            microstructure.prebroken[b] = true;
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
            stages: plan.stages,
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
    /// An fcc config is checked as [`crate::sample_fcc::FccSample::check_plan`] does.
    pub fn check_plan(config: &RunConfig) -> Result<()> {
        if config.lattice.kind == crate::config::LatticeKind::Fcc {
            return crate::sample_fcc::FccSample::check_plan(config);
        }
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
        let lattice = shaped_lattice(config, material.r0)?;
        GrainMap::read(
            &lattice,
            std::path::Path::new(path),
            "microstructure.grains.map",
        )
        .map(|_| ())
    }

    /// Memory a run of `config` needs at its peak, bytes: the lattice, microstructure and
    /// grain growth, the CPU engine's per-particle and per-bond arrays, the record, and
    /// the outputs written from memory (`bonds.csv`, the crack map within its pixel
    /// budget). The accounting of `brittle bench --scaling`'s peak-memory column.
    /// An fcc config's is [`crate::sample_fcc::FccSample::memory_estimate`].
    pub fn memory_estimate(config: &RunConfig) -> u64 {
        if config.lattice.kind == crate::config::LatticeKind::Fcc {
            return crate::sample_fcc::FccSample::memory_estimate(config);
        }
        let (nx, ny) = (config.lattice.nx as u64, config.lattice.ny as u64);
        let n = nx * ny;
        let b = (Lattice::bond_count(config.lattice.nx, config.lattice.ny)) as u64;
        let real = match config.precision {
            crate::config::Precision::F32 => 4,
            crate::config::Precision::F64 => 8,
        };
        let micro = &config.microstructure;
        let grains = micro.grains.enabled();
        // Bond constants are per bond only with several bond classes (grains or phases).
        let classes = grains || !micro.phases.is_empty();
        // Bond: topology 12, class and pre-broken flag 2, the engine's limit (1 real),
        // constants (4 reals, with several classes) and break step 4, the record's break
        // step 4; bonds.csv about 40 a listed bond (every bond up to the threshold, else
        // the broken ones: taken as a tenth).
        let per_bond = 12 + 2 + real + if classes { 4 * real } else { 0 } + 4 + 4;
        let csv = if b as usize <= crate::resources::BONDS_CSV_ALL_UP_TO {
            40 * b
        } else {
            4 * b
        };
        // Particle: state and forces 6 reals; with grains, the grain id 4 and grain growth
        // about 40 (its neighbour table, with the slot table built for it).
        let per_particle = 6 * real + if grains { 44 } else { 0 };
        // The crack map: RGB pixels and the PNG's copy, at 8 px per r0 within the budget.
        let longest = (nx as f64).max(ny as f64 * 0.866);
        let px = 8f64.min(crate::resources::MAX_SAMPLE_PIXELS / longest);
        let picture = (nx as f64 * px + 200.0) * (ny as f64 * 0.866 * px + 200.0) * 3.0 * 2.0;
        n * per_particle + b * per_bond + csv + picture as u64 + (12 << 20)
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
    /// The loads in time.
    pub stages: Stages,
}

impl Plan {
    fn of(config: &RunConfig) -> Result<Self> {
        config.validate()?;
        if config.lattice.kind == crate::config::LatticeKind::Fcc {
            return Err(Error::config(
                "lattice.kind",
                "\"fcc\" is the 3D sample (`brittle run`, `brittle study`, the Python API and both engines take it); `brittle paper` and the 2D benchmarks take the triangular lattice only",
            ));
        }
        let material = config.material.resolve()?;
        let (nx, ny) = (config.lattice.nx, config.lattice.ny);
        Lattice::check_size(nx, ny)?;
        crate::resources::check_memory(
            Sample::memory_estimate(config),
            "lattice",
            &format!("a {nx} x {ny} run"),
            "use a smaller lattice.nx x lattice.ny",
        )?;
        let (stages, impact) = crate::model::stages::resolve(config, material.r0, material.a)?;
        check_load_edge(config, &impact)?;
        check_stage_patches(config, &stages)?;
        // A shaped or periodic lattice is built to count its bonds (and to check that
        // the load lies on particles); the source's is counted without building it.
        let (n_bonds, n_cut) = if config.geometry.is_plain() && !config.boundaries.periodic_x() {
            (Lattice::bond_count(nx, ny), 0)
        } else {
            let l = shaped_lattice(config, material.r0)?;
            let patches = std::iter::once(("impact.center".to_string(), &impact)).chain(
                (stages.list.iter().enumerate()).filter_map(|(k, st)| {
                    Some((format!("stages.{k}.impact.center"), st.patch.as_ref()?))
                }),
            );
            for (key, patch) in patches {
                if let Some(p) = patch.particles().find(|&p| !l.is_present(p)) {
                    return Err(Error::config(
                        key,
                        format!("loads site {p} (column {}, row {}), which the geometry removes; move the loaded patch onto the sample", p % nx, p / nx),
                    ));
                }
            }
            (
                l.n_bonds(),
                shape::crack_bonds(&l, &config.geometry.cracks).len(),
            )
        };
        if n_bonds == 0 {
            return Err(Error::config(
                "geometry",
                "leaves no bonds: every particle is isolated",
            ));
        }
        let n_prebroken =
            microcracks::prebroken_count(&config.microstructure.microcracks, n_bonds)?;
        if n_prebroken > 0 && n_prebroken + n_cut >= n_bonds {
            return Err(Error::config(
                "microstructure.microcracks",
                format!(
                    "pre-breaks {n_prebroken} bonds, but only {} are left uncut by geometry.cracks",
                    n_bonds - n_cut - 1
                ),
            ));
        }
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
            stages,
        })
    }
}

/// The lattice `config` describes: its sites cut by the geometry, wrapped when periodic.
pub fn shaped_lattice(config: &RunConfig, r0: f64) -> Result<Lattice> {
    let (nx, ny) = (config.lattice.nx, config.lattice.ny);
    let present = shape::present_sites(nx, ny, &config.geometry, config.boundaries.periodic_x())?;
    Lattice::with_shape(nx, ny, r0, present, config.boundaries.periodic_x())
}

/// A load must push on particles that can move: not on a fixed edge.
fn check_load_edge(config: &RunConfig, impact: &Impact) -> Result<()> {
    let b = &config.boundaries;
    let held = b.of(impact.edge);
    let loads = impact.f_max > 0.0 || matches!(impact.profile, Profile::Table(_));
    if held != Boundary::Free && loads {
        return Err(Error::config(
            "impact.edge",
            format!("loads an edge whose boundary is {held:?}; a pulse needs a free edge"),
        ));
    }
    // A projectile strikes a free face (held or wrapped sites take no contact), and not
    // one that its stage's grips hold.
    for (key, p, tension) in config.projectiles() {
        let key = format!("{key}.edge");
        let face = b.of(p.edge);
        if face != Boundary::Free {
            return Err(Error::config(
                key,
                format!("strikes the {} face, whose boundary is {face:?}; a projectile needs a free face", p.edge.name()),
            ));
        }
        if let Some(t) = tension {
            let along_y = t.axis == crate::config::Axis::Y;
            let gripped = matches!(p.edge, Edge::Top | Edge::Bottom) == along_y;
            if gripped {
                let free = if along_y {
                    "left or right"
                } else {
                    "top or bottom"
                };
                return Err(Error::config(
                    key,
                    format!("strikes the {} face, which the tension test's grips hold (tension.axis = {}); strike the {free} face", p.edge.name(), if along_y { "y" } else { "x" }),
                ));
            }
        }
    }
    Ok(())
}

/// Each stage's pulse loads a free edge (a later stage's patch may differ from the first).
fn check_stage_patches(config: &RunConfig, stages: &Stages) -> Result<()> {
    for (k, st) in stages.list.iter().enumerate() {
        let Some(patch) = &st.patch else { continue };
        let held = config.boundaries.of(patch.edge);
        if held != Boundary::Free {
            return Err(Error::config(
                format!("stages.{k}.impact.edge"),
                format!("loads an edge whose boundary is {held:?}; a pulse needs a free edge"),
            ));
        }
    }
    Ok(())
}

fn dt_error(dt_critical: f64, dt: f64) -> Error {
    Error::config(
        "run.dt",
        format!("must be below the stability limit of velocity Verlet for this lattice, {dt_critical:.4e} s (2 / omega_max), got {} s", num(dt)),
    )
}
