//! The faces of an FCC block that loads act on: their axes, and the disc of a face's
//! particles a pulse pushes (MODEL.md section 9's impact, on any face).

use crate::config::Edge;
use crate::error::{num, Error, Result};
use crate::lattice::fcc::FccLattice;

/// The axis normal to a block's `face` (the impact faces: `top` layer 0, `bottom` the
/// last layer, `left` and `right` the first and last site of every row) and the two axes
/// that span it.
pub fn face_axes(face: Edge) -> (usize, [usize; 2]) {
    match face {
        Edge::Top | Edge::Bottom => (2, [0, 1]),
        Edge::Left | Edge::Right => (0, [1, 2]),
    }
}

/// The present particles of `face` closer than `radius` (r0) to `centre` (m, in the
/// face's two axes; `None`: the middle of the face's bounding box), ascending; an error if
/// there are none.
pub fn face_disc(
    l: &FccLattice,
    radius: f64,
    centre: Option<[f64; 2]>,
    face: Edge,
) -> Result<Vec<u32>> {
    let (_, axes) = face_axes(face);
    let sites: Vec<usize> = match face {
        Edge::Top => (0..l.nx * l.ny).collect(),
        Edge::Bottom => ((l.nz - 1) * l.nx * l.ny..l.n_particles()).collect(),
        Edge::Left => (0..l.ny * l.nz).map(|r| r * l.nx).collect(),
        Edge::Right => (0..l.ny * l.nz).map(|r| r * l.nx + l.nx - 1).collect(),
    };
    let at = |p: usize| {
        let x = l.site(p);
        axes.map(|a| x[a])
    };
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &p in &sites {
        let x = at(p);
        for d in 0..2 {
            lo[d] = lo[d].min(x[d]);
            hi[d] = hi[d].max(x[d]);
        }
    }
    let given = centre.is_some();
    let centre = centre.unwrap_or([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])]);
    let r = radius * l.spacing;
    let loaded: Vec<u32> = sites
        .iter()
        .filter(|&&p| {
            let x = at(p);
            l.is_present(p) && (x[0] - centre[0]).powi(2) + (x[1] - centre[1]).powi(2) < r * r
        })
        .map(|&p| p as u32)
        .collect();
    if loaded.is_empty() {
        let [x, y] = centre.map(|c| c / l.spacing);
        let [a, b] = axes.map(|a| ["x", "y", "z"][a]);
        let span = |d: usize| format!("[{:.1}, {:.1}]", lo[d] / l.spacing, hi[d] / l.spacing);
        return Err(Error::config(
            if given {
                "impact.center"
            } else {
                "impact.radius"
            },
            format!(
                "a disc of {} r0 around [{}, {}] r0 (in {a}, {b}) holds no particle of the {} face (its sites span {} x {} r0, less those geometry.mask and geometry.holes remove: move the centre onto the sample, or widen impact.radius)",
                num(radius),
                num(x),
                num(y),
                face.name(),
                span(0),
                span(1),
            ),
        ));
    }
    Ok(loaded)
}
