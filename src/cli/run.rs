//! `brittle run`

use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use crate::config::{LatticeKind, RunConfig};
use crate::error::{Error, Result};
use crate::experiments::ensemble::{cpu_engine_threads, open_gpu};
use crate::experiments::single::{run_and_write, run_and_write_gpu};
use crate::outputs::lock::{check_kind, check_writable, lock_dir, OutKind};
use crate::sample::Sample;

/// Arguments of `brittle run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// JSON config file; every key has a default (the reference case).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Override one dotted key, e.g. `--set impact.f_max=0.75`; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    #[command(flatten)]
    pictures: super::pictures::PictureArgs,
    /// Engine: cpu, gpu (f32 only), or auto (a hardware GPU if one is found, else the CPU).
    #[arg(long, value_enum, default_value_t = EngineChoice::Cpu)]
    engine: EngineChoice,
    /// GPU adapter: the first whose name contains this (case-insensitive); see `brittle info`.
    #[arg(long)]
    adapter: Option<String>,
    /// CPU threads for this one run (0 = every core from 100,000 particles on, else one);
    /// any number gives bitwise the same results.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(0..=1024))]
    threads: usize,
    /// Depths (um below the impact face) of the sections of an fcc run's
    /// crack_sections.png, comma-separated [default: the middles of the block's quarters].
    #[arg(long, value_delimiter = ',')]
    sections: Vec<f64>,
    /// Check the config, the options and the output directory, then stop: nothing runs
    /// and nothing is written (exit 0 if the run would start, 2 if not).
    #[arg(long)]
    check: bool,
}

/// Which engine `brittle run` uses.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EngineChoice {
    /// The CPU engine.
    Cpu,
    /// The GPU engine; an error if there is no adapter.
    Gpu,
    /// The GPU if an adapter is found, else the CPU.
    Auto,
}

/// Whether the GPU engine can run `sample`; if not, `--engine auto` runs it on the CPU
/// engine, after a notice.
fn gpu_can_run(sample: &Sample) -> bool {
    match crate::engine::gpu::packing::check_compatible(&[sample]) {
        Ok(()) => true,
        Err(e) => {
            eprintln!("note: {e}; running on the CPU engine");
            false
        }
    }
}

/// The GPU `--engine` asks for: none for cpu; for gpu the adapter or an error; for auto a
/// hardware adapter if one is found.
fn requested_gpu(
    args: &RunArgs,
    precision: crate::config::Precision,
) -> Result<Option<crate::engine::gpu::Gpu>> {
    match args.engine {
        EngineChoice::Cpu => Ok(None),
        e => open_gpu(e == EngineChoice::Gpu, precision, args.adapter.as_deref()),
    }
}

/// A run on the FCC lattice on the engine asked for: `summary.json`, `timeseries.csv`,
/// the crack pictures by depth and in sections, and the exports xyz, dump and vtk at
/// `--frames`.
fn run_fcc(args: &RunArgs, config: &RunConfig) -> Result<()> {
    if args.engine == EngineChoice::Gpu {
        crate::engine::gpu::check_precision(config.precision)?;
    }
    if let Some(opt) = args.pictures.not_on_fcc() {
        return Err(Error::config(
            opt,
            "applies to the triangular lattice's pictures; an fcc run draws its own (crack.png coloured by depth, crack_sections.png; fields in sections at the sites)",
        ));
    }
    let e = args.pictures.extras(config.run.steps)?;
    let outputs = crate::experiments::fcc_run::FccOutputs {
        frames: e.frames.clone(),
        exports: e.exports.clone(),
        threads: args.threads,
        sections: args.sections.clone(),
        fields: e.fields.clone(),
        gif: e.gif,
        bonds: e.bonds,
    };
    crate::outputs::fcc_export::FccExports::new(&outputs.exports)?;
    let sample = crate::sample_fcc::FccSample::build(config)?;
    crate::outputs::fcc_pictures::check_sections(&sample, &outputs.sections)?;
    check_writable(&args.out, "--out")?;
    check_kind(&args.out, OutKind::Run)?;
    if args.check {
        println!(
            "config OK: an fcc block of {} x {} x {} ({} particles, {} bonds), {} steps; nothing was run or written",
            config.lattice.nx,
            config.lattice.ny,
            config.lattice.nz,
            sample.lattice.n_present(),
            sample.lattice.n_bonds(),
            config.run.steps
        );
        return Ok(());
    }
    let _lock = lock_dir(&args.out, "--out")?;
    let gpu = requested_gpu(args, config.precision)?;
    // With auto, what the GPU's kernels cannot run (bond classes of different stiffness)
    // runs on the CPU.
    let kernels = crate::engine::fcc::FccFused::<f32>::kernels_apply(&sample);
    let gpu = gpu.filter(|_| args.engine != EngineChoice::Auto || kernels);
    let bar = progress_bar(config.run.steps);
    let s = crate::experiments::fcc_run::run_fcc_sample(
        &sample,
        config,
        &outputs,
        (gpu.as_ref(), &args.out),
        &mut |t| bar.set_position(t as u64),
    )?;
    bar.finish_and_clear();
    println!(
        "{} {} fcc: {} particles, {} bonds, {} loaded; broken during the run N_d = {}, pre-broken {}; first break at step {}; {:.2} s on {} thread{} ({:.3e} particle-steps/s). Outputs in {}",
        s.engine.engine,
        s.engine.precision,
        s.n_particles,
        s.n_bonds,
        s.n_loaded,
        s.n_broken,
        s.n_prebroken,
        s.first_break_step.map_or("-".to_string(), |v| v.to_string()),
        s.wall_seconds,
        s.engine.threads,
        if s.engine.threads == 1 { "" } else { "s" },
        s.particle_steps_per_second,
        args.out.display()
    );
    Ok(())
}

/// A progress bar of `steps` steps (hidden automatically when stderr is not a terminal).
fn progress_bar(steps: u32) -> ProgressBar {
    ProgressBar::new(steps as u64).with_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] step {pos}/{len} ({eta} left)")
            .expect("valid template")
            .progress_chars("=> "),
    )
}

/// Builds the sample, runs it with a progress bar and writes the outputs.
pub fn run(args: RunArgs) -> Result<()> {
    let text = super::read_config(args.config.as_deref())?;
    crate::config::check_keys_once(&args.set, "--set")?;
    super::note_unused_adapter(args.engine == EngineChoice::Cpu, args.adapter.as_deref());
    let config = RunConfig::from_json_with_overrides(text.as_deref(), &args.set)?;
    if config.lattice.kind == LatticeKind::Fcc {
        return run_fcc(&args, &config);
    }
    if !args.sections.is_empty() {
        return Err(Error::config(
            "--sections",
            "draws sections of a 3D block: give lattice.kind = \"fcc\"",
        ));
    }
    Sample::check(&config)?;
    let extras = args.pictures.extras(config.run.steps)?;
    crate::outputs::fields::check_2d(&extras.fields)?;
    if args.engine == EngineChoice::Gpu {
        crate::engine::gpu::check_precision(config.precision)?;
    }
    check_writable(&args.out, "--out")?;
    check_kind(&args.out, OutKind::Run)?;
    if args.check {
        println!(
            "config OK: a {} x {} run of {} steps; nothing was run or written",
            config.lattice.nx, config.lattice.ny, config.run.steps
        );
        return Ok(());
    }
    let _lock = lock_dir(&args.out, "--out")?;
    let gpu = requested_gpu(&args, config.precision)?;
    let sample = Sample::build(&config)?;
    let gpu = gpu.filter(|_| args.engine != EngineChoice::Auto || gpu_can_run(&sample));
    let bar = progress_bar(sample.steps);
    let mut progress = |step: u32| {
        bar.set_position(step as u64);
        Ok(())
    };
    let s = match &gpu {
        Some(g) => run_and_write_gpu(&sample, g, &extras, &args.out, &mut progress)?,
        None => run_and_write(
            &sample,
            cpu_engine_threads(&sample, args.threads)?.as_mut(),
            &extras,
            &args.out,
            &mut progress,
        )?,
    };
    bar.finish_and_clear();
    println!(
        "{} {}: {} particles, {} bonds; broken during the run N_d = {} (matrix {}, GB {}), pre-broken {}, N_t = {}; first break at step {}; {:.2} s on {} thread{} ({:.3e} particle-steps/s). Outputs in {}",
        s.engine,
        s.precision,
        s.n_particles,
        s.n_bonds,
        s.n_broken,
        s.n_broken_matrix,
        s.n_broken_gb,
        s.n_prebroken,
        s.n_broken_total,
        s.first_break_step.map_or("-".to_string(), |v| v.to_string()),
        s.wall_seconds,
        s.threads,
        if s.threads == 1 { "" } else { "s" },
        s.particle_steps_per_second,
        args.out.display()
    );
    println!(
        "fragments: {} (largest {} of {} particles); material {} ({} rule, G_c = {:.3} J/m^2)",
        s.n_fragments,
        s.largest_fragment,
        s.n_particles,
        s.material.name,
        s.material_lattice.griffith.name(),
        s.material_lattice.g_c_j_m2
    );
    if let Some(g) = &sample.microstructure.grains {
        println!(
            "grains: {} (mean radius {:.2} r0{}), {} GB bonds",
            g.n_grains,
            g.radius,
            g.target_radius
                .map_or(String::new(), |t| format!(", target {t}")),
            g.n_gb_bonds
        );
    }
    Ok(())
}
