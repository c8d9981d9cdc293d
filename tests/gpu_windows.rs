//! A sample larger than one storage binding runs in windows (src/engine/gpu/windows):
//! forced here by a device whose bindings are lowered to 32 KiB, it must give the run of
//! one window to the bit (break steps, states, every observation's energies and counts),
//! and so the CPU engine's on lavapipe. And the device memory a batch is checked against
//! on a software adapter, whose buffers are this machine's memory.

mod common;

use brittle::engine::cpu::CpuEngine;
use brittle::engine::gpu::{Caps, Gpu, GpuEngine};
use brittle::engine::{first_break_step, run_to_end, Engine, RunRecord};
use brittle::Sample;

/// Bytes per storage binding of the small device.
const BINDING: u64 = 32 << 10;

/// The adapter with its bindings lowered to [`BINDING`] and at most `groups` workgroups
/// a dispatch dimension.
fn small_gpu(groups: Option<u32>) -> Gpu {
    let caps = Caps {
        binding: Some(BINDING),
        groups,
    };
    Gpu::with_caps(None, caps).unwrap()
}

fn run(e: &mut dyn Engine, s: &Sample) -> RunRecord {
    run_to_end(e, s, &mut |_| Ok(())).unwrap()
}

/// Samples that take every path of the step, each 64 x 65 (4160 particles: 50 KB of
/// forward slots, 49 KB of bonds): breaks and pre-broken bonds, a periodic seam, a hole,
/// a crack and fixed edges, stages with damping and grips, projectiles, patches.
fn samples() -> Vec<(&'static str, Sample)> {
    let size = ["lattice.nx=64", "lattice.ny=65"];
    let with = |more: &[&str]| common::sample(&[&size[..], more].concat());
    vec![
        (
            "impact on microcracks",
            with(&[
                "impact.f_max=0.75",
                "microstructure.microcracks.fraction=0.05",
                "run.steps=400",
            ]),
        ),
        (
            "periodic rows, a hole, a crack, fixed bottom",
            with(&[
                r#"geometry.holes=[{"x": 30, "y": 17, "radius": 4}]"#,
                r#"geometry.cracks=[{"x0": 5, "y0": 26, "x1": 15, "y1": 27}]"#,
                "boundaries.left=periodic",
                "boundaries.right=periodic",
                "boundaries.bottom=fixed",
                "impact.width=12",
                "impact.center=5.5",
                "impact.f_max=0.6",
                "run.steps=500",
            ]),
        ),
        (
            "stages: a pulse, a damped relaxation, tension",
            with(&[
                r#"stages=[{"steps": 300, "impact": {"f_max": 0.6, "width": 8}},
                              {"steps": 100, "damping": 2e8},
                              {"steps": 500, "tension": {"strain_rate": 3e5}, "damping": 1e8}]"#,
            ]),
        ),
        (
            "projectiles",
            with(&[
                r#"stages=[{"steps": 400, "projectile": {"radius": 5, "density": 7800, "speed": 600, "angle": 25, "x": 20}},
                              {"steps": 300, "projectile": {"radius": 3, "mass": 5e-10, "speed": 400, "edge": "left", "y": 20}}]"#,
            ]),
        ),
        (
            "patches",
            with(&[
                r#"stages=[{"steps": 200, "impact": {"f_max": 0.6, "width": 8, "center": 12}},
                              {"steps": 300, "impact": {"f_max": 0.5, "width": 6, "edge": "bottom", "rise_steps": 80, "fall_steps": 80}}]"#,
            ]),
        ),
    ]
}

#[test]
fn a_sample_past_one_binding_runs_in_windows_as_in_one() {
    let Some(whole) = common::gpu("a_sample_past_one_binding_runs_in_windows_as_in_one") else {
        return;
    };
    let small = small_gpu(Some(16));
    let llvmpipe = whole.adapter_name().contains("llvmpipe");
    for (what, s) in samples() {
        let mut one = GpuEngine::new(&whole, &s).unwrap();
        let mut windowed = GpuEngine::new(&small, &s).unwrap();
        assert_eq!(one.windows(), [1, 1], "{what}");
        let [p, b] = windowed.windows();
        assert!(p > 1 && b > 1, "{what}: {p} particle and {b} bond windows");
        let (x, y) = (run(&mut one, &s), run(&mut windowed, &s));
        assert!(
            first_break_step(&y.break_steps).is_some(),
            "{what}: it breaks"
        );
        assert_eq!(x.break_steps, y.break_steps, "{what}: break steps");
        assert_eq!(x.observations, y.observations, "{what}: observations");
        let (u, v) = (one.state().unwrap(), windowed.state().unwrap());
        assert_eq!(common::bits(&u), common::bits(&v), "{what}: states");
        if llvmpipe {
            let mut cpu = CpuEngine::<f32>::new(&s);
            let z = run(&mut cpu, &s);
            assert_eq!(z.break_steps, y.break_steps, "{what}: CPU break steps");
            assert_eq!(
                common::bits(&cpu.state().unwrap()),
                common::bits(&v),
                "{what}: CPU states"
            );
        }
    }
}

#[test]
fn a_row_too_long_for_a_window_is_refused_naming_the_limit() {
    if common::gpu("a_row_too_long_for_a_window_is_refused_naming_the_limit").is_none() {
        return;
    }
    let small = small_gpu(None);
    // A row of 1600 particles and its halo take more than 32 KiB.
    let s = common::sample(&["lattice.nx=1600", "lattice.ny=20", "run.steps=10"]);
    let e = GpuEngine::new(&small, &s).err().expect("refused");
    assert!(
        e.to_string().contains("max_storage_buffer_binding_size"),
        "{e}"
    );
}

#[test]
fn a_step_that_breaks_more_bonds_than_the_windowed_break_list_holds_fails_by_name() {
    let Some(whole) = common::gpu(
        "a_step_that_breaks_more_bonds_than_the_windowed_break_list_holds_fails_by_name",
    ) else {
        return;
    };
    // Pulled apart at 0.7 strain in its first step, every one of its 12,223 bonds breaks
    // at step 1: more than the 8192 entries of a 32 KiB break list.
    let s = common::sample(&[
        "lattice.nx=64",
        "lattice.ny=65",
        r#"tension={"axis": "x", "strain_rate": 1e9}"#,
        "run.dt=7e-10",
        "run.steps=3",
        "run.observe_every=1",
    ]);
    let x = run(&mut GpuEngine::new(&whole, &s).unwrap(), &s);
    assert!(
        x.break_steps.iter().all(|&t| t == 1),
        "one window: all at step 1"
    );
    let small = small_gpu(None);
    let mut windowed = GpuEngine::new(&small, &s).unwrap();
    assert!(windowed.windows()[0] > 1);
    let e = run_to_end(&mut windowed, &s, &mut |_| Ok(())).unwrap_err();
    assert!(e.to_string().contains("break list"), "{e}");
}

#[test]
fn the_device_memory_estimate_covers_the_buffers_made() {
    let Some(whole) = common::gpu("the_device_memory_estimate_covers_the_buffers_made") else {
        return;
    };
    let small = small_gpu(Some(16));
    for (what, s) in samples() {
        for g in [&whole, &small] {
            let [estimate, made] = GpuEngine::new(g, &s).unwrap().device_memory();
            // Beyond the buffers, the estimate holds a state's read-back (16 bytes a
            // particle) and at most 16 MiB of observation records.
            let n = s.lattice.n_particles() as u64;
            assert!(estimate >= made, "{what}: {estimate} < {made}");
            assert!(
                estimate <= made + 16 * n + (16 << 20) + (1 << 16),
                "{what}: {estimate} vs {made}"
            );
        }
    }
}

#[test]
fn a_batch_past_this_machine_s_memory_on_a_software_adapter_is_refused_by_name() {
    // A 4e6-particle run: its CPU-side estimate (about 540 MiB) fits 800 MiB, but with
    // the adapter's buffers (about 460 MiB more) it does not.
    common::refused_past_memory(
        "a_batch_past_this_machine_s_memory_on_a_software_adapter_is_refused_by_name",
        &["lattice.nx=2000", "lattice.ny=2001", "run.steps=10"],
        "800M",
        &[],
    );
}
