//! `brittle info`

use crate::engine::gpu::list_adapters;
use crate::error::Result;

/// Lists the GPU adapters of the backends enabled by `WGPU_BACKEND` (all by default).
pub fn info() -> Result<()> {
    let adapters = list_adapters();
    if adapters.is_empty() {
        println!(
            "no GPU adapter found (the GPU engine is unavailable; --engine auto runs on the CPU)"
        );
        return Ok(());
    }
    for (i, a) in adapters.iter().enumerate() {
        println!(
            "[{i}] {} ({}, {}; driver {})",
            a.name, a.backend, a.device_type, a.driver
        );
        println!(
            "    max_storage_buffer_binding_size      {:>14} bytes",
            a.max_storage_buffer_binding_size
        );
        println!(
            "    max_buffer_size                      {:>14} bytes",
            a.max_buffer_size
        );
        println!(
            "    max_compute_workgroups_per_dimension {:>14}",
            a.max_compute_workgroups_per_dimension
        );
        println!(
            "    max_compute_invocations_per_workgroup {:>13}",
            a.max_compute_invocations_per_workgroup
        );
        println!(
            "    max_storage_buffers_per_shader_stage {:>14}",
            a.max_storage_buffers_per_shader_stage
        );
    }
    Ok(())
}
