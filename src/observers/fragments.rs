//! Fragments (MODEL.md section 8): connected sets of particles joined by intact bonds. A
//! broken or pre-broken bond joins nothing (it still pushes in compression, but holds
//! nothing together); an absent particle belongs to no fragment; a particle with no
//! intact bond is a fragment of size 1.

use serde::Serialize;

use crate::lattice::Lattice;
use crate::model::breaks::{broke_by, PREBROKEN};

/// Fragments of a sample at one step.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Fragments {
    /// Number of fragments.
    pub n_fragments: usize,
    /// Particles in the largest fragment (0 for a sample without particles).
    pub largest: usize,
    /// `(size, count)`: how many fragments have each size, one entry per size that occurs,
    /// in ascending size.
    pub distribution: Vec<(usize, usize)>,
}

impl Fragments {
    /// Particles in all fragments: every present particle once.
    pub fn n_particles(&self) -> usize {
        self.distribution.iter().map(|&(s, c)| s * c).sum()
    }
}

/// Whether a bond of break state `state` is intact at step `up_to` (it joins its
/// particles): not pre-broken and not broken by then.
#[inline]
pub fn intact_at(state: u32, up_to: u32) -> bool {
    state != PREBROKEN && !broke_by(state, up_to)
}

/// Union-find over particle indices: union by size, path halving. Iterative, `u32`
/// links, so 4e6 particles take 32 MB and a pass over 12e6 bonds well under a second.
struct Forest {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl Forest {
    fn new(n: usize) -> Self {
        Forest {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    fn root(&mut self, mut p: u32) -> u32 {
        while self.parent[p as usize] != p {
            let up = self.parent[self.parent[p as usize] as usize];
            self.parent[p as usize] = up;
            p = up;
        }
        p
    }

    fn join(&mut self, p: u32, q: u32) {
        let (mut a, mut b) = (self.root(p), self.root(q));
        if a == b {
            return;
        }
        if self.size[a as usize] < self.size[b as usize] {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b as usize] = a;
        self.size[a as usize] += self.size[b as usize];
    }
}

/// Fragments of `lattice` at step `up_to` of a run whose bonds have break states
/// `break_steps` (see [`crate::model::breaks`]); `u32::MAX - 1` (or any step at or after
/// the last) gives the final fragments. Only present particles count
/// ([`Lattice::is_present`]); only the bonds of `lattice.bonds` join.
pub fn fragments(lattice: &Lattice, break_steps: &[u32], up_to: u32) -> Fragments {
    fragments_of(
        lattice.n_particles(),
        lattice.bonds.iter().map(|b| [b.p, b.q]),
        break_steps,
        up_to,
        |p| lattice.is_present(p),
    )
}

/// The final fragments of FCC block `l` (present particles only) after a run whose
/// bonds end in `break_steps`.
pub fn fcc_fragments(l: &crate::lattice::fcc::FccLattice, break_steps: &[u32]) -> Fragments {
    fragments_of(
        l.n_particles(),
        l.bonds.iter().copied(),
        break_steps,
        u32::MAX - 1,
        |p| l.is_present(p),
    )
}

/// [`fragments`] of any lattice: `n` particles (those `present` count), `bonds` as
/// `[p, q]` with their break states `break_steps`.
pub fn fragments_of(
    n: usize,
    bonds: impl ExactSizeIterator<Item = [u32; 2]>,
    break_steps: &[u32],
    up_to: u32,
    present: impl Fn(usize) -> bool,
) -> Fragments {
    assert_eq!(break_steps.len(), bonds.len(), "one break state per bond");
    let mut forest = Forest::new(n);
    for ([p, q], &state) in bonds.zip(break_steps) {
        if intact_at(state, up_to) {
            forest.join(p, q);
        }
    }
    // A root's size is its fragment's; count the sizes of the roots of present particles.
    let mut by_size = std::collections::BTreeMap::<usize, usize>::new();
    for p in 0..n {
        if present(p) && forest.parent[p] == p as u32 {
            *by_size.entry(forest.size[p] as usize).or_default() += 1;
        }
    }
    let distribution: Vec<(usize, usize)> = by_size.into_iter().collect();
    Fragments {
        n_fragments: distribution.iter().map(|&(_, c)| c).sum(),
        largest: distribution.last().map_or(0, |&(s, _)| s),
        distribution,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::breaks::INTACT;

    fn lattice(nx: usize, ny: usize) -> Lattice {
        Lattice::new(nx, ny, 1e-5).unwrap()
    }

    #[test]
    fn an_intact_sample_is_one_fragment() {
        let l = lattice(12, 9);
        let f = fragments(&l, &vec![INTACT; l.n_bonds()], u32::MAX - 1);
        assert_eq!(f.n_fragments, 1);
        assert_eq!(f.largest, l.n_particles());
        assert_eq!(f.distribution, vec![(l.n_particles(), 1)]);
    }

    #[test]
    fn every_bond_broken_leaves_single_particles() {
        let l = lattice(7, 6);
        for state in [PREBROKEN, 5] {
            let f = fragments(&l, &vec![state; l.n_bonds()], u32::MAX - 1);
            assert_eq!(f.n_fragments, l.n_particles());
            assert_eq!(f.distribution, vec![(1, l.n_particles())]);
            assert_eq!(f.largest, 1);
        }
    }

    #[test]
    fn a_cut_between_two_rows_makes_two_fragments_from_its_step_on() {
        let (nx, ny, k) = (10usize, 8usize, 2usize);
        let l = lattice(nx, ny);
        let row = |p: u32| p as usize / nx;
        let mut states = vec![INTACT; l.n_bonds()];
        for (b, bond) in l.bonds.iter().enumerate() {
            let (a, c) = (row(bond.p).min(row(bond.q)), row(bond.p).max(row(bond.q)));
            if a == k && c == k + 1 {
                states[b] = 40;
            }
        }
        let f = fragments(&l, &states, u32::MAX - 1);
        let (top, bottom) = ((k + 1) * nx, (ny - k - 1) * nx);
        assert_eq!(f.n_fragments, 2);
        assert_eq!(
            f.distribution,
            vec![(top.min(bottom), 1), (top.max(bottom), 1)]
        );
        assert_eq!(f.largest, bottom);
        // Before the bonds broke, one fragment; a pre-broken cut is cut from the start.
        assert_eq!(fragments(&l, &states, 39).n_fragments, 1);
        assert_eq!(fragments(&l, &states, 40).n_fragments, 2);
        for s in states.iter_mut().filter(|s| **s == 40) {
            *s = PREBROKEN;
        }
        assert_eq!(fragments(&l, &states, 0).n_fragments, 2);
    }

    #[test]
    fn absent_particles_belong_to_no_fragment() {
        let mut l = lattice(6, 5);
        // Remove row 2 whole, and its bonds, as geometry does: two fragments remain.
        let nx = l.nx;
        let present: Vec<bool> = (0..l.n_particles()).map(|p| p / nx != 2).collect();
        l.bonds
            .retain(|b| present[b.p as usize] && present[b.q as usize]);
        l.present = Some(present);
        let f = fragments(&l, &vec![INTACT; l.bonds.len()], u32::MAX - 1);
        assert_eq!(f.distribution, vec![(2 * nx, 2)]);
        assert_eq!(f.n_particles(), l.n_present());
    }

    #[test]
    fn a_particle_cut_out_is_a_fragment_of_one() {
        let l = lattice(8, 8);
        let p = (4 * l.nx + 3) as u32;
        let states: Vec<u32> = l
            .bonds
            .iter()
            .map(|b| if b.p == p || b.q == p { 7 } else { INTACT })
            .collect();
        let f = fragments(&l, &states, u32::MAX - 1);
        assert_eq!(f.distribution, vec![(1, 1), (l.n_particles() - 1, 1)]);
    }

    #[test]
    fn four_million_particles_take_well_under_a_second() {
        let l = lattice(2000, 2000);
        // Two bonds in three broken, near the bond-percolation threshold of the triangular
        // lattice (0.347 intact): long unions and many fragments.
        let states: Vec<u32> = (0..l.n_bonds())
            .map(|b| if b % 3 == 0 { INTACT } else { 9 })
            .collect();
        let t = std::time::Instant::now();
        let f = fragments(&l, &states, u32::MAX - 1);
        let secs = t.elapsed().as_secs_f64();
        eprintln!(
            "fragments of 4e6 particles: {secs:.3} s, {} fragments",
            f.n_fragments
        );
        assert_eq!(f.n_particles(), l.n_particles());
        assert!(f.n_fragments > 1000, "{}", f.n_fragments);
        assert!(secs < 2.0, "{secs} s");
    }
}
