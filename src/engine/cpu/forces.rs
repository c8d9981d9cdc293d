//! A block's forces: the arrays, or a ring of two rows for a step that uses them up.

use super::lines::{Lines, LINE};
use crate::real::Real;

/// A block's forces: the arrays (particle `p` at `p - base`), and for a step whose forces
/// are used up within it ([`super::rows::Shared::drift_next`]) a ring of two rows where
/// it adds them up instead, row `j` in slot `j % 2`. Each row's forces live from the
/// bonds of the row below to its kicks, so a large sample's step reads and writes no
/// force array in memory (a fifth of its memory traffic); the arrays keep the forces at
/// the start of a batch of steps (for its first half kick) and at its end.
pub(super) struct Forces<'a, T> {
    pub fx: &'a mut [T],
    pub fy: &'a mut [T],
    pub base: usize,
    /// x and y, two slots of [`ring_slot`] values each from a cache line, zero between
    /// steps. Within a step, a slot that the row kernel writes whole next is not cleared
    /// (`row_kicks::drift_ahead`).
    pub ring: Option<[&'a mut [T]; 2]>,
}

/// The values a ring slot holds for rows of `nx`: whole cache lines. On a ring of
/// [`super::lines::Lines`] each slot then starts on a line, so the vector kernels' chunks
/// of a row's forces (from column 0) are whole lines, where a slot of `nx` values would
/// split most of the second slot's chunks over two lines (4% of the 100-wide reference
/// case's time, bench/RESULTS.md).
pub(super) fn ring_slot<T>(nx: usize) -> usize {
    let per_line = LINE / std::mem::size_of::<T>();
    nx.div_ceil(per_line) * per_line
}

/// `n` fresh rings of forces for rows of `nx` (x and y, two [`ring_slot`]s each, zero).
pub(super) fn rings<T: Real>(nx: usize, n: usize) -> Vec<[Lines<T>; 2]> {
    let len = 2 * ring_slot::<T>(nx);
    (0..n)
        .map(|_| [Lines::zeros(len), Lines::zeros(len)])
        .collect()
}

impl<T> Forces<'_, T> {
    /// Row `j`'s forces of this step, x and y (rows of `nx`).
    #[inline(always)]
    pub fn now(&mut self, j: usize, nx: usize) -> [&mut [T]; 2] {
        match &mut self.ring {
            Some([rx, ry]) => {
                // Each slot holds rx.len() / 2 values (ring_slot).
                let s = (j % 2) * (rx.len() / 2);
                [&mut rx[s..s + nx], &mut ry[s..s + nx]]
            }
            None => {
                let s = j * nx - self.base;
                [&mut self.fx[s..s + nx], &mut self.fy[s..s + nx]]
            }
        }
    }

    /// Row `j` of the arrays: with a ring, the forces of the step before (the first half
    /// kick's), else [`Forces::now`].
    #[inline(always)]
    pub fn arrays(&mut self, j: usize, nx: usize) -> [&mut [T]; 2] {
        let s = j * nx - self.base;
        [&mut self.fx[s..s + nx], &mut self.fy[s..s + nx]]
    }
}

/// Which forces a row's first half kick uses: those the step starts with (the arrays), or
/// those it has just added up (a drift ahead).
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum KickWith {
    Start,
    Now,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_slots_are_whole_lines() {
        assert_eq!(ring_slot::<f32>(100), 112);
        assert_eq!(ring_slot::<f64>(100), 104);
        assert_eq!(ring_slot::<f32>(16), 16);
        assert_eq!(ring_slot::<f64>(1601) * 8 % LINE, 0);
    }
}
