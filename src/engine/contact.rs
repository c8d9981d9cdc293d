//! A projectile in flight ([`crate::model::projectile`]), stepped alike by the CPU engine
//! and the GPU engine's host: the disc's half kicks and drift in f64, and its contact
//! forces on the particles within reach, from their displacements at the new time. The
//! CPU engine predicts those displacements by the operations its step will make; the GPU
//! host reads them back, already drifted by the kernels (the same f32 values).

use std::ops::RangeInclusive;

use crate::error::Error;
use crate::lattice::Lattice;
use crate::model::held::Held;
use crate::model::projectile::Projectile;
use crate::model::stages::Stages;
use crate::real::Real;

/// A projectile's centre (m), velocity (m/s), the contact force on it (N) and the
/// contacts' energy (J) at the current step, and the stage it belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    /// Centre, m (lattice coordinates: y into the sample).
    pub x: [f64; 2],
    /// Velocity, m/s.
    pub v: [f64; 2],
    /// Contact force on the disc, N.
    pub f: [f64; 2],
    /// Contact energy, J.
    pub energy: f64,
    /// The stage whose projectile this is.
    pub stage: usize,
}

/// The sites a disc may touch this step: rows and columns of the lattice.
pub type Window = (RangeInclusive<usize>, RangeInclusive<usize>);

impl Disc {
    /// Stage `stage`'s projectile `p` where it starts.
    pub fn start(p: &Projectile, stage: usize) -> Self {
        Disc {
            x: p.start,
            v: p.velocity,
            f: [0.0; 2],
            energy: 0.0,
            stage,
        }
    }

    /// Stage `stage`'s projectile `p` arriving at a sample that may have moved (a stage
    /// after the first): backed off along its path from where it would start until its rim
    /// is out of reach of every present particle, at displacements `u(q)` (m), with the
    /// same 5 % to spare as at rest. Its speed and direction are the configured ones.
    pub fn arrive(
        p: &Projectile,
        stage: usize,
        l: &Lattice,
        u: impl Fn(usize) -> [f64; 2],
    ) -> Self {
        let mut d = Disc::start(p, stage);
        let speed = p.velocity[0].hypot(p.velocity[1]);
        if speed == 0.0 {
            return d;
        }
        let dir = p.velocity.map(|v| v / speed);
        let clear = p.radius + 1.05 * p.reach;
        // The disc at `start - s dir` clears a particle at x when |w + s dir| >= clear,
        // w = x - start: s at least the larger root of s^2 + 2 (w.dir) s + |w|^2 - clear^2.
        let mut back = 0f64;
        for q in (0..l.n_particles()).filter(|&q| l.is_present(q)) {
            let (site, uq) = (l.site(q), u(q));
            let w = [site[0] + uq[0] - p.start[0], site[1] + uq[1] - p.start[1]];
            let wd = w[0] * dir[0] + w[1] * dir[1];
            let disc = wd * wd - (w[0] * w[0] + w[1] * w[1]) + clear * clear;
            if disc > 0.0 {
                back = back.max(-wd + disc.sqrt());
            }
        }
        d.x = [0, 1].map(|k| p.start[k] - back * dir[k]);
        d
    }

    /// The first half kick and the drift of a step of `dt`.
    pub fn drift(&mut self, p: &Projectile, dt: f64) {
        for k in 0..2 {
            self.v[k] += 0.5 * dt / p.mass * self.f[k];
            self.x[k] += dt * self.v[k];
        }
    }

    /// The second half kick, with the contact force at the new positions.
    pub fn kick(&mut self, p: &Projectile, dt: f64) {
        for k in 0..2 {
            self.v[k] += 0.5 * dt / p.mass * self.f[k];
        }
    }

    /// The rows and columns of the sites within reach of the disc, with a spacing to spare
    /// for the displacements; none when the disc is past the last row.
    pub fn window(&self, p: &Projectile, l: &Lattice) -> Option<Window> {
        let (r0, h) = (l.spacing, 3f64.sqrt() / 2.0 * l.spacing);
        let reach = p.radius + p.reach + r0;
        if self.x[1] - reach > (l.ny - 1) as f64 * h {
            return None;
        }
        let row = |y: f64| (y / h).clamp(0.0, (l.ny - 1) as f64);
        let col = |x: f64| (x / r0).clamp(0.0, (l.nx - 1) as f64);
        let rows = row(self.x[1] - reach).floor() as usize..=row(self.x[1] + reach).ceil() as usize;
        let cols = col(self.x[0] - reach).floor() as usize..=col(self.x[0] + reach).ceil() as usize;
        Some((rows, cols))
    }

    /// The contact forces on the present, free sites of `window` whose displacements at
    /// the new time are `u(q)`, appended to `out` as `(particle, fx, fy)` in particle
    /// order (only those in reach); the disc's force and contact energy are set to theirs.
    /// Held sites and the grips of a tension test along `grips` (0 = x) take no contact:
    /// their motion is prescribed. Returns whether a particle went past the contact's
    /// floor.
    pub fn touch<T: Real>(
        &mut self,
        p: &Projectile,
        l: &Lattice,
        (held, grips): (&Held, Option<usize>),
        window: &Window,
        u: impl Fn(usize) -> (T, T),
        out: &mut Vec<(usize, T, T)>,
    ) -> bool {
        let (mut f, mut e, mut through) = ([0.0; 2], 0.0, false);
        let gripped = |i: usize, j: usize| match grips {
            Some(0) => i == 0 || i + 1 == l.nx,
            Some(_) => j == 0 || j + 1 == l.ny,
            None => false,
        };
        for j in window.0.clone() {
            for i in window.1.clone() {
                let q = j * l.nx + i;
                if !l.is_present(q) || held.site(i, j, l.nx, l.ny) || gripped(i, j) {
                    continue;
                }
                let (ux, uy) = u(q);
                let site = l.site(q);
                let x = [site[0] + ux.to_f64(), site[1] + uy.to_f64()];
                let (fc, ec) = p.contact(x, self.x);
                through |= p.through(x, self.x);
                if ec > 0.0 || fc != [0.0, 0.0] {
                    let (fx, fy) = (T::from_f64(fc[0]), T::from_f64(fc[1]));
                    out.push((q, fx, fy));
                    f = [f[0] - fx.to_f64(), f[1] - fy.to_f64()];
                    e += ec;
                }
            }
        }
        self.f = f;
        self.energy = e;
        through
    }

    /// The observation's projectile entry: `[x, y, vx, vy, fx, fy]`.
    pub fn observed(&self) -> [f64; 6] {
        [
            self.x[0], self.x[1], self.v[0], self.v[1], self.f[0], self.f[1],
        ]
    }
}

/// The work a run's first projectile brings in (its kinetic energy), J: counted as work
/// done on the sample, so `K + V - W` starts at 0.
pub fn initial_work(stages: &Stages) -> f64 {
    stages.list[0]
        .projectile
        .as_ref()
        .map_or(0.0, |p| p.kinetic(p.velocity))
}

/// The error of a run in which a particle went through the disc at step `n`.
pub fn through_error(n: u32) -> Error {
    Error::config(
        "projectile",
        format!("went through a particle at step {n} (the contact's gap fell below r0/40): the disc is too fast or heavy for run.dt; lower projectile.speed, its mass, or run.dt"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Edge, ProjectileConfig};

    #[test]
    fn an_arriving_disc_clears_the_sample_as_it_is() {
        let r0 = 1e-5;
        let l = Lattice::new(20, 21, r0).unwrap();
        let cfg = ProjectileConfig {
            radius: 4.0,
            mass: Some(1e-9),
            density: None,
            speed: 100.0,
            angle: 20.0,
            edge: Edge::Left,
            x: None,
            y: Some(8.0),
            z: None,
        };
        let p = Projectile::new(&cfg, l.nx, l.ny, r0, 1e-19).unwrap();
        let gap = |d: &Disc, u: &dyn Fn(usize) -> [f64; 2]| {
            (0..l.n_particles())
                .map(|q| {
                    let (x, uq) = (l.site(q), u(q));
                    let w = [x[0] + uq[0] - d.x[0], x[1] + uq[1] - d.x[1]];
                    w[0].hypot(w[1]) - p.radius
                })
                .fold(f64::MAX, f64::min)
        };
        // At rest it starts where it would: its rim 1.05 reach from the nearest site.
        let rest = Disc::arrive(&p, 1, &l, |_| [0.0; 2]);
        assert!((rest.x[0] - p.start[0]).abs() < 1e-9 * r0, "{:?}", rest.x);
        assert!(gap(&rest, &|_| [0.0; 2]) >= 1.05 * p.reach * (1.0 - 1e-9));
        // A left face bulged out by 0.6 r0 would be deep in the contact from the same
        // start; the arriving disc backs off along its path until it clears it again.
        let bulge = |q: usize| {
            [
                if q.is_multiple_of(l.nx) {
                    -0.6 * r0
                } else {
                    0.0
                },
                0.0,
            ]
        };
        let start = Disc::start(&p, 1);
        assert!(
            gap(&start, &bulge) < p.reach,
            "the bulge reaches into the start"
        );
        let moved = Disc::arrive(&p, 1, &l, bulge);
        let g = gap(&moved, &bulge);
        assert!((g - 1.05 * p.reach).abs() < 1e-9 * r0, "gap {g:e}");
        // Backed off along its velocity, which stays the configured one.
        let back = [moved.x[0] - p.start[0], moved.x[1] - p.start[1]];
        let cross = back[0] * p.velocity[1] - back[1] * p.velocity[0];
        assert!(back[0] < 0.0 && cross.abs() < 1e-9 * back[0].abs() * 100.0);
        assert_eq!(moved.v, p.velocity);
    }
}
