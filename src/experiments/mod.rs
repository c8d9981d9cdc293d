//! Experiments built from many runs: ensembles and benchmarks.

pub mod bench;
pub mod ensemble;
