//! The 3D model of MODEL.md section 9 on the CPU engine: the FCC block's bonds against an
//! independent neighbour search, its elastic constants from small homogeneous strains
//! (virial stress) against `C11 = 2k/a`, `C12 = C44 = k/a`, longitudinal fronts along the
//! rows ([110]) and the stacking direction ([111]), energy conservation, determinism.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::lattice::fcc::FccLattice;
use brittle::model::bond_law::force_coefficient;
use brittle::model::fcc::{self, FccElastic};
use brittle::outputs::export::Format;
use brittle::outputs::fields::Field;
use brittle::sample_fcc::{DiscPulse, FccSample};
use common::peak_time;

/// Every pair of sites at `r0` (within 1e-6), by brute force over all pairs.
fn neighbour_pairs(l: &FccLattice) -> Vec<[u32; 2]> {
    let n = l.n_particles();
    let x: Vec<[f64; 3]> = (0..n).map(|p| l.site(p)).collect();
    let mut pairs = Vec::new();
    for p in 0..n {
        for q in p + 1..n {
            let d2: f64 = (0..3).map(|d| (x[q][d] - x[p][d]).powi(2)).sum();
            if (d2.sqrt() / l.spacing - 1.0).abs() < 1e-6 {
                pairs.push([p as u32, q as u32]);
            }
        }
    }
    pairs
}

#[test]
fn bonds_are_the_pairs_at_r0_and_no_site_is_closer() {
    for (nx, ny, nz) in [(2, 2, 1), (3, 3, 3), (5, 4, 3), (7, 6, 5), (4, 5, 7)] {
        let l = FccLattice::new(nx, ny, nz, 1e-5).unwrap();
        assert_eq!(l.bonds, neighbour_pairs(&l), "{nx} x {ny} x {nz}");
        // No two sites closer than r0 (a stacking error would put some at r0 / sqrt 3).
        let n = l.n_particles();
        for p in 0..n {
            for q in p + 1..n {
                let (a, b) = (l.site(p), l.site(q));
                let d2: f64 = (0..3).map(|d| (a[d] - b[d]).powi(2)).sum();
                assert!(d2.sqrt() > 0.999 * l.spacing, "{p} {q}");
            }
        }
    }
    // One layer is the triangular lattice's bonds.
    let l = FccLattice::new(9, 8, 1, 1.0).unwrap();
    assert_eq!(l.n_bonds(), brittle::lattice::Lattice::bond_count(9, 8));
}

/// The cube axes of the lattice, as unit vectors in the lattice's frame: the sums of
/// perpendicular pairs of an interior site's neighbour vectors.
fn cube_axes(l: &FccLattice, p: usize) -> [[f64; 3]; 3] {
    let n: Vec<[f64; 3]> = (0..l.n_bonds())
        .filter_map(|b| {
            let [a, c] = l.bonds[b];
            let r = l.reference_vector(b).map(|v| v / l.spacing);
            if a as usize == p {
                Some(r)
            } else if c as usize == p {
                Some(r.map(|v| -v))
            } else {
                None
            }
        })
        .collect();
    assert_eq!(n.len(), 12);
    let mut axes: Vec<[f64; 3]> = Vec::new();
    for a in &n {
        for b in &n {
            let dot: f64 = (0..3).map(|d| a[d] * b[d]).sum();
            if dot.abs() < 1e-9 {
                let s = [0, 1, 2].map(|d| (a[d] + b[d]) / 2f64.sqrt());
                let new = axes.iter().all(|e| {
                    let c: f64 = (0..3).map(|d| e[d] * s[d]).sum();
                    c.abs() < 0.5
                });
                if new {
                    axes.push(s);
                }
            }
        }
    }
    assert_eq!(axes.len(), 3, "three perpendicular cube axes");
    [axes[0], axes[1], axes[2]]
}

/// The virial stress (Pa, cube axes) at interior site `p` of the block under the
/// homogeneous strain `eps` (cube axes): `sigma = sum over its 12 bonds of c x (x) x / 2`,
/// over the volume per site `r0^3 / sqrt 2`.
fn virial_stress(l: &FccLattice, s: &FccSample, p: usize, eps: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let e = cube_axes(l, p);
    // Strain in the lattice frame: e^T eps e (rows of e are the cube axes).
    let mut el = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for a in 0..3 {
                for b in 0..3 {
                    el[i][j] += e[a][i] * eps[a][b] * e[b][j];
                }
            }
        }
    }
    let c = s.classes[0].constants::<f64>(l.spacing, false);
    let mut sig = [[0.0; 3]; 3];
    for b in 0..l.n_bonds() {
        let [a, q] = l.bonds[b];
        if a as usize != p && q as usize != p {
            continue;
        }
        let r = l.reference_vector(b);
        let x = [0, 1, 2].map(|i| r[i] + (0..3).map(|j| el[i][j] * r[j]).sum::<f64>());
        let eps_b = c.eps0 + ((x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) - r0sq(l)) / r0sq(l);
        let k = force_coefficient(eps_b, c.k12);
        for i in 0..3 {
            for j in 0..3 {
                sig[i][j] += 0.5 * k * x[i] * x[j];
            }
        }
    }
    let vol = l.spacing.powi(3) / 2f64.sqrt();
    // Back to cube axes: e sig e^T.
    let mut out = [[0.0; 3]; 3];
    for a in 0..3 {
        for b in 0..3 {
            for i in 0..3 {
                for j in 0..3 {
                    out[a][b] += e[a][i] * sig[i][j] * e[b][j] / vol;
                }
            }
        }
    }
    out
}

fn r0sq(l: &FccLattice) -> f64 {
    l.spacing * l.spacing
}

fn al2o3_block(nx: usize, ny: usize, nz: usize) -> FccSample {
    FccSample::new(fcc::al2o3(), nx, ny, nz, 1e-10).unwrap()
}

#[test]
fn elastic_constants_from_small_strains_match_section_9() {
    let s = al2o3_block(5, 5, 5);
    let l = &s.lattice;
    let p = l.index(2, 2, 2);
    let want = FccElastic::of(&s.material);
    let h = 1e-6;
    let mut e11 = [[0.0; 3]; 3];
    e11[0][0] = h;
    let sig = virial_stress(l, &s, p, e11);
    let (c11, c12) = (sig[0][0] / h, sig[1][1] / h);
    let mut shear = [[0.0; 3]; 3];
    shear[1][2] = h / 2.0;
    shear[2][1] = h / 2.0;
    let c44 = virial_stress(l, &s, p, shear)[1][2] / h;
    let mut hydro = [[0.0; 3]; 3];
    for (d, row) in hydro.iter_mut().enumerate() {
        row[d] = h;
    }
    let sig = virial_stress(l, &s, p, hydro);
    let k = (sig[0][0] + sig[1][1] + sig[2][2]) / (9.0 * h);
    println!(
        "C11 {c11:.4e} ({:.4e}), C12 {c12:.4e} ({:.4e}), C44 {c44:.4e} ({:.4e}), K {k:.4e} Pa",
        want.c11, want.c12, want.c44
    );
    for (got, want, what) in [
        (c11, want.c11, "C11"),
        (c12, want.c12, "C12"),
        (c44, want.c44, "C44"),
        (k, want.bulk, "K"),
        (k, 350e9, "K of Table 1"),
    ] {
        assert!(
            (got / want - 1.0).abs() < 0.01,
            "{what}: {got:e} vs {want:e}"
        );
    }
}

#[test]
fn longitudinal_fronts_travel_at_the_110_and_111_speeds() {
    let want = FccElastic::of(&fcc::al2o3());
    // Along [111]: the whole of layer 0 pushed by a short pulse; the peak of the mean
    // normal velocity of a central patch of layers 8 and 33 (the reflection from the far
    // face comes back long after, the release from the sides after the front).
    let s = al2o3_block(40, 46, 60);
    let pulse = DiscPulse::triangle(0.01, 40, 40);
    let s = s.with_disc_pulse(1e3, None, pulse).unwrap();
    let l = &s.lattice;
    let patch = |k: usize| -> Vec<usize> {
        (17..23)
            .flat_map(|i| (20..26).map(move |j| (i, j)))
            .map(|(i, j)| l.index(i, j, k))
            .collect()
    };
    let (a, b) = (patch(8), patch(33));
    let mut e = FccEngine::<f64>::new(&s);
    let (mut va, mut vb) = (vec![], vec![]);
    for _ in 0..450 {
        e.advance(1);
        let v = e.velocities();
        va.push(a.iter().map(|&p| v[p][2]).sum::<f64>());
        vb.push(b.iter().map(|&p| v[p][2]).sum::<f64>());
    }
    let dist = 25.0 * l.layer_spacing();
    let c111 = dist / ((peak_time(&vb) - peak_time(&va)) * s.dt);
    println!("[111]: {c111:.0} m/s vs {:.0}", want.c_111);
    assert!((c111 / want.c_111 - 1.0).abs() < 0.03);
    // Along a row ([110]): a smooth bump of +x velocity across the block at x = 25 r0
    // splits into two fronts; the peak of the mean x velocity of central patches at
    // columns 35 and 60 times the one running +x (the other's echo from x = 0 comes later).
    let s = al2o3_block(80, 46, 40);
    let l = &s.lattice;
    let mut e = FccEngine::<f64>::new(&s);
    for p in 0..l.n_particles() {
        let x = l.site(p)[0] / l.spacing - 25.0;
        e.kick(&[p], [1e-3 * (-x * x / 8.0).exp(), 0.0, 0.0]);
    }
    let patch = |i: usize| -> Vec<usize> {
        (20..26)
            .flat_map(|j| (17..23).map(move |k| l.index(i, j, k)))
            .collect()
    };
    let (a, b) = (patch(35), patch(60));
    let (mut va, mut vb) = (vec![], vec![]);
    for _ in 0..330 {
        e.advance(1);
        let v = e.velocities();
        va.push(a.iter().map(|&p| v[p][0]).sum::<f64>());
        vb.push(b.iter().map(|&p| v[p][0]).sum::<f64>());
    }
    let c110 = 25.0 * l.spacing / ((peak_time(&vb) - peak_time(&va)) * s.dt);
    println!("[110]: {c110:.0} m/s vs {:.0}", want.c_110);
    assert!((c110 / want.c_110 - 1.0).abs() < 0.03);
}

#[test]
fn energy_is_conserved_without_breaking_and_runs_repeat() {
    let mut s = al2o3_block(16, 16, 12)
        .with_disc_pulse(4.0, None, DiscPulse::triangle(0.2, 250, 250))
        .unwrap();
    s.breaking = false;
    let mut e = FccEngine::<f64>::new(&s);
    let mut worst: f64 = 0.0;
    let mut work = 0.0;
    for _ in 0..12 {
        e.advance(50);
        let o = e.observe().unwrap();
        worst = worst.max((o.kinetic + o.potential - o.external_work).abs());
        work = o.external_work;
    }
    println!("max |K + V - W| / W = {:.3e}", worst / work);
    assert!(work > 0.0 && worst < 1e-4 * work);
    // Breaking: the same sample and seed give the same breaks in f32, to the bit, on any
    // number of threads.
    let mut s = al2o3_block(16, 16, 12)
        .with_disc_pulse(4.0, None, DiscPulse::triangle(0.3, 250, 250))
        .unwrap()
        .with_microcracks(0.05, 7);
    s.breaking = true;
    let run = |threads| {
        let mut e = FccEngine::<f32>::with_threads(&s, threads).unwrap();
        e.advance(600);
        (
            e.break_steps().to_vec(),
            e.displacements(),
            e.observe().unwrap(),
        )
    };
    let (a, b, c) = (run(1), run(1), run(2));
    assert!(a.0.iter().any(|&t| t > 0 && t != u32::MAX), "bonds break");
    assert_eq!(a, b);
    // Two threads: the same run to the bit.
    assert_eq!(a, c);
}

fn fcc_config(extra: &[&str]) -> brittle::Result<brittle::RunConfig> {
    let mut o: Vec<String> = [
        "lattice.kind=fcc",
        "lattice.nx=12",
        "lattice.ny=12",
        "lattice.nz=8",
        "impact.radius=3",
        "impact.f_max=0.6",
        "run.steps=400",
        "run.observe_every=50",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.extend(extra.iter().map(|s| s.to_string()));
    brittle::RunConfig::from_json_with_overrides(None, &o)
}

#[test]
fn an_fcc_config_runs_and_writes_its_outputs() {
    let dir = std::env::temp_dir().join(format!("brittle-fcc-{}", std::process::id()));
    let c = fcc_config(&["microstructure.microcracks.fraction=0.02"]).unwrap();
    let outputs = brittle::experiments::fcc_run::FccOutputs {
        frames: vec![100, 400],
        exports: vec![Format::Xyz, Format::Dump, Format::Data, Format::Vtk],
        threads: 1,
        sections: vec![0.0, 20.0],
        fields: vec![Field::Speed, Field::Energy, Field::Szz],
        gif: true,

        bonds: Default::default(),
    };
    let s = brittle::experiments::fcc_run::run_fcc(&c, &outputs, None, &dir, &mut |_| {}).unwrap();
    let l = FccLattice::new(12, 12, 8, 1e-5).unwrap();
    let n = l.n_particles();
    assert_eq!((s.n_particles, s.n_bonds), (n, l.n_bonds()));
    assert_eq!(s.n_prebroken, (0.02 * l.n_bonds() as f64).round() as usize);
    assert_eq!(s.material.griffith.name(), "cleavage");
    // The (111) cleavage energy of the cleavage rule is 2 gamma.
    let g = s.lattice_constants.g_c_111_j_m2;
    assert!(
        (g / (2.0 * s.material.surface_energy) - 1.0).abs() < 1e-9,
        "{g}"
    );
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let json: serde_json::Value = serde_json::from_str(&read("summary.json")).unwrap();
    assert_eq!(json["lattice_kind"], "fcc");
    // The engine's keys as in the 2D summary.
    assert_eq!(
        (&json["engine"], &json["precision"], &json["threads"]),
        (&"cpu".into(), &"f32".into(), &1.into())
    );
    assert_eq!(json["version"], env!("CARGO_PKG_VERSION"));
    // The resolved config, the total count and the fragments, as in 2D.
    assert_eq!(json["config"]["lattice"]["nz"], 8);
    assert_eq!(
        json["n_broken_total"].as_u64().unwrap(),
        (s.n_broken as usize + s.n_prebroken) as u64
    );
    assert!(s.n_fragments >= 1 && s.largest_fragment <= n);
    assert_eq!(
        read("timeseries.csv").lines().count(),
        1 + 9,
        "header and steps 0, 50, ..., 400"
    );
    // The time series has the 2D columns: the counts add up by kind and by orientation
    // (`layer` the bonds between layers), and the balance is K + V - W.
    let ts = read("timeseries.csv");
    let header: Vec<&str> = ts.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let last: Vec<f64> = ts
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let at = |name: &str| last[col(name)];
    assert_eq!(at("n_broken"), s.n_broken as f64);
    assert_eq!(at("n_broken_matrix") + at("n_broken_gb"), at("n_broken"));
    let by_dir: f64 = ["0", "p60", "m60", "layer"]
        .iter()
        .map(|o| at(&format!("n_broken_{o}")))
        .sum();
    assert_eq!(by_dir, at("n_broken"));
    assert!(at("n_broken_layer") > 0.0, "bonds between layers break too");
    let balance = at("kinetic_j") + at("potential_j") - at("external_work_j");
    assert!((at("energy_balance_j") - balance).abs() <= 1e-12 * at("external_work_j"));
    // summary.json: the same counts by orientation and by class.
    let sum = |v: &serde_json::Value| -> u64 {
        v.as_object()
            .unwrap()
            .values()
            .map(|x| x.as_u64().unwrap())
            .sum()
    };
    assert_eq!(sum(&json["n_broken_by_orientation"]), s.n_broken as u64);
    assert_eq!(
        json["n_broken_by_orientation"]["layer"].as_f64().unwrap(),
        at("n_broken_layer")
    );
    assert_eq!(sum(&json["n_broken_by_class"]), s.n_broken as u64);
    // bonds.csv: every bond (a small block), those that broke with their step.
    let bonds_csv = read("bonds.csv");
    assert_eq!(bonds_csv.lines().count(), 1 + l.n_bonds());
    let with_step = bonds_csv
        .lines()
        .skip(1)
        .filter(|r| !r.ends_with(','))
        .count();
    assert_eq!(with_step, s.n_broken as usize);
    // fragments.csv counts every particle once; the plot and the frames' crack pictures.
    let particles: usize = read("fragments.csv")
        .lines()
        .skip(1)
        .map(|r| {
            let (a, b) = r.split_once(',').unwrap();
            a.parse::<usize>().unwrap() * b.parse::<usize>().unwrap()
        })
        .sum();
    assert_eq!(particles, n);
    for f in [
        "fragments.png",
        "frames/crack_000100.png",
        "frames/crack_000400.png",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    assert!(
        !dir.join("stress_strain.png").exists(),
        "no tension test, no plot"
    );
    // Cracks as in 2D: the summary's count, the time series' last column the largest
    // crack's extent, 0 before the first break and positive at the end.
    assert!(json["n_cracks"].as_u64().unwrap() >= 1);
    assert_eq!(*header.last().unwrap(), "crack_tip_advance_um");
    assert_eq!(
        ts.lines().nth(1).unwrap().rsplit(',').next().unwrap(),
        "0.0000"
    );
    assert!(at("crack_tip_advance_um") > 0.0);
    // Two XYZ frames of n particles, the 18 columns the properties name, z in the block.
    let xyz = read("trajectory.xyz");
    let lines: Vec<&str> = xyz.lines().collect();
    assert_eq!(lines.len(), 2 * (n + 2));
    assert_eq!(lines[0].parse::<usize>().unwrap(), n);
    assert!(lines[1].contains("step=100") && lines[n + 3].contains("step=400"));
    let cols: Vec<f64> = lines[n + 1]
        .split_whitespace()
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(cols.len() + 1, 18);
    let z_last = l.site(n - 1)[2] * 1e6;
    assert!((cols[2] - z_last).abs() < 0.5, "{} vs {z_last}", cols[2]);
    let dump = read("trajectory.dump");
    assert_eq!(dump.matches("ITEM: TIMESTEP").count(), 2);
    assert!(dump.contains("ITEM: BOX BOUNDS ff ff ff"));
    // The .vtu has every bond as a line and every particle as a vertex.
    let vtu = read("vtk/frame_000400.vtu");
    let cells = format!(
        "NumberOfPoints=\"{n}\" NumberOfCells=\"{}\"",
        n + l.n_bonds()
    );
    assert!(vtu.contains(&cells), "{cells}");
    assert!(read("vtk/run.pvd").contains("frame_000100.vtu"));
    // The GIF: frames of the projection as bonds break (the first and last differ).
    {
        use image::AnimationDecoder;
        let file = std::fs::File::open(dir.join("crack.gif")).unwrap();
        let dec = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(file)).unwrap();
        let frames = dec.into_frames().collect_frames().unwrap();
        assert_eq!(frames.len(), 50);
        assert_ne!(frames[0].buffer(), frames[49].buffer());
    }
    // Field pictures at each frame: a coloured picture (more than a few colours) and its
    // SVG; the energy at step 400 is the bonds' (their halves per particle sum to V).
    for f in [
        "fields/speed_000100.png",
        "fields/energy_000400.png",
        "fields/szz_000100.png",
    ] {
        let img = image::open(dir.join(f)).unwrap().to_rgb8();
        let mut colours: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        colours.sort_unstable();
        colours.dedup();
        assert!(colours.len() > 20, "{f}: {} colours", colours.len());
        assert!(dir.join(f).with_extension("svg").exists(), "{f}");
    }
    // The LAMMPS data file: the counts, every atom at its 3D position, every bond, with
    // those broken by the frame typed `broken` (pre-broken included).
    let data = read("data/sample_000400.data");
    let header = format!(
        "{n} atoms\n1 atom types\n{} bonds\n2 bond types",
        l.n_bonds()
    );
    assert!(data.contains(&header), "{}", &data[..300]);
    let section = |name: &str| -> Vec<Vec<f64>> {
        let body = data.split(&format!("\n{name}\n\n")).nth(1).unwrap();
        body.split("\n\n")
            .next()
            .unwrap()
            .lines()
            .map(|r| r.split_whitespace().map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let atoms = section("Atoms # bond");
    assert_eq!(atoms.len(), n);
    assert!((atoms[n - 1][5] - z_last).abs() < 0.5, "{:?}", atoms[n - 1]);
    let bonds = section("Bonds");
    assert_eq!(bonds.len(), l.n_bonds());
    let broken = bonds.iter().filter(|b| b[1] == 2.0).count();
    assert_eq!(broken, s.n_broken as usize + s.n_prebroken);
    let bad = brittle::experiments::fcc_run::FccOutputs {
        sections: vec![1e4],
        ..outputs.clone()
    };
    let e = brittle::experiments::fcc_run::run_fcc(&c, &bad, None, &dir, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("--sections"), "{e}");
    // The pictures: the face view has its depth colours where bonds broke.
    for f in ["crack.png", "crack_sections.png"] {
        let img = image::open(dir.join(f)).unwrap().to_rgb8();
        let coloured = img.pixels().filter(|p| {
            let [r, g, b] = p.0;
            r.max(g).max(b) - r.min(g).min(b) > 60
        });
        assert!(coloured.count() > 50, "{f}");
        assert!(dir.join(f).with_extension("svg").exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_energy_field_sums_to_the_potential_energy() {
    use brittle::outputs::fcc_export::FccFrame;
    use brittle::outputs::fcc_fields::values;
    let c = fcc_config(&["precision=f64", "microstructure.microcracks.fraction=0.02"]).unwrap();
    let s = FccSample::build(&c).unwrap();
    let mut e = FccEngine::<f64>::new(&s);
    e.advance(300);
    let o = e.observe().unwrap();
    let f = FccFrame {
        step: 300,
        u: e.displacements(),
        v: e.velocities(),
        break_steps: e.break_steps().to_vec(),
    };
    let sum: f64 = values(&s, &f, Field::Energy).iter().sum();
    assert!(o.broken.total > 0 && o.potential > 0.0);
    assert!(
        (sum / o.potential - 1.0).abs() < 1e-9,
        "{sum:e} vs {:e}",
        o.potential
    );
    let speed = values(&s, &f, Field::Speed);
    let k: f64 = speed.iter().map(|v| 0.5 * s.material.mass * v * v).sum();
    assert!(
        (k / o.kinetic - 1.0).abs() < 1e-12,
        "{k:e} vs {:e}",
        o.kinetic
    );
}

#[test]
fn the_stress_field_of_a_homogeneous_strain_is_the_rotated_stiffness() {
    // u = eps z e_z on every site: an interior particle's sigma_zz is C'33 eps, with
    // C'33 = C11 - 2 (C11 - C12 - 2 C44) / 3 = 8 C44 / 3 along [111] (C11 = 2 C12 = 2 C44),
    // its sigma_xx = sigma_yy = C'13 eps = (C12 + (C11 - C12 - 2 C44) / 3) eps = 2 C44 eps / 3,
    // and no shear.
    use brittle::outputs::fcc_export::FccFrame;
    use brittle::outputs::fcc_fields::values;
    let c = fcc_config(&["precision=f64", "microstructure.microcracks.fraction=0"]).unwrap();
    let s = FccSample::build(&c).unwrap();
    let l = &s.lattice;
    let eps = 1e-6;
    let f = FccFrame {
        step: 0,
        u: (0..l.n_particles())
            .map(|p| [0.0, 0.0, eps * l.site(p)[2]])
            .collect(),
        v: vec![[0.0; 3]; l.n_particles()],
        break_steps: vec![u32::MAX; l.n_bonds()],
    };
    let c44 = FccElastic::of(&s.material).c44;
    let p = l.index(6, 6, 4);
    let at = |field| values(&s, &f, field)[p] * 1e9 / eps;
    let (zz, xx, yy) = (at(Field::Szz), at(Field::Sxx), at(Field::Syy));
    println!(
        "C'33 {:.2} GPa (8 C44 / 3 = {:.2}), C'13 {:.2} {:.2} ({:.2})",
        zz / 1e9,
        8.0 * c44 / 3e9,
        xx / 1e9,
        yy / 1e9,
        2.0 * c44 / 3e9
    );
    assert!((zz / (8.0 * c44 / 3.0) - 1.0).abs() < 1e-4, "{zz:e}");
    for v in [xx, yy] {
        assert!((v / (2.0 * c44 / 3.0) - 1.0).abs() < 1e-4, "{v:e}");
    }
    for shear in [Field::Sxy, Field::Sxz, Field::Syz] {
        assert!(at(shear).abs() < 1e-6 * zz, "{shear:?}");
    }
}

#[test]
fn the_disc_is_centred_at_impact_center() {
    // A disc of 2.5 r0 about [3, 2] r0 of layer 0: every site within it and no other.
    let c = fcc_config(&["impact.center=[3, 2]", "impact.radius=2.5"]).unwrap();
    let s = FccSample::build(&c).unwrap();
    let r0 = s.lattice.spacing;
    let layer = s.lattice.nx * s.lattice.ny;
    let inside: Vec<u32> = (0..layer)
        .filter(|&p| {
            let x = s.lattice.site(p);
            (x[0] / r0 - 3.0).hypot(x[1] / r0 - 2.0) < 2.5
        })
        .map(|p| p as u32)
        .collect();
    assert_eq!(s.loaded, inside);
    assert!(s.loaded.len() >= 15, "{}", s.loaded.len());
    // Its centroid is near the centre asked for (the sites are discrete), and the
    // default disc is elsewhere.
    let n = s.loaded.len() as f64;
    let mean = [0, 1].map(|d| {
        s.loaded
            .iter()
            .map(|&p| s.lattice.site(p as usize)[d])
            .sum::<f64>()
            / n
            / r0
    });
    assert!((mean[0] - 3.0).hypot(mean[1] - 2.0) < 0.3, "{mean:?}");
    let default = FccSample::build(&fcc_config(&["impact.radius=2.5"]).unwrap()).unwrap();
    assert_ne!(default.loaded, s.loaded);
    // The default disc: in layer 0, centred on the middle of layer 0's sites.
    assert!(default.loaded.iter().all(|&p| (p as usize) < layer));
    let (lo, hi) = (0..layer).fold(([f64::MAX; 2], [f64::MIN; 2]), |(lo, hi), p| {
        let x = s.lattice.site(p);
        (
            [lo[0].min(x[0]), lo[1].min(x[1])],
            [hi[0].max(x[0]), hi[1].max(x[1])],
        )
    });
    let n = default.loaded.len() as f64;
    let mean = [0, 1].map(|d| {
        default
            .loaded
            .iter()
            .map(|&p| s.lattice.site(p as usize)[d])
            .sum::<f64>()
            / n
    });
    let middle = [0, 1].map(|d| 0.5 * (lo[d] + hi[d]));
    let off = (mean[0] - middle[0]).hypot(mean[1] - middle[1]) / r0;
    assert!(off < 0.5, "the default disc is {off} r0 from the middle");
}

#[test]
fn fcc_configs_refuse_by_name_what_they_cannot_run() {
    for (set, key) in [
        // A pull along z beside the pulse (its grips hold the loaded face).
        (
            vec![r#"tension={"axis": "z", "strain_rate": 1e5}"#],
            "impact",
        ),
        (
            vec![
                "boundaries.left=periodic",
                "boundaries.right=periodic",
                "lattice.nx=4",
            ],
            "lattice.nx",
        ),
        (vec!["boundaries.top=fixed"], "boundaries.top"),
        (
            vec!["microstructure.grains.radius=5"],
            "microstructure.grains",
        ),
        // A pull along x beside a pulse on a face it grips.
        (
            vec![
                "impact.edge=left",
                r#"tension={"axis": "x", "strain_rate": 1e5}"#,
            ],
            "impact.edge",
        ),
        (vec!["impact.radius=0.1"], "impact.radius"),
        (vec!["impact.radius=-1"], "impact.radius"),
        (vec!["impact.center=4"], "impact.center"),
        (vec!["impact.center=[100, 100]"], "impact.center"),
        (vec!["impact.center=[1, 2, 3]"], "impact.center"),
        (vec!["lattice.nz=0"], "lattice.nz"),
        (vec!["run.dt=7e-10"], "run.dt"),
        (
            vec![
                "impact.profile=rectangle",
                "impact.rise_steps=0",
                "impact.fall_steps=0",
            ],
            "impact.rise_steps",
        ),
        (vec!["impact.profile=/no/such/pulse.csv"], "impact.profile"),
        (vec!["impact.f_max=-1"], "impact.f_max"),
    ] {
        let e = fcc_config(&set)
            .and_then(|c| FccSample::build(&c))
            .err()
            .unwrap_or_else(|| panic!("{set:?} should be refused"))
            .to_string();
        assert!(e.contains(key), "{set:?}: {e}");
    }
    // The triangle takes no layers and no disc, and the 2D sample builder no fcc config.
    let on_triangle = |o: &str| {
        brittle::RunConfig::from_json_with_overrides(None, &[o.to_string()])
            .err()
            .unwrap()
            .to_string()
    };
    assert!(on_triangle("lattice.nz=3").contains("lattice.nz"));
    assert!(on_triangle("impact.radius=3").contains("impact.radius"));
    assert!(on_triangle("impact.center=[3, 4]").contains("impact.center"));
    let e = brittle::Sample::build(&fcc_config(&[]).unwrap()).unwrap_err();
    assert!(e.to_string().contains("lattice.kind"), "{e}");
}

#[test]
fn grains_grow_to_the_target_radius_and_weak_boundaries_break_first() {
    use brittle::microstructure::fcc_grains;
    let l = FccLattice::new(20, 20, 16, 1e-5).unwrap();
    let (g, mcs) = fcc_grains::grow(&l, 3.0, 64, 5).unwrap();
    let r = g.mean_radius();
    println!("{} grains, R = {r:.3} r0 after {mcs:.0} MCS", g.n_grains);
    assert!((r / 3.0 - 1.0).abs() < 0.1, "{r}");
    // Reproducible, and every grain one connected cluster of its ids.
    assert_eq!(fcc_grains::grow(&l, 3.0, 64, 5).unwrap().0, g);
    assert!(fcc_grains::grow(&l, 1e3, 64, 5).is_err());
    // A block with weak boundaries (a fifth of the matrix's break energy) breaks them
    // more than their share of the bonds.
    let c = fcc_config(&[
        "lattice.nx=24",
        "lattice.ny=24",
        "lattice.nz=16",
        "microstructure.grains.radius=3",
        "microstructure.grains.gb_energy_ratio=0.2",
    ])
    .unwrap();
    let s = FccSample::build(&c).unwrap();
    let grains = s.grains.as_ref().expect("grains");
    assert_eq!(s.classes[1].name, "gb");
    let gb: Vec<bool> = s.bond_class.iter().map(|&k| k == 1).collect();
    for (b, &bond) in s.lattice.bonds.iter().enumerate() {
        assert_eq!(gb[b], grains.is_boundary(bond));
    }
    let mut e = FccEngine::<f32>::new(&s);
    e.advance(400);
    let o = e.observe().unwrap();
    let share = gb.iter().filter(|&&x| x).count() as f64 / gb.len() as f64;
    let broken_share = o.broken.gb as f64 / o.broken.total.max(1) as f64;
    println!(
        "GB bonds {:.3} of all, {:.3} of the {} broken",
        share, broken_share, o.broken.total
    );
    assert!(o.broken.total > 20 && broken_share > 1.5 * share);
}

#[test]
fn pulse_profiles_are_the_2d_ones_and_drive_the_block() {
    // The rectangle and a table: the same force at every step as the 2D pulse of the same
    // settings, and a rectangle of the same peak does more work than the triangle.
    let table = r#"impact.profile=[[0, 0], [20, 0.3], [60, 0.1], [90, 0]]"#;
    for extra in [vec!["impact.profile=rectangle"], vec![table]] {
        let mut o = vec![
            "impact.f_max=0.3",
            "impact.rise_steps=100",
            "impact.fall_steps=150",
        ];
        o.extend(extra.iter().copied());
        let c = fcc_config(&o).unwrap();
        let s = FccSample::build(&c).unwrap();
        let mut flat = c.clone();
        flat.lattice = brittle::RunConfig::default().lattice;
        flat.impact.radius = None;
        let two_d = brittle::Sample::build(&flat).unwrap();
        for n in 0..400 {
            assert_eq!(
                s.force_at(n),
                two_d.impact.force_at(n),
                "{extra:?} step {n}"
            );
        }
        assert!(s.force_at(50) > 0.0);
    }
    let work = |profile: &str| {
        let c = fcc_config(&[
            &format!("impact.profile={profile}"),
            "run.breaking=false",
            "impact.f_max=0.05",
        ])
        .unwrap();
        let s = FccSample::build(&c).unwrap();
        let mut e = FccEngine::<f64>::new(&s);
        e.advance(400);
        let o = e.observe().unwrap();
        // Without breaking the energy balance holds for either shape.
        let balance = (o.kinetic + o.potential - o.external_work).abs() / o.external_work;
        assert!(balance < 1e-3, "{profile}: {balance}");
        o.external_work
    };
    let (tri, rect) = (work("triangle"), work("rectangle"));
    assert!(rect > 1.5 * tri, "rectangle {rect} vs triangle {tri}");
}
