//! Several steps in one pass over the rows, where all but the last drift ahead
//! ([`super::rows::Shared::drift_next`]): after step `s - 1` makes row `j - s + 1`, step
//! `s` makes row `j - s`, whose bonds need rows `j - s` and `j - s + 1` at the positions
//! step `s - 1` has just made. A large sample's arrays then go through memory once per
//! pass instead of once per step (on two cores sharing memory, the one-step pass of a
//! 4e6-particle sample was bound by its bandwidth, bench/RESULTS.md).
//!
//! Each step keeps its own ring of forces and its own results; every value gets the same
//! operations in the same order as in one-step passes, so results are theirs bit for bit.
//! On several threads, step `s`'s halos come from the steps before it made on copies of
//! the rows about each boundary ([`super::blocks::halo_after`]), so no block reads
//! another's rows while that one steps them.

use super::blocks::{halo, halo_after, StepState};
use super::forces::rings;
use super::rows::{start_block, step_row, Block, BlockOut, Halo, Shared};
use super::step::{on_threads, sums_of};
use super::CpuEngine;
use crate::real::Real;

/// The most steps one pass of [`super::Schedule::Wavefront`] makes by default. At 4e6
/// particles on a Zen 3, 2 steps a pass ran 1.17x 1 in f32 on one thread, 3 steps
/// 1.01-1.03x 2, and 4 no faster on two threads (bench/RESULTS.md).
pub const PASS_STEPS: usize = 3;

/// A block's results of each step of a pass, and for each step after the first the
/// loaded particles' velocities as it starts (in the patch's order), for its pulse's work.
pub(super) type PassOut<T> = (Vec<BlockOut<T>>, Vec<Vec<T>>);

/// The rings of a block's steps after the first of a pass; none: the force arrays.
type Rings<'a, T> = Vec<Option<[&'a mut [T]; 2]>>;

impl<T: Real> CpuEngine<'_, T> {
    /// How many of the next `left` steps (>= 1) one pass makes: up to `most`, each but
    /// the last drifting ahead ([`Self::can_drift_ahead_at`]). Steps that drift ahead are
    /// of one stage, so none begins within the pass ([`Self::begin_stage`] acts before a
    /// stage's first step), and there is no projectile or grip, whose loads the engine
    /// updates between steps.
    pub(super) fn pass_steps(&self, most: usize, left: u32) -> usize {
        let max = most.min(left as usize);
        let mut k = 1;
        while k < max && self.can_drift_ahead_at(self.step + k as u32 - 1) {
            k += 1;
        }
        k
    }

    /// `k` steps (each as [`Self::step_rows`] makes it) in one pass; all but the last
    /// drift ahead, the last adds up the energies with `energy` and drifts ahead with
    /// `drift_next`.
    #[inline(always)]
    pub(super) fn step_pass(&mut self, k: usize, energy: bool, drift_next: bool) {
        self.begin_stage();
        self.contact_forces();
        let ((outs, seconds), work) = {
            let mut sh: Vec<Shared<T>> = (0..k)
                .map(|s| shared_of!(self, self.step + s as u32))
                .collect();
            for (s, x) in sh.iter_mut().enumerate() {
                let last = s + 1 == k;
                x.energy = last && energy;
                x.drifted = s > 0 || self.drifted;
                x.drift_next = !last || drift_next;
            }
            let work = self.load_work(&sh[0], None);
            let sh: Vec<&Shared<T>> = sh.iter().collect();
            let state = (uvf_of!(self), &self.limit[..], &self.break_step[..]);
            let halos = match self.pool {
                Some(_) => pass_halos(&sh, &self.blocks[1..], state, &mut self.scratch[1..]),
                None => Vec::new(),
            };
            let blocks = blocks_of!(self, sh[0], true);
            // The later steps' rings; a last step that does not drift ahead adds up the
            // force arrays.
            let nx = sh[0].l.nx;
            let rings = self.pass_rings.iter_mut().map(|r| {
                if r.len() + 1 < k {
                    r.extend(rings::<T>(nx, k - 1 - r.len()));
                }
                let mut r: Rings<T> = r
                    .iter_mut()
                    .map(|[x, y]| Some([&mut x[..], &mut y[..]]))
                    .collect();
                r.truncate(k - 1);
                if !drift_next {
                    if let Some(last) = r.last_mut() {
                        *last = None;
                    }
                }
                r
            });
            let outs = match &self.pool {
                Some(pool) => pass_on_threads(pool, &sh, blocks, rings, &halos, &mut self.scratch),
                // One block, stepped right here (inheriting the caller's target features).
                None => {
                    let none = vec![None; k];
                    let work_of = blocks.into_iter().zip(rings).zip(self.scratch.iter_mut());
                    let outs = work_of
                        .map(|((mut blk, mut r), s)| {
                            step_block_pass(&sh, &mut blk, &none, &none, &mut r, s)
                        })
                        .collect();
                    (outs, Vec::new())
                }
            };
            (outs, work)
        };
        self.rebalance(&seconds);
        self.end_pass(outs, work, energy, drift_next);
    }

    /// What the engine keeps of a pass's results: each step's work and breaks in turn, as
    /// calls of [`Self::step_rows`] keep them.
    fn end_pass(&mut self, outs: Vec<PassOut<T>>, work: Option<f64>, energy: bool, drift: bool) {
        let k = outs[0].0.len();
        for s in 0..k {
            let work = match s {
                0 => work,
                _ => {
                    let loaded: Vec<T> = outs
                        .iter()
                        .flat_map(|(_, v)| v[s].iter().copied())
                        .collect();
                    let mut sh = shared_of!(self, self.step);
                    sh.drifted = true;
                    self.load_work(&sh, Some(&loaded))
                }
            };
            if let Some(w) = work {
                self.external_work += w;
            }
            for (o, _) in &outs {
                self.broken.merge(&o[s].broken);
            }
            self.step += 1;
            self.drifted = s + 1 < k || drift;
        }
        self.sums = energy.then(|| sums_of(self.step, outs.iter().map(|(o, _)| &o[k - 1])));
    }
}

/// Each step's halos of the blocks starting at `starts[b].start`, from the state as the
/// pass starts: `[s][b]` is step `s`'s of that block.
fn pass_halos<T: Real>(
    sh: &[&Shared<T>],
    starts: &[std::ops::Range<usize>],
    state: StepState<'_, T>,
    scratch: &mut [[Vec<T>; 3]],
) -> Vec<Vec<Halo<T>>> {
    let mut halos: Vec<Vec<Halo<T>>> = sh.iter().map(|_| Vec::new()).collect();
    for (rows, sc) in starts.iter().zip(scratch) {
        for (s, h) in halos.iter_mut().enumerate().skip(1) {
            h.push(halo_after(&sh[..=s], rows.start, state, sc));
        }
        let (uvf, limit, _) = state;
        halos[0].push(halo(sh[0], rows.start, uvf, limit, (0, 0), sc));
    }
    halos
}

/// Steps `blocks` (two or more) a pass at once on `pool`, as `step::step_on_threads`
/// steps them a step at once; with the seconds each took.
fn pass_on_threads<'a, T: Real>(
    pool: &rayon::ThreadPool,
    sh: &[&Shared<T>],
    blocks: Vec<Block<'a, T>>,
    rings: impl Iterator<Item = Rings<'a, T>>,
    halos: &[Vec<Halo<T>>],
    scratch: &mut [[Vec<T>; 3]],
) -> (Vec<PassOut<T>>, Vec<f64>) {
    // halos[s][b - 1] is step s's halo of block b's first row.
    let halos_of = |b: usize| -> Vec<Option<&Halo<T>>> {
        halos
            .iter()
            .map(|h| b.checked_sub(1).and_then(|b| h.get(b)))
            .collect()
    };
    let work = blocks.into_iter().zip(rings).zip(scratch).collect();
    on_threads(pool, work, |b, ((mut blk, mut r), s)| {
        let (own, next) = (halos_of(b), halos_of(b + 1));
        step_block_pass_simd(sh, &mut blk, &own, &next, &mut r, s)
    })
}

/// The steps `sh` of `blk`'s rows in one pass: the first with the block's ring, step `s`
/// with `rings[s - 1]`. `own` and `next` are each step's halos of the block's first row
/// and of the next block's.
#[inline(always)]
pub(super) fn step_block_pass<'a, T: Real>(
    sh: &[&Shared<T>],
    blk: &mut Block<'a, T>,
    own: &[Option<&Halo<T>>],
    next: &[Option<&Halo<T>>],
    rings: &mut Rings<'a, T>,
    scratch: &mut [Vec<T>; 3],
) -> PassOut<T> {
    let (k, nx) = (sh.len(), sh[0].l.nx);
    let mut out: Vec<BlockOut<T>> = (0..k).map(|_| BlockOut::new()).collect();
    let mut loaded: Vec<Vec<T>> = vec![Vec::new(); k];
    let rows = blk.rows.clone();
    // Step s > 0 swaps its ring in around each of its rows.
    let swap = |blk: &mut Block<'a, T>, rings: &mut Rings<'a, T>, s: usize| {
        if s > 0 {
            std::mem::swap(&mut blk.f.ring, &mut rings[s - 1]);
        }
    };
    for s in 0..k {
        swap(blk, rings, s);
        start_block(sh[s], blk, own[s]);
        swap(blk, rings, s);
    }
    for j in rows.start..rows.end + k - 1 {
        for s in 0..k {
            // Step s makes row j - s (rows past the end wait for step 0's).
            let Some(row) = j.checked_sub(s).filter(|&r| r >= rows.start) else {
                break;
            };
            if row >= rows.end {
                continue;
            }
            swap(blk, rings, s);
            step_row(sh[s], blk, row, next[s], scratch, &mut out[s]);
            swap(blk, rings, s);
            if let Some(after) = sh.get(s + 1) {
                // The row's velocities as step s + 1 starts (drifted: half kicked).
                let v = if after.load.axis == 0 {
                    &blk.vx
                } else {
                    &blk.vy
                };
                loaded[s + 1].extend(after.load.in_row(row, nx).map(|p| v[p - blk.base]));
            }
        }
    }
    (out, loaded)
}

/// [`step_block_pass`] compiled for the widest vector instructions the CPU has (a block's
/// thread runs it from a closure, as [`super::rows::step_block_simd`]).
pub(super) fn step_block_pass_simd<'a, T: Real>(
    sh: &[&Shared<T>],
    blk: &mut Block<'a, T>,
    own: &[Option<&Halo<T>>],
    next: &[Option<&Halo<T>>],
    rings: &mut Rings<'a, T>,
    scratch: &mut [Vec<T>; 3],
) -> PassOut<T> {
    #[cfg(target_arch = "x86_64")]
    match super::simd_width() {
        // SAFETY: simd_width checked that the CPU has these features.
        super::SimdWidth::Avx512 => {
            return unsafe { pass_avx512(sh, blk, own, next, rings, scratch) }
        }
        // SAFETY: as above.
        super::SimdWidth::Avx2 => return unsafe { pass_avx2(sh, blk, own, next, rings, scratch) },
        super::SimdWidth::Baseline => {}
    }
    step_block_pass(sh, blk, own, next, rings, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
unsafe fn pass_avx512<'a, T: Real>(
    sh: &[&Shared<T>],
    blk: &mut Block<'a, T>,
    own: &[Option<&Halo<T>>],
    next: &[Option<&Halo<T>>],
    rings: &mut Rings<'a, T>,
    scratch: &mut [Vec<T>; 3],
) -> PassOut<T> {
    step_block_pass(sh, blk, own, next, rings, scratch)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn pass_avx2<'a, T: Real>(
    sh: &[&Shared<T>],
    blk: &mut Block<'a, T>,
    own: &[Option<&Halo<T>>],
    next: &[Option<&Halo<T>>],
    rings: &mut Rings<'a, T>,
    scratch: &mut [Vec<T>; 3],
) -> PassOut<T> {
    step_block_pass(sh, blk, own, next, rings, scratch)
}
