//! The particle arrays (and the ring of forces) on cache lines: each array starts on a
//! 64-byte boundary, so a row whose length is a whole number of lines (16 f32 or 8 f64
//! particles a line) lies on lines, and the vector kernels' chunks of it do not straddle
//! two. A `Vec<T>` is aligned to its element only. 1.06x on a 1600 x 7 sample in f32;
//! nothing on the reference case (a row in four starts on a line) or on a 4e6-particle
//! sample, whose arrays stream from memory (bench/RESULTS.md).

use std::ops::{Deref, DerefMut};

use crate::real::Real;

/// A cache line, bytes.
pub(super) const LINE: usize = 64;

/// A cache line of storage.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Line([u8; LINE]);

/// `len` values of `T` on whole cache lines from a line boundary; a slice otherwise.
#[derive(Clone)]
pub(super) struct Lines<T> {
    lines: Vec<Line>,
    len: usize,
    _values: std::marker::PhantomData<T>,
}

impl<T: Real> Lines<T> {
    /// `n` zeros, every page written: a zeroed allocation is mapped lazily, and its page
    /// faults would fall in the first step (and on both threads at once), not in the setup.
    pub fn zeros(n: usize) -> Self {
        let per_line = std::mem::size_of::<Line>() / std::mem::size_of::<T>();
        let mut lines = vec![Line([0; LINE]); n.div_ceil(per_line)];
        // A line in every 4 KiB page.
        for l in lines.iter_mut().step_by(64) {
            *l = std::hint::black_box(*l);
        }
        // (The all-zero bit pattern is 0.0 in f32 and f64.)
        Lines {
            lines,
            len: n,
            _values: std::marker::PhantomData,
        }
    }

    /// A copy of `values`.
    pub fn from_slice(values: &[T]) -> Self {
        let mut out = Self::zeros(values.len());
        out.copy_from_slice(values);
        out
    }
}

impl<T> Deref for Lines<T> {
    type Target = [T];

    fn deref(&self) -> &[T] {
        // SAFETY: `lines` holds at least `len` values of `T` (f32 or f64: any bit pattern
        // is a value), and a line's alignment is a multiple of theirs.
        unsafe { std::slice::from_raw_parts(self.lines.as_ptr() as *const T, self.len) }
    }
}

impl<T> DerefMut for Lines<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        // SAFETY: as in `deref`, and `&mut self` borrows the storage uniquely.
        unsafe { std::slice::from_raw_parts_mut(self.lines.as_mut_ptr() as *mut T, self.len) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_start_on_a_line_and_hold_their_values() {
        for n in [0, 1, 15, 16, 17, 1000] {
            let v: Vec<f32> = (0..n).map(|i| i as f32 * 0.5 - 3.0).collect();
            let a = Lines::from_slice(&v);
            assert_eq!(a.as_ptr() as usize % LINE, 0);
            assert_eq!(&a[..], &v[..]);
            let z = Lines::<f64>::zeros(n);
            assert_eq!(z.as_ptr() as usize % LINE, 0);
            assert!(z.len() == n && z.iter().all(|&x| x == 0.0));
        }
    }
}
