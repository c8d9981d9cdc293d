//! Fixed faces of an FCC block (`boundaries.*`: top = layer 0, bottom = the last layer,
//! left and right = the first and last site of every row), against what they must do: a
//! fixed face reflects a compressive pulse as compression and a free one as tension; its
//! particles never move; energy is conserved; the fused and reference steps agree to the
//! bit.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::sample_fcc::FccSample;
use common::fcc_sample;

/// A compressive pulse on the whole of layer 0 of an 8 x 8 x 60 column runs down to its
/// last layer and back. The mean z velocity of layer `probe` over the incident pulse's
/// passage and over the reflected one's.
fn plane_wave_probe(bottom: &str) -> (f64, f64) {
    let probe = 40;
    let s = fcc_sample(
        8,
        8,
        60,
        &[
            "precision=f64",
            "run.breaking=false",
            "microstructure.microcracks.fraction=0",
            "impact.radius=100",
            "impact.f_max=0.01",
            "impact.rise_steps=50",
            "impact.fall_steps=50",
            &format!("boundaries.bottom={bottom}"),
        ],
    );
    assert_eq!(s.loaded.len(), 64, "all of layer 0");
    // c_111 = 13,572 m/s, layers 8.165 um apart (0.6 ns): the front reaches layer 40 at
    // ~24 ns (step 240), the 10 ns pulse has passed it by ~36 ns; the reflection from 19
    // layers below comes back 22.9 ns after the incident pulse.
    let mut e = FccEngine::<f64>::new(&s);
    let layer = 64;
    let (mut incident, mut reflected) = (0.0, 0.0);
    for step in 1..=700u32 {
        e.advance(1);
        let v = e.velocities();
        let vz: f64 = (0..layer).map(|i| v[probe * layer + i][2]).sum::<f64>() / layer as f64;
        if (220..380).contains(&step) {
            incident += vz;
        }
        if (450..640).contains(&step) {
            reflected += vz;
        }
    }
    (incident, reflected)
}

#[test]
fn a_fixed_face_reflects_compression_and_a_free_face_tension() {
    let (inc_fixed, ref_fixed) = plane_wave_probe("fixed");
    let (inc_free, ref_free) = plane_wave_probe("free");
    println!(
        "fixed: incident {inc_fixed:e} reflected {ref_fixed:e}; free: {inc_free:e} {ref_free:e}"
    );
    // The incident pulse pushes the probe into the block (+z), the same either way.
    assert!(inc_fixed > 0.0 && (inc_fixed / inc_free - 1.0).abs() < 1e-9);
    // A fixed face sends compression back: particles move back up (-z).
    assert!(
        ref_fixed < -0.6 * inc_fixed,
        "fixed: {ref_fixed:e} vs {inc_fixed:e}"
    );
    // A free face sends tension back: particles keep moving down (+z).
    assert!(
        ref_free > 0.6 * inc_free,
        "free: {ref_free:e} vs {inc_free:e}"
    );
}

/// A 12 x 11 x 9 block with its bottom, left and right faces fixed, pushed by `f_max`,
/// plus `extra` settings.
fn held_block(precision: &str, breaking: bool, f_max: f64, extra: &[&str]) -> FccSample {
    let mut o = vec![
        format!("precision={precision}"),
        format!("run.breaking={breaking}"),
        "boundaries.bottom=fixed".into(),
        "boundaries.left=fixed".into(),
        "boundaries.right=fixed".into(),
        format!("impact.f_max={f_max}"),
    ];
    o.extend(extra.iter().map(|x| x.to_string()));
    let o: Vec<&str> = o.iter().map(String::as_str).collect();
    fcc_sample(12, 11, 9, &o)
}

/// The worst `|K + V - W|` over a run of 16 x `chunk` steps of `s` (f64), relative to
/// the final work, and the final displacements and velocities.
fn balance(s: &FccSample, chunk: u32) -> (f64, Vec<[f64; 3]>, Vec<[f64; 3]>) {
    common::fcc_balance(s, chunk, 16)
}

#[test]
fn fixed_faces_never_move_and_energy_is_conserved() {
    let s = held_block("f64", false, 0.05, &[]);
    let held: Vec<usize> = (0..s.lattice.n_particles())
        .filter(|&p| s.is_held(p))
        .collect();
    // The last layer, and the first and last site of the other layers' rows.
    assert_eq!(held.len(), 12 * 11 + 8 * 11 * 2);
    let (err, u, v) = balance(&s, 25);
    assert!(held.iter().all(|&p| u[p] == [0.0; 3] && v[p] == [0.0; 3]));
    assert!(u.iter().any(|x| x[2] != 0.0), "the rest moves");
    // Fixed faces do no work: the balance holds with their reactions left out, to
    // Verlet's error, which the reflections off the faces raise above a free block's
    // (5e-6) and which falls as dt^2 (4x here; a missing work term would not fall).
    // The same run (pulse, duration) at half the time step.
    let half = held_block(
        "f64",
        false,
        0.05,
        &[
            "run.dt=5e-11",
            "impact.rise_steps=500",
            "impact.fall_steps=500",
        ],
    );
    let (err_half, _, _) = balance(&half, 50);
    println!("max |K + V - W| / W = {err:.2e} at dt, {err_half:.2e} at dt / 2");
    assert!(err < 4e-4 && err_half < err / 3.0, "{err:e} {err_half:e}");
}

#[test]
fn the_fused_and_reference_steps_agree_on_fixed_faces() {
    for precision in ["f32", "f64"] {
        let s = held_block(precision, true, 0.6, &[]);
        let bits =
            |u: Vec<[f64; 3]>| -> Vec<u64> { u.iter().flatten().map(|x| x.to_bits()).collect() };
        let (a, b) = if precision == "f32" {
            let mut a = FccEngine::<f32>::with_threads(&s, 2).unwrap();
            let mut b = FccEngine::<f32>::reference(&s, 1).unwrap();
            assert_eq!(a.step_kind(), "fused");
            a.advance(300);
            b.advance(300);
            assert_eq!(a.break_steps(), b.break_steps());
            (bits(a.displacements()), bits(b.displacements()))
        } else {
            let mut a = FccEngine::<f64>::with_threads(&s, 2).unwrap();
            let mut b = FccEngine::<f64>::reference(&s, 1).unwrap();
            a.advance(300);
            b.advance(300);
            assert!(a.observe().unwrap().broken.total > 0, "bonds break");
            assert_eq!(a.break_steps(), b.break_steps());
            (bits(a.displacements()), bits(b.displacements()))
        };
        assert!(a == b, "{precision}: fused and reference differ");
    }
}

#[test]
fn a_pulse_on_the_bottom_face_pushes_up_into_the_block() {
    // The disc on the last layer, pushing along -z: the energy balance holds (the work's
    // sign follows the force's) and the damage is near the bottom.
    let s = fcc_sample(
        14,
        14,
        12,
        &[
            "impact.edge=bottom",
            "precision=f64",
            "run.breaking=false",
            "impact.f_max=0.05",
        ],
    );
    let l = &s.lattice;
    let last = (l.nz - 1) * l.nx * l.ny;
    assert!(!s.loaded.is_empty() && s.loaded.iter().all(|&p| p as usize >= last));
    assert!(s.force_at(100) < 0.0);
    let (err, u, _) = balance(&s, 25);
    assert!(err < 1e-4, "{err:e}");
    let p = s.loaded[s.loaded.len() / 2] as usize;
    assert!(u[p][2] < 0.0, "the loaded face moves up into the block");
    // The damage sits by the loaded face: deeper than the middle from the bottom, less
    // deep from the top.
    let mean_depth = |edge: &str| {
        let e_ = format!("impact.edge={edge}");
        let strong = fcc_sample(14, 14, 16, &[&e_, "impact.f_max=0.4"]);
        let l = &strong.lattice;
        let mut e = FccEngine::<f32>::new(&strong);
        e.advance(300);
        let states = e.break_steps();
        let depth: Vec<f64> = (0..l.n_bonds())
            .filter(|&b| states[b] > 0 && states[b] != u32::MAX)
            .map(|b| {
                let [p, q] = l.bonds[b];
                0.5 * (l.site(p as usize)[2] + l.site(q as usize)[2])
            })
            .collect();
        let bottom = l.site(l.n_particles() - 1)[2];
        assert!(depth.len() > 50, "{edge}: {} bonds broke", depth.len());
        depth.iter().sum::<f64>() / depth.len() as f64 / bottom
    };
    let (from_top, from_bottom) = (mean_depth("top"), mean_depth("bottom"));
    println!("mean depth of the broken bonds: {from_top:.2} from the top, {from_bottom:.2} from the bottom");
    assert!(
        from_top < 0.4 && from_bottom > 0.6,
        "{from_top} {from_bottom}"
    );
    // A fixed bottom under the pulse is refused.
    let e = brittle::RunConfig::from_json_with_overrides(
        None,
        &[
            "lattice.kind=fcc",
            "lattice.nz=6",
            "impact.edge=bottom",
            "boundaries.bottom=fixed",
        ]
        .map(String::from),
    )
    .and_then(|c| FccSample::build(&c))
    .expect_err("refused");
    assert!(e.to_string().contains("boundaries.bottom"), "{e}");
}

#[test]
fn a_pulse_on_a_side_face_pushes_along_x_and_gives_the_pulse_s_impulse() {
    for (edge, sign) in [("left", 1.0), ("right", -1.0)] {
        let e = format!("impact.edge={edge}");
        let s = fcc_sample(
            12,
            14,
            12,
            &[
                &e,
                "run.breaking=false",
                "impact.f_max=0.05",
                "impact.radius=3",
            ],
        );
        let l = &s.lattice;
        let i = if sign > 0.0 { 0 } else { l.nx - 1 };
        assert!(!s.loaded.is_empty());
        assert!(
            s.loaded.iter().all(|&p| l.ijk(p as usize)[0] == i),
            "{edge}"
        );
        // The disc is centred on the face: its particles' mean y and z are the face's.
        let mean = |d: usize| {
            s.loaded.iter().map(|&p| l.site(p as usize)[d]).sum::<f64>() / s.loaded.len() as f64
        };
        let ext = l.extent();
        assert!((mean(1) / ext[1] - 0.5).abs() < 0.1 && (mean(2) / ext[2] - 0.5).abs() < 0.1);
        assert_eq!(s.load_axis(), 0);
        assert_eq!(s.force_at(100).signum(), sign);
        let (err, u, v) = balance(&s, 25);
        assert!(err < 1e-4, "{edge}: {err:e}");
        let p = s.loaded[s.loaded.len() / 2] as usize;
        assert!(
            u[p][0] * sign > 0.0,
            "{edge}: the loaded face moves into the block"
        );
        // Momentum along x is the pulse's impulse (Verlet's half kicks: the trapezoid of
        // the force over each step), and none goes along y or z.
        let steps = 16 * 25;
        let impulse: f64 = (0..steps)
            .map(|n| 0.5 * (s.force_at(n) + s.force_at(n + 1)) * s.dt)
            .sum::<f64>()
            * s.loaded.len() as f64;
        let m = s.material.mass;
        let px: f64 = v.iter().map(|v| m * v[0]).sum();
        let pz: f64 = v.iter().map(|v| m * v[2]).sum();
        assert!(
            (px / impulse - 1.0).abs() < 1e-9,
            "{edge}: {px:e} vs {impulse:e}"
        );
        assert!(pz.abs() < 1e-9 * impulse.abs(), "{edge}: {pz:e}");
    }
    // A pull along z beside a pulse on a side: the grips hold layers 0 and the last; the
    // pulse loads a face they leave free, and the balance holds with the grips' work.
    let s = fcc_sample(
        12,
        12,
        10,
        &[
            "impact.edge=left",
            "impact.f_max=0.05",
            "run.breaking=false",
            r#"tension={"axis": "z", "strain_rate": 1e5}"#,
        ],
    );
    let (err, _, _) = balance(&s, 25);
    assert!(err < 1e-4, "pull along z beside a side pulse: {err:e}");
    // A side pulse on a fixed side, or on a face the grips hold, is refused by name.
    for (extra, key) in [
        ("boundaries.left=fixed", "boundaries.left"),
        (
            r#"tension={"axis": "x", "strain_rate": 1e5}"#,
            "impact.edge",
        ),
    ] {
        let e = brittle::RunConfig::from_json_with_overrides(
            None,
            &[
                "lattice.kind=fcc",
                "lattice.nz=6",
                "impact.edge=left",
                extra,
            ]
            .map(String::from),
        )
        .and_then(|c| FccSample::build(&c))
        .expect_err("refused");
        assert!(e.to_string().contains(key), "{extra}: {e}");
    }
}
