//! An FCC block larger than one storage binding runs in windows
//! (src/engine/gpu/fcc/windows.rs): forced here by a device whose bindings are lowered to
//! 32 KiB, every window's dispatch must give the CPU's fused f32 run to the bit on
//! lavapipe (displacements, velocities, break steps, every observation summed on the
//! device), with breaking, grains, rows that wrap, a pull with damping and its grips, and
//! a sphere across the windows (its contacts windowed too). Elsewhere the 2D parity criteria
//! (tests/fcc_traces). A binding too small for one window is refused by name, and so is a
//! batch past this machine's memory on a software adapter, whose buffers are that memory.

mod common;
mod fcc_traces;

use brittle::engine::gpu::fcc::{max_replicas, GpuFccBatch, GpuFccEngine};
use brittle::engine::gpu::{Caps, Gpu};
use common::{fcc_sample as sample, gpu};
use fcc_traces::{agree, on_cpu, on_gpu};

/// Bytes per storage binding of the small device (the tables bound whole must fit).
const BINDING: u64 = 32 << 10;

/// The adapter with its bindings lowered to `binding` bytes and at most `groups`
/// workgroups a dispatch dimension.
fn small_gpu(binding: u64, groups: Option<u32>) -> Gpu {
    let caps = Caps {
        binding: Some(binding),
        groups,
    };
    Gpu::with_caps(None, caps).unwrap()
}

/// Windows the engine of `s` runs in on `g`.
fn windows(g: &Gpu, s: &brittle::sample_fcc::FccSample) -> usize {
    GpuFccBatch::new(g, &[s]).unwrap().windows()
}

#[test]
fn a_block_past_one_binding_runs_in_windows_to_the_cpu_run() {
    let Some(full) = gpu("a_block_past_one_binding_runs_in_windows_to_the_cpu_run") else {
        return;
    };
    let g = small_gpu(BINDING, None);
    // 19 x 14 x 11 with grains and microcracks: its limits take 115 KB, so the windows
    // are each a layer or two of particles; advances of 1, past a submission, breaking.
    let grains = [
        "microstructure.grains.radius=2",
        "microstructure.grains.gb_energy_ratio=0.5",
    ];
    let s = sample(19, 14, 11, &grains);
    assert_eq!(windows(&full, &s), 1);
    let w = windows(&g, &s);
    assert!(w >= 4, "{w} windows");
    let chunks = [1, 70, 129];
    let a = on_cpu(&s, &chunks);
    agree(&g, "grains", &a, &on_gpu(&g, &s, &chunks));
    let broke = a[a.len() - 2]
        .iter()
        .filter(|&&x| x > 0 && x != u32::MAX as u64)
        .count();
    assert!(broke > 50, "bonds break: {broke}");
    // Rows that wrap (partners across the seam), on at most 3 workgroups a dimension.
    let g3 = small_gpu(BINDING, Some(3));
    let wrap = ["boundaries.left=periodic", "boundaries.right=periodic"];
    let s = sample(19, 14, 11, &wrap);
    assert!(windows(&g3, &s) >= 4);
    agree(
        &g3,
        "periodic",
        &on_cpu(&s, &[150]),
        &on_gpu(&g3, &s, &[150]),
    );
}

#[test]
fn grips_damping_and_spheres_run_in_windows_to_the_cpu_run() {
    if gpu("grips_damping_and_spheres_run_in_windows_to_the_cpu_run").is_none() {
        return;
    }
    // 384 KiB bindings: a submission's grip forces (64 steps of 4 bytes a grip) bound
    // whole must fit one, while the 24 x 22 x 26 block's limits (452 KB) do not.
    let g = small_gpu(384 << 10, None);
    // A damped pull along x beside a pulse: grips on the side faces of every window.
    let t = r#"tension={"axis": "x", "strain_rate": 1e6}"#;
    let s = sample(24, 22, 26, &[t, "run.damping=3e8", "impact.f_max=0.3"]);
    assert!(windows(&g, &s) >= 2);
    let chunks = [1, 70, 129];
    let a = on_cpu(&s, &chunks);
    agree(&g, "tension", &a, &on_gpu(&g, &s, &chunks));
    assert!(f64::from_bits(a[a.len() - 1][6]) != 0.0, "a stress");
    // A sphere on the side face, across the windows' layers: its contacts in each
    // window's range.
    let p = r#"projectile={"radius": 4, "density": 3800, "speed": 2500, "angle": 25, "edge": "left", "y": 11, "z": 19}"#;
    let s = sample(24, 22, 26, &["impact.f_max=0", p]);
    let e = GpuFccBatch::new(&g, &[&s]).unwrap();
    assert!(
        e.windows() >= 2 && e.near_capacity() > 0,
        "the near kernel lists"
    );
    drop(e);
    let chunks = [1, 40, 90];
    let a = on_cpu(&s, &chunks);
    agree(&g, "sphere", &a, &on_gpu(&g, &s, &chunks));
    assert!(a[a.len() - 1][4] > 0, "the sphere breaks bonds");
}

#[test]
fn a_windowed_block_runs_alone_and_a_binding_below_one_window_is_refused() {
    if gpu("a_windowed_block_runs_alone_and_a_binding_below_one_window_is_refused").is_none() {
        return;
    }
    let g = small_gpu(BINDING, None);
    let s = sample(19, 14, 11, &[]);
    let e = GpuFccBatch::new(&g, &[&s, &s]).err().expect("refused");
    assert!(e.to_string().contains("exceed the 1 that fit"), "{e}");
    // 4 KiB: less than one chunk's window with its neighbour layers.
    let tiny = small_gpu(4 << 10, None);
    let e = GpuFccEngine::new(&tiny, &s).err().expect("refused");
    assert!(
        e.to_string().contains("max_storage_buffer_binding_size"),
        "{e}"
    );
}

#[test]
fn an_fcc_batch_past_this_machine_s_memory_on_a_software_adapter_is_refused_by_name() {
    // A 100^3 block: its CPU-side estimate (about 340 MiB) fits 500 MiB, but with the
    // adapter's buffers and a sync's copies (about 320 MiB more) it does not.
    let set = [
        "lattice.kind=fcc",
        "run.steps=10",
        "lattice.nx=100",
        "lattice.ny=100",
    ];
    common::refused_past_memory(
        "an_fcc_batch_past_this_machine_s_memory_on_a_software_adapter_is_refused_by_name",
        &[&set[..], &["lattice.nz=100"]].concat(),
        "500M",
        &["fcc"],
    );
}

#[test]
fn a_batch_holds_no_more_replicas_than_its_grips_forces_fit_one_binding() {
    // No adapter needed: the limits of a device with lavapipe's 128 MiB bindings.
    let limits = wgpu::Limits {
        max_storage_buffer_binding_size: 128 << 20,
        max_buffer_size: 2 << 30,
        ..wgpu::Limits::default()
    };
    // A thin block: its limits take 5.9 MB a replica (22 to a binding), but a pull's
    // grips (twice its 200 x 200 face) record 20.5 MB of forces a submission (6).
    let pull = r#"tension={"axis": "z", "strain_rate": 1e6}"#;
    let thin = sample(200, 200, 4, &[pull, "impact.f_max=0"]);
    assert_eq!(max_replicas(&limits, &thin).unwrap(), 6);
    let free = sample(200, 200, 4, &[]);
    assert_eq!(max_replicas(&limits, &free).unwrap(), 22);
}
