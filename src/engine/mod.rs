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
//! bond is one `u32`: [`INTACT`], [`PREBROKEN`] (0), or the step at which it broke (>= 1)
//! (see [`crate::model::breaks`]).
//!
//! One driver ([`run_with_frames`]) runs either engine: the observation cadence, frames,
//! and block read-back where the engine has it ([`Engine::advance_observing`]).

pub mod contact;
pub mod cpu;
mod driver;
pub mod fcc;
pub mod gpu;
pub mod tension;

use serde::Serialize;

use crate::error::{Error, Result};
pub use crate::model::breaks::{first_break_step, INTACT, PREBROKEN};
use crate::model::BrokenCounts;
use crate::sample::Sample;
pub use driver::{observation_steps, run_to_end, run_with_frames, Frame, Stop};

/// Which engine ran, for outputs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EngineInfo {
    /// `"cpu"` or `"gpu"`.
    pub engine: String,
    /// `"f32"` or `"f64"`.
    pub precision: String,
    /// GPU adapter name, if any.
    pub adapter: Option<String>,
    /// CPU threads stepping the run (1 for the GPU engine, whose host side is one thread).
    pub threads: usize,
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
    /// Advances to each step of `at` in turn (ascending, none before the current step) and
    /// observes there; `progress` gets the step after each stretch of work. Engines that
    /// read observations back in blocks (the GPU's) override it.
    fn advance_observing(
        &mut self,
        at: &[u32],
        progress: &mut dyn FnMut(u32) -> Result<()>,
    ) -> Result<Vec<Observation>> {
        let mut out = Vec::with_capacity(at.len());
        for &t in at {
            let now = self.step();
            if t < now {
                return Err(Error::Other(format!(
                    "observation at step {t} requested at step {now}"
                )));
            }
            self.advance(t - now)?;
            out.push(self.observe()?);
            progress(t)?;
        }
        Ok(out)
    }
    /// Break state of every bond (see [`INTACT`], [`PREBROKEN`]).
    fn break_steps(&mut self) -> Result<Vec<u32>>;
    /// Displacements and velocities.
    fn state(&mut self) -> Result<State>;
}

/// One observation of a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Observation {
    /// Step index (time = step * dt).
    pub step: u32,
    /// Bonds broken during the run so far.
    pub broken: BrokenCounts,
    /// Kinetic energy, J.
    pub kinetic: f64,
    /// Potential energy of all bonds, J.
    pub potential: f64,
    /// Work done by the external force (and a tension test's grips) so far, J.
    pub external_work: f64,
    /// A tension test's stress (the grips' mean pull over the cross-section), Pa; 0
    /// without one.
    pub stress: f64,
    /// A projectile's centre (x, y, m), velocity (m/s) and the contact force on it (N):
    /// `[x, y, vx, vy, fx, fy]`; none without one.
    pub projectile: Option<[f64; 6]>,
    /// An fcc run's sphere: `[x, y, z, vx, vy, vz, fx, fy, fz]` (m, m/s, N); none without
    /// one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sphere: Option<[f64; 9]>,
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

/// Initial break state of `sample`'s bonds: [`PREBROKEN`] or [`INTACT`].
pub fn initial_break_steps(sample: &Sample) -> Vec<u32> {
    crate::model::breaks::initial_states(&sample.microstructure.prebroken)
}
