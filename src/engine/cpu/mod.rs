//! The CPU engine: the step of [`crate::engine`] over structure-of-arrays state, in f32 or
//! f64, in one pass over the rows per step (`cpu/step.rs`, `cpu/rows.rs`), or per several
//! steps where nothing happens between them (`cpu/wavefront.rs`); rows that span the lattice
//! step in AVX-512 or AVX2 registers where the CPU has them (`cpu/wide/`), on one thread
//! or several (`cpu/blocks.rs`, with boundaries that follow the measured work:
//! `cpu/balance.rs`). The last step of each `advance` also adds up the
//! potential energy, `|v|^2` and `|u|^2` for the observation that follows, in the same
//! pass (else `cpu/energy.rs` does), as ordered partial sums: per run or row, then in
//! order.

/// The [`rows::Shared`] inputs of the step after `$step` ([`step::shared`]), from the
/// engine's fields (borrowed one by one, so the arrays stay free to borrow mutably).
macro_rules! shared_of {
    ($e:ident, $step:expr) => {
        super::step::shared(
            $e.sample,
            $step,
            (&$e.row_runs, &$e.full_rows),
            &$e.bonds,
            &$e.class_kinds,
            ($e.grip_u0.as_deref(), &$e.damping, &$e.contact),
            [$e.half_dt_over_m, $e.dt],
        )
    };
}

/// The engine's `[u, v, f]` arrays (x and y each), read only, as the halos read them.
macro_rules! uvf_of {
    ($e:ident) => {
        [
            [&$e.ux[..], &$e.uy[..]],
            [&$e.vx[..], &$e.vy[..]],
            [&$e.fx[..], &$e.fy[..]],
        ]
    };
}

/// The engine's blocks of rows ([`blocks::split_blocks`]) for a step sharing `$sh`, with
/// the blocks' rings of forces if `$rings`.
macro_rules! blocks_of {
    ($e:ident, $sh:expr, $rings:expr) => {
        super::blocks::split_blocks(
            &$e.blocks,
            $sh,
            [
                &mut $e.ux, &mut $e.uy, &mut $e.vx, &mut $e.vy, &mut $e.fx, &mut $e.fy,
            ],
            &mut $e.limit,
            &mut $e.break_step,
            $rings.then_some(&mut $e.rings[..]),
        )
    };
}

mod balance;
mod blocks;
mod breaks;
mod energy;
mod forces;
mod grips;
mod lines;
mod loads;
mod passes;
mod row_kicks;
mod row_runs;
mod rows;
mod runs;
mod setup;
mod simd;
mod step;
mod wavefront;
#[cfg(target_arch = "x86_64")]
mod wide;

use std::ops::Range;
use std::sync::Arc;

use self::grips::Damping;
use self::lines::Lines;
use self::row_runs::{full_rows, runs_by_row};
use self::rows::BondArrays;

pub(crate) use self::simd::simd_dispatch;
pub use self::simd::{simd_width, SimdWidth};
use crate::engine::contact::{initial_work, through_error, Disc};
use crate::engine::tension::initial_velocities;
use crate::engine::{Engine, EngineInfo, Observation, State};
use crate::error::{Error, Result};
use crate::model::{BrokenCounts, ClassKind};
use crate::real::Real;
use crate::sample::Sample;

/// Samples of at least this many particles step several steps a pass
/// ([`Schedule::Wavefront`]): below it their state stays in the core's caches from one
/// step to the next, and a pass of one step was up to 5% faster (bench/RESULTS.md).
pub const WAVEFRONT_FROM_PARTICLES: usize = 100_000;

/// On several threads, the fewest rows a block has for several steps a pass: each pass
/// first makes its later steps' halos on one thread, which cost 13% on two threads of
/// 158 rows each (1e5 particles) and paid on 500 (bench/RESULTS.md).
pub const WAVEFRONT_ROWS_PER_BLOCK: usize = 400;

pub use self::balance::Balance;
pub use self::wavefront::PASS_STEPS;

impl Schedule {
    /// The schedule a new engine steps `sample` with on `threads` threads.
    pub fn default_for(sample: &Sample, threads: usize) -> Schedule {
        let l = &sample.lattice;
        let rows = l.ny / threads.max(1);
        if l.n_particles() >= WAVEFRONT_FROM_PARTICLES
            && (threads <= 1 || rows >= WAVEFRONT_ROWS_PER_BLOCK)
        {
            Schedule::Wavefront(PASS_STEPS)
        } else {
            Schedule::Rows
        }
    }
}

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

/// How the CPU engine's step visits the arrays; all give bitwise the same results.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Schedule {
    /// One pass over the rows per up to this many steps (at least 2) where nothing
    /// happens between them, else per step (`cpu/wavefront.rs`): the default from
    /// [`WAVEFRONT_FROM_PARTICLES`] particles on (and [`WAVEFRONT_ROWS_PER_BLOCK`] rows
    /// a thread), with [`PASS_STEPS`].
    Wavefront(usize),
    /// One pass over the rows per step (`cpu/rows.rs`): the default below.
    Rows,
    /// A pass over whole arrays per stage: the engine's step before the one-pass schedule,
    /// kept as the baseline of `brittle bench`. One thread.
    Passes,
}

/// CPU engine state for one sample.
pub struct CpuEngine<'s, T: Real> {
    sample: &'s Sample,
    step: u32,
    ux: Lines<T>,
    uy: Lines<T>,
    vx: Lines<T>,
    vy: Lines<T>,
    fx: Lines<T>,
    fy: Lines<T>,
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
    /// Whether row `j`'s runs span it (the vector row kernel's rows).
    full_rows: Vec<bool>,
    schedule: Schedule,
    /// The row blocks, one per thread, and a pair of scratch rows for each.
    blocks: Vec<Range<usize>>,
    /// Where the blocks split from pass to pass.
    balancer: balance::Balancer,
    scratch: Vec<[Vec<T>; 3]>,
    /// Each block's ring of forces, x and y, two slots of `forces::ring_slot` values each.
    rings: Vec<[Lines<T>; 2]>,
    /// Each block's rings for the steps after the first of a pass that makes several
    /// (`cpu/wavefront.rs`), made as passes first need them.
    pass_rings: Vec<Vec<[Lines<T>; 2]>>,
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
    /// [`Engine::advance`] only: see [`rows::Shared::drift_next`]).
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
        let zeros = Lines::zeros(n);
        // A tension test starts from the affine velocity field.
        let (vx, vy) = initial_velocities(sample);
        let (vx, vy) = (Lines::from_slice(&vx), Lines::from_slice(&vy));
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
            schedule: Schedule::default_for(sample, 1),
            blocks: std::iter::once(0..l.ny).collect(),
            balancer: balance::Balancer::new(Balance::Measured),
            scratch: vec![Self::scratch_rows(sample)],
            rings: vec![Self::ring(sample)],
            pass_rings: vec![Vec::new()],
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
            e.pass_rings = (0..n).map(|_| Vec::new()).collect();
            e.pool = Some(Arc::new(pool));
            e.schedule = Schedule::default_for(sample, n);
        }
        Ok(e)
    }

    /// The same engine stepping with `schedule` on one thread (for benchmarks and the
    /// test that the schedules agree bit for bit).
    pub fn with_schedule(sample: &'s Sample, schedule: Schedule) -> Self {
        Self::new(sample).scheduled(schedule)
    }

    /// This engine stepping with `schedule` (on its threads, but [`Schedule::Passes`] on
    /// one).
    pub fn scheduled(self, schedule: Schedule) -> Self {
        CpuEngine { schedule, ..self }
    }

    /// This engine placing its blocks of rows by `balance` (on several threads; results
    /// are the same whatever it is).
    pub fn balanced(self, balance: Balance) -> Self {
        CpuEngine {
            balancer: balance::Balancer::new(balance),
            ..self
        }
    }

    /// The blocks of the next pass, from this pass's `seconds` for each block (none for
    /// one block on the calling thread, which stays).
    fn rebalance(&mut self, seconds: &[f64]) {
        if seconds.is_empty() {
            return;
        }
        if let Some(blocks) = self.balancer.next(&self.blocks, seconds) {
            self.blocks = blocks;
        }
    }

    /// The blocks of rows the next pass steps, one per thread, in row order.
    pub fn blocks(&self) -> &[Range<usize>] {
        &self.blocks
    }

    /// Threads it steps on.
    pub fn threads(&self) -> usize {
        self.blocks.len()
    }

    fn ring(sample: &Sample) -> [Lines<T>; 2] {
        let mut one = forces::rings(sample.lattice.nx, 1);
        one.pop().expect("one ring")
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
        let mut i = 0;
        while i < n {
            let k = match self.schedule {
                Schedule::Wavefront(most) => self.pass_steps(most, n - i),
                _ => 1,
            };
            // The pass's last step: the advance's last, or one that may drift ahead.
            let last = i + k as u32 == n;
            let drift = !last && self.can_drift_ahead_at(self.step + k as u32 - 1);
            match self.schedule {
                _ if k > 1 => self.step_pass(k, last, drift),
                Schedule::Wavefront(_) | Schedule::Rows => self.step_rows(last, drift),
                Schedule::Passes => self.step_in_passes(),
            }
            i += k as u32;
        }
        debug_assert!(!self.drifted, "observers read the state as of a whole step");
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
