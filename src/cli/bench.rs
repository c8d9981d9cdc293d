//! `brittle bench`

use clap::Args;

use crate::config::Precision;
use crate::engine::gpu::Gpu;
use crate::error::{Error, Result};
use crate::experiments::bench::{
    bench_cpu, bench_gpu, bench_schedules, kernel_times, BenchRow, KernelTimesRow, ScheduleRow,
};
use crate::experiments::scaling::ScalingRow;

/// Arguments of `brittle bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Steps per run.
    #[arg(long, allow_negative_numbers = true, default_value_t = 5000, value_parser = clap::value_parser!(u32).range(1..=100_000_000))]
    steps: u32,
    /// Runs in the ensemble rows.
    #[arg(long, allow_negative_numbers = true, default_value_t = 16, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
    ensemble: usize,
    /// Engines to measure: cpu, gpu, or all.
    #[arg(long, value_enum, default_value_t = BenchEngine::Cpu)]
    engine: BenchEngine,
    /// Steps per run in the GPU rows (software adapters are slow).
    #[arg(long, allow_negative_numbers = true, default_value_t = 200, value_parser = clap::value_parser!(u32).range(1..=100_000_000))]
    gpu_steps: u32,
    /// Replica counts of the GPU rows, comma-separated (each 1 to 4096), e.g. 1,4,16,64,256,1024.
    #[arg(long, value_delimiter = ',', default_value = "1,16,64,256",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=4096))]
    replicas: Vec<usize>,
    /// Instead of the GPU throughput rows, time each kernel with timestamp queries (every
    /// dispatch in its own pass) over --gpu-steps steps at each --replicas count.
    #[arg(long)]
    kernel_times: bool,
    /// GPU adapter name substring.
    #[arg(long)]
    adapter: Option<String>,
    /// Instead of the reference-case tables: throughput and peak memory against sample
    /// size (--sizes), CPU f32 and f64 on one thread and on all, and the GPU with
    /// --engine gpu or all.
    #[arg(long)]
    scaling: bool,
    /// Lattice widths of the --scaling rows (nx; ny = nx + 1), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "100,316,1000,2000",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(2..=20000))]
    sizes: Vec<usize>,
    /// Particle-steps each --scaling row does at least (small samples run several times,
    /// for a measurable time).
    #[arg(long, allow_negative_numbers = true, default_value_t = 2e8, value_parser = scaling_work)]
    scaling_work: f64,
    /// Instead of the reference-case tables: the FCC engine (MODEL.md section 9) on an
    /// N x N x N-layer block, in f32 and f64: its reference step on one thread, beside it
    /// the fused step on one thread and on all (with --engine cpu or all), the GPU engine
    /// (with --engine gpu or all); and the 2D reference run on one thread; --fcc-steps
    /// steps each.
    #[arg(long, value_name = "N", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(2..=400))]
    fcc: Option<usize>,
    /// Steps of each --fcc row.
    #[arg(long, allow_negative_numbers = true, default_value_t = 200, value_parser = clap::value_parser!(u32).range(1..=100_000_000))]
    fcc_steps: u32,
    /// A `key=value` setting of the --fcc block's config (as `brittle run --set`), e.g. a
    /// tension test, damping, stages or a sphere; repeatable.
    #[arg(long = "fcc-set", value_name = "KEY=VALUE")]
    fcc_set: Vec<String>,
    /// Replicas of the --fcc block in the GPU's batch row (beside its row of one).
    #[arg(long, allow_negative_numbers = true, default_value_t = 4, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=4096))]
    fcc_replicas: usize,
    /// Also write the table as JSON to this file.
    #[arg(long)]
    json: Option<std::path::PathBuf>,
}

/// Engines `brittle bench` measures.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchEngine {
    /// CPU rows only.
    Cpu,
    /// GPU rows only.
    Gpu,
    /// Both.
    All,
}

/// Prints the throughput table of the CPU engine: one run on one thread, and an ensemble
/// on one thread and on all threads, for f32 and f64.
pub fn bench(args: BenchArgs) -> Result<()> {
    super::note_unused_adapter(args.engine == BenchEngine::Cpu, args.adapter.as_deref());
    if args.scaling {
        return scaling(&args);
    }
    if let Some(n) = args.fcc {
        return fcc_rows(&args, n);
    }
    if args.kernel_times && args.engine == BenchEngine::Cpu {
        return Err(Error::config(
            "--kernel-times",
            "times GPU kernels: use it with --engine gpu or --engine all",
        ));
    }
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut rows: Vec<BenchRow> = Vec::new();
    println!(
        "reference case (100 x 101, 500-step pulse), {} steps per run; {all} hardware threads",
        args.steps
    );
    if args.engine != BenchEngine::Gpu || !args.kernel_times {
        println!(
            "{:<6} {:<4} {:>5} {:>8} {:>9} {:>22}",
            "engine", "prec", "runs", "threads", "seconds", "particle-steps/s"
        );
    }
    let mut schedules: Vec<ScheduleRow> = Vec::new();
    if args.engine != BenchEngine::Gpu {
        cpu_rows(&args, all, &mut rows)?;
        schedule_rows(&args, &mut schedules)?;
    }
    let mut times: Vec<KernelTimesRow> = Vec::new();
    if args.engine != BenchEngine::Cpu {
        let gpu = Gpu::new(args.adapter.as_deref())?;
        if args.kernel_times {
            kernel_rows(&args, &gpu, &mut times)?;
        } else {
            gpu_rows(&args, &gpu, &mut rows)?;
        }
    }
    if let Some(p) = &args.json {
        let json = if args.kernel_times {
            serde_json::to_string_pretty(&serde_json::json!({"rows": rows, "kernel_times": times}))
        } else {
            serde_json::to_string_pretty(&serde_json::json!({"rows": rows, "schedules": schedules}))
        };
        crate::outputs::write_atomic(p, json.expect("rows serialise").as_bytes())?;
    }
    Ok(())
}

/// The FCC rows (`--fcc N`) and the 2D reference row they are compared with.
fn fcc_rows(args: &BenchArgs, n: usize) -> Result<()> {
    crate::config::check_keys_once(&args.fcc_set, "--fcc-set")?;
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let steps = args.fcc_steps;
    println!(
        "fcc block {n} x {n} x {n} ({} particles) and the 2D reference case, {steps} steps each; {all} hardware threads; -observed: an observation every {} steps, as a run's default",
        n * n * n,
        crate::config::RunSettings::default().observe_every
    );
    println!(
        "{:<22} {:<4} {:>8} {:>9} {:>18} {:>13} {:>12}",
        "engine", "prec", "threads", "seconds", "particle-steps/s", "vs 2D f32 x1", "vs fcc ref"
    );
    let base = bench_cpu(Precision::F32, 1, 1, steps)?;
    let mut rows = vec![(base.clone(), None)];
    let set = &args.fcc_set;
    let fcc = |n, p, t, steps, fused, every| {
        crate::experiments::bench::bench_fcc(n, p, (t, steps), fused, every, set)
    };
    // As a run observes by default (run.observe_every).
    let every = Some(crate::config::RunSettings::default().observe_every);
    let mut f32_reference = None;
    if args.engine != BenchEngine::Gpu {
        for p in [Precision::F32, Precision::F64] {
            // The reference step, then the fused one beside it (one and all threads).
            let reference = fcc(n, p, 1, steps, false, None)?;
            let speed = reference.particle_steps_per_second;
            f32_reference.get_or_insert(speed);
            rows.push((reference, Some(speed)));
            for t in [1, all] {
                rows.push((fcc(n, p, t, steps, true, None)?, Some(speed)));
                rows.push((fcc(n, p, t, steps, true, every)?, Some(speed)));
            }
        }
    }
    let mut costs = Vec::new();
    if args.engine != BenchEngine::Cpu {
        let gpu = Gpu::new(args.adapter.as_deref())?;
        println!("gpu: {}", gpu.adapter_name());
        use crate::experiments::bench::{bench_fcc_gpu, GpuObserving};
        for r in [1, args.fcc_replicas] {
            let (row, cost) = bench_fcc_gpu(&gpu, n, (steps, r), GpuObserving::AtEnd, set)?;
            costs.push((format!("{} x{r}", row.engine), cost));
            rows.push((row, f32_reference));
            if args.fcc_replicas == 1 {
                break;
            }
        }
        // Observed as a run is, summed on the device and (as before) on the host, each
        // twice, alternated.
        let every = crate::config::RunSettings::default().observe_every;
        let (device, host) = (GpuObserving::Device(every), GpuObserving::Host(every));
        for observing in [device, host, device, host] {
            let (row, cost) = bench_fcc_gpu(&gpu, n, (steps, 1), observing, set)?;
            costs.push((row.engine.clone(), cost));
            rows.push((row, f32_reference));
        }
    }
    for (r, reference) in &rows {
        let vs_ref = reference.map_or("-".to_string(), |s| {
            format!("{:.3}", r.particle_steps_per_second / s)
        });
        let name = match r.runs {
            1 => r.engine.clone(),
            k => format!("{} x{k}", r.engine),
        };
        println!(
            "{:<22} {:<4} {:>8} {:>9.3} {:>18.3e} {:>13.3} {:>12}",
            name,
            r.precision,
            r.threads,
            r.seconds,
            r.particle_steps_per_second,
            r.particle_steps_per_second / base.particle_steps_per_second,
            vs_ref
        );
    }
    for (engine, c) in &costs {
        let k = c.observations.max(1) as f64;
        println!(
            "{engine}: {} observations, {:.2} ms and {:.0} bytes read back each; {:.0} bytes read back a step in all",
            c.observations,
            1e3 * c.seconds / k,
            c.bytes as f64 / k,
            c.run_bytes as f64 / steps.max(1) as f64
        );
    }
    let rows: Vec<BenchRow> = rows.into_iter().map(|(r, _)| r).collect();
    if let Some(p) = &args.json {
        let observing: Vec<serde_json::Value> = costs
            .iter()
            .map(|(engine, c)| serde_json::json!({"engine": engine, "cost": c}))
            .collect();
        let json = serde_json::to_string_pretty(
            &serde_json::json!({ "rows": rows, "observing": observing }),
        );
        crate::outputs::write_atomic(p, json.expect("rows serialise").as_bytes())?;
    }
    Ok(())
}

/// The GPU throughput rows, one per replica count.
fn gpu_rows(args: &BenchArgs, gpu: &Gpu, rows: &mut Vec<BenchRow>) -> Result<()> {
    println!(
        "gpu rows: {} steps per run on {}",
        args.gpu_steps,
        gpu.adapter_name()
    );
    for &runs in &args.replicas {
        let row = bench_gpu(gpu, runs, args.gpu_steps)?;
        println!(
            "{:<6} {:<4} {:>5} {:>8} {:>9.3} {:>22.3e}",
            row.engine, row.precision, row.runs, "-", row.seconds, row.particle_steps_per_second
        );
        rows.push(row);
    }
    Ok(())
}

/// Per-kernel times at each replica count, or a notice when the adapter has no timestamp
/// queries.
fn kernel_rows(args: &BenchArgs, gpu: &Gpu, out: &mut Vec<KernelTimesRow>) -> Result<()> {
    for &runs in &args.replicas {
        let Some(rows) = kernel_times(gpu, runs, args.gpu_steps)? else {
            println!("TIMESTAMP_QUERY not offered by {}", gpu.adapter_name());
            return Ok(());
        };
        println!(
            "kernel times: {runs} replicas, {} steps on {} (timestamp queries, one pass per dispatch)",
            args.gpu_steps,
            gpu.adapter_name()
        );
        println!(
            "{:<20} {:>10} {:>14} {:>12} {:>7}",
            "kernel", "dispatches", "us/dispatch", "us/step", "share"
        );
        for r in &rows {
            println!(
                "{:<20} {:>10} {:>14.3} {:>12.3} {:>6.1}%",
                r.kernel,
                r.dispatches,
                r.seconds_per_dispatch * 1e6,
                r.seconds_per_step * 1e6,
                r.share * 100.0
            );
        }
        out.extend(rows);
    }
    Ok(())
}

/// The CPU rows: one run on one thread, and an ensemble on one thread and on all threads.
/// `--scaling`: the size table, every row in this process.
fn scaling(args: &BenchArgs) -> Result<()> {
    use crate::experiments::scaling::{scaling_row, Target};
    if args.kernel_times {
        return Err(Error::config(
            "--kernel-times",
            "does not combine with --scaling",
        ));
    }
    let all = crate::resources::worker_threads(0).0;
    let gpu = match args.engine {
        BenchEngine::Cpu => None,
        _ => Some(Gpu::new(args.adapter.as_deref())?),
    };
    // --steps steps a run (at most 200: the table is about sizes, not the whole pulse).
    let steps = args.steps.min(200);
    let work = args.scaling_work;
    println!(
        "scaling: reference material, nx x (nx + 1) samples, {steps} steps a run; particle-steps/s over the steps and observations (the engines' setup apart); peak memory is the process's resident set"
    );
    println!(
        "{:>9} {:<6} {:<4} {:>7} {:>7} {:>5} {:>9} {:>9} {:>18} {:>11} {:>9}",
        "particles",
        "engine",
        "prec",
        "threads",
        "at once",
        "runs",
        "setup s",
        "seconds",
        "particle-steps/s",
        "peak MB",
        "B/particle"
    );
    let mut rows = Vec::new();
    for &nx in &args.sizes {
        let mut targets: Vec<(Precision, Target)> = Vec::new();
        if args.engine != BenchEngine::Gpu {
            for p in [Precision::F32, Precision::F64] {
                targets.push((p, Target::Cpu(1)));
                if all > 1 {
                    targets.push((p, Target::Cpu(all)));
                    targets.push((p, Target::CpuSideBySide(all)));
                }
            }
        }
        if let Some(g) = &gpu {
            targets.push((Precision::F32, Target::Gpu(g)));
        }
        for (p, t) in targets {
            let st = if matches!(t, Target::Gpu(_)) {
                args.gpu_steps.min(steps)
            } else {
                steps
            };
            let r = match scaling_row(nx, p, t, st, work) {
                Ok(r) => r,
                // A sample too large for the adapter is a finding of the table, not a failure.
                Err(crate::error::Error::Gpu(why)) => {
                    println!("{:>9} gpu    f32  does not fit: {why}", nx * (nx + 1));
                    continue;
                }
                Err(e) => return Err(e),
            };
            println!(
                "{:>9} {:<6} {:<4} {:>7} {:>7} {:>5} {:>9.3} {:>9.3} {:>18.3e} {:>11} {:>9}",
                r.particles,
                r.engine,
                r.precision,
                r.threads,
                r.at_once,
                r.runs,
                r.setup_seconds,
                r.seconds,
                r.particle_steps_per_second,
                r.peak_rss_bytes
                    .map_or("-".into(), |b| format!("{:.0}", b as f64 / 1e6)),
                r.bytes_per_particle
                    .map_or("-".into(), |b| format!("{b:.0}")),
            );
            rows.push(r);
        }
        let n = nx * (nx + 1);
        print_thread_ratios(rows.iter().filter(|r| r.particles == n));
    }
    if let Some(p) = &args.json {
        let json = serde_json::to_string_pretty(&rows).expect("rows serialise");
        crate::outputs::write_atomic(p, json.as_bytes())?;
    }
    Ok(())
}

/// For one size's rows, each precision's speed-ups of one run on all threads and of as
/// many one-thread runs side by side (the host's ceiling for that work) over one run on one
/// thread, and the first's share of the second.
fn print_thread_ratios<'a>(rows: impl Iterator<Item = &'a ScalingRow> + Clone) {
    for p in [Precision::F32, Precision::F64] {
        let find = |keep: &dyn Fn(&ScalingRow) -> bool| {
            rows.clone()
                .find(|r| r.engine == "cpu" && r.precision == p.name() && keep(r))
        };
        let one = find(&|r| r.threads == 1 && r.at_once == 1).map(|r| r.particle_steps_per_second);
        let threaded = find(&|r| r.threads > 1 && r.at_once == 1);
        let beside = find(&|r| r.at_once > 1);
        if let (Some(one), Some(t), Some(b)) = (one, threaded, beside) {
            let (a, c) = (
                t.particle_steps_per_second / one,
                b.particle_steps_per_second / one,
            );
            println!(
                "{:>9} {}: one run on {} threads / one thread = {a:.2}; {} one-thread runs side by side / one = {c:.2} (the host's ceiling); share {:.2}",
                "",
                p.name(),
                t.threads,
                b.at_once,
                a / c
            );
        }
    }
}

/// `--scaling-work`: a positive finite number of particle-steps.
fn scaling_work(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(w) if w.is_finite() && w >= 1.0 => Ok(w),
        _ => Err(format!(
            "--scaling-work takes a number of particle-steps, at least 1 (e.g. 2e8), got {s:?}"
        )),
    }
}

/// The CPU step schedules side by side: several steps a pass, one step a pass, and the
/// stage-by-stage passes they replaced, one thread, one run each, alternated.
fn schedule_rows(args: &BenchArgs, out: &mut Vec<ScheduleRow>) -> Result<()> {
    println!("one run, one thread: the step's schedules side by side (median of 5, alternated)");
    println!(
        "{:<8} {:<4} {:<9} {:>9} {:>22}",
        "schedule", "prec", "simd", "seconds", "particle-steps/s"
    );
    for precision in [Precision::F32, Precision::F64] {
        let rows = bench_schedules(precision, args.steps, 5)?;
        for r in &rows {
            println!(
                "{:<8} {:<4} {:<9} {:>9.3} {:>22.3e}",
                r.schedule, r.precision, r.simd, r.seconds, r.particle_steps_per_second
            );
        }
        let rate = |i: usize| rows[i].particle_steps_per_second;
        println!(
            "         {}: wavefront / rows = {:.2}, rows / passes = {:.2}",
            precision.name(),
            rate(0) / rate(1),
            rate(1) / rate(2)
        );
        out.extend(rows);
    }
    Ok(())
}

fn cpu_rows(args: &BenchArgs, all: usize, rows: &mut Vec<BenchRow>) -> Result<()> {
    for precision in [Precision::F32, Precision::F64] {
        for (runs, threads) in [(1, 1), (args.ensemble, 1), (args.ensemble, all)] {
            let row = bench_cpu(precision, runs, threads, args.steps)?;
            println!(
                "{:<6} {:<4} {:>5} {:>8} {:>9.3} {:>22.3e}",
                row.engine,
                row.precision,
                row.runs,
                row.threads,
                row.seconds,
                row.particle_steps_per_second
            );
            rows.push(row);
        }
        let one = rows[rows.len() - 2].particle_steps_per_second;
        let many = rows[rows.len() - 1].particle_steps_per_second;
        println!(
            "       {}: ensemble speed-up {all} threads / 1 thread = {:.2}",
            precision.name(),
            many / one
        );
    }
    Ok(())
}
