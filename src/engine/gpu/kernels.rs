//! The compute kernels, each wrapped once: shader module, pipeline (with the layout WGSL
//! reflection gives), the bindings it uses and its workgroup size. A batch binds them to
//! its buffers as [`BoundKernel`]s, and the step reads as its named passes.

use super::context::GpuContext;
use crate::error::Result;

/// Invocations per workgroup of the per-particle and per-bond kernels (`WG` in the
/// shaders).
pub const WORKGROUP: u32 = 64;
/// Terms per partial sum of the energy kernel (`ENERGY_CHUNK` in `shaders/energy.wgsl`):
/// fixed, since the partial sums (and so the energies, to the last bit) depend on it.
pub const ENERGY_CHUNK: u32 = 64;

/// Binding numbers shared by all kernels (`shaders/*.wgsl`).
pub mod binding {
    /// Uniform `Params`.
    pub const PARAMS: u32 = 0;
    /// Step counter.
    pub const CTRL: u32 = 1;
    /// Displacements, `vec2<f32>` per particle per replica.
    pub const U: u32 = 2;
    /// Velocities.
    pub const V: u32 = 3;
    /// Velocities after the next step's first half kick, `v + (dt / 2m) f`.
    pub const V_HALF: u32 = 4;
    /// Break state per bond per replica.
    pub const BREAK_STEP: u32 = 5;
    /// Class index per bond per replica.
    pub const BOND_CLASS: u32 = 6;
    /// Class constants of all replicas.
    pub const CLASSES: u32 = 7;
    /// Per-replica constants.
    pub const REPLICAS: u32 = 8;
    /// Bond of each of a particle's 6 slots (shared).
    pub const SLOTS: u32 = 9;
    /// `(p, q, orientation, 0)` per bond (shared).
    pub const BONDS: u32 = 11;
    /// `v_y` of the impacted particles per recorded step.
    pub const EXT_V: u32 = 12;
    /// Broken-bond counters.
    pub const COUNTS: u32 = 13;
    /// Energy partial sums.
    pub const PARTIALS: u32 = 14;
    /// Slot states (class index, broken, new) per particle per replica.
    pub const SLOT_STATE: u32 = 15;
    /// `(k12, inv_r0sq, eps0, eps_c)` of every class of every replica.
    pub const LAWS: u32 = 16;
    /// The other displacement buffer: the gather drifts into it.
    pub const U_NEXT: u32 = 17;
    /// The break check's indirect dispatch and the break list's length.
    pub const BREAK_ARGS: u32 = 18;
    /// Bonds (replica * bonds + bond) the gather found broken in this step.
    pub const BREAK_LIST: u32 = 19;
}

/// One kernel: pipeline and the bindings its bind group must hold.
pub struct Kernel {
    /// Name, for error messages.
    pub name: &'static str,
    pub(crate) pipeline: wgpu::ComputePipeline,
    /// Bindings of group 0 the kernel uses.
    pub bindings: &'static [u32],
    /// Invocations per workgroup.
    pub workgroup: u32,
}

/// What a kernel's dispatch covers.
#[derive(Clone, Copy, Debug)]
pub enum Extent {
    /// One invocation per particle per replica.
    Particles,
    /// One invocation per bond per replica.
    Bonds,
    /// One invocation per [`ENERGY_CHUNK`] particles or bonds (the larger) per replica.
    EnergyChunks,
    /// One invocation in all.
    Single,
}

/// All kernels of the engine.
pub struct Kernels {
    /// Stages 1-2 of the first step (the gather does them for the later ones).
    pub kick_drift: Kernel,
    /// Stage 3: records the step of the bonds the gather found broken.
    pub break_check: Kernel,
    /// Stages 3 (break test), 4 and 5 of a step, and 1-2 of the next.
    pub gather: Kernel,
    /// [`Kernels::gather`] for batches whose replicas all have one bond class: the class
    /// constants are loaded once per particle, not per slot.
    pub gather_single_class: Kernel,
    /// Step counter.
    pub advance_step: Kernel,
    /// Running broken-bond counts.
    pub count_broken: Kernel,
    /// Observation: energy partial sums.
    pub energy: Kernel,
}

const COMMON: &str = include_str!("../../../shaders/common.wgsl");
/// Included by the kernels that drift.
const IMPACT_VELOCITY: &str = include_str!("../../../shaders/impact_velocity.wgsl");

impl Kernels {
    /// Compiles every kernel; a shader or pipeline error is an [`crate::Error::Gpu`].
    pub fn new(ctx: &GpuContext) -> Result<Self> {
        use binding::*;
        let k = |name: &'static str, src: &str, bindings: &'static [u32]| -> Result<Kernel> {
            let pipeline = ctx.scoped(&format!("kernel {name}"), || {
                let module = ctx
                    .device
                    .create_shader_module(wgpu::ShaderModuleDescriptor {
                        label: Some(name),
                        source: wgpu::ShaderSource::Wgsl(
                            format!("const WG: u32 = {WORKGROUP}u;\n{COMMON}\n{src}").into(),
                        ),
                    });
                ctx.device
                    .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                        label: Some(name),
                        layout: None,
                        module: &module,
                        entry_point: Some("main"),
                        compilation_options: Default::default(),
                        cache: None,
                    })
            })?;
            Ok(Kernel {
                name,
                pipeline,
                bindings,
                workgroup: WORKGROUP,
            })
        };
        Ok(Kernels {
            kick_drift: k(
                "kick_drift",
                &format!(
                    "{IMPACT_VELOCITY}\n{}",
                    include_str!("../../../shaders/kick_drift.wgsl")
                ),
                &[PARAMS, CTRL, U, V, V_HALF, EXT_V, U_NEXT],
            )?,
            break_check: k(
                "break_check",
                include_str!("../../../shaders/break_check.wgsl"),
                &[CTRL, BREAK_STEP, BREAK_LIST],
            )?,
            gather: k(
                "gather",
                &format!(
                    "const SINGLE_CLASS: bool = false;\n{IMPACT_VELOCITY}\n{}",
                    include_str!("../../../shaders/gather.wgsl")
                ),
                &[
                    PARAMS, CTRL, U, V, V_HALF, REPLICAS, SLOTS, SLOT_STATE, LAWS, EXT_V, U_NEXT,
                    BREAK_ARGS, BREAK_LIST,
                ],
            )?,
            gather_single_class: k(
                "gather (single class)",
                &format!(
                    "const SINGLE_CLASS: bool = true;\n{IMPACT_VELOCITY}\n{}",
                    include_str!("../../../shaders/gather.wgsl")
                ),
                &[
                    PARAMS, CTRL, U, V, V_HALF, REPLICAS, SLOTS, SLOT_STATE, LAWS, EXT_V, U_NEXT,
                    BREAK_ARGS, BREAK_LIST,
                ],
            )?,
            advance_step: k(
                "advance_step",
                include_str!("../../../shaders/advance_step.wgsl"),
                &[CTRL, BREAK_ARGS],
            )?,
            count_broken: k(
                "count_broken",
                include_str!("../../../shaders/count_broken.wgsl"),
                &[
                    PARAMS, CTRL, BREAK_STEP, BOND_CLASS, CLASSES, REPLICAS, BONDS, COUNTS,
                    BREAK_LIST,
                ],
            )?,
            energy: k(
                "energy",
                include_str!("../../../shaders/energy.wgsl"),
                &[
                    PARAMS, U, V, BREAK_STEP, BOND_CLASS, CLASSES, REPLICAS, BONDS, PARTIALS,
                ],
            )?,
        })
    }
}

/// A kernel bound to one batch's buffers, with its dispatch size.
pub struct BoundKernel {
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    groups: [u32; 3],
}

impl BoundKernel {
    /// Binds `kernel` to `buffers` (indexed by binding number) for `n_replicas` replicas of
    /// `n_particles` particles and `n_bonds` bonds.
    pub fn new(
        ctx: &GpuContext,
        kernel: &Kernel,
        buffers: &[Option<&wgpu::Buffer>],
        extent: Extent,
        n_particles: u32,
        n_bonds: u32,
        n_replicas: u32,
    ) -> Result<Self> {
        let layout = kernel.pipeline.get_bind_group_layout(0);
        let mut entries = Vec::with_capacity(kernel.bindings.len());
        for &b in kernel.bindings {
            let buf = buffers.get(b as usize).copied().flatten().ok_or_else(|| {
                crate::Error::Gpu(format!("kernel {}: no buffer for binding {b}", kernel.name))
            })?;
            entries.push(wgpu::BindGroupEntry {
                binding: b,
                resource: buf.as_entire_binding(),
            });
        }
        let bind_group = ctx.scoped(&format!("bind group of {}", kernel.name), || {
            ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(kernel.name),
                layout: &layout,
                entries: &entries,
            })
        })?;
        let per = |n: u32| n.div_ceil(kernel.workgroup);
        let groups = match extent {
            Extent::Particles => [per(n_particles), n_replicas, 1],
            Extent::Bonds => [per(n_bonds), n_replicas, 1],
            Extent::EnergyChunks => [
                per(n_particles.max(n_bonds).div_ceil(ENERGY_CHUNK)),
                n_replicas,
                1,
            ],
            Extent::Single => [1, 1, 1],
        };
        Ok(BoundKernel {
            pipeline: kernel.pipeline.clone(),
            bind_group,
            groups,
        })
    }

    /// Records the dispatch into `pass`.
    pub fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.dispatch_workgroups(self.groups[0], self.groups[1], self.groups[2]);
    }

    /// Records an indirect dispatch (arguments at the start of `args`) into `pass`.
    pub fn dispatch_indirect(&self, pass: &mut wgpu::ComputePass<'_>, args: &wgpu::Buffer) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.dispatch_workgroups_indirect(args, 0);
    }

    /// Workgroups along x (per replica).
    pub fn groups_x(&self) -> u32 {
        self.groups[0]
    }
}
