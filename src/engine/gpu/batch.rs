//! A batch of replicas: samples of one [`BatchKey`](super::packing::BatchKey) advanced
//! together in the same dispatches (dispatch y = replica), with their state in storage
//! buffers and the step counter on the GPU. This file records the step; read-back and
//! observations are in `readback.rs`.

use std::sync::Arc;

use super::buffers::{device_bytes, Buffers};
use super::context::GpuContext;
use super::drive::DriveRing;
use super::host::HostSide;
use super::kernels::{BoundKernel, DispatchSize, KernelId, Kernels};
use super::layout::{Params, COUNTS_PER_REPLICA};
use super::packing::{max_replicas, Packed};
use super::windows::{Bounds, Plan, Sizes, Window};
use crate::error::{Error, Result};
use crate::sample::Sample;

/// Steps recorded into one command buffer at most.
pub(super) const STEPS_PER_SUBMISSION: u32 = 500;
/// Bytes of observation records (counts and energy partials) kept on the GPU between
/// read-backs, at most (but always room for one observation).
const OBSERVATION_BYTES: u64 = 16 << 20;

/// The kernels of a step, bound to a batch's buffers, one per window of their kind
/// ([`Plan`]); `[c]` reads `u[c]`.
struct Bound {
    kick_drift: [Vec<BoundKernel>; 2],
    gather: [Vec<BoundKernel>; 2],
    /// With a tension test.
    grip_sum: Option<BoundKernel>,
    break_check: Vec<BoundKernel>,
    count_broken: Vec<BoundKernel>,
    advance_step: BoundKernel,
    energy: [Vec<BoundKernel>; 2],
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
    /// Grip particles per replica in the grip buffers.
    pub(super) grip_stride: u32,
    /// Steps at which a tension stage after the first starts, and how many are done.
    pub(super) resets: Vec<u32>,
    pub(super) resets_done: usize,
    /// The drive table's later entries, where it is longer than its ring.
    drive: Option<DriveRing>,
    /// Entries of the break list.
    pub(super) break_list_len: u64,
    /// [`device_bytes`] of the batch: what a software adapter was checked to have room for.
    device_estimate: u64,
    /// The uniform as uploaded (its load fields change with the pulse's patch).
    params: Params,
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
        let plan = plan(&ctx, &packed)?;
        let device_estimate = device_bytes(&packed, &plan, OBSERVATION_BYTES);
        if ctx.adapter.is_software() {
            // A software adapter's buffers are this machine's memory: refuse a batch that
            // would not fit, as a CPU run is refused (its host-side data is already held).
            let n = p.n_particles;
            crate::resources::check_memory(
                device_estimate,
                "lattice",
                &format!(
                    "a GPU batch of {} x {n} particles on the software adapter {:?}",
                    p.n_replicas, ctx.adapter.name
                ),
                "use a smaller lattice, fewer replicas per batch, or --engine cpu (faster than a software adapter)",
            )?;
        }
        let buf = Buffers::new(&ctx, &packed, &plan)?;
        let grips = p.grip_stride > 0;
        let bound = bind(
            &ctx,
            kernels,
            (&buf, &plan),
            p.n_replicas,
            packed.single_class,
            grips,
        )?;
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
            grip_stride: p.grip_stride,
            resets: packed.resets.clone(),
            resets_done: 0,
            drive: DriveRing::new(samples),
            params: p,
            break_list_len: plan.break_list,
            device_estimate,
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
            for k in &batch.bound.kick_drift[0] {
                batch.dispatch(&mut pass, k);
            }
        }
        batch.ctx.queue.submit([enc.finish()]);
        batch.ctx.check()?;
        Ok(batch)
    }

    /// Windows of particles and of bonds the batch steps in (1 and 1 where it fits one
    /// binding; see [`super::windows`]).
    pub fn windows(&self) -> [usize; 2] {
        [self.bound.gather[0].len(), self.bound.break_check.len()]
    }

    /// Device memory: the estimate checked before the buffers were made (with a state's
    /// read-back and the observation records at their largest), and the bytes of the
    /// buffers made (with the observation records).
    pub fn device_memory(&self) -> [u64; 2] {
        let records = self.obs_counts.size() + self.obs_partials.size();
        [self.device_estimate, self.buf.bytes() + records]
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
    /// 1-2 of the next step in the gather, the grips' sum, then the break records and the
    /// step counter.
    pub(super) fn step_kernels(&self, n: u32) -> Vec<&BoundKernel> {
        let b = &self.bound;
        let mut k: Vec<&BoundKernel> = b.gather[(n % 2) as usize].iter().collect();
        k.extend(&b.grip_sum);
        k.extend(b.break_check.iter().chain(&b.count_broken));
        k.push(&b.advance_step);
        k
    }

    /// The step at which the next stage start is due, if any is left.
    pub(super) fn next_reset(&self) -> Option<u32> {
        self.resets.get(self.resets_done).copied()
    }

    /// The most steps that may be recorded from here before the next stage start or
    /// change of the pulse's patch.
    pub(super) fn steps_to_reset(&self) -> u32 {
        let patch = self.host.next_patch_change();
        (self.next_reset().into_iter().chain(patch))
            .map(|f| f.saturating_sub(self.step))
            .min()
            .unwrap_or(u32::MAX)
    }

    /// At a stage start (the batch stands at its first step): reads the state back,
    /// resets the velocities on the host as the CPU engine does, writes them and the
    /// grips' start, and makes the first half kick and drift of the stage.
    pub(super) fn start_stage(&mut self) -> Result<()> {
        let n = self.size.n_particles as usize;
        let f = self.step;
        let size = (self.len() * n * 8) as u64;
        let cur = (f % 2) as usize;
        let enc = self.encoder("stage start");
        let [a, b, c] = self.work_ranges(f);
        // The step before kept its force in v_half (it did not drift).
        let (u, v, force) = (&self.buf.u[cur], &self.buf.v, &self.buf.v_half);
        let data = self.read(
            enc,
            &[(u, 0, size), (v, 0, size), (force, 0, size), a, b, c],
        )?;
        let u: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&data[0]);
        let mut v: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&data[1]);
        let force: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&data[2]);
        let work = self.work_data(f, &data[3..]);
        self.host.add_work(f, &work.records());
        let stride = self.grip_stride as usize;
        let start = (self.host).start_stage(f, (&u, &force), &mut v, n, stride);
        self.ctx
            .queue
            .write_buffer(&self.buf.v, 0, bytemuck::cast_slice(&v));
        self.ctx
            .queue
            .write_buffer(&self.buf.grip_start, 0, bytemuck::cast_slice(&start));
        let mut enc = self.encoder("stage start");
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("stage start"),
                timestamp_writes: None,
            });
            for k in &self.bound.kick_drift[cur] {
                self.dispatch(&mut pass, k);
            }
        }
        self.ctx.queue.submit([enc.finish()]);
        self.ctx.check()?;
        self.resets_done += 1;
        Ok(())
    }

    /// Before the step at the current step: the host's projectiles make their stage
    /// starts, half kick and drift; a later tension stage starts if due; then the rows in
    /// the discs' reach are read back (drifted by the last gather, or by the stage start's
    /// first drift) and the contact forces written for this step's gather.
    pub(super) fn before_step(&mut self) -> Result<()> {
        let m = self.step;
        let n = self.size.n_particles as usize;
        let arrives = self.host.discs.as_ref().is_some_and(|d| d.arrives(m));
        let u: Option<Vec<[f32; 2]>> = if arrives {
            let size = (self.len() * n * 8) as u64;
            let now = &self.buf.u[(m % 2) as usize];
            let data = self.read(self.encoder("arrival"), &[(now, 0, size)])?;
            Some(bytemuck::pod_collect_to_vec(&data[0]))
        } else {
            None
        };
        let begun = (self.host.discs.as_mut()).and_then(|d| d.begin_step(m, u.as_deref()));
        if self.next_reset() == Some(m) {
            self.start_stage()?;
        }
        // The next patch from here (after a stage start's first drift, which recorded its
        // velocities with the last patch's).
        if self.host.switch_patch(m, &mut self.params) {
            (self.ctx.queue).write_buffer(&self.buf.params, 0, bytemuck::bytes_of(&self.params));
        }
        let Some((spans, windows)) = begun else {
            return Ok(());
        };
        let rows: Vec<Vec<[f32; 2]>> = if spans.is_empty() {
            Vec::new()
        } else {
            let u = &self.buf.u[((m + 1) % 2) as usize];
            let ranges: Vec<(&wgpu::Buffer, u64, u64)> = spans
                .iter()
                .map(|s| {
                    (
                        u,
                        ((s.replica * n + s.first) * 8) as u64,
                        (s.len * 8) as u64,
                    )
                })
                .collect();
            let data = self.read(self.encoder("contact rows"), &ranges)?;
            data.iter()
                .map(|d| bytemuck::pod_collect_to_vec(d))
                .collect()
        };
        let rows: Vec<&[[f32; 2]]> = rows.iter().map(|r| r.as_slice()).collect();
        let discs = self.host.discs.as_mut().expect("prepared above");
        for (r, lo, e) in discs.touch(m, &windows, &spans, &rows) {
            let at = ((r * n + lo) * 16) as u64;
            self.ctx
                .queue
                .write_buffer(&self.buf.contact, at, bytemuck::cast_slice(&e));
        }
        Ok(())
    }

    /// The most steps that may be recorded from here before the host steps the
    /// projectiles again (1 in a stage with one).
    pub(super) fn steps_free(&self) -> u32 {
        self.host
            .discs
            .as_ref()
            .map_or(u32::MAX, |d| d.steps_free(self.step))
    }

    /// The energy kernel bound to the current state, once per window.
    pub(super) fn energy_kernels(&self) -> &[BoundKernel] {
        &self.bound.energy[(self.step % 2) as usize]
    }

    /// Advances every replica `n` steps: recorded in command buffers of up to
    /// [`STEPS_PER_SUBMISSION`] steps, with no read-back.
    pub fn advance(&mut self, n: u32) -> Result<()> {
        let mut left = n;
        while left > 0 {
            self.before_step()?;
            let chunk = left
                .min(STEPS_PER_SUBMISSION)
                .min(self.steps_to_reset())
                .min(self.steps_free());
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

    /// Writes the drive entries that `n` steps from the current one read, where the
    /// table is a ring (before their submission: the queue writes them ahead of it).
    pub(super) fn write_drive(&mut self, n: u32) {
        let Some(ring) = &mut self.drive else {
            return;
        };
        for (at, e) in ring.writes(self.step, n) {
            let offset = (at * std::mem::size_of::<super::layout::GpuDrive>()) as u64;
            (self.ctx.queue).write_buffer(&self.buf.drive, offset, bytemuck::cast_slice(&e));
        }
    }

    /// Records `n` steps in one compute pass.
    pub(super) fn record_steps(&mut self, enc: &mut wgpu::CommandEncoder, n: u32) {
        if n == 0 {
            return;
        }
        self.write_drive(n);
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
            for k in self.energy_kernels() {
                self.dispatch(&mut pass, k);
            }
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

/// The windows of `packed`'s batch on this device.
fn plan(ctx: &GpuContext, packed: &Packed) -> Result<Plan> {
    let p = &packed.params;
    let l = &ctx.limits;
    let sizes = Sizes {
        n: p.n_particles,
        nb: p.n_bonds,
        nx: p.nx,
        replicas: p.n_replicas,
        contact: p.contact != 0,
    };
    let bounds = Bounds {
        binding: l.max_storage_buffer_binding_size.min(l.max_buffer_size),
        align: l.min_storage_buffer_offset_alignment as u64,
        max_groups: l.max_compute_workgroups_per_dimension,
    };
    Plan::new(sizes, &packed.bonds, bounds)
}

/// Binds every kernel of the step to `buf` in each window of its kind of `plan`, for
/// both displacement buffers.
fn bind(
    ctx: &GpuContext,
    kernels: &Kernels,
    (buf, plan): (&Buffers, &Plan),
    replicas: u32,
    single_class: bool,
    grips: bool,
) -> Result<Bound> {
    // Window `k` of `plan.all()` has its uniform at k window strides.
    let one = |id: KernelId, cur: usize, (k, w): (usize, &Window)| {
        let uniform = k as u64 * buf.window_stride;
        let kernel = kernels.get(id);
        BoundKernel::new(ctx, kernel, |b| buf.get(b, cur), (w, uniform), replicas)
    };
    type Windows<'p> = dyn Iterator<Item = (usize, &'p Window)> + 'p;
    let each = |id: KernelId, cur: usize, ws: &mut Windows| {
        ws.map(|w| one(id, cur, w)).collect::<Result<Vec<_>>>()
    };
    let n_particle = plan.particles.len();
    let particles = |id: KernelId, cur: usize| each(id, cur, &mut plan.all().take(n_particle));
    let bonds = |id: KernelId| each(id, 0, &mut plan.bond_windows());
    let energy = |cur: usize| each(KernelId::Energy, cur, &mut plan.energy());
    let first = (0, &plan.particles[0]);
    let gather = if single_class {
        KernelId::GatherSingleClass
    } else {
        KernelId::Gather
    };
    // The state at step n is in u[n % 2]; step n's gather reads the drifted u_{n+1} in
    // u[(n + 1) % 2] and drifts into u[n % 2]: `gather[n % 2]` is bound with cur = (n + 1) % 2.
    Ok(Bound {
        kick_drift: [
            particles(KernelId::KickDrift, 0)?,
            particles(KernelId::KickDrift, 1)?,
        ],
        gather: [particles(gather, 1)?, particles(gather, 0)?],
        grip_sum: grips
            .then(|| one(KernelId::GripSum, 0, first))
            .transpose()?,
        break_check: bonds(KernelId::BreakCheck)?,
        count_broken: bonds(KernelId::CountBroken)?,
        advance_step: one(KernelId::AdvanceStep, 0, first)?,
        energy: [energy(0)?, energy(1)?],
    })
}
