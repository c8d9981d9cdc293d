//! Tension on the FCC lattice (MODEL.md section 8 on the block of section 9): grips on
//! the outermost sites of each side of the axis, the affine start, damping relative to
//! the affine field. Against analytic values: the elastic slopes are Young's moduli along
//! [111] (z), [110] (x) and [112] (y) for `C11 = 2 C12 = 2 C44`; without breaking
//! `K + V = W` (the grips' work and the affine start counted); microcracks lower the
//! strength.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::model::fcc::FccElastic;
use brittle::outputs::fcc::strength;
use common::fcc_sample;

/// An `n x n x 16` block pulled along z at `rate`, with `extra` settings.
/// Ten blocks of 100 steps of `e`, each observation handed to `each`: the largest
/// |K + V - W| (J) and the work done after the start's kinetic energy (J).
fn balance(
    e: &mut FccEngine<f64>,
    mut each: impl FnMut(&brittle::engine::Observation),
) -> (f64, f64) {
    let k0 = e.observe().unwrap().kinetic;
    let (mut worst, mut work) = (0f64, 0.0);
    for _ in 0..10 {
        e.advance(100);
        let o = e.observe().unwrap();
        worst = worst.max((o.kinetic + o.potential - o.external_work).abs());
        work = o.external_work - k0;
        each(&o);
    }
    (worst, work)
}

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

/// The stress-strain slope of a block of `dims` pulled slowly along `axis`, Pa: 2e-4
/// strain in 2000 steps (200 ns, many transits of the block), damped against ringing
/// relative to the affine field (which adds no stress of its own), over the second half.
fn elastic_slope(dims: [usize; 3], axis: &str) -> f64 {
    let t = format!(r#"tension={{"axis": "{axis}", "strain_rate": 1e3}}"#);
    let o = [
        t.as_str(),
        "precision=f64",
        "microstructure.microcracks.fraction=0",
        "impact.f_max=0",
        "run.breaking=false",
        "run.damping=2e8",
    ];
    let s = fcc_sample(dims[0], dims[1], dims[2], &o);
    let t = s.stages[0].tension.as_ref().unwrap();
    let mut e = FccEngine::<f64>::with_threads(&s, 2).unwrap();
    assert_eq!(e.step_kind(), "fused");
    let mut points = Vec::new();
    for _ in 0..20 {
        e.advance(100);
        let o = e.observe().unwrap();
        points.push((t.strain(o.step as f64 * s.dt), o.stress));
    }
    let (a, b) = (points[9], points[19]);
    (b.1 - a.1) / (b.0 - a.0)
}

/// Young's modulus extrapolated to a block without free sides from blocks 10 and 20 sites
/// wide across `axis` (their slopes are `E (1 - c / width)`), and the two slopes.
fn extrapolated(axis: &str) -> (f64, f64, f64) {
    let dims = |w: usize| match axis {
        "x" => [16, w, w],
        "y" => [w, 16, w],
        _ => [w, w, 16],
    };
    let (s10, s20) = (elastic_slope(dims(10), axis), elastic_slope(dims(20), axis));
    (2.0 * s20 - s10, s10, s20)
}

#[test]
fn the_elastic_slopes_are_youngs_moduli_along_111_110_and_112() {
    // For C11 = 2 C12 = 2 C44 (MODEL.md section 9) the cubic compliances give
    // E_111 = 12 C44 / 5 across the layers, and E_110 = E_112 = 2 C44 in them (the (111)
    // plane is isotropic).
    let el = FccElastic::of(&pulled(1e3, &[]).material);
    for (axis, want) in [
        ("z", 12.0 * el.c44 / 5.0),
        ("x", 2.0 * el.c44),
        ("y", 2.0 * el.c44),
    ] {
        let (e_inf, s10, s20) = extrapolated(axis);
        println!(
            "{axis}: slopes {:.1} (10 wide), {:.1} (20 wide), extrapolated {:.1} GPa; want {:.1}",
            s10 / 1e9,
            s20 / 1e9,
            e_inf / 1e9,
            want / 1e9
        );
        // Narrower is softer (along x barely: the free faces keep the rows whole).
        assert!(s10 <= 1.001 * s20, "{axis}: softer when narrower");
        assert!(
            (e_inf / want - 1.0).abs() < 0.02,
            "{axis}: {e_inf:e} vs {want:e}"
        );
    }
}

#[test]
fn without_breaking_the_energy_balance_holds_and_grips_stay_on_track() {
    let s = pulled(2e5, &["run.breaking=false"]);
    let t = s.stages[0].tension.as_ref().unwrap();
    let mut e = FccEngine::<f64>::new(&s);
    assert!(e.observe().unwrap().kinetic > 0.0, "the affine start");
    let (worst, work) = balance(&mut e, |_| ());
    println!(
        "grips' work {work:e} J, max |K + V - W| = {:.2e} of it",
        worst / work
    );
    assert!(work > 0.0 && worst < 1e-4 * work, "{worst:e} vs {work:e}");
    // Every grip particle where its grip is: z displacement v_grip * t.
    let u = e.displacements();
    let layer = 14 * 14;
    let tau = 1000.0 * s.dt;
    for p in (0..layer).chain(15 * layer..16 * layer) {
        let want = t.affine_velocity(s.lattice.site(p)) * tau;
        assert!(want != 0.0 && (u[p][2] - want).abs() < 1e-12 * want.abs());
    }
}

#[test]
fn pulls_in_the_layers_keep_the_energy_balance() {
    for axis in ["x", "y"] {
        let t = format!(r#"tension={{"axis": "{axis}", "strain_rate": 2e5}}"#);
        let s = fcc_sample(
            14,
            14,
            12,
            &[
                t.as_str(),
                "precision=f64",
                "run.breaking=false",
                "microstructure.microcracks.fraction=0",
                "impact.f_max=0",
            ],
        );
        let mut e = FccEngine::<f64>::new(&s);
        let (worst, work) = balance(&mut e, |o| assert!(o.stress > 0.0, "{axis}: pulled"));
        println!(
            "{axis}: max |K + V - W| = {:.2e} of the grips' work",
            worst / work
        );
        assert!(
            work > 0.0 && worst < 1e-4 * work,
            "{axis}: {worst:e} vs {work:e}"
        );
    }
}

#[test]
fn a_pulse_beside_a_pull_in_the_layers_keeps_the_balance() {
    // The pulse on layer 0 and the grips on the rows' ends (along x) at once: both works
    // count; without either the balance would be off by the other's.
    let s = fcc_sample(
        14,
        14,
        12,
        &[
            r#"tension={"axis": "x", "strain_rate": 2e5}"#,
            r#"impact={"f_max": 0.05, "radius": 4}"#,
            "precision=f64",
            "run.breaking=false",
            "microstructure.microcracks.fraction=0",
        ],
    );
    assert!(!s.loaded.is_empty() && s.force_at(100) > 0.0);
    let mut e = FccEngine::<f64>::new(&s);
    let (worst, work) = balance(&mut e, |_| ());
    println!("max |K + V - W| = {:.2e} of the work", worst / work);
    assert!(work > 0.0 && worst < 1e-4 * work, "{worst:e} vs {work:e}");
    // The pulse's own work (alone, the same pulse) is far above the imbalance.
    let alone = fcc_sample(
        14,
        14,
        12,
        &[
            r#"impact={"f_max": 0.05, "radius": 4}"#,
            "precision=f64",
            "run.breaking=false",
            "microstructure.microcracks.fraction=0",
        ],
    );
    let mut e = FccEngine::<f64>::new(&alone);
    e.advance(1000);
    let pulse_work = e.observe().unwrap().external_work;
    assert!(pulse_work > 1e3 * worst, "{pulse_work:e} vs {worst:e}");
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
        // The run's tables include its stress-strain plot.
        let dir = std::env::temp_dir().join(format!("brittle-fcc-pull-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let states = e.break_steps().to_vec();
        let rows = brittle::outputs::bonds_table::BondRows::Broken;
        brittle::outputs::fcc_tables::write_tables(&dir, &s, &obs, &states, rows).unwrap();
        assert!(dir.join("stress_strain.png").exists() && dir.join("stress_strain.svg").exists());
        let _ = std::fs::remove_dir_all(&dir);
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
    assert!(err(&[x, "boundaries.left=fixed"]).contains("boundaries.left"));
    assert!(err(&[z, "boundaries.bottom=fixed"]).contains("boundaries.bottom"));
    assert!(err(&[z, r#"impact={"f_max": 0.3}"#]).contains("impact"));
    let on_triangle = RunConfig::from_json_with_overrides(None, &[z.to_string()])
        .and_then(|c| brittle::Sample::build(&c))
        .err()
        .unwrap()
        .to_string();
    assert!(on_triangle.contains("tension.axis"), "{on_triangle}");
}
