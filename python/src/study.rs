//! `brittle.study`: a study run (or resumed) as `brittle study` runs it.

use std::path::PathBuf;
use std::sync::Arc;

use brittle::config::Precision;
use brittle::experiments::runner::{run_study_records, Shard, StudyOptions};
use brittle::experiments::study::Study;
use brittle::outputs::lock::check_writable;
use brittle::resources::worker_threads;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::engines::{self, Choice};
use crate::interrupt::interruptible;
use crate::to_py;

/// Runs or resumes the study into `out` with the GIL released; Ctrl-C stops it
/// (finished runs are kept in `runs.jsonl`, and running again resumes). Returns the
/// records of this call's slice (every run of it, resumed and new), sorted by run, as
/// JSON text of a list.
#[pyfunction]
#[pyo3(signature = (study_json, out, engine, adapter, threads, shard, gpu_batch))]
#[allow(clippy::too_many_arguments)]
pub fn study(
    py: Python<'_>,
    study_json: &str,
    out: PathBuf,
    engine: &str,
    adapter: Option<String>,
    threads: usize,
    shard: Option<(usize, usize)>,
    gpu_batch: usize,
) -> PyResult<String> {
    let choice = Choice::parse(engine)?;
    let shard = shard
        .map(|(index, count)| {
            format!("{index}/{count}")
                .parse::<Shard>()
                .map_err(|e| PyValueError::new_err(format!("invalid setting `shard`: {e}")))
        })
        .transpose()?;
    if !(1..=65536).contains(&gpu_batch) {
        return Err(PyValueError::new_err(format!(
            "invalid setting `gpu_batch`: {gpu_batch}; allowed: 1 to 65536"
        )));
    }
    let study = Study::from_json(study_json).map_err(to_py)?;
    let (threads, note) = worker_threads(threads);
    if let Some(n) = note {
        eprintln!("{n}");
    }
    let f32_only = study
        .runs
        .iter()
        .all(|r| r.config.precision == Precision::F32);
    let precision = if f32_only {
        Precision::F32
    } else {
        Precision::F64
    };
    if choice == Choice::Gpu {
        brittle::engine::gpu::check_precision(precision).map_err(to_py)?;
    }
    check_writable(&out, "out").map_err(to_py)?;
    let gpu: Option<Arc<_>> =
        engines::open(choice, precision, adapter.as_deref()).map_err(to_py)?;
    let done = interruptible(py, move |stop| {
        let opts = StudyOptions {
            gpu,
            gpu_batch,
            stop: stop.clone(),
            ..StudyOptions::cpu(threads, shard)
        };
        run_study_records(&study, &out, &opts)
    })?;
    Ok(serde_json::to_string(&done.rows).expect("records serialise"))
}
