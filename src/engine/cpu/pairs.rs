//! Two steps in one pass over the rows, where the first drifts ahead
//! ([`super::rows::Shared::drift_next`]): after the first step's row `j`, the second
//! step's row `j - 1`, whose bonds need rows `j - 1` and `j` at the new positions, which
//! the first step has just made. A large sample's arrays then go through memory once per
//! two steps instead of once per step (on two cores sharing memory, the one-step pass of a
//! 4e6-particle sample was bound by its bandwidth, bench/RESULTS.md).
//!
//! Each step keeps its own ring of forces and its own results; every value gets the same
//! operations in the same order as in two one-step passes, so results are theirs bit for
//! bit. On several threads, the second step's halos come from the first step made on
//! copies of the rows about each boundary ([`super::blocks::halo_after`]), so no block
//! reads another's rows while that one steps them.

use super::blocks::{halo, halo_after, split_blocks};
use super::rows::{start_block, step_row, Block, BlockOut, Halo, Shared};
use super::step::sums_of;
use super::CpuEngine;
use crate::real::Real;

/// A block's results of the two steps, and the loaded particles' velocities at the start
/// of the second (in the patch's order), for its pulse's work.
pub(super) type PairOut<T> = ([BlockOut<T>; 2], Vec<T>);

impl<T: Real> CpuEngine<'_, T> {
    /// Whether the next two steps may be made in one pass: the first drifts ahead
    /// ([`Self::can_drift_ahead`]). Then both are of one stage, so none begins between
    /// them ([`Self::begin_stage`] acts before a stage's first step), and there is no
    /// projectile or grip, whose loads the engine updates between steps.
    pub(super) fn can_pair(&self) -> bool {
        self.can_drift_ahead()
    }

    /// Two steps (each as [`Self::step_rows`] makes it) in one pass; the first drifts
    /// ahead, the second adds up the energies with `energy` and drifts ahead with
    /// `drift_next`.
    #[inline(always)]
    pub(super) fn step_pair(&mut self, energy: bool, drift_next: bool) {
        debug_assert!(self.can_pair());
        self.begin_stage();
        self.contact_forces();
        let (outs, work) = {
            let mut sh0 = shared_of!(self, self.step);
            let mut sh1 = shared_of!(self, self.step + 1);
            (sh0.energy, sh0.drifted, sh0.drift_next) = (false, self.drifted, true);
            (sh1.energy, sh1.drifted, sh1.drift_next) = (energy, true, drift_next);
            let work = self.load_work(&sh0, None);
            let uvf = [
                [&self.ux[..], &self.uy[..]],
                [&self.vx[..], &self.vy[..]],
                [&self.fx[..], &self.fy[..]],
            ];
            let mut halos: [Vec<Halo<T>>; 2] = [Vec::new(), Vec::new()];
            if self.pool.is_some() {
                for (rows, s) in self.blocks[1..].iter().zip(self.scratch[1..].iter_mut()) {
                    let state = (uvf, &self.limit[..], &self.break_step[..]);
                    halos[1].push(halo_after([&sh0, &sh1], rows.start, state, s));
                    halos[0].push(halo(&sh0, rows.start, uvf, &self.limit, (0, 0), s));
                }
            }
            let blocks = split_blocks(
                &self.blocks,
                &sh0,
                [
                    &mut self.ux,
                    &mut self.uy,
                    &mut self.vx,
                    &mut self.vy,
                    &mut self.fx,
                    &mut self.fy,
                ],
                &mut self.limit,
                &mut self.break_step,
                Some(&mut self.rings[..]),
            );
            // The second step's rings; without its drift ahead it adds up the arrays.
            let rings = self
                .second_rings
                .iter_mut()
                .map(|[x, y]| drift_next.then(|| [&mut x[..], &mut y[..]]));
            let sh = [&sh0, &sh1];
            let outs = match &self.pool {
                Some(pool) => pair_on_threads(pool, sh, blocks, rings, &halos, &mut self.scratch),
                // One block, stepped right here (inheriting the caller's target features).
                None => blocks
                    .into_iter()
                    .zip(rings)
                    .zip(self.scratch.iter_mut())
                    .map(|((mut blk, ring), s)| {
                        step_block_pair(sh, &mut blk, [None; 2], [None; 2], ring, s)
                    })
                    .collect(),
            };
            (outs, work)
        };
        self.end_pair(outs, work, energy, drift_next);
    }

    /// What the engine keeps of a pair's results: the first step's work and breaks, then
    /// the second's, as two calls of [`Self::step_rows`] keep them.
    fn end_pair(&mut self, outs: Vec<PairOut<T>>, work: Option<f64>, energy: bool, drift: bool) {
        if let Some(w) = work {
            self.external_work += w;
        }
        for ([o, _], _) in &outs {
            self.broken.merge(&o.broken);
        }
        self.step += 1;
        self.drifted = true;
        let loaded: Vec<T> = outs.iter().flat_map(|(_, v)| v.iter().copied()).collect();
        let work = {
            let mut sh1 = shared_of!(self, self.step);
            sh1.drifted = true;
            self.load_work(&sh1, Some(&loaded))
        };
        if let Some(w) = work {
            self.external_work += w;
        }
        for ([_, o], _) in &outs {
            self.broken.merge(&o.broken);
        }
        self.drifted = drift;
        self.step += 1;
        self.sums = energy.then(|| sums_of(self.step, outs.iter().map(|([_, o], _)| o)));
    }
}

/// Steps `blocks` (two or more) two steps at once, as `step::step_on_threads` steps them
/// one step at once: the first on this thread, each other one as a task of `pool`.
fn pair_on_threads<'a, T: Real>(
    pool: &rayon::ThreadPool,
    sh: [&Shared<T>; 2],
    blocks: Vec<Block<'a, T>>,
    rings: impl Iterator<Item = Option<[&'a mut [T]; 2]>>,
    halos: &[Vec<Halo<T>>; 2],
    scratch: &mut [[Vec<T>; 3]],
) -> Vec<PairOut<T>> {
    let mut outs: Vec<Option<PairOut<T>>> = blocks.iter().map(|_| None).collect();
    let mut work = blocks
        .into_iter()
        .zip(rings)
        .zip(scratch)
        .zip(outs.iter_mut())
        .enumerate();
    let (_, (((mut first, r0), s0), o0)) = work.next().expect("a block");
    let halos_of = |b: usize| [halos[0].get(b), halos[1].get(b)];
    pool.in_place_scope(|scope| {
        for (b, (((mut blk, ring), s), o)) in work {
            let (own, next) = (halos_of(b - 1), halos_of(b));
            scope.spawn(move |_| {
                *o = Some(step_block_pair_simd(sh, &mut blk, own, next, ring, s));
            });
        }
        *o0 = Some(step_block_pair_simd(
            sh,
            &mut first,
            [None; 2],
            halos_of(0),
            r0,
            s0,
        ));
    });
    outs.into_iter()
        .map(|o| o.expect("every block is stepped"))
        .collect()
}

/// The two steps `sh` of `blk`'s rows in one pass: the first with the block's ring, the
/// second with `ring` (none: the force arrays). `own` and `next` are each step's halos of
/// the block's first row and of the next block's.
#[inline(always)]
pub(super) fn step_block_pair<'a, T: Real>(
    sh: [&Shared<T>; 2],
    blk: &mut Block<'a, T>,
    own: [Option<&Halo<T>>; 2],
    next: [Option<&Halo<T>>; 2],
    mut ring: Option<[&'a mut [T]; 2]>,
    scratch: &mut [Vec<T>; 3],
) -> PairOut<T> {
    let nx = sh[0].l.nx;
    let mut out = [BlockOut::new(), BlockOut::new()];
    let mut loaded = Vec::new();
    let rows = blk.rows.clone();
    start_block(sh[0], blk, own[0]);
    // The second step's rows are swapped in and out around each of its rows.
    std::mem::swap(&mut blk.f.ring, &mut ring);
    start_block(sh[1], blk, own[1]);
    std::mem::swap(&mut blk.f.ring, &mut ring);
    for j in rows.clone() {
        step_row(sh[0], blk, j, next[0], scratch, &mut out[0]);
        // Row j's velocities as the second step starts (drifted: half kicked).
        let v = if sh[1].load.axis == 0 {
            &blk.vx
        } else {
            &blk.vy
        };
        loaded.extend(sh[1].load.in_row(j, nx).map(|p| v[p - blk.base]));
        if j > rows.start {
            std::mem::swap(&mut blk.f.ring, &mut ring);
            step_row(sh[1], blk, j - 1, next[1], scratch, &mut out[1]);
            std::mem::swap(&mut blk.f.ring, &mut ring);
        }
    }
    std::mem::swap(&mut blk.f.ring, &mut ring);
    step_row(sh[1], blk, rows.end - 1, next[1], scratch, &mut out[1]);
    std::mem::swap(&mut blk.f.ring, &mut ring);
    (out, loaded)
}

/// [`step_block_pair`] compiled for the widest vector instructions the CPU has (a block's
/// thread runs it from a closure, as [`super::rows::step_block_simd`]).
fn step_block_pair_simd<'a, T: Real>(
    sh: [&Shared<T>; 2],
    blk: &mut Block<'a, T>,
    own: [Option<&Halo<T>>; 2],
    next: [Option<&Halo<T>>; 2],
    ring: Option<[&'a mut [T]; 2]>,
    scratch: &mut [Vec<T>; 3],
) -> PairOut<T> {
    #[cfg(target_arch = "x86_64")]
    match super::simd_width() {
        // SAFETY: simd_width checked that the CPU has these features.
        super::SimdWidth::Avx512 => {
            return unsafe { pair_avx512(sh, blk, own, next, ring, scratch) }
        }
        // SAFETY: as above.
        super::SimdWidth::Avx2 => return unsafe { pair_avx2(sh, blk, own, next, ring, scratch) },
        super::SimdWidth::Baseline => {}
    }
    step_block_pair(sh, blk, own, next, ring, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
unsafe fn pair_avx512<'a, T: Real>(
    sh: [&Shared<T>; 2],
    blk: &mut Block<'a, T>,
    own: [Option<&Halo<T>>; 2],
    next: [Option<&Halo<T>>; 2],
    ring: Option<[&'a mut [T]; 2]>,
    scratch: &mut [Vec<T>; 3],
) -> PairOut<T> {
    step_block_pair(sh, blk, own, next, ring, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn pair_avx2<'a, T: Real>(
    sh: [&Shared<T>; 2],
    blk: &mut Block<'a, T>,
    own: [Option<&Halo<T>>; 2],
    next: [Option<&Halo<T>>; 2],
    ring: Option<[&'a mut [T]; 2]>,
    scratch: &mut [Vec<T>; 3],
) -> PairOut<T> {
    step_block_pair(sh, blk, own, next, ring, scratch)
}
