//! Phases on the FCC lattice (MODEL.md sections 5 and 9, "phases carry over unchanged"):
//! the grains' phases paint one matrix class per phase and one boundary class per pair,
//! as in 2D; a weak phase breaks first; phases of different stiffness run on the
//! reference step and conserve energy.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::model::ClassKind;
use common::fcc_sample;

const TWO_PHASES: &str = r#"microstructure.phases=[
    {"name": "alumina", "fraction": 0.7},
    {"name": "weak", "fraction": 0.3, "rc": 1.0004e-5}]"#;

#[test]
fn phases_paint_their_classes_and_the_weak_phase_breaks_first() {
    let s = fcc_sample(
        24,
        24,
        16,
        &[
            "microstructure.grains.radius=3",
            "microstructure.microcracks.fraction=0",
            "impact.f_max=0.3",
            TWO_PHASES,
        ],
    );
    let names: Vec<&str> = s.classes.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names[..2], ["alumina", "weak"]);
    for n in ["gb:alumina", "gb:weak", "alumina/weak"] {
        assert!(names.contains(&n), "{names:?}");
    }
    // Every bond's class is its grains' phases: the phase's own inside a grain, a
    // boundary class between two.
    let grains = s.grains.as_ref().unwrap();
    let phases = s.phases.as_ref().expect("phases");
    for (b, &[p, q]) in s.lattice.bonds.iter().enumerate() {
        let (gp, gq) = (grains.ids[p as usize], grains.ids[q as usize]);
        let class = &s.classes[s.bond_class[b] as usize];
        if gp == gq {
            assert_eq!(s.bond_class[b], phases.of_grain[gp as usize]);
        } else {
            assert_eq!(class.kind, ClassKind::Boundary);
        }
    }
    let f = phases.volume_fraction_per_phase[1];
    assert!((f - 0.3).abs() < 0.07, "{f}");
    // The weak phase's bonds (its matrix class) break more than their share.
    let mut e = FccEngine::<f32>::new(&s);
    assert_eq!(e.step_kind(), "fused", "one stiffness: the fused step");
    e.advance(400);
    let states = e.break_steps();
    let broke = |b: usize| states[b] != u32::MAX && states[b] > 0;
    let weak = |b: usize| s.bond_class[b] == 1;
    let n_weak = (0..states.len()).filter(|&b| weak(b)).count() as f64;
    let n_broken = (0..states.len()).filter(|&b| broke(b)).count() as f64;
    let weak_broken = (0..states.len()).filter(|&b| broke(b) && weak(b)).count() as f64;
    let share = n_weak / states.len() as f64;
    println!(
        "weak bonds {share:.3} of all, {:.3} of the {n_broken} broken",
        weak_broken / n_broken
    );
    assert!(n_broken > 20.0 && weak_broken / n_broken > 1.5 * share);
    assert_eq!(e.observe().unwrap().broken.total as f64, n_broken);
}

#[test]
fn phases_of_different_stiffness_conserve_energy_on_the_reference_step() {
    let soft = r#"microstructure.phases=[
        {"name": "stiff", "fraction": 0.5},
        {"name": "soft", "fraction": 0.5, "a": 2.5e-6}]"#;
    let s = fcc_sample(
        14,
        14,
        10,
        &[
            "microstructure.grains.radius=2.5",
            "microstructure.microcracks.fraction=0",
            "run.breaking=false",
            "impact.f_max=0.05",
            "run.dt=2e-10",
            soft,
        ],
    );
    let mut e = FccEngine::<f64>::new(&s);
    assert_eq!(e.step_kind(), "reference");
    e.advance(600);
    let o = e.observe().unwrap();
    let drift = (o.kinetic + o.potential - o.external_work).abs() / o.external_work;
    println!("K + V - W = {drift:.2e} of W");
    assert!(
        o.external_work > 0.0 && o.potential > 0.0 && drift < 1e-5,
        "{drift}"
    );
}
