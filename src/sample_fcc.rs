//! A sample on the FCC lattice (MODEL.md section 9), ready for [`crate::engine::fcc`]:
//! lattice, material, bond classes and pre-broken bonds, the pulse on a disc of layer 0's
//! particles, and the time integration.

use crate::config::{Boundary, Edge, LatticeKind, ProfileConfig, RunConfig};
use crate::error::{num, Error, Result};
use crate::lattice::fcc::FccLattice;
use crate::lattice::fcc_faces::{face_axes, face_disc};
use crate::lattice::shape;
pub use crate::microstructure::fcc_grains::FccPhases;
use crate::microstructure::fcc_grains::{self, FccGrains};
use crate::microstructure::phases::{paint_bonds, possible_classes};
use crate::microstructure::{matrix_class, microcracks};
use crate::model::fcc_projectile::Sphere;
use crate::model::fcc_stages::{self, FccStage};
use crate::model::held::Held;
use crate::model::impact::{profile_force, Profile};
use crate::model::{fcc, BondClass, Material};

/// The pulse of MODEL.md sections 4 and 8 (triangle, rectangle or table), normal to
/// layer 0 (`+z`, into the block).
#[derive(Clone, Debug, PartialEq)]
pub struct DiscPulse {
    /// Peak force per loaded particle, N (triangle and rectangle).
    pub f_max: f64,
    /// Steps from 0 to the peak.
    pub rise_steps: u32,
    /// Steps from the peak back to 0.
    pub fall_steps: u32,
    /// Shape in time.
    pub profile: Profile,
}

impl DiscPulse {
    /// The source's triangle of `f_max` over `rise_steps` up and `fall_steps` down.
    pub fn triangle(f_max: f64, rise_steps: u32, fall_steps: u32) -> Self {
        DiscPulse {
            f_max,
            rise_steps,
            fall_steps,
            profile: Profile::Triangle,
        }
    }

    /// Force per loaded particle at step `n`, N.
    pub fn force_at(&self, n: u32) -> f64 {
        profile_force(
            &self.profile,
            self.f_max,
            self.rise_steps,
            self.fall_steps,
            n,
        )
    }
}

/// Radius of the loaded disc when `impact.radius` is not given, r0: about the source's ten
/// loaded particles across.
pub const DEFAULT_DISC_RADIUS: f64 = 5.0;

/// Whether `c`'s pulse pushes at all: a table's forces are its own, whatever f_max.
fn pulse_loads(c: &RunConfig) -> bool {
    let table = !matches!(&c.impact.profile, ProfileConfig::Named(n) if n == "triangle" || n == "rectangle");
    c.impact.f_max > 0.0 || table
}

/// Refuses, naming the key, the parts of a config the FCC engine does not run yet.
fn refuse_what_fcc_lacks(c: &RunConfig) -> Result<()> {
    let b = &c.boundaries;
    let periodic = [b.left, b.right].contains(&Boundary::Periodic);
    let loads = pulse_loads(c);
    if let Some(t) = &c.tension {
        if loads && t.axis.index() == face_axes(c.impact.edge).0 {
            return Err(Error::config(
                "impact.edge",
                format!(
                    "loads a grip face of the tension test along {}: pull along another axis beside a pulse, load another face, or leave impact out",
                    ["x", "y", "z"][t.axis.index()]
                ),
            ));
        }
    }
    if periodic && c.lattice.nx < 5 {
        return Err(Error::config(
            "lattice.nx",
            format!(
                "must be at least 5 with periodic left and right faces on the fcc lattice (a partner is up to two sites along the row), got {}",
                c.lattice.nx
            ),
        ));
    }
    crate::model::fcc_projectile::check_faces(c)?;
    Ok(())
}

/// Everything the FCC engine needs, in SI units.
#[derive(Clone, Debug)]
pub struct FccSample {
    /// Resolved material constants (the 3D derivation, [`crate::model::fcc`]).
    pub material: Material,
    /// Lattice topology.
    pub lattice: FccLattice,
    /// Bond classes; index 0 is the matrix.
    pub classes: Vec<BondClass>,
    /// Class of every bond.
    pub bond_class: Vec<u8>,
    /// Whether each bond is broken before the run.
    pub prebroken: Vec<bool>,
    /// Particles the pulse pushes (a disc of layer 0), ascending.
    pub loaded: Vec<u32>,
    /// The pulse.
    pub pulse: DiscPulse,
    /// Time step, s.
    pub dt: f64,
    /// Whether bonds break.
    pub breaking: bool,
    /// The grains, when the sample has them (bonds between two are of a boundary class).
    pub grains: Option<FccGrains>,
    /// The phases of the grains, when `microstructure.phases` lists some.
    pub phases: Option<FccPhases>,
    /// The fixed faces (`boundaries.*`): `top` layer 0, `bottom` the last layer, `left`
    /// and `right` the first and last site of every row. Their particles never move.
    pub held: Held,
    /// The loads one after another (`stages`; one stage of `run.steps` with the
    /// top-level tension test and damping without them).
    pub stages: Vec<FccStage>,
    /// Whether the config listed `stages`.
    pub staged: bool,
    /// The face the pulse loads (`impact.edge`): `top` layer 0 (pushing along +z),
    /// `bottom` the last layer (-z), `left` the first site of every row (+x), `right` the
    /// last (-x).
    pub load_face: Edge,
}

impl FccSample {
    /// An unloaded, intact `nx x ny x nz` block of `material` stepped with `dt` (below the
    /// FCC stability limit).
    pub fn new(material: Material, nx: usize, ny: usize, nz: usize, dt: f64) -> Result<Self> {
        let lattice = FccLattice::new(nx, ny, nz, material.r0)?;
        Self::on(material, lattice, dt)
    }

    /// An unloaded sample of `material` on `lattice` (whole or cut by a shape), stepped
    /// with `dt`.
    pub fn on(material: Material, lattice: FccLattice, dt: f64) -> Result<Self> {
        material.validate()?;
        let classes = vec![matrix_class(&material)];
        check_dt(dt, &classes, material.mass)?;
        let n_bonds = lattice.n_bonds();
        Ok(FccSample {
            material,
            lattice,
            classes,
            bond_class: vec![0; n_bonds],
            prebroken: vec![false; n_bonds],
            loaded: Vec::new(),
            pulse: DiscPulse::triangle(0.0, 250, 250),
            dt,
            breaking: true,
            grains: None,
            phases: None,
            held: Held::default(),
            stages: vec![FccStage {
                name: "stage0".into(),
                first: 0,
                steps: 0,
                tension: None,
                damping: 0.0,
                projectile: None,
            }],
            staged: false,
            load_face: Edge::Top,
        })
    }

    /// Builds the sample an fcc config describes (`lattice.kind = "fcc"`), refusing by
    /// name what the FCC engine does not run yet.
    pub fn build(config: &RunConfig) -> Result<Self> {
        Self::check_plan(config)?;
        let l = &config.lattice;
        let material = config.material.resolve_fcc()?;
        let mut sites = FccLattice::sites(l.nx, l.ny, l.nz, material.r0)?;
        sites.periodic_x = config.boundaries.periodic_x();
        let present = shape::fcc_present_sites(&sites, &config.geometry)?;
        let lattice = FccLattice::with_present(sites, present)?;
        if lattice.n_bonds() == 0 {
            return Err(Error::config(
                "geometry",
                "leaves no bonds: every particle is isolated",
            ));
        }
        let mut s = FccSample::on(material, lattice, config.run.dt)?;
        let (stages, pulse, disc_of) = fcc_stages::resolve(config, &s.lattice)?;
        s.load_face = disc_of.edge;
        let centre = disc_of.center_point().map(|p| p.map(|x| x * s.material.r0));
        let radius = disc_of.radius.unwrap_or(DEFAULT_DISC_RADIUS);
        let loads = pulse.f_max > 0.0 || matches!(pulse.profile, Profile::Table(_));
        s = s.with_disc_pulse(radius, centre, pulse)?;
        if !loads {
            // No pulse (a tension test): no particle is loaded.
            s.loaded.clear();
        }
        s.stages = stages;
        s.staged = !config.stages.is_empty();
        let spheres = fcc_stages::spheres(config, &s.lattice, s.material.a)?;
        for (st, sphere) in s.stages.iter_mut().zip(spheres) {
            st.projectile = sphere;
        }
        let n_bonds = s.lattice.n_bonds();
        let count = microcrack_count(config, n_bonds);
        // Microcracks among the bonds no crack cuts (so their count is exact), as in 2D.
        let cut = shape::fcc_crack_bonds(&s.lattice, &config.geometry.cracks);
        let mut free = vec![true; n_bonds];
        for &b in &cut {
            free[b] = false;
        }
        let candidates: Vec<usize> = (0..n_bonds).filter(|&b| free[b]).collect();
        if count > candidates.len() {
            return Err(Error::config(
                "microstructure.microcracks",
                format!(
                    "pre-breaks {count} bonds, but only {} are left uncut by geometry.cracks",
                    candidates.len()
                ),
            ));
        }
        let chosen = microcracks::choose(candidates.len(), count, config.seed);
        s.prebroken = vec![false; n_bonds];
        for (k, &b) in candidates.iter().enumerate() {
            s.prebroken[b] = chosen[k];
        }
        for &b in &cut {
            s.prebroken[b] = true;
        }
        s.breaking = config.run.breaking;
        s.held = Held::of(&config.boundaries);
        if let Some(grains) = fcc_grains::of_config(config, &s.lattice)? {
            // One matrix class per phase and one boundary class per pair that meets
            // (MODEL.md section 5), as in 2D.
            let painted = paint_bonds(
                s.lattice.bonds.iter().copied(),
                &grains.ids,
                grains.n_grains,
                &s.material,
                &config.microstructure,
                config.seed,
            )?;
            s.classes = painted.classes;
            s.bond_class = painted.bond_class;
            if !config.microstructure.phases.is_empty() {
                let (of, names) = (painted.phase_of_grain, painted.phase_names);
                s.phases = Some(FccPhases::of(&s.lattice, &grains, of, names));
            }
            s.grains = Some(grains);
        }
        Ok(s)
    }

    /// Checks everything [`FccSample::build`] checks but the grains' growth, cheaply
    /// (nothing of the block's size is built): the keys the FCC engine runs, the
    /// material, the block, the memory a run needs, the time step against every bond
    /// class, the microcrack count, the grain radius and the loaded disc.
    pub fn check_plan(config: &RunConfig) -> Result<()> {
        config.validate()?;
        let l = &config.lattice;
        if l.kind != LatticeKind::Fcc {
            return Err(Error::config("lattice.kind", "must be \"fcc\" here"));
        }
        refuse_what_fcc_lacks(config)?;
        let material = config.material.resolve_fcc()?;
        FccLattice::check_size(l.nx, l.ny, l.nz)?;
        crate::resources::check_memory(
            Self::memory_estimate(config),
            "lattice",
            &format!("an {} x {} x {} fcc run", l.nx, l.ny, l.nz),
            "use a smaller lattice.nx x lattice.ny x lattice.nz",
        )?;
        let micro = &config.microstructure;
        let (classes, _) = Self::classes_of(config)?;
        check_dt(config.run.dt, &classes, material.mass)?;
        let n_bonds = FccLattice::bond_count_of(l.nx, l.ny, l.nz, config.boundaries.periodic_x());
        let count = microcrack_count(config, n_bonds);
        if count > n_bonds {
            return Err(Error::config(
                "microstructure.microcracks.count",
                format!("must be at most the block's {n_bonds} bonds, got {count}"),
            ));
        }
        // The sites alone (no bonds) place the disc and bound the grain radius.
        let mut sites = FccLattice::sites(l.nx, l.ny, l.nz, material.r0)?;
        sites.periodic_x = config.boundaries.periodic_x();
        sites.present = shape::fcc_present_sites(&sites, &config.geometry)?;
        if let Some(radius) = micro.grains.radius {
            fcc_grains::check_radius(&sites, radius)?;
        }
        if let Some(path) = &micro.grains.map {
            fcc_grains::read_labels(&sites, std::path::Path::new(path), fcc_grains::MAP_KEY)?;
        }
        let (_, pulse, disc_of) = fcc_stages::resolve(config, &sites)?;
        let b = &config.boundaries;
        let (face, held) = match disc_of.edge {
            Edge::Top => ("boundaries.top", b.top),
            Edge::Bottom => ("boundaries.bottom", b.bottom),
            Edge::Left => ("boundaries.left", b.left),
            Edge::Right => ("boundaries.right", b.right),
        };
        let loads = pulse.f_max > 0.0 || matches!(pulse.profile, Profile::Table(_));
        if loads && held != Boundary::Free {
            return Err(Error::config(
                face,
                "is not free, but the pulse loads that face: a pulse needs a free face (periodic left and right faces wrap onto each other)",
            ));
        }
        let radius = disc_of.radius.unwrap_or(DEFAULT_DISC_RADIUS);
        let centre = disc_of.center_point().map(|p| p.map(|x| x * material.r0));
        fcc_stages::spheres(config, &sites, material.a)?;
        face_disc(&sites, radius, centre, disc_of.edge).map(|_| ())
    }

    /// The bond classes a sample of `config` has (the matrix, and with grains its
    /// boundary class), and the lattice spacing, without building it.
    pub fn classes_of(config: &RunConfig) -> Result<(Vec<BondClass>, f64)> {
        let material = config.material.resolve_fcc()?;
        let micro = &config.microstructure;
        let classes = if micro.grains.enabled() {
            possible_classes(micro, &material)?
        } else {
            vec![matrix_class(&material)]
        };
        Ok((classes, material.r0))
    }

    /// Memory a run of `config` needs at its peak, bytes: the block's bonds, classes and
    /// break states, the fused step's padded arrays, the slot table built at the start,
    /// grain growth, and the outputs' copies of the break states.
    pub fn memory_estimate(config: &RunConfig) -> u64 {
        let l = &config.lattice;
        let n = (l.nx * l.ny * l.nz) as u64;
        // The padding: two sites each end of a row, a row and a layer each side.
        let padded = ((l.nx + 4) * (l.ny + 2) * (l.nz + 2)) as u64;
        let bonds = 6 * n;
        let real = match config.precision {
            crate::config::Precision::F32 => 4,
            crate::config::Precision::F64 => 8,
        };
        // Per padded site: displacements twice, velocities, forces (12 reals), six
        // limits and their bond indices, and an observation's six bond energies (6
        // reals). Per site: the slot table (96), its padded place (4) and, with grains,
        // their growth (about 60). Per bond: topology 8, class, pre-broken flag and slot 3,
        // break state 4 and a copy for the outputs 4.
        let grains = if config.microstructure.grains.enabled() {
            60
        } else {
            0
        };
        // A projectile keeps the sites it may touch (32 bytes each).
        let staged = config.stages.iter().any(|s| s.projectile.is_some());
        let sphere = if config.projectile.is_some() || staged {
            32
        } else {
            0
        };
        padded * (24 * real + 24) + n * (100 + grains + sphere) + bonds * 19 + (12 << 20)
    }

    /// Loads the particles of the load face closer than `radius` (r0) to `centre` (m, in
    /// the face: x, y on a layer, y, z on a side; `None`: the middle of its sites' bounding
    /// box) with `pulse`.
    pub fn with_disc_pulse(
        mut self,
        radius: f64,
        centre: Option<[f64; 2]>,
        pulse: DiscPulse,
    ) -> Result<Self> {
        self.loaded = face_disc(&self.lattice, radius, centre, self.load_face)?;
        self.pulse = pulse;
        Ok(self)
    }

    /// Breaks `round(fraction N_bonds)` bonds chosen with `seed` before the run (MODEL.md
    /// section 5, the same draw as in 2D).
    pub fn with_microcracks(mut self, fraction: f64, seed: u64) -> Self {
        let n = (fraction * self.lattice.n_bonds() as f64).round() as usize;
        self.prebroken = microcracks::choose(self.lattice.n_bonds(), n, seed);
        self
    }

    /// Whether any stage has a tension test.
    pub fn any_tension(&self) -> bool {
        self.stages.iter().any(|s| s.tension.is_some())
    }

    /// Whether any stage damps.
    pub fn any_damping(&self) -> bool {
        self.stages.iter().any(|s| s.damping != 0.0)
    }

    /// Whether any stage has a projectile (a sphere).
    pub fn any_projectile(&self) -> bool {
        self.stages.iter().any(|s| s.projectile.is_some())
    }

    /// The first stage's projectile, if any (a run without `stages`: `projectile`).
    pub fn projectile(&self) -> Option<&Sphere> {
        self.stages.iter().find_map(|s| s.projectile.as_ref())
    }

    /// Whether particle `p` is on a fixed face.
    pub fn is_held(&self, p: usize) -> bool {
        let l = &self.lattice;
        let [i, _, k] = l.ijk(p);
        let h = &self.held;
        (h.top && k == 0)
            || (h.bottom && k + 1 == l.nz)
            || (h.left && i == 0)
            || (h.right && i + 1 == l.nx)
    }

    /// Bonds of a boundary class (between two grains).
    pub fn n_boundary_bonds(&self) -> usize {
        let boundary: Vec<bool> = self
            .classes
            .iter()
            .map(|c| c.kind == crate::model::ClassKind::Boundary)
            .collect();
        self.bond_class
            .iter()
            .filter(|&&c| boundary[c as usize])
            .count()
    }

    /// The external force per loaded particle at step `n` along [`FccSample::load_axis`],
    /// N (pushing into the block: negative from the bottom and the right).
    pub fn force_at(&self, n: u32) -> f64 {
        let f = self.pulse.force_at(n);
        match self.load_face {
            Edge::Top | Edge::Left => f,
            Edge::Bottom | Edge::Right => -f,
        }
    }

    /// The axis the pulse pushes along: 2 (z) on a layer, 0 (x) on a side.
    pub fn load_axis(&self) -> usize {
        face_axes(self.load_face).0
    }
}

/// Bonds `config` breaks before the run on a block of `n_bonds`.
fn microcrack_count(config: &RunConfig, n_bonds: usize) -> usize {
    let m = &config.microstructure.microcracks;
    match (m.count, m.fraction) {
        (Some(c), _) => c,
        (None, Some(f)) => (f * n_bonds as f64).round() as usize,
        (None, None) => 0,
    }
}

/// Refuses a `run.dt` at or above the stability limit of `classes`.
fn check_dt(dt: f64, classes: &[BondClass], mass: f64) -> Result<()> {
    let limit = fcc::critical_time_step(classes, mass);
    if !(dt > 0.0 && dt < limit) {
        return Err(Error::config(
            "run.dt",
            format!(
                "must be above 0 and below the fcc lattice's stability limit 2 / omega_max = {limit:.4e} s (omega_max^2 = 8k/m), got {}",
                num(dt)
            ),
        ));
    }
    Ok(())
}
