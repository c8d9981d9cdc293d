//! The tension test of MODEL.md section 8 on the FCC lattice (section 9): along x (the
//! rows, a [110] direction), y (across the rows in the layers, [112]) or z (across the
//! layers, [111]). The grips are the outermost sites on each side of the axis: along x
//! the first and last site of every row, along y the first and last row of every layer,
//! along z layer 0 and the last layer. Their displacement along the axis is prescribed
//! (across it free); they move apart at a constant strain rate from the affine velocity
//! field `v = rate (x - x_centre)` along the axis, with which the grips move too (along x
//! the rows' ends zig-zag, and so do the grips). Stress is the grips' pull averaged over
//! the two, over the block's cross-section: its sites times the volume of a site
//! (`r0^3 / sqrt 2`) over their spacing along the axis.

use crate::config::{Axis, BoundariesConfig, Boundary, TensionConfig};
use crate::error::{Error, Result};
use crate::lattice::fcc::FccLattice;

/// A resolved tension test on an FCC block.
#[derive(Clone, Debug, PartialEq)]
pub struct FccTension {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// Strain rate, 1/s.
    pub rate: f64,
    /// The middle of the sites' bounding box along the axis, m: the affine field is
    /// `rate (x - centre)`.
    pub centre: f64,
    /// Cross-section, m^2.
    pub area: f64,
}

impl FccTension {
    /// The test `cfg` describes on block `l`; its grips must be on free faces.
    pub fn new(cfg: &TensionConfig, b: &BoundariesConfig, l: &FccLattice) -> Result<Self> {
        let r0 = l.spacing;
        let (axis, faces, sites, n) = match cfg.axis {
            Axis::X => (
                0,
                vec![("boundaries.left", b.left), ("boundaries.right", b.right)],
                l.ny * l.nz,
                l.nx,
            ),
            Axis::Y => (1, vec![], l.nx * l.nz, l.ny),
            Axis::Z => (
                2,
                vec![("boundaries.top", b.top), ("boundaries.bottom", b.bottom)],
                l.nx * l.ny,
                l.nz,
            ),
        };
        let name = ["x", "y", "z"][axis];
        for (key, e) in faces {
            if e != Boundary::Free {
                return Err(Error::config(
                    key,
                    format!("must be \"free\" with tension along {name}: the grips hold that face"),
                ));
            }
        }
        if n < 2 {
            let key = ["lattice.nx", "lattice.ny", "lattice.nz"][axis];
            return Err(Error::config(
                key,
                format!("must be at least 2 for a tension test along {name} (two grips)"),
            ));
        }
        // Spacing of the sites along the axis: a row, a row of the layer, a layer.
        let along = [r0, 3f64.sqrt() / 2.0 * r0, l.layer_spacing()][axis];
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in 0..l.n_particles() {
            let x = l.site(p)[axis];
            lo = lo.min(x);
            hi = hi.max(x);
        }
        Ok(FccTension {
            axis,
            rate: cfg.strain_rate,
            centre: 0.5 * (lo + hi),
            area: sites as f64 * r0.powi(3) / 2f64.sqrt() / along,
        })
    }

    /// The affine velocity along the axis of a particle at site `x` (m).
    pub fn affine_velocity(&self, x: [f64; 3]) -> f64 {
        self.rate * (x[self.axis] - self.centre)
    }

    /// Engineering strain of the grips' separation at time `t` (s).
    pub fn strain(&self, t: f64) -> f64 {
        self.rate * t
    }

    /// Which grip particle `p` of `l` is in: 0 low, 1 high, else none.
    pub fn grip_of(&self, l: &FccLattice, p: usize) -> Option<usize> {
        let ijk = l.ijk(p);
        let n = [l.nx, l.ny, l.nz][self.axis];
        match ijk[self.axis] {
            0 => Some(0),
            k if k + 1 == n => Some(1),
            _ => None,
        }
    }
}
