//! The crack surface of an FCC frame, for ParaView (and meshio, VTK, OVITO):
//! `vtk/cracks_STEP.vtu` holds a square of side [`PATCH_R0`] r0 normal to each broken bond
//! at its midpoint, at the frame's positions, so that the bonds broken across a plane
//! tile it; `vtk/cracks.pvd` collects the frames. Written beside each `frame_STEP.vtu`
//! (`--export vtk`).

use crate::engine::{INTACT, PREBROKEN};
use crate::outputs::fcc_export::FccFrame;
use crate::outputs::vtk::{data_array, step_time_ns, write_vtu_start};
use crate::sample_fcc::FccSample;

/// Side of a broken bond's square, in r0: the bonds broken across a (111) plane are r0
/// apart within it, so their squares nearly meet, and tilted as the bonds are, overlap
/// little.
pub const PATCH_R0: f64 = 0.8;
/// The collection of the crack surfaces, inside [`crate::outputs::vtk::DIR`].
pub const COLLECTION: &str = "cracks.pvd";
/// `VTK_QUAD`, VTK's cell type code.
const VTK_QUAD: u8 = 9;
const UM: f64 = 1e6;

/// The file name of the crack surface at `step`, inside [`crate::outputs::vtk::DIR`].
pub fn file(step: u32) -> String {
    format!("cracks_{step:06}.vtu")
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / n)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The four corners (m) of the square of broken bond `b` in frame `f`: centred at the
/// bond's midpoint (from its first end, across a periodic seam beside it), normal to the
/// bond as it is in the frame.
pub fn corners(s: &FccSample, f: &FccFrame, b: usize) -> [[f64; 3]; 4] {
    let l = &s.lattice;
    let [p, q] = l.bonds[b].map(|x| x as usize);
    let a = f.position(s, p);
    let r = l.reference_vector(b);
    let d = [0, 1, 2].map(|k| r[k] + f.u[q][k] - f.u[p][k]);
    let mid = [0, 1, 2].map(|k| a[k] + 0.5 * d[k]);
    let n = unit(d);
    let helper = if n[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let e1 = unit(cross(n, helper));
    let e2 = cross(n, e1);
    let h = 0.5 * PATCH_R0 * l.spacing;
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .map(|(x, y)| [0, 1, 2].map(|k| mid[k] + h * (x * e1[k] + y * e2[k])))
}

/// Writes frame `f`'s crack surface as a VTK XML UnstructuredGrid: one `VTK_QUAD` per bond
/// broken by then (pre-broken included), with its `bond`, `bond_class`, `break_step` (0:
/// pre-broken) and `break_time_ns` (-1: pre-broken); lengths in um.
pub fn write(out: &mut impl std::fmt::Write, s: &FccSample, f: &FccFrame) {
    let broken: Vec<usize> = (0..s.lattice.n_bonds())
        .filter(|&b| f.break_steps[b] != INTACT)
        .collect();
    let n = broken.len();
    let t = step_time_ns(s.dt, f.step);
    let comment = format!(
        "brittle fcc crack surface at step {} ({t} ns): a square of {PATCH_R0} r0 normal to each broken bond at its midpoint; lengths in um",
        f.step
    );
    write_vtu_start(out, &comment, (t, f.step), 4 * n, n);
    let _ = out.write_str("<CellData>\n");
    data_array(out, "Int32", "bond", 1, n, |o, c| {
        let _ = write!(o, "{}", broken[c]);
    });
    data_array(out, "Int32", "bond_class", 1, n, |o, c| {
        let _ = write!(o, "{}", s.bond_class[broken[c]]);
    });
    data_array(out, "Int32", "break_step", 1, n, |o, c| {
        let st = f.break_steps[broken[c]];
        let _ = write!(o, "{}", if st == PREBROKEN { 0 } else { st });
    });
    data_array(out, "Float64", "break_time_ns", 1, n, |o, c| {
        let st = f.break_steps[broken[c]];
        let v = if st == PREBROKEN {
            -1.0
        } else {
            step_time_ns(s.dt, st)
        };
        let _ = write!(o, "{v}");
    });
    let _ = out.write_str("</CellData>\n<Points>\n");
    data_array(out, "Float64", "position_um", 3, 4 * n, |o, k| {
        let x = corners(s, f, broken[k / 4])[k % 4].map(|v| v * UM);
        let _ = write!(o, "{:.6} {:.6} {:.6}", x[0], x[1], x[2]);
    });
    let _ = out.write_str("</Points>\n<Cells>\n");
    data_array(out, "Int64", "connectivity", 1, n, |o, c| {
        let k = 4 * c;
        let _ = write!(o, "{k} {} {} {}", k + 1, k + 2, k + 3);
    });
    data_array(out, "Int64", "offsets", 1, n, |o, c| {
        let _ = write!(o, "{}", 4 * (c + 1));
    });
    data_array(out, "UInt8", "types", 1, n, |o, _| {
        let _ = write!(o, "{VTK_QUAD}");
    });
    let _ = out.write_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_broken_bond_is_a_square_normal_to_it_at_its_midpoint() {
        let mut c = crate::RunConfig::default();
        c.lattice.kind = crate::config::LatticeKind::Fcc;
        (c.lattice.nx, c.lattice.ny, c.lattice.nz) = (6, 5, 4);
        c.microstructure.microcracks.fraction = Some(0.1);
        let s = FccSample::build(&c).unwrap();
        let l = &s.lattice;
        let mut states = crate::model::breaks::initial_states(&s.prebroken);
        states[7] = 40;
        let n = l.n_particles();
        // A frame with every particle displaced: the squares follow the deformed bonds.
        let f = FccFrame {
            step: 50,
            u: (0..n)
                .map(|p| [1e-7 * p as f64, -2e-7, 3e-8 * p as f64])
                .collect(),
            v: vec![[0.0; 3]; n],
            break_steps: states.clone(),
        };
        let broken = states.iter().filter(|&&x| x != INTACT).count();
        assert!(broken > 5);
        let mut xml = String::new();
        write(&mut xml, &s, &f);
        assert!(xml.contains(&format!(
            "NumberOfPoints=\"{}\" NumberOfCells=\"{broken}\"",
            4 * broken
        )));
        assert!(xml.contains("\n40\n"), "bond 7's break step");
        for b in (0..l.n_bonds()).filter(|&b| states[b] != INTACT) {
            let q = corners(&s, &f, b);
            let [p0, p1] = l.bonds[b].map(|x| x as usize);
            let (a, z) = (f.position(&s, p0), f.position(&s, p1));
            let mid = [0, 1, 2].map(|k| 0.5 * (a[k] + z[k]));
            let d = unit([0, 1, 2].map(|k| z[k] - a[k]));
            let centre = [0, 1, 2].map(|k| q.iter().map(|c| c[k]).sum::<f64>() / 4.0);
            for k in 0..3 {
                assert!((centre[k] - mid[k]).abs() < 1e-12, "bond {b}: centre");
            }
            let side = PATCH_R0 * l.spacing;
            for i in 0..4 {
                let e = [0, 1, 2].map(|k| q[(i + 1) % 4][k] - q[i][k]);
                let len = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
                assert!((len / side - 1.0).abs() < 1e-9, "bond {b}: side {len}");
                let dot = e[0] * d[0] + e[1] * d[1] + e[2] * d[2];
                assert!(dot.abs() < 1e-9 * side, "bond {b}: normal to the bond");
            }
        }
    }
}
