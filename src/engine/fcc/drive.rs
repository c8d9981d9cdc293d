//! What drives the FCC reference step besides the pulse (MODEL.md section 8 on the FCC
//! lattice): the grips of a tension test along z ([`FccTension`]) and viscous damping
//! relative to its affine field (to rest without one).

use crate::model::fcc_tension::FccTension;
use crate::real::Real;
use crate::sample_fcc::FccSample;

/// The grips and the damping of a run, and the grips' pull and power at the last step.
pub(super) struct Drive<T> {
    /// Grip particles and their grip (0 low, 1 high): layer 0 ascending, then the last.
    grips: Vec<(usize, usize)>,
    grip_v: [f64; 2],
    /// `damping dt`, and the affine z velocity of each layer (0 without tension).
    c: T,
    affine: Vec<T>,
    layer: usize,
    /// The grips' outward pull (both added), N, and their power, W.
    pub(super) pull: f64,
    pub(super) power: f64,
}

impl<T: Real> Drive<T> {
    /// The drive of `s`: `None` without a tension test or damping.
    pub(super) fn of(s: &FccSample) -> Option<Self> {
        if s.tension.is_none() && s.damping == 0.0 {
            return None;
        }
        let l = &s.lattice;
        let layer = l.nx * l.ny;
        let affine = (0..l.nz)
            .map(|k| {
                let z = k as f64 * l.layer_spacing();
                T::from_f64(s.tension.as_ref().map_or(0.0, |t| t.affine_velocity(z)))
            })
            .collect();
        let grips = match &s.tension {
            Some(_) => (0..layer)
                .map(|p| (p, 0))
                .chain((0..layer).map(|p| ((l.nz - 1) * layer + p, 1)))
                .collect(),
            None => Vec::new(),
        };
        Some(Drive {
            grips,
            grip_v: s
                .tension
                .as_ref()
                .map_or([0.0; 2], |t: &FccTension| t.grip_v),
            c: T::from_f64(s.damping * s.dt),
            affine,
            layer,
            pull: 0.0,
            power: 0.0,
        })
    }

    /// The velocities a run starts from: the affine field of its tension test.
    pub(super) fn start(&self, v: &mut [[T; 3]]) {
        if self.grips.is_empty() {
            return;
        }
        for (p, v) in v.iter_mut().enumerate() {
            v[2] = self.affine[p / self.layer];
        }
    }

    /// After the drift to time `tau` (s since the test started): the grips where they are
    /// prescribed, moving at their velocity.
    pub(super) fn hold(&self, tau: f64, u: &mut [[T; 3]], v: &mut [[T; 3]]) {
        for &(p, g) in &self.grips {
            u[p][2] = T::from_f64(self.grip_v[g] * tau);
            v[p][2] = T::from_f64(self.grip_v[g]);
        }
    }

    /// From the step's forces: the grips' pull and power; returns the work they did over
    /// the step (trapezoidal in the power), J.
    pub(super) fn pull(&mut self, f: &[[T; 3]], dt: f64) -> f64 {
        if self.grips.is_empty() {
            return 0.0;
        }
        let (mut pull, mut power) = (0.0, 0.0);
        for &(p, g) in &self.grips {
            // The grip's force on the particle: minus the bonds'.
            let force = -f[p][2].to_f64();
            pull += if g == 0 { -force } else { force };
            power += force * self.grip_v[g];
        }
        let work = 0.5 * (self.power + power) * dt;
        (self.pull, self.power) = (pull, power);
        work
    }

    /// After the closing half kick: damping relative to the affine field, then the grips
    /// at their velocity.
    pub(super) fn damp(&self, v: &mut [[T; 3]]) {
        let c = self.c;
        if c != T::ZERO {
            for (p, v) in v.iter_mut().enumerate() {
                let a = self.affine[p / self.layer];
                v[0] -= c * v[0];
                v[1] -= c * v[1];
                v[2] -= c * (v[2] - a);
            }
        }
        for &(p, g) in &self.grips {
            v[p][2] = T::from_f64(self.grip_v[g]);
        }
    }
}
