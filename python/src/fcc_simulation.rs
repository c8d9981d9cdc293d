//! The fcc side of `brittle.Simulation`: an FCC sample and the engine running it, stepped
//! from Python (`simulation.rs` hands fcc configs here).

use brittle::engine::fcc::FccStepping;
use brittle::engine::gpu::Gpu;
use brittle::engine::{EngineInfo, Stop};
use brittle::experiments::fcc_run::{cpu_threads, engine_for};
use brittle::outputs::fcc::timeseries_row;
use brittle::sample_fcc::FccSample;
use brittle::RunConfig;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::engines::Choice;
use crate::fcc::{gpu_for, positions, row_dict, xyz};

/// The sample and the run length and observation cadence its config asks for.
pub struct FccOwner {
    sample: FccSample,
    steps: u32,
    observe_every: u32,
}

type FccEngineBox<'s> = Box<dyn FccStepping + Send + 's>;

self_cell::self_cell!(
    /// An FCC sample and the engine running it (the engine borrows the sample).
    pub struct FccLive {
        owner: FccOwner,
        #[covariant]
        dependent: FccEngineBox,
    }
);

impl FccLive {
    /// Builds the sample of `config` and an engine at step 0 (on `gpu` where given and
    /// the kernels run it, else the CPU's on `threads`).
    pub fn build(
        config: &RunConfig,
        choice: Choice,
        gpu: Option<&Gpu>,
        threads: usize,
    ) -> brittle::Result<Self> {
        let owner = FccOwner {
            sample: FccSample::build(config)?,
            steps: config.run.steps,
            observe_every: config.run.observe_every,
        };
        FccLive::try_new(owner, |o| {
            let s = &o.sample;
            engine_for(s, config, gpu_for(choice, gpu, s), cpu_threads(s, threads))
        })
    }

    /// Steps done, run length, observation cadence, time step.
    pub fn counters(&self) -> (u32, u32, u32, f64) {
        let o = self.borrow_owner();
        (
            self.borrow_dependent().step(),
            o.steps,
            o.observe_every,
            o.sample.dt,
        )
    }

    /// Engine, precision, adapter and threads.
    pub fn info(&self) -> EngineInfo {
        self.borrow_dependent().info()
    }

    /// Advances `n` steps, looking at `stop` about every 1e6 particle-steps.
    pub fn advance(&mut self, n: u32, stop: &Stop) -> brittle::Result<()> {
        self.with_dependent_mut(|o, e| {
            let k = super::simulation::chunk(o.sample.lattice.n_particles());
            let mut left = n;
            while left > 0 {
                stop.check()?;
                let now = left.min(k);
                e.advance(now)?;
                left -= now;
            }
            Ok(())
        })
    }

    /// One row of `timeseries.csv` now.
    pub fn observe<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (cells, advance) = self
            .with_dependent_mut(|o, e| {
                let ob = e.observe()?;
                let row = timeseries_row(&o.sample, &ob);
                // The crack column from the bonds broken so far, as the run's file has it.
                let states = e.break_steps()?;
                let a = brittle::outputs::fcc::crack_advance_um(&o.sample, &[ob], &states)[0];
                Ok::<_, brittle::Error>((row, a))
            })
            .map_err(crate::to_py)?;
        row_dict(py, &self.borrow_owner().sample, &cells, advance)
    }

    /// Displacements (or, with `velocities`, velocities) now, N x 3.
    pub fn field<'py>(
        &mut self,
        py: Python<'py>,
        velocities: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let v = self
            .with_dependent_mut(|_, e| {
                if velocities {
                    e.velocities()
                } else {
                    e.displacements()
                }
            })
            .map_err(crate::to_py)?;
        xyz(py, &v)
    }

    /// Break state of every bond now.
    pub fn break_steps(&mut self) -> brittle::Result<Vec<u32>> {
        self.with_dependent_mut(|_, e| e.break_steps())
    }

    /// Reference sites, N x 3, m.
    pub fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        positions(py, &self.borrow_owner().sample)
    }
}
