//! The CPU engine: the step of [`crate::engine`] over structure-of-arrays state, in f32 or
//! f64, in one pass over the rows per step (`cpu/rows.rs`; rows that span the lattice in
//! AVX-512 registers where the CPU has it, `cpu/wide/`), on one thread or several
//! (`cpu/blocks.rs`). The last step of each `advance` also adds up the potential energy,
//! `|v|^2` and `|u|^2` for the observation that follows, in the same pass (else
//! `cpu/energy.rs` does), as ordered partial sums: per run or row, then in order.

mod blocks;
mod breaks;
mod energy;
mod forces;
mod grips;
mod loads;
mod passes;
mod row_kicks;
mod row_runs;
mod rows;
mod runs;
mod setup;
mod simd;
#[cfg(target_arch = "x86_64")]
mod wide;

use std::ops::Range;
use std::sync::Arc;

use self::blocks::{halo, split_blocks};
use self::grips::{Damping, GripStep};
use self::row_runs::{full_rows, runs_by_row};
use self::rows::{step_block, step_block_simd};
use self::rows::{Block, BlockOut, BondArrays, Halo, Load, Shared};
use self::runs::add_rows;

pub(crate) use self::simd::simd_dispatch;
pub use self::simd::{simd_width, SimdWidth};
use crate::engine::contact::{initial_work, through_error, Disc};
use crate::engine::tension::initial_velocities;
use crate::engine::tension::pull_and_power;
use crate::engine::{Engine, EngineInfo, Observation, State};
use crate::error::{Error, Result};
use crate::model::held::Held;
use crate::model::{BrokenCounts, ClassKind};
use crate::real::Real;
use crate::sample::Sample;

/// Samples of at least this many particles run on all cores when the thread count is
/// left to the engine ([`threads_for`]); smaller ones step too fast for the threads'
/// two meeting points per step to pay.
pub const THREADS_FROM_PARTICLES: usize = 100_000;

/// The threads a run of `sample` uses for `requested` (0 = choose: every core from
/// [`THREADS_FROM_PARTICLES`] particles on, else one).
pub fn threads_for(sample: &Sample, requested: usize) -> usize {
    match requested {
        0 if sample.lattice.n_particles() >= THREADS_FROM_PARTICLES => {
            crate::resources::worker_threads(0).0
        }
        0 => 1,
        n => n,
    }
}

/// How the CPU engine's step visits the arrays; both give bitwise the same results.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Schedule {
    /// One pass over the rows per step (the default; see `cpu/rows.rs`).
    Rows,
    /// A pass over whole arrays per stage: the engine's step before the one-pass schedule,
    /// kept as the baseline of `brittle bench`. One thread.
    Passes,
}

/// CPU engine state for one sample.
pub struct CpuEngine<'s, T: Real> {
    sample: &'s Sample,
    step: u32,
    ux: Vec<T>,
    uy: Vec<T>,
    vx: Vec<T>,
    vy: Vec<T>,
    fx: Vec<T>,
    fy: Vec<T>,
    bonds: BondArrays<T>,
    /// Per bond: the strain up to which it acts ([`BondArrays`]).
    limit: Vec<T>,
    break_step: Vec<u32>,
    half_dt_over_m: T,
    dt: T,
    external_work: f64,
    /// Bonds broken during the run so far, kept up to date as they break.
    broken: BrokenCounts,
    /// Kind of each class, for `broken`.
    class_kinds: Vec<ClassKind>,
    /// Last observed step with a finite state.
    last_finite_step: u32,
    /// `l.runs[row_runs[j]]`: the bond runs whose first particles are in row `j`.
    row_runs: Vec<Range<usize>>,
    /// Whether row `j`'s runs span it (the AVX-512 row kernel's rows).
    full_rows: Vec<bool>,
    schedule: Schedule,
    /// The row blocks, one per thread, and a pair of scratch rows for each.
    blocks: Vec<Range<usize>>,
    scratch: Vec<[Vec<T>; 3]>,
    /// Each block's ring of forces, x and y, two rows each (`rows::Forces`).
    rings: Vec<[Vec<T>; 2]>,
    /// The threads, when there are several blocks.
    pool: Option<Arc<rayon::ThreadPool>>,
    /// The potential energy and `[|v|^2, |u|^2]` at a step, added up during that step's
    /// pass.
    sums: Option<(u32, f64, [f64; 2])>,
    /// Viscous damping of each stage, if any.
    damping: Vec<Option<Damping<T>>>,
    /// Displacements along the axis at the start of a tension stage after the first (its
    /// grips start from there).
    grip_u0: Option<Vec<T>>,
    /// The grips' outward pull at the current step (both grips added), N.
    pull: f64,
    /// The grips' power at the current step, W.
    power: f64,
    /// A projectile's state, if any.
    disc: Option<Disc>,
    /// Its contact forces on the particles this step, by particle.
    contact: Vec<(usize, T, T)>,
    /// Whether the last step made the next one's first half kick and drift (inside
    /// [`Engine::advance`] only: see [`Shared::drift_next`]).
    drifted: bool,
    /// The first step at which a particle went through the projectile's contact.
    through: Option<u32>,
}

impl<'s, T: Real> CpuEngine<'s, T> {
    /// An engine at step 0, at rest in the undeformed lattice, on one thread.
    pub fn new(sample: &'s Sample) -> Self {
        let l = &sample.lattice;
        let n = l.n_particles();
        let micro = &sample.microstructure;
        let (bonds, limit, break_step) = setup::bond_arrays::<T>(sample);
        let zeros = touched(vec![T::ZERO; n]);
        // A tension test starts from the affine velocity field.
        let (vx, vy) = initial_velocities(sample);
        let (vx, vy) = (touched(vx), touched(vy));
        let first_projectile = sample.stages.list[0].projectile.as_ref();
        let damping = setup::dampings::<T>(sample);
        let row_runs = runs_by_row(l);
        CpuEngine {
            sample,
            step: 0,
            ux: zeros.clone(),
            uy: zeros.clone(),
            vx,
            vy,
            fx: zeros.clone(),
            fy: zeros,
            bonds,
            limit,
            break_step,
            half_dt_over_m: T::from_f64(0.5 * sample.dt / sample.material.mass),
            dt: T::from_f64(sample.dt),
            external_work: initial_work(&sample.stages),
            broken: BrokenCounts::default(),
            class_kinds: micro.class_kinds(),
            last_finite_step: 0,
            full_rows: full_rows(l, &row_runs),
            row_runs,
            schedule: Schedule::Rows,
            blocks: std::iter::once(0..l.ny).collect(),
            scratch: vec![Self::scratch_rows(sample)],
            rings: vec![Self::ring(sample)],
            pool: None,
            sums: None,
            damping,
            grip_u0: None,
            pull: 0.0,
            power: 0.0,
            disc: first_projectile.map(|p| Disc::start(p, 0)),
            contact: Vec::new(),
            drifted: false,
            through: None,
        }
    }

    /// An engine at step 0 stepping on `threads` threads (at most one per two rows):
    /// bitwise the same results as on one.
    pub fn with_threads(sample: &'s Sample, threads: usize) -> Result<Self> {
        let mut e = Self::new(sample);
        let ny = sample.lattice.ny;
        let n = threads.clamp(1, (ny / 2).max(1));
        if n > 1 {
            // The calling thread steps the first block.
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n - 1)
                .build()
                .map_err(|e| Error::Other(format!("could not start {} threads: {e}", n - 1)))?;
            e.blocks = (0..n).map(|b| b * ny / n..(b + 1) * ny / n).collect();
            e.scratch = (0..n).map(|_| Self::scratch_rows(sample)).collect();
            e.rings = (0..n).map(|_| Self::ring(sample)).collect();
            e.pool = Some(Arc::new(pool));
        }
        Ok(e)
    }

    /// The same engine stepping with `schedule` on one thread (for benchmarks and the
    /// test that the schedules agree bit for bit).
    pub fn with_schedule(sample: &'s Sample, schedule: Schedule) -> Self {
        CpuEngine {
            schedule,
            ..Self::new(sample)
        }
    }

    /// Threads it steps on.
    pub fn threads(&self) -> usize {
        self.blocks.len()
    }

    fn ring(sample: &Sample) -> [Vec<T>; 2] {
        let n = 2 * sample.lattice.nx;
        [vec![T::ZERO; n], vec![T::ZERO; n]]
    }

    fn scratch_rows(sample: &Sample) -> [Vec<T>; 3] {
        let longest = sample.lattice.runs.iter().map(|r| r.len as usize).max();
        let n = longest.unwrap_or(0);
        [vec![T::ZERO; n], vec![T::ZERO; n], vec![T::ZERO; n]]
    }

    /// Steps with the widest vector instructions the CPU has ([`simd_width`]).
    fn advance_dispatch(&mut self, n: u32) {
        #[cfg(target_arch = "x86_64")]
        match simd_width() {
            // SAFETY: simd_width checked that the CPU has these features.
            SimdWidth::Avx512 => return unsafe { self.advance_avx512(n) },
            // SAFETY: as above.
            SimdWidth::Avx2 => return unsafe { self.advance_avx2(n) },
            SimdWidth::Baseline => {}
        }
        self.advance_portable(n);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512bw,avx512dq,avx2,fma")]
    unsafe fn advance_avx512(&mut self, n: u32) {
        self.advance_portable(n);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn advance_avx2(&mut self, n: u32) {
        self.advance_portable(n);
    }

    /// `n` steps; on the one-pass schedule the last one also adds up the potential
    /// energy at its positions, for the observation that usually follows.
    #[inline(always)]
    fn advance_portable(&mut self, n: u32) {
        for i in 0..n {
            match self.schedule {
                Schedule::Rows => {
                    let last = i + 1 == n;
                    self.step_rows(last, !last && self.can_drift_ahead());
                }
                Schedule::Passes => self.step_in_passes(),
            }
        }
        debug_assert!(!self.drifted, "observers read the state as of a whole step");
    }

    /// Whether the next step may end with the following step's first half kick and drift
    /// (the rows' `drift_next`): both steps in one stage (none begins between them), no
    /// grips (their displacement moves with the step) and no projectile (its contact
    /// reads the state before the drift).
    fn can_drift_ahead(&self) -> bool {
        let stages = &self.sample.stages;
        let (k, stage) = stages.of_step(self.step + 1);
        stages.of_step(self.step + 2).0 == k
            && stage.tension.is_none()
            && stage.projectile.is_none()
            && self.disc.is_none()
    }

    /// One step (stages 1-5 of [`crate::engine`]) in one pass over the rows, each block of
    /// rows on its own thread.
    /// With `energy`, the step also adds up the potential energy at the new positions
    /// (kept for [`Engine::observe`] at this step); with `drift_next`, each row ends with
    /// the next step's first half kick and drift ([`Shared::drift_next`]).
    #[inline(always)]
    fn step_rows(&mut self, energy: bool, drift_next: bool) {
        self.begin_stage();
        self.contact_forces();
        let (outs, work) = {
            let mut sh = shared(
                self.sample,
                self.step,
                (&self.row_runs, &self.full_rows),
                &self.bonds,
                &self.class_kinds,
                (self.grip_u0.as_deref(), &self.damping, &self.contact),
                [self.half_dt_over_m, self.dt],
            );
            (sh.energy, sh.drifted, sh.drift_next) = (energy, self.drifted, drift_next);
            let work = self.load_work(&sh);
            // The halos first, from the state at the start of the step (read only): a
            // row each, on this thread.
            let halos: Vec<Halo<T>> = match &self.pool {
                Some(_) => {
                    let uvf = [
                        [&self.ux[..], &self.uy[..]],
                        [&self.vx[..], &self.vy[..]],
                        [&self.fx[..], &self.fy[..]],
                    ];
                    self.blocks[1..]
                        .iter()
                        .zip(self.scratch[1..].iter_mut())
                        .map(|(rows, s)| halo(&sh, rows.start, uvf, &self.limit, s))
                        .collect()
                }
                None => Vec::new(),
            };
            let blocks = split_blocks(
                &self.blocks,
                &sh,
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
                drift_next.then_some(&mut self.rings[..]),
            );
            let outs = match &self.pool {
                Some(pool) => step_on_threads(pool, &sh, blocks, &halos, &mut self.scratch),
                // One block, stepped right here: a closure would not inherit the caller's
                // vector target features.
                None => {
                    let mut outs = Vec::with_capacity(1);
                    for (mut blk, s) in blocks.into_iter().zip(self.scratch.iter_mut()) {
                        outs.push(step_block(&sh, &mut blk, None, None, s));
                    }
                    outs
                }
            };
            (outs, work)
        };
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
        self.sums = energy.then(|| {
            let e = outs
                .iter()
                .flat_map(|o| &o.energies)
                .fold(0.0, |e, s| e + s);
            let sq = add_rows(outs.iter().flat_map(|o| &o.squares));
            (self.step, e, sq)
        });
    }
}

/// Steps `blocks` (two or more, with the `halos` of all but the first): the first on
/// this thread, each other one as a task of `pool` (one thread fewer than blocks, so no
/// thread waits on a core another needs); their results in block order.
fn step_on_threads<T: Real>(
    pool: &rayon::ThreadPool,
    sh: &Shared<T>,
    blocks: Vec<Block<'_, T>>,
    halos: &[Halo<T>],
    scratch: &mut [[Vec<T>; 3]],
) -> Vec<BlockOut<T>> {
    let mut outs: Vec<Option<BlockOut<T>>> = blocks.iter().map(|_| None).collect();
    let mut work = blocks
        .into_iter()
        .zip(scratch)
        .zip(outs.iter_mut())
        .enumerate();
    let (_, ((mut first, s0), o0)) = work.next().expect("a block");
    pool.in_place_scope(|scope| {
        for (b, ((mut blk, s), o)) in work {
            scope.spawn(move |_| {
                let own = Some(&halos[b - 1]);
                *o = Some(step_block_simd(sh, &mut blk, own, halos.get(b), s));
            });
        }
        *o0 = Some(step_block_simd(sh, &mut first, None, halos.first(), s0));
    });
    outs.into_iter()
        .map(|o| o.expect("every block is stepped"))
        .collect()
}

/// `v` with every page written: a zeroed allocation is mapped lazily, and its page
/// faults would fall in the first step (and on both threads at once), not in the setup.
fn touched<T: Real>(mut v: Vec<T>) -> Vec<T> {
    for x in v.iter_mut().step_by(512) {
        *x = std::hint::black_box(*x);
    }
    v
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
fn shared<'a, T: Real>(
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
        wide: cfg!(target_arch = "x86_64") && simd_width() == SimdWidth::Avx512,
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

impl<T: Real> Engine for CpuEngine<'_, T> {
    fn info(&self) -> EngineInfo {
        EngineInfo {
            engine: "cpu".into(),
            precision: T::NAME.into(),
            adapter: None,
            threads: self.threads(),
        }
    }

    fn step(&self) -> u32 {
        self.step
    }

    fn advance(&mut self, n: u32) -> Result<()> {
        self.advance_dispatch(n);
        Ok(())
    }

    fn observe(&mut self) -> Result<Observation> {
        if let Some(n) = self.through {
            return Err(through_error(n));
        }
        let m = self.sample.material.mass;
        let (potential, [v_sq, u_sq]) = match self.sums {
            Some((s, e, sq)) if s == self.step => (e, sq),
            _ => (self.potential_energy(), self.squares()),
        };
        let kinetic = 0.5 * m * v_sq;
        if !kinetic.is_finite() || !u_sq.is_finite() {
            return Err(Error::NonFinite {
                step: self.step,
                last_finite: self.last_finite_step,
            });
        }
        self.last_finite_step = self.step;
        let disc = self.disc_and_projectile();
        let (disc_k, disc_e) = disc.map_or((0.0, 0.0), |(d, p)| (p.kinetic(d.v), d.energy));
        Ok(Observation {
            step: self.step,
            broken: self.broken,
            kinetic: kinetic + disc_k,
            potential: disc_e + potential,
            external_work: self.external_work,
            stress: self
                .sample
                .stages
                .of_step(self.step)
                .1
                .tension
                .as_ref()
                .map_or(0.0, |t| self.pull / (2.0 * t.area)),
            projectile: disc.map(|(d, _)| d.observed()),
            sphere: None,
        })
    }

    fn break_steps(&mut self) -> Result<Vec<u32>> {
        Ok(self.break_step.clone())
    }

    fn state(&mut self) -> Result<State> {
        let w = |v: &[T]| v.iter().map(|x| x.to_f64()).collect();
        Ok(State {
            ux: w(&self.ux),
            uy: w(&self.uy),
            vx: w(&self.vx),
            vy: w(&self.vy),
        })
    }
}
