//! The run driver of both engines: the observation cadence, frames for pictures and
//! exports, and the run's record.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::{Engine, RunRecord, State};
use crate::error::{Error, Result};
use crate::sample::Sample;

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

/// A request to stop, shared between threads (e.g. set by a Ctrl-C handler). Runs whose
/// progress callback calls [`Stop::check`] end at their next observation with
/// [`Error::Interrupted`]; a study starts no run after it.
#[derive(Clone, Debug, Default)]
pub struct Stop(Arc<AtomicBool>);

impl Stop {
    /// A stop not yet requested.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every holder to stop.
    pub fn request(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether a stop was asked for.
    pub fn requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// `Err(Error::Interrupted)` once a stop was asked for.
    pub fn check(&self) -> Result<()> {
        if self.requested() {
            Err(Error::Interrupted)
        } else {
            Ok(())
        }
    }
}

/// The steps a run of `steps` steps is observed at: 0, every `every` steps, and the last.
pub fn observation_steps(steps: u32, every: u32) -> Vec<u32> {
    let mut at: Vec<u32> = (0..steps).step_by(every.max(1) as usize).collect();
    at.push(steps);
    at
}

/// Runs `sample` to the end on `engine`, observed at [`observation_steps`].
/// `progress` gets the number of steps done as the run goes; an error from it ends the run
/// with that error (how a [`Stop`] takes effect).
pub fn run_to_end(
    engine: &mut dyn Engine,
    sample: &Sample,
    progress: &mut dyn FnMut(u32) -> Result<()>,
) -> Result<RunRecord> {
    run_with_frames(engine, sample, &[], &mut |_| Ok(()), progress)
}

/// [`run_to_end`], also stopping at each step of `frames` (sorted, within the run) to hand
/// its [`Frame`] to `on_frame`. Observations keep their cadence; between frames they are
/// taken with [`Engine::advance_observing`], so an engine that reads them back in blocks
/// does so. The record's wall time leaves out the time spent in `on_frame`.
pub fn run_with_frames(
    engine: &mut dyn Engine,
    sample: &Sample,
    frames: &[u32],
    on_frame: &mut dyn FnMut(Frame) -> Result<()>,
    progress: &mut dyn FnMut(u32) -> Result<()>,
) -> Result<RunRecord> {
    let start = Instant::now();
    let mut outside = Duration::ZERO;
    let schedule = observation_steps(sample.steps, sample.observe_every);
    let mut frames = frames
        .iter()
        .copied()
        .filter(|&f| f <= sample.steps)
        .peekable();
    let mut observations = Vec::with_capacity(schedule.len());
    let mut done = 0;
    loop {
        let next_frame = frames.peek().copied();
        let end = match next_frame {
            Some(f) => schedule.partition_point(|&t| t <= f),
            None => schedule.len(),
        };
        observations.extend(engine.advance_observing(&schedule[done..end], progress)?);
        done = end;
        let Some(f) = next_frame else { break };
        if engine.step() < f {
            engine.advance(f - engine.step())?;
            progress(f)?;
        }
        while frames.peek() == Some(&f) {
            frames.next();
            let frame = Frame {
                step: f,
                state: engine.state()?,
                break_steps: engine.break_steps()?,
            };
            let t = Instant::now();
            on_frame(frame)?;
            outside += t.elapsed();
        }
    }
    let break_steps = engine.break_steps()?;
    Ok(RunRecord {
        info: engine.info(),
        observations,
        break_steps,
        wall_seconds: (start.elapsed() - outside).as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn observed_at_zero_every_and_the_last_step() {
        assert_eq!(observation_steps(25, 10), vec![0, 10, 20, 25]);
        assert_eq!(observation_steps(20, 10), vec![0, 10, 20]);
        assert_eq!(observation_steps(3, 10), vec![0, 3]);
    }
}
