//! `brittle.run`: one whole run, as `brittle run` makes it, kept in memory.

use std::path::PathBuf;

use brittle::engine::{run_with_frames, Frame, RunRecord};
use brittle::experiments::fcc_study::is_fcc;
use brittle::observers::{timeseries_header, Cell};
use brittle::outputs::crackmap::{self, CrackMapOptions};
use brittle::outputs::files::clear_run_outputs;
use brittle::outputs::lock::{check_writable, lock_dir};
use brittle::outputs::{write_run, Summary};
use brittle::Sample;
use numpy::PyArray1;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::arrays;
use crate::engines::{self, Choice};
use crate::interrupt::interruptible;
use crate::{config_of, to_py};

/// A finished run: its sample, record, frames and summary.
#[pyclass(frozen, module = "brittle._native")]
pub struct RunResult {
    sample: Sample,
    record: RunRecord,
    frames: Vec<Frame>,
    summary_json: String,
}

/// Checks a config as `brittle run --check` does; raises `ValueError` naming the key.
#[pyfunction]
#[pyo3(signature = (config_json, overrides))]
pub fn check(config_json: Option<&str>, overrides: Vec<String>) -> PyResult<()> {
    config_of(config_json, &overrides).map(|_| ())
}

/// Runs one simulation to the end with the GIL released (Ctrl-C stops it, raising
/// `KeyboardInterrupt`). With `out`, writes the files `brittle run --out` writes
/// (`summary.json` last). An fcc config runs as `brittle run` runs it (a
/// [`crate::fcc::FccRunResult`]).
#[pyfunction]
#[pyo3(signature = (config_json, overrides, engine, adapter, frames, out, threads))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    config_json: Option<&str>,
    overrides: Vec<String>,
    engine: &str,
    adapter: Option<String>,
    mut frames: Vec<u32>,
    out: Option<PathBuf>,
    threads: usize,
) -> PyResult<Py<PyAny>> {
    let config = config_of(config_json, &overrides)?;
    let choice = Choice::parse(engine)?;
    if choice == Choice::Gpu {
        brittle::engine::gpu::check_precision(config.precision).map_err(to_py)?;
    }
    frames.sort_unstable();
    frames.dedup();
    if let Some(&f) = frames.last().filter(|&&f| f > config.run.steps) {
        return Err(PyValueError::new_err(format!(
            "invalid setting `frames`: step {f} is past the end of the run; allowed: 0 to run.steps = {}",
            config.run.steps
        )));
    }
    if let Some(dir) = &out {
        check_writable(dir, "out").map_err(to_py)?;
    }
    let gpu = engines::open(choice, config.precision, adapter.as_deref()).map_err(to_py)?;
    if is_fcc(&config) {
        let r = crate::fcc::run(py, config, choice, gpu, frames, out, threads)?;
        return Ok(Bound::new(py, r)?.into_any().unbind());
    }
    let r = interruptible(py, move |stop| {
        let _lock = match &out {
            Some(dir) => Some(lock_dir(dir, "out")?),
            None => None,
        };
        let sample = Sample::build(&config)?;
        if let Some(dir) = &out {
            std::fs::create_dir_all(dir).map_err(|e| brittle::Error::io(dir, e))?;
            clear_run_outputs(dir)?;
        }
        let mut kept = Vec::new();
        let record = {
            let mut engine = engines::engine_for(&sample, gpu.as_deref(), threads)?;
            run_with_frames(
                engine.as_mut(),
                &sample,
                &frames,
                &mut |f| {
                    kept.push(f);
                    Ok(())
                },
                &mut |_| stop.check(),
            )?
        };
        let summary = match &out {
            Some(dir) => write_run(dir, &sample, &record)?,
            None => Summary::new(&sample, &record),
        };
        Ok(RunResult {
            summary_json: serde_json::to_string(&summary).expect("summary serialises"),
            sample,
            record,
            frames: kept,
        })
    })?;
    Ok(Bound::new(py, r)?.into_any().unbind())
}

#[pymethods]
impl RunResult {
    /// `summary.json` of the run, as JSON text.
    fn summary_json(&self) -> &str {
        &self.summary_json
    }

    /// The columns of `timeseries.csv` at full precision: counts as int64, times and
    /// energies as float64.
    fn timeseries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.sample;
        let rows: Vec<Vec<Cell>> = self
            .record
            .observations
            .iter()
            .map(|o| o.cells(s))
            .collect();
        let d = arrays::columns(py, &timeseries_header(s), &rows)?;
        let advance = brittle::outputs::files::crack_advance_um(s, &self.record);
        d.set_item(
            brittle::outputs::files::CRACK_ADVANCE_COLUMN,
            PyArray1::from_vec(py, advance),
        )?;
        Ok(d)
    }

    /// The bond table (the columns of `bonds.csv`); orientation and class as lists of
    /// names, turned into numpy string arrays by the Python layer.
    fn bonds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = &self.sample.lattice;
        let micro = &self.sample.microstructure;
        let d = PyDict::new(py);
        let ends = |f: fn(&brittle::lattice::Bond) -> u32| -> Vec<i64> {
            l.bonds.iter().map(|b| f(b) as i64).collect()
        };
        d.set_item("p", PyArray1::from_vec(py, ends(|b| b.p)))?;
        d.set_item("q", PyArray1::from_vec(py, ends(|b| b.q)))?;
        let orientation: Vec<&str> = l.bonds.iter().map(|b| b.orientation.label()).collect();
        d.set_item("orientation", orientation)?;
        let class: Vec<&str> = micro
            .bond_class
            .iter()
            .map(|&c| micro.classes[c as usize].name.as_str())
            .collect();
        d.set_item("bond_class", class)?;
        d.set_item("prebroken", PyArray1::from_vec(py, micro.prebroken.clone()))?;
        d.set_item(
            "break_step",
            arrays::break_steps(py, &self.record.break_steps),
        )?;
        Ok(d)
    }

    /// Reference sites, N x 2, m.
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        arrays::positions(py, &self.sample)
    }

    /// Steps of the frames kept, ascending.
    fn frame_steps(&self) -> Vec<u32> {
        self.frames.iter().map(|f| f.step).collect()
    }

    /// The frame at `step`: displacements and velocities (N x 2) and break steps.
    fn frame<'py>(&self, py: Python<'py>, step: u32) -> PyResult<Bound<'py, PyDict>> {
        let f = self
            .frames
            .iter()
            .find(|f| f.step == step)
            .ok_or_else(|| PyKeyError::new_err(step))?;
        arrays::state_dict(py, &f.state, &f.break_steps)
    }

    /// The crack map `brittle run` draws (`crack.png`): written to `path` (with its SVG
    /// beside it) when given, else returned as PNG bytes.
    #[pyo3(signature = (path=None))]
    fn crack_map<'py>(
        &self,
        py: Python<'py>,
        path: Option<PathBuf>,
    ) -> PyResult<Option<Bound<'py, PyBytes>>> {
        let opts = CrackMapOptions::final_state(&self.sample);
        let pic = py
            .detach(|| crackmap::render(&self.sample, &self.record.break_steps, &opts))
            .map_err(to_py)?;
        match path {
            Some(p) => pic.write(&p).map(|()| None).map_err(to_py),
            None => Ok(Some(PyBytes::new(py, &pic.png))),
        }
    }
}
