//! Many independent runs on the CPU, spread over threads.

use crate::config::Precision;
use crate::engine::cpu::CpuEngine;
use crate::engine::{run_to_end, run_with_frames, Engine, Frame, RunRecord};
use crate::error::{Error, Result};
use crate::experiments::workers::map_on_threads;
use crate::sample::Sample;

/// The CPU engine for a sample, in its configured precision.
pub fn cpu_engine(sample: &Sample) -> Box<dyn Engine + Send + '_> {
    match sample.config.precision {
        Precision::F32 => Box::new(CpuEngine::<f32>::new(sample)),
        Precision::F64 => Box::new(CpuEngine::<f64>::new(sample)),
    }
}

/// [`cpu_engine`] on `threads` threads (0 = chosen by the sample's size,
/// [`crate::engine::cpu::threads_for`]); bitwise the same results on any number.
pub fn cpu_engine_threads(sample: &Sample, threads: usize) -> Result<Box<dyn Engine + Send + '_>> {
    let n = crate::engine::cpu::threads_for(sample, threads);
    Ok(match sample.config.precision {
        Precision::F32 => Box::new(CpuEngine::<f32>::with_threads(sample, n)?),
        Precision::F64 => Box::new(CpuEngine::<f64>::with_threads(sample, n)?),
    })
}

/// Runs one sample to the end on the CPU engine in its configured precision.
pub fn run_cpu(sample: &Sample, progress: &mut dyn FnMut(u32) -> Result<()>) -> Result<RunRecord> {
    run_to_end(cpu_engine(sample).as_mut(), sample, progress)
}

/// [`run_cpu`], handing the state at each step of `frames` to `on_frame`.
pub fn run_cpu_frames(
    sample: &Sample,
    frames: &[u32],
    on_frame: &mut dyn FnMut(Frame) -> Result<()>,
    progress: &mut dyn FnMut(u32) -> Result<()>,
) -> Result<RunRecord> {
    run_with_frames(
        cpu_engine(sample).as_mut(),
        sample,
        frames,
        on_frame,
        progress,
    )
}

/// Runs every sample on the CPU with `threads` worker threads (0 = all cores), one run per
/// thread at a time; results come back in input order.
pub fn run_cpu_many(samples: &[Sample], threads: usize) -> Result<Vec<RunRecord>> {
    let threads = crate::resources::worker_threads(threads).0;
    map_on_threads(threads, samples, |s| run_cpu(s, &mut |_| Ok(())))
        .into_iter()
        .collect()
}

/// Opens the GPU for `--engine gpu` or `auto`: `Ok(None)` means run on the CPU (auto with
/// no usable adapter, after a one-line notice on stderr, or auto with precision f64).
/// `--engine gpu` with precision f64 is a config error naming `precision`; with no
/// adapter, an [`Error::Gpu`].
pub fn open_gpu(
    required: bool,
    precision: Precision,
    adapter: Option<&str>,
) -> Result<Option<crate::engine::gpu::Gpu>> {
    if precision != Precision::F32 {
        if required {
            crate::engine::gpu::check_precision(precision)?;
        }
        eprintln!(
            "note: precision {} runs on the CPU engine (the GPU engine is f32 only)",
            precision.name()
        );
        return Ok(None);
    }
    match crate::engine::gpu::Gpu::new(adapter) {
        // `auto` means "faster if there is a GPU": a software adapter (lavapipe) is slower
        // than the CPU engine, so auto takes it only when named with --adapter.
        Ok(g) if !required && adapter.is_none() && g.ctx.adapter.is_software() => {
            eprintln!(
                "note: only a software GPU adapter ({}) was found; running on the faster CPU engine (use --engine gpu to run on it)",
                g.adapter_name()
            );
            Ok(None)
        }
        Ok(g) => Ok(Some(g)),
        // A bad --adapter is the user's mistake, not a missing GPU: never fall back.
        Err(e @ Error::Config { .. }) => Err(e),
        Err(e) if !required => {
            eprintln!("note: no usable GPU ({e}); running on the CPU engine");
            Ok(None)
        }
        Err(e) => Err(e),
    }
}
