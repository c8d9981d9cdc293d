//! The triangular lattice of MODEL.md section 1: sites, bonds and their orientations,
//! the neighbour table, and bond runs for vectorised loops.
//!
//! Site `(i, j)` has index `p = j * nx + i` and sits at
//! `X = (i + (j mod 2) / 2) r0`, `Y = j sqrt(3)/2 r0`. Row 0 is the impacted surface.
//! Bonds are numbered row by row: the horizontal bonds of row `j`, then the `+60` bonds
//! from row `j` to `j + 1`, then the `-60` bonds from row `j` to `j + 1`. Each of these
//! groups is a [`BondRun`]: consecutive bonds whose end particles are consecutive too,
//! which lets the CPU engine stream them.

pub mod fcc;
mod fcc_bonds;
pub mod fcc_faces;
pub mod shape;

use serde::Serialize;

use crate::error::{Error, Result};

/// Bond orientation in the undeformed lattice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[repr(u8)]
pub enum Orientation {
    /// Along X.
    Deg0 = 0,
    /// Up-right, +60 degrees.
    Plus60 = 1,
    /// Up-left, -60 degrees as a line (120 degrees as a vector from p to q).
    Minus60 = 2,
}

impl Orientation {
    /// All three, in index order.
    pub const ALL: [Orientation; 3] =
        [Orientation::Deg0, Orientation::Plus60, Orientation::Minus60];

    /// Column-name suffix used in outputs.
    pub fn label(self) -> &'static str {
        match self {
            Orientation::Deg0 => "0",
            Orientation::Plus60 => "p60",
            Orientation::Minus60 => "m60",
        }
    }

    /// Unit vector from the first to the second particle of a bond.
    pub fn unit(self) -> [f64; 2] {
        let h = 3f64.sqrt() / 2.0;
        match self {
            Orientation::Deg0 => [1.0, 0.0],
            Orientation::Plus60 => [0.5, h],
            Orientation::Minus60 => [-0.5, h],
        }
    }
}

/// One bond: particle `p`, particle `q`, with `X_q - X_p = spacing * orientation.unit()`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bond {
    /// First particle.
    pub p: u32,
    /// Second particle.
    pub q: u32,
    /// Orientation of `X_q - X_p`.
    pub orientation: Orientation,
}

/// Consecutive bonds `first_bond + t` joining particles `p0 + t` and `p0 + dq + t`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BondRun {
    /// Index of the first bond of the run.
    pub first_bond: u32,
    /// First particle of the first bond.
    pub p0: u32,
    /// `q - p` for every bond of the run.
    pub dq: u32,
    /// Number of bonds.
    pub len: u32,
    /// Common orientation.
    pub orientation: Orientation,
}

impl BondRun {
    /// Second particle of the run's first bond (`p0 + dq`, wrapping: a periodic lattice's
    /// horizontal wrap bond has `q < p`).
    #[inline(always)]
    pub fn q0(&self) -> usize {
        self.p0.wrapping_add(self.dq) as usize
    }
}

/// Marks an empty slot in the neighbour table.
pub const NO_BOND: u32 = u32::MAX;

/// Number of neighbour slots per particle. Slot `s` points at angle `60 s` degrees, so
/// slots `s` and `s + 3` are opposite.
pub const SLOTS: usize = 6;

/// Where the particle in a slot sits relative to `p`, in the index space `p = j nx + i`:
/// `rows` rows up, `columns` columns right, and one more column right when `p` is on an
/// odd row and `odd_shift` is set (odd rows are shifted right by half a spacing).
#[derive(Clone, Copy, Debug)]
pub struct SlotStep {
    /// Rows up (-1, 0 or 1).
    pub rows: i64,
    /// Columns right (-1, 0 or 1), on an even row.
    pub columns: i64,
    /// Whether an odd row adds a column.
    pub odd_shift: bool,
}

/// [`SlotStep`] of each slot, 0 to 5 (60 s degrees). The GPU's gather finds neighbours by
/// these (its WGSL is written from this table).
#[rustfmt::skip]
pub const SLOT_STEPS: [SlotStep; SLOTS] = [
    SlotStep { rows: 0, columns: 1, odd_shift: false },
    SlotStep { rows: 1, columns: 0, odd_shift: true },
    SlotStep { rows: 1, columns: -1, odd_shift: true },
    SlotStep { rows: 0, columns: -1, odd_shift: false },
    SlotStep { rows: -1, columns: -1, odd_shift: true },
    SlotStep { rows: -1, columns: 0, odd_shift: true },
];

/// Index offset from a particle on a row of parity `odd` to the particle in its slot
/// `slot`, on a lattice `nx` particles wide.
pub fn slot_offset(slot: usize, nx: usize, odd: bool) -> i64 {
    let s = SLOT_STEPS[slot];
    s.rows * nx as i64 + s.columns + (s.odd_shift && odd) as i64
}

/// Most sites per row and most rows.
pub const MAX_SIDE: usize = 1 << 14;

/// The undeformed triangular lattice and its bond topology.
#[derive(Clone, Debug)]
pub struct Lattice {
    /// Sites per row.
    pub nx: usize,
    /// Rows.
    pub ny: usize,
    /// Nearest-neighbour distance, m.
    pub spacing: f64,
    /// All bonds, in run order.
    pub bonds: Vec<Bond>,
    /// The bonds as streaming runs (covering `bonds` exactly, in order).
    pub runs: Vec<BondRun>,
    /// Which sites hold a particle (MODEL.md section 8's geometry); `None`: all of them.
    /// An absent site keeps its index (so `p = j nx + i` holds) but has no bonds, never
    /// moves, and is left out of every output.
    pub present: Option<Vec<bool>>,
    /// Whether rows wrap around (periodic left and right boundaries).
    pub periodic_x: bool,
}

impl Lattice {
    /// Builds an `nx` x `ny` lattice (at least 2 x 2) of spacing `spacing`: every site
    /// present, free edges.
    pub fn new(nx: usize, ny: usize, spacing: f64) -> Result<Self> {
        Self::with_shape(nx, ny, spacing, None, false)
    }

    /// Builds an `nx` x `ny` lattice of spacing `spacing` with only the sites `present`
    /// marks (`None`: all), bonding only present pairs; with `periodic_x`, the rows wrap
    /// around (site `nx - 1` bonds to site 0 across the seam, `nx >= 3`).
    ///
    /// Runs are split where a bond is missing. A wrap bond is a run of its own, right
    /// after the run of its orientation in its row, so every particle still gets its
    /// forces in the order slots 4, 5, 0, 3, 1, 2 except the last column of a periodic
    /// lattice, which gets slot 3 (from the row's run) before slot 0 (its wrap bond).
    /// Its `dq` is `q - p` as a wrapping `u32` (negative for the horizontal wrap bond).
    pub fn with_shape(
        nx: usize,
        ny: usize,
        spacing: f64,
        present: Option<Vec<bool>>,
        periodic_x: bool,
    ) -> Result<Self> {
        Self::check_size(nx, ny)?;
        if let Some(m) = &present {
            assert_eq!(m.len(), nx * ny, "one presence flag per site");
        }
        let here = |p: usize| present.as_ref().is_none_or(|m| m[p]);
        let mut bonds = Vec::with_capacity(3 * nx * ny);
        let mut runs = Vec::with_capacity(3 * ny);
        // Bonds p0 + t -> p0 + t + dq (wrapping) for t < len, split into runs of present
        // pairs.
        let mut push_run =
            |bonds: &mut Vec<Bond>, p0: usize, dq: u32, len: usize, o: Orientation| {
                let mut open: Option<usize> = None;
                for t in 0..=len {
                    let pq = (t < len).then(|| {
                        let p = (p0 + t) as u32;
                        (p, p.wrapping_add(dq))
                    });
                    let keep = pq.is_some_and(|(p, q)| here(p as usize) && here(q as usize));
                    if keep {
                        let (p, q) = pq.expect("kept");
                        if open.is_none() {
                            open = Some(bonds.len());
                            runs.push(BondRun {
                                first_bond: bonds.len() as u32,
                                p0: p,
                                dq,
                                len: 0,
                                orientation: o,
                            });
                        }
                        bonds.push(Bond {
                            p,
                            q,
                            orientation: o,
                        });
                        runs.last_mut().expect("open run").len += 1;
                    } else {
                        open = None;
                    }
                }
            };
        let (nx32, wrap) = (nx as u32, periodic_x);
        for j in 0..ny {
            let row = j * nx;
            push_run(&mut bonds, row, 1, nx - 1, Orientation::Deg0);
            if wrap {
                push_run(
                    &mut bonds,
                    row + nx - 1,
                    (nx32 - 1).wrapping_neg(),
                    1,
                    Orientation::Deg0,
                );
            }
            if j + 1 < ny {
                if j % 2 == 0 {
                    // Row j+1 is shifted right by half a spacing.
                    push_run(&mut bonds, row, nx32, nx, Orientation::Plus60);
                    push_run(&mut bonds, row + 1, nx32 - 1, nx - 1, Orientation::Minus60);
                    if wrap {
                        push_run(&mut bonds, row, 2 * nx32 - 1, 1, Orientation::Minus60);
                    }
                } else {
                    push_run(&mut bonds, row, nx32 + 1, nx - 1, Orientation::Plus60);
                    if wrap {
                        push_run(&mut bonds, row + nx - 1, 1, 1, Orientation::Plus60);
                    }
                    push_run(&mut bonds, row, nx32, nx, Orientation::Minus60);
                }
            }
        }
        Ok(Lattice {
            nx,
            ny,
            spacing,
            bonds,
            runs,
            present,
            periodic_x,
        })
    }

    /// The particle in slot `slot` of particle `p`, across the seam of a periodic lattice;
    /// `None` off the lattice.
    pub fn neighbour(&self, p: usize, slot: usize) -> Option<usize> {
        let (i, j) = ((p % self.nx) as i64, (p / self.nx) as i64);
        let s = SLOT_STEPS[slot];
        let ni = i + s.columns + (s.odd_shift && j % 2 == 1) as i64;
        let nj = j + s.rows;
        let nx = self.nx as i64;
        let ni = if self.periodic_x {
            ni.rem_euclid(nx)
        } else {
            ni
        };
        ((0..nx).contains(&ni) && (0..self.ny as i64).contains(&nj))
            .then(|| (nj * nx + ni) as usize)
    }

    /// The slot table: `[p * 6 + s]` is the bond in direction `60 s` degrees from `p`, or
    /// [`NO_BOND`]. Built on demand (24 bytes a particle, which the CPU engine does not
    /// need; the GPU packing and grain growth build it and let it go).
    pub fn slots(&self) -> Vec<u32> {
        let mut slots = vec![NO_BOND; self.nx * self.ny * SLOTS];
        for (b, bond) in self.bonds.iter().enumerate() {
            let s = bond.orientation as usize; // 0, 60 or 120 degrees from p to q
            slots[bond.p as usize * SLOTS + s] = b as u32;
            slots[bond.q as usize * SLOTS + s + 3] = b as u32;
        }
        slots
    }

    /// Whether bond `b` crosses the seam of a periodic lattice (its sites are not `r0`
    /// apart: draw it from `p` along its orientation).
    pub fn wraps(&self, b: usize) -> bool {
        let bond = self.bonds[b];
        self.periodic_x && {
            let (ip, iq) = (bond.p as usize % self.nx, bond.q as usize % self.nx);
            ip.abs_diff(iq) > 1
        }
    }

    /// Checks the side lengths without building anything.
    pub fn check_size(nx: usize, ny: usize) -> Result<()> {
        for (key, n) in [("lattice.nx", nx), ("lattice.ny", ny)] {
            if !(2..=MAX_SIDE).contains(&n) {
                return Err(Error::config(
                    key,
                    format!("must be between 2 and {MAX_SIDE}, got {n}"),
                ));
            }
        }
        Ok(())
    }

    /// Bonds of an `nx` x `ny` lattice without building it: `nx - 1` along each row and
    /// `2 nx - 1` between each pair of neighbouring rows.
    pub fn bond_count(nx: usize, ny: usize) -> usize {
        ny * (nx - 1) + (ny - 1) * (2 * nx - 1)
    }

    /// Number of particles.
    pub fn n_particles(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether site `p` holds a particle (see [`Lattice::present`]).
    pub fn is_present(&self, p: usize) -> bool {
        self.present.as_ref().is_none_or(|m| m[p])
    }

    /// Number of particles that exist (sites inside the sample's shape); the arrays of
    /// the engines hold [`Lattice::n_particles`], one per site.
    pub fn n_present(&self) -> usize {
        self.present
            .as_ref()
            .map_or(self.n_particles(), |m| m.iter().filter(|&&x| x).count())
    }

    /// Indices of the particles that exist, ascending: the particles every output lists.
    pub fn present_list(&self) -> Vec<usize> {
        (0..self.n_particles())
            .filter(|&p| self.is_present(p))
            .collect()
    }

    /// Number of bonds.
    pub fn n_bonds(&self) -> usize {
        self.bonds.len()
    }

    /// Reference position of particle `p`, m.
    pub fn site(&self, p: usize) -> [f64; 2] {
        let (i, j) = (p % self.nx, p / self.nx);
        [
            (i as f64 + (j % 2) as f64 * 0.5) * self.spacing,
            j as f64 * 3f64.sqrt() / 2.0 * self.spacing,
        ]
    }

    /// Reference vector `X_q - X_p` of a bond of orientation `o`, m.
    pub fn reference_vector(&self, o: Orientation) -> [f64; 2] {
        let u = o.unit();
        [u[0] * self.spacing, u[1] * self.spacing]
    }

    /// Width and height of the sample's site bounding box, m.
    pub fn extent(&self) -> [f64; 2] {
        [
            (self.nx as f64 - 0.5) * self.spacing,
            (self.ny as f64 - 1.0) * 3f64.sqrt() / 2.0 * self.spacing,
        ]
    }

    /// The other particle of bond `b` seen from particle `p`.
    pub fn other(&self, b: usize, p: u32) -> u32 {
        let bond = self.bonds[b];
        if bond.p == p {
            bond.q
        } else {
            bond.p
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_sample_has_29899_bonds() {
        let l = Lattice::new(100, 101, 1e-5).unwrap();
        assert_eq!(l.n_particles(), 10100);
        assert_eq!(l.n_bonds(), 29899);
        for (nx, ny) in [(100, 101), (2, 2), (3, 7), (40, 41)] {
            let l = Lattice::new(nx, ny, 1.0).unwrap();
            assert_eq!(Lattice::bond_count(nx, ny), l.n_bonds(), "{nx} x {ny}");
        }
    }

    #[test]
    fn every_bond_has_length_r0_and_its_orientation() {
        for (nx, ny) in [(2, 2), (3, 4), (7, 5)] {
            let l = Lattice::new(nx, ny, 2.0).unwrap();
            for b in &l.bonds {
                let (xp, xq) = (l.site(b.p as usize), l.site(b.q as usize));
                let r = l.reference_vector(b.orientation);
                assert!(
                    (xq[0] - xp[0] - r[0]).abs() < 1e-12 && (xq[1] - xp[1] - r[1]).abs() < 1e-12,
                    "{b:?}"
                );
            }
            // No other pair is at distance r0: count all pairs at that distance.
            let n = l.n_particles();
            let mut pairs = 0;
            for p in 0..n {
                for q in p + 1..n {
                    let (a, c) = (l.site(p), l.site(q));
                    let d = ((a[0] - c[0]).powi(2) + (a[1] - c[1]).powi(2)).sqrt();
                    if (d - 2.0).abs() < 1e-9 {
                        pairs += 1;
                    }
                }
            }
            assert_eq!(pairs, l.n_bonds());
        }
    }

    #[test]
    fn interior_particles_have_six_slots_filled_and_runs_cover_bonds() {
        let l = Lattice::new(10, 9, 1.0).unwrap();
        let p = 4 * 10 + 5;
        let slots = l.slots();
        assert!(slots[p * SLOTS..(p + 1) * SLOTS]
            .iter()
            .all(|&b| b != NO_BOND));
        assert_eq!(slots[0..SLOTS].iter().filter(|&&b| b != NO_BOND).count(), 2);
        let mut next = 0;
        for r in &l.runs {
            assert_eq!(r.first_bond, next);
            for t in 0..r.len {
                let b = l.bonds[(r.first_bond + t) as usize];
                assert_eq!(
                    (b.p, b.q, b.orientation),
                    (r.p0 + t, r.p0 + t + r.dq, r.orientation)
                );
            }
            next += r.len;
        }
        assert_eq!(next as usize, l.n_bonds());
    }

    #[test]
    fn slot_steps_find_every_neighbour() {
        for (nx, ny) in [(2, 2), (3, 5), (10, 9), (17, 4)] {
            let l = Lattice::new(nx, ny, 1.0).unwrap();
            for (i, &b) in l.slots().iter().enumerate() {
                if b != NO_BOND {
                    let (p, slot) = (i / SLOTS, i % SLOTS);
                    let q = l.other(b as usize, p as u32) as i64;
                    assert_eq!(p as i64 + slot_offset(slot, nx, (p / nx) % 2 == 1), q);
                }
            }
        }
    }

    #[test]
    fn rejects_too_small_lattice() {
        assert!(Lattice::new(1, 5, 1.0)
            .unwrap_err()
            .to_string()
            .contains("lattice.nx"));
    }
}
