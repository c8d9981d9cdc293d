//! `brittle run`

use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use crate::config::RunConfig;
use crate::engine::run_with_frames;
use crate::error::Result;
use crate::experiments::ensemble::{cpu_engine, open_gpu};
use crate::outputs::extras::{Extras, Trajectories};
use crate::outputs::{self, files::clear_finished_marker};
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
    /// Steps for crack-map frames (and field pictures and exports), e.g. 250,500,1000,2500,5000.
    #[arg(long, value_delimiter = ',')]
    frames: Vec<u32>,
    /// Field pictures at each frame: speed, energy, sxx, syy, sxy.
    #[arg(long, value_delimiter = ',')]
    fields: Vec<String>,
    /// Displacement magnification of the field pictures.
    #[arg(long, default_value_t = 50.0)]
    magnify: f64,
    /// Exports at each frame: xyz (extended XYZ, OVITO), dump (LAMMPS text dump), vtk (ParaView).
    #[arg(long, value_delimiter = ',')]
    export: Vec<String>,
    /// Also write crack.gif, an animation of crack growth.
    #[arg(long)]
    gif: bool,
    /// Engine: cpu, gpu (f32 only), or auto (the GPU if an adapter is found, else the CPU).
    #[arg(long, value_enum, default_value_t = EngineChoice::Cpu)]
    engine: EngineChoice,
    /// GPU adapter: the first whose name contains this (case-insensitive); see `brittle info`.
    #[arg(long)]
    adapter: Option<String>,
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

/// Builds the sample, runs it with a progress bar and writes the outputs.
pub fn run(args: RunArgs) -> Result<()> {
    let text = super::read_config(args.config.as_deref())?;
    let config = RunConfig::from_json_with_overrides(text.as_deref(), &args.set)?;
    let sample = Sample::build(&config)?;
    let mut extras = Extras {
        frames: args.frames.clone(),
        fields: args
            .fields
            .iter()
            .map(|f| f.parse())
            .collect::<Result<_>>()?,
        magnify: args.magnify,
        exports: args
            .export
            .iter()
            .map(|f| f.parse())
            .collect::<Result<_>>()?,
        gif: args.gif,
    };
    extras.check(&sample)?;
    let gpu = match args.engine {
        EngineChoice::Cpu => None,
        e => open_gpu(
            e == EngineChoice::Gpu,
            sample.config.precision,
            args.adapter.as_deref(),
        )?,
    };
    std::fs::create_dir_all(&args.out).map_err(|e| crate::Error::io(&args.out, e))?;
    clear_finished_marker(&args.out)?;
    // Hidden automatically when stderr is not a terminal.
    let bar = ProgressBar::new(sample.steps as u64).with_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] step {pos}/{len} ({eta} left)")
            .expect("valid template")
            .progress_chars("=> "),
    );
    let mut traj = Trajectories::default();
    let mut engine: Box<dyn crate::engine::Engine + '_> = match &gpu {
        Some(g) => Box::new(crate::engine::gpu::GpuEngine::new(g, &sample)?),
        None => cpu_engine(&sample),
    };
    let record = run_with_frames(
        engine.as_mut(),
        &sample,
        &extras.state_steps(),
        &mut |f| extras.on_frame(&args.out, &sample, &f, &mut traj),
        &mut |step| bar.set_position(step as u64),
    )?;
    drop(engine);
    bar.finish_and_clear();
    extras.finish(&args.out, &sample, &record, traj)?;
    let s = outputs::write_run(&args.out, &sample, &record)?;
    println!(
        "{} {}: {} particles, {} bonds; broken during the run N_d = {} (matrix {}, GB {}), pre-broken {}, N_t = {}; first break at step {}; {:.2} s ({:.3e} particle-steps/s). Outputs in {}",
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
        s.particle_steps_per_second,
        args.out.display()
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
