//! The CPU step, row by row, over a block of rows.
//!
//! Row `j`'s bond runs (within the row, and up to row `j + 1`) need rows `j` and `j + 1`
//! drifted, and they complete row `j`'s forces: row `j` gets forces only from its own runs
//! and row `j - 1`'s. So a step is one pass over the rows: half kick and drift row
//! `j + 1`, the bonds of row `j`, then row `j`'s second half kick, while the rows are in
//! cache. Every value gets the same operations in the same order as in stage-by-stage
//! passes over whole arrays (the lattice's runs are in row order), so results are bitwise
//! those of the passes. Between two steps of one `advance` that nothing observes, row `j`'s
//! second half kick is followed at once by the next step's first half kick and drift
//! ([`Shared::drift_next`]), so that step starts with every row drifted. Such a step's
//! forces are used up within it, so it adds them up in a ring of two rows ([`Forces`])
//! instead of the force arrays, which a large sample would read and write in memory.
//!
//! A run on several threads splits the rows into blocks. Where block `b` starts, at row
//! `e`, two things come from the block above: row `e - 1`'s bonds to row `e` add to row
//! `e`'s forces first, and those bonds need row `e` drifted. A first, read-only phase
//! computes both for every boundary ([`Halo`], by the same operations); then every block
//! steps its rows on its own thread, starting row `e`'s forces from the halo and skipping
//! the writes into the next block's first row. Each value is still computed in the
//! serial order, so any number of threads gives the one-thread results bit for bit.

use std::ops::Range;

pub(super) use super::breaks::record_run_breaks;
pub(super) use super::forces::{Forces, KickWith};
use super::grips::{Damping, GripStep};
use super::loads::contact_in_row;
pub(super) use super::loads::Load;
pub(super) use super::row_kicks::after_kick;
use super::row_kicks::{drift_ahead, kick_drift_row, kick_row};
use super::runs::add_to;
pub(super) use super::runs::{bond_run, kick, kick_drift, ordered_sum, squares_sum, sub_from};
use super::simd::Width;
use crate::lattice::{Lattice, Orientation};
use crate::model::held::Held;
use crate::model::{BrokenCounts, ClassKind};
use crate::real::Real;

/// What the streaming loops read of each bond: its constants, and its `limit` (kept with
/// the particle state, as it changes).
///
/// `limit` is the bond's break state and break strain in one number: a bond acts while
/// `eps <= limit`; an intact bond's limit is its break strain `eps_c` (> 0), a broken
/// bond's is 0 (it still pushes in compression). So the break check and
/// [`crate::model::breaks::acts`] are one compare, and an intact bond whose `eps`
/// exceeds its limit breaks now. The bond constants are scalars when every bond is of one
/// class (most samples), per bond otherwise.
pub(super) struct BondArrays<T> {
    pub consts: Consts<T>,
}

/// `k12`, `1/r0^2`, `eps0` and `A` of the bonds.
pub(super) enum Consts<T> {
    /// One class: the same for every bond.
    Uniform([T; 4]),
    /// Per bond.
    PerBond {
        k12: Vec<T>,
        inv_r0sq: Vec<T>,
        eps0: Vec<T>,
        a: Vec<T>,
    },
}

/// The constants of a run of bonds, as the loops read them.
pub(super) trait RunConsts<T: Real> {
    /// `(k12, 1/r0^2, eps0, A)` of the run's bond `t`.
    fn at(&self, t: usize) -> [T; 4];
}

impl<T: Real> RunConsts<T> for [T; 4] {
    #[inline(always)]
    fn at(&self, _: usize) -> [T; 4] {
        *self
    }
}

impl<T: Real> RunConsts<T> for [&[T]; 4] {
    #[inline(always)]
    fn at(&self, t: usize) -> [T; 4] {
        [self[0][t], self[1][t], self[2][t], self[3][t]]
    }
}

/// What every block of a step reads.
pub(super) struct Shared<'a, T> {
    pub l: &'a Lattice,
    /// `l.runs[row_runs[j]]`: the runs of row `j`.
    pub row_runs: &'a [Range<usize>],
    /// Whether row `j`'s runs span it (`wide::full_rows`): the vector row kernel's rows.
    pub full_rows: &'a [bool],
    /// The registers rows step in with the vector row kernel where they can (the CPU has
    /// AVX-512 or AVX2); none on the baseline.
    pub wide: Option<Width>,
    pub bonds: &'a BondArrays<T>,
    pub bond_class: &'a [u8],
    pub class_kinds: &'a [ClassKind],
    /// `dt / 2m` and `dt`.
    pub h: T,
    pub dt: T,
    /// The step being made (`n + 1`): broken bonds record it.
    pub step: u32,
    /// External force per loaded particle at `t_{n+1}`, signed along the load's axis,
    /// and the loaded particles.
    pub f_ext: T,
    pub load: Load,
    /// The fixed edges.
    pub held: Held,
    /// The grips of a tension test.
    pub grip: Option<GripStep<'a, T>>,
    /// Viscous damping.
    pub damping: Option<&'a Damping<T>>,
    /// Contact forces of a projectile this step, `(particle, fx, fy)` by particle.
    pub contact: &'a [(usize, T, T)],
    /// Whether to add up each run's potential energy at the new positions as the forces
    /// are computed (the step before an observation): the same terms, summed the same
    /// way, as a separate energy pass over the bonds would give.
    pub energy: bool,
    /// Whether the previous step already made this step's first half kick and drift
    /// (its `drift_next`), so the rows start drifted with their forces cleared.
    pub drifted: bool,
    /// Whether each row ends with the next step's first half kick and drift, while its
    /// values are in cache ([`drift_ahead`]). The engine asks for it only where nothing
    /// reads the state between the two steps and the next step drifts the same way.
    pub drift_next: bool,
}

/// The particles and bonds of a block of rows, mutably; particle `p` is at `p - base`,
/// bond `b` at `b - first_bond`.
pub(super) struct Block<'a, T> {
    pub rows: Range<usize>,
    pub base: usize,
    pub first_bond: usize,
    pub ux: &'a mut [T],
    pub uy: &'a mut [T],
    pub vx: &'a mut [T],
    pub vy: &'a mut [T],
    pub f: Forces<'a, T>,
    pub limit: &'a mut [T],
    pub break_step: &'a mut [u32],
}

/// What a block's first row `e` gets from the row above it: row `e - 1`'s bond forces on
/// row `e` (`f`, as they would have been added to a cleared row), and row `e` drifted
/// (`u`, for row `e - 1`'s bonds).
pub(super) struct Halo<T> {
    pub fx: Vec<T>,
    pub fy: Vec<T>,
    pub ux: Vec<T>,
    pub uy: Vec<T>,
}

/// A block's results: bonds broken in it.
pub(super) struct BlockOut<T> {
    pub broken: BrokenCounts,
    /// The grip particles of the block's rows, in row order ([`GripStep::pull`]).
    pub pulls: Vec<[T; 3]>,
    /// With [`Shared::energy`]: the potential energy of each of the block's runs, in order.
    pub energies: Vec<f64>,
    /// With [`Shared::energy`]: `[|v|^2, |u|^2]` of each of the block's rows at the new
    /// step ([`row_squares`]), in order.
    pub squares: Vec<[f64; 2]>,
}

/// `[sum |v|^2, sum |u|^2]` of row `j` of arrays that start at particle `base`: what an
/// observation adds up row by row, in row order (the kinetic energy, and the check that
/// the state is finite). With vector registers, the same sums in them.
#[inline(always)]
pub(super) fn row_squares<T: Real>(
    wide: Option<Width>,
    nx: usize,
    j: usize,
    base: usize,
    [ux, uy, vx, vy]: [&[T]; 4],
) -> [f64; 2] {
    let r = (j * nx - base)..((j + 1) * nx - base);
    let (v, u) = ([&vx[r.clone()], &vy[r.clone()]], [&ux[r.clone()], &uy[r]]);
    #[cfg(target_arch = "x86_64")]
    if let Some(w) = wide {
        use super::wide::squares_sum_in as sum;
        // SAFETY: `wide` says the CPU has `w`'s instructions; engines compute in f32 or
        // f64.
        return unsafe { [sum(w, v[0], v[1]), sum(w, u[0], u[1])] };
    }
    let _ = wide;
    [squares_sum(v[0], v[1]), squares_sum(u[0], u[1])]
}

/// One step of `blk`'s rows. `own` is the halo of its first row (none for row 0), `next`
/// that of the next block's first row (none for the last block).
#[inline(always)]
pub(super) fn step_block<T: Real>(
    sh: &Shared<T>,
    blk: &mut Block<T>,
    own: Option<&Halo<T>>,
    next: Option<&Halo<T>>,
    scratch: &mut [Vec<T>; 3],
) -> BlockOut<T> {
    let mut out = BlockOut::new();
    start_block(sh, blk, own);
    for j in blk.rows.clone() {
        step_row(sh, blk, j, next, scratch, &mut out);
    }
    out
}

impl<T> BlockOut<T> {
    /// Nothing broken, pulled or added up yet.
    pub fn new() -> Self {
        BlockOut {
            broken: BrokenCounts::default(),
            pulls: Vec::new(),
            energies: Vec::new(),
            squares: Vec::new(),
        }
    }
}

/// What a step of `blk` does before its first row's bonds: that row's first half kick
/// and drift (unless [`Shared::drifted`]), and its forces from the block above (`own`).
#[inline(always)]
pub(super) fn start_block<T: Real>(sh: &Shared<T>, blk: &mut Block<T>, own: Option<&Halo<T>>) {
    let first = blk.rows.start;
    if !sh.drifted {
        kick_drift_row(sh, blk, first, KickWith::Start);
    }
    if let Some(h) = own {
        let [fx, fy] = blk.f.now(first, sh.l.nx);
        fx.copy_from_slice(&h.fx);
        fy.copy_from_slice(&h.fy);
    }
}

/// Row `j`'s part of a step of `blk` (after [`start_block`] and rows above `j`): row
/// `j + 1`'s first half kick and drift (unless [`Shared::drifted`]), row `j`'s bonds and
/// loads, then its second half kick, or with [`Shared::drift_next`] the next step's first
/// too. `next` is the halo of the next block's first row.
#[inline(always)]
pub(super) fn step_row<T: Real>(
    sh: &Shared<T>,
    blk: &mut Block<T>,
    j: usize,
    next: Option<&Halo<T>>,
    scratch: &mut [Vec<T>; 3],
    out: &mut BlockOut<T>,
) {
    let nx = sh.l.nx;
    let inside = j + 1 < blk.rows.end;
    if inside && !sh.drifted {
        kick_drift_row(sh, blk, j + 1, KickWith::Start);
    }
    let above = if inside { None } else { next };
    let (broken, energies) = (&mut out.broken, &mut out.energies);
    match sh.wide.filter(|_| wide_row(sh, blk, j)) {
        // SAFETY: `sh.wide` says the CPU has `w`'s instructions; engines compute in
        // f32 or f64.
        #[cfg(target_arch = "x86_64")]
        Some(w) => unsafe { super::wide::row_bonds(w, sh, blk, j, scratch, broken, energies) },
        _ => row_bonds(sh, blk, j, above, scratch, broken, energies),
    }
    let r = (j * nx - blk.base)..((j + 1) * nx - blk.base);
    let [fx, fy] = blk.f.now(j, nx);
    let f = if sh.load.axis == 0 {
        &mut *fx
    } else {
        &mut *fy
    };
    for p in sh.load.in_row(j, nx) {
        f[p - j * nx] += sh.f_ext;
    }
    for &(p, cx, cy) in contact_in_row(sh.contact, j, nx) {
        fx[p - j * nx] += cx;
        fy[p - j * nx] += cy;
    }
    if let Some(g) = sh.grip.as_ref().filter(|g| g.has_row(j)) {
        let f = if g.axis == 0 { &*fx } else { &*fy };
        g.pull(j, f, &mut out.pulls);
    }
    if sh.drift_next {
        return drift_ahead(sh, blk, j);
    }
    kick_row(sh.wide, &mut blk.vx[r.clone()], fx, sh.h);
    kick_row(sh.wide, &mut blk.vy[r.clone()], fy, sh.h);
    after_kick(sh, j, &mut blk.vx[r.clone()], &mut blk.vy[r]);
    if sh.energy {
        // Row j is final for this step: its velocities and (drifted before its
        // bonds) displacements.
        let a = [&*blk.ux, &*blk.uy, &*blk.vx, &*blk.vy];
        out.squares.push(row_squares(sh.wide, nx, j, blk.base, a));
    }
}

/// Whether [`step_block`] steps row `j` of `blk` with the vector row kernel: the CPU has
/// AVX-512 or AVX2 (`sh.wide` is none off x86_64), the row's runs span it, and row
/// `j + 1` is in the block (else the next block's halo gives its positions).
#[inline(always)]
pub(super) fn wide_row<T>(sh: &Shared<T>, blk: &Block<T>, j: usize) -> bool {
    sh.wide.is_some() && j + 1 < blk.rows.end && sh.full_rows[j]
}

/// [`step_block`] compiled for the widest vector instructions the CPU has: a block's
/// thread runs it from a closure, which does not inherit the caller's target features.
/// (Written out rather than by `simd_dispatch!`: the macro's nested copies ran this step
/// 20% slower in f32 on a Zen 4 EPYC, `brittle bench`'s rows schedule, 2026-12-24.)
pub(super) fn step_block_simd<T: Real>(
    sh: &Shared<T>,
    blk: &mut Block<T>,
    own: Option<&Halo<T>>,
    next: Option<&Halo<T>>,
    scratch: &mut [Vec<T>; 3],
) -> BlockOut<T> {
    #[cfg(target_arch = "x86_64")]
    match super::simd_width() {
        // SAFETY: simd_width checked that the CPU has these features.
        super::SimdWidth::Avx512 => {
            return unsafe { step_block_avx512(sh, blk, own, next, scratch) }
        }
        // SAFETY: as above.
        super::SimdWidth::Avx2 => return unsafe { step_block_avx2(sh, blk, own, next, scratch) },
        super::SimdWidth::Baseline => {}
    }
    step_block(sh, blk, own, next, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
unsafe fn step_block_avx512<T: Real>(
    sh: &Shared<T>,
    blk: &mut Block<T>,
    own: Option<&Halo<T>>,
    next: Option<&Halo<T>>,
    scratch: &mut [Vec<T>; 3],
) -> BlockOut<T> {
    step_block(sh, blk, own, next, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn step_block_avx2<T: Real>(
    sh: &Shared<T>,
    blk: &mut Block<T>,
    own: Option<&Halo<T>>,
    next: Option<&Halo<T>>,
    scratch: &mut [Vec<T>; 3],
) -> BlockOut<T> {
    step_block(sh, blk, own, next, scratch)
}

/// Stages 3 and 4 for the runs of row `j`: break check of every intact bond, then its
/// force, added to both ends (one pass per bond: a bond's break affects only its own
/// force). With `above`, row `j + 1` belongs to the next block: its drifted positions
/// come from the halo, and the forces on it are left to that block.
#[inline(always)]
pub(super) fn row_bonds<T: Real>(
    sh: &Shared<T>,
    blk: &mut Block<T>,
    j: usize,
    above: Option<&Halo<T>>,
    scratch: &mut [Vec<T>; 3],
    broken: &mut BrokenCounts,
    energies: &mut Vec<f64>,
) {
    let l = sh.l;
    for run in &l.runs[sh.row_runs[j].clone()] {
        let (b0, len) = (run.first_bond as usize, run.len as usize);
        let p0 = run.p0 as usize - blk.base;
        let q0 = run.q0() - blk.base;
        let r = l.reference_vector(run.orientation);
        let r = [T::from_f64(r[0]), T::from_f64(r[1])];
        let bonds = b0..b0 + len;
        let local = (b0 - blk.first_bond)..(b0 - blk.first_bond + len);
        let [sx, sy, se] = scratch;
        let (sx, sy, se) = (&mut sx[..len], &mut sy[..len], &mut se[..len]);
        let outside = above.filter(|_| run.orientation != Orientation::Deg0);
        let u: [&[T]; 4] = match outside {
            None => [&blk.ux[p0..], &blk.uy[p0..], &blk.ux[q0..], &blk.uy[q0..]],
            Some(h) => {
                let q = run.q0() - (j + 1) * l.nx;
                [&blk.ux[p0..], &blk.uy[p0..], &h.ux[q..], &h.uy[q..]]
            }
        };
        let limit = &mut blk.limit[local.clone()];
        let newly = match (&sh.bonds.consts, sh.energy) {
            (Consts::Uniform(k), false) => bond_run::<T, false>(r, u, k, limit, sx, sy, se),
            (Consts::Uniform(k), true) => bond_run::<T, true>(r, u, k, limit, sx, sy, se),
            (c, e) => {
                let k = per_bond(c, bonds.clone());
                if e {
                    bond_run::<T, true>(r, u, &k, limit, sx, sy, se)
                } else {
                    bond_run::<T, false>(r, u, &k, limit, sx, sy, se)
                }
            }
        };
        if sh.energy {
            energies.push(ordered_sum(se));
        }
        if newly > 0 {
            record_run_breaks(sh, run, u, limit, &mut blk.break_step[local], broken);
        }
        // Each end's run lies in one row: p's in row j, q's in row j or j + 1.
        let (pc, q) = (run.p0 as usize - j * l.nx, run.q0());
        let [fx, fy] = blk.f.now(j, l.nx);
        add_to(&mut fx[pc..pc + len], sx);
        add_to(&mut fy[pc..pc + len], sy);
        if outside.is_none() {
            let qc = q % l.nx;
            let [fx, fy] = blk.f.now(q / l.nx, l.nx);
            sub_from(&mut fx[qc..qc + len], sx);
            sub_from(&mut fy[qc..qc + len], sy);
        }
    }
}

/// The per-bond constants of `bonds`.
#[inline(always)]
pub(super) fn per_bond<T>(c: &Consts<T>, b: Range<usize>) -> [&[T]; 4] {
    match c {
        Consts::PerBond {
            k12,
            inv_r0sq,
            eps0,
            a,
        } => [
            &k12[b.clone()],
            &inv_r0sq[b.clone()],
            &eps0[b.clone()],
            &a[b],
        ],
        Consts::Uniform(_) => unreachable!("per_bond of uniform constants"),
    }
}
