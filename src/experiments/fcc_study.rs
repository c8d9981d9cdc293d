//! A study's runs on the FCC lattice ([`crate::experiments::runner`] hands them here): each
//! run's record on the CPU, or on the GPU in batches of replicas.

use std::time::Instant;

use rayon::prelude::*;

use crate::config::{LatticeKind, RunConfig};
use crate::engine::fcc::FccFused;
use crate::engine::gpu::fcc::{max_replicas, FccBatchKey, GpuFccBatch};
use crate::engine::gpu::Gpu;
use crate::engine::{observation_steps, RunRecord};
use crate::error::{Error, Result};
use crate::experiments::fcc_run::record_fcc;
use crate::experiments::records::RunRow;
use crate::experiments::runner::StudyOptions;
use crate::experiments::study::{RunSpec, Study};
use crate::sample_fcc::FccSample;

/// Whether `config` is an fcc run.
pub fn is_fcc(config: &RunConfig) -> bool {
    config.lattice.kind == LatticeKind::Fcc
}

/// Whether the GPU's FCC kernels can run `config` (every bond class of one stiffness),
/// decided without building the sample.
pub fn runs_on_gpu(config: &RunConfig) -> bool {
    FccSample::classes_of(config)
        .map(|(c, spacing)| FccFused::<f32>::applies_to(&c, spacing, config.run.breaking))
        .unwrap_or(false)
}

/// The record of `spec`, run on `gpu` if given, else on one CPU thread; `check` gets the
/// step after each observation and may end the run (an interruption).
pub fn run_fcc(
    study: &Study,
    spec: &RunSpec,
    gpu: Option<&Gpu>,
    check: &mut dyn FnMut(u32) -> Result<()>,
) -> Result<RunRow> {
    let sample = FccSample::build(&spec.config)?;
    let record = record_fcc(&sample, &spec.config, gpu, 1, check)?;
    let params = &study.conditions[spec.condition].params;
    Ok(RunRow::of_fcc(spec, params, &sample, &record))
}

/// Runs the fcc runs `pending` on the GPU in replica batches: runs whose configs differ
/// only in seed, microstructure and pulse height or shape go together, `opts.gpu_batch` at
/// a time (fewer where the adapter's bindings say so), their samples built on
/// `opts.threads` CPU threads. Each batch's records go to `sink` when it ends.
pub fn execute_gpu_fcc(
    study: &Study,
    pending: &[&RunSpec],
    gpu: &Gpu,
    opts: &StudyOptions,
    sink: &mut dyn FnMut(&RunRow) -> Result<()>,
) -> Result<Vec<RunRow>> {
    let mut groups: Vec<(serde_json::Value, Vec<&RunSpec>)> = Vec::new();
    for &spec in pending {
        let k = batch_config_key(&spec.config);
        match groups.iter_mut().find(|(g, _)| *g == k) {
            Some((_, v)) => v.push(spec),
            None => groups.push((k, vec![spec])),
        }
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| Error::Other(format!("could not start {} threads: {e}", opts.threads)))?;
    let mut out = Vec::with_capacity(pending.len());
    for (_, specs) in groups {
        for chunk in specs.chunks(opts.gpu_batch.max(1)) {
            let samples: Vec<FccSample> = pool.install(|| {
                chunk
                    .par_iter()
                    .map(|s| FccSample::build(&s.config))
                    .collect::<Result<_>>()
            })?;
            // The key of the built samples decides (it sees the derived constants).
            let mut batches: Vec<(FccBatchKey, Vec<usize>)> = Vec::new();
            for (i, s) in samples.iter().enumerate() {
                let k = FccBatchKey::of(s);
                match batches.iter_mut().find(|(b, _)| *b == k) {
                    Some((_, v)) => v.push(i),
                    None => batches.push((k, vec![i])),
                }
            }
            for (_, members) in batches {
                let most = max_replicas(&gpu.ctx.limits, &samples[members[0]])?;
                for part in members.chunks(most.max(1)) {
                    let batch: Vec<&FccSample> = part.iter().map(|&i| &samples[i]).collect();
                    let config = &chunk[part[0]].config;
                    let records =
                        record_fcc_batch(&batch, config, gpu, &mut |_| opts.stop.check())?;
                    for (&i, record) in part.iter().zip(&records) {
                        let spec = chunk[i];
                        let params = &study.conditions[spec.condition].params;
                        let row = RunRow::of_fcc(spec, params, &samples[i], record);
                        sink(&row)?;
                        out.push(row);
                    }
                }
            }
        }
    }
    Ok(out)
}

/// What runs sharing a GPU batch have in common: `config` without the seed, the
/// microstructure and the pulse's height and shape in time (each replica has its own bond
/// limits and loads).
fn batch_config_key(config: &RunConfig) -> serde_json::Value {
    let mut v = serde_json::to_value(config).expect("a config serialises");
    if let Some(o) = v.as_object_mut() {
        o.remove("seed");
        o.remove("microstructure");
        if let Some(i) = o.get_mut("impact").and_then(|i| i.as_object_mut()) {
            for k in ["f_max", "rise_steps", "fall_steps", "profile"] {
                i.remove(k);
            }
        }
    }
    v
}

/// The records of `samples` (built from configs that differ from `config` only where
/// [`batch_config_key`] allows) run together in one GPU batch, observed every
/// `run.observe_every` steps; `check` gets the step after each observation and may end
/// the runs (an interruption). Each record's `wall_seconds` is the batch's.
pub fn record_fcc_batch(
    samples: &[&FccSample],
    config: &RunConfig,
    gpu: &Gpu,
    check: &mut dyn FnMut(u32) -> Result<()>,
) -> Result<Vec<RunRecord>> {
    let mut e = GpuFccBatch::new(gpu, samples)?;
    let at = observation_steps(config.run.steps, config.run.observe_every);
    let mut observations = vec![Vec::with_capacity(at.len()); samples.len()];
    let mut wall = 0.0;
    for t in at {
        let t0 = Instant::now();
        e.advance(t - e.step())?;
        wall += t0.elapsed().as_secs_f64();
        for (o, x) in observations.iter_mut().zip(e.observe_all()?) {
            o.push(x);
        }
        check(t)?;
    }
    observations
        .into_iter()
        .enumerate()
        .map(|(k, observations)| {
            Ok(RunRecord {
                info: e.info(),
                observations,
                break_steps: e.break_steps(k)?,
                wall_seconds: wall,
            })
        })
        .collect()
}
