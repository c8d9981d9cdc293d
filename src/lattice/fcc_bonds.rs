//! The FCC block's bonds: found from each kind of row's partners at `r0`, and each site's
//! neighbour slots and the bonds it holds at its forward slots, every pass on every core.

use rayon::prelude::*;

use super::fcc::{opposite_slot, slot_vector, FccLattice, FCC_NEIGHBOURS, FORWARD_SLOTS};
use super::NO_BOND;

impl FccLattice {
    /// Every site's 12 neighbour slots: `(bond, q)` per slot, `NO_BOND` where the block ends.
    /// Slot `s` is always the direction [`slot_vector`]`(s)`: 0-5 in the layer at `60 s`
    /// degrees (the 2D slots); 6-8 the layer above (`k + 1`), 9-11 the layer below. Within
    /// each group the present partners come in ascending `q` (but across the seam of
    /// wrapping rows). The engines add a particle's bond forces in slot order.
    pub fn neighbour_slots(&self) -> Vec<[[u32; 2]; FCC_NEIGHBOURS]> {
        let none = [NO_BOND, NO_BOND];
        let mut t = vec![[none; FCC_NEIGHBOURS]; self.n_particles()];
        for (b, (&[p, q], &s)) in self.bonds.iter().zip(&self.bond_slots()).enumerate() {
            let s = s as usize;
            t[p as usize][s] = [b as u32, q];
            t[q as usize][opposite_slot(s)] = [b as u32, p];
        }
        t
    }

    /// The bond each site holds at each of its forward slots ([`FORWARD_SLOTS`], in
    /// order; `NO_BOND` where none): [`FccLattice::neighbour_slots`]' forward entries (a
    /// site's bonds to later sites, and across the seam of wrapping rows a bond whose first
    /// end reaches it backward), in 24 bytes a site instead of 96.
    pub fn forward_bonds(&self) -> Vec<[u32; 6]> {
        let mut t = vec![[NO_BOND; 6]; self.n_particles()];
        let forward = |s: usize| FORWARD_SLOTS.iter().position(|&x| x == s);
        for (b, (&[p, q], &s)) in self.bonds.iter().zip(&self.bond_slots()).enumerate() {
            let s = s as usize;
            match forward(s) {
                Some(f) => t[p as usize][f] = b as u32,
                None => {
                    let f = forward(opposite_slot(s)).expect("the reverse of a backward slot");
                    t[q as usize][f] = b as u32;
                }
            }
        }
        t
    }

    /// Each bond's slot from its first end: a forward one, or (across the seam of wrapping
    /// rows) a backward one; found on every core.
    fn bond_slots(&self) -> Vec<u8> {
        let dirs: Vec<[f64; 3]> = (0..FCC_NEIGHBOURS)
            .map(|s| slot_vector(s, self.spacing))
            .collect();
        (0..self.n_bonds())
            .into_par_iter()
            .map(|b| {
                let r = self.reference_vector(b);
                let near = |d: &[f64; 3]| (0..3).all(|c| (d[c] - r[c]).abs() < 1e-6 * self.spacing);
                dirs.iter().position(near).expect("a bond along a slot") as u8
            })
            .collect()
    }

    /// Bonds to the sites at `r0` with a larger index: the next sites of the same row, the
    /// next row, and the next layer (the only places they can be), each found by distance;
    /// in order of their first site, found in chunks of sites on every core.
    pub(super) fn find_bonds(&self) -> Vec<[u32; 2]> {
        // Chunks of sites, 64 at a time (so the parts in flight stay small beside the
        // list, which has room for the most a site can have).
        const SITES: usize = 4096;
        let n = self.n_particles();
        let chunks = n.div_ceil(SITES);
        let mut bonds = Vec::with_capacity(6 * n);
        for first in (0..chunks).step_by(64) {
            let parts: Vec<Vec<[u32; 2]>> = (first..(first + 64).min(chunks))
                .into_par_iter()
                .map(|c| self.bonds_from(c * SITES..((c + 1) * SITES).min(n)))
                .collect();
            parts.into_iter().for_each(|part| bonds.extend(part));
        }
        bonds
    }

    /// The 25 places a site's later partners can be, `(di, dj, dk)` in the order
    /// [`FccLattice::bonds_from`] tries them: the next sites of the same row and the next
    /// row, then three rows of the next layer.
    fn candidates() -> [[i64; 3]; 25] {
        let mut all = [[0; 3]; 25];
        let places = [(0, 0..=1), (1, -1..=1)]
            .into_iter()
            .flat_map(|(dk, rows)| rows.flat_map(move |dj| (-2..=2).map(move |di| [di, dj, dk])));
        for (c, x) in all.iter_mut().zip(places) {
            *c = x;
        }
        all
    }

    /// Whether each of the [`FccLattice::candidates`] lies at `r0` from a site of each kind
    /// of row (`j mod 2`, `k mod 3`: [`FccLattice::slot_step`]'s kinds), by distance
    /// between sites of the infinite lattice: the same for every site of a kind, since a
    /// site's position is linear in `i`, `j` and `k` but for its row's parity and stacking.
    fn at_r0(&self) -> [[bool; 25]; 6] {
        let r0sq = self.spacing * self.spacing;
        std::array::from_fn(|kind| {
            let (j, k) = ((kind % 2) as i64 + 4, (kind / 2) as i64 + 6);
            let x = self.site_at(5, j, k);
            let mut at = [false; 25];
            for (n, [di, dj, dk]) in Self::candidates().into_iter().enumerate() {
                let y = self.site_at(5 + di, j + dj, k + dk);
                let d2: f64 = (0..3).map(|d| (y[d] - x[d]).powi(2)).sum();
                at[n] = (d2 / r0sq - 1.0).abs() < 1e-9;
            }
            at
        })
    }

    /// [`FccLattice::find_bonds`] of the sites `sites`.
    fn bonds_from(&self, sites: std::ops::Range<usize>) -> Vec<[u32; 2]> {
        let (nx, ny, nz) = (self.nx as i64, self.ny as i64, self.nz as i64);
        let (at_r0, places) = (self.at_r0(), Self::candidates());
        let mut bonds = Vec::with_capacity(6 * sites.len());
        let mut near = Vec::with_capacity(8);
        for p in sites.filter(|&p| self.is_present(p)) {
            let [i, j, k] = self.ijk(p).map(|v| v as i64);
            let at = &at_r0[(k % 3 * 2 + j % 2) as usize];
            near.clear();
            for (&[di, dj, dk], _) in places.iter().zip(at).filter(|(_, &a)| a) {
                let (mut a, b, c) = (i + di, j + dj, k + dk);
                // Across the seam of wrapping rows: the site one period over (at the
                // same distance as in the infinite lattice).
                if self.periodic_x {
                    a -= a.div_euclid(nx) * nx;
                }
                if a < 0 || b < 0 || a >= nx || b >= ny || c >= nz {
                    continue;
                }
                let q = self.index(a as usize, b as usize, c as usize);
                if q > p && self.is_present(q) {
                    near.push(q as u32);
                }
            }
            near.sort_unstable();
            bonds.extend(near.iter().map(|&q| [p as u32, q]));
        }
        bonds
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bonds by their definition: every later site within two along the row, one row
    /// and one layer, at `r0` by the distance between the two sites (the image one period
    /// over across the seam of wrapping rows), each site's in ascending order.
    fn bonds_by_distance(l: &FccLattice) -> Vec<[u32; 2]> {
        let (nx, ny, nz) = (l.nx as i64, l.ny as i64, l.nz as i64);
        let mut bonds = Vec::new();
        for p in (0..l.n_particles()).filter(|&p| l.is_present(p)) {
            let [i, j, k] = l.ijk(p).map(|v| v as i64);
            let x = l.site(p);
            let mut near = Vec::new();
            for dk in 0..=1 {
                for dj in -1..=1 {
                    for di in -2..=2 {
                        let (mut a, b, c) = (i + di, j + dj, k + dk);
                        let shift = if l.periodic_x { a.div_euclid(nx) } else { 0 };
                        a -= shift * nx;
                        if a < 0 || b < 0 || a >= nx || b >= ny || c >= nz {
                            continue;
                        }
                        let q = l.index(a as usize, b as usize, c as usize);
                        if q <= p || !l.is_present(q) {
                            continue;
                        }
                        let mut y = l.site(q);
                        y[0] += shift as f64 * l.period_x();
                        let d2: f64 = (0..3).map(|d| (y[d] - x[d]).powi(2)).sum();
                        if (d2 / (l.spacing * l.spacing) - 1.0).abs() < 1e-9 {
                            near.push(q as u32);
                        }
                    }
                }
            }
            near.sort_unstable();
            bonds.extend(near.iter().map(|&q| [p as u32, q]));
        }
        bonds
    }

    /// The forward table is the slot table's forward entries, with rows that wrap and
    /// rows that do not.
    #[test]
    fn forward_bonds_are_the_forward_slots() {
        for periodic in [false, true] {
            let mut l = FccLattice::sites(9, 6, 5, 1.0).unwrap();
            l.periodic_x = periodic;
            let l = FccLattice::with_present(l, None).unwrap();
            let (slots, fwd) = (l.neighbour_slots(), l.forward_bonds());
            let mut held = 0;
            for (s, f) in slots.iter().zip(&fwd) {
                assert_eq!(*f, FORWARD_SLOTS.map(|x| s[x][0]));
                held += f.iter().filter(|&&b| b != NO_BOND).count();
            }
            assert_eq!(held, l.n_bonds(), "each bond held once");
        }
    }

    /// The bonds found on every core from each kind of row's partners are those of the
    /// definition, on blocks that wrap and that do not, with holes, thin and past one
    /// chunk of sites.
    #[test]
    fn the_bonds_are_those_at_r0_by_distance() {
        let mut seen = 0;
        for (nx, ny, nz) in [(2, 2, 1), (3, 2, 4), (5, 3, 4), (9, 7, 7), (40, 11, 12)] {
            for periodic in [false, true] {
                for holes in [false, true] {
                    let mut l = FccLattice::sites(nx, ny, nz, 2.5e-10).unwrap();
                    l.periodic_x = periodic;
                    let present = holes.then(|| (0..l.n_particles()).map(|p| p % 7 != 3).collect());
                    let l = FccLattice::with_present(l, present).unwrap();
                    let want = bonds_by_distance(&l);
                    assert_eq!(
                        l.bonds, want,
                        "{nx} x {ny} x {nz}, periodic {periodic}, holes {holes}"
                    );
                    seen += want.len();
                }
            }
        }
        // 40 x 11 x 12 holds 5,280 sites: more than one chunk of 4,096.
        assert!(seen > 100_000, "{seen} bonds");
    }
}
