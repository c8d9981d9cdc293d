//! The GPU engine: the step of [`crate::engine`] in WGSL compute kernels (wgpu), in f32.
//!
//! * [`GpuEngine`]: one sample, behind the [`Engine`] trait, so the run driver
//!   ([`run_to_end`](crate::engine::run_to_end)) and every output work unchanged.
//! * [`run_batch`]: many samples of one [`BatchKey`] (each with its own pre-broken bonds,
//!   bond classes, class table and `F_max`) advanced together in the same dispatches,
//!   split automatically into batches that fit the adapter's limits.
//!
//! The pipeline, by file: [`layout`] (every fact shared with WGSL, written into each
//! kernel's prelude), [`kernels`] (assembly, naga reflection, pipelines), [`packing`]
//! (samples to buffer contents, pure), [`buffers`], [`batch`] (recording the step),
//! `readback.rs` (observations, states), [`twin`] (the kernels on the CPU, for tests on any
//! machine) and [`profile`] (per-kernel times). Memory per replica and the step's
//! regrouping are in `docs/gpu.md`.

pub mod batch;
pub mod batch_key;
pub mod bindings;
pub mod buffers;
pub mod context;
pub mod discs;
pub mod drive;
pub mod fcc;
pub mod host;
pub mod kernels;
pub mod layout;
pub mod packing;
pub mod patches;
pub mod profile;
mod readback;
pub mod twin;
pub mod windows;

use std::sync::Arc;
use std::time::Instant;

pub use batch::Batch;
pub use context::{list_adapters, quiet_mesa, AdapterSummary, Caps, GpuContext};
pub use kernels::Kernels;
pub use packing::BatchKey;

use crate::config::Precision;
use crate::engine::{observation_steps, Engine, EngineInfo, Observation, RunRecord, State};
use crate::error::{Error, Result};
use crate::sample::Sample;

/// An opened device with its compiled kernels, shared by engines and batches.
pub struct Gpu {
    /// The device.
    pub ctx: Arc<GpuContext>,
    /// The kernels, compiled once.
    pub kernels: Kernels,
}

impl Gpu {
    /// Opens the best adapter, or the first whose name contains `adapter`.
    pub fn new(adapter: Option<&str>) -> Result<Self> {
        Self::with_dispatch_cap(adapter, None)
    }

    /// [`Gpu::new`] with at most `cap` workgroups per dispatch dimension (tests of samples
    /// that need several layers of the per-particle dispatch).
    pub fn with_dispatch_cap(adapter: Option<&str>, cap: Option<u32>) -> Result<Self> {
        let caps = Caps {
            groups: cap,
            ..Caps::default()
        };
        Self::with_caps(adapter, caps)
    }

    /// [`Gpu::new`] with the device's limits lowered to `caps` (tests of samples larger
    /// than a binding, which run in [`windows`]).
    pub fn with_caps(adapter: Option<&str>, caps: Caps) -> Result<Self> {
        // The shaders are parsed once: the adapter's needs and the pipelines come from it.
        let reflected = kernels::reflect_all()?;
        let need = kernels::storage_buffers_of(&reflected);
        let ctx = Arc::new(GpuContext::with_caps(adapter, need, caps)?);
        let kernels = Kernels::new(&ctx, reflected)?;
        Ok(Gpu { ctx, kernels })
    }

    /// Adapter name.
    pub fn adapter_name(&self) -> &str {
        &self.ctx.adapter.name
    }

    fn info(&self) -> EngineInfo {
        EngineInfo {
            engine: "gpu".into(),
            precision: "f32".into(),
            adapter: Some(self.ctx.adapter.name.clone()),
            threads: 1,
        }
    }

    /// Replicas of `sample`'s size that fit one batch on this device.
    pub fn max_replicas(&self, sample: &Sample) -> Result<usize> {
        packing::max_replicas(&self.ctx.limits, sample)
    }
}

/// The GPU engine for one sample.
pub struct GpuEngine {
    batch: Batch,
    info: EngineInfo,
}

impl GpuEngine {
    /// Uploads `sample` at step 0 on `gpu`. The sample must be in precision f32.
    pub fn new(gpu: &Gpu, sample: &Sample) -> Result<Self> {
        Ok(GpuEngine {
            batch: Batch::new(gpu.ctx.clone(), &gpu.kernels, &[sample])?,
            info: gpu.info(),
        })
    }
}

impl GpuEngine {
    /// Windows of particles and of bonds it steps in ([`Batch::windows`]).
    pub fn windows(&self) -> [usize; 2] {
        self.batch.windows()
    }

    /// Estimated and allocated device memory ([`Batch::device_memory`]).
    pub fn device_memory(&self) -> [u64; 2] {
        self.batch.device_memory()
    }
}

impl Engine for GpuEngine {
    fn info(&self) -> EngineInfo {
        self.info.clone()
    }

    fn step(&self) -> u32 {
        self.batch.step()
    }

    fn advance(&mut self, n: u32) -> Result<()> {
        self.batch.advance(n)
    }

    fn observe(&mut self) -> Result<Observation> {
        Ok(self.batch.observe()?.swap_remove(0))
    }

    fn advance_observing(
        &mut self,
        at: &[u32],
        progress: &mut dyn FnMut(u32) -> Result<()>,
    ) -> Result<Vec<Observation>> {
        Ok(self.batch.advance_observing(at, progress)?.swap_remove(0))
    }

    fn break_steps(&mut self) -> Result<Vec<u32>> {
        Ok(self.batch.break_steps()?.swap_remove(0))
    }

    fn state(&mut self) -> Result<State> {
        Ok(self.batch.states()?.swap_remove(0))
    }
}

/// The GPU engine computes in f32: any other precision is a config error naming
/// `precision`.
pub fn check_precision(precision: Precision) -> Result<()> {
    if precision != Precision::F32 {
        return Err(Error::config(
            "precision",
            format!(
                "the GPU engine computes in f32, got {}; set precision=f32 or use --engine cpu",
                precision.name()
            ),
        ));
    }
    Ok(())
}

/// Runs every sample to the end, as many replicas per batch as fit (at most `max_batch`
/// when given), observed at [`observation_steps`], as the run driver observes one run. Records come back in input
/// order; a record's `wall_seconds` is the wall time of the batch it ran in.
/// `progress` gets (samples finished, step of the current batch), after each block of
/// steps whose observations are read back together.
pub fn run_batch(
    gpu: &Gpu,
    samples: &[Sample],
    max_batch: Option<usize>,
    progress: &mut dyn FnMut(usize, u32) -> Result<()>,
) -> Result<Vec<RunRecord>> {
    let mut records = Vec::with_capacity(samples.len());
    let Some(first) = samples.first() else {
        return Ok(records);
    };
    let per = gpu
        .max_replicas(first)?
        .min(max_batch.unwrap_or(usize::MAX))
        .max(1);
    for chunk in samples.chunks(per) {
        let refs: Vec<&Sample> = chunk.iter().collect();
        let start = Instant::now();
        let mut batch = Batch::new(gpu.ctx.clone(), &gpu.kernels, &refs)?;
        let done = records.len();
        let at = observation_steps(chunk[0].steps, chunk[0].observe_every);
        let observations = batch.advance_observing(&at, &mut |step| progress(done, step))?;
        let breaks = batch.break_steps()?;
        let wall = start.elapsed().as_secs_f64();
        for (observations, break_steps) in observations.into_iter().zip(breaks) {
            records.push(RunRecord {
                info: gpu.info(),
                observations,
                break_steps,
                wall_seconds: wall,
            });
        }
    }
    Ok(records)
}
