//! `brittle bench`: throughput of the engines on the reference case, measured side by side
//! in one process.

use std::time::Instant;

use crate::config::{Precision, RunConfig};
use crate::error::Result;
use crate::experiments::ensemble::run_cpu_many;
use crate::sample::Sample;

/// One row of the benchmark table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BenchRow {
    /// Engine name.
    pub engine: String,
    /// Precision.
    pub precision: String,
    /// Runs advanced together.
    pub runs: usize,
    /// Worker threads.
    pub threads: usize,
    /// Steps per run.
    pub steps: u32,
    /// Wall time, s.
    pub seconds: f64,
    /// particles * steps * runs / seconds.
    pub particle_steps_per_second: f64,
}

/// The reference sample with `seed`, in `precision`, for `steps` steps.
pub fn reference_sample(precision: Precision, steps: u32, seed: u64) -> Result<Sample> {
    let mut c = RunConfig {
        precision,
        seed,
        ..RunConfig::default()
    };
    c.run.steps = steps;
    c.run.observe_every = c.run.observe_every.min(steps);
    Sample::build(&c)
}

/// One CPU step schedule's throughput on one reference run, as the median of `repeats`
/// runs alternated with the other schedule's (so both see the same machine state).
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScheduleRow {
    /// `"wavefront"` (one pass per up to [`crate::engine::cpu::PASS_STEPS`] steps, the
    /// engine's step for large samples), `"rows"` (one pass per step, for small ones) or
    /// `"passes"` (a pass per stage, the step before those).
    pub schedule: String,
    /// Precision.
    pub precision: String,
    /// Vector instructions used (`avx512`, `avx2`, `baseline`).
    pub simd: String,
    /// Steps per run.
    pub steps: u32,
    /// Median wall time of one run, s.
    pub seconds: f64,
    /// particles * steps / seconds.
    pub particle_steps_per_second: f64,
}

/// Times the CPU step schedules side by side on one reference run each, alternated
/// `repeats` times; one row per schedule (wavefront, rows, passes).
pub fn bench_schedules(
    precision: Precision,
    steps: u32,
    repeats: usize,
) -> Result<Vec<ScheduleRow>> {
    use crate::engine::cpu::{simd_width, CpuEngine, Schedule, PASS_STEPS};
    use crate::engine::{run_to_end, Engine};
    let sample = reference_sample(precision, steps, 1)?;
    let schedules = [
        (Schedule::Wavefront(PASS_STEPS), "wavefront"),
        (Schedule::Rows, "rows"),
        (Schedule::Passes, "passes"),
    ];
    let mut times = vec![Vec::new(); schedules.len()];
    for _ in 0..repeats.max(1) {
        for (i, &(schedule, _)) in schedules.iter().enumerate() {
            let mut engine: Box<dyn Engine> = match precision {
                Precision::F32 => Box::new(CpuEngine::<f32>::with_schedule(&sample, schedule)),
                Precision::F64 => Box::new(CpuEngine::<f64>::with_schedule(&sample, schedule)),
            };
            let start = Instant::now();
            run_to_end(engine.as_mut(), &sample, &mut |_| Ok(()))?;
            times[i].push(start.elapsed().as_secs_f64());
        }
    }
    let work = sample.lattice.n_particles() as f64 * steps as f64;
    Ok(schedules
        .iter()
        .zip(times)
        .map(|(&(_, name), mut t)| {
            t.sort_by(f64::total_cmp);
            let seconds = t[t.len() / 2];
            ScheduleRow {
                schedule: name.into(),
                precision: precision.name().into(),
                simd: simd_width().name().into(),
                steps,
                seconds,
                particle_steps_per_second: work / seconds,
            }
        })
        .collect())
}

/// Times `runs` reference runs on `threads` CPU threads.
pub fn bench_cpu(
    precision: Precision,
    runs: usize,
    threads: usize,
    steps: u32,
) -> Result<BenchRow> {
    let one = reference_sample(precision, steps, 1)?;
    crate::resources::check_memory(
        runs as u64 * Sample::memory_estimate(&one.config),
        "--ensemble",
        &format!("an ensemble of {runs} reference runs"),
        "use a smaller --ensemble",
    )?;
    let samples: Vec<Sample> = (0..runs)
        .map(|s| reference_sample(precision, steps, s as u64 + 1))
        .collect::<Result<_>>()?;
    let start = Instant::now();
    let records = run_cpu_many(&samples, threads)?;
    let seconds = start.elapsed().as_secs_f64();
    let work = samples[0].lattice.n_particles() as f64 * steps as f64 * records.len() as f64;
    Ok(BenchRow {
        engine: "cpu".into(),
        precision: precision.name().into(),
        runs,
        threads,
        steps,
        seconds,
        particle_steps_per_second: work / seconds,
    })
}

/// Times `steps` steps of the FCC engine on an `n` x `n` x `n`-layer block of the 3D
/// `al2o3` with the reference pulse on its disc (MODEL.md section 9), on `threads` threads,
/// on the fused step (engine `cpu-fcc`) or the reference one (`cpu-fcc-reference`),
/// observed at the end, or with `observe_every` every so many steps as a run observes
/// (engine `cpu-fcc-observed`); `set` are `key=value` overrides of its config (a tension
/// test, damping, stages, a sphere, ...).
pub fn bench_fcc(
    n: usize,
    precision: Precision,
    (threads, steps): (usize, u32),
    fused: bool,
    observe_every: Option<u32>,
    set: &[String],
) -> Result<BenchRow> {
    use crate::engine::fcc::FccEngine;
    let s = fcc_bench_sample(n, steps, set)?;
    let every = observe_every.unwrap_or(steps).max(1);
    fn go<T: crate::real::Real>(mut e: FccEngine<'_, T>, steps: u32, every: u32) -> Result<f64> {
        let start = Instant::now();
        let mut done = 0;
        while done < steps {
            let k = every.min(steps - done);
            e.advance(k);
            e.observe()?;
            done += k;
        }
        Ok(start.elapsed().as_secs_f64())
    }
    let seconds = match (precision, fused) {
        (Precision::F32, true) => go(FccEngine::<f32>::with_threads(&s, threads)?, steps, every),
        (Precision::F32, false) => go(FccEngine::<f32>::reference(&s, threads)?, steps, every),
        (Precision::F64, true) => go(FccEngine::<f64>::with_threads(&s, threads)?, steps, every),
        (Precision::F64, false) => go(FccEngine::<f64>::reference(&s, threads)?, steps, every),
    }?;
    Ok(BenchRow {
        engine: match (fused, observe_every.is_some()) {
            (true, false) => "cpu-fcc",
            (true, true) => "cpu-fcc-observed",
            (false, false) => "cpu-fcc-reference",
            (false, true) => "cpu-fcc-reference-observed",
        }
        .into(),
        precision: precision.name().into(),
        runs: 1,
        threads,
        steps,
        seconds,
        particle_steps_per_second: s.lattice.n_particles() as f64 * steps as f64 / seconds,
    })
}

/// The block of [`bench_fcc`], with the overrides `set`.
fn fcc_bench_sample(n: usize, steps: u32, set: &[String]) -> Result<crate::sample_fcc::FccSample> {
    let mut o = vec![
        "lattice.kind=fcc".to_string(),
        format!("lattice.nx={n}"),
        format!("lattice.ny={n}"),
        format!("lattice.nz={n}"),
        format!("run.steps={steps}"),
        format!("run.observe_every={steps}"),
    ];
    o.extend(set.iter().cloned());
    crate::sample_fcc::FccSample::build(&RunConfig::from_json_with_overrides(None, &o)?)
}

/// How [`bench_fcc_gpu`] observes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GpuObserving {
    /// At the end only (engine `gpu-fcc`).
    AtEnd,
    /// Every so many steps, summed on the device (`gpu-fcc-observed`).
    Device(u32),
    /// Every so many steps, by the host mirrors from the device's arrays
    /// (`gpu-fcc-observed-host`: what an observation did before the device summed it).
    Host(u32),
}

/// What [`bench_fcc_gpu`]'s observations cost: how many, their seconds and the bytes
/// they read back from the device, in all.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct ObservingCost {
    /// Observations made.
    pub observations: u32,
    /// Seconds spent in them.
    pub seconds: f64,
    /// Bytes they read back.
    pub bytes: u64,
    /// Bytes the whole run read back (its steps' too: the loaded velocities, a sphere's
    /// contacts).
    pub run_bytes: u64,
}

/// [`bench_fcc`] on the GPU engine (f32; `threads` 0 in the row): `replicas` copies of the
/// block advanced together in one batch (`runs` in the row), observed as `observing`;
/// with what the observations cost.
pub fn bench_fcc_gpu(
    gpu: &crate::engine::gpu::Gpu,
    n: usize,
    (steps, replicas): (u32, usize),
    observing: GpuObserving,
    set: &[String],
) -> Result<(BenchRow, ObservingCost)> {
    let s = fcc_bench_sample(n, steps, set)?;
    let samples = vec![&s; replicas.max(1)];
    let mut e = crate::engine::gpu::fcc::GpuFccBatch::new(gpu, &samples)?;
    // The kernel's sums, on a software adapter too (whose default is the host's).
    if let GpuObserving::Device(_) = observing {
        e.sum_on_device(true);
    }
    let (every, engine) = match observing {
        GpuObserving::AtEnd => (steps, "gpu-fcc"),
        GpuObserving::Device(k) => (k, "gpu-fcc-observed"),
        GpuObserving::Host(k) => (k, "gpu-fcc-observed-host"),
    };
    let (start, first) = (Instant::now(), gpu.ctx.bytes_read());
    let mut done = 0;
    let mut cost = ObservingCost::default();
    while done < steps {
        let k = every.max(1).min(steps - done);
        e.advance(k)?;
        let (t, b) = (Instant::now(), gpu.ctx.bytes_read());
        if matches!(observing, GpuObserving::Host(_)) {
            e.observe_on_host()?;
        } else {
            e.observe_all()?;
        }
        cost.observations += 1;
        cost.seconds += t.elapsed().as_secs_f64();
        cost.bytes += gpu.ctx.bytes_read() - b;
        done += k;
    }
    let seconds = start.elapsed().as_secs_f64();
    cost.run_bytes = gpu.ctx.bytes_read() - first;
    let work = s.lattice.n_particles() as f64 * steps as f64 * samples.len() as f64;
    let row = BenchRow {
        engine: engine.into(),
        precision: "f32".into(),
        runs: samples.len(),
        threads: 0,
        steps,
        seconds,
        particle_steps_per_second: work / seconds,
    };
    Ok((row, cost))
}

/// Times `runs` reference runs of `steps` steps advanced together on the GPU, as many
/// replicas per batch as fit. `threads` is 0 in the row (not applicable).
pub fn bench_gpu(gpu: &crate::engine::gpu::Gpu, runs: usize, steps: u32) -> Result<BenchRow> {
    let samples: Vec<Sample> = (0..runs)
        .map(|s| reference_sample(Precision::F32, steps, s as u64 + 1))
        .collect::<Result<_>>()?;
    let start = Instant::now();
    let records = crate::engine::gpu::run_batch(gpu, &samples, None, &mut |_, _| Ok(()))?;
    let seconds = start.elapsed().as_secs_f64();
    let work = samples[0].lattice.n_particles() as f64 * steps as f64 * records.len() as f64;
    Ok(BenchRow {
        engine: "gpu".into(),
        precision: "f32".into(),
        runs,
        threads: 0,
        steps,
        seconds,
        particle_steps_per_second: work / seconds,
    })
}

/// One kernel's time in `brittle bench --kernel-times`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct KernelTimesRow {
    /// Replicas in the batch.
    pub replicas: usize,
    /// Steps timed.
    pub steps: u32,
    /// Kernel name (`shaders/NAME.wgsl`).
    pub kernel: String,
    /// Dispatches timed.
    pub dispatches: u64,
    /// Mean GPU time per dispatch, s.
    pub seconds_per_dispatch: f64,
    /// GPU time per step, s (all dispatches over the steps).
    pub seconds_per_step: f64,
    /// Share of the GPU time of all kernels.
    pub share: f64,
}

/// Per-kernel GPU times of `runs` reference replicas in one batch over `steps` steps, from
/// timestamp queries; `None` when the adapter has none.
pub fn kernel_times(
    gpu: &crate::engine::gpu::Gpu,
    runs: usize,
    steps: u32,
) -> Result<Option<Vec<KernelTimesRow>>> {
    let samples: Vec<Sample> = (0..runs)
        .map(|s| reference_sample(Precision::F32, steps, s as u64 + 1))
        .collect::<Result<_>>()?;
    let refs: Vec<&Sample> = samples.iter().collect();
    let mut batch = crate::engine::gpu::Batch::new(gpu.ctx.clone(), &gpu.kernels, &refs)?;
    let Some(times) = batch.profile(steps)? else {
        return Ok(None);
    };
    let total: f64 = times
        .iter()
        .map(|t| t.seconds_per_dispatch * t.dispatches as f64)
        .sum();
    Ok(Some(
        times
            .into_iter()
            .map(|t| {
                let all = t.seconds_per_dispatch * t.dispatches as f64;
                KernelTimesRow {
                    replicas: runs,
                    steps,
                    kernel: t.kernel,
                    dispatches: t.dispatches,
                    seconds_per_dispatch: t.seconds_per_dispatch,
                    seconds_per_step: all / steps as f64,
                    share: if total > 0.0 { all / total } else { 0.0 },
                }
            })
            .collect(),
    ))
}
