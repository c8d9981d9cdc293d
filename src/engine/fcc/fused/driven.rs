//! What the fused step takes from the drive and the sphere of the reference step
//! ([`super::super::drive`], [`super::super::sphere`]): views of its padded arrays as
//! per-particle vectors, so the grips, the stage starts and the contact forces are the
//! reference step's own code; the damped stage's affine field in the padded layout; and
//! the fused engine's calls of them.

use super::layout::Shape;
use super::{Contact, FccFused};
use crate::engine::fcc::drive::{Drive, Field3, Field3Mut};
use crate::engine::fcc::sphere::restage;
use crate::real::Real;

/// A padded component array read as per-particle vectors through the table of each
/// particle's index (`at[p]`, its x component; y and z `w` and `2 w` on), not from its
/// lattice index (three divisions a lookup).
pub(super) struct Located<'a, T> {
    pub(super) w: usize,
    pub(super) at: &'a [u32],
    pub(super) x: &'a [T],
}

impl<T: Copy> Field3<T> for Located<'_, T> {
    fn n(&self) -> usize {
        self.at.len()
    }
    fn get(&self, p: usize, c: usize) -> T {
        self.x[self.at[p] as usize + c * self.w]
    }
    fn get3(&self, p: usize) -> [T; 3] {
        let a = self.at[p] as usize;
        [self.x[a], self.x[a + self.w], self.x[a + 2 * self.w]]
    }
}

/// [`Located`], written.
pub(super) struct LocatedMut<'a, T> {
    pub(super) w: usize,
    pub(super) at: &'a [u32],
    pub(super) x: &'a mut [T],
}

impl<T: Copy> Field3<T> for LocatedMut<'_, T> {
    fn n(&self) -> usize {
        self.at.len()
    }
    fn get(&self, p: usize, c: usize) -> T {
        self.x[self.at[p] as usize + c * self.w]
    }
}

impl<T: Copy> Field3Mut<T> for LocatedMut<'_, T> {
    fn set(&mut self, p: usize, c: usize, x: T) {
        self.x[self.at[p] as usize + c * self.w] = x;
    }
}

/// The damping of the current stage as the pass reads it: `damping dt` and the affine
/// velocity of every entry of the padded layout (0 off the tension axis and at ghosts).
pub(super) struct Damping<T> {
    pub(super) c: T,
    pub(super) affine: Vec<T>,
    /// The stage it is of.
    stage: usize,
}

impl<T: Real> Damping<T> {
    /// The damping of `d`'s current stage, reusing `old` if it is that stage's.
    pub(super) fn of(d: &Drive<T>, sh: &Shape, old: Option<Self>) -> Option<Self> {
        let (c, affine, stage) = d.damping()?;
        if let Some(o) = old.filter(|o| o.stage == stage) {
            return Some(o);
        }
        let mut a = vec![T::ZERO; sh.len3()];
        if let Some((axis, field)) = affine {
            for (p, &x) in field.iter().enumerate() {
                a[sh.at(p, axis)] = x;
            }
        }
        Some(Damping {
            c,
            affine: a,
            stage,
        })
    }
}

/// The fused step's stage starts, grips and sphere: the reference step's code on views of
/// the padded arrays.
impl<T: Real> FccFused<'_, T> {
    /// Where step `step + 1` starts a stage, begins it ([`Drive::begin_step`], at the
    /// closed step, as the reference step does); the last step of the stage it is in.
    pub(super) fn begin_stage_if_due(&mut self) -> u32 {
        let Some(d) = &mut self.drive else {
            return u32::MAX;
        };
        let (w, at) = (self.c.shape.w, &self.located);
        let (u, f) = (Located { w, at, x: &self.u }, Located { w, at, x: &self.f });
        let next = self.step + 1;
        if let Some(k) = d.starts_stage(next) {
            // The stages' spheres first, as in 2D (a stage's sphere is off in the others).
            self.external_work += restage(&mut self.strike, self.sample, k, &u);
        }
        let mut v = LocatedMut {
            w,
            at,
            x: &mut self.v,
        };
        self.external_work += d.begin_step(next, (&u, &f), &mut v);
        self.damping = Damping::of(d, &self.c.shape, self.damping.take());
        d.stage_end()
    }

    /// After the drift to step `next`: the grips where they are prescribed
    /// ([`Drive::hold`]), in the next displacements (`next_u`) or the current ones.
    pub(super) fn hold(&mut self, next: u32, next_u: bool) {
        let Some(d) = &self.drive else { return };
        let (w, at) = (self.c.shape.w, &self.located);
        let u = if next_u {
            &mut self.u_next
        } else {
            &mut self.u
        };
        let mut u = LocatedMut { w, at, x: u };
        d.hold(
            next,
            self.sample.dt,
            &mut u,
            &mut LocatedMut {
                w,
                at,
                x: &mut self.v,
            },
        );
    }

    /// The sphere's first half kick and drift of step `next`, and its contact forces at
    /// the drifted positions, by padded row.
    pub(super) fn touch(&mut self, next: u32) -> Vec<Contact<T>> {
        let Some(st) = &mut self.strike else {
            return Vec::new();
        };
        st.drift(self.sample.dt);
        let sh = &self.c.shape;
        let l = &self.sample.lattice;
        let u = Located {
            w: sh.w,
            at: &self.located,
            x: &self.u,
        };
        st.touch(&u, next)
            .into_iter()
            .map(|(p, f)| (sh.row((p / l.nx) % l.ny, p / (l.nx * l.ny)), p % l.nx, f))
            .collect()
    }
}
