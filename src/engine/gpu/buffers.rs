//! A batch's GPU buffers, one named field each, created from its [`Packed`] contents.

use wgpu::util::DeviceExt;

use std::mem::size_of;

use super::context::GpuContext;
use super::layout::{Binding, GpuWindow, BREAK_ARGS_LEN, COUNTS_PER_REPLICA};
use super::packing::Packed;
use super::patches::ext_rows;
use super::windows::Plan;
use crate::error::Result;
use crate::lattice::NO_BOND;

/// The buffers of one batch (see [`Binding`] for what each holds).
pub struct Buffers {
    /// Uniform `Params`.
    pub params: wgpu::Buffer,
    /// Step counter.
    pub ctrl: wgpu::Buffer,
    /// Displacements: the state at step n is in `u[n % 2]`; the other holds `u_{n+1}`.
    pub u: [wgpu::Buffer; 2],
    /// Velocities.
    pub v: wgpu::Buffer,
    /// Half-kicked velocities.
    pub v_half: wgpu::Buffer,
    /// Break state per bond per replica.
    pub break_step: wgpu::Buffer,
    /// Class index per bond per replica.
    pub bond_class: wgpu::Buffer,
    /// Class constants.
    pub classes: wgpu::Buffer,
    /// Per-replica constants.
    pub replicas: wgpu::Buffer,
    /// Slot bonds (shared).
    pub slots: wgpu::Buffer,
    /// Bond ends and orientation (shared).
    pub bonds: wgpu::Buffer,
    /// Loaded particles' velocity along the load per recorded step.
    pub ext_v: wgpu::Buffer,
    /// Broken-bond counters.
    pub counts: wgpu::Buffer,
    /// Energy partial sums.
    pub partials: wgpu::Buffer,
    /// Slot states.
    pub slot_state: wgpu::Buffer,
    /// Bond-law constants.
    pub laws: wgpu::Buffer,
    /// The break check's indirect dispatch and the break list's length.
    pub break_args: wgpu::Buffer,
    /// This step's new breaks.
    pub break_list: wgpu::Buffer,
    /// The load at each step of the pulse, per replica.
    pub pulse: wgpu::Buffer,
    /// What drives each replica at each step besides the pulse.
    pub drive: wgpu::Buffer,
    /// Sites' offsets from the affine field's centre (shared).
    pub affine: wgpu::Buffer,
    /// Grip particles' displacement where their stage started.
    pub grip_start: wgpu::Buffer,
    /// Grip particles' force at this step.
    pub grip_force: wgpu::Buffer,
    /// The grips' pull and power per step.
    pub grip_record: wgpu::Buffer,
    /// A projectile's contact forces this step (one element without a projectile).
    pub contact: wgpu::Buffer,
    /// The uniform of every window ([`Plan::all`]'s order), `window_stride` bytes apart.
    pub windows: wgpu::Buffer,
    /// Bytes from one window's uniform to the next.
    pub window_stride: u64,
}

/// Bytes of the buffers [`Buffers::new`] creates for `packed` in `plan`, with the
/// read-back of a state (a copy of `u` and `v` through staging buffers) and
/// `observations` bytes of observation records: what a software adapter takes from this
/// machine's memory.
pub fn device_bytes(packed: &Packed, plan: &Plan, observations: u64) -> u64 {
    let p = &packed.params;
    let r = p.n_replicas as u64;
    let (n, nb) = (p.n_particles as u64, p.n_bonds as u64);
    // u twice, v, v_half, slot states; a projectile's contact forces.
    let per_particle = r * (5 * 8 + 16 * p.contact as u64);
    // Break steps and bond classes per replica; the bond table is shared.
    let per_bond = r * 8 + 4;
    let tables = (packed.pulse.len() + packed.affine.len()) as u64 * 4
        + std::mem::size_of_val(&packed.drive[..]) as u64
        + r * p.energy_groups as u64 * 16;
    let read_back = 2 * 8 * r * n;
    n * (per_particle + 12)
        + nb * per_bond
        + 4 * plan.break_list
        + tables
        + read_back
        + observations
}

impl Buffers {
    /// Creates and fills the buffers of `packed`, in the windows of `plan`.
    pub fn new(ctx: &GpuContext, packed: &Packed, plan: &Plan) -> Result<Self> {
        let dev = &ctx.device;
        let p = &packed.params;
        let r = p.n_replicas as u64;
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
        // A binding may not be empty nor shorter than one element: an unused table gets
        // 64 zero bytes (more than any element).
        let fill = |label: &str, data: &[u8]| {
            if data.is_empty() {
                init(label, &[0u8; 64], storage)
            } else {
                init(label, data, storage)
            }
        };
        // x = 0 workgroups (no breaks yet), y = z = 1, then the list's length and its
        // overflow flag.
        let break_args: [u32; BREAK_ARGS_LEN] = [0, 1, 1, 0, 0];
        let break_list = vec![NO_BOND; plan.break_list as usize];
        let window_stride = (size_of::<GpuWindow>() as u64)
            .next_multiple_of(ctx.limits.min_uniform_buffer_offset_alignment as u64);
        let mut windows = vec![0u8; plan.all().count() * window_stride as usize];
        for (k, w) in plan.all() {
            let at = k * window_stride as usize;
            let one = bytemuck::bytes_of(&w.uniform);
            windows[at..at + one.len()].copy_from_slice(one);
        }
        let rn = r * p.n_particles as u64;
        ctx.scoped("buffer creation", || Buffers {
            // Rewritten where the pulse's patch changes.
            params: init(
                "params",
                bytemuck::bytes_of(p),
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            ctrl: zeros("ctrl", 4),
            u: [zeros("u0", rn * 8), zeros("u1", rn * 8)],
            v: fill("v", bytemuck::cast_slice(&packed.v0)),
            v_half: zeros("v_half", rn * 8),
            break_step: fill("break_step", bytemuck::cast_slice(&packed.break_step)),
            bond_class: fill("bond_class", bytemuck::cast_slice(&packed.bond_class)),
            classes: fill("classes", bytemuck::cast_slice(&packed.classes)),
            replicas: fill("replicas", bytemuck::cast_slice(&packed.replicas)),
            slots: fill("slots", bytemuck::cast_slice(&packed.slots)),
            bonds: fill("bonds", bytemuck::cast_slice(&packed.bonds)),
            ext_v: zeros(
                "ext_v",
                ext_rows(p.ext_steps, &packed.segments) as u64 * r * p.ext_width as u64 * 4,
            ),
            counts: zeros("counts", r * COUNTS_PER_REPLICA as u64 * 4),
            partials: zeros("partials", r * p.energy_groups as u64 * 16),
            slot_state: fill("slot_state", bytemuck::cast_slice(&packed.slot_state)),
            laws: fill("laws", bytemuck::cast_slice(&packed.laws)),
            break_args: init(
                "break_args",
                bytemuck::cast_slice(&break_args),
                storage | wgpu::BufferUsages::INDIRECT,
            ),
            break_list: fill("break_list", bytemuck::cast_slice(&break_list)),
            pulse: fill("pulse", bytemuck::cast_slice(&packed.pulse)),
            drive: fill("drive", bytemuck::cast_slice(&packed.drive)),
            affine: fill("affine", bytemuck::cast_slice(&packed.affine)),
            grip_start: zeros("grip_start", r * p.grip_stride as u64 * 4),
            grip_force: zeros("grip_force", r * p.grip_stride as u64 * 4),
            grip_record: zeros("grip_record", r * p.grip_steps as u64 * 8),
            contact: zeros("contact", rn * 16 * p.contact as u64),
            windows: init("windows", &windows, wgpu::BufferUsages::UNIFORM),
            window_stride,
        })
    }

    /// Bytes of every buffer (each is bound at one binding, `u[1]` as `UNext`).
    pub fn bytes(&self) -> u64 {
        Binding::ALL.iter().map(|&b| self.get(b, 0).size()).sum()
    }

    /// The buffer bound at `binding` when the state is in `u[cur]`.
    pub fn get(&self, binding: Binding, cur: usize) -> &wgpu::Buffer {
        match binding {
            Binding::Params => &self.params,
            Binding::Ctrl => &self.ctrl,
            Binding::U => &self.u[cur],
            Binding::UNext => &self.u[1 - cur],
            Binding::V => &self.v,
            Binding::VHalf => &self.v_half,
            Binding::BreakStep => &self.break_step,
            Binding::BondClass => &self.bond_class,
            Binding::Classes => &self.classes,
            Binding::Replicas => &self.replicas,
            Binding::Slots => &self.slots,
            Binding::Bonds => &self.bonds,
            Binding::ExtV => &self.ext_v,
            Binding::Counts => &self.counts,
            Binding::Partials => &self.partials,
            Binding::SlotState => &self.slot_state,
            Binding::Laws => &self.laws,
            Binding::BreakArgs => &self.break_args,
            Binding::BreakList => &self.break_list,
            Binding::Pulse => &self.pulse,
            Binding::Drive => &self.drive,
            Binding::Affine => &self.affine,
            Binding::GripStart => &self.grip_start,
            Binding::GripForce => &self.grip_force,
            Binding::GripRecord => &self.grip_record,
            Binding::Contact => &self.contact,
            Binding::Window => &self.windows,
        }
    }
}
