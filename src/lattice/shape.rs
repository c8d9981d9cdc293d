//! The sample's shape (MODEL.md section 8): which sites of the lattice hold particles (a
//! mask picture and circular holes) and which bonds a straight crack cuts.
//!
//! Coordinates are in units of r0: site `(i, j)` is at `x = i + (j mod 2) / 2`,
//! `y = j sqrt(3) / 2`, so y grows into the sample from row 0, the impacted face.

use crate::config::{Crack, GeometryConfig};
use crate::error::{Error, Result};
use crate::lattice::fcc::FccLattice;
use crate::lattice::Lattice;

/// Position of site `p` of an `nx`-wide lattice, in r0.
pub fn site_r0(nx: usize, p: usize) -> [f64; 2] {
    let (i, j) = (p % nx, p / nx);
    [
        i as f64 + (j % 2) as f64 * 0.5,
        j as f64 * 3f64.sqrt() / 2.0,
    ]
}

/// Where a hole at `x` cuts along a lattice whose rows wrap with period `period` (r0): at
/// `x` and at its images one period either side, so a hole across the seam cuts both
/// sides (a periodic sample is a strip of an infinite plate).
fn hole_images(x: f64, period: Option<f64>) -> Vec<f64> {
    match period {
        Some(l) => vec![x - l, x, x + l],
        None => vec![x],
    }
}

/// The presence flag of every site of an `nx` x `ny` lattice under `g`'s mask and holes
/// (holes across the seam where the rows wrap, `periodic`); `None` when nothing is cut.
/// An error names the key when the mask cannot be read or the shape leaves fewer than 2
/// particles.
pub fn present_sites(
    nx: usize,
    ny: usize,
    g: &GeometryConfig,
    periodic: bool,
) -> Result<Option<Vec<bool>>> {
    if !g.cuts_sites() {
        return Ok(None);
    }
    let mut present = match &g.mask {
        Some(path) => {
            let img = read_mask(std::path::Path::new(path))?;
            let ext = [nx as f64 - 0.5, (ny as f64 - 1.0) * 3f64.sqrt() / 2.0];
            (0..nx * ny)
                .map(|p| dark(&img, site_r0(nx, p), ext))
                .collect()
        }
        None => vec![true; nx * ny],
    };
    for h in &g.holes {
        let r2 = h.radius * h.radius;
        let xs = hole_images(h.x, periodic.then_some(nx as f64));
        for (p, keep) in present.iter_mut().enumerate() {
            let [x, y] = site_r0(nx, p);
            if xs
                .iter()
                .any(|hx| (x - hx).powi(2) + (y - h.y).powi(2) < r2)
            {
                *keep = false;
            }
        }
    }
    enough_left(g, present)
}

/// The presence flag of every site of FCC block `l` (its sites; bonds unused) under `g`'s
/// mask and holes, `None` when nothing is cut: the mask is the layers' cross-section (each
/// site takes the pixel at its position in its layer, the block's x-y bounding box scaled
/// to the picture, first pixel row at y = 0), a hole without `z` a cylinder through every
/// layer, a hole with `z` a sphere (coordinates in r0 from site 0, z the depth below layer
/// 0), across the seam too where the rows wrap. Errors as [`present_sites`].
pub fn fcc_present_sites(l: &FccLattice, g: &GeometryConfig) -> Result<Option<Vec<bool>>> {
    if !g.cuts_sites() {
        return Ok(None);
    }
    let r0 = l.spacing;
    let at = |p: usize| l.site(p).map(|v| v / r0);
    let mut present = match &g.mask {
        Some(path) => {
            let img = read_mask(std::path::Path::new(path))?;
            let [ex, ey, _] = l.extent().map(|v| v / r0);
            (0..l.n_particles())
                .map(|p| {
                    let x = at(p);
                    dark(&img, [x[0], x[1]], [ex, ey])
                })
                .collect()
        }
        None => vec![true; l.n_particles()],
    };
    let (row, layer) = (3f64.sqrt() / 2.0, l.layer_spacing() / r0);
    let period = l.periodic_x.then(|| l.period_x() / r0);
    let images = g
        .holes
        .iter()
        .flat_map(|h| hole_images(h.x, period).into_iter().map(move |x| (h, x)));
    for (h, hx) in images {
        // The sites that can be inside: a box around the hole, widened by the rows' and
        // layers' shifts (at most 1.5 r0 along x, two thirds of a row along y).
        let span = |lo: f64, hi: f64, n: usize| {
            let a = lo.floor().max(0.0) as usize;
            let b = (hi.ceil() + 1.0).clamp(0.0, n as f64) as usize;
            a.min(n)..b
        };
        let ks = match h.z {
            Some(z) => span((z - h.radius) / layer, (z + h.radius) / layer, l.nz),
            None => 0..l.nz,
        };
        let js = span((h.y - h.radius) / row - 1.0, (h.y + h.radius) / row, l.ny);
        let is = span(hx - h.radius - 2.0, hx + h.radius, l.nx);
        let r2 = h.radius * h.radius;
        for k in ks {
            for j in js.clone() {
                for i in is.clone() {
                    let p = l.index(i, j, k);
                    let x = at(p);
                    let dz = h.z.map_or(0.0, |z| x[2] - z);
                    if (x[0] - hx).powi(2) + (x[1] - h.y).powi(2) + dz * dz < r2 {
                        present[p] = false;
                    }
                }
            }
        }
    }
    enough_left(g, present)
}

/// `present`, or an error naming the key if it leaves fewer than 2 particles.
fn enough_left(g: &GeometryConfig, present: Vec<bool>) -> Result<Option<Vec<bool>>> {
    let n = present.iter().filter(|&&x| x).count();
    if n < 2 {
        return Err(Error::config(
            if g.holes.is_empty() {
                "geometry.mask"
            } else {
                "geometry.holes"
            },
            format!(
                "leaves {n} of the {} sites; a sample needs at least 2 particles",
                present.len()
            ),
        ));
    }
    Ok(Some(present))
}

/// Reads a mask picture (`geometry.mask`).
fn read_mask(path: &std::path::Path) -> Result<image::RgbaImage> {
    const KEY: &str = "geometry.mask";
    let bytes = std::fs::read(path)
        .map_err(|e| Error::config(KEY, format!("cannot read {}: {e}", path.display())))?;
    Ok(image::load_from_memory(&bytes)
        .map_err(|e| {
            Error::config(
                KEY,
                format!("{} is not a readable PNG image: {e}", path.display()),
            )
        })?
        .to_rgba8())
}

/// Whether a site at `x` (r0) holds a particle under mask `img`: the pixel at its position
/// (the sites' bounding box `[0, ext]` scaled to the whole picture, first pixel row at
/// y = 0, as grain maps) is dark: luminance below one half and not transparent.
fn dark(img: &image::RgbaImage, x: [f64; 2], ext: [f64; 2]) -> bool {
    let (w, h) = img.dimensions();
    let px = ((x[0] / ext[0] * w as f64) as u32).min(w - 1);
    let py = ((x[1] / ext[1] * h as f64) as u32).min(h - 1);
    let [r, g, b, a] = img.get_pixel(px, py).0;
    let lum = 0.2126 * r as f64 + 0.7152 * g as f64 + 0.0722 * b as f64;
    a >= 128 && lum < 127.5
}

/// `cracks` as segments `[x0, y0, x1, y1]` (r0), with their images one period either side
/// where the rows wrap with period `period`: a crack across the seam cuts both sides, as
/// a hole does.
fn crack_images(cracks: &[Crack], period: Option<f64>) -> Vec<[f64; 4]> {
    cracks
        .iter()
        .flat_map(|k| {
            hole_images(0.0, period)
                .into_iter()
                .map(move |dx| [k.x0 + dx, k.y0, k.x1 + dx, k.y1])
        })
        .collect()
}

/// The bonds of `l` that properly cross any of `cracks` (endpoints excluded, so a segment
/// along a row line, or one that ends on a bond, cuts nothing there), in index order. A
/// bond across the seam of a periodic lattice is tested where it lies, from its first
/// particle along its orientation, against the cracks and their images across the seam.
pub fn crack_bonds(l: &Lattice, cracks: &[Crack]) -> Vec<usize> {
    if cracks.is_empty() {
        return Vec::new();
    }
    let segments = crack_images(cracks, l.periodic_x.then_some(l.nx as f64));
    (0..l.n_bonds())
        .filter(|&b| {
            let bond = l.bonds[b];
            let a = site_r0(l.nx, bond.p as usize);
            let u = bond.orientation.unit();
            let c = [a[0] + u[0], a[1] + u[1]];
            segments
                .iter()
                .any(|k| properly_cross(a, c, [k[0], k[1]], [k[2], k[3]]))
        })
        .collect()
}

/// The bonds of FCC block `l` that `cracks` cut through its thickness: those whose
/// projection on the layers' plane properly crosses a segment (in r0, site 0 at the
/// origin), as [`crack_bonds`] in 2D (a bond across a periodic seam where it lies beside
/// its first end, the cracks' images across the seam too); in index order.
pub fn fcc_crack_bonds(l: &FccLattice, cracks: &[Crack]) -> Vec<usize> {
    if cracks.is_empty() {
        return Vec::new();
    }
    let r0 = l.spacing;
    let segments = crack_images(cracks, l.periodic_x.then(|| l.period_x() / r0));
    (0..l.n_bonds())
        .filter(|&b| {
            // From the first end along the bond (across a periodic seam, beside it).
            let x = l.site(l.bonds[b][0] as usize);
            let r = l.reference_vector(b);
            let (a, c) = (
                [x[0] / r0, x[1] / r0],
                [(x[0] + r[0]) / r0, (x[1] + r[1]) / r0],
            );
            segments
                .iter()
                .any(|k| properly_cross(a, c, [k[0], k[1]], [k[2], k[3]]))
        })
        .collect()
}

/// Whether the open segments `ab` and `cd` cross at a single point inside both.
fn properly_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let orient = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        let v = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
        // Collinear within rounding: the site coordinates carry sqrt(3).
        if v.abs() < 1e-9 {
            0.0
        } else {
            v.signum()
        }
    };
    let (o1, o2) = (orient(a, b, c), orient(a, b, d));
    let (o3, o4) = (orient(c, d, a), orient(c, d, b));
    o1 * o2 < 0.0 && o3 * o4 < 0.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Hole;

    #[test]
    fn a_hole_on_the_seam_of_wrapping_rows_cuts_both_sides() {
        let g = GeometryConfig {
            holes: vec![crate::config::Hole {
                x: 0.0,
                y: 0.0,
                radius: 1.2,
                z: None,
            }],
            ..Default::default()
        };
        let gone = |periodic| {
            let m = present_sites(10, 4, &g, periodic).unwrap().unwrap();
            (0..40).filter(|&p| !m[p]).collect::<Vec<usize>>()
        };
        // Sites 0, 1 and 10 (x = 0.5) are within 1.2 r0 of (0, 0); wrapped, also 9 (x = 9,
        // 1 r0 from the image at x = 10) and 19 (x = 9.5, row 1).
        assert_eq!(gone(false), vec![0, 1, 10]);
        assert_eq!(gone(true), vec![0, 1, 9, 10, 19]);
    }

    #[test]
    fn holes_remove_sites_inside() {
        let gone = |radius: f64| {
            let g = GeometryConfig {
                holes: vec![Hole {
                    x: 5.0,
                    y: 0.0,
                    radius,
                    z: None,
                }],
                ..Default::default()
            };
            let m = present_sites(10, 4, &g, false).unwrap().unwrap();
            (0..40).filter(|&p| !m[p]).collect::<Vec<usize>>()
        };
        // Sites 4 and 6 of row 0 and 4, 5 of row 1 (x = 4.5, 5.5) are 1 r0 from the centre.
        assert_eq!(gone(0.9), vec![5]);
        assert_eq!(gone(1.2), vec![4, 5, 6, 14, 15]);
    }

    #[test]
    fn a_crack_across_the_seam_of_wrapping_rows_cuts_both_sides() {
        // A vertical crack at x = -0.25 (just before the seam) cuts nothing of an open
        // lattice; with wrapping rows its image at x = 9.75 cuts the bonds spanning it,
        // as a crack at 9.75 does.
        let crack = |x: f64| Crack {
            x0: x,
            y0: -1.0,
            x1: x,
            y1: 10.0,
        };
        let open = Lattice::new(10, 6, 1.0).unwrap();
        assert!(crack_bonds(&open, &[crack(-0.25)]).is_empty());
        let wrapped = Lattice::with_shape(10, 6, 1.0, None, true).unwrap();
        let seam = crack_bonds(&wrapped, &[crack(-0.25)]);
        assert!(!seam.is_empty());
        assert_eq!(seam, crack_bonds(&wrapped, &[crack(9.75)]));
    }

    #[test]
    fn a_crack_cuts_the_bonds_it_crosses_and_not_those_along_it() {
        let l = Lattice::new(10, 6, 1.0).unwrap();
        // A vertical segment at x = 4.25 from y = -1 to 10 crosses each row's bond 4-5
        // (between x = 4 and 5 on even rows) and 3-4 (x = 3.5..4.5 on odd rows), and the
        // diagonals that span x = 4.25.
        let cut = crack_bonds(
            &l,
            &[Crack {
                x0: 4.25,
                y0: -1.0,
                x1: 4.25,
                y1: 10.0,
            }],
        );
        let horiz = cut
            .iter()
            .filter(|&&b| l.bonds[b].orientation as u8 == 0)
            .count();
        assert_eq!(horiz, 6);
        // Every row pair has one diagonal spanning x = 4.25 (+60 from even rows, -60 from
        // odd ones).
        assert_eq!(cut.len(), 6 + 5);
        // Along row 0 from x = 2 to 7: collinear with the bonds, crosses nothing.
        assert!(crack_bonds(
            &l,
            &[Crack {
                x0: 2.0,
                y0: 0.0,
                x1: 7.0,
                y1: 0.0
            }]
        )
        .is_empty());
    }
}
