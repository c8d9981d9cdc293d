//! Studies on the FCC lattice (MODEL.md section 9): seeded runs of conditions on the CPU
//! engine, their records against the engine run alone, resumption, fragments of a 3D
//! block, and what an fcc study refuses before it runs.

use brittle::engine::fcc::FccEngine;
use brittle::experiments::runner::{run_study_records, StudyOptions};
use brittle::experiments::study::Study;
use brittle::lattice::fcc::FccLattice;
use brittle::model::breaks::INTACT;
use brittle::observers::fragments::fragments_of;
use brittle::sample_fcc::FccSample;

const STUDY: &str = r#"{
  "name": "3D: damage against microcrack density",
  "base": {"lattice": {"kind": "fcc", "nx": 12, "ny": 12, "nz": 9},
           "impact": {"f_max": 0.4, "radius": 4},
           "run": {"steps": 400, "observe_every": 50}},
  "grid": {"microstructure.microcracks.fraction": [0.0, 0.05]},
  "seeds": 2,
  "seed": 3
}"#;

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-fcc-study-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn an_fcc_study_runs_its_seeds_and_resumes() {
    let study = Study::from_json(STUDY).unwrap();
    assert_eq!(study.runs.len(), 4);
    let dir = tmp("runs");
    let opts = StudyOptions::cpu(2, None);
    let done = run_study_records(&study, &dir, &opts).unwrap();
    assert_eq!((done.rows.len(), done.n_new), (4, 4));
    let n_bonds = FccLattice::bond_count(12, 12, 9);
    for (row, spec) in done.rows.iter().zip(&study.runs) {
        // The record is the engine's run of that config, alone.
        let s = FccSample::build(&spec.config).unwrap();
        let mut e = FccEngine::<f32>::new(&s);
        e.advance(400);
        let o = e.observe().unwrap();
        assert_eq!(row.n_broken, o.broken.total, "run {}", row.run);
        assert_eq!(row.series.n_broken.last(), Some(&o.broken.total));
        assert_eq!(row.series.step.len(), 9);
        let want_pre = if spec.condition == 0 {
            0
        } else {
            (0.05 * n_bonds as f64).round() as u32
        };
        assert_eq!(row.n_prebroken, want_pre);
        assert!(row.n_broken > 0 && row.first_break_step.is_some());
        assert!(row.n_fragments >= 1 && row.largest_fragment as usize <= 12 * 12 * 9);
    }
    // The two seeds of the microcracked condition draw different cracks.
    assert_ne!(done.rows[2].n_broken, done.rows[3].n_broken);
    assert!(dir.join("conditions.csv").exists());
    // Run again into the same directory: nothing is redone, the records stay.
    let again = run_study_records(&study, &dir, &opts).unwrap();
    assert_eq!(again.n_new, 0);
    assert_eq!(again.rows, done.rows);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_block_cut_between_two_layers_is_two_fragments() {
    let l = FccLattice::new(6, 5, 8, 1.0).unwrap();
    let layer = |p: u32| l.ijk(p as usize)[2];
    let states: Vec<u32> = l
        .bonds
        .iter()
        .map(|&[p, q]| {
            if layer(p) < 3 && layer(q) >= 3 {
                7
            } else {
                INTACT
            }
        })
        .collect();
    let whole = fragments_of(l.n_particles(), l.bonds.iter().copied(), &states, 6, |_| {
        true
    });
    assert_eq!(whole.n_fragments, 1, "before the bonds break at step 7");
    let cut = fragments_of(l.n_particles(), l.bonds.iter().copied(), &states, 7, |_| {
        true
    });
    assert_eq!(cut.n_fragments, 2);
    assert_eq!(cut.largest, 6 * 5 * 5);
    assert_eq!(cut.distribution, vec![(6 * 5 * 3, 1), (6 * 5 * 5, 1)]);
}

#[test]
fn an_fcc_study_refuses_what_the_fcc_engine_lacks_before_it_runs() {
    let with = |key: &str, value: &str| {
        STUDY.replace(
            r#""grid": {"microstructure.microcracks.fraction": [0.0, 0.05]}"#,
            &format!(r#""grid": {{"{key}": [{value}]}}"#),
        )
    };
    let err = |text: String| Study::from_json(&text).unwrap_err().to_string();
    // A sphere aimed off the block's face, named.
    let off = r#"null, {"radius": 5, "speed": 100, "density": 3800, "edge": "left", "z": 40}"#;
    let e = err(with("projectile", off));
    assert!(e.contains("projectile.z"), "{e}");
    // More microcracks than bonds, with the block's bond count.
    let e = err(with("microstructure.microcracks.count", "1000000"));
    let n = FccLattice::bond_count(12, 12, 9);
    assert!(
        e.contains("microcracks.count") && e.contains(&n.to_string()),
        "{e}"
    );
    // A disc off every particle, and a time step past the FCC stability limit.
    assert!(err(with("impact.radius", "0.01")).contains("impact.radius"));
    assert!(err(with("run.dt", "1e-8")).contains("run.dt"));
    // Grains too large for the block.
    let e = err(with("microstructure.grains.radius", "30"));
    assert!(e.contains("grains.radius"), "{e}");
}
