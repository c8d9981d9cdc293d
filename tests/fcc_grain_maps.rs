//! Grain maps from files on the FCC lattice (`microstructure.grains.map`): a PNG is the
//! layers' cross-section (columnar grains, as in an EB-PVD coating), a CSV gives `ny` rows
//! (every layer alike) or `nz x ny` rows (a 3D map); the grains are the connected sets of a
//! label, their boundary bonds take the boundary class. Grains are made on the whole block
//! before its shape is cut.

mod common;

use brittle::model::ClassKind;
use brittle::sample_fcc::FccSample;
use common::fcc_sample;
use std::path::PathBuf;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-fcc-map-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn map_key(path: &std::path::Path) -> String {
    format!("microstructure.grains.map={}", serde_json::json!(path))
}

/// The bonds of a boundary class.
fn boundary_bonds(s: &FccSample) -> Vec<usize> {
    (0..s.lattice.n_bonds())
        .filter(|&b| s.classes[s.bond_class[b] as usize].kind == ClassKind::Boundary)
        .collect()
}

#[test]
fn a_picture_gives_columnar_grains_through_every_layer() {
    // Left and right halves of two colours.
    let path = dir("png").join("halves.png");
    let img = image::RgbImage::from_fn(60, 40, |x, _| {
        image::Rgb(if x < 30 { [200, 40, 40] } else { [40, 40, 200] })
    });
    img.save(&path).unwrap();
    let s = fcc_sample(
        16,
        12,
        8,
        &[&map_key(&path), "microstructure.microcracks.fraction=0"],
    );
    let l = &s.lattice;
    let g = s.grains.as_ref().expect("grains from the map");
    assert_eq!(g.n_grains, 2);
    let half = l.extent()[0] / 2.0;
    let left = g.ids[0];
    for p in 0..l.n_particles() {
        assert_eq!(g.ids[p] == left, l.site(p)[0] < half, "site {p}");
    }
    // The boundary bonds are exactly those across the plane x = half.
    let across: Vec<usize> = (0..l.n_bonds())
        .filter(|&b| {
            let [p, q] = l.bonds[b];
            (l.site(p as usize)[0] < half) != (l.site(q as usize)[0] < half)
        })
        .collect();
    assert!(!across.is_empty());
    assert_eq!(boundary_bonds(&s), across);
}

#[test]
fn a_csv_of_every_layer_gives_a_3d_map_and_of_one_layer_repeats_it() {
    let (nx, ny, nz) = (8, 6, 6);
    let d = dir("csv");
    // 3D: layers 0-2 are grain 7, layers 3-5 grain 9.
    let mut text = String::from("# a 3D map: layer 0's rows first\n");
    for k in 0..nz {
        for _ in 0..ny {
            let id = if k < 3 { 7 } else { 9 };
            text += &vec![id.to_string(); nx].join(",");
            text.push('\n');
        }
        text.push('\n');
    }
    let path = d.join("layers.csv");
    std::fs::write(&path, text).unwrap();
    let s = fcc_sample(
        nx,
        ny,
        nz,
        &[&map_key(&path), "microstructure.microcracks.fraction=0"],
    );
    let l = &s.lattice;
    let g = s.grains.as_ref().unwrap();
    assert_eq!(g.n_grains, 2);
    let layer = |p: u32| l.ijk(p as usize)[2];
    let between: Vec<usize> = (0..l.n_bonds())
        .filter(|&b| {
            let [p, q] = l.bonds[b];
            (layer(p) < 3) != (layer(q) < 3)
        })
        .collect();
    // Every site of layer 2 bonds to 3 of layer 3 (fewer at the block's edges).
    assert!(between.len() > 2 * nx * ny && between.len() <= 3 * nx * ny);
    assert_eq!(boundary_bonds(&s), between);
    // One layer's rows (a vertical stripe) apply to every layer: columnar grains.
    let mut one = String::new();
    for _ in 0..ny {
        let row: Vec<&str> = (0..nx).map(|i| if i < 4 { "1" } else { "2" }).collect();
        one += &(row.join(" ") + "\n");
    }
    let path = d.join("one.csv");
    std::fs::write(&path, one).unwrap();
    let s = fcc_sample(nx, ny, nz, &[&map_key(&path)]);
    let g = s.grains.as_ref().unwrap();
    assert_eq!(g.n_grains, 2);
    for p in 0..s.lattice.n_particles() {
        assert_eq!(
            g.ids[p],
            g.ids[0] ^ (s.lattice.ijk(p)[0] >= 4) as u32,
            "site {p}"
        );
    }
    // Any other row count is refused, naming the key and both allowed counts.
    std::fs::write(&path, "1,1,1,1,2,2,2,2\n".repeat(ny + 1)).unwrap();
    let c = brittle::RunConfig::from_json_with_overrides(
        None,
        &[
            "lattice.kind=fcc".into(),
            format!("lattice.nx={nx}"),
            format!("lattice.ny={ny}"),
            format!("lattice.nz={nz}"),
            map_key(&path),
        ],
    )
    .unwrap();
    let e = FccSample::check_plan(&c).unwrap_err().to_string();
    assert!(
        e.contains("microstructure.grains.map") && e.contains("6 rows") && e.contains("36 rows"),
        "{e}"
    );
}

#[test]
fn grains_are_made_before_the_shape_is_cut() {
    let pore = r#"geometry.holes=[{"x": 7, "y": 6, "z": 4, "radius": 3}]"#;
    let grown = ["microstructure.grains.radius=2.5", "seed=11"];
    let whole = fcc_sample(14, 14, 10, &grown);
    let cut = fcc_sample(14, 14, 10, &[grown[0], grown[1], pore]);
    assert!(cut.lattice.n_present() < cut.lattice.n_particles());
    let (a, b) = (whole.grains.unwrap(), cut.grains.unwrap());
    assert_eq!(a, b, "the same grains with and without the pore");
    // The cut block's boundary bonds are the whole block's that remain.
    let remains: Vec<[u32; 2]> = cut.lattice.bonds.clone();
    for (k, pair) in remains.iter().enumerate() {
        assert_eq!(
            cut.classes[cut.bond_class[k] as usize].kind == ClassKind::Boundary,
            b.is_boundary(*pair),
            "bond {k}"
        );
    }
}

#[test]
fn voronoi_grains_reach_radii_potts_growth_does_not() {
    // Zero-temperature Potts growth on the FCC lattice stalls near R = 4 r0; the Voronoi
    // cells of one seed per mean grain volume have the target radius.
    let v = [
        "microstructure.grains.radius=6",
        "microstructure.grains.method=\"voronoi\"",
    ];
    let s = fcc_sample(30, 30, 30, &[v[0], v[1], "seed=3"]);
    let g = s.grains.as_ref().unwrap();
    let r = g.mean_radius();
    println!("{} grains, mean radius {r:.2} r0", g.n_grains);
    assert!((r / 6.0 - 1.0).abs() < 0.1, "{r}");
    // Boundary bonds are those between grains; the same seed gives the same grains.
    for (b, &pair) in s.lattice.bonds.iter().enumerate() {
        let boundary = s.classes[s.bond_class[b] as usize].kind == ClassKind::Boundary;
        assert_eq!(boundary, g.is_boundary(pair), "bond {b}");
    }
    assert_eq!(
        fcc_sample(30, 30, 30, &[v[0], v[1], "seed=3"]).grains,
        s.grains
    );
    assert_ne!(
        fcc_sample(30, 30, 30, &[v[0], v[1], "seed=4"]).grains,
        s.grains
    );
    // On the triangle too: the 2D reference lattice's small grains.
    let c = brittle::RunConfig::from_json_with_overrides(
        None,
        &["microstructure.grains.radius=7".into(), v[1].into()],
    )
    .unwrap();
    let flat = brittle::Sample::build(&c).unwrap();
    let info = flat.microstructure.grains.as_ref().unwrap();
    assert_eq!(info.source, "voronoi");
    assert!((info.radius / 7.0 - 1.0).abs() < 0.1, "{}", info.radius);
    // A method without a radius, or Potts states with Voronoi, is refused by name.
    for (extra, key) in [
        (vec![v[1]], "microstructure.grains.method"),
        (
            vec![v[0], v[1], "microstructure.grains.q=64"],
            "microstructure.grains.q",
        ),
    ] {
        let o: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
        let e = brittle::RunConfig::from_json_with_overrides(None, &o).unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
    }
}
