//! A block's forces: the arrays, or a ring of two rows for a step that uses them up.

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
    /// x and y, two rows of the lattice each, zero between steps.
    pub ring: Option<[&'a mut [T]; 2]>,
}

impl<T> Forces<'_, T> {
    /// Row `j`'s forces of this step, x and y (rows of `nx`).
    #[inline(always)]
    pub fn now(&mut self, j: usize, nx: usize) -> [&mut [T]; 2] {
        match &mut self.ring {
            Some([rx, ry]) => {
                let s = (j % 2) * nx;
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
