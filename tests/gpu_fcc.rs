//! The GPU engine on the FCC lattice against the CPU engine's fused f32 step: on lavapipe
//! the same run to the bit (displacements, velocities, break steps, energies and counts),
//! with breaking, microcracks, grain boundaries and the pulse, across submissions and
//! uneven advances, and on a device whose dispatch needs several rows of workgroups. On
//! another adapter, whose compiler may contract `a * b + c` into FMAs (docs/gpu.md), the
//! 2D parity tests' criteria instead ([`agree`]). Every test detects the adapter first
//! (tests/common: skipped without one, failing under CI).

mod common;
mod fcc_traces;

use brittle::engine::gpu::fcc::{FccBatchKey, GpuFccBatch};
use brittle::engine::gpu::Gpu;
use brittle::sample_fcc::FccSample;
use brittle::RunConfig;
use common::{fcc_sample as sample, fcc_staged, gpu, strikes_in_stages};
use fcc_traces::{agree, bits, bitwise, broken_set, close, obs_bits, on_cpu, on_gpu, Trace};

#[test]
fn the_gpu_runs_the_cpu_fused_step_to_the_bit() {
    let Some(g) = gpu("the_gpu_runs_the_cpu_fused_step_to_the_bit") else {
        return;
    };
    // Odd sizes, grains and microcracks; advances of 1, past one submission (64 steps),
    // and long enough for the pulse to break bonds.
    let s = sample(
        19,
        14,
        11,
        &[
            "microstructure.grains.radius=2",
            "microstructure.grains.gb_energy_ratio=0.5",
        ],
    );
    let chunks = [1, 70, 129, 200];
    let (a, b) = (on_cpu(&s, &chunks), on_gpu(&g, &s, &chunks));
    agree(&g, "grains and microcracks", &a, &b);
    let states = &a[a.len() - 2];
    let broke = states
        .iter()
        .filter(|&&x| x > 0 && x != u32::MAX as u64)
        .count();
    assert!(broke > 50, "bonds break: {broke}");
    // A thin block: every particle on a face.
    let s = sample(7, 2, 2, &["impact.radius=3"]);
    agree(&g, "thin", &on_cpu(&s, &[90]), &on_gpu(&g, &s, &[90]));
    // The pulse on the bottom face, pushing along -z.
    let s = sample(9, 8, 7, &["impact.edge=bottom", "impact.f_max=0.7"]);
    agree(&g, "bottom", &on_cpu(&s, &[120]), &on_gpu(&g, &s, &[120]));
}

#[test]
fn an_observation_is_summed_on_the_device_and_reads_back_only_its_records() {
    let Some(g) = gpu("an_observation_is_summed_on_the_device_and_reads_back_only_its_records")
    else {
        return;
    };
    // Grains (boundary bonds), microcracks, and rows that wrap; two replicas a batch.
    let grains = [
        "microstructure.grains.radius=2",
        "microstructure.grains.gb_energy_ratio=0.5",
    ];
    let wrap = ["boundaries.left=periodic", "boundaries.right=periodic"];
    for (what, extra) in [("grains", grains), ("periodic", wrap)] {
        let (s, t) = (
            sample(19, 14, 11, &extra),
            sample(19, 14, 11, &[extra[0], extra[1], "seed=9"]),
        );
        let mut e = GpuFccBatch::new(&g, &[&s, &t]).unwrap();
        assert_eq!(e.observes_on_device(), !g.ctx.adapter.is_software());
        e.sum_on_device(true);
        assert!(e.observes_on_device(), "{what}");
        e.advance(200).unwrap();
        let before = g.ctx.bytes_read();
        let dev = e.observe_all().unwrap();
        let read = g.ctx.bytes_read() - before;
        // 32 bytes per replica and chunk of 64 particles, nothing else.
        let n = s.lattice.n_particles();
        assert_eq!(read, 2 * 32 * n.div_ceil(64) as u64, "{what}");
        // The same observation again is not made again.
        assert_eq!(e.observe(1).unwrap(), dev[1]);
        assert_eq!(g.ctx.bytes_read() - before, read);
        let host = e.observe_on_host().unwrap();
        let arrays = g.ctx.bytes_read() - before - read;
        assert!(
            arrays > 100 * read,
            "{what}: the arrays {arrays} B, the records {read} B"
        );
        for (k, (d, h)) in dev.iter().zip(&host).enumerate() {
            let b = &d.broken;
            assert!(b.total > 50, "{what} {k}: {} broken", b.total);
            assert_eq!(b.matrix + b.gb, b.total);
            assert!(
                b.by_orientation.iter().sum::<u32>() < b.total,
                "bonds between layers"
            );
            if what == "grains" {
                assert!(b.gb > 0 && b.matrix > 0, "{what} {k}: {b:?}");
            }
            assert_eq!(d.broken, h.broken, "{what} {k}");
            if bitwise(&g) {
                assert_eq!(obs_bits(d), obs_bits(h), "{what} {k}");
            } else {
                for (x, y) in [(d.kinetic, h.kinetic), (d.potential, h.potential)] {
                    assert!((x - y).abs() <= 1e-5 * x.abs(), "{what} {k}: {x} vs {y}");
                }
            }
        }
    }
}

#[test]
fn a_dispatch_in_several_rows_of_workgroups_is_the_same_run() {
    if gpu("a_dispatch_in_several_rows_of_workgroups_is_the_same_run").is_none() {
        return;
    }
    // At most 3 workgroups a dimension: the 1,260 particles' 20 workgroups run as 3 x 3
    // x 3 (rows along y, layers of rows along z).
    let g = Gpu::with_dispatch_cap(None, Some(3)).unwrap();
    let s = sample(12, 15, 7, &[]);
    agree(&g, "rows", &on_cpu(&s, &[150]), &on_gpu(&g, &s, &[150]));
}

/// The traces of `samples` advanced together in one batch by `chunks`.
fn on_gpu_batch(g: &Gpu, samples: &[&FccSample], chunks: &[u32]) -> Vec<Trace> {
    let mut e = GpuFccBatch::new(g, samples).unwrap();
    e.sum_on_device(true);
    assert_eq!(e.n_replicas(), samples.len());
    let mut t = vec![Trace::new(); samples.len()];
    for &n in chunks {
        e.advance(n).unwrap();
        for (k, t) in t.iter_mut().enumerate() {
            trace_replica(&mut e, k, t);
        }
    }
    t
}

/// Adds replica `k`'s fields, break steps and observation now to its trace `t`.
fn trace_replica(e: &mut GpuFccBatch, k: usize, t: &mut Trace) {
    let o = e.observe(k).unwrap();
    t.extend([
        bits(e.displacements(k).unwrap()),
        bits(e.velocities(k).unwrap()),
    ]);
    t.push(
        e.break_steps(k)
            .unwrap()
            .iter()
            .map(|&x| x as u64)
            .collect(),
    );
    t.push(obs_bits(&o));
}

#[test]
fn replicas_in_one_batch_each_run_the_cpu_run_to_the_bit() {
    let Some(g) = gpu("replicas_in_one_batch_each_run_the_cpu_run_to_the_bit") else {
        return;
    };
    // One block and disc; the replicas differ in their microcracks, grains, phases, peak
    // force and pulse profile (the batch's per-replica limits and loads).
    let base = [
        "microstructure.grains.radius=2",
        "microstructure.grains.gb_energy_ratio=0.5",
    ];
    let samples = [
        sample(11, 10, 9, &base),
        sample(11, 10, 9, &["seed=7", "impact.f_max=0.8"]),
        sample(
            11,
            10,
            9,
            &[
                "microstructure.microcracks.fraction=0",
                "impact.profile=rectangle",
            ],
        ),
        // Two phases of one stiffness (the weak one breaks at a smaller strain).
        sample(
            11,
            10,
            9,
            &[
                "microstructure.grains.radius=2",
                r#"microstructure.phases=[{"name": "a", "fraction": 0.6},
                    {"name": "weak", "fraction": 0.4, "rc": 1.0005e-5}]"#,
            ],
        ),
    ];
    let refs: Vec<&FccSample> = samples.iter().collect();
    let chunks = [70, 150];
    let batch = on_gpu_batch(&g, &refs, &chunks);
    let mut broken = Vec::new();
    for (k, (s, b)) in samples.iter().zip(&batch).enumerate() {
        let a = on_cpu(s, &chunks);
        agree(&g, &format!("replica {k}"), &a, b);
        broken.push(a[a.len() - 1][4]);
    }
    // The replicas are different runs: each breaks its own number of bonds.
    assert!(broken.iter().all(|&b| b > 0), "bonds break: {broken:?}");
    let mut distinct = broken.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), broken.len(), "{broken:?}");
}

#[test]
fn fixed_faces_on_the_gpu_are_the_cpu_run() {
    let Some(g) = gpu("fixed_faces_on_the_gpu_are_the_cpu_run") else {
        return;
    };
    let s = sample(
        13,
        10,
        9,
        &[
            "boundaries.bottom=fixed",
            "boundaries.left=fixed",
            "boundaries.right=fixed",
            "impact.f_max=0.7",
        ],
    );
    let (a, b) = (on_cpu(&s, &[80, 170]), on_gpu(&g, &s, &[80, 170]));
    agree(&g, "fixed faces", &a, &b);
    // The held sites' displacements stay 0 (trace item 4: the displacements at 170).
    let held: Vec<usize> = (0..s.lattice.n_particles())
        .filter(|&p| s.is_held(p))
        .collect();
    assert!(!held.is_empty());
    assert!(held.iter().all(|&p| a[4][3 * p..3 * p + 3] == [0, 0, 0]));
    // Free faces are a different run.
    let free = sample(13, 10, 9, &["impact.f_max=0.7"]);
    assert_ne!(on_cpu(&free, &[170])[0], a[4]);
}

#[test]
fn a_block_cut_by_a_pore_and_a_hole_on_the_gpu_is_the_cpu_run() {
    let Some(g) = gpu("a_block_cut_by_a_pore_and_a_hole_on_the_gpu_is_the_cpu_run") else {
        return;
    };
    let holes = r#"geometry.holes=[{"x": 6, "y": 5, "z": 3, "radius": 2.6}, {"x": 9, "y": 2, "radius": 1.5}]"#;
    let s = sample(13, 10, 9, &[holes, "impact.f_max=0.7"]);
    assert!(s.lattice.n_present() < s.lattice.n_particles());
    let (a, b) = (on_cpu(&s, &[80, 170]), on_gpu(&g, &s, &[80, 170]));
    agree(&g, "cut block", &a, &b);
    // The absent sites never move (trace item 4: the displacements at 170).
    let l = &s.lattice;
    assert!((0..l.n_particles())
        .filter(|&p| !l.is_present(p))
        .all(|p| a[4][3 * p..3 * p + 3] == [0, 0, 0]));
    assert_ne!(
        on_cpu(&sample(13, 10, 9, &["impact.f_max=0.7"]), &[170])[0],
        a[4]
    );
}

#[test]
fn a_pulse_on_a_side_face_on_the_gpu_is_the_cpu_run() {
    let Some(g) = gpu("a_pulse_on_a_side_face_on_the_gpu_is_the_cpu_run") else {
        return;
    };
    for edge in ["left", "right"] {
        let e = format!("impact.edge={edge}");
        let s = sample(
            11,
            12,
            10,
            &[&e, "impact.f_max=0.7", "impact.center=[5, 4]"],
        );
        let (a, b) = (on_cpu(&s, &[80, 170]), on_gpu(&g, &s, &[80, 170]));
        agree(&g, edge, &a, &b);
        // The work is done along x: a run whose pulse pushed along z would differ.
        assert!(f64::from_bits(a[7][3]) > 0.0, "{edge}: work done");
    }
}

#[test]
fn samples_of_different_blocks_are_refused_a_batch() {
    let Some(g) = gpu("samples_of_different_blocks_are_refused_a_batch") else {
        return;
    };
    let (a, b) = (sample(9, 8, 7, &[]), sample(9, 8, 7, &["impact.radius=3"]));
    assert_eq!(
        FccBatchKey::of(&a),
        FccBatchKey::of(&sample(9, 8, 7, &["seed=3"]))
    );
    assert_ne!(FccBatchKey::of(&a), FccBatchKey::of(&b));
    let e = GpuFccBatch::new(&g, &[&a, &b]).err().expect("refused");
    assert!(e.to_string().contains("replica 1"), "{e}");
}

#[test]
fn a_run_on_the_gpu_writes_the_cpu_runs_outputs() {
    let Some(g) = gpu("a_run_on_the_gpu_writes_the_cpu_runs_outputs") else {
        return;
    };
    use brittle::experiments::fcc_run::{run_fcc, FccOutputs};
    let c = RunConfig::from_json_with_overrides(
        None,
        &[
            "lattice.kind=fcc",
            "lattice.nx=10",
            "lattice.ny=9",
            "lattice.nz=8",
            "impact.radius=3",
            "impact.f_max=0.5",
            "run.steps=300",
            "run.observe_every=25",
        ]
        .map(String::from),
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("brittle-gpu-fcc-{}", std::process::id()));
    let out = FccOutputs {
        frames: vec![100, 300],
        exports: vec![brittle::outputs::export::Format::Xyz],
        threads: 1,
        sections: vec![],
        fields: vec![],
        gif: false,

        bonds: Default::default(),
    };
    let (a, b) = (dir.join("cpu"), dir.join("gpu"));
    let sc = run_fcc(&c, &out, None, &a, &mut |_| {}).unwrap();
    let sg = run_fcc(&c, &out, Some(&g), &b, &mut |_| {}).unwrap();
    assert_eq!(
        (sg.engine.engine.as_str(), sc.engine.engine.as_str()),
        ("gpu", "cpu")
    );
    assert!(sc.n_broken > 0);
    if !bitwise(&g) {
        // A run of its own (FMAs): the counts agree, the files are its own.
        let (a, b) = (sc.n_broken as f64, sg.n_broken as f64);
        assert!((a - b).abs() <= 0.05 * a, "N_d {a} vs {b}");
        let _ = std::fs::remove_dir_all(dir);
        return;
    }
    assert_eq!(sg.n_broken, sc.n_broken);
    assert_eq!(
        [
            sg.final_kinetic_j,
            sg.final_potential_j,
            sg.final_external_work_j
        ],
        [
            sc.final_kinetic_j,
            sc.final_potential_j,
            sc.final_external_work_j
        ]
    );
    for f in ["timeseries.csv", "trajectory.xyz", "crack.png"] {
        let read = |d: &std::path::Path| std::fs::read(d.join(f)).unwrap();
        assert!(read(&a) == read(&b), "{f} differs");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn an_fcc_study_on_the_gpu_keeps_the_cpu_records() {
    let Some(g) = gpu("an_fcc_study_on_the_gpu_keeps_the_cpu_records") else {
        return;
    };
    use brittle::experiments::runner::{run_study_records, StudyOptions};
    use brittle::experiments::study::Study;
    let study = Study::from_json(
        r#"{"base": {"lattice": {"kind": "fcc", "nx": 9, "ny": 8, "nz": 7},
                     "impact": {"f_max": 0.5, "radius": 3},
                     "run": {"steps": 250, "observe_every": 50}},
            "grid": {"microstructure.microcracks.fraction": [0.0, 0.04]},
            "seeds": 2, "seed": 5}"#,
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("brittle-gpu-fcc-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let cpu = run_study_records(&study, &dir.join("cpu"), &StudyOptions::cpu(2, None)).unwrap();
    let exact = bitwise(&g);
    let opts = StudyOptions {
        gpu: Some(std::sync::Arc::new(g)),
        ..StudyOptions::cpu(2, None)
    };
    // All four runs in one batch, then in batches of three and one: each batching keeps
    // the records of the first (the same device), which on lavapipe are the CPU's.
    let mut first: Option<Vec<_>> = None;
    for (name, batch) in [("gpu", 512), ("gpu3", 3)] {
        let opts = StudyOptions {
            gpu_batch: batch,
            ..opts.clone()
        };
        let on_gpu = run_study_records(&study, &dir.join(name), &opts).unwrap();
        assert_eq!(on_gpu.rows.len(), 4);
        let want = first.get_or_insert_with(|| on_gpu.rows.clone());
        assert_eq!(*want, on_gpu.rows, "in batches of {batch}");
        for (a, b) in cpu.rows.iter().zip(&on_gpu.rows) {
            assert_eq!((a.engine.as_str(), b.engine.as_str()), ("cpu", "gpu"));
            let mut b = b.clone();
            b.engine = a.engine.clone();
            if exact {
                assert_eq!(*a, b, "run {} in batches of {batch}", a.run);
            } else {
                let (x, y) = (a.n_broken as f64, b.n_broken as f64);
                assert!(
                    (x - y).abs() <= 0.05 * x + 2.0,
                    "run {}: N_d {x} vs {y}",
                    a.run
                );
            }
        }
    }
    assert!(cpu.rows.iter().any(|r| r.n_broken > 0));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_wave_tail_through_the_subnormal_range_is_the_same_run() {
    let Some(g) = gpu("a_wave_tail_through_the_subnormal_range_is_the_same_run") else {
        return;
    };
    // On a block this size the displacements ahead of the front pass through the f32
    // subnormal range after about 100 steps: the CPU engine's threads flush them (FTZ);
    // lavapipe keeps them unless the kernels flush each result as the CPU does.
    let s = sample(40, 40, 30, &["microstructure.microcracks.fraction=0.02"]);
    agree(
        &g,
        "subnormal tail",
        &on_cpu(&s, &[250]),
        &on_gpu(&g, &s, &[250]),
    );
}

/// A [`fcc_staged`] block with microcracks of seed `seed`.
fn staged(stages: &str, seed: u64) -> FccSample {
    let seed = format!("seed={seed}");
    fcc_staged(stages, &["microstructure.microcracks.fraction=0.03", &seed])
}

#[test]
fn tension_damping_and_stages_on_the_gpu_are_the_cpu_run() {
    let Some(g) = gpu("tension_damping_and_stages_on_the_gpu_are_the_cpu_run") else {
        return;
    };
    // A damped pull to failure along each axis (beside a pulse where the pull is in the
    // layers), over advances within and across submissions.
    for axis in ["z", "x", "y"] {
        let t = format!(r#"tension={{"axis": "{axis}", "strain_rate": 1e6}}"#);
        let f = format!("impact.f_max={}", if axis == "z" { 0.0 } else { 0.3 });
        let s = sample(11, 10, 9, &[&t, "run.damping=3e8", &f, "impact.radius=3"]);
        let chunks = [1, 70, 129];
        let a = on_cpu(&s, &chunks);
        agree(&g, &format!("tension {axis}"), &a, &on_gpu(&g, &s, &chunks));
        let last = &a[a.len() - 1];
        assert!(
            last[4] > 0 && f64::from_bits(last[6]) != 0.0,
            "{axis}: {last:?}"
        );
    }
    // An impact, a damped rest, a damped pull: the stage starts on the host; two seeds in
    // one batch (their grips start from where each block is).
    let stages = r#"[{"steps": 80, "impact": {"f_max": 0.5, "radius": 3}},
        {"steps": 40, "damping": 5e8},
        {"steps": 300, "tension": {"axis": "z", "strain_rate": 1e6}, "damping": 1e8}]"#;
    let samples = [staged(stages, 1), staged(stages, 2)];
    let chunks = [50, 70, 1, 299];
    let refs: Vec<&FccSample> = samples.iter().collect();
    let batch = on_gpu_batch(&g, &refs, &chunks);
    for (k, (s, b)) in samples.iter().zip(&batch).enumerate() {
        agree(&g, &format!("stages, replica {k}"), &on_cpu(s, &chunks), b);
    }
    assert_ne!(batch[0], batch[1], "two runs");
}

#[test]
fn spheres_on_the_gpu_are_the_cpu_run() {
    let Some(g) = gpu("spheres_on_the_gpu_are_the_cpu_run") else {
        return;
    };
    // A fast sphere at an angle breaking bonds, across a periodic seam, on a side face.
    let p =
        r#"projectile={"radius": 3, "density": 3800, "speed": 2500, "angle": 25, "x": 1, "y": 5}"#;
    let side = r#"projectile={"radius": 3, "density": 3800, "speed": 2500, "angle": 25, "edge": "left", "y": 4, "z": 3}"#;
    let wrap = ["boundaries.left=periodic", "boundaries.right=periodic"];
    let cases: [(&str, Vec<&str>); 3] = [
        ("alone", vec!["impact.f_max=0", p]),
        ("periodic", vec!["impact.f_max=0", p, wrap[0], wrap[1]]),
        ("side", vec!["impact.f_max=0", side]),
    ];
    for (name, o) in cases {
        let s = sample(12, 11, 8, &o);
        let chunks = [1, 40, 90];
        let a = on_cpu(&s, &chunks);
        agree(&g, name, &a, &on_gpu(&g, &s, &chunks));
        assert!(a[a.len() - 1][4] > 0, "{name}: bonds break");
    }
    // Strikes in stages, a second beside a pull, two seeds in one batch: each sphere
    // arrives and leaves on the host, its contacts cleared in the stage without one.
    let stages = strikes_in_stages();
    let samples = [staged(&stages, 3), staged(&stages, 4)];
    let chunks = [45, 50, 1, 144];
    let refs: Vec<&FccSample> = samples.iter().collect();
    let batch = on_gpu_batch(&g, &refs, &chunks);
    for (k, (s, b)) in samples.iter().zip(&batch).enumerate() {
        agree(
            &g,
            &format!("spheres in stages, replica {k}"),
            &on_cpu(s, &chunks),
            b,
        );
    }
}

#[test]
fn spheres_on_the_gpu_read_back_only_the_particles_near_them() {
    let Some(g) = gpu("spheres_on_the_gpu_read_back_only_the_particles_near_them") else {
        return;
    };
    // Blocks several times a sphere's box, where the near kernel lists the particles in
    // reach: the CPU run, whether the list holds them all or overflows (then every
    // displacement is read), alone and across a periodic seam.
    let p =
        r#"projectile={"radius": 3, "density": 3800, "speed": 2500, "angle": 25, "x": 1, "y": 5}"#;
    let wrap = ["boundaries.left=periodic", "boundaries.right=periodic"];
    for (name, o) in [
        ("alone", vec!["impact.f_max=0", p]),
        ("periodic", vec!["impact.f_max=0", p, wrap[0], wrap[1]]),
    ] {
        let s = sample(30, 28, 12, &o);
        let chunks = [1, 40, 90];
        let a = on_cpu(&s, &chunks);
        assert!(a[a.len() - 1][4] > 0, "{name}: bonds break");
        let u_bytes = 4 * 3 * 34 * 30 * 14;
        for (cap, listed) in [(usize::MAX, "all in reach"), (8, "8")] {
            let mut e = GpuFccBatch::new(&g, &[&s]).unwrap();
            e.sum_on_device(true);
            let full = e.near_capacity();
            assert!(full > 1000, "{name}: {full}");
            e.list_near_at_most(cap);
            let mut t = Trace::new();
            let mut read = Vec::new();
            for &n in &chunks {
                let before = g.ctx.bytes_read();
                e.advance(n).unwrap();
                read.push((g.ctx.bytes_read() - before) / n as u64);
                trace_replica(&mut e, 0, &mut t);
            }
            agree(&g, &format!("{name}, {listed} listed"), &a, &t);
            // Per step: the list (16 bytes a particle) and the loaded velocities, or, once
            // the box holds more than are listed, every displacement too.
            let step = read[2];
            if cap == 8 {
                assert!(step > u_bytes, "{name}: {step} bytes a step");
            } else {
                assert!(
                    step < u_bytes / 4,
                    "{name}: {step} bytes a step of {u_bytes}"
                );
            }
        }
    }
}

#[test]
fn the_loose_criteria_pass_the_gpu_run_and_catch_another_run() {
    // The criteria of adapters that fuse multiply-adds, checked where they can be: the
    // GPU's run passes them (on lavapipe it is the CPU's), a run with a 5% stronger pulse
    // does not.
    let s = sample(11, 10, 9, &["impact.f_max=0.6"]);
    let chunks = [60, 140];
    let a = on_cpu(&s, &chunks);
    assert!(!broken_set(&a[a.len() - 2]).is_empty(), "bonds break");
    let other = on_cpu(&sample(11, 10, 9, &["impact.f_max=0.63"]), &chunks);
    let caught = std::panic::catch_unwind(|| close("another run", &a, &other));
    assert!(caught.is_err(), "a different run must fail the criteria");
    let Some(g) = gpu("the_loose_criteria_pass_the_gpu_run_and_catch_another_run") else {
        return;
    };
    close("the gpu run", &a, &on_gpu(&g, &s, &chunks));
}

#[test]
fn a_microcrack_ensemble_on_the_gpu_has_the_cpus_mean() {
    let Some(g) = gpu("a_microcrack_ensemble_on_the_gpu_has_the_cpus_mean") else {
        return;
    };
    // Twelve seeds of 4% microcracks in one batch: the mean N_d within two standard
    // errors of the CPU ensemble's (as the 2D test asks of any adapter; on lavapipe each
    // run is the CPU's, so the means are equal).
    let samples: Vec<FccSample> = (0..12)
        .map(|k| {
            let seed = format!("seed={}", 100 + k);
            let o = [
                &seed,
                "microstructure.microcracks.fraction=0.04",
                "impact.f_max=0.45",
            ];
            sample(10, 9, 8, &o)
        })
        .collect();
    let chunks = [120, 120];
    let n_d = |t: &Trace| t[t.len() - 1][4] as f64;
    let cpu: Vec<f64> = samples.iter().map(|s| n_d(&on_cpu(s, &chunks))).collect();
    let refs: Vec<&FccSample> = samples.iter().collect();
    let gpu_runs: Vec<f64> = on_gpu_batch(&g, &refs, &chunks).iter().map(n_d).collect();
    let stats = |x: &[f64]| {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, (var / n).sqrt())
    };
    let ((mc, sc), (mg, sg)) = (stats(&cpu), stats(&gpu_runs));
    println!("N_d: cpu {mc:.1} +- {sc:.1}, gpu {mg:.1} +- {sg:.1}");
    assert!(sc > 0.0, "the seeds differ: {cpu:?}");
    assert!((mc - mg).abs() <= 2.0 * sc.hypot(sg), "{mc} vs {mg}");
    if bitwise(&g) {
        assert_eq!(cpu, gpu_runs);
    }
}
