//! The fused step's memory layout: the padded block, row by row, and where each slot's
//! partner and bond limit are from a particle, for each kind of row.

use crate::lattice::fcc::{opposite_slot, FccLattice, FCC_NEIGHBOURS, FORWARD_SLOTS};

/// Ghost sites on each side along i (where the stacking wraps from C back to A a partner
/// can be two sites along the row away).
pub(crate) const PAD: usize = 2;

/// Ghost rows and layers on each side along j and k (a partner is at most one away).
pub(crate) const PAD_JK: usize = 1;

/// The limit where the block ends (no bond): below every real limit (the break strain,
/// 0 once broken, or infinity), so a slot has a bond where its limit is not negative.
pub(crate) const ABSENT: f32 = -1.0;

/// Kinds of row: `j mod 2` and `k mod 3` fix where each slot's partner is.
pub(crate) const ROW_KINDS: usize = 6;

/// The padded block's shape.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Shape {
    pub(crate) nx: usize,
    pub(crate) ny: usize,
    pub(crate) nz: usize,
    /// Padded row length.
    pub(crate) w: usize,
    /// Padded rows per layer.
    pub(crate) h: usize,
}

impl Shape {
    /// The padded shape of lattice `l`.
    pub(crate) fn of(l: &FccLattice) -> Self {
        Shape {
            nx: l.nx,
            ny: l.ny,
            nz: l.nz,
            w: l.nx + 2 * PAD,
            h: l.ny + 2 * PAD_JK,
        }
    }

    /// Padded row of `(j, k)`.
    pub(crate) fn row(&self, j: usize, k: usize) -> usize {
        (k + PAD_JK) * self.h + j + PAD_JK
    }

    /// `(j, k)` of padded row `r`, or `None` for a ghost row.
    pub(crate) fn real_row(&self, r: usize) -> Option<(usize, usize)> {
        let (k, j) = (r / self.h, r % self.h);
        let real =
            (PAD_JK..self.nz + PAD_JK).contains(&k) && (PAD_JK..self.ny + PAD_JK).contains(&j);
        real.then(|| (j - PAD_JK, k - PAD_JK))
    }

    /// The kind of row `(j, k)` (`j mod 2` and `k mod 3` fix where each slot's partner is),
    /// below [`ROW_KINDS`].
    pub(crate) fn kind(j: usize, k: usize) -> usize {
        (k % 3) * 2 + j % 2
    }

    /// Index of component `c` of real particle `p` in a per-component array.
    pub(crate) fn at(&self, p: usize, c: usize) -> usize {
        let (i, j, k) = (
            p % self.nx,
            (p / self.nx) % self.ny,
            p / (self.nx * self.ny),
        );
        (self.row(j, k) * 3 + c) * self.w + i + PAD
    }

    /// Index of the limit of real particle `p`'s forward slot `f` (0..6).
    pub(crate) fn limit_at(&self, p: usize, f: usize) -> usize {
        let (i, j, k) = (
            p % self.nx,
            (p / self.nx) % self.ny,
            p / (self.nx * self.ny),
        );
        (self.row(j, k) * 6 + f) * self.w + i + PAD
    }

    /// Length of a per-component array.
    pub(crate) fn len3(&self) -> usize {
        (self.nz + 2 * PAD_JK) * self.h * 3 * self.w
    }
}

/// For rows that wrap: copies each real row's sites at the seam into its ghost columns
/// (the `PAD` ghosts before site 0 hold sites `nx - PAD..nx`, those after the last hold
/// `0..PAD`), so a slot whose partner is across the seam reads its image there. `x` holds
/// `per_row` arrays of `w` entries a row (3: a component array; 6: the limits).
pub(crate) fn mirror_seam<T: Copy>(sh: &Shape, x: &mut [T], per_row: usize) {
    let (w, nx) = (sh.w, sh.nx);
    for r in (0..x.len() / (per_row * w)).filter(|&r| sh.real_row(r).is_some()) {
        for c in 0..per_row {
            let row = &mut x[(r * per_row + c) * w..][..w];
            for g in 0..PAD {
                row[g] = row[nx + g];
                row[PAD + nx + g] = row[PAD + g];
            }
        }
    }
}

/// Where each slot's partner is, for one kind of row.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Offsets {
    /// From a particle to its partner in a per-component array.
    pub(crate) u: [isize; FCC_NEIGHBOURS],
    /// From the limit of the particle's first forward slot to the limit of the slot's
    /// bond (held by the partner, at its forward slot, where the slot points back).
    pub(crate) limit: [isize; FCC_NEIGHBOURS],
}

/// Forward slot number (index into [`FORWARD_SLOTS`]) of each slot's bond, from the end
/// that holds it.
pub(crate) fn holder_slot(s: usize) -> usize {
    let f = if FORWARD_SLOTS.contains(&s) {
        s
    } else {
        opposite_slot(s)
    };
    FORWARD_SLOTS
        .iter()
        .position(|&x| x == f)
        .expect("a forward slot")
}

/// What every row's pass reads.
pub(crate) struct Consts<T> {
    pub(crate) shape: Shape,
    pub(crate) offsets: [Offsets; ROW_KINDS],
    /// Each slot's vector, rounded to `T`.
    pub(crate) vectors: [[T; 3]; FCC_NEIGHBOURS],
    pub(crate) k12: T,
    pub(crate) eps0: T,
    pub(crate) inv_r0sq: T,
    pub(crate) h: T,
    pub(crate) dt: T,
}

/// The offsets of every slot for each kind of row ([`FccLattice::slot_step`]).
pub(crate) fn row_offsets(l: &FccLattice, sh: Shape) -> [Offsets; ROW_KINDS] {
    let mut all = [Offsets::default(); ROW_KINDS];
    for (kind, o) in all.iter_mut().enumerate() {
        for s in 0..FCC_NEIGHBOURS {
            let [di, dj, dk] = l.slot_step(kind % 2, kind / 2, s);
            let rows = dk as isize * sh.h as isize + dj as isize;
            o.u[s] = rows * 3 * sh.w as isize + di as isize;
            // The bond's limit: this particle's own, or the partner's at the reverse slot.
            let own = FORWARD_SLOTS.contains(&s);
            let holder = if own {
                0
            } else {
                rows * 6 * sh.w as isize + di as isize
            };
            o.limit[s] = holder + (holder_slot(s) * sh.w) as isize;
        }
    }
    all
}
