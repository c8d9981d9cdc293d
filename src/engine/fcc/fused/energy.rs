//! The fused step's observation: each bond's potential energy computed slot by slot over
//! the rows of the padded block (vectorised, on the engine's threads, as the pass computes
//! forces), then summed in the lattice's bond order as the reference step sums it, so the
//! numbers are its own.

use rayon::prelude::*;

use super::layout::{Consts, Shape, PAD};
use super::FccFused;
use crate::engine::cpu::simd_dispatch;
use crate::engine::fcc::observation::{energy_sums, held_energy, speed_squared};
use crate::lattice::fcc::FORWARD_SLOTS;
use crate::model::bond_law::{bond_energy, strain_measure3};
use crate::real::Real;

impl<T: Real> FccFused<'_, T> {
    /// `sum |v|^2` and the potential energy of every acting bond, J, in the order of
    /// [`super::super::observation`] (each particle's held bonds at its forward slots'
    /// limits), on the engine's threads.
    pub(crate) fn energy_sums(&self) -> [f64; 2] {
        let e = match self.energy_scale() {
            Some(a) => self.energies_by_row(a),
            // Classes of one stiffness but of A apart by rounding.
            None => self.energies_by_bond(),
        };
        let (w, v, limit) = (self.c.shape.w, &self.v, &self.limit);
        let n = self.sample.lattice.n_particles();
        self.pool.install(|| {
            energy_sums(n, |p| {
                let a = self.located[p] as usize;
                let at = limits_of(a, w);
                // A slot holds a bond where its limit is not ABSENT (negative).
                let held = (0..6).map(|f| (limit[at + f * w] >= T::ZERO).then(|| e[at + f * w]));
                [
                    speed_squared([v[a], v[a + w], v[a + 2 * w]]),
                    held_energy(held),
                ]
            })
        })
    }

    /// Each bond's energy at its limit's place, every bond with `A` `a`, row by row.
    fn energies_by_row(&self, a: T) -> Vec<T> {
        let (c, w) = (&self.c, self.c.shape.w);
        let mut e = vec![T::ZERO; self.limit.len()];
        let (u, limit, width) = (&self.u, &self.limit, self.width);
        self.pool.install(|| {
            e.par_chunks_mut(6 * w).enumerate().for_each(|(r, e)| {
                if let Some((j, k)) = c.shape.real_row(r) {
                    row_energies_dispatch(width, c, (r, Shape::kind(j, k)), u, limit, a, e);
                }
            })
        });
        e
    }

    /// [`FccFused::energies_by_row`] bond by bond, each with its class's `A`.
    fn energies_by_bond(&self) -> Vec<T> {
        let (s, c, w) = (self.sample, &self.c, self.c.shape.w);
        let mut e = vec![T::ZERO; self.limit.len()];
        for b in 0..s.lattice.n_bonds() {
            let (a, f) = (
                self.located[self.holder(b)] as usize,
                self.bond_slot[b] as usize,
            );
            let s_f = FORWARD_SLOTS[f];
            let q = (a as isize + c.offsets[self.kind_of(a)].u[s_f]) as usize;
            let d: [T; 3] = std::array::from_fn(|k| self.u[q + k * w] - self.u[a + k * w]);
            let eps = strain_measure3(c.vectors[s_f], d, c.eps0, c.inv_r0sq);
            let at = limits_of(a, w) + f * w;
            let phi = bond_energy(eps, self.class_a[s.bond_class[b] as usize]);
            e[at] = acting(eps, self.limit[at], phi);
        }
        e
    }

    /// The end of bond `b` that holds it (its first, but across the seam of wrapping rows
    /// where its forward slot can be the second's).
    fn holder(&self, b: usize) -> usize {
        let [p, q] = self.sample.lattice.bonds[b];
        if self.held_by_second.get(b) == Some(&true) {
            q as usize
        } else {
            p as usize
        }
    }

    /// The kind of row (`j mod 2`, `k mod 3`) of the particle at padded place `a`.
    fn kind_of(&self, a: usize) -> usize {
        let (j, k) = self
            .c
            .shape
            .real_row(a / (3 * self.c.shape.w))
            .expect("a real row");
        Shape::kind(j, k)
    }
}

/// The place of the first forward slot's limit of the particle whose x component is at
/// `a = 3 row w + i + PAD`: `6 row w + i + PAD`.
fn limits_of(a: usize, w: usize) -> usize {
    2 * a - a % w
}

/// A bond's energy `phi` where it acts at strain `eps` with limit `limit` (a broken bond
/// only in compression).
#[inline(always)]
fn acting<T: Real>(eps: T, limit: T, phi: T) -> T {
    if limit == T::ZERO && eps > T::ZERO {
        T::ZERO
    } else {
        phi
    }
}

simd_dispatch! {
    /// [`row_energies`] on the widest vector instructions `width` names.
    fn row_energies_dispatch<T: Real>(
        c: &Consts<T>,
        row: (usize, usize),
        u: &[T],
        limit: &[T],
        a: T,
        e: &mut [T],
    ) = row_energies;
}

/// The energy of each forward slot's bond of padded row `r` (of kind `kind`), with `A`
/// `a`, into `e` (the row's `6 w` places, as its limits). Where the block ends (no bond)
/// the number is never read.
#[inline(always)]
fn row_energies<T: Real>(
    c: &Consts<T>,
    (r, kind): (usize, usize),
    u: &[T],
    limit: &[T],
    a: T,
    e: &mut [T],
) {
    let (w, n) = (c.shape.w, c.shape.nx);
    let base = r * 3 * w + PAD;
    let comp = |at: usize| -> [&[T]; 3] { std::array::from_fn(|k| &u[at + k * w..][..n]) };
    let [px, py, pz] = comp(base);
    for (f, &s) in FORWARD_SLOTS.iter().enumerate() {
        let [qx, qy, qz] = comp((base as isize + c.offsets[kind].u[s]) as usize);
        let lim = &limit[r * 6 * w + PAD + f * w..][..n];
        let out = &mut e[PAD + f * w..][..n];
        for i in 0..n {
            let d = [qx[i] - px[i], qy[i] - py[i], qz[i] - pz[i]];
            let eps = strain_measure3(c.vectors[s], d, c.eps0, c.inv_r0sq);
            out[i] = acting(eps, lim[i], bond_energy(eps, a));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RunConfig;
    use crate::sample_fcc::FccSample;

    /// The row-by-row energies are the bond-by-bond ones at every bond's place, to the
    /// bit, after a pulse has broken bonds, with rows that wrap and rows that do not.
    #[test]
    fn energies_by_row_are_those_by_bond() {
        for periodic in [false, true] {
            let mut o: Vec<String> = [
                "lattice.kind=fcc",
                "lattice.nx=12",
                "lattice.ny=10",
                "lattice.nz=9",
                "impact.radius=3",
                "impact.f_max=2",
                "microstructure.microcracks.fraction=0.05",
            ]
            .map(String::from)
            .to_vec();
            if periodic {
                o.push(r#"boundaries={"left":"periodic","right":"periodic"}"#.into());
            }
            let c = RunConfig::from_json_with_overrides(None, &o).unwrap();
            let s = FccSample::build(&c).unwrap();
            assert_eq!(s.lattice.periodic_x, periodic);
            let mut e = FccFused::<f32>::with_threads(&s, 1).unwrap();
            e.advance(120);
            assert!(e.broken.total > 0, "bonds broke");
            let (by_row, by_bond) = (e.energies_by_row(e.class_a[0]), e.energies_by_bond());
            let w = e.c.shape.w;
            let mut nonzero = 0;
            for b in 0..s.lattice.n_bonds() {
                let at =
                    limits_of(e.located[e.holder(b)] as usize, w) + e.bond_slot[b] as usize * w;
                assert_eq!(by_row[at].to_bits(), by_bond[at].to_bits(), "bond {b}");
                nonzero += (by_bond[at] != 0.0) as usize;
            }
            assert!(nonzero > s.lattice.n_bonds() / 2, "strained bonds");
        }
    }
}
