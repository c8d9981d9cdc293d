//! A batch of FCC replicas on the GPU: samples of one [`FccBatchKey`] (the same block,
//! constants and loaded disc; bond limits and pulses may differ) advanced together, one
//! after another in every buffer and in the same dispatches. Each replica keeps a fused
//! CPU engine as its host mirror (see [`super`]).

use std::sync::Arc;

use rayon::prelude::*;

use super::buffers::{bind_groups, Buffers, Groups};
use super::layout::FccParams;
use super::layout::{FccStepParams, LoadEntry};
use super::pipelines::Pipelines;
use super::sizing::{batch_windows, device_bytes, grip_room, limit_bytes, max_replicas};
use super::windows::Window;
use super::STEPS_PER_SUBMISSION;
use crate::engine::fcc::fused::{DeviceDrive, DeviceState};
use crate::engine::fcc::FccFused;
use crate::engine::gpu::{Gpu, GpuContext};
use crate::engine::{EngineInfo, Observation};
use crate::error::{Error, Result};
use crate::sample_fcc::FccSample;

/// What the samples of one batch share: the block, the constants of the step (stiffness,
/// range, misfit, mass, time step), the loaded particles and the fixed faces. Their bond limits (classes,
/// microcracks, grains) and pulses may differ.
#[derive(Clone, Debug, PartialEq)]
pub struct FccBatchKey {
    dims: [usize; 3],
    /// Spacing, time step and mass, as bits.
    scales: [u64; 3],
    /// The matrix class's `k12, eps0, inv_r0sq` in f32, as bits.
    law: [u32; 3],
    breaking: bool,
    loaded: Vec<u32>,
    /// The fixed faces, as bits, the load's axis and whether the rows wrap.
    held: u32,
    load_axis: usize,
    periodic: bool,
    /// Each stage's first step, steps, tension axis (3: none) and rate, and damping, as
    /// bits: the drive every replica runs alike.
    stages: Vec<[u64; 5]>,
}

impl FccBatchKey {
    /// The key of `s`.
    pub fn of(s: &FccSample) -> Self {
        let l = &s.lattice;
        let c = s.classes[0].constants::<f32>(l.spacing, s.breaking);
        FccBatchKey {
            dims: [l.nx, l.ny, l.nz],
            scales: [l.spacing, s.dt, s.material.mass].map(f64::to_bits),
            law: [c.k12, c.eps0, c.inv_r0sq].map(f32::to_bits),
            breaking: s.breaking,
            loaded: s.loaded.clone(),
            held: s.held.bits(),
            load_axis: s.load_axis(),
            periodic: l.periodic_x,
            stages: s
                .stages
                .iter()
                .map(|st| {
                    let t = st.tension.as_ref();
                    [
                        st.first as u64,
                        st.steps as u64,
                        t.map_or(3, |t| t.axis as u64),
                        t.map_or(0, |t| t.rate.to_bits()),
                        st.damping.to_bits(),
                    ]
                })
                .collect(),
        }
    }
}

/// A running batch of FCC replicas on the GPU.
pub struct GpuFccBatch<'s> {
    pub(super) mirrors: Vec<FccFused<'s, f32>>,
    /// Whether the mirrors hold the device's current state.
    synced: bool,
    pub(super) ctx: Arc<GpuContext>,
    pub(super) pipes: Pipelines,
    /// Bind groups by which displacement and limit buffers are current (0: the first).
    pub(super) groups: Groups,
    pub(super) bufs: Buffers,
    pub(super) current: usize,
    /// The windows every dispatch runs in (one where a replica fits a binding).
    pub(super) windows: Vec<Window>,
    n_loaded: usize,
    pub(super) step: u32,
    pub(super) external_work: Vec<f64>,
    /// The current stage's drive (replica 0's; the grips' starts are each replica's),
    /// none without tension, damping or stages.
    pub(super) drive: Option<DeviceDrive>,
    /// Each replica's particles with a contact force in the contact buffer.
    pub(super) touched: Vec<Vec<usize>>,
    /// Whether the observation kernel applies (every class of every replica has one
    /// energy scale, which it takes) and whether observations use it
    /// ([`GpuFccBatch::sum_on_device`]); the last observation of every replica, until the
    /// next advance.
    pub(super) kernel_applies: bool,
    pub(super) on_device: bool,
    pub(super) observed: Option<Vec<Observation>>,
    /// Most particles the near kernel lists per replica and step (0: the host reads
    /// every displacement for the spheres' contacts).
    pub(super) near_capacity: usize,
}

impl<'s> GpuFccBatch<'s> {
    /// A batch of `samples` (at least one, all of one [`FccBatchKey`], at most
    /// [`max_replicas`]) at rest in their undeformed lattices on `gpu`; an error where the
    /// kernels do not run one ([`FccFused::kernels_apply`]).
    pub fn new(gpu: &Gpu, samples: &[&'s FccSample]) -> Result<Self> {
        let Some(&s0) = samples.first() else {
            return Err(Error::Gpu("a batch of no replicas".into()));
        };
        let key = FccBatchKey::of(s0);
        if let Some(i) = samples.iter().position(|s| FccBatchKey::of(s) != key) {
            return Err(Error::Gpu(format!(
                "replica {i} differs from replica 0 in its block, constants or loaded disc: they cannot share a batch"
            )));
        }
        if !samples.iter().all(|s| FccFused::<f32>::kernels_apply(s)) {
            return Err(Error::Gpu(
                "the GPU's FCC kernels run one bond stiffness: use the CPU engine".into(),
            ));
        }
        let ctx = gpu.ctx.clone();
        let ctx_is_software = ctx.adapter.is_software();
        let most = max_replicas(&ctx.limits, s0)?;
        if samples.len() > most {
            return Err(Error::Gpu(format!(
                "{} replicas exceed the {most} that fit one batch on this adapter",
                samples.len()
            )));
        }
        let mirrors = samples
            .iter()
            .map(|s| FccFused::<f32>::with_threads(s, 1))
            .collect::<Result<Vec<_>>>()?;
        let states: Vec<DeviceState<f32>> = mirrors.iter().map(|m| m.device_state()).collect();
        let r = samples.len();
        let n = s0.lattice.n_particles();
        let (u_len, limit_len) = (states[0].u.len(), states[0].limit.len());
        debug_assert_eq!(limit_len as u64 * 4, limit_bytes(s0));
        let windows = batch_windows(&ctx.limits, s0, r)?;
        let n_loaded = s0.loaded.len();
        let spheres = samples.iter().any(|s| s.any_projectile());
        let a = mirrors[0].energy_scale();
        let kernel_applies = a.is_some() && mirrors.iter().all(|m| m.energy_scale() == a);
        let params = FccParams::of(
            (mirrors[0].consts(), a.unwrap_or(0.0)),
            n_loaded as u32,
            [u_len as u32, limit_len as u32],
            r as u32,
            (s0.held, s0.load_axis(), s0.lattice.periodic_x, spheres),
        );
        let grips = grip_room(s0);
        let boundary: Vec<u32> = mirrors.iter().flat_map(|m| m.boundary_bits()).collect();
        let near = if spheres {
            let binding = ctx.limits.max_storage_buffer_binding_size;
            super::spheres::near_capacity(samples, u_len, binding)
        } else {
            0
        };
        if ctx.adapter.is_software() {
            // A software adapter's buffers are this machine's memory: refuse a batch that
            // would not fit, as a CPU run is refused (the mirrors are already held).
            let bytes = device_bytes(r, [u_len, limit_len], n, spheres);
            crate::resources::check_memory(
                bytes,
                "lattice",
                &format!(
                    "a GPU batch of {r} x {n} fcc particles on the software adapter {:?}",
                    ctx.adapter.name
                ),
                "use a smaller lattice, fewer replicas per batch, or --engine cpu (faster than a software adapter)",
            )?;
        }
        let bufs = Buffers::new(
            &ctx,
            (&states, &boundary),
            &s0.loaded,
            (n, grips, spheres, near),
            (&params, &windows),
        );
        if near > 0 {
            super::spheres::write_near_header(&ctx, &bufs, &s0.lattice, near);
        }
        let pipes = Pipelines::new(&ctx)?;
        let groups = bind_groups(&ctx, &pipes, &bufs, &windows);
        ctx.check()?;
        Ok(GpuFccBatch {
            step: states[0].step,
            external_work: states.iter().map(|d| d.external_work).collect(),
            mirrors,
            synced: true,
            ctx,
            pipes,
            groups,
            bufs,
            current: 0,
            windows,
            n_loaded,
            drive: None,
            touched: vec![Vec::new(); r],
            kernel_applies,
            on_device: kernel_applies && !ctx_is_software,
            observed: None,
            near_capacity: near,
        })
    }

    /// Replicas in the batch.
    pub fn n_replicas(&self) -> usize {
        self.mirrors.len()
    }

    /// Windows each dispatch runs in: 1 where a replica fits one storage binding (see
    /// [`super::windows`]).
    pub fn windows(&self) -> usize {
        self.windows.len()
    }

    /// Group 1's dynamic offsets: step settings entry `entry`, window `k`.
    pub(super) fn offsets(&self, entry: u32, k: usize) -> [u32; 2] {
        let stride = self.bufs.step_stride;
        [stride * entry as u64, stride * k as u64].map(|o| o as u32)
    }

    /// Engine name, precision and adapter.
    pub fn info(&self) -> EngineInfo {
        EngineInfo {
            engine: "gpu".into(),
            precision: "f32".into(),
            adapter: Some(self.ctx.adapter.name.clone()),
            threads: 1,
        }
    }

    /// Steps done so far.
    pub fn step(&self) -> u32 {
        self.step
    }

    /// Advances every replica `n` steps, [`STEPS_PER_SUBMISSION`] to a submission, a
    /// stage at a time (each begun on the host, [`GpuFccBatch::begin_stage`]).
    pub fn advance(&mut self, n: u32) -> Result<()> {
        self.observed = None;
        let end = self.step + n;
        while self.step < end {
            let stop = self.begin_stage()?.min(end);
            if stop <= self.step {
                return Err(Error::Gpu(format!(
                    "a stage ends at step {stop}, not after step {}",
                    self.step
                )));
            }
            self.advance_in_stage(stop - self.step)?;
            // The mirrors are behind the device now (a stage start syncs them again).
            self.synced = false;
        }
        Ok(())
    }

    /// `n > 0` steps of one stage.
    fn advance_in_stage(&mut self, n: u32) -> Result<()> {
        let (nl, r) = (self.n_loaded, self.mirrors.len());
        // With a sphere in flight the host computes its contacts before every step, at
        // the displacements the last kernel drifted to: one step a submission.
        let spheres = self.mirrors.iter().any(|m| m.has_sphere());
        let per = if spheres { 1 } else { STEPS_PER_SUBMISSION };
        let mut carry: Vec<f32> = Vec::new();
        let mut done = 0;
        while done < n {
            let m = (n - done).min(per);
            let first = done == 0;
            if spheres {
                if first {
                    self.submit(0, true, false)?;
                }
                self.touch_spheres(self.step + 1)?;
            } else if first {
                self.clear_contacts();
            }
            self.submit(m, first && !spheres, done + m == n)?;
            // The loaded particles' half-kicked velocities, every replica's in each row:
            // row 0 from the opening kick (or carried from the last submission), row
            // i + 1 from step i's drift.
            let [ext] = self
                .read(&[&self.bufs.ext_v])?
                .try_into()
                .expect("one buffer read");
            let grips = self.grip_forces(m)?;
            let rows: Vec<f32> = bytemuck::pod_collect_to_vec(&ext);
            let row_len = nl * r;
            for i in 0..m as usize {
                let row: &[f32] = if i == 0 && !first {
                    &carry
                } else {
                    &rows[i * row_len..(i + 1) * row_len]
                };
                let (now, next) = (self.step, self.step + 1);
                // As on the CPU: the sphere's closing kick, the grips' work over the step,
                // then the pulse's.
                for mirror in &mut self.mirrors {
                    mirror.sphere_kick();
                }
                self.pull_grips(i, &grips);
                for (k, mirror) in self.mirrors.iter().enumerate() {
                    let s = mirror.sample();
                    let sum_v: f64 = row[k * nl..(k + 1) * nl].iter().map(|&x| x as f64).sum();
                    self.external_work[k] +=
                        0.5 * (s.force_at(now) + s.force_at(next)) * s.dt * sum_v;
                }
                self.step = next;
            }
            let m = m as usize;
            carry = rows[m * row_len..(m + 1) * row_len].to_vec();
            done += m as u32;
        }
        Ok(())
    }

    /// Records and submits `m` steps (the opening kick first on the `first` submission of
    /// an advance; the `last` one's last step does not drift).
    fn submit(&mut self, m: u32, first: bool, last: bool) -> Result<()> {
        let stride = self.bufs.step_stride;
        let mut bytes = vec![0u8; (stride * (STEPS_PER_SUBMISSION as u64 + 1)) as usize];
        let mut loads = Vec::with_capacity(m as usize * self.mirrors.len());
        let mut put = |slot: u64, p: FccStepParams| {
            let at = (stride * slot) as usize;
            bytes[at..at + std::mem::size_of::<FccStepParams>()]
                .copy_from_slice(bytemuck::bytes_of(&p));
        };
        // The opening kick's entry after the steps': its drift reaches the first step.
        put(
            STEPS_PER_SUBMISSION as u64,
            self.step_params(self.step + 1, false, 0, self.step + 1),
        );
        for i in 0..m {
            let next = self.step + i + 1;
            let drift = !(last && i + 1 == m);
            put(i as u64, self.step_params(next, drift, i + 1, next + 1));
            loads.extend(
                self.mirrors
                    .iter()
                    .map(|mr| LoadEntry::of(mr.sample().force_at(next))),
            );
        }
        let q = &self.ctx.queue;
        q.write_buffer(&self.bufs.step_params, 0, &bytes);
        let n = self.mirrors[0].sample().lattice.n_particles() as u64;
        if !loads.is_empty() {
            q.write_buffer(&self.bufs.loaded, n * 4, bytemuck::cast_slice(&loads));
        }
        let mut enc = self.ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            if first {
                pass.set_pipeline(&self.pipes.kick);
                for (k, win) in self.windows.iter().enumerate() {
                    pass.set_bind_group(0, &self.groups.kick[k][self.current], &[]);
                    let offsets = self.offsets(STEPS_PER_SUBMISSION, k);
                    pass.set_bind_group(1, &self.groups.step_params, &offsets);
                    let [gx, gy, gz] = win.groups;
                    pass.dispatch_workgroups(gx, gy, gz);
                }
            }
            pass.set_pipeline(&self.pipes.step);
            for i in 0..m {
                // Every window reads this step's displacements and limits, and writes
                // the next ones and its own particles' velocities and forces.
                for (k, win) in self.windows.iter().enumerate() {
                    pass.set_bind_group(0, &self.groups.step[k][self.current], &[]);
                    pass.set_bind_group(1, &self.groups.step_params, &self.offsets(i, k));
                    let [gx, gy, gz] = win.groups;
                    pass.dispatch_workgroups(gx, gy, gz);
                }
                self.current = 1 - self.current;
            }
        }
        self.ctx.queue.submit([enc.finish()]);
        Ok(())
    }

    /// Copies whole buffers to the host, in one submission.
    pub(super) fn read(&self, buffers: &[&wgpu::Buffer]) -> Result<Vec<Vec<u8>>> {
        let ranges: Vec<(&wgpu::Buffer, u64, u64)> =
            buffers.iter().map(|&b| (b, 0, b.size())).collect();
        let enc = self.ctx.device.create_command_encoder(&Default::default());
        self.ctx.read_ranges(enc, &ranges)
    }

    /// The first `len` bytes of `buffer` as `T`s, after the work recorded in `enc`, in
    /// one submission.
    pub(super) fn read_start<T: bytemuck::Pod>(
        &self,
        enc: wgpu::CommandEncoder,
        buffer: &wgpu::Buffer,
        len: u64,
    ) -> Result<Vec<T>> {
        let [b] = self
            .ctx
            .read_ranges(enc, &[(buffer, 0, len)])?
            .try_into()
            .expect("one range read");
        Ok(bytemuck::pod_collect_to_vec(&b))
    }

    /// Loads the device's state into the mirrors (once per state).
    pub(super) fn sync(&mut self) -> Result<()> {
        if self.synced {
            return Ok(());
        }
        let c = self.current;
        let [u, v, f, limit, state] = self
            .read(&[
                &self.bufs.u[c],
                &self.bufs.v,
                &self.bufs.f,
                &self.bufs.limit[c],
                &self.bufs.state,
            ])?
            .try_into()
            .expect("five buffers read");
        let f32s = |b: &[u8]| bytemuck::pod_collect_to_vec::<u8, f32>(b);
        let r = self.mirrors.len();
        let (u_len, limit_len) = (u.len() / r, limit.len() / r);
        let (step, work) = (self.step, &self.external_work);
        // Each replica's mirror on a core of its own.
        self.mirrors
            .par_iter_mut()
            .enumerate()
            .for_each(|(k, mirror)| {
                let (a, b) = (k * u_len, (k + 1) * u_len);
                let (la, lb) = (k * limit_len, (k + 1) * limit_len);
                mirror.load_device_state(DeviceState {
                    u: f32s(&u[a..b]),
                    v: f32s(&v[a..b]),
                    f: f32s(&f[a..b]),
                    limit: f32s(&limit[la..lb]),
                    state_at: bytemuck::pod_collect_to_vec(&state[la..lb]),
                    step,
                    external_work: work[k],
                });
            });
        self.synced = true;
        Ok(())
    }

    /// The host mirror of replica `k`, holding the device's current state.
    pub(super) fn mirror(&mut self, k: usize) -> Result<&FccFused<'s, f32>> {
        self.sync()?;
        self.mirrors.get(k).ok_or_else(|| {
            Error::Gpu(format!(
                "no replica {k} in a batch of {}",
                self.mirrors.len()
            ))
        })
    }

    /// Break state of every bond of replica `k`, in the lattice's bond order.
    pub fn break_steps(&mut self, k: usize) -> Result<Vec<u32>> {
        Ok(self.mirror(k)?.break_steps().to_vec())
    }

    /// Displacement of every particle of replica `k`, m.
    pub fn displacements(&mut self, k: usize) -> Result<Vec<[f64; 3]>> {
        Ok(self.mirror(k)?.displacements())
    }

    /// Velocity of every particle of replica `k`, m/s.
    pub fn velocities(&mut self, k: usize) -> Result<Vec<[f64; 3]>> {
        Ok(self.mirror(k)?.velocities())
    }
}
