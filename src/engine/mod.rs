//! Engines: executors of the time step of MODEL.md section 4.
//!
//! Every engine runs the same step, in this order, from rest in the undeformed lattice:
//!
//! 1. **half kick**: `v += (dt / 2m) f(t_n)`;
//! 2. **drift**: `u += dt v`;
//! 3. **break check**: every intact bond longer than its `rc` at the new positions breaks,
//!    irreversibly, and records the step `n + 1`;
//! 4. **forces** at the new positions (bond law of [`crate::model::bond_law`], external force
//!    at `t_{n+1}`);
//! 5. **half kick**: `v += (dt / 2m) f(t_{n+1})`.
//!
//! Positions are stored as displacements `u` from the lattice sites. The break state of a
//! bond is one `u32`: [`INTACT`], [`PREBROKEN`] (0), or the step at which it broke (>= 1).

pub mod cpu;
pub mod gpu;
pub mod stability;

use std::time::Instant;

use serde::Serialize;

use crate::error::Result;
use crate::observers::Observation;
use crate::sample::Sample;

/// Break state of a bond that has not broken.
pub const INTACT: u32 = u32::MAX;
/// Break state of a bond broken before the run.
pub const PREBROKEN: u32 = 0;

/// Which engine ran, for outputs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EngineInfo {
    /// `"cpu"` or `"gpu"`.
    pub engine: String,
    /// `"f32"` or `"f64"`.
    pub precision: String,
    /// GPU adapter name, if any.
    pub adapter: Option<String>,
}

/// Displacements and velocities of every particle, widened to f64.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct State {
    /// Displacement, m.
    pub ux: Vec<f64>,
    /// Displacement, m.
    pub uy: Vec<f64>,
    /// Velocity, m/s.
    pub vx: Vec<f64>,
    /// Velocity, m/s.
    pub vy: Vec<f64>,
}

/// A running simulation of one sample.
pub trait Engine {
    /// Engine name, precision and adapter.
    fn info(&self) -> EngineInfo;
    /// Steps done so far.
    fn step(&self) -> u32;
    /// Advances `n` steps.
    fn advance(&mut self, n: u32) -> Result<()>;
    /// Counts and energies at the current step; an error if the state went non-finite.
    fn observe(&mut self) -> Result<Observation>;
    /// Break state of every bond (see [`INTACT`], [`PREBROKEN`]).
    fn break_steps(&mut self) -> Result<Vec<u32>>;
    /// Displacements and velocities.
    fn state(&mut self) -> Result<State>;
}

/// What a finished run produced.
#[derive(Clone, Debug)]
pub struct RunRecord {
    /// Engine that ran it.
    pub info: EngineInfo,
    /// Observations at step 0 and every `observe_every` steps, and at the last step.
    pub observations: Vec<Observation>,
    /// Final break state of every bond.
    pub break_steps: Vec<u32>,
    /// Wall time of the stepping, s.
    pub wall_seconds: f64,
}

/// Runs `sample` to the end on `engine`, observing every `observe_every` steps.
/// `progress` is called with the number of steps done after each chunk.
pub fn run_to_end(
    engine: &mut dyn Engine,
    sample: &Sample,
    progress: &mut dyn FnMut(u32),
) -> Result<RunRecord> {
    run_with_frames(engine, sample, &[], &mut |_| Ok(()), progress)
}

/// The state of a run at a chosen step, for pictures and exports.
#[derive(Clone, Debug)]
pub struct Frame {
    /// Step index.
    pub step: u32,
    /// Displacements and velocities.
    pub state: State,
    /// Break state of every bond at this step.
    pub break_steps: Vec<u32>,
}

/// [`run_to_end`], also stopping at each step of `frames` (sorted, within the run) to hand
/// its [`Frame`] to `on_frame`. Observations keep their cadence.
pub fn run_with_frames(
    engine: &mut dyn Engine,
    sample: &Sample,
    frames: &[u32],
    on_frame: &mut dyn FnMut(Frame) -> Result<()>,
    progress: &mut dyn FnMut(u32),
) -> Result<RunRecord> {
    let start = Instant::now();
    // Time spent in `on_frame` (pictures, exports) is not the engine's.
    let mut outside = std::time::Duration::ZERO;
    let mut on_frame = |f: Frame| {
        let t = Instant::now();
        let r = on_frame(f);
        outside += t.elapsed();
        r
    };
    let mut observations = vec![engine.observe()?];
    let mut frames = frames
        .iter()
        .copied()
        .filter(|&f| f <= sample.steps)
        .peekable();
    while frames.peek() == Some(&0) {
        frames.next();
        on_frame(Frame {
            step: 0,
            state: engine.state()?,
            break_steps: engine.break_steps()?,
        })?;
    }
    while engine.step() < sample.steps {
        let step = engine.step();
        let next_obs = (step / sample.observe_every + 1) * sample.observe_every;
        let mut target = next_obs.min(sample.steps);
        if let Some(&f) = frames.peek() {
            target = target.min(f);
        }
        engine.advance(target - step)?;
        let now = engine.step();
        if now.is_multiple_of(sample.observe_every) || now == sample.steps {
            observations.push(engine.observe()?);
        }
        while frames.peek() == Some(&now) {
            frames.next();
            on_frame(Frame {
                step: now,
                state: engine.state()?,
                break_steps: engine.break_steps()?,
            })?;
        }
        progress(now);
    }
    let break_steps = engine.break_steps()?;
    let wall_seconds = (start.elapsed() - outside).as_secs_f64();
    Ok(RunRecord {
        info: engine.info(),
        observations,
        break_steps,
        wall_seconds,
    })
}

/// Initial break state: [`PREBROKEN`] for pre-broken bonds, [`INTACT`] otherwise.
pub fn initial_break_steps(sample: &Sample) -> Vec<u32> {
    sample
        .microstructure
        .prebroken
        .iter()
        .map(|&b| if b { PREBROKEN } else { INTACT })
        .collect()
}

/// First step at which a bond broke during the run, if any.
pub fn first_break_step(break_steps: &[u32]) -> Option<u32> {
    break_steps
        .iter()
        .copied()
        .filter(|&s| s != INTACT && s != PREBROKEN)
        .min()
}
