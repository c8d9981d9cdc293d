//! The GPU engine on the FCC lattice (MODEL.md section 9), in f32: the CPU engine's fused
//! step ([`crate::engine::fcc::fused`]) as two WGSL kernels (`shaders/fcc_kick_drift.wgsl`,
//! `shaders/fcc_step.wgsl`) over the same padded layout, one invocation per particle of
//! each replica, no atomics. A fused CPU engine per replica is kept as its host mirror:
//! its arrays are uploaded at the start and the device's loaded back into it for break
//! states, fields, stages and spheres, so these come from the same code as on the CPU.
//! Observations are summed on the device by a third kernel (`shaders/fcc_observe.wgsl`,
//! [`observe`]) in the order the CPU engines sum them. On lavapipe each replica's run
//! equals the CPU's fused f32 run to the bit (`tests/gpu_fcc.rs`).
//!
//! Each step is one dispatch over every replica ([`batch::GpuFccBatch`]); the step's
//! settings (its number, whether it drifts) sit in a uniform read at a dynamic offset and
//! each replica's load in a table after the loaded flags, so [`STEPS_PER_SUBMISSION`]
//! steps go in one submission. The displacement and limit buffers alternate between
//! steps. A block past one storage binding runs alone in its batch, each dispatch once
//! per window of particles ([`windows`]). [`GpuFccEngine`] is a batch of one.

pub mod batch;
mod buffers;
mod drive;
pub mod layout;
mod observe;
mod pipelines;
mod sizing;
mod spheres;
pub mod windows;

pub use batch::{FccBatchKey, GpuFccBatch};
pub use sizing::max_replicas;

use super::Gpu;
use crate::engine::{EngineInfo, Observation};
use crate::error::Result;
use crate::sample_fcc::FccSample;

/// Steps recorded in one submission.
pub const STEPS_PER_SUBMISSION: u32 = 64;

/// A running FCC simulation on the GPU: a batch of one replica.
pub struct GpuFccEngine<'s>(GpuFccBatch<'s>);

impl<'s> GpuFccEngine<'s> {
    /// An engine at rest in the undeformed lattice of `sample` on `gpu`; an error where
    /// the kernels do not run it ([`crate::engine::fcc::FccFused::kernels_apply`]) or a
    /// buffer is past the device's binding limit.
    pub fn new(gpu: &Gpu, sample: &'s FccSample) -> Result<Self> {
        Ok(GpuFccEngine(GpuFccBatch::new(gpu, &[sample])?))
    }

    /// [`GpuFccBatch::sum_on_device`].
    pub fn sum_on_device(&mut self, on: bool) {
        self.0.sum_on_device(on)
    }
}

impl crate::engine::fcc::FccStepping for GpuFccEngine<'_> {
    fn info(&self) -> EngineInfo {
        self.0.info()
    }
    fn step(&self) -> u32 {
        self.0.step()
    }
    fn advance(&mut self, n: u32) -> Result<()> {
        self.0.advance(n)
    }
    fn observe(&mut self) -> Result<Observation> {
        self.0.observe(0)
    }
    fn break_steps(&mut self) -> Result<Vec<u32>> {
        self.0.break_steps(0)
    }
    fn displacements(&mut self) -> Result<Vec<[f64; 3]>> {
        self.0.displacements(0)
    }
    fn velocities(&mut self) -> Result<Vec<[f64; 3]>> {
        self.0.velocities(0)
    }
}
