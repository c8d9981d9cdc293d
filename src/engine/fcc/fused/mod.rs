//! The FCC step of [`super::reference`], bit for bit, in one pass per step: each row of
//! particles gets its forces from all 12 slots (every bond's force computed at both ends,
//! from the same numbers, since a bond seen from its other end is the exact negative),
//! its load, its closing half kick and the next step's half kick and drift, while the row
//! is in cache. The pass reads the positions of the step and writes the next ones to a
//! second buffer, so rows are independent: any thread count gives the same run.
//!
//! Layout: the block padded with ghost sites (two on each side along i, one along j and
//! k; ghosts stay at rest and have no bonds), stored row by row (a row: fixed `j`, `k`),
//! each row as its x, y and z components, `w = nx + 4` each. A slot's partner is then a fixed offset from the
//! particle for every particle of a row (it depends on `j mod 2` and `k mod 3` only), so
//! the inner loops run over contiguous memory and vectorise (AVX-512, AVX2 or the
//! baseline, picked at run time; the same numbers on each since no instruction is fused).
//!
//! Each bond is one number, its limit: the break strain of its class while intact, 0 once
//! broken (it then acts in compression only), [`layout::ABSENT`] (-1) where the block ends; a bond
//! acts where its strain is not above its limit. New breaks are found in the pass by the
//! bond's first end and written after it, so every row of the pass reads the same limits.

use std::sync::Arc;

use rayon::prelude::*;

use self::driven::{Damping, Located, LocatedMut};
use self::layout::{mirror_seam, row_offsets, Consts, Shape, ABSENT};
use self::row::{step_row_dispatch, Row};
use super::drive::{sum_squares, Drive};
use super::observation::Observed;
use super::sphere::Strike;
use super::{count, engine_pool};
use crate::engine::cpu::{simd_width, SimdWidth};
use crate::engine::{EngineInfo, Observation, INTACT};
use crate::error::{Error, Result};
use crate::lattice::fcc::in_plane_orientation;
use crate::lattice::fcc::{slot_vector, FORWARD_SLOTS};
use crate::lattice::NO_BOND;
use crate::model::breaks::initial_states;
use crate::model::BrokenCounts;
use crate::real::Real;
use crate::sample_fcc::FccSample;

mod device;
mod driven;
mod energy;
pub(crate) use device::{DeviceDrive, DeviceState, GRIP_CLASSES};
pub(crate) mod layout;
mod row;

/// Which array [`FccFused::mirror`] mirrors.
enum Mirrored {
    U,
    Limits,
}

/// A running FCC simulation on the fused step.
pub struct FccFused<'s, T: Real> {
    sample: &'s FccSample,
    c: Consts<T>,
    /// Displacements at the current step, and the next step's (written by the pass).
    u: Vec<T>,
    u_next: Vec<T>,
    v: Vec<T>,
    f: Vec<T>,
    /// Each bond's limit, at its first end's forward slot.
    limit: Vec<T>,
    /// Bond held at each limit (`NO_BOND` where none).
    bond_at: Vec<u32>,
    /// Each bond's forward slot number (into [`FORWARD_SLOTS`]) at the end that holds it.
    bond_slot: Vec<u8>,
    /// Whether bond `b` is held by its second end (across the seam of wrapping rows,
    /// where its forward slot can be `q`'s); empty when the rows do not wrap.
    held_by_second: Vec<bool>,
    /// `A` of each class, rounded to `T`.
    class_a: Vec<T>,
    /// Orientation of each forward slot (as the reference step counts them).
    orientation: [u8; 6],
    /// The loaded particles as `(padded row, i)`, ascending, and the index of their
    /// velocity along the load axis.
    loaded: Vec<(usize, usize)>,
    loaded_v: Vec<usize>,
    /// Break state of every bond, in the lattice's bond order.
    state: Vec<u32>,
    broken: BrokenCounts,
    step: u32,
    external_work: f64,
    width: SimdWidth,
    pool: Arc<rayon::ThreadPool>,
    /// The grips of a tension test, the damping and the stages, if any (the reference
    /// step's own).
    drive: Option<Drive<T>>,
    /// The current stage's damping in the padded layout.
    damping: Option<Damping<T>>,
    /// The projectile, if any; each particle's index in the padded layout (of its x
    /// component; y and z follow at `w` and `2 w`).
    strike: Option<Strike>,
    located: Vec<u32>,
}

/// The in-plane orientation of each forward slot's bonds (0, +60, -60; 3 between layers),
/// as the reference step counts them.
pub(crate) fn forward_orientations() -> [u8; 6] {
    FORWARD_SLOTS.map(|s| in_plane_orientation(slot_vector(s, 1.0), 1.0))
}

/// A contact force of the sphere: `(padded row, i, force)`.
type Contact<T> = (usize, usize, [T; 3]);

impl<'s, T: Real> FccFused<'s, T> {
    /// Whether the fused step runs `sample`: every bond class with the matrix's stiffness,
    /// range and misfit (one set of constants) and a positive break strain (so a limit of
    /// 0 can only mean broken).
    pub fn applies(sample: &FccSample) -> bool {
        Self::applies_to(&sample.classes, sample.lattice.spacing, sample.breaking)
    }

    /// Whether the GPU's FCC kernels run `sample`: where [`FccFused::applies`] (tension,
    /// damping, stages and spheres they run).
    pub fn kernels_apply(sample: &FccSample) -> bool {
        Self::applies(sample)
    }

    /// [`FccFused::applies`] to a sample of bond classes `classes` at `spacing`.
    pub fn applies_to(classes: &[crate::model::BondClass], spacing: f64, breaking: bool) -> bool {
        let cs: Vec<_> = classes
            .iter()
            .map(|c| c.constants::<T>(spacing, breaking))
            .collect();
        cs.iter().all(|c| {
            c.k12 == cs[0].k12
                && c.eps0 == cs[0].eps0
                && c.inv_r0sq == cs[0].inv_r0sq
                && c.eps_c > T::ZERO
        })
    }

    /// An engine at rest in the undeformed lattice of `sample`, stepping on `threads`
    /// threads; an error where [`FccFused::applies`] does not hold.
    pub fn with_threads(sample: &'s FccSample, threads: usize) -> Result<Self> {
        if !Self::applies(sample) {
            return Err(Error::Other(
                "the fused FCC step (and the GPU's FCC kernels) run one stiffness for every bond class: use the CPU reference step".into(),
            ));
        }
        let l = &sample.lattice;
        let shape = Shape::of(l);
        let c0 = sample.classes[0].constants::<T>(l.spacing, sample.breaking);
        let c = Consts {
            shape,
            offsets: row_offsets(l, shape),
            vectors: std::array::from_fn(|s| slot_vector(s, l.spacing).map(T::from_f64)),
            k12: c0.k12,
            eps0: c0.eps0,
            inv_r0sq: c0.inv_r0sq,
            h: T::from_f64(0.5 * sample.dt / sample.material.mass),
            dt: T::from_f64(sample.dt),
        };
        let state = initial_states(&sample.prebroken);
        let n_limits = shape.len3() * 2;
        let mut limit = vec![T::from_f64(ABSENT as f64); n_limits];
        let mut bond_at = vec![NO_BOND; n_limits];
        let mut bond_slot = vec![0u8; l.n_bonds()];
        let mut held_by_second = vec![false; if l.periodic_x { l.n_bonds() } else { 0 }];
        for (p, held) in l.forward_bonds().iter().enumerate() {
            for (f, &b) in held.iter().enumerate() {
                if b == NO_BOND {
                    continue;
                }
                let at = shape.limit_at(p, f);
                let class = &sample.classes[sample.bond_class[b as usize] as usize];
                let eps_c = class.constants::<T>(l.spacing, sample.breaking).eps_c;
                limit[at] = if state[b as usize] == INTACT {
                    eps_c
                } else {
                    T::ZERO
                };
                bond_at[at] = b;
                bond_slot[b as usize] = f as u8;
                if l.periodic_x {
                    held_by_second[b as usize] = l.bonds[b as usize][0] as usize != p;
                }
            }
        }
        let loaded: Vec<(usize, usize)> = sample
            .loaded
            .iter()
            .map(|&p| {
                let p = p as usize;
                (shape.row((p / l.nx) % l.ny, p / (l.nx * l.ny)), p % l.nx)
            })
            .collect();
        if l.periodic_x {
            mirror_seam(&shape, &mut limit, 6);
        }
        let len = shape.len3();
        let drive = Drive::of(sample);
        let mut v = vec![T::ZERO; len];
        let located: Vec<u32> = (0..l.n_particles())
            .map(|p| shape.at(p, 0) as u32)
            .collect();
        let (w, at) = (shape.w, &located);
        if let Some(d) = &drive {
            d.start(&mut LocatedMut { w, at, x: &mut v });
        }
        // The affine start of a tension test and the sphere's kinetic energy are work done
        // on the block (as on the reference step).
        let k0 = 0.5 * sample.material.mass * sum_squares(&Located { w, at, x: &v });
        let strike = Strike::of(sample);
        Ok(FccFused {
            sample,
            c,
            u: vec![T::ZERO; len],
            u_next: vec![T::ZERO; len],
            v,
            f: vec![T::ZERO; len],
            limit,
            bond_at,
            bond_slot,
            held_by_second,
            class_a: sample
                .classes
                .iter()
                .map(|k| k.constants::<T>(l.spacing, sample.breaking).a)
                .collect(),
            orientation: forward_orientations(),
            loaded_v: sample
                .loaded
                .iter()
                .map(|&p| shape.at(p as usize, sample.load_axis()))
                .collect(),
            loaded,
            state,
            broken: BrokenCounts::default(),
            step: 0,
            external_work: k0 + strike.as_ref().map_or(0.0, Strike::initial_work),
            width: simd_width(),
            pool: Arc::new(engine_pool(threads)?),
            drive,
            damping: None,
            located,
            strike,
        })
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
        pool.install(|| {
            let end = self.step + n;
            while self.step < end {
                let stop = self.begin_stage_if_due().min(end);
                self.advance_in_stage(stop - self.step);
            }
        });
    }

    /// `n > 0` steps of one stage: the opening half kick and drift, then one pass a step
    /// that also makes the next step's (all but the last).
    fn advance_in_stage(&mut self, n: u32) {
        let dt = self.sample.dt;
        self.first_half_kick_and_drift();
        self.hold(self.step + 1, false);
        self.mirror(Mirrored::U);
        for i in 0..n {
            let last = i + 1 == n;
            let s = self.sample;
            let next = self.step + 1;
            let (f_now, f_next) = (s.force_at(self.step), s.force_at(next));
            let sum_v: f64 = self.loaded_v.iter().map(|&a| self.v[a].to_f64()).sum();
            let contacts = self.touch(next);
            let broke = self.pass(f_next, !last, &contacts);
            self.record_breaks(&broke, next);
            if !broke.is_empty() {
                self.mirror(Mirrored::Limits);
            }
            if let Some(st) = &mut self.strike {
                st.kick(dt);
            }
            if let Some(d) = &mut self.drive {
                let f = Located {
                    w: self.c.shape.w,
                    at: &self.located,
                    x: &self.f,
                };
                self.external_work += d.pull(&f, dt);
            }
            // Trapezoidal in the force over the drift: exact for the linear pulse.
            self.external_work += 0.5 * (f_now + f_next) * dt * sum_v;
            self.step = next;
            if last {
                if let Some(d) = &self.drive {
                    let (w, at) = (self.c.shape.w, &self.located);
                    d.hold_velocity(&mut LocatedMut {
                        w,
                        at,
                        x: &mut self.v,
                    });
                }
            } else {
                self.hold(next + 1, true);
                std::mem::swap(&mut self.u, &mut self.u_next);
                self.mirror(Mirrored::U);
            }
        }
    }

    /// Where the rows wrap, mirrors the seam of `which` into its ghost columns
    /// ([`mirror_seam`]): after every drift and every change of limits.
    fn mirror(&mut self, which: Mirrored) {
        if !self.sample.lattice.periodic_x {
            return;
        }
        let sh = self.c.shape;
        match which {
            Mirrored::U => mirror_seam(&sh, &mut self.u, 3),
            Mirrored::Limits => mirror_seam(&sh, &mut self.limit, 6),
        }
    }

    /// The opening half kick and drift of the first step of an `advance` (the pass does
    /// the later ones): every entry, ghosts included (they stay 0).
    fn first_half_kick_and_drift(&mut self) {
        let (h, dt) = (self.c.h, self.c.dt);
        let chunk = 3 * self.c.shape.w;
        self.v
            .par_chunks_mut(chunk)
            .zip(self.u.par_chunks_mut(chunk))
            .zip(self.f.par_chunks(chunk))
            .for_each(|((v, u), f)| {
                for ((v, u), f) in v.iter_mut().zip(u.iter_mut()).zip(f) {
                    *v += h * *f;
                    *u += dt * *v;
                }
            });
    }

    /// One step's pass over every real row; the limits of the bonds that broke.
    fn pass(&mut self, load: f64, drift: bool, contacts: &[Contact<T>]) -> Vec<Vec<u32>> {
        let c = &self.c;
        let (u, limit, loaded, width) = (&self.u, &self.limit, &self.loaded, self.width);
        let damping = self.damping.as_ref();
        let held = self.sample.held;
        let axis = self.sample.load_axis();
        let load = (load != 0.0).then(|| T::from_f64(load));
        let chunk = 3 * c.shape.w;
        self.f
            .par_chunks_mut(chunk)
            .zip(self.v.par_chunks_mut(chunk))
            .zip(self.u_next.par_chunks_mut(chunk))
            .enumerate()
            .with_min_len(8)
            .filter_map(|(r, ((f, v), u_next))| {
                let (j, k) = c.shape.real_row(r)?;
                let lo = loaded.partition_point(|&(lr, _)| lr < r);
                let hi = loaded.partition_point(|&(lr, _)| lr <= r);
                let (c_lo, c_hi) = (
                    contacts.partition_point(|x| x.0 < r),
                    contacts.partition_point(|x| x.0 <= r),
                );
                let mut row = Row {
                    r,
                    kind: Shape::kind(j, k),
                    u,
                    limit,
                    f,
                    v,
                    u_next,
                    load: load.map(|f| (f, axis, &loaded[lo..hi])),
                    contact: &contacts[c_lo..c_hi],
                    damping: damping.map(|d| (d.c, &d.affine[r * chunk..][..chunk])),
                    drift,
                    held: [
                        (held.top && k == 0) || (held.bottom && k + 1 == c.shape.nz),
                        held.left,
                        held.right,
                    ],
                    broke: Vec::new(),
                };
                step_row_dispatch(width, c, &mut row);
                (!row.broke.is_empty()).then_some(row.broke)
            })
            .collect()
    }

    /// Marks the bonds at `broke` broken at step `next` and counts them.
    fn record_breaks(&mut self, broke: &[Vec<u32>], next: u32) {
        let s = self.sample;
        for &at in broke.iter().flatten() {
            let at = at as usize;
            let b = self.bond_at[at] as usize;
            self.limit[at] = T::ZERO;
            self.state[b] = next;
            let f = (at / self.c.shape.w) % 6;
            let kind = s.classes[s.bond_class[b] as usize].kind;
            count(&mut self.broken, kind, self.orientation[f]);
        }
    }

    /// Counts and energies at the current step; an error if the state went non-finite.
    pub fn observe(&self) -> Result<Observation> {
        self.observed(
            self.step,
            self.broken,
            self.energy_sums(),
            self.external_work,
        )
        .finish()
    }

    /// What it reports at `step` with counts `broken`, energy sums `sums`
    /// ([`observation`]) and external work `external_work` (its own, or those the GPU
    /// keeps for its mirror).
    ///
    /// [`observation`]: super::observation
    pub(crate) fn observed(
        &self,
        step: u32,
        broken: BrokenCounts,
        sums: [f64; 2],
        external_work: f64,
    ) -> Observed<'_> {
        Observed {
            step,
            broken,
            sums,
            mass: self.sample.material.mass,
            external_work,
            stress: self.drive.as_ref().map_or(0.0, |d| d.stress()),
            strike: self.strike.as_ref(),
        }
    }

    /// Break state of every bond, in the lattice's bond order.
    pub fn break_steps(&self) -> &[u32] {
        &self.state
    }

    /// Displacement of every particle, m.
    pub fn displacements(&self) -> Vec<[f64; 3]> {
        self.per_particle(&self.u)
    }

    /// Velocity of every particle, m/s.
    pub fn velocities(&self) -> Vec<[f64; 3]> {
        self.per_particle(&self.v)
    }

    fn per_particle(&self, x: &[T]) -> Vec<[f64; 3]> {
        let w = self.c.shape.w;
        self.located
            .iter()
            .map(|&a| std::array::from_fn(|c| x[a as usize + c * w].to_f64()))
            .collect()
    }

    /// Adds `dv` (m/s) to the velocity of each of `particles` (an initial condition; it is
    /// not counted as external work).
    pub fn kick(&mut self, particles: &[usize], dv: [f64; 3]) {
        for &p in particles {
            for (c, d) in dv.iter().enumerate() {
                self.v[self.c.shape.at(p, c)] += T::from_f64(*d);
            }
        }
    }
}
