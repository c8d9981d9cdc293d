//! The FCC engine's two steps (MODEL.md section 9): the fused one-pass step against the
//! plain three-pass reference step, to the bit, with breaking, microcracks, grain
//! boundaries and the pulse, in f32 and f64, on one and two threads, on every SIMD width
//! the CPU has (`BRITTLE_SIMD` caps it for the whole process, so the width is the one
//! detected); and the reference step where the fused one does not apply.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::real::Real;
use brittle::sample_fcc::FccSample;
use common::fcc_sample as sample;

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
            o.broken.total as u64,
            o.broken.gb as u64,
            o.broken.matrix as u64,
        ]);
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
    let states = &t[t.len() - 2];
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
        let states = &t[t.len() - 2];
        assert!(
            states.iter().any(|&x| x > 0 && x != u32::MAX as u64),
            "{edge}: bonds break"
        );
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
