//! Pictures and exports: exports read back, crack pixels where the bonds are.

use std::path::PathBuf;
use std::process::Command;

use brittle::engine::{INTACT, PREBROKEN};
use brittle::outputs::crackmap::{render_rgb, ColorBy, CrackMapOptions};
use brittle::{RunConfig, Sample};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-pic-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn sample(overrides: &[&str]) -> Sample {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Sample::build(&RunConfig::from_json_with_overrides(None, &o).unwrap()).unwrap()
}

/// Break steps from a run's bonds.csv (INTACT / PREBROKEN encoding).
fn break_steps(dir: &std::path::Path) -> Vec<u32> {
    std::fs::read_to_string(dir.join("bonds.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            match (c[5], c[6]) {
                ("1", _) => PREBROKEN,
                (_, "") => INTACT,
                (_, s) => s.parse().unwrap(),
            }
        })
        .collect()
}

#[test]
fn exports_read_back_with_counts_fields_and_known_values() {
    let out = tmp("exports");
    let o = Command::new(env!("CARGO_BIN_EXE_brittle"))
        .args(["run", "--out", out.to_str().unwrap()])
        .args([
            "--set",
            "lattice.nx=30",
            "--set",
            "lattice.ny=30",
            "--set",
            "run.steps=600",
            "--set",
            "impact.f_max=0.75",
        ])
        .args([
            "--set",
            "microstructure.microcracks.count=20",
            "--frames",
            "300,600",
            "--export",
            "xyz,vtk,dump",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = sample(&["lattice.nx=30", "lattice.ny=30"]);
    let (n, nb) = (s.lattice.n_particles(), s.lattice.n_bonds());
    let bs = break_steps(&out);
    let broken_at = |step: u32| bs.iter().filter(|&&b| b != INTACT && b <= step).count();
    assert!(broken_at(600) > 20, "the impact breaks bonds");

    // Extended XYZ: two frames of n particles; broken bonds per particle add up to twice the
    // broken bonds; particle 1 sits at its site plus its displacement.
    let xyz = std::fs::read_to_string(out.join("trajectory.xyz")).unwrap();
    let lines: Vec<&str> = xyz.lines().collect();
    assert_eq!(lines.len(), 2 * (n + 2));
    for (f, step) in [(0usize, 300u32), (1, 600)] {
        let head = &lines[f * (n + 2)..];
        assert_eq!(head[0], n.to_string());
        assert!(
            head[1].contains("Properties=id:I:1:pos:R:3")
                && head[1].contains(&format!("step={step}"))
        );
        let rows: Vec<Vec<f64>> = head[2..n + 2]
            .iter()
            .map(|l| l.split(' ').map(|x| x.parse().unwrap()).collect())
            .collect();
        let total: f64 = rows.iter().map(|r| r[10]).sum();
        assert_eq!(total as usize, 2 * broken_at(step), "frame {step}");
        let site = s.lattice.site(0);
        assert!((rows[0][1] - (site[0] * 1e6 + rows[0][4])).abs() < 1e-5);
        assert!((rows[0][2] - (site[1] * 1e6 + rows[0][5])).abs() < 1e-5);
        assert!(
            rows.iter().any(|r| r[8] != 0.0),
            "the pulse moves particles"
        );
    }

    // LAMMPS dump: two frames, each with its atom count.
    let dump = std::fs::read_to_string(out.join("trajectory.dump")).unwrap();
    assert_eq!(dump.matches("ITEM: NUMBER OF ATOMS").count(), 2);
    assert_eq!(
        dump.lines().filter(|l| l.split(' ').count() == 11).count(),
        2 * n
    );

    // VTK XML: points, line cells then vertex cells, and the break step of every bond at
    // the frame; the collection lists both frames.
    let array = |vtu: &str, name: &str| -> Vec<i64> {
        let head = vtu.find(&format!("Name=\"{name}\"")).unwrap();
        let body = &vtu[head + vtu[head..].find('>').unwrap() + 1..];
        body[..body.find("</DataArray>").unwrap()]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect()
    };
    let vtu = std::fs::read_to_string(out.join("vtk/frame_000600.vtu")).unwrap();
    assert!(vtu.contains(&format!(
        "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{}\">",
        nb + n
    )));
    let types = array(&vtu, "types");
    assert!(types[..nb].iter().all(|&t| t == 3) && types[nb..].iter().all(|&t| t == 1));
    let steps = array(&vtu, "break_step");
    for (b, &v) in bs.iter().enumerate() {
        let want = match v {
            INTACT => -1,
            PREBROKEN => 0,
            s => s as i64,
        };
        assert_eq!(steps[b], want, "bond {b}");
    }
    let vtu300 = std::fs::read_to_string(out.join("vtk/frame_000300.vtu")).unwrap();
    let broken: i64 = array(&vtu300, "broken").iter().sum();
    assert_eq!(broken as usize, broken_at(300));
    let pvd = std::fs::read_to_string(out.join("vtk/run.pvd")).unwrap();
    assert!(pvd.contains("file=\"frame_000300.vtu\"") && pvd.contains("file=\"frame_000600.vtu\""));
    assert!(!out.join("vtk/frame_000600.vtk").exists(), "no legacy VTK");
}

fn is_crack(p: &[u8]) -> bool {
    p == [200, 20, 30]
}

#[test]
fn crack_pixels_lie_on_the_broken_bond_and_an_intact_sample_has_none() {
    let s = sample(&["lattice.nx=20", "lattice.ny=20"]);
    let opts = CrackMapOptions {
        up_to_step: 100,
        title: "t".into(),
        pixels_per_spacing: 10.0,
        color_by: ColorBy::Class,
    };
    let intact = vec![INTACT; s.lattice.n_bonds()];
    let (w, _, img) = render_rgb(&s, &intact, &opts).unwrap();
    assert!(
        !img.chunks(3).any(is_crack),
        "an intact sample has crack pixels"
    );
    // Break two bonds far apart and find their pixels.
    let pick = |i: usize, j: usize| {
        let p = (j * s.lattice.nx + i) as u32;
        s.lattice
            .bonds
            .iter()
            .position(|b| b.p == p && b.orientation == brittle::lattice::Orientation::Deg0)
            .unwrap()
    };
    let (b1, b2) = (pick(3, 3), pick(14, 7));
    let render = |broken: &[usize]| {
        let mut bs = intact.clone();
        for &b in broken {
            bs[b] = 50;
        }
        let (_, _, img) = render_rgb(&s, &bs, &opts).unwrap();
        img.chunks(3).map(is_crack).collect::<Vec<bool>>()
    };
    let (only1, only2, both) = (render(&[b1]), render(&[b2]), render(&[b1, b2]));
    // A bond's own pixels: crack-coloured with it, not without it (the legend's sample line
    // is in every picture with a crack, so it cancels).
    let centre = |with: &[bool], without: &[bool]| {
        let px: Vec<(f64, f64)> = (0..with.len())
            .filter(|&k| with[k] && !without[k])
            .map(|k| ((k as u32 % w) as f64, (k as u32 / w) as f64))
            .collect();
        assert!(px.len() >= 5, "a broken bond is drawn with visible pixels");
        let n = px.len() as f64;
        (
            px.iter().map(|p| p.0).sum::<f64>() / n,
            px.iter().map(|p| p.1).sum::<f64>() / n,
        )
    };
    let (c1, c2) = (centre(&both, &only2), centre(&both, &only1));
    let mid = |b: usize| {
        let bond = s.lattice.bonds[b];
        let (p, q) = (
            s.lattice.site(bond.p as usize),
            s.lattice.site(bond.q as usize),
        );
        (
            (p[0] + q[0]) / 2.0 / s.lattice.spacing,
            (p[1] + q[1]) / 2.0 / s.lattice.spacing,
        )
    };
    let (m1, m2) = (mid(b1), mid(b2));
    eprintln!(
        "pixel offset ({}, {}), expected ({}, {})",
        c2.0 - c1.0,
        c2.1 - c1.1,
        (m2.0 - m1.0) * 10.0,
        (m2.1 - m1.1) * 10.0
    );
    let px = 10.0;
    assert!(
        ((c2.0 - c1.0) - (m2.0 - m1.0) * px).abs() < 3.0,
        "x offset {} vs {}",
        c2.0 - c1.0,
        (m2.0 - m1.0) * px
    );
    assert!(
        ((c2.1 - c1.1) - (m2.1 - m1.1) * px).abs() < 3.0,
        "y offset {} vs {}",
        c2.1 - c1.1,
        (m2.1 - m1.1) * px
    );
    // A bond broken after the map's step is not drawn.
    let mut bs = intact.clone();
    bs[b1] = 50;
    bs[b2] = 500;
    let (_, _, img) = render_rgb(&s, &bs, &opts).unwrap();
    assert_eq!(img.chunks(3).map(is_crack).collect::<Vec<_>>(), only1);
}

#[test]
fn pictures_are_deterministic() {
    let (a, b) = (tmp("det-a"), tmp("det-b"));
    for d in [&a, &b] {
        let o = Command::new(env!("CARGO_BIN_EXE_brittle"))
            .args([
                "run",
                "--out",
                d.to_str().unwrap(),
                "--set",
                "lattice.nx=30",
                "--set",
                "lattice.ny=30",
            ])
            .args([
                "--set",
                "run.steps=500",
                "--set",
                "impact.f_max=0.75",
                "--frames",
                "250,500",
                "--fields",
                "speed,syy",
            ])
            .args(["--gif", "--color-by", "step"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in [
        "crack.png",
        "crack_panel.png",
        "crack_steps.png",
        "crack.gif",
        "fields/speed_000250.png",
        "fields/syy_000500.png",
        "frames/crack_000500.png",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
}
