//! A projectile on the FCC lattice (`projectile` with `lattice.kind = "fcc"`): a rigid
//! sphere that strikes layer 0 or the last layer through the 2D disc's contact law. Without
//! breaking, particles and sphere conserve momentum exactly and energy to the
//! integrator's accuracy; a fast sphere breaks bonds under it; one that goes through is an
//! error; what it cannot run beside is refused by name.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::sample_fcc::FccSample;
use common::fcc_sample;

fn sphere(speed: f64, extra: &[&str]) -> FccSample {
    let p = format!(
        r#"projectile={{"radius": 4, "density": 3800, "speed": {speed}, "angle": 20, "x": 8, "y": 7}}"#
    );
    let mut o = vec![
        "impact.f_max=0",
        "microstructure.microcracks.fraction=0",
        p.as_str(),
    ];
    o.extend_from_slice(extra);
    fcc_sample(16, 16, 12, &o)
}

#[test]
fn a_sphere_conserves_momentum_and_energy_with_the_block() {
    let s = sphere(400.0, &["run.breaking=false"]);
    let sp = s.projectile().unwrap();
    // It starts out of reach, aimed at [8, 7] r0 of layer 0 at 20 degrees from the normal.
    assert!(sp.start[2] < -(sp.radius + sp.reach));
    assert!(sp.velocity[2] > 0.0 && sp.velocity[0] > 0.0 && sp.velocity[1] == 0.0);
    let m = s.material.mass;
    let p0: [f64; 3] = sp.velocity.map(|v| sp.mass * v);
    let mut e = FccEngine::<f64>::new(&s);
    assert_eq!(e.step_kind(), "fused");
    let w = e.observe().unwrap().external_work;
    assert!(
        (w / sp.kinetic(sp.velocity) - 1.0).abs() < 1e-12,
        "its kinetic energy is work"
    );
    let (worst, touched) = strike(&mut e, m, sp.mass, p0, 30, "from above");
    println!("max |K + V - W| / W = {:.3e}", worst / w);
    assert!(touched, "the sphere touched the block");
    assert!(worst < 1e-3 * w, "{worst:e} of {w:e}");
    // It has given the block some of its energy and slowed down.
    let f = e.observe().unwrap().sphere.unwrap();
    assert!(f[5] < sp.velocity[2]);
}

#[test]
fn a_fast_sphere_breaks_bonds_under_it_and_one_too_fast_goes_through() {
    let s = sphere(1500.0, &[]);
    let mut e = FccEngine::<f32>::new(&s);
    e.advance(400);
    let o = e.observe().unwrap();
    assert!(o.broken.total > 20, "{} bonds broke", o.broken.total);
    // The broken bonds lie under the aim point, near layer 0.
    let l = &s.lattice;
    let states = e.break_steps();
    let broken: Vec<[f64; 3]> = (0..l.n_bonds())
        .filter(|&b| states[b] > 0 && states[b] != u32::MAX)
        .map(|b| l.site(l.bonds[b][0] as usize).map(|v| v / l.spacing))
        .collect();
    let mean_z = broken.iter().map(|x| x[2]).sum::<f64>() / broken.len() as f64;
    assert!(mean_z < 0.5 * l.extent()[2] / l.spacing, "{mean_z}");
    // A sphere far too fast for the time step goes through: an error naming the key.
    let s = sphere(60_000.0, &[]);
    let mut e = FccEngine::<f32>::new(&s);
    e.advance(200);
    let err = e.observe().unwrap_err().to_string();
    assert!(
        err.contains("projectile") && err.contains("went through"),
        "{err}"
    );
}

#[test]
fn a_sphere_is_refused_where_the_fcc_engine_cannot_run_it() {
    let err = |extra: &[&str]| {
        let mut o: Vec<String> = [
            "lattice.kind=fcc",
            "lattice.nx=10",
            "lattice.ny=10",
            "lattice.nz=6",
        ]
        .map(String::from)
        .to_vec();
        o.push(r#"projectile={"radius": 3, "mass": 1e-9, "speed": 300}"#.into());
        o.extend(extra.iter().map(|s| s.to_string()));
        brittle::RunConfig::from_json_with_overrides(None, &o)
            .and_then(|c| FccSample::check_plan(&c).and_then(|_| FccSample::build(&c)))
            .err()
            .map(|e| e.to_string())
    };
    assert_eq!(err(&[]), None);
    // A side face takes a strike at [y, z]; not where it wraps or the grips hold it.
    let left = r#"projectile={"radius": 3, "mass": 1e-9, "speed": 300, "edge": "left", "z": 2}"#;
    assert_eq!(err(&[left]), None);
    let wrapped = ["boundaries.left=periodic", "boundaries.right=periodic"];
    assert!(err(&[left, wrapped[0], wrapped[1]])
        .unwrap()
        .contains("boundaries.left"));
    let rows = r#"tension={"axis": "x", "strain_rate": 1e5}"#;
    assert!(err(&[left, rows]).unwrap().contains("projectile.edge"));
    let x_on_side =
        r#"projectile={"radius": 3, "mass": 1e-9, "speed": 300, "edge": "right", "x": 2}"#;
    assert!(err(&[x_on_side]).unwrap().contains("projectile.x"));
    let deep = r#"projectile={"radius": 3, "mass": 1e-9, "speed": 300, "edge": "right", "z": 40}"#;
    assert!(err(&[deep]).unwrap().contains("projectile.z"));
    let z_on_top = r#"projectile={"radius": 3, "mass": 1e-9, "speed": 300, "z": 2}"#;
    assert!(err(&[z_on_top]).unwrap().contains("projectile.z"));
    assert!(err(&["boundaries.top=fixed"])
        .unwrap()
        .contains("boundaries.top"));
    let far = r#"projectile={"radius": 3, "mass": 1e-9, "speed": 300, "x": 50}"#;
    assert!(err(&[far]).unwrap().contains("projectile.x"));
    // Beside a pull in the layers and damping it runs; grips on the struck face it refuses.
    let pull = r#"tension={"axis": "y", "strain_rate": 1e5}"#;
    assert_eq!(err(&[pull, "run.damping=1e8"]), None);
    let across = r#"tension={"axis": "z", "strain_rate": 1e5}"#;
    assert!(err(&[across]).unwrap().contains("projectile.edge"));
    // The GPU's kernels run it too (tests/gpu_fcc.rs).
    let c = brittle::RunConfig::from_json_with_overrides(
        None,
        &[
            "lattice.kind=fcc".into(),
            "lattice.nz=6".into(),
            r#"projectile={"radius": 3, "mass": 1e-9, "speed": 300}"#.into(),
        ],
    )
    .unwrap();
    let s = FccSample::build(&c).unwrap();
    assert!(brittle::engine::fcc::FccFused::<f32>::applies(&s));
    assert!(brittle::engine::fcc::FccFused::<f32>::kernels_apply(&s));
    assert!(brittle::experiments::fcc_study::runs_on_gpu(&c));
}

#[test]
fn a_run_with_a_sphere_writes_its_path() {
    let dir = common::run_with_exports(
        "fcc-projectile",
        &[
            "lattice.kind=fcc",
            "lattice.nx=12",
            "lattice.ny=12",
            "lattice.nz=8",
            "impact.f_max=0",
            r#"projectile={"radius": 3, "density": 3800, "speed": 800}"#,
            "run.steps=300",
            "run.observe_every=50",
        ],
    );
    let ts = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut lines = ts.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        head.iter()
            .position(|&c| c == name)
            .unwrap_or_else(|| panic!("{name}"))
    };
    let (z, vz) = (col("projectile_z_um"), col("projectile_vz_m_s"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 7);
    // It moves towards the block (+z), and the block slows it.
    assert!(rows[0][z] < 0.0 && rows[0][vz] == 800.0);
    assert!(rows[6][z] > rows[0][z] && rows[6][vz] < 800.0);
}

#[test]
fn a_sphere_on_the_seam_of_a_periodic_block_touches_both_sides() {
    // Aimed at x = 0: half the contact is across the seam, by the nearest image.
    let p = r#"projectile={"radius": 4, "density": 3800, "speed": 400, "x": 0, "y": 7}"#;
    let s = fcc_sample(
        16,
        16,
        10,
        &[
            "boundaries.left=periodic",
            "boundaries.right=periodic",
            "run.breaking=false",
            "microstructure.microcracks.fraction=0",
            "impact.f_max=0",
            p,
        ],
    );
    let mut e = FccEngine::<f64>::new(&s);
    e.advance(300);
    let o = e.observe().unwrap();
    let f = o.sphere.unwrap();
    let (u, l) = (e.displacements(), &s.lattice);
    let moved = |i: usize| (0..l.n_particles()).any(|q| l.ijk(q)[0] == i && u[q][2] > 1e-9);
    assert!(
        moved(0) && moved(l.nx - 1),
        "both sides of the seam are pushed"
    );
    // The block is mirror-symmetric about x = 0 across the seam, so the sphere coming in
    // straight bounces straight back (seeing one side only, it leaves at 52 m/s along x).
    assert!(f[5] < 0.0 && f[3].abs() < 1e-9 * f[5].abs(), "{f:?}");
    // Momentum is conserved as on a free block.
    let m = s.material.mass;
    let pz =
        e.velocities().iter().map(|v| m * v[2]).sum::<f64>() + s.projectile().unwrap().mass * f[5];
    let p0 = s.projectile().unwrap().mass * 400.0;
    assert!((pz / p0 - 1.0).abs() < 1e-9, "{pz:e} vs {p0:e}");
}

#[test]
fn a_sphere_striking_a_block_pulled_in_its_layers_keeps_the_balance() {
    // A plate under load struck from above: the grips' work and the sphere's kinetic
    // energy are the work done, K + V = W without breaking.
    let pull = r#"tension={"axis": "x", "strain_rate": 1e5}"#;
    let s = sphere(600.0, &["run.breaking=false", "precision=f64", pull]);
    assert!(s.any_tension() && s.projectile().is_some());
    let (drift, _, v) = common::fcc_balance(&s, 50, 12);
    assert!(drift < 1e-3, "{drift:e}");
    // The sphere pushed the block along +z beyond what the grips' field gives it.
    let vz: f64 = v.iter().map(|v| v[2]).sum();
    assert!(vz > 0.0, "{vz:e}");
}

#[test]
fn a_sphere_striking_a_side_face_conserves_momentum_and_energy() {
    for (edge, n) in [("left", 1.0), ("right", -1.0)] {
        let p = format!(
            r#"projectile={{"radius": 4, "density": 3800, "speed": 500, "angle": 20, "edge": "{edge}", "y": 7, "z": 6}}"#
        );
        let s = fcc_sample(
            14,
            16,
            12,
            &[
                "impact.f_max=0",
                "microstructure.microcracks.fraction=0",
                "run.breaking=false",
                "precision=f64",
                &p,
            ],
        );
        let sp = s.projectile().unwrap();
        // Into the block along x, tilted towards +y, from outside the face.
        assert!(n * sp.velocity[0] > 0.0 && sp.velocity[1] > 0.0 && sp.velocity[2] == 0.0);
        let p0 = sp.velocity.map(|v| sp.mass * v);
        let mut e = FccEngine::<f64>::new(&s);
        let w = e.observe().unwrap().external_work;
        let (worst, touched) = strike(&mut e, s.material.mass, sp.mass, p0, 25, edge);
        println!("{edge}: max |K + V - W| / W = {:.3e}", worst / w);
        assert!(touched, "{edge}: the sphere touched the block");
        assert!(worst < 1e-3 * w, "{edge}: {worst:e} of {w:e}");
        // The particles it pushed moved into the block.
        let u = e.displacements();
        let deepest = u.iter().map(|u| n * u[0]).fold(0.0, f64::max);
        assert!(deepest > 0.0);
    }
}

/// Advances a sphere's run `chunks` times 20 steps (particles of mass `m`, the sphere of
/// `mass`); after each, the particles' and the sphere's momentum must add up to the
/// sphere's at the start, `p0`, on every axis (to 1e-9 of its largest component).
/// Returns the largest `|K + V - W|` and whether the sphere touched the block.
fn strike(
    e: &mut FccEngine<'_, f64>,
    m: f64,
    mass: f64,
    p0: [f64; 3],
    chunks: usize,
    name: &str,
) -> (f64, bool) {
    let scale = p0.iter().fold(0f64, |a, p| a.max(p.abs()));
    let (mut worst, mut touched) = (0f64, false);
    for _ in 0..chunks {
        e.advance(20);
        let o = e.observe().unwrap();
        worst = worst.max((o.kinetic + o.potential - o.external_work).abs());
        let f = o.sphere.unwrap();
        touched |= f[6..].iter().any(|&x| x != 0.0);
        let v = e.velocities();
        for k in 0..3 {
            let total = v.iter().map(|v| m * v[k]).sum::<f64>() + mass * f[3 + k];
            assert!(
                (total - p0[k]).abs() < 1e-9 * scale,
                "{name}, component {k}: {total:e} vs {:e}",
                p0[k]
            );
        }
    }
    (worst, touched)
}
