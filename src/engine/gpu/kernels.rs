//! The compute kernels: how each is assembled from `shaders/` (the generated prelude of
//! [`super::layout`], `common.wgsl`, includes, the kernel), what naga reads off it (its
//! bindings, storage-buffer count and workgroup size), its pipeline, and its binding to a
//! batch's buffers. Nothing here needs an adapter but [`Kernels::new`] and
//! [`BoundKernel::new`].

use std::mem::size_of;

use super::context::GpuContext;
use super::layout::{self, Binding, GpuWindow, ENERGY_CHUNK, WORKGROUP};
use super::windows::Window;
use crate::error::{Error, Result};

const COMMON: &str = include_str!("../../../shaders/common.wgsl");
/// The bond law, in front of every kernel (the 3D ones too).
pub(crate) const BOND_LAW: &str = include_str!("../../../shaders/bond_law.wgsl");
/// Included by the kernels that drift: the load; and by those and the energy kernel: the
/// edges (a bond's far end).
const LOAD: &str = include_str!("../../../shaders/load.wgsl");
const BOUNDARIES: &str = include_str!("../../../shaders/boundaries.wgsl");
/// Included by the kernels that drift and by the grips' sum: grips and damping.
const GRIPS: &str = include_str!("../../../shaders/grips.wgsl");

/// Every kernel of the engine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelId {
    /// Stages 1-2 of the first step (the gather does them for the later ones).
    KickDrift,
    /// Stage 3: records the step of the bonds the gather found broken.
    BreakCheck,
    /// Stages 3 (break test), 4 and 5 of a step, and 1-2 of the next.
    Gather,
    /// [`KernelId::Gather`] for batches whose replicas all have one bond class: the class
    /// constants are loaded once per particle, not per slot.
    GatherSingleClass,
    /// Step counter, and the break list emptied.
    AdvanceStep,
    /// Running broken-bond counts.
    CountBroken,
    /// Observation: energy partial sums.
    Energy,
    /// A tension test's pull and power at each step.
    GripSum,
}

/// What a kernel's dispatch covers, in each window of its kind ([`Window`]; per replica
/// along y, except [`Extent::Single`] and [`Extent::Replicas`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extent {
    /// One invocation per particle of the window.
    Particles,
    /// One invocation per [`ENERGY_CHUNK`] particles or bonds of the window.
    EnergyChunks,
    /// Indirect, over this step's break list (`break_args`).
    BreakList,
    /// One invocation per replica (along x).
    Replicas,
    /// One invocation in all.
    Single,
}

impl KernelId {
    /// Every kernel.
    pub const ALL: [KernelId; 8] = [
        KernelId::KickDrift,
        KernelId::BreakCheck,
        KernelId::Gather,
        KernelId::GatherSingleClass,
        KernelId::AdvanceStep,
        KernelId::CountBroken,
        KernelId::Energy,
        KernelId::GripSum,
    ];

    /// Name, as in `shaders/NAME.wgsl` (and in error messages and profiles).
    pub fn name(self) -> &'static str {
        match self {
            KernelId::KickDrift => "kick_drift",
            KernelId::BreakCheck => "break_check",
            KernelId::Gather => "gather",
            KernelId::GatherSingleClass => "gather_single_class",
            KernelId::AdvanceStep => "advance_step",
            KernelId::CountBroken => "count_broken",
            KernelId::Energy => "energy",
            KernelId::GripSum => "grip_sum",
        }
    }

    /// What its dispatch covers.
    pub fn extent(self) -> Extent {
        match self {
            KernelId::KickDrift | KernelId::Gather | KernelId::GatherSingleClass => {
                Extent::Particles
            }
            KernelId::BreakCheck | KernelId::CountBroken => Extent::BreakList,
            KernelId::AdvanceStep => Extent::Single,
            KernelId::Energy => Extent::EnergyChunks,
            KernelId::GripSum => Extent::Replicas,
        }
    }

    fn file(self) -> &'static str {
        match self {
            KernelId::KickDrift => include_str!("../../../shaders/kick_drift.wgsl"),
            KernelId::BreakCheck => include_str!("../../../shaders/break_check.wgsl"),
            KernelId::Gather | KernelId::GatherSingleClass => {
                include_str!("../../../shaders/gather.wgsl")
            }
            KernelId::AdvanceStep => include_str!("../../../shaders/advance_step.wgsl"),
            KernelId::CountBroken => include_str!("../../../shaders/count_broken.wgsl"),
            KernelId::Energy => include_str!("../../../shaders/energy.wgsl"),
            KernelId::GripSum => include_str!("../../../shaders/grip_sum.wgsl"),
        }
    }

    /// The kernel's whole WGSL source, as compiled.
    pub fn source(self) -> String {
        let mut s = layout::prelude();
        match self {
            KernelId::Gather => s.push_str("const SINGLE_CLASS: bool = false;\n"),
            KernelId::GatherSingleClass => s.push_str("const SINGLE_CLASS: bool = true;\n"),
            _ => {}
        }
        s.push_str(COMMON);
        s.push_str(BOND_LAW);
        if matches!(
            self,
            KernelId::KickDrift | KernelId::Gather | KernelId::GatherSingleClass
        ) {
            s.push_str(LOAD);
        }
        if matches!(
            self,
            KernelId::KickDrift | KernelId::Gather | KernelId::GatherSingleClass | KernelId::Energy
        ) {
            s.push_str(BOUNDARIES);
        }
        if matches!(
            self,
            KernelId::KickDrift
                | KernelId::Gather
                | KernelId::GatherSingleClass
                | KernelId::GripSum
        ) {
            s.push_str(GRIPS);
        }
        s.push_str(self.file());
        s
    }

    /// Parses and validates the source with naga and reads its interface off it.
    pub fn reflect(self) -> Result<Reflection> {
        let src = self.source();
        let fail = |what: String| Error::Gpu(format!("kernel {}: {what}", self.name()));
        let module =
            naga::front::wgsl::parse_str(&src).map_err(|e| fail(e.emit_to_string(&src)))?;
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .map_err(|e| fail(e.emit_to_string(&src)))?;
        let [entry] = &module.entry_points[..] else {
            return Err(fail("expected exactly one entry point".into()));
        };
        let uses = info.get_entry_point(0);
        let mut bindings = Vec::new();
        let mut storage_buffers = 0;
        for (handle, var) in module.global_variables.iter() {
            let Some(rb) = &var.binding else { continue };
            if uses[handle].is_empty() {
                continue;
            }
            let binding = Binding::from_number(rb.binding)
                .filter(|_| rb.group == 0)
                .ok_or_else(|| {
                    fail(format!(
                        "unknown binding @group({}) @binding({})",
                        rb.group, rb.binding
                    ))
                })?;
            if matches!(var.space, naga::AddressSpace::Storage { .. }) {
                storage_buffers += 1;
            }
            bindings.push(binding);
        }
        Ok(Reflection {
            entry_point: entry.name.clone(),
            workgroup_size: entry.workgroup_size,
            bindings,
            storage_buffers,
        })
    }
}

/// What naga reads off a kernel.
#[derive(Clone, Debug)]
pub struct Reflection {
    /// Entry point name.
    pub entry_point: String,
    /// `@workgroup_size`.
    pub workgroup_size: [u32; 3],
    /// The bindings the entry point uses: its bind group's entries.
    pub bindings: Vec<Binding>,
    /// Storage buffers among them.
    pub storage_buffers: u32,
}

/// Every kernel with what naga reads off it, parsed once per device opening.
pub fn reflect_all() -> Result<Vec<(KernelId, Reflection)>> {
    KernelId::ALL
        .iter()
        .map(|&k| Ok((k, k.reflect()?)))
        .collect()
}

/// Storage buffers per shader stage the kernels `reflected` need: the most any binds.
pub fn storage_buffers_of(reflected: &[(KernelId, Reflection)]) -> u32 {
    reflected
        .iter()
        .map(|(_, r)| r.storage_buffers)
        .max()
        .unwrap_or(0)
}

/// Storage buffers per shader stage the engine needs (see [`storage_buffers_of`]).
pub fn storage_buffers_needed() -> Result<u32> {
    Ok(storage_buffers_of(&reflect_all()?))
}

/// One compiled kernel.
pub struct Kernel {
    /// Which kernel.
    pub id: KernelId,
    pipeline: wgpu::ComputePipeline,
    /// The bindings of group 0 it uses, as naga found them.
    pub bindings: Vec<Binding>,
}

/// All kernels, compiled once per device.
pub struct Kernels {
    all: Vec<Kernel>,
}

impl Kernels {
    /// Compiles the kernels of [`reflect_all`]; a shader or pipeline error is an
    /// [`Error::Gpu`].
    pub fn new(ctx: &GpuContext, reflected: Vec<(KernelId, Reflection)>) -> Result<Self> {
        let mut all = Vec::with_capacity(reflected.len());
        for (id, r) in reflected {
            let pipeline = ctx.scoped(&format!("kernel {}", id.name()), || {
                let module = ctx
                    .device
                    .create_shader_module(wgpu::ShaderModuleDescriptor {
                        label: Some(id.name()),
                        source: wgpu::ShaderSource::Wgsl(id.source().into()),
                    });
                ctx.device
                    .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                        label: Some(id.name()),
                        layout: None,
                        module: &module,
                        entry_point: Some(&r.entry_point),
                        compilation_options: Default::default(),
                        cache: None,
                    })
            })?;
            all.push(Kernel {
                id,
                pipeline,
                bindings: r.bindings,
            });
        }
        Ok(Kernels { all })
    }

    /// The compiled kernel `id`.
    pub fn get(&self, id: KernelId) -> &Kernel {
        self.all
            .iter()
            .find(|k| k.id == id)
            .expect("every kernel is compiled in Kernels::new")
    }
}

/// Sizes of a batch (the dispatches of each window are in [`Window`]).
#[derive(Clone, Copy, Debug)]
pub struct DispatchSize {
    /// Particles per replica.
    pub n_particles: u32,
    /// Bonds per replica.
    pub n_bonds: u32,
    /// Replicas.
    pub n_replicas: u32,
}

impl DispatchSize {
    /// Partial sums per replica of the energy kernel.
    pub fn energy_groups(&self) -> u32 {
        self.n_particles.max(self.n_bonds).div_ceil(ENERGY_CHUNK)
    }
}

/// Workgroups of a direct dispatch of `extent` over `window` of a batch of `replicas`.
fn groups(extent: Extent, window: &Window, replicas: u32) -> [u32; 3] {
    match extent {
        Extent::Particles => {
            let [x, z] = window.particle_dispatch();
            [x, replicas, z]
        }
        Extent::EnergyChunks => [window.energy_dispatch(), replicas, 1],
        Extent::Replicas => [replicas.div_ceil(WORKGROUP), 1, 1],
        Extent::BreakList | Extent::Single => [1, 1, 1],
    }
}

/// A kernel bound to one batch's buffers, with its dispatch.
pub struct BoundKernel {
    /// Which kernel.
    pub id: KernelId,
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    groups: [u32; 3],
}

impl BoundKernel {
    /// Binds `kernel` to the buffers `buffer` gives for each of its bindings, in
    /// `window` (whose uniform is at byte `uniform` of [`Binding::Window`]'s buffer) of a
    /// batch of `replicas`.
    pub fn new<'a>(
        ctx: &GpuContext,
        kernel: &Kernel,
        buffer: impl Fn(Binding) -> &'a wgpu::Buffer,
        (window, uniform): (&Window, u64),
        replicas: u32,
    ) -> Result<Self> {
        let layout = kernel.pipeline.get_bind_group_layout(0);
        let entries: Vec<wgpu::BindGroupEntry> = kernel
            .bindings
            .iter()
            .map(|&b| wgpu::BindGroupEntry {
                binding: b.number(),
                resource: match (b, window.range(b)) {
                    (Binding::Window, _) => wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: buffer(b),
                        offset: uniform,
                        size: std::num::NonZeroU64::new(size_of::<GpuWindow>() as u64),
                    }),
                    (_, Some(r)) => wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: buffer(b),
                        offset: r.start,
                        size: std::num::NonZeroU64::new(r.end - r.start),
                    }),
                    (_, None) => buffer(b).as_entire_binding(),
                },
            })
            .collect();
        let name = kernel.id.name();
        let bind_group = ctx.scoped(&format!("bind group of {name}"), || {
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(name),
                layout: &layout,
                entries: &entries,
            })
        })?;
        Ok(BoundKernel {
            id: kernel.id,
            pipeline: kernel.pipeline.clone(),
            bind_group,
            groups: groups(kernel.id.extent(), window, replicas),
        })
    }

    /// Records the dispatch into `pass`; indirect ones read their size from `args`.
    pub fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, args: &wgpu::Buffer) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        if self.id.extent() == Extent::BreakList {
            pass.dispatch_workgroups_indirect(args, 0);
        } else {
            pass.dispatch_workgroups(self.groups[0], self.groups[1], self.groups[2]);
        }
    }
}
