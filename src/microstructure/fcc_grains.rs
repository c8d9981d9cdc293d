//! Grains on the FCC lattice (MODEL.md section 9): the zero-temperature Potts growth of
//! [`crate::microstructure::grains`] over each site's 12 neighbours, grown until the mean
//! grain radius `R = (3 V / (4 pi))^(1/3)` (site volume `r0^3 / sqrt 2`) reaches the
//! target; a bond between two grains is a grain-boundary bond, as in 2D.

use crate::config::microstructure::GrainMethod;
use crate::config::RunConfig;
use crate::error::{Error, Result};
use crate::lattice::fcc::FccLattice;
use crate::lattice::NO_BOND;
use crate::microstructure::grain_map::{id_rows, pixel_label, read_map_file, MapFile};
use crate::microstructure::grains::{cluster_ids, grow_potts, Potts, DEFAULT_Q};
use crate::microstructure::voronoi;

/// Volume of one site, units of `r0^3`.
pub fn site_volume() -> f64 {
    1.0 / 2f64.sqrt()
}

/// Radius (r0) of a sphere of `sites` sites' volume.
pub fn radius_of(sites: f64) -> f64 {
    (3.0 * sites * site_volume() / (4.0 * std::f64::consts::PI)).cbrt()
}

/// The grains of a block.
#[derive(Clone, Debug, PartialEq)]
pub struct FccGrains {
    /// Grain id of every site, `0..n_grains`.
    pub ids: Vec<u32>,
    /// Number of grains.
    pub n_grains: usize,
}

impl FccGrains {
    /// The connected clusters of equal `labels` over the block's bonds.
    pub fn from_labels(l: &FccLattice, labels: &[u32]) -> Self {
        let pairs = l.bonds.iter().map(|&[p, q]| (p as usize, q as usize));
        let (ids, n_grains) = cluster_ids(labels, pairs);
        FccGrains { ids, n_grains }
    }

    /// Mean grain radius, r0.
    pub fn mean_radius(&self) -> f64 {
        radius_of(self.ids.len() as f64 / self.n_grains as f64)
    }

    /// Whether bond `[p, q]` joins two grains.
    pub fn is_boundary(&self, [p, q]: [u32; 2]) -> bool {
        self.ids[p as usize] != self.ids[q as usize]
    }
}

/// Largest target radius a block holds: a mean grain volume of at most a quarter of it.
pub fn max_radius(l: &FccLattice) -> f64 {
    radius_of(l.n_particles() as f64 / 4.0)
}

/// Checks a target grain radius against the block (its bonds are not needed).
pub fn check_radius(l: &FccLattice, target: f64) -> Result<()> {
    let max = max_radius(l);
    if !(1.0..=max).contains(&target) {
        return Err(Error::config(
            "microstructure.grains.radius",
            format!(
                "must be between 1 and {max:.2} (units of r0) on this {} x {} x {} block, so that the mean grain volume is at most 1/4 of the block; got {}",
                l.nx,
                l.ny,
                l.nz,
                crate::error::num(target)
            ),
        ));
    }
    Ok(())
}

/// Grows grains of mean radius `target` (r0) with `q` Potts states from `seed`; returns
/// them and the MCS they took.
pub fn grow(l: &FccLattice, target: f64, q: u32, seed: u64) -> Result<(FccGrains, f64)> {
    check_radius(l, target)?;
    let max = max_radius(l);
    let slots = l.neighbour_slots();
    let neighbours = slots.iter().map(|s| {
        s.iter()
            .filter(|e| e[0] != NO_BOND)
            .map(|e| e[1])
            .collect::<Vec<u32>>()
    });
    let potts = Potts::on_graph(neighbours, q, seed);
    let measure = |p: &Potts| {
        let g = FccGrains::from_labels(l, &p.state);
        let r = g.mean_radius();
        (g, r)
    };
    grow_potts(potts, target, measure, max, &mut |_, _| {})
}

/// The grain label of every site of block `l` (its sites; bonds unused) from the map file
/// at `path` (`key` names the setting in errors). A `.png` is the layers' cross-section:
/// each site takes the colour of the pixel at its position in its layer (the block's x-y
/// bounding box scaled to the picture, first pixel row at y = 0), so its grains are
/// columns through the layers. A `.csv` (or `.txt`) holds integer ids, rows of `nx`:
/// `ny` rows (the same ids in every layer) or `nz` x `ny` rows (layer 0's rows first: a
/// 3D map, as DREAM3D or Neper export on a grid).
pub fn read_labels(l: &FccLattice, path: &std::path::Path, key: &str) -> Result<Vec<u32>> {
    let allowed = ".png (one colour per grain, the layers' cross-section) or .csv (rows of nx integer ids: ny rows, or nz x ny)";
    match read_map_file(path, key, allowed)? {
        MapFile::Image(img) => {
            let [ex, ey, _] = l.extent();
            Ok((0..l.n_particles())
                .map(|p| {
                    let x = l.site(p);
                    pixel_label(&img, [x[0], x[1]], [ex, ey])
                })
                .collect())
        }
        MapFile::Text(text) => {
            let (ids, rows) = id_rows(&text, l.nx, key)?;
            if rows == l.ny {
                Ok(ids.iter().copied().cycle().take(l.n_particles()).collect())
            } else if rows == l.ny * l.nz {
                Ok(ids)
            } else {
                Err(Error::config(
                    key,
                    format!(
                        "has {rows} rows of ids; an fcc block takes lattice.ny = {} rows (every layer alike) or lattice.nz x lattice.ny = {} rows (layer 0's first)",
                        l.ny,
                        l.ny * l.nz
                    ),
                ))
            }
        }
    }
}

/// The phases of an FCC sample's grains (MODEL.md sections 5 and 9).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FccPhases {
    /// Phase names, in class order (phase `k` is class `k`).
    pub names: Vec<String>,
    /// Phase of every grain.
    #[serde(skip)]
    pub of_grain: Vec<u8>,
    /// Grains per phase.
    pub grains_per_phase: Vec<usize>,
    /// Volume (site) fraction of each phase.
    pub volume_fraction_per_phase: Vec<f64>,
}

impl FccPhases {
    /// The phases of `grains` on block `l` given by `of_grain`, named `names` (volume
    /// fractions over the present sites).
    pub(crate) fn of(
        l: &FccLattice,
        grains: &FccGrains,
        of_grain: Vec<u8>,
        names: Vec<String>,
    ) -> Self {
        let mut count = vec![0usize; names.len()];
        let mut sites = vec![0usize; names.len()];
        for &ph in &of_grain {
            count[ph as usize] += 1;
        }
        for (_, &g) in grains
            .ids
            .iter()
            .enumerate()
            .filter(|&(p, _)| l.is_present(p))
        {
            sites[of_grain[g as usize] as usize] += 1;
        }
        let n = l.n_present() as f64;
        FccPhases {
            names,
            of_grain,
            grains_per_phase: count,
            volume_fraction_per_phase: sites.iter().map(|&k| k as f64 / n).collect(),
        }
    }
}

/// The grains of `config` on `lattice` (none without `microstructure.grains`): grown or
/// read on the whole block, then cut by its shape, as a part is machined from a billet
/// (so a hole does not make grains of its own).
pub fn of_config(config: &RunConfig, lattice: &FccLattice) -> Result<Option<FccGrains>> {
    let g = &config.microstructure.grains;
    if !g.enabled() {
        return Ok(None);
    }
    let full;
    let whole = if lattice.present.is_some() {
        let mut sites = FccLattice::sites(lattice.nx, lattice.ny, lattice.nz, lattice.spacing)?;
        sites.periodic_x = lattice.periodic_x;
        full = FccLattice::with_present(sites, None)?;
        &full
    } else {
        lattice
    };
    let grains = match (g.radius, &g.map) {
        (Some(radius), _) if g.method == GrainMethod::Voronoi => {
            check_radius(whole, radius)?;
            let r0 = whole.spacing;
            let x: Vec<[f64; 3]> = (0..whole.n_particles())
                .map(|p| whole.site(p).map(|v| v / r0))
                .collect();
            let n = voronoi::seed_count(x.len(), site_volume(), radius, 3);
            let period = whole.periodic_x.then_some(whole.nx as f64);
            FccGrains::from_labels(whole, &voronoi::labels(&x, n, config.seed, period))
        }
        (Some(radius), _) => {
            let q = g.q.unwrap_or(DEFAULT_Q);
            grow(whole, radius, q, config.seed)?.0
        }
        (None, Some(path)) => {
            let labels = read_labels(whole, std::path::Path::new(path), MAP_KEY)?;
            FccGrains::from_labels(whole, &labels)
        }
        (None, None) => unreachable!("grains are enabled"),
    };
    Ok(Some(grains))
}

/// The key of a grain map file.
pub const MAP_KEY: &str = "microstructure.grains.map";
