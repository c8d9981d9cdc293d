//! One run with all its outputs: the core files plus the optional pictures and exports.

use std::path::Path;

use crate::engine::gpu::{Gpu, GpuEngine};
use crate::engine::{run_with_frames, Engine};
use crate::error::{Error, Result};
use crate::outputs::extras::{Extras, Trajectories};
use crate::outputs::files::clear_run_outputs;
use crate::outputs::files::write_run_with;
use crate::outputs::Summary;
use crate::sample::Sample;

/// Runs `sample` on `engine` and writes every output into `dir`; `summary.json` last.
pub fn run_and_write(
    sample: &Sample,
    engine: &mut dyn Engine,
    extras: &Extras,
    dir: &Path,
    progress: &mut dyn FnMut(u32) -> Result<()>,
) -> Result<Summary> {
    start_dir(dir)?;
    let mut traj = Trajectories::default();
    let record = run_with_frames(
        engine,
        sample,
        &extras.state_steps(),
        &mut |f| extras.on_frame(dir, sample, &f, &mut traj),
        progress,
    )?;
    extras.finish(dir, sample, &record, traj)?;
    write_run_with(dir, sample, &record, extras.bonds)
}

/// [`run_and_write`] on the GPU (observations read back in blocks between frames).
pub fn run_and_write_gpu(
    sample: &Sample,
    gpu: &Gpu,
    extras: &Extras,
    dir: &Path,
    progress: &mut dyn FnMut(u32) -> Result<()>,
) -> Result<Summary> {
    let mut engine = GpuEngine::new(gpu, sample)?;
    run_and_write(sample, &mut engine, extras, dir, progress)
}

fn start_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    clear_run_outputs(dir)
}
