//! The projectile of MODEL.md section 8 on the FCC lattice: a rigid sphere (radius, mass
//! or density, speed, angle) that strikes layer 0 (`projectile.edge = "top"`) or the last
//! layer (`"bottom"`) at the point `[x, y]` of the face, its velocity tilted `angle`
//! degrees from the face's normal towards +x; or the first or last site of every row
//! (`"left"`, `"right"`) at `[y, z]`, tilted towards +y (r0; default the face's middle). It touches particles
//! through the 2D disc's contact law ([`contact_law`]) between a particle and the nearest
//! point of its surface, and moves with velocity Verlet in f64 in the engine's step; the
//! forces on it are the exact negatives of those on the particles.

use crate::config::{Boundary, Edge, ProjectileConfig, RunConfig};
use crate::error::{Error, Result};
use crate::lattice::fcc::FccLattice;
use crate::model::projectile::contact_law;

/// Refuses, naming the key, a sphere of `c` (any stage's) that strikes a face that is not
/// free or one that its stage's grips hold.
pub fn check_faces(c: &RunConfig) -> Result<()> {
    for (key, p, tension) in c.projectiles() {
        let b = c.boundaries.of(p.edge);
        if b != Boundary::Free {
            let what = if b == Boundary::Fixed {
                "fixed"
            } else {
                "periodic"
            };
            return Err(Error::config(
                format!("boundaries.{}", p.edge.name()),
                format!("is {what}, but {key} strikes that face: a projectile needs a free face"),
            ));
        }
        let normal = crate::lattice::fcc_faces::face_axes(p.edge).0;
        if tension.is_some_and(|t| t.axis.index() == normal) {
            let name = ["x", "y", "z"][normal];
            return Err(Error::config(
                format!("{key}.edge"),
                format!("strikes the {} face, which the tension test's grips hold (tension.axis = {name}); pull along another axis beside a projectile", p.edge.name()),
            ));
        }
    }
    Ok(())
}

/// A resolved sphere, SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Sphere {
    /// Radius, m.
    pub radius: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Centre at step 0, m (the sites' frame).
    pub start: [f64; 3],
    /// Velocity at step 0, m/s.
    pub velocity: [f64; 3],
    /// Contact rest length `s` (half a spacing: a particle's radius), m.
    pub reach: f64,
    /// Depth of the contact law, J (the material's A).
    pub a: f64,
}

impl Sphere {
    /// The sphere `cfg` describes on block `l`, its contact law of depth `a`: its centre
    /// starts on the line of its velocity through the aim point, its surface just out of
    /// reach of the struck face.
    pub fn new(cfg: &ProjectileConfig, l: &FccLattice, a: f64) -> Result<Self> {
        let r0 = l.spacing;
        let radius = cfg.radius * r0;
        let mass = match (cfg.mass, cfg.density) {
            (Some(m), _) => m,
            (None, Some(d)) => d * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
            (None, None) => unreachable!("validated"),
        };
        let [ex, ey, ez] = l.extent().map(|v| v / r0);
        let within = |key: &str, v: Option<f64>, max: f64| {
            let v = v.unwrap_or(max / 2.0);
            if (0.0..=max).contains(&v) {
                Ok(v)
            } else {
                Err(Error::config(
                    key,
                    format!("must be within the face, 0 to {max:.2} r0, got {v}"),
                ))
            }
        };
        // The aim point on the struck face, the face's inward normal and the tilt's
        // direction (+x on layer 0 or the last, +y on a side face).
        let th = cfg.angle.to_radians();
        let (aim, dir) = match cfg.edge {
            Edge::Top | Edge::Bottom => {
                let (z, n) = if cfg.edge == Edge::Top {
                    (0.0, 1.0)
                } else {
                    (ez, -1.0)
                };
                let x = within("projectile.x", cfg.x, ex)?;
                let y = within("projectile.y", cfg.y, ey)?;
                ([x, y, z], [th.sin(), 0.0, n * th.cos()])
            }
            Edge::Left | Edge::Right => {
                let (x, n) = if cfg.edge == Edge::Left {
                    (0.0, 1.0)
                } else {
                    (ex, -1.0)
                };
                let y = within("projectile.y", cfg.y, ey)?;
                let z = within("projectile.z", cfg.z, ez)?;
                ([x, y, z], [n * th.cos(), th.sin(), 0.0])
            }
        };
        let reach = 0.5 * r0;
        let back = (radius + reach * 1.05) / th.cos();
        Ok(Sphere {
            radius,
            mass,
            start: [0, 1, 2].map(|k| aim[k] * r0 - back * dir[k]),
            velocity: dir.map(|d| cfg.speed * d),
            reach,
            a,
        })
    }

    /// The gap below which a contact has gone through (a twentieth of its reach).
    pub fn floor(&self) -> f64 {
        0.05 * self.reach
    }

    /// The contact force on a particle at `x` from the sphere centred at `c`, N, and the
    /// contact's energy, J (zero out of reach); the gap is floored at [`Self::floor`].
    /// Also whether the particle is past the floor.
    pub fn contact(&self, x: [f64; 3], c: [f64; 3]) -> ([f64; 3], f64, bool) {
        let d = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let h = n - self.radius;
        if h >= self.reach || n == 0.0 {
            return ([0.0; 3], 0.0, false);
        }
        let (f, e) = contact_law(h.max(self.floor()), self.reach, self.a);
        (d.map(|v| f * v / n), e, h < self.floor())
    }

    /// Kinetic energy at velocity `v`, J.
    pub fn kinetic(&self, v: [f64; 3]) -> f64 {
        0.5 * self.mass * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    }
}

/// A sphere in flight: centre (m), velocity (m/s), the contact force on it (N) and the
/// contacts' energy (J) at the current step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flight {
    /// Centre, m.
    pub x: [f64; 3],
    /// Velocity, m/s.
    pub v: [f64; 3],
    /// Contact force on the sphere, N.
    pub f: [f64; 3],
    /// Contact energy, J.
    pub energy: f64,
}

impl Flight {
    /// Sphere `s` where it starts.
    pub fn start(s: &Sphere) -> Self {
        Flight {
            x: s.start,
            v: s.velocity,
            f: [0.0; 3],
            energy: 0.0,
        }
    }

    /// Sphere `s` arriving at a block that may have moved (a stage after the first):
    /// backed off along its path from where it would start until its surface is out of
    /// reach of every particle at `xs` (m; where the rows wrap with period `period_x`, of
    /// their images on either side too), with the same 5 % to spare as at rest. Its speed
    /// and direction are the configured ones.
    pub fn arrive(s: &Sphere, xs: impl Iterator<Item = [f64; 3]>, period_x: Option<f64>) -> Self {
        let mut f = Flight::start(s);
        let v = s.velocity;
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        if speed == 0.0 {
            return f;
        }
        let dir = v.map(|c| c / speed);
        let clear = s.radius + 1.05 * s.reach;
        let shifts = match period_x {
            Some(l) => vec![0.0, -l, l],
            None => vec![0.0],
        };
        // At `start - b dir` the sphere clears x when |w + b dir| >= clear, w = x - start:
        // b at least the larger root of b^2 + 2 (w.dir) b + |w|^2 - clear^2.
        let mut back = 0f64;
        for x in xs {
            for &dx in &shifts {
                let w = [x[0] + dx - s.start[0], x[1] - s.start[1], x[2] - s.start[2]];
                let wd = w[0] * dir[0] + w[1] * dir[1] + w[2] * dir[2];
                let disc = wd * wd - (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) + clear * clear;
                if disc > 0.0 {
                    back = back.max(-wd + disc.sqrt());
                }
            }
        }
        f.x = std::array::from_fn(|k| s.start[k] - back * dir[k]);
        f
    }

    /// The first half kick and the drift of a step of `dt`.
    pub fn drift(&mut self, s: &Sphere, dt: f64) {
        for k in 0..3 {
            self.v[k] += 0.5 * dt / s.mass * self.f[k];
            self.x[k] += dt * self.v[k];
        }
    }

    /// The second half kick, with the contact force at the new positions.
    pub fn kick(&mut self, s: &Sphere, dt: f64) {
        for k in 0..3 {
            self.v[k] += 0.5 * dt / s.mass * self.f[k];
        }
    }

    /// The observation's entry: `[x, y, z, vx, vy, vz, fx, fy, fz]`.
    pub fn observed(&self) -> [f64; 9] {
        let [x, y, z] = self.x;
        let [vx, vy, vz] = self.v;
        let [fx, fy, fz] = self.f;
        [x, y, z, vx, vy, vz, fx, fy, fz]
    }
}
