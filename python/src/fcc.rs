//! One run on the FCC lattice from Python (`lattice.kind = "fcc"`): `brittle.run` and
//! `brittle.Simulation` over the library calls `brittle run` makes for fcc, so the numbers
//! are the command line's to the bit. Arrays are N x 3.

use std::path::PathBuf;

use brittle::engine::fcc::FccFused;
use brittle::engine::gpu::Gpu;
use brittle::experiments::fcc_run::{cpu_threads, engine_for, simulate_fcc, write_fcc_run, FccRun};
use brittle::observers::Cell;
use brittle::outputs::fcc::{timeseries_columns, timeseries_row};
use brittle::outputs::fcc_export::FccFrame;
use brittle::outputs::fcc_pictures::face_picture;
use brittle::outputs::files::clear_run_outputs;
use brittle::outputs::lock::lock_dir;
use brittle::sample_fcc::FccSample;
use brittle::RunConfig;
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::arrays;
use crate::engines::Choice;
use crate::interrupt::interruptible;
use crate::to_py;

/// Per-particle vectors as one N x 3 array.
pub fn xyz<'py>(py: Python<'py>, v: &[[f64; 3]]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat).reshape([v.len(), 3])
}

/// Reference sites of `s`, N x 3, m.
pub fn positions<'py>(py: Python<'py>, s: &FccSample) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let l = &s.lattice;
    let sites: Vec<[f64; 3]> = (0..l.n_particles()).map(|p| l.site(p)).collect();
    xyz(py, &sites)
}

/// One row of `timeseries.csv` of a run of `s` as Python values, column by column.
pub fn row_dict<'py>(
    py: Python<'py>,
    s: &FccSample,
    cells: &[Cell],
    advance_um: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, c) in timeseries_columns(s).iter().zip(cells) {
        match *c {
            Cell::Count(n) => d.set_item(name, n)?,
            Cell::Time(x) | Cell::Energy(x) => d.set_item(name, x)?,
        }
    }
    d.set_item(brittle::outputs::files::CRACK_ADVANCE_COLUMN, advance_um)?;
    Ok(d)
}

/// The GPU an fcc run takes: with `auto`, none for a sample the GPU's kernels cannot run
/// (bond classes of different stiffness), as `brittle run` decides.
pub fn gpu_for<'g>(choice: Choice, gpu: Option<&'g Gpu>, s: &FccSample) -> Option<&'g Gpu> {
    gpu.filter(|_| choice != Choice::Auto || FccFused::<f32>::applies(s))
}

/// A finished fcc run: its sample, record, frames and summary.
#[pyclass(frozen, module = "brittle._native")]
pub struct FccRunResult {
    sample: FccSample,
    run: FccRun,
    frames: Vec<FccFrame>,
    summary_json: String,
}

/// Runs `config` (an fcc config, checked) to the end as `brittle run` does, keeping the
/// states at `frames`; with `out`, writes `brittle run --out`'s files there (without
/// exports; `summary.json` last).
pub fn run(
    py: Python<'_>,
    config: RunConfig,
    choice: Choice,
    gpu: Option<std::sync::Arc<Gpu>>,
    frames: Vec<u32>,
    out: Option<PathBuf>,
    threads: usize,
) -> PyResult<FccRunResult> {
    interruptible(py, move |stop| {
        let _lock = match &out {
            Some(dir) => Some(lock_dir(dir, "out")?),
            None => None,
        };
        let sample = FccSample::build(&config)?;
        if let Some(dir) = &out {
            std::fs::create_dir_all(dir).map_err(|e| brittle::Error::io(dir, e))?;
            clear_run_outputs(dir)?;
        }
        let mut kept = Vec::new();
        let run = {
            let gpu = gpu_for(choice, gpu.as_deref(), &sample);
            let threads = cpu_threads(&sample, threads);
            let mut e = engine_for(&sample, &config, gpu, threads)?;
            simulate_fcc(
                &sample,
                e.as_mut(),
                &config,
                &frames,
                &mut |f| {
                    kept.push(f);
                    Ok(())
                },
                &mut |_| stop.check(),
            )?
        };
        if let Some(dir) = &out {
            write_fcc_run(
                dir,
                &sample,
                &run,
                &[],
                brittle::outputs::bonds_table::BondRows::Auto,
            )?;
        }
        Ok(FccRunResult {
            summary_json: serde_json::to_string(&run.summary).expect("summary serialises"),
            sample,
            run,
            frames: kept,
        })
    })
}

#[pymethods]
impl FccRunResult {
    /// `summary.json` of the run, as JSON text.
    fn summary_json(&self) -> &str {
        &self.summary_json
    }

    /// The columns of `timeseries.csv` at full precision: counts as int64, times and
    /// energies as float64.
    fn timeseries<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let rows: Vec<Vec<Cell>> = self
            .run
            .observations
            .iter()
            .map(|o| timeseries_row(&self.sample, o))
            .collect();
        let d = arrays::columns(py, &timeseries_columns(&self.sample), &rows)?;
        let advance = self.run.crack_advance_um.clone();
        d.set_item(
            brittle::outputs::files::CRACK_ADVANCE_COLUMN,
            PyArray1::from_vec(py, advance),
        )?;
        Ok(d)
    }

    /// The bond table: ends, direction (`0`, `p60`, `m60` within a layer, `layer`
    /// between layers), class, pre-broken flag and break step.
    fn bonds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.sample;
        let l = &s.lattice;
        let d = PyDict::new(py);
        let end = |i: usize| -> Vec<i64> { l.bonds.iter().map(|b| b[i] as i64).collect() };
        d.set_item("p", PyArray1::from_vec(py, end(0)))?;
        d.set_item("q", PyArray1::from_vec(py, end(1)))?;
        let orientation: Vec<&str> = (0..l.n_bonds()).map(|b| l.orientation_label(b)).collect();
        d.set_item("orientation", orientation)?;
        let class: Vec<&str> = s
            .bond_class
            .iter()
            .map(|&c| s.classes[c as usize].name.as_str())
            .collect();
        d.set_item("bond_class", class)?;
        d.set_item("prebroken", PyArray1::from_vec(py, s.prebroken.clone()))?;
        d.set_item("break_step", arrays::break_steps(py, &self.run.break_steps))?;
        Ok(d)
    }

    /// Reference sites, N x 3, m.
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        positions(py, &self.sample)
    }

    /// Steps of the frames kept, ascending.
    fn frame_steps(&self) -> Vec<u32> {
        self.frames.iter().map(|f| f.step).collect()
    }

    /// The frame at `step`: displacements and velocities (N x 3) and break steps.
    fn frame<'py>(&self, py: Python<'py>, step: u32) -> PyResult<Bound<'py, PyDict>> {
        let f = self
            .frames
            .iter()
            .find(|f| f.step == step)
            .ok_or_else(|| PyKeyError::new_err(step))?;
        let d = PyDict::new(py);
        d.set_item("displacements", xyz(py, &f.u)?)?;
        d.set_item("velocities", xyz(py, &f.v)?)?;
        d.set_item("break_step", arrays::break_steps(py, &f.break_steps))?;
        Ok(d)
    }

    /// The picture `brittle run` draws as `crack.png` (broken bonds seen from the impact
    /// face, coloured by depth): written to `path` when given, else returned as PNG bytes.
    #[pyo3(signature = (path=None))]
    fn crack_map<'py>(
        &self,
        py: Python<'py>,
        path: Option<PathBuf>,
    ) -> PyResult<Option<Bound<'py, PyBytes>>> {
        let top = py
            .detach(|| face_picture(&self.sample, &self.run.break_steps))
            .map_err(to_py)?;
        match path {
            Some(p) => top.write(&p).map(|()| None).map_err(to_py),
            None => Ok(Some(PyBytes::new(py, &top.png))),
        }
    }
}
