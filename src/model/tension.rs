//! The tension test of MODEL.md section 8: grips, the outermost row (or column) on each
//! side of the axis, move apart at a constant strain rate; their displacement along the
//! axis is prescribed, across it free. The run starts from the affine velocity field
//! `v = rate (x - x_centre)` along the axis (a grip that started suddenly would send a
//! stress wave of `rho c v` into the sample), and optional viscous damping acts on the
//! velocity relative to that field, so it adds no stress of its own.
//!
//! The grips move with that field: each grip particle's displacement along the axis is
//! `rate t (x - x_centre)` (along x, the rows' ends zig-zag, and so do the grips), so the
//! whole sample is strained homogeneously where the lattice allows.
//!
//! Stress is the grips' pull (the force they apply outward, the negative of the bonds'
//! force on them, averaged over the two grips) over the cross-section: `nx r0 x r0` for a
//! pull across the rows (y), `ny (sqrt 3 / 2) r0 x r0` along them (x).

use crate::config::{Axis, BoundariesConfig, Boundary, TensionConfig};
use crate::error::{Error, Result};
use crate::real::Real;

/// A resolved tension test.
#[derive(Clone, Debug, PartialEq)]
pub struct Tension {
    /// 0 = x, 1 = y.
    pub axis: usize,
    /// Strain rate, 1/s.
    pub rate: f64,
    /// The centre of the sites' bounding box along the axis, m: the affine field is
    /// `rate (x - centre)`.
    pub centre: f64,
    /// Spacing, m.
    r0: f64,
    /// Cross-section the stress is taken over, m^2.
    pub area: f64,
    nx: usize,
    ny: usize,
}

impl Tension {
    /// The test `cfg` describes on an `nx` x `ny` lattice of spacing `r0`; grips must be
    /// on free, non-periodic edges.
    pub fn new(
        cfg: &TensionConfig,
        b: &BoundariesConfig,
        nx: usize,
        ny: usize,
        r0: f64,
    ) -> Result<Self> {
        let h = 3f64.sqrt() / 2.0 * r0;
        let (axis, edges, area) = match cfg.axis {
            Axis::Y => (
                1,
                [("boundaries.top", b.top), ("boundaries.bottom", b.bottom)],
                nx as f64 * r0 * r0,
            ),
            Axis::X => (
                0,
                [("boundaries.left", b.left), ("boundaries.right", b.right)],
                ny as f64 * h * r0,
            ),
            Axis::Z => {
                return Err(Error::config(
                    "tension.axis",
                    "\"z\" (across the layers) applies to the fcc lattice; the triangle pulls along \"x\" or \"y\"",
                ))
            }
        };
        let centre = centre(axis, nx, ny, r0);
        for (key, e) in edges {
            if e != Boundary::Free {
                return Err(Error::config(
                    key,
                    format!(
                        "must be \"free\" with tension along {}: the grips hold that edge",
                        if axis == 0 { "x" } else { "y" }
                    ),
                ));
            }
        }
        Ok(Tension {
            axis,
            rate: cfg.strain_rate,
            centre,
            r0,
            area,
            nx,
            ny,
        })
    }

    /// Which grip particle `p` is in: `Some(-1.0)` the low one (row 0 or column 0),
    /// `Some(1.0)` the high one, `None` neither.
    pub fn grip_of(&self, p: usize) -> Option<f64> {
        let (i, j) = (p % self.nx, p / self.nx);
        let (k, n) = if self.axis == 1 {
            (j, self.ny)
        } else {
            (i, self.nx)
        };
        if k == 0 {
            Some(-1.0)
        } else if k + 1 == n {
            Some(1.0)
        } else {
            None
        }
    }

    /// The affine velocity along the axis of a particle at site `x` (m).
    pub fn affine_velocity(&self, x: [f64; 2]) -> f64 {
        self.rate * (x[self.axis] - self.centre)
    }

    /// The position along the axis of the low and high grip's particle in row `j`, m
    /// (along x the rows' ends zig-zag by half a spacing).
    pub fn grip_sites(&self, j: usize) -> [f64; 2] {
        if self.axis == 1 {
            [0.0, 2.0 * self.centre]
        } else {
            let shift = (j % 2) as f64 * 0.5 * self.r0;
            [shift, (self.nx - 1) as f64 * self.r0 + shift]
        }
    }

    /// The velocity along the axis of the low and high grip, on even and odd rows
    /// (`[parity][grip]`), m/s.
    pub fn grip_velocities(&self) -> [[f64; 2]; 2] {
        [0, 1].map(|parity| {
            self.grip_sites(parity)
                .map(|x| self.affine_velocity([x, x]))
        })
    }

    /// The grips' velocity rounded to `T` and their displacement, `T` of the velocity times
    /// `tau` (s since the stage started), as both engines prescribe them (`[parity][grip]`).
    pub fn grip_motion<T: Real>(&self, tau: f64) -> ([[T; 2]; 2], [[T; 2]; 2]) {
        let v = self.grip_velocities();
        (
            v.map(|v| v.map(T::from_f64)),
            v.map(|v| v.map(|v| T::from_f64(v * tau))),
        )
    }

    /// Engineering strain of the grips' separation at time `t`.
    pub fn strain(&self, t: f64) -> f64 {
        self.rate * t
    }
}

/// The centre along `axis` (0 = x) of the sites' bounding box of an `nx` x `ny` lattice of
/// spacing `r0`, m: the affine field is 0 there.
pub fn centre(axis: usize, nx: usize, ny: usize, r0: f64) -> f64 {
    if axis == 1 {
        0.5 * (ny - 1) as f64 * (3f64.sqrt() / 2.0 * r0)
    } else {
        0.5 * (nx as f64 - 0.5) * r0
    }
}

/// Each site's offset from [`centre`] along each axis, m: along x per column on even and
/// odd rows (`x[parity][i]`), along y per row (`y[j]`). Damping takes the affine field as
/// `T(rate) T(offset)` (one rounding each, so the GPU engine makes the same product).
pub fn affine_offsets(nx: usize, ny: usize, r0: f64) -> ([Vec<f64>; 2], Vec<f64>) {
    let h = 3f64.sqrt() / 2.0 * r0;
    let (cx, cy) = (centre(0, nx, ny, r0), centre(1, nx, ny, r0));
    let x = [0, 1].map(|parity| {
        (0..nx)
            .map(|i| (i as f64 + 0.5 * parity as f64) * r0 - cx)
            .collect()
    });
    (x, (0..ny).map(|j| j as f64 * h - cy).collect())
}
