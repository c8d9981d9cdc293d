//! `brittle bench --scaling`: throughput and peak memory against sample size, for the CPU
//! engine on one and several threads and the GPU engine, in one process.

use std::time::Instant;

use crate::config::{Precision, RunConfig};
use crate::engine::gpu::{Gpu, GpuEngine};
use crate::engine::{run_to_end, Engine};
use crate::error::Result;
use crate::experiments::ensemble::cpu_engine_threads;
use crate::sample::Sample;

/// The sample sizes of the scaling table: lattices of about 1e4, 1e5, 1e6 and 4e6
/// particles (square in extent: `ny = nx + 1`).
pub const SIZES: [usize; 4] = [100, 316, 1000, 2000];

/// One row of the scaling table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScalingRow {
    /// Particles in the sample.
    pub particles: usize,
    /// `"cpu"` or `"gpu"`.
    pub engine: String,
    /// Precision.
    pub precision: String,
    /// CPU threads stepping the row's runs (1 for the GPU).
    pub threads: usize,
    /// Runs stepped at once, each on one thread of its own (1: one run at a time, on
    /// `threads` threads).
    pub at_once: usize,
    /// Steps per run.
    pub steps: u32,
    /// Runs (or, with `at_once` > 1, groups of runs) timed one after another: more for
    /// small samples, for a measurable time.
    pub runs: usize,
    /// Wall time of all runs' steps and observations, s (the engine's setup apart).
    pub seconds: f64,
    /// Wall time of setting up the runs' engines (bond arrays, threads, device buffers),
    /// s: serial work that a longer run spreads over more steps.
    pub setup_seconds: f64,
    /// particles * steps * runs * at_once / seconds.
    pub particle_steps_per_second: f64,
    /// Peak resident memory of the process during the row (sample, engine, run), bytes;
    /// null where the OS does not tell.
    pub peak_rss_bytes: Option<u64>,
    /// Peak resident memory above what the process held before the row, per particle of
    /// the runs held at once.
    pub bytes_per_particle: Option<f64>,
}

/// An `nx` x `nx + 1` reference-material sample of `steps` steps.
pub fn sized_sample(nx: usize, precision: Precision, steps: u32) -> Result<Sample> {
    let mut c = RunConfig {
        precision,
        ..RunConfig::default()
    };
    c.lattice.nx = nx;
    c.lattice.ny = nx + 1;
    c.run.steps = steps;
    c.run.observe_every = c.run.observe_every.min(steps);
    Sample::build(&c)
}

/// What to run on in a row.
#[derive(Clone, Copy)]
pub enum Target<'a> {
    /// The CPU engine on this many threads.
    Cpu(usize),
    /// This many runs at once, each on one thread of its own: the work of
    /// [`Target::Cpu`] on as many threads with nothing shared between the threads but the
    /// machine (its cores, caches and memory), so the host's own ceiling for them.
    CpuSideBySide(usize),
    /// The GPU engine (f32).
    Gpu(&'a Gpu),
}

/// Times runs of the `nx` x `nx + 1` sample on `target`: `steps` steps each, repeated
/// until about `work` particle-steps are done; measures the row's peak memory.
pub fn scaling_row(
    nx: usize,
    precision: Precision,
    target: Target,
    steps: u32,
    work: f64,
) -> Result<ScalingRow> {
    let before = memory::reset_peak();
    let sample = sized_sample(nx, precision, steps)?;
    let n = sample.lattice.n_particles();
    let runs = ((work / (n as f64 * steps as f64)).ceil() as usize).max(1);
    let mut threads = 1;
    let (mut seconds, mut setup_seconds) = (0.0, 0.0);
    let at_once = match target {
        Target::CpuSideBySide(c) => c.max(1),
        _ => 1,
    };
    for _ in 0..runs {
        let (setup, stepping, t) = match target {
            Target::CpuSideBySide(_) => side_by_side(&sample, at_once)?,
            Target::Cpu(t) => one_run(&sample, || cpu_engine_threads(&sample, t))?,
            Target::Gpu(g) => one_run(&sample, || Ok(Box::new(GpuEngine::new(g, &sample)?)))?,
        };
        setup_seconds += setup;
        seconds += stepping;
        threads = t;
    }
    let peak = memory::peak();
    let held = n * at_once;
    Ok(ScalingRow {
        particles: n,
        engine: match target {
            Target::Gpu(_) => "gpu",
            _ => "cpu",
        }
        .into(),
        precision: precision.name().into(),
        threads,
        at_once,
        steps,
        runs,
        seconds,
        setup_seconds,
        particle_steps_per_second: held as f64 * steps as f64 * runs as f64 / seconds,
        peak_rss_bytes: peak,
        bytes_per_particle: match (peak, before) {
            (Some(p), Some(b)) => Some(p.saturating_sub(b) as f64 / held as f64),
            _ => None,
        },
    })
}

/// One run of `sample` on the engine `make` sets up. Returns the setup's and the
/// stepping's seconds and the engine's threads.
#[allow(clippy::needless_lifetimes)] // eliding 's leaves the engine's bound without one
fn one_run<'s>(
    sample: &'s Sample,
    make: impl FnOnce() -> Result<Box<dyn Engine + Send + 's>>,
) -> Result<(f64, f64, usize)> {
    let start = Instant::now();
    let mut engine = make()?;
    let setup = start.elapsed().as_secs_f64();
    let threads = engine.info().threads;
    let start = Instant::now();
    run_to_end(engine.as_mut(), sample, &mut |_| Ok(()))?;
    Ok((setup, start.elapsed().as_secs_f64(), threads))
}

/// `c` runs of `sample` at once, each on a one-thread CPU engine set up and stepped on a
/// thread of its own; they start stepping together. Returns the longest setup, the
/// longest stepping (the group's wall time, setup apart) and the threads used.
fn side_by_side(sample: &Sample, c: usize) -> Result<(f64, f64, usize)> {
    let ready = std::sync::Barrier::new(c);
    let times: Vec<Result<(f64, f64)>> = std::thread::scope(|scope| {
        let runs: Vec<_> = (0..c)
            .map(|_| {
                scope.spawn(|| {
                    let start = Instant::now();
                    let engine = cpu_engine_threads(sample, 1);
                    let setup = start.elapsed().as_secs_f64();
                    // Every thread waits here, also one whose setup failed.
                    ready.wait();
                    let mut engine = engine?;
                    let start = Instant::now();
                    run_to_end(engine.as_mut(), sample, &mut |_| Ok(()))?;
                    Ok((setup, start.elapsed().as_secs_f64()))
                })
            })
            .collect();
        runs.into_iter()
            .map(|r| r.join().expect("a side-by-side run panicked"))
            .collect()
    });
    let (mut setup, mut stepping) = (0.0f64, 0.0f64);
    for t in times {
        let (s, r) = t?;
        setup = setup.max(s);
        stepping = stepping.max(r);
    }
    Ok((setup, stepping, c))
}

/// Peak resident memory from Linux's `/proc/self`; `None` elsewhere.
mod memory {
    fn status_kib(key: &str) -> Option<u64> {
        let s = std::fs::read_to_string("/proc/self/status").ok()?;
        let line = s.lines().find(|l| l.starts_with(key))?;
        line.split_whitespace().nth(1)?.parse().ok()
    }

    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    extern "C" {
        fn malloc_trim(pad: usize) -> i32;
    }

    /// Returns freed heap to the OS (glibc keeps it otherwise, and the next row's baseline
    /// would include it), resets the peak-RSS mark to the current RSS (writing 5 to
    /// `clear_refs`) and returns the current RSS, bytes.
    pub fn reset_peak() -> Option<u64> {
        // SAFETY: malloc_trim only releases free heap pages; no pointer is touched.
        #[cfg(all(target_os = "linux", target_env = "gnu"))]
        unsafe {
            malloc_trim(0);
        }
        std::fs::write("/proc/self/clear_refs", "5").ok()?;
        status_kib("VmRSS:").map(|k| k * 1024)
    }

    /// Peak RSS since the last reset, bytes.
    pub fn peak() -> Option<u64> {
        status_kib("VmHWM:").map(|k| k * 1024)
    }
}
