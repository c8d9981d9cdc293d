//! The FCC kernels' compute pipelines and bind group layouts, from the kernels' bindings
//! ([`super::layout::FccKernel::bindings`]).

use super::layout::{binding, Access, FccKernel};
use crate::engine::gpu::GpuContext;
use crate::error::Result;

/// The kernels' pipelines and their bind group layouts.
pub(super) struct Pipelines {
    pub(super) step: wgpu::ComputePipeline,
    pub(super) kick: wgpu::ComputePipeline,
    pub(super) observe: wgpu::ComputePipeline,
    pub(super) near: wgpu::ComputePipeline,
    pub(super) step_layout: wgpu::BindGroupLayout,
    pub(super) kick_layout: wgpu::BindGroupLayout,
    pub(super) observe_layout: wgpu::BindGroupLayout,
    pub(super) near_layout: wgpu::BindGroupLayout,
    /// Group 1 of every kernel: the step's settings and the window, at dynamic offsets.
    pub(super) step_params_layout: wgpu::BindGroupLayout,
}

impl Pipelines {
    pub(super) fn new(ctx: &GpuContext) -> Result<Self> {
        let dev = &ctx.device;
        let entry =
            |name: &str, ty: wgpu::BufferBindingType, dynamic: bool| wgpu::BindGroupLayoutEntry {
                binding: binding(name),
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty,
                    has_dynamic_offset: dynamic,
                    min_binding_size: None,
                },
                count: None,
            };
        use wgpu::BufferBindingType::{Storage, Uniform};
        let layout_of = |k: FccKernel| {
            let entries: Vec<wgpu::BindGroupLayoutEntry> = k
                .bindings()
                .iter()
                .map(|&(name, access)| {
                    let ty = match access {
                        Access::Uniform => Uniform,
                        Access::Read => Storage { read_only: true },
                        Access::ReadWrite => Storage { read_only: false },
                    };
                    entry(name, ty, false)
                })
                .collect();
            dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(k.name()),
                entries: &entries,
            })
        };
        let step_layout = layout_of(FccKernel::Step);
        let kick_layout = layout_of(FccKernel::KickDrift);
        let observe_layout = layout_of(FccKernel::Observe);
        let near_layout = layout_of(FccKernel::Near);
        // Group 1: the step's settings (binding 0) and the dispatch's window (binding 1).
        let [mut step_entry, mut window_entry] = [0, 1].map(|_| entry("B_PARAMS", Uniform, true));
        (step_entry.binding, window_entry.binding) = (0, 1);
        let step_params_layout = dev.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("fcc step"),
            entries: &[step_entry, window_entry],
        });
        let pipeline = |k: FccKernel, groups: &[Option<&wgpu::BindGroupLayout>]| {
            ctx.scoped(&format!("kernel {}", k.name()), || {
                let module = dev.create_shader_module(wgpu::ShaderModuleDescriptor {
                    label: Some(k.name()),
                    source: wgpu::ShaderSource::Wgsl(k.source().into()),
                });
                let layout = dev.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some(k.name()),
                    bind_group_layouts: groups,
                    immediate_size: 0,
                });
                dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(k.name()),
                    layout: Some(&layout),
                    module: &module,
                    entry_point: Some("main"),
                    compilation_options: Default::default(),
                    cache: None,
                })
            })
        };
        Ok(Pipelines {
            step: pipeline(
                FccKernel::Step,
                &[Some(&step_layout), Some(&step_params_layout)],
            )?,
            kick: pipeline(
                FccKernel::KickDrift,
                &[Some(&kick_layout), Some(&step_params_layout)],
            )?,
            observe: pipeline(
                FccKernel::Observe,
                &[Some(&observe_layout), Some(&step_params_layout)],
            )?,
            near: pipeline(
                FccKernel::Near,
                &[Some(&near_layout), Some(&step_params_layout)],
            )?,
            step_layout,
            kick_layout,
            observe_layout,
            near_layout,
            step_params_layout,
        })
    }
}
