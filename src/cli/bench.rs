//! `brittle bench`

use clap::Args;

use crate::config::Precision;
use crate::error::Result;
use crate::experiments::bench::{bench_cpu, bench_gpu, BenchRow};

/// Arguments of `brittle bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Steps per run.
    #[arg(long, default_value_t = 5000, value_parser = clap::value_parser!(u32).range(1..=100_000_000))]
    steps: u32,
    /// Runs in the ensemble rows.
    #[arg(long, default_value_t = 16, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
    ensemble: usize,
    /// Engines to measure: cpu, gpu, or all.
    #[arg(long, value_enum, default_value_t = BenchEngine::Cpu)]
    engine: BenchEngine,
    /// Steps per run in the GPU rows (software adapters are slow).
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u32).range(1..=100_000_000))]
    gpu_steps: u32,
    /// Replica counts of the GPU rows, comma-separated (each 1 to 4096), e.g. 1,4,16,64,256,1024.
    #[arg(long, value_delimiter = ',', default_value = "1,16,64,256",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=4096))]
    replicas: Vec<usize>,
    /// GPU adapter name substring.
    #[arg(long)]
    adapter: Option<String>,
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
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut rows: Vec<BenchRow> = Vec::new();
    println!(
        "reference case (100 x 101, 500-step pulse), {} steps per run; {all} hardware threads",
        args.steps
    );
    println!(
        "{:<6} {:<4} {:>5} {:>8} {:>9} {:>22}",
        "engine", "prec", "runs", "threads", "seconds", "particle-steps/s"
    );
    if args.engine != BenchEngine::Gpu {
        cpu_rows(&args, all, &mut rows)?;
    }
    if args.engine != BenchEngine::Cpu {
        let gpu = crate::engine::gpu::Gpu::new(args.adapter.as_deref())?;
        println!(
            "gpu rows: {} steps per run on {}",
            args.gpu_steps,
            gpu.adapter_name()
        );
        for &runs in &args.replicas {
            let row = bench_gpu(&gpu, runs, args.gpu_steps)?;
            println!(
                "{:<6} {:<4} {:>5} {:>8} {:>9.3} {:>22.3e}",
                row.engine,
                row.precision,
                row.runs,
                "-",
                row.seconds,
                row.particle_steps_per_second
            );
            rows.push(row);
        }
    }
    if let Some(p) = &args.json {
        crate::outputs::write_atomic(
            p,
            serde_json::to_string_pretty(&rows)
                .expect("rows serialise")
                .as_bytes(),
        )?;
    }
    Ok(())
}

/// The CPU rows: one run on one thread, and an ensemble on one thread and on all threads.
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
