//! Stages on the FCC lattice (MODEL.md section 8 on section 9's block): an impact, a
//! damped relaxation, then a tension test of the damaged block across its layers: its
//! residual strength. The energy balance holds across stages (the stage start's change of
//! kinetic energy counted as work), a weak pulse leaves the strength as it was, a strong
//! one lowers it.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::experiments::fcc_run::simulate_fcc;
use brittle::outputs::fcc::{residual_strength, strength};
use brittle::sample_fcc::FccSample;
use brittle::RunConfig;

/// A 14 x 14 x 16 block with `stages` (JSON) and `extra` settings.
fn staged(stages: &str, extra: &[&str]) -> (RunConfig, FccSample) {
    let stages = format!("stages={stages}");
    let mut o = vec!["run.observe_every=25", stages.as_str()];
    o.extend_from_slice(extra);
    let c = common::fcc_config(14, 14, 16, &o);
    let s = FccSample::build(&c).unwrap();
    (c, s)
}

const PULL: &str = r#"{"steps": 1000, "name": "pull", "tension": {"axis": "z", "strain_rate": 1e5}, "damping": 1e8}"#;

/// Impact of `f_max`, relaxation, tension: the run's residual strength, Pa.
fn residual(f_max: f64) -> (f64, brittle::outputs::fcc::FccSummary) {
    let stages = format!(
        r#"[{{"steps": 600, "name": "impact", "impact": {{"f_max": {f_max}, "radius": 4}}}},
            {{"steps": 400, "name": "relax", "damping": 2e8}}, {PULL}]"#
    );
    let (c, s) = staged(&stages, &[]);
    let mut e = FccEngine::<f32>::new(&s);
    let run = simulate_fcc(&s, &mut e, &c, &[], &mut |_| Ok(()), &mut |_| Ok(())).unwrap();
    let r = residual_strength(&s, &run.observations).unwrap();
    (r, run.summary)
}

#[test]
fn an_impact_lowers_the_strength_left_and_a_weak_one_does_not() {
    let (c, s) = staged(&format!("[{PULL}]"), &[]);
    let mut e = FccEngine::<f32>::new(&s);
    let run = simulate_fcc(&s, &mut e, &c, &[], &mut |_| Ok(()), &mut |_| Ok(())).unwrap();
    let intact = strength(&s, &run.observations).unwrap().0;
    let (weak, _) = residual(0.01);
    let (strong, summary) = residual(0.6);
    println!(
        "intact {:.3} GPa, after a weak pulse {:.3}, after a strong one {:.3}",
        intact / 1e9,
        weak / 1e9,
        strong / 1e9
    );
    assert!((weak / intact - 1.0).abs() < 0.05, "{weak:e} vs {intact:e}");
    assert!(strong < 0.9 * intact, "{strong:e} vs {intact:e}");
    // Per stage: its steps and breaks (they add up to the run's) and the pull's peak.
    let st = summary.stages.as_ref().unwrap();
    let names: Vec<&str> = st.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["impact", "relax", "pull"]);
    assert_eq!((st[0].first_step, st[2].last_step), (0, 2000));
    assert!(st[0].n_broken > 0 && st[2].n_broken > 0);
    assert_eq!(st.iter().map(|s| s.n_broken).sum::<u32>(), summary.n_broken);
    assert_eq!(st[2].peak_stress_pa, summary.residual_strength_pa);
    assert!(st[0].peak_stress_pa.is_none());
}

#[test]
fn the_energy_balance_holds_across_stages() {
    // A pulse, then a pull of the moving block without breaking (no damping: nothing is
    // dissipated): K + V = W, the stage start's change of kinetic energy counted.
    let stages = r#"[{"steps": 500, "impact": {"f_max": 0.05, "radius": 4}},
        {"steps": 500, "tension": {"axis": "z", "strain_rate": 1e5}}]"#;
    let (c, s) = staged(stages, &["precision=f64", "run.breaking=false"]);
    let mut e = FccEngine::<f64>::new(&s);
    assert_eq!(e.step_kind(), "fused");
    let run = simulate_fcc(&s, &mut e, &c, &[], &mut |_| Ok(()), &mut |_| Ok(())).unwrap();
    let obs = &run.observations;
    let work = obs.last().unwrap().external_work;
    let worst = obs
        .iter()
        .map(|o| (o.kinetic + o.potential - o.external_work).abs())
        .fold(0.0, f64::max);
    println!("max |K + V - W| = {:.2e} of W", worst / work);
    assert!(work > 0.0 && worst < 1e-4 * work, "{worst:e} vs {work:e}");
    // The pull's stress is 0 before its stage and positive in it.
    let before = obs
        .iter()
        .filter(|o| o.step <= 500)
        .all(|o| o.stress == 0.0);
    assert!(before && obs.last().unwrap().stress > 0.0);
    // The time series names its stage.
    let csv = brittle::outputs::fcc::timeseries_csv(&s, obs, &run.crack_advance_um);
    assert!(csv.starts_with(concat!(
        "step,time_ns,n_broken,n_broken_matrix,n_broken_gb,n_broken_0,n_broken_p60,",
        "n_broken_m60,n_broken_layer,kinetic_j,potential_j,external_work_j,energy_balance_j,",
        "stage,strain,stress_pa,crack_tip_advance_um\n"
    )));
    assert!(
        csv.lines().last().unwrap().contains(",1,"),
        "the last row is stage 1"
    );
}

#[test]
fn stages_on_fcc_refuse_what_they_cannot_run() {
    let err = |stages: &str| {
        let o = vec![
            "lattice.kind=fcc".to_string(),
            "lattice.nz=8".into(),
            "lattice.nx=10".into(),
            "lattice.ny=10".into(),
            format!("stages={stages}"),
        ];
        RunConfig::from_json_with_overrides(None, &o)
            .and_then(|c| FccSample::build(&c))
            .expect_err("refused")
            .to_string()
    };
    let both = r#"[{"steps": 10, "impact": {"f_max": 0.1}, "tension": {"axis": "z", "strain_rate": 1e5}}]"#;
    assert!(err(both).contains("stages.0.impact"));
    let discs = r#"[{"steps": 10, "impact": {"f_max": 0.1}}, {"steps": 10, "impact": {"f_max": 0.1, "radius": 2}}]"#;
    assert!(err(discs).contains("stages.1.impact"));
    let bad = r#"[{"steps": 10, "tension": {"axis": "x", "strain_rate": -1}}]"#;
    assert!(
        err(bad).contains("stages.0.tension.strain_rate"),
        "{}",
        err(bad)
    );
    // A stage's sphere is aimed on its face, at a free face its grips do not hold.
    let depth_on_top =
        r#"[{"steps": 10, "projectile": {"radius": 5, "mass": 1e-9, "speed": 100, "z": 2}}]"#;
    assert!(
        err(depth_on_top).contains("stages.0.projectile.z"),
        "{}",
        err(depth_on_top)
    );
    let gripped = r#"[{"steps": 10, "tension": {"axis": "z", "strain_rate": 1e5},
        "projectile": {"radius": 5, "mass": 1e-9, "speed": 100}}]"#;
    assert!(err(gripped).contains("stages.0.projectile.edge"));
    let far = r#"[{"steps": 10}, {"steps": 10, "projectile": {"radius": 3, "mass": 1e-9, "speed": 100, "x": 90}}]"#;
    assert!(err(far).contains("stages.1.projectile.x"), "{}", err(far));
}

#[test]
fn spheres_in_stages_keep_the_balance_and_a_strike_lowers_the_strength() {
    // Two strikes one after the other without breaking or damping: each sphere comes in
    // with its kinetic energy and leaves with its kinetic and contact energy, so
    // K + V = W across both (the second backed off from the moving block).
    let strike = |speed: u32, x: u32| {
        format!(
            r#"{{"steps": 400, "projectile": {{"radius": 3, "density": 3800, "speed": {speed}, "x": {x}, "y": 7}}}}"#
        )
    };
    let stages = format!("[{}, {}]", strike(500, 5), strike(700, 9));
    let (c, s) = staged(&stages, &["precision=f64", "run.breaking=false"]);
    assert!(s.stages.iter().all(|st| st.projectile.is_some()));
    let mut e = FccEngine::<f64>::new(&s);
    let run = simulate_fcc(&s, &mut e, &c, &[], &mut |_| Ok(()), &mut |_| Ok(())).unwrap();
    let obs = &run.observations;
    let work = obs.iter().map(|o| o.external_work).fold(0.0, f64::max);
    let worst = obs
        .iter()
        .map(|o| (o.kinetic + o.potential - o.external_work).abs())
        .fold(0.0, f64::max);
    println!("max |K + V - W| = {:.2e} of W", worst / work);
    assert!(worst < 1e-3 * work, "{worst:e} vs {work:e}");
    // Both spheres touched the block: the second stage's sphere is observed there.
    let touched = |k: u32| {
        obs.iter()
            .filter(|o| o.step > 400 * k && o.step <= 400 * (k + 1))
            .any(|o| o.sphere.is_some_and(|f| f[6..].iter().any(|&x| x != 0.0)))
    };
    assert!(touched(0) && touched(1));
    // A fast strike, a damped rest and a pull: less strength left than after none.
    let after = |speed: u32| {
        let strike = format!(
            r#"{{"steps": 500, "projectile": {{"radius": 4, "density": 3800, "speed": {speed}}}}}"#
        );
        let stages = format!(r#"[{strike}, {{"steps": 300, "damping": 2e8}}, {PULL}]"#);
        let (c, s) = staged(&stages, &[]);
        let mut e = FccEngine::<f32>::new(&s);
        let run = simulate_fcc(&s, &mut e, &c, &[], &mut |_| Ok(()), &mut |_| Ok(())).unwrap();
        residual_strength(&s, &run.observations).unwrap()
    };
    let (slow, fast) = (after(10), after(3000));
    println!("residual strength after a 10 m/s strike {slow:.3e} Pa, a 3000 m/s one {fast:.3e} Pa");
    assert!(fast < 0.97 * slow, "{fast:e} vs {slow:e}");
}
