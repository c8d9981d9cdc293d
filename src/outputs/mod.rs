//! Outputs of a run: `summary.json`, `timeseries.csv`, `bonds.csv` and `crack.png`.
//!
//! Every file is written under a temporary name and renamed into place, and
//! `summary.json` is written last: a directory with a `summary.json` holds a finished run.

pub mod bonds_table;
pub mod canvas;
pub mod crackmap;
pub mod export;
pub mod extras;
pub mod fcc;
pub mod fcc_crack_surface;
pub mod fcc_export;
pub mod fcc_fields;
pub mod fcc_pictures;
pub mod fcc_tables;
pub mod fields;
pub mod files;
pub mod frames;
pub mod grainmap;
pub mod lammps;
pub mod lock;
pub mod plots;
pub mod summary;
pub mod vtk;

pub use files::{write_atomic, write_run};
pub use summary::Summary;
