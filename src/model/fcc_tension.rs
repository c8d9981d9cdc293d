//! The tension test of MODEL.md section 8 on the FCC lattice (section 9): along z, across
//! the layers, the grips are layer 0 and the last layer. Their displacement along z is
//! prescribed (x and y free); they move apart at a constant strain rate from the affine
//! velocity field `v_z = rate (z - z_centre)`, with which the grips move too. Stress is
//! the grips' pull averaged over the two, over the layer's area `nx ny (sqrt 3 / 2) r0^2`.

use crate::config::{Axis, BoundariesConfig, Boundary, TensionConfig};
use crate::error::{Error, Result};
use crate::lattice::fcc::FccLattice;

/// A resolved tension test on an FCC block.
#[derive(Clone, Debug, PartialEq)]
pub struct FccTension {
    /// Strain rate, 1/s.
    pub rate: f64,
    /// The middle of the block along z, m: the affine field is `rate (z - centre)`.
    pub centre: f64,
    /// Cross-section, m^2.
    pub area: f64,
    /// Velocity along z of the low (layer 0) and high grip, m/s.
    pub grip_v: [f64; 2],
}

impl FccTension {
    /// The test `cfg` describes on block `l`; its grips must be on free faces.
    pub fn new(cfg: &TensionConfig, b: &BoundariesConfig, l: &FccLattice) -> Result<Self> {
        if cfg.axis != Axis::Z {
            return Err(Error::config(
                "tension.axis",
                "must be \"z\" on the fcc lattice (across the layers; the grips are layer 0 and the last layer): pulls along x or y are not there yet",
            ));
        }
        for (key, e) in [("boundaries.top", b.top), ("boundaries.bottom", b.bottom)] {
            if e != Boundary::Free {
                return Err(Error::config(
                    key,
                    "must be \"free\" with tension along z: the grips hold that face",
                ));
            }
        }
        if l.nz < 2 {
            return Err(Error::config(
                "lattice.nz",
                "must be at least 2 for a tension test along z (two grips)",
            ));
        }
        let top = (l.nz - 1) as f64 * l.layer_spacing();
        let centre = 0.5 * top;
        let rate = cfg.strain_rate;
        Ok(FccTension {
            rate,
            centre,
            area: (l.nx * l.ny) as f64 * 3f64.sqrt() / 2.0 * l.spacing * l.spacing,
            grip_v: [rate * (0.0 - centre), rate * (top - centre)],
        })
    }

    /// The affine velocity along z of a particle at height `z` (m).
    pub fn affine_velocity(&self, z: f64) -> f64 {
        self.rate * (z - self.centre)
    }

    /// Engineering strain of the grips' separation at time `t` (s).
    pub fn strain(&self, t: f64) -> f64 {
        self.rate * t
    }

    /// Which grip particle `p` (of layer `k` of `nz`) is in: 0 low, 1 high, else none.
    pub fn grip_of(k: usize, nz: usize) -> Option<usize> {
        if k == 0 {
            Some(0)
        } else if k + 1 == nz {
            Some(1)
        } else {
            None
        }
    }
}
