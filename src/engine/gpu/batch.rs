//! A batch of replicas: samples of the same lattice size and load geometry advanced
//! together in the same dispatches (dispatch y = replica), with their state in storage
//! buffers and the step counter on the GPU. Data come back only at observations.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

use super::context::GpuContext;
use super::kernels::{binding, BoundKernel, Extent, Kernels, ENERGY_CHUNK, WORKGROUP};
use crate::engine::{initial_break_steps, State};
use crate::error::{Error, Result};
use crate::lattice::{Orientation, NO_BOND, SLOTS};
use crate::model::{ClassKind, Impact};
use crate::observers::{BrokenCounts, Observation};
use crate::sample::Sample;

/// Steps recorded into one command buffer at most.
const STEPS_PER_SUBMISSION: u32 = 500;
/// Bytes of observation records (counts and energy partials) kept on the GPU between
/// read-backs, at most (but always room for one observation).
const OBSERVATION_BYTES: u64 = 16 << 20;
/// Bits of a slot-state field (see `shaders/common.wgsl`).
const FIELD_BITS: u32 = 10;
/// Broken flag of a slot-state field.
const FIELD_BROKEN: u32 = 0x100;
/// Bond-present flag of a slot-state field.
const FIELD_PRESENT: u32 = 0x200;
/// Bit of the first slot-state word that marks an odd row.
const ODD_ROW_BIT: u32 = 30;

/// Index offset from a particle to the one in its slot `slot` (`shaders/gather.wgsl`):
/// odd rows are shifted right by half a spacing.
fn slot_offset(slot: usize, nx: usize, odd: bool) -> i64 {
    let (nx, odd) = (nx as i64, odd as i64);
    match slot {
        0 => 1,
        1 => nx + odd,
        2 => nx - 1 + odd,
        3 => -1,
        4 => odd - nx - 1,
        _ => odd - nx,
    }
}
/// Counters per replica in the counts buffer (see `shaders/common.wgsl`).
const COUNTS_PER_REPLICA: usize = 8;

/// Storage bytes per particle per replica: `u` (two buffers: this step and the next),
/// `v`, `v_half` as `vec2<f32>`, and the slot states (`vec2<u32>`).
pub const BYTES_PER_PARTICLE: u64 = 40;
/// Storage bytes per bond per replica: break step, class index and break-list entry, `u32`
/// each.
pub const BYTES_PER_BOND: u64 = 12;
/// Shared topology bytes per particle (slot bonds, 6 `u32`).
pub const SHARED_BYTES_PER_PARTICLE: u64 = 24;
/// Shared topology bytes per bond (`vec4<u32>`: p, q, orientation).
pub const SHARED_BYTES_PER_BOND: u64 = 16;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    n_particles: u32,
    n_bonds: u32,
    n_replicas: u32,
    impact_first: u32,
    impact_width: u32,
    rise: u32,
    fall: u32,
    ext_steps: u32,
    half_dt_over_m: f32,
    dt: f32,
    energy_groups: u32,
    nx: u32,
    refs: [[f32; 4]; 6],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuReplica {
    f_max: f32,
    class_base: u32,
    _pad: [u32; 2],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuClass {
    k12: f32,
    inv_r0sq: f32,
    eps0: f32,
    eps_c: f32,
    a: f32,
    kind: u32,
    _pad: [u32; 2],
}

/// Per-replica data kept on the host.
struct Host {
    impact: Impact,
    mass: f64,
    external_work: f64,
}

/// Checks that `samples` can share one batch; the message names the first difference.
pub fn check_compatible(samples: &[&Sample]) -> Result<()> {
    let Some(a) = samples.first() else {
        return Err(Error::Other("GPU batch: no samples".into()));
    };
    super::check_precision(a.config.precision)?;
    for (i, b) in samples.iter().enumerate().skip(1) {
        let differs = |what: &str| {
            Err(Error::Other(format!(
                "GPU batch: sample {i} differs from sample 0 in {what}"
            )))
        };
        if b.config.precision != a.config.precision {
            return differs("precision");
        }
        if (b.lattice.nx, b.lattice.ny) != (a.lattice.nx, a.lattice.ny)
            || b.lattice.spacing != a.lattice.spacing
        {
            return differs("lattice size or spacing");
        }
        if b.dt != a.dt || b.material.mass != a.material.mass {
            return differs("run.dt or particle mass");
        }
        if b.steps != a.steps || b.observe_every != a.observe_every {
            return differs("run.steps or run.observe_every");
        }
        let (ia, ib) = (&a.impact, &b.impact);
        if (ia.first_column, ia.width, ia.rise_steps, ia.fall_steps)
            != (ib.first_column, ib.width, ib.rise_steps, ib.fall_steps)
        {
            return differs("impact columns or pulse timing (only impact.f_max may differ)");
        }
    }
    Ok(())
}

/// Replicas of `sample`'s size that fit one batch under the device's limits.
pub fn max_replicas(limits: &wgpu::Limits, sample: &Sample) -> Result<usize> {
    let n = sample.lattice.n_particles() as u64;
    let b = sample.lattice.n_bonds() as u64;
    let groups = n.max(b).div_ceil(ENERGY_CHUNK as u64);
    let most = n.max(b).div_ceil(WORKGROUP as u64);
    if most > limits.max_compute_workgroups_per_dimension as u64 {
        return Err(Error::Gpu(format!(
            "lattice too large for one dispatch: {most} workgroups > max_compute_workgroups_per_dimension {}",
            limits.max_compute_workgroups_per_dimension
        )));
    }
    let binding = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    let ext = ext_steps(sample) as u64 * sample.impact.width as u64 * 4;
    let per_replica = [n * 8, b * 4, ext, groups * 16];
    let by_memory = per_replica
        .iter()
        .filter(|&&s| s > 0)
        .map(|&s| binding / s)
        .min()
        .unwrap_or(u64::MAX);
    let r = by_memory.min(limits.max_compute_workgroups_per_dimension as u64);
    if r == 0 {
        return Err(Error::Gpu(format!(
            "one replica of {n} particles exceeds max_storage_buffer_binding_size {binding}"
        )));
    }
    Ok(r as usize)
}

fn ext_steps(s: &Sample) -> u32 {
    s.impact
        .rise_steps
        .saturating_add(s.impact.fall_steps)
        .min(s.steps)
}

/// Buffers and bound kernels of one batch.
pub struct Batch {
    ctx: Arc<GpuContext>,
    n_particles: u32,
    n_bonds: u32,
    n_replicas: u32,
    width: u32,
    ext_steps: u32,
    /// Steps whose external work is already added to `hosts`.
    ext_done: u32,
    dt32: f64,
    step: u32,
    /// Last observed step with a finite state.
    last_finite_step: u32,
    hosts: Vec<Host>,
    /// Displacements: the state at step n is in `u[n % 2]`; the other holds u_{n+1}.
    u: [wgpu::Buffer; 2],
    v: wgpu::Buffer,
    break_step: wgpu::Buffer,
    ext_v: wgpu::Buffer,
    counts: wgpu::Buffer,
    partials: wgpu::Buffer,
    /// The break check's indirect dispatch.
    break_args: wgpu::Buffer,
    /// Observation records: counts and energy partials of up to `obs_window` observations.
    obs_counts: wgpu::Buffer,
    obs_partials: wgpu::Buffer,
    obs_window: u32,
    energy_groups: u32,
    kick_drift: BoundKernel,
    break_check: BoundKernel,
    /// Bound to read `u[c]` and drift into `u[1 - c]`, for c = 0, 1.
    gather: [BoundKernel; 2],
    advance_step: BoundKernel,
    count_broken: BoundKernel,
    /// Bound to `u[c]`, for c = 0, 1.
    energy: [BoundKernel; 2],
}

impl Batch {
    /// Uploads `samples` (checked with [`check_compatible`]; at most [`max_replicas`]) at step 0.
    pub fn new(ctx: Arc<GpuContext>, kernels: &Kernels, samples: &[&Sample]) -> Result<Self> {
        check_compatible(samples)?;
        let s0 = samples[0];
        let max = max_replicas(&ctx.limits, s0)?;
        if samples.len() > max {
            return Err(Error::Gpu(format!(
                "{} replicas exceed the {max} that fit one batch",
                samples.len()
            )));
        }
        let l = &s0.lattice;
        let (n, nb, r) = (
            l.n_particles() as u32,
            l.n_bonds() as u32,
            samples.len() as u32,
        );
        let width = s0.impact.width as u32;
        let ext_steps = ext_steps(s0);
        let energy_groups = n.max(nb).div_ceil(ENERGY_CHUNK);
        let mut refs = [[0f32; 4]; 6];
        for (s, o) in Orientation::ALL.iter().enumerate() {
            let v = l.reference_vector(*o);
            let (x, y) = (v[0] as f32, v[1] as f32);
            refs[s] = [x, y, 0.0, 0.0];
            refs[s + 3] = [-x, -y, 0.0, 0.0];
        }
        let params = Params {
            n_particles: n,
            n_bonds: nb,
            n_replicas: r,
            impact_first: s0.impact.first_column as u32,
            impact_width: width,
            rise: s0.impact.rise_steps,
            fall: s0.impact.fall_steps,
            ext_steps,
            half_dt_over_m: (0.5 * s0.dt / s0.material.mass) as f32,
            dt: s0.dt as f32,
            energy_groups,
            nx: l.nx as u32,
            refs,
        };
        // Per-replica tables.
        let mut classes = Vec::new();
        let mut laws: Vec<[f32; 4]> = Vec::new();
        let mut replicas = Vec::new();
        let mut slot_state: Vec<[u32; 2]> = Vec::with_capacity(samples.len() * n as usize);
        let mut bond_class: Vec<u32> = Vec::with_capacity(samples.len() * nb as usize);
        let mut break_init: Vec<u32> = Vec::with_capacity(samples.len() * nb as usize);
        for s in samples {
            replicas.push(GpuReplica {
                f_max: s.impact.f_max as f32,
                class_base: classes.len() as u32,
                _pad: [0; 2],
            });
            for c in &s.microstructure.classes {
                let k = c.constants::<f32>(l.spacing, s.breaking);
                // WGSL may assume finite values: "never breaks" is the largest f32.
                let eps_c = if k.eps_c.is_finite() {
                    k.eps_c
                } else {
                    f32::MAX
                };
                laws.push([k.k12, k.inv_r0sq, k.eps0, eps_c]);
                classes.push(GpuClass {
                    k12: k.k12,
                    inv_r0sq: k.inv_r0sq,
                    eps0: k.eps0,
                    eps_c,
                    a: k.a,
                    kind: match c.kind {
                        ClassKind::Matrix => 0,
                        ClassKind::Boundary => 1,
                    },
                    _pad: [0; 2],
                });
            }
            bond_class.extend(s.microstructure.bond_class.iter().map(|&c| c as u32));
            break_init.extend(initial_break_steps(s));
            let prebroken = &s.microstructure.prebroken;
            for p in 0..n as usize {
                let mut w = [0u32; 2];
                for slot in 0..SLOTS {
                    let b = l.slots[p * SLOTS + slot];
                    if b == NO_BOND {
                        continue;
                    }
                    let class = s.microstructure.bond_class[b as usize] as u32;
                    let field = class
                        | FIELD_PRESENT
                        | if prebroken[b as usize] {
                            FIELD_BROKEN
                        } else {
                            0
                        };
                    w[slot / 3] |= field << (FIELD_BITS * (slot % 3) as u32);
                }
                if (p / l.nx) % 2 == 1 {
                    w[0] |= 1 << ODD_ROW_BIT;
                }
                slot_state.push(w);
            }
        }
        // The gather finds the particle in slot s from p and the row parity: check the
        // offsets against the lattice.
        for (i, &b) in l.slots.iter().enumerate() {
            if b != NO_BOND {
                let (p, slot) = (i / SLOTS, i % SLOTS);
                let q = l.other(b as usize, p as u32) as i64;
                if p as i64 + slot_offset(slot, l.nx, (p / l.nx) % 2 == 1) != q {
                    return Err(Error::Gpu(format!(
                        "lattice layout: slot {slot} of particle {p} is not where the gather looks"
                    )));
                }
            }
        }
        let bonds: Vec<[u32; 4]> = l
            .bonds
            .iter()
            .map(|b| [b.p, b.q, b.orientation as u32, 0])
            .collect();

        let dev = &ctx.device;
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let init = |label: &str, contents: &[u8], usage| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let zeros = |label: &str, size: u64| {
            // wgpu zero-initialises new buffers.
            dev.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(16),
                usage: storage,
                mapped_at_creation: false,
            })
        };
        let mut break_args_init = [0u32; 4];
        break_args_init[1] = 1;
        break_args_init[2] = 1;
        let break_list = vec![NO_BOND; samples.len() * nb as usize];
        // Indexed by binding number (see `kernels::binding`); the displacements of the two
        // steps in flight are `u` (binding U) and `u_next` (binding U_NEXT).
        let mut bufs: Vec<Option<wgpu::Buffer>> = ctx.scoped("buffer creation", || {
            use binding::*;
            let rn = r as u64 * n as u64;
            let mut v: Vec<Option<wgpu::Buffer>> = (0..=BREAK_LIST).map(|_| None).collect();
            let mut put = |b: u32, buf| v[b as usize] = Some(buf);
            put(
                PARAMS,
                init(
                    "params",
                    bytemuck::bytes_of(&params),
                    wgpu::BufferUsages::UNIFORM,
                ),
            );
            put(CTRL, zeros("ctrl", 4));
            put(U, zeros("u0", rn * 8));
            put(V, zeros("v", rn * 8));
            put(V_HALF, zeros("v_half", rn * 8));
            put(
                BREAK_STEP,
                init("break_step", bytemuck::cast_slice(&break_init), storage),
            );
            put(
                BOND_CLASS,
                init("bond_class", bytemuck::cast_slice(&bond_class), storage),
            );
            put(
                CLASSES,
                init("classes", bytemuck::cast_slice(&classes), storage),
            );
            put(
                REPLICAS,
                init("replicas", bytemuck::cast_slice(&replicas), storage),
            );
            put(
                SLOTS,
                init("slots", bytemuck::cast_slice(&l.slots), storage),
            );
            put(BONDS, init("bonds", bytemuck::cast_slice(&bonds), storage));
            put(
                EXT_V,
                zeros("ext_v", ext_steps as u64 * r as u64 * width as u64 * 4),
            );
            put(
                COUNTS,
                zeros("counts", r as u64 * COUNTS_PER_REPLICA as u64 * 4),
            );
            put(
                PARTIALS,
                zeros("partials", r as u64 * energy_groups as u64 * 16),
            );
            put(
                SLOT_STATE,
                init("slot_state", bytemuck::cast_slice(&slot_state), storage),
            );
            put(LAWS, init("laws", bytemuck::cast_slice(&laws), storage));
            put(U_NEXT, zeros("u1", rn * 8));
            put(
                BREAK_ARGS,
                init(
                    "break_args",
                    bytemuck::cast_slice(&break_args_init),
                    storage | wgpu::BufferUsages::INDIRECT,
                ),
            );
            put(
                BREAK_LIST,
                init("break_list", bytemuck::cast_slice(&break_list), storage),
            );
            v
        })?;
        // The state at step n is in `us[n % 2]`, and the gather drifts from it into the other.
        let table = |cur: usize| -> Vec<Option<&wgpu::Buffer>> {
            let mut t: Vec<Option<&wgpu::Buffer>> = bufs.iter().map(|b| b.as_ref()).collect();
            if cur == 1 {
                t.swap(binding::U as usize, binding::U_NEXT as usize);
            }
            t
        };
        let (even, odd) = (table(0), table(1));
        let bind = |k, e, t: &[Option<&wgpu::Buffer>]| BoundKernel::new(&ctx, k, t, e, n, nb, r);
        let kick_drift = bind(&kernels.kick_drift, Extent::Particles, &even)?;
        let break_check = bind(&kernels.break_check, Extent::Single, &even)?;
        let gather_kernel = if samples.iter().all(|s| s.microstructure.classes.len() == 1) {
            &kernels.gather_single_class
        } else {
            &kernels.gather
        };
        let gather = [
            bind(gather_kernel, Extent::Particles, &even)?,
            bind(gather_kernel, Extent::Particles, &odd)?,
        ];
        let advance_step = bind(&kernels.advance_step, Extent::Single, &even)?;
        let count_broken = bind(&kernels.count_broken, Extent::Single, &even)?;
        let energy = [
            bind(&kernels.energy, Extent::EnergyChunks, &even)?,
            bind(&kernels.energy, Extent::EnergyChunks, &odd)?,
        ];
        // Observation records, read back once per submission.
        let counts_size = r as u64 * COUNTS_PER_REPLICA as u64 * 4;
        let partials_size = r as u64 * energy_groups as u64 * 16;
        let obs_window = (OBSERVATION_BYTES / (counts_size + partials_size))
            .min((STEPS_PER_SUBMISSION / s0.observe_every.max(1) + 1) as u64)
            .min((s0.steps / s0.observe_every.max(1) + 2) as u64)
            .max(1) as u32;
        let records = |label: &str, size: u64| {
            dev.create_buffer(&wgpu::BufferDescriptor {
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
        let hosts = samples
            .iter()
            .map(|s| Host {
                impact: s.impact.clone(),
                mass: s.material.mass,
                external_work: 0.0,
            })
            .collect();
        let mut take = |b: u32| bufs[b as usize].take().expect("created above");
        let batch = Batch {
            n_particles: n,
            n_bonds: nb,
            n_replicas: r,
            width,
            ext_steps,
            ext_done: 0,
            dt32: s0.dt as f32 as f64,
            step: 0,
            last_finite_step: 0,
            hosts,
            u: [take(binding::U), take(binding::U_NEXT)],
            v: take(binding::V),
            break_step: take(binding::BREAK_STEP),
            ext_v: take(binding::EXT_V),
            counts: take(binding::COUNTS),
            partials: take(binding::PARTIALS),
            break_args: take(binding::BREAK_ARGS),
            obs_counts,
            obs_partials,
            obs_window,
            energy_groups,
            kick_drift,
            break_check,
            gather,
            advance_step,
            count_broken,
            energy,
            ctx,
        };
        // Stages 1-2 of step 0 -> 1; every later step drifts in the gather.
        let mut enc = batch.encoder("first drift");
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("first drift"),
                timestamp_writes: None,
            });
            batch.kick_drift.dispatch(&mut pass);
        }
        batch.ctx.queue.submit([enc.finish()]);
        batch.ctx.check()?;
        Ok(batch)
    }

    /// Replicas in the batch.
    pub fn len(&self) -> usize {
        self.n_replicas as usize
    }

    /// Whether the batch is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.n_replicas == 0
    }

    /// Steps done.
    pub fn step(&self) -> u32 {
        self.step
    }

    /// Records step `n` -> `n + 1` into `pass`: stages 3-5 of [`crate::engine`] and 1-2 of
    /// the next step in the gather, then the break records and the step counter.
    fn record_step(&self, pass: &mut wgpu::ComputePass<'_>, n: u32) {
        self.gather[((n + 1) % 2) as usize].dispatch(pass);
        self.break_check.dispatch_indirect(pass, &self.break_args);
        self.count_broken.dispatch_indirect(pass, &self.break_args);
        self.advance_step.dispatch(pass);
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

    /// Copies `(buffer, offset, size)` ranges to the host (one submission, one wait).
    fn read(
        &self,
        enc: wgpu::CommandEncoder,
        ranges: &[(&wgpu::Buffer, u64, u64)],
    ) -> Result<Vec<Vec<u8>>> {
        let mut enc = enc;
        let total: u64 = ranges.iter().map(|r| r.2).sum();
        let staging = self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size: total.max(4),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut at = 0;
        for &(b, off, size) in ranges {
            if size > 0 {
                enc.copy_buffer_to_buffer(b, off, &staging, at, size);
            }
            at += size;
        }
        self.ctx.queue.submit([enc.finish()]);
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.ctx.wait()?;
        rx.recv()
            .map_err(|_| Error::Gpu("read-back never completed".into()))?
            .map_err(|e| Error::Gpu(format!("read-back failed: {e}")))?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("read-back failed: {e}")))?;
            let mut out = Vec::with_capacity(ranges.len());
            let mut at = 0usize;
            for &(_, _, size) in ranges {
                out.push(view[at..at + size as usize].to_vec());
                at += size as usize;
            }
            out
        };
        staging.unmap();
        Ok(out)
    }

    /// Counts and energies of every replica at the current step.
    pub fn observe(&mut self) -> Result<Vec<Observation>> {
        let at = [self.step];
        Ok(self
            .advance_observing(&at, &mut |_| {})?
            .into_iter()
            .map(|mut o| o.swap_remove(0))
            .collect())
    }

    /// Advances to each step of `at` in turn (ascending, none before the current step) and
    /// observes every replica there; returns each replica's observations, in order.
    ///
    /// The observations' counts and energy partials are recorded into GPU buffers, indexed
    /// by observation, and read back together: once per submission of up to
    /// [`STEPS_PER_SUBMISSION`] steps (fewer when the records would pass
    /// [`OBSERVATION_BYTES`]). `progress` gets the step after each submission.
    pub fn advance_observing(
        &mut self,
        at: &[u32],
        progress: &mut dyn FnMut(u32),
    ) -> Result<Vec<Vec<Observation>>> {
        let r = self.n_replicas as usize;
        let mut out: Vec<Vec<Observation>> = (0..r).map(|_| Vec::with_capacity(at.len())).collect();
        let mut j = 0;
        while j < at.len() {
            let mut enc = self.encoder("steps");
            let mut recorded = 0;
            let mut taken: Vec<u32> = Vec::new();
            while j < at.len() && taken.len() < self.obs_window as usize {
                let t = at[j];
                if t < self.step {
                    return Err(Error::Other(format!(
                        "GPU batch: observation at step {t} requested at step {}",
                        self.step
                    )));
                }
                let k = (t - self.step).min(STEPS_PER_SUBMISSION - recorded);
                self.record_steps(&mut enc, k);
                recorded += k;
                if self.step < t {
                    break;
                }
                self.record_observation(&mut enc, taken.len() as u64);
                taken.push(t);
                j += 1;
            }
            if taken.is_empty() {
                self.ctx.queue.submit([enc.finish()]);
                self.ctx.check()?;
            } else {
                let obs = self.read_observations(enc, &taken)?;
                for (o, v) in out.iter_mut().zip(obs) {
                    o.extend(v);
                }
            }
            progress(self.step);
        }
        Ok(out)
    }

    fn encoder(&self, label: &str) -> wgpu::CommandEncoder {
        self.ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) })
    }

    /// Records `n` steps in one compute pass.
    fn record_steps(&mut self, enc: &mut wgpu::CommandEncoder, n: u32) {
        if n == 0 {
            return;
        }
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("steps"),
            timestamp_writes: None,
        });
        for k in 0..n {
            self.record_step(&mut pass, self.step + k);
        }
        self.step += n;
    }

    fn counts_size(&self) -> u64 {
        self.n_replicas as u64 * COUNTS_PER_REPLICA as u64 * 4
    }

    fn partials_size(&self) -> u64 {
        self.n_replicas as u64 * self.energy_groups as u64 * 16
    }

    /// Records the counts and energy partials of the current step into observation record
    /// `slot`.
    fn record_observation(&self, enc: &mut wgpu::CommandEncoder, slot: u64) {
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("observe"),
                timestamp_writes: None,
            });
            self.energy[(self.step % 2) as usize].dispatch(&mut pass);
        }
        let (cs, ps) = (self.counts_size(), self.partials_size());
        enc.copy_buffer_to_buffer(&self.counts, 0, &self.obs_counts, slot * cs, cs);
        enc.copy_buffer_to_buffer(&self.partials, 0, &self.obs_partials, slot * ps, ps);
    }

    /// Submits `enc`, reads back the observation records of the steps `steps` and the
    /// recorded impact velocities, and turns them into observations.
    fn read_observations(
        &mut self,
        enc: wgpu::CommandEncoder,
        steps: &[u32],
    ) -> Result<Vec<Vec<Observation>>> {
        let m = steps.len() as u64;
        let (cs, ps) = (self.counts_size(), self.partials_size());
        let e0 = self.ext_done;
        let hi = self.step.min(self.ext_steps);
        let row = self.n_replicas as u64 * self.width as u64 * 4;
        let ext_range = (e0 as u64 * row, (hi - e0.min(hi)) as u64 * row);
        let data = self.read(
            enc,
            &[
                (&self.obs_counts, 0, m * cs),
                (&self.obs_partials, 0, m * ps),
                (&self.ext_v, ext_range.0, ext_range.1),
            ],
        )?;
        // Copied out: the byte vectors carry no alignment guarantee.
        let counts: Vec<u32> = bytemuck::pod_collect_to_vec(&data[0]);
        let partials: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&data[1]);
        let ext_v: Vec<f32> = bytemuck::pod_collect_to_vec(&data[2]);
        let (nc, np) = ((cs / 4) as usize, (ps / 16) as usize);
        let mut out: Vec<Vec<Observation>> = (0..self.n_replicas as usize)
            .map(|_| Vec::with_capacity(steps.len()))
            .collect();
        for (k, &step) in steps.iter().enumerate() {
            let obs = self.finish_observation(
                step,
                &counts[k * nc..(k + 1) * nc],
                &partials[k * np..(k + 1) * np],
                &ext_v,
                e0,
            )?;
            for (o, x) in out.iter_mut().zip(obs) {
                o.push(x);
            }
        }
        Ok(out)
    }

    /// One observation of every replica at `step` from its records; `ext_v` holds the
    /// impact velocities from step `e0` on.
    fn finish_observation(
        &mut self,
        step: u32,
        counts: &[u32],
        partials: &[[f32; 4]],
        ext_v: &[f32],
        e0: u32,
    ) -> Result<Vec<Observation>> {
        let r = self.n_replicas as usize;
        let hi = step.min(self.ext_steps);
        // External work, in f64 and in the CPU engine's order.
        let w = self.width as usize;
        for (i, h) in self.hosts.iter_mut().enumerate() {
            for n in self.ext_done..hi {
                let f_mean = 0.5 * (h.impact.force_at(n) + h.impact.force_at(n + 1));
                if f_mean != 0.0 {
                    let at = ((n - e0) as usize * r + i) * w;
                    let sum_v: f64 = ext_v[at..at + w].iter().map(|&x| x as f64).sum();
                    h.external_work += f_mean * self.dt32 * sum_v;
                }
            }
        }
        self.ext_done = self.ext_done.max(hi);
        let g = self.energy_groups as usize;
        let mut out = Vec::with_capacity(r);
        for (i, h) in self.hosts.iter().enumerate() {
            let (mut v2, mut u2, mut pot) = (0f64, 0f64, 0f64);
            for p in &partials[i * g..(i + 1) * g] {
                v2 += p[0] as f64;
                u2 += p[1] as f64;
                pot += p[2] as f64;
            }
            let kinetic = 0.5 * h.mass * v2;
            if !kinetic.is_finite() || !u2.is_finite() || !pot.is_finite() {
                return Err(Error::NonFinite {
                    step,
                    last_finite: self.last_finite_step,
                });
            }
            let c = &counts[i * COUNTS_PER_REPLICA..(i + 1) * COUNTS_PER_REPLICA];
            let broken = BrokenCounts {
                total: c[0],
                matrix: c[1],
                gb: c[2],
                by_orientation: [c[3], c[4], c[5]],
            };
            out.push(Observation {
                step,
                broken,
                kinetic,
                potential: pot,
                external_work: h.external_work,
            });
        }
        self.last_finite_step = step;
        Ok(out)
    }

    /// Break state of every bond of every replica.
    pub fn break_steps(&self) -> Result<Vec<Vec<u32>>> {
        let enc = self.ctx.device.create_command_encoder(&Default::default());
        let size = self.n_replicas as u64 * self.n_bonds as u64 * 4;
        let data = self.read(enc, &[(&self.break_step, 0, size)])?;
        let all: Vec<u32> = bytemuck::pod_collect_to_vec(&data[0]);
        Ok(all
            .chunks(self.n_bonds as usize)
            .map(|c| c.to_vec())
            .collect())
    }

    /// Displacements and velocities of every replica.
    pub fn states(&self) -> Result<Vec<State>> {
        let enc = self.ctx.device.create_command_encoder(&Default::default());
        let size = self.n_replicas as u64 * self.n_particles as u64 * 8;
        let u = &self.u[(self.step % 2) as usize];
        let data = self.read(enc, &[(u, 0, size), (&self.v, 0, size)])?;
        let u: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&data[0]);
        let v: Vec<[f32; 2]> = bytemuck::pod_collect_to_vec(&data[1]);
        let n = self.n_particles as usize;
        Ok((0..self.n_replicas as usize)
            .map(|i| {
                let (u, v) = (&u[i * n..(i + 1) * n], &v[i * n..(i + 1) * n]);
                State {
                    ux: u.iter().map(|x| x[0] as f64).collect(),
                    uy: u.iter().map(|x| x[1] as f64).collect(),
                    vx: v.iter().map(|x| x[0] as f64).collect(),
                    vy: v.iter().map(|x| x[1] as f64).collect(),
                }
            })
            .collect())
    }
}
