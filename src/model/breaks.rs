//! Irreversible bond breaking (MODEL.md section 3): how a bond's break state is encoded,
//! when a broken bond still acts, and how broken bonds are tallied. Every engine, observer
//! and output uses these; the WGSL kernels get the same constants from
//! `engine::gpu::layout`.

use serde::Serialize;

use crate::model::ClassKind;
use crate::real::Real;

/// Break state of a bond that has not broken.
pub const INTACT: u32 = u32::MAX;
/// Break state of a bond broken before the run.
pub const PREBROKEN: u32 = 0;

/// Initial break state of bonds given their pre-broken flags: [`PREBROKEN`] or [`INTACT`].
pub fn initial_states(prebroken: &[bool]) -> Vec<u32> {
    prebroken
        .iter()
        .map(|&b| if b { PREBROKEN } else { INTACT })
        .collect()
}

/// Whether a bond of break state `state` broke during the run, at a step up to `up_to`.
#[inline(always)]
pub fn broke_by(state: u32, up_to: u32) -> bool {
    state != INTACT && state != PREBROKEN && state <= up_to
}

/// First step at which a bond broke during the run, if any.
pub fn first_break_step(states: &[u32]) -> Option<u32> {
    states
        .iter()
        .copied()
        .filter(|&s| broke_by(s, u32::MAX - 1))
        .min()
}

/// Whether a bond exerts force (and holds energy) at strain measure `eps`: intact bonds
/// always, broken bonds only in compression (`r <= r0`), so crack faces cannot
/// interpenetrate. Written as "not (broken and in tension)", the form every engine uses.
#[inline(always)]
pub fn acts<T: Real>(broken: bool, eps: T) -> bool {
    !(broken && eps > T::ZERO)
}

/// Bonds broken during the run (pre-broken ones excluded), split by class kind and
/// orientation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BrokenCounts {
    /// All bonds broken during the run so far (N_d).
    pub total: u32,
    /// Of those, bonds of matrix classes.
    pub matrix: u32,
    /// Of those, bonds of boundary classes (grain or phase boundaries).
    pub gb: u32,
    /// Of those, by orientation (0, +60, -60).
    pub by_orientation: [u32; 3],
}

impl BrokenCounts {
    /// Position of each count in [`BrokenCounts::counters`]: total, then matrix and gb
    /// (at `KIND + kind index`), then the orientations (at `ORIENTATION + index`).
    pub const TOTAL: usize = 0;
    /// See [`BrokenCounts::TOTAL`].
    pub const KIND: usize = 1;
    /// See [`BrokenCounts::TOTAL`].
    pub const ORIENTATION: usize = 3;
    /// Number of counters, padded (the GPU keeps this many `u32` per replica).
    pub const COUNTERS: usize = 8;

    /// Tallies one broken bond of class kind `kind` and orientation index `orientation`.
    #[inline]
    pub fn add(&mut self, kind: ClassKind, orientation: usize) {
        self.total += 1;
        match kind {
            ClassKind::Matrix => self.matrix += 1,
            ClassKind::Boundary => self.gb += 1,
        }
        self.by_orientation[orientation] += 1;
    }

    /// Adds `other`'s counts to these (the counts of two parts of one sample).
    pub fn merge(&mut self, other: &BrokenCounts) {
        let mut c = self.counters();
        for (a, b) in c.iter_mut().zip(other.counters()) {
            *a += b;
        }
        *self = BrokenCounts::from_counters(&c);
    }

    /// The counts as the flat counters of the GPU's `counts` buffer.
    pub fn counters(&self) -> [u32; Self::COUNTERS] {
        let mut c = [0; Self::COUNTERS];
        c[Self::TOTAL] = self.total;
        c[Self::KIND] = self.matrix;
        c[Self::KIND + 1] = self.gb;
        c[Self::ORIENTATION..Self::ORIENTATION + 3].copy_from_slice(&self.by_orientation);
        c
    }

    /// The counts from flat counters (see [`BrokenCounts::counters`]).
    pub fn from_counters(c: &[u32]) -> Self {
        BrokenCounts {
            total: c[Self::TOTAL],
            matrix: c[Self::KIND],
            gb: c[Self::KIND + 1],
            by_orientation: [
                c[Self::ORIENTATION],
                c[Self::ORIENTATION + 1],
                c[Self::ORIENTATION + 2],
            ],
        }
    }
}

/// Index of a class kind in [`BrokenCounts::counters`] (after [`BrokenCounts::KIND`]) and
/// on the GPU.
pub fn kind_index(kind: ClassKind) -> u32 {
    match kind {
        ClassKind::Matrix => 0,
        ClassKind::Boundary => 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acts_only_in_compression_once_broken() {
        assert!(acts(false, 1e-3f32) && acts(false, -1e-3f32));
        assert!(!acts(true, 1e-3f64) && acts(true, -1e-3f64) && acts(true, 0.0f64));
    }

    #[test]
    fn counters_round_trip_and_tally() {
        let mut c = BrokenCounts::default();
        c.add(ClassKind::Matrix, 2);
        c.add(ClassKind::Boundary, 0);
        c.add(ClassKind::Boundary, 2);
        assert_eq!((c.total, c.matrix, c.gb), (3, 1, 2));
        assert_eq!(c.by_orientation, [1, 0, 2]);
        assert_eq!(BrokenCounts::from_counters(&c.counters()), c);
        assert_eq!(c.counters()[BrokenCounts::KIND + 1], 2);
    }

    #[test]
    fn break_states() {
        let s = initial_states(&[true, false, false]);
        assert_eq!(s, vec![PREBROKEN, INTACT, INTACT]);
        assert_eq!(first_break_step(&s), None);
        assert_eq!(first_break_step(&[INTACT, 7, PREBROKEN, 3]), Some(3));
        assert!(broke_by(3, 3) && !broke_by(4, 3) && !broke_by(PREBROKEN, 9));
    }
}
