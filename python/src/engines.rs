//! Which engine a Python call runs on, and the GPU devices opened for it.
//!
//! Opening a device (adapter, shader compilation) takes a noticeable fraction of a
//! second, and a notebook makes many calls: each device is opened once per process and
//! kept, keyed by the engine choice and adapter name.

use std::sync::{Arc, Mutex};

use brittle::config::Precision;
use brittle::engine::gpu::{Gpu, GpuEngine};
use brittle::engine::Engine;
use brittle::experiments::ensemble::{cpu_engine_threads, open_gpu};
use brittle::Sample;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The `engine=` argument: as `brittle run --engine`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    /// The CPU engine.
    Cpu,
    /// The GPU engine; an error without an adapter.
    Gpu,
    /// A hardware GPU if one is found, else the CPU.
    Auto,
}

impl Choice {
    /// Parses `engine=`; a `ValueError` names the argument and the allowed values.
    pub fn parse(s: &str) -> PyResult<Self> {
        match s {
            "cpu" => Ok(Choice::Cpu),
            "gpu" => Ok(Choice::Gpu),
            "auto" => Ok(Choice::Auto),
            other => Err(PyValueError::new_err(format!(
                "invalid setting `engine`: {other:?}; allowed: \"cpu\", \"gpu\" or \"auto\""
            ))),
        }
    }
}

type Opened = Vec<((Choice, Option<String>), Option<Arc<Gpu>>)>;

static OPENED: Mutex<Opened> = Mutex::new(Vec::new());

/// The GPU to run on, or `None` for the CPU engine, decided as the command line decides.
pub fn open(
    choice: Choice,
    precision: Precision,
    adapter: Option<&str>,
) -> brittle::Result<Option<Arc<Gpu>>> {
    if choice == Choice::Cpu {
        return Ok(None);
    }
    if precision != Precision::F32 {
        // The CLI's rule: an error for `gpu`, the CPU for `auto`.
        return Ok(open_gpu(choice == Choice::Gpu, precision, adapter)?.map(Arc::new));
    }
    let key = (choice, adapter.map(str::to_string));
    let mut opened = OPENED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, g)) = opened.iter().find(|(k, _)| *k == key) {
        return Ok(g.clone());
    }
    let g = open_gpu(choice == Choice::Gpu, precision, adapter)?.map(Arc::new);
    opened.push((key, g.clone()));
    Ok(g)
}

/// An engine for `sample` at step 0: on `gpu` if given, else the CPU engine in the
/// sample's precision on `threads` threads (0 = chosen by the sample's size).
pub fn engine_for<'s>(
    sample: &'s Sample,
    gpu: Option<&Gpu>,
    threads: usize,
) -> brittle::Result<Box<dyn Engine + Send + 's>> {
    Ok(match gpu {
        Some(g) => Box::new(GpuEngine::new(g, sample)?),
        None => cpu_engine_threads(sample, threads)?,
    })
}

/// The GPU adapters wgpu finds, as `brittle info` lists them (JSON text of a list).
#[pyfunction]
pub fn adapters(py: Python<'_>) -> PyResult<String> {
    let list = py.detach(brittle::engine::gpu::list_adapters);
    Ok(serde_json::to_string(&list).expect("adapter summaries serialise"))
}
