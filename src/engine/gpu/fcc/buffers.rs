//! The buffers of a batch of FCC replicas (replica after replica in each) and the kernels'
//! bind groups over them.

use wgpu::util::DeviceExt;

use super::layout::{
    binding, FccKernel, FccParams, FccStepParams, FccWindow, LoadEntry, OBSERVE_WORDS,
};
use super::pipelines::Pipelines;
use super::windows::Window;
use super::STEPS_PER_SUBMISSION;
use crate::engine::fcc::fused::DeviceState;
use crate::engine::fcc::observation::OBSERVE_CHUNK;
use crate::engine::gpu::GpuContext;

/// A batch's buffers; `u` and `limit` alternate between steps.
pub(super) struct Buffers {
    pub(super) params: wgpu::Buffer,
    pub(super) u: [wgpu::Buffer; 2],
    pub(super) v: wgpu::Buffer,
    pub(super) f: wgpu::Buffer,
    pub(super) limit: [wgpu::Buffer; 2],
    pub(super) state: wgpu::Buffer,
    /// Each particle's loaded number (from 1; 0 if not loaded), then the loads of a
    /// submission's steps ([`LoadEntry`]).
    pub(super) loaded: wgpu::Buffer,
    pub(super) ext_v: wgpu::Buffer,
    /// The stage's drive ([`crate::engine::fcc::fused::DeviceDrive`]'s words, then each
    /// replica's grip starts) and the grips' forces at each step of a submission.
    pub(super) drive_sites: wgpu::Buffer,
    pub(super) grip_force: wgpu::Buffer,
    /// A sphere's contact force on each particle of each replica this step (`w` 1 where
    /// it touches), written by the host ([`super::spheres`]).
    pub(super) contact: wgpu::Buffer,
    /// The steps' settings, one per step of a submission and one for the opening kick,
    /// `step_stride` apart.
    pub(super) step_params: wgpu::Buffer,
    pub(super) step_stride: u64,
    /// Each window's [`FccWindow`], `step_stride` apart.
    pub(super) windows: wgpu::Buffer,
    /// Each replica's boundary bits ([`crate::engine::fcc::FccFused::boundary_bits`]) and
    /// the observation's records, one per replica and chunk of particles
    /// ([`super::layout::OBSERVE_WORDS`] words each).
    pub(super) boundary: wgpu::Buffer,
    pub(super) records: wgpu::Buffer,
    /// A sphere's box per replica and the particles the near kernel lists in it
    /// (`shaders/fcc_near.wgsl`; one word each without spheres).
    pub(super) near: wgpu::Buffer,
    pub(super) hits: wgpu::Buffer,
}

impl Buffers {
    /// The buffers of replicas in states `states` (`n` particles each, of which
    /// `loaded_particles` are loaded; `boundary` their boundary bits, one after another)
    /// with kernel constants `params`, and room for a drive of `grips` grips at most (0:
    /// none) and for spheres' contacts if `spheres`, listing up to `near` particles in
    /// reach of each, dispatched in `windows`.
    pub(super) fn new(
        ctx: &GpuContext,
        (states, boundary): (&[DeviceState<f32>], &[u32]),
        loaded_particles: &[u32],
        (n, grips, spheres, near): (usize, usize, bool, usize),
        (params, windows): (&FccParams, &[Window]),
    ) -> Self {
        let r = states.len();
        let n_loaded = loaded_particles.len();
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
        // Replica after replica.
        let joined = |part: fn(&DeviceState<f32>) -> &[f32]| -> Vec<u8> {
            let all: Vec<f32> = states.iter().flat_map(|d| part(d).to_vec()).collect();
            bytemuck::cast_slice::<f32, u8>(&all).to_vec()
        };
        let mut loaded = vec![0u32; n];
        for (i, &p) in loaded_particles.iter().enumerate() {
            loaded[p as usize] = i as u32 + 1;
        }
        // Then room for every replica's load at each step of a submission.
        let words = std::mem::size_of::<LoadEntry>() / 4;
        loaded.resize(n + words * STEPS_PER_SUBMISSION as usize * r, 0);
        let params = init(
            "fcc params",
            bytemuck::bytes_of(params),
            wgpu::BufferUsages::UNIFORM,
        );
        let u = [0, 1].map(|_| init("fcc u", &joined(|d| &d.u), storage));
        let v = init("fcc v", &joined(|d| &d.v), storage);
        let f = init("fcc f", &joined(|d| &d.f), storage);
        let limit = [0, 1].map(|_| init("fcc limit", &joined(|d| &d.limit), storage));
        let state: Vec<u32> = states.iter().flat_map(|d| d.state_at.clone()).collect();
        let state = init("fcc state", bytemuck::cast_slice(&state), storage);
        let loaded = init("fcc loaded", bytemuck::cast_slice(&loaded), storage);
        let ext_len = (STEPS_PER_SUBMISSION as usize + 1) * n_loaded.max(1) * r;
        let ext_v = init("fcc ext_v", &vec![0u8; ext_len * 4], storage);
        let step_stride = (std::mem::size_of::<FccStepParams>() as u64)
            .next_multiple_of(ctx.limits.min_uniform_buffer_offset_alignment as u64);
        // Per particle its grip and affine velocity, per grip its class, per replica and
        // grip its start (4 bytes each; one word where there is no drive).
        let words = (2 * n + grips * (1 + r)).max(1);
        let drive_sites = init("fcc drive", &vec![0u8; words * 4], storage);
        let record = (STEPS_PER_SUBMISSION as usize * r * grips).max(1);
        let grip_force = init("fcc grip force", &vec![0u8; record * 4], storage);
        let contacts = if spheres { r * n } else { 1 };
        let contact = init("fcc contact", &vec![0u8; contacts * 16], storage);
        let step_params = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("fcc steps"),
            size: step_stride * (STEPS_PER_SUBMISSION as u64 + 1),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut table = vec![0u8; step_stride as usize * windows.len()];
        for (k, w) in windows.iter().enumerate() {
            let at = k * step_stride as usize;
            table[at..at + std::mem::size_of::<FccWindow>()]
                .copy_from_slice(bytemuck::bytes_of(&w.uniform));
        }
        let windows = init("fcc windows", &table, wgpu::BufferUsages::UNIFORM);
        let boundary = init("fcc boundary", bytemuck::cast_slice(boundary), storage);
        let records = r * n.div_ceil(OBSERVE_CHUNK) * OBSERVE_WORDS;
        let records = init("fcc records", &vec![0u8; records * 4], storage);
        let (boxes, hits) = if spheres {
            (2 + r, r * (1 + 4 * near))
        } else {
            (1, 1)
        };
        let near = init("fcc near", &vec![0u8; boxes * 16], storage);
        let hits = init("fcc hits", &vec![0u8; hits * 4], storage);
        Buffers {
            params,
            u,
            v,
            f,
            limit,
            state,
            loaded,
            ext_v,
            drive_sites,
            grip_force,
            contact,
            step_params,
            step_stride,
            windows,
            boundary,
            records,
            near,
            hits,
        }
    }
}

/// The kernels' bind groups.
pub(super) struct Groups {
    /// Per window, the step's, the kick's, the observation's and the near kernel's, by
    /// which `u` and `limit` are current.
    pub(super) step: Vec<[wgpu::BindGroup; 2]>,
    pub(super) kick: Vec<[wgpu::BindGroup; 2]>,
    pub(super) observe: Vec<[wgpu::BindGroup; 2]>,
    pub(super) near: Vec<[wgpu::BindGroup; 2]>,
    /// Group 1 of every kernel: the step's settings and the window, each at a dynamic
    /// offset (`step_stride` times the entry).
    pub(super) step_params: wgpu::BindGroup,
}

/// Binding `binding` of a uniform: the first `size` bytes of `buffer`, at the dynamic
/// offset set with the group.
fn uniform(binding: u32, buffer: &wgpu::Buffer, size: usize) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer,
            offset: 0,
            size: std::num::NonZeroU64::new(size as u64),
        }),
    }
}

/// The kernels' bind groups over `b`, one set per window of `windows`.
pub(super) fn bind_groups(
    ctx: &GpuContext,
    pipes: &Pipelines,
    b: &Buffers,
    windows: &[Window],
) -> Groups {
    let dev = &ctx.device;
    // The buffers by binding name, with the current displacements and limits `c`.
    let buffer = |name: &str, c: usize| -> &wgpu::Buffer {
        match name {
            "B_PARAMS" => &b.params,
            "B_U" => &b.u[c],
            "B_U_NEXT" => &b.u[1 - c],
            "B_V" => &b.v,
            "B_F" => &b.f,
            "B_LIMIT" => &b.limit[c],
            "B_LIMIT_NEXT" => &b.limit[1 - c],
            "B_STATE" => &b.state,
            "B_LOADED" => &b.loaded,
            "B_DRIVE_SITES" => &b.drive_sites,
            "B_GRIP_FORCE" => &b.grip_force,
            "B_CONTACT" => &b.contact,
            "B_BOUNDARY" => &b.boundary,
            "B_RECORDS" => &b.records,
            "B_NEAR" => &b.near,
            "B_HITS" => &b.hits,
            _ => &b.ext_v,
        }
    };
    // The range of binding `name` in window `win` (`None`: the whole buffer).
    let range = |name: &str, win: &Window| {
        let b = win.bound.as_ref()?;
        match name {
            "B_U" | "B_U_NEXT" | "B_V" | "B_F" => Some(b.u.clone()),
            "B_LIMIT" | "B_LIMIT_NEXT" | "B_STATE" => Some(b.limit.clone()),
            "B_CONTACT" => b.contact.clone(),
            _ => None,
        }
    };
    let groups_of = |k: FccKernel, layout: &wgpu::BindGroupLayout| {
        let of = |win: &Window, c: usize| {
            let entries: Vec<wgpu::BindGroupEntry> = k
                .bindings()
                .iter()
                .map(|&(name, _)| wgpu::BindGroupEntry {
                    binding: binding(name),
                    resource: match range(name, win) {
                        Some(r) => wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: buffer(name, c),
                            offset: r.start,
                            size: std::num::NonZeroU64::new(r.end - r.start),
                        }),
                        None => buffer(name, c).as_entire_binding(),
                    },
                })
                .collect();
            dev.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(k.name()),
                layout,
                entries: &entries,
            })
        };
        windows
            .iter()
            .map(|win| [0, 1].map(|c| of(win, c)))
            .collect::<Vec<_>>()
    };
    let step = groups_of(FccKernel::Step, &pipes.step_layout);
    let kick = groups_of(FccKernel::KickDrift, &pipes.kick_layout);
    let observe = groups_of(FccKernel::Observe, &pipes.observe_layout);
    let near = groups_of(FccKernel::Near, &pipes.near_layout);
    let step_params = dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("fcc step"),
        layout: &pipes.step_params_layout,
        entries: &[
            uniform(0, &b.step_params, std::mem::size_of::<FccStepParams>()),
            uniform(1, &b.windows, std::mem::size_of::<FccWindow>()),
        ],
    });
    Groups {
        step,
        kick,
        observe,
        near,
        step_params,
    }
}
