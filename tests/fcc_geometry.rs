//! `geometry.cracks` on the FCC lattice: a segment in the layers' plane (r0, site 0 at the
//! origin) cuts every bond whose projection crosses it, through every layer: a crack
//! through the block's thickness. A block cut fully in two is two fragments; microcracks
//! are drawn among the uncut bonds; an edge notch lowers the strength.

mod common;

use brittle::engine::fcc::FccEngine;
use brittle::observers::fragments::fragments_of;
use brittle::outputs::fcc::strength;
use brittle::sample_fcc::FccSample;
use common::fcc_sample;

/// A crack along x at `y` r0 (between rows in every layer: site heights are multiples of
/// sqrt(3)/6 r0) from x = `x0` to `x1`.
fn crack(x0: f64, x1: f64, y: f64) -> String {
    format!(r#"geometry.cracks=[{{"x0": {x0}, "y0": {y}, "x1": {x1}, "y1": {y}}}]"#)
}

fn fragments(s: &FccSample) -> usize {
    let l = &s.lattice;
    let states: Vec<u32> = s
        .prebroken
        .iter()
        .map(|&b| if b { 0 } else { u32::MAX })
        .collect();
    fragments_of(l.n_particles(), l.bonds.iter().copied(), &states, 0, |_| {
        true
    })
    .n_fragments
}

#[test]
fn a_crack_across_the_block_cuts_it_in_two_through_every_layer() {
    let y = 8.0 * 3f64.sqrt() / 2.0 + 0.14;
    let whole = fcc_sample(16, 18, 6, &["microstructure.microcracks.fraction=0"]);
    let cut = fcc_sample(
        16,
        18,
        6,
        &[
            "microstructure.microcracks.fraction=0",
            &crack(-3.0, 20.0, y),
        ],
    );
    assert_eq!(fragments(&whole), 1);
    assert_eq!(fragments(&cut), 2);
    // The cut bonds are exactly those with one end on each side of the plane.
    let l = &cut.lattice;
    let below = |p: u32| l.site(p as usize)[1] / l.spacing < y;
    for (b, &[p, q]) in l.bonds.iter().enumerate() {
        assert_eq!(cut.prebroken[b], below(p) != below(q), "bond {b}");
    }
    // Microcracks are drawn among the uncut bonds: their count is exact.
    let n_cut = cut.prebroken.iter().filter(|&&b| b).count();
    let both = fcc_sample(
        16,
        18,
        6,
        &[
            r#"microstructure.microcracks={"count": 500}"#,
            &crack(-3.0, 20.0, y),
        ],
    );
    assert_eq!(both.prebroken.iter().filter(|&&b| b).count(), n_cut + 500);
}

#[test]
fn an_edge_notch_lowers_the_strength_across_it() {
    let y = 10.0 * 3f64.sqrt() / 2.0 + 0.14;
    let run = |extra: &[&str]| {
        let mut o = vec![
            r#"tension={"axis": "y", "strain_rate": 1e5}"#,
            "impact.f_max=0",
            "microstructure.microcracks.fraction=0",
            "run.damping=1e8",
        ];
        o.extend_from_slice(extra);
        let s = fcc_sample(20, 22, 6, &o);
        let mut e = FccEngine::<f32>::new(&s);
        let mut obs = vec![e.observe().unwrap()];
        for _ in 0..40 {
            e.advance(25);
            obs.push(e.observe().unwrap());
        }
        strength(&s, &obs).unwrap().0
    };
    let intact = run(&[]);
    // From the left face to the middle of the block.
    let notch = crack(-3.0, 10.0, y);
    let notched = run(&[&notch]);
    println!(
        "intact {:.3} GPa, notched {:.3} GPa",
        intact / 1e9,
        notched / 1e9
    );
    assert!(notched < 0.85 * intact, "{notched:e} vs {intact:e}");
}

#[test]
fn more_microcracks_than_bonds_are_refused_on_fcc() {
    let err = |o: &str| {
        let all: Vec<String> = [
            "lattice.kind=fcc",
            "lattice.nx=8",
            "lattice.ny=8",
            "lattice.nz=4",
            o,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        brittle::RunConfig::from_json_with_overrides(None, &all)
            .and_then(|c| FccSample::build(&c))
            .expect_err("refused")
            .to_string()
    };
    let count = err("microstructure.microcracks.count=100000");
    assert!(count.contains("microcracks"), "{count}");
}

#[test]
fn a_crack_across_the_seam_of_a_periodic_block_cuts_at_its_image() {
    // A crack across the rows just before x = 0: nothing there on an open block; where
    // the rows wrap it cuts the bonds across the seam, as its image one period on does.
    let across =
        |x: f64| format!(r#"geometry.cracks=[{{"x0": {x}, "y0": -1, "x1": {x}, "y1": 30}}]"#);
    let cut = |x: f64, periodic: bool| {
        let mut o = vec![
            "microstructure.microcracks.fraction=0".to_string(),
            across(x),
        ];
        if periodic {
            o.extend([
                "boundaries.left=periodic".into(),
                "boundaries.right=periodic".into(),
            ]);
        }
        let o: Vec<&str> = o.iter().map(String::as_str).collect();
        let s = fcc_sample(12, 10, 4, &o);
        let set: Vec<usize> = (0..s.prebroken.len()).filter(|&b| s.prebroken[b]).collect();
        set
    };
    assert!(cut(-0.2, false).is_empty());
    let seam = cut(-0.2, true);
    assert!(seam.len() > 40, "{}", seam.len());
    assert_eq!(seam, cut(11.8, true));
}
