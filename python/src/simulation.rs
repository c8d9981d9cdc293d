//! `brittle.Simulation`: a run driven step by step from Python.

use std::sync::{Mutex, MutexGuard};

use brittle::engine::{Engine, EngineInfo, INTACT};
use brittle::experiments::fcc_study::is_fcc;
use brittle::observers::{timeseries_header, Cell};
use brittle::Sample;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;
use crate::engines::{self, Choice};
use crate::fcc_simulation::FccLive;
use crate::interrupt::interruptible;
use crate::{config_of, to_py};

type EngineBox<'s> = Box<dyn Engine + Send + 's>;

self_cell::self_cell!(
    /// A sample and the engine running it (the engine borrows the sample).
    struct Live {
        owner: Sample,
        #[covariant]
        dependent: EngineBox,
    }
);

/// Steps between looks for Ctrl-C in `advance`: about 1e6 particle-steps, so a look
/// comes every few milliseconds whatever the sample's size.
pub(crate) fn chunk(n_particles: usize) -> u32 {
    (1_000_000 / n_particles.max(1)).clamp(1, 1000) as u32
}

/// A run on either lattice.
enum Kind {
    Triangle(Live),
    Fcc(FccLive),
}

/// A sample with an engine at some step; see the Python class's documentation.
#[pyclass(module = "brittle._native")]
pub struct Simulation {
    live: Mutex<Kind>,
}

impl Simulation {
    fn live(&self) -> MutexGuard<'_, Kind> {
        self.live.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Runs `f` on the triangle's engine with the GIL released, or `g` on the fcc run.
    fn with_engine<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&Sample, &mut dyn Engine) -> brittle::Result<T> + Send,
        g: impl FnOnce(&mut FccLive) -> brittle::Result<T> + Send,
    ) -> PyResult<T> {
        py.detach(|| match &mut *self.live() {
            Kind::Triangle(l) => l.with_dependent_mut(|s, e| f(s, e.as_mut() as &mut dyn Engine)),
            Kind::Fcc(l) => g(l),
        })
        .map_err(to_py)
    }

    /// Engine, precision, adapter and threads.
    fn info(&self) -> EngineInfo {
        match &*self.live() {
            Kind::Triangle(l) => l.borrow_dependent().info(),
            Kind::Fcc(l) => l.info(),
        }
    }

    /// Steps done, run length, observation cadence and time step.
    fn counters(&self) -> (u32, u32, u32, f64) {
        match &*self.live() {
            Kind::Triangle(l) => {
                let s = l.borrow_owner();
                (l.borrow_dependent().step(), s.steps, s.observe_every, s.dt)
            }
            Kind::Fcc(l) => l.counters(),
        }
    }
}

#[pymethods]
impl Simulation {
    /// Builds the sample and an engine at step 0.
    #[new]
    #[pyo3(signature = (config_json, overrides, engine, adapter, threads))]
    fn new(
        py: Python<'_>,
        config_json: Option<&str>,
        overrides: Vec<String>,
        engine: &str,
        adapter: Option<String>,
        threads: usize,
    ) -> PyResult<Self> {
        let config = config_of(config_json, &overrides)?;
        let choice = Choice::parse(engine)?;
        if choice == Choice::Gpu {
            brittle::engine::gpu::check_precision(config.precision).map_err(to_py)?;
        }
        let gpu = engines::open(choice, config.precision, adapter.as_deref()).map_err(to_py)?;
        let live = interruptible(py, move |_| {
            if is_fcc(&config) {
                return FccLive::build(&config, choice, gpu.as_deref(), threads).map(Kind::Fcc);
            }
            let sample = Sample::build(&config)?;
            Live::try_new(sample, |s| engines::engine_for(s, gpu.as_deref(), threads))
                .map(Kind::Triangle)
        })?;
        Ok(Simulation {
            live: Mutex::new(live),
        })
    }

    /// Steps done so far.
    #[getter]
    fn step(&self) -> u32 {
        self.counters().0
    }

    /// The run length the config asks for (`run.steps`).
    #[getter]
    fn steps(&self) -> u32 {
        self.counters().1
    }

    /// Time step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.counters().3
    }

    /// Steps between the observations of a whole run (`run.observe_every`).
    #[getter]
    fn observe_every(&self) -> u32 {
        self.counters().2
    }

    /// Engine, precision and adapter, as in `summary.json`.
    #[getter]
    fn engine(&self) -> (String, String, Option<String>) {
        let i = self.info();
        (i.engine, i.precision, i.adapter)
    }

    /// CPU threads stepping it (1 on the GPU engine).
    #[getter]
    fn threads(&self) -> usize {
        self.info().threads
    }

    /// Advances `n` steps with the GIL released. Ctrl-C stops it within a few
    /// milliseconds, raising `KeyboardInterrupt`; `step` then says where it stopped.
    fn advance(&self, py: Python<'_>, n: i64) -> PyResult<()> {
        let n = u32::try_from(n).map_err(|_| {
            PyValueError::new_err(format!(
                "invalid setting `n`: {n}; allowed: 0 to {}",
                u32::MAX
            ))
        })?;
        interruptible(py, |stop| match &mut *self.live() {
            Kind::Triangle(l) => l.with_dependent_mut(|s, e| {
                let k = chunk(s.lattice.n_particles());
                let mut left = n;
                while left > 0 {
                    stop.check()?;
                    let now = left.min(k);
                    e.advance(now)?;
                    left -= now;
                }
                Ok(())
            }),
            Kind::Fcc(l) => l.advance(n, stop),
        })
    }

    /// Counts and energies now: one row of `timeseries.csv` (column name -> value).
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        if let Kind::Fcc(l) = &mut *self.live() {
            return l.observe(py);
        }
        let (names, cells, advance) = self.with_engine(
            py,
            |s, e| {
                let o = e.observe()?;
                // The crack column from the bonds broken so far, as the run's file has it.
                let states = e.break_steps()?;
                let c = brittle::observers::cracks::cracks(&s.lattice, &states, &[o.step], s.dt);
                Ok((timeseries_header(s), o.cells(s), c.advance[0] * 1e6))
            },
            |_| unreachable!("fcc observes above"),
        )?;
        let d = PyDict::new(py);
        for (name, c) in names.iter().zip(cells) {
            match c {
                Cell::Count(n) => d.set_item(name, n)?,
                Cell::Time(x) | Cell::Energy(x) => d.set_item(name, x)?,
            }
        }
        d.set_item(brittle::outputs::files::CRACK_ADVANCE_COLUMN, advance)?;
        Ok(d)
    }

    /// Displacements now, N x 2 (N x 3 on fcc), m.
    #[getter]
    fn displacements<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.field(py, false)
    }

    /// Velocities now, N x 2 (N x 3 on fcc), m/s.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.field(py, true)
    }

    /// Break step of every bond: the step it broke, 0 if pre-broken, -1 if intact.
    #[getter]
    fn break_step<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let b = self.with_engine(py, |_, e| e.break_steps(), |l| l.break_steps())?;
        Ok(arrays::break_steps(py, &b))
    }

    /// Whether each bond is broken now (pre-broken or broken during the run).
    #[getter]
    fn broken<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let b = self.with_engine(py, |_, e| e.break_steps(), |l| l.break_steps())?;
        Ok(PyArray1::from_vec(
            py,
            b.iter().map(|&s| s != INTACT).collect(),
        ))
    }

    /// Reference sites, N x 2 (N x 3 on fcc), m.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        match &*self.live() {
            Kind::Triangle(l) => arrays::positions(py, l.borrow_owner()),
            Kind::Fcc(l) => l.positions(py),
        }
    }
}

impl Simulation {
    /// Displacements (or velocities) now as an array of the lattice's dimension.
    fn field<'py>(&self, py: Python<'py>, velocities: bool) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if let Kind::Fcc(l) = &mut *self.live() {
            return l.field(py, velocities);
        }
        let st = self.with_engine(py, |_, e| e.state(), |_| unreachable!("fcc above"))?;
        if velocities {
            arrays::xy(py, &st.vx, &st.vy)
        } else {
            arrays::xy(py, &st.ux, &st.uy)
        }
    }
}
