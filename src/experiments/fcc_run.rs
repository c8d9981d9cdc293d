//! One run on the FCC lattice, start to finish: build, step with observations every
//! `run.observe_every` steps and exports at the frames asked for, write the outputs
//! ([`crate::outputs::fcc`], [`crate::outputs::fcc_export`]).

use std::path::Path;
use std::time::Instant;

use crate::config::{Precision, RunConfig};
use crate::engine::fcc::{FccEngine, FccStepping};
use crate::engine::gpu::fcc::GpuFccEngine;
use crate::engine::gpu::Gpu;
use crate::engine::{first_break_step, observation_steps};
use crate::error::{Error, Result};
use crate::outputs::bonds_table::BondRows;
use crate::outputs::export::Format;
use crate::outputs::fcc::{self as out, FccConstants, FccSummary};
use crate::outputs::fcc_export::{FccExports, FccFrame};
use crate::outputs::fcc_pictures::{crack_pictures, face_picture};
use crate::outputs::files::{clear_run_outputs, write_atomic};
use crate::sample_fcc::FccSample;

/// What an FCC run writes besides its summary, time series and tables: at each of
/// `frames`, the crack projection (`frames/crack_STEP.png`), field pictures and exports.
#[derive(Clone, Debug, Default)]
pub struct FccOutputs {
    /// Steps of the exported frames (ascending).
    pub frames: Vec<u32>,
    /// Formats (xyz, dump, vtk).
    pub exports: Vec<Format>,
    /// CPU threads (0 = every core from 100,000 particles on, else one).
    pub threads: usize,
    /// Depths of the sections picture, um (empty: the quarters' middles).
    pub sections: Vec<f64>,
    /// Field pictures at each frame (speed, energy).
    pub fields: Vec<crate::outputs::fields::Field>,
    /// Whether to write `crack.gif`.
    pub gif: bool,
    /// Which bonds `bonds.csv` lists.
    pub bonds: BondRows,
}

/// Runs `config` (an fcc config) on the GPU engine when `gpu` is given (f32), else on the
/// CPU engine in its precision, and writes the outputs into `dir`; `progress` gets the
/// step after each observation.
pub fn run_fcc(
    config: &RunConfig,
    outputs: &FccOutputs,
    gpu: Option<&Gpu>,
    dir: &Path,
    progress: &mut dyn FnMut(u32),
) -> Result<FccSummary> {
    let sample = FccSample::build(config)?;
    run_fcc_sample(&sample, config, outputs, (gpu, dir), progress)
}

/// [`run_fcc`] of `sample`, already built from `config` (so a caller that checked it
/// does not build a second one).
pub fn run_fcc_sample(
    sample: &FccSample,
    config: &RunConfig,
    outputs: &FccOutputs,
    (gpu, dir): (Option<&Gpu>, &Path),
    progress: &mut dyn FnMut(u32),
) -> Result<FccSummary> {
    crate::outputs::fcc_pictures::check_sections(sample, &outputs.sections)?;
    let mut engine = engine_for(sample, config, gpu, cpu_threads(sample, outputs.threads))?;
    go(sample, engine.as_mut(), config, outputs, dir, progress)
}

/// The engine a run of `sample` gets: the GPU's (f32 only) when `gpu` is given, else the
/// CPU's in the config's precision on `threads` threads.
pub fn engine_for<'s>(
    sample: &'s FccSample,
    config: &RunConfig,
    gpu: Option<&Gpu>,
    threads: usize,
) -> Result<Box<dyn FccStepping + Send + 's>> {
    if gpu.is_some() && !crate::engine::fcc::FccFused::<f32>::kernels_apply(sample) {
        return Err(Error::config(
            "microstructure",
            "is not run by the GPU's FCC kernels yet (they take one bond stiffness: phases that differ in a or r0 do not): use --engine cpu, or auto",
        ));
    }
    Ok(match (gpu, config.precision) {
        (Some(g), Precision::F32) => Box::new(GpuFccEngine::new(g, sample)?),
        (Some(_), Precision::F64) => {
            return Err(Error::config(
                "precision",
                "must be \"f32\" on the GPU engine, got \"f64\"",
            ))
        }
        (None, Precision::F32) => Box::new(FccEngine::<f32>::with_threads(sample, threads)?),
        (None, Precision::F64) => Box::new(FccEngine::<f64>::with_threads(sample, threads)?),
    })
}

/// CPU threads for a run: `threads`, or with 0 every core from 100,000 particles on.
pub fn cpu_threads(s: &FccSample, threads: usize) -> usize {
    match threads {
        0 if s.lattice.n_particles() >= 100_000 => {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        }
        0 => 1,
        n => n,
    }
}

fn go(
    s: &FccSample,
    e: &mut dyn FccStepping,
    config: &RunConfig,
    outputs: &FccOutputs,
    dir: &Path,
    progress: &mut dyn FnMut(u32),
) -> Result<FccSummary> {
    let mut exports = FccExports::new(&outputs.exports)?;
    let frames = &outputs.frames[..];
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    clear_run_outputs(dir)?;
    let run = simulate_fcc(
        s,
        e,
        config,
        frames,
        &mut |f| {
            let frames_dir = dir.join("frames");
            std::fs::create_dir_all(&frames_dir).map_err(|e| Error::io(&frames_dir, e))?;
            face_picture(s, &f.break_steps)?
                .write(&frames_dir.join(format!("crack_{:06}.png", f.step)))?;
            for &field in &outputs.fields {
                let pic =
                    crate::outputs::fcc_fields::field_picture(s, &f, field, &outputs.sections)?;
                let fields = dir.join("fields");
                std::fs::create_dir_all(&fields).map_err(|e| Error::io(&fields, e))?;
                pic.write(&fields.join(format!("{}_{:06}.png", field.name(), f.step)))?;
            }
            exports.on_frame(dir, s, f)
        },
        &mut |t| {
            progress(t);
            Ok(())
        },
    )?;
    exports.finish(dir, s)?;
    if outputs.gif {
        let gif =
            crate::outputs::fcc_pictures::crack_gif(s, &run.break_steps, config.run.steps, 50, 80)?;
        write_atomic(&dir.join("crack.gif"), &gif)?;
    }
    write_fcc_run(dir, s, &run, &outputs.sections, outputs.bonds)?;
    Ok(run.summary)
}

/// A finished FCC run in memory: its observations, the final break states and its
/// summary.
pub struct FccRun {
    /// Counts and energies every `run.observe_every` steps (and at the last).
    pub observations: Vec<crate::engine::Observation>,
    /// Break state of every bond at the end.
    pub break_steps: Vec<u32>,
    /// What `summary.json` holds.
    pub summary: FccSummary,
    /// The largest crack's extent at each observation, um (`timeseries.csv`'s last
    /// column).
    pub crack_advance_um: Vec<f64>,
}

/// Runs `e` (at step 0 on `s`, built from `config`) to `run.steps`, observing every
/// `run.observe_every` steps; `on_frame` gets the state at each step of `frames`
/// (ascending) and `check` the step after each observation or frame (an error ends the
/// run, e.g. an interruption).
pub fn simulate_fcc(
    s: &FccSample,
    e: &mut dyn FccStepping,
    config: &RunConfig,
    frames: &[u32],
    on_frame: &mut dyn FnMut(FccFrame) -> Result<()>,
    check: &mut dyn FnMut(u32) -> Result<()>,
) -> Result<FccRun> {
    let observe = observation_steps(config.run.steps, config.run.observe_every);
    let mut at: Vec<u32> = observe.iter().chain(frames).copied().collect();
    at.sort_unstable();
    at.dedup();
    let mut obs = Vec::with_capacity(observe.len());
    let mut wall = 0.0;
    for &t in &at {
        let t0 = Instant::now();
        e.advance(t - e.step())?;
        wall += t0.elapsed().as_secs_f64();
        if observe.binary_search(&t).is_ok() {
            obs.push(e.observe()?);
        }
        if frames.binary_search(&t).is_ok() {
            on_frame(FccFrame {
                step: t,
                u: e.displacements()?,
                v: e.velocities()?,
                break_steps: e.break_steps()?,
            })?;
        }
        check(t)?;
    }
    let states = e.break_steps()?;
    let steps: Vec<u32> = obs.iter().map(|o| o.step).collect();
    let cracks = crate::observers::cracks::fcc_cracks(&s.lattice, &states, &steps, s.dt);
    let summary = summary_of(s, e.info(), config, (&obs, &cracks), &states, wall);
    Ok(FccRun {
        observations: obs,
        break_steps: states,
        summary,
        crack_advance_um: cracks.advance.iter().map(|a| a * 1e6).collect(),
    })
}

/// The summary of a run of `s` on an engine described by `engine`, with its observations
/// and cracks.
fn summary_of(
    s: &FccSample,
    engine: crate::engine::EngineInfo,
    config: &RunConfig,
    (obs, cracks): (
        &[crate::engine::Observation],
        &crate::observers::cracks::Cracks,
    ),
    states: &[u32],
    wall: f64,
) -> FccSummary {
    let last = obs.last().expect("at least step 0 is observed");
    let l = &s.lattice;
    let frags = crate::observers::fragments::fcc_fragments(l, states);
    let strength = out::strength(s, obs);
    FccSummary {
        version: env!("CARGO_PKG_VERSION"),
        strength_pa: strength.map(|(s, _)| s),
        failure_strain: strength.map(|(_, e)| e),
        residual_strength_pa: out::residual_strength(s, obs),
        stages: out::stage_summaries(s, obs, states),
        lattice_kind: "fcc",
        nx: s.lattice.nx,
        ny: s.lattice.ny,
        nz: s.lattice.nz,
        n_particles: s.lattice.n_present(),
        n_bonds: s.lattice.n_bonds(),
        material: s.material.clone(),
        lattice_constants: FccConstants::of(s),
        n_loaded: s.loaded.len(),
        f_max: s.pulse.f_max,
        engine,
        steps: config.run.steps,
        dt: s.dt,
        n_broken: last.broken.total,
        n_broken_matrix: last.broken.matrix,
        n_broken_gb: last.broken.gb,
        n_broken_by_orientation: out::orientation_counts(&last.broken),
        n_broken_by_class: crate::outputs::summary::broken_by_class(
            &s.classes,
            |b| s.bond_class[b] as usize,
            states,
        ),
        n_grains: s.grains.as_ref().map_or(0, |g| g.n_grains),
        grain_radius: s.grains.as_ref().map(|g| g.mean_radius()),
        n_gb_bonds: s.n_boundary_bonds(),
        phases: s.phases.clone(),
        n_prebroken: out::count_prebroken(states),
        n_broken_total: last.broken.total as usize + out::count_prebroken(states),
        n_fragments: frags.n_fragments,
        largest_fragment: frags.largest,
        n_cracks: cracks.n_cracks,
        max_crack_speed_m_s: cracks.max_speed,
        first_break_step: first_break_step(states),
        final_kinetic_j: last.kinetic,
        final_potential_j: last.potential,
        final_external_work_j: last.external_work,
        wall_seconds: wall,
        particle_steps_per_second: s.lattice.n_particles() as f64 * config.run.steps as f64
            / wall.max(1e-9),
        config: config.to_value(),
    }
}

/// Writes a finished run's files into `dir`: the crack pictures (sections at `sections`,
/// um; empty: the quarters' middles), `timeseries.csv`, the tables (`bonds.csv` listing
/// `rows`, fragments, stress-strain), and `summary.json` last.
pub fn write_fcc_run(
    dir: &Path,
    s: &FccSample,
    run: &FccRun,
    sections: &[f64],
    rows: BondRows,
) -> Result<()> {
    let [top, sections] = crack_pictures(s, &run.break_steps, sections)?;
    top.write(&dir.join("crack.png"))?;
    sections.write(&dir.join("crack_sections.png"))?;
    write_atomic(
        &dir.join("timeseries.csv"),
        out::timeseries_csv(s, &run.observations, &run.crack_advance_um).as_bytes(),
    )?;
    crate::outputs::fcc_tables::write_tables(dir, s, &run.observations, &run.break_steps, rows)?;
    out::write_summary(dir, &run.summary)
}

/// Runs `sample` (built from `config`) on the GPU when `gpu` is given, else on the CPU
/// engine in the config's precision on `threads` threads, observing every
/// `run.observe_every` steps, writing nothing (a study's run); `check` gets the step after
/// each observation and may end the run with an error (an interruption).
pub fn record_fcc(
    sample: &FccSample,
    config: &RunConfig,
    gpu: Option<&Gpu>,
    threads: usize,
    check: &mut dyn FnMut(u32) -> Result<()>,
) -> Result<crate::engine::RunRecord> {
    let mut e = engine_for(sample, config, gpu, threads)?;
    let at = observation_steps(config.run.steps, config.run.observe_every);
    let mut observations = Vec::with_capacity(at.len());
    let mut wall = 0.0;
    for t in at {
        let t0 = Instant::now();
        e.advance(t - e.step())?;
        wall += t0.elapsed().as_secs_f64();
        observations.push(e.observe()?);
        check(t)?;
    }
    Ok(crate::engine::RunRecord {
        info: e.info(),
        observations,
        break_steps: e.break_steps()?,
        wall_seconds: wall,
    })
}
