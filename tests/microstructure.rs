//! Microstructure end to end: microcracks, Potts grain growth, GB classes, maps, errors.

use brittle::engine::INTACT;
use brittle::experiments::ensemble::run_cpu;
use brittle::lattice::Lattice;
use brittle::microstructure::grains::{self, GrainMap};
use brittle::model::{bond_law, ClassKind};
use brittle::{RunConfig, Sample};

fn config(sets: &[&str]) -> RunConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    RunConfig::from_json_with_overrides(None, &sets).unwrap()
}

fn build_err(sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match RunConfig::from_json_with_overrides(None, &sets).and_then(|c| Sample::build(&c)) {
        Ok(_) => panic!("{sets:?} should be rejected"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn microcracks_exact_count_through_sample_build() {
    let a = Sample::build(&config(&[
        "microstructure.microcracks.fraction=0.03",
        "seed=5",
    ]))
    .unwrap();
    assert_eq!(a.microstructure.n_prebroken(), 897);
    let b = Sample::build(&config(&[
        "microstructure.microcracks.fraction=0.03",
        "seed=5",
    ]))
    .unwrap();
    assert_eq!(a.microstructure.prebroken, b.microstructure.prebroken);
    let c = Sample::build(&config(&[
        "microstructure.microcracks.fraction=0.03",
        "seed=6",
    ]))
    .unwrap();
    assert_ne!(a.microstructure.prebroken, c.microstructure.prebroken);
    assert_eq!(c.microstructure.n_prebroken(), 897);
}

/// Zero-temperature Potts normal grain growth: R ~ t^n with n near 1/2 (the mean area grows
/// about linearly in time; ASGS 1984 measured n = 0.41 on the triangular lattice).
#[test]
fn potts_growth_exponent() {
    let l = Lattice::new(200, 200, 1.0).unwrap();
    let mut hist = Vec::new();
    let t0 = std::time::Instant::now();
    let g = grains::grow(&l, 12.0, 64, 1, &mut |t, r| hist.push((t, r))).unwrap();
    let elapsed = t0.elapsed();
    // Fit log R vs log t over the scaling regime: from R = 3 r0 (several grain diameters
    // past the random start) to the end.
    let pts: Vec<(f64, f64)> = hist
        .iter()
        .filter(|&&(t, r)| t > 0.0 && r >= 3.0)
        .map(|&(t, r)| (t.ln(), r.ln()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let exponent = sxy / sxx;
    eprintln!(
        "Potts 200x200 Q=64: R {:.2} after {:.0} MCS ({} grains) in {elapsed:?}; fitted exponent {exponent:.3} over {} checks, t from {:.0} MCS",
        g.map.mean_radius(),
        g.mc_steps,
        g.map.n_grains,
        pts.len(),
        pts[0].0.exp()
    );
    assert!((0.35..=0.5).contains(&exponent), "exponent {exponent}");
}

#[test]
fn grown_radius_within_ten_percent_on_reference_lattice() {
    for r in [7.0, 15.0] {
        let s = Sample::build(&config(&[
            &format!("microstructure.grains.radius={r}"),
            "microstructure.grains.gb_energy_ratio=0.5",
        ]))
        .unwrap();
        let g = s.microstructure.grains.as_ref().unwrap();
        eprintln!(
            "R target {r}: reached {:.3}, {} grains, {} GB bonds, {:?} MCS, {:.3} s",
            g.radius, g.n_grains, g.n_gb_bonds, g.mc_steps, g.wall_seconds
        );
        assert!(
            (g.radius / r - 1.0).abs() < 0.1,
            "target {r}, reached {}",
            g.radius
        );
        assert_eq!(g.n_gb_bonds, s.microstructure.n_boundary_bonds());
        assert!(g.n_gb_bonds > 0);
        // GB bonds are exactly the bonds joining two grains, and have the GB class.
        let ids = s.microstructure.grain_of_particle.as_ref().unwrap();
        for (b, bond) in s.lattice.bonds.iter().enumerate() {
            let class = &s.microstructure.classes[s.microstructure.bond_class[b] as usize];
            let gb = ids[bond.p as usize] != ids[bond.q as usize];
            assert_eq!(class.kind == ClassKind::Boundary, gb);
            assert_eq!(class.name, if gb { "gb" } else { "matrix" });
        }
    }
}

#[test]
fn gb_class_follows_model_md() {
    let s = Sample::build(&config(&[
        "microstructure.grains.radius=5",
        "microstructure.grains.gb_energy_ratio=0.163",
    ]))
    .unwrap();
    let m = &s.material;
    let gb = s
        .microstructure
        .classes
        .iter()
        .find(|c| c.kind == ClassKind::Boundary)
        .unwrap();
    assert_eq!((gb.a, gb.r0), (m.a, m.r0));
    let phi_c = bond_law::potential(m.a, m.r0, m.rc);
    assert!((bond_law::potential(gb.a, gb.r0, gb.rc) / (0.163 * phi_c) - 1.0).abs() < 1e-9);
    let closed = m.r0 * (1.0 - (0.163 * phi_c / m.a).sqrt()).powf(-1.0 / 6.0);
    assert!((gb.rc - closed).abs() < 1e-15 * closed);
}

#[test]
fn gb_ratio_one_is_the_grain_free_lattice() {
    let plain = Sample::build(&config(&["run.steps=600"])).unwrap();
    let poly = Sample::build(&config(&[
        "run.steps=600",
        "microstructure.grains.radius=7",
        "microstructure.grains.gb_energy_ratio=1",
    ]))
    .unwrap();
    let gb = poly
        .microstructure
        .classes
        .iter()
        .find(|c| c.kind == ClassKind::Boundary)
        .unwrap();
    assert_eq!(gb.rc.to_bits(), plain.material.rc.to_bits());
    assert_eq!(poly.dt_critical, plain.dt_critical);
    let a = run_cpu(&plain, &mut |_| Ok(())).unwrap();
    let b = run_cpu(&poly, &mut |_| Ok(())).unwrap();
    let first = brittle::engine::first_break_step(&a.break_steps)
        .expect("the reference run breaks within 600 steps");
    assert!(first < 500, "first break at {first}");
    assert!(a.break_steps.iter().filter(|&&s| s != INTACT).count() > 10);
    assert_eq!(a.break_steps, b.break_steps);
    assert_eq!(
        a.observations.last().unwrap().kinetic,
        b.observations.last().unwrap().kinetic
    );
}

#[test]
fn written_maps_read_back_unchanged() {
    let dir = std::env::temp_dir().join(format!("brittle-grains-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let s = Sample::build(&config(&["microstructure.grains.radius=7", "seed=9"])).unwrap();
    brittle::outputs::grainmap::write_grains(&dir, &s).unwrap();
    let ids = s.microstructure.grain_of_particle.clone().unwrap();
    for file in ["grains.csv", "grains_map.png"] {
        let path = dir.join(file);
        let back = Sample::build(&config(&[
            &format!("microstructure.grains.map={}", path.display()),
            "seed=9",
        ]))
        .unwrap();
        assert_eq!(
            back.microstructure.grain_of_particle.as_ref().unwrap(),
            &ids,
            "{file}"
        );
        assert_eq!(
            back.microstructure.bond_class, s.microstructure.bond_class,
            "{file}"
        );
        let g = back.microstructure.grains.as_ref().unwrap();
        assert_eq!(
            g.n_grains,
            s.microstructure.grains.as_ref().unwrap().n_grains
        );
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("grains.json")).unwrap()).unwrap();
    for k in [
        "radius",
        "target_radius",
        "n_grains",
        "n_gb_bonds",
        "mc_steps",
        "mean_area",
        "seed",
    ] {
        assert!(!json[k].is_null(), "{k}");
    }
    // Seeds are strings in every file brittle writes (a u64 is not exact as a JSON float).
    assert_eq!(json["seed"], serde_json::Value::String("9".into()));
    assert!(std::fs::metadata(dir.join("grains.png")).unwrap().len() > 1000);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn png_map_from_a_drawn_image() {
    // A 2 x 2 checkerboard image of four colours gives four grains on any lattice.
    let l = Lattice::new(40, 31, 1e-5).unwrap();
    let img = image::RgbaImage::from_fn(64, 48, |x, y| {
        image::Rgba(match (x < 32, y < 24) {
            (true, true) => [255, 0, 0, 255],
            (false, true) => [0, 255, 0, 255],
            (true, false) => [0, 0, 255, 255],
            (false, false) => [255, 255, 0, 255],
        })
    });
    let m = GrainMap::from_image(&l, &img);
    assert_eq!(m.n_grains, 4);
    assert_eq!(m.ids[0], 0);
    assert_eq!(m.ids[l.n_particles() - 1], 3);
}

#[test]
fn two_phase_ceramic() {
    let text = r#"{
        "microstructure": {
            "grains": { "radius": 4, "gb_energy_ratio": 0.5 },
            "phases": [
                { "name": "alumina", "fraction": 0.7 },
                { "name": "zirconia", "fraction": 0.3, "a": 4.0e-6, "rc": 1.003e-5 }
            ],
            "interfaces": [ { "phases": ["zirconia", "alumina"], "energy_ratio": 0.25 } ]
        }
    }"#;
    let c = RunConfig::from_json_with_overrides(Some(text), &[]).unwrap();
    let s = Sample::build(&c).unwrap();
    let micro = &s.microstructure;
    let names: Vec<&str> = micro.classes.iter().map(|c| c.name.as_str()).collect();
    for n in ["alumina", "zirconia", "gb:alumina", "alumina/zirconia"] {
        assert!(names.contains(&n), "{names:?}");
    }
    let g = micro.grains.as_ref().unwrap();
    assert!(
        (g.area_fraction_per_phase[1] - 0.3).abs() < 0.05,
        "{:?}",
        g.area_fraction_per_phase
    );
    let iface = micro
        .classes
        .iter()
        .find(|c| c.name == "alumina/zirconia")
        .unwrap();
    let zr = micro.classes.iter().find(|c| c.name == "zirconia").unwrap();
    let al = micro.classes.iter().find(|c| c.name == "alumina").unwrap();
    assert_eq!(iface.a, 0.5 * (al.a + zr.a));
    let e_ref = al.break_energy().min(zr.break_energy());
    assert!((bond_law::potential(iface.a, iface.r0, iface.rc) / (0.25 * e_ref) - 1.0).abs() < 1e-9);
    let gbal = micro
        .classes
        .iter()
        .find(|c| c.name == "gb:alumina")
        .unwrap();
    assert!((gbal.break_energy() / (0.5 * al.break_energy()) - 1.0).abs() < 1e-9);
    assert!(micro.classes.len() <= 256);
    // The sample runs on the CPU engine.
    let mut c2 = c.clone();
    c2.run.steps = 50;
    run_cpu(&Sample::build(&c2).unwrap(), &mut |_| Ok(())).unwrap();
}

#[test]
fn bad_input_names_the_key() {
    let cases: &[(&[&str], &str)] = &[
        (&["microstructure.grains.radius=7", "microstructure.grains.gb_energy_ratio=0"], "microstructure.grains.gb_energy_ratio"),
        (&["microstructure.grains.radius=7", "microstructure.grains.gb_energy_ratio=1.01"], "microstructure.grains.gb_energy_ratio"),
        (&["microstructure.grains.radius=0.9"], "microstructure.grains.radius"),
        (&["microstructure.grains.radius=30"], "microstructure.grains.radius"),
        (&["microstructure.grains.radius=7", "microstructure.grains.q=8"], "microstructure.grains.q"),
        (&["microstructure.grains.map=/nonexistent/map.csv"], "microstructure.grains.map"),
        (&["microstructure.grains.map=/etc/hostname"], "microstructure.grains.map"),
        (&["microstructure.grains.radius=7", "microstructure.grains.map=a.csv"], "microstructure.grains"),
        (&["microstructure.phases=[{\"name\":\"a\",\"fraction\":1}]"], "microstructure.phases"),
        (
            &["microstructure.grains.radius=5", "microstructure.phases=[{\"name\":\"a\",\"fraction\":0.5},{\"name\":\"b\",\"fraction\":0.4}]"],
            "microstructure.phases",
        ),
        (
            &[
                "microstructure.grains.radius=5",
                "microstructure.phases=[{\"name\":\"a\",\"fraction\":1}]",
                "microstructure.interfaces=[{\"phases\":[\"a\",\"zz\"],\"energy_ratio\":0.5}]",
            ],
            "microstructure.interfaces[0].phases",
        ),
    ];
    for (sets, key) in cases {
        let e = build_err(sets);
        assert!(e.contains(&format!("`{key}")), "{sets:?}: {e}");
    }
    // A map of the wrong size.
    let dir = std::env::temp_dir().join(format!("brittle-badmap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("small.csv");
    std::fs::write(&p, "0,1\n1,1\n").unwrap();
    let e = build_err(&[&format!("microstructure.grains.map={}", p.display())]);
    assert!(
        e.contains("microstructure.grains.map") && e.contains("lattice.nx = 100"),
        "{e}"
    );
    let p = dir.join("bad.png");
    std::fs::write(&p, "not a png").unwrap();
    let e = build_err(&[&format!("microstructure.grains.map={}", p.display())]);
    assert!(
        e.contains("microstructure.grains.map") && e.contains("PNG"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn summary_reports_grains() {
    let s = Sample::build(&config(&["run.steps=20", "microstructure.grains.radius=7"])).unwrap();
    let rec = run_cpu(&s, &mut |_| Ok(())).unwrap();
    let sum = brittle::outputs::Summary::new(&s, &rec);
    assert!(sum.grain_radius.is_some() && sum.n_grains.is_some() && sum.n_gb_bonds.is_some());
    let plain = Sample::build(&config(&["run.steps=20"])).unwrap();
    let rec = run_cpu(&plain, &mut |_| Ok(())).unwrap();
    let v = serde_json::to_value(brittle::outputs::Summary::new(&plain, &rec)).unwrap();
    assert!(v["grain_radius"].is_null() && v["n_grains"].is_null() && v["n_gb_bonds"].is_null());
}

#[test]
fn grains_are_grown_before_holes_are_cut() {
    // A hole removes about 800 sites: before, each was a grain of its own (radius and
    // grain count off); now the grains are the whole lattice's, cut by the hole.
    let g = ["microstructure.grains.radius=7", "seed=5"];
    let hole = r#"geometry.holes=[{"x": 50, "y": 43, "radius": 16}]"#;
    let whole = Sample::build(&config(&g)).unwrap();
    let cut = Sample::build(&config(&[g[0], g[1], hole])).unwrap();
    assert!(cut.lattice.n_present() + 700 < cut.lattice.n_particles());
    let (a, b) = (
        whole.microstructure.grains.as_ref().unwrap(),
        cut.microstructure.grains.as_ref().unwrap(),
    );
    assert_eq!((a.n_grains, a.radius), (b.n_grains, b.radius));
    assert!((b.radius / 7.0 - 1.0).abs() < 0.1, "{}", b.radius);
    assert_eq!(
        whole.microstructure.grain_of_particle,
        cut.microstructure.grain_of_particle
    );
    // The cut sample's GB bonds are the whole one's that remain.
    let ids = cut.microstructure.grain_of_particle.as_ref().unwrap();
    for (k, bond) in cut.lattice.bonds.iter().enumerate() {
        let class = &cut.microstructure.classes[cut.microstructure.bond_class[k] as usize];
        let across = ids[bond.p as usize] != ids[bond.q as usize];
        assert_eq!(class.kind == ClassKind::Boundary, across, "bond {k}");
    }
}
