//! The FCC engine's two steps (MODEL.md section 9): the fused one-pass step against the
//! plain three-pass reference step, to the bit, with breaking, microcracks, grain
//! boundaries and the pulse, in f32 and f64, on one and two threads, on every SIMD width
//! the CPU has (`BRITTLE_SIMD` caps it for the whole process, so the width is the one
//! detected); with the drives of the experiments (tension, damping, stages, a sphere),
//! which the fused step takes from the reference step's own code; and the reference step
//! where the fused one does not apply.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::real::Real;
use brittle::sample_fcc::FccSample;
use common::fcc_sample as sample;
use common::{fcc_staged, strikes_in_stages};

/// Everything a run shows, as bits: displacements, velocities, break steps, and the
/// observation's energies and counts, after each of `chunks` advances.
fn trace<T: Real>(e: &mut FccEngine<'_, T>, chunks: &[u32]) -> Vec<Vec<u64>> {
    let mut out = Vec::new();
    for &n in chunks {
        e.advance(n);
        let o = e.observe().unwrap();
        let bits = |x: Vec<[f64; 3]>| x.iter().flatten().map(|v| v.to_bits()).collect();
        out.push(bits(e.displacements()));
        out.push(bits(e.velocities()));
        out.push(e.break_steps().iter().map(|&s| s as u64).collect());
        out.push(vec![
            o.kinetic.to_bits(),
            o.potential.to_bits(),
            o.external_work.to_bits(),
            o.stress.to_bits(),
            o.broken.total as u64,
            o.broken.gb as u64,
            o.broken.matrix as u64,
        ]);
        out.push(
            o.sphere
                .map_or(Vec::new(), |s| s.map(f64::to_bits).to_vec()),
        );
    }
    out
}

fn fused_equals_reference<T: Real>(s: &FccSample, chunks: &[u32]) -> Vec<Vec<u64>> {
    let mut fused = FccEngine::<T>::with_threads(s, 1).unwrap();
    assert_eq!(fused.step_kind(), "fused");
    let want = trace(&mut FccEngine::<T>::reference(s, 1).unwrap(), chunks);
    let got = trace(&mut fused, chunks);
    for (i, (a, b)) in want.iter().zip(&got).enumerate() {
        let first = a.iter().zip(b).position(|(x, y)| x != y);
        assert!(
            first.is_none(),
            "{}: item {i} differs at {first:?}",
            T::NAME
        );
    }
    // Two threads on the fused step: the same run.
    let two = trace(&mut FccEngine::<T>::with_threads(s, 2).unwrap(), chunks);
    assert!(two == got, "{}: two threads differ", T::NAME);
    got
}

#[test]
fn the_fused_step_is_the_reference_step_to_the_bit() {
    // Odd sizes (rows of both parities, all three stackings, a row length that is not a
    // multiple of the vector width), grains, microcracks and breaking under the pulse;
    // the advances split unevenly (the fused step's state between advances).
    let s = sample(
        19,
        14,
        11,
        &[
            "microstructure.grains.radius=2",
            "microstructure.grains.gb_energy_ratio=0.5",
        ],
    );
    assert!(s.classes.len() > 1, "a grain-boundary class");
    let chunks = [1, 37, 200, 262];
    let t = fused_equals_reference::<f32>(&s, &chunks);
    let states = &t[t.len() - 3];
    let broke = states
        .iter()
        .filter(|&&x| x > 0 && x != u32::MAX as u64)
        .count();
    assert!(broke > 50, "bonds break during the run: {broke}");
    fused_equals_reference::<f64>(&s, &chunks);
}

#[test]
fn a_pulse_on_a_side_face_is_the_reference_step_to_the_bit() {
    for edge in ["left", "right"] {
        let e = format!("impact.edge={edge}");
        let s = sample(
            13,
            12,
            10,
            &[&e, "impact.f_max=0.6", "impact.center=[5, 4]"],
        );
        let t = fused_equals_reference::<f32>(&s, &[40, 211]);
        assert!(any_broke(&t), "{edge}: bonds break");
        fused_equals_reference::<f64>(&s, &[70]);
    }
}

#[test]
fn thin_blocks_and_unbreakable_runs_agree_too() {
    // Two rows and two layers: every particle is on a face; no breaking.
    let s = sample(7, 2, 2, &["run.breaking=false", "impact.radius=3"]);
    fused_equals_reference::<f32>(&s, &[50, 50]);
    let s = sample(6, 5, 1, &["impact.radius=3"]);
    fused_equals_reference::<f64>(&s, &[120]);
}

#[test]
fn classes_of_different_stiffness_run_on_the_reference_step() {
    let mut s = sample(8, 8, 6, &["microstructure.grains.radius=2"]);
    assert!(FccEngine::<f32>::new(&s).step_kind() == "fused");
    s.classes[1].a *= 2.0;
    let e = FccEngine::<f32>::new(&s);
    assert_eq!(e.step_kind(), "reference");
    assert!(brittle::engine::fcc::FccFused::<f32>::with_threads(&s, 1).is_err());
}

/// Whether any bond broke in the run `trace` recorded.
fn any_broke(t: &[Vec<u64>]) -> bool {
    let states = &t[t.len() - 3];
    states.iter().any(|&x| x > 0 && x != u32::MAX as u64)
}

#[test]
fn tension_and_damping_run_on_the_fused_step_to_the_bit() {
    // A pull to failure along each axis, damped relative to the affine field, with a pulse
    // and microcracks; advances that end inside the run (the grips' state between them).
    for axis in ["z", "x", "y"] {
        let t = format!(r#"tension={{"axis": "{axis}", "strain_rate": 1e6}}"#);
        // Beside a pulse on layer 0 where the pull is in the layers.
        let f = if axis == "z" { "0" } else { "0.3" };
        let f = format!("impact.f_max={f}");
        let s = sample(11, 10, 9, &[&t, "run.damping=3e8", &f, "impact.radius=3"]);
        let got = fused_equals_reference::<f32>(&s, &[1, 60, 239]);
        assert!(any_broke(&got), "{axis}: bonds break under the pull");
        let stress = f64::from_bits(got[got.len() - 2][3]);
        assert!(stress != 0.0, "{axis}: the grips pull");
        fused_equals_reference::<f64>(&s, &[90, 10]);
    }
    // Damping alone, to rest, after a pulse.
    let s = sample(9, 8, 7, &["run.damping=1e9", "impact.f_max=0.4"]);
    fused_equals_reference::<f32>(&s, &[33, 100]);
}

#[test]
fn stages_run_on_the_fused_step_to_the_bit() {
    // An impact, a damped rest, a pull of what is left: the stage starts (centre-of-mass
    // velocity removed, affine field added, grips from where they are) fall inside
    // advances and on their ends.
    let stages = r#"[{"steps": 80, "impact": {"f_max": 0.5, "radius": 3}},
        {"steps": 40, "damping": 5e8},
        {"steps": 300, "tension": {"axis": "z", "strain_rate": 1e6}, "damping": 1e8}]"#;
    let s = fcc_staged(stages, &["microstructure.microcracks.fraction=0.03"]);
    assert!(s.staged);
    let got = fused_equals_reference::<f32>(&s, &[50, 70, 1, 299]);
    assert!(any_broke(&got));
    fused_equals_reference::<f64>(&s, &[80, 40, 120]);
    // Spheres in stages: one strikes, a damped rest, a second arrives at the moving block
    // beside a pull along x.
    let s = fcc_staged(&strikes_in_stages(), &[]);
    let got = fused_equals_reference::<f32>(&s, &[45, 50, 1, 144]);
    assert!(any_broke(&got), "the spheres break bonds");
    fused_equals_reference::<f64>(&s, &[90, 150]);
}

#[test]
fn a_sphere_runs_on_the_fused_step_to_the_bit() {
    // A fast sphere at an angle breaks bonds; on a periodic block, aimed near the seam.
    let p =
        r#"projectile={"radius": 3, "density": 3800, "speed": 2500, "angle": 25, "x": 1, "y": 5}"#;
    // Then beside a damped pull along y (a plate under load struck from above).
    let pull = r#"tension={"axis": "y", "strain_rate": 1e6}"#;
    // And on a side face.
    let side = r#"projectile={"radius": 3, "density": 3800, "speed": 2500, "angle": 25, "edge": "right", "y": 4, "z": 3}"#;
    for case in ["alone", "periodic", "pulled", "side"] {
        let mut o = vec!["impact.f_max=0", p];
        match case {
            "periodic" => o.extend(["boundaries.left=periodic", "boundaries.right=periodic"]),
            "pulled" => o.extend([pull, "run.damping=2e8"]),
            "side" => o = vec!["impact.f_max=0", side],
            _ => {}
        }
        let s = sample(12, 11, 8, &o);
        let got = fused_equals_reference::<f32>(&s, &[40, 161]);
        assert!(any_broke(&got), "{case}: the sphere breaks bonds");
        let sphere = &got[got.len() - 1];
        assert_eq!(sphere.len(), 9, "the sphere is observed");
        fused_equals_reference::<f64>(&s, &[120]);
    }
}
