//! The `brittle` binary as a user runs it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn brittle(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_brittle"))
        .args(args)
        .output()
        .expect("brittle runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const SMALL: [&str; 6] = [
    "--set",
    "lattice.nx=30",
    "--set",
    "lattice.ny=30",
    "--set",
    "run.steps=400",
];

fn run_small(out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", "--out", out.to_str().unwrap()];
    args.extend(SMALL);
    // The pulse height unless `extra` gives one (a key given twice is refused).
    if !extra.iter().any(|a| a.starts_with("impact.f_max=")) {
        args.extend(["--set", "impact.f_max=0.75"]);
    }
    args.extend(extra);
    brittle(&args)
}

#[test]
fn a_small_run_writes_every_output() {
    let out = tmp("ok");
    let o = run_small(&out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Not a terminal: no progress bar, nothing on stderr.
    assert!(o.stderr.is_empty(), "stderr: {}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "n_particles",
        "n_bonds",
        "n_prebroken",
        "n_broken",
        "n_broken_total",
        "n_broken_matrix",
        "n_broken_gb",
        "first_break_step",
        "engine",
        "precision",
        "wall_seconds",
        "version",
        "config",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(summary["n_particles"], 900);
    assert_eq!(summary["config"]["lattice"]["nx"], 30);
    assert_eq!(summary["config"]["impact"]["f_max"], 0.75);
    let n_bonds = summary["n_bonds"].as_u64().unwrap() as usize;
    let n_broken = summary["n_broken"].as_u64().unwrap() as usize;
    assert!(
        n_broken > 0,
        "F_max 0.75 N breaks bonds on a 30 x 30 sample"
    );
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = ts.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "step",
        "n_broken",
        "n_broken_matrix",
        "n_broken_gb",
        "n_broken_0",
        "n_broken_p60",
        "n_broken_m60",
        "kinetic_j",
        "potential_j",
        "external_work_j",
    ] {
        assert!(header.contains(&col), "timeseries lacks {col}");
    }
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 400 / 10 + 1);
    let last_n: usize = rows
        .last()
        .unwrap()
        .split(',')
        .nth(2)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(last_n, n_broken);
    let bonds = std::fs::read_to_string(out.join("bonds.csv")).unwrap();
    assert_eq!(bonds.lines().count(), n_bonds + 1);
    let with_step = bonds.lines().skip(1).filter(|l| !l.ends_with(',')).count();
    assert_eq!(with_step, n_broken);
    let img = image::open(out.join("crack.png")).unwrap();
    assert!(img.width() > 200 && img.height() > 200);
}

#[test]
fn the_same_config_and_seed_give_identical_files() {
    let (a, b) = (tmp("rep-a"), tmp("rep-b"));
    let extra = [
        "--set",
        "microstructure.microcracks.fraction=0.03",
        "--set",
        "seed=11",
    ];
    assert!(run_small(&a, &extra).status.success());
    assert!(run_small(&b, &extra).status.success());
    for f in ["bonds.csv", "timeseries.csv", "crack.png"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

#[test]
fn bad_input_names_the_key_exits_2_and_leaves_no_result() {
    let cases: &[(&str, &str)] = &[
        ("lattice.nw=3", "lattice.nw"),
        ("lattice.nz=3", "lattice.nz"),
        ("impact.f_max=-0.1", "impact.f_max"),
        ("impact.f_max=\"NaN\"", "impact.f_max"),
        ("impact.f_max=true", "impact.f_max"),
        ("material.rc=0.9e-5", "material.rc"),
        ("impact.width=31", "impact.width"),
        ("run.dt=1e-9", "run.dt"),
        ("lattice.nx=1", "lattice.nx"),
        ("run.steps=0", "run.steps"),
        ("precision=f16", "precision"),
    ];
    for (set, key) in cases {
        let out = tmp("bad");
        let o = run_small(&out, &["--set", set]);
        assert_eq!(o.status.code(), Some(2), "{set}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(key),
            "{set}: error does not name {key}: {}",
            stderr(&o)
        );
        assert!(!out.join("summary.json").exists(), "{set} left a summary");
    }
    let o = brittle(&["run", "--config", "/nonexistent/brittle.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent/brittle.json"));
}

#[test]
fn config_file_and_overrides_combine() {
    let dir = tmp("cfg");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("c.json");
    std::fs::write(
        &cfg,
        r#"{"lattice": {"nx": 24, "ny": 20}, "run": {"steps": 200}, "impact": {"width": 4}}"#,
    )
    .unwrap();
    let out = dir.join("out");
    let o = brittle(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--set",
        "run.observe_every=50",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["n_particles"], 480);
    assert_eq!(s["config"]["impact"]["width"], 4);
    assert_eq!(s["config"]["run"]["observe_every"], 50);
}

#[test]
fn a_run_that_goes_non_finite_stops_with_the_step_and_no_result() {
    let out = tmp("nan");
    // A force that overflows f32 velocities within a few steps.
    let o = run_small(&out, &["--set", "impact.f_max=1e37"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("non-finite") && stderr(&o).contains("step"),
        "{}",
        stderr(&o)
    );
    assert!(!out.join("summary.json").exists());
}

#[test]
fn a_failed_run_removes_an_earlier_finished_marker() {
    let out = tmp("stale");
    assert!(run_small(&out, &[]).status.success());
    assert!(out.join("summary.json").exists());
    let o = run_small(&out, &["--set", "impact.f_max=1e37"]);
    assert!(!o.status.success());
    assert!(
        !out.join("summary.json").exists(),
        "the old summary would pass for the failed run's"
    );
}

#[test]
fn engine_choice_without_an_adapter_is_an_error_or_a_fallback_never_a_panic() {
    // No Metal on this platform's CI: WGPU_BACKEND=metal leaves wgpu without adapters.
    if cfg!(target_os = "macos") {
        return;
    }
    let out = tmp("nogpu");
    let run = |engine: &str| {
        Command::new(env!("CARGO_BIN_EXE_brittle"))
            .env("WGPU_BACKEND", "metal")
            .args(["run", "--engine", engine, "--out", out.to_str().unwrap()])
            .args(SMALL)
            .output()
            .unwrap()
    };
    let o = run("gpu");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no GPU adapter") && !stderr(&o).contains("panicked"),
        "{}",
        stderr(&o)
    );
    assert!(!out.join("summary.json").exists());
    let o = run("auto");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("running on the CPU engine"));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["engine"], "cpu");
    // The GPU engine is f32 only: f64 with --engine gpu names the key.
    let o = brittle(&[
        "run",
        "--engine",
        "gpu",
        "--set",
        "precision=f64",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("precision"));
}

#[test]
fn bench_replicas_are_checked_and_name_the_flag() {
    for v in ["0", "4097", "1,x", "16,,64", ""] {
        let o = brittle(&["bench", "--engine", "gpu", "--replicas", v]);
        assert_eq!(o.status.code(), Some(2), "{v:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("--replicas"), "{v:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"));
    }
    // 1..=4096 are accepted (the CPU rows run; the replica counts apply to GPU rows).
    let d = tmp("bench-replicas");
    std::fs::create_dir_all(&d).unwrap();
    let json = d.join("bench.json");
    let o = brittle(&[
        "bench",
        "--steps",
        "2",
        "--ensemble",
        "1",
        "--replicas",
        "1,4096",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    assert!(rows.iter().all(|r| r["steps"] == 2));
    // The step schedules side by side: wavefront, rows and passes, in f32 and f64.
    let schedules = v["schedules"].as_array().unwrap();
    let names: Vec<_> = schedules
        .iter()
        .map(|r| r["schedule"].as_str().unwrap())
        .collect();
    let three = ["wavefront", "rows", "passes"];
    assert_eq!(names, [three, three].concat());
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn bench_fcc_times_the_3d_engine_beside_the_2d_one() {
    let v = bench_json("bench-fcc", &["--fcc", "6", "--fcc-steps", "3"]);
    let rows = v["rows"].as_array().unwrap();
    let engines: Vec<_> = rows.iter().map(|r| r["engine"].as_str().unwrap()).collect();
    let (r, f, o) = ("cpu-fcc-reference", "cpu-fcc", "cpu-fcc-observed");
    assert_eq!(engines, ["cpu", r, f, o, f, o, r, f, o, f, o]);
    assert!(rows
        .iter()
        .all(|r| r["steps"] == 3 && r["particle_steps_per_second"].as_f64().unwrap() > 0.0));
    assert_eq!(brittle(&["bench", "--fcc", "1"]).status.code(), Some(2));
}

/// `brittle bench ARGS --json FILE`'s JSON (the run must succeed).
fn bench_json(name: &str, args: &[&str]) -> serde_json::Value {
    let d = tmp(name);
    std::fs::create_dir_all(&d).unwrap();
    let json = d.join("bench.json");
    let mut all = vec!["bench"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--json", json.to_str().unwrap()]);
    let o = brittle(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(d);
    v
}

#[test]
fn bench_scaling_times_setup_apart_on_one_thread_and_on_all() {
    let args = [
        "--scaling",
        "--sizes",
        "20,40",
        "--steps",
        "5",
        "--scaling-work",
        "1e4",
    ];
    let v = bench_json("bench-scaling", &args);
    let rows = v.as_array().unwrap();
    // 1e4 particle-steps a row: 20 x 21 particles x 5 steps run 5 times.
    assert_eq!(rows[0]["runs"], 5);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    // f32 and f64, one thread and (with more cores) one run on all and as many one-thread
    // runs side by side, for each size.
    assert_eq!(rows.len(), 2 * 2 * if cores > 1 { 3 } else { 1 });
    let beside: Vec<_> = rows.iter().filter(|r| r["at_once"] != 1).collect();
    assert_eq!(beside.len(), if cores > 1 { 4 } else { 0 });
    for r in &beside {
        assert_eq!(r["at_once"].as_u64(), Some(cores as u64), "{r}");
        assert_eq!(r["threads"].as_u64(), Some(cores as u64), "{r}");
    }
    for r in rows {
        let (steps, runs) = (r["steps"].as_f64().unwrap(), r["runs"].as_f64().unwrap());
        let runs = runs * r["at_once"].as_f64().unwrap();
        let (n, s) = (
            r["particles"].as_f64().unwrap(),
            r["seconds"].as_f64().unwrap(),
        );
        assert_eq!(steps, 5.0);
        assert!(r["setup_seconds"].as_f64().unwrap() >= 0.0);
        // The rate is over the stepping seconds alone.
        let rate = r["particle_steps_per_second"].as_f64().unwrap();
        assert!((rate * s / (n * steps * runs) - 1.0).abs() < 1e-9, "{r}");
    }
    let bad = brittle(&["bench", "--scaling", "--scaling-work", "0"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("--scaling-work"), "{}", stderr(&bad));
}

#[test]
fn kernel_times_need_a_gpu_engine() {
    let o = brittle(&["bench", "--kernel-times", "--steps", "2", "--ensemble", "1"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--kernel-times"), "{}", stderr(&o));
    // Refused before any CPU row is measured.
    assert!(!String::from_utf8_lossy(&o.stdout).contains("cpu    f32"));
}

#[test]
fn bonds_csv_lists_every_bond_or_the_broken_ones() {
    let count = |d: &Path| {
        let t = std::fs::read_to_string(d.join("bonds.csv")).unwrap();
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap())
                .unwrap();
        (t.lines().count() - 1, s)
    };
    let pulse = [
        "--set",
        "impact.f_max=1.5",
        "--set",
        "microstructure.microcracks.fraction=0.03",
    ];
    let all = tmp("bonds-all");
    assert!(run_small(&all, &pulse).status.success());
    let (n, s) = count(&all);
    assert_eq!(
        n as u64,
        s["n_bonds"].as_u64().unwrap(),
        "a small sample lists every bond"
    );
    let broken = tmp("bonds-broken");
    let mut args = pulse.to_vec();
    args.extend(["--bonds", "broken"]);
    assert!(run_small(&broken, &args).status.success());
    let (n, s) = count(&broken);
    assert!(s["n_broken"].as_u64().unwrap() > 0 && s["n_prebroken"].as_u64().unwrap() > 0);
    assert_eq!(n as u64, s["n_broken_total"].as_u64().unwrap());
    let o = run_small(&tmp("bonds-bad"), &["--bonds", "some"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--bonds"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(all);
    let _ = std::fs::remove_dir_all(broken);
}

#[test]
fn a_run_writes_its_fragments_and_frames_count_them() {
    let out = tmp("fragments");
    let o = run_small(&out, &["--frames", "0,400", "--set", "material=sic"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let text = std::fs::read_to_string(out.join("fragments.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("size,count"));
    let (mut particles, mut count, mut largest) = (0, 0, 0);
    for l in lines {
        let (s, c) = l.split_once(',').unwrap();
        let (s, c): (u64, u64) = (s.parse().unwrap(), c.parse().unwrap());
        particles += s * c;
        count += c;
        largest = s;
    }
    assert_eq!(particles, 900);
    assert_eq!(summary["n_fragments"], count);
    assert_eq!(summary["largest_fragment"], largest);
    assert_eq!(summary["material"]["name"], "sic");
    assert_eq!(summary["material_lattice"]["griffith"], "cleavage");
    assert!(out.join("fragments.png").exists() && out.join("fragments.svg").exists());
    // Per frame: one fragment before anything broke, the final count at the last step.
    let frames = std::fs::read_to_string(out.join("frames/fragments.csv")).unwrap();
    let rows: Vec<&str> = frames.lines().collect();
    assert_eq!(rows[0], "step,time_ns,n_fragments,largest_fragment");
    assert_eq!(rows[1], "0,0.0000,1,900");
    assert_eq!(rows[2], format!("400,40.0000,{count},{largest}"));
    // A new run into the same directory without frames leaves no stale frame table.
    assert!(run_small(&out, &[]).status.success());
    assert!(!out.join("frames/fragments.csv").exists());
    assert!(out.join("fragments.csv").exists());
}

#[test]
fn a_projectile_runs_on_the_gpu_engine_as_on_the_cpu() {
    // `auto` takes lavapipe when it is named, and so does `gpu`: the run's broken bonds
    // are the f32 CPU run's, to the byte.
    let vulkan = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_brittle"))
            .env("WGPU_BACKEND", "vulkan")
            .args(args)
            .output()
            .expect("brittle runs")
    };
    let listed = vulkan(&["info"]);
    if !String::from_utf8_lossy(&listed.stdout).contains("llvmpipe") {
        println!(
            "a_projectile_runs_on_the_gpu_engine_as_on_the_cpu: SKIPPED (no lavapipe adapter)"
        );
        return;
    }
    let out = tmp("gpu-projectile");
    let run = |engine: &'static str| {
        let dir = out.join(engine);
        let mut a = vec!["run", "--engine", engine, "--adapter", "llvmpipe"];
        a.extend(SMALL);
        a.extend([
            "--set",
            r#"projectile={"radius": 5, "density": 7800, "speed": 300}"#,
            "--set",
            "precision=f32",
            "--out",
            dir.to_str().unwrap(),
        ]);
        let o = vulkan(&a);
        assert!(o.status.success(), "{engine}: {}", stderr(&o));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let bonds = std::fs::read(dir.join("bonds.csv")).unwrap();
        (s, bonds)
    };
    let (cpu, cpu_bonds) = run("cpu");
    assert!(
        cpu["n_broken"].as_u64().unwrap() > 0,
        "the disc breaks bonds"
    );
    for engine in ["auto", "gpu"] {
        let (s, bonds) = run(engine);
        assert_eq!(s["engine"], "gpu", "{engine}");
        assert_eq!(bonds, cpu_bonds, "{engine}");
        assert_eq!(
            s["projectile_exit_speed"], cpu["projectile_exit_speed"],
            "{engine}"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_fcc_study_runs_one_run_with_its_pictures_and_draws_maps() {
    let d = tmp("fcc-study");
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("study.json");
    std::fs::write(
        &file,
        r#"{"base": {"lattice": {"kind": "fcc", "nx": 8, "ny": 8, "nz": 6},
                     "impact": {"f_max": 0.4, "radius": 3}, "run": {"steps": 200}},
            "grid": {"microstructure.microcracks.fraction": [0.0, 0.05]}, "seeds": 1}"#,
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let maps = d.join("maps");
    // The 2D pictures' options are refused on fcc, before anything runs.
    let o = brittle(&[
        "study",
        f,
        "--out",
        maps.to_str().unwrap(),
        "--maps",
        "--fields",
        "speed",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--fields"), "{}", stderr(&o));
    assert!(!maps.exists(), "nothing is written");
    let o = brittle(&["study", f, "--out", maps.to_str().unwrap(), "--maps"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for c in ["condition_0000", "condition_0001"] {
        let dir = maps.join("maps").join(c);
        for file in [
            "summary.json",
            "timeseries.csv",
            "crack.png",
            "crack_sections.png",
        ] {
            assert!(dir.join(file).exists(), "{c}/{file}");
        }
    }
    // The pictured run is the study's record of it.
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(maps.join("maps/condition_0001/summary.json")).unwrap(),
    )
    .unwrap();
    let runs = std::fs::read_to_string(maps.join("runs.jsonl")).unwrap();
    let record: serde_json::Value = runs
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .find(|r| r["condition"] == 1)
        .unwrap();
    assert_eq!(summary["n_broken"], record["n_broken"]);
    let one = d.join("one");
    let o = brittle(&["study", f, "--out", one.to_str().unwrap(), "--single", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(one.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["lattice_kind"], "fcc");
    assert!(summary["n_prebroken"].as_u64().unwrap() > 0);
    assert!(one.join("crack.png").exists() && one.join("crack_sections.png").exists());
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn an_fcc_run_takes_bonds_and_frames_and_refuses_the_2d_picture_options_by_name() {
    let d = tmp("fcc-run");
    let out = d.join("run");
    let base = [
        "run",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "lattice.kind=\"fcc\"",
        "--set",
        "lattice.nx=8",
        "--set",
        "lattice.ny=8",
        "--set",
        "lattice.nz=6",
        "--set",
        "impact.radius=3",
        "--set",
        "impact.f_max=0.5",
        "--set",
        "run.steps=200",
    ];
    for opt in [&["--color-by", "step"][..], &["--magnify", "10"]] {
        let o = brittle(&[&base[..], opt].concat());
        assert_eq!(o.status.code(), Some(2), "{opt:?}");
        assert!(stderr(&o).contains(opt[0]), "{}", stderr(&o));
        assert!(!out.exists(), "nothing is written");
    }
    let o = brittle(&[&base[..], &["--bonds", "broken", "--frames", "100"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let broken = summary["n_broken"].as_u64().unwrap();
    assert!(broken > 0);
    let rows = std::fs::read_to_string(out.join("bonds.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert_eq!(
        rows as u64, broken,
        "--bonds broken lists the broken bonds only"
    );
    assert!(out.join("frames/crack_000100.png").exists());
    let _ = std::fs::remove_dir_all(d);
}
