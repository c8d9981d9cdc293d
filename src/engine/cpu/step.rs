//! One step of the one-pass schedule ([`super::rows`]): the inputs its blocks share, the
//! halos, the blocks on their threads, and what the engine keeps of their results.

use std::ops::Range;

use super::blocks::halo;
use super::grips::{Damping, GripStep};
use super::rows::{step_block, step_block_simd};
use super::rows::{Block, BlockOut, BondArrays, Halo, Load, Shared};
use super::runs::add_rows;
use super::simd::Width;
use super::{simd_width, CpuEngine};
use crate::engine::tension::pull_and_power;
use crate::model::held::Held;
use crate::model::ClassKind;
use crate::real::Real;
use crate::sample::Sample;

impl<T: Real> CpuEngine<'_, T> {
    /// Whether the step after `step` may end with the following step's first half kick
    /// and drift (the rows' `drift_next`): both steps in one stage (none begins between
    /// them), no grips (their displacement moves with the step) and no projectile (its
    /// contact reads the state before the drift).
    pub(super) fn can_drift_ahead_at(&self, step: u32) -> bool {
        let stages = &self.sample.stages;
        let (k, stage) = stages.of_step(step + 1);
        stages.of_step(step + 2).0 == k
            && stage.tension.is_none()
            && stage.projectile.is_none()
            && self.disc.is_none()
    }

    /// One step (stages 1-5 of [`crate::engine`]) in one pass over the rows, each block of
    /// rows on its own thread.
    /// With `energy`, the step also adds up the potential energy at the new positions
    /// (kept for [`crate::engine::Engine::observe`] at this step); with `drift_next`, each row ends with
    /// the next step's first half kick and drift ([`Shared::drift_next`]).
    #[inline(always)]
    pub(super) fn step_rows(&mut self, energy: bool, drift_next: bool) {
        self.begin_stage();
        self.contact_forces();
        let ((outs, seconds), work) = {
            let mut sh = shared_of!(self, self.step);
            (sh.energy, sh.drifted, sh.drift_next) = (energy, self.drifted, drift_next);
            let work = self.load_work(&sh, None);
            // The halos first, from the state at the start of the step (read only): a
            // row each, on this thread.
            let halos: Vec<Halo<T>> = match &self.pool {
                Some(_) => {
                    let uvf = uvf_of!(self);
                    self.blocks[1..]
                        .iter()
                        .zip(self.scratch[1..].iter_mut())
                        .map(|(rows, s)| halo(&sh, rows.start, uvf, &self.limit, (0, 0), s))
                        .collect()
                }
                None => Vec::new(),
            };
            let blocks = blocks_of!(self, &sh, drift_next);
            let outs = match &self.pool {
                Some(pool) => step_on_threads(pool, &sh, blocks, &halos, &mut self.scratch),
                // One block, stepped right here: a closure would not inherit the caller's
                // vector target features.
                None => {
                    let mut outs = Vec::with_capacity(1);
                    for (mut blk, s) in blocks.into_iter().zip(self.scratch.iter_mut()) {
                        outs.push(step_block(&sh, &mut blk, None, None, s));
                    }
                    (outs, Vec::new())
                }
            };
            (outs, work)
        };
        self.rebalance(&seconds);
        if let Some(w) = work {
            self.external_work += w;
        }
        for o in &outs {
            self.broken.merge(&o.broken);
        }
        let pulls: Vec<[T; 3]> = outs.iter().flat_map(|o| o.pulls.iter().copied()).collect();
        self.add_grip_work(pull_and_power(&pulls));
        self.disc_kick();
        self.drifted = drift_next;
        self.step += 1;
        self.sums = energy.then(|| sums_of(self.step, outs.iter()));
    }
}

/// The potential energy and `[|v|^2, |u|^2]` at `step` from its blocks' results (in block
/// order): ordered sums of their runs' and rows' partial sums.
pub(super) fn sums_of<'a, T: 'a>(
    step: u32,
    outs: impl Iterator<Item = &'a BlockOut<T>> + Clone,
) -> (u32, f64, [f64; 2]) {
    let e = outs
        .clone()
        .flat_map(|o| &o.energies)
        .fold(0.0, |e, s| e + s);
    (step, e, add_rows(outs.flat_map(|o| &o.squares)))
}

/// Steps `blocks` (two or more, with the `halos` of all but the first) on `pool`, as
/// [`on_threads`]: their results in block order, and the seconds each took.
fn step_on_threads<T: Real>(
    pool: &rayon::ThreadPool,
    sh: &Shared<T>,
    blocks: Vec<Block<'_, T>>,
    halos: &[Halo<T>],
    scratch: &mut [[Vec<T>; 3]],
) -> (Vec<BlockOut<T>>, Vec<f64>) {
    let work = blocks.into_iter().zip(scratch).collect();
    on_threads(pool, work, |b, (mut blk, s)| {
        let own = b.checked_sub(1).map(|b| &halos[b]);
        step_block_simd(sh, &mut blk, own, halos.get(b), s)
    })
}

/// `step(b, w)` for each block `b`'s work `w` (two or more): the first on this thread,
/// each other one as a task of `pool` (one thread fewer than blocks, so no thread waits
/// on a core another needs); their results in block order, and the seconds each took.
pub(super) fn on_threads<W: Send, R: Send>(
    pool: &rayon::ThreadPool,
    work: Vec<W>,
    step: impl Fn(usize, W) -> R + Sync,
) -> (Vec<R>, Vec<f64>) {
    let mut outs: Vec<Option<(R, f64)>> = work.iter().map(|_| None).collect();
    let mut work = work.into_iter().zip(outs.iter_mut()).enumerate();
    let (_, (w0, o0)) = work.next().expect("a block");
    let step = &step;
    pool.in_place_scope(|scope| {
        for (b, (w, o)) in work {
            scope.spawn(move |_| *o = Some(timed(|| step(b, w))));
        }
        *o0 = Some(timed(|| step(0, w0)));
    });
    outs.into_iter()
        .map(|o| o.expect("every block is stepped"))
        .unzip()
}

/// `f()` and the seconds it took.
fn timed<R>(f: impl FnOnce() -> R) -> (R, f64) {
    let start = std::time::Instant::now();
    let r = f();
    (r, start.elapsed().as_secs_f64())
}

/// A step's loads kept by the engine: the grips' start of a later tension stage, each
/// stage's damping, a projectile's contact forces.
type StepLoads<'a, T> = (
    Option<&'a [T]>,
    &'a [Option<Damping<T>>],
    &'a [(usize, T, T)],
);

/// The inputs every block of the step after `step` shares: the pulse's force at the new
/// time acts on the patch of the stage making that step.
pub(super) fn shared<'a, T: Real>(
    sample: &'a Sample,
    step: u32,
    (row_runs, full_rows): (&'a [Range<usize>], &'a [bool]),
    bonds: &'a BondArrays<T>,
    class_kinds: &'a [ClassKind],
    (grip_u0, damping, contact): StepLoads<'a, T>,
    [h, dt]: [T; 2],
) -> Shared<'a, T> {
    let next = step + 1;
    let (k, stage) = sample.stages.of_step(next);
    let impact = sample.stages.patch_at(next, &sample.impact);
    let (first, stride) = impact.first_and_stride();
    let (axis, sign) = impact.direction();
    Shared {
        l: &sample.lattice,
        row_runs,
        full_rows,
        wide: Width::of(simd_width()),
        bonds,
        bond_class: &sample.microstructure.bond_class,
        class_kinds,
        h,
        dt,
        step: next,
        f_ext: T::from_f64(sign * sample.impact.force_at(next)),
        load: Load {
            first,
            stride,
            count: impact.width,
            axis,
        },
        held: Held::of(&sample.config.boundaries),
        grip: stage.tension.as_ref().map(|t| {
            let l = &sample.lattice;
            let tau = (next - stage.first) as f64 * sample.dt;
            GripStep::new(t, tau, grip_u0, l.nx, l.ny)
        }),
        damping: damping[k].as_ref(),
        contact,
        energy: false,
        drifted: false,
        drift_next: false,
    }
}
