//! Microstructure painted onto the lattice bond by bond (MODEL.md section 5): bond classes
//! and pre-broken bonds.

pub mod microcracks;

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
}

impl Microstructure {
    /// A single-class sample with no pre-broken bonds.
    pub fn homogeneous(material: &Material, n_bonds: usize) -> Self {
        Microstructure {
            classes: vec![matrix_class(material)],
            bond_class: vec![0; n_bonds],
            prebroken: vec![false; n_bonds],
            grain_of_particle: None,
        }
    }

    /// Number of pre-broken bonds.
    pub fn n_prebroken(&self) -> usize {
        self.prebroken.iter().filter(|&&b| b).count()
    }

    /// Number of bonds whose class is a boundary.
    pub fn n_boundary_bonds(&self) -> usize {
        self.bond_class.iter().filter(|&&c| self.classes[c as usize].kind == ClassKind::Boundary).count()
    }

    /// Kind of each class, for counting by class kind.
    pub fn class_kinds(&self) -> Vec<ClassKind> {
        self.classes.iter().map(|c| c.kind).collect()
    }
}

/// The matrix class of a material.
pub fn matrix_class(material: &Material) -> BondClass {
    BondClass { name: "matrix".into(), kind: ClassKind::Matrix, a: material.a, r0: material.r0, rc: material.rc }
}
