//! Helpers shared by the tests that compare engines bit for bit.

use brittle::engine::State;
use brittle::{RunConfig, Sample};

/// The reference case with `key=value` overrides.
#[allow(dead_code)]
pub fn sample(overrides: &[&str]) -> Sample {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Sample::build(&RunConfig::from_json_with_overrides(None, &o).unwrap()).unwrap()
}

/// Every displacement and velocity as bits, for exact comparison.
#[allow(dead_code)]
pub fn bits(s: &State) -> Vec<u64> {
    [&s.ux, &s.uy, &s.vx, &s.vy]
        .iter()
        .flat_map(|v| v.iter().map(|x| x.to_bits()))
        .collect()
}

/// Small tension tests that break bonds within their steps, each with what it covers:
/// grips along y and x, damping, a hole and a crack, fixed edges, and stages (a pulse, a
/// damped relaxation, then tension from the reset velocities).
#[allow(dead_code)]
pub fn tension_samples() -> Vec<(&'static str, Sample)> {
    vec![
        (
            "tension across the rows, damped, a hole",
            sample(&[
                "lattice.nx=30",
                "lattice.ny=31",
                r#"geometry.holes=[{"x": 14, "y": 13, "radius": 3}]"#,
                r#"tension={"axis": "y", "strain_rate": 2e5}"#,
                "run.damping=1e9",
                "run.steps=500",
            ]),
        ),
        (
            "tension along the rows, a crack, fixed top",
            sample(&[
                "lattice.nx=33",
                "lattice.ny=28",
                r#"geometry.cracks=[{"x0": 16.2, "y0": -1, "x1": 16.2, "y1": 8}]"#,
                "boundaries.top=fixed",
                r#"tension={"axis": "x", "strain_rate": 2e5}"#,
                "run.steps=500",
            ]),
        ),
        (
            "stages: a pulse, a damped relaxation, tension",
            sample(&[
                "lattice.nx=30",
                "lattice.ny=31",
                r#"stages=[{"steps": 400, "impact": {"f_max": 0.6, "width": 8}},
                           {"steps": 150, "damping": 2e8},
                           {"steps": 700, "tension": {"strain_rate": 2e5}, "damping": 1e8}]"#,
            ]),
        ),
    ]
}

/// Samples that use every part of the geometry, boundary and load options (MODEL.md
/// section 8) the engines handle: holes, a crack, a mask, periodic rows, fixed edges, and
/// pulses on three edges with rectangular and tabulated profiles. Every one breaks bonds.
#[allow(dead_code)]
pub fn shaped_samples() -> Vec<(&'static str, Sample)> {
    let mask = std::env::temp_dir().join(format!("brittle-mask-{}.png", std::process::id()));
    // Dark everywhere but a bright notch at the right end of the middle rows.
    let img = image::GrayImage::from_fn(80, 80, |x, y| {
        image::Luma([if x > 60 && (35..45).contains(&y) {
            255
        } else {
            0
        }])
    });
    img.save(&mask).unwrap();
    let mask_set = format!("geometry.mask={}", mask.display());
    let out = vec![
        (
            "periodic rows, a hole, a crack, fixed bottom, rectangle near the seam",
            sample(&[
                "lattice.nx=40",
                "lattice.ny=41",
                r#"geometry.holes=[{"x": 20, "y": 17, "radius": 4}]"#,
                r#"geometry.cracks=[{"x0": 5, "y0": 26, "x1": 15, "y1": 27}]"#,
                "boundaries.left=periodic",
                "boundaries.right=periodic",
                "boundaries.bottom=fixed",
                "impact.profile=rectangle",
                "impact.width=12",
                "impact.center=5.5",
                "impact.f_max=0.5",
                "impact.rise_steps=150",
                "impact.fall_steps=150",
                "run.steps=700",
            ]),
        ),
        (
            "a mask, fixed top and right, a tabulated pulse on the left edge",
            sample(&[
                "lattice.nx=36",
                "lattice.ny=45",
                &mask_set,
                "boundaries.top=fixed",
                "boundaries.right=fixed",
                "impact.edge=left",
                "impact.width=14",
                "impact.profile=[[0, 0], [20, 1.2], [30, 0.6], [45, 0]]",
                "run.steps=700",
            ]),
        ),
        (
            "a triangle on the bottom edge, fixed left, a hole",
            sample(&[
                "lattice.nx=44",
                "lattice.ny=37",
                r#"geometry.holes=[{"x": 30, "y": 12, "radius": 3.5}]"#,
                "boundaries.left=fixed",
                "impact.edge=bottom",
                "impact.width=10",
                "impact.f_max=0.8",
                "run.steps=600",
            ]),
        ),
    ];
    std::fs::remove_file(&mask).unwrap();
    out
}

/// Time (in steps, interpolated) of the peak of `v` sampled every step (a wave front
/// passing a probe).
#[allow(dead_code)]
pub fn peak_time(v: &[f64]) -> f64 {
    let (i, _) = v
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap();
    assert!(i > 0 && i + 1 < v.len(), "peak at the edge of the record");
    let (a, b, c) = (v[i - 1], v[i], v[i + 1]);
    i as f64 + 0.5 * (a - c) / (a - 2.0 * b + c)
}

#[allow(dead_code)]
/// Points wgpu at Vulkan and Mesa at a private runtime folder, once per process.
pub fn setup_env() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("WGPU_BACKEND").is_none() {
            std::env::set_var("WGPU_BACKEND", "vulkan");
        }
        if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
            let dir = std::env::temp_dir().join(format!("brittle-xdg-{}", std::process::id()));
            let _ = std::fs::create_dir_all(&dir);
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
            }
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    });
}

/// The GPU, or `None` (test skipped, saying so) when there is no adapter and none is
/// required: with none, it fails where `CI` or `BRITTLE_REQUIRE_GPU=1` is set.
#[allow(dead_code)]
pub fn gpu(test: &str) -> Option<brittle::engine::gpu::Gpu> {
    setup_env();
    if brittle::engine::gpu::list_adapters().is_empty() {
        let required = std::env::var_os("CI").is_some()
            || std::env::var("BRITTLE_REQUIRE_GPU").as_deref() == Ok("1");
        assert!(
            !required,
            "{test}: no GPU adapter found, and CI or BRITTLE_REQUIRE_GPU=1 requires one"
        );
        println!("{test}: SKIPPED (no adapter)");
        return None;
    }
    Some(
        brittle::engine::gpu::Gpu::new(None)
            .expect("an adapter was listed, so the GPU engine must open"),
    )
}

/// The config of an fcc block `nx x ny x nz` of the 3D `al2o3` with `key=value`
/// overrides `extra`.
#[allow(dead_code)]
pub fn fcc_config(nx: usize, ny: usize, nz: usize, extra: &[&str]) -> RunConfig {
    let mut o: Vec<String> = vec![
        "lattice.kind=fcc".into(),
        format!("lattice.nx={nx}"),
        format!("lattice.ny={ny}"),
        format!("lattice.nz={nz}"),
    ];
    o.extend(extra.iter().map(|s| s.to_string()));
    RunConfig::from_json_with_overrides(None, &o).unwrap()
}

/// An fcc block `nx x ny x nz` of the 3D `al2o3`: the pulse (0.5 N) on a disc of radius
/// 4 r0, 3% microcracks, and `key=value` overrides `extra`.
#[allow(dead_code)]
pub fn fcc_sample(
    nx: usize,
    ny: usize,
    nz: usize,
    extra: &[&str],
) -> brittle::sample_fcc::FccSample {
    let mut o = vec![
        "impact.radius=4",
        "impact.f_max=0.5",
        "microstructure.microcracks.fraction=0.03",
    ];
    o.extend_from_slice(extra);
    brittle::sample_fcc::FccSample::build(&fcc_config(nx, ny, nz, &o)).unwrap()
}

/// A 10 x 10 x 9 fcc block of the 3D `al2o3` run in `stages` (a JSON list), with
/// `key=value` overrides `extra`.
#[allow(dead_code)]
pub fn fcc_staged(stages: &str, extra: &[&str]) -> brittle::sample_fcc::FccSample {
    let stages = format!("stages={stages}");
    let mut o = vec![stages.as_str()];
    o.extend_from_slice(extra);
    brittle::sample_fcc::FccSample::build(&fcc_config(10, 10, 9, &o)).unwrap()
}

/// Stages of a [`fcc_staged`] block: a sphere strikes, a damped rest, a second sphere
/// arrives at the moving block beside a pull along x.
#[allow(dead_code)]
pub fn strikes_in_stages() -> String {
    let sphere = |x: u32| {
        format!(
            r#""projectile": {{"radius": 3, "density": 3800, "speed": 2000, "x": {x}, "y": 5}}"#
        )
    };
    format!(
        r#"[{{"steps": 60, {}}}, {{"steps": 30, "damping": 5e8}},
        {{"steps": 150, "tension": {{"axis": "x", "strain_rate": 1e6}}, {}}}]"#,
        sphere(4),
        sphere(7)
    )
}

/// The f64 FCC run of `s` advanced `chunks` times `chunk` steps: the largest
/// `|K + V - W|` over the observations after each, over the last work `W` (which must be
/// positive), and the final displacements and velocities.
#[allow(dead_code)]
pub fn fcc_balance(
    s: &brittle::sample_fcc::FccSample,
    chunk: u32,
    chunks: usize,
) -> (f64, Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let mut e = brittle::engine::fcc::FccEngine::<f64>::new(s);
    let (mut worst, mut work) = (0f64, 0.0);
    for _ in 0..chunks {
        e.advance(chunk);
        let o = e.observe().unwrap();
        worst = worst.max((o.kinetic + o.potential - o.external_work).abs());
        work = o.external_work;
    }
    assert!(work > 0.0, "the load does work");
    println!("max |K + V - W| / W = {:.3e}", worst / work);
    (worst / work, e.displacements(), e.velocities())
}

/// Runs `brittle run` into a fresh temporary directory named for `name`, with every
/// export and `--set` for each of `set`; panics with its stderr if it fails. Returns the
/// directory.
#[allow(dead_code)]
pub fn run_with_exports(name: &str, set: &[&str]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("brittle-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut args = vec![
        "run",
        "--out",
        dir.to_str().unwrap(),
        "--export",
        "xyz,dump,data,vtk",
    ];
    for s in set {
        args.extend(["--set", s]);
    }
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_brittle"))
        .args(&args)
        .output()
        .expect("brittle runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    dir
}

/// Three strikes: a fast disc at an angle that breaks bonds, a lighter one elsewhere,
/// then one on the left face while the grips pull the struck sample across the rows.
#[allow(dead_code)]
pub fn projectile_stages() -> Sample {
    sample(&[
        "lattice.nx=50",
        "lattice.ny=41",
        r#"stages=[{"steps": 500, "projectile": {"radius": 5, "density": 7800, "speed": 600, "angle": 25, "x": 20}},
                   {"steps": 300, "projectile": {"radius": 4, "mass": 1e-9, "speed": 300, "x": 35}},
                   {"steps": 300, "tension": {"strain_rate": 1e5},
                    "projectile": {"radius": 3, "mass": 5e-10, "speed": 400, "edge": "left", "y": 20}}]"#,
    ])
}

/// The bonds broken during a run (not pre-broken), from their break states.
#[allow(dead_code)]
pub fn broken_set(b: &[u32]) -> std::collections::HashSet<usize> {
    use brittle::engine::{INTACT, PREBROKEN};
    b.iter()
        .enumerate()
        .filter(|(_, &s)| s != INTACT && s != PREBROKEN)
        .map(|(i, _)| i)
        .collect()
}

/// Pulses on three patches, one stage each, breaking bonds: the top one cut while it
/// pushes, one on the bottom, then one on the left face while the grips pull across the
/// rows (the velocity reset and the change of patch at one step).
#[allow(dead_code)]
pub fn patch_stages() -> Sample {
    sample(&[
        "lattice.nx=40",
        "lattice.ny=31",
        r#"stages=[{"steps": 200, "impact": {"f_max": 0.6, "width": 8, "center": 12}},
                   {"steps": 300, "impact": {"f_max": 0.5, "width": 6, "edge": "bottom", "rise_steps": 80, "fall_steps": 80}},
                   {"steps": 300, "impact": {"f_max": 0.4, "width": 5, "edge": "left", "center": 12, "rise_steps": 60, "fall_steps": 60},
                    "tension": {"strain_rate": 1e5}}]"#,
    ])
}

/// Runs `brittle run --engine gpu --adapter llvmpipe` with `set` (`KEY=VALUE`s) under
/// `BRITTLE_MEMORY_LIMIT=limit` and asserts that it is refused: a non-zero exit, stderr
/// naming the software adapter, `lattice` and every word of `says`, and no result
/// written. Skipped without an adapter, or where it is not lavapipe (the check is for
/// software adapters).
#[allow(dead_code)]
pub fn refused_past_memory(name: &str, set: &[&str], limit: &str, says: &[&str]) {
    let Some(g) = gpu(name) else {
        return;
    };
    if !g.adapter_name().contains("llvmpipe") {
        println!(
            "{name}: SKIPPED (the check is for software adapters; this one is {:?})",
            g.adapter_name()
        );
        return;
    }
    let out = std::env::temp_dir().join(format!("brittle-{name}-{}", std::process::id()));
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_brittle"));
    cmd.args(["run", "--engine", "gpu", "--adapter", "llvmpipe"]);
    for kv in set {
        cmd.args(["--set", kv]);
    }
    let run = cmd
        .arg("--out")
        .arg(&out)
        .env("BRITTLE_MEMORY_LIMIT", limit)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "{err}");
    assert!(
        err.contains("software adapter") && err.contains("`lattice`"),
        "{err}"
    );
    for w in says {
        assert!(err.contains(w), "{w}: {err}");
    }
    assert!(!out.join("timeseries.csv").exists());
    let _ = std::fs::remove_dir_all(&out);
}
