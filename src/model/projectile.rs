//! The projectile of MODEL.md section 8: a rigid disc (r0 thick, as the sample) that
//! strikes a face (the top one by default). It touches particles through a purely repulsive contact law, the
//! bond law's compressive branch with rest length `s = r0 / 2` (a particle's radius)
//! between the particle and the nearest point of the disc's rim: at a distance `h < s`
//! from the rim, `Phi(h) = A (1 - (s/h)^6)^2` and the force `(12 A / s)((s/h)^13 -
//! (s/h)^7)` pushes them apart along the line through the disc's centre; nothing beyond
//! `s`. The disc moves with velocity Verlet in the engine's step (half kick, drift, contact
//! forces at the new positions, half kick), in f64; the forces on it are the exact
//! negatives of those on the particles, so momentum is conserved.

use crate::config::{Edge, ProjectileConfig};
use crate::error::{Error, Result};

/// The contact law at a gap `h` (m, below the rest length `reach`, above the floor): the
/// repulsive force magnitude (N) and the energy (J) of the bond law's compressive branch,
/// `Phi(h) = a (1 - (s/h)^6)^2`, `F = (12 a / s)((s/h)^13 - (s/h)^7)`. The 2D disc's and
/// the 3D sphere's.
pub fn contact_law(h: f64, reach: f64, a: f64) -> (f64, f64) {
    let q = reach / h;
    let q6 = q.powi(6);
    let f = 12.0 * a / reach * (q6 * q6 * q - q6 * q);
    (f, a * (1.0 - q6).powi(2))
}

/// A resolved projectile, SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Projectile {
    /// Radius, m.
    pub radius: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Position of the centre at step 0, m (lattice coordinates: y into the sample).
    pub start: [f64; 2],
    /// Velocity at step 0, m/s.
    pub velocity: [f64; 2],
    /// Contact rest length `s`, m.
    pub reach: f64,
    /// Potential depth of the contact law, J (the material's A).
    pub a: f64,
}

impl Projectile {
    /// The projectile `cfg` describes on an `nx` x `ny` lattice of spacing `r0`, aimed at
    /// a point of the face `cfg.edge` (`x` along the top or bottom row, `y` down the left
    /// or right column; default the middle): its centre starts on the line of its
    /// velocity through that point, with its rim just out of reach of the face's sites.
    pub fn new(cfg: &ProjectileConfig, nx: usize, ny: usize, r0: f64, a: f64) -> Result<Self> {
        let radius = cfg.radius * r0;
        let mass = match (cfg.mass, cfg.density) {
            (Some(m), _) => m,
            (None, Some(d)) => d * std::f64::consts::PI * radius * radius * r0,
            (None, None) => unreachable!("validated"),
        };
        let depth = (ny - 1) as f64 * 3f64.sqrt() / 2.0; // the last row's y, r0
        let along = |key: &str, v: Option<f64>, max: f64, middle: f64, what: &str| {
            let v = v.unwrap_or(middle);
            if (0.0..=max).contains(&v) {
                Ok(v)
            } else {
                Err(Error::config(
                    key,
                    format!("must be within {what}, 0 to {max}, got {v}"),
                ))
            }
        };
        // The aim point (r0), the inward normal and the tangent the angle turns towards.
        let middle = (nx as f64 - 1.0) / 2.0;
        let cols = |v| along("projectile.x", v, nx as f64, middle, "the row (lattice.nx)");
        let rows = |v| {
            let what = "the column (r0 down to the last row)";
            along("projectile.y", v, depth, depth / 2.0, what)
        };
        let (aim, normal, tangent) = match cfg.edge {
            Edge::Top => ([cols(cfg.x)?, 0.0], [0.0, 1.0], [1.0, 0.0]),
            Edge::Bottom => ([cols(cfg.x)?, depth], [0.0, -1.0], [1.0, 0.0]),
            Edge::Left => ([0.0, rows(cfg.y)?], [1.0, 0.0], [0.0, 1.0]),
            // Odd rows end half a spacing further out.
            Edge::Right => ([nx as f64 - 0.5, rows(cfg.y)?], [-1.0, 0.0], [0.0, 1.0]),
        };
        let th = cfg.angle.to_radians();
        let dir: [f64; 2] = [0, 1].map(|k| th.sin() * tangent[k] + th.cos() * normal[k]);
        let reach = 0.5 * r0;
        // Its rim a hair beyond reach of the face, on the line that reaches the aim point.
        let back = (radius + reach * 1.05) / th.cos();
        Ok(Projectile {
            radius,
            mass,
            start: [0, 1].map(|k| aim[k] * r0 - back * dir[k]),
            velocity: dir.map(|d| cfg.speed * d),
            reach,
            a,
        })
    }

    /// The gap below which a contact has gone through (a twentieth of its reach): the
    /// disc was too fast or heavy for the time step.
    pub fn floor(&self) -> f64 {
        0.05 * self.reach
    }

    /// The contact force on a particle at `x` from the disc centred at `c`, N, and the
    /// contact's energy, J (zero out of reach); the gap is floored at [`Self::floor`].
    pub fn contact(&self, x: [f64; 2], c: [f64; 2]) -> ([f64; 2], f64) {
        let (dx, dy) = (x[0] - c[0], x[1] - c[1]);
        let d = (dx * dx + dy * dy).sqrt();
        let h = d - self.radius;
        if h >= self.reach || d == 0.0 {
            return ([0.0, 0.0], 0.0);
        }
        let (f, e) = contact_law(h.max(self.floor()), self.reach, self.a);
        ([f * dx / d, f * dy / d], e)
    }

    /// Whether a particle at `x` is past the floor of the disc centred at `c`.
    pub fn through(&self, x: [f64; 2], c: [f64; 2]) -> bool {
        let d = ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2)).sqrt();
        d - self.radius < self.floor()
    }

    /// Kinetic energy at speed `v`, J.
    pub fn kinetic(&self, v: [f64; 2]) -> f64 {
        0.5 * self.mass * (v[0] * v[0] + v[1] * v[1])
    }
}
