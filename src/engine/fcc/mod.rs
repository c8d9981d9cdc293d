//! The CPU engine on the FCC lattice (MODEL.md section 9): the step of MODEL.md section 4
//! in three components, in precision `T`, with the 2D engine's bond law, break rule and
//! step order ([`crate::model::bond_law`], [`crate::model::breaks`], [`crate::engine`]).
//!
//! Two implementations of one step, equal to the bit: [`reference`], written plainly in
//! three passes (the definition, and what a GPU kernel follows), and [`fused`], one
//! vectorised pass per step over rows of particles. [`FccEngine`] runs the fused one where
//! it applies (every bond class with the same stiffness, as the fcc samples have today).

mod drive;
pub mod fused;
pub mod observation;
pub mod reference;
mod sphere;

use crate::engine::{EngineInfo, Observation};
use crate::error::{Error, Result};
use crate::model::{BrokenCounts, ClassKind};
use crate::real::Real;
use crate::sample_fcc::FccSample;

pub use fused::FccFused;
pub use reference::FccReference;

/// Items per parallel chunk (fixed, so the chunks do not depend on the thread count).
const CHUNK: usize = 2048;

/// A running FCC simulation, on the fused step where it applies, else the reference one.
pub enum FccEngine<'s, T: Real> {
    /// The three-pass reference step (each boxed: both are a few hundred bytes).
    Reference(Box<FccReference<'s, T>>),
    /// The one-pass vectorised step.
    Fused(Box<FccFused<'s, T>>),
}

/// Calls `$body` with `$e` bound to whichever step runs.
macro_rules! either {
    ($self:expr, $e:ident => $body:expr) => {
        match $self {
            FccEngine::Reference($e) => $body,
            FccEngine::Fused($e) => $body,
        }
    };
}

impl<'s, T: Real> FccEngine<'s, T> {
    /// An engine at rest in the undeformed lattice of `sample`, on one thread (panics if
    /// the OS cannot start one).
    pub fn new(sample: &'s FccSample) -> Self {
        Self::with_threads(sample, 1).expect("a thread starts")
    }

    /// [`FccEngine::new`] on `threads` threads (the same run for any number), on the fused
    /// step where [`FccFused::applies`], else on the reference one.
    pub fn with_threads(sample: &'s FccSample, threads: usize) -> Result<Self> {
        Ok(if FccFused::<T>::applies(sample) {
            FccEngine::Fused(Box::new(FccFused::with_threads(sample, threads)?))
        } else {
            FccEngine::Reference(Box::new(FccReference::with_threads(sample, threads)?))
        })
    }

    /// The reference step, whatever the sample (for comparisons and benchmarks).
    pub fn reference(sample: &'s FccSample, threads: usize) -> Result<Self> {
        Ok(FccEngine::Reference(Box::new(FccReference::with_threads(
            sample, threads,
        )?)))
    }

    /// `"reference"` or `"fused"`.
    pub fn step_kind(&self) -> &'static str {
        match self {
            FccEngine::Reference(_) => "reference",
            FccEngine::Fused(_) => "fused",
        }
    }

    /// Engine name, precision and threads.
    pub fn info(&self) -> EngineInfo {
        either!(self, e => e.info())
    }

    /// Steps done so far.
    pub fn step(&self) -> u32 {
        either!(self, e => e.step())
    }

    /// Advances `n` steps (on the engine's threads, which flush subnormal numbers).
    pub fn advance(&mut self, n: u32) {
        either!(self, e => e.advance(n))
    }

    /// Counts and energies at the current step; an error if the state went non-finite.
    pub fn observe(&self) -> Result<Observation> {
        either!(self, e => e.observe())
    }

    /// Break state of every bond, in the lattice's bond order.
    pub fn break_steps(&self) -> &[u32] {
        either!(self, e => e.break_steps())
    }

    /// Displacement of every particle, m.
    pub fn displacements(&self) -> Vec<[f64; 3]> {
        either!(self, e => e.displacements())
    }

    /// Velocity of every particle, m/s.
    pub fn velocities(&self) -> Vec<[f64; 3]> {
        either!(self, e => e.velocities())
    }

    /// Adds `dv` (m/s) to the velocity of each of `particles` (an initial condition; it is
    /// not counted as external work).
    pub fn kick(&mut self, particles: &[usize], dv: [f64; 3]) {
        either!(self, e => e.kick(particles, dv))
    }
}

/// What a run driver needs of an FCC engine, on the CPU ([`FccEngine`]) or the GPU
/// ([`crate::engine::gpu::fcc::GpuFccEngine`]); the GPU's calls can fail, so all return
/// results.
pub trait FccStepping {
    /// Engine name, precision, adapter and threads.
    fn info(&self) -> EngineInfo;
    /// Steps done so far.
    fn step(&self) -> u32;
    /// Advances `n` steps.
    fn advance(&mut self, n: u32) -> Result<()>;
    /// Counts and energies at the current step.
    fn observe(&mut self) -> Result<Observation>;
    /// Break state of every bond, in the lattice's bond order.
    fn break_steps(&mut self) -> Result<Vec<u32>>;
    /// Displacement of every particle, m.
    fn displacements(&mut self) -> Result<Vec<[f64; 3]>>;
    /// Velocity of every particle, m/s.
    fn velocities(&mut self) -> Result<Vec<[f64; 3]>>;
}

impl<T: Real> FccStepping for FccEngine<'_, T> {
    fn info(&self) -> EngineInfo {
        FccEngine::info(self)
    }
    fn step(&self) -> u32 {
        FccEngine::step(self)
    }
    fn advance(&mut self, n: u32) -> Result<()> {
        FccEngine::advance(self, n);
        Ok(())
    }
    fn observe(&mut self) -> Result<Observation> {
        FccEngine::observe(self)
    }
    fn break_steps(&mut self) -> Result<Vec<u32>> {
        Ok(FccEngine::break_steps(self).to_vec())
    }
    fn displacements(&mut self) -> Result<Vec<[f64; 3]>> {
        Ok(FccEngine::displacements(self))
    }
    fn velocities(&mut self) -> Result<Vec<[f64; 3]>> {
        Ok(FccEngine::velocities(self))
    }
}

/// What a CPU FCC engine in precision `T` on `pool` reports.
fn cpu_info<T: Real>(pool: &rayon::ThreadPool) -> EngineInfo {
    EngineInfo {
        engine: "cpu".into(),
        precision: T::NAME.into(),
        adapter: None,
        threads: pool.current_num_threads(),
    }
}

/// The threads of an engine, each flushing subnormal numbers ([`flush_subnormals`]).
fn engine_pool(threads: usize) -> Result<rayon::ThreadPool> {
    let n = threads.max(1);
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .start_handler(|_| flush_subnormals())
        .build()
        .map_err(|err| Error::Other(format!("could not start {n} threads: {err}")))
}

/// Sets the calling thread to flush subnormal numbers to zero (x86 FTZ and DAZ; on
/// aarch64 FPCR.FZ, which flushes subnormal inputs and results alike). Ahead of a wave
/// front the displacements decay through the subnormal range (below 1.2e-38 in f32),
/// where x86 arithmetic is tens of times slower; flushed they are 0, which no observable
/// notices. Every thread of an engine's pool sets it at its start, so any thread count
/// gives the same numbers. Elsewhere (no such bits) nothing changes.
fn flush_subnormals() {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: the MXCSR bits FTZ (15) and DAZ (6) change only how this thread rounds tiny
    // results; SSE2 is part of x86_64.
    #[allow(deprecated)]
    unsafe {
        use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
        _mm_setcsr(_mm_getcsr() | 0x8040);
    }
    #[cfg(target_arch = "aarch64")]
    // SAFETY: FPCR bit 24 (FZ) changes only how this thread's floating-point operations
    // treat subnormal numbers.
    unsafe {
        let fpcr: u64;
        std::arch::asm!("mrs {}, fpcr", out(reg) fpcr);
        std::arch::asm!("msr fpcr, {}", in(reg) fpcr | (1 << 24));
    }
}

/// Tallies one broken bond (orientation 3, between layers, counts in total and kind only).
fn count(n: &mut BrokenCounts, kind: ClassKind, orientation: u8) {
    if orientation < 3 {
        n.add(kind, orientation as usize);
    } else {
        n.total += 1;
        match kind {
            ClassKind::Matrix => n.matrix += 1,
            ClassKind::Boundary => n.gb += 1,
        }
    }
}
