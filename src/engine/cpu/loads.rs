//! The CPU engine's loads beyond the bonds, step by step: the start of a later tension
//! stage, a projectile's kicks and contact forces, the grips' work, and the loaded
//! particles' half-kicked velocity for the pulse's work.

use super::rows::Shared;
use super::CpuEngine;
use crate::engine::contact::Disc;
use crate::engine::tension::{start_stage, starting_pull};
use crate::model::held::Held;
use crate::model::projectile::Projectile;
use crate::model::Impact;
use crate::real::Real;

/// The loaded particles `first + k stride`, `k < count`, pushed along `axis` (0 = x).
#[derive(Clone, Debug)]
pub(super) struct Load {
    pub first: usize,
    pub stride: usize,
    pub count: usize,
    pub axis: usize,
}

impl Load {
    /// The loaded particles of row `j`: a whole patch of the top or bottom row, or one
    /// particle of a left or right column.
    #[inline(always)]
    pub fn in_row(&self, j: usize, nx: usize) -> impl Iterator<Item = usize> + '_ {
        let j0 = self.first / nx;
        let ks = if self.stride == 1 {
            if j == j0 {
                0..self.count
            } else {
                0..0
            }
        } else if (j0..j0 + self.count).contains(&j) {
            j - j0..j - j0 + 1
        } else {
            0..0
        };
        ks.map(move |k| self.first + k * self.stride)
    }
}

/// The contact forces on row `j`'s particles.
#[inline(always)]
pub(super) fn contact_in_row<T>(c: &[(usize, T, T)], j: usize, nx: usize) -> &[(usize, T, T)] {
    if c.is_empty() {
        return c;
    }
    let lo = c.partition_point(|e| e.0 < j * nx);
    let hi = c.partition_point(|e| e.0 < (j + 1) * nx);
    &c[lo..hi]
}

impl<T: Real> CpuEngine<'_, T> {
    /// At the first step of a tension stage after the first: the centre-of-mass velocity
    /// is removed, the affine field added, the grips' start recorded; the change of
    /// kinetic energy counts as work done on the sample (so `K + V - W` stays put).
    pub(super) fn begin_stage(&mut self) {
        let (k, stage) = self.sample.stages.of_step(self.step + 1);
        if k == 0 || self.step != stage.first {
            return;
        }
        self.pull = 0.0;
        self.power = 0.0;
        // The last stage's projectile is taken away with its kinetic and contact energy;
        // this stage's comes in with its kinetic energy (both as work, so K + V - W stays).
        if let Some((d, p)) = self.disc_and_projectile() {
            self.external_work -= p.kinetic(d.v) + d.energy;
            self.disc = None;
            self.contact.clear();
        }
        if let Some(p) = &stage.projectile {
            let (ux, uy) = (&self.ux, &self.uy);
            let at = |q: usize| [ux[q].to_f64(), uy[q].to_f64()];
            self.disc = Some(Disc::arrive(p, k, &self.sample.lattice, at));
            self.external_work += p.kinetic(p.velocity);
        }
        let Some(t) = &stage.tension else {
            return;
        };
        let m = self.sample.material.mass;
        let l = &self.sample.lattice;
        self.external_work += start_stage(t, l, m, &mut self.vx, &mut self.vy);
        let (u, f) = if t.axis == 0 {
            (&self.ux, &self.fx)
        } else {
            (&self.uy, &self.fy)
        };
        self.grip_u0 = Some(u.to_vec());
        // The grips pull from here: the first point of the trapezoid of their work.
        [self.pull, self.power] = starting_pull(t, l, f);
    }

    /// A projectile's first half kick and drift, and the contact forces at the new
    /// positions: the particles' drifted displacements are predicted by the operations
    /// the step will make (`u + dt (v + (dt/2m) f)`; held particles are not touched).
    pub(super) fn contact_forces(&mut self) {
        let stages = &self.sample.stages.list;
        let Some(d) = &mut self.disc else {
            return;
        };
        let p = stages[d.stage]
            .projectile
            .as_ref()
            .expect("a disc has its projectile");
        d.drift(p, self.sample.dt);
        self.contact.clear();
        let l = &self.sample.lattice;
        let Some(window) = d.window(p, l) else {
            d.f = [0.0; 2];
            d.energy = 0.0;
            return;
        };
        let held = Held::of(&self.sample.config.boundaries);
        let (hh, dt) = (self.half_dt_over_m, self.dt);
        let (ux, uy, vx, vy, fx, fy) = (&self.ux, &self.uy, &self.vx, &self.vy, &self.fx, &self.fy);
        let predicted = |q: usize| {
            (
                ux[q] + dt * (vx[q] + hh * fx[q]),
                uy[q] + dt * (vy[q] + hh * fy[q]),
            )
        };
        let st = self.sample.stages.of_step(self.step + 1).1;
        let fixed = (&held, st.tension.as_ref().map(|t| t.axis));
        if d.touch(p, l, fixed, &window, predicted, &mut self.contact) && self.through.is_none() {
            self.through = Some(self.step + 1);
        }
    }

    /// A projectile's second half kick, with the contact force at the new positions.
    pub(super) fn disc_kick(&mut self) {
        let stages = &self.sample.stages.list;
        if let Some(d) = &mut self.disc {
            let p = stages[d.stage]
                .projectile
                .as_ref()
                .expect("a disc has its projectile");
            d.kick(p, self.sample.dt);
        }
    }

    /// The projectile in flight, if any, with its stage's description.
    pub(super) fn disc_and_projectile(&self) -> Option<(Disc, &Projectile)> {
        let d = self.disc?;
        Some((d, self.sample.stages.list[d.stage].projectile.as_ref()?))
    }

    /// Adds the grips' work over the step that ended with their pull and power at
    /// `[pull, power]` (N and W, both grips), trapezoidal in the power, and keeps them.
    pub(super) fn add_grip_work(&mut self, [pull, power]: [f64; 2]) {
        if self
            .sample
            .stages
            .of_step(self.step + 1)
            .1
            .tension
            .is_some()
        {
            self.external_work += 0.5 * (self.power + power) * self.sample.dt;
            self.pull = pull;
            self.power = power;
        }
    }

    /// The pulse's work over this step (the force of step `n` acts on the patch of the
    /// stage making step `n`): trapezoidal in the force on each patch, with its loaded
    /// particles' half-kicked velocity; none without a force. `loaded`, if given, holds
    /// those velocities as the step starts drifted, in the patch's order (a pass of several
    /// steps, `cpu/wavefront.rs`, has moved on when it adds up a later step's work).
    pub(super) fn load_work(&self, sh: &Shared<T>, loaded: Option<&[T]>) -> Option<f64> {
        let (run, stages) = (&self.sample.impact, &self.sample.stages);
        let (n, m) = (self.step, self.step + 1);
        let (a, b) = (stages.patch_at(n, run), stages.patch_at(m, run));
        let (fa, fb) = (run.force_at(n), run.force_at(m));
        let dt = self.dt.to_f64();
        if a.same_patch(b) {
            let f_mean = 0.5 * (fa + fb);
            return (f_mean != 0.0).then(|| f_mean * dt * self.half_kicked_velocity(sh, b, loaded));
        }
        // Where the patch changes, each patch's force ends or starts over the step (a new
        // stage: never in the second step of a pair).
        debug_assert!(loaded.is_none());
        let on = |f: f64, p| {
            if f != 0.0 {
                0.5 * f * dt * self.half_kicked_velocity(sh, p, None)
            } else {
                0.0
            }
        };
        let w = on(fa, a) + on(fb, b);
        (w != 0.0).then_some(w)
    }

    /// The sum over `patch`'s loaded particles, in order, of their velocity after this
    /// step's first half kick, along the load (`v + (dt/2m) f`, the same operation the
    /// kick makes; 0 for a held particle): the external work's rate over the step.
    fn half_kicked_velocity(&self, sh: &Shared<T>, patch: &Impact, loaded: Option<&[T]>) -> f64 {
        let (axis, sign) = patch.direction();
        let (v, f) = match axis {
            0 => (&self.vx, &self.fx),
            _ => (&self.vy, &self.fy),
        };
        let (nx, ny) = (sh.l.nx, sh.l.ny);
        patch
            .particles()
            .enumerate()
            .filter(|&(_, p)| !sh.held.site(p % nx, p / nx, nx, ny))
            .map(|(k, p)| {
                // With `drifted`, the kick has been made (with this f, since cleared).
                let half = match loaded {
                    Some(v) => v[k],
                    None if sh.drifted => v[p],
                    None => v[p] + sh.h * f[p],
                };
                sign * half.to_f64()
            })
            .sum()
    }
}
