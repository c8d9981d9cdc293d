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
    /// x and y, two slots of [`ring_slot`] values each ([`aligned_ring`]), zero between
    /// steps. Within a step, a slot that the row kernel writes whole next is not cleared
    /// (`row_kicks::drift_ahead`).
    pub ring: Option<[&'a mut [T]; 2]>,
}

/// A cache line, bytes.
const LINE: usize = 64;

/// The values a ring slot holds for rows of `nx`: whole cache lines. Each slot then
/// starts on a line, so the vector kernels' chunks of a row's forces (from column 0) are
/// whole lines, where a slot of `nx` values would split most of the second slot's chunks
/// over two lines (4% of the 100-wide reference case's time, bench/RESULTS.md).
pub(super) fn ring_slot<T>(nx: usize) -> usize {
    let per_line = LINE / std::mem::size_of::<T>();
    nx.div_ceil(per_line) * per_line
}

/// One component of a ring for rows of `nx`, zero: two slots and a line's slack, from
/// which [`aligned_ring`] takes the slots on a line boundary.
pub(super) fn ring_component<T: Copy>(nx: usize, zero: T) -> Vec<T> {
    vec![zero; 2 * ring_slot::<T>(nx) + LINE / std::mem::size_of::<T>()]
}

/// The two slots of a [`ring_component`], starting on a cache line.
pub(super) fn aligned_ring<T>(v: &mut [T], nx: usize) -> &mut [T] {
    let start = v.as_ptr().align_offset(LINE).min(v.len());
    &mut v[start..start + 2 * ring_slot::<T>(nx)]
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
    fn ring_slots_are_whole_lines_from_a_line_boundary() {
        assert_eq!(ring_slot::<f32>(100), 112);
        assert_eq!(ring_slot::<f64>(100), 104);
        assert_eq!(ring_slot::<f32>(16), 16);
        for nx in [1, 15, 17, 100, 1601] {
            let mut v = ring_component(nx, 0.0f32);
            let r = aligned_ring(&mut v, nx);
            assert_eq!(r.as_ptr() as usize % LINE, 0, "nx = {nx}");
            assert_eq!(r.len(), 2 * ring_slot::<f32>(nx));
            let mut v = ring_component(nx, 0.0f64);
            let r = aligned_ring(&mut v, nx);
            assert_eq!(r.as_ptr() as usize % LINE, 0, "nx = {nx}, f64");
        }
    }
}
