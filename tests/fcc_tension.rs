//! Tension along z on the FCC lattice (MODEL.md section 8 on the block of section 9):
//! grips on layer 0 and the last layer, the affine start, damping relative to the affine
//! field. Against analytic values: the elastic slope is Young's modulus along [111],
//! `E_111 = 12 C44 / 5` for `C11 = 2 C12 = 2 C44`; without breaking `K + V = W` (the grips'
//! work and the affine start counted); microcracks lower the strength.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::model::fcc::FccElastic;
use brittle::outputs::fcc::strength;
use common::fcc_sample;

/// An `n x n x 16` block pulled along z at `rate`, with `extra` settings.
fn pulled_n(n: usize, rate: f64, extra: &[&str]) -> brittle::sample_fcc::FccSample {
    let t = format!(r#"tension={{"axis": "z", "strain_rate": {rate}}}"#);
    let mut o = vec![
        t.as_str(),
        "precision=f64",
        "microstructure.microcracks.fraction=0",
        "impact.f_max=0",
    ];
    o.extend_from_slice(extra);
    fcc_sample(n, n, 16, &o)
}

/// A 14 x 14 x 16 block pulled along z.
fn pulled(rate: f64, extra: &[&str]) -> brittle::sample_fcc::FccSample {
    pulled_n(14, rate, extra)
}

/// The stress-strain slope of an `n x n x 16` block pulled slowly, Pa: 2e-4 strain in
/// 2000 steps (200 ns, about 14 transits of the block), damped against ringing relative
/// to the affine field (which adds no stress of its own), over the second half.
fn elastic_slope(n: usize) -> f64 {
    let s = pulled_n(n, 1e3, &["run.breaking=false", "run.damping=2e8"]);
    let t = s.stages[0].tension.as_ref().unwrap();
    let mut e = FccEngine::<f64>::with_threads(&s, 2).unwrap();
    assert_eq!(e.step_kind(), "reference");
    let mut points = Vec::new();
    for _ in 0..20 {
        e.advance(100);
        let o = e.observe().unwrap();
        points.push((t.strain(o.step as f64 * s.dt), o.stress));
    }
    let (a, b) = (points[9], points[19]);
    (b.1 - a.1) / (b.0 - a.0)
}

#[test]
fn the_elastic_slope_is_youngs_modulus_along_111() {
    // The free sides' sites hold fewer bonds: a block's slope is E (1 - c / n); two
    // widths give E.
    let (s10, s20) = (elastic_slope(10), elastic_slope(20));
    let e_inf = 2.0 * s20 - s10;
    let el = FccElastic::of(&pulled(1e3, &[]).material);
    let e_111 = 12.0 * el.c44 / 5.0;
    println!(
        "slopes {:.1} (10 wide), {:.1} (20 wide), extrapolated {:.1} GPa; E_111 {:.1} GPa",
        s10 / 1e9,
        s20 / 1e9,
        e_inf / 1e9,
        e_111 / 1e9
    );
    assert!(s10 < s20 && s20 < e_111, "softer when narrower");
    assert!(
        (e_inf / e_111 - 1.0).abs() < 0.015,
        "{e_inf:e} vs {e_111:e}"
    );
}

#[test]
fn without_breaking_the_energy_balance_holds_and_grips_stay_on_track() {
    let s = pulled(2e5, &["run.breaking=false"]);
    let t = s.stages[0].tension.as_ref().unwrap();
    let mut e = FccEngine::<f64>::new(&s);
    let k0 = e.observe().unwrap().kinetic;
    assert!(k0 > 0.0, "the affine start");
    let (mut worst, mut work) = (0f64, 0.0);
    for _ in 0..10 {
        e.advance(100);
        let o = e.observe().unwrap();
        worst = worst.max((o.kinetic + o.potential - o.external_work).abs());
        work = o.external_work - k0;
    }
    println!(
        "grips' work {work:e} J, max |K + V - W| = {:.2e} of it",
        worst / work
    );
    assert!(work > 0.0 && worst < 1e-4 * work, "{worst:e} vs {work:e}");
    // Every grip particle where its grip is: z displacement v_grip * t.
    let u = e.displacements();
    let layer = 14 * 14;
    let tau = 1000.0 * s.dt;
    for p in 0..layer {
        assert!((u[p][2] - t.grip_v[0] * tau).abs() < 1e-12 * t.grip_v[0].abs() * tau);
        let q = 15 * layer + p;
        assert!((u[q][2] - t.grip_v[1] * tau).abs() < 1e-12 * t.grip_v[1] * tau);
    }
}

#[test]
fn a_block_pulled_to_failure_has_a_strength_and_microcracks_lower_it() {
    let run = |fraction: &str| {
        let f = format!("microstructure.microcracks.fraction={fraction}");
        let s = pulled(1e5, &["precision=f32", &f, "run.damping=1e8"]);
        let mut e = FccEngine::<f32>::new(&s);
        let mut obs = vec![e.observe().unwrap()];
        for _ in 0..40 {
            e.advance(25);
            obs.push(e.observe().unwrap());
        }
        let (peak, at) = strength(&s, &obs).unwrap();
        let last = obs.last().unwrap();
        (peak, at, last.stress, last.broken.total)
    };
    let intact = run("0");
    let cracked = run("0.065");
    println!("intact: {intact:?}; 6.5% microcracks: {cracked:?}");
    // Failure: the stress peaks, then falls as bonds break.
    assert!(intact.0 > 1e8 && intact.2 < 0.5 * intact.0 && intact.3 > 100);
    assert!(intact.1 > 0.0 && intact.1 < 1e-2);
    assert!(cracked.0 < 0.95 * intact.0, "{cracked:?} vs {intact:?}");
}

#[test]
fn tension_on_fcc_is_refused_where_it_does_not_apply() {
    use brittle::RunConfig;
    let err = |o: &[&str]| -> String {
        let mut all = vec![
            "lattice.kind=fcc",
            "lattice.nx=8",
            "lattice.ny=8",
            "lattice.nz=6",
        ];
        all.extend_from_slice(o);
        let all: Vec<String> = all.iter().map(|s| s.to_string()).collect();
        RunConfig::from_json_with_overrides(None, &all)
            .and_then(|c| brittle::sample_fcc::FccSample::build(&c))
            .expect_err("refused")
            .to_string()
    };
    let x = r#"tension={"axis": "x", "strain_rate": 1e6}"#;
    let z = r#"tension={"axis": "z", "strain_rate": 1e6}"#;
    assert!(err(&[x]).contains("tension.axis"));
    assert!(err(&[z, "boundaries.bottom=fixed"]).contains("boundaries.bottom"));
    assert!(err(&[z, r#"impact={"f_max": 0.3}"#]).contains("impact"));
    let on_triangle = RunConfig::from_json_with_overrides(None, &[z.to_string()])
        .and_then(|c| brittle::Sample::build(&c))
        .err()
        .unwrap()
        .to_string();
    assert!(on_triangle.contains("tension.axis"), "{on_triangle}");
}
