//! Instance, adapter and device: adapter listing, selection by name, and error capture.
//!
//! Validation errors and device loss are captured by an uncaptured-error handler and a
//! device-lost callback and turned into [`Error::Gpu`] at the next check, instead of the
//! default panic; pipeline creation is wrapped in an error scope.

use std::sync::{Arc, Mutex};

use super::layout::WORKGROUP;
use crate::error::{Error, Result};

/// What `brittle info` prints about one adapter.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AdapterSummary {
    /// Adapter name as the driver reports it.
    pub name: String,
    /// Backend (Vulkan, Metal, Dx12, Gl).
    pub backend: String,
    /// Discrete, integrated, virtual, CPU or other.
    pub device_type: String,
    /// Driver name and version.
    pub driver: String,
    /// Largest storage-buffer binding, bytes.
    pub max_storage_buffer_binding_size: u64,
    /// Largest buffer, bytes.
    pub max_buffer_size: u64,
    /// Largest dispatch per dimension, workgroups.
    pub max_compute_workgroups_per_dimension: u32,
    /// Largest workgroup, invocations.
    pub max_compute_invocations_per_workgroup: u32,
    /// Storage buffers per shader stage.
    pub max_storage_buffers_per_shader_stage: u32,
}

impl AdapterSummary {
    /// Whether it is a software adapter (device type CPU, such as lavapipe): slower than
    /// the CPU engine, and its buffers are this machine's memory.
    pub fn is_software(&self) -> bool {
        self.device_type == format!("{:?}", wgpu::DeviceType::Cpu)
    }
}

fn summarise(a: &wgpu::Adapter) -> AdapterSummary {
    let i = a.get_info();
    let l = a.limits();
    AdapterSummary {
        name: i.name,
        backend: format!("{:?}", i.backend),
        device_type: format!("{:?}", i.device_type),
        driver: format!("{} {}", i.driver, i.driver_info).trim().to_string(),
        max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
        max_buffer_size: l.max_buffer_size,
        max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
        max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
        max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
    }
}

fn instance() -> wgpu::Instance {
    // Reads WGPU_BACKEND and friends from the environment.
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// Whether limits `l` let the kernels run: `storage_buffers` per stage (the most any
/// kernel binds, read off the shaders) and workgroups of [`WORKGROUP`] invocations.
pub fn meets(l: &wgpu::Limits, storage_buffers: u32) -> bool {
    l.max_storage_buffers_per_shader_stage >= storage_buffers
        && l.max_compute_invocations_per_workgroup >= WORKGROUP
}

fn usable(a: &wgpu::Adapter, storage_buffers: u32) -> bool {
    meets(&a.limits(), storage_buffers)
}

/// Preference: discrete > integrated > virtual > CPU > other, then Vulkan/Metal/DX12 over GL.
fn rank(a: &wgpu::Adapter) -> (u8, u8) {
    let i = a.get_info();
    let t = match i.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    let b = if i.backend == wgpu::Backend::Gl { 1 } else { 0 };
    (t, b)
}

/// Every adapter of the backends enabled by the environment (`WGPU_BACKEND`).
pub fn list_adapters() -> Vec<AdapterSummary> {
    let inst = instance();
    pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()))
        .iter()
        .map(summarise)
        .collect()
}

/// A device ready for the engine's kernels.
pub struct GpuContext {
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    /// The adapter's description.
    pub adapter: AdapterSummary,
    pub(crate) limits: wgpu::Limits,
    /// Whether the device has timestamp queries (for per-kernel profiles).
    pub timestamps: bool,
    error: Arc<Mutex<Option<String>>>,
    /// Bytes read back from the device so far ([`GpuContext::bytes_read`]).
    read: std::sync::atomic::AtomicU64,
}

/// Device limits lowered below the adapter's, for tests ([`GpuContext::with_caps`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct Caps {
    /// At most this many workgroups per dispatch dimension.
    pub groups: Option<u32>,
    /// At most this many bytes per storage binding (at least 4 KiB).
    pub binding: Option<u64>,
}

impl GpuContext {
    /// Opens the best adapter that offers `storage_buffers` storage buffers per shader
    /// stage, or the first whose name contains `name` (case-insensitive). No adapter is an
    /// [`Error::Gpu`], never a panic.
    pub fn new(name: Option<&str>, storage_buffers: u32) -> Result<Self> {
        Self::with_caps(name, storage_buffers, Caps::default())
    }

    /// [`GpuContext::new`] with the device's limits lowered to `caps` (for tests of
    /// samples wider than one dispatch dimension, or larger than one binding).
    pub fn with_caps(name: Option<&str>, storage_buffers: u32, caps: Caps) -> Result<Self> {
        let inst = instance();
        let mut adapters = pollster::block_on(inst.enumerate_adapters(wgpu::Backends::all()));
        if adapters.is_empty() {
            return Err(Error::Gpu(
                "no GPU adapter found (no Vulkan/Metal/DX12/GL driver; on Linux install mesa-vulkan-drivers for a software one, and check WGPU_BACKEND)".into(),
            ));
        }
        adapters.sort_by_key(rank);
        let adapter = match name {
            Some(n) => {
                let needle = n.to_lowercase();
                adapters
                    .iter()
                    .find(|a| a.get_info().name.to_lowercase().contains(&needle))
                    .ok_or_else(|| {
                        let names: Vec<String> =
                            adapters.iter().map(|a| a.get_info().name).collect();
                        Error::config(
                            "--adapter",
                            format!(
                                "no adapter name contains {n:?}; found: {} (see `brittle info`)",
                                names.join(", ")
                            ),
                        )
                    })?
            }
            None => adapters
                .iter()
                .find(|a| usable(a, storage_buffers))
                .unwrap_or(&adapters[0]),
        };
        if !usable(adapter, storage_buffers) {
            let l = adapter.limits();
            return Err(Error::Gpu(format!(
                "adapter {:?} offers {} storage buffers per shader stage and {} invocations per workgroup; the engine needs {storage_buffers} and {WORKGROUP}",
                adapter.get_info().name,
                l.max_storage_buffers_per_shader_stage,
                l.max_compute_invocations_per_workgroup
            )));
        }
        let mut limits = adapter.limits();
        if let Some(cap) = caps.groups {
            limits.max_compute_workgroups_per_dimension =
                limits.max_compute_workgroups_per_dimension.min(cap.max(1));
        }
        if let Some(cap) = caps.binding {
            limits.max_storage_buffer_binding_size =
                limits.max_storage_buffer_binding_size.min(cap.max(4 << 10));
        }
        let timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let required_features = if timestamps {
            wgpu::Features::TIMESTAMP_QUERY
        } else {
            wgpu::Features::empty()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("brittle"),
            required_limits: limits.clone(),
            required_features,
            ..Default::default()
        }))
        .map_err(|e| {
            Error::Gpu(format!(
                "could not open a device on {:?}: {e}",
                adapter.get_info().name
            ))
        })?;
        let error = Arc::new(Mutex::new(None));
        let e1 = error.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut slot = e1.lock().unwrap_or_else(|p| p.into_inner());
            slot.get_or_insert_with(|| e.to_string());
        }));
        let e2 = error.clone();
        device.set_device_lost_callback(move |reason, msg| {
            let mut slot = e2.lock().unwrap_or_else(|p| p.into_inner());
            slot.get_or_insert_with(|| format!("device lost ({reason:?}): {msg}"));
        });
        Ok(GpuContext {
            device,
            queue,
            adapter: summarise(adapter),
            limits,
            timestamps,
            error,
            read: Default::default(),
        })
    }

    /// The first captured validation error or device loss, as an error.
    pub(crate) fn check(&self) -> Result<()> {
        match self.error.lock().unwrap_or_else(|p| p.into_inner()).take() {
            Some(e) => Err(Error::Gpu(e)),
            None => Ok(()),
        }
    }

    /// Waits for all submitted work, then [`check`](Self::check)s.
    pub(crate) fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("poll failed: {e}")))?;
        self.check()
    }

    /// Bytes read back from the device since it was opened (what an observation costs
    /// beyond its kernels, on a device across a bus).
    pub fn bytes_read(&self) -> u64 {
        self.read.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Copies `(buffer, offset, size)` ranges to the host (one submission, one wait).
    pub(crate) fn read_ranges(
        &self,
        mut enc: wgpu::CommandEncoder,
        ranges: &[(&wgpu::Buffer, u64, u64)],
    ) -> Result<Vec<Vec<u8>>> {
        let total: u64 = ranges.iter().map(|r| r.2).sum();
        self.read
            .fetch_add(total, std::sync::atomic::Ordering::Relaxed);
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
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
        self.queue.submit([enc.finish()]);
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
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

    /// Runs `f` inside a validation error scope.
    pub(crate) fn scoped<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T> {
        let guard = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        match pollster::block_on(guard.pop()) {
            Some(e) => Err(Error::Gpu(format!("{what}: {e}"))),
            None => Ok(out),
        }
    }
}

/// Mesa's software Vulkan warns on every start without a private `XDG_RUNTIME_DIR`; give
/// it one when the environment has none. Call it before any GPU instance exists
/// (the command line calls it first thing; so does the Python module on import).
pub fn quiet_mesa() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    let user = std::env::var("USER").unwrap_or_else(|_| "user".into());
    let dir = std::env::temp_dir().join(format!("brittle-xdg-{user}"));
    if std::fs::create_dir_all(&dir).is_ok() {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
        }
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_adapter_short_of_the_gathers_storage_buffers_is_refused() {
        let need = super::super::kernels::storage_buffers_needed().unwrap();
        let mut l = wgpu::Limits {
            max_storage_buffers_per_shader_stage: need,
            ..Default::default()
        };
        assert!(meets(&l, need));
        for short in [10, 11, need - 1] {
            l.max_storage_buffers_per_shader_stage = short;
            assert!(!meets(&l, need), "{short} storage buffers");
        }
    }
}
