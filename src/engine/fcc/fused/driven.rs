//! What the fused step takes from the drive and the sphere of the reference step
//! ([`super::super::drive`], [`super::super::sphere`]): views of its padded arrays as
//! per-particle vectors, so the grips, the stage starts and the contact forces are the
//! reference step's own code; and the damped stage's affine field in the padded layout.

use super::layout::Shape;
use crate::engine::fcc::drive::{Drive, Field3, Field3Mut};
use crate::real::Real;

/// A padded component array read as per-particle vectors.
pub(super) struct Padded<'a, T> {
    pub(super) sh: &'a Shape,
    pub(super) x: &'a [T],
}

/// A padded component array written as per-particle vectors.
pub(super) struct PaddedMut<'a, T> {
    pub(super) sh: &'a Shape,
    pub(super) x: &'a mut [T],
}

impl<T: Copy> Field3<T> for Padded<'_, T> {
    fn n(&self) -> usize {
        self.sh.nx * self.sh.ny * self.sh.nz
    }
    fn get(&self, p: usize, c: usize) -> T {
        self.x[self.sh.at(p, c)]
    }
}

impl<T: Copy> Field3<T> for PaddedMut<'_, T> {
    fn n(&self) -> usize {
        self.sh.nx * self.sh.ny * self.sh.nz
    }
    fn get(&self, p: usize, c: usize) -> T {
        self.x[self.sh.at(p, c)]
    }
}

impl<T: Copy> Field3Mut<T> for PaddedMut<'_, T> {
    fn set(&mut self, p: usize, c: usize, x: T) {
        self.x[self.sh.at(p, c)] = x;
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
