//! The face-centred cubic lattice of MODEL.md section 9: `nz` close-packed (111) layers of
//! the triangular lattice of section 1, stacked ABC, `r0 sqrt(2/3)` apart. Every interior
//! particle has 12 nearest neighbours at `r0`: 6 in its layer, 3 in each neighbouring one.
//!
//! Site `(i, j, k)` has index `p = (k ny + j) nx + i` and sits at the 2D site `(i, j)`
//! shifted by `(k mod 3)` times `(1/2, sqrt(3)/6) r0` (the stacking A, B, C) at depth
//! `z = k r0 sqrt(2/3)`. Layer 0 (`z = 0`) is the impacted face; loads push along `+z`.
//! Bonds are listed once each, `p < q`, in order of `p` then `q` (found in `fcc_bonds.rs`).

use crate::error::{Error, Result};

/// Nearest neighbours of an interior site.
pub const FCC_NEIGHBOURS: usize = 12;

/// The slots whose partner has the larger index (the particle is the bond's first end):
/// in the layer at 0, 60 and 120 degrees, and the three in the layer above.
pub const FORWARD_SLOTS: [usize; 6] = [0, 1, 2, 6, 7, 8];

/// The slot that sees slot `s`'s bond from its other end.
pub const fn opposite_slot(s: usize) -> usize {
    match s {
        0..=5 => (s + 3) % 6,
        // Above at 270, 150, 30 degrees; below at 210, 330, 90: each the reverse of one.
        6 => 11,
        7 => 10,
        8 => 9,
        9 => 8,
        10 => 7,
        _ => 6,
    }
}

/// `X_q - X_p` of slot `s` in a perfect block, m: in the layer `r0` at `60 s` degrees; to
/// the layer above (6-8) and below (9-11) `r0 / sqrt(3)` in the plane at 270, 150, 30 and
/// 210, 330, 90 degrees, `r0 sqrt(2/3)` deep. A slot and its [`opposite_slot`] are exact
/// negatives, so the two ends of a bond see exactly opposite vectors.
pub fn slot_vector(s: usize, r0: f64) -> [f64; 3] {
    let h = r0 * (2.0f64 / 3.0).sqrt();
    let (y3, y6) = (3f64.sqrt() / 2.0 * r0, 3f64.sqrt() / 6.0 * r0);
    match s {
        0 => [r0, 0.0, 0.0],
        1 => [0.5 * r0, y3, 0.0],
        2 => [-0.5 * r0, y3, 0.0],
        6 => [0.0, -2.0 * y6, h],
        7 => [-0.5 * r0, y6, h],
        8 => [0.5 * r0, y6, h],
        _ => slot_vector(opposite_slot(s), r0).map(|x| -x),
    }
}

/// Largest `nx`, `ny` or `nz` of an FCC block (indices stay in u32 well below this cubed).
pub const MAX_FCC_SIDE: usize = 1000;

/// 0, 1 or 2 for a bond within a layer along 0, +60 or -60 degrees; 3 between layers
/// (bond vector `r`, spacing `r0`).
pub fn in_plane_orientation(r: [f64; 3], r0: f64) -> u8 {
    if r[2].abs() > 1e-6 * r0 {
        3
    } else if r[1].abs() < 1e-6 * r0 {
        0
    } else if r[0] * r[1] > 0.0 {
        1
    } else {
        2
    }
}

/// Names of [`in_plane_orientation`]'s values: the 2D lattice's `0`, `p60`, `m60` within a
/// layer, `layer` between layers.
pub const ORIENTATION_LABELS: [&str; 4] = ["0", "p60", "m60", "layer"];

/// An `nx` x `ny` x `nz` block of the FCC lattice with free faces, cut by a shape or not
/// (absent sites keep their index, hold no bond and never move, as in 2D).
#[derive(Clone, Debug)]
pub struct FccLattice {
    /// Sites per row.
    pub nx: usize,
    /// Rows per layer.
    pub ny: usize,
    /// Layers.
    pub nz: usize,
    /// Nearest-neighbour distance r0, m.
    pub spacing: f64,
    /// Every bond `[p, q]`, `p < q`, sorted.
    pub bonds: Vec<[u32; 2]>,
    /// Which sites hold a particle (`None`: all), from `geometry.mask` and `geometry.holes`.
    pub present: Option<Vec<bool>>,
    /// Whether the rows wrap (`boundaries.left = right = "periodic"`): site `i` of a row
    /// bonds across the seam to the sites at `i +- nx`, one period `nx r0` along x over.
    pub periodic_x: bool,
}

impl FccLattice {
    /// Builds the block, refusing sides outside `1..=MAX_FCC_SIDE` (2 for `nx`, `ny`).
    pub fn new(nx: usize, ny: usize, nz: usize, spacing: f64) -> Result<Self> {
        Self::with_present(Self::sites(nx, ny, nz, spacing)?, None)
    }

    /// The sites of the block alone, all present, no bonds (where a shape is cut or a disc
    /// placed before the bonds are listed).
    pub fn sites(nx: usize, ny: usize, nz: usize, spacing: f64) -> Result<Self> {
        Self::check_size(nx, ny, nz)?;
        Ok(FccLattice {
            nx,
            ny,
            nz,
            spacing,
            bonds: Vec::new(),
            present: None,
            periodic_x: false,
        })
    }

    /// The block of `sites` (wrapping in x if they say so) with only the sites `present`
    /// marks (`None`: all), bonding only present pairs.
    pub fn with_present(sites: FccLattice, present: Option<Vec<bool>>) -> Result<Self> {
        let mut l = sites;
        if let Some(m) = &present {
            assert_eq!(m.len(), l.n_particles(), "one flag a site");
        }
        l.present = present;
        l.bonds = l.find_bonds();
        Ok(l)
    }

    /// Whether site `p` holds a particle (see [`FccLattice::present`]).
    pub fn is_present(&self, p: usize) -> bool {
        self.present.as_ref().is_none_or(|m| m[p])
    }

    /// Number of particles (present sites).
    pub fn n_present(&self) -> usize {
        self.present
            .as_ref()
            .map_or(self.n_particles(), |m| m.iter().filter(|&&x| x).count())
    }

    /// The present sites, ascending.
    pub fn present_list(&self) -> Vec<usize> {
        (0..self.n_particles())
            .filter(|&p| self.is_present(p))
            .collect()
    }

    /// Checks the sides: `nx`, `ny` from 2, `nz` from 1, each at most [`MAX_FCC_SIDE`].
    pub fn check_size(nx: usize, ny: usize, nz: usize) -> Result<()> {
        for (key, n, lo) in [
            ("lattice.nx", nx, 2),
            ("lattice.ny", ny, 2),
            ("lattice.nz", nz, 1),
        ] {
            if !(lo..=MAX_FCC_SIDE).contains(&n) {
                return Err(Error::config(
                    key,
                    format!("must be between {lo} and {MAX_FCC_SIDE} on an fcc lattice, got {n}"),
                ));
            }
        }
        Ok(())
    }

    /// Number of sites, present or not (the engines' arrays hold them all).
    pub fn n_particles(&self) -> usize {
        self.nx * self.ny * self.nz
    }

    /// Number of bonds.
    pub fn n_bonds(&self) -> usize {
        self.bonds.len()
    }

    /// Index of site `(i, j, k)`.
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (k * self.ny + j) * self.nx + i
    }

    /// `(i, j, k)` of site `p`.
    pub fn ijk(&self, p: usize) -> [usize; 3] {
        [
            p % self.nx,
            (p / self.nx) % self.ny,
            p / (self.nx * self.ny),
        ]
    }

    /// Distance between neighbouring layers, `r0 sqrt(2/3)`, m.
    pub fn layer_spacing(&self) -> f64 {
        self.spacing * (2.0f64 / 3.0).sqrt()
    }

    /// Position of site `p`, m.
    pub fn site(&self, p: usize) -> [f64; 3] {
        let [i, j, k] = self.ijk(p);
        self.site_at(i as i64, j as i64, k as i64)
    }

    /// Position of site `(i, j, k)` of the infinite lattice the block is cut from, m.
    pub fn site_at(&self, i: i64, j: i64, k: i64) -> [f64; 3] {
        let s = k.rem_euclid(3) as f64;
        let r0 = self.spacing;
        [
            (i as f64 + 0.5 * j.rem_euclid(2) as f64 + 0.5 * s) * r0,
            (j as f64 * 3f64.sqrt() / 2.0 + s * 3f64.sqrt() / 6.0) * r0,
            k as f64 * self.layer_spacing(),
        ]
    }

    /// `(di, dj, dk)` from site `(i, j, k)` to its partner along slot `s` (whether or not
    /// the block holds it): the same for every site of a row, as it depends on `j mod 2`
    /// and `k mod 3` only. `di` is -2 to 2 (two where the stacking wraps from C to A).
    pub fn slot_step(&self, j: usize, k: usize, s: usize) -> [i64; 3] {
        let (j, k) = ((j % 2) as i64 + 4, (k % 3) as i64 + 6);
        let x = self.site_at(5, j, k);
        let d = slot_vector(s, self.spacing);
        (0..45)
            .map(|n| [n % 5 - 2, (n / 5) % 3 - 1, n / 15 - 1])
            .find(|[di, dj, dk]| {
                let y = self.site_at(5 + di, j + dj, k + dk);
                (0..3).all(|c| (y[c] - x[c] - d[c]).abs() < 1e-6 * self.spacing)
            })
            .expect("every slot's partner is within two sites")
    }

    /// Number of bonds of a whole `nx x ny x nz` block, counted without building it (as
    /// [`FccLattice::new`] would list them).
    pub fn bond_count(nx: usize, ny: usize, nz: usize) -> usize {
        Self::bond_count_of(nx, ny, nz, false)
    }

    /// [`FccLattice::bond_count`], with rows that wrap if `periodic_x` (every site then
    /// has its partners along x).
    pub fn bond_count_of(nx: usize, ny: usize, nz: usize, periodic_x: bool) -> usize {
        let probe = FccLattice::sites(2, 2, 1, 1.0).expect("a valid block");
        let (n, m, l) = (nx as i64, ny as i64, nz as i64);
        let mut count = 0;
        for k in 0..nz.min(3) {
            for j in 0..ny.min(2) {
                for s in FORWARD_SLOTS {
                    let [di, dj, dk] = probe.slot_step(j, k, s);
                    // Rows j, j + 2, ... and layers k, k + 3, ... of this kind whose partner
                    // row and layer exist, times the sites whose partner site exists.
                    let rows = (j as i64..m)
                        .step_by(2)
                        .filter(|&y| (0..m).contains(&(y + dj)));
                    let layers = (k as i64..l)
                        .step_by(3)
                        .filter(|&z| (0..l).contains(&(z + dk)));
                    let sites = if periodic_x { n } else { (n - di.abs()).max(0) };
                    count += (rows.count() * layers.count()) as i64 * sites;
                }
            }
        }
        count as usize
    }

    /// The name of bond `b`'s direction ([`ORIENTATION_LABELS`]).
    pub fn orientation_label(&self, b: usize) -> &'static str {
        ORIENTATION_LABELS[in_plane_orientation(self.reference_vector(b), self.spacing) as usize]
    }

    /// `X_q - X_p` of bond `b`, m (across the seam of wrapping rows, to q's image beside
    /// p).
    pub fn reference_vector(&self, b: usize) -> [f64; 3] {
        let [p, q] = self.bonds[b];
        let (a, c) = (self.site(p as usize), self.site(q as usize));
        [self.along_x(c[0] - a[0]), c[1] - a[1], c[2] - a[2]]
    }

    /// The period along x, m (`nx r0`): wrapping rows repeat the block this far over.
    pub fn period_x(&self) -> f64 {
        self.nx as f64 * self.spacing
    }

    /// `dx` (m) as the nearest image's along x when the rows wrap.
    pub fn along_x(&self, dx: f64) -> f64 {
        if self.periodic_x {
            let l = self.period_x();
            dx - l * (dx / l).round()
        } else {
            dx
        }
    }

    /// Whether bond `b` crosses the seam of wrapping rows.
    pub fn wraps(&self, b: usize) -> bool {
        let [p, q] = self.bonds[b];
        let dx = self.site(q as usize)[0] - self.site(p as usize)[0];
        self.periodic_x && (dx - self.along_x(dx)).abs() > 0.5 * self.spacing
    }

    /// Extent of the sites' bounding box along x, y and z, m.
    pub fn extent(&self) -> [f64; 3] {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in 0..self.n_particles() {
            let x = self.site(p);
            for d in 0..3 {
                lo[d] = lo[d].min(x[d]);
                hi[d] = hi[d].max(x[d]);
            }
        }
        [0, 1, 2].map(|d| hi[d] - lo[d])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::NO_BOND;

    #[test]
    fn interior_sites_have_twelve_neighbours_at_r0() {
        let l = FccLattice::new(6, 6, 6, 1.0).unwrap();
        let mut count = vec![0; l.n_particles()];
        for b in 0..l.n_bonds() {
            let [p, q] = l.bonds[b];
            count[p as usize] += 1;
            count[q as usize] += 1;
            let r = l.reference_vector(b);
            assert!(((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt() - 1.0).abs() < 1e-12);
        }
        assert_eq!(count[l.index(3, 3, 3)], FCC_NEIGHBOURS);
        // The slots hold each bond twice, once from each end, in ascending order per group.
        let t = l.neighbour_slots();
        let filled: usize = t
            .iter()
            .map(|s| s.iter().filter(|e| e[0] != NO_BOND).count())
            .sum();
        assert_eq!(filled, 2 * l.n_bonds());
        assert!(t[l.index(3, 3, 3)].iter().all(|e| e[0] != NO_BOND));
        for (p, slots) in t.iter().enumerate() {
            for (s, e) in slots.iter().enumerate().filter(|(_, e)| e[0] != NO_BOND) {
                let [a, c] = l.bonds[e[0] as usize];
                assert!((a as usize == p && c == e[1]) || (c as usize == p && a == e[1]));
                // Slot s is the direction slot_vector(s), from either end.
                let (x, y) = (l.site(p), l.site(e[1] as usize));
                let d = slot_vector(s, 1.0);
                assert!(
                    (0..3).all(|c| (y[c] - x[c] - d[c]).abs() < 1e-12),
                    "slot {s} of {p}"
                );
                assert_eq!(FORWARD_SLOTS.contains(&s), (e[1] as usize) > p);
            }
            for g in [&slots[6..9], &slots[9..12]] {
                let q: Vec<u32> = g.iter().filter(|e| e[0] != NO_BOND).map(|e| e[1]).collect();
                assert!(q.windows(2).all(|w| w[0] < w[1]));
            }
        }
        assert!(count.iter().all(|&c| c <= FCC_NEIGHBOURS));
        for (nx, ny, nz) in [(2, 2, 1), (6, 6, 6), (5, 3, 4), (9, 2, 7)] {
            let l = FccLattice::new(nx, ny, nz, 1.0).unwrap();
            assert_eq!(
                FccLattice::bond_count(nx, ny, nz),
                l.n_bonds(),
                "{nx} {ny} {nz}"
            );
            let t = l.neighbour_slots();
            for (p, slots) in t.iter().enumerate() {
                let [i, j, k] = l.ijk(p);
                for (s, e) in slots.iter().enumerate() {
                    let [di, dj, dk] = l.slot_step(j, k, s);
                    let q = [i as i64 + di, j as i64 + dj, k as i64 + dk];
                    let inside = (0..3).all(|c| (0..[nx, ny, nz][c] as i64).contains(&q[c]));
                    let want = inside.then(|| l.index(q[0] as usize, q[1] as usize, q[2] as usize));
                    let got = (e[0] != NO_BOND).then(|| e[1] as usize);
                    assert_eq!(got, want, "slot {s} of {p}");
                }
            }
        }
        assert!(FccLattice::new(6, 6, 0, 1.0).is_err());
    }
}
