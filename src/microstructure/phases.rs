//! Bond classes of a grained sample: one matrix class per phase, one boundary class per
//! pair of phases that meet (MODEL.md section 5 and `docs/microstructure.md`).

pub use crate::config::microstructure::{MAX_NAME, MAX_PHASES};
use crate::config::{InterfaceConfig, MicrostructureConfig, PhaseConfig};
use crate::error::{Error, Result};
use crate::lattice::Lattice;
use crate::microstructure::grains::{GrainMap, PHASE_STREAM};
use crate::microstructure::microcracks::seeded_rng;
use crate::model::material::break_length_for_energy;
use crate::model::{bond_law, BondClass, ClassKind, Material};

/// The bond classes and per-bond class index of a grained sample.
#[derive(Clone, Debug)]
pub struct Painted {
    /// Class table: the phases' matrix classes first (index = phase), then boundaries.
    pub classes: Vec<BondClass>,
    /// Class of every bond.
    pub bond_class: Vec<u8>,
    /// Phase of every grain.
    pub phase_of_grain: Vec<u8>,
    /// Phase names (`["matrix"]` without phases).
    pub phase_names: Vec<String>,
}

/// The matrix class of each phase (the material itself when no phases are listed).
fn phase_classes(cfg: &MicrostructureConfig, material: &Material) -> Result<Vec<BondClass>> {
    if cfg.phases.is_empty() {
        return Ok(vec![crate::microstructure::matrix_class(material)]);
    }
    cfg.phases
        .iter()
        .enumerate()
        .map(|(k, p): (usize, &PhaseConfig)| {
            let r0 = p.r0.unwrap_or(material.r0);
            // Default rc keeps the material's break strain (exactly material.rc when r0 is the material's).
            let rc = p.rc.unwrap_or_else(|| {
                if p.r0.is_some() {
                    material.rc / material.r0 * r0
                } else {
                    material.rc
                }
            });
            if rc <= r0 {
                return Err(Error::config(
                    format!("microstructure.phases[{k}].rc"),
                    format!("must be above the phase's r0 = {r0:e} m, got {rc:e} m"),
                ));
            }
            Ok(BondClass {
                name: p.name.clone(),
                kind: ClassKind::Matrix,
                a: p.a.unwrap_or(material.a),
                r0,
                rc,
            })
        })
        .collect()
}

/// The boundary class between phases `i <= j`.
fn boundary_class(
    cfg: &MicrostructureConfig,
    phases: &[BondClass],
    i: usize,
    j: usize,
) -> Result<BondClass> {
    let (pi, pj) = (&phases[i], &phases[j]);
    let found = cfg
        .interfaces
        .iter()
        .enumerate()
        .find(|(_, it): &(usize, &InterfaceConfig)| {
            let a = phases.iter().position(|p| p.name == it.phases[0]);
            let b = phases.iter().position(|p| p.name == it.phases[1]);
            (a, b) == (Some(i), Some(j)) || (a, b) == (Some(j), Some(i))
        });
    let (key, it) = match found {
        Some((k, it)) => (format!("microstructure.interfaces[{k}]"), Some(it)),
        None => ("microstructure.grains.gb_energy_ratio".to_string(), None),
    };
    let same = i == j;
    let a = it
        .and_then(|t| t.a)
        .unwrap_or(if same { pi.a } else { 0.5 * (pi.a + pj.a) });
    let r0 = it
        .and_then(|t| t.r0)
        .unwrap_or(if same { pi.r0 } else { 0.5 * (pi.r0 + pj.r0) });
    let rc = match it.and_then(|t| t.rc) {
        Some(rc) => rc,
        None => {
            let ratio = it
                .and_then(|t| t.energy_ratio)
                .unwrap_or(cfg.grains.gb_energy_ratio);
            if same && ratio == 1.0 && a == pi.a && r0 == pi.r0 {
                pi.rc // bit for bit the phase's own rc
            } else {
                let e_ref = pi.break_energy().min(pj.break_energy());
                break_length_for_energy(a, r0, ratio * e_ref).ok_or_else(|| {
                    Error::config(
                        key.clone(),
                        format!("the boundary's break energy {:.4e} J must be below its potential depth A = {a:.4e} J", ratio * e_ref),
                    )
                })?
            }
        }
    };
    if rc <= r0 {
        return Err(Error::config(
            key,
            format!("the boundary's rc = {rc:e} m must be above its r0 = {r0:e} m"),
        ));
    }
    let name = if phases.len() == 1 && cfg.phases.is_empty() {
        "gb".to_string()
    } else if same {
        format!("gb:{}", pi.name)
    } else {
        format!("{}/{}", pi.name, pj.name)
    };
    Ok(BondClass {
        name,
        kind: ClassKind::Boundary,
        a,
        r0,
        rc,
    })
}

/// Every class the phases can form (each phase's, and the boundary of every pair whether
/// or not it occurs), checked: what a sample may need, known before any grain exists.
pub fn possible_classes(cfg: &MicrostructureConfig, material: &Material) -> Result<Vec<BondClass>> {
    let phases = phase_classes(cfg, material)?;
    let mut all = phases.clone();
    for i in 0..phases.len() {
        for j in i..phases.len() {
            all.push(boundary_class(cfg, &phases, i, j)?);
        }
    }
    Ok(all)
}

/// Phase of each grain: grains in a seeded random order, each given the phase whose share
/// of the cumulative area contains the grain's middle, so area fractions are met to within
/// about one grain.
fn assign_phases(ids: &[u32], n_grains: usize, fractions: &[f64], seed: u64) -> Vec<u8> {
    if fractions.len() <= 1 {
        return vec![0; n_grains];
    }
    use rand::Rng;
    let mut rng = seeded_rng(seed, PHASE_STREAM);
    let mut order: Vec<usize> = (0..n_grains).collect();
    for k in (1..order.len()).rev() {
        let r = (((rng.next_u64() >> 32) * (k as u64 + 1)) >> 32) as usize;
        order.swap(k, r);
    }
    let mut sizes = vec![0usize; n_grains];
    for &g in ids {
        sizes[g as usize] += 1;
    }
    let total = ids.len() as f64;
    let mut bounds = Vec::with_capacity(fractions.len());
    let mut acc = 0.0;
    for f in fractions {
        acc += f;
        bounds.push(acc);
    }
    let mut phase = vec![0u8; n_grains];
    let mut done = 0.0;
    for g in order {
        let mid = (done + 0.5 * sizes[g] as f64) / total;
        done += sizes[g] as f64;
        phase[g] = bounds
            .iter()
            .position(|&b| mid < b)
            .unwrap_or(fractions.len() - 1) as u8;
    }
    phase
}

/// Paints classes onto the bonds of a grained sample.
pub fn paint(
    lattice: &Lattice,
    material: &Material,
    map: &GrainMap,
    cfg: &MicrostructureConfig,
    seed: u64,
) -> Result<Painted> {
    let bonds = lattice.bonds.iter().map(|b| [b.p, b.q]);
    paint_bonds(bonds, &map.ids, map.n_grains, material, cfg, seed)
}

/// [`paint`] on any lattice: `bonds` (their two ends, in bond order) between sites of
/// grain `ids` (`0..n_grains`).
pub fn paint_bonds(
    bonds: impl ExactSizeIterator<Item = [u32; 2]>,
    ids: &[u32],
    n_grains: usize,
    material: &Material,
    cfg: &MicrostructureConfig,
    seed: u64,
) -> Result<Painted> {
    let mut classes = phase_classes(cfg, material)?;
    let n_phases = classes.len();
    let fractions: Vec<f64> = cfg.phases.iter().map(|p| p.fraction).collect();
    let phase_of_grain = assign_phases(ids, n_grains, &fractions, seed);
    let mut pair_class = vec![u8::MAX; n_phases * n_phases];
    let mut bond_class = Vec::with_capacity(bonds.len());
    let phase_classes_only = classes.clone();
    for [p, q] in bonds {
        let (gp, gq) = (ids[p as usize], ids[q as usize]);
        let (pp, pq) = (
            phase_of_grain[gp as usize] as usize,
            phase_of_grain[gq as usize] as usize,
        );
        if gp == gq {
            bond_class.push(pp as u8);
            continue;
        }
        let (i, j) = (pp.min(pq), pp.max(pq));
        if pair_class[i * n_phases + j] == u8::MAX {
            if classes.len() >= u8::MAX as usize {
                return Err(Error::config(
                    "microstructure.phases",
                    "too many bond classes for a u8 index",
                ));
            }
            pair_class[i * n_phases + j] = classes.len() as u8;
            classes.push(boundary_class(cfg, &phase_classes_only, i, j)?);
        }
        bond_class.push(pair_class[i * n_phases + j]);
    }
    let phase_names = phase_classes_only.iter().map(|c| c.name.clone()).collect();
    Ok(Painted {
        classes,
        bond_class,
        phase_of_grain,
        phase_names,
    })
}

/// `rc_gb = r0 (1 - sqrt(ratio Phi(rc) / A))^(-1/6)` (MODEL.md section 5) in closed form.
pub fn gb_break_length(material: &Material, ratio: f64) -> Option<f64> {
    break_length_for_energy(
        material.a,
        material.r0,
        ratio * bond_law::potential(material.a, material.r0, material.rc),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rc_gb_matches_model_md() {
        let m = Material::al2o3();
        let phi_c = m.break_energy();
        for ratio in [
            0.0102, 0.0409, 0.0918, 0.163, 0.255, 0.366, 0.497, 0.648, 0.819, 1.0,
        ] {
            let rc = gb_break_length(&m, ratio).unwrap();
            let closed = m.r0 * (1.0 - (ratio * phi_c / m.a).sqrt()).powf(-1.0 / 6.0);
            assert!((rc - closed).abs() <= 1e-15 * closed, "{ratio}");
            let phi = bond_law::potential(m.a, m.r0, rc);
            assert!(
                (phi / (ratio * phi_c) - 1.0).abs() < 1e-8,
                "ratio {ratio}: {phi} vs {}",
                ratio * phi_c
            );
            assert!(rc > m.r0 && rc <= m.rc * (1.0 + 1e-12));
        }
    }

    #[test]
    fn phases_split_area_by_fraction() {
        let l = Lattice::new(80, 80, 1.0).unwrap();
        let labels: Vec<u32> = (0..l.n_particles())
            .map(|p| ((p % 80) / 4 + 20 * ((p / 80) / 4)) as u32)
            .collect();
        let map = GrainMap::from_labels(&l, &labels);
        assert_eq!(map.n_grains, 400);
        let ph = assign_phases(&map.ids, map.n_grains, &[0.8, 0.2], 5);
        let n1 = ph.iter().filter(|&&p| p == 1).count();
        assert!((75..=85).contains(&n1), "{n1}");
        assert_eq!(ph, assign_phases(&map.ids, map.n_grains, &[0.8, 0.2], 5));
    }
}
