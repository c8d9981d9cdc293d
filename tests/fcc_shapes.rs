//! Shapes that remove sites on the FCC lattice (MODEL.md section 8 in 3D): `geometry.holes`
//! as cylinders through the layers or, with `z`, spherical pores, and `geometry.mask` as the
//! layers' cross-section. Absent sites hold no bond, take no load and never move; the
//! exports list only the particles that exist; energy is conserved on a cut block; the GPU
//! engine runs a cut block as the CPU engine does, to the bit.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::lattice::fcc::FccLattice;
use brittle::sample_fcc::FccSample;
use common::{fcc_balance, fcc_sample};

const PORE: &str = r#"geometry.holes=[{"x": 6, "y": 5, "z": 3.2, "radius": 2.6}, {"x": 2, "y": 7.5, "radius": 1.8}]"#;

/// Every pair of present sites at `r0`, by brute force over all pairs.
fn present_pairs(l: &FccLattice) -> Vec<[u32; 2]> {
    let x: Vec<[f64; 3]> = (0..l.n_particles()).map(|p| l.site(p)).collect();
    let mut pairs = Vec::new();
    for p in (0..x.len()).filter(|&p| l.is_present(p)) {
        for q in (p + 1..x.len()).filter(|&q| l.is_present(q)) {
            let d2: f64 = (0..3).map(|d| (x[q][d] - x[p][d]).powi(2)).sum();
            if (d2.sqrt() / l.spacing - 1.0).abs() < 1e-6 {
                pairs.push([p as u32, q as u32]);
            }
        }
    }
    pairs
}

#[test]
fn holes_and_pores_remove_the_sites_inside_and_their_bonds() {
    let s = fcc_sample(12, 11, 9, &[PORE]);
    let l = &s.lattice;
    let r0 = l.spacing;
    for p in 0..l.n_particles() {
        let x = l.site(p).map(|v| v / r0);
        let in_pore =
            (x[0] - 6.0).powi(2) + (x[1] - 5.0).powi(2) + (x[2] - 3.2).powi(2) < 2.6f64.powi(2);
        let in_cylinder = (x[0] - 2.0).powi(2) + (x[1] - 7.5).powi(2) < 1.8f64.powi(2);
        assert_eq!(
            l.is_present(p),
            !(in_pore || in_cylinder),
            "site {p} at {x:?}"
        );
    }
    let gone = l.n_particles() - l.n_present();
    // The pore's volume over a site's (r0^3 / sqrt 2), and the cylinder's share.
    let pore = 4.0 / 3.0 * std::f64::consts::PI * 2.6f64.powi(3) * 2f64.sqrt();
    println!("{gone} sites removed; a pore of about {pore:.0}");
    assert!(gone as f64 > pore);
    // The cylinder goes through every layer: the same count of sites in each.
    let per_layer = |k: usize| {
        (k * 132..(k + 1) * 132)
            .filter(|&p| {
                !l.is_present(p) && {
                    let x = l.site(p).map(|v| v / r0);
                    (x[0] - 2.0).powi(2) + (x[1] - 7.5).powi(2) < 1.8f64.powi(2)
                }
            })
            .count()
    };
    assert!(
        (0..9).all(|k| per_layer(k) >= 7),
        "{:?}",
        (0..9).map(per_layer).collect::<Vec<_>>()
    );
    // The bonds are the present pairs at r0, listed once.
    assert_eq!(l.bonds, present_pairs(l));
    assert_eq!(s.prebroken.len(), l.n_bonds());
    // No loaded particle is absent.
    assert!(s.loaded.iter().all(|&p| l.is_present(p as usize)));
}

#[test]
fn holes_across_the_seam_of_a_periodic_block_cut_both_sides() {
    // A pore and a cylinder centred on the seam (x = 0): with wrapping rows they cut the
    // sites within reach at their nearest image, so the far side loses its share too.
    let holes = r#"geometry.holes=[{"x": 0, "y": 5, "z": 3.2, "radius": 2.6}, {"x": 11.5, "y": 2, "radius": 1.8}]"#;
    let wrap = ["boundaries.left=periodic", "boundaries.right=periodic"];
    let s = fcc_sample(12, 11, 9, &[holes, wrap[0], wrap[1]]);
    let l = &s.lattice;
    let (r0, period) = (l.spacing, l.nx as f64);
    let near = |dx: f64| dx - period * (dx / period).round();
    let mut far_side = 0;
    for p in 0..l.n_particles() {
        let x = l.site(p).map(|v| v / r0);
        let pore =
            near(x[0]).powi(2) + (x[1] - 5.0).powi(2) + (x[2] - 3.2).powi(2) < 2.6f64.powi(2);
        let cyl = near(x[0] - 11.5).powi(2) + (x[1] - 2.0).powi(2) < 1.8f64.powi(2);
        assert_eq!(l.is_present(p), !(pore || cyl), "site {p} at {x:?}");
        far_side +=
            usize::from(pore && x[0] > period / 2.0) + usize::from(cyl && x[0] < period / 2.0);
    }
    assert!(
        far_side > 20,
        "both sides of the seam lose sites: {far_side}"
    );
    // Without wrapping the same holes cut one side only.
    let open = fcc_sample(12, 11, 9, &[holes]);
    assert!(open.lattice.n_present() > l.n_present());
}

#[test]
fn a_mask_is_the_cross_section_of_every_layer() {
    // An L shape: the left half, and the bottom third of the right half, dark.
    let dir = std::env::temp_dir().join(format!("brittle-fcc-mask-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("mask.png");
    let img = image::GrayImage::from_fn(40, 30, |x, y| {
        image::Luma([if x < 20 || y >= 20 { 0 } else { 255 }])
    });
    img.save(&path).unwrap();
    let mask = format!("geometry.mask={}", serde_json::json!(path));
    let s = fcc_sample(14, 12, 6, &[&mask, "impact.center=[3, 5]"]);
    let l = &s.lattice;
    let [ex, ey, _] = l.extent();
    for p in 0..l.n_particles() {
        let x = l.site(p);
        let (u, v) = (x[0] / ex * 40.0, x[1] / ey * 30.0);
        // Sites well inside either region (not on a pixel edge).
        if (u - 20.0).abs() > 0.5 && (v - 20.0).abs() > 0.5 {
            assert_eq!(l.is_present(p), u < 20.0 || v > 20.0, "site {p}");
        }
    }
    assert!(l.n_present() < l.n_particles() * 3 / 4 && l.n_present() > l.n_particles() / 2);
    assert_eq!(l.bonds, present_pairs(l));
}

#[test]
fn a_cut_block_conserves_energy_and_its_absent_sites_stay_at_rest() {
    let s = fcc_sample(
        14,
        14,
        10,
        &[
            PORE,
            "run.breaking=false",
            "microstructure.microcracks.fraction=0",
        ],
    );
    let (err, u, v) = fcc_balance(&s, 50, 10);
    assert!(err < 1e-4, "{err:e}");
    let absent: Vec<usize> = (0..u.len()).filter(|&p| !s.lattice.is_present(p)).collect();
    assert!(!absent.is_empty());
    assert!(absent.iter().all(|&p| u[p] == [0.0; 3] && v[p] == [0.0; 3]));
    // The wave reached the pore: present sites beside it move.
    let moved = (0..u.len()).filter(|&p| s.lattice.is_present(p) && u[p] != [0.0; 3]);
    assert!(moved.count() > s.lattice.n_present() / 2);
    // A tension test with damping and a later stage's start (the affine field, the
    // centre-of-mass velocity removed) leaves them at rest too.
    let staged = fcc_sample(
        12,
        11,
        9,
        &[
            PORE,
            "impact.f_max=0",
            r#"stages=[{"steps": 60, "damping": 1e9}, {"steps": 100, "tension": {"axis": "y", "strain_rate": 2e5}}]"#,
        ],
    );
    let mut e = FccEngine::<f64>::new(&staged);
    e.advance(160);
    let (u, v) = (e.displacements(), e.velocities());
    let l = &staged.lattice;
    for p in (0..u.len()).filter(|&p| !l.is_present(p)) {
        assert_eq!((u[p], v[p]), ([0.0; 3], [0.0; 3]), "site {p}");
    }
    assert!((0..u.len()).any(|p| l.is_present(p) && v[p][1] != 0.0));
}

fn refusal(extra: &[&str]) -> String {
    let mut all = vec![
        "lattice.kind=fcc".to_string(),
        "lattice.nx=8".into(),
        "lattice.ny=8".into(),
        "lattice.nz=4".into(),
    ];
    all.extend(extra.iter().map(|s| s.to_string()));
    brittle::RunConfig::from_json_with_overrides(None, &all)
        .and_then(|c| FccSample::check_plan(&c).and_then(|_| FccSample::build(&c)))
        .expect_err("refused")
        .to_string()
}

#[test]
fn shapes_that_leave_nothing_to_load_or_run_are_refused_by_name() {
    // The disc falls in a hole through the layers.
    let e = refusal(&[
        r#"geometry.holes=[{"x": 4, "y": 3.5, "radius": 3}]"#,
        "impact.radius=2",
    ]);
    assert!(
        e.contains("impact.radius") && e.contains("geometry.holes"),
        "{e}"
    );
    let e = refusal(&[r#"geometry.holes=[{"x": 4, "y": 4, "radius": 30}]"#]);
    assert!(
        e.contains("geometry.holes") && e.contains("at least 2"),
        "{e}"
    );
    // A pore's depth is for the fcc lattice only.
    let e = brittle::RunConfig::from_json_with_overrides(
        None,
        &[r#"geometry.holes=[{"x": 4, "y": 4, "z": 2, "radius": 3}]"#.into()],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("geometry.holes.0.z"), "{e}");
}

#[test]
fn the_exports_of_a_cut_block_list_only_its_particles() {
    let dir = common::run_with_exports(
        "fcc-shapes",
        &[
            "lattice.kind=fcc",
            "lattice.nx=12",
            "lattice.ny=11",
            "lattice.nz=9",
            "impact.radius=4",
            "impact.f_max=0.5",
            "run.steps=200",
            "run.observe_every=100",
            PORE,
        ],
    );
    let s = fcc_sample(12, 11, 9, &[PORE, "impact.f_max=0.5"]);
    let l = &s.lattice;
    let n = l.n_present();
    assert!(n < l.n_particles());
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&read("summary.json")).unwrap();
    assert_eq!(summary["n_particles"], n);
    assert_eq!(summary["n_bonds"], l.n_bonds());
    // Extended XYZ: n particles a frame, each id (column 11) a present site + 1.
    let xyz = read("trajectory.xyz");
    let lines: Vec<&str> = xyz.lines().collect();
    assert_eq!(lines[0].parse::<usize>().unwrap(), n);
    let ids: Vec<usize> = lines[2..n + 2]
        .iter()
        .map(|r| r.split_whitespace().nth(11).unwrap().parse().unwrap())
        .collect();
    assert_eq!(
        ids,
        l.present_list().iter().map(|p| p + 1).collect::<Vec<_>>()
    );
    assert!(read("trajectory.dump").contains(&format!("ITEM: NUMBER OF ATOMS\n{n}\n")));
    // The data file's bonds join atoms it lists.
    let data = read("data/sample_000200.data");
    assert!(data.contains(&format!("\n{n} atoms\n")), "{}", &data[..400]);
    let bonds = data.split("\nBonds\n\n").nth(1).unwrap();
    for row in bonds.lines().take(l.n_bonds()) {
        let c: Vec<usize> = row.split_whitespace().map(|v| v.parse().unwrap()).collect();
        assert!(l.is_present(c[2] - 1) && l.is_present(c[3] - 1), "{row}");
    }
    // The .vtu's points are the present particles; its lines join points that exist.
    let vtu = read("vtk/frame_000200.vtu");
    let piece = format!(
        "NumberOfPoints=\"{n}\" NumberOfCells=\"{}\"",
        l.n_bonds() + n
    );
    assert!(vtu.contains(&piece), "{piece}");
    let conn = vtu.split("Name=\"connectivity\"").nth(1).unwrap();
    let conn = &conn[conn.find('>').unwrap() + 1..conn.find("</DataArray>").unwrap()];
    let pts: Vec<usize> = conn
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(pts.len(), 2 * l.n_bonds() + n);
    assert_eq!(pts.iter().max(), Some(&(n - 1)));
}
