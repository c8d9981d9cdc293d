//! Unit tests of the 2D VTK files.

use super::*;
use crate::engine::State;
use crate::engine::{INTACT, PREBROKEN};
use crate::RunConfig;

fn sample() -> Sample {
    let o: Vec<String> = ["lattice.nx=12", "lattice.ny=5", "impact.width=4"]
        .map(String::from)
        .to_vec();
    Sample::build(&RunConfig::from_json_with_overrides(None, &o).unwrap()).unwrap()
}

fn frame(s: &Sample) -> Frame {
    let n = s.lattice.n_particles();
    let mut state = State {
        ux: vec![0.0; n],
        uy: vec![0.0; n],
        vx: vec![0.0; n],
        vy: vec![0.0; n],
    };
    for p in 0..n {
        state.ux[p] = 1e-9 * p as f64;
        state.vx[p] = 3.0;
        state.vy[p] = -4.0;
    }
    let mut break_steps = vec![INTACT; s.lattice.n_bonds()];
    break_steps[1] = 7;
    break_steps[4] = PREBROKEN;
    Frame {
        step: 10,
        state,
        break_steps,
    }
}

/// The whitespace-separated values of the `DataArray` called `name`, and its
/// number of components.
fn array(xml: &str, name: &str) -> (Vec<f64>, usize) {
    let tag = format!("Name=\"{name}\"");
    let start = xml.find(&tag).unwrap_or_else(|| panic!("no array {name}"));
    let head_end = start + xml[start..].find('>').unwrap();
    let head = &xml[start..head_end];
    let comps = head
        .split("NumberOfComponents=\"")
        .nth(1)
        .map_or(1, |r| r[..r.find('"').unwrap()].parse().unwrap());
    let body = &xml[head_end + 1..];
    let body = &body[..body.find("</DataArray>").unwrap()];
    (
        body.split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect(),
        comps,
    )
}

fn attr(xml: &str, name: &str) -> usize {
    let r = xml.split(&format!("{name}=\"")).nth(1).unwrap();
    r[..r.find('"').unwrap()].parse().unwrap()
}

#[test]
fn every_array_has_a_value_per_point_or_cell() {
    let s = sample();
    let f = frame(&s);
    let xml = vtu_frame(&s, &f);
    let (n, nb) = (s.lattice.n_particles(), s.lattice.n_bonds());
    assert_eq!(attr(&xml, "NumberOfPoints"), n);
    assert_eq!(attr(&xml, "NumberOfCells"), nb + n);
    // Tags balance.
    for t in [
        "VTKFile",
        "UnstructuredGrid",
        "Piece",
        "PointData",
        "CellData",
        "Points",
        "Cells",
        "FieldData",
    ] {
        assert_eq!(xml.matches(&format!("<{t}")).count(), 1, "{t}");
        assert_eq!(xml.matches(&format!("</{t}>")).count(), 1, "{t}");
    }
    assert_eq!(
        xml.matches("<DataArray").count(),
        xml.matches("</DataArray>").count()
    );
    for name in [
        "id",
        "displacement_um",
        "velocity_m_per_s",
        "speed_m_per_s",
        "broken_bonds",
        "grain",
        "position_um",
    ] {
        let (v, c) = array(&xml, name);
        assert_eq!(v.len(), n * c, "{name}");
    }
    for name in [
        "bond",
        "bond_class",
        "broken",
        "break_step",
        "types",
        "offsets",
    ] {
        assert_eq!(array(&xml, name).0.len(), nb + n, "{name}");
    }
    let (t, _) = array(&xml, "TimeValue");
    assert_eq!(t, vec![time_ns(&s, 10)]);
}

#[test]
fn cells_are_the_bonds_then_the_particles() {
    let s = sample();
    let f = frame(&s);
    let xml = vtu_frame(&s, &f);
    let (n, nb) = (s.lattice.n_particles(), s.lattice.n_bonds());
    let conn = array(&xml, "connectivity").0;
    let offsets = array(&xml, "offsets").0;
    let types = array(&xml, "types").0;
    assert_eq!(conn.len(), 2 * nb + n);
    assert_eq!(*offsets.last().unwrap() as usize, conn.len());
    let mut start = 0;
    for c in 0..nb + n {
        let end = offsets[c] as usize;
        let pts = &conn[start..end];
        if c < nb {
            assert_eq!(types[c], 3.0);
            let b = s.lattice.bonds[c];
            assert_eq!(pts, [b.p as f64, b.q as f64]);
        } else {
            assert_eq!(types[c], 1.0);
            assert_eq!(pts, [(c - nb) as f64]);
        }
        start = end;
    }
}

#[test]
fn a_wrap_bond_ends_at_its_far_particle_s_image_beside_the_near_one() {
    let o: Vec<String> = [
        "lattice.nx=12",
        "lattice.ny=5",
        "impact.width=4",
        "boundaries.left=periodic",
        "boundaries.right=periodic",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let s = Sample::build(&RunConfig::from_json_with_overrides(None, &o).unwrap()).unwrap();
    let l = &s.lattice;
    let wraps = (0..l.n_bonds()).filter(|&b| l.wraps(b)).count();
    assert!(wraps >= l.ny, "{wraps} wrap bonds");
    let xml = vtu_frame(&s, &frame(&s));
    let pos = array(&xml, "position_um").0;
    let n = l.n_particles();
    assert_eq!(pos.len(), 3 * (n + wraps));
    assert_eq!(array(&xml, "id").0.len(), n + wraps);
    let conn = array(&xml, "connectivity").0;
    let r0_um = l.spacing * 1e6;
    for b in 0..l.n_bonds() {
        let (p, q) = (conn[2 * b] as usize, conn[2 * b + 1] as usize);
        let d = (pos[3 * p] - pos[3 * q]).hypot(pos[3 * p + 1] - pos[3 * q + 1]);
        // Every line is about one bond long (not the strip's width).
        assert!((d / r0_um - 1.0).abs() < 1e-2, "bond {b}: {d} um");
        assert_eq!(q >= n, l.wraps(b), "bond {b}");
    }
}

#[test]
fn values_read_back() {
    let s = sample();
    let f = frame(&s);
    let xml = vtu_frame(&s, &f);
    let (n, nb) = (s.lattice.n_particles(), s.lattice.n_bonds());
    let steps = array(&xml, "break_step").0;
    assert_eq!(
        (steps[0], steps[1], steps[4], steps[nb]),
        (-1.0, 7.0, 0.0, -1.0)
    );
    let broken = array(&xml, "broken").0;
    assert_eq!(broken.iter().sum::<f64>(), 2.0);
    // Each broken bond counts at both its ends.
    assert_eq!(array(&xml, "broken_bonds").0.iter().sum::<f64>(), 4.0);
    assert!(array(&xml, "speed_m_per_s").0.iter().all(|&v| v == 5.0));
    let pos = array(&xml, "position_um").0;
    let site = s.lattice.site(3);
    assert!((pos[9] - (site[0] + 3e-9) * 1e6).abs() < 1e-5);
    assert_eq!(array(&xml, "id").0[n - 1], n as f64);
}

#[test]
fn the_collection_lists_each_frame_with_its_time_in_ns() {
    let s = sample();
    let text = pvd(&s, &[0, 250]);
    assert_eq!(text.matches("<DataSet ").count(), 2);
    assert!(text.contains("timestep=\"0\" group=\"\" part=\"0\" file=\"frame_000000.vtu\""));
    assert!(text.contains(&format!(
        "timestep=\"{}\" group=\"\" part=\"0\" file=\"frame_000250.vtu\"",
        time_ns(&s, 250)
    )));
}

#[test]
fn only_our_files_are_ours() {
    assert!(is_ours("run.pvd") && is_ours("frame_000100.vtu") && is_ours("frame_1.vtk"));
    assert!(!is_ours("notes.vtu") && !is_ours("frame_1.png"));
}
