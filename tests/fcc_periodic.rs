//! Periodic left and right faces on the FCC lattice (`boundaries.left = right =
//! "periodic"`): the rows wrap, so the block is a slab of a plate infinite along x. The
//! bonds are the pairs at r0 by the nearest image; every site of a row is then alike, so a
//! pulse on the whole of layer 0 moves every site of a row the same, to the bit; energy is
//! conserved; the fused step and the GPU kernels are the reference step's run.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::lattice::fcc::FccLattice;
use brittle::sample_fcc::FccSample;
use common::{fcc_balance, fcc_sample, gpu};

const PERIODIC: [&str; 2] = ["boundaries.left=periodic", "boundaries.right=periodic"];

fn periodic(nx: usize, ny: usize, nz: usize, extra: &[&str]) -> FccSample {
    let mut o = PERIODIC.to_vec();
    o.extend_from_slice(extra);
    fcc_sample(nx, ny, nz, &o)
}

/// Every pair of sites at `r0` by the nearest image along x (period `nx r0`), brute force.
fn periodic_pairs(l: &FccLattice) -> Vec<[u32; 2]> {
    let x: Vec<[f64; 3]> = (0..l.n_particles()).map(|p| l.site(p)).collect();
    let period = l.nx as f64 * l.spacing;
    let mut pairs = Vec::new();
    for p in 0..x.len() {
        for q in p + 1..x.len() {
            let mut dx = x[q][0] - x[p][0];
            dx -= period * (dx / period).round();
            let d2 = dx * dx + (x[q][1] - x[p][1]).powi(2) + (x[q][2] - x[p][2]).powi(2);
            if (d2.sqrt() / l.spacing - 1.0).abs() < 1e-6 {
                pairs.push([p as u32, q as u32]);
            }
        }
    }
    pairs
}

#[test]
fn the_rows_wrap_and_every_site_of_an_inner_row_has_twelve_neighbours() {
    for (nx, ny, nz) in [(5, 4, 4), (6, 5, 3), (7, 4, 5)] {
        let s = periodic(nx, ny, nz, &["impact.radius=2"]);
        let l = &s.lattice;
        assert!(l.periodic_x);
        assert_eq!(l.bonds, periodic_pairs(l), "{nx} x {ny} x {nz}");
        assert_eq!(FccLattice::bond_count_of(nx, ny, nz, true), l.n_bonds());
        assert!(l.n_bonds() > FccLattice::bond_count(nx, ny, nz));
        let mut count = vec![0; l.n_particles()];
        for &[p, q] in &l.bonds {
            count[p as usize] += 1;
            count[q as usize] += 1;
        }
        for (p, &c) in count.iter().enumerate() {
            let [_, j, k] = l.ijk(p);
            if (1..ny - 1).contains(&j) && (1..nz - 1).contains(&k) {
                assert_eq!(c, 12, "site {p} of {nx} x {ny} x {nz}");
            }
        }
        // Each wrapping bond's vector is the slot's, beside its first end.
        assert!((0..l.n_bonds()).any(|b| l.wraps(b)));
        for b in 0..l.n_bonds() {
            let r = l.reference_vector(b);
            assert!(
                ((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt() / l.spacing - 1.0).abs() < 1e-9
            );
        }
    }
}

#[test]
fn a_plane_pulse_moves_every_site_of_a_row_alike_and_conserves_energy() {
    // The disc covers all of layer 0: the load is the same on every site of a row.
    let s = periodic(
        9,
        8,
        12,
        &[
            "impact.radius=100",
            "run.breaking=false",
            "impact.f_max=0.05",
            "microstructure.microcracks.fraction=0",
        ],
    );
    let l = &s.lattice;
    assert_eq!(s.loaded.len(), l.nx * l.ny);
    let (err, u, _) = fcc_balance(&s, 40, 12);
    assert!(err < 1e-4, "{err:e}");
    for p in 0..l.n_particles() {
        let [i, j, k] = l.ijk(p);
        let first = u[l.index(0, j, k)];
        assert_eq!(
            u[p].map(f64::to_bits),
            first.map(f64::to_bits),
            "site {i} of row {j}, layer {k}"
        );
    }
    // With free sides the row's ends move otherwise.
    let free = fcc_sample(
        9,
        8,
        12,
        &[
            "impact.radius=100",
            "run.breaking=false",
            "impact.f_max=0.05",
        ],
    );
    let mut e = FccEngine::<f64>::new(&free);
    e.advance(480);
    let u = e.displacements();
    let (a, b) = (
        u[free.lattice.index(0, 4, 6)],
        u[free.lattice.index(4, 4, 6)],
    );
    assert_ne!(a, b);
}

#[test]
fn the_fused_step_and_the_gpu_run_a_periodic_block_as_the_reference_step() {
    let s = periodic(11, 10, 9, &["impact.f_max=0.7", "impact.center=[1, 4]"]);
    let trace = |e: &mut FccEngine<f32>| {
        let mut t = Vec::new();
        for n in [60, 170] {
            e.advance(n);
            let o = e.observe().unwrap();
            t.push((
                e.displacements(),
                (*e).break_steps().to_vec(),
                o.kinetic.to_bits(),
                o.potential.to_bits(),
            ));
        }
        t
    };
    let mut fused = FccEngine::<f32>::with_threads(&s, 1).unwrap();
    assert_eq!(fused.step_kind(), "fused");
    let a = trace(&mut fused);
    let b = trace(&mut FccEngine::<f32>::reference(&s, 1).unwrap());
    assert!(a == b, "fused and reference differ");
    assert!(
        a == trace(&mut FccEngine::<f32>::with_threads(&s, 2).unwrap()),
        "two threads"
    );
    // Bonds across the seam break: the disc sits on it.
    let l = &s.lattice;
    let states = &a[1].1;
    assert!((0..l.n_bonds()).any(|b| l.wraps(b) && states[b] > 0 && states[b] != u32::MAX));
    on_gpu(&s, &a);
}

type Trace = Vec<(Vec<[f64; 3]>, Vec<u32>, u64, u64)>;

/// The GPU engine's run of `s` against the CPU's trace `want` (skipped without an adapter).
fn on_gpu(s: &FccSample, want: &Trace) {
    use brittle::engine::fcc::FccStepping;
    let Some(g) = gpu("the_fused_step_and_the_gpu_run_a_periodic_block_as_the_reference_step")
    else {
        return;
    };
    let mut e = brittle::engine::gpu::fcc::GpuFccEngine::new(&g, s).unwrap();
    for (n, want) in [60, 170].into_iter().zip(want) {
        e.advance(n).unwrap();
        let o = e.observe().unwrap();
        assert!(
            e.displacements().unwrap() == want.0,
            "gpu displacements after {n}"
        );
        assert!(
            e.break_steps().unwrap() == want.1,
            "gpu break steps after {n}"
        );
        assert_eq!(
            (o.kinetic.to_bits(), o.potential.to_bits()),
            (want.2, want.3)
        );
    }
}

#[test]
fn a_periodic_block_refuses_what_the_wrap_rules_out() {
    let err = |extra: &[&str]| {
        let mut o: Vec<String> = ["lattice.kind=fcc", "lattice.nz=6"]
            .map(String::from)
            .to_vec();
        o.extend(PERIODIC.iter().chain(extra).map(|s| s.to_string()));
        brittle::RunConfig::from_json_with_overrides(None, &o)
            .and_then(|c| FccSample::build(&c))
            .expect_err("refused")
            .to_string()
    };
    assert!(err(&["lattice.nx=4"]).contains("lattice.nx"));
    assert!(err(&["impact.edge=left"]).contains("boundaries.left"));
    assert!(err(&[r#"tension={"axis": "x", "strain_rate": 1e5}"#]).contains("boundaries.left"));
    assert!(err(&["boundaries.right=free"]).contains("boundaries.left"));
}

#[test]
fn the_exports_of_a_periodic_block_say_so_and_draw_no_bond_across_it() {
    let dir = common::run_with_exports(
        "fcc-periodic",
        &[
            "lattice.kind=fcc",
            "lattice.nx=10",
            "lattice.ny=8",
            "lattice.nz=6",
            "impact.radius=3",
            "impact.f_max=0.4",
            "run.steps=200",
            "run.observe_every=100",
            PERIODIC[0],
            PERIODIC[1],
        ],
    );
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let r0_um = 10.0;
    let xyz = read("trajectory.xyz");
    let head = xyz.lines().nth(1).unwrap();
    assert!(head.contains("pbc=\"T F F\""), "{head}");
    assert!(
        head.starts_with(&format!("Lattice=\"{} 0 0", 10.0 * r0_um)),
        "{head}"
    );
    assert!(read("trajectory.dump").contains("ITEM: BOX BOUNDS pp ff ff\n-2.5 97.5\n"));
    assert!(read("data/sample_000200.data").contains("\n-2.5 97.5 xlo xhi\n"));
    // Every bond of the .vtu joins points about r0 apart: those across the seam end at an
    // image of the far particle.
    let vtu = read("vtk/frame_000200.vtu");
    let array = |name: &str| -> Vec<f64> {
        let a = vtu.split(&format!("Name=\"{name}\"")).nth(1).unwrap();
        let a = &a[a.find('>').unwrap() + 1..a.find("</DataArray>").unwrap()];
        a.split_whitespace().map(|v| v.parse().unwrap()).collect()
    };
    let x = array("position_um");
    let conn = array("connectivity");
    let s = periodic(10, 8, 6, &["impact.radius=3"]);
    let (n, nb) = (s.lattice.n_particles(), s.lattice.n_bonds());
    let wrapping = (0..nb).filter(|&b| s.lattice.wraps(b)).count();
    assert!(wrapping > 0);
    assert_eq!(x.len(), 3 * (n + wrapping));
    for b in 0..nb {
        let (p, q) = (conn[2 * b] as usize, conn[2 * b + 1] as usize);
        let d: f64 = (0..3)
            .map(|c| (x[3 * q + c] - x[3 * p + c]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(d < 1.5 * r0_um, "bond {b}: {d} um");
    }
}
