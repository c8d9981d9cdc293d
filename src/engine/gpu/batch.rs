//! A batch of replicas: samples of one [`BatchKey`](super::packing::BatchKey) advanced
//! together in the same dispatches (dispatch y = replica), with their state in storage
//! buffers and the step counter on the GPU. This file records the step; read-back and
//! observations are in `readback.rs`.

use std::sync::Arc;

use super::buffers::Buffers;
use super::context::GpuContext;
use super::host::HostSide;
use super::kernels::{BoundKernel, DispatchSize, KernelId, Kernels};
use super::layout::COUNTS_PER_REPLICA;
use super::packing::{max_replicas, Packed};
use crate::error::{Error, Result};
use crate::sample::Sample;

/// Steps recorded into one command buffer at most.
pub(super) const STEPS_PER_SUBMISSION: u32 = 500;
/// Bytes of observation records (counts and energy partials) kept on the GPU between
/// read-backs, at most (but always room for one observation).
const OBSERVATION_BYTES: u64 = 16 << 20;

/// The kernels of a step, bound to a batch's buffers; `[c]` reads `u[c]`.
struct Bound {
    kick_drift: BoundKernel,
    gather: [BoundKernel; 2],
    break_check: BoundKernel,
    count_broken: BoundKernel,
    advance_step: BoundKernel,
    energy: [BoundKernel; 2],
}

/// Buffers and bound kernels of one batch.
pub struct Batch {
    pub(super) ctx: Arc<GpuContext>,
    pub(super) size: DispatchSize,
    pub(super) step: u32,
    /// External work and the observations' host side.
    pub(super) host: HostSide,
    pub(super) buf: Buffers,
    /// Observation records: counts and energy partials of up to `obs_window` observations.
    pub(super) obs_counts: wgpu::Buffer,
    pub(super) obs_partials: wgpu::Buffer,
    pub(super) obs_window: u32,
    bound: Bound,
}

impl Batch {
    /// Uploads `samples` (at most [`max_replicas`], all of one batch key) at step 0.
    pub fn new(ctx: Arc<GpuContext>, kernels: &Kernels, samples: &[&Sample]) -> Result<Self> {
        let packed = Packed::new(samples)?;
        let s0 = samples[0];
        let max = max_replicas(&ctx.limits, s0)?;
        if samples.len() > max {
            return Err(Error::Gpu(format!(
                "{} replicas exceed the {max} that fit one batch",
                samples.len()
            )));
        }
        let p = packed.params;
        let size = DispatchSize {
            n_particles: p.n_particles,
            n_bonds: p.n_bonds,
            n_replicas: p.n_replicas,
        };
        let buf = Buffers::new(&ctx, &packed)?;
        let bound = bind(&ctx, kernels, &buf, size, packed.single_class)?;
        let counts_size = p.n_replicas as u64 * COUNTS_PER_REPLICA as u64 * 4;
        let partials_size = p.n_replicas as u64 * p.energy_groups as u64 * 16;
        let every = s0.observe_every.max(1);
        let obs_window = (OBSERVATION_BYTES / (counts_size + partials_size))
            .min((STEPS_PER_SUBMISSION / every + 1) as u64)
            .min((s0.steps / every + 2) as u64)
            .max(1) as u32;
        let records = |label: &str, size: u64| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size * obs_window as u64,
                usage: wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let (obs_counts, obs_partials) = ctx.scoped("buffer creation", || {
            (
                records("obs_counts", counts_size),
                records("obs_partials", partials_size),
            )
        })?;
        let batch = Batch {
            size,
            step: 0,
            host: HostSide::new(samples, p.energy_groups),
            buf,
            obs_counts,
            obs_partials,
            obs_window,
            bound,
            ctx,
        };
        // Stages 1-2 of step 0 -> 1; every later step drifts in the gather.
        let mut enc = batch.encoder("first drift");
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("first drift"),
                timestamp_writes: None,
            });
            batch.dispatch(&mut pass, &batch.bound.kick_drift);
        }
        batch.ctx.queue.submit([enc.finish()]);
        batch.ctx.check()?;
        Ok(batch)
    }

    /// Replicas in the batch.
    pub fn len(&self) -> usize {
        self.size.n_replicas as usize
    }

    /// Whether the batch is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.size.n_replicas == 0
    }

    /// Steps done.
    pub fn step(&self) -> u32 {
        self.step
    }

    fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, k: &BoundKernel) {
        k.dispatch(pass, &self.buf.break_args);
    }

    /// The kernels of step `n` -> `n + 1`, in order: stages 3-5 of [`crate::engine`] and
    /// 1-2 of the next step in the gather, then the break records and the step counter.
    pub(super) fn step_kernels(&self, n: u32) -> [&BoundKernel; 4] {
        let b = &self.bound;
        [
            &b.gather[(n % 2) as usize],
            &b.break_check,
            &b.count_broken,
            &b.advance_step,
        ]
    }

    /// The energy kernel bound to the current state.
    pub(super) fn energy_kernel(&self) -> &BoundKernel {
        &self.bound.energy[(self.step % 2) as usize]
    }

    /// Advances every replica `n` steps: recorded in command buffers of up to
    /// [`STEPS_PER_SUBMISSION`] steps, with no read-back.
    pub fn advance(&mut self, n: u32) -> Result<()> {
        let mut left = n;
        while left > 0 {
            let chunk = left.min(STEPS_PER_SUBMISSION);
            let mut enc = self.encoder("steps");
            self.record_steps(&mut enc, chunk);
            self.ctx.queue.submit([enc.finish()]);
            self.ctx.check()?;
            left -= chunk;
        }
        Ok(())
    }

    pub(super) fn encoder(&self, label: &str) -> wgpu::CommandEncoder {
        self.ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) })
    }

    /// Records `n` steps in one compute pass.
    pub(super) fn record_steps(&mut self, enc: &mut wgpu::CommandEncoder, n: u32) {
        if n == 0 {
            return;
        }
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("steps"),
            timestamp_writes: None,
        });
        for k in 0..n {
            for kernel in self.step_kernels(self.step + k) {
                self.dispatch(&mut pass, kernel);
            }
        }
        self.step += n;
    }

    /// Records the counts and energy partials of the current step into observation record
    /// `slot`.
    pub(super) fn record_observation(&self, enc: &mut wgpu::CommandEncoder, slot: u64) {
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("observe"),
                timestamp_writes: None,
            });
            self.dispatch(&mut pass, self.energy_kernel());
        }
        let (cs, ps) = (self.counts_size(), self.partials_size());
        enc.copy_buffer_to_buffer(&self.buf.counts, 0, &self.obs_counts, slot * cs, cs);
        enc.copy_buffer_to_buffer(&self.buf.partials, 0, &self.obs_partials, slot * ps, ps);
    }

    pub(super) fn counts_size(&self) -> u64 {
        self.size.n_replicas as u64 * COUNTS_PER_REPLICA as u64 * 4
    }

    pub(super) fn partials_size(&self) -> u64 {
        self.size.n_replicas as u64 * self.size.energy_groups() as u64 * 16
    }
}

/// Binds every kernel of the step to `buf`, for both displacement buffers.
fn bind(
    ctx: &GpuContext,
    kernels: &Kernels,
    buf: &Buffers,
    size: DispatchSize,
    single_class: bool,
) -> Result<Bound> {
    let at = |id: KernelId, cur: usize| {
        BoundKernel::new(ctx, kernels.get(id), |b| buf.get(b, cur), size)
    };
    let gather = if single_class {
        KernelId::GatherSingleClass
    } else {
        KernelId::Gather
    };
    // The state at step n is in u[n % 2]; step n's gather reads the drifted u_{n+1} in
    // u[(n + 1) % 2] and drifts into u[n % 2]: `gather[n % 2]` is bound with cur = (n + 1) % 2.
    Ok(Bound {
        kick_drift: at(KernelId::KickDrift, 0)?,
        gather: [at(gather, 1)?, at(gather, 0)?],
        break_check: at(KernelId::BreakCheck, 0)?,
        count_broken: at(KernelId::CountBroken, 0)?,
        advance_step: at(KernelId::AdvanceStep, 0)?,
        energy: [at(KernelId::Energy, 0)?, at(KernelId::Energy, 1)?],
    })
}
