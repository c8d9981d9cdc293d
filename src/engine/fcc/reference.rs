//! The FCC engine's reference step: MODEL.md section 4 in three components, written
//! plainly, in three passes over independent items, so any number of threads gives the
//! same run to the bit: over the bonds, the break check at the drifted positions and each
//! bond's force coefficient; then each particle's force, gathered over its 12 neighbour
//! slots in slot order ([`FccLattice::neighbour_slots`], the order a GPU kernel would use);
//! then the kicks. Seen from the other end a bond's vector is the exact negative, so the
//! two ends get exactly opposite forces. [`super::fused`] is the same step, bit for bit,
//! in one pass.
//!
//! [`FccLattice::neighbour_slots`]: crate::lattice::fcc::FccLattice::neighbour_slots

use std::sync::Arc;

use rayon::prelude::*;

use super::drive::{sum_squares, Drive};
use super::{count, engine_pool, CHUNK};
use crate::engine::{EngineInfo, Observation, INTACT};
use crate::error::Result;
use crate::lattice::fcc::in_plane_orientation;
use crate::lattice::fcc::{slot_vector, FccLattice, FCC_NEIGHBOURS, FORWARD_SLOTS};
use crate::lattice::NO_BOND;
use crate::model::bond_law::{bond_energy, force_coefficient, strain_measure3, BondConstants};
use crate::model::breaks::{acts, initial_states};
use crate::model::{BrokenCounts, ClassKind};
use crate::real::Real;
use crate::sample_fcc::FccSample;

use super::observation::{energy_sums, held_energy, speed_squared, Observed};
use super::sphere::{restage, Strike};

/// A running FCC simulation on the reference step.
pub struct FccReference<'s, T: Real> {
    sample: &'s FccSample,
    u: Vec<[T; 3]>,
    v: Vec<[T; 3]>,
    f: Vec<[T; 3]>,
    /// `X_q - X_p` of every bond, rounded to `T`.
    reference: Vec<[T; 3]>,
    /// `(bond, q)` of each particle's slots; the bond's top bit set where the particle
    /// is the bond's second end (its vector is the reverse of the reference one).
    slots: Vec<[[u32; 2]; FCC_NEIGHBOURS]>,
    consts: Vec<BondConstants<T>>,
    kinds: Vec<ClassKind>,
    /// Break state of every bond (see [`crate::engine::INTACT`]).
    state: Vec<u32>,
    /// Each bond's force coefficient this step (0 when it does not act).
    coef: Vec<T>,
    /// In-plane orientation (0, +60, -60) of each bond, or 3 for a bond between layers.
    orientation: Vec<u8>,
    broken: BrokenCounts,
    step: u32,
    h: T,
    dt: T,
    external_work: f64,
    /// The threads that step it (each flushes subnormals).
    pool: Arc<rayon::ThreadPool>,
    /// The particles of the fixed faces.
    held: Vec<usize>,
    /// The grips of a tension test and the damping, if any.
    drive: Option<Drive<T>>,
    /// The projectile, if any.
    strike: Option<Strike>,
}

impl<'s, T: Real> FccReference<'s, T> {
    fn on_pool(sample: &'s FccSample, pool: rayon::ThreadPool) -> Self {
        let l = &sample.lattice;
        let n = l.n_particles();
        let slots = reversed_marked(l);
        let reference = forward_vectors(l, &slots);
        let orientation = reference
            .iter()
            .map(|r| in_plane_orientation(r.map(T::to_f64), l.spacing))
            .collect();
        let classes = &sample.classes;
        let drive = Drive::of(sample);
        let mut v = vec![[T::ZERO; 3]; n];
        if let Some(d) = &drive {
            d.start(v.as_mut_slice());
        }
        // The affine start of a tension test is work done on the block.
        let m = sample.material.mass;
        let k0 = 0.5 * m * sum_squares(v.as_slice());
        let strike = Strike::of(sample);
        FccReference {
            sample,
            u: vec![[T::ZERO; 3]; n],
            v,
            f: vec![[T::ZERO; 3]; n],
            reference,
            slots,
            consts: classes
                .iter()
                .map(|c| c.constants(l.spacing, sample.breaking))
                .collect(),
            kinds: classes.iter().map(|c| c.kind).collect(),
            state: initial_states(&sample.prebroken),
            coef: vec![T::ZERO; l.n_bonds()],
            orientation,
            broken: BrokenCounts::default(),
            step: 0,
            h: T::from_f64(0.5 * sample.dt / sample.material.mass),
            dt: T::from_f64(sample.dt),
            // The projectile's kinetic energy is work done on the block.
            external_work: k0 + strike.as_ref().map_or(0.0, Strike::initial_work),
            pool: Arc::new(pool),
            held: (0..n).filter(|&p| sample.is_held(p)).collect(),
            drive,
            strike,
        }
    }

    /// An engine at rest in the undeformed lattice of `sample`, stepping on `threads`
    /// threads (the same run for any number).
    pub fn with_threads(sample: &'s FccSample, threads: usize) -> Result<Self> {
        Ok(Self::on_pool(sample, engine_pool(threads)?))
    }

    /// Engine name, precision and threads.
    pub fn info(&self) -> EngineInfo {
        super::cpu_info::<T>(&self.pool)
    }

    /// Steps done so far.
    pub fn step(&self) -> u32 {
        self.step
    }

    /// Advances `n` steps (on the engine's threads, which flush subnormal numbers).
    pub fn advance(&mut self, n: u32) {
        let pool = Arc::clone(&self.pool);
        pool.install(|| (0..n).for_each(|_| self.step_once()));
    }

    /// Counts and energies at the current step; an error if the state went non-finite.
    pub fn observe(&self) -> Result<Observation> {
        Observed {
            step: self.step,
            broken: self.broken,
            sums: self.energy_sums(),
            mass: self.sample.material.mass,
            external_work: self.external_work,
            stress: self.drive.as_ref().map_or(0.0, |d| d.stress()),
            strike: self.strike.as_ref(),
        }
        .finish()
    }

    /// Break state of every bond.
    pub fn break_steps(&self) -> &[u32] {
        &self.state
    }

    /// Displacement of every particle, m.
    pub fn displacements(&self) -> Vec<[f64; 3]> {
        self.u.iter().map(|u| u.map(T::to_f64)).collect()
    }

    /// Velocity of every particle, m/s.
    pub fn velocities(&self) -> Vec<[f64; 3]> {
        self.v.iter().map(|v| v.map(T::to_f64)).collect()
    }

    /// Adds `dv` (m/s) to the velocity of each of `particles` (an initial condition; it is
    /// not counted as external work).
    pub fn kick(&mut self, particles: &[usize], dv: [f64; 3]) {
        let dv = dv.map(T::from_f64);
        for &p in particles {
            for (v, d) in self.v[p].iter_mut().zip(dv) {
                *v += d;
            }
        }
    }

    /// `sum |v|^2` and the potential energy of every acting bond, J, in the order of
    /// [`super::observation`] (each particle's bonds at its forward slots), on the
    /// engine's threads.
    fn energy_sums(&self) -> [f64; 2] {
        let l = &self.sample.lattice;
        self.pool.install(|| {
            let e: Vec<T> = (0..self.state.len())
                .into_par_iter()
                .map(|b| {
                    let c = &self.consts[self.sample.bond_class[b] as usize];
                    let [p, q] = l.bonds[b];
                    let eps = strain_measure3(
                        self.reference[b],
                        sub(self.u[q as usize], self.u[p as usize]),
                        c.eps0,
                        c.inv_r0sq,
                    );
                    if acts(self.state[b] != INTACT, eps) {
                        bond_energy(eps, c.a)
                    } else {
                        T::ZERO
                    }
                })
                .collect();
            energy_sums(self.v.len(), |p| {
                let held = FORWARD_SLOTS.iter().map(|&s| {
                    let b = self.slots[p][s][0];
                    (b != NO_BOND).then(|| e[(b & !REVERSED) as usize])
                });
                [speed_squared(self.v[p]), held_energy(held)]
            })
        })
    }

    /// One step of MODEL.md section 4.
    fn step_once(&mut self) {
        let s = self.sample;
        let (h, dt) = (self.h, self.dt);
        if let Some(d) = &mut self.drive {
            let next = self.step + 1;
            if let Some(k) = d.starts_stage(next) {
                // The stages' spheres first, as in 2D (a stage's sphere is off in the others).
                self.external_work += restage(&mut self.strike, s, k, self.u.as_slice());
            }
            let uf = (self.u.as_slice(), self.f.as_slice());
            self.external_work += d.begin_step(next, uf, self.v.as_mut_slice());
        }
        self.v
            .par_chunks_mut(CHUNK)
            .zip(self.u.par_chunks_mut(CHUNK))
            .zip(self.f.par_chunks(CHUNK))
            .for_each(|((v, u), f)| {
                for ((v, u), f) in v.iter_mut().zip(u.iter_mut()).zip(f) {
                    for k in 0..3 {
                        v[k] += h * f[k];
                        u[k] += dt * v[k];
                    }
                }
            });
        if let Some(d) = &self.drive {
            d.hold(
                self.step + 1,
                s.dt,
                self.u.as_mut_slice(),
                self.v.as_mut_slice(),
            );
        }
        if let Some(st) = &mut self.strike {
            st.drift(s.dt);
        }
        let f_now = s.force_at(self.step);
        let f_next = s.force_at(self.step + 1);
        let axis = s.load_axis();
        let sum_v: f64 = s
            .loaded
            .iter()
            .map(|&p| self.v[p as usize][axis].to_f64())
            .sum();
        let next = self.step + 1;
        self.bond_pass(next);
        self.gather_forces();
        if f_next != 0.0 {
            let load = T::from_f64(f_next);
            for &p in &s.loaded {
                self.f[p as usize][axis] += load;
            }
        }
        if let Some(st) = &mut self.strike {
            for (p, fc) in st.touch(self.u.as_slice(), next) {
                for (f, c) in self.f[p].iter_mut().zip(fc) {
                    *f += c;
                }
            }
            st.kick(s.dt);
        }
        // A particle of a fixed face feels no force: at rest from the start, it never
        // moves (as the fused step).
        for &p in &self.held {
            self.f[p] = [T::ZERO; 3];
        }
        if let Some(d) = &mut self.drive {
            self.external_work += d.pull(self.f.as_slice(), s.dt);
        }
        self.v
            .par_chunks_mut(CHUNK)
            .zip(self.f.par_chunks(CHUNK))
            .for_each(|(v, f)| {
                for (v, f) in v.iter_mut().zip(f) {
                    for k in 0..3 {
                        v[k] += h * f[k];
                    }
                }
            });
        if let Some(d) = &self.drive {
            d.damp(&mut self.v);
        }
        // Trapezoidal in the force over the drift: exact for the linear pulse.
        self.external_work += 0.5 * (f_now + f_next) * s.dt * sum_v;
        self.step = next;
    }

    /// Breaks every intact bond longer than its rc at the drifted positions, recording
    /// step `next`, counts them, and keeps every bond's force coefficient.
    fn bond_pass(&mut self, next: u32) {
        let s = self.sample;
        let (u, reference, consts) = (&self.u, &self.reference, &self.consts);
        let (kinds, orientation) = (&self.kinds, &self.orientation);
        let counts: Vec<BrokenCounts> = self
            .state
            .par_chunks_mut(CHUNK)
            .zip(self.coef.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(chunk, (state, coef))| {
                let mut n = BrokenCounts::default();
                for (i, (st, k)) in state.iter_mut().zip(coef.iter_mut()).enumerate() {
                    let b = chunk * CHUNK + i;
                    let class = s.bond_class[b] as usize;
                    let c = &consts[class];
                    let [p, q] = s.lattice.bonds[b];
                    let d = sub(u[q as usize], u[p as usize]);
                    let eps = strain_measure3(reference[b], d, c.eps0, c.inv_r0sq);
                    if *st == INTACT && eps > c.eps_c {
                        *st = next;
                        count(&mut n, kinds[class], orientation[b]);
                    }
                    *k = if acts(*st != INTACT, eps) {
                        force_coefficient(eps, c.k12)
                    } else {
                        T::ZERO
                    };
                }
                n
            })
            .collect();
        for c in &counts {
            self.broken.merge(c);
        }
    }

    /// Each particle's bond forces, over its slots in order.
    fn gather_forces(&mut self) {
        let (u, reference, coef) = (&self.u, &self.reference, &self.coef);
        let slots = &self.slots;
        self.f
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(chunk, f)| {
                for (i, fp) in f.iter_mut().enumerate() {
                    let p = chunk * CHUNK + i;
                    let mut acc = [T::ZERO; 3];
                    for &[e, q] in &slots[p] {
                        if e == NO_BOND {
                            continue;
                        }
                        let b = (e & !REVERSED) as usize;
                        // The bond's vector from p: its reference one or the reverse.
                        let r = if e & REVERSED == 0 {
                            reference[b]
                        } else {
                            reference[b].map(|x| -x)
                        };
                        let d = sub(u[q as usize], u[p]);
                        let k = coef[b];
                        for j in 0..3 {
                            acc[j] += k * (r[j] + d[j]);
                        }
                    }
                    *fp = acc;
                }
            });
    }
}

/// The top bit of a slot's bond: the particle is the bond's second end.
const REVERSED: u32 = 1 << 31;

/// [`FccLattice::neighbour_slots`] with [`REVERSED`] marked.
///
/// [`FccLattice::neighbour_slots`]: crate::lattice::fcc::FccLattice::neighbour_slots
fn reversed_marked(l: &FccLattice) -> Vec<[[u32; 2]; FCC_NEIGHBOURS]> {
    assert!(
        l.n_bonds() < REVERSED as usize,
        "bond indices fit in 31 bits"
    );
    let mut t = l.neighbour_slots();
    for (p, slots) in t.iter_mut().enumerate() {
        for e in slots.iter_mut().filter(|e| e[0] != NO_BOND) {
            if l.bonds[e[0] as usize][0] as usize != p {
                e[0] |= REVERSED;
            }
        }
    }
    t
}

#[inline(always)]
fn sub<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Each bond's `X_q - X_p` from its first end, [`slot_vector`] of its slot, rounded to `T`
/// (every bond along one slot gets the same numbers, as in the fused step).
fn forward_vectors<T: Real>(l: &FccLattice, slots: &[[[u32; 2]; FCC_NEIGHBOURS]]) -> Vec<[T; 3]> {
    let mut r = vec![[T::ZERO; 3]; l.n_bonds()];
    for (p, p_slots) in slots.iter().enumerate() {
        for &s in &FORWARD_SLOTS {
            let b = p_slots[s][0] & !REVERSED;
            if p_slots[s][0] != NO_BOND {
                // Across the seam of wrapping rows the slot may be forward from q: then
                // X_q - X_p is its exact negative.
                let v = slot_vector(s, l.spacing).map(T::from_f64);
                let first = l.bonds[b as usize][0] as usize == p;
                r[b as usize] = if first { v } else { v.map(|x| -x) };
            }
        }
    }
    r
}
