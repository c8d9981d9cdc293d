//! The physical model of MODEL.md: material constants, the bond law and the impact load.
//!
//! Everything physical that the engines use is derived here, once.

pub mod bond_law;
pub mod breaks;
pub mod fcc;
pub mod fcc_projectile;
pub mod fcc_stages;
pub mod fcc_tension;
pub mod held;
pub mod impact;
pub mod material;
pub mod material_spec;
pub mod profile;
pub mod projectile;
pub mod stability;
pub mod stages;
pub mod tension;

pub use bond_law::{BondClass, BondConstants, ClassKind};
pub use breaks::{BrokenCounts, INTACT, PREBROKEN};
pub use impact::Impact;
pub use material::{Material, MaterialSpec};
