//! `brittle._native`: the Rust side of the Python package `brittle`.
//!
//! The Python layer (`python/brittle/__init__.py`) turns configs into JSON text and the
//! results into dicts; everything that computes is here, over the same library calls the
//! command line makes, so a run from Python equals the CLI's run bit for bit.

mod arrays;
mod engines;
mod fcc;
mod fcc_simulation;
mod interrupt;
mod run;
mod simulation;
mod study;

use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// A library error as the Python exception a user expects: bad input is `ValueError`
/// (the message names the key and the allowed range, as on the command line), a file
/// problem `OSError`, a stop on request `KeyboardInterrupt`, anything else `RuntimeError`.
pub(crate) fn to_py(e: brittle::Error) -> PyErr {
    let msg = e.to_string();
    match e {
        brittle::Error::Config { .. } => PyValueError::new_err(msg),
        brittle::Error::Io { .. } => PyOSError::new_err(msg),
        brittle::Error::Interrupted => PyKeyboardInterrupt::new_err(msg),
        _ => PyRuntimeError::new_err(msg),
    }
}

/// The config a Python call describes: JSON text (or none, for the defaults) plus
/// `key=value` overrides, checked as the command line checks them.
pub(crate) fn config_of(
    config_json: Option<&str>,
    overrides: &[String],
) -> PyResult<brittle::RunConfig> {
    let config =
        brittle::RunConfig::from_json_with_overrides(config_json, overrides).map_err(to_py)?;
    if brittle::experiments::fcc_study::is_fcc(&config) {
        brittle::sample_fcc::FccSample::check_plan(&config).map_err(to_py)?;
    } else {
        brittle::Sample::check(&config).map_err(to_py)?;
    }
    Ok(config)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    brittle::engine::gpu::quiet_mesa();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(run::check, m)?)?;
    m.add_function(wrap_pyfunction!(study::study, m)?)?;
    m.add_function(wrap_pyfunction!(engines::adapters, m)?)?;
    m.add_class::<run::RunResult>()?;
    m.add_class::<fcc::FccRunResult>()?;
    m.add_class::<simulation::Simulation>()?;
    Ok(())
}
