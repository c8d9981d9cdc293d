//! Microstructure painted onto the lattice bond by bond (MODEL.md section 5): bond classes
//! and pre-broken bonds.

pub mod fcc_grains;
pub mod grain_map;
pub mod grains;
pub mod microcracks;
pub mod phases;
pub mod voronoi;

use serde::Serialize;

use crate::config::microstructure::GrainMethod;
use crate::config::MicrostructureConfig;
use crate::error::Result;
use crate::lattice::Lattice;
use crate::model::{BondClass, ClassKind, Material};

/// Per-bond classes and the pre-broken set of one sample.
#[derive(Clone, Debug)]
pub struct Microstructure {
    /// The class table; index 0 is the matrix.
    pub classes: Vec<BondClass>,
    /// Class index of every bond.
    pub bond_class: Vec<u8>,
    /// Whether each bond is broken before the run.
    pub prebroken: Vec<bool>,
    /// Grain id of every particle, when the sample has grains.
    pub grain_of_particle: Option<Vec<u32>>,
    /// How the grains were made and their statistics, when the sample has grains.
    pub grains: Option<GrainInfo>,
}

/// Statistics of a sample's grains (`grains.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GrainInfo {
    /// `"potts"` (grown), `"voronoi"` or the map file read.
    pub source: String,
    /// Target mean radius, units of r0 (grown grains only).
    pub target_radius: Option<f64>,
    /// Mean radius reached `sqrt(mean area / pi)`, units of r0.
    pub radius: f64,
    /// Number of grains (connected clusters).
    pub n_grains: usize,
    /// Bonds joining two grains.
    pub n_gb_bonds: usize,
    /// Monte Carlo steps of the growth (1 MCS = one attempt per site).
    pub mc_steps: Option<f64>,
    /// Mean grain area, units of r0^2 (a site is sqrt(3)/2 r0^2).
    pub mean_area: f64,
    /// Number of Potts states (grown grains only).
    pub q: Option<u32>,
    /// Seed of the growth and of the phase draw (written as a string, as every seed).
    #[serde(with = "crate::json::seed")]
    pub seed: u64,
    /// Wall time of the growth, s.
    pub wall_seconds: f64,
    /// Phase names, in class order.
    pub phase_names: Vec<String>,
    /// Phase of every grain.
    #[serde(skip)]
    pub phase_of_grain: Vec<u8>,
    /// Grains per phase.
    pub grains_per_phase: Vec<usize>,
    /// Area fraction of each phase.
    pub area_fraction_per_phase: Vec<f64>,
}

impl Microstructure {
    /// A single-class sample with no pre-broken bonds.
    pub fn homogeneous(material: &Material, n_bonds: usize) -> Self {
        Microstructure {
            classes: vec![matrix_class(material)],
            bond_class: vec![0; n_bonds],
            prebroken: vec![false; n_bonds],
            grain_of_particle: None,
            grains: None,
        }
    }

    /// Adds grains to `self` as `cfg` describes (nothing when it has none): grows or reads
    /// the map, gives grains their phases and paints the bond classes.
    pub fn add_grains(
        &mut self,
        lattice: &Lattice,
        material: &Material,
        cfg: &MicrostructureConfig,
        seed: u64,
    ) -> Result<()> {
        let g = &cfg.grains;
        if !g.enabled() {
            return Ok(());
        }
        let t0 = std::time::Instant::now();
        let q = g.q.unwrap_or(grains::DEFAULT_Q);
        // Grains are made on the whole lattice, then cut by the shape (as a part is
        // machined from a billet): an absent site is no grain of its own.
        let full;
        let cut = lattice;
        let lattice = if cut.present.is_some() {
            full = Lattice::with_shape(cut.nx, cut.ny, cut.spacing, None, cut.periodic_x)?;
            &full
        } else {
            cut
        };
        let (map, source, mc_steps) = match (&g.radius, &g.map) {
            (Some(r), _) if g.method == GrainMethod::Voronoi => {
                grains::check_radius(lattice.nx, lattice.ny, *r)?;
                let x: Vec<[f64; 3]> = (0..lattice.n_particles())
                    .map(|p| {
                        let [a, b] = lattice.site(p);
                        [a / lattice.spacing, b / lattice.spacing, 0.0]
                    })
                    .collect();
                let n = voronoi::seed_count(x.len(), grain_map::site_area(), *r, 2);
                let period = lattice.periodic_x.then_some(lattice.nx as f64);
                let labels = voronoi::labels(&x, n, seed, period);
                (
                    grains::GrainMap::from_labels(lattice, &labels),
                    "voronoi".to_string(),
                    None,
                )
            }
            (Some(r), _) => {
                grains::check_radius(lattice.nx, lattice.ny, *r)?;
                let growth = grains::grow(lattice, *r, q, seed, &mut |_, _| {})?;
                (growth.map, "potts".to_string(), Some(growth.mc_steps))
            }
            (None, Some(path)) => (
                grains::GrainMap::read(
                    lattice,
                    std::path::Path::new(path),
                    "microstructure.grains.map",
                )?,
                path.clone(),
                None,
            ),
            (None, None) => unreachable!("enabled"),
        };
        let painted = phases::paint(cut, material, &map, cfg, seed)?;
        let n_phases = painted.phase_names.len();
        let mut grains_per_phase = vec![0; n_phases];
        for &ph in &painted.phase_of_grain {
            grains_per_phase[ph as usize] += 1;
        }
        // Area fractions over the sites that hold particles.
        let mut sites_per_phase = vec![0usize; n_phases];
        for (_, &gr) in map
            .ids
            .iter()
            .enumerate()
            .filter(|&(p, _)| cut.is_present(p))
        {
            sites_per_phase[painted.phase_of_grain[gr as usize] as usize] += 1;
        }
        self.classes = painted.classes;
        self.bond_class = painted.bond_class;
        let n_gb_bonds = self.n_boundary_bonds();
        self.grains = Some(GrainInfo {
            source,
            target_radius: g.radius,
            radius: map.mean_radius(),
            n_grains: map.n_grains,
            n_gb_bonds,
            mc_steps,
            mean_area: map.mean_area(),
            q: g.radius.map(|_| q),
            seed,
            wall_seconds: t0.elapsed().as_secs_f64(),
            phase_names: painted.phase_names,
            phase_of_grain: painted.phase_of_grain,
            grains_per_phase,
            area_fraction_per_phase: sites_per_phase
                .iter()
                .map(|&s| s as f64 / cut.n_present() as f64)
                .collect(),
        });
        self.grain_of_particle = Some(map.ids);
        Ok(())
    }

    /// The grain map, when the sample has grains.
    pub fn grain_map(&self, lattice: &Lattice) -> Option<grains::GrainMap> {
        let ids = self.grain_of_particle.as_ref()?;
        let n_grains = ids.iter().max().map_or(0, |&m| m as usize + 1);
        Some(grains::GrainMap {
            nx: lattice.nx,
            ny: lattice.ny,
            ids: ids.clone(),
            n_grains,
        })
    }

    /// Number of pre-broken bonds.
    pub fn n_prebroken(&self) -> usize {
        self.prebroken.iter().filter(|&&b| b).count()
    }

    /// Number of bonds whose class is a boundary.
    pub fn n_boundary_bonds(&self) -> usize {
        self.bond_class
            .iter()
            .filter(|&&c| self.classes[c as usize].kind == ClassKind::Boundary)
            .count()
    }

    /// Kind of each class, for counting by class kind.
    pub fn class_kinds(&self) -> Vec<ClassKind> {
        self.classes.iter().map(|c| c.kind).collect()
    }
}

/// The matrix class of a material.
pub fn matrix_class(material: &Material) -> BondClass {
    BondClass {
        name: "matrix".into(),
        kind: ClassKind::Matrix,
        a: material.a,
        r0: material.r0,
        rc: material.rc,
    }
}
