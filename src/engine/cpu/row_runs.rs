//! Which bond runs each row has, and which rows the vector row kernel can step.

use std::ops::Range;

use crate::lattice::{BondRun, Lattice, Orientation};

/// The runs of each row, as index ranges into `l.runs` (which is in row order).
pub(super) fn runs_by_row(l: &Lattice) -> Vec<Range<usize>> {
    let mut out = vec![0..0; l.ny];
    let mut i = 0;
    for (j, r) in out.iter_mut().enumerate() {
        let start = i;
        while i < l.runs.len() && l.runs[i].p0 as usize / l.nx == j {
            i += 1;
        }
        *r = start..i;
    }
    debug_assert_eq!(i, l.runs.len(), "runs are in row order");
    out
}

/// Whether each row's runs are the three that span it: the horizontal run over the row,
/// and the `+60` and `-60` runs to the next row, as long as the row's parity allows.
pub(super) fn full_rows(l: &Lattice, row_runs: &[Range<usize>]) -> Vec<bool> {
    let nx = l.nx as u32;
    row_runs
        .iter()
        .enumerate()
        .map(|(j, r)| {
            let runs = &l.runs[r.clone()];
            let (row, odd) = (j as u32 * nx, (j % 2) as u32);
            let is = |run: &BondRun, o: Orientation, p0: u32, dq: u32, len: u32| {
                run.orientation == o && run.p0 == p0 && run.dq == dq && run.len == len
            };
            runs.len() == 3
                && j + 1 < l.ny
                && is(&runs[0], Orientation::Deg0, row, 1, nx - 1)
                && is(&runs[1], Orientation::Plus60, row, nx + odd, nx - odd)
                && is(
                    &runs[2],
                    Orientation::Minus60,
                    row + 1 - odd,
                    nx - 1 + odd,
                    nx - 1 + odd,
                )
        })
        .collect()
}
