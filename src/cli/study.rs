//! `brittle study` and `brittle merge`

use std::path::PathBuf;

use std::sync::Arc;

use clap::Args;

use super::pictures::PictureArgs;
use super::run::EngineChoice;
use crate::config::Precision;
use crate::engine::gpu::Gpu;
use crate::experiments::ensemble::{cpu_engine, open_gpu};
use crate::experiments::single::run_and_write;

use crate::error::{Error, Result};
use crate::experiments::fcc_study::is_fcc;
use crate::experiments::merge::merge;
use crate::experiments::runner::{
    check_study_dir, check_study_resources, run_study, Shard, StudyOptions,
};
use crate::experiments::study::{in_condition, Study};
use crate::outputs::lock::{check_kind, check_writable, lock_dir, OutKind};
use crate::resources::worker_threads;
use crate::sample::Sample;

/// Arguments of `brittle study`.
#[derive(Args, Debug)]
pub struct StudyArgs {
    /// Study file (JSON): base, grid and/or conditions, seeds, seed.
    file: PathBuf,
    /// Output directory; running again into it resumes.
    #[arg(long)]
    out: PathBuf,
    /// CPU worker threads (0 = all cores).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0)]
    threads: usize,
    /// Run only slice K of N (0 <= K < N), e.g. a Slurm array task; combine with `brittle merge`.
    #[arg(long)]
    shard: Option<Shard>,
    /// Engine: cpu (threads over runs), gpu (replica batches, f32), or auto.
    #[arg(long, value_enum, default_value_t = EngineChoice::Cpu)]
    engine: EngineChoice,
    /// GPU adapter (name substring); see `brittle info`.
    #[arg(long)]
    adapter: Option<String>,
    /// Most replicas per GPU batch.
    #[arg(long, allow_negative_numbers = true, default_value_t = 512, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=65536))]
    gpu_batch: usize,
    /// Redo run N of the study alone and write its full run outputs (crack map, bonds, and the
    /// picture options below) to --out.
    #[arg(long, value_name = "N")]
    single: Option<usize>,
    /// After the study, redo the first seed of each condition and write its full run outputs
    /// (with the picture options below; an fcc condition's `brittle run` outputs, its
    /// pictures by depth and in sections) to OUT/maps/condition_NNNN.
    #[arg(long)]
    maps: bool,
    #[command(flatten)]
    pictures: PictureArgs,
    /// Check the study file, every condition, the options, the memory and the output
    /// directory, then stop: nothing runs and nothing is written (exit 0 or 2).
    #[arg(long)]
    check: bool,
}

/// Arguments of `brittle merge`.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Shard output directories of one study.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Directory for the combined outputs.
    #[arg(long)]
    out: PathBuf,
}

/// Runs or resumes a study, or redoes one of its runs. Everything (the study file, every
/// condition's run config, the picture options, the output directory, the memory) is
/// checked before anything is written.
pub fn study(args: StudyArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.file)
        .map_err(|e| Error::config("study", format!("cannot read {}: {e}", args.file.display())))?;
    let study = Study::from_json(&text)?;
    let (threads, note) = worker_threads(args.threads);
    if let Some(n) = note {
        eprintln!("{n}");
    }
    if let Some(n) = args.single {
        return single(&args, &study, n);
    }
    let map_extras = if args.maps {
        study
            .conditions
            .iter()
            .map(|c| {
                let spec = study.first_run(c.index);
                if is_fcc(&spec.config) {
                    if let Some(opt) = args.pictures.first_given() {
                        return Err(in_condition(c, fcc_draws_its_own(opt)));
                    }
                }
                let extras = args
                    .pictures
                    .extras(spec.config.run.steps)
                    .and_then(|x| crate::outputs::fields::check_2d(&x.fields).map(|()| x));
                extras.map_err(|e| in_condition(c, e))
            })
            .collect::<Result<Vec<_>>>()?
    } else {
        if let Some(opt) = args.pictures.first_given() {
            return Err(Error::config(
                opt,
                "applies to the pictured runs of --maps or --single; a study alone writes no pictures",
            ));
        }
        vec![]
    };
    let f32_only = study
        .runs
        .iter()
        .all(|r| r.config.precision == Precision::F32);
    super::note_unused_adapter(args.engine == EngineChoice::Cpu, args.adapter.as_deref());
    if args.engine == EngineChoice::Gpu && !f32_only {
        crate::engine::gpu::check_precision(Precision::F64)?;
    }
    check_writable(&args.out, "--out")?;
    check_kind(&args.out, OutKind::Study)?;
    let mut opts = StudyOptions {
        gpu_batch: args.gpu_batch,
        ..StudyOptions::cpu(threads, args.shard)
    };
    if args.check {
        check_study_resources(&study, &opts, args.engine == EngineChoice::Gpu)?;
        check_study_dir(&study, &args.out, args.shard)?;
        println!(
            "study OK: {} conditions, {} runs; nothing was run or written",
            study.conditions.len(),
            study.runs.len()
        );
        return Ok(());
    }
    opts.gpu = open_engine(args.engine, args.adapter.as_deref(), f32_only)?;
    let n = run_study(&study, &args.out, &opts)?;
    for (c, extras) in study.conditions.iter().zip(&map_extras) {
        let config = &study.first_run(c.index).config;
        let dir = args
            .out
            .join("maps")
            .join(format!("condition_{:04}", c.index));
        if is_fcc(config) {
            let outputs = crate::experiments::fcc_run::FccOutputs::default();
            crate::experiments::fcc_run::run_fcc(config, &outputs, None, &dir, &mut |_| {})?;
            continue;
        }
        let sample = Sample::build(config)?;
        run_and_write(
            &sample,
            cpu_engine(&sample).as_mut(),
            extras,
            &dir,
            &mut |_| Ok(()),
        )?;
    }
    let what = match args.shard {
        Some(s) => format!("shard {}/{}", s.index, s.count),
        None => "study".into(),
    };
    println!(
        "{what}: {} conditions, {} runs in the study; {n} run now; outputs in {}",
        study.conditions.len(),
        study.runs.len(),
        args.out.display()
    );
    Ok(())
}

/// `brittle study --single N`: run N alone with its full run outputs.
fn single(args: &StudyArgs, study: &Study, n: usize) -> Result<()> {
    let spec = study.runs.get(n).ok_or_else(|| {
        Error::config(
            "--single",
            format!(
                "must be a run index between 0 and {}, got {n}",
                study.runs.len() - 1
            ),
        )
    })?;
    if is_fcc(&spec.config) {
        if let Some(opt) = args.pictures.first_given() {
            return Err(fcc_draws_its_own(opt));
        }
    }
    let extras = args
        .pictures
        .extras(spec.config.run.steps)
        .and_then(|x| crate::outputs::fields::check_2d(&x.fields).map(|()| x))
        .map_err(|e| in_condition(&study.conditions[spec.condition], e))?;
    check_writable(&args.out, "--out")?;
    check_kind(&args.out, OutKind::Run)?;
    if args.check {
        println!("run {n} OK; nothing was run or written");
        return Ok(());
    }
    let _lock = lock_dir(&args.out, "--out")?;
    if spec.config.lattice.kind == crate::config::LatticeKind::Fcc {
        return single_fcc(args, spec, n);
    }
    let sample = Sample::build(&spec.config)?;
    let s = run_and_write(
        &sample,
        cpu_engine(&sample).as_mut(),
        &extras,
        &args.out,
        &mut |_| Ok(()),
    )?;
    println!(
        "run {n} (condition {}, replica {}, seed {}): N_d = {}, N_t = {}; outputs in {}",
        spec.condition,
        spec.replica,
        spec.seed,
        s.n_broken,
        s.n_broken_total,
        args.out.display()
    );
    Ok(())
}

/// Merges shard directories.
pub fn merge_cmd(args: MergeArgs) -> Result<()> {
    merge(&args.dirs, &args.out)?;
    println!(
        "merged {} directories into {}",
        args.dirs.len(),
        args.out.display()
    );
    Ok(())
}

/// Arguments of `brittle paper`.
#[derive(Args, Debug)]
pub struct PaperArgs {
    /// Output directory; running again into it resumes.
    #[arg(long)]
    out: PathBuf,
    /// A reduced version (a few seeds, fewer conditions) for a first look.
    #[arg(long)]
    quick: bool,
    /// Run the study in 3D: on an fcc block of 100 x 101 x N layers (at least 8, for the
    /// polycrystals' grains; docs/3d.md).
    #[arg(long, value_name = "N")]
    fcc_layers: Option<usize>,
    /// CPU worker threads (0 = all cores).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0)]
    threads: usize,
    /// Engine: cpu (threads over runs), gpu (replica batches), or auto.
    #[arg(long, value_enum, default_value_t = EngineChoice::Cpu)]
    engine: EngineChoice,
    /// GPU adapter (name substring); see `brittle info`.
    #[arg(long)]
    adapter: Option<String>,
}

/// Opens the GPU the engine choice asks for (`None` for the CPU); `f32_only` says whether
/// every run is in f32, which the GPU engine needs.
fn open_engine(
    engine: EngineChoice,
    adapter: Option<&str>,
    f32_only: bool,
) -> Result<Option<Arc<Gpu>>> {
    if engine == EngineChoice::Cpu {
        return Ok(None);
    }
    let precision = if f32_only {
        Precision::F32
    } else {
        Precision::F64
    };
    Ok(open_gpu(engine == EngineChoice::Gpu, precision, adapter)?.map(Arc::new))
}

/// Runs the source study of MODEL.md section 7 and writes its figures and report.
pub fn paper(args: PaperArgs) -> Result<()> {
    let start = std::time::Instant::now();
    super::note_unused_adapter(args.engine == EngineChoice::Cpu, args.adapter.as_deref());
    let (threads, note) = worker_threads(args.threads);
    if let Some(n) = note {
        eprintln!("{n}");
    }
    check_writable(&args.out, "--out")?;
    let lattice = args.fcc_layers.map_or(
        crate::experiments::paper::Lattice::Triangle,
        crate::experiments::paper::Lattice::Fcc,
    );
    crate::experiments::paper::run_paper(
        &args.out,
        args.quick,
        lattice,
        &StudyOptions {
            gpu: open_engine(args.engine, args.adapter.as_deref(), true)?,
            ..StudyOptions::cpu(threads, None)
        },
    )?;
    println!(
        "source study{}: figures and report.md in {} ({:.1} s)",
        if args.quick { " (quick)" } else { "" },
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The error for a picture option `opt` given to an fcc run.
fn fcc_draws_its_own(opt: &str) -> Error {
    Error::config(
        opt,
        "applies to the triangular lattice's pictures; an fcc run draws its own (crack.png by depth, crack_sections.png)",
    )
}

/// `--single N` of an fcc run: the outputs of `brittle run` on its config (summary, time
/// series, the pictures by depth and in sections).
fn single_fcc(args: &StudyArgs, spec: &crate::experiments::study::RunSpec, n: usize) -> Result<()> {
    let outputs = crate::experiments::fcc_run::FccOutputs::default();
    let s =
        crate::experiments::fcc_run::run_fcc(&spec.config, &outputs, None, &args.out, &mut |_| {})?;
    println!(
        "run {n} (condition {}, replica {}, seed {}): N_d = {}, pre-broken {}; outputs in {}",
        spec.condition,
        spec.replica,
        spec.seed,
        s.n_broken,
        s.n_prebroken,
        args.out.display()
    );
    Ok(())
}
