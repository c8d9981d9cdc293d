//! `runs.jsonl`: one JSON record per finished run, appended whole, read back on resume.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::engine::RunRecord;
use crate::error::{Error, Result};
use crate::experiments::study::RunSpec;
use crate::observers::broken_counts;
use crate::sample::Sample;

/// Broken-bond time series of one run, at its observation steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Observation steps.
    pub step: Vec<u32>,
    /// Bonds broken during the run (N_d) at each step.
    pub n_broken: Vec<u32>,
    /// Matrix bonds broken.
    pub matrix: Vec<u32>,
    /// Boundary bonds broken.
    pub gb: Vec<u32>,
}

/// The record of one finished run of a study. It holds no timings, so the same run gives
/// the same record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// Global run index in the study.
    pub run: usize,
    /// Condition index.
    pub condition: usize,
    /// Replica index within the condition.
    pub replica: u32,
    /// The run's seed (its config's `seed`); written as a string.
    #[serde(with = "crate::json::seed")]
    pub seed: u64,
    /// The condition's settings.
    pub params: Map<String, Value>,
    /// Engine that ran it.
    pub engine: String,
    /// Pre-broken bonds.
    pub n_prebroken: u32,
    /// N_d.
    pub n_broken: u32,
    /// N_t.
    pub n_broken_total: u32,
    /// Matrix bonds broken during the run.
    pub n_broken_matrix: u32,
    /// Boundary bonds broken during the run.
    pub n_broken_gb: u32,
    /// Boundary bonds in the sample.
    pub n_gb_bonds: u32,
    /// First break during the run.
    pub first_break_step: Option<u32>,
    /// Fragments at the end of the run (sets of particles joined by intact bonds).
    pub n_fragments: u32,
    /// Particles in the largest fragment at the end of the run.
    pub largest_fragment: u32,
    /// Peak stress of its tension tests, Pa (none without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strength_pa: Option<f64>,
    /// With stages: the peak stress of the last tension stage, Pa.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub residual_strength_pa: Option<f64>,
    /// Broken bonds over time.
    pub series: Series,
}

impl RunRow {
    /// The record of `spec` run as `record` on `sample`.
    pub fn new(
        spec: &RunSpec,
        params: &Map<String, Value>,
        sample: &Sample,
        record: &RunRecord,
    ) -> Self {
        let c = broken_counts(
            &sample.lattice,
            &sample.microstructure,
            &record.break_steps,
            u32::MAX - 1,
        );
        let pre = sample.microstructure.n_prebroken() as u32;
        let frags = crate::observers::fragments::fragments(
            &sample.lattice,
            &record.break_steps,
            u32::MAX - 1,
        );
        let obs = &record.observations;
        let summary = strengths(sample, record);
        RunRow {
            run: spec.index,
            condition: spec.condition,
            replica: spec.replica,
            seed: spec.seed,
            params: params.clone(),
            engine: record.info.engine.clone(),
            n_prebroken: pre,
            n_broken: c.total,
            n_broken_total: c.total + pre,
            n_broken_matrix: c.matrix,
            n_broken_gb: c.gb,
            n_gb_bonds: sample.microstructure.n_boundary_bonds() as u32,
            first_break_step: crate::engine::first_break_step(&record.break_steps),
            n_fragments: frags.n_fragments as u32,
            largest_fragment: frags.largest as u32,
            strength_pa: summary.strength_pa,
            residual_strength_pa: summary.residual_strength_pa,
            series: Series {
                step: obs.iter().map(|o| o.step).collect(),
                n_broken: obs.iter().map(|o| o.broken.total).collect(),
                matrix: obs.iter().map(|o| o.broken.matrix).collect(),
                gb: obs.iter().map(|o| o.broken.gb).collect(),
            },
        }
    }
}

impl RunRow {
    /// The record of `spec` run as `record` on the FCC block `sample`.
    pub fn of_fcc(
        spec: &RunSpec,
        params: &Map<String, Value>,
        sample: &crate::sample_fcc::FccSample,
        record: &RunRecord,
    ) -> Self {
        let obs = &record.observations;
        let last = obs.last().expect("step 0 is observed").broken;
        let pre = sample.prebroken.iter().filter(|&&b| b).count() as u32;
        let l = &sample.lattice;
        let frags = crate::observers::fragments::fcc_fragments(l, &record.break_steps);
        RunRow {
            run: spec.index,
            condition: spec.condition,
            replica: spec.replica,
            seed: spec.seed,
            params: params.clone(),
            engine: record.info.engine.clone(),
            n_prebroken: pre,
            n_broken: last.total,
            n_broken_total: last.total + pre,
            n_broken_matrix: last.matrix,
            n_broken_gb: last.gb,
            n_gb_bonds: sample.n_boundary_bonds() as u32,
            first_break_step: crate::engine::first_break_step(&record.break_steps),
            n_fragments: frags.n_fragments as u32,
            largest_fragment: frags.largest as u32,
            strength_pa: crate::outputs::fcc::strength(sample, obs).map(|(s, _)| s),
            residual_strength_pa: crate::outputs::fcc::residual_strength(sample, obs),
            series: Series {
                step: obs.iter().map(|o| o.step).collect(),
                n_broken: obs.iter().map(|o| o.broken.total).collect(),
                matrix: obs.iter().map(|o| o.broken.matrix).collect(),
                gb: obs.iter().map(|o| o.broken.gb).collect(),
            },
        }
    }
}

/// The strength and residual strength of a run (see [`crate::outputs::summary`]).
struct Strengths {
    strength_pa: Option<f64>,
    residual_strength_pa: Option<f64>,
}

fn strengths(sample: &Sample, record: &RunRecord) -> Strengths {
    if !sample.stages.any_tension() {
        return Strengths {
            strength_pa: None,
            residual_strength_pa: None,
        };
    }
    let s = crate::outputs::summary::Summary::new(sample, record);
    Strengths {
        strength_pa: s.strength_pa,
        residual_strength_pa: s.residual_strength_pa,
    }
}

/// One line of a `runs.jsonl` as read back: its 1-based line number and its record, or
/// why it is not one.
#[derive(Debug)]
pub struct LogLine {
    /// 1-based line number.
    pub line: usize,
    /// The record, or what is wrong with the line.
    pub record: std::result::Result<RunRow, String>,
}

/// Reads every line of a `runs.jsonl` without changing the file. The second value says
/// whether the last line was cut short (no newline: a write interrupted by a kill); that
/// line is left out. A missing file has no lines.
pub fn read_lines(path: &Path) -> Result<(Vec<LogLine>, bool)> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((vec![], false)),
        Err(e) => return Err(Error::io(path, e)),
    };
    let cut_short = !bytes.is_empty() && !bytes.ends_with(b"\n");
    let mut lines = Vec::new();
    let mut parts: Vec<&[u8]> = bytes.split(|&b| b == b'\n').collect();
    parts.pop(); // after the last newline: empty, or the cut-short line
    for (i, raw) in parts.into_iter().enumerate() {
        let record = std::str::from_utf8(raw)
            .map_err(|_| "is not UTF-8 text".to_string())
            .and_then(|t| {
                serde_json::from_str::<RunRow>(t.trim_end())
                    .map_err(|e| format!("is not a run record: {e}"))
            })
            .and_then(|r| r.check_shape().map(|()| r));
        lines.push(LogLine {
            line: i + 1,
            record,
        });
    }
    Ok((lines, cut_short))
}

/// The records of a finished `runs.jsonl` (a cut-short last line left out); a line that
/// is not a whole record is an error naming the file and the line.
pub fn read_records(path: &Path) -> Result<Vec<RunRow>> {
    let (lines, _) = read_lines(path)?;
    lines
        .into_iter()
        .map(|l| {
            l.record
                .map_err(|why| Error::Other(format!("{}: line {} {why}", path.display(), l.line)))
        })
        .collect()
}

impl RunRow {
    /// Checks that the record is whole in itself: its series have one value per
    /// observation step, in order, and its counts agree with each other.
    pub fn check_shape(&self) -> std::result::Result<(), String> {
        let s = &self.series;
        let n = s.step.len();
        if n == 0 || s.n_broken.len() != n || s.matrix.len() != n || s.gb.len() != n {
            return Err(format!(
                "has series of different lengths (step {}, n_broken {}, matrix {}, gb {})",
                n,
                s.n_broken.len(),
                s.matrix.len(),
                s.gb.len()
            ));
        }
        if s.step.windows(2).any(|w| w[0] >= w[1]) {
            return Err("has observation steps out of order".into());
        }
        if s.n_broken[n - 1] != self.n_broken
            || self.n_broken.checked_add(self.n_prebroken) != Some(self.n_broken_total)
        {
            return Err(format!(
                "has counts that disagree (n_broken {}, last of its series {}, n_prebroken {}, n_broken_total {})",
                self.n_broken,
                s.n_broken[n - 1],
                self.n_prebroken,
                self.n_broken_total
            ));
        }
        Ok(())
    }

    /// Checks that the record is the record of `spec` (of the condition with `params`):
    /// the same run, seed and settings, and one observation at each of its steps.
    pub fn check_belongs(
        &self,
        spec: &RunSpec,
        params: &Map<String, Value>,
    ) -> std::result::Result<(), String> {
        if (self.run, self.condition, self.replica, self.seed)
            != (spec.index, spec.condition, spec.replica, spec.seed)
            || self.params != *params
        {
            return Err(format!(
                "is not run {} of this study (its condition, replica, seed or settings differ)",
                spec.index
            ));
        }
        let (steps, every) = (spec.config.run.steps, spec.config.run.observe_every);
        let expected = steps.div_ceil(every) as usize + 1;
        let ok = self.series.step.len() == expected
            && self
                .series
                .step
                .iter()
                .enumerate()
                .all(|(i, &st)| st as u64 == (i as u64 * every as u64).min(steps as u64));
        if !ok {
            return Err(format!(
                "does not have one observation every {every} steps up to step {steps}"
            ));
        }
        Ok(())
    }
}

/// Appends records to a `runs.jsonl`, one whole line per write.
pub struct RunLog {
    path: PathBuf,
    file: File,
}

impl RunLog {
    /// Opens (creating) the log for appending.
    pub fn open(path: &Path) -> Result<Self> {
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        Ok(RunLog {
            path: path.to_path_buf(),
            file,
        })
    }

    /// Appends one record and flushes it to the OS.
    pub fn append(&mut self, row: &RunRow) -> Result<()> {
        let mut line = serde_json::to_string(row).expect("record serialises");
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .map_err(|e| Error::io(&self.path, e))?;
        self.file.flush().map_err(|e| Error::io(&self.path, e))
    }
}

/// Writes records sorted by run index as a whole new `runs.jsonl` (atomically).
pub fn write_sorted(path: &Path, rows: &[RunRow]) -> Result<()> {
    let mut sorted: Vec<&RunRow> = rows.iter().collect();
    sorted.sort_by_key(|r| r.run);
    write_records(path, sorted)
}

/// Writes records in the given order as a whole new `runs.jsonl` (atomically).
pub fn write_records<'a>(path: &Path, rows: impl IntoIterator<Item = &'a RunRow>) -> Result<()> {
    let mut text = String::new();
    for r in rows {
        text.push_str(&serde_json::to_string(r).expect("record serialises"));
        text.push('\n');
    }
    crate::outputs::write_atomic(path, text.as_bytes())
}

/// Records keyed by run index, in first-seen order: an identical repeat is dropped (and
/// `on_repeat(record, where, where_first)` told), two different records of one run are an
/// error naming both places. `T` says where each record was read (file and line).
pub fn unique_by_run<T: std::fmt::Display>(
    records: Vec<(RunRow, T)>,
    on_repeat: &mut dyn FnMut(&RunRow, &T, &T),
) -> Result<Vec<RunRow>> {
    let mut first: std::collections::HashMap<usize, (usize, T)> = Default::default();
    let mut kept: Vec<RunRow> = Vec::with_capacity(records.len());
    for (r, at) in records {
        match first.get(&r.run) {
            Some((k, at0)) if kept[*k] == r => on_repeat(&r, &at, at0),
            Some((_, at0)) => {
                return Err(Error::Other(format!(
                    "run {} has two different records ({at0} and {at}); a run gives one record, so one of them is not this study's. Remove the wrong line (or both, to redo the run) and run again",
                    r.run
                )))
            }
            None => {
                first.insert(r.run, (kept.len(), at));
                kept.push(r);
            }
        }
    }
    Ok(kept)
}
